//! The reduced-order gearbox model: the lowest modes of the mean-stiffness system plus a static
//! (residual-flexibility) correction for the truncated ones, integrated in the block eigenbasis
//! of [`crate::sim::floquet`].
//!
//! With the mass-normalised modes Φ of (K̄, M), K̄ = K₀ + k̄ v vᵀ, split into kept modes (natural
//! frequency ≤ the cut-off, coordinates q) and truncated ones (frequency above it), and the
//! mesh stiffness k(t) = k̄ + k̃(t):
//!
//! - the truncated modes answer the mesh force quasi-statically: u_T = R g with
//!   R = Σ_T φφᵀ/ω², so the mesh deflection is δ = (w̃ᵀq + d_f)/(1 + k̃ ρ) with w̃ = Φᵀv,
//!   ρ = vᵀRv (the residual mesh compliance) and d_f = vᵀR f (the truncated static deflection);
//! - the kept modes obey q̈ + C̃ q̇ + Λ q = Φᵀf − κ(t) w̃ (w̃ᵀq + d_f), with κ = k̃/(1 + k̃ρ) and
//!   C̃ = ΦᵀCΦ in full (the damping is not modal);
//! - the drivetrain's rigid rotation keeps only its velocity (nothing depends on the angle), and
//!   only when damping couples it to the elastic modes.
//!
//! The first-order state is y = (p, q̇, ṙ) with p = Ω q (Ω the diagonal of natural frequencies):
//! then A₀ = [0 Ω; −Ω −C̃] has entries of one order of magnitude, which the dense eigensolver of
//! the block basis needs (with q itself the rows mix 1 and ω² ≈ 10¹¹ and its QR iteration can
//! stall).
//!
//! Outputs: the mesh force F = k δ + c_m w̃ᵀq̇, and the accelerations Φ_p q̈ of the model's
//! output channels (the quasi-static part adds none). Newmark's average acceleration in these coordinates is
//! the trapezoidal rule of [`crate::sim::floquet`]; with every mode kept the model is the full
//! one in other coordinates.

use nalgebra::{DMatrix, DVector};

use super::grid::PeriodGrid;
use super::model::GearboxModel;
use super::modes::Modes;
use super::newmark::SimError;
use crate::sim::floquet::{BlockBasis, PeriodMap, RankOneSystem, Segment};
use crate::sim::tvms::MeshStiffnessLookup;

/// C φ.
fn c_phi_of(c: &DMatrix<f64>, phi: &DVector<f64>) -> DVector<f64> {
    c * phi
}

/// The reduced model of one design.
#[derive(Debug, Clone)]
pub struct ReducedModel {
    /// Modal cut-off, Hz.
    pub cutoff_hz: f64,
    /// Elastic modes kept.
    pub modes_kept: usize,
    /// Elastic modes below the cut-off left out because neither the mesh nor the load reaches
    /// them (the axial modes, and those whose shapes do not move the mesh).
    pub modes_decoupled: usize,
    /// Elastic modes of the full model.
    pub modes_total: usize,
    /// Rigid-body velocities kept (coupled by damping).
    pub rigid_kept: usize,
    /// The decay rate of each kept rigid-body velocity on its own, φ_rᵀ C φ_r (1/s): a rigid
    /// rotation left alone slows down as e^{−c_r t}.
    pub rigid_decay: Vec<f64>,
    /// Residual mesh compliance ρ of the truncated modes, m/N.
    pub residual_compliance: f64,
    /// Static mesh deflection carried by the truncated modes, m.
    pub residual_deflection: f64,
    /// Mean mesh stiffness k̄, N/m.
    pub mean_stiffness: f64,
    /// Mesh damping c_m, N·s/m.
    pub mesh_damping: f64,
    /// Total normal backlash, m.
    pub backlash: f64,
    /// Pinion teeth.
    pub teeth_pinion: u32,
    lookup: MeshStiffnessLookup,
    basis: BlockBasis,
    /// Row reading the modal mesh velocity w̃ᵀq̇ from block coordinates.
    vel_row: Vec<f64>,
    /// The output channels' accelerations, a = o·ż with ż = B z + κ(fᵀy + d) ê + b̂, as
    /// a = (Bᵀo)·z + κ(fᵀy + d)(o·ê) + o·b̂: the rows Bᵀo interleaved (one value per channel
    /// for each coordinate, one pass over z), and the two constants of each channel.
    acc_rows: Vec<f64>,
    acc_e: Vec<f64>,
    acc_b: Vec<f64>,
    /// The static state (mean stiffness, at rest) in block coordinates.
    static_z: Vec<f64>,
    /// The number (1-based, in the list of elastic modes) of each kept modal coordinate.
    mode_numbers: Vec<usize>,
}

