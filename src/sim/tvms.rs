//! Time-varying mesh stiffness: the single-pair curve along the path of contact, the total over
//! one mesh cycle summing every pair in contact, its statistics and a fast periodic lookup.
//!
//! A pair enters contact at s_A and leaves at s_E; the next pair follows one base pitch p_b
//! behind. With σ ∈ [0, p_b) the position in the mesh cycle (σ = s − s_A of the leading pair),
//! pair j (j = 0, 1, …) sits at s_A + σ + j p_b and is in contact while that is ≤ s_E. With
//! n = ⌈ε⌉, the cycle has two regions split at σ_sw = (s_E − s_A) − (n − 1) p_b:
//! n pairs on [0, σ_sw], n − 1 pairs on [σ_sw, p_b]. Both regions are sampled uniformly with
//! their end points (the one-sided limits at the jumps), so the single-pair curve is sampled on
//! 2n − 1 pieces of the path and every statistic sees the true extremes.
//!
//! The contact point moves along the line of action at r_b1 per radian of pinion rotation, so one
//! mesh cycle is p_b / r_b1 = 2π / z₁ of pinion angle θ, and σ = (r_b1 θ) mod p_b with the phase
//! of `docs/gearbox.md` (at θ = 0 a pair enters contact at s_A).

use super::geometry::{GearPair, GeometryWarning};
use super::quadrature::GaussLegendre;
use super::relief::Relief;
use super::stiffness::{PairCompliance, PairModel, StiffnessOptions};

/// Max, min and mean of a stiffness curve, N/m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CurveStats {
    /// Largest value.
    pub max: f64,
    /// Smallest value.
    pub min: f64,
    /// Mean (over the path for one pair, over time for the total).
    pub mean: f64,
}

impl CurveStats {
    /// ΔK = max − min, N/m.
    pub fn delta(&self) -> f64 {
        self.max - self.min
    }

    /// Variation coefficient ΔK / mean.
    pub fn variation(&self) -> f64 {
        self.delta() / self.mean
    }
}

/// One point of the single-pair curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SinglePairPoint {
    /// Position along the line of action from T₁, m.
    pub s: f64,
    /// The compliance terms there, m/N.
    pub compliance: PairCompliance,
    /// Pair stiffness, N/m.
    pub stiffness: f64,
}

/// One region of the mesh cycle: a constant number of pairs in contact.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CycleRegion {
    /// Start of the region in the cycle, m along the line of action.
    pub sigma_start: f64,
    /// End of the region, m.
    pub sigma_end: f64,
    /// Pairs in contact.
    pub pairs: usize,
    /// Stiffness of each pair at each uniform sample (pair-major: `pair_stiffness[j][i]`), N/m.
    pub pair_stiffness: Vec<Vec<f64>>,
    /// Total stiffness at each sample, N/m.
    pub total: Vec<f64>,
}

impl CycleRegion {
    /// Number of samples (both ends included).
    pub fn len(&self) -> usize {
        self.total.len()
    }

    /// Whether the region has no samples (never, for a built cycle).
    pub fn is_empty(&self) -> bool {
        self.total.is_empty()
    }

    /// The cycle position of sample `i`, m.
    pub fn sigma(&self, i: usize) -> f64 {
        let n = self.total.len().max(2) - 1;
        self.sigma_start + (self.sigma_end - self.sigma_start) * i as f64 / n as f64
    }
}

/// The mesh stiffness of a pair over its path and over one mesh cycle.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Tvms {
    /// Contact ratio ε.
    pub contact_ratio: f64,
    /// Base pitch p_b, m.
    pub base_pitch: f64,
    /// Pinion base radius r_b1, m (the cycle is p_b / r_b1 of pinion angle).
    pub pinion_base_radius: f64,
    /// Start of contact s_A, m from T₁.
    pub path_start: f64,
    /// End of contact s_E, m from T₁.
    pub path_end: f64,
    /// Single-pair curve along the path, sorted by s (region boundaries appear twice).
    pub single: Vec<SinglePairPoint>,
    /// Regions of the mesh cycle, in order.
    pub regions: Vec<CycleRegion>,
    /// Single-pair statistics over the path.
    pub single_stats: CurveStats,
    /// Total mesh stiffness statistics over the cycle.
    pub total_stats: CurveStats,
    /// Geometry and model warnings.
    pub warnings: Vec<GeometryWarning>,
}

