//! Design maps (`hcr-explorer map`, `study::map`): a cell is the design it stands for, the
//! geometry over the plane follows the gear formulas, bad cells are rows with their reason,
//! and a map computed in shards by separate processes merges into the files of one run.

use std::f64::consts::PI;
use std::process::Command;

use hcr_explorer::sim::gearbox::sweep;
use hcr_explorer::sim::geometry::{GearPair, GeometryError};
use hcr_explorer::study::map::{Axis, CellStatus, Map, MapSpec};
use hcr_explorer::study::{prepare, Study};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hcr-explorer"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hcr-map-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn spec(x: &str, y: &str, speeds: Vec<f64>) -> MapSpec {
    MapSpec {
        x: Axis::parse("--x", x).unwrap(),
        y: Axis::parse("--y", y).unwrap(),
        base: "HCR".into(),
        speeds,
        min_tip: 0.25,
    }
}

/// The cell at the HCR design's own pressure angle and addendum coefficient is the HCR design:
/// its stiffness and its dynamics equal those the study computes for HCR, speed by speed.
#[test]
fn a_cell_at_a_designs_own_values_is_that_design() {
    let study = Study::embedded_default().unwrap();
    let hcr = study.design("HCR").unwrap();
    let (alpha, ha) = (
        hcr.config.pressure_angle_deg,
        hcr.config.addendum_coefficient,
    );
    let speeds = vec![2000.0, 5000.0, 8000.0, 11000.0];
    let map = Map::new(
        &study,
        spec(
            &format!("pressure_angle_deg={alpha}:{alpha}:1"),
            &format!("addendum_coefficient={ha}:{ha}:1"),
            speeds.clone(),
        ),
    )
    .unwrap();
    let cell = map.cell(0);
    assert_eq!(cell.status, CellStatus::Ok, "{}", cell.reason);
    assert!((cell.contact_ratio - hcr.pair.contact_ratio).abs() < 1e-12);
    let d = prepare(&study, hcr).unwrap();
    let s = sweep(
        std::slice::from_ref(&d),
        &speeds,
        &study.run_settings,
        &|_: usize, _: usize| {},
    );
    let rms: Vec<f64> = s[0]
        .points
        .iter()
        .map(|p| p.as_ref().unwrap().dmf.rms)
        .collect();
    let dynamics = cell.dynamics.unwrap();
    let max = rms.iter().copied().fold(f64::MIN, f64::max);
    let mean = rms.iter().sum::<f64>() / rms.len() as f64;
    assert!(
        (dynamics.dmf_rms_max - max).abs() <= 1e-9 * max,
        "{dynamics:?} {rms:?}"
    );
    assert!((dynamics.dmf_rms_mean - mean).abs() <= 1e-9 * mean);
    let t = hcr_explorer::study::designs::tvms(&study, hcr).unwrap();
    assert!((cell.mean_stiffness - t.total_stats.mean).abs() <= 1e-9 * t.total_stats.mean);
}

/// ε from the textbook formula, written here from the radii (ISO 21771): the length of the
/// path of contact over the base pitch.
fn contact_ratio_by_formula(p: &GearPair) -> f64 {
    let [g1, g2] = &p.gears;
    let path = (g1.tip_radius.powi(2) - g1.base_radius.powi(2)).sqrt()
        + (g2.tip_radius.powi(2) - g2.base_radius.powi(2)).sqrt()
        - p.center_distance * p.working_pressure_angle.sin();
    path / (PI * p.spec.module * p.spec.pressure_angle.cos())
}

