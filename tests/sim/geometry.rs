//! Gear geometry: the contact ratio of the paper's Table 1 under `tvms.md`'s conventions, the
//! tooth profile's continuity, and a geometry built to fail each check.

use super::common::{paper_pairs, standard_spec};
use hcr_explorer::sim::geometry::{GearPair, GeometryError, GeometryWarning, Member};
use hcr_explorer::sim::profile::ToothProfile;
use hcr_explorer::units::{deg_to_rad, mm_to_m};

#[test]
fn paper_table1_contact_ratios_under_the_pinned_conventions() {
    // tvms.md: "With the paper's Table 1 this gives ε = 1.5562 (Standard) and 2.3747 (HCR)".
    let [std, hcr] = paper_pairs();
    assert!(
        (std.contact_ratio - 1.5562).abs() < 5e-5,
        "{}",
        std.contact_ratio
    );
    assert!(
        (hcr.contact_ratio - 2.3747).abs() < 5e-5,
        "{}",
        hcr.contact_ratio
    );
    assert_eq!(std.max_pairs_in_contact(), 2);
    assert_eq!(hcr.max_pairs_in_contact(), 3);
}

#[test]
fn zero_backlash_centre_distance_satisfies_the_involute_function() {
    // With x1 + x2 = 0 the working values reduce to the reference ones.
    let mut spec = standard_spec();
    spec.profile_shift = [0.3, -0.3];
    let p = GearPair::new(spec.clone()).unwrap();
    let a = spec.module * f64::from(spec.teeth[0] + spec.teeth[1]) / 2.0;
    assert!((p.center_distance - a).abs() < 1e-12);
    assert!((p.working_pressure_angle - spec.pressure_angle).abs() < 1e-12);
    // A given centre distance larger than the zero-backlash one opens the working angle.
    spec.center_distance = Some(a + mm_to_m(0.5));
    let q = GearPair::new(spec.clone()).unwrap();
    assert!(q.working_pressure_angle > p.working_pressure_angle);
    assert!(q.contact_ratio < p.contact_ratio);
    // Beyond the sum of the tip radii the gears do not mesh at all (the contact ratio's
    // formula would go negative): said as that, not as a contact ratio below 1.
    let tips = q.gears[0].tip_radius + q.gears[1].tip_radius;
    spec.center_distance = Some(tips + mm_to_m(5.0));
    assert!(
        matches!(GearPair::new(spec), Err(GeometryError::NoMesh { tips_mm, .. }) if (tips_mm - tips * 1e3).abs() < 1e-9),
    );
}

#[test]
fn fillet_meets_root_circle_and_involute_continuously() {
    for pair in paper_pairs() {
        for g in &pair.gears {
            let prof = ToothProfile::new(&pair, g);
            // Foot of the fillet on the root circle at θ_f.
            let foot = prof.fillet_point(prof.phi_tip);
            let r = foot.h.hypot(foot.y);
            assert!((r - g.root_radius).abs() < 1e-12, "root radius {r}");
            assert!((foot.h.atan2(foot.y) - prof.root_half_angle()).abs() < 1e-12);
            // The fillet's top is the involute's start at the form circle: same point.
            let top = prof.fillet_point(prof.phi_flank);
            let a0 = prof.involute_angle_at_radius(g.form_radius);
            let (h, y) = prof.involute_point(a0);
            assert!(
                (top.h - h).abs() < 1e-9 && (top.y - y).abs() < 1e-9,
                "{top:?} vs {h},{y}"
            );
            // Tangent continuity: the fillet's tangent there is parallel to the involute's.
            let da = 1e-7;
            let (h2, y2) = prof.involute_point(a0 - da);
            let inv_dir = (h2 - h, y2 - y);
            let cross = top.dh * inv_dir.1 - top.dy * inv_dir.0;
            let norm = top.dh.hypot(top.dy) * inv_dir.0.hypot(inv_dir.1);
            assert!(
                (cross / norm).abs() < 1e-5,
                "kink at the form circle: {}",
                cross / norm
            );
        }
    }
}

