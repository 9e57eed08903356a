//! Any bytes as a study file: refused in one line that names the file, or a study whose
//! designs have a finite geometry and a mesh stiffness that is finite or a typed error. A panic,
//! a hang or a NaN is a finding.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = std::path::Path::new("fuzzed.toml");
    match hcr_explorer::study::Study::from_toml_str(text, file) {
        Err(e) => {
            let m = e.to_string();
            assert!(!m.trim().is_empty() && !m.trim().contains('\n'), "{m}");
            assert!(m.contains("fuzzed.toml"), "{m}");
        }
        Ok(study) => {
            for d in &study.designs {
                assert!(d.pair.contact_ratio.is_finite() && d.pair.contact_ratio >= 1.0);
                if let Ok(t) = hcr_explorer::study::designs::tvms(&study, d) {
                    assert!(t.total_stats.mean.is_finite() && t.total_stats.mean > 0.0);
                }
            }
        }
    }
});
