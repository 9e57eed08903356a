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
    fn weights_sum_to_interval_length() {
        let g = GaussLegendre::new(33);
        let s: f64 = g.mapped(0.0, 3.0).map(|(_, w)| w).sum();
        assert!((s - 3.0).abs() < 1e-13);
    }
}
