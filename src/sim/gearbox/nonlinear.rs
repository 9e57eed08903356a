//! The nonlinear mesh with backlash on the reduced model: event-accurate stepping, periodic
//! orbits by Newton shooting, and their Floquet multipliers.
//!
//! # The contact law (docs/nonlinear.md)
//!
//! δ is the mesh deflection along the line of action, b the total normal backlash:
//!
//! - drive-side contact, δ > 0: F = k(θ) δ + c_m δ̇;
//! - free flight, −b ≤ δ ≤ 0: F = 0 (no mesh damping either);
//! - back-side contact, δ < −b: F = k(θ) (δ + b) + c_m δ̇.
//!
//! # In the reduced model
//!
//! The reduced model ([`super::reduced`]) is built on the modes of the mean system, whose mesh
//! spring k̄ is part of the modes; the mesh adds the force G − k̄ δ along v. With x = fᵀy + d the
//! deflection that the modal coordinates and the truncated modes' static part give, each law is
//! linear: ż = B z + ê σ + b̂ with the coefficient σ of the mesh term
//!
//! - drive: σ = κ(k) x, δ = x / (1 + k̃ρ);
//! - back:  σ = κ(k) x + k b / (1 + k̃ρ), δ = (x − ρ k b) / (1 + k̃ρ);
//! - free:  σ = κ₀ x − c_m w̃ᵀq̇, κ₀ = −k̄ / (1 − k̄ρ), δ = x / (1 − k̄ρ) (the mean spring and the
//!   mesh damping taken out again).
//!
//! σ is continuous in x except for the mesh damping force, and the law is a function of x
//! alone: drive for x > 0, back for x < x_b = −b (1 − k̄ρ), free between. So an event (contact
//! lost or regained) is x crossing 0 or x_b.
//!
//! # Events inside a step
//!
//! A step of the grid is taken with the law at its start. Where x ends on the other side of a
//! threshold, the crossing time τ is found by the Illinois variant of regula falsi on x(τ) (each
//! trial a sub-step of length τ), the step is split there and continues with the new law. Each
//! sub-step integrates a smooth system, so the trapezoidal rule stays second order, as at the
//! stiffness jumps ([`super::grid`]). The measurement windows see the event as a node (the force
//! before and after it), so RMS and P-P stay time averages over the period.
//!
//! # Periodic orbits and their stability
//!
//! The map P of one period is piecewise affine in the state; its Jacobian is the product of the
//! homogeneous steps of each law (the linear monodromy) with a saltation matrix at every event,
//! S = I + ê Δσ f̂ᵀ / ẋ⁻ (Δσ the jump of σ at the event, ẋ⁻ the rate of x arriving). Newton's
//! method z ← z + (I − DP)⁻¹ (P(z) − z), with backtracking where the residual grows, finds the
//! orbit on the Floquet grid; the orbit on the finer measuring grid follows by the chord
//! iteration with that Jacobian, as for the linear mesh. The eigenvalues of DP at the orbit are
//! its Floquet multipliers: a real one through −1 is a period doubling, through +1 a turning
//! point (fold), a complex pair leaving the unit circle a torus (Neimark–Sacker).

use std::borrow::Cow;

use nalgebra::{DMatrix, DVector};

use super::grid::PeriodGrid;
use super::modes::Modes;
use super::newmark::SimError;
use super::periodic::{default_grid, margin, orbit_state};
use super::reduced::ReducedModel;
use super::response::{
    check_speed, ContactSummary, History, RunSettings, Sample, SteadyState, Window,
};
use crate::sim::floquet::{dot, multipliers, FloquetError, Stepper};
use crate::sim::ste::MAX_PAIRS;
use crate::sim::tvms::MeshStiffnessLookup;

/// Which flanks are in contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Contact {
    /// Drive flanks, δ > 0.
    #[default]
    Drive,
    /// No contact, −b ≤ δ ≤ 0.
    Free,
    /// Back flanks, δ < −b.
    Back,
}

/// The law of the mesh in force from a point on: a level that the state climbs or descends
/// one threshold of x at a time. −1: back flanks; 0: free flight; m ≥ 1: drive flanks with the
/// m pairs of smallest relief gap carrying load (without relief, 1: every pair, K = k(θ)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Law(pub(super) i8);

impl Law {
    /// Back-side contact.
    pub const BACK: Law = Law(-1);
    /// Free flight.
    pub const FREE: Law = Law(0);
    /// Drive-side contact of every pair (without relief), or of the one pair of smallest gap.
    pub const DRIVE: Law = Law(1);

    /// The flanks in contact.
    pub fn contact(self) -> Contact {
        match self.0 {
            i8::MIN..=-1 => Contact::Back,
            0 => Contact::Free,
            _ => Contact::Drive,
        }
    }

    /// Pairs carrying load on the drive flanks (0 off them).
    pub fn pairs(self) -> usize {
        usize::try_from(self.0).unwrap_or(0)
    }

    pub(super) fn up(self) -> Law {
        Law(self.0.saturating_add(1))
    }

    pub(super) fn down(self) -> Law {
        Law(self.0.saturating_sub(1))
    }
}

/// What one period did.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct PeriodEvents {
    /// Contact lost or regained (threshold crossings).
    pub events: usize,
    /// With tip relief: a pair taking up or giving off load while the flanks stay in contact
    /// (the gap of one pair closing or opening).
    pub pair_events: usize,
    /// Time in free flight, s.
    pub free_time: f64,
    /// Time in back-side contact, s.
    pub back_time: f64,
    /// Back-side impacts (free flight → back contact).
    pub back_impacts: usize,
}

impl PeriodEvents {
    /// Every event of the period (contact and pair events).
    pub fn all(&self) -> usize {
        self.events + self.pair_events
    }
}

/// A point of a period, handed to the visitor of [`NonlinearPeriod::run`].
#[derive(Debug, Clone, Copy)]
pub struct Point<'a> {
    /// Time from the start of the period, s.
    pub t: f64,
    /// Time since the previous point (0 for the first point of a piece and for the second
    /// point of an event: a node where the next step starts), s.
    pub dt: f64,
    /// True where the next step starts here (piece start, the side after an event).
    pub starts: bool,
    /// The flanks in contact from here on.
    pub contact: Contact,
    /// The law from here on.
    pub law: Law,
    /// Block state.
    pub z: &'a [f64],
    /// fᵀy.
    pub fy: f64,
    /// Mesh stiffness of the pairs carrying load here (k(θ) without relief; every pair's in
    /// free flight and on the back flanks), N/m.
    pub k: f64,
    /// The force offset P of the law (F = k δ + P + c_m δ̇): −Σ k_j e_j of the loaded pairs
    /// with relief, k b on the back flanks, 0 otherwise, N.
    pub preload: f64,
}

/// The mesh's values at a point: deflection, force and the coefficient σ of ê.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshValues {
    /// δ, m.
    pub delta: f64,
    /// F, N.
    pub force: f64,
    /// σ.
    pub sigma: f64,
}

/// The columns of DP carried through a period, with each column's read-out under the law it
/// was last stepped with (so a step costs one pass over the column, as for the monodromy).
struct Tangent<'m> {
    m: &'m mut DMatrix<f64>,
    readouts: Vec<f64>,
    /// The flanks whose read-outs the columns carry (free flight's differ from contact's).
    contact: Option<Contact>,
}

/// The pairs a relieved mesh has at one point: stiffness and gap, sorted by gap.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pairs {
    k: [f64; MAX_PAIRS],
    e: [f64; MAX_PAIRS],
    n: usize,
}

