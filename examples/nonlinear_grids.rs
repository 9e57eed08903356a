//! Are the run-down's orbits artefacts of the Floquet grid? The Standard design's run-down of
//! the default sweep (nonlinear mesh, 15,000 rpm down, every 100 rpm) is followed on the
//! default grid; each orbit it holds between FROM_RPM and TO_RPM is then found again by Newton
//! from its own state on Floquet grids 2, 4 and 8 times finer (the measuring grid kept: the
//! refinement divided by the same factor). Printed per speed and grid: DMF RMS, the largest
//! Floquet multiplier |μ| (above 1: unstable) and the back-side impacts per period.
//!
//! `cargo run --release --no-default-features --example nonlinear_grids [-- FROM_RPM TO_RPM]`
//! (default 5,000–7,000 rpm).

use hcr_explorer::sim::gearbox::continuation::{follow, Branch};
use hcr_explorer::sim::gearbox::nonlinear::nonlinear_steady_state;
use hcr_explorer::sim::gearbox::{speed_grid, ContactLaw};
use hcr_explorer::study::{prepare_named, Study};

fn main() -> anyhow::Result<()> {
    let mut study = Study::embedded_default()?;
    study.gearbox.contact = ContactLaw::Nonlinear;
    let designs = prepare_named(&study, &["Standard".to_string()])?;
    let d = designs
        .first()
        .ok_or_else(|| anyhow::anyhow!("no Standard design"))?;
    let num = |i: usize, default: f64| {
        std::env::args()
            .nth(i)
            .and_then(|a| a.parse().ok())
            .unwrap_or(default)
    };
    let (from, to) = (num(1, 5000.0), num(2, 7000.0));
    let s = &study.run_settings;
    let speeds = speed_grid(1000.0, 15000.0, 100.0);
    let down = follow(d, &speeds, s, Branch::Down, &|| false, &mut |_, _| {});
    println!(
        "Standard, run-down orbits found again on finer Floquet grids (× the default step count)"
    );
    println!("   rpm  grid   DMF RMS (N)   max |μ|   back impacts");
    for (p, &rpm) in down.iter().zip(&speeds) {
        if rpm < from - 1e-9 || rpm > to + 1e-9 || p.z0.is_empty() {
            continue;
        }
        for f in [1usize, 2, 4, 8] {
            let mut sf = *s;
            sf.steps_per_period *= f;
            sf.steps_per_mode_period *= f;
            sf.refinement = (s.refinement / f).max(1);
            let red = d.reduced(&sf, rpm)?;
            match nonlinear_steady_state(&red, &d.modes, rpm, &sf, Some(&p.z0), false) {
                Ok(o) => println!(
                    "{rpm:6.0}  ×{f}  {:12.1}  {:9.5}   {}",
                    o.state.dmf.rms,
                    o.state.max_multiplier().unwrap_or(f64::NAN),
                    o.state.contact.map_or(0, |c| c.back_impacts)
                ),
                Err(e) => println!("{rpm:6.0}  ×{f}  no orbit: {e}"),
            }
        }
    }
    Ok(())
}