/// What a coordinate of the reduced model is: an elastic mode of the mean system (its number
/// in the list of elastic modes, 1-based, as `hcr-explorer modes` prints it) or the
/// drivetrain's rigid-body rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModalCoordinate {
    /// Elastic mode number (1-based).
    Mode(usize),
    /// The rigid-body rotation (its velocity).
    Rigid,
}

/// One sample of a reduced run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReducedSample {
    /// Mesh deflection δ, m.
    pub delta: f64,
    /// Mesh stiffness k, N/m.
    pub stiffness: f64,
    /// Mesh force F_m, N.
    pub force: f64,
}

impl ReducedModel {
    /// Builds the reduced model of `model` with the modes of frequency ≤ `cutoff_hz`.
    pub fn new(model: &GearboxModel, modes: &Modes, cutoff_hz: f64) -> Result<Self, SimError> {
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
            return Err(SimError::OutOfRange {
                field: "modal cut-off (Hz)",
                value: cutoff_hz,
                min: f64::MIN_POSITIVE,
                max: f64::INFINITY,
            });
        }
        let n_dof = model.len();
        let v = DVector::from_vec(model.mesh.dense_v(n_dof));
        let f = DVector::from_column_slice(&model.force);
        let c_full = model.dense_damping();
        let two_pi = 2.0 * std::f64::consts::PI;
        // Modes below the cut-off, less those that neither the mesh nor the external load
        // reaches, directly or through the damping: the axial modes (the shafts' axial bars
        // and the pedestals' z motion share no entry of M, K or C with the rest) and the modes
        // whose shapes do not move the mesh along the line of action (mostly lateral modes of
        // one shaft; φᵀv at round-off). Nothing drives those, so their response is zero and
        // dropping them changes no output; the housing points may see them, but they never
        // move. Kept, they were 70 of the reference model's 143 first-order states (73
        // now): every step, monodromy column and eigenvalue problem carried them for nothing.
        let below: Vec<(usize, &super::modes::Mode)> = modes
            .elastic
            .iter()
            .enumerate()
            .filter(|(_, m)| m.frequency_hz <= cutoff_hz)
            .collect();
        let c_phi: Vec<DVector<f64>> = below
            .iter()
            .map(|(_, m)| &c_full * DVector::from_column_slice(&m.shape))
            .collect();
        let rigid_shapes: Vec<DVector<f64>> = modes
            .rigid
            .iter()
            .map(|r| DVector::from_column_slice(&r.shape))
            .collect();
        // Seeds: the modes the mesh sees or the load drives, and those damping couples to the
        // rigid rotation. Then every mode damping couples to a kept one, until nothing changes.
        let tiny = |x: f64, scale: f64| x.abs() <= 1e-10 * scale;
        let shapes: Vec<DVector<f64>> = below
            .iter()
            .map(|(_, m)| DVector::from_column_slice(&m.shape))
            .collect();
        let c_diag: Vec<f64> = shapes
            .iter()
            .zip(&c_phi)
            .map(|(p, cp)| p.dot(cp).abs())
            .collect();
        let mut keep_flags: Vec<bool> = shapes
            .iter()
            .map(|phi| {
                let peak = phi.amax();
                !tiny(phi.dot(&v), peak * v.amax())
                    || !tiny(phi.dot(&f), peak * f.amax())
                    || rigid_shapes.iter().any(|r| {
                        let crr = r.dot(&(&c_full * r)).abs();
                        !tiny(
                            r.dot(&c_phi_of(&c_full, phi)),
                            (crr * peak).max(f64::MIN_POSITIVE),
                        )
                    })
            })
            .collect();
        loop {
            let mut changed = false;
            for a in 0..shapes.len() {
                if keep_flags[a] {
                    continue;
                }
                let linked = (0..shapes.len()).any(|b| {
                    keep_flags[b]
                        && !tiny(
                            shapes[a].dot(&c_phi[b]),
                            (c_diag[a] * c_diag[b]).sqrt().max(f64::MIN_POSITIVE),
                        )
                });
                if linked {
                    keep_flags[a] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let kept: Vec<&super::modes::Mode> = below
            .iter()
            .zip(&keep_flags)
            .filter(|(_, &k)| k)
            .map(|((_, m), _)| *m)
            .collect();
        let mode_numbers: Vec<usize> = below
            .iter()
            .zip(&keep_flags)
            .filter(|(_, &k)| k)
            .map(|((i, _), _)| i + 1)
            .collect();
        let decoupled = below.len() - kept.len();
        let (mut rho, mut d_f) = (0.0, 0.0);
        for m in modes.elastic.iter().filter(|m| m.frequency_hz > cutoff_hz) {
            let phi = DVector::from_column_slice(&m.shape);
            let w2 = (two_pi * m.frequency_hz).powi(2);
            let pv = phi.dot(&v);
            rho += pv * pv / w2;
            d_f += pv * phi.dot(&f) / w2;
        }
        let m = kept.len();
        let phi_f = DMatrix::from_fn(n_dof, m, |i, j| kept[j].shape[i]);
        let lambda: Vec<f64> = kept
            .iter()
            .map(|k| (two_pi * k.frequency_hz).powi(2))
            .collect();
        // Rigid velocities that damping couples to the rest.
        let c_scale = c_full.amax().max(f64::MIN_POSITIVE);
        let rigid: Vec<DVector<f64>> = modes
            .rigid
            .iter()
            .map(|r| DVector::from_column_slice(&r.shape))
            .filter(|r| (&c_full * r).amax() > 1e-12 * c_scale * r.amax())
            .collect();
        let r_n = rigid.len();
        let mut basis_cols = phi_f.clone();
        if r_n > 0 {
            basis_cols = basis_cols.insert_columns(m, r_n, 0.0);
            for (k, r) in rigid.iter().enumerate() {
                basis_cols.set_column(m + k, r);
            }
        }
        let c_red = basis_cols.transpose() * &c_full * &basis_cols;
        let w_t = phi_f.transpose() * &v;
        let f_t = phi_f.transpose() * &f;
        // First-order state y = (p, q̇, ṙ), p = Ω q.
        let n = 2 * m + r_n;
        let mut a0 = DMatrix::zeros(n, n);
        for i in 0..m {
            // Scaled coordinates p = ω q: ṗ = ω q̇, q̈ = −ω p − …; every entry of A₀ is then of
            // the order of ω (with q itself, −ω² next to 1: Hessenberg QR can stall).
            let w = lambda[i].sqrt();
            a0[(i, m + i)] = w;
            a0[(m + i, i)] = -w;
        }
        let mr = m + r_n;
        for i in 0..mr {
            for j in 0..mr {
                a0[(m + i, m + j)] = -c_red[(i, j)];
            }
        }
        let mut e = DVector::zeros(n);
        let mut fo = DVector::zeros(n);
        let mut b0 = DVector::zeros(n);
        let mut vel = vec![0.0; n];
        for i in 0..m {
            e[m + i] = -w_t[i];
            fo[i] = w_t[i] / lambda[i].sqrt();
            b0[m + i] = f_t[i];
            vel[m + i] = w_t[i];
        }
        let sys = RankOneSystem {
            a0,
            e,
            f: fo,
            b0,
            d: d_f,
        };
        let basis = BlockBasis::new(&sys)?;
        let vel_row = basis.row(&vel);
        let channels = model.channels.len();
        let mut acc_rows = vec![0.0; n * channels];
        let (mut acc_e, mut acc_b) = (vec![0.0; channels], vec![0.0; channels]);
        for (k, channel) in model.channels.iter().enumerate() {
            let mut row = vec![0.0; n];
            for j in 0..mr {
                row[m + j] = basis_cols[(channel.dof, j)];
            }
            let o = basis.row(&row);
            acc_e[k] = o.iter().zip(basis.e()).map(|(a, b)| a * b).sum();
            acc_b[k] = o.iter().zip(basis.b()).map(|(a, b)| a * b).sum();
            for (i, v) in basis.apply_bt(&o).into_iter().enumerate() {
                acc_rows[i * channels + k] = v;
            }
        }
        let mut y_s = vec![0.0; n];
        for i in 0..m {
            y_s[i] = f_t[i] / lambda[i].sqrt();
        }
        let static_z = basis.to_block(&y_s);
        Ok(Self {
            cutoff_hz,
            modes_kept: m,
            modes_decoupled: decoupled,
            modes_total: modes.elastic.len(),
            rigid_kept: r_n,
            rigid_decay: (0..r_n).map(|k| c_red[(m + k, m + k)]).collect(),
            residual_compliance: rho,
            residual_deflection: d_f,
            mean_stiffness: model.mesh.mean_stiffness,
            mesh_damping: model.mesh.damping,
            backlash: model.mesh.backlash,
            teeth_pinion: model.teeth[0],
            lookup: model.mesh.stiffness.clone(),
            basis,
            vel_row,
            acc_rows,
            acc_e,
            acc_b,
            static_z,
            mode_numbers,
        })
    }

    /// A single-degree-of-freedom mesh, m δ̈ + F_m = F with the mesh force F_m of the contact
    /// law (the reference system of the gear dynamics literature, Kahraman and Singh): mass
    /// `mass` (kg), stiffness `lookup` (its mean is the mode's), damping `damping` (N·s/m, the
    /// mesh's: none in free flight), load `force` (N), backlash `backlash` (m). One mode, no
    /// truncated ones, no rigid motion, no output channels; the static state is δ = F / k̄.
    pub fn single_dof(
        mass: f64,
        lookup: MeshStiffnessLookup,
        damping: f64,
        force: f64,
        backlash: f64,
        teeth_pinion: u32,
    ) -> Result<Self, SimError> {
        let kbar = lookup.mean();
        let w = (kbar / mass).sqrt();
        let wt = 1.0 / mass.sqrt();
        let ft = force / mass.sqrt();
        let a0 = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, -damping / mass]);
        let sys = RankOneSystem {
            a0,
            e: DVector::from_vec(vec![0.0, -wt]),
            f: DVector::from_vec(vec![wt / w, 0.0]),
            b0: DVector::from_vec(vec![0.0, ft]),
            d: 0.0,
        };
        let basis = BlockBasis::new(&sys)?;
        let vel_row = basis.row(&[0.0, wt]);
        let static_z = basis.to_block(&[ft / w, 0.0]);
        Ok(Self {
            cutoff_hz: f64::INFINITY,
            modes_kept: 1,
            modes_decoupled: 0,
            modes_total: 1,
            rigid_kept: 0,
            rigid_decay: Vec::new(),
            residual_compliance: 0.0,
            residual_deflection: 0.0,
            mean_stiffness: kbar,
            mesh_damping: damping,
            backlash,
            teeth_pinion,
            lookup,
            basis,
            vel_row,
            acc_rows: Vec::new(),
            acc_e: Vec::new(),
            acc_b: Vec::new(),
            static_z,
            mode_numbers: vec![1],
        })
    }

