//! Linear systems with one periodic rank-one parameter: fast time stepping, the one-period map
//! (monodromy), the periodic steady state and the Floquet multipliers.
//!
//! The system, in first-order form (y of length n):
//!
//! ```text
//! ẏ = (A₀ + κ(t) e fᵀ) y + b₀ + κ(t) d e
//! ```
//!
//! with A₀, e, f, b₀, d constant and κ(t) periodic. A gear mesh is exactly this: the mesh spring
//! k(t) v vᵀ is rank one, so κ is the fluctuating part of the mesh stiffness, e carries the force
//! into the equations of motion, fᵀy reads the mesh deflection, and d is the part of the
//! deflection the modal coordinates do not carry (see [`crate::sim::gearbox::reduced`]).
//!
//! Time integration is the trapezoidal rule, y₊ = y + Δt/2 (ẏ + ẏ₊), which is Newmark's average
//! acceleration method (γ = ½, β = ¼) written for the first-order form. It is carried out in the
//! real eigenbasis of A₀: A₀ = W B W⁻¹ with B block diagonal (a 2×2 block per complex pair
//! σ ± iω, a 1×1 block per real eigenvalue). In these coordinates the constant part of a step is
//! block diagonal and the parametric part is a rank-one Sherman–Morrison correction, so one step
//! costs O(n) and carrying the n columns of the monodromy matrix costs O(n²) per step.
//!
//! The periodic steady state over N steps of one period: z_N = Φ z₀ + c, so z₀ = (I − Φ)⁻¹ c.
//! The eigenvalues μ of Φ are the Floquet multipliers of the discrete system: it is stable when
//! every |μ| < 1, and parametrically unstable (no steady state, the response grows as |μ|^periods)
//! when the largest exceeds 1.

use nalgebra::{Complex, DMatrix, DVector};

/// A linear system with a rank-one periodic parameter (see the module documentation).
#[derive(Debug, Clone)]
pub struct RankOneSystem {
    /// The constant part A₀ (n×n).
    pub a0: DMatrix<f64>,
    /// Input direction e of the parametric term.
    pub e: DVector<f64>,
    /// Output direction f of the parametric term (fᵀy).
    pub f: DVector<f64>,
    /// Constant forcing b₀.
    pub b0: DVector<f64>,
    /// Offset d of the parametric forcing κ(t) d e.
    pub d: f64,
}

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FloquetError {
    /// The dimensions do not match.
    #[error("dimension mismatch: {0}")]
    Dimension(&'static str),
    /// The eigenvalue iteration failed.
    #[error("the eigenvalue decomposition of {0} did not converge")]
    NoConvergence(&'static str),
    /// A₀ is too close to defective to be diagonalised reliably.
    #[error(
        "the eigenvectors of the constant part are nearly dependent (condition number {0:.2e}, \
         limit 1e10): the system cannot be diagonalised reliably"
    )]
    IllConditioned(f64),
    /// The time step is not positive and finite.
    #[error("time step {0} s must be positive and finite")]
    Step(f64),
    /// Too few samples of κ per period.
    #[error("{0} samples of the parameter per period; at least 2 are needed")]
    Samples(usize),
    /// A step's implicit matrix is singular.
    #[error("the implicit step matrix is singular at sample {0} (κ Δt too large)")]
    SingularStep(usize),
    /// I − Φ is singular: a multiplier is 1 and the periodic solution is not unique.
    #[error("a Floquet multiplier equals 1: the periodic steady state is not unique")]
    Resonant,
    /// A value became NaN or infinite.
    #[error("the solution became non-finite")]
    NonFinite,
    /// The periodic orbit on the fine grid did not converge.
    #[error(
        "the periodic orbit on the fine grid did not converge in {iterations} iterations \
         (residual {residual:.1e} of the state): the coarse grid's monodromy is too far from the \
         fine one here, which happens next to a multiplier of +1"
    )]
    FineOrbit {
        /// Iterations made.
        iterations: usize,
        /// The last relative residual.
        residual: f64,
    },
}

