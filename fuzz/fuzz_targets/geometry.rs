//! Any numbers as a gear pair (SI, unchecked: the constructor's own domain checks are what is
//! fuzzed): `GearPair::assess` derives a geometry or refuses with a typed error; a pair that
//! passes every check has a finite contact ratio of at least one, positive tips, and a mesh
//! stiffness that is finite or a typed error; `GearPair::new` agrees with the first failing
//! check. A panic, a hang or a NaN is a finding.
#![no_main]

use hcr_explorer::sim::geometry::{GearPair, GearPairSpec};
use hcr_explorer::sim::stiffness::StiffnessOptions;
use hcr_explorer::sim::tvms::Tvms;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut words = data.chunks(8).map(|c| {
        let mut b = [0u8; 8];
        b[..c.len()].copy_from_slice(c);
        f64::from_le_bytes(b)
    });
    let mut next = || words.next().unwrap_or(0.0);
    let option = |v: f64| (v.to_bits() & 1 == 1).then_some(v);
    let spec = GearPairSpec {
        module: next(),
        teeth: [next() as u32, next() as u32],
        pressure_angle: next(),
        addendum_coefficient: next(),
        tip_clearance_coefficient: next(),
        profile_shift: [next(), next()],
        face_width: next(),
        rack_tip_radius_coefficient: option(next()),
        bore_radius: [next(), next()],
        youngs_modulus: next(),
        poisson_ratio: next(),
        center_distance: option(next()),
        backlash: option(next()),
        helix_angle: next(),
    };
    // Compared as written: an error that carries the NaN it was given is not equal to itself.
    let first = GearPair::new(spec.clone()).err().map(|e| e.to_string());
    match GearPair::assess(spec) {
        Err(e) => {
            assert_eq!(first, Some(e.to_string()));
        }
        Ok(a) => {
            assert_eq!(first, a.failed.first().map(ToString::to_string));
            if a.failed.is_empty() {
                let p = &a.pair;
                assert!(p.contact_ratio.is_finite() && p.contact_ratio >= 1.0);
                assert!(p.gears.iter().all(|g| g.tip_thickness > 0.0));
                if let Ok(t) = Tvms::compute(p, &StiffnessOptions::default(), 32) {
                    assert!(t.total_stats.mean.is_finite() && t.total_stats.mean > 0.0);
                }
            }
        }
    }
});