/// Why a mesh stiffness cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TvmsError {
    /// The potential energy model here is for spur gears.
    #[error(
        "the mesh stiffness model is for spur gears: helix angle {}° must be 0",
        crate::units::six_figures(*helix_angle_deg)
    )]
    NotSpur {
        /// The helix angle, degrees.
        helix_angle_deg: f64,
    },
    /// A stiffness came out non-finite or non-positive (a geometry the checks did not catch).
    #[error("mesh stiffness is not finite and positive at s = {s_mm:.4} mm on the line of action")]
    NonFinite {
        /// Where, mm from T₁.
        s_mm: f64,
    },
    /// Sampling too coarse to resolve the cycle.
    #[error("samples per mesh cycle = {value} is outside the allowed range [{min}, {max}]")]
    Samples {
        /// Value given.
        value: usize,
        /// Smallest allowed.
        min: usize,
        /// Largest allowed.
        max: usize,
    },
}

/// Samples per mesh cycle by default (the single-pair curve then has about ε × this many).
pub const DEFAULT_SAMPLES_PER_CYCLE: usize = 128;

impl Tvms {
    /// Computes the single-pair curve and the total over one cycle with about
    /// `samples_per_cycle` samples per base pitch.
    pub fn compute(
        pair: &GearPair,
        options: &StiffnessOptions,
        samples_per_cycle: usize,
    ) -> Result<Self, TvmsError> {
        if pair.spec.helix_angle != 0.0 {
            return Err(TvmsError::NotSpur {
                helix_angle_deg: crate::units::rad_to_deg(pair.spec.helix_angle),
            });
        }
        if !(8..=100_000).contains(&samples_per_cycle) {
            return Err(TvmsError::Samples {
                value: samples_per_cycle,
                min: 8,
                max: 100_000,
            });
        }
        let model = PairModel::new(pair, options);
        let p_b = pair.base_pitch;
        let len = pair.path_length();
        let n = pair.max_pairs_in_contact().max(1);
        let sigma_sw = (len - (n - 1) as f64 * p_b).clamp(0.0, p_b);
        let mut bounds = vec![(0.0, sigma_sw, n)];
        if sigma_sw < p_b {
            bounds.push((sigma_sw, p_b, n - 1));
        }
        let s_a = pair.path_start;

        let mut single = Vec::new();
        let mut regions = Vec::with_capacity(bounds.len());
        for &(lo, hi, pairs) in &bounds {
            // An even number of intervals (Simpson) proportional to the region's length.
            let m = ((samples_per_cycle as f64 * (hi - lo) / p_b).ceil() as usize).max(2);
            let m = m + m % 2;
            let mut pair_stiffness = vec![vec![0.0; m + 1]; pairs];
            let mut total = vec![0.0; m + 1];
            for (j, column) in pair_stiffness.iter_mut().enumerate() {
                for (i, k_out) in column.iter_mut().enumerate() {
                    let sigma = lo + (hi - lo) * i as f64 / m as f64;
                    let s = (s_a + sigma + j as f64 * p_b).min(pair.path_end);
                    let c = model.compliance_at(s);
                    let k = c.stiffness();
                    if !(k.is_finite() && k > 0.0) {
                        return Err(TvmsError::NonFinite {
                            s_mm: crate::units::m_to_mm(s),
                        });
                    }
                    *k_out = k;
                    total[i] += k;
                    single.push(SinglePairPoint {
                        s,
                        compliance: c,
                        stiffness: k,
                    });
                }
            }
            regions.push(CycleRegion {
                sigma_start: lo,
                sigma_end: hi,
                pairs,
                pair_stiffness,
                total,
            });
        }
        single.sort_by(|a, b| a.s.total_cmp(&b.s));

        // Statistics. Means by Simpson's rule per region / per piece.
        let mut t_max = f64::NEG_INFINITY;
        let mut t_min = f64::INFINITY;
        let mut t_int = 0.0;
        for r in &regions {
            for &k in &r.total {
                t_max = t_max.max(k);
                t_min = t_min.min(k);
            }
            t_int += simpson(&r.total, r.sigma_end - r.sigma_start);
        }
        let mut s_int = 0.0;
        for r in &regions {
            for column in &r.pair_stiffness {
                s_int += simpson(column, r.sigma_end - r.sigma_start);
            }
        }
        let (s_max, s_min) = single
            .iter()
            .fold((f64::NEG_INFINITY, f64::INFINITY), |(mx, mn), p| {
                (mx.max(p.stiffness), mn.min(p.stiffness))
            });

        let mut warnings = pair.warnings.clone();
        warnings.extend(model.teeth.iter().filter_map(|t| t.sainsot_warning()));

        Ok(Self {
            contact_ratio: pair.contact_ratio,
            base_pitch: p_b,
            pinion_base_radius: pair.pinion().base_radius,
            path_start: s_a,
            path_end: pair.path_end,
            single,
            regions,
            single_stats: CurveStats {
                max: s_max,
                min: s_min,
                mean: s_int / len,
            },
            total_stats: CurveStats {
                max: t_max,
                min: t_min,
                mean: t_int / p_b,
            },
            warnings,
        })
    }