/// The constant part diagonalised into real blocks, with e, f, b₀ in those coordinates.
///
/// Coordinates 0 … 2P−1 are P complex pairs (x₁, x₂) standing for x₁ a + x₂ b, where a ± ib are
/// the eigenvectors of λ = σ ± iω; on them B acts as multiplication of x₁ + i x₂ by σ − iω. The
/// remaining coordinates belong to real eigenvalues.
#[derive(Debug, Clone)]
pub struct BlockBasis {
    /// σ − iω of each complex pair (how B acts on x₁ + i x₂).
    pairs: Vec<Complex<f64>>,
    /// The real eigenvalues.
    reals: Vec<f64>,
    /// The eigenvalues of A₀ (one of each conjugate pair, Im > 0, then the real ones).
    eigenvalues: Vec<Complex<f64>>,
    w: DMatrix<f64>,
    w_inv: DMatrix<f64>,
    e: Vec<f64>,
    f: Vec<f64>,
    b: Vec<f64>,
    d: f64,
    condition: f64,
}

/// Eigenvalues of a square real matrix (sequential).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, FloquetError> {
    let (re, im, _) = evd(a, false)?;
    Ok(re
        .iter()
        .zip(&im)
        .map(|(&r, &i)| Complex::new(r, i))
        .collect())
}

/// Real and imaginary parts of the eigenvalues, and the real eigenvector matrix if asked for.
type RealEvd = (Vec<f64>, Vec<f64>, Option<DMatrix<f64>>);

/// Real eigen-decomposition: (Re λ, Im λ, W) with conjugate pairs in adjacent columns
/// (column j = Re v, j+1 = Im v for λ_j = re_j + i im_j).
fn evd(a: &DMatrix<f64>, vectors: bool) -> Result<RealEvd, FloquetError> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{evd_real, evd_scratch, ComputeEigenvectors};
    let n = a.nrows();
    if a.ncols() != n {
        return Err(FloquetError::Dimension("the matrix is not square"));
    }
    let fa = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    let mut u = vectors.then(|| faer::Mat::<f64>::zeros(n, n));
    let want = if vectors {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    let par = faer::Par::Seq;
    let mut mem = MemBuffer::new(evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        want,
        par,
        Default::default(),
    ));
    evd_real(
        fa.as_ref(),
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        u.as_mut().map(|u| u.as_mut()),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|_| FloquetError::NoConvergence("a real matrix"))?;
    let re: Vec<f64> = s_re.column_vector().iter().copied().collect();
    let im: Vec<f64> = s_im.column_vector().iter().copied().collect();
    let w = u.map(|u| DMatrix::from_fn(n, n, |i, j| u[(i, j)]));
    Ok((re, im, w))
}

