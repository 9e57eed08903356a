//! The total mesh stiffness over a cycle: superposition of every pair in contact, periodicity,
//! the switch points, and the statistics of the paper's Table 2 (direction, not digits).

use super::common::paper_pairs;
use hcr_explorer::sim::stiffness::{PairModel, StiffnessOptions};
use hcr_explorer::sim::tvms::{single_pair_mean_gauss, Tvms, DEFAULT_SAMPLES_PER_CYCLE};

fn tvms(i: usize) -> (hcr_explorer::sim::GearPair, Tvms) {
    let pair = paper_pairs()[i].clone();
    let t = Tvms::compute(
        &pair,
        &StiffnessOptions::default(),
        DEFAULT_SAMPLES_PER_CYCLE,
    )
    .unwrap();
    (pair, t)
}

#[test]
fn mean_total_equals_contact_ratio_times_mean_single() {
    // ∫ over a cycle of Σ_j K_p(s + j p_b) = ∫ over the path of K_p, so mean_total = ε · mean_p.
    // The single-pair mean here comes from an independent 48-point Gauss–Legendre rule.
    for i in 0..2 {
        let (pair, t) = tvms(i);
        let single = single_pair_mean_gauss(&pair, &StiffnessOptions::default(), 48);
        let want = pair.contact_ratio * single;
        let rel = (t.total_stats.mean - want).abs() / want;
        assert!(rel < 1e-6, "pair {i}: {rel:e}");
        assert!((t.single_stats.mean - single).abs() / single < 1e-6);
    }
}

#[test]
fn mean_number_of_pairs_in_contact_is_the_contact_ratio() {
    // The time average of the number of pairs in contact is ε, by definition of ε.
    for i in 0..2 {
        let (pair, t) = tvms(i);
        let n = 200_000;
        let cyc = t.cycle_angle();
        let avg: f64 = (0..n)
            .map(|k| t.pairs_at((k as f64 + 0.5) / n as f64 * cyc) as f64)
            .sum::<f64>()
            / n as f64;
        assert!(
            (avg - pair.contact_ratio).abs() < 1e-4,
            "{avg} vs {}",
            pair.contact_ratio
        );
    }
}

#[test]
fn pairs_in_contact_change_exactly_at_the_computed_points() {
    for i in 0..2 {
        let (pair, t) = tvms(i);
        let n = pair.max_pairs_in_contact();
        // Independent count: pair j at s_A + σ + j p_b is in contact while ≤ s_E.
        let count = |theta: f64| {
            let sigma = (pair.pinion().base_radius * theta).rem_euclid(pair.base_pitch);
            (0..6)
                .filter(|&j| pair.path_start + sigma + j as f64 * pair.base_pitch <= pair.path_end)
                .count()
        };
        let sigma_sw = pair.path_length() - (n - 1) as f64 * pair.base_pitch;
        let theta_sw = sigma_sw / pair.pinion().base_radius;
        let sw = t.switch_angles();
        assert_eq!(sw.len(), 2);
        assert!((sw[1] - theta_sw).abs() < 1e-15);
        let eps = 1e-9;
        assert_eq!(t.pairs_at(theta_sw - eps), n);
        assert_eq!(t.pairs_at(theta_sw + eps), n - 1);
        assert_eq!(t.pairs_at(t.cycle_angle() - eps), n - 1);
        assert_eq!(t.pairs_at(t.cycle_angle() + eps), n);
        for k in 0..5000 {
            let theta = (k as f64 + 0.37) / 5000.0 * 3.0 * t.cycle_angle();
            assert_eq!(t.pairs_at(theta), count(theta), "θ = {theta}");
        }
    }
}

#[test]
fn total_stiffness_is_periodic_with_the_base_pitch() {
    for i in 0..2 {
        let (pair, t) = tvms(i);
        let cyc = t.cycle_angle();
        assert!((cyc - 2.0 * std::f64::consts::PI / f64::from(pair.spec.teeth[0])).abs() < 1e-12);
        let lookup = t.lookup();
        for k in 0..997 {
            // Offset so that no sample falls exactly on a jump.
            let th = k as f64 * 0.001_3 + 1.1e-5;
            let a = t.total_at(th);
            for m in [1.0, 2.0, 7.0, -3.0] {
                let b = t.total_at(th + m * cyc);
                assert!((a - b).abs() / a < 1e-9, "θ = {th}");
            }
            assert!((lookup.at(th) - a).abs() / a < 1e-12);
        }
    }
}

