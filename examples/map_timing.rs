//! Timing of design maps (`hcr-explorer map`), against the goals of docs/maps.md, and where
//! the time of one dynamic cell goes.
//!
//! ```text
//! cargo run --release --no-default-features --example map_timing [-- REPEATS [REFINEMENT [nonlinear]]]
//! ```
//!
//! REFINEMENT (default 16, the study's) is the grid refinement of the dynamic map's steady
//! states (`map --refinement`); `nonlinear` times the nonlinear mesh (default: the linear one). Each line is the median of REPEATS runs (default 3) of a whole map over pressure angle and
//! addendum coefficient about the embedded HCR design, on all cores (rayon): static maps of
//! 60 × 60 and 100 × 100 cells, and a dynamic map of 4 × 4 cells over the default 141 speeds,
//! from which the 30 × 30 map is extrapolated per cell. Then one feasible cell's phases, each
//! timed alone on one thread: geometry, mesh stiffness, loaded STE, the gearbox model with its
//! modes and static state, and its sweep.

use std::time::Instant;

use hcr_explorer::sim::gearbox::{speed_grid, sweep_parts, SweepParts};
use hcr_explorer::sim::geometry::GearPair;
use hcr_explorer::sim::ste::LoadedContact;
use hcr_explorer::study::map::{Axis, Map, MapSpec};
use hcr_explorer::study::{designs, prepare_with, Study};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time<T>(repeats: usize, mut f: impl FnMut() -> T) -> f64 {
    median(
        (0..repeats)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(f());
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

fn main() -> anyhow::Result<()> {
    let arg = |i: usize, default: usize| -> usize {
        std::env::args()
            .nth(i)
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    };
    let (repeats, refinement) = (arg(1, 3), arg(2, 16));
    // The linear mesh, as docs/maps.md's timings are, unless the third argument says
    // `nonlinear` (the study's default contact law).
    let contact = match std::env::args().nth(3).as_deref() {
        Some("nonlinear") => hcr_explorer::sim::gearbox::ContactLaw::Nonlinear,
        _ => hcr_explorer::sim::gearbox::ContactLaw::Linear,
    };
    println!("contact law: {contact:?}");
    let study = Study::embedded_default()?.with_contact(contact);
    let speeds = speed_grid(
        study.sweep.speed_min_rpm,
        study.sweep.speed_max_rpm,
        study.sweep.speed_step_rpm,
    );
    let spec = |n: usize, dynamic: bool| -> anyhow::Result<MapSpec> {
        Ok(MapSpec {
            x: Axis::parse("--x", &format!("pressure_angle_deg=16:24:{n}"))?,
            y: Axis::parse("--y", &format!("addendum_coefficient=1.0:1.5:{n}"))?,
            base: "HCR".into(),
            speeds: if dynamic { speeds.clone() } else { Vec::new() },
            min_tip: 0.25,
        })
    };
    println!(
        "design maps, {} threads, median of {repeats}, dynamic cells at refinement {refinement}",
        rayon::current_num_threads()
    );
    println!(
        "{:<38} {:>10} {:>12} {:>10}",
        "map", "time (s)", "per cell", "goal (s)"
    );
    for (n, goal) in [(60usize, 0.5), (100, 2.0)] {
        let map = Map::new(&study, spec(n, false)?)?;
        let cells: Vec<usize> = (0..map.spec().cells()).collect();
        let t = time(repeats, || map.run(&cells, &|_| {}));
        println!(
            "{:<38} {t:>10.3} {:>9.1} µs {goal:>10.1}",
            format!("static {n} × {n}"),
            t / cells.len() as f64 * 1e6
        );
    }
    let n = 4;
    let mut study = study;
    study.run_settings.refinement = refinement;
    let study = study;
    let map = Map::new(&study, spec(n, true)?)?;
    let cells: Vec<usize> = (0..map.spec().cells()).collect();
    let results = map.run(&cells, &|_| {});

    let feasible = results.iter().filter(|r| r.dynamics.is_some()).count();
    let t = time(repeats.min(2), || map.run(&cells, &|_| {}));
    println!(
        "{:<38} {t:>10.3} {:>9.1} ms {:>10}",
        format!(
            "dynamic {n} × {n} × {} speeds ({feasible} swept)",
            speeds.len()
        ),
        t / cells.len() as f64 * 1e3,
        "—"
    );
    println!(
        "{:<38} {:>10.1} {:>12} {:>10.1}",
        "dynamic 30 × 30, extrapolated per cell",
        t / cells.len() as f64 * 900.0,
        "",
        300.0
    );

    // One cell's phases, one thread.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let hcr = study
        .design("HCR")
        .ok_or_else(|| anyhow::anyhow!("no HCR design"))?;
    let spec_pair = hcr.pair.spec.clone();
    pool.install(|| -> anyhow::Result<()> {
        let geo = time(repeats * 100, || GearPair::assess(spec_pair.clone()));
        let t = designs::tvms(&study, hcr)?;
        let tv = time(repeats * 10, || designs::tvms(&study, hcr));
        let ste = time(repeats * 10, || {
            LoadedContact::compute(&hcr.pair, &t, &hcr.relief, 200.0)
        });
        let prep = time(repeats, || prepare_with(&study.gearbox, hcr, &t));
        let prepared = prepare_with(&study.gearbox, hcr, &t)?;
        let sw = time(repeats.min(2), || {
            // A fresh copy each time: the reduced models are built inside, as in a map cell.
            let fresh = prepare_with(&study.gearbox, hcr, &t);
            fresh.map(|p| {
                sweep_parts(
                    &[p],
                    &speeds,
                    &study.run_settings,
                    &|_: usize, _: usize| {},
                    SweepParts::RUN_UP,
                )
            })
        }) - prep;
        let _ = prepared;
        println!("\none HCR cell on one thread:");
        for (what, s) in [
            ("geometry (assess)", geo),
            ("mesh stiffness (TVMS)", tv),
            ("loaded STE", ste),
            ("gearbox model, modes, static state", prep),
            ("sweep of 141 speeds (reduced models incl.)", sw),
        ] {
            println!("  {what:<44} {:>10.3} ms", s * 1e3);
        }
        Ok(())
    })?;
    Ok(())
}
