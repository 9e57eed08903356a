//! The loaded tooth contact: STE, load sharing, tip relief and the Harris map, against
//! F / K_total, the analytic long-relief result and the ISO 6336-2 pitch-point pressure.

use hcr_explorer::sim::harris::{
    harris_map, harris_map_while, optimise_relief, Objective, ReliefBounds,
};
use hcr_explorer::sim::relief::{Relief, ReliefShape};
use hcr_explorer::sim::ste::{hertz_pressure, LoadedContact};
use hcr_explorer::sim::stiffness::StiffnessOptions;
use hcr_explorer::sim::tvms::Tvms;
use hcr_explorer::sim::GearPair;

use super::common::paper_pairs;

/// The reference gearbox's input torque, N·m.
const TORQUE: f64 = 200.0;

fn tvms(pair: &GearPair) -> Tvms {
    Tvms::compute(pair, &StiffnessOptions::default(), 128).unwrap()
}

/// The same mesh with every pair's stiffness replaced by `k` (the textbook idealisation under
/// which the long-relief optimum is known in closed form).
fn constant_stiffness(t: &Tvms, k: f64) -> Tvms {
    let mut t = t.clone();
    for r in &mut t.regions {
        for column in &mut r.pair_stiffness {
            column.iter_mut().for_each(|v| *v = k);
        }
        let n = r.pairs as f64;
        r.total.iter_mut().for_each(|v| *v = n * k);
    }
    t
}

#[test]
fn without_relief_the_ste_is_the_load_over_the_total_mesh_stiffness() {
    for pair in paper_pairs() {
        let t = tvms(&pair);
        let c = LoadedContact::compute(&pair, &t, &Relief::NONE, TORQUE).unwrap();
        let force = TORQUE / pair.pinion().base_radius;
        assert_eq!(c.force, force);
        let totals: Vec<f64> = t.regions.iter().flat_map(|r| r.total.clone()).collect();
        assert_eq!(totals.len(), c.positions.len());
        for (p, k) in c.positions.iter().zip(&totals) {
            assert!(
                (p.ste - force / k).abs() <= 1e-15 * p.ste,
                "{} vs {}",
                p.ste,
                force / k
            );
            assert!((p.stiffness - k).abs() <= 1e-6 * k);
        }
        // Every pair in contact carries load: the loaded contact ratio is ε.
        assert!((c.loaded_contact_ratio - pair.contact_ratio).abs() < 1e-9);
        let (first, last) = c.loaded_path.unwrap();
        assert!((first - pair.path_start).abs() < 1e-12);
        assert!((last - pair.path_end).abs() < 1e-12);
        // The mean dF/dδ is the mean mesh stiffness.
        assert!((c.mean_stiffness - t.total_stats.mean).abs() < 1e-9 * t.total_stats.mean);
    }
}

#[test]
fn a_relief_deeper_than_the_deflection_shortens_the_loaded_path() {
    for pair in paper_pairs() {
        let t = tvms(&pair);
        let plain = LoadedContact::compute(&pair, &t, &Relief::NONE, TORQUE).unwrap();
        let deflection = plain.ste.mean;
        let path = pair.path_length();
        // Shallow (a tenth of the deflection): the tips still carry load to the end.
        let shallow = Relief::symmetric(0.1 * deflection, 0.2 * path, ReliefShape::Linear);
        let c = LoadedContact::compute(&pair, &t, &shallow, TORQUE).unwrap();
        let (first, last) = c.loaded_path.unwrap();
        assert!((first - pair.path_start).abs() < 1e-12);
        assert!((last - pair.path_end).abs() < 1e-12);
        assert!((c.loaded_contact_ratio - pair.contact_ratio).abs() < 1e-9);
        // Deep (three times): the first and last part of the path carry nothing.
        let deep = Relief::symmetric(3.0 * deflection, 0.2 * path, ReliefShape::Linear);
        let c = LoadedContact::compute(&pair, &t, &deep, TORQUE).unwrap();
        let (first, last) = c.loaded_path.unwrap();
        assert!(first > pair.path_start + 0.05 * path);
        assert!(last < pair.path_end - 0.05 * path);
        assert!(c.loaded_contact_ratio < pair.contact_ratio - 0.1);
        // The same deep relief shortens the path less under twice the load.
        let heavy = LoadedContact::compute(&pair, &t, &deep, 2.0 * TORQUE).unwrap();
        assert!(heavy.loaded_contact_ratio > c.loaded_contact_ratio);
        // Relief lifts the mean deflection (the gaps must close first).
        assert!(c.ste.mean > plain.ste.mean);
    }
}

