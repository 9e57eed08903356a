//! Wall time of the nonlinear mesh's sweep of both designs, 1,000–15,000 rpm: both branches
//! followed (up and down) and the long runs where no stable periodic orbit exists; every
//! 100 rpm (three runs, median) and every 10 rpm (one run). Uses every core rayon sees.
//!
//! ```text
//! cargo run --release --no-default-features --example nonlinear_sweep_timing [-- 100]
//! ```

use std::time::Instant;

use hcr_explorer::sim::gearbox::{speed_grid, sweep, ContactLaw};
use hcr_explorer::study::{prepare_named, Study};

fn main() -> anyhow::Result<()> {
    let mut study = Study::embedded_default()?;
    study.gearbox.contact = ContactLaw::Nonlinear;
    let designs = prepare_named(&study, &[])?;
    let steps: Vec<f64> = match std::env::args().nth(1).and_then(|a| a.parse().ok()) {
        Some(s) => vec![s],
        None => vec![100.0, 10.0],
    };
    println!("{} threads", rayon::current_num_threads());
    for step in steps {
        let speeds = speed_grid(1000.0, 15000.0, step);
        let runs = if step >= 100.0 { 3 } else { 1 };
        let mut times = Vec::new();
        let mut summary = String::new();
        for _ in 0..runs {
            let t0 = Instant::now();
            let out = sweep(&designs, &speeds, &study.run_settings, &|_, _| {});
            times.push(t0.elapsed().as_secs_f64());
            summary = out
                .iter()
                .map(|d| {
                    let b = d.branches.as_ref();
                    let long =
                        b.map_or(0, |b| b.up.iter().filter(|p| p.long_run.is_some()).count());
                    let jumps = b.map_or(0, |b| {
                        b.up.iter().chain(&b.down).filter(|p| p.jumped).count()
                    });
                    format!(
                        "{}: {long} long runs, {jumps} jumps, {} hysteresis band(s)",
                        d.name,
                        b.map_or(0, |b| b.hysteresis_bands().len())
                    )
                })
                .collect::<Vec<_>>()
                .join("; ");
        }
        times.sort_by(f64::total_cmp);
        println!(
            "every {step:.0} rpm ({} speeds × 2 designs × 2 branches): median {:.2} s (min {:.2}, max {:.2}, {runs} run(s)); {summary}",
            speeds.len(),
            times[times.len() / 2],
            times[0],
            times[times.len() - 1]
        );
    }
    Ok(())
}