impl Pairs {
    /// The pairs of `lookup` at fractional node `s` of piece `p` of `grid`, sorted by gap.
    pub(super) fn at(lookup: &MeshStiffnessLookup, grid: &PeriodGrid, p: usize, s: f64) -> Self {
        let piece = &grid.pieces[p];
        let (a, b) = piece.sigma;
        let sigma = a + (b - a) * s / piece.steps as f64;
        let mut out = Pairs {
            k: [0.0; MAX_PAIRS],
            e: [0.0; MAX_PAIRS],
            n: 0,
        };
        out.n = lookup.pairs_in_region(piece.region, sigma, &mut out.k, &mut out.e);
        for i in 1..out.n {
            let mut j = i;
            while j > 0 && out.e[j - 1] > out.e[j] {
                out.e.swap(j - 1, j);
                out.k.swap(j - 1, j);
                j -= 1;
            }
        }
        out
    }

    /// The stiffness and force offset (K, P) of `law` (F = K δ + P on the drive flanks, K (δ +
    /// b) on the back flanks with P = K b): the loaded pairs' on the drive flanks, every pair's
    /// otherwise.
    pub(super) fn mesh(&self, law: Law, backlash: f64) -> (f64, f64) {
        let total: f64 = self.k[..self.n].iter().sum();
        match law.contact() {
            Contact::Drive => {
                let m = law.pairs().min(self.n);
                let k: f64 = self.k[..m].iter().sum();
                let offset: f64 = (0..m).map(|j| self.k[j] * self.e[j]).sum();
                (k, -offset)
            }
            Contact::Back => (total, total * backlash),
            Contact::Free => (total, 0.0),
        }
    }

    /// The law at mesh deflection `delta` (the full model's δ): back flanks below −b, free
    /// flight up to the smallest gap, then one level per gap closed.
    pub(super) fn law_at_deflection(&self, delta: f64, backlash: f64) -> Law {
        if delta < -backlash {
            return Law::BACK;
        }
        let mut level = 0;
        while level < self.n && delta > self.e[level] {
            level += 1;
        }
        Law(i8::try_from(level).unwrap_or(i8::MAX))
    }

    /// The deflection at which the law steps from `lower` to the level above it.
    pub(super) fn deflection_threshold(&self, lower: Law, backlash: f64) -> f64 {
        if lower < Law::FREE {
            -backlash
        } else {
            self.e
                .get(lower.pairs())
                .copied()
                .filter(|_| lower.pairs() < self.n)
                .unwrap_or(f64::INFINITY)
        }
    }

    /// The x at which the (m + 1)-th pair (by gap) takes up load, with m pairs loaded:
    /// δ = e₍ₘ₊₁₎ there, and x = δ + ρ (F_el(δ) − k̄ δ) (infinite where there is none).
    fn threshold(&self, m: usize, rho: f64, kbar: f64) -> f64 {
        if m >= self.n {
            return f64::INFINITY;
        }
        let em = self.e[m];
        let f_el: f64 = (0..m).map(|j| self.k[j] * (em - self.e[j])).sum();
        em + rho * (f_el - kbar * em)
    }
}

/// One period of the nonlinear mesh of a reduced model on one grid.
#[derive(Debug, Clone)]
pub struct NonlinearPeriod<'r> {
    red: &'r ReducedModel,
    grid: PeriodGrid,
    backlash: f64,
    /// Whether the lookup carries tip relief: the per-pair law (docs/nonlinear.md).
    relieved: bool,
    contact: Vec<Stepper<'r>>,
    free: Vec<Stepper<'r>>,
    k: Vec<Vec<f64>>,
    f_free: Vec<f64>,
    kappa_free: f64,
    x_back: f64,
    bt_f: Vec<f64>,
    fe: f64,
    fb: f64,
}

/// Sub-steps an event search may try.
const EVENT_ITERATIONS: usize = 60;
/// Events one step may hold before the rest of it is taken as it is (grazing).
const EVENTS_PER_STEP: usize = 4;

