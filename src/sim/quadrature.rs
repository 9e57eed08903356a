//! Gauss–Legendre quadrature on an interval.
//!
//! Nodes are the roots of the Legendre polynomial P_n, found by Newton's method from the
//! Tricomi initial guess cos(π(i − 1/4)/(n + 1/2)); weights w_i = 2 / ((1 − x_i²) P_n'(x_i)²).
//! An n-point rule integrates polynomials of degree 2n − 1 exactly.

/// An n-point Gauss–Legendre rule on [−1, 1].
#[derive(Debug, Clone)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// The rule with `n` points (n ≥ 1).
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        let nf = n as f64;
        for i in 0..n.div_ceil(2) {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (p, d) = legendre(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre(n, x);
            if d.is_finite() {
                dp = d;
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        Self { nodes, weights }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a rule has at least one point.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The rule with `n` points from a process-wide cache (built once per `n`): a mesh stiffness
    /// builds two tooth models per design, and a design map thousands of designs.
    pub fn of(n: usize) -> Self {
        use std::sync::{Mutex, OnceLock};
        static CACHE: OnceLock<Mutex<Vec<GaussLegendre>>> = OnceLock::new();
        let n = n.max(1);
        let Ok(mut list) = CACHE.get_or_init(Mutex::default).lock() else {
            return Self::new(n);
        };
        if let Some(g) = list.iter().find(|g| g.len() == n) {
            return g.clone();
        }
        let g = Self::new(n);
        list.push(g.clone());
        g
    }

    /// Calls `f(t, w, sin t, cos t)` for the nodes t and weights w mapped to [a, b] (in pairs
    /// symmetric about the midpoint m, then the middle node of an odd rule). The sines and
    /// cosines come from sin m, cos m and those of the symmetric offsets ±d by the angle
    /// addition formulas: one `sin_cos` per pair instead of one per node (to within a few ulp).
    pub fn for_each_angle(&self, a: f64, b: f64, mut f: impl FnMut(f64, f64, f64, f64)) {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        let (sm, cm) = mid.sin_cos();
        let n = self.nodes.len();
        for i in 0..n / 2 {
            // nodes[i] = −x, nodes[n − 1 − i] = +x, equal weights.
            let (x, w) = (self.nodes[n - 1 - i], half * self.weights[i]);
            let (sd, cd) = sin_cos_small(half * x);
            f(mid - half * x, w, sm * cd - cm * sd, cm * cd + sm * sd);
            f(mid + half * x, w, sm * cd + cm * sd, cm * cd - sm * sd);
        }
        if n % 2 == 1 {
            f(
                mid + half * self.nodes[n / 2],
                half * self.weights[n / 2],
                sm,
                cm,
            );
        }
    }

    /// Nodes and weights mapped to [a, b], in increasing order when a < b.
    pub fn mapped(&self, a: f64, b: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        self.nodes
            .iter()
            .zip(&self.weights)
            .map(move |(x, w)| (mid + half * x, half * w))
    }

    /// ∫ₐᵇ f(x) dx.
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        self.mapped(a, b).map(|(x, w)| w * f(x)).sum()
    }
}

/// sin d and cos d; for |d| ≤ 0.5 (a Gauss node's offset from the midpoint of an involute
/// interval, a fraction of a radian) by their Taylor series to the d¹⁷ and d¹⁶ terms, whose
/// remainders are below 10⁻²² (several times faster than the library's `sin_cos`, and within an
/// ulp or two of it); otherwise by `sin_cos`.
#[inline]
fn sin_cos_small(d: f64) -> (f64, f64) {
    if d.abs() > 0.5 {
        return d.sin_cos();
    }
    let u = d * d;
    // Horner in u: each factor is the ratio of successive terms, −u / ((2k)(2k + 1)), the
    // divisions by constants written as products with their reciprocals (folded at compile time).
    let s = d
        * (1.0
            - u * (1.0 / 6.0)
                * (1.0
                    - u * (1.0 / 20.0)
                        * (1.0
                            - u * (1.0 / 42.0)
                                * (1.0
                                    - u * (1.0 / 72.0)
                                        * (1.0
                                            - u * (1.0 / 110.0)
                                                * (1.0
                                                    - u * (1.0 / 156.0)
                                                        * (1.0
                                                            - u * (1.0 / 210.0)
                                                                * (1.0 - u * (1.0 / 272.0)))))))));
    let c = 1.0
        - u * (1.0 / 2.0)
            * (1.0
                - u * (1.0 / 12.0)
                    * (1.0
                        - u * (1.0 / 30.0)
                            * (1.0
                                - u * (1.0 / 56.0)
                                    * (1.0
                                        - u * (1.0 / 90.0)
                                            * (1.0
                                                - u * (1.0 / 132.0)
                                                    * (1.0
                                                        - u * (1.0 / 182.0)
                                                            * (1.0 - u * (1.0 / 240.0))))))));
    (s, c)
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let mut p0 = 1.0;
    let mut p1 = x;
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    if n == 0 {
        return (1.0, 0.0);
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_polynomials_of_degree_2n_minus_1_exactly() {
        for n in 1..12 {
            let g = GaussLegendre::new(n);
            for deg in 0..(2 * n) {
                let exact = (2.0f64.powi(deg as i32 + 1) - (-1.0f64).powi(deg as i32 + 1))
                    / (deg as f64 + 1.0);
                let got = g.integrate(-1.0, 2.0, |x| x.powi(deg as i32));
                assert!(
                    (got - exact).abs() < 1e-11 * exact.abs().max(1.0),
                    "n={n} deg={deg}"
                );
            }
        }
    }

    #[test]
    fn angles_by_the_addition_formulas_are_the_sines_and_cosines_of_the_nodes() {
        for n in [1, 2, 7, 24] {
            let g = GaussLegendre::of(n);
            let (mut count, mut sum) = (0, 0.0);
            g.for_each_angle(-0.4, 0.7, |t, w, s, c| {
                count += 1;
                sum += w * t.exp();
                assert!(
                    (s - t.sin()).abs() < 4e-16 && (c - t.cos()).abs() < 4e-16,
                    "{t}"
                );
            });
            assert_eq!(count, n);
            let exact = 0.7f64.exp() - (-0.4f64).exp();
            let rule = g.integrate(-0.4, 0.7, f64::exp);
            assert!(
                (sum - rule).abs() < 1e-15 && (rule - exact).abs() < 0.06 * exact,
                "n={n}"
            );
        }
    }

    #[test]
    fn small_angle_series_is_the_library_sine_and_cosine_to_an_ulp_or_two() {
        for i in -1000..=1000 {
            let d = 0.6 * f64::from(i) / 1000.0;
            let (s, c) = sin_cos_small(d);
            assert!(
                (s - d.sin()).abs() <= 2.5e-16 * d.abs().max(1e-300),
                "sin {d}"
            );
            assert!((c - d.cos()).abs() <= 2.3e-16, "cos {d}");
        }
    }

    #[test]
    fn weights_sum_to_interval_length() {
        let g = GaussLegendre::new(33);
        let s: f64 = g.mapped(0.0, 3.0).map(|(_, w)| w).sum();
        assert!((s - 3.0).abs() < 1e-13);
    }
}