impl BlockBasis {
    /// Diagonalises `sys.a0` and expresses e, f, b₀ in the block coordinates.
    pub fn new(sys: &RankOneSystem) -> Result<Self, FloquetError> {
        let n = sys.a0.nrows();
        if sys.a0.ncols() != n || sys.e.len() != n || sys.f.len() != n || sys.b0.len() != n {
            return Err(FloquetError::Dimension(
                "A₀, e, f and b₀ must have the same size",
            ));
        }
        let (re, im, u) = evd(&sys.a0, true)?;
        let u = u.ok_or(FloquetError::NoConvergence("A₀"))?;
        // Order: complex pairs (column j = Re v, j+1 = Im v), then real eigenvalues.
        let mut pair_cols = Vec::new();
        let mut real_cols = Vec::new();
        let mut j = 0;
        while j < n {
            if im[j] != 0.0 && j + 1 < n {
                pair_cols.push(j);
                j += 2;
            } else {
                real_cols.push(j);
                j += 1;
            }
        }
        let mut w = DMatrix::zeros(n, n);
        let mut col = 0;
        let mut pairs = Vec::new();
        let mut eigenvalues = Vec::new();
        for &j in &pair_cols {
            // Unit-norm pair columns keep W well scaled.
            let s = (u.column(j).norm_squared() + u.column(j + 1).norm_squared()).sqrt();
            w.set_column(col, &(u.column(j) / s));
            w.set_column(col + 1, &(u.column(j + 1) / s));
            pairs.push(Complex::new(re[j], -im[j]));
            eigenvalues.push(Complex::new(re[j], im[j].abs()));
            col += 2;
        }
        let mut reals = Vec::new();
        for &j in &real_cols {
            let s = u.column(j).norm().max(f64::MIN_POSITIVE);
            w.set_column(col, &(u.column(j) / s));
            reals.push(re[j]);
            eigenvalues.push(Complex::new(re[j], 0.0));
            col += 1;
        }
        let w_inv = w
            .clone()
            .try_inverse()
            .ok_or(FloquetError::IllConditioned(f64::INFINITY))?;
        let condition = w.norm() * w_inv.norm();
        if !(condition.is_finite() && condition < 1e10) {
            return Err(FloquetError::IllConditioned(condition));
        }
        let e = (&w_inv * &sys.e).iter().copied().collect();
        let f = (w.transpose() * &sys.f).iter().copied().collect();
        let b = (&w_inv * &sys.b0).iter().copied().collect();
        Ok(Self {
            pairs,
            reals,
            eigenvalues,
            w,
            w_inv,
            e,
            f,
            b,
            d: sys.d,
            condition,
        })
    }

    /// State dimension n.
    pub fn len(&self) -> usize {
        self.w.nrows()
    }

    /// True for an empty system.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The eigenvalues of A₀ (one of each conjugate pair, Im > 0).
    pub fn eigenvalues(&self) -> &[Complex<f64>] {
        &self.eigenvalues
    }

    /// Frobenius condition number of the eigenvector matrix W.
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// Block coordinates z = W⁻¹ y of a state y.
    pub fn to_block(&self, y: &[f64]) -> Vec<f64> {
        (&self.w_inv * DVector::from_column_slice(y))
            .iter()
            .copied()
            .collect()
    }

    /// The state y = W z.
    pub fn from_block(&self, z: &[f64]) -> Vec<f64> {
        (&self.w * DVector::from_column_slice(z))
            .iter()
            .copied()
            .collect()
    }

    /// The state y = W x of complex block coordinates x (an eigenvector of the monodromy).
    pub fn from_block_complex(&self, x: &[Complex<f64>]) -> Vec<Complex<f64>> {
        let n = self.len();
        let mut y = vec![Complex::new(0.0, 0.0); n];
        for (j, xj) in x.iter().enumerate() {
            for (i, yi) in y.iter_mut().enumerate() {
                *yi += self.w[(i, j)] * xj;
            }
        }
        y
    }

    /// A read-out cᵀy as a row acting on block coordinates: (Wᵀ c)ᵀ z.
    pub fn row(&self, c: &[f64]) -> Vec<f64> {
        (self.w.transpose() * DVector::from_column_slice(c))
            .iter()
            .copied()
            .collect()
    }

    /// Bᵀ c for a row c acting on block coordinates (so that c·(B z) = (Bᵀc)·z).
    pub fn apply_bt(&self, c: &[f64]) -> Vec<f64> {
        let conj: Vec<Complex<f64>> = self.pairs.iter().map(|l| l.conj()).collect();
        let mut out = c.to_vec();
        apply_diag(&conj, &self.reals, &mut out);
        out
    }

    /// B z: the constant part in block coordinates applied to `z`.
    pub fn apply_b(&self, z: &[f64]) -> Vec<f64> {
        let mut out = z.to_vec();
        apply_diag(&self.pairs, &self.reals, &mut out);
        out
    }

