//! Where a design slider's release spends its time on the simulation side: the stages the
//! runner goes through for a new design (mesh stiffness, FE model, modes and static state,
//! reduced model, the steady state at the current speed with its one-period trace), each timed
//! on its own, on one thread, with the study's contact law (the nonlinear mesh by default).
//!
//! ```text
//! cargo run --release --no-default-features --example release_stages [RUNS] [linear]
//! ```
//!
//! Each run is a new HCR design (the pressure angle moved by 0.05° each time) at 3,000 rpm.
//! Prints each stage's median and largest time over the runs, in ms.

use std::time::Instant;

use hcr_explorer::sim::gearbox::{ContactLaw, GearboxModel, PreparedDesign};
use hcr_explorer::sim::tvms::Tvms;
use hcr_explorer::study::Study;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().map_or(Ok(11), |s| s.parse())?;
    let mut study = Study::embedded_default()?;
    if args.next().as_deref() == Some("linear") {
        study = study.with_contact(ContactLaw::Linear);
    }
    let p = study
        .design("HCR")
        .ok_or_else(|| anyhow::anyhow!("no HCR pair"))?;
    let settings = study.run_settings;
    let speed = 3000.0;
    let names = [
        "mesh stiffness",
        "FE model",
        "modes, static state",
        "reduced model",
        "steady state",
        "all",
    ];
    let mut t = vec![Vec::new(); names.len()];
    for k in 0..runs {
        let mut spec = p.pair.spec.clone();
        spec.pressure_angle = (18.0 + 0.05 * (k as f64 + 1.0)).to_radians();
        let pair = hcr_explorer::sim::GearPair::new(spec)?;
        let t0 = Instant::now();
        let tvms = Tvms::compute(
            &pair,
            &study.mesh_stiffness.options(),
            study.mesh_stiffness.samples_per_cycle,
        )?;
        let t1 = Instant::now();
        let model = GearboxModel::new(&study.gearbox, &pair, tvms.lookup())?;
        let t2 = Instant::now();
        let d = PreparedDesign::new("edit", model)?;
        let t3 = Instant::now();
        let red = d.reduced(&settings, speed)?;
        let t4 = Instant::now();
        let (s, _) = d.steady_state(Some(&red), speed, &settings, true)?;
        let t5 = Instant::now();
        std::hint::black_box(s);
        for (i, (a, b)) in [(t0, t1), (t1, t2), (t2, t3), (t3, t4), (t4, t5), (t0, t5)]
            .into_iter()
            .enumerate()
        {
            t[i].push((b - a).as_secs_f64() * 1e3);
        }
    }
    println!("{runs} new designs at {speed} rpm, one thread (ms):");
    for (name, mut v) in names.iter().zip(t) {
        v.sort_by(f64::total_cmp);
        println!(
            "  {name:<22} median {:>7.2}   max {:>7.2}",
            v[v.len() / 2],
            v[v.len() - 1]
        );
    }
    Ok(())
}
