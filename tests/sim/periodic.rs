//! The reduced model and the periodic (shooting) steady state of the reference gearbox: its
//! time-step convergence on the jump-aware grid, its agreement with long full-model runs, its
//! Floquet margin without the rigid-body rotation, and one answer per speed whatever the range.

use hcr_explorer::sim::gearbox::periodic::{default_grid, reduced_transient};
use hcr_explorer::sim::gearbox::response::fixed_time_run;
use hcr_explorer::sim::gearbox::{
    periodic_steady_state, periodic_steady_state_on, speed_grid, sweep, ReducedModel, RunSettings,
    RunStatus, SteadyMethod, SteadyState,
};

use super::dynamics::design;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// DMF RMS, DMF P-P and the sixteen acceleration figures.
fn figures(s: &SteadyState) -> Vec<f64> {
    let mut v = vec![s.dmf.rms, s.dmf.pp];
    for a in s.accel.iter() {
        v.push(a.rms);
        v.push(a.pp);
    }
    v
}

#[test]
fn dmf_converges_at_second_order_on_the_jump_aware_grid() {
    // The orbit on grids 2, 4, 8 times finer than the default coarse grid, against the
    // Richardson extrapolation from 16 and 32: the error falls by 4 per halving of the step
    // (a uniform grid that straddles the pair-exit jump converges at first order and wanders
    // by several per cent). Three speeds, both designs.
    let s = RunSettings::default();
    for i in [0, 1] {
        let d = design(i);
        for rpm in [2000.0, 5000.0, 12000.0] {
            let red = d.reduced(&s, rpm).unwrap();
            let grid = default_grid(&red, &d.modes, rpm, &s);
            let x: Vec<f64> = [2, 4, 8, 16, 32]
                .iter()
                .map(|&r| {
                    let (ss, _) =
                        periodic_steady_state_on(&red, &d.modes, rpm, &grid, r, false).unwrap();
                    assert_eq!(ss.status, RunStatus::Converged);
                    ss.dmf.rms
                })
                .collect();
            let star = (4.0 * x[4] - x[3]) / 3.0;
            let e: Vec<f64> = x[..3].iter().map(|v| (v - star).abs()).collect();
            for w in e.windows(2) {
                let ratio = w[0] / w[1];
                assert!(
                    (3.0..5.0).contains(&ratio),
                    "{} {rpm} rpm: error ratio {ratio} ({e:?}, x* = {star})",
                    d.name
                );
            }
        }
    }
}

#[test]
fn default_steady_state_is_within_a_fifth_of_a_percent_of_the_step_converged_one() {
    // The default (Floquet on the coarse grid, orbit on the 16× finer one) against the
    // extrapolation from 32× and 64×: DMF and all sixteen acceleration figures, at speeds
    // near the resonances of both designs (the whole sweep is in examples/convergence.rs).
    let s = RunSettings::default();
    for (i, rpm) in [(0, 4000.0), (0, 7700.0), (1, 2000.0), (1, 8000.0)] {
        let d = design(i);
        let red = d.reduced(&s, rpm).unwrap();
        let grid = default_grid(&red, &d.modes, rpm, &s);
        let (ours, _) = periodic_steady_state(&red, &d.modes, rpm, &s, false).unwrap();
        let [a, b] = [32, 64].map(|r| {
            figures(
                &periodic_steady_state_on(&red, &d.modes, rpm, &grid, r, false)
                    .unwrap()
                    .0,
            )
        });
        for (k, o) in figures(&ours).iter().enumerate() {
            let star = (4.0 * b[k] - a[k]) / 3.0;
            assert!(
                rel(*o, star) < 2e-3,
                "{} {rpm} rpm figure {k}: {o} vs step-converged {star}",
                d.name
            );
        }
    }
}

#[test]
fn periodic_reduced_steady_state_matches_long_full_model_runs_within_half_a_percent() {
    // The reduced model's periodic solution against the full model integrated by Newmark for
    // 2 s from the static state (the slowest mesh-coupled mode has decayed by e⁻⁸ by then),
    // then measured over 40 mesh periods, both on the same coarse grid: what is compared is
    // the modal truncation and the shooting, not the time step. DMF RMS and P-P and all eight
    // housing accelerations.
    let s = RunSettings::default();
    for (i, rpm) in [(1, 9000.0), (0, 9000.0)] {
        let d = design(i);
        let red = d.reduced(&s, rpm).unwrap();
        assert!(red.modes_kept < red.modes_total, "a real reduction");
        let grid = default_grid(&red, &d.modes, rpm, &s);
        let (fast, _) = periodic_steady_state_on(&red, &d.modes, rpm, &grid, 1, false).unwrap();
        let long = fixed_time_run(&d.model, &d.static_state, rpm, grid, &s, 2.0, 40).unwrap();
        assert_eq!(fast.status, RunStatus::Converged);
        for (k, (a, b)) in figures(&fast).iter().zip(figures(&long)).enumerate() {
            assert!(
                rel(*a, b) < 5e-3,
                "{} {rpm} rpm figure {k}: periodic {a}, long run {b}",
                d.name
            );
        }
        // Same mean load as the static state.
        assert!(rel(fast.mean_force, d.model.static_mesh_force()) < 1e-3);
    }
}