    /// The block state of this model closest to block state `z` of `other` (a model of the same
    /// design with another set of kept modes): each mode both keep carries its coordinates
    /// over, a mode only this one keeps starts at rest, the rigid velocity is kept.
    pub fn transfer_from(&self, other: &ReducedModel, z: &[f64]) -> Vec<f64> {
        if std::ptr::eq(self, other) || self.mode_numbers == other.mode_numbers {
            return z.to_vec();
        }
        let y = other.basis.from_block(z);
        let (mo, m) = (other.modes_kept, self.modes_kept);
        let mut out = vec![0.0; self.len()];
        let rest = self.basis.from_block(&self.static_z);
        for (j, n) in self.mode_numbers.iter().enumerate() {
            if let Some(i) = other.mode_numbers.iter().position(|k| k == n) {
                out[j] = y[i];
                out[m + j] = y[mo + i];
            } else {
                // At rest at its static deflection.
                out[j] = rest[j];
            }
        }
        for r in 0..self.rigid_kept.min(other.rigid_kept) {
            out[2 * m + r] = y[2 * mo + r];
        }
        self.basis.to_block(&out)
    }

    /// First-order state size.
    pub fn len(&self) -> usize {
        self.basis.len()
    }

    /// True for an empty model (never, once built).
    pub fn is_empty(&self) -> bool {
        self.basis.is_empty()
    }

