//! Newmark-β time integration of M ü + (C₀ + c_m v vᵀ) u̇ + (K₀ + k(Ωt) v vᵀ) u = f, with one
//! factorization per piece of the time grid ([`super::grid`]: a node at every stiffness jump).
//!
//! With a₀ = 1/(βΔt²), a₁ = γ/(βΔt), a₂ = 1/(βΔt), a₃ = 1/(2β) − 1, a₄ = γ/β − 1,
//! a₅ = Δt (γ/(2β) − 1), each step solves
//!
//! (A + κ v vᵀ) u₊ = f + M (a₀ u + a₂ u̇ + a₃ ü) + C (a₁ u + a₄ u̇ + a₅ ü),
//! A = K₀ + a₀ M + a₁ C₀ (constant within a piece, factored once by sparse Cholesky),
//! κ = k(Ω t₊) + a₁ c_m,
//!
//! by Sherman–Morrison: x = A⁻¹ r, w = A⁻¹ v (once), u₊ = x − w κ (vᵀ x) / (1 + κ vᵀ w); then
//! ü₊ = a₀ (u₊ − u) − a₂ u̇ − a₃ ü and u̇₊ = u̇ + Δt ((1 − γ) ü + γ ü₊). γ = 1/2, β = 1/4 is the
//! unconditionally stable average-acceleration rule (no numerical damping; its period error is
//! ω̄Δt = 2 atan(ωΔt/2)).

use std::collections::BTreeMap;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};

use super::grid::PeriodGrid;
use super::model::{spmv_add, LinearSystem};
use super::nonlinear::{Contact, Law, Pairs};
use super::spec::ContactLaw;
use crate::sim::tvms::MeshStiffnessLookup;

/// Newmark parameters γ and β.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NewmarkParams {
    /// γ.
    pub gamma: f64,
    /// β.
    pub beta: f64,
}

impl NewmarkParams {
    /// Average acceleration (trapezoidal): γ = 1/2, β = 1/4.
    pub const AVERAGE_ACCELERATION: Self = Self {
        gamma: 0.5,
        beta: 0.25,
    };
    /// Linear acceleration: γ = 1/2, β = 1/6 (conditionally stable).
    pub const LINEAR_ACCELERATION: Self = Self {
        gamma: 0.5,
        beta: 1.0 / 6.0,
    };
}

impl Default for NewmarkParams {
    fn default() -> Self {
        Self::AVERAGE_ACCELERATION
    }
}

/// The state of the system: time, displacement, velocity, acceleration (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time, s.
    pub t: f64,
    /// Displacements u.
    pub u: Vec<f64>,
    /// Velocities u̇.
    pub v: Vec<f64>,
    /// Accelerations ü.
    pub a: Vec<f64>,
    /// Steps taken: t is computed from it on the grid (a running sum of Δt drifts by
    /// rounding, which moves samples across a stiffness jump).
    pub steps: u64,
    /// The mesh stiffness the acceleration belongs to, N/m (at a jump node, the side the last
    /// step ended on until the next step moves it across).
    pub stiffness: f64,
    /// With tip relief, the force offset P of the loaded pairs (F = K δ + P + c_m δ̇,
    /// P = −Σ k_j e_j) the acceleration belongs to, N; 0 otherwise.
    pub preload: f64,
    /// With tip relief, the per-pair law the acceleration belongs to (and the next step
    /// starts under).
    pub level: Law,
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The state became non-finite (an unstable step or a bad model).
    #[error(
        "the state became non-finite at t = {t:.6e} s{}",
        dof.map_or(String::new(), |d| format!(" (DOF {d})"))
    )]
    NonFinite {
        /// Time, s.
        t: f64,
        /// First non-finite DOF, where the state is the full model's.
        dof: Option<usize>,
    },
    /// A matrix that must be positive definite is not.
    #[error("{what} is not positive definite: {detail}")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// The factorization's own account.
        detail: String,
    },
    /// A bad integration setting.
    #[error("{field} = {value} is outside the allowed range [{min}, {max}]")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// Value.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// The modes of the mean-stiffness system.
    #[error(transparent)]
    Modes(#[from] super::modes::ModesError),
    /// The periodic (shooting) solver or the Floquet analysis failed.
    #[error("periodic steady state: {0}")]
    Floquet(#[from] crate::sim::floquet::FloquetError),
    /// A model built for a varied value (the stability chart's damping ratios).
    #[error("the gearbox with mesh damping ratio {zeta}: {source}")]
    Model {
        /// The mesh damping ratio tried.
        zeta: f64,
        /// Why the model failed.
        source: super::model::ModelError,
    },
    /// A method that needs the periodic solver was asked of a design that cannot have it.
    #[error(
        "this needs the periodic solver, which takes the linear contact law and Newmark's \
         average-acceleration rule (γ = ½, β = ¼)"
    )]
    NeedsPeriodic,
    /// A sweep was cancelled before this point ran.
    #[error("cancelled")]
    Cancelled,
    /// Newton's method found no periodic orbit of the nonlinear mesh.
    #[error(
        "no periodic orbit of the nonlinear mesh found in {iterations} Newton iterations \
         (relative residual {residual:.1e}): the response may not be periodic here"
    )]
    NoOrbit {
        /// Iterations made.
        iterations: usize,
        /// The last relative residual.
        residual: f64,
    },
}

