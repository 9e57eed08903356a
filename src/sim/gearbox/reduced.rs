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
//! Outputs: the mesh force F = k δ + c_m w̃ᵀq̇, and the housing accelerations Φ_p q̈ at M1–M4
//! (the quasi-static part adds none). Newmark's average acceleration in these coordinates is
//! the trapezoidal rule of [`crate::sim::floquet`]; with every mode kept the model is the full
//! one in other coordinates.

use nalgebra::{DMatrix, DVector};

use super::model::GearboxModel;
use super::modes::Modes;
use super::newmark::SimError;
use crate::sim::floquet::{BlockBasis, FloquetError, RankOneSystem, Stepper};
use crate::sim::tvms::MeshStiffnessLookup;

impl From<FloquetError> for SimError {
    fn from(e: FloquetError) -> Self {
        SimError::Periodic(e.to_string())
    }
}

/// The highest mesh frequency of a speed range times `factor`: the default modal cut-off, Hz.
pub fn default_cutoff_hz(teeth_pinion: u32, max_speed_rpm: f64, factor: f64) -> f64 {
    factor * f64::from(teeth_pinion) * max_speed_rpm / 60.0
}

/// The reduced model of one design.
#[derive(Debug, Clone)]
pub struct ReducedModel {
    /// Modal cut-off, Hz.
    pub cutoff_hz: f64,
    /// Elastic modes kept.
    pub modes_kept: usize,
    /// Elastic modes of the full model.
    pub modes_total: usize,
    /// Rigid-body velocities kept (coupled by damping).
    pub rigid_kept: usize,
    /// Residual mesh compliance ρ of the truncated modes, m/N.
    pub residual_compliance: f64,
    /// Static mesh deflection carried by the truncated modes, m.
    pub residual_deflection: f64,
    /// Mean mesh stiffness k̄, N/m.
    pub mean_stiffness: f64,
    /// Mesh damping c_m, N·s/m.
    pub mesh_damping: f64,
    /// Pinion teeth.
    pub teeth_pinion: u32,
    lookup: MeshStiffnessLookup,
    basis: BlockBasis,
    /// Row reading the modal mesh velocity w̃ᵀq̇ from block coordinates.
    vel_row: Vec<f64>,
    /// The accelerations at M1…M4 (x, y), a = o·ż with ż = B z + κ(fᵀy + d) ê + b̂, as
    /// a = (Bᵀo)·z + κ(fᵀy + d)(o·ê) + o·b̂: the rows Bᵀo interleaved (8 per coordinate, one
    /// pass over z), and the two constants of each output.
    acc_rows: Vec<[f64; 8]>,
    acc_e: [f64; 8],
    acc_b: [f64; 8],
    /// The static state (mean stiffness, at rest) in block coordinates.
    static_z: Vec<f64>,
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
        let kept: Vec<&super::modes::Mode> = modes
            .elastic
            .iter()
            .filter(|m| m.frequency_hz <= cutoff_hz)
            .collect();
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
        // First-order state y = (q, q̇, ṙ).
        let n = 2 * m + r_n;
        let mut a0 = DMatrix::zeros(n, n);
        for i in 0..m {
            a0[(i, m + i)] = 1.0;
            a0[(m + i, i)] = -lambda[i];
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
            fo[i] = w_t[i];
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
        let mut acc_rows = vec![[0.0; 8]; n];
        let (mut acc_e, mut acc_b) = ([0.0; 8], [0.0; 8]);
        for (k, dof) in model.measurement_dofs.iter().flatten().enumerate() {
            let mut row = vec![0.0; n];
            for j in 0..mr {
                row[m + j] = basis_cols[(*dof, j)];
            }
            let o = basis.row(&row);
            acc_e[k] = o.iter().zip(basis.e()).map(|(a, b)| a * b).sum();
            acc_b[k] = o.iter().zip(basis.b()).map(|(a, b)| a * b).sum();
            for (r, v) in acc_rows.iter_mut().zip(basis.apply_bt(&o)) {
                r[k] = v;
            }
        }
        let mut y_s = vec![0.0; n];
        for i in 0..m {
            y_s[i] = f_t[i] / lambda[i];
        }
        let static_z = basis.to_block(&y_s);
        Ok(Self {
            cutoff_hz,
            modes_kept: m,
            modes_total: modes.elastic.len(),
            rigid_kept: r_n,
            residual_compliance: rho,
            residual_deflection: d_f,
            mean_stiffness: model.mesh.mean_stiffness,
            mesh_damping: model.mesh.damping,
            teeth_pinion: model.teeth[0],
            lookup: model.mesh.stiffness.clone(),
            basis,
            vel_row,
            acc_rows,
            acc_e,
            acc_b,
            static_z,
        })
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

    /// κ at every step of one mesh period of `steps` steps at `speed_rpm`, and k at each.
    pub fn kappa(&self, speed_rpm: f64, steps: usize) -> (Vec<f64>, Vec<f64>) {
        let omega = crate::units::rpm_to_rad_s(speed_rpm);
        let period = 2.0 * std::f64::consts::PI / (omega * f64::from(self.teeth_pinion));
        let dt = period / steps as f64;
        let k: Vec<f64> = (0..steps)
            .map(|i| self.lookup.at(omega * dt * i as f64))
            .collect();
        let kappa = k.iter().map(|&k| self.kappa_of(k)).collect();
        (kappa, k)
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
        let vel: f64 = self.vel_row.iter().zip(z).map(|(a, b)| a * b).sum();
        ReducedSample {
            delta,
            stiffness: k,
            force: k * delta + self.mesh_damping * vel,
        }
    }

    /// Housing accelerations at M1…M4 (x, y) of block state `z` (modal deflection `fy`, κ).
    pub fn accelerations(&self, z: &[f64], fy: f64, kappa: f64) -> [[f64; 2]; 4] {
        let mut acc = [0.0; 8];
        for (r, &x) in self.acc_rows.iter().zip(z) {
            for (a, rk) in acc.iter_mut().zip(r) {
                *a += rk * x;
            }
        }
        let s = kappa * (fy + self.basis.d());
        for ((a, e), b) in acc.iter_mut().zip(&self.acc_e).zip(&self.acc_b) {
            *a += s * e + b;
        }
        [
            [acc[0], acc[1]],
            [acc[2], acc[3]],
            [acc[4], acc[5]],
            [acc[6], acc[7]],
        ]
    }

    /// A stepper at step `dt`.
    pub fn stepper(&self, dt: f64) -> Result<Stepper<'_>, SimError> {
        Ok(Stepper::new(&self.basis, dt)?)
    }

    /// Modal mesh deflection fᵀy of block state `z`.
    pub fn modal_deflection(&self, z: &[f64]) -> f64 {
        self.basis.f().iter().zip(z).map(|(a, b)| a * b).sum()
    }
}