    /// One mesh cycle in pinion angle, rad (2π / z₁).
    pub fn cycle_angle(&self) -> f64 {
        self.base_pitch / self.pinion_base_radius
    }

    /// The pinion angles in [0, 2π/z₁) at which the number of pairs in contact changes, rad.
    pub fn switch_angles(&self) -> Vec<f64> {
        let mut v = vec![0.0];
        if self.regions.len() > 1 {
            v.push(self.regions[1].sigma_start / self.pinion_base_radius);
        }
        v
    }

    /// Cycle position σ ∈ [0, p_b) at pinion angle `theta`, m.
    pub fn cycle_position(&self, theta: f64) -> f64 {
        let s = (self.pinion_base_radius * theta).rem_euclid(self.base_pitch);
        if s >= self.base_pitch {
            0.0
        } else {
            s
        }
    }

    fn region_at(&self, sigma: f64) -> &CycleRegion {
        match self.regions.get(1) {
            Some(r) if sigma >= r.sigma_start => r,
            _ => &self.regions[0],
        }
    }

    /// Number of pairs in contact at pinion angle `theta`.
    pub fn pairs_at(&self, theta: f64) -> usize {
        self.region_at(self.cycle_position(theta)).pairs
    }

    /// Total mesh stiffness at pinion angle `theta`, N/m (linear between samples, exact jumps).
    pub fn total_at(&self, theta: f64) -> f64 {
        let sigma = self.cycle_position(theta);
        let r = self.region_at(sigma);
        interpolate(&r.total, r.sigma_start, r.sigma_end, sigma)
    }

    /// Stiffness of each pair in contact at pinion angle `theta` (the pair that entered contact most recently first), N/m.
    pub fn pairs_stiffness_at(&self, theta: f64) -> Vec<f64> {
        let sigma = self.cycle_position(theta);
        let r = self.region_at(sigma);
        r.pair_stiffness
            .iter()
            .map(|c| interpolate(c, r.sigma_start, r.sigma_end, sigma))
            .collect()
    }

    /// A periodic lookup table of k(θ) for the dynamic model.
    pub fn lookup(&self) -> MeshStiffnessLookup {
        MeshStiffnessLookup {
            regions: self
                .regions
                .iter()
                .map(|r| LookupRegion {
                    sigma_start: r.sigma_start,
                    sigma_end: r.sigma_end,
                    inv_step: (r.total.len() - 1) as f64 / (r.sigma_end - r.sigma_start),
                    values: r.total.clone(),
                    pairs: r.pair_stiffness.clone(),
                })
                .collect(),
            base_pitch: self.base_pitch,
            pinion_base_radius: self.pinion_base_radius,
            mean: self.total_stats.mean,
            relief: None,
        }
    }

    /// The lookup with tip relief `relief` for the per-pair mesh law of the dynamics: the
    /// nonlinear mesh then loads each pair only where its gap is closed (docs/nonlinear.md).
    /// The totals, and so every linear result, are those of [`Tvms::lookup`]. The caller checks
    /// the relief against the path ([`Relief::check`]).
    pub fn lookup_with_relief(&self, relief: &Relief) -> MeshStiffnessLookup {
        let mut l = self.lookup();
        l.relief = Some(MeshRelief {
            relief: *relief,
            path_start: self.path_start,
            path_end: self.path_end,
        });
        l
    }
}