/// A sparse symmetric positive definite matrix, factored once, solved many times without
/// allocating.
pub struct SparseCholesky {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    mem: MemBuffer,
    n: usize,
}

impl SparseCholesky {
    /// Factors `a` (both triangles stored; the lower one is read).
    pub fn new(a: &SparseColMat<usize, f64>, what: &'static str) -> Result<Self, SimError> {
        let err = |e: String| SimError::NotPositiveDefinite { what, detail: e };
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| err(format!("{e:?}")))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let mut mem = MemBuffer::new(req);
        symbolic
            .factorize_numeric_llt::<f64>(
                &mut values,
                a.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| err(format!("{e:?}")))?;
        Ok(Self {
            symbolic,
            values,
            mem,
            n: a.nrows(),
        })
    }

    /// Solves A x = b in place (`b` becomes x).
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        let llt = LltRef::<'_, usize, f64>::new(&self.symbolic, &self.values);
        let rhs = MatMut::from_column_major_slice_mut(b, self.n, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.mem));
    }
}

impl std::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("n", &self.n)
            .field("factor_len", &self.values.len())
            .finish_non_exhaustive()
    }
}

/// Σ sᵢ Aᵢ for sparse matrices of one size.
pub fn sparse_sum(terms: &[(f64, &SparseColMat<usize, f64>)]) -> SparseColMat<usize, f64> {
    let n = terms.first().map_or(0, |t| t.1.nrows());
    let mut acc: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    for (s, a) in terms {
        let r = a.as_ref();
        let (cp, ri, vals) = (r.col_ptr(), r.row_idx(), r.val());
        for j in 0..a.ncols() {
            for k in cp[j]..cp[j + 1] {
                *acc.entry((j, ri[k])).or_insert(0.0) += s * vals[k];
            }
        }
    }
    let triplets: Vec<_> = acc
        .into_iter()
        .map(|((j, i), v)| Triplet::new(i, j, v))
        .collect();
    match SparseColMat::try_new_from_triplets(n, n, &triplets) {
        Ok(m) => m,
        Err(e) => unreachable!("indices come from valid matrices: {e:?}"),
    }
}

/// What one step produced at its end time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// Mesh deflection δ, m.
    pub delta: f64,
    /// Mesh stiffness k(Ωt), N/m.
    pub stiffness: f64,
    /// Mesh force F_m = k δ + c_m δ̇ (0 while separated with the nonlinear law), N.
    pub force: f64,
    /// Whether the teeth are separated (F_m < 0 linear, δ < 0 nonlinear).
    pub separated: bool,
}

/// The constant part of a step of one piece of the grid: its coefficients, the factored
/// A = K₀ + a₀M + a₁C₀ and w = A⁻¹v.
#[derive(Debug)]
struct PieceSolver {
    dt: f64,
    c: [f64; 6],
    a_chol: SparseCholesky,
    w: Vec<f64>,
    vtw: f64,
}