    /// ê = W⁻¹ e.
    pub fn e(&self) -> &[f64] {
        &self.e
    }

    /// f̂ = Wᵀ f.
    pub fn f(&self) -> &[f64] {
        &self.f
    }

    /// b̂ = W⁻¹ b₀.
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// d.
    pub fn d(&self) -> f64 {
        self.d
    }
}

/// Multiplies the block-diagonal map (complex factors on pairs, real ones after) into `z`.
#[inline]
fn apply_diag(pairs: &[Complex<f64>], reals: &[f64], z: &mut [f64]) {
    let p = pairs.len();
    let (zp, zr) = z.split_at_mut(2 * p);
    for (c, x) in pairs.iter().zip(zp.chunks_exact_mut(2)) {
        let (a, b) = (x[0], x[1]);
        x[0] = c.re * a - c.im * b;
        x[1] = c.im * a + c.re * b;
    }
    for (r, x) in reals.iter().zip(zr) {
        *x *= r;
    }
}

/// The trapezoidal step of a [`BlockBasis`] at one time step Δt: everything precomputed.
#[derive(Debug, Clone)]
pub struct Stepper<'b> {
    basis: &'b BlockBasis,
    h: f64,
    /// (I − hB)⁻¹(I + hB) on pairs and reals.
    pm_pairs: Vec<Complex<f64>>,
    pm_reals: Vec<f64>,
    /// g = (I − hB)⁻¹ ê.
    g: Vec<f64>,
    /// c₀ = 2h (I − hB)⁻¹ b̂.
    c0: Vec<f64>,
    /// (I + hB)ᵀ(I − hB)⁻ᵀ f̂: f̂ᵀ Pm z = fpᵀ z.
    fp: Vec<f64>,
    /// γ = f̂ᵀ g.
    gamma: f64,
    /// f̂ᵀ c₀.
    fc0: f64,
}

impl<'b> Stepper<'b> {
    /// Prepares steps of size `dt` (s).
    pub fn new(basis: &'b BlockBasis, dt: f64) -> Result<Self, FloquetError> {
        Self::with_output(basis, dt, &basis.f)
    }

    /// Steps of size `dt` (s) of the system with the read-out `output` (block coordinates) in
    /// place of f̂: ż = B z + ê (κ outputᵀz + g) + b̂. The nonlinear mesh's free flight is one:
    /// its read-out carries the removal of the mesh damping.
    pub fn with_output(
        basis: &'b BlockBasis,
        dt: f64,
        output: &[f64],
    ) -> Result<Self, FloquetError> {
        if output.len() != basis.len() {
            return Err(FloquetError::Dimension("the read-out has the wrong size"));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(FloquetError::Step(dt));
        }
        let h = 0.5 * dt;
        let one = Complex::new(1.0, 0.0);
        let gi_pairs: Vec<Complex<f64>> = basis.pairs.iter().map(|l| one / (one - l * h)).collect();
        let gi_reals: Vec<f64> = basis.reals.iter().map(|l| 1.0 / (1.0 - l * h)).collect();
        let pm_pairs = basis
            .pairs
            .iter()
            .zip(&gi_pairs)
            .map(|(l, g)| g * (one + l * h))
            .collect::<Vec<_>>();
        let pm_reals = basis
            .reals
            .iter()
            .zip(&gi_reals)
            .map(|(l, g)| g * (1.0 + l * h))
            .collect::<Vec<_>>();
        let mut g = basis.e.clone();
        apply_diag(&gi_pairs, &gi_reals, &mut g);
        let mut c0: Vec<f64> = basis.b.iter().map(|b| 2.0 * h * b).collect();
        apply_diag(&gi_pairs, &gi_reals, &mut c0);
        // The transpose of multiplication by c on a pair is multiplication by conj(c).
        let conj: Vec<Complex<f64>> = pm_pairs.iter().map(|c| c.conj()).collect();
        let mut fp = output.to_vec();
        apply_diag(&conj, &pm_reals, &mut fp);
        let gamma = dot(output, &g);
        let fc0 = dot(output, &c0);
        Ok(Self {
            basis,
            h,
            pm_pairs,
            pm_reals,
            g,
            c0,
            fp,
            gamma,
            fc0,
        })
    }

