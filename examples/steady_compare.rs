//! Cross-check of the fast steady-state paths against long full-model Newmark runs, speed by
//! speed, for both designs of the embedded study: DMF RMS and P-P, and the housing acceleration
//! at every point and direction (the largest relative difference of the eight).
//!
//! ```text
//! cargo run --release --no-default-features --example steady_compare -- [STEP_RPM] [MIN] [MAX]
//! ```
//!
//! Columns: the full model by Newmark until settled to 1e-5 (tolerance) — the reference; the
//! periodic (shooting) solution of the reduced model; a transient run of the reduced model
//! (same settling rule as the reference is not used: the periodic orbit is its limit).
//! Unstable speeds (largest Floquet multiplier > 1) have no steady state and are listed as such.

use std::time::Instant;

use hcr_explorer::io::cli::prepare_designs;
use hcr_explorer::io::config::Study;
use hcr_explorer::sim::gearbox::{
    default_cutoff_hz, periodic_steady_state, response::fixed_time_run, speed_grid, ReducedModel,
    RunSettings, RunStatus,
};
use rayon::prelude::*;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let step = args.first().copied().unwrap_or(1000.0);
    let min = args.get(1).copied().unwrap_or(1000.0);
    let max = args.get(2).copied().unwrap_or(15000.0);
    let study = Study::embedded_default()?;
    let designs = prepare_designs(&study, &[])?;
    let speeds = speed_grid(min, max, step);
    let settle: f64 = std::env::var("SETTLE_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8.0);
    // REF_GAMMA > 0.5 gives the reference Newmark run numerical damping (β = (γ + ½)²/4),
    // which removes the ringing of the full model's stiffest modes (see the README).
    let gamma: f64 = std::env::var("REF_GAMMA")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.5);
    let reference = RunSettings {
        tolerance: 1e-4,
        newmark: hcr_explorer::sim::gearbox::NewmarkParams {
            gamma,
            beta: (gamma + 0.5).powi(2) / 4.0,
        },
        ..RunSettings::default()
    };
    let fast = RunSettings::default();
    println!(
        "speed  design     status      DMF RMS ref  periodic  ΔRMS %   DMF P-P ref  periodic  ΔPP %   max Δacc %   |μ|max"
    );
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for d in &designs {
        let factor: f64 = std::env::var("CUTOFF_FACTOR")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(fast.cutoff_factor);
        let cutoff = default_cutoff_hz(d.model.teeth[0], max.max(15000.0), factor);
        let red = ReducedModel::new(&d.model, &d.modes, cutoff)?;
        eprintln!(
            "{}: {} of {} elastic modes kept (cut-off {:.0} Hz), {} rigid velocities, state size {}, residual mesh compliance {:.3e} m/N (k̄ρ = {:.4}), W condition {:.1e}",
            d.name,
            red.modes_kept,
            red.modes_total,
            cutoff,
            red.rigid_kept,
            red.len(),
            red.residual_compliance,
            red.residual_compliance * red.mean_stiffness,
            red.basis().condition()
        );
        let t0 = Instant::now();
        let rows: Vec<_> = speeds
            .par_iter()
            .map(|&s| {
                let r = fixed_time_run(
                    &d.model,
                    &d.modes,
                    &d.static_state,
                    s,
                    &reference,
                    settle,
                    40,
                );
                let p = periodic_steady_state(&red, &d.modes, s, &fast, false).map(|x| x.0);
                (s, r, p)
            })
            .collect();
        eprintln!("{}: {:.1} s", d.name, t0.elapsed().as_secs_f64());
        for (s, r, p) in rows {
            let p = p?;
            // A reference run that blew up grew without bound: unstable.
            let r = match r {
                Ok(r) => r,
                Err(e) => {
                    println!(
                        "{s:5.0}  {:9}  reference failed ({e}); periodic {:?}  |μ|max {:.6}",
                        d.name,
                        p.status,
                        p.max_multiplier.unwrap_or(f64::NAN)
                    );
                    continue;
                }
            };
            let mu = p.max_multiplier.unwrap_or(f64::NAN);
            if p.status == RunStatus::Unstable || r.status != RunStatus::Converged {
                println!(
                    "{s:5.0}  {:9}  ref {:?}, periodic {:?}  |μ|max {mu:.6}",
                    d.name, r.status, p.status
                );
                continue;
            }
            let e_rms = rel(p.dmf.rms, r.dmf.rms);
            let e_pp = rel(p.dmf.pp, r.dmf.pp);
            let mut e_acc: f64 = 0.0;
            for (a, b) in p.accel.iter().flatten().zip(r.accel.iter().flatten()) {
                e_acc = e_acc.max(rel(a.rms, b.rms)).max(rel(a.pp, b.pp));
            }
            worst = (worst.0.max(e_rms), worst.1.max(e_pp), worst.2.max(e_acc));
            println!(
                "{s:5.0}  {:9}  {:10}  {:11.2}  {:8.2}  {:6.3}   {:11.2}  {:8.2}  {:6.3}   {:9.3}   {mu:.6}",
                d.name,
                "converged",
                r.dmf.rms,
                p.dmf.rms,
                100.0 * e_rms,
                r.dmf.pp,
                p.dmf.pp,
                100.0 * e_pp,
                100.0 * e_acc
            );
        }
    }
    println!(
        "worst over converged speeds: DMF RMS {:.3} %, DMF P-P {:.3} %, housing acceleration (RMS or P-P) {:.3} %",
        100.0 * worst.0,
        100.0 * worst.1,
        100.0 * worst.2
    );
    Ok(())
}