impl PieceSolver {
    /// The constant part of steps of `dt` (s) of `sys` with `params`.
    fn new(sys: &LinearSystem<'_>, dt: f64, params: NewmarkParams) -> Result<Self, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::OutOfRange {
                field: "time step",
                value: dt,
                min: f64::MIN_POSITIVE,
                max: f64::INFINITY,
            });
        }
        let (g, b) = (params.gamma, params.beta);
        let c = [
            1.0 / (b * dt * dt),
            g / (b * dt),
            1.0 / (b * dt),
            1.0 / (2.0 * b) - 1.0,
            g / b - 1.0,
            dt * (g / (2.0 * b) - 1.0),
        ];
        let a = sparse_sum(&[(1.0, sys.stiffness), (c[0], sys.mass), (c[1], sys.damping)]);
        let mut a_chol = SparseCholesky::new(&a, "the effective stiffness K₀ + a₀M + a₁C₀")?;
        let mut w = sys.mesh.dense_v(sys.force.len());
        a_chol.solve_in_place(&mut w);
        let vtw = sys.mesh.deflection(&w);
        Ok(Self {
            dt,
            c,
            a_chol,
            w,
            vtw,
        })
    }
}

/// The integrator and its workspace for one model and speed, on a [`PeriodGrid`] (a node at
/// every stiffness jump; one factorization per piece).
///
/// At a jump node the displacement and velocity are continuous but the acceleration is not:
/// M ü jumps by −(k⁺ − k⁻) δ v. The step that starts there uses ü⁺ = ü⁻ − M⁻¹v (k⁺ − k⁻) δ,
/// so each step is the trapezoidal rule for a smooth k and the scheme stays second order.
#[derive(Debug)]
pub struct Newmark<'m> {
    sys: LinearSystem<'m>,
    grid: PeriodGrid,
    params: NewmarkParams,
    pieces: Vec<PieceSolver>,
    /// M⁻¹ v, for the acceleration jump at a stiffness jump.
    minv_v: Vec<f64>,
    rhs: Vec<f64>,
    tmp_m: Vec<f64>,
    tmp_c: Vec<f64>,
    u_new: Vec<f64>,
    /// The contact state the next step starts in.
    law: Contact,
    /// With tip relief on the nonlinear mesh, its level (the pairs loaded): the per-pair law.
    level: Option<Law>,
    /// Where a step was split at a contact event: the state at its start, to redo it.
    saved: State,
}

impl<'m> Newmark<'m> {
    /// Prepares the integration of `sys` on `grid` (the speed is the grid's).
    pub fn new(
        sys: LinearSystem<'m>,
        grid: PeriodGrid,
        params: NewmarkParams,
    ) -> Result<Self, SimError> {
        if !(params.gamma >= 0.5 && params.gamma <= 1.0) {
            return Err(SimError::OutOfRange {
                field: "newmark_gamma",
                value: params.gamma,
                min: 0.5,
                max: 1.0,
            });
        }
        if !(params.beta > 0.0 && params.beta <= 0.5) {
            return Err(SimError::OutOfRange {
                field: "newmark_beta",
                value: params.beta,
                min: 0.0,
                max: 0.5,
            });
        }
        let n = sys.force.len();
        let pieces = grid
            .pieces
            .iter()
            .map(|piece| PieceSolver::new(&sys, piece.dt, params))
            .collect::<Result<Vec<_>, _>>()?;
        let mut minv_v = sys.mesh.dense_v(n);
        SparseCholesky::new(sys.mass, "the mass matrix")?.solve_in_place(&mut minv_v);
        Ok(Self {
            sys,
            grid,
            params,
            pieces,
            minv_v,
            rhs: vec![0.0; n],
            tmp_m: vec![0.0; n],
            tmp_c: vec![0.0; n],
            u_new: vec![0.0; n],
            law: Contact::Drive,
            level: (sys.contact == ContactLaw::Nonlinear && sys.mesh.stiffness.relief().is_some())
                .then_some(Law::DRIVE),
            saved: State {
                t: 0.0,
                u: vec![0.0; n],
                v: vec![0.0; n],
                a: vec![0.0; n],
                steps: 0,
                stiffness: 0.0,
                preload: 0.0,
                level: Law::DRIVE,
            },
        })
    }

    /// The contact state the next step starts in (always drive-side contact for the linear
    /// law).
    pub fn contact(&self) -> Contact {
        self.law
    }

    /// The time grid.
    pub fn grid(&self) -> &PeriodGrid {
        &self.grid
    }

    /// The mesh stiffness lookup in use.
    pub fn lookup(&self) -> &MeshStiffnessLookup {
        &self.sys.mesh.stiffness
    }