/// Over the (α, ha*) plane: ε grows with the addendum and falls with the pressure angle, it
/// agrees with the textbook formula in every cell with a geometry, and the checks say what
/// the numbers show (a pointed tip has s_a ≤ 0, a thin tip s_a below the limit).
#[test]
fn the_geometry_over_the_plane_follows_the_gear_formulas() {
    let study = Study::embedded_default().unwrap();
    let map = Map::new(
        &study,
        spec(
            "pressure_angle_deg=14:26:13",
            "addendum_coefficient=0.8:1.6:9",
            Vec::new(),
        ),
    )
    .unwrap();
    let cells: Vec<usize> = (0..map.spec().cells()).collect();
    let r = map.run(&cells, &|_| {});
    let nx = 13;
    let mut by_status = [0usize; 4];
    for c in &r {
        by_status[c.status as usize] += 1;
        if c.status == CellStatus::Invalid {
            assert!(c.contact_ratio.is_nan() && !c.reason.is_empty());
            continue;
        }
        let (pair, _) = map.cell_config(c.index);
        let assessed = GearPair::assess(pair.to_spec().unwrap()).unwrap();
        let eps = contact_ratio_by_formula(&assessed.pair);
        assert!(
            (c.contact_ratio - eps).abs() < 1e-9,
            "cell {}: {} vs {eps}",
            c.index,
            c.contact_ratio
        );
        let s_min = c.tip_per_module[0].min(c.tip_per_module[1]);
        assert_eq!(
            c.checks.contains(&"pointed_tip"),
            s_min <= 0.0,
            "cell {}",
            c.index
        );
        if s_min > 0.0 {
            assert_eq!(
                c.checks.contains(&"thin_tip"),
                s_min < 0.25,
                "cell {}",
                c.index
            );
        }
        assert_eq!(c.status == CellStatus::Infeasible, !c.checks.is_empty());
        if c.status == CellStatus::Ok {
            assert!(c.mean_stiffness > 1e8 && c.ste_pp > 0.0 && c.reason.is_empty());
        }
        let (ix, iy) = map.spec().position(c.index);
        if ix + 1 < nx && !r[c.index + 1].contact_ratio.is_nan() {
            assert!(
                r[c.index + 1].contact_ratio < c.contact_ratio,
                "ε falls with α"
            );
        }
        if iy + 1 < 9 && !r[c.index + nx].contact_ratio.is_nan() {
            assert!(
                r[c.index + nx].contact_ratio > c.contact_ratio,
                "ε grows with ha*"
            );
        }
    }
    // The plane holds all three kinds of cell: the map is not one of only good designs.
    assert!(by_status[CellStatus::Ok as usize] > 20, "{by_status:?}");
    assert!(
        by_status[CellStatus::Infeasible as usize] > 10,
        "{by_status:?}"
    );
    assert!(by_status[CellStatus::Invalid as usize] > 0, "{by_status:?}");
}

