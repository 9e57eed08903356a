//! The reduced model and the periodic (shooting) steady state of the reference gearbox against
//! the full model and against long runs.

use hcr_explorer::sim::gearbox::periodic::reduced_transient;
use hcr_explorer::sim::gearbox::response::fixed_time_run;
use hcr_explorer::sim::gearbox::{
    periodic_steady_state, speed_grid, sweep, RunSettings, RunStatus, SteadyMethod,
};

use super::dynamics::design;

fn rms_pp(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let rms = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt();
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    (rms, hi - lo)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn periodic_reduced_steady_state_matches_long_full_model_runs_within_half_a_percent() {
    // The default path (reduced model, shooting) against the full model integrated by Newmark
    // for 2 s from the static state (the slowest mesh-coupled mode has decayed by e⁻⁸ by then),
    // then measured over 40 mesh periods: DMF RMS and P-P and all eight housing accelerations.
    let s = RunSettings::default();
    for (i, rpm) in [(1, 9000.0), (0, 9000.0)] {
        let d = design(i);
        let red = d.reduced(&s, 15000.0).unwrap();
        assert!(red.modes_kept < red.modes_total, "a real reduction");
        let (fast, _) = periodic_steady_state(&red, &d.modes, rpm, &s, false).unwrap();
        let long = fixed_time_run(&d.model, &d.modes, &d.static_state, rpm, &s, 2.0, 40).unwrap();
        assert_eq!(fast.status, RunStatus::Converged);
        let mut pairs = vec![
            ("DMF RMS", fast.dmf.rms, long.dmf.rms),
            ("DMF P-P", fast.dmf.pp, long.dmf.pp),
        ];
        for (p, (a, b)) in fast.accel.iter().zip(&long.accel).enumerate() {
            for (axis, (x, y)) in a.iter().zip(b).enumerate() {
                pairs.push((["x RMS", "y RMS"][axis], x.rms, y.rms));
                pairs.push((["x P-P", "y P-P"][axis], x.pp, y.pp));
                let _ = p;
            }
        }
        for (what, a, b) in pairs {
            assert!(
                rel(a, b) < 5e-3,
                "{} {rpm} rpm {what}: periodic {a}, long run {b}",
                d.name
            );
        }
        // Same mean load as the static state.
        assert!(rel(fast.mean_force, d.model.static_mesh_force()) < 1e-3);
    }
}

#[test]
fn periodic_solution_is_the_limit_of_a_long_reduced_run() {
    let s = RunSettings::default();
    let d = design(1);
    let red = d.reduced(&s, 15000.0).unwrap();
    let rpm = 13000.0;
    let (ss, h) = periodic_steady_state(&red, &d.modes, rpm, &s, true).unwrap();
    assert_eq!(ss.status, RunStatus::Converged);
    let mu = ss.max_multiplier.unwrap();
    assert!(mu < 1.0);
    // Long enough for the slowest component (|μ| per period) to fall below 1e-5.
    let periods = ((1e-5f64).ln() / mu.ln()).ceil() as usize;
    let long = reduced_transient(&red, &d.modes, rpm, &s, periods).unwrap();
    let n = ss.steps_per_period;
    let tail = &long.force[long.force.len() - n..];
    let (r, p) = rms_pp(tail);
    assert!(rel(ss.dmf.rms, r) < 1e-4, "{} vs {r}", ss.dmf.rms);
    assert!(rel(ss.dmf.pp, p) < 1e-4, "{} vs {p}", ss.dmf.pp);
    // The recorded period is the long run's last one, sample by sample.
    let h = h.unwrap();
    let scale = ss.dmf.pp;
    for (a, b) in h.force.iter().zip(tail) {
        assert!((a - b).abs() < 1e-4 * scale);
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
        let mu = p.max_multiplier.unwrap();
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
        extra_time: 0.05,
        ..RunSettings::default()
    };
    let out = sweep(&d, &[12000.0], &nm, &|_, _| {});
    assert!(out[0].points[0].as_ref().unwrap().max_multiplier.is_none());
}