#[test]
fn total_is_the_sum_of_the_single_pair_curve_at_base_pitch_offsets() {
    for i in 0..2 {
        let (pair, t) = tvms(i);
        let model = PairModel::new(&pair, &StiffnessOptions::default());
        for k in 0..50 {
            let theta = (k as f64 + 0.5) / 50.0 * t.cycle_angle();
            let sigma = pair.pinion().base_radius * theta;
            let direct: f64 = (0..4)
                .map(|j| pair.path_start + sigma + j as f64 * pair.base_pitch)
                .filter(|&s| s <= pair.path_end)
                .map(|s| model.stiffness_at(s))
                .sum();
            // Linear interpolation between 128 samples per cycle of a smooth curve: 1e-4.
            assert!((t.total_at(theta) - direct).abs() / direct < 1e-4);
        }
    }
}

#[test]
fn hcr_has_three_pairs_and_a_much_lower_variation_coefficient() {
    // The paper's claim that must hold in any consistent model (tvms.md): ΔK/mean is much
    // lower for the HCR pair (paper: 0.513 → 0.332, −35 %); the mean total is higher.
    let (_, s) = tvms(0);
    let (_, h) = tvms(1);
    assert_eq!(s.regions.iter().map(|r| r.pairs).max(), Some(2));
    assert_eq!(h.regions.iter().map(|r| r.pairs).max(), Some(3));
    assert!(h.total_stats.variation() < 0.75 * s.total_stats.variation());
    assert!(h.total_stats.mean > s.total_stats.mean);
    assert!(h.total_stats.delta() < s.total_stats.delta());
    // The HCR single pair is softer (longer, more slender teeth).
    assert!(h.single_stats.mean < s.single_stats.mean);
}

#[test]
fn pem_mean_is_within_the_iso6336_band() {
    use hcr_explorer::sim::iso6336::iso6336;
    for i in 0..2 {
        let (pair, t) = tvms(i);
        let iso = iso6336(&pair).mesh_stiffness(pair.spec.face_width);
        let rel = (t.total_stats.mean - iso) / iso;
        assert!(rel.abs() < 0.25, "pair {i}: {rel}");
    }
}

#[test]
fn stopping_at_two_pairs_would_understate_the_hcr_mean() {
    // tvms.md: codes that stop at two pairs understate an HCR pair's mean by about 12 %.
    let (pair, t) = tvms(1);
    let model = PairModel::new(&pair, &StiffnessOptions::default());
    let n = 4000;
    let two_pair_mean: f64 = (0..n)
        .map(|k| {
            let sigma = (k as f64 + 0.5) / n as f64 * pair.base_pitch;
            (0..2)
                .map(|j| pair.path_start + sigma + j as f64 * pair.base_pitch)
                .filter(|&s| s <= pair.path_end)
                .map(|s| model.stiffness_at(s))
                .sum::<f64>()
        })
        .sum::<f64>()
        / n as f64;
    let under = 1.0 - two_pair_mean / t.total_stats.mean;
    assert!(under > 0.08 && under < 0.2, "{under}");
}

#[test]
fn a_sample_on_a_stiffness_jump_takes_the_value_after_it_whatever_the_rounding() {
    // A pair enters contact at θ = 0 of every cycle (a time step always lands there). Samples a
    // hair before a jump — rounding of k·cycle or of a running time — must not see the
    // pre-jump value, or a time grid would take different sides in different periods.
    for i in 0..2 {
        let (_, t) = tvms(i);
        let lookup = t.lookup();
        let cyc = lookup.cycle_angle();
        let after = lookup.at(0.0);
        let before = lookup.at(cyc * (1.0 - 1e-6));
        assert!(
            (after - before).abs() > 0.05 * after,
            "a real jump at θ = 0: {before} → {after}"
        );
        for k in [1.0, 2.0, 37.0, 1234.0, 98_765.0] {
            // Offsets in cycles, all well inside the 1e-9 tolerance.
            for eps in [0.0, -1e-14, 1e-14, -1e-12, -5e-10] {
                let th = (k + eps) * cyc;
                assert!(
                    (lookup.at(th) - after).abs() <= 1e-9 * after,
                    "θ = ({k} {eps:+e}) cycles: {} vs {after}",
                    lookup.at(th)
                );
            }
            // Farther than the tolerance, the pre-jump value is the right one.
            assert!((lookup.at((k - 1e-6) * cyc) - before).abs() < 1e-3 * before);
        }
    }
}
