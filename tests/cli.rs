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
    let study = hcr_explorer::io::config::DEFAULT_STUDY_TOML
        .replace("pressure_angle_deg = 18.0", "pressure_angle_deg = 50.0");
    std::fs::write(&path, study).unwrap();
    let out = bin()
        .args(["tvms", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    for needle in [
        "bad.toml",
        "\"HCR\"",
        "pressure_angle_deg",
        "50",
        "[10, 35]",
    ] {
        assert!(err.contains(needle), "missing {needle} in {err}");
    }
    assert!(!err.contains("panicked"));
}

#[test]
fn a_failed_geometry_check_and_a_typo_are_clear_errors() {
    let path = tmp("pointed.toml");
    let study = hcr_explorer::io::config::DEFAULT_STUDY_TOML
        .replace("addendum_coefficient = 1.3283", "addendum_coefficient = 1.3283\nhelix_angle_deg = 0.0")
        .replace("profile_shift = [0.25, -0.383]\nface_width_mm = 33.0\nbore_diameter_mm = [40.0, 50.0]\nyoungs_modulus_gpa = 206.0\npoisson_ratio = 0.3\n\n[pair.paper]\ncontact_ratio = 2.3719",
                 "profile_shift = [1.2, -0.383]\nface_width_mm = 33.0\nbore_diameter_mm = [40.0, 50.0]\nyoungs_modulus_gpa = 206.0\npoisson_ratio = 0.3\n\n[pair.paper]\ncontact_ratio = 2.3719");
    std::fs::write(&path, study).unwrap();
    let out = bin()
        .args(["tvms", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("pointed") && err.contains("HCR"), "{err}");

    let path = tmp("typo.toml");
    std::fs::write(&path, "[[pair]]\nname = \"A\"\nmodule_m = 2.0\n").unwrap();
    let out = bin()
        .args(["tvms", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("typo.toml") && err.contains("module_m"),
        "{err}"
    );

    let out = bin()
        .args(["tvms", "--config", "/nonexistent/study.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/study.toml"));
}