/// Single-pair mean over the path by an independent Gauss–Legendre rule with `points` nodes per
/// piece between the cycle's switch points, N/m (used to check the superposition).
pub fn single_pair_mean_gauss(pair: &GearPair, options: &StiffnessOptions, points: usize) -> f64 {
    let model = PairModel::new(pair, options);
    let g = GaussLegendre::new(points);
    let p_b = pair.base_pitch;
    let len = pair.path_length();
    let n = pair.max_pairs_in_contact();
    let sigma_sw = len - (n - 1) as f64 * p_b;
    let mut cuts = vec![0.0];
    for j in 0..n {
        for c in [j as f64 * p_b + sigma_sw, (j + 1) as f64 * p_b] {
            if c < len {
                cuts.push(c);
            }
        }
    }
    cuts.push(len);
    cuts.sort_by(f64::total_cmp);
    let s_a = pair.path_start;
    let total: f64 = cuts
        .windows(2)
        .map(|w| g.integrate(s_a + w[0], s_a + w[1], |s| model.stiffness_at(s)))
        .sum();
    total / len
}

/// Composite Simpson's rule over an even number of uniform intervals spanning `width`.
fn simpson(y: &[f64], width: f64) -> f64 {
    let m = y.len() - 1;
    if m < 2 || m % 2 == 1 {
        // Trapezoid as a fallback (never taken for a built cycle).
        let h = width / m.max(1) as f64;
        return h * (y.iter().sum::<f64>() - 0.5 * (y[0] + y[m]));
    }
    let h = width / m as f64;
    let mut s = y[0] + y[m];
    for (i, v) in y.iter().enumerate().take(m).skip(1) {
        s += if i % 2 == 1 { 4.0 * v } else { 2.0 * v };
    }
    s * h / 3.0
}

fn interpolate(values: &[f64], lo: f64, hi: f64, x: f64) -> f64 {
    let n = values.len() - 1;
    let t = ((x - lo) / (hi - lo) * n as f64).clamp(0.0, n as f64);
    let i = (t.floor() as usize).min(n.saturating_sub(1));
    let f = t - i as f64;
    values[i] * (1.0 - f) + values[(i + 1).min(n)] * f
}

#[derive(Debug, Clone, PartialEq)]
struct LookupRegion {
    sigma_start: f64,
    sigma_end: f64,
    inv_step: f64,
    values: Vec<f64>,
    /// Each pair's stiffness at the samples (pair-major, as [`CycleRegion::pair_stiffness`]);
    /// empty for a synthetic lookup.
    pairs: Vec<Vec<f64>>,
}

impl LookupRegion {
    /// The sample interval and fraction of cycle position `sigma` (clamped into the region).
    #[inline]
    fn locate(&self, sigma: f64) -> (usize, f64) {
        let n = self.values.len() - 1;
        let t = ((sigma - self.sigma_start) * self.inv_step).clamp(0.0, n as f64);
        let i = (t as usize).min(n - 1);
        (i, t - i as f64)
    }
}

/// The tip relief a lookup carries for the per-pair mesh law of the dynamics: the relief and
/// the path of contact its gaps are measured on (docs/ste.md, docs/nonlinear.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshRelief {
    /// The relief of both tips.
    pub relief: Relief,
    /// Start of contact s_A, m from T₁.
    pub path_start: f64,
    /// End of contact s_E, m from T₁.
    pub path_end: f64,
}

/// k(θ) as a periodic function of the pinion angle: O(1) per call, no allocation, exact jump
/// positions, linear between samples.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshStiffnessLookup {
    regions: Vec<LookupRegion>,
    base_pitch: f64,
    pinion_base_radius: f64,
    mean: f64,
    relief: Option<MeshRelief>,
}

impl MeshStiffnessLookup {
    /// A constant stiffness `k` (ΔK = 0) with a cycle of one base pitch, for tests and comparisons.
    pub fn constant(k: f64, base_pitch: f64, pinion_base_radius: f64) -> Self {
        Self {
            regions: vec![LookupRegion {
                sigma_start: 0.0,
                sigma_end: base_pitch,
                inv_step: 1.0 / base_pitch,
                values: vec![k, k],
                pairs: Vec::new(),
            }],
            base_pitch,
            pinion_base_radius,
            mean: k,
            relief: None,
        }
    }

    /// A rectangular stiffness: `k_high` over the first `high_fraction` of the cycle (two pairs
    /// in contact), `k_low` over the rest, with a cycle of one base pitch: the mesh of the
    /// single-degree-of-freedom models of the literature (Kahraman and Singh), for tests.
    pub fn rectangular(
        k_high: f64,
        k_low: f64,
        high_fraction: f64,
        base_pitch: f64,
        pinion_base_radius: f64,
    ) -> Self {
        let split = high_fraction.clamp(1e-6, 1.0 - 1e-6) * base_pitch;
        let region = |a: f64, b: f64, k: f64| LookupRegion {
            sigma_start: a,
            sigma_end: b,
            inv_step: 1.0 / (b - a),
            values: vec![k, k],
            pairs: Vec::new(),
        };
        Self {
            regions: vec![region(0.0, split, k_high), region(split, base_pitch, k_low)],
            base_pitch,
            pinion_base_radius,
            mean: (k_high * split + k_low * (base_pitch - split)) / base_pitch,
            relief: None,
        }
    }