impl<'r> NonlinearPeriod<'r> {
    /// The period of `red` on `grid` with total normal backlash `backlash` (m). Where the
    /// model's stiffness lookup carries tip relief ([`crate::sim::tvms::Tvms::lookup_with_relief`]),
    /// the drive flanks follow the per-pair law.
    pub fn new(red: &'r ReducedModel, grid: &PeriodGrid, backlash: f64) -> Result<Self, SimError> {
        if !(backlash.is_finite() && backlash >= 0.0) {
            return Err(SimError::OutOfRange {
                field: "backlash (m)",
                value: backlash,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let basis = red.basis();
        let rho = red.residual_compliance;
        let kbar = red.mean_stiffness;
        let kappa_free = -kbar / (1.0 - kbar * rho);
        let f_free: Vec<f64> = basis
            .f()
            .iter()
            .zip(red.velocity_row())
            .map(|(f, v)| kappa_free * f - red.mesh_damping * v)
            .collect();
        let mut contact = Vec::with_capacity(grid.pieces.len());
        let mut free = Vec::with_capacity(grid.pieces.len());
        let mut k = Vec::with_capacity(grid.pieces.len());
        for (p, piece) in grid.pieces.iter().enumerate() {
            contact.push(Stepper::new(basis, piece.dt)?);
            free.push(Stepper::with_output(basis, piece.dt, &f_free)?);
            k.push(
                (0..=piece.steps)
                    .map(|i| grid.stiffness(red.lookup(), p, i))
                    .collect(),
            );
        }
        Ok(Self {
            red,
            grid: grid.clone(),
            backlash,
            relieved: red.lookup().relief().is_some(),
            contact,
            free,
            k,
            x_back: -backlash * (1.0 - kbar * rho),
            bt_f: basis.apply_bt(basis.f()),
            fe: dot(basis.f(), basis.e()),
            fb: dot(basis.f(), basis.b()),
            f_free,
            kappa_free,
        })
    }

    /// The grid.
    pub fn grid(&self) -> &PeriodGrid {
        &self.grid
    }

    /// The reduced model.
    pub fn model(&self) -> &'r ReducedModel {
        self.red
    }

    /// The law without relief at x = fᵀy + d.
    #[inline]
    fn plain_law(&self, x: f64) -> Law {
        // Without backlash the back flanks touch where the drive flanks let go, with the same
        // stiffness and damping: F = k δ + c δ̇ on both sides, the linear mesh.
        if x > 0.0 || self.backlash == 0.0 {
            Law::DRIVE
        } else if x < self.x_back {
            Law::BACK
        } else {
            Law::FREE
        }
    }

    /// The pairs at fractional node `s` of piece `p`, sorted by gap.
    fn pairs(&self, p: usize, s: f64) -> Pairs {
        Pairs::at(self.red.lookup(), &self.grid, p, s)
    }

    /// The law at x = fᵀy + d at fractional node `s` of piece `p`.
    #[inline]
    fn law_at(&self, x: f64, p: usize, s: f64) -> Law {
        if !self.relieved {
            return self.plain_law(x);
        }
        if x < self.x_back {
            return Law::BACK;
        }
        let pairs = self.pairs(p, s);
        let (rho, kbar) = (self.red.residual_compliance, self.red.mean_stiffness);
        let mut level = 0;
        while level < pairs.n && x > pairs.threshold(level, rho, kbar) {
            level += 1;
        }
        Law(i8::try_from(level).unwrap_or(i8::MAX))
    }

    /// The x at which the law steps from `lower` to the level above it, at fractional node
    /// `s` of piece `p`.
    #[inline]
    fn threshold_at(&self, lower: Law, p: usize, s: f64) -> f64 {
        if lower < Law::FREE {
            return self.x_back;
        }
        if !self.relieved {
            return 0.0;
        }
        let pairs = self.pairs(p, s);
        pairs.threshold(
            lower.pairs(),
            self.red.residual_compliance,
            self.red.mean_stiffness,
        )
    }

    /// The rate of [`Self::threshold_at`] in time, 1/s × m (0 without relief or for the back
    /// flanks' constant threshold).
    fn threshold_rate(&self, lower: Law, p: usize, s: f64) -> f64 {
        if !self.relieved || lower < Law::FREE {
            return 0.0;
        }
        let piece = &self.grid.pieces[p];
        let h = 1e-4;
        let (s0, s1) = ((s - h).max(0.0), (s + h).min(piece.steps as f64));
        if s1 <= s0 {
            return 0.0;
        }
        (self.threshold_at(lower, p, s1) - self.threshold_at(lower, p, s0)) / ((s1 - s0) * piece.dt)
    }

    /// Whether the per-pair law of tip relief is in force.
    pub fn relieved(&self) -> bool {
        self.relieved
    }

    /// The flanks in contact of block state `z` at the start of the period.
    pub fn law_of(&self, z: &[f64]) -> Contact {
        self.law_at(self.red.modal_deflection(z) + self.red.basis().d(), 0, 0.0)
            .contact()
    }

    /// The stiffness and force offset (K, P) of `law` without relief at stiffness `k`.
    #[inline]
    fn plain_mesh(&self, law: Law, k: f64) -> (f64, f64) {
        match law.contact() {
            Contact::Back => (k, k * self.backlash),
            _ => (k, 0.0),
        }
    }

    /// The stiffness and force offset (K, P) of `law` at fractional node `s` of piece `p`.
    fn mesh_at(&self, law: Law, p: usize, s: f64) -> (f64, f64) {
        if !self.relieved {
            let k = self.grid.stiffness_at(self.red.lookup(), p, s);
            return self.plain_mesh(law, k);
        }
        self.pairs(p, s).mesh(law, self.backlash)
    }

    /// (K, P) at node `i` of piece `p` under `law`.
    #[inline]
    fn mesh_at_node(&self, law: Law, p: usize, i: usize) -> (f64, f64) {
        if self.relieved {
            self.mesh_at(law, p, i as f64)
        } else {
            self.plain_mesh(law, self.k[p][i])
        }
    }

    /// The mesh's values at a point of a period.
    #[inline]
    pub fn values(&self, pt: &Point<'_>) -> MeshValues {
        self.values_of(pt.law, pt.z, pt.fy, (pt.k, pt.preload))
    }

    /// The mesh's values at block state `z` (fᵀy = `fy`) under `law` with stiffness and force
    /// offset `(k, offset)`.
    #[inline]
    fn values_of(&self, law: Law, z: &[f64], fy: f64, (k, offset): (f64, f64)) -> MeshValues {
        let red = self.red;
        let x = fy + red.basis().d();
        let vel = || red.mesh_damping * dot(red.velocity_row(), z);
        match law.contact() {
            Contact::Free => MeshValues {
                delta: x / (1.0 - red.mean_stiffness * red.residual_compliance),
                force: 0.0,
                sigma: self.kappa_free * x - vel(),
            },
            contact => {
                let kt = k - red.mean_stiffness;
                let den = 1.0 + kt * red.residual_compliance;
                let (delta, elastic) = if contact == Contact::Back {
                    let delta = (x - red.residual_compliance * k * self.backlash) / den;
                    (delta, k * (delta + self.backlash))
                } else {
                    let delta = (x - red.residual_compliance * offset) / den;
                    (delta, k * delta + offset)
                };
                MeshValues {
                    delta,
                    force: elastic + vel(),
                    sigma: red.kappa_of(k) * x + offset / den,
                }
            }
        }
    }

    /// κ and g of `law` with stiffness and force offset `(k, offset)` (σ = κ r(z) + g, r the
    /// law's read-out), forced.
    #[inline]
    fn coefficients(&self, law: Law, (k, offset): (f64, f64)) -> (f64, f64) {
        let red = self.red;
        let d = red.basis().d();
        match law.contact() {
            Contact::Free => (1.0, self.kappa_free * d),
            _ => {
                let kappa = red.kappa_of(k);
                let den = 1.0 + (k - red.mean_stiffness) * red.residual_compliance;
                (kappa, kappa * d + offset / den)
            }
        }
    }

    /// The read-out of `law` at `z`.
    #[inline]
    fn readout(&self, law: Law, z: &[f64], fy: f64) -> f64 {
        match law.contact() {
            Contact::Free => dot(&self.f_free, z),
            _ => fy,
        }
    }

    /// The stepper and the coefficients (κ, g at both ends) of the sub-step of step `i` of
    /// piece `p` from fraction `a` to `b` under `law`: the piece's own stepper for a whole step,
    /// one made for the fraction otherwise.
    #[allow(clippy::type_complexity)]
    fn prepare(
        &self,
        p: usize,
        i: usize,
        (a, b): (f64, f64),
        law: Law,
    ) -> Result<(Cow<'_, Stepper<'r>>, [f64; 2], [f64; 2]), FloquetError> {
        let full = a == 0.0 && b == 1.0;
        let (m0, m1) = if full {
            (
                self.mesh_at_node(law, p, i),
                self.mesh_at_node(law, p, i + 1),
            )
        } else {
            (
                self.mesh_at(law, p, i as f64 + a),
                self.mesh_at(law, p, i as f64 + b),
            )
        };
        let free = law.contact() == Contact::Free;
        let stepper = if full {
            Cow::Borrowed(if free {
                &self.free[p]
            } else {
                &self.contact[p]
            })
        } else {
            let dt = (b - a) * self.grid.pieces[p].dt;
            Cow::Owned(if free {
                Stepper::with_output(self.red.basis(), dt, &self.f_free)?
            } else {
                Stepper::new(self.red.basis(), dt)?
            })
        };
        let (kap0, g0) = self.coefficients(law, m0);
        let (kap1, g1) = self.coefficients(law, m1);
        Ok((stepper, [kap0, kap1], [g0, g1]))
    }

    /// A sub-step of step `i` of piece `p` from fraction `a` to `b` under `law`: `z` forced,
    /// and each column of `tangent` homogeneous. Returns fᵀy at the end.
    #[allow(clippy::too_many_arguments)]
    fn substep(
        &self,
        p: usize,
        i: usize,
        span: (f64, f64),
        law: Law,
        z: &mut [f64],
        fy: f64,
        tangent: Option<&mut Tangent<'_>>,
    ) -> Result<f64, FloquetError> {
        let (stepper, kappa, g) = self.prepare(p, i, span, law)?;
        let r0 = self.readout(law, z, fy);
        let r1 = stepper.step_affine(z, r0, kappa, g, true)?;
        if let Some(t) = tangent {
            self.step_tangent(&stepper, kappa, law, t)?;
        }
        Ok(match law.contact() {
            Contact::Free => self.red.modal_deflection(z),
            _ => r1,
        })
    }

    /// The columns of `t` through one homogeneous sub-step of `stepper` with κ `kappa`.
    fn step_tangent(
        &self,
        stepper: &Stepper<'_>,
        kappa: [f64; 2],
        law: Law,
        t: &mut Tangent<'_>,
    ) -> Result<(), FloquetError> {
        let n = t.m.nrows();
        let out = if law.contact() == Contact::Free {
            &self.f_free[..]
        } else {
            self.red.basis().f()
        };
        if t.contact != Some(law.contact()) {
            for (r, col) in t.readouts.iter_mut().zip(t.m.as_slice().chunks_exact(n)) {
                *r = dot(out, col);
            }
            t.contact = Some(law.contact());
        }
        for (r, col) in t
            .readouts
            .iter_mut()
            .zip(t.m.as_mut_slice().chunks_exact_mut(n))
        {
            *r = stepper.step_affine(col, *r, kappa, [0.0, 0.0], false)?;
        }
        Ok(())
    }

    /// The saltation matrix of an event at `z` (fᵀy = `fy`) from `from` (stiffness and
    /// offset `before`) to `to` (`after`) on a threshold moving at `moving` (m/s), applied to
    /// `tangent`: S = I + ê Δσ f̂ᵀ / (ẋ⁻ − Ẋ).
    #[allow(clippy::too_many_arguments)]
    fn saltation(
        &self,
        (from, before): (Law, (f64, f64)),
        (to, after): (Law, (f64, f64)),
        z: &[f64],
        fy: f64,
        moving: f64,
        tangent: &mut Tangent<'_>,
    ) {
        tangent.contact = None;
        let tangent = &mut *tangent.m;
        let before = self.values_of(from, z, fy, before).sigma;
        let after = self.values_of(to, z, fy, after).sigma;
        let rate = dot(&self.bt_f, z) + self.fe * before + self.fb - moving;
        let scale =
            (dot(&self.bt_f, z).abs() + self.fb.abs() + moving.abs()).max(f64::MIN_POSITIVE);
        if rate.abs() <= 1e-12 * scale {
            // Grazing: the event's time does not depend smoothly on the state.
            return;
        }
        let jump = (after - before) / rate;
        let n = tangent.nrows();
        let f = self.red.basis().f();
        let e = self.red.basis().e();
        for col in tangent.as_mut_slice().chunks_exact_mut(n) {
            let s = jump * dot(f, col);
            for (c, ei) in col.iter_mut().zip(e) {
                *c += s * ei;
            }
        }
    }

    /// The point of block state `z` at time `t` (`dt` since the last, `starts` where a step
    /// starts there) under `law` with stiffness and force offset `(k, preload)`.
    fn point<'z>(
        &self,
        (t, dt, starts): (f64, f64, bool),
        law: Law,
        z: &'z [f64],
        fy: f64,
        (k, preload): (f64, f64),
    ) -> Point<'z> {
        Point {
            t,
            dt,
            starts,
            contact: law.contact(),
            law,
            z,
            fy,
            k,
            preload,
        }
    }