/// With every pair of stiffness k and ε between n − 1 and n, a linear relief of amount C on
/// both tips over the length (ε − n + 1) p_b of the zone where n pairs mesh gives a constant
/// STE δ = C at the load F = (n − 1) k C: in the n-pair zone the gaps sum to C, so
/// n k δ − k C = F; in the (n − 1)-pair zone (n − 1) k δ = F (Harris 1958; the long relief of
/// the textbooks). The STE peak to peak vanishes there and grows on either side of that load.
#[test]
fn long_linear_relief_makes_the_ste_constant_at_its_design_load() {
    for pair in paper_pairs() {
        let k = 4.0e8;
        let t = constant_stiffness(&tvms(&pair), k);
        let n = pair.max_pairs_in_contact();
        let length = (pair.contact_ratio - (n - 1) as f64) * pair.base_pitch;
        let amount = 10e-6;
        let relief = Relief::symmetric(amount, length, ReliefShape::Linear);
        let r_b1 = pair.pinion().base_radius;
        let design = (n - 1) as f64 * k * amount * r_b1;
        let c = LoadedContact::compute(&pair, &t, &relief, design).unwrap();
        assert!(
            c.ste.peak_to_peak < 1e-12 * amount,
            "P-P {}",
            c.ste.peak_to_peak
        );
        assert!((c.ste.mean - amount).abs() < 1e-12 * amount);
        assert!(c.ste.harmonics.iter().all(|h| *h < 1e-12 * amount));
        let plain = LoadedContact::compute(&pair, &t, &Relief::NONE, design).unwrap();
        assert!(plain.ste.peak_to_peak > 0.1 * amount);
        for f in [0.5, 1.5] {
            let off = LoadedContact::compute(&pair, &t, &relief, f * design).unwrap();
            assert!(
                off.ste.peak_to_peak > 0.05 * amount,
                "{f}: {}",
                off.ste.peak_to_peak
            );
        }
        // The Harris map has its minimum under load at the design load for this relief (at no
        // load the HCR's middle pair, never relieved, holds the STE at 0 too) ...
        let torques: Vec<f64> = (0..=20).map(|i| design * 0.1 * i as f64).collect();
        let map = harris_map(&pair, &t, &[Relief::NONE, relief], &torques).unwrap();
        let pp = &map.curves[1].peak_to_peak;
        let best = (1..pp.len())
            .min_by(|&a, &b| pp[a].total_cmp(&pp[b]))
            .unwrap();
        assert_eq!(best, 10, "{pp:?}");
        // ... and without relief the STE P-P grows in proportion to the load.
        let plain_pp = &map.curves[0].peak_to_peak;
        assert!((plain_pp[20] / plain_pp[10] - 2.0).abs() < 1e-9);
        // Told to stop before its second curve, the map stops there and gives none; never
        // told to, it is the same map.
        let asked = std::cell::Cell::new(0);
        let stopped = harris_map_while(&pair, &t, &[Relief::NONE, relief], &torques, || {
            asked.set(asked.get() + 1);
            asked.get() < 2
        })
        .unwrap();
        assert!(stopped.is_none());
        assert_eq!(asked.get(), 2);
        let whole = harris_map_while(&pair, &t, &[Relief::NONE, relief], &torques, || true);
        assert_eq!(whole.unwrap().as_ref(), Some(&map));
        // The search finds it without being told.
        let bounds = ReliefBounds {
            max_amount: 30e-6,
            max_length: 0.5 * pair.path_length(),
            shapes: &[ReliefShape::Linear, ReliefShape::Parabolic],
        };
        let opt = optimise_relief(&pair, &t, design, &bounds, Objective::PeakToPeak).unwrap();
        assert!(
            opt.value < 0.01 * opt.unmodified,
            "{} of {}",
            opt.value,
            opt.unmodified
        );
    }
}

#[test]
fn the_relief_search_lowers_the_ste_of_both_paper_designs() {
    for pair in paper_pairs() {
        let t = tvms(&pair);
        let bounds = ReliefBounds {
            max_amount: 40e-6,
            max_length: 0.5 * pair.path_length(),
            shapes: &[ReliefShape::Linear],
        };
        let opt = optimise_relief(&pair, &t, TORQUE, &bounds, Objective::PeakToPeak).unwrap();
        let c = LoadedContact::compute(&pair, &t, &opt.relief, TORQUE).unwrap();
        assert_eq!(c.ste.peak_to_peak, opt.value);
        assert!(
            opt.value < 0.5 * opt.unmodified,
            "{} vs {}",
            opt.value,
            opt.unmodified
        );
        assert!(opt.relief.pinion.amount <= 40e-6 && opt.relief.gear.amount <= 40e-6);
    }
}

/// At the pitch point one pair of the Standard design carries the whole load; its Hertz
/// pressure must be ISO 6336-2's nominal σ_H0 = Z_H Z_E √(F_t (u + 1) / (d₁ b u)).
#[test]
fn the_pitch_point_pressure_is_iso_6336s_nominal_contact_stress() {
    let pair = &paper_pairs()[0];
    let t = tvms(pair);
    let alpha = pair.transverse_pressure_angle;
    let alpha_w = pair.working_pressure_angle;
    let (z1, z2) = (f64::from(pair.spec.teeth[0]), f64::from(pair.spec.teeth[1]));
    let d1 = pair.spec.module * z1;
    let b = pair.spec.face_width;
    let u = z2 / z1;
    let f_t = 2.0 * TORQUE / d1;
    let (e, nu) = (pair.spec.youngs_modulus, pair.spec.poisson_ratio);
    let z_e = (e / (2.0 * std::f64::consts::PI * (1.0 - nu * nu))).sqrt();
    let z_h = (2.0 * alpha_w.cos() / (alpha.cos().powi(2) * alpha_w.sin())).sqrt();
    let sigma_h0 = z_h * z_e * (f_t * (u + 1.0) / (d1 * b * u)).sqrt();

    let s_pitch = pair.pinion().base_radius * alpha_w.tan();
    let force = TORQUE / pair.pinion().base_radius;
    let ours = hertz_pressure(force / b, s_pitch, pair);
    assert!(
        (ours - sigma_h0).abs() < 1e-9 * sigma_h0,
        "{ours} vs {sigma_h0}"
    );

    // And the loaded contact finds the pitch point in single contact with the whole load.
    let c = LoadedContact::compute(pair, &t, &Relief::NONE, TORQUE).unwrap();
    let near = c
        .positions
        .iter()
        .flat_map(|p| p.pairs.iter())
        .min_by(|a, b| (a.s - s_pitch).abs().total_cmp(&(b.s - s_pitch).abs()))
        .unwrap();
    assert!((near.force - force).abs() < 1e-9 * force);
    assert!((c.max_load_share - 1.0).abs() < 1e-12);
}
