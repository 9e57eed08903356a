//! The time grid of one mesh period, with a node at every stiffness discontinuity.
//!
//! The mesh stiffness k(t) jumps twice per mesh period: where a pair enters contact (t = 0, the
//! phase of `docs/gearbox.md`) and where one leaves (t_sw = T σ_sw / p_b, σ_sw = (ε − n + 1) p_b
//! with n = ⌈ε⌉). Between the jumps k is smooth. A uniform grid puts the second jump between two
//! nodes, and the trapezoidal rule (Newmark's average acceleration) then integrates a parameter
//! that is discontinuous inside a step: its error is first order in Δt there, and the result
//! wanders with the step count (up to 7 % in DMF RMS at ordinary speeds).
//!
//! So the period is split at the jumps into pieces, one per region of constant pair count of the
//! [`MeshStiffnessLookup`], each with equal steps and a step count proportional to its length
//! (at least one). k at a node is evaluated inside the piece the step belongs to: at a jump node
//! the step that ends there sees the limit from before, the step that starts there the limit from
//! after. Every step then integrates a smooth k, and the method is second order again: halving
//! Δt divides the error by four (`tests/sim/convergence.rs`).
//!
//! Time is never a running sum: node i of piece p in period m is at m T + t_p + i Δt_p.

use crate::sim::tvms::MeshStiffnessLookup;

/// One piece of the period: equal steps between two stiffness jumps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Start of the piece from the start of the period, s.
    pub start: f64,
    /// Step, s.
    pub dt: f64,
    /// Number of steps.
    pub steps: usize,
    /// Cycle position σ at its start and end, m along the line of action.
    pub sigma: (f64, f64),
    /// The region of the stiffness lookup it lies in.
    pub region: usize,
}

/// The time grid of one mesh period at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodGrid {
    /// Mesh period T, s.
    pub period: f64,
    /// Pinion speed Ω, rad/s.
    pub omega: f64,
    /// The pieces, in order; their steps add up to [`PeriodGrid::steps`].
    pub pieces: Vec<Piece>,
}

impl PeriodGrid {
    /// About `steps` steps per mesh period at pinion speed `omega` (rad/s), split at the jumps of
    /// `lookup`: each region of the cycle gets max(1, round(steps × its share of the cycle)).
    pub fn new(lookup: &MeshStiffnessLookup, omega: f64, steps: usize) -> Self {
        let p_b = lookup.base_pitch();
        let period = lookup.cycle_angle() / omega;
        let regions = lookup.regions();
        let counts: Vec<usize> = regions
            .iter()
            .map(|&(a, b)| ((steps as f64 * (b - a) / p_b).round() as usize).max(1))
            .collect();
        Self::from_counts(&regions, &counts, p_b, period, omega)
    }

    /// One piece of `steps` steps of `dt` (s) in region 0, for a lookup without jumps (a
    /// constant stiffness): a test system with a step of its own choosing.
    pub fn uniform(lookup: &MeshStiffnessLookup, omega: f64, dt: f64, steps: usize) -> Self {
        let period = dt * steps as f64;
        let sigma_end = lookup.base_pitch() * period * omega / lookup.cycle_angle();
        Self {
            period,
            omega,
            pieces: vec![Piece {
                start: 0.0,
                dt,
                steps,
                sigma: (0.0, sigma_end),
                region: 0,
            }],
        }
    }

    fn from_counts(
        regions: &[(f64, f64)],
        counts: &[usize],
        p_b: f64,
        period: f64,
        omega: f64,
    ) -> Self {
        let pieces = regions
            .iter()
            .zip(counts)
            .enumerate()
            .map(|(region, (&(a, b), &n))| Piece {
                start: period * a / p_b,
                dt: period * (b - a) / p_b / n as f64,
                steps: n,
                sigma: (a, b),
                region,
            })
            .collect();
        Self {
            period,
            omega,
            pieces,
        }
    }

    /// The same grid with every piece's step divided by `factor` (each piece gets `factor`
    /// times its steps): the refinement of a convergence study.
    pub fn refined(&self, factor: usize) -> Self {
        let factor = factor.max(1);
        let mut g = self.clone();
        for p in &mut g.pieces {
            p.steps *= factor;
            p.dt /= factor as f64;
        }
        g
    }

    /// Steps per mesh period.
    pub fn steps(&self) -> usize {
        self.pieces.iter().map(|p| p.steps).sum()
    }

    /// The largest step, s.
    pub fn max_dt(&self) -> f64 {
        self.pieces.iter().map(|p| p.dt).fold(0.0, f64::max)
    }

    /// Time of node `i` (0 ..= steps) of piece `p` in period `period_index`, s.
    #[inline]
    pub fn time(&self, period_index: u64, p: usize, i: usize) -> f64 {
        let piece = &self.pieces[p];
        period_index as f64 * self.period + piece.start + i as f64 * piece.dt
    }

    /// Cycle position σ of node `i` of piece `p`, m.
    #[inline]
    pub fn sigma(&self, p: usize, i: usize) -> f64 {
        let piece = &self.pieces[p];
        let (a, b) = piece.sigma;
        a + (b - a) * i as f64 / piece.steps as f64
    }

    /// k at node `i` of piece `p`, evaluated inside the piece (one-sided at its ends), N/m.
    #[inline]
    pub fn stiffness(&self, lookup: &MeshStiffnessLookup, p: usize, i: usize) -> f64 {
        lookup.at_in_region(self.pieces[p].region, self.sigma(p, i))
    }

    /// k at the fractional node `s` (0 ≤ s ≤ steps) of piece `p`, inside the piece, N/m.
    #[inline]
    pub fn stiffness_at(&self, lookup: &MeshStiffnessLookup, p: usize, s: f64) -> f64 {
        let piece = &self.pieces[p];
        let (a, b) = piece.sigma;
        lookup.at_in_region(piece.region, a + (b - a) * s / piece.steps as f64)
    }

    /// The piece and the step within it of step `n` of a period (0 ≤ n < steps).
    #[inline]
    pub fn locate(&self, n: usize) -> (usize, usize) {
        let mut rest = n;
        for (p, piece) in self.pieces.iter().enumerate() {
            if rest < piece.steps {
                return (p, rest);
            }
            rest -= piece.steps;
        }
        // n ≥ steps: the last node of the period.
        let last = self.pieces.len() - 1;
        (last, self.pieces[last].steps)
    }
}