    /// Runs one period from block state `z` (forced) starting under the law of `z`, carrying
    /// `tangent` (the columns of DP, start with the identity) when given, and calling `visit`
    /// at every node and event. Returns what the period did.
    pub fn run(
        &self,
        z: &mut [f64],
        tangent: Option<&mut DMatrix<f64>>,
        mut visit: impl FnMut(&Point<'_>),
    ) -> Result<PeriodEvents, SimError> {
        let mut tangent = tangent.map(|m| Tangent {
            readouts: vec![0.0; m.ncols()],
            m,
            contact: None,
        });
        let d = self.red.basis().d();
        let mut fy = self.red.modal_deflection(z);
        let mut law = self.law_at(fy + d, 0, 0.0);
        let mut ev = PeriodEvents::default();
        let mut trial = vec![0.0; z.len()];
        // (Bᵀf)ᵀz where the last whole step's dip check left it (each step's start is the
        // step before's end: one dot product a step, not two).
        let mut bz: Option<f64> = None;
        for (p, piece) in self.grid.pieces.iter().enumerate() {
            if self.relieved {
                // The pairs change at a piece's start (one enters or leaves contact): the
                // law is that of the state with the new pairs (counted as an event where it
                // changes).
                let new = self.law_at(fy + d, p, 0.0);
                if p > 0 && new.contact() != law.contact() {
                    ev.events += 1;
                }
                law = new;
            }
            visit(&self.point(
                (piece.start, 0.0, true),
                law,
                z,
                fy,
                self.mesh_at_node(law, p, 0),
            ));
            for i in 0..piece.steps {
                let mut a = 0.0;
                let mut events_here = 0;
                let at = |frac: f64| i as f64 + frac;
                loop {
                    trial.copy_from_slice(z);
                    let fy_end = self.substep(p, i, (a, 1.0), law, &mut trial, fy, None)?;
                    let mut x_end = fy_end + d;
                    let mut end = 1.0;
                    let mut beyond = self.law_at(x_end, p, at(1.0));
                    let mut bz_end = None;
                    if beyond == law && events_here < EVENTS_PER_STEP {
                        // Both ends under one law: a dip across a threshold and back inside
                        // the step shows in the cubic through x and ẋ at the two ends.
                        let (dip, bz1) =
                            self.dip(p, i, law, (z, fy, bz), (&trial, fy_end), a, piece.dt);
                        bz_end = Some(bz1);
                        if let Some(tau) = dip {
                            let mut probe = z.to_vec();
                            let fy_m = self.substep(p, i, (a, tau), law, &mut probe, fy, None)?;
                            let there = self.law_at(fy_m + d, p, at(tau));
                            if there != law {
                                x_end = fy_m + d;
                                end = tau;
                                beyond = there;
                            }
                        }
                    }
                    // The threshold between the law and the next level towards where it
                    // ended, and that level.
                    let (lower, next) = if beyond > law {
                        (law, law.up())
                    } else {
                        (law.down(), law.down())
                    };
                    // A usable bracket: x on the law's side at the start, beyond the threshold
                    // at the end. Without one (a bounce back right after an event, or the
                    // events per step used up) the rest of the step is taken whole. (Looked
                    // at only where the law changed: with relief each threshold costs the
                    // pairs' stiffness and gaps.)
                    let bracket = || {
                        let c0 = self.threshold_at(lower, p, at(a));
                        let c1 = self.threshold_at(lower, p, at(end));
                        (fy + d - c0) * (x_end - c1) < 0.0
                    };
                    if beyond == law || events_here == EVENTS_PER_STEP || !bracket() {
                        // No event in the rest of the step: the trial is the step (the
                        // tangent follows it).
                        z.copy_from_slice(&trial);
                        fy = fy_end;
                        bz = bz_end;
                        if let Some(t) = tangent.as_mut() {
                            let (stepper, kappa, _) = self.prepare(p, i, (a, 1.0), law)?;
                            self.step_tangent(&stepper, kappa, law, t)?;
                        }
                        let after = self.law_at(fy + d, p, at(1.0));
                        self.account(law, (1.0 - a) * piece.dt, &mut ev);
                        let t = piece.start + (i + 1) as f64 * piece.dt;
                        visit(&self.point(
                            (t, (1.0 - a) * piece.dt, false),
                            law,
                            z,
                            fy,
                            self.mesh_at_node(law, p, i + 1),
                        ));
                        // The law of where it ended (a step taken whole across a threshold).
                        law = after;
                        break;
                    }
                    let tau = self.locate(p, i, (a, end), law, z, fy, lower, x_end)?;
                    // Pairs of equal gap share a threshold: the crossing passes all of them.
                    let next = self.beyond(lower, next, p, at(tau));
                    if tau <= a + 1e-9 {
                        // The crossing is at the start (a bounce): switch without a sub-step.
                        law = next;
                        events_here += 1;
                        continue;
                    }
                    fy = self.substep(p, i, (a, tau), law, z, fy, tangent.as_mut())?;
                    bz = None;
                    self.account(law, (tau - a) * piece.dt, &mut ev);
                    let (m_before, m_after) = (
                        self.mesh_at(law, p, at(tau)),
                        self.mesh_at(next, p, at(tau)),
                    );
                    let t = piece.start + at(tau) * piece.dt;
                    visit(&self.point((t, (tau - a) * piece.dt, false), law, z, fy, m_before));
                    if let Some(tg) = tangent.as_mut() {
                        let moving = self.threshold_rate(lower, p, at(tau));
                        self.saltation((law, m_before), (next, m_after), z, fy, moving, tg);
                    }
                    if next.contact() == Contact::Back {
                        ev.back_impacts += 1;
                    }
                    if law.contact() == Contact::Drive && next.contact() == Contact::Drive {
                        ev.pair_events += 1;
                    } else {
                        ev.events += 1;
                    }
                    events_here += 1;
                    law = next;
                    visit(&self.point((t, 0.0, true), law, z, fy, m_after));
                    a = tau;
                }
            }
        }
        if self.relieved {
            // Into the next period a pair enters contact: contact lost or regained there is
            // this period's event too (a pair joining with its gap closed is the stiffness
            // jump of the grid, not an event).
            let wrap = self.law_at(fy + d, 0, 0.0);
            if wrap.contact() != law.contact() {
                ev.events += 1;
            }
        }
        if z.iter().any(|x| !x.is_finite()) {
            return Err(SimError::NonFinite {
                t: self.grid.period,
                dof: None,
            });
        }
        Ok(ev)
    }

    /// The law just past the threshold above `lower` crossed into `next` at fractional node
    /// `s` of piece `p`: where further thresholds lie at the same x (pairs of equal gap; every
    /// pair without relief; the back flanks' and a gapless pair's without backlash), the level
    /// beyond all of them.
    fn beyond(&self, lower: Law, next: Law, p: usize, s: f64) -> Law {
        if !self.relieved {
            return next;
        }
        let c = self.threshold_at(lower, p, s);
        let same = |x: f64| (x - c).abs() <= 1e-12 * c.abs() + 1e-18;
        let mut next = next;
        if next > lower {
            while same(self.threshold_at(next, p, s)) {
                next = next.up();
            }
        } else {
            // Down to the back flanks too: without backlash their threshold is the drive
            // flanks' where a pair has no gap.
            while next > Law::BACK && same(self.threshold_at(next.down(), p, s)) {
                next = next.down();
            }
        }
        next
    }

    fn account(&self, law: Law, dt: f64, ev: &mut PeriodEvents) {
        match law.contact() {
            Contact::Free => ev.free_time += dt,
            Contact::Back => ev.back_time += dt,
            Contact::Drive => {}
        }
    }

    /// The fraction τ ∈ (a, 1) of step `i` of piece `p` where x meets the threshold above
    /// `lower`, starting from `z` (fᵀy = `fy`) under `law`; x ends at `x_end` at τ = `end`.
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &self,
        p: usize,
        i: usize,
        (a, end): (f64, f64),
        law: Law,
        z: &[f64],
        fy: f64,
        lower: Law,
        x_end: f64,
    ) -> Result<f64, SimError> {
        let d = self.red.basis().d();
        let c = |tau: f64| self.threshold_at(lower, p, i as f64 + tau);
        let (c_a, c_end) = (c(a), c(end));
        let (mut lo, mut hi) = (a, end);
        let (mut f_lo, mut f_hi) = (fy + d - c_a, x_end - c_end);
        let scale = (fy + d).abs() + x_end.abs() + c_a.abs();
        let mut trial = vec![0.0; z.len()];
        let mut side = 0i8;
        for _ in 0..EVENT_ITERATIONS {
            let tau = if f_hi != f_lo {
                (lo - f_lo * (hi - lo) / (f_hi - f_lo)).clamp(lo, hi)
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo <= 1e-13 {
                return Ok(tau);
            }
            trial.copy_from_slice(z);
            let to = tau.max(a + 1e-15);
            let f = self.substep(p, i, (a, to), law, &mut trial, fy, None)? + d - c(to);
            if f.abs() <= 1e-14 * scale {
                return Ok(tau);
            }
            if f.signum() == f_lo.signum() {
                lo = tau;
                f_lo = f;
                if side == -1 {
                    f_hi *= 0.5;
                }
                side = -1;
            } else {
                hi = tau;
                f_hi = f;
                if side == 1 {
                    f_lo *= 0.5;
                }
                side = 1;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// ẋ at block state `z` under `law` (fᵀy = `fy`, stiffness and offset `mesh`), with
    /// `bz` = (Bᵀf)ᵀz, the part that does not depend on the law.
    fn rate(&self, law: Law, (z, bz): (&[f64], f64), fy: f64, mesh: (f64, f64)) -> f64 {
        let sigma = self.values_of(law, z, fy, mesh).sigma;
        bz + self.fe * sigma + self.fb
    }

    /// Where a sub-step of step `i` of piece `p` from fraction `a` to 1 (start `z0`, end `z1`,
    /// of step size `dt`) that ends under its starting `law` may have crossed one of the law's
    /// thresholds and come back: the fraction of the extreme of the cubic Hermite interpolant
    /// of x (its values and rates at both ends) when that extreme lies beyond the threshold.
    /// The caller checks the state there. `bz0` is (Bᵀf)ᵀz0 where the caller has it (the
    /// previous step's end); returned beside the fraction is (Bᵀf)ᵀz1, for the next step.
    #[allow(clippy::too_many_arguments)]
    fn dip(
        &self,
        p: usize,
        i: usize,
        law: Law,
        (z0, fy0, bz0): (&[f64], f64, Option<f64>),
        (z1, fy1): (&[f64], f64),
        a: f64,
        dt: f64,
    ) -> (Option<f64>, f64) {
        let d = self.red.basis().d();
        let (x0, x1) = (fy0 + d, fy1 + d);
        let (m0, m1) = if self.relieved {
            (
                self.mesh_at(law, p, i as f64 + a),
                self.mesh_at(law, p, i as f64 + 1.0),
            )
        } else {
            let k = self
                .k
                .first()
                .and_then(|k| k.first())
                .copied()
                .unwrap_or(0.0);
            // The stiffness's change inside one step hardly moves ẋ; the mean one serves.
            let k = if k > 0.0 { k } else { self.red.mean_stiffness };
            (self.plain_mesh(law, k), self.plain_mesh(law, k))
        };
        let h = (1.0 - a) * dt;
        let bz0 = bz0.unwrap_or_else(|| dot(&self.bt_f, z0));
        let bz1 = dot(&self.bt_f, z1);
        let (v0, v1) = (
            self.rate(law, (z0, bz0), fy0, m0) * h,
            self.rate(law, (z1, bz1), fy1, m1) * h,
        );
        // Hermite cubic x(s), s ∈ [0, 1]: x' = 0 at the roots of a quadratic.
        let qa = 6.0 * x0 + 3.0 * v0 - 6.0 * x1 + 3.0 * v1;
        let qb = -6.0 * x0 - 4.0 * v0 + 6.0 * x1 - 2.0 * v1;
        let qc = v0;
        // Its roots (NaN where there is none: the filter below drops them), on the stack: this
        // runs every step.
        let mut roots = [f64::NAN; 2];
        if qa.abs() < 1e-300 {
            if qb != 0.0 {
                roots[0] = -qc / qb;
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let r = disc.sqrt();
                roots = [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)];
            }
        }
        let cubic = |s: f64| hermite(s, [x0, v0], [x1, v1]);
        let found = roots
            .into_iter()
            .filter(|s| *s > 0.0 && *s < 1.0)
            .find(|&s| self.law_at(cubic(s), p, i as f64 + a + s * (1.0 - a)) != law)
            .map(|s| a + s * (1.0 - a));
        (found, bz1)
    }

    /// One forced period from `z` without the tangent; returns the end state.
    pub fn map(&self, z: &[f64]) -> Result<Vec<f64>, SimError> {
        let mut y = z.to_vec();
        self.run(&mut y, None, |_| {})?;
        Ok(y)
    }
}

/// The cubic Hermite interpolant at `s` ∈ [0, 1] of a value with (value, rate × step) `start`
/// at 0 and `end` at 1: where a contact event lies inside a step.
pub(crate) fn hermite(s: f64, [x0, v0]: [f64; 2], [x1, v1]: [f64; 2]) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * x0
        + (s3 - 2.0 * s2 + s) * v0
        + (-2.0 * s3 + 3.0 * s2) * x1
        + (s3 - s2) * v1
}

/// A periodic orbit of the nonlinear mesh.
#[derive(Debug, Clone)]
pub struct Orbit {
    /// Block state at the start of the period.
    pub z0: Vec<f64>,
    /// DP at the orbit: its eigenvalues are the Floquet multipliers.
    pub monodromy: DMatrix<f64>,
    /// The LU factors of I − `monodromy` where Newton's last step had them (it kept the
    /// Jacobian of a period without events), for the chord iteration on the measuring grid.
    pub factors: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    /// Newton iterations used.
    pub iterations: usize,
    /// What one period of it does.
    pub events: PeriodEvents,
}

/// Newton's iterations allowed for an orbit.
pub const NEWTON_ITERATIONS: usize = 40;
/// Relative residual at which an orbit counts as periodic.
pub const NEWTON_TOLERANCE: f64 = 1e-10;
/// Newton gives up when its residual fell by less than 10 over this many iterations.
pub const STAGNATION: usize = 8;

/// The periodic orbit of `period` by Newton's method from `start`.
///
/// The Jacobian DP (the tangent run: O(N n²) per period, against O(N n) for the map) is
/// recomputed only where it must be: at the first iteration, where the number of events
/// changed, or where the last step contracted the residual by less than 10 (a chord
/// iteration otherwise: DP depends on the state only through the events' positions, so a
/// Jacobian from a nearby iterate serves). Without events the map is affine and one Newton step
/// lands on the orbit. The returned monodromy is at the orbit (recomputed there unless the last
/// one was taken at a state within 1e-8 of it, or the map is affine with the same laws).
pub fn orbit(period: &NonlinearPeriod<'_>, start: &[f64]) -> Result<Orbit, SimError> {
    let n = start.len();
    let eval = |z: &DVector<f64>| -> Result<(f64, DVector<f64>, PeriodEvents), SimError> {
        let mut y = z.as_slice().to_vec();
        let events = period.run(&mut y, None, |_| {})?;
        let y = DVector::from_vec(y);
        let scale = z.norm().max(y.norm()).max(f64::MIN_POSITIVE);
        let r = &y - z;
        let res = r.norm() / scale;
        if !res.is_finite() {
            return Err(SimError::NonFinite {
                t: period.grid().period,
                dof: None,
            });
        }
        Ok((res, r, events))
    };
    let tangent_at = |z: &DVector<f64>| -> Result<(DMatrix<f64>, PeriodEvents), SimError> {
        let mut t = DMatrix::<f64>::identity(n, n);
        let mut y = z.as_slice().to_vec();
        let events = period.run(&mut y, Some(&mut t), |_| {})?;
        Ok((t, events))
    };
    struct Jac {
        monodromy: DMatrix<f64>,
        lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
        events: PeriodEvents,
        z: DVector<f64>,
    }
    let mut z = DVector::from_column_slice(start);
    let (mut res, mut r, mut events) = eval(&z)?;
    let mut jac: Option<Jac> = None;
    let mut last = f64::INFINITY;
    let mut history = Vec::with_capacity(NEWTON_ITERATIONS);
    for it in 1..=NEWTON_ITERATIONS {
        if res <= NEWTON_TOLERANCE {
            let reuse = jac.take().filter(|j| {
                let near = (&j.z - &z).norm() <= 1e-8 * z.norm().max(f64::MIN_POSITIVE);
                // With relief the laws inside the period are more than the flanks at its
                // start: only a nearby Jacobian serves.
                near || (!period.relieved()
                    && j.events.all() == 0
                    && events.all() == 0
                    && period.law_of(j.z.as_slice()) == period.law_of(z.as_slice()))
            });
            let (monodromy, factors) = match reuse {
                Some(j) => (j.monodromy, Some(j.lu)),
                None => (tangent_at(&z)?.0, None),
            };
            return Ok(Orbit {
                z0: z.as_slice().to_vec(),
                monodromy,
                factors,
                iterations: it - 1,
                events,
            });
        }
        // Stagnation: Newton near an orbit gains orders of magnitude in a few iterations;
        // less than a factor 10 over the last `STAGNATION` ones means there is none near.
        history.push(res);
        if it > STAGNATION && res > 0.1 * history[it - 1 - STAGNATION] {
            return Err(SimError::NoOrbit {
                iterations: it,
                residual: res,
            });
        }
        let stale = match &jac {
            None => true,
            Some(j) => j.events.all() != events.all() || res > 0.1 * last,
        };
        if stale {
            let (t, ev) = tangent_at(&z)?;
            let lu = (DMatrix::<f64>::identity(n, n) - &t).lu();
            jac = Some(Jac {
                monodromy: t,
                lu,
                events: ev,
                z: z.clone(),
            });
        }
        let Some(j) = &jac else {
            unreachable!("set above")
        };
        let dz = j.lu.solve(&r).ok_or(FloquetError::Resonant)?;
        // Backtracking: halve the step while the residual grows.
        let mut lambda = 1.0;
        let mut next = &z + &dz;
        let mut found = eval(&next)?;
        for _ in 0..8 {
            if found.0 < res || found.0 <= NEWTON_TOLERANCE {
                break;
            }
            lambda *= 0.5;
            next = &z + &dz * lambda;
            found = eval(&next)?;
        }
        last = res;
        z = next;
        (res, r, events) = found;
    }
    // The last update may have landed on the orbit.
    if res <= NEWTON_TOLERANCE {
        return Ok(Orbit {
            monodromy: tangent_at(&z)?.0,
            factors: None,
            z0: z.as_slice().to_vec(),
            iterations: NEWTON_ITERATIONS,
            events,
        });
    }
    Err(SimError::NoOrbit {
        iterations: NEWTON_ITERATIONS,
        residual: res,
    })
}

/// The orbit on the finer grid `fine` from the orbit `coarse` of a coarser one, by the chord
/// iteration z ← z + (I − DP_c)⁻¹ (P_f(z) − z). Returns z₀ on the fine grid.
pub fn refine(
    fine: &NonlinearPeriod<'_>,
    coarse: &Orbit,
    tol: f64,
    max_iter: usize,
) -> Result<Vec<f64>, SimError> {
    refine_from(fine, coarse, None, tol, max_iter)
}

/// [`refine`] started from the coarse orbit moved by `offset` (the difference between the fine
/// and the coarse orbit at a neighbouring speed, which changes slowly with the speed).
fn refine_from(
    fine: &NonlinearPeriod<'_>,
    coarse: &Orbit,
    offset: Option<&[f64]>,
    tol: f64,
    max_iter: usize,
) -> Result<Vec<f64>, SimError> {
    let n = coarse.z0.len();
    let own;
    let lu = match &coarse.factors {
        Some(f) => f,
        None => {
            own = (DMatrix::<f64>::identity(n, n) - &coarse.monodromy).lu();
            &own
        }
    };
    let mut z = DVector::from_column_slice(&coarse.z0);
    if let Some(o) = offset.filter(|o| o.len() == n) {
        z += DVector::from_column_slice(o);
    }
    let mut residual = f64::INFINITY;
    for _ in 0..max_iter {
        let y = DVector::from_vec(fine.map(z.as_slice())?);
        let r = &y - &z;
        let scale = z.norm().max(y.norm()).max(f64::MIN_POSITIVE);
        residual = r.norm() / scale;
        if !residual.is_finite() {
            break;
        }
        if residual <= tol {
            return Ok(y.as_slice().to_vec());
        }
        z += lu.solve(&r).ok_or(FloquetError::Resonant)?;
    }
    Err(SimError::NoOrbit {
        iterations: max_iter,
        residual,
    })
}

/// A nonlinear periodic steady state: the measured state, its recorded period, and the orbit's
/// start on the Floquet grid (the start for a neighbouring speed).
#[derive(Debug, Clone)]
pub struct NonlinearSteady {
    /// The steady state (its `contact` filled).
    pub state: SteadyState,
    /// The recorded period, when asked for.
    pub history: Option<History>,
    /// The orbit's block state at the start of the period on the Floquet grid.
    pub z0: Vec<f64>,
    /// The orbit on the measuring grid less `z0` (at the period's start): where the chord
    /// iteration on the measuring grid may start at a neighbouring speed, from its `z0`.
    pub fine_offset: Vec<f64>,
}

/// The periodic steady state of the nonlinear mesh of `red` at `speed_rpm` with the grids of
/// `settings` (Newton on the Floquet grid, then the chord iteration on the `refinement` times
/// finer one), started from `start` (an orbit's block state on the Floquet grid, e.g. the
/// neighbouring speed's) or, without one, from the linear mesh's periodic solution.
pub fn nonlinear_steady_state(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
    start: Option<&[f64]>,
    record: bool,
) -> Result<NonlinearSteady, SimError> {
    nonlinear_steady_state_from(red, modes, speed_rpm, settings, (start, None), record)
}

/// [`nonlinear_steady_state`] from `(start, fine_offset)`: with `fine_offset` (from a
/// neighbouring speed's [`NonlinearSteady::fine_offset`] on the same reduced model) the chord
/// iteration on the measuring grid starts from the coarse orbit moved by it, nearer the fine
/// orbit than the coarse orbit itself (the grid's error changes slowly with the speed); where
/// it fails from there, it starts again from the coarse orbit.
pub fn nonlinear_steady_state_from(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
    (start, fine_offset): (Option<&[f64]>, Option<&[f64]>),
    record: bool,
) -> Result<NonlinearSteady, SimError> {
    check_speed(speed_rpm)?;
    let grid = default_grid(red, modes, speed_rpm, settings);
    let coarse = NonlinearPeriod::new(red, &grid, red.backlash)?;
    let linear;
    let start = match start {
        Some(s) if s.len() == red.len() => s,
        _ => {
            linear = red.period_map(&grid)?.periodic_start()?.0;
            &linear
        }
    };
    let orbit = orbit(&coarse, start)?;
    let fine_grid = grid.refined(settings.refinement);
    let fine = NonlinearPeriod::new(red, &fine_grid, red.backlash)?;
    let mut z = if settings.refinement <= 1 {
        orbit.z0.clone()
    } else {
        match refine_from(&fine, &orbit, fine_offset, FINE_TOLERANCE, FINE_ITERATIONS) {
            Ok(z) => z,
            // The offset is a guess from other speeds: failing from it, start from the coarse
            // orbit itself.
            Err(_) if fine_offset.is_some() => {
                refine_from(&fine, &orbit, None, FINE_TOLERANCE, FINE_ITERATIONS)?
            }
            Err(e) => return Err(e),
        }
    };
    let fine_offset = z.iter().zip(&orbit.z0).map(|(f, c)| f - c).collect();
    let mu = multipliers(&orbit.monodromy)?;
    let margin = margin(
        red,
        modes,
        &orbit.monodromy,
        &mu,
        (grid.period, 1.0 / grid.period),
        settings.name_floquet_modes,
    )?;
    let (state, history) = measure(&fine, &mut z, speed_rpm, margin, orbit.iterations, record)?;
    Ok(NonlinearSteady {
        state,
        history,
        z0: orbit.z0,
        fine_offset,
    })
}

/// One period of `period` from `z` measured as the steady state at `speed_rpm` (stability
/// `margin`, found in `newton_iterations`), and recorded where `record`.
pub(crate) fn measure(
    period: &NonlinearPeriod<'_>,
    z: &mut [f64],
    speed_rpm: f64,
    margin: super::response::FloquetMargin,
    newton_iterations: usize,
    record: bool,
) -> Result<(SteadyState, Option<History>), SimError> {
    let red = period.model();
    let mut w = Window::new(red.channels());
    let mut h = record.then(|| History::new(red.channels()));
    let mut a = vec![0.0; red.channels()];
    let mut bad = None;
    let events = period.run(z, None, |pt| {
        let v = period.values(pt);
        red.accelerations_sigma(pt.z, v.sigma, &mut a);
        if !(v.force.is_finite() && a.iter().all(|x| x.is_finite())) {
            bad.get_or_insert(pt.t);
        }
        let sample = Sample {
            force: v.force,
            separated: pt.contact != Contact::Drive,
            channels: &a,
        };
        if pt.starts {
            w.start(&sample);
        } else {
            w.step(pt.dt, &sample);
        }
        if let Some(h) = h.as_mut() {
            h.push(pt.t, v.delta, pt.k, v.force, &a);
        }
    })?;
    if let Some(t) = bad {
        return Err(SimError::NonFinite { t, dof: None });
    }
    let grid = period.grid();
    let contact = ContactSummary {
        free_fraction: events.free_time / grid.period,
        back_fraction: events.back_time / grid.period,
        back_impacts: events.back_impacts,
        events: events.events,
        pair_events: events.pair_events,
        newton_iterations,
    };
    Ok((orbit_state(speed_rpm, grid, &w, margin, Some(contact)), h))
}

/// Relative residual of the orbit on the measuring grid (as for the linear mesh).
const FINE_TOLERANCE: f64 = 1e-8;
/// Chord iterations allowed on the measuring grid.
const FINE_ITERATIONS: usize = 40;

/// What a long run found where no stable periodic orbit is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "periods")]
pub enum Periodicity {
    /// The Poincaré samples repeat every n mesh periods (n = 1: period-1, n = 2: a period
    /// doubling, …).
    Period(usize),
    /// Still settling at the end of the run: the samples n periods apart approach each other
    /// (their distance over the last quarter is below a fifth of that over the first quarter)
    /// but do not repeat yet: a period-n response with a slowly decaying transient.
    Settling(usize),
    /// Growing at the end of the run: the period-1 samples move apart (their distance over the
    /// last quarter is above five times that over the first): an instability still developing.
    Growing,
    /// No repetition up to [`MAX_PERIODICITY`] periods, but the Poincaré samples' spectrum is
    /// a few lines ([`poincare_lines`]): quasi-periodic, the motion on a torus (or a period
    /// longer than the longest looked for).
    Torus,
    /// No repetition up to [`MAX_PERIODICITY`] periods and a broadband spectrum of the
    /// Poincaré samples: chaotic, or a transient not yet over.
    NotPeriodic,
}

/// The longest period a long run looks for, mesh periods.
pub const MAX_PERIODICITY: usize = 16;

/// Spectral lines a quasi-periodic Poincaré sequence is allowed ([`poincare_lines`]).
pub const TORUS_LINES: usize = 8;
/// Share of the sequence's power that may lie away from those lines for a torus.
pub const TORUS_RESIDUAL: f64 = 1e-3;

/// The line spectrum of a Poincaré sequence `y` (one sample per mesh period; its mean
/// removed, a Hann window applied), [`Lines`]: the share of its power outside ±2 bins of its
/// `lines` largest peaks, and its strongest line away from half the mesh frequency.
///
/// A quasi-periodic sequence, x_k = g(kρ mod 1) with g smooth, has a pure point spectrum: lines
/// at the multiples of ρ folded into 0 to 0.5, their power falling fast with the order. The
/// window keeps all but at most about 5e-4 of a line's power within its main lobe (±2 bins; less
/// for a line on a bin), so a few lines hold all but a few 1e-4 of the power. A chaotic sequence
/// has a continuous spectrum, and a share of its power spreads over every bin. A period longer
/// than the sequence's resolution shows and a slowly decaying oscillation are line spectra too.
/// `None` for fewer than 16 samples or a constant sequence.
pub fn poincare_lines(y: &[f64], lines: usize) -> Option<Lines> {
    let n = y.len();
    if n < 16 {
        return None;
    }
    let mean = y.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let hann = 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / n as f64).cos();
            (v - mean) * hann
        })
        .collect();
    // The power of each bin 0..=n/2 (a plain DFT: a few hundred samples).
    let bins = n / 2 + 1;
    let power: Vec<f64> = (0..bins)
        .map(|j| {
            let (re, im) = w.iter().enumerate().fold((0.0, 0.0), |(re, im), (k, v)| {
                let a = std::f64::consts::TAU * ((j * k) % n) as f64 / n as f64;
                (re + v * a.cos(), im - v * a.sin())
            });
            // The one-sided spectrum: a bin strictly between 0 and n/2 holds its ± pair.
            let pair = if j == 0 || 2 * j == n { 1.0 } else { 2.0 };
            pair * (re * re + im * im)
        })
        .collect();
    let total: f64 = power.iter().sum();
    if !(total.is_finite() && total > 0.0) {
        return None;
    }
    let mut order: Vec<usize> = (0..bins).collect();
    order.sort_by(|a, b| power[*b].total_cmp(&power[*a]));
    let mut near = vec![false; bins];
    let mut taken = 0;
    for &j in &order {
        if taken == lines {
            break;
        }
        if near[j] {
            continue;
        }
        taken += 1;
        near[j.saturating_sub(2)..=(j + 2).min(bins - 1)].fill(true);
    }
    let rest: f64 = (0..bins).filter(|&j| !near[j]).map(|j| power[j]).sum();
    // The line at half the mesh frequency (the last bins) is a period-2 part; the torus's own
    // line is the strongest other one.
    let half = bins - 1;
    let half_share = power[half.saturating_sub(2)..].iter().sum::<f64>() / total;
    let j = order
        .iter()
        .copied()
        .find(|&j| j > 0 && j + 2 < half)
        .unwrap_or(order[0]);
    let offset = if j > 0 && j + 1 < bins {
        let l = |i: usize| power[i].max(f64::MIN_POSITIVE).ln();
        let (a, b, c) = (l(j - 1), l(j), l(j + 1));
        let d = a - 2.0 * b + c;
        if d < 0.0 {
            (0.5 * (a - c) / d).clamp(-0.5, 0.5)
        } else {
            0.0
        }
    } else {
        0.0
    };
    Some(Lines {
        residual: rest / total,
        line: (j as f64 + offset) / n as f64,
        half_share,
    })
}