    /// (period, piece, step within the piece) of the step that starts at state `s`.
    #[inline]
    fn position(&self, s: &State) -> (u64, usize, usize) {
        let n = self.grid.steps() as u64;
        let (p, i) = self.grid.locate((s.steps % n) as usize);
        (s.steps / n, p, i)
    }

    /// The size of the step that starts at state `s`, s.
    pub fn next_dt(&self, s: &State) -> f64 {
        let (_, p, _) = self.position(s);
        self.pieces[p].dt
    }

    /// True when the step that starts at `s` is the first of a piece (the node is a jump).
    pub fn at_piece_start(&self, s: &State) -> bool {
        self.position(s).2 == 0
    }

    /// The state at t = 0 from displacements `u0` at rest: ü₀ = M⁻¹ (f − K(0⁺) u₀).
    pub fn initial_state(&self, u0: Vec<f64>) -> Result<State, SimError> {
        let n = u0.len();
        self.state_at_start(u0, vec![0.0; n])
    }

    /// The state at t = 0 from displacements `u0` and velocities `v0`, with the consistent
    /// acceleration ü₀ = M⁻¹ (f − C v₀ − K(0⁺) u₀).
    pub fn state_at_start(&self, u0: Vec<f64>, v0: Vec<f64>) -> Result<State, SimError> {
        let sys = self.sys;
        let mut k0 = self.grid.stiffness(&sys.mesh.stiffness, 0, 0);
        let mut preload = 0.0;
        let mut r = sys.force.to_vec();
        spmv_add(sys.stiffness, &u0, -1.0, &mut r);
        spmv_add(sys.damping, &v0, -1.0, &mut r);
        let delta = sys.mesh.deflection(&u0);
        let ddelta = sys.mesh.deflection(&v0);
        let mut f0 = k0 * delta + sys.mesh.damping * ddelta;
        let mut level = Law::DRIVE;
        if self.level.is_some() {
            // The per-pair law of the state (the first step starts under it).
            let pairs = self.pairs(0, 0.0);
            level = pairs.law_at_deflection(delta, sys.mesh.backlash);
            (k0, preload) = pairs.mesh(level, sys.mesh.backlash);
            f0 = self.relieved_force(level, (k0, preload), delta, ddelta);
        }
        for (&i, vi) in sys.mesh.dofs.iter().zip(&sys.mesh.v) {
            r[i] -= f0 * vi;
        }
        SparseCholesky::new(sys.mass, "the mass matrix")?.solve_in_place(&mut r);
        Ok(State {
            t: 0.0,
            u: u0,
            v: v0,
            a: r,
            steps: 0,
            stiffness: k0,
            preload,
            level,
        })
    }

    /// The pairs at fractional node `s` of piece `p`, sorted by gap (tip relief).
    fn pairs(&self, p: usize, s: f64) -> Pairs {
        Pairs::at(&self.sys.mesh.stiffness, &self.grid, p, s)
    }

    /// The per-pair law's mesh force under `law` with stiffness and offset `(k, offset)`.
    #[inline]
    fn relieved_force(&self, law: Law, (k, offset): (f64, f64), delta: f64, rate: f64) -> f64 {
        let c = self.sys.mesh.damping;
        match law.contact() {
            Contact::Drive => k * delta + offset + c * rate,
            Contact::Back => k * (delta + self.sys.mesh.backlash) + c * rate,
            Contact::Free => 0.0,
        }
    }

    /// Mesh force and deflection of a state (at the stiffness its acceleration belongs to).
    pub fn mesh_output(&self, s: &State) -> StepOutput {
        let mesh = self.sys.mesh;
        let delta = mesh.deflection(&s.u);
        let k = s.stiffness;
        let force = match self.level {
            Some(_) => self.relieved_force(s.level, (k, s.preload), delta, mesh.deflection(&s.v)),
            None => self.force_of(self.law, k, delta, mesh.deflection(&s.v)),
        };
        StepOutput {
            delta,
            stiffness: k,
            force,
            separated: if self.sys.contact == ContactLaw::Nonlinear {
                self.law != Contact::Drive
            } else {
                force < 0.0
            },
        }
    }

