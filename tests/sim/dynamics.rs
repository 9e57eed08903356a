//! The finite element gearbox and its time integration against closed forms: the Timoshenko
//! element (cantilever, simply supported beam), the global matrices and their rigid-body modes,
//! Newmark against a damped single-DOF oscillator and its known period error, energy
//! conservation, the static mesh force, ΔK = 0, and bit-identical sweeps.

use std::f64::consts::PI;

use super::common::paper_pairs;
use faer::sparse::{SparseColMat, Triplet};
use hcr_explorer::sim::gearbox::beam::{self, BeamSection};
use hcr_explorer::sim::gearbox::model::{to_dense, MeshElement};
use hcr_explorer::sim::gearbox::modes::generalized_eigen;
use hcr_explorer::sim::gearbox::*;
use hcr_explorer::sim::stiffness::StiffnessOptions;
use hcr_explorer::sim::tvms::{MeshStiffnessLookup, Tvms};
use nalgebra::{DMatrix, DVector};

const STEEL: BeamSection = BeamSection {
    outer_diameter: 0.04,
    inner_diameter: 0.0,
    youngs_modulus: 206e9,
    poisson_ratio: 0.3,
    density: 7850.0,
};

/// Dense K and M of a straight beam of `n` equal elements of total length `len`.
fn beam_matrices(sec: &BeamSection, len: f64, n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let dofs = 6 * (n + 1);
    let mut k = DMatrix::zeros(dofs, dofs);
    let mut m = DMatrix::zeros(dofs, dofs);
    let le = len / n as f64;
    let (ke, me) = (beam::stiffness(sec, le), beam::mass(sec, le));
    for e in 0..n {
        for i in 0..12 {
            for j in 0..12 {
                k[(6 * e + i, 6 * e + j)] += ke[(i, j)];
                m[(6 * e + i, 6 * e + j)] += me[(i, j)];
            }
        }
    }
    (k, m)
}

/// Keeps only the DOFs not in `fixed`.
fn reduce(a: &DMatrix<f64>, fixed: &[usize]) -> DMatrix<f64> {
    let keep: Vec<usize> = (0..a.nrows()).filter(|i| !fixed.contains(i)).collect();
    DMatrix::from_fn(keep.len(), keep.len(), |i, j| a[(keep[i], keep[j])])
}

#[test]
fn cantilever_tip_deflection_with_bending_and_shear_is_exact() {
    // A short, thick cantilever (L/d = 2.5) where shear matters: δ = PL³/(3EI) + PL/(κGA),
    // in both bending planes, for 1 and 7 elements (the Timoshenko element is exact for end
    // loads). Axial PL/(EA) and torsion TL/(GJ) too.
    let sec = BeamSection {
        outer_diameter: 0.04,
        inner_diameter: 0.015,
        ..STEEL
    };
    let len: f64 = 0.1;
    let (e, i, a) = (sec.youngs_modulus, sec.second_moment(), sec.area());
    let (g, kappa) = (sec.shear_modulus(), sec.shear_coefficient());
    let p = 1000.0;
    let bend = p * len.powi(3) / (3.0 * e * i) + p * len / (kappa * g * a);
    assert!(
        p * len / (kappa * g * a) > 0.05 * bend,
        "shear must matter in this case"
    );
    for n in [1, 7] {
        let (k, _) = beam_matrices(&sec, len, n);
        let kr = reduce(&k, &[0, 1, 2, 3, 4, 5]);
        let tip = 6 * n - 6;
        for (dof, want) in [
            (0, bend),
            (1, bend),
            (2, p * len / (e * a)),
            (5, p * len / (g * sec.polar_moment())),
        ] {
            let mut f = DVector::zeros(kr.nrows());
            f[tip + dof] = p;
            let u = kr.clone().lu().solve(&f).unwrap();
            assert!(
                (u[tip + dof] - want).abs() / want < 1e-10,
                "n={n} dof={dof}"
            );
        }
        // Sign convention: a +x tip load turns the tip about +y, a +y load about −x.
        let mut f = DVector::zeros(kr.nrows());
        f[tip] = p;
        let u = kr.clone().lu().solve(&f).unwrap();
        assert!(u[tip + 4] > 0.0);
        let mut f = DVector::zeros(kr.nrows());
        f[tip + 1] = p;
        let u = kr.lu().solve(&f).unwrap();
        assert!(u[tip + 3] < 0.0);
    }
}

