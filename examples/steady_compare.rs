//! Cross-check of the default steady-state path (the reduced model's periodic solution) against
//! the step-converged full model integrated by Newmark from the static state, speed by speed,
//! for both designs of the embedded study.
//!
//! ```text
//! cargo run --release --no-default-features --example steady_compare -- [STEP_RPM] [MIN] [MAX]
//! ```
//!
//! The reference is independent of the fast path in everything but the model: the full 168-DOF
//! model in physical coordinates (no modal truncation, no shooting), integrated by Newmark from
//! the static state for `SETTLE_S` seconds (default 3: the slowest mesh-coupled mode, ζω ≈ 4/s,
//! has decayed by e⁻¹² by then), then measured over 40 mesh periods; that on two grids, 8 and 16
//! times finer than the default coarse grid, and extrapolated, x* = (4 x₁₆ − x₈) / 3 (the
//! method is second order on the jump-aware grid, see `examples/convergence.rs`). Columns: the
//! reference, ours (the default settings), the relative differences of DMF RMS and P-P and the
//! largest of the sixteen housing-acceleration figures, and the reference's own step error (its
//! finer grid against its extrapolation). Unstable speeds have no steady state.

use std::time::Instant;

use hcr_explorer::sim::gearbox::response::fixed_time_run;
use hcr_explorer::sim::gearbox::{
    periodic_steady_state, speed_grid, ReducedModels, RunStatus, SteadyState,
};
use hcr_explorer::study::prepare_named;
use hcr_explorer::study::Study;
use rayon::prelude::*;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

/// DMF RMS, DMF P-P, then the sixteen acceleration figures.
fn figures(s: &SteadyState) -> Vec<f64> {
    let mut v = vec![s.dmf.rms, s.dmf.pp];
    for a in s.accel.iter() {
        v.push(a.rms);
        v.push(a.pp);
    }
    v
}

fn main() -> anyhow::Result<()> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let step = args.first().copied().unwrap_or(1000.0);
    let min = args.get(1).copied().unwrap_or(1000.0);
    let max = args.get(2).copied().unwrap_or(15000.0);
    // The linear mesh, as the periodic solution compared is.
    let study =
        Study::embedded_default()?.with_contact(hcr_explorer::sim::gearbox::ContactLaw::Linear);
    let settings = study.run_settings;
    let designs = prepare_named(&study, &[])?;
    let speeds = speed_grid(min, max, step);
    let settle: f64 = std::env::var("SETTLE_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3.0);
    let reduced = ReducedModels::build(&designs, &speeds, &settings);
    println!(
        "{:>7} {:<9} {:>13} {:>13} {:>8} {:>8} {:>10} {:>11}",
        "rpm", "design", "ref DMF RMS", "ours", "ΔRMS %", "ΔP-P %", "max Δacc %", "ref err %"
    );
    let t0 = Instant::now();
    let jobs: Vec<(usize, f64)> = (0..designs.len())
        .flat_map(|d| speeds.iter().map(move |&s| (d, s)))
        .collect();
    let rows: Vec<_> = jobs
        .par_iter()
        .map(|&(di, rpm)| {
            let d = &designs[di];
            let ours = match reduced.get(&designs, di, rpm, &settings) {
                Some(Ok(red)) => periodic_steady_state(red, &d.modes, rpm, &settings, false)
                    .map(|x| x.0)
                    .map_err(|e| e.to_string()),
                _ => Err("no reduced model".to_string()),
            };
            let grid = settings.grid(&d.modes, &d.model.mesh.stiffness, d.model.teeth[0], rpm);
            let refs: Vec<Result<SteadyState, String>> = [8, 16]
                .iter()
                .map(|&f| {
                    fixed_time_run(
                        &d.model,
                        &d.static_state,
                        rpm,
                        grid.refined(f),
                        &settings,
                        settle,
                        40,
                    )
                    .map_err(|e| e.to_string())
                })
                .collect();
            (di, rpm, ours, refs)
        })
        .collect();
    let mut worst = [0.0f64; 4];
    for (di, rpm, ours, refs) in rows {
        let name = &designs[di].name;
        let ours = match ours {
            Ok(o) => o,
            Err(e) => {
                println!("{rpm:>7.0} {name:<9} ours failed: {e}");
                continue;
            }
        };
        let (r8, r16) = match (&refs[0], &refs[1]) {
            (Ok(a), Ok(b))
                if a.status == RunStatus::Converged && b.status == RunStatus::Converged =>
            {
                (a, b)
            }
            (a, b) => {
                let st = |r: &Result<SteadyState, String>| match r {
                    Ok(s) => format!("{:?}", s.status),
                    Err(e) => format!("failed ({e})"),
                };
                println!(
                    "{rpm:>7.0} {name:<9} reference {} / {}; ours {:?}, |μ| {:.6}",
                    st(a),
                    st(b),
                    ours.status,
                    ours.max_multiplier().unwrap_or(f64::NAN)
                );
                continue;
            }
        };
        if ours.status != RunStatus::Converged {
            println!(
                "{rpm:>7.0} {name:<9} ours {:?} (|μ| {:.6}) but the reference settled",
                ours.status,
                ours.max_multiplier().unwrap_or(f64::NAN)
            );
            continue;
        }
        let (a, b, o) = (figures(r8), figures(r16), figures(&ours));
        let star: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (4.0 * y - x) / 3.0).collect();
        let e: Vec<f64> = o.iter().zip(&star).map(|(x, y)| rel(*x, *y)).collect();
        let acc = e[2..].iter().copied().fold(0.0, f64::max);
        let ref_err = b
            .iter()
            .zip(&star)
            .map(|(x, y)| rel(*x, *y))
            .fold(0.0, f64::max);
        for (w, v) in worst.iter_mut().zip([e[0], e[1], acc, ref_err]) {
            *w = w.max(v);
        }
        println!(
            "{rpm:>7.0} {name:<9} {:>13.2} {:>13.2} {:>8.3} {:>8.3} {:>10.3} {:>11.3}",
            star[0],
            o[0],
            100.0 * e[0],
            100.0 * e[1],
            100.0 * acc,
            100.0 * ref_err
        );
    }
    println!(
        "worst over the speeds with a steady state: DMF RMS {:.3} %, DMF P-P {:.3} %, housing \
         acceleration (RMS or P-P) {:.3} %; the reference's own step error up to {:.3} % ({:.0} s)",
        100.0 * worst[0],
        100.0 * worst[1],
        100.0 * worst[2],
        100.0 * worst[3],
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