#[test]
fn fillet_derivatives_match_finite_differences() {
    let pair = &paper_pairs()[1];
    let prof = ToothProfile::new(pair, pair.pinion());
    for k in 1..10 {
        let phi = prof.phi_flank + (prof.phi_tip - prof.phi_flank) * k as f64 / 10.0;
        let d = 1e-6;
        let (p0, p1, p) = (
            prof.fillet_point(phi - d),
            prof.fillet_point(phi + d),
            prof.fillet_point(phi),
        );
        assert!(((p1.h - p0.h) / (2.0 * d) - p.dh).abs() < 1e-8);
        assert!(((p1.y - p0.y) / (2.0 * d) - p.dy).abs() < 1e-8);
    }
}

/// A small pinion (z = 18, α = 20°) with a large gear, for the checks below.
fn small_pinion(ha: f64, x: [f64; 2]) -> hcr_explorer::sim::GearPairSpec {
    let mut spec = standard_spec();
    spec.teeth = [18, 90];
    spec.pressure_angle = deg_to_rad(20.0);
    spec.addendum_coefficient = ha;
    spec.profile_shift = x;
    spec.bore_radius = [mm_to_m(10.0), mm_to_m(40.0)];
    spec
}

#[test]
fn pointed_tip_is_an_error_and_thin_tip_a_warning() {
    match GearPair::new(small_pinion(1.4, [1.0, 0.0])) {
        Err(GeometryError::PointedTip {
            member: Member::Pinion,
            tip_thickness_mm,
        }) => assert!(tip_thickness_mm <= 0.0),
        other => panic!("expected a pointed pinion tip, got {other:?}"),
    }
    // x1 = 0.8 leaves s_a = 0.684 mm on the pinion, just under 0.25 m = 0.6875 mm.
    let p = GearPair::new(small_pinion(1.0, [0.8, -0.5])).unwrap();
    let thin = p.warnings.iter().any(|w| {
        matches!(w, GeometryWarning::ThinTip { member: Member::Pinion, tip_thickness_mm, limit_mm }
            if *tip_thickness_mm < *limit_mm && *tip_thickness_mm > 0.0
                && (*limit_mm - 0.6875).abs() < 1e-12)
    });
    assert!(thin, "{:?} s_a = {}", p.warnings, p.pinion().tip_thickness);
    assert!(w_text(&p.warnings[0]).contains("0.6875"));
}

fn w_text(w: &GeometryWarning) -> String {
    w.to_string()
}

#[test]
fn undercut_small_pinion_with_negative_shift() {
    let mut spec = small_pinion(1.0, [-0.3, 0.3]);
    spec.teeth = [12, 61];
    match GearPair::new(spec) {
        Err(GeometryError::Undercut {
            member: Member::Pinion,
            profile_shift,
            min_profile_shift,
            teeth: 12,
        }) => {
            assert!(profile_shift < min_profile_shift);
            // With the ISO 53 rack round ρ* = c*/(1 − sin α) the flank ends exactly ha* m below
            // the datum line, so the limit is the textbook x_min = ha* − z sin²α / 2.
            let textbook = 1.0 - 12.0 * deg_to_rad(20.0).sin().powi(2) / 2.0;
            assert!(
                (min_profile_shift - textbook).abs() < 1e-12,
                "{min_profile_shift}"
            );
        }
        other => panic!("expected undercut, got {other:?}"),
    }
}

#[test]
fn involute_interference_when_the_mating_tip_reaches_the_fillet() {
    // z = 18 without shift against a 90-tooth gear: the gear's tip starts contact 2.5 µm
    // below the pinion's form circle (SAP 23.2588 mm, form circle 23.2613 mm).
    match GearPair::new(small_pinion(1.0, [0.0, -0.5])) {
        Err(GeometryError::Interference {
            member: Member::Pinion,
            sap_radius_mm,
            form_radius_mm,
        }) => assert!(sap_radius_mm < form_radius_mm),
        other => panic!("expected interference, got {other:?}"),
    }
    // Without the gear's negative shift the centre distance opens by 1.3 mm and contact starts
    // above the form circle.
    assert!(GearPair::new(small_pinion(1.0, [0.0, 0.0])).is_ok());
}