    /// Makes `s` the start of its next step: at a stiffness jump, moves its acceleration to the
    /// other side of the jump (ü⁺ = ü⁻ − M⁻¹v (k⁺ − k⁻) δ). Returns the output there, seen by
    /// the next step (the limit after a jump). [`Newmark::step`] does this itself; call it to
    /// observe the sample after a jump.
    pub fn node_output(&mut self, s: &mut State) -> StepOutput {
        let (_, p, i) = self.position(s);
        if self.level.is_some() {
            // The pairs change at a piece's start: the law of the state with the new pairs,
            // and ü moved by the force's change.
            let level = s.level;
            if i == 0 {
                let mesh = self.sys.mesh;
                let (delta, rate) = (mesh.deflection(&s.u), mesh.deflection(&s.v));
                let pairs = self.pairs(p, 0.0);
                let law = pairs.law_at_deflection(delta, mesh.backlash);
                let m = pairs.mesh(law, mesh.backlash);
                let jump = self.relieved_force(law, m, delta, rate)
                    - self.relieved_force(level, (s.stiffness, s.preload), delta, rate);
                for (a, mv) in s.a.iter_mut().zip(&self.minv_v) {
                    *a -= mv * jump;
                }
                (s.stiffness, s.preload) = m;
                s.level = law;
                self.level = Some(law);
                self.law = law.contact();
            }
            return self.mesh_output(s);
        }
        let k0 = self.grid.stiffness(&self.sys.mesh.stiffness, p, i);
        if k0 != s.stiffness {
            if self.law != Contact::Free {
                let delta = self.sys.mesh.deflection(&s.u);
                let offset = if self.law == Contact::Back {
                    self.sys.mesh.backlash
                } else {
                    0.0
                };
                let jump = (k0 - s.stiffness) * (delta + offset);
                for (a, m) in s.a.iter_mut().zip(&self.minv_v) {
                    *a -= m * jump;
                }
            }
            s.stiffness = k0;
        }
        self.mesh_output(s)
    }

    /// Advances `s` by one step.
    pub fn step(&mut self, s: &mut State) -> Result<StepOutput, SimError> {
        self.step_forced(s, None)
    }

    /// Advances `s` by one step with `extra_force` (the value at the step's end time) added to
    /// the constant load. With the nonlinear law a contact event inside the step (δ crossing 0
    /// or −b) is located on the cubic through δ and δ̇ at the step's two ends and the step is
    /// split there (docs/nonlinear.md): each part integrates one law, and the scheme stays
    /// second order.
    pub fn step_forced(
        &mut self,
        s: &mut State,
        extra_force: Option<&[f64]>,
    ) -> Result<StepOutput, SimError> {
        let (period, p, i) = self.position(s);
        if i == 0 {
            self.node_output(s);
        }
        if self.level.is_some() {
            return self.step_relieved(s, extra_force);
        }
        let nonlinear = self.sys.contact == ContactLaw::Nonlinear;
        if !nonlinear {
            self.law = Contact::Drive;
        }
        let law = self.law;
        if nonlinear {
            self.saved.clone_from(s);
        }
        let t1 = self.grid.time(period, p, i + 1);
        let k1 = self.grid.stiffness(&self.sys.mesh.stiffness, p, i + 1);
        let mut out = self.advance(
            s,
            Part::Whole(p),
            self.plain_mesh(law, k1),
            law,
            extra_force,
        )?;
        if nonlinear {
            let b = self.sys.mesh.backlash;
            let side = |d: f64| {
                // No backlash: the back flanks take over where the drive flanks let go, with
                // the same law (docs/nonlinear.md).
                if d > 0.0 || b == 0.0 {
                    Contact::Drive
                } else if d < -b {
                    Contact::Back
                } else {
                    Contact::Free
                }
            };
            let h = self.pieces[p].dt;
            let mesh = self.sys.mesh;
            let (d0, v0) = (
                mesh.deflection(&self.saved.u),
                mesh.deflection(&self.saved.v),
            );
            let (d1, v1) = (out.delta, mesh.deflection(&s.v));
            let event = event_in_step(law, [d0, v0 * h], [d1, v1 * h], b, side)
                // A crossing within 1e-6 of a step's end is taken there (a sub-step that short
                // would amplify round-off in ü by 1/τ²).
                .filter(|&(tau, _)| tau > 1e-6 && tau < 1.0 - 1e-6);
            if let Some((tau, next)) = event {
                // Redo the step in two parts: up to the event under the old law, then on.
                std::mem::swap(s, &mut self.saved);
                let lookup = &self.sys.mesh.stiffness;
                let k_e = self.grid.stiffness_at(lookup, p, i as f64 + tau);
                let mut first = PieceSolver::new(&self.sys, tau * h, self.params)?;
                self.advance(
                    s,
                    Part::Own(&mut first),
                    self.plain_mesh(law, k_e),
                    law,
                    extra_force,
                )?;
                // The force jumps at the event (the mesh damping force switches): so does ü.
                let (d_e, v_e) = (mesh.deflection(&s.u), mesh.deflection(&s.v));
                let jump = self.force_of(next, k_e, d_e, v_e) - self.force_of(law, k_e, d_e, v_e);
                for (a, m) in s.a.iter_mut().zip(&self.minv_v) {
                    *a -= m * jump;
                }
                s.stiffness = k_e;
                self.law = next;
                let mut second = PieceSolver::new(&self.sys, (1.0 - tau) * h, self.params)?;
                out = self.advance(
                    s,
                    Part::Own(&mut second),
                    self.plain_mesh(next, k1),
                    next,
                    extra_force,
                )?;
            }
            // Where the step (or its second part) ended across a threshold without a split
            // (a second event, or one at the step's very end), the law is set by where it
            // ended and ü jumps by the force's change, as at an event.
            let ended = side(out.delta);
            if ended != self.law {
                let rate = mesh.deflection(&s.v);
                let jump = self.force_of(ended, k1, out.delta, rate)
                    - self.force_of(self.law, k1, out.delta, rate);
                for (a, m) in s.a.iter_mut().zip(&self.minv_v) {
                    *a -= m * jump;
                }
                self.law = ended;
            }
            out.force = self.force_of(self.law, k1, out.delta, mesh.deflection(&s.v));
            out.separated = self.law != Contact::Drive;
        }
        s.t = t1;
        s.steps += 1;
        s.stiffness = k1;
        self.finite(s, out, t1)
    }