#[test]
fn full_model_newmark_and_the_all_mode_reduced_model_agree_across_the_stiffness_jumps() {
    // With every mode kept the reduced model is the full model in modal coordinates, and the
    // trapezoidal rule is Newmark's average acceleration: on one jump-aware grid the two runs
    // from the static state must agree to round-off, jumps included. This checks the full
    // model's acceleration jump at each node where a pair enters or leaves contact. "Every
    // mode" leaves out those that neither the mesh nor the load reaches (more than half of
    // them): the housing accelerations agreeing to round-off too checks that they never move.
    let s = RunSettings::default();
    let d = design(0);
    let rpm = 5000.0;
    let red = ReducedModel::new(&d.model, &d.modes, f64::MAX).unwrap();
    assert_eq!(red.modes_kept + red.modes_decoupled, red.modes_total);
    let grid = default_grid(&red, &d.modes, rpm, &s);
    let periods = 30;
    let h = reduced_transient(&red, &grid, periods).unwrap();
    let mut nm =
        hcr_explorer::sim::gearbox::Newmark::new(d.model.system(), grid.clone(), s.newmark)
            .unwrap();
    let mut state = nm.initial_state(d.static_state.u.clone()).unwrap();
    let scale = d.model.static_mesh_force();
    assert!(
        red.modes_decoupled > red.modes_total / 2,
        "{} of {} modes left out",
        red.modes_decoupled,
        red.modes_total
    );
    let dofs: Vec<usize> = d.model.channels.iter().map(|c| c.dof).collect();
    let acc_scale = h
        .channels
        .iter()
        .flatten()
        .fold(0.0f64, |m, a| m.max(a.abs()));
    assert!(acc_scale > 0.0);
    let mut k = 0;
    let mut worst: f64 = 0.0;
    let mut worst_acc: f64 = 0.0;
    let mut compare = |state: &hcr_explorer::sim::gearbox::newmark::State, k: usize| {
        for (c, &dof) in dofs.iter().enumerate() {
            worst_acc = worst_acc.max((state.a[dof] - h.channels[c][k]).abs() / acc_scale);
        }
    };
    for _ in 0..periods * grid.steps() {
        if nm.at_piece_start(&state) {
            let out = nm.node_output(&mut state);
            worst = worst.max((out.force - h.force[k]).abs() / scale);
            compare(&state, k);
            k += 1;
        }
        let out = nm.step(&mut state).unwrap();
        assert_eq!(state.t.to_bits(), h.t[k].to_bits(), "the same node times");
        worst = worst.max((out.force - h.force[k]).abs() / scale);
        compare(&state, k);
        k += 1;
    }
    assert_eq!(k, h.force.len());
    assert!(
        worst < 1e-8,
        "largest difference {worst:e} of the static force"
    );
    assert!(
        worst_acc < 1e-8,
        "largest housing acceleration difference {worst_acc:e} of the largest"
    );
}

#[test]
fn periodic_solution_is_the_limit_of_a_long_reduced_run() {
    let s = RunSettings::default();
    let d = design(1);
    let rpm = 13000.0;
    let red = d.reduced(&s, rpm).unwrap();
    let grid = default_grid(&red, &d.modes, rpm, &s);
    let (ss, h) = periodic_steady_state_on(&red, &d.modes, rpm, &grid, 1, true).unwrap();
    assert_eq!(ss.status, RunStatus::Converged);
    let h = h.unwrap();
    // Long enough for the slowest component (including the rigid rotation's velocity, |μ| per
    // period) to fall below 1e-5.
    let f = ss.floquet.as_ref().unwrap();
    let mu = f.rigid_multiplier.unwrap_or(0.0).max(f.max_multiplier);
    assert!(mu < 1.0);
    let periods = ((1e-5f64).ln() / mu.ln()).ceil() as usize;
    let long = reduced_transient(&red, &grid, periods).unwrap();
    // The recorded period is the long run's last one, node by node (both sides of each jump).
    let n = h.force.len();
    assert_eq!(n, grid.steps() + grid.pieces.len());
    let tail = &long.force[long.force.len() - n..];
    let scale = ss.dmf.pp;
    for (a, b) in h.force.iter().zip(tail) {
        assert!((a - b).abs() < 1e-4 * scale, "{a} vs {b}");
    }
}

