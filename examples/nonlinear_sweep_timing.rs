//! Wall time of the nonlinear mesh's sweep of both designs, 1,000–15,000 rpm: both branches
//! followed (up and down) with every orbit's stability and the curves through the turning
//! points (the "orbits" time), then the long runs where no stable periodic orbit exists (the
//! whole sweep); every 100 rpm (three runs, median) and every 10 rpm (one run). Uses every
//! core rayon sees.
//!
//! ```text
//! cargo run --release --no-default-features --example nonlinear_sweep_timing [-- 100]
//! ```

use std::time::Instant;

use hcr_explorer::sim::gearbox::{speed_grid, sweep, ContactLaw, SteadyState, SweepObserver};
use hcr_explorer::study::{prepare_named, Study};

/// Notes when the orbits are done.
struct Clock {
    started: Instant,
    orbits: std::sync::Mutex<Option<f64>>,
}

impl SweepObserver for Clock {
    fn point(
        &self,
        _: usize,
        _: usize,
        _: &Result<SteadyState, hcr_explorer::sim::gearbox::SimError>,
        _: usize,
        _: usize,
    ) {
    }

    fn orbits_done(&self) {
        if let Ok(mut t) = self.orbits.lock() {
            *t = Some(self.started.elapsed().as_secs_f64());
        }
    }
}

fn median(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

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
        let mut orbit_times = Vec::new();
        let mut summary = String::new();
        for _ in 0..runs {
            let clock = Clock {
                started: Instant::now(),
                orbits: std::sync::Mutex::new(None),
            };
            let out = sweep(&designs, &speeds, &study.run_settings, &clock);
            times.push(clock.started.elapsed().as_secs_f64());
            orbit_times.push(
                clock
                    .orbits
                    .lock()
                    .ok()
                    .and_then(|t| *t)
                    .unwrap_or(f64::NAN),
            );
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
        let (o, o_min, o_max) = median(orbit_times);
        let (t, t_min, t_max) = median(times);
        println!(
            "every {step:.0} rpm ({} speeds × 2 designs × 2 branches), {runs} run(s): orbits, stability and turning points median {o:.2} s (min {o_min:.2}, max {o_max:.2}); with the long runs {t:.2} s (min {t_min:.2}, max {t_max:.2}); {summary}",
            speeds.len(),
        );
    }
    Ok(())
}