#[test]
fn no_tip_clearance_without_clearance_coefficient() {
    let mut spec = standard_spec();
    spec.tip_clearance_coefficient = 0.0;
    spec.rack_tip_radius_coefficient = Some(0.0);
    spec.profile_shift = [0.25, 0.1];
    match GearPair::new(spec) {
        Err(GeometryError::NoTipClearance { clearance_mm, .. }) => assert!(clearance_mm <= 0.0),
        other => panic!("expected no tip clearance, got {other:?}"),
    }
}

#[test]
fn contact_ratio_below_one_is_refused() {
    let mut spec = standard_spec();
    spec.pressure_angle = deg_to_rad(30.0);
    spec.addendum_coefficient = 0.5;
    spec.profile_shift = [0.0, 0.0];
    match GearPair::new(spec) {
        Err(GeometryError::ContactRatioBelowOne { contact_ratio }) => assert!(contact_ratio < 1.0),
        other => panic!("expected ε < 1, got {other:?}"),
    }
}

#[test]
fn out_of_range_inputs_name_the_field_and_range() {
    // The geometry refuses what its formulas cannot take (a pressure angle of 90° or more; the
    // study file's narrower ranges are the study layer's) and the bounds it computes (a bore
    // that reaches the root circle).
    let mut spec = standard_spec();
    spec.pressure_angle = deg_to_rad(95.0);
    let e = GearPair::new(spec).unwrap_err();
    assert!(matches!(
        e,
        GeometryError::OutOfRange {
            field: "pressure_angle",
            ..
        }
    ));
    assert!(e.to_string().contains("pressure_angle"), "{e}");
    let mut spec = standard_spec();
    spec.bore_radius = [mm_to_m(47.0), mm_to_m(25.0)];
    assert!(matches!(
        GearPair::new(spec),
        Err(GeometryError::OutOfRange {
            field: "bore_radius[0]",
            ..
        })
    ));
}

#[test]
fn swapping_the_members_mirrors_the_path_of_contact() {
    for pair in paper_pairs() {
        let s = pair.swapped().unwrap();
        let l = pair.line_of_action_length;
        assert!((s.line_of_action_length - l).abs() < 1e-12);
        assert!((s.path_start - (l - pair.path_end)).abs() < 1e-12);
        assert!((s.path_end - (l - pair.path_start)).abs() < 1e-12);
        assert!((s.contact_ratio - pair.contact_ratio).abs() < 1e-12);
    }
}

#[test]
fn a_computed_bound_reads_to_six_figures() {
    // ha* beyond the pointed-rack limit π/(4 tan α) − c* (1.29143 at α = 27°, c* = 0.25): the
    // message gives the bound as a reader would write it, not 1.291430686488283.
    let mut spec = paper_pairs()[1].spec.clone();
    assert_eq!(spec.tip_clearance_coefficient, 0.25);
    spec.pressure_angle = deg_to_rad(27.0);
    spec.addendum_coefficient = 1.3283;
    let e = GearPair::new(spec).unwrap_err().to_string();
    let bound = std::f64::consts::PI / (4.0 * deg_to_rad(27.0).tan()) - 0.25;
    assert!((bound - 1.29143).abs() < 5e-6, "{bound}");
    assert_eq!(
        e,
        "addendum_coefficient = 1.3283 is outside the allowed range [0.3, 1.29143]"
    );
}

#[test]
fn numbers_in_messages_have_six_significant_figures() {
    use hcr_explorer::units::six_figures;
    for (x, shown) in [
        (1.291_430_686_488_283, "1.29143"),
        (0.3, "0.3"),
        (100_000.0, "100000"),
        (8192.0, "8192"),
        (0.000_123_456_789, "0.000123457"),
        (-2.5, "-2.5"),
        (0.0, "0"),
    ] {
        assert_eq!(six_figures(x), shown, "{x}");
    }
}
