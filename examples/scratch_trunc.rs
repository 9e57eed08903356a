use hcr_explorer::io::cli::prepare_designs;
use hcr_explorer::io::config::Study;
use hcr_explorer::sim::gearbox::{periodic_steady_state, ReducedModel};
fn main() {
    let study = Study::embedded_default().unwrap();
    let s = study.run_settings;
    let designs = prepare_designs(&study, &[]).unwrap();
    for (di, rpm) in [(1usize, 5500.0), (0, 9300.0), (1, 12300.0)] {
        let d = &designs[di];
        let f_top = d.modes.highest_mesh_frequency(s.mode_mesh_share).unwrap();
        let full = ReducedModel::new(&d.model, &d.modes, f64::MAX).unwrap();
        let (r, _) = periodic_steady_state(&full, &d.modes, rpm, &s, false).unwrap();
        for k in [5.0, 6.0, 7.0, 8.0] {
            let red = ReducedModel::new(&d.model, &d.modes, k * f_top).unwrap();
            let (o, _) = periodic_steady_state(&red, &d.modes, rpm, &s, false).unwrap();
            let mut line = format!("{} {rpm} {k}x ({} states):", d.name, red.len());
            for (a, b) in o.accel.iter().flatten().zip(r.accel.iter().flatten()) {
                line += &format!(" {:.3}/{:.3}", 100.0 * (a.rms - b.rms) / b.rms, 100.0 * (a.pp - b.pp) / b.pp);
            }
            println!("{line}");
        }
        let mut line = String::from("  magnitudes rms:");
        for b in r.accel.iter().flatten() { line += &format!(" {:.2}", b.rms); }
        println!("{line}");
    }
}