    /// The basis stepped.
    pub fn basis(&self) -> &BlockBasis {
        self.basis
    }

    /// Advances block coordinates `z` (with fᵀy = `fy0` at its start) from κ₀ to κ₁, forced
    /// (`forced`: with b₀ and d) or homogeneous. Returns fᵀy at the end.
    #[inline]
    pub fn step(
        &self,
        z: &mut [f64],
        fy0: f64,
        kappa0: f64,
        kappa1: f64,
        forced: bool,
    ) -> Result<f64, FloquetError> {
        let d = if forced { self.basis.d } else { 0.0 };
        self.step_affine(z, fy0, [kappa0, kappa1], [kappa0 * d, kappa1 * d], forced)
    }

    /// The step of ż = B z + ê (κ(t) r(z) + g(t)) + b̂ (b̂ only when `forced`), r the read-out
    /// of this stepper, from κ₀, g₀ to κ₁, g₁; `r0` is r(z) at the start. Returns r at the end.
    /// [`Stepper::step`] is the case g = κ d.
    #[inline]
    pub fn step_affine(
        &self,
        z: &mut [f64],
        r0: f64,
        [kappa0, kappa1]: [f64; 2],
        [g0, g1]: [f64; 2],
        forced: bool,
    ) -> Result<f64, FloquetError> {
        let h = self.h;
        let fy0 = r0;
        let a1 = h * (kappa0 * fy0 + g0 + g1);
        let mut fr = dot(&self.fp, z) + self.gamma * a1;
        if forced {
            fr += self.fc0;
        }
        let den = 1.0 - h * kappa1 * self.gamma;
        if den.abs() < 1e-12 {
            return Err(FloquetError::SingularStep(0));
        }
        let s = h * kappa1 * fr / den;
        apply_diag(&self.pm_pairs, &self.pm_reals, z);
        let coef = a1 + s;
        if forced {
            for ((x, g), c) in z.iter_mut().zip(&self.g).zip(&self.c0) {
                *x += coef * g + c;
            }
        } else {
            for (x, g) in z.iter_mut().zip(&self.g) {
                *x += coef * g;
            }
        }
        Ok(fr + s * self.gamma)
    }
}

/// One piece of a period: `steps` equal steps of one size, with κ at the piece's `steps + 1`
/// nodes. The values at the two ends are one-sided limits from inside the piece, so that a
/// jump of κ between pieces sits on a node and each step integrates a smooth parameter.
#[derive(Debug, Clone)]
pub struct Segment<'b> {
    stepper: Stepper<'b>,
    kappa: Vec<f64>,
}

impl<'b> Segment<'b> {
    /// A piece of steps `dt` (s) with κ at its nodes (`kappa.len()` = steps + 1 ≥ 2).
    pub fn new(basis: &'b BlockBasis, dt: f64, kappa: Vec<f64>) -> Result<Self, FloquetError> {
        if kappa.len() < 2 {
            return Err(FloquetError::Samples(kappa.len()));
        }
        Ok(Self {
            stepper: Stepper::new(basis, dt)?,
            kappa,
        })
    }

    /// Steps in the piece.
    pub fn steps(&self) -> usize {
        self.kappa.len() - 1
    }

    /// Step size, s.
    pub fn dt(&self) -> f64 {
        2.0 * self.stepper.h
    }

    /// κ at node `i` (0 ..= steps) of the piece.
    pub fn kappa(&self, i: usize) -> f64 {
        self.kappa[i]
    }

    /// The stepper of the piece.
    pub fn stepper(&self) -> &Stepper<'b> {
        &self.stepper
    }
}

