//! The command line as a user meets it: `hcr-explorer tvms` in each format, and clear errors
//! for bad input (exit code 2, a message naming the file, field, value and allowed range).

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hcr-explorer"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hcr-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The standard error of a refused command (exit status 2).
fn refusal(out: std::process::Output) -> String {
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stderr).unwrap()
}

/// Asserts that `text` mentions every one of `needles`.
fn assert_mentions(text: &str, needles: &[&str]) {
    for needle in needles {
        assert!(text.contains(needle), "missing {needle} in {text}");
    }
}

#[test]
fn tvms_table_shows_both_pairs_beside_the_paper() {
    let out = bin().arg("tvms").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "Standard",
        "HCR",
        "615,838",
        "1,286,885",
        "0.513",
        "0.332",
        "ISO 6336",
        "1.5562",
        "2.3747",
    ] {
        assert!(text.contains(needle), "missing {needle} in\n{text}");
    }
}

#[test]
fn tvms_json_has_the_documented_fields() {
    let out = bin().args(["tvms", "--format", "json"]).output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pairs = v["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 2);
    for p in pairs {
        let t = &p["total"];
        let (max, min, mean) = (
            t["max"].as_f64().unwrap(),
            t["min"].as_f64().unwrap(),
            t["mean"].as_f64().unwrap(),
        );
        assert!(min < mean && mean < max);
        assert!((t["delta"].as_f64().unwrap() - (max - min)).abs() < 1e-6 * max);
        assert!((t["variation"].as_f64().unwrap() - (max - min) / mean).abs() < 1e-12);
        // N/m: a spur pair of this size is 1e8 … 1e10 N/m.
        assert!(mean > 1e8 && mean < 1e10);
        assert!(
            p["single_pair"]["mean"].as_f64().unwrap() * p["contact_ratio"].as_f64().unwrap()
                - mean
                < 1e-6 * mean
        );
        assert!(p["iso6336"]["c_prime"].as_f64().unwrap() > 1e8);
        assert!(p["iso6336"]["c_gamma_alpha"].as_f64().unwrap() > 1e8);
    }
    assert_eq!(pairs[0]["name"], "Standard");
}

#[test]
fn tvms_csv_to_a_file_with_units_in_the_header() {
    let path = tmp("cycle.csv");
    let out = bin()
        .args([
            "tvms",
            "--format",
            "csv",
            "--root-model",
            "straight_neck",
            "--uf",
            "contact_height",
            "--out",
        ])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "pair,pinion_angle_deg,k_pair1_n_per_m,k_pair2_n_per_m,k_pair3_n_per_m,k_total_n_per_m,pairs_in_contact"
    );
    let mut hcr_angles = vec![];
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let n: usize = f[6].parse().unwrap();
        let ks: Vec<f64> = f[2..5]
            .iter()
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(ks.len(), n, "{l}");
        let total: f64 = f[5].parse().unwrap();
        assert!((ks.iter().sum::<f64>() - total).abs() < 1.0, "{l}");
        if f[0] == "HCR" {
            hcr_angles.push(f[1].parse::<f64>().unwrap());
        }
    }
    // One mesh cycle of a 36-tooth pinion is 10°.
    assert_eq!(hcr_angles.first().copied(), Some(0.0));
    assert!((hcr_angles.last().unwrap() - 10.0).abs() < 1e-6);
}