    /// (k, offset) of the plain law `law` at stiffness `k`: the offset k b on the back flanks.
    #[inline]
    fn plain_mesh(&self, law: Contact, k: f64) -> (f64, f64) {
        match law {
            Contact::Back => (k, k * self.sys.mesh.backlash),
            _ => (k, 0.0),
        }
    }

    /// A step of the per-pair law (tip relief on the nonlinear mesh): as
    /// [`Newmark::step_forced`], with the thresholds of δ at each pair's gap e_j(t) (moving
    /// through the step) besides 0 and −b, and the force K δ + P of the loaded pairs.
    fn step_relieved(
        &mut self,
        s: &mut State,
        extra_force: Option<&[f64]>,
    ) -> Result<StepOutput, SimError> {
        let (period, p, i) = self.position(s);
        let law = s.level;
        let b = self.sys.mesh.backlash;
        self.saved.clone_from(s);
        let t1 = self.grid.time(period, p, i + 1);
        let end = (i + 1) as f64;
        let m1 = self.pairs(p, end).mesh(law, b);
        let mut out = self.advance(s, Part::Whole(p), m1, law.contact(), extra_force)?;
        let h = self.pieces[p].dt;
        let mesh = self.sys.mesh;
        let (d0, v0) = (
            mesh.deflection(&self.saved.u),
            mesh.deflection(&self.saved.v),
        );
        let (d1, v1) = (out.delta, mesh.deflection(&s.v));
        let cubic = |x: f64| super::nonlinear::hermite(x, [d0, v0 * h], [d1, v1 * h]);
        // The first sample of the cubic under another law (a fine scan catches a dip), then
        // bisection on the threshold it crossed, which moves with the gaps.
        const SCAN: usize = 16;
        let mut event = None;
        let mut lo = 0.0;
        for k in 1..=SCAN {
            let x = k as f64 / SCAN as f64;
            let here = self.pairs(p, i as f64 + x).law_at_deflection(cubic(x), b);
            if here != law {
                let (lower, next) = if here > law {
                    (law, law.up())
                } else {
                    (law.down(), law.down())
                };
                let f =
                    |x: f64| cubic(x) - self.pairs(p, i as f64 + x).deflection_threshold(lower, b);
                let tau = bisect(f, lo, x);
                // Pairs of equal gap share a threshold: the crossing passes all of them.
                let pairs = self.pairs(p, i as f64 + tau);
                let c0 = pairs.deflection_threshold(lower, b);
                let same = |x: f64| (x - c0).abs() <= 1e-12 * c0.abs() + 1e-18;
                // Without backlash the back flanks' threshold is a gapless pair's.
                let mut next = next;
                if next > lower {
                    while same(pairs.deflection_threshold(next, b)) {
                        next = next.up();
                    }
                } else {
                    while next > Law::BACK && same(pairs.deflection_threshold(next.down(), b)) {
                        next = next.down();
                    }
                }
                event = Some((tau, next));
                break;
            }
            lo = x;
        }
        // A crossing within 1e-6 of a step's end is taken there.
        let event = event.filter(|&(tau, _)| tau > 1e-6 && tau < 1.0 - 1e-6);
        let mut current = law;
        if let Some((tau, next)) = event {
            std::mem::swap(s, &mut self.saved);
            let pairs = self.pairs(p, i as f64 + tau);
            let (m_e, m_n) = (pairs.mesh(law, b), pairs.mesh(next, b));
            let mut first = PieceSolver::new(&self.sys, tau * h, self.params)?;
            self.advance(s, Part::Own(&mut first), m_e, law.contact(), extra_force)?;
            let (d_e, v_e) = (mesh.deflection(&s.u), mesh.deflection(&s.v));
            let jump =
                self.relieved_force(next, m_n, d_e, v_e) - self.relieved_force(law, m_e, d_e, v_e);
            for (a, m) in s.a.iter_mut().zip(&self.minv_v) {
                *a -= m * jump;
            }
            current = next;
            let m1 = self.pairs(p, end).mesh(next, b);
            let mut second = PieceSolver::new(&self.sys, (1.0 - tau) * h, self.params)?;
            out = self.advance(s, Part::Own(&mut second), m1, next.contact(), extra_force)?;
        }
        // Where the step ended under another law without a split, the law is set by where it
        // ended and ü jumps by the force's change.
        let pairs = self.pairs(p, end);
        let rate = mesh.deflection(&s.v);
        let ended = pairs.law_at_deflection(out.delta, b);
        let m_end = pairs.mesh(current, b);
        let mut m_fin = m_end;
        if ended != current {
            m_fin = pairs.mesh(ended, b);
            let jump = self.relieved_force(ended, m_fin, out.delta, rate)
                - self.relieved_force(current, m_end, out.delta, rate);
            for (a, m) in s.a.iter_mut().zip(&self.minv_v) {
                *a -= m * jump;
            }
            current = ended;
        }
        self.level = Some(current);
        s.level = current;
        self.law = current.contact();
        out.force = self.relieved_force(current, m_fin, out.delta, rate);
        out.stiffness = m_fin.0;
        out.separated = current.contact() != Contact::Drive;
        s.t = t1;
        s.steps += 1;
        (s.stiffness, s.preload) = m_fin;
        self.finite(s, out, t1)
    }