    /// k at pinion angle `theta`, N/m.
    ///
    /// k jumps where a pair enters or leaves contact; a sample within 1e-9 of a base pitch of a
    /// jump takes the value after it, so that rounding in θ (a time step landing on the jump, as
    /// the one at t = 0 always does) cannot pick either side at random. The two sides differ by
    /// a pair's stiffness, and a time grid that took one side for some periods and the other for
    /// others gave a different steady state (10 % in DMF at a resonance).
    #[inline]
    pub fn at(&self, theta: f64) -> f64 {
        let tol = 1e-9 * self.base_pitch;
        let mut sigma = (self.pinion_base_radius * theta).rem_euclid(self.base_pitch);
        if self.base_pitch - sigma < tol {
            sigma = 0.0;
        }
        let r = match self.regions.get(1) {
            Some(r) if sigma >= r.sigma_start - tol => r,
            _ => &self.regions[0],
        };
        let (i, f) = r.locate(sigma);
        r.values[i] + (r.values[i + 1] - r.values[i]) * f
    }

    /// The regions of constant pair count, in cycle order: (σ start, σ end) each, m along the
    /// line of action. k is smooth inside each and jumps between them.
    pub fn regions(&self) -> Vec<(f64, f64)> {
        self.regions
            .iter()
            .map(|r| (r.sigma_start, r.sigma_end))
            .collect()
    }

    /// k at cycle position `sigma` (m) evaluated inside region `region`: at the region's ends
    /// this is the one-sided limit from within it, so the two sides of a jump are each exact.
    #[inline]
    pub fn at_in_region(&self, region: usize, sigma: f64) -> f64 {
        let r = &self.regions[region.min(self.regions.len() - 1)];
        let (i, f) = r.locate(sigma);
        r.values[i] + (r.values[i + 1] - r.values[i]) * f
    }

    /// The tip relief the per-pair mesh law uses, if any.
    pub fn relief(&self) -> Option<&MeshRelief> {
        self.relief.as_ref()
    }

    /// Each pair's stiffness (N/m) and relief gap (m) at cycle position `sigma` inside region
    /// `region`, into `k` and `e` (pair j at s_A + σ + j p_b, the pair that entered last
    /// first); returns the number of pairs (at most the slices' length). Without per-pair data
    /// (a synthetic lookup) one pair with the total stiffness; without relief every gap is 0.
    pub fn pairs_in_region(
        &self,
        region: usize,
        sigma: f64,
        k: &mut [f64],
        e: &mut [f64],
    ) -> usize {
        let r = &self.regions[region.min(self.regions.len() - 1)];
        let (i, f) = r.locate(sigma);
        if r.pairs.is_empty() {
            if let (Some(k0), Some(e0)) = (k.first_mut(), e.first_mut()) {
                *k0 = r.values[i] + (r.values[i + 1] - r.values[i]) * f;
                *e0 = 0.0;
                return 1;
            }
            return 0;
        }
        let n = r.pairs.len().min(k.len()).min(e.len());
        for j in 0..n {
            let v = &r.pairs[j];
            k[j] = v[i] + (v[i + 1] - v[i]) * f;
            e[j] = match &self.relief {
                Some(m) => {
                    let s = (m.path_start + sigma + j as f64 * self.base_pitch).min(m.path_end);
                    m.relief.gap(s, m.path_start, m.path_end)
                }
                None => 0.0,
            };
        }
        n
    }

    /// One base pitch p_b, m (the cycle in σ).
    pub fn base_pitch(&self) -> f64 {
        self.base_pitch
    }

    /// Time mean of k over a cycle, N/m.
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// One mesh cycle in pinion angle, rad.
    pub fn cycle_angle(&self) -> f64 {
        self.base_pitch / self.pinion_base_radius
    }

    /// Pinion angles within the cycle at which k jumps, rad.
    pub fn jump_angles(&self) -> Vec<f64> {
        self.regions
            .iter()
            .map(|r| r.sigma_start / self.pinion_base_radius)
            .collect()
    }
}