/// First bending frequencies of a simply supported Timoshenko beam (rad/s): the lower root of
/// (ρAω² − κGAk²)(ρIω² − EIk² − κGA) = (κGAk)², k = jπ/L.
fn timoshenko_pinned_frequency(sec: &BeamSection, len: f64, j: usize) -> f64 {
    let (e, i, a, rho) = (
        sec.youngs_modulus,
        sec.second_moment(),
        sec.area(),
        sec.density,
    );
    let kga = sec.shear_coefficient() * sec.shear_modulus() * a;
    let k = j as f64 * PI / len;
    // Quadratic in x = ω²: (ρA)(ρI) x² − [ρA(EIk² + κGA) + ρI κGA k²] x + κGA k² EI k² = 0.
    let qa = rho * a * rho * i;
    let qb = -(rho * a * (e * i * k * k + kga) + rho * i * kga * k * k);
    let qc = kga * k * k * e * i * k * k;
    let x = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    x.sqrt()
}

#[test]
fn simply_supported_beam_frequencies_converge_to_timoshenko_theory() {
    // L/d = 5: shear and rotary inertia lower the frequencies visibly below Euler–Bernoulli.
    let sec = STEEL;
    let len = 0.2;
    let mut last_err = [f64::INFINITY; 3];
    let mut last_got = [0.0; 3];
    for n in [4, 8, 16, 32] {
        let (k, m) = beam_matrices(&sec, len, n);
        // Pin both ends in x (θy free); clamp y so that only xz bending is pinned–pinned.
        let end = 6 * n;
        let fixed = [0, 1, 2, 3, 5, end, end + 1, end + 3];
        let (kr, mr) = (reduce(&k, &fixed), reduce(&m, &fixed));
        let (lambda, _) = generalized_eigen(&kr, &mr).unwrap();
        let omegas: Vec<f64> = lambda.iter().map(|l| l.max(0.0).sqrt()).collect();
        for j in 1..=3 {
            let want = timoshenko_pinned_frequency(&sec, len, j);
            let got = omegas
                .iter()
                .copied()
                .min_by(|a, b| (a - want).abs().total_cmp(&(b - want).abs()))
                .unwrap();
            let err = (got - want).abs() / want;
            // Monotone convergence, at second order once in the asymptotic range: the error
            // drops by ≥ 3.7 per halving of the element length from 8 to 16 to 32 elements.
            let factor = if n >= 16 { 3.7 } else { 1.0 };
            assert!(
                err * factor < last_err[j - 1],
                "n={n} j={j}: {err} after {}",
                last_err[j - 1]
            );
            if n == 32 {
                // Richardson extrapolation of the last two meshes lands on the theory.
                let extrapolated = got + (got - last_got[j - 1]) / 3.0;
                let e = (extrapolated - want).abs() / want;
                assert!(e < 1e-4, "j={j}: extrapolated error {e}");
            }
            last_err[j - 1] = err;
            last_got[j - 1] = got;
        }
    }
    assert!(last_err.iter().all(|e| *e < 2e-3), "{last_err:?}");
    // And the theory itself: below Euler–Bernoulli (j π / L)² √(EI/ρA) for this stubby beam.
    let eb = (PI / len).powi(2)
        * (sec.youngs_modulus * sec.second_moment() / (sec.density * sec.area())).sqrt();
    assert!(timoshenko_pinned_frequency(&sec, len, 1) < 0.99 * eb);
}

#[test]
fn free_shaft_has_six_rigid_body_modes() {
    let (k, m) = beam_matrices(&STEEL, 0.3, 12);
    let (lambda, _) = generalized_eigen(&k, &m).unwrap();
    let lmax = lambda.iter().cloned().fold(0.0, f64::max);
    let zero = lambda.iter().filter(|l| l.abs() < 1e-10 * lmax).count();
    assert_eq!(zero, 6, "{:?}", &lambda[..8]);
    assert!(lambda[6] > 1e-6 * lmax);
}

pub fn design(i: usize) -> PreparedDesign {
    let pair = paper_pairs()[i].clone();
    let t = Tvms::compute(&pair, &StiffnessOptions::default(), 128).unwrap();
    let model = GearboxModel::new(&GearboxSpec::reference(), &pair, t.lookup()).unwrap();
    PreparedDesign::new(["Standard", "HCR"][i], model).unwrap()
}

