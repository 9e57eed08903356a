//! The nonlinear mesh's periodic steady state (shooting on the reduced model, events located)
//! against the full model's nonlinear Newmark run from the static state until it settled, on
//! the same fine grid with the same event location: at speeds where the teeth separate.
//!
//! `cargo run --release --example nonlinear_compare [-- RPM ...]`

use std::time::Instant;

use hcr_explorer::sim::gearbox::{steady_state, ContactLaw};
use hcr_explorer::study::{designs::prepare, Study};

fn main() -> anyhow::Result<()> {
    let mut study = Study::embedded_default()?;
    study.gearbox.contact = ContactLaw::Nonlinear;
    let s = study.run_settings;
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let cases: Vec<(usize, f64)> = if args.is_empty() {
        vec![(0, 2000.0), (0, 4000.0), (1, 4000.0)]
    } else {
        args.iter().flat_map(|&r| [(0, r), (1, r)]).collect()
    };
    println!(
        "{:<9} {:>6}  {:>12} {:>12}  {:>12} {:>12}  {:>8} {:>8}  {:>6}  {:>8} {:>8}",
        "design",
        "rpm",
        "shoot RMS N",
        "shoot P-P N",
        "Newmark RMS",
        "Newmark P-P",
        "ΔRMS",
        "ΔP-P",
        "free",
        "shoot s",
        "Newm. s"
    );
    for (i, rpm) in cases {
        let d = prepare(&study, &study.designs[i])?;
        let red = d.reduced(&s, rpm)?;
        let t0 = Instant::now();
        let (p, _) = d.steady_state(Some(&red), rpm, &s, false)?;
        let t1 = Instant::now();
        let (n, _) = steady_state(&d.model, &d.modes, &d.static_state, rpm, &s, false)?;
        let t2 = Instant::now();
        let rel = |a: f64, b: f64| 100.0 * (a - b) / b;
        println!(
            "{:<9} {:>6.0}  {:>12.2} {:>12.2}  {:>12.2} {:>12.2}  {:>7.3}% {:>7.3}%  {:>5.1}%  {:>8.3} {:>8.1}  ({:?}, {} periods)",
            d.name,
            rpm,
            p.dmf.rms,
            p.dmf.pp,
            n.dmf.rms,
            n.dmf.pp,
            rel(p.dmf.rms, n.dmf.rms),
            rel(p.dmf.pp, n.dmf.pp),
            100.0 * p.contact.map_or(0.0, |c| c.free_fraction),
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            n.status,
            n.periods
        );
    }
    Ok(())
}