    /// `out` where the step that ended at `t1` in `s` stayed finite, the error otherwise.
    fn finite(&self, s: &State, out: StepOutput, t1: f64) -> Result<StepOutput, SimError> {
        if !out.force.is_finite() || !s.a[self.sys.mesh.dofs[0]].is_finite() {
            let dof = s.u.iter().position(|x| !x.is_finite()).unwrap_or(0);
            return Err(SimError::NonFinite {
                t: t1,
                dof: Some(dof),
            });
        }
        Ok(out)
    }

    /// The mesh force of `law` at stiffness `k`, deflection `delta`, rate `rate`.
    #[inline]
    fn force_of(&self, law: Contact, k: f64, delta: f64, rate: f64) -> f64 {
        let c = self.sys.mesh.damping;
        match law {
            Contact::Drive => k * delta + c * rate,
            Contact::Back => k * (delta + self.sys.mesh.backlash) + c * rate,
            Contact::Free => 0.0,
        }
    }

    /// One Newmark step (or part of one) of `s` under `law`, ending at stiffness `k1` and
    /// force offset `offset` (F = k₁ δ + offset + c_m δ̇ in contact); leaves `s.t`, `s.steps`
    /// and `s.stiffness` to the caller.
    fn advance(
        &mut self,
        s: &mut State,
        part: Part<'_>,
        (k1, offset): (f64, f64),
        law: Contact,
        extra_force: Option<&[f64]>,
    ) -> Result<StepOutput, SimError> {
        let sys = self.sys;
        let mesh = sys.mesh;
        let n = s.u.len();
        let piece: &mut PieceSolver = match part {
            Part::Whole(p) => &mut self.pieces[p],
            Part::Own(solver) => solver,
        };
        let c = piece.c;
        for i in 0..n {
            self.tmp_m[i] = c[0] * s.u[i] + c[2] * s.v[i] + c[3] * s.a[i];
            self.tmp_c[i] = c[1] * s.u[i] + c[4] * s.v[i] + c[5] * s.a[i];
        }
        self.rhs.copy_from_slice(sys.force);
        if let Some(extra) = extra_force {
            for (r, e) in self.rhs.iter_mut().zip(extra) {
                *r += e;
            }
        }
        spmv_add(sys.mass, &self.tmp_m, 1.0, &mut self.rhs);
        spmv_add(sys.damping, &self.tmp_c, 1.0, &mut self.rhs);
        piece.a_chol.solve_in_place(&mut self.rhs);
        // u₊ = A⁻¹ (r₀ + extra v) − κ w δ₊ with κ and extra of the law: (A + κ v vᵀ) u₊ =
        // r₀ + extra v. Drive and back contact: κ = k₁ + a₁ c_m, extra = c_m vᵀ(history)
        // (less k₁ b on the back flanks); free flight: neither.
        let damp_term = mesh.damping * mesh.deflection(&self.tmp_c);
        let x_v = mesh.deflection(&self.rhs);
        let vtw = piece.vtw;
        let (kappa, extra) = match law {
            Contact::Drive | Contact::Back => (k1 + c[1] * mesh.damping, damp_term - offset),
            Contact::Free => (0.0, 0.0),
        };
        let xv = x_v + extra * vtw;
        let corr = kappa * xv / (1.0 + kappa * vtw);
        let scale = extra - corr;
        let delta = x_v + scale * vtw;
        for i in 0..n {
            self.u_new[i] = self.rhs[i] + scale * piece.w[i];
        }
        let (g, dt) = (self.params.gamma, piece.dt);
        for i in 0..n {
            let a_new = c[0] * (self.u_new[i] - s.u[i]) - c[2] * s.v[i] - c[3] * s.a[i];
            s.v[i] += dt * ((1.0 - g) * s.a[i] + g * a_new);
            s.a[i] = a_new;
        }
        std::mem::swap(&mut s.u, &mut self.u_new);
        let force = self.force_of(law, k1, delta, mesh.deflection(&s.v));
        Ok(StepOutput {
            delta,
            stiffness: k1,
            force,
            separated: force < 0.0,
        })
    }
}