#[test]
fn gearbox_matrices_are_symmetric_semidefinite_with_one_rigid_mode() {
    let d = design(0);
    let model = &d.model;
    assert_eq!(model.len(), 26 * 6 + 4 * 3);
    let k = model.dense_stiffness(model.mesh.mean_stiffness);
    let m = model.dense_mass();
    let c = model.dense_damping();
    for a in [&k, &m, &c] {
        let asym = (a - a.transpose()).abs().max();
        assert!(asym <= 1e-12 * a.abs().max(), "asymmetry {asym}");
    }
    let eig = k.clone().symmetric_eigenvalues();
    let kmax = eig.max();
    assert!(
        eig.min() > -1e-9 * kmax,
        "K must be positive semi-definite: {}",
        eig.min()
    );
    // Exactly one rigid-body mode: the drivetrain's rotation, pinion against gear as
    // θz₂ / θz₁ = −r_b1 / r_b2, everything else still.
    assert_eq!(d.modes.rigid.len(), 1);
    let phi = &d.modes.rigid[0].shape;
    let p = model.dofs.shaft(model.gear_nodes[0], Dof::Rz);
    let g = model.dofs.shaft(model.gear_nodes[1], Dof::Rz);
    let ratio = phi[g] / phi[p];
    let want = -model.base_radii[0] / model.base_radii[1];
    assert!(
        (ratio - want).abs() < 1e-6 * want.abs(),
        "{ratio} vs {want}"
    );
    let x = model.dofs.shaft(model.gear_nodes[0], Dof::X);
    assert!(phi[x].abs() < 1e-9 * phi[p].abs() * model.base_radii[0]);
    // The modes are M-orthonormal and satisfy K φ = ω² M φ.
    let mode = &d.modes.elastic[10];
    let phi = DVector::from_column_slice(&mode.shape);
    let w2 = (2.0 * PI * mode.frequency_hz).powi(2);
    let res = (&k * &phi - w2 * (&m * &phi)).norm() / (w2 * (&m * &phi).norm());
    assert!(res < 1e-8, "{res}");
    assert!(((phi.transpose() * &m * &phi)[0] - 1.0).abs() < 1e-9);
    // Sparse and dense agree (one DOF map).
    assert_eq!(to_dense(&model.stiffness).nrows(), model.len());
}

#[test]
fn static_mesh_force_equals_torque_over_base_radius() {
    for i in 0..2 {
        let d = design(i);
        let want = 200.0 / d.model.base_radii[0];
        let s = &d.static_state;
        assert!(
            (s.mesh_force - want).abs() / want < 1e-9,
            "{} vs {want}",
            s.mesh_force
        );
        assert!((s.deflection - want / d.model.mesh.mean_stiffness).abs() < 1e-15);
        // The static solution balances the loads: K̄ u = f.
        let k = d.model.dense_stiffness(d.model.mesh.mean_stiffness);
        let r = &k * DVector::from_column_slice(&s.u) - DVector::from_column_slice(&d.model.force);
        assert!(r.norm() < 1e-9 * 338.9, "{}", r.norm());
    }
}

#[test]
fn modes_report_the_mesh_mode_and_critical_speeds() {
    let d = design(0);
    // A mode that stores most of its strain energy in the mesh: the pinion-gear torsional mode,
    // near √(k̄ / m_eq) / 2π.
    let m = &d.model.mesh;
    let f_est = (m.mean_stiffness / m.equivalent_mass).sqrt() / (2.0 * PI);
    let mesh_mode = d
        .modes
        .elastic
        .iter()
        .max_by(|a, b| a.label.mesh_strain.total_cmp(&b.label.mesh_strain))
        .unwrap();
    assert!(mesh_mode.label.mesh_strain > 0.4);
    assert!((mesh_mode.frequency_hz / f_est - 1.0).abs() < 0.3);
    for mode in &d.modes.elastic {
        let l = mode.label;
        let ke = l.lateral[0]
            + l.lateral[1]
            + l.axial[0]
            + l.axial[1]
            + l.torsional[0]
            + l.torsional[1]
            + l.housing;
        assert!(
            (ke - 1.0).abs() < 1e-9,
            "kinetic energy shares sum to one: {ke}"
        );
        assert!((0.0..=1.0).contains(&l.mesh_strain));
    }
    let crit = d.modes.critical_speeds(36, 1000.0, 15000.0, 3, 0.05);
    let first = crit
        .iter()
        .find(|c| c.harmonic == 1 && c.frequency_hz == mesh_mode.frequency_hz);
    let c = first.expect("the mesh mode's first-harmonic critical speed is in range");
    assert!((c.speed_rpm - 60.0 * mesh_mode.frequency_hz / 36.0).abs() < 1e-9);
}