#[test]
fn a_bad_value_names_file_field_value_and_range() {
    let path = tmp("bad.toml");
    let study = hcr_explorer::study::DEFAULT_STUDY_TOML
        .replace("pressure_angle_deg = 18.0", "pressure_angle_deg = 50.0");
    std::fs::write(&path, study).unwrap();
    let out = bin()
        .args(["tvms", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    let err = refusal(out);
    assert_mentions(
        &err,
        &[
            "bad.toml",
            "\"HCR\"",
            "pressure_angle_deg",
            "50",
            "[10, 35]",
        ],
    );
    // One line, the range said once (not again as the cause of the pair's error).
    assert_eq!(err.lines().count(), 1, "{err}");
    assert_eq!(err.matches("outside the allowed range").count(), 1, "{err}");
    assert!(!err.contains("panicked"));
}

#[test]
fn a_failed_geometry_check_and_a_typo_are_clear_errors() {
    let path = tmp("pointed.toml");
    // The HCR pair (the second) with a profile shift that makes the pinion's tip pointed.
    let text = hcr_explorer::study::DEFAULT_STUDY_TOML;
    let at = text.rfind("profile_shift = [0.25, -0.383]").unwrap();
    let study = format!(
        "{}profile_shift = [1.2, -0.383]{}",
        &text[..at],
        &text[at + "profile_shift = [0.25, -0.383]".len()..]
    );
    std::fs::write(&path, study).unwrap();
    let out = bin()
        .args(["tvms", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    let err = refusal(out);
    assert!(err.contains("pointed") && err.contains("HCR"), "{err}");

    let path = tmp("typo.toml");
    std::fs::write(&path, "[[pair]]\nname = \"A\"\nmodule_m = 2.0\n").unwrap();
    let out = bin()
        .args(["tvms", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    let err = refusal(out);
    assert!(
        err.contains("typo.toml") && err.contains("module_m"),
        "{err}"
    );
    // One line: where (line, column, the pair), then the cause.
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert_mentions(
        &err,
        &["line 3, column 1", "pair \"A\"", "unknown field `module_m`"],
    );

    // Extra array elements are an error, not ignored.
    let path = tmp("teeth.toml");
    std::fs::write(
        &path,
        text.replacen("teeth = [36, 61]", "teeth = [36, 61, 5, 7, 9]", 1),
    )
    .unwrap();
    let out = bin()
        .args(["tvms", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    let err = refusal(out);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert_mentions(
        &err,
        &[
            "line 14, column 9",
            "pair \"Standard\"",
            "exactly 2 values, found 5",
        ],
    );

    let out = bin()
        .args(["tvms", "--config", "/nonexistent/study.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/study.toml"));
}

#[test]
fn modes_lists_frequencies_and_critical_speeds() {
    let out = bin()
        .args(["modes", "--pair", "HCR", "--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let d = &v[0];
    assert_eq!(d["name"], "HCR");
    assert_eq!(d["rigid_body_modes"], 1);
    let f: Vec<f64> = d["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    assert!(f.windows(2).all(|w| w[0] <= w[1]) && f[0] > 10.0);
    for c in d["critical_speeds"].as_array().unwrap() {
        let (rpm, h, hz) = (
            c["speed_rpm"].as_f64().unwrap(),
            c["harmonic"].as_f64().unwrap(),
            c["frequency_hz"].as_f64().unwrap(),
        );
        // h z₁ n / 60 = f with z₁ = 36.
        assert!((h * 36.0 * rpm / 60.0 - hz).abs() < 1e-6 * hz);
        assert!((1000.0..=15000.0).contains(&rpm));
    }
    let table = bin().args(["modes"]).output().unwrap();
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(text.contains("Standard") && text.contains("HCR") && text.contains("critical speeds"));
}

#[test]
fn run_writes_a_time_history_with_units() {
    let path = tmp("run.csv");
    let out = bin()
        .args(["run", "--pair", "hcr", "--speed", "9000", "--out"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = String::from_utf8(out.stderr).unwrap();
    assert!(
        summary.contains("HCR at 9000 rpm") && summary.contains("DMF RMS"),
        "{summary}"
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("t_s,delta_um,k_n_per_m,mesh_force_n,dmf_n,m1_x_m_s2"),
        "{header}"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    // The default (periodic) solution is recorded over one mesh period of at least 64 steps.
    assert!(rows.len() >= 64, "one mesh period of at least 64 steps");
    assert!(summary.contains("Floquet multiplier"), "{summary}");
    // The time column is exact: from 0 to one mesh period T = 60 / (z₁ n), never backwards;
    // a row repeats its time only at a stiffness jump (the value before it, then after), once
    // per period here (a pair leaves contact; the entry is at the period's ends).
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let period = 60.0 / (36.0 * 9000.0);
    assert!(t[0].abs() < 1e-15 && (t[t.len() - 1] - period).abs() < 1e-9 * period);
    assert!(t.windows(2).all(|w| w[1] >= w[0]));
    let repeats = t.windows(2).filter(|w| w[1] == w[0]).count();
    assert_eq!(repeats, 1, "one jump inside the period");
    let jump = t.windows(2).position(|w| w[1] == w[0]).unwrap();
    assert!(
        (rows[jump][2] - rows[jump + 1][2]).abs() > 1e7,
        "the mesh stiffness jumps there"
    );
    // DMF is the mesh force minus its time mean over the window: its time average is zero.
    let mean_dmf = t
        .windows(2)
        .zip(rows.windows(2))
        .map(|(tw, rw)| 0.5 * (tw[1] - tw[0]) * (rw[0][4] + rw[1][4]))
        .sum::<f64>()
        / period;
    assert!(mean_dmf.abs() < 1e-2, "{mean_dmf}");
}

#[test]
fn run_by_newmark_records_a_window_of_twenty_periods() {
    // On the coarse grid (refinement 1): the default refinement makes the full-model run 16
    // times longer, which this test of the path does not need.
    let study = tmp("coarse.toml");
    let text =
        hcr_explorer::study::DEFAULT_STUDY_TOML.to_string() + "\n[simulation]\nrefinement = 1\n";
    std::fs::write(&study, text).unwrap();
    let out = bin()
        .args([
            "run", "--pair", "HCR", "--speed", "12000", "--method", "newmark", "--format", "csv",
            "--config",
        ])
        .arg(&study)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = String::from_utf8(out.stderr).unwrap();
    assert!(summary.contains("mesh periods of Newmark"), "{summary}");
    let rows = String::from_utf8(out.stdout).unwrap().lines().count() - 1;
    assert!(
        rows >= 20 * 64,
        "a window of at least 20 mesh periods of 64 steps: {rows}"
    );
}

#[test]
fn stability_marks_the_unstable_range_a_long_full_model_run_shows() {
    // At ζ_m = 0.02 the Standard design is parametrically unstable at 10,300 and 10,400 rpm:
    // a full-model Newmark run from the static state grows there without bound (DMF RMS
    // 3.3 kN → 4.8e7 N in 30 s) and settles at 10,500 rpm (2,745.8 N, periodic solution
    // 2,745.7 N) — measured once, see the README. The chart must say the same.
    let dir = tmp("stability");
    let out = bin()
        .args([
            "stability",
            "--contact",
            "linear",
            "--pair",
            "Standard",
            "--from",
            "10200",
            "--to",
            "10500",
            "--step",
            "100",
            "--zeta-min",
            "0.02",
            "--zeta-max",
            "0.02",
            "--zeta-count",
            "1",
            "--out-dir",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("stability.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "design,speed_rpm,mesh_damping_ratio,max_floquet_multiplier,growth_rate_1_s,floquet_mode,stable,contact_law,free_flight_fraction"
    );
    let verdict: Vec<(f64, bool)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[1].parse().unwrap(), f[f.len() - 3] == "true")
        })
        .collect();
    assert_eq!(
        verdict,
        vec![
            (10200.0, true),
            (10300.0, false),
            (10400.0, false),
            (10500.0, true)
        ]
    );
    let png = std::fs::read(dir.join("stability_Standard.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let out = bin()
        .args(["stability", "--zeta-max", "2"])
        .output()
        .unwrap();
    let err = refusal(out);
    assert!(
        err.contains("--zeta-max = 2") && err.contains("[0, 1]"),
        "{err}"
    );
}

#[test]
fn run_refuses_a_bad_speed_and_an_unknown_pair() {
    let out = bin()
        .args(["run", "--pair", "HCR", "--speed=-5"])
        .output()
        .unwrap();
    let err = refusal(out);
    assert!(
        err.contains("--speed = -5") && err.contains("[10, 100000]"),
        "{err}"
    );
    let out = bin()
        .args(["run", "--pair", "Helical", "--speed", "3000"])
        .output()
        .unwrap();
    let err = refusal(out);
    assert!(
        err.contains("Helical") && err.contains("Standard, HCR"),
        "{err}"
    );
}

#[test]
fn sweep_writes_csv_and_plots_and_prints_the_paper_tables() {
    let dir = tmp("sweep");
    let out = bin()
        .args([
            "sweep",
            "--contact",
            "linear",
            "--from",
            "9800",
            "--to",
            "10000",
            "--step",
            "200",
            "--out-dir",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Standard error is a pipe here: progress comes as lines, the last at 100 %.
    let progress = String::from_utf8_lossy(&out.stderr);
    assert!(
        progress
            .lines()
            .any(|l| l.starts_with("sweep: 4/4 runs (100 %)")),
        "{progress}"
    );
    let report = String::from_utf8(out.stdout).unwrap();
    for needle in ["Table 3", "Table 4", "Table 5", "largest DMF RMS peaks"] {
        assert!(report.contains(needle), "missing {needle}:\n{report}");
    }
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("design,speed_rpm,status,periods,steps_per_period,mean_force_n,dmf_rms_n,dmf_pp_n,m1_x_rms_m_s2"));
    assert!(
        header.ends_with(
            "max_floquet_multiplier,floquet_growth_rate_1_s,floquet_mode,branch,\
             free_flight_fraction,back_contact_fraction,back_impacts_per_period,jumped_here,\
             periodicity,long_run_periods,long_run_dmf_rms_n,long_run_dmf_rms_error_n,\
             long_run_dmf_pp_n,error"
        ),
        "{header}"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4, "2 designs × 2 speeds");
    // Table 3's row at 10,000 rpm shows the DMF RMS the CSV has for each design there.
    let table3 = report
        .lines()
        .skip_while(|l| !l.starts_with("Table 3"))
        .take_while(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("\n");
    for design in ["Standard", "HCR"] {
        let row = rows
            .iter()
            .find(|r| r.starts_with(&format!("{design},10000.0,")))
            .unwrap();
        let rms: f64 = row.split(',').nth(6).unwrap().parse().unwrap();
        assert!(rms > 1.0, "{row}");
        let cell = format!("{rms:.1}");
        assert!(
            table3
                .lines()
                .any(|l| l.contains(design) && l.contains(&cell)),
            "Table 3 has no {design} row with {cell}:\n{table3}"
        );
    }
    for name in ["dmf_rms.png", "dmf_pp.png", "m1x_rms.png", "m4y_rms.png"] {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{name}");
        assert!(bytes.len() > 10_000, "{name} has content");
    }
}

/// Fraction of the pixels of an RGBA image in [x0, x1) × [y0, y1) close to `rgb`.
#[cfg(feature = "gui")]
fn colour_share(
    px: &[u8],
    w: usize,
    (x0, y0, x1, y1): (usize, usize, usize, usize),
    rgb: [u8; 3],
) -> f64 {
    let mut hit = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = 4 * (y * w + x);
            hit += usize::from((0..3).all(|c| px[i + c].abs_diff(rgb[c]) < 40));
        }
    }
    hit as f64 / ((x1 - x0) * (y1 - y0)) as f64
}

#[cfg(feature = "gui")]
#[test]
fn screenshot_renders_the_explorer_with_its_sweep_and_refuses_a_bad_size() {
    // As the window: the sweep of both designs runs first, so the sweep plot (bottom right)
    // holds the Standard (red) and HCR (blue) curves; --no-sweep leaves it empty.
    let dir = tmp("shots");
    std::fs::create_dir_all(&dir).unwrap();
    let sweep_plot = (1000, 655, 1275, 760);
    let (red, blue) = ([200, 60, 40], [30, 100, 200]);
    for (flag, filled) in [(None, true), (Some("--no-sweep"), false)] {
        let out_png = dir.join(format!("explorer-{filled}.png"));
        let mut cmd = bin();
        cmd.args(["screenshot", "--design", "Standard", "--out"])
            .arg(&out_png);
        cmd.args(flag);
        // As from a plain ssh session: the graphics stack's probe says nothing of it.
        cmd.env_remove("XDG_RUNTIME_DIR");
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
        let decoder = png::Decoder::new(std::io::BufReader::new(
            std::fs::File::open(&out_png).unwrap(),
        ));
        let mut reader = decoder.read_info().unwrap();
        let mut px = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut px).unwrap();
        assert_eq!(
            (info.width, info.height),
            (1280, 800),
            "native size by default"
        );
        assert_eq!(info.color_type, png::ColorType::Rgba);
        for (name, rgb) in [("Standard", red), ("HCR", blue)] {
            let share = colour_share(&px, 1280, sweep_plot, rgb);
            assert_eq!(share > 0.002, filled, "{name} in the sweep plot: {share}");
        }
    }
    // Written whole (temporary file, then rename): nothing else is left in the folder.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    let out = bin()
        .args(["screenshot", "--width", "20", "--out"])
        .arg(dir.join("tiny.png"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--width = 20") && err.contains("[64, 8192]"),
        "{err}"
    );
    assert!(!dir.join("tiny.png").exists());
    // A design the model refuses (a helix angle) is refused before any window, in one line
    // (it once waited ten minutes for a steady state that never came).
    let helix = dir.join("helix.toml");
    std::fs::write(
        &helix,
        hcr_explorer::study::DEFAULT_STUDY_TOML.replacen(
            "name = \"HCR\"",
            "name = \"HCR\"\nhelix_angle_deg = 30",
            1,
        ),
    )
    .unwrap();
    let out = bin()
        .args(["screenshot", "--design", "HCR", "--config"])
        .arg(&helix)
        .arg("--out")
        .arg(dir.join("helix.png"))
        .output()
        .unwrap();
    let err = refusal(out);
    assert!(
        err.contains("helix angle 30° must be 0") && err.lines().count() == 1,
        "{err}"
    );
    assert!(!dir.join("helix.png").exists());
}

#[test]
fn run_and_sweeps_of_any_range_give_one_answer_at_a_speed() {
    // The modal basis is chosen by the speed, not by the range asked (a sweep that ended at
    // 1,000 rpm once gave 44 N there, one ending at 2,000 rpm 684 N, a longer one 775 N).
    let json = |args: &[&str]| -> serde_json::Value {
        let out = bin().args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let dir = tmp("ranges");
    let dir = dir.to_str().unwrap();
    let run = json(&[
        "run", "--pair", "Standard", "--speed", "1000", "--format", "json",
    ]);
    let want = run["dmf"]["rms"].as_f64().unwrap();
    assert!(want > 100.0, "{want}");
    for range in [
        ["1000", "1000", "100"],
        ["1000", "2000", "500"],
        ["1000", "15000", "1000"],
    ] {
        let sweep = json(&[
            "sweep",
            "--pair",
            "Standard",
            "--from",
            range[0],
            "--to",
            range[1],
            "--step",
            range[2],
            "--no-plots",
            "--format",
            "json",
            "--out-dir",
            dir,
        ]);
        let p = &sweep[0]["points"][0];
        assert_eq!(p["speed_rpm"].as_f64(), Some(1000.0));
        let got = p["dmf"]["rms"].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "range {range:?}: {got} vs run {want}"
        );
        assert_eq!(p["accel"], run["accel"], "range {range:?}");
    }
}

/// The embedded study's two pair blocks (Standard, HCR), each from its `[[pair]]` line.
fn pair_blocks() -> (String, String, String) {
    let text = hcr_explorer::study::DEFAULT_STUDY_TOML;
    let first = text.find("[[pair]]").unwrap();
    let second = text[first + 1..].find("[[pair]]").unwrap() + first + 1;
    (
        text[..first].to_string(),
        text[first..second].to_string(),
        text[second..].to_string(),
    )
}

/// Table 3 of a one-speed sweep at 1,000 rpm of `study` (`pairs` selected): its lines, and
/// each design's DMF RMS from the JSON of the same sweep.
fn table3_at_1000(study: &str, pairs: &[&str]) -> (Vec<String>, Vec<(String, f64)>) {
    let path = tmp(&format!("ids-{}.toml", study.len() + pairs.len()));
    std::fs::write(&path, study).unwrap();
    let dir = tmp("ids-out");
    let run = |json: bool| {
        let mut args: Vec<String> = ["sweep", "--from", "1000", "--to", "1000", "--no-plots"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for p in pairs {
            args.push("--pair".into());
            args.push(p.to_string());
        }
        if json {
            args.extend(["--format".into(), "json".into()]);
        }
        let out = bin()
            .args(&args)
            .arg("--config")
            .arg(&path)
            .arg("--out-dir")
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let table: Vec<String> = run(false)
        .lines()
        .skip_while(|l| !l.starts_with("Table 3"))
        .take_while(|l| !l.is_empty())
        .map(String::from)
        .collect();
    let json: serde_json::Value = serde_json::from_str(&run(true)).unwrap();
    let rms = json
        .as_array()
        .unwrap()
        .iter()
        .map(|d| {
            (
                d["name"].as_str().unwrap().to_string(),
                d["points"][0]["dmf"]["rms"].as_f64().unwrap(),
            )
        })
        .collect();
    (table, rms)
}

/// The line of Table 3 for design `name`.
fn row<'a>(table: &'a [String], name: &str) -> &'a str {
    table
        .iter()
        .find(|l| l.split_whitespace().any(|w| w == name))
        .unwrap_or_else(|| panic!("no row for {name}: {table:#?}"))
}

#[test]
fn designs_are_found_by_their_role_whatever_their_order_and_number() {
    // Each design's row carries its own DMF RMS, the paper's value of the design it stands
    // for, and its reduction against the standard design; a design without a role shows no
    // paper value.
    let (head, standard, hcr) = pair_blocks();
    let check = |table: &[String], rms: &[(String, f64)]| {
        let get = |n: &str| rms.iter().find(|(m, _)| m == n).map(|r| r.1);
        for (name, v) in rms {
            assert!(
                row(table, name).contains(&format!("{v:.1}")),
                "{name}: {table:#?}"
            );
        }
        if let Some(s) = get("Standard") {
            assert!(row(table, "Standard").contains("145.2"), "{table:#?}");
            if let Some(h) = get("HCR") {
                let reduction = format!("{:+.1}%", 100.0 * (s - h) / s);
                assert!(
                    row(table, "HCR").contains(&reduction),
                    "{reduction}: {table:#?}"
                );
                assert!(row(table, "HCR").contains("131.9"), "{table:#?}");
            }
        } else if get("HCR").is_some() {
            assert!(row(table, "HCR").contains("131.9"), "{table:#?}");
            assert!(
                !row(table, "HCR").contains('+'),
                "no baseline, no reduction"
            );
        }
    };
    // The pairs in reverse order.
    let reversed = format!("{head}{hcr}\n{standard}");
    let (table, rms) = table3_at_1000(&reversed, &[]);
    assert_eq!(rms[0].0, "HCR");
    check(&table, &rms);
    // Only the HCR pair.
    let (table, rms) = table3_at_1000(&format!("{head}{hcr}"), &[]);
    assert_eq!(rms.len(), 1);
    check(&table, &rms);
    // --pair HCR --pair Standard on the embedded order.
    let (table, rms) = table3_at_1000(
        hcr_explorer::study::DEFAULT_STUDY_TOML,
        &["HCR", "Standard"],
    );
    assert_eq!(rms[0].0, "HCR");
    check(&table, &rms);
    // Three pairs: a third without a paper role, between the two.
    let mid = hcr
        .replace("name = \"HCR\"", "name = \"Mid\"")
        .replace("pressure_angle_deg = 18.0", "pressure_angle_deg = 21.0");
    let mid = &mid[..mid.find("[pair.paper]").unwrap()];
    let three = format!("{head}{standard}\n{mid}\n{hcr}");
    let (table, rms) = table3_at_1000(&three, &[]);
    assert_eq!(rms.len(), 3);
    check(&table, &rms);
    let (s, m) = (rms[0].1, rms[1].1);
    let mid_row = row(&table, "Mid");
    assert!(
        mid_row.contains(&format!("{:+.1}%", 100.0 * (s - m) / s)),
        "{mid_row}"
    );
    assert!(mid_row.contains('—'), "no paper value for Mid: {mid_row}");
}

#[test]
fn a_fifth_measurement_point_in_the_study_file_is_an_output_everywhere() {
    // Channels are data: a point added in the study file shows up in `run`'s CSV and JSON
    // without any other change.
    let points = "\n[gearbox]\nmeasurement_points = [\n  { name = \"M1\", shaft = \"input\", position_mm = 50.0 },\n  { name = \"M2\", shaft = \"input\", position_mm = 250.0 },\n  { name = \"M3\", shaft = \"output\", position_mm = 50.0 },\n  { name = \"M4\", shaft = \"output\", position_mm = 250.0 },\n  { name = \"M5\", shaft = \"input\", position_mm = 150.0, on = \"shaft\" },\n]\n";
    let path = tmp("five.toml");
    std::fs::write(
        &path,
        format!("{}{points}", hcr_explorer::study::DEFAULT_STUDY_TOML),
    )
    .unwrap();
    let run = |format: &str| {
        let out = bin()
            .args([
                "run", "--pair", "HCR", "--speed", "3000", "--format", format, "--config",
            ])
            .arg(&path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (
            String::from_utf8(out.stdout).unwrap(),
            String::from_utf8(out.stderr).unwrap(),
        )
    };
    let (csv, summary) = run("csv");
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with("m4_x_m_s2,m4_y_m_s2,m5_x_m_s2,m5_y_m_s2"),
        "{header}"
    );
    assert!(summary.contains("M5 x: RMS"), "{summary}");
    let (json, _) = run("json");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let m5 = v["accel"]["m5_y"]["rms"].as_f64().unwrap();
    // The gear's own node moves far more than a pedestal under a bearing.
    let m1 = v["accel"]["m1_y"]["rms"].as_f64().unwrap();
    assert!(m5 > m1 && m1 > 0.0, "M5 {m5}, M1 {m1}");
}

#[test]
fn run_with_the_nonlinear_mesh_follows_a_branch_and_says_when_two_steady_states_coexist() {
    // Standard at 6,000 rpm: the run-up stays on the small orbit with the teeth in contact, the
    // run-down comes down on the large orbit of the leaning resonance (contact loss and
    // back-side impacts). Both are stable; each run names the other.
    let mut got = Vec::new();
    for branch in ["up", "down"] {
        let out = bin()
            .args([
                "run",
                "--contact",
                "nonlinear",
                "--pair",
                "Standard",
                "--speed",
                "6000",
                "--branch",
                branch,
                "--format",
                "json",
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(
            err.contains("two stable steady states coexist at 6000 rpm"),
            "{err}"
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let rms = v["dmf"]["rms"].as_f64().unwrap();
        let free = v["contact"]["free_fraction"].as_f64().unwrap();
        assert!(v["floquet"]["max_multiplier"].as_f64().unwrap() < 1.0);
        got.push((rms, free));
    }
    assert_eq!(got[0].1, 0.0, "run-up: the teeth stay in contact");
    assert!(got[1].1 > 0.1, "run-down: contact lost");
    assert!(got[1].0 > 5.0 * got[0].0, "{got:?}");
    // --branch without the nonlinear mesh is refused in one line.
    let out = bin()
        .args([
            "run",
            "--contact",
            "linear",
            "--pair",
            "Standard",
            "--speed",
            "6000",
            "--branch",
            "up",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--contact nonlinear"), "{err}");
}

fn ste_json(args: &[&str]) -> serde_json::Value {
    let out = bin()
        .args(["ste", "--format", "json"])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn ste_reports_the_loaded_contact_with_the_pinned_json_keys() {
    let v = ste_json(&[]);
    let pairs = v["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 2);
    let mut pp = vec![];
    for p in pairs {
        assert_eq!(p["torque_nm"].as_f64(), Some(200.0));
        let ste = &p["ste"];
        let mean = ste["mean_um"].as_f64().unwrap();
        // A few µm under 200 N·m on a 33 mm face: F / K with K ≈ 7e8 N/m.
        assert!(mean > 2.0 && mean < 20.0, "{mean}");
        assert_eq!(ste["harmonics_um"].as_array().unwrap().len(), 3);
        pp.push(ste["pp_um"].as_f64().unwrap());
        // Perfect involutes: every pair in contact carries load.
        let lcr = p["loaded_contact_ratio"].as_f64().unwrap();
        assert!((lcr - p["contact_ratio"].as_f64().unwrap()).abs() < 1e-9);
        let share = p["max_load_share"].as_f64().unwrap();
        assert!(share > 0.0 && share <= 1.0);
    }
    // The Standard pair alternates one and two pairs in contact; the HCR pair two and three:
    // its STE varies less.
    assert!(pp[1] < 0.6 * pp[0], "{pp:?}");
    assert!((pairs[0]["max_load_share"].as_f64().unwrap() - 1.0).abs() < 1e-12);

    // Twice the torque without relief: twice the STE (F / K is linear in F).
    let v2 = ste_json(&["--torque", "400", "--pair", "HCR"]);
    let pp2 = v2["pairs"][0]["ste"]["pp_um"].as_f64().unwrap();
    assert!((pp2 / pp[1] - 2.0).abs() < 1e-9);
}

#[test]
fn ste_takes_the_relief_from_the_file_and_the_command_line_overrides_it() {
    let path = tmp("relief.toml");
    let study = hcr_explorer::study::DEFAULT_STUDY_TOML.replacen(
        "[pair.paper]",
        "[pair.relief]\npinion_um = 8.0\npinion_length_mm = 3.0\ngear_um = 8.0\ngear_length_mm = 3.0\n\n[pair.paper]",
        1,
    );
    std::fs::write(&path, study).unwrap();
    let cfg = path.to_str().unwrap();
    let v = ste_json(&["--config", cfg, "--pair", "Standard"]);
    let p = &v["pairs"][0];
    assert_eq!(p["relief"]["pinion_um"].as_f64(), Some(8.0));
    assert_eq!(p["relief"]["gear_length_mm"].as_f64(), Some(3.0));
    let with = p["ste"]["pp_um"].as_f64().unwrap();
    let without = p["unmodified_ste"]["pp_um"].as_f64().unwrap();
    // The relief lifts the mean (the gaps close first) and, near the deflection under load,
    // smooths the STE.
    assert!(
        p["ste"]["mean_um"].as_f64().unwrap() > p["unmodified_ste"]["mean_um"].as_f64().unwrap()
    );
    assert!(with < without, "{with} vs {without}");
    let v = ste_json(&[
        "--config",
        cfg,
        "--pair",
        "Standard",
        "--pinion-relief-um",
        "0",
        "--gear-relief-um",
        "0",
    ]);
    let p = &v["pairs"][0];
    assert_eq!(p["ste"]["pp_um"], p["unmodified_ste"]["pp_um"]);

    // Too long for the path of contact (12.28 mm): the option, its value and the range.
    let out = bin()
        .args([
            "ste",
            "--pair",
            "Standard",
            "--pinion-relief-length-mm",
            "20",
        ])
        .output()
        .unwrap();
    let err = refusal(out);
    assert_mentions(
        &err,
        &[
            "\"Standard\"",
            "--pinion-relief-length-mm",
            "20",
            "[0, 12.28",
            "mm",
        ],
    );
    // The bound as the message prints it is accepted (it is the whole path).
    let out = bin()
        .args([
            "ste",
            "--pair",
            "Standard",
            "--pinion-relief-length-mm",
            "12.2825",
        ])
        .args(["--pinion-relief-um", "5"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A negative value reaches the range check (not the argument parser).
    let out = bin()
        .args(["ste", "--pinion-relief-um", "-5"])
        .output()
        .unwrap();
    let err = refusal(out);
    assert!(err.contains("--pinion-relief-um = -5"), "{err}");
    // An amount without a length, in the file.
    std::fs::write(
        &path,
        hcr_explorer::study::DEFAULT_STUDY_TOML.replacen(
            "[pair.paper]",
            "[pair.relief]\ngear_um = 5.0\n\n[pair.paper]",
            1,
        ),
    )
    .unwrap();
    let out = bin().args(["ste", "--config", cfg]).output().unwrap();
    let err = refusal(out);
    assert_mentions(&err, &["relief.toml", "gear_um = 5", "gear_length_mm"]);
}

#[test]
fn ste_map_and_optimise_write_the_harris_map() {
    let dir = tmp("harris");
    let out = bin()
        .args([
            "ste",
            "--optimise",
            "--pair",
            "HCR",
            "--format",
            "json",
            "--out-dir",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = &v["pairs"][0];
    let opt = p["optimum"]["value_um"].as_f64().unwrap();
    assert_eq!(p["ste"]["pp_um"].as_f64(), Some(opt));
    assert!(opt < 0.5 * p["unmodified_ste"]["pp_um"].as_f64().unwrap());
    let png = std::fs::read(dir.join("harris_HCR.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    let csv = std::fs::read_to_string(dir.join("harris_HCR.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "pair,pinion_relief_um,pinion_relief_length_mm,gear_relief_um,gear_relief_length_mm,shape,torque_nm,ste_pp_um,ste_first_harmonic_um"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 11 * 41);
    // The curve of the optimum itself passes through its value at the design torque.
    let pinion = p["relief"]["pinion_um"].as_f64().unwrap();
    let at_design = rows
        .iter()
        .find(|r| {
            (r[1].parse::<f64>().unwrap() - pinion).abs() < 1e-3
                && r[6].parse::<f64>().unwrap() == 200.0
        })
        .expect("the optimum's curve at 200 N·m");
    assert!((at_design[7].parse::<f64>().unwrap() - opt).abs() < 1e-5);
}

/// Output piped into a reader that stops early (`| head -1`), and a standard error nobody reads:
/// the command neither panics (exit 101) nor stops before its files are written.
#[test]
fn closed_pipes_neither_panic_nor_lose_the_files() {
    let dir = tmp("closed-pipes");
    let _ = std::fs::remove_dir_all(&dir);
    for args in [
        vec![
            "stability",
            "--from",
            "1000",
            "--to",
            "1100",
            "--step",
            "100",
            "--zeta-count",
            "2",
        ],
        vec!["ste", "--map"],
        vec!["tvms"],
    ] {
        let status = with_closed_pipes(bin().args(&args).arg("--out-dir").arg(&dir));
        if args[0] == "tvms" {
            // tvms takes no --out-dir: clap's refusal (exit 2), still no panic.
            assert_eq!(status.code(), Some(2), "{args:?}");
        } else {
            assert_eq!(status.code(), Some(0), "{args:?}");
        }
    }
    assert!(dir.join("stability.csv").is_file());
    assert!(dir.join("stability_Standard.png").is_file());
    assert!(dir.join("harris_HCR.csv").is_file());
    // And tvms with its report on a closed pipe.
    assert_eq!(with_closed_pipes(bin().arg("tvms")).code(), Some(0));
    // Every other command: modes and run (reports only), a sweep and a map (files too).
    for args in [
        vec!["modes", "--pair", "HCR"],
        vec!["run", "--pair", "HCR", "--speed", "3000"],
    ] {
        assert_eq!(
            with_closed_pipes(bin().args(&args)).code(),
            Some(0),
            "{args:?}"
        );
    }
    let sweep_dir = dir.join("sweep");
    let status = with_closed_pipes(
        bin()
            .args(["sweep", "--from", "1000", "--to", "1100", "--step", "100"])
            .arg("--out-dir")
            .arg(&sweep_dir),
    );
    assert_eq!(status.code(), Some(0));
    assert!(sweep_dir.join("sweep.csv").is_file() && sweep_dir.join("dmf_rms.png").is_file());
    let map_dir = dir.join("map");
    let status = with_closed_pipes(
        bin()
            .args(["map", "--static", "--pair", "HCR"])
            .args(["--x", "pressure_angle_deg=18:20:2"])
            .args(["--y", "addendum_coefficient=1.2:1.3:2"])
            .arg("--out-dir")
            .arg(&map_dir),
    );
    assert_eq!(status.code(), Some(0));
    assert!(map_dir.join("map.csv").is_file() && map_dir.join("map.json").is_file());
}

/// Runs `cmd` with both read ends of its output pipes closed at once, so that every write
/// to them fails (EPIPE); returns how it ended.
fn with_closed_pipes(cmd: &mut Command) -> std::process::ExitStatus {
    let mut child = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    child.wait().unwrap()
}

#[test]
fn relief_enters_the_dynamics_with_the_nonlinear_mesh() {
    let run = |extra: &[&str]| {
        let out = bin()
            .args([
                "run", "--pair", "Standard", "--speed", "3000", "--format", "json",
            ])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (v, String::from_utf8(out.stderr).unwrap())
    };
    let nl = ["--contact", "nonlinear"];
    let (plain, _) = run(&nl);
    // The nonlinear mesh is the default: no `--contact`, the same answer.
    let (default, _) = run(&[]);
    assert!(
        !default["contact"].is_null(),
        "the default mesh is the nonlinear one"
    );
    assert_eq!(default["dmf"]["rms"], plain["dmf"]["rms"]);
    let (opt, note) = run(&[&nl[..], &["--relief", "optimal"]].concat());
    assert_mentions(&note, &["\"Standard\"", "tip relief", "in the dynamics"]);
    // The optimal relief cuts the loaded STE P-P about tenfold (docs/ste.md: 4.35 → 0.42 µm at
    // 200 N·m); the excitation of the mesh falls with it, so does the DMF.
    let rms = |v: &serde_json::Value| v["dmf"]["rms"].as_f64().unwrap();
    assert!(
        rms(&opt) < 0.3 * rms(&plain),
        "DMF RMS {} with the relief, {} without",
        rms(&opt),
        rms(&plain)
    );
    // Each period a pair takes up load where its gap closes and another gives it off: the
    // events of the per-pair law, while the flanks stay in contact.
    assert!(opt["contact"]["pair_events"].as_u64().unwrap() >= 2);
    assert_eq!(opt["contact"]["events"].as_u64(), Some(0));
    assert_eq!(plain["contact"]["pair_events"].as_u64(), Some(0));
    // The static mesh force is the load's either way.
    let mean = |v: &serde_json::Value| v["mean_force"].as_f64().unwrap();
    assert!((mean(&opt) - mean(&plain)).abs() < 1e-6 * mean(&plain));

    // The linear mesh cannot carry it, and says so; `--relief none` runs the plain pair.
    let (linear, note) = run(&["--contact", "linear", "--relief", "optimal"]);
    assert_mentions(&note, &["not in these dynamics", "--contact nonlinear"]);
    let (none, note) = run(&[&nl[..], &["--relief", "none"]].concat());
    assert!(!note.contains("tip relief"), "{note}");
    assert_eq!(rms(&none), rms(&plain));
    assert!(linear["contact"].is_null());
}

#[test]
fn a_signal_at_any_moment_leaves_no_temporary_file_and_no_half_written_set() {
    // SIGINT or SIGTERM at pseudo-random moments of a short sweep: half the trials signal
    // 0–3 ms after the first temporary file of its output set appears (the writing), the others
    // at a random moment of the run. Afterwards no temporary file is left, and the set of
    // outputs (the CSV and its four plots) is there whole or not at all.
    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as u64;
    let mut state = seed | 1;
    let mut random = move |n: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % n
    };
    let set = [
        "sweep.csv",
        "dmf_rms.png",
        "dmf_pp.png",
        "m1x_rms.png",
        "m4y_rms.png",
    ];
    let (mut during_writing, mut signalled) = (0, 0);
    for trial in 0..16 {
        let dir = tmp(&format!("signal-{trial}"));
        let _ = std::fs::remove_dir_all(&dir);
        let mut child = bin()
            .args(["sweep", "--from", "1000", "--to", "1400", "--step", "100"])
            .arg("--out-dir")
            .arg(&dir)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let temporary = |d: &std::path::Path| -> bool {
            std::fs::read_dir(d).is_ok_and(|entries| {
                entries
                    .flatten()
                    .any(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            })
        };
        let at_writing = trial % 2 == 0;
        // Not in the process's first 100 ms: before it has installed its handler (at the start
        // of main) a signal takes the default action, which also leaves nothing written, but
        // exits without the status 130 this test checks (trial 11 of one run was killed so).
        let deadline = std::time::Instant::now()
            + std::time::Duration::from_millis(if at_writing {
                60_000
            } else {
                100 + random(1500)
            });
        let mut sent = false;
        while child.try_wait().unwrap().is_none() {
            let now = std::time::Instant::now();
            let seen = at_writing && temporary(&dir);
            if seen || now >= deadline {
                if seen {
                    std::thread::sleep(std::time::Duration::from_micros(random(3000)));
                    during_writing += 1;
                }
                let sig = if trial % 4 < 2 {
                    libc::SIGINT
                } else {
                    libc::SIGTERM
                };
                // SAFETY: kill takes a process id and a signal number, and no memory.
                unsafe { libc::kill(child.id() as i32, sig) };
                sent = true;
                break;
            }
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        let status = child.wait().unwrap();
        assert!(
            !temporary(&dir),
            "trial {trial}: a temporary file is left (seed {seed})"
        );
        let present: Vec<bool> = set.iter().map(|f| dir.join(f).exists()).collect();
        assert!(
            present.iter().all(|&p| p) || present.iter().all(|&p| !p),
            "trial {trial}: a half-written set {present:?} (seed {seed})"
        );
        if sent && !status.success() {
            signalled += 1;
            assert_eq!(status.code(), Some(130), "trial {trial} (seed {seed})");
        }
    }
    assert!(
        during_writing >= 4 && signalled >= 4,
        "the trials hit the writing {during_writing} times and stopped the run {signalled} times"
    );
}

/// Waits for `child` at most `seconds`; past that kills it and gives `None`.
fn wait_bounded(child: &mut std::process::Child, seconds: u64) -> Option<std::process::ExitStatus> {
    let started = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status);
        }
        if started.elapsed() > std::time::Duration::from_secs(seconds) {
            let _ = child.kill();
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}

/// Whether `text` has a NaN or an infinity among its words.
fn has_non_finite(text: &str) -> bool {
    text.split(|c: char| !(c.is_alphanumeric() || c == '-'))
        .any(|t| matches!(t, "NaN" | "nan" | "inf" | "-inf" | "Infinity"))
}

/// The binary under the command-line fuzz: this build's, or `HCR_EXPLORER_BIN` (another build,
/// for a before-and-after count).
fn fuzz_bin() -> Command {
    match std::env::var_os("HCR_EXPLORER_BIN") {
        Some(path) => Command::new(path),
        None => bin(),
    }
}

/// A small xorshift generator: the fuzz below is reproducible from its printed seed.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }

    fn pick<'a>(&mut self, list: &[&'a str]) -> &'a str {
        list[self.below(list.len())]
    }
}

/// Numbers no option accepts.
const BAD_NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e300",
    "-1e300",
    "-1",
    "abc",
    "",
    " ",
    "1,5",
    "0x10",
    "1e",
    "--",
    "99999999999999999999999",
    "１",
    "1/0",
];
/// Numbers that some options accept.
const SOME_NUMBERS: &[&str] = &[
    "0", "1", "2", "10", "0.5", "1e-300", "100", "1000", "3000", "5000", "14000", "100000", "1e6",
    "-0",
];
/// Values of every choice, one unknown.
const CHOICES: &[(&str, &[&str])] = &[
    (
        "--root-model",
        &["generated", "straight_neck", "involute_clamp", "curved"],
    ),
    ("--uf", &["intersection", "contact_height", "top"]),
    ("--contact", &["linear", "sideways"]),
    ("--relief", &["file", "none", "best"]),
    ("--format", &["table", "json", "csv", "xml"]),
];
/// The numeric options of each command (the expensive paths, `--method newmark`, `--relief
/// optimal`, the nonlinear mesh, STE maps, are left to the tests that mean them).
const COMMANDS: &[(&str, &[&str])] = &[
    ("tvms", &[]),
    (
        "ste",
        &[
            "--torque",
            "--pinion-relief-um",
            "--pinion-relief-length-mm",
            "--gear-relief-um",
            "--gear-relief-length-mm",
        ],
    ),
    ("modes", &["--max-freq"]),
    ("run", &["--speed"]),
    ("figure", &["--speed", "--scale"]),
    ("sweep", &["--from", "--to", "--step"]),
    (
        "stability",
        &[
            "--from",
            "--to",
            "--step",
            "--zeta-min",
            "--zeta-max",
            "--zeta-count",
        ],
    ),
    ("map", &["--min-tip", "--refinement"]),
];

/// One random command line; `heavy` says whether it may run long if every value were valid
/// (then one value is always made invalid).
fn random_command_line(rng: &mut Rng) -> Vec<String> {
    let mut args: Vec<String> = Vec::new();
    if rng.below(200) == 0 {
        return vec![rng
            .pick(&["frob", "--frob", "-x", "run --speed"])
            .to_string()];
    }
    let (command, numeric) = COMMANDS[rng.below(COMMANDS.len())];
    args.push(command.to_string());
    let heavy = matches!(command, "sweep" | "stability" | "map" | "run" | "figure");
    if command == "figure" {
        args.push("--plot".into());
        args.push(
            rng.pick(&["stiffness", "dmf", "accel", "sweep", "pie"])
                .into(),
        );
        args.push("--out".into());
        args.push(rng.pick(&["f.png", "f.svg", "f.jpg", "."]).into());
    }
    if command != "tvms" && rng.below(10) > 0 {
        args.push(
            if command == "figure" {
                "--design"
            } else {
                "--pair"
            }
            .into(),
        );
        args.push(
            rng.pick(&["Standard", "HCR", "hcr", "standard", "Nope", ""])
                .into(),
        );
    }
    for (option, values) in CHOICES {
        if rng.below(4) == 0 && !(command == "run" && *option == "--format") {
            args.push(option.to_string());
            args.push(rng.pick(values).to_string());
        }
    }
    let mut made_bad = false;
    for option in numeric {
        if rng.below(3) > 0 {
            args.push(option.to_string());
            let bad = rng.below(2) == 0;
            made_bad |= bad;
            args.push(
                rng.pick(if bad { BAD_NUMBERS } else { SOME_NUMBERS })
                    .to_string(),
            );
        }
    }
    if command == "map" && rng.below(2) == 0 {
        args.push("--x".into());
        args.push(
            rng.pick(&[
                "pressure_angle_deg=16:24:3",
                "pressure_angle_deg=NaN:24:3",
                "teeth[0]=10:40:0",
                "modul_mm=1:2:3",
                "addendum_coefficient=1:1.5",
            ])
            .into(),
        );
    }
    if rng.below(8) == 0 {
        args.push("--config".into());
        args.push(
            rng.pick(&["missing.toml", ".", "/dev/null", "empty.toml", "bad.toml"])
                .into(),
        );
    }
    if rng.below(10) == 0 {
        args.push(rng.pick(&["--bogus", "--speed=1=2", "-q", "--from"]).into());
    }
    if heavy && !made_bad {
        let option = numeric[rng.below(numeric.len())];
        args.push(option.to_string());
        args.push(rng.pick(BAD_NUMBERS).to_string());
    }
    args
}

#[test]
fn ten_thousand_random_command_lines_end_in_a_result_or_one_line_and_exit_2() {
    // Random commands, options and values (NaN, inf, zero, negative, huge, garbage, unknown
    // options and choices, missing and broken study files), each in a scratch folder with a
    // time bound: exit 0 with no NaN or infinity in what it printed, or exit 2 with exactly one
    // line on stderr; never a panic, a signal, a hang, or a file left behind.
    let cases: usize = std::env::var("HCR_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as u64
        | 1;
    let workers = 2;
    let failures = std::sync::Mutex::new(Vec::<String>::new());
    let ok = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for w in 0..workers {
            let (failures, ok, results) = (&failures, &ok, &results);
            scope.spawn(move || {
                let mut rng = Rng(seed.wrapping_mul(2 * w as u64 + 3) | 1);
                let dir = tmp(&format!("fuzz-{w}"));
                for _ in 0..cases / workers {
                    let _ = std::fs::remove_dir_all(&dir);
                    std::fs::create_dir_all(&dir).unwrap();
                    std::fs::write(dir.join("empty.toml"), "").unwrap();
                    std::fs::write(dir.join("bad.toml"), "[[pair]\nname = \"A\"\n").unwrap();
                    let args = random_command_line(&mut rng);
                    // Into files, not pipes: a large output must not block the child while
                    // it is being waited for.
                    let (out_file, err_file) = (
                        tmp(&format!("fuzz-{w}.stdout")),
                        tmp(&format!("fuzz-{w}.stderr")),
                    );
                    let mut child = fuzz_bin()
                        .args(&args)
                        .current_dir(&dir)
                        .stdout(std::fs::File::create(&out_file).unwrap())
                        .stderr(std::fs::File::create(&err_file).unwrap())
                        .spawn()
                        .unwrap();
                    let waited = wait_bounded(&mut child, 120);
                    let hung = waited.is_none();
                    let status = child.wait().unwrap();
                    let stdout =
                        String::from_utf8_lossy(&std::fs::read(&out_file).unwrap()).into_owned();
                    let stderr =
                        String::from_utf8_lossy(&std::fs::read(&err_file).unwrap()).into_owned();
                    let lines: Vec<&str> =
                        stderr.lines().filter(|l| !l.trim().is_empty()).collect();
                    let non_finite = has_non_finite(&stdout);
                    let stray: Vec<String> = std::fs::read_dir(&dir)
                        .unwrap()
                        .flatten()
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .filter(|n| n.ends_with(".tmp"))
                        .collect();
                    let verdict = match status.code() {
                        _ if hung => Some("hung past 120 s".to_string()),
                        Some(0) if non_finite => Some("printed a non-finite value".into()),
                        Some(0) => None,
                        Some(2) if lines.len() == 1 && lines[0].starts_with("error: ") => None,
                        Some(2) => Some(format!("exit 2 with {} lines: {stderr}", lines.len())),
                        other => Some(format!("exit {other:?}: {stderr}")),
                    }
                    .or_else(|| (!stray.is_empty()).then(|| format!("left {stray:?}")));
                    if status.code() == Some(0) {
                        results.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    }
                    match verdict {
                        None => {
                            ok.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        }
                        Some(why) => failures
                            .lock()
                            .unwrap()
                            .push(format!("hcr-explorer {}: {why}", args.join(" "))),
                    }
                }
                let _ = std::fs::remove_dir_all(&dir);
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    // HCR_FUZZ_REPORT=FILE keeps every failure, one per line, for counting.
    if let Some(path) = std::env::var_os("HCR_FUZZ_REPORT") {
        let lines: Vec<String> = failures.iter().map(|f| f.replace('\n', " ")).collect();
        std::fs::write(path, lines.join("\n")).unwrap();
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} command lines failed (seed {seed}), the first:\n{}",
        failures.len(),
        failures
            .iter()
            .take(12)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(ok.into_inner(), cases / workers * workers);
    // Both outcomes were exercised: results as well as refusals.
    let results = results.into_inner();
    eprintln!("{results} of {cases} command lines gave a result, the rest exit 2 (seed {seed})");
    assert!(
        results >= cases / 50 && results < cases / 2,
        "{results} results"
    );
}

#[test]
fn the_top_of_every_range_finishes() {
    // 100,000 rpm, the speed field's top, for both pairs; and with 1,000 teeth on both gears
    // (the teeth field's top) and Poisson's ratio 0 in the gearbox (its bottom): the cases that
    // once hung in the reduced model's eigen-decomposition. Each ends, within a bound, with a
    // steady state and finite numbers.
    let big =
        hcr_explorer::study::DEFAULT_STUDY_TOML.replace("teeth = [36, 61]", "teeth = [1000, 1000]");
    assert_ne!(big, hcr_explorer::study::DEFAULT_STUDY_TOML);
    let file = tmp("top-of-ranges.toml");
    std::fs::write(&file, format!("{big}\n[gearbox]\npoisson_ratio = 0.0\n")).unwrap();
    for (config, pair) in [(None, "Standard"), (None, "HCR"), (Some(&file), "HCR")] {
        let mut command = bin();
        command.args([
            "run", "--pair", pair, "--speed", "100000", "--format", "json",
        ]);
        if let Some(f) = config {
            command.arg("--config").arg(f);
        }
        // Into a file, not a pipe, so that a large output cannot block the child.
        let log = tmp("top-of-ranges.log");
        let mut child = command
            .stdout(std::fs::File::create(&log).unwrap())
            .stderr(std::fs::File::create(tmp("top-of-ranges.err")).unwrap())
            .spawn()
            .unwrap();
        let status = wait_bounded(&mut child, 300);
        assert!(
            status.is_some(),
            "{pair} ({config:?}) at 100,000 rpm did not finish"
        );
        let text = std::fs::read_to_string(&log).unwrap()
            + &std::fs::read_to_string(tmp("top-of-ranges.err")).unwrap();
        assert!(status.is_some_and(|s| s.success()), "{pair}: {text}");
        assert!(text.contains("at 100000 rpm:"), "{text}");
        assert!(!has_non_finite(&text), "{text}");
    }
}

/// Runs `cmd`, asserts that it succeeded (showing its standard error if not) and returns its
/// output.
fn succeeded(cmd: &mut Command) -> std::process::Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A CSV file's rows as maps from its header's names to the values.
fn csv_rows(path: &std::path::Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            header
                .iter()
                .cloned()
                .zip(r.iter().map(String::from))
                .collect()
        })
        .collect()
}

#[test]
fn a_stiffness_figure_draws_the_curves_that_tvms_reports() {
    let out = tmp("stiffness.svg");
    succeeded(
        bin()
            .args(["figure", "--plot", "stiffness", "--scale", "2", "--out"])
            .arg(&out),
    );
    let svg = std::fs::read_to_string(&out).unwrap();
    // Twice the 1100 × 650 base.
    assert!(
        svg.starts_with("<svg width=\"2200\" height=\"1300\""),
        "{}",
        &svg[..80]
    );
    // The legend names each design with the contact ratio `tvms` computes.
    let tvms = bin().args(["tvms", "--format", "json"]).output().unwrap();
    let tvms: serde_json::Value = serde_json::from_slice(&tvms.stdout).unwrap();
    let rows = csv_rows(&out.with_extension("csv"));
    for p in tvms["pairs"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let eps = p["contact_ratio"].as_f64().unwrap();
        assert!(
            svg.contains(&format!("{name} total (ε = {eps:.3})")),
            "{name}"
        );
        // The drawn total, integrated over the cycle, is the mean mesh stiffness tvms
        // reports (N/m against N/µm).
        let mut pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r["design"] == name)
            .map(|r| {
                (
                    r["pinion_angle_deg"].parse().unwrap(),
                    r["total_n_per_um"].parse().unwrap(),
                )
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let span = pts[pts.len() - 1].0 - pts[0].0;
        let area: f64 = pts
            .windows(2)
            .map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1))
            .sum();
        let mean = p["total"]["mean"].as_f64().unwrap() * 1e-6;
        assert!(
            (area / span - mean).abs() < 2e-3 * mean,
            "{name}: {} vs {mean}",
            area / span
        );
    }
}

#[test]
fn a_mesh_force_figure_is_the_steady_state_that_run_reports() {
    let out = tmp("dmf.png");
    succeeded(
        bin()
            .args([
                "figure", "--plot", "dmf", "--design", "HCR", "--speed", "4000", "--out",
            ])
            .arg(&out),
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
    let info = decoder.read_info().unwrap().info().clone();
    assert_eq!((info.width, info.height), (1100, 650));
    let rows = csv_rows(&out.with_extension("csv"));
    assert!(rows
        .iter()
        .all(|r| r["design"] == "HCR" && r["speed_rpm"] == "4000"));
    let force: Vec<f64> = rows
        .iter()
        .map(|r| r["mesh_force_n"].parse().unwrap())
        .collect();
    let json = bin()
        .args([
            "run", "--pair", "HCR", "--speed", "4000", "--format", "json",
        ])
        .output()
        .unwrap();
    let json: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let (max, min) = force
        .iter()
        .fold((f64::MIN, f64::MAX), |(a, b), f| (a.max(*f), b.min(*f)));
    let pp = json["dmf"]["pp"].as_f64().unwrap();
    assert!((max - min - pp).abs() < 1e-6 * pp, "{} vs {pp}", max - min);
    // One mesh period of the 36-tooth pinion at 4,000 rpm: 60 / (4000 · 36) s.
    let last: f64 = rows[rows.len() - 1]["time_ms"].parse().unwrap();
    assert!((last - 60e3 / (4000.0 * 36.0)).abs() < 1e-6, "{last}");
}

#[test]
fn a_sweep_figure_has_the_sweep_command_s_numbers_and_gaps_where_it_has_none() {
    // A short sweep through the HCR's first resonance and the Standard's separated range, on
    // the paper's linear mesh (whose separated points are the gaps).
    let study = tmp("figure_sweep.toml");
    let text = hcr_explorer::study::DEFAULT_STUDY_TOML.to_string()
        + "\n[sweep]\nspeed_min_rpm = 7000\nspeed_max_rpm = 9000\nspeed_step_rpm = 250\n";
    std::fs::write(&study, text).unwrap();
    let out = tmp("sweep.svg");
    succeeded(
        bin()
            .args([
                "figure",
                "--plot",
                "sweep",
                "--contact",
                "linear",
                "--config",
            ])
            .arg(&study)
            .arg("--out")
            .arg(&out),
    );
    let dir = tmp("figure_sweep_dir");
    let sweep = succeeded(
        bin()
            .args([
                "sweep",
                "--no-plots",
                "--contact",
                "linear",
                "--format",
                "json",
                "--config",
            ])
            .arg(&study)
            .arg("--out-dir")
            .arg(&dir),
    );
    let sweep: serde_json::Value = serde_json::from_slice(&sweep.stdout).unwrap();
    let rows = csv_rows(&out.with_extension("csv"));
    let mut gaps = 0;
    for d in sweep.as_array().unwrap() {
        let name = d["name"].as_str().unwrap();
        for p in d["points"].as_array().unwrap() {
            let speed = p["speed_rpm"].as_f64().unwrap();
            let row = rows
                .iter()
                .find(|r| r["design"] == name && r["speed_rpm"].parse::<f64>() == Ok(speed))
                .unwrap_or_else(|| panic!("{name} {speed}"));
            // The linear mesh's teeth separated: its force would pull them together.
            let apart = p["separated_steps"].as_u64() > Some(0) && p["contact"].is_null();
            let physical = p["status"] == "converged" && !apart;
            if physical {
                let want = p["dmf"]["rms"].as_f64().unwrap();
                let got: f64 = row["dmf_rms_n"].parse().unwrap();
                assert!(
                    (got - want).abs() <= 1e-9 * want,
                    "{name} {speed}: {got} vs {want}"
                );
                assert!(row["note"].is_empty());
            } else {
                gaps += 1;
                assert!(row["dmf_rms_n"].is_empty(), "{name} {speed}");
                assert!(!row["note"].is_empty(), "{name} {speed}: a gap says why");
            }
        }
    }
    assert!(
        gaps > 0,
        "the range holds speeds without a physical steady state"
    );
}

#[test]
fn a_figure_refuses_an_unknown_format_and_a_scale_out_of_range_in_one_line() {
    for (args, needles) in [
        (
            vec!["figure", "--plot", "stiffness", "--out", "f.jpg"],
            vec!["f.jpg", ".png", ".svg"],
        ),
        (
            vec![
                "figure",
                "--plot",
                "stiffness",
                "--out",
                "f.png",
                "--scale",
                "0",
            ],
            vec!["--scale", "0", "0.25", "8"],
        ),
        (
            vec![
                "figure",
                "--plot",
                "accel",
                "--out",
                "f.png",
                "--channel",
                "M9z",
            ],
            vec!["M9z", "M1x"],
        ),
    ] {
        let out = bin()
            .args(&args)
            .current_dir(std::env::temp_dir())
            .output()
            .unwrap();
        let text = refusal(out);
        assert_eq!(text.trim_end().lines().count(), 1, "{text}");
        assert_mentions(&text, &needles);
    }
}
