//! Convergence of the default steady-state path (the reduced model's periodic solution on the
//! jump-aware grid), speed by speed, both designs of the embedded study: in the time step, and
//! in the modal basis.
//!
//! ```text
//! cargo run --release --no-default-features --example convergence -- step  [STEP_RPM] [MIN] [MAX]
//! cargo run --release --no-default-features --example convergence -- basis [STEP_RPM] [MIN] [MAX]
//! ```
//!
//! `step`: at each speed the orbit is computed on grids 1, 4, 8, 16 (the default), 32 and 64
//! times finer than the coarse grid the Floquet multipliers come from (every piece between two
//! stiffness jumps gets that many times its steps). The step-converged value is the Richardson
//! extrapolation from the two finest, x* = (4 x₆₄ − x₃₂) / 3; the table gives each level's
//! relative error against it for DMF RMS, DMF P-P and the worst of the sixteen acceleration
//! figures (RMS and P-P at M1–M4, x and y), and the observed order of DMF RMS,
//! log₂((x₈ − x₁₆) / (x₁₆ − x₃₂)).
//!
//! `basis`: at each speed the default basis (every mode up to max(5 × the highest
//! mesh-coupled mode, 4.5 × the mesh frequency), with the residual flexibility of the rest)
//! against smaller ones (2, 3 and 4 × the highest mesh-coupled mode) and against every mode of
//! the model (the full model in modal coordinates: no truncation), all on the default grid:
//! the relative differences are the truncation error (the grid's own error is nearly the same
//! for all and cancels).
//!
//! Unstable speeds have no steady state and are listed as such. The last lines summarise the
//! worst errors over the speeds with a steady state.

use hcr_explorer::sim::gearbox::periodic::default_grid;
use hcr_explorer::sim::gearbox::{
    periodic_steady_state, periodic_steady_state_on, speed_grid, PreparedDesign, ReducedModel,
    RunSettings, RunStatus, SteadyState,
};
use hcr_explorer::study::prepare_named;
use hcr_explorer::study::Study;
use rayon::prelude::*;