/// A single-DOF system m ẍ + c ẋ + k x = f through the gearbox's Newmark integrator: the "mesh"
/// element acts on DOF 0 with constant stiffness k.
struct Sdof {
    mass: SparseColMat<usize, f64>,
    zero: SparseColMat<usize, f64>,
    damping: SparseColMat<usize, f64>,
    mesh: MeshElement,
    force: Vec<f64>,
}

impl Sdof {
    fn new(m: f64, c: f64, k: f64) -> Self {
        let one = |v: f64| {
            SparseColMat::try_new_from_triplets(1, 1, &[Triplet::new(0usize, 0usize, v)]).unwrap()
        };
        let mut v = [0.0; 12];
        v[0] = 1.0;
        Self {
            mass: one(m),
            zero: one(0.0),
            damping: one(c),
            mesh: MeshElement {
                dofs: [0; 12],
                v,
                stiffness: MeshStiffnessLookup::constant(k, 1.0, 1.0),
                mean_stiffness: k,
                damping: 0.0,
                equivalent_mass: m,
                backlash: 0.0,
            },
            force: vec![0.0],
        }
    }
    fn system(&self) -> LinearSystem<'_> {
        LinearSystem {
            mass: &self.mass,
            stiffness: &self.zero,
            damping: &self.damping,
            mesh: &self.mesh,
            force: &self.force,
            contact: ContactLaw::Linear,
        }
    }
}

#[test]
fn newmark_period_error_of_the_average_acceleration_rule() {
    // Undamped free vibration: the trapezoidal rule keeps the amplitude and turns ω into
    // ω̄ with ω̄Δt = 2 atan(ωΔt/2), so T̄/T = (ωΔt/2) / atan(ωΔt/2).
    let (m, k): (f64, f64) = (2.0, 800.0);
    let w = (k / m).sqrt();
    let sdof = Sdof::new(m, 0.0, k);
    for steps_per_period in [10.0, 20.0, 40.0] {
        let dt = 2.0 * PI / w / steps_per_period;
        let grid = PeriodGrid::uniform(&sdof.mesh.stiffness, 1.0, dt, 1);
        let mut nm =
            Newmark::new(sdof.system(), grid, NewmarkParams::AVERAGE_ACCELERATION).unwrap();
        let mut s = nm.initial_state(vec![1e-3]).unwrap();
        let mut crossings = vec![];
        let mut amp: f64 = 0.0;
        for _ in 0..(steps_per_period as usize * 50) {
            let (t0, x0) = (s.t, s.u[0]);
            nm.step(&mut s).unwrap();
            amp = amp.max(s.u[0].abs());
            if x0 > 0.0 && s.u[0] <= 0.0 {
                crossings.push(t0 + (s.t - t0) * x0 / (x0 - s.u[0]));
            }
        }
        // Zero crossings interpolated linearly: average over 49 periods.
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let h = w * dt / 2.0;
        let want = 2.0 * PI / w * h / h.atan();
        assert!(
            (period - want).abs() / want < 2e-4,
            "{steps_per_period}: {period} vs {want}"
        );
        // No numerical damping: the amplitude stays (to the sampling of the peak).
        assert!((amp - 1e-3).abs() < 1e-3 * 0.06);
    }
}