/// `assess` lists every failing check, most fundamental first, and `new` refuses with the first.
#[test]
fn assess_lists_every_failing_check_and_new_reports_the_first() {
    let study = Study::embedded_default().unwrap();
    let mut spec = study.design("HCR").unwrap().pair.spec.clone();
    spec.pressure_angle = 14f64.to_radians();
    spec.addendum_coefficient = 1.55;
    let a = GearPair::assess(spec.clone()).unwrap();
    assert!(a.failed.len() >= 2, "{:?}", a.failed);
    assert!(a
        .failed
        .iter()
        .any(|e| matches!(e, GeometryError::Undercut { .. })));
    assert!(a
        .failed
        .iter()
        .any(|e| matches!(e, GeometryError::BeyondTangentPoint { .. })));
    assert_eq!(GearPair::new(spec).unwrap_err(), a.failed[0]);
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

const AXES: [&str; 6] = [
    "--x",
    "pressure_angle_deg=16:22:3",
    "--y",
    "addendum_coefficient=1.1:1.4:3",
    "--speeds",
    "3000:12000:3000",
];

/// Four processes each compute a shard at the same time; merged, they give the CSV, the
/// heat maps and map.json of one run, byte for byte. A shard cut off in the middle of a line
/// is resumed: the rerun computes only its missing cells, and the merge is again the same.
#[test]
fn shards_in_four_processes_merge_into_the_files_of_one_run() {
    let whole = tmp("whole");
    let text = run_ok(bin().arg("map").args(AXES).arg("--out-dir").arg(&whole));
    assert!(text.contains("best feasible cell of each metric"), "{text}");
    let shards = tmp("shards");
    let children: Vec<_> = (1..=4)
        .map(|k| {
            bin()
                .arg("map")
                .args(AXES)
                .args(["--shard", &format!("{k}/4"), "--out-dir"])
                .arg(&shards)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let merged = tmp("merged");
    run_ok(
        bin()
            .args(["map", "--merge"])
            .arg(&shards)
            .arg("--out-dir")
            .arg(&merged),
    );
    let files: Vec<String> = std::fs::read_dir(&whole)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(files.len() >= 12, "{files:?}");
    for f in &files {
        let (a, b) = (
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
        );
        assert!(a == b, "{f} differs between one run and the merged shards");
    }
    let csv = std::fs::read_to_string(whole.join("map.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 9);
    assert!(csv.lines().next().unwrap().contains("dmf_rms_max_n"));

    // A node that failed while writing: shard 2 loses its last line half-way.
    let shard2 = shards.join("map_shard_2_of_4.csv");
    let text = std::fs::read_to_string(&shard2).unwrap();
    std::fs::write(&shard2, &text[..text.len() - 20]).unwrap();
    let out = bin()
        .arg("map")
        .args(AXES)
        .args(["--shard", "2/4", "--out-dir"])
        .arg(&shards)
        .output()
        .unwrap();
    assert!(out.status.success());
    let note = String::from_utf8_lossy(&out.stderr);
    assert!(note.contains("1 cells already in"), "{note}");
    let again = tmp("again");
    run_ok(
        bin()
            .args(["map", "--merge"])
            .arg(&shards)
            .arg("--out-dir")
            .arg(&again),
    );
    assert_eq!(
        std::fs::read(again.join("map.csv")).unwrap(),
        csv.into_bytes()
    );

    // A shard of another map in the same folder is refused, not mixed in.
    let out = bin()
        .args(["map", "--x", "pressure_angle_deg=16:22:4", "--y"])
        .args(&AXES[3..])
        .args(["--shard", "2/4", "--out-dir"])
        .arg(&shards)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("different map"));
    for d in [whole, shards, merged, again] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Bad axes and shards are refused in one line that names the option, the value and the
/// allowed values.
#[test]
fn bad_axes_are_refused_with_the_field_and_its_range() {
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &[
                "--x",
                "modul_mm=1:2:3",
                "--y",
                "addendum_coefficient=1:1.4:3",
            ],
            &["modul_mm", "module_mm", "pressure_angle_deg"],
        ),
        (
            &[
                "--x",
                "pressure_angle_deg=5:20:3",
                "--y",
                "addendum_coefficient=1:1.4:3",
            ],
            &["--x", "pressure_angle_deg", "[10, 35] °"],
        ),
        (
            &[
                "--x",
                "pressure_angle_deg=16:20:0",
                "--y",
                "addendum_coefficient=1:1.4:3",
            ],
            &["count 0", "1 to 1000"],
        ),
        (
            &[
                "--x",
                "pressure_angle_deg=16:20:3",
                "--y",
                "pressure_angle_deg=16:20:3",
            ],
            &["both vary pressure_angle_deg"],
        ),
        (
            &[
                "--x",
                "pressure_angle_deg=16:20:3",
                "--y",
                "addendum_coefficient=1:1.4:3",
                "--shard",
                "5/4",
            ],
            &["--shard", "K/N"],
        ),
    ];
    for (args, needles) in cases {
        let out = bin()
            .arg("map")
            .args(args)
            .args(["--static", "--out-dir"])
            .arg(tmp("refused"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        for n in needles {
            assert!(err.contains(n), "missing {n} in {err}");
        }
    }
}

/// A folder another run is writing into is refused in one line, not mixed into: a whole map
/// and a sweep while the folder is held, a shard while its file is held.
#[test]
fn a_second_run_into_a_held_folder_or_shard_is_refused() {
    let dir = tmp("held");
    let claim = hcr_explorer::output::write::claim_dir(&dir).unwrap();
    for args in [
        vec![
            "map",
            "--x",
            "pressure_angle_deg=16:22:3",
            "--y",
            "addendum_coefficient=1.1:1.4:3",
            "--static",
        ],
        vec!["sweep", "--from", "3000", "--to", "3200", "--no-plots"],
    ] {
        let out = bin()
            .args(&args)
            .arg("--out-dir")
            .arg(&dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(
            err.contains("another hcr-explorer run is writing into"),
            "{err}"
        );
        assert!(!dir.join("map.csv").exists() && !dir.join("sweep.csv").exists());
    }
    drop(claim);
    let shard = |dir: &std::path::Path| {
        bin()
            .args([
                "map",
                "--x",
                "pressure_angle_deg=16:22:3",
                "--y",
                "addendum_coefficient=1.1:1.4:3",
            ])
            .args(["--static", "--shard", "1/2", "--out-dir"])
            .arg(dir)
            .output()
            .unwrap()
    };
    assert!(shard(&dir).status.success());
    let csv = dir.join("map_shard_1_of_2.csv");
    let held = std::fs::OpenOptions::new().append(true).open(&csv).unwrap();
    hcr_explorer::output::write::lock_file(&held, &csv).unwrap();
    let out = shard(&dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("another hcr-explorer run"));
    drop(held);
    assert!(
        shard(&dir).status.success(),
        "free again once the other run ends"
    );
    let _ = std::fs::remove_dir_all(dir);
}
