//! Undamped natural frequencies and mode shapes at the mean mesh stiffness, their energy labels,
//! and the speeds at which mesh harmonics meet them.
//!
//! K φ = ω² M φ is solved as a standard symmetric problem: with M = L Lᵀ (Cholesky),
//! (L⁻¹ K L⁻ᵀ) y = ω² y and φ = L⁻ᵀ y, so that φᵀ M φ = 1. Modes with ω² below a tolerance
//! relative to the largest are rigid-body modes and are reported apart.
//!
//! Labels: the kinetic energy share of DOF i is φ_i (M φ)_i (the shares sum to φᵀ M φ = 1),
//! summed over lateral (x, y, θx, θy), axial (z) and torsional (θz) DOFs of each shaft and over
//! the housing. The mesh strain energy share is k̄ (vᵀ φ)² / ω².
//!
//! The h-th mesh harmonic at pinion speed n (rpm) has frequency h z₁ n / 60, so it meets a mode
//! at f_i when n = 60 f_i / (h z₁): the predicted critical speeds.

use nalgebra::{DMatrix, SymmetricEigen};

use super::model::{DofKind, GearboxModel, ShaftId};

/// The energy make-up of a mode, each share in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct ModeLabel {
    /// Lateral kinetic energy share, [input, output].
    pub lateral: [f64; 2],
    /// Axial kinetic energy share, [input, output].
    pub axial: [f64; 2],
    /// Torsional kinetic energy share, [input, output].
    pub torsional: [f64; 2],
    /// Housing (pedestals) kinetic energy share.
    pub housing: f64,
    /// Share of the strain energy stored in the mesh.
    pub mesh_strain: f64,
}

impl ModeLabel {
    /// A short description: the dominant kind of motion.
    pub fn describe(&self) -> String {
        let lat = self.lateral[0] + self.lateral[1];
        let tor = self.torsional[0] + self.torsional[1];
        let ax = self.axial[0] + self.axial[1];
        let mut parts = [
            (lat, "lateral"),
            (tor, "torsional"),
            (ax, "axial"),
            (self.housing, "housing"),
        ];
        parts.sort_by(|a, b| b.0.total_cmp(&a.0));
        let main = parts[0];
        let which = |v: [f64; 2]| {
            if v[0] > 2.0 * v[1] {
                " (input shaft)"
            } else if v[1] > 2.0 * v[0] {
                " (output shaft)"
            } else {
                " (both shafts)"
            }
        };
        let shaft = match main.1 {
            "lateral" => which(self.lateral),
            "torsional" => which(self.torsional),
            "axial" => which(self.axial),
            _ => "",
        };
        if parts[1].0 > 0.2 {
            format!("{}{} + {}", main.1, shaft, parts[1].1)
        } else {
            format!("{}{}", main.1, shaft)
        }
    }
}

/// One mode.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Mass-normalised shape φ (φᵀ M φ = 1).
    #[serde(skip)]
    pub shape: Vec<f64>,
    /// Energy labels.
    pub label: ModeLabel,
    /// Modal damping ratio ζ = φᵀ C φ / (2 ω) (the proportional-damping estimate).
    pub damping_ratio: f64,
}

/// The modal analysis of a gearbox at its mean mesh stiffness.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Modes {
    /// Rigid-body modes (ω ≈ 0).
    pub rigid: Vec<Mode>,
    /// Elastic modes, ascending.
    pub elastic: Vec<Mode>,
}

/// Why the eigenproblem failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModesError {
    /// M is not positive definite: some DOF has no mass.
    #[error("the mass matrix is not positive definite: a DOF has no mass or inertia")]
    MassNotDefinite,
}