#[test]
fn newmark_matches_the_damped_oscillator_under_harmonic_force() {
    // m ẍ + c ẋ + k x = F₀ sin Ωt: steady amplitude F₀ / √((k − mΩ²)² + (cΩ)²).
    let (m, k, zeta): (f64, f64, f64) = (1.5, 6.0e4, 0.05);
    let wn = (k / m).sqrt();
    let c = 2.0 * zeta * (k * m).sqrt();
    let sdof = Sdof::new(m, c, k);
    let f0 = 10.0;
    for ratio in [0.5, 1.0, 1.6] {
        let big_w = ratio * wn;
        let want = f0 / ((k - m * big_w * big_w).powi(2) + (c * big_w).powi(2)).sqrt();
        let dt = 2.0 * PI / big_w / 400.0;
        let grid = PeriodGrid::uniform(&sdof.mesh.stiffness, 1.0, dt, 1);
        let mut nm =
            Newmark::new(sdof.system(), grid, NewmarkParams::AVERAGE_ACCELERATION).unwrap();
        let mut s = nm.initial_state(vec![0.0]).unwrap();
        // Transients decay as e^(−ζ ω_n t): run 30 time constants, then measure 5 periods.
        let settle = 30.0 / (zeta * wn);
        let mut peak: f64 = 0.0;
        while s.t < settle + 5.0 * 2.0 * PI / big_w {
            let t1 = s.t + dt;
            nm.step_forced(&mut s, Some(&[f0 * (big_w * t1).sin()]))
                .unwrap();
            if s.t > settle {
                peak = peak.max(s.u[0].abs());
            }
        }
        // O(Δt²) integration and peak sampling at 400 steps per period: 1e-3.
        assert!(
            (peak - want).abs() / want < 1e-3,
            "Ω/ω = {ratio}: {peak} vs {want}"
        );
    }
}

/// The reference gearbox with every damper removed and no load.
fn undamped_spec() -> GearboxSpec {
    let mut spec = GearboxSpec::reference();
    spec.mesh_damping_ratio = 0.0;
    spec.rayleigh_damping_ratio = 0.0;
    spec.input_torque = 0.0;
    for s in &mut spec.shafts {
        for b in &mut s.bearings {
            b.damping = [0.0; 6];
        }
    }
    if let Housing::Pedestals { damping, .. } = &mut spec.housing {
        *damping = 0.0;
    }
    spec
}

#[test]
fn undamped_linear_gearbox_conserves_energy() {
    // With C = 0, f = 0 and constant K, the average-acceleration rule conserves
    // E = ½ vᵀ M v + ½ uᵀ K u exactly (up to round-off and the linear solves).
    let pair = paper_pairs()[0].clone();
    let lookup = MeshStiffnessLookup::constant(6.6e8, pair.base_pitch, pair.pinion().base_radius);
    let model = GearboxModel::new(&undamped_spec(), &pair, lookup).unwrap();
    let k = model.dense_stiffness(6.6e8);
    let m = model.dense_mass();
    let energy = |s: &State| {
        let u = DVector::from_column_slice(&s.u);
        let v = DVector::from_column_slice(&s.v);
        0.5 * (v.transpose() * &m * &v)[0] + 0.5 * (u.transpose() * &k * &u)[0]
    };
    // Start from a lateral and torsional offset of the pinion.
    let mut u0 = vec![0.0; model.len()];
    u0[model.dofs.shaft(model.gear_nodes[0], Dof::X)] = 1e-5;
    u0[model.dofs.shaft(model.gear_nodes[0], Dof::Rz)] = 2e-4;
    let grid = PeriodGrid::uniform(&model.mesh.stiffness, 1000.0, 2e-6, 1);
    let mut nm = Newmark::new(model.system(), grid, NewmarkParams::AVERAGE_ACCELERATION).unwrap();
    let mut s = nm.initial_state(u0).unwrap();
    let e0 = energy(&s);
    let mut worst: f64 = 0.0;
    for i in 0..20_000 {
        nm.step(&mut s).unwrap();
        if i % 97 == 0 {
            worst = worst.max((energy(&s) - e0).abs() / e0);
        }
    }
    assert!(worst < 1e-9, "relative energy drift {worst:e}");
}