/// Which solver a step (or part of one) uses: a piece's own, or one made for a split step.
enum Part<'a> {
    Whole(usize),
    Own(&'a mut PieceSolver),
}

/// The root of `f` between fractions `lo` and `hi` of a step (where it changes sign) by 60
/// bisections, kept inside the step.
fn bisect(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let (mut a, mut c) = (lo, hi);
    let fa = f(a);
    for _ in 0..60 {
        let m = 0.5 * (a + c);
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            c = m;
        }
    }
    (0.5 * (a + c)).clamp(1e-9, 1.0 - 1e-9)
}

/// Where in a step (fraction τ ∈ (0, 1)) a state under `law` first leaves it, from the cubic
/// Hermite interpolant of δ through its values and scaled rates (δ̇ Δt) at both ends, and the
/// law after the crossing. `None` when the cubic stays under `law`.
fn event_in_step(
    law: Contact,
    [d0, r0]: [f64; 2],
    [d1, r1]: [f64; 2],
    b: f64,
    side: impl Fn(f64) -> Contact,
) -> Option<(f64, Contact)> {
    let cubic = |s: f64| super::nonlinear::hermite(s, [d0, r0], [d1, r1]);
    // The first sample of the cubic off the law (a fine scan catches a dip), then bisection on
    // the threshold it crossed.
    const SCAN: usize = 16;
    let mut lo = 0.0;
    for k in 1..=SCAN {
        let s = k as f64 / SCAN as f64;
        let here = side(cubic(s));
        if here != law {
            let threshold = match (law, here) {
                (Contact::Drive, _) | (Contact::Free, Contact::Drive) => 0.0,
                _ => -b,
            };
            let next = match law {
                Contact::Free => here,
                _ => Contact::Free,
            };
            let f = |x: f64| cubic(x) - threshold;
            return Some((bisect(f, lo, s), next));
        }
        lo = s;
    }
    None
}
