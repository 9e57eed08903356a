//! The solution curve through the turning points of the Standard design's jumps, traced by
//! pseudo-arclength continuation: each orbit's speed, DMF RMS, stability, and the folds.
//!
//! `cargo run --release --example turning_points [-- DESIGN FROM_RPM TO_RPM STEP_RPM [STEP_HALVINGS
//! [MODE_FACTOR]]]`: STEP_HALVINGS halves the time step that many times (the Floquet grid the
//! curve is traced on), MODE_FACTOR replaces the modal cut-off factor (default 5): the
//! convergence checks of the fold speeds.

use std::time::Instant;

use hcr_explorer::sim::gearbox::arclength::trace;
use hcr_explorer::sim::gearbox::continuation::{follow, hysteresis_bands, Branch};
use hcr_explorer::sim::gearbox::speed_grid;
use hcr_explorer::study::{designs::prepare, Study};

fn main() -> anyhow::Result<()> {
    let study = Study::embedded_default()?;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("Standard", String::as_str);
    let num = |i: usize, default: f64| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default);
    let (from, to, step) = (num(1, 1000.0), num(2, 15000.0), num(3, 100.0));
    let p = study
        .designs
        .iter()
        .find(|d| d.name == name)
        .ok_or_else(|| anyhow::anyhow!("no design {name}"))?;
    let d = prepare(&study, p)?;
    let mut s = study.run_settings;
    let halvings = num(4, 0.0) as u32;
    s.steps_per_period *= 1 << halvings;
    s.steps_per_mode_period *= 1 << halvings;
    s.cutoff_mode_factor = num(5, s.cutoff_mode_factor);
    println!(
        "steps per period ≥ {}, {} per mode period, cut-off factor {}",
        s.steps_per_period, s.steps_per_mode_period, s.cutoff_mode_factor
    );
    let speeds = speed_grid(from, to, step);
    let mut branches = Vec::new();
    for branch in [Branch::Up, Branch::Down] {
        let points = follow(&d, &speeds, &s, branch, &|| false, &mut |_, _| {});
        let jumps: Vec<f64> = (0..speeds.len())
            .filter(|&i| points[i].jumped)
            .map(|i| speeds[i])
            .collect();
        println!("{} branch: jumps at {jumps:?} rpm", branch.label());
        if let Ok(show) = std::env::var("SHOW_RPM") {
            // SHOW_RPM=lo:hi prints the branch's orbits in that range.
            if let Some((lo, hi)) = show.split_once(':') {
                let (lo, hi): (f64, f64) = (lo.parse()?, hi.parse()?);
                for (q, &rpm) in points.iter().zip(&speeds) {
                    if (lo..=hi).contains(&rpm) {
                        match &q.state {
                            Ok(x) => println!(
                                "  {rpm:7.0} rpm  DMF RMS {:10.1} N  |μ| {:.5}  jumped {}",
                                x.dmf.rms,
                                x.max_multiplier().unwrap_or(f64::NAN),
                                q.jumped
                            ),
                            Err(e) => println!("  {rpm:7.0} rpm  {e}"),
                        }
                    }
                }
            }
        }
        for (i, p) in points.iter().enumerate().filter(|(_, p)| p.jumped) {
            let (start, upward, window) = match branch {
                Branch::Up if i >= 1 => (i - 1, true, (from, speeds[i] + step)),
                Branch::Down if i + 1 < speeds.len() => (i + 1, false, (speeds[i] - step, to)),
                _ => continue,
            };
            let _ = p;
            let t0 = Instant::now();
            let c = trace(
                &d,
                &s,
                speeds[start],
                &points[start].z0,
                upward,
                window,
                step,
            );
            let dt = t0.elapsed().as_secs_f64();
            match c {
                Err(e) => println!(
                    "{} jump at {:.0}: trace failed: {e}",
                    branch.label(),
                    speeds[i]
                ),
                Ok(c) => {
                    println!(
                        "{} jump at {:.0} rpm: {} orbits, end {:?}, {:.2} s; folds {:?}",
                        branch.label(),
                        speeds[i],
                        c.points.len(),
                        c.end,
                        dt,
                        c.folds
                    );
                    for q in &c.points {
                        println!(
                            "  {:9.2} rpm  DMF RMS {:10.1} N  |μ| {:.5}  free {:.3}",
                            q.speed_rpm,
                            q.state.dmf.rms,
                            q.state.max_multiplier().unwrap_or(f64::NAN),
                            q.state.contact.map_or(0.0, |x| x.free_fraction)
                        );
                    }
                }
            }
        }
        branches.push(points);
    }
    let bands: Vec<(f64, f64)> = hysteresis_bands(&branches[0], &branches[1])
        .into_iter()
        .map(|(a, b)| (speeds[a], speeds[b]))
        .collect();
    println!("hysteresis bands (rpm): {bands:?}");
    Ok(())
}