/// One period of a [`RankOneSystem`] as a sequence of [`Segment`]s: its monodromy matrix, its
/// periodic steady state, and stepping through it.
#[derive(Debug, Clone)]
pub struct PeriodMap<'b> {
    basis: &'b BlockBasis,
    segments: Vec<Segment<'b>>,
}

impl<'b> PeriodMap<'b> {
    /// The period made of `segments`, in order.
    pub fn new(basis: &'b BlockBasis, segments: Vec<Segment<'b>>) -> Result<Self, FloquetError> {
        if segments.is_empty() {
            return Err(FloquetError::Samples(0));
        }
        Ok(Self { basis, segments })
    }

    /// The pieces.
    pub fn segments(&self) -> &[Segment<'b>] {
        &self.segments
    }

    /// Steps in one period.
    pub fn steps(&self) -> usize {
        self.segments.iter().map(Segment::steps).sum()
    }

    /// The basis stepped.
    pub fn basis(&self) -> &'b BlockBasis {
        self.basis
    }

    /// Runs one period from block coordinates `z` (forced or homogeneous), calling
    /// `visit(segment, node, z, fᵀy)` at node 0 of each piece (before its first step) and after
    /// every step (node 1 ..= steps). Returns fᵀy at the end.
    pub fn run(
        &self,
        z: &mut [f64],
        forced: bool,
        mut visit: impl FnMut(usize, usize, &[f64], f64),
    ) -> Result<f64, FloquetError> {
        let mut fy = dot(&self.basis.f, z);
        for (p, seg) in self.segments.iter().enumerate() {
            visit(p, 0, z, fy);
            for i in 0..seg.steps() {
                fy = seg
                    .stepper
                    .step(z, fy, seg.kappa[i], seg.kappa[i + 1], forced)?;
                visit(p, i + 1, z, fy);
            }
        }
        Ok(fy)
    }

    /// The monodromy matrix Φ of one period, in block coordinates.
    ///
    /// All n columns are carried at once, stored by rows (`rows[i·n + c]` = Φ_ic) so that each
    /// part of a step (the read-out f̂ᵀ Pm z of every column, the block-diagonal Pm, the rank-one
    /// update) is a pass along contiguous rows that the compiler vectorises across the columns.
    /// Each column sees exactly the operations of [`Stepper::step`] in the same order, so Φ is
    /// the same to the last bit as stepping the columns one by one.
    pub fn monodromy(&self) -> Result<DMatrix<f64>, FloquetError> {
        let n = self.basis.len();
        let p = self.basis.pairs.len();
        let mut rows = vec![0.0; n * n];
        for i in 0..n {
            rows[i * n + i] = 1.0;
        }
        // fᵀy of every column: f̂ᵀ I = f̂ᵀ.
        let mut fy: Vec<f64> = self.basis.f.clone();
        let mut fr = vec![0.0; n];
        let mut acc = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut coef = vec![0.0; n];
        let mut step_index = 0;
        for seg in &self.segments {
            let st = &seg.stepper;
            let h = st.h;
            for i in 0..seg.steps() {
                let (k0, k1) = (seg.kappa[i], seg.kappa[i + 1]);
                let den = 1.0 - h * k1 * st.gamma;
                if den.abs() < 1e-12 {
                    return Err(FloquetError::SingularStep(step_index));
                }
                // fr_c = f̂pᵀ z_c + γ a1_c, the sum over the rows in the order of `dot`.
                for a in &mut acc {
                    a.fill(0.0);
                }
                let full = 4 * (n / 4);
                let pairs_of_rows = st.fp.iter().zip(rows.chunks_exact(n));
                for (i, (fp, row)) in pairs_of_rows.clone().take(full).enumerate() {
                    for (s, x) in acc[i % 4].iter_mut().zip(row) {
                        *s += fp * x;
                    }
                }
                for (c, f) in fr.iter_mut().enumerate() {
                    *f = (acc[0][c] + acc[1][c]) + (acc[2][c] + acc[3][c]);
                }
                for (fp, row) in pairs_of_rows.skip(full) {
                    for (s, x) in fr.iter_mut().zip(row) {
                        *s += fp * x;
                    }
                }
                for ((fr, coef), fy) in fr.iter_mut().zip(coef.iter_mut()).zip(fy.iter_mut()) {
                    let a1 = h * (k0 * *fy);
                    *fr += st.gamma * a1;
                    let s = h * k1 * *fr / den;
                    *coef = a1 + s;
                    *fy = *fr + s * st.gamma;
                }
                // z ← Pm z + coef g, the pairs two rows at a time.
                let (pair_rows, real_rows) = rows.split_at_mut(2 * p * n);
                for ((c, g), two) in st
                    .pm_pairs
                    .iter()
                    .zip(st.g.chunks_exact(2))
                    .zip(pair_rows.chunks_exact_mut(2 * n))
                {
                    let (x1, x2) = two.split_at_mut(n);
                    let (x1, x2, k) = (&mut x1[..n], &mut x2[..n], &coef[..n]);
                    let (cr, ci, g0, g1) = (c.re, c.im, g[0], g[1]);
                    for j in 0..n {
                        let (u, v) = (x1[j], x2[j]);
                        x1[j] = (cr * u - ci * v) + k[j] * g0;
                        x2[j] = (ci * u + cr * v) + k[j] * g1;
                    }
                }
                for ((r, g), row) in st
                    .pm_reals
                    .iter()
                    .zip(&st.g[2 * p..])
                    .zip(real_rows.chunks_exact_mut(n))
                {
                    let (r, g) = (*r, *g);
                    for (x, k) in row.iter_mut().zip(&coef) {
                        *x = *x * r + k * g;
                    }
                }
                step_index += 1;
            }
        }
        if rows.iter().any(|x| !x.is_finite()) {
            return Err(FloquetError::NonFinite);
        }
        Ok(DMatrix::from_row_slice(n, n, &rows))
    }

    /// The periodic steady state of this (fine) map, found with the factors of I − Φ_c of a
    /// coarser grid's monodromy Φ_c as the Jacobian: z ← z + (I − Φ_c)⁻¹ (P(z) − z), P one
    /// forced period of this map. Each iteration costs one period (O(N n), against O(N n²) for
    /// this map's own monodromy); the error contracts by about ‖(I − Φ_c)⁻¹ (Φ − Φ_c)‖ per
    /// iteration, small because the two maps differ by the coarse grid's O(Δt²) error. Stops
    /// when the residual is below `tol` relative to z, or fails after `max_iter` iterations.
    /// `start` is the first guess (the coarse grid's periodic solution is a good one). Returns
    /// z₀ and the iterations used.
    pub fn periodic_start_with(
        &self,
        coarse: &nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
        start: Vec<f64>,
        tol: f64,
        max_iter: usize,
    ) -> Result<(Vec<f64>, usize), FloquetError> {
        let n = self.basis.len();
        if start.len() != n {
            return Err(FloquetError::Dimension("the start has the wrong size"));
        }
        let mut z = DVector::<f64>::from_vec(start);
        let mut y = vec![0.0; n];
        let mut residual = f64::INFINITY;
        for k in 1..=max_iter {
            y.copy_from_slice(z.as_slice());
            self.run(&mut y, true, |_, _, _, _| {})?;
            let r = DVector::from_column_slice(&y) - &z;
            let scale = z.norm().max(DVector::from_column_slice(&y).norm());
            if !(scale.is_finite() && r.norm().is_finite()) {
                return Err(FloquetError::NonFinite);
            }
            residual = r.norm() / scale.max(f64::MIN_POSITIVE);
            if residual <= tol {
                return Ok((y, k));
            }
            let dz = coarse.solve(&r).ok_or(FloquetError::Resonant)?;
            z += dz;
        }
        Err(FloquetError::FineOrbit {
            iterations: max_iter,
            residual,
        })
    }

    /// The periodic steady state: block coordinates z₀ at the start of the period with
    /// z(T) = z₀ under the forcing, and the monodromy matrix used.
    pub fn periodic_start(&self) -> Result<(Vec<f64>, DMatrix<f64>), FloquetError> {
        let phi = self.monodromy()?;
        let n = self.basis.len();
        // c: one forced period from rest at the origin.
        let mut c = vec![0.0; n];
        self.run(&mut c, true, |_, _, _, _| {})?;
        let a = DMatrix::<f64>::identity(n, n) - &phi;
        let z0 = a
            .lu()
            .solve(&DVector::from_column_slice(&c))
            .ok_or(FloquetError::Resonant)?;
        if z0.iter().any(|x| !x.is_finite()) {
            return Err(FloquetError::Resonant);
        }
        Ok((z0.iter().copied().collect(), phi))
    }
}