/// What [`poincare_lines`] finds in a Poincaré sequence.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Lines {
    /// The share of the power away from its largest lines (±2 bins each).
    pub residual: f64,
    /// The strongest line other than at 0 and half the mesh frequency, cycles per mesh period
    /// (0 to 0.5; by the parabola through the log power of the three bins around it): a
    /// torus's second frequency f₂ seen once a period, f₂ = (m ± this) × the mesh frequency
    /// for some whole m.
    pub line: f64,
    /// The share of the power at half the mesh frequency (the last three bins): above one
    /// half, the torus lies about a period-2 orbit.
    pub half_share: f64,
}

/// The response of a long run of the nonlinear mesh, measured after its transient.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LongRun {
    /// What the Poincaré samples (one per mesh period) show.
    pub periodicity: Periodicity,
    /// Mesh periods integrated in all.
    pub periods: usize,
    /// Mesh periods measured (the second half).
    pub measured_periods: usize,
    /// DMF RMS over the measured periods, N.
    pub dmf_rms: f64,
    /// Its statistical error: the standard error of the RMS of ten blocks, N.
    pub dmf_rms_error: f64,
    /// DMF max − min over the measured periods, N.
    pub dmf_pp: f64,
    /// Share of the measured time in free flight.
    pub free_fraction: f64,
    /// Share on the back flanks.
    pub back_fraction: f64,
    /// For a [`Periodicity::Torus`]: the lines of the Poincaré samples of the mesh deflection.
    pub torus: Option<Lines>,
}