/// The figures compared: DMF RMS, DMF P-P, then the sixteen acceleration figures.
fn figures(s: &SteadyState) -> Vec<f64> {
    let mut v = vec![s.dmf.rms, s.dmf.pp];
    for a in s.accel.iter() {
        v.push(a.rms);
        v.push(a.pp);
    }
    v
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// (DMF RMS, DMF P-P, worst acceleration) relative errors of `x` against `reference`.
fn errors(x: &[f64], reference: &[f64]) -> [f64; 3] {
    let e: Vec<f64> = x.iter().zip(reference).map(|(a, b)| rel(*a, *b)).collect();
    [e[0], e[1], e[2..].iter().copied().fold(0.0, f64::max)]
}

/// One speed of one design: the levels' figures, or why there is no steady state.
struct Row {
    design: usize,
    rpm: f64,
    steps: usize,
    levels: Vec<Vec<f64>>,
    status: RunStatus,
    note: String,
}

fn step_study(d: &PreparedDesign, settings: &RunSettings, rpm: f64) -> anyhow::Result<Row> {
    let red = d.reduced(settings, rpm)?;
    let base = default_grid(&red, &d.modes, rpm, settings);
    let mut levels = Vec::new();
    let mut status = RunStatus::Converged;
    for f in [1, 4, 8, 16, 32, 64] {
        let (s, _) = periodic_steady_state_on(&red, &d.modes, rpm, &base, f, false)?;
        if s.status != RunStatus::Converged {
            status = s.status;
        }
        levels.push(figures(&s));
    }
    Ok(Row {
        design: 0,
        rpm,
        steps: base.steps(),
        levels,
        status,
        note: String::new(),
    })
}

fn basis_study(d: &PreparedDesign, settings: &RunSettings, rpm: f64) -> anyhow::Result<Row> {
    let f_top = d
        .modes
        .highest_mesh_frequency(settings.mode_mesh_share)
        .unwrap_or(0.0);
    let mut levels = Vec::new();
    let mut status = RunStatus::Converged;
    let mut note = String::new();
    let mut models: Vec<ReducedModel> = [2.0, 3.0, 4.0]
        .iter()
        .map(|k| ReducedModel::new(&d.model, &d.modes, k * f_top))
        .collect::<Result<_, _>>()?;
    models.push((*d.reduced(settings, rpm)?).clone());
    models.push(ReducedModel::new(&d.model, &d.modes, f64::MAX)?);
    for red in &models {
        let (s, _) = periodic_steady_state(red, &d.modes, rpm, settings, false)?;
        if s.status != RunStatus::Converged {
            status = s.status;
        }
        note += &format!(" {}", red.len());
        levels.push(figures(&s));
    }
    Ok(Row {
        design: 0,
        rpm,
        steps: 0,
        levels,
        status,
        note,
    })
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let study_kind = args.next().unwrap_or_else(|| "step".into());
    let nums: Vec<f64> = args.map(|a| a.parse::<f64>()).collect::<Result<_, _>>()?;
    let step = nums.first().copied().unwrap_or(1000.0);
    let min = nums.get(1).copied().unwrap_or(1000.0);
    let max = nums.get(2).copied().unwrap_or(15000.0);
    let study = Study::embedded_default()?;
    let settings = study.run_settings;
    let designs = prepare_named(&study, &[])?;
    let speeds = speed_grid(min, max, step);
    let jobs: Vec<(usize, f64)> = (0..designs.len())
        .flat_map(|d| speeds.iter().map(move |&s| (d, s)))
        .collect();
    let basis = match study_kind.as_str() {
        "step" => false,
        "basis" => true,
        other => anyhow::bail!("unknown study {other:?}: step or basis"),
    };
    let rows: Vec<anyhow::Result<Row>> = jobs
        .par_iter()
        .map(|&(d, rpm)| {
            let r = if basis {
                basis_study(&designs[d], &settings, rpm)
            } else {
                step_study(&designs[d], &settings, rpm)
            };
            r.map(|r| Row { design: d, ..r })
        })
        .collect();
    if basis {
        println!(
            "truncation error in % against every mode kept, bases 2×, 3×, 4× the highest \
             mesh-coupled mode | default: DMF RMS, DMF P-P, worst acceleration"
        );
    } else {
        println!(
            "time-step error in % against the extrapolated value, refinement 1 | 4 | 8 | \
             16 (default): DMF RMS, DMF P-P, worst acceleration; observed order"
        );
    }
    let mut worst = [0.0f64; 3];
    let mut worst_at: [(String, f64); 3] = Default::default();
    for r in rows {
        let r = r?;
        let name = &designs[r.design].name;
        let rpm = r.rpm;
        if r.status != RunStatus::Converged {
            println!("{rpm:>7.0} {name:<9} unstable (no steady state)");
            continue;
        }
        let x = &r.levels;
        let (reference, compared): (Vec<f64>, &[Vec<f64>]) = if basis {
            (x[4].clone(), &x[..4])
        } else {
            let star = x[5]
                .iter()
                .zip(&x[4])
                .map(|(a, b)| (4.0 * a - b) / 3.0)
                .collect();
            (star, &x[..4])
        };
        let mut line = if basis {
            format!(
                "{rpm:>7.0} {name:<9} states{:<16} {:>12.2}",
                r.note, reference[0]
            )
        } else {
            format!(
                "{rpm:>7.0} {name:<9} N = {:>4} {:>12.2}",
                r.steps, reference[0]
            )
        };
        let mut last = [0.0; 3];
        for level in compared {
            let e = errors(level, &reference);
            line += &format!(
                " | {:>7.4} {:>7.4} {:>7.4}",
                100.0 * e[0],
                100.0 * e[1],
                100.0 * e[2]
            );
            last = e;
        }
        if !basis {
            let order = ((x[2][0] - x[3][0]) / (x[3][0] - x[4][0])).abs().log2();
            line += &format!(" | {order:>5.2}");
        }
        println!("{line}");
        for (k, e) in last.into_iter().enumerate() {
            if e > worst[k] {
                worst[k] = e;
                worst_at[k] = (name.clone(), rpm);
            }
        }
    }
    for (k, what) in ["DMF RMS", "DMF P-P", "any acceleration (RMS or P-P)"]
        .iter()
        .enumerate()
    {
        println!(
            "worst {what} at the default: {:.4} % ({} at {:.0} rpm)",
            100.0 * worst[k],
            worst_at[k].0,
            worst_at[k].1
        );
    }
    Ok(())
}
