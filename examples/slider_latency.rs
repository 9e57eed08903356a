//! Slider change → new steady-state DMF trace, through the simulation thread's handle as the
//! explorer uses it (no window: what this measures is the simulation side of the latency).
//!
//! ```text
//! cargo run --release --no-default-features --example slider_latency
//! ```
//!
//! For each of 20 changes (a new pressure angle and a new speed each time, so every change builds
//! a new design: TVMS, FE model, modes, static state, reduced model),
//! the time from `configure` to the `Stats` event of the new run, which carries the periodic
//! steady state and its one-period DMF trace. Prints the median and the largest.

use std::time::{Duration, Instant};

use hcr_explorer::runner::{Event, RunConfig, RunnerHandle};
use hcr_explorer::study::Study;

fn main() -> anyhow::Result<()> {
    let study = Study::embedded_default()?;
    let p = study
        .design("HCR")
        .ok_or_else(|| anyhow::anyhow!("no HCR pair"))?;
    let base = RunConfig {
        name: p.name.clone(),
        pair: p.pair.clone(),
        gearbox: study.gearbox.clone(),
        stiffness: study.mesh_stiffness.options(),
        samples_per_cycle: study.mesh_stiffness.samples_per_cycle,
        settings: study.run_settings,
        speed_rpm: 3000.0,
        relief: p.relief,
    };
    let h = RunnerHandle::spawn(Box::new(|| {}))?;
    let mut times = Vec::new();
    for k in 0..21 {
        let mut c = base.clone();
        c.speed_rpm = 3000.0 + 250.0 * f64::from(k);
        // Pressure angle changes go through the geometry: rebuild the pair. Every change is a
        // new design (none comes from the runner's cache of prepared designs).
        let mut spec = c.pair.spec.clone();
        spec.pressure_angle = (20.0 + 0.05 * f64::from(k)).to_radians();
        c.pair = hcr_explorer::sim::GearPair::new(spec)?;
        let t0 = Instant::now();
        h.configure(c);
        let end = t0 + Duration::from_secs(30);
        let mut got = None;
        while Instant::now() < end {
            if let Some(Event::Stats {
                run_id, history, ..
            }) = h.next_event(Duration::from_millis(5))
            {
                if run_id == h.current_run() && history.is_some() {
                    got = Some(t0.elapsed());
                    break;
                }
            }
        }
        let t = got.ok_or_else(|| anyhow::anyhow!("no steady state within 30 s"))?;
        // The first change also starts the thread's caches; report it apart.
        if k > 0 {
            times.push(t.as_secs_f64() * 1e3);
        } else {
            println!("first run (cold): {:.1} ms", t.as_secs_f64() * 1e3);
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "slider change → new steady-state DMF trace (Stats event), {} changes: median {:.1} ms, max {:.1} ms",
        times.len(),
        times[times.len() / 2],
        times[times.len() - 1]
    );
    h.shutdown();
    Ok(())
}