/// Mesh periods of a long run (half transient, half measured).
pub const LONG_RUN_PERIODS: usize = 800;
/// The long run's grid: the Floquet grid refined this many times.
pub const LONG_RUN_REFINEMENT: usize = 4;

/// A long run of the nonlinear mesh of `red` at `speed_rpm` from block state `start` (on any
/// grid: the state at the start of a period), `periods` mesh periods on the Floquet grid refined
/// [`LONG_RUN_REFINEMENT`] times; one Poincaré sample (the state at the start of each period)
/// per period classifies the response, the second half is measured.
pub fn long_run(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
    start: &[f64],
    periods: usize,
) -> Result<LongRun, SimError> {
    check_speed(speed_rpm)?;
    let grid = default_grid(red, modes, speed_rpm, settings).refined(LONG_RUN_REFINEMENT);
    let p = NonlinearPeriod::new(red, &grid, red.backlash)?;
    let periods = periods.max(40);
    let skip = periods / 2;
    let mut z = start.to_vec();
    let mut samples: Vec<Vec<f64>> = Vec::new();
    let mut per_period: Vec<(f64, f64, f64)> = Vec::new(); // (time, ∫F, ∫F²)
    let (mut fmin, mut fmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut free, mut back) = (0.0, 0.0);
    for k in 0..periods {
        let measure = k >= skip;
        if measure {
            samples.push(z.clone());
        }
        let (mut t, mut s1, mut s2, mut last) = (0.0, 0.0, 0.0, 0.0);
        let ev = p.run(&mut z, None, |pt| {
            if !measure {
                return;
            }
            let f = p.values(pt).force;
            fmin = fmin.min(f);
            fmax = fmax.max(f);
            if !pt.starts {
                t += pt.dt;
                s1 += 0.5 * pt.dt * (last + f);
                s2 += 0.5 * pt.dt * (last * last + f * f);
            }
            last = f;
        })?;
        if measure {
            per_period.push((t, s1, s2));
            free += ev.free_time;
            back += ev.back_time;
        }
    }
    let scale = samples
        .iter()
        .flat_map(|s| s.iter())
        .fold(0.0_f64, |a, x| a.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    // Distance of the Poincaré samples n periods apart, relative to the state's scale.
    let gaps = |n: usize| -> Vec<f64> {
        samples
            .windows(n + 1)
            .map(|w| {
                w[0].iter()
                    .zip(&w[n])
                    .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()))
                    / scale
            })
            .collect()
    };
    let max_n = MAX_PERIODICITY.min(samples.len() / 3);
    let mut periodicity = Periodicity::NotPeriodic;
    for n in 1..=max_n {
        let g = gaps(n);
        if g.iter().all(|&x| x <= 1e-6) {
            periodicity = Periodicity::Period(n);
            break;
        }
        let q = (g.len() / 4).max(1);
        let first = g[..q].iter().sum::<f64>() / q as f64;
        let last = g[g.len() - q..].iter().sum::<f64>() / q as f64;
        if last < 0.2 * first && periodicity == Periodicity::NotPeriodic {
            periodicity = Periodicity::Settling(n);
        }
        if n == 1 && last > 5.0 * first {
            periodicity = Periodicity::Growing;
            break;
        }
    }
    // Not periodic: the spectrum of the mesh deflection's samples tells a torus from chaos.
    let mut torus = None;
    if periodicity == Periodicity::NotPeriodic {
        let f = red.basis().f();
        let y: Vec<f64> = samples
            .iter()
            .map(|z| z.iter().zip(f).map(|(a, b)| a * b).sum())
            .collect();
        if let Some(l) = poincare_lines(&y, TORUS_LINES) {
            if l.residual <= TORUS_RESIDUAL {
                periodicity = Periodicity::Torus;
                torus = Some(l);
            }
        }
    }
    // RMS about the measured mean, and the standard error of ten block RMS values.
    let total = |v: &[(f64, f64, f64)]| {
        v.iter()
            .fold((0.0, 0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2))
    };
    let (t, s1, s2) = total(&per_period);
    let mean = s1 / t;
    let rms = (s2 / t - mean * mean).max(0.0).sqrt();
    let blocks: Vec<f64> = per_period
        .chunks((per_period.len() / 10).max(1))
        .map(|c| {
            let (t, a, b) = total(c);
            (b / t - 2.0 * mean * a / t + mean * mean).max(0.0).sqrt()
        })
        .collect();
    let nb = blocks.len() as f64;
    let bm = blocks.iter().sum::<f64>() / nb;
    let var = blocks.iter().map(|b| (b - bm).powi(2)).sum::<f64>() / (nb - 1.0).max(1.0);
    Ok(LongRun {
        periodicity,
        periods,
        measured_periods: per_period.len(),
        dmf_rms: rms,
        dmf_rms_error: (var / nb).sqrt(),
        dmf_pp: fmax - fmin,
        free_fraction: free / t,
        back_fraction: back / t,
        torus,
    })
}