/// An eigenvector of `phi` for its eigenvalue `mu`, unit norm, by inverse iteration: two solves
/// with the LU factors of Φ − σI, σ a hair off μ so that the factors are not singular.
pub fn eigenvector(
    phi: &DMatrix<f64>,
    mu: Complex<f64>,
) -> Result<Vec<Complex<f64>>, FloquetError> {
    use faer::linalg::solvers::Solve;
    let n = phi.nrows();
    if phi.ncols() != n || n == 0 {
        return Err(FloquetError::Dimension("the matrix is not square"));
    }
    let sigma = mu + Complex::new(1e-10 * mu.norm().max(1e-300), 0.0);
    let a = faer::Mat::<faer::c64>::from_fn(n, n, |i, j| {
        let d = if i == j {
            sigma
        } else {
            Complex::new(0.0, 0.0)
        };
        faer::c64::new(phi[(i, j)] - d.re, -d.im)
    });
    let lu = a.partial_piv_lu();
    let mut x = faer::Mat::<faer::c64>::from_fn(n, 1, |_, _| faer::c64::new(1.0, 0.0));
    for _ in 0..2 {
        x = lu.solve(&x);
        let norm = x.norm_l2();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(FloquetError::NonFinite);
        }
        x /= faer::Scale(faer::c64::new(norm, 0.0));
    }
    Ok((0..n)
        .map(|i| Complex::new(x[(i, 0)].re, x[(i, 0)].im))
        .collect())
}