/// K x = λ M x for dense symmetric K and symmetric positive definite M: (λ ascending, Φ with
/// Φᵀ M Φ = I in its columns).
pub fn generalized_eigen(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), ModesError> {
    let chol = m.clone().cholesky().ok_or(ModesError::MassNotDefinite)?;
    let l = chol.l();
    // A = L⁻¹ K L⁻ᵀ.
    let linv_k = l
        .solve_lower_triangular(k)
        .ok_or(ModesError::MassNotDefinite)?;
    let a = l
        .solve_lower_triangular(&linv_k.transpose())
        .ok_or(ModesError::MassNotDefinite)?;
    let a = (&a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let lt = l.transpose();
    let mut phi = DMatrix::zeros(k.nrows(), order.len());
    let mut lambdas = Vec::with_capacity(order.len());
    for (c, &i) in order.iter().enumerate() {
        let y = eig.eigenvectors.column(i).clone_owned();
        let x = lt
            .solve_upper_triangular(&y)
            .ok_or(ModesError::MassNotDefinite)?;
        phi.set_column(c, &x);
        lambdas.push(eig.eigenvalues[i]);
    }
    Ok((lambdas, phi))
}

impl Modes {
    /// The modes of `model` at its mean mesh stiffness.
    pub fn compute(model: &GearboxModel) -> Result<Self, ModesError> {
        let m = model.dense_mass();
        let damping = model.dense_damping();
        let k = model.dense_stiffness(model.mesh.mean_stiffness);
        let (lambdas, phi) = generalized_eigen(&k, &m)?;
        let lmax = lambdas.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        // Rigid modes: ω² at round-off level relative to the stiffest mode.
        let tol = lmax * 1e-10;
        let mut rigid = Vec::new();
        let mut elastic = Vec::new();
        for (c, &lambda) in lambdas.iter().enumerate() {
            let shape: Vec<f64> = phi.column(c).iter().copied().collect();
            let mphi = &m * phi.column(c);
            let mut label = ModeLabel::default();
            for (i, (&p, &mp)) in shape.iter().zip(mphi.iter()).enumerate() {
                let e = p * mp;
                match model.dofs.kind(i) {
                    DofKind::Lateral(ShaftId(s)) => label.lateral[s] += e,
                    DofKind::Axial(ShaftId(s)) => label.axial[s] += e,
                    DofKind::Torsional(ShaftId(s)) => label.torsional[s] += e,
                    DofKind::Housing => label.housing += e,
                }
            }
            let delta = model.mesh.deflection(&shape);
            let omega2 = lambda.max(0.0);
            label.mesh_strain = if omega2 > tol {
                (model.mesh.mean_stiffness * delta * delta / omega2).min(1.0)
            } else {
                0.0
            };
            let cphi = &damping * phi.column(c);
            let modal_c = phi.column(c).dot(&cphi);
            let omega = omega2.sqrt();
            let mode = Mode {
                frequency_hz: omega / (2.0 * std::f64::consts::PI),
                damping_ratio: if omega2 > tol {
                    modal_c / (2.0 * omega)
                } else {
                    0.0
                },
                shape,
                label,
            };
            if lambda.abs() <= tol {
                rigid.push(mode);
            } else {
                elastic.push(mode);
            }
        }
        Ok(Self { rigid, elastic })
    }

    /// The critical speeds in [`min_rpm`, `max_rpm`] where harmonic 1…`harmonics` of the mesh
    /// frequency meets an elastic mode with at least `min_mesh_share` of its strain energy in the
    /// mesh, sorted by speed.
    pub fn critical_speeds(
        &self,
        teeth_pinion: u32,
        min_rpm: f64,
        max_rpm: f64,
        harmonics: u32,
        min_mesh_share: f64,
    ) -> Vec<CriticalSpeed> {
        let mut out = Vec::new();
        for (index, mode) in self.elastic.iter().enumerate() {
            if mode.label.mesh_strain < min_mesh_share {
                continue;
            }
            for h in 1..=harmonics {
                let rpm = 60.0 * mode.frequency_hz / (f64::from(h) * f64::from(teeth_pinion));
                if (min_rpm..=max_rpm).contains(&rpm) {
                    out.push(CriticalSpeed {
                        speed_rpm: rpm,
                        harmonic: h,
                        mode: index + 1,
                        frequency_hz: mode.frequency_hz,
                        mesh_strain: mode.label.mesh_strain,
                    });
                }
            }
        }
        out.sort_by(|a, b| a.speed_rpm.total_cmp(&b.speed_rpm));
        out
    }
}

/// A speed at which a mesh harmonic meets a mode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CriticalSpeed {
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// Mesh harmonic (1, 2, 3).
    pub harmonic: u32,
    /// Elastic mode number (1-based).
    pub mode: usize,
    /// Its natural frequency, Hz.
    pub frequency_hz: f64,
    /// Its mesh strain energy share.
    pub mesh_strain: f64,
}

impl Modes {
    /// The slowest decay rate ζω (1/s) among elastic modes with at least `min_mesh_share` of
    /// their strain energy in the mesh: what the mesh excites and how long it rings.
    pub fn slowest_decay_rate(&self, min_mesh_share: f64) -> Option<f64> {
        self.elastic
            .iter()
            .filter(|m| m.label.mesh_strain >= min_mesh_share)
            .map(|m| m.damping_ratio * 2.0 * std::f64::consts::PI * m.frequency_hz)
            .filter(|r| *r > 0.0)
            .min_by(f64::total_cmp)
    }

    /// The highest natural frequency among elastic modes with at least `min_mesh_share` of their
    /// strain energy in the mesh, Hz.
    pub fn highest_mesh_frequency(&self, min_mesh_share: f64) -> Option<f64> {
        self.elastic
            .iter()
            .filter(|m| m.label.mesh_strain >= min_mesh_share)
            .map(|m| m.frequency_hz)
            .max_by(f64::total_cmp)
    }
}