#[test]
fn constant_mesh_stiffness_gives_no_dynamic_mesh_force() {
    // ΔK = 0: the only excitation is gone, so once the start-up transient has decayed the DMF
    // vanishes. Start from a state 10 % off the static one so that there is a transient.
    let pair = paper_pairs()[0].clone();
    let lookup = MeshStiffnessLookup::constant(6.6e8, pair.base_pitch, pair.pinion().base_radius);
    let model = GearboxModel::new(&GearboxSpec::reference(), &pair, lookup).unwrap();
    let d = PreparedDesign::new("constant", model).unwrap();
    let mut perturbed = d.static_state.clone();
    for u in &mut perturbed.u {
        *u *= 1.1;
    }
    // A decaying transient settles once its block-to-block change is below the tolerance of a
    // negligible force (1e-6 of the static load); that takes about 3 s of simulated time here.
    let settings = RunSettings {
        extra_time: 4.0,
        refinement: 1,
        ..RunSettings::default()
    };
    let (ss, _) = steady_state(&d.model, &d.modes, &perturbed, 8000.0, &settings, false).unwrap();
    assert_eq!(ss.status, RunStatus::Converged);
    let f_static = d.model.static_mesh_force();
    assert!(ss.dmf.rms < 1e-4 * f_static, "{}", ss.dmf.rms);
    assert!((ss.mean_force - f_static).abs() < 1e-4 * f_static);
    // The same gearbox with the real k(θ) has a DMF of tens of per cent of the static force.
    let real = design(0);
    let (r, _) = steady_state(
        &real.model,
        &real.modes,
        &real.static_state,
        8000.0,
        &RunSettings {
            refinement: 1,
            ..RunSettings::default()
        },
        false,
    )
    .unwrap();
    assert!(r.dmf.rms > 0.05 * f_static);
}

#[test]
fn sweeps_are_bit_identical_from_run_to_run() {
    let d = [design(0), design(1)];
    let speeds = [2000.0, 9000.0, 14000.0];
    let settings = RunSettings {
        extra_time: 0.05,
        ..RunSettings::default()
    };
    let a = sweep(&d, &speeds, &settings, &|_, _| {});
    let b = sweep(&d, &speeds, &settings, &|_, _| {});
    assert_eq!(a.len(), 2);
    for (x, y) in a.iter().zip(&b) {
        for (p, q) in x.points.iter().zip(&y.points) {
            let (p, q) = (p.as_ref().unwrap(), q.as_ref().unwrap());
            assert_eq!(p.dmf.rms.to_bits(), q.dmf.rms.to_bits());
            assert_eq!(p.dmf.pp.to_bits(), q.dmf.pp.to_bits());
            assert_eq!(p.accel[7].rms.to_bits(), q.accel[7].rms.to_bits());
            assert_eq!(p.periods, q.periods);
        }
    }
}

#[test]
fn nonlinear_contact_has_no_mesh_force_while_the_teeth_are_apart() {
    // docs/nonlinear.md: with `contact = nonlinear` the mesh force is zero in free flight,
    // −b ≤ δ ≤ 0. Near the main mesh resonance δ does go negative; the linear model then pulls
    // the teeth together.
    let pair = paper_pairs()[0].clone();
    let t = Tvms::compute(&pair, &StiffnessOptions::default(), 128).unwrap();
    let mut spec = GearboxSpec::reference();
    let linear = GearboxModel::new(&spec, &pair, t.lookup()).unwrap();
    spec.contact = ContactLaw::Nonlinear;
    let nonlinear = GearboxModel::new(&spec, &pair, t.lookup()).unwrap();
    let d_lin = PreparedDesign::new("linear", linear).unwrap();
    let d_nl = PreparedDesign::new("nonlinear", nonlinear).unwrap();
    let omega = hcr_explorer::units::rpm_to_rad_s(7500.0);
    let tol = 1e-3 * d_lin.static_state.deflection;
    let mut apart = [0usize; 2];
    let mut pulling = [0usize; 2];
    for (k, d) in [&d_lin, &d_nl].into_iter().enumerate() {
        let grid = PeriodGrid::new(&d.model.mesh.stiffness, omega, 64);
        let mut nm = Newmark::new(d.model.system(), grid, NewmarkParams::default()).unwrap();
        let mut s = nm.initial_state(d.static_state.u.clone()).unwrap();
        for _ in 0..64 * 3000 {
            let out = nm.step(&mut s).unwrap();
            // Free flight: −b < δ < 0 (away from both thresholds by the tolerance).
            let b = d.model.mesh.backlash;
            if out.delta < -tol && out.delta > -b + tol {
                apart[k] += 1;
                pulling[k] += usize::from(out.force != 0.0);
            }
            if k == 1 && out.separated && out.delta > -b + tol {
                assert_eq!(out.force, 0.0);
                // Separated while δ < 0, or grazing (δ = 0 to within 0.1 % of the static δ).
                assert!(out.delta < tol, "δ = {}", out.delta);
            }
        }
    }
    assert!(
        apart[0] > 0 && pulling[0] == apart[0],
        "the linear model pulls while apart"
    );
    assert!(apart[1] > 0, "the teeth do separate at this speed");
    assert_eq!(pulling[1], 0, "no mesh force while apart");
}