    /// The block basis.
    pub fn basis(&self) -> &BlockBasis {
        &self.basis
    }

    /// The static state in block coordinates.
    pub fn static_z(&self) -> &[f64] {
        &self.static_z
    }

    /// The mesh stiffness lookup.
    pub fn lookup(&self) -> &MeshStiffnessLookup {
        &self.lookup
    }

    /// One mesh period on `grid`: a segment per piece with κ at its nodes (one-sided at the
    /// jumps).
    pub fn period_map(&self, grid: &PeriodGrid) -> Result<PeriodMap<'_>, SimError> {
        let segments = grid
            .pieces
            .iter()
            .enumerate()
            .map(|(p, piece)| {
                let kappa = (0..=piece.steps)
                    .map(|i| self.kappa_of(grid.stiffness(&self.lookup, p, i)))
                    .collect();
                Segment::new(&self.basis, piece.dt, kappa)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(PeriodMap::new(&self.basis, segments)?)
    }

    /// The share of each coordinate (elastic mode or rigid rotation) in a vector `x` of block
    /// coordinates (complex, e.g. a Floquet eigenvector), largest first. The share of mode j
    /// is its energy ω_j²|q_j|² + |q̇_j|² (mass-normalised; the state holds p_j = ω_j q_j), of
    /// the rigid rotation |ṙ|², divided by the sum.
    pub fn shares(&self, x: &[nalgebra::Complex<f64>]) -> Vec<(ModalCoordinate, f64)> {
        let y = self.basis.from_block_complex(x);
        let m = self.modes_kept;
        let mut out: Vec<(ModalCoordinate, f64)> = (0..m)
            .map(|j| {
                let e = y[j].norm_sqr() + y[m + j].norm_sqr();
                (ModalCoordinate::Mode(self.mode_numbers[j]), e)
            })
            .chain((0..self.rigid_kept).map(|r| (ModalCoordinate::Rigid, y[2 * m + r].norm_sqr())))
            .collect();
        let total: f64 = out
            .iter()
            .map(|(_, e)| e)
            .sum::<f64>()
            .max(f64::MIN_POSITIVE);
        for (_, e) in &mut out {
            *e /= total;
        }
        out.sort_by(|a, b| b.1.total_cmp(&a.1));
        out
    }

    /// κ = k̃/(1 + k̃ρ) for mesh stiffness `k`.
    #[inline]
    pub fn kappa_of(&self, k: f64) -> f64 {
        let kt = k - self.mean_stiffness;
        kt / (1.0 + kt * self.residual_compliance)
    }

    /// The mesh sample of block state `z` with modal deflection `fy` at stiffness `k`.
    #[inline]
    pub fn sample(&self, z: &[f64], fy: f64, k: f64) -> ReducedSample {
        let kt = k - self.mean_stiffness;
        let delta = (fy + self.basis.d()) / (1.0 + kt * self.residual_compliance);
        let vel = crate::sim::floquet::dot(&self.vel_row, z);
        ReducedSample {
            delta,
            stiffness: k,
            force: k * delta + self.mesh_damping * vel,
        }
    }

    /// The row reading the modal mesh velocity w̃ᵀq̇ from block coordinates.
    pub fn velocity_row(&self) -> &[f64] {
        &self.vel_row
    }

    /// The output channels of block state `z` where the coefficient of ê in ż (the mesh's
    /// force term) is `sigma`, written into `out`. [`ReducedModel::accelerations`] is the case
    /// σ = κ (fᵀy + d) of the linear mesh.
    pub fn accelerations_sigma(&self, z: &[f64], sigma: f64, out: &mut [f64]) {
        let c = self.acc_e.len();
        out.fill(0.0);
        for (r, &x) in self.acc_rows.chunks_exact(c).zip(z) {
            for (a, rk) in out.iter_mut().zip(r) {
                *a += rk * x;
            }
        }
        for ((a, e), b) in out.iter_mut().zip(&self.acc_e).zip(&self.acc_b) {
            *a += sigma * e + b;
        }
    }

    /// Number of output channels.
    pub fn channels(&self) -> usize {
        self.acc_e.len()
    }

    /// The output channels (the accelerations of the measurement points, in the model's order)
    /// of block state `z` (modal deflection `fy`, κ), written into `out`.
    pub fn accelerations(&self, z: &[f64], fy: f64, kappa: f64, out: &mut [f64]) {
        self.accelerations_sigma(z, kappa * (fy + self.basis.d()), out);
    }

    /// Modal mesh deflection fᵀy of block state `z`.
    pub fn modal_deflection(&self, z: &[f64]) -> f64 {
        crate::sim::floquet::dot(self.basis.f(), z)
    }
}