#[test]
fn floquet_margin_leaves_out_the_rigid_rotation_and_names_the_mode() {
    // At a stable speed the largest multiplier belongs to the drivetrain's free rotation,
    // damped only by the Rayleigh mass term: ṙ decays as e^{−c_r t} with c_r = φ_rᵀ C φ_r of
    // the mass-normalised rigid mode, so its multiplier over a mesh period T is e^{−c_r T}.
    // It is left out: the margin is the largest of the others.
    let s = RunSettings::default();
    let d = design(1);
    let phi = nalgebra::DVector::from_column_slice(&d.modes.rigid[0].shape);
    let c_r = phi.dot(&(d.model.dense_damping() * &phi));
    for rpm in [1000.0, 5000.0] {
        let red = d.reduced(&s, rpm).unwrap();
        let (ss, _) = periodic_steady_state(&red, &d.modes, rpm, &s, false).unwrap();
        let f = ss.floquet.unwrap();
        let period = d.model.mesh_period(hcr_explorer::units::rpm_to_rad_s(rpm));
        let rigid = f
            .rigid_multiplier
            .expect("the rigid rotation is identified");
        assert!(
            rel(rigid, (-c_r * period).exp()) < 1e-5,
            "{rpm} rpm: rigid {rigid} vs e^(−c_r T) {}",
            (-c_r * period).exp()
        );
        assert!(f.max_multiplier < rigid, "it would have been the largest");
        assert!((f.growth_rate_per_s - f.max_multiplier.ln() / period).abs() < 1e-12);
        assert!(f.mode.contains("mode"), "{}", f.mode);
    }
    // Inside an instability band the margin is above 1 and names a resonance.
    let d = design(0);
    let rpm = 8300.0;
    let red = d.reduced(&s, rpm).unwrap();
    let (ss, _) = periodic_steady_state(&red, &d.modes, rpm, &s, false).unwrap();
    let f = ss.floquet.unwrap();
    assert_eq!(ss.status, RunStatus::Unstable);
    assert!(f.max_multiplier > 1.0 && f.growth_rate_per_s > 0.0);
    assert!(
        f.mode.starts_with("2 × mode") || f.mode.contains(" + "),
        "{}",
        f.mode
    );
}

#[test]
fn one_answer_per_speed_whatever_the_range_of_the_sweep() {
    // The modal basis is chosen by the speed, not by the range asked: the speed alone, a short
    // range ending there, and the whole default range give the same numbers, bit for bit.
    let s = RunSettings::default();
    let d = [design(0)];
    let rpm = 1000.0;
    let alone = &sweep(&d, &[rpm], &s, &|_, _| {})[0].points[0];
    let short = &sweep(&d, &speed_grid(1000.0, 2000.0, 500.0), &s, &|_, _| {})[0].points[0];
    let full = &sweep(&d, &speed_grid(1000.0, 15000.0, 1000.0), &s, &|_, _| {})[0].points[0];
    let red = d[0].reduced(&s, rpm).unwrap();
    let (direct, _) = periodic_steady_state(&red, &d[0].modes, rpm, &s, false).unwrap();
    // The design shares its reduced model between runs (built on the first request, here at
    // another speed with the same basis): the same numbers as one built anew for this speed.
    let cutoff = s.cutoff_hz(&d[0].modes, d[0].model.teeth[0], rpm);
    let fresh = ReducedModel::new(&d[0].model, &d[0].modes, cutoff).unwrap();
    let (anew, _) = periodic_steady_state(&fresh, &d[0].modes, rpm, &s, false).unwrap();
    assert!(std::sync::Arc::ptr_eq(
        &red,
        &d[0].reduced(&s, 2000.0).unwrap()
    ));
    assert_eq!(figures(&anew), figures(&direct));
    for p in [alone, short, full] {
        let p = p.as_ref().unwrap();
        assert_eq!(figures(p), figures(&direct));
        assert_eq!(p.floquet, direct.floquet);
    }
}

#[test]
fn sweep_marks_unstable_speeds_by_their_floquet_multiplier() {
    let s = RunSettings::default();
    let d = [design(0)];
    let speeds = speed_grid(8000.0, 8500.0, 100.0);
    let out = sweep(&d, &speeds, &s, &|_, _| {});
    let mut unstable = 0;
    for p in &out[0].points {
        let p = p.as_ref().unwrap();
        let mu = p.max_multiplier().unwrap();
        assert_eq!(
            p.status == RunStatus::Unstable,
            mu > 1.0,
            "{} rpm: |μ| {mu}",
            p.speed_rpm
        );
        unstable += usize::from(mu > 1.0);
    }
    // The Standard design has an unstable range here (it grows in a long full-model run too).
    assert!(unstable >= 1);
    // The Newmark path still runs on request.
    let nm = RunSettings {
        method: SteadyMethod::Newmark,
        refinement: 1,
        extra_time: 0.05,
        ..RunSettings::default()
    };
    let out = sweep(&d, &[12000.0], &nm, &|_, _| {});
    assert!(out[0].points[0].as_ref().unwrap().floquet.is_none());
}
