//! Wall time and peak memory of the sweeps of both designs by the periodic solver:
//! 1,000–15,000 rpm every 100 rpm (141 speeds) and every 10 rpm (1,401 speeds), three runs
//! each, medians; the peak resident set size (VmHWM) after each sweep size; the size of the
//! result rows. Uses every core rayon sees (2 on the CI machine).
//!
//! ```text
//! cargo run --release --no-default-features --example sweep_timing
//! ```

use std::time::Instant;

use hcr_explorer::sim::gearbox::{speed_grid, sweep, RunSettings, SteadyState};
use hcr_explorer::study::prepare_named;
use hcr_explorer::study::Study;

fn vm_hwm_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() -> anyhow::Result<()> {
    // As the program does (src/main.rs): freed large blocks go back to the system.
    hcr_explorer::units::return_freed_memory();
    // The linear mesh's sweep (the nonlinear one: nonlinear_sweep_timing).
    let study =
        Study::embedded_default()?.with_contact(hcr_explorer::sim::gearbox::ContactLaw::Linear);
    let t0 = Instant::now();
    let designs = prepare_named(&study, &[])?;
    println!(
        "{} designs prepared (TVMS, FE model, modes, static state) in {:.0} ms; {} threads",
        designs.len(),
        t0.elapsed().as_secs_f64() * 1e3,
        rayon::current_num_threads()
    );
    let settings = RunSettings::default();
    println!(
        "peak RSS before the sweeps: {} KiB",
        vm_hwm_kib().unwrap_or(0)
    );
    for step in [100.0, 10.0] {
        let speeds = speed_grid(1000.0, 15000.0, step);
        let mut times = Vec::new();
        let mut unstable = 0;
        for _ in 0..3 {
            let t = Instant::now();
            let out = sweep(&designs, &speeds, &settings, &|_, _| {});
            times.push(t.elapsed().as_secs_f64());
            unstable = out
                .iter()
                .flat_map(|d| &d.points)
                .filter(|p| {
                    p.as_ref()
                        .is_ok_and(|p| p.max_multiplier().unwrap_or(0.0) > 1.0)
                })
                .count();
        }
        times.sort_by(f64::total_cmp);
        let rows = speeds.len() * designs.len();
        println!(
            "every {step:>3.0} rpm: {} speeds × {} designs: median {:.2} s (min {:.2}, max {:.2}); {unstable} unstable points; peak RSS {} KiB; result rows {} × {} B = {} KiB",
            speeds.len(),
            designs.len(),
            times[1],
            times[0],
            times[2],
            vm_hwm_kib().unwrap_or(0),
            rows,
            std::mem::size_of::<Result<SteadyState, String>>(),
            rows * std::mem::size_of::<Result<SteadyState, String>>() / 1024
        );
    }
    Ok(())
}