/// A Floquet mode: its index in the sorted multipliers, its multiplier and unit eigenvector.
pub type FloquetMode = (usize, Complex<f64>, Vec<Complex<f64>>);

/// The least stable Floquet mode whose index in `mu` (the multipliers of `phi`, largest modulus
/// first) is not in `excluded`: its index, multiplier and unit eigenvector; `None` if every
/// multiplier is excluded.
pub fn least_stable(
    phi: &DMatrix<f64>,
    mu: &[Complex<f64>],
    excluded: &[usize],
) -> Result<Option<FloquetMode>, FloquetError> {
    match (0..mu.len()).find(|i| !excluded.contains(i)) {
        Some(i) => Ok(Some((i, mu[i], eigenvector(phi, mu[i])?))),
        None => Ok(None),
    }
}

/// Floquet multipliers of a monodromy matrix, largest modulus first.
pub fn multipliers(phi: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, FloquetError> {
    let mut mu = eigenvalues(phi)?;
    mu.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    Ok(mu)
}

/// aᵀb with four partial sums (elements 4k + j into sum j, then (s₀ + s₁) + (s₂ + s₃), then
/// the last len mod 4 elements in order): a step's read-out is one such sum over the state, and
/// four independent chains run about three times faster than one. [`PeriodMap::monodromy`]
/// sums its columns in exactly this order.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut acc = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        for j in 0..4 {
            acc[j] += x[j] * y[j];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}
