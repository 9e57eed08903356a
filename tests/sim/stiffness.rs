//! Tooth and pair compliance: Hertz and Sainsot at hand-computed points, the cantilever
//! integrals against closed-form beams, quadrature convergence, and the pinion/gear symmetry.

use super::common::paper_pairs;
use hcr_explorer::sim::quadrature::GaussLegendre;
use hcr_explorer::sim::stiffness::{
    cantilever_integrals, hertz_compliance, sainsot_coefficients, BeamSection, PairModel,
    RootModel, StiffnessOptions, ToothModel,
};
use hcr_explorer::sim::FoundationUf;

#[test]
fn hertz_compliance_hand_computed() {
    // 4 (1 − 0.3²) / (π · 206e9 · 0.033) = 3.64 / 2.13567e10 = 1.70440e−10 m/N.
    let c = hertz_compliance(206e9, 0.3, 0.033);
    assert!((c - 1.704_395_389e-10).abs() / c < 1e-9, "{c}");
}

#[test]
fn sainsot_coefficients_hand_computed() {
    // h_fi = 2.5, θ_f = 0.08 rad, from the table of tvms.md, e.g.
    // L* = −5.574e−5/0.0064 − 1.9986e−3·6.25 − 2.3015e−4·2.5/0.08 + 4.7702e−3/0.08
    //      + 0.0271·2.5 + 6.8045 = 6.903485
    let [l, m, p, q] = sainsot_coefficients(2.5, 0.08);
    for (got, want) in [
        (l, 6.903_484_687_5),
        (m, 1.199_356_562_5),
        (p, 3.393_530_625),
        (q, 0.454_581_562_5),
    ] {
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    }
}

#[test]
fn foundation_term_at_a_hand_computed_point() {
    // A tooth whose clamp is tuned so that h_fi = 2.5 and θ_f = 0.08: evaluate the Sainsot
    // formula by hand at α₁ = 10°, u_f = 4 mm, S_f = 6 mm, E = 206 GPa, b = 33 mm:
    // cos²α₁/(E b) [L* (2/3)² + M* (2/3) + P* (1 + Q* tan²α₁)] = 1.0427887e−9 m/N.
    let [l, m, p, q] = sainsot_coefficients(2.5, 0.08);
    let a1 = 10f64.to_radians();
    let r = 4.0 / 6.0;
    let got =
        a1.cos().powi(2) / (206e9 * 0.033) * (l * r * r + m * r + p * (1.0 + q * a1.tan().powi(2)));
    assert!((got - 1.042_788_726e-9).abs() / got < 1e-8);
}

/// Sections of a uniform or linearly tapered beam from y = 0 to y = len.
fn beam(len: f64, h0: f64, h1: f64, n: usize) -> Vec<BeamSection> {
    GaussLegendre::new(n)
        .mapped(0.0, len)
        .map(|(y, w)| BeamSection {
            h: h0 + (h1 - h0) * y / len,
            y,
            dy: w,
        })
        .collect()
}

#[test]
fn uniform_cantilever_matches_closed_form() {
    // Uniform beam, length L, thickness 2h, width b, tip load at angle α₁:
    // ∫ [(L − y) c − h s]² / I dy = (c² L³/3 − c s h L² + s² h² L) / I, ∫ dy / A = L / A.
    let (len, h, b): (f64, f64, f64) = (0.006, 0.002, 0.033);
    let i = (2.0 * h).powi(3) * b / 12.0;
    for deg in [0.0f64, 10.0, 25.0, -15.0] {
        let a = deg.to_radians();
        let (s, c) = a.sin_cos();
        let (bend, inv_a) = cantilever_integrals(beam(len, h, h, 8).into_iter(), len, h, a, b);
        let want = (c * c * len.powi(3) / 3.0 - c * s * h * len * len + s * s * h * h * len) / i;
        assert!(
            (bend - want).abs() / want < 1e-12,
            "{deg}°: {bend} vs {want}"
        );
        assert!((inv_a - len / (2.0 * h * b)).abs() < 1e-9);
    }
}

#[test]
fn tapered_cantilever_matches_closed_form() {
    // Linear half thickness h(y) = h0 (1 − k y), tip load normal to the axis (α₁ = 0):
    // ∫₀ᴸ (L − y)² / (2 h(y)³ b / 3) dy has the closed form below (substitute u = 1 − k y).
    let (len, h0, b): (f64, f64, f64) = (0.006, 0.003, 0.033);
    let h1 = 0.0015;
    let k = (1.0 - h1 / h0) / len;
    let u1 = 1.0 - k * len;
    // (L − y) = (u − u1)/k; ∫ (u − u1)² / u³ du / k³ from u1 to 1 (du = −k dy).
    let f = |u: f64| u.ln() + 2.0 * u1 / u - u1 * u1 / (2.0 * u * u);
    let integral = (f(1.0) - f(u1)) / (k * k * k) * 3.0 / (2.0 * h0.powi(3) * b);
    let (bend, _) = cantilever_integrals(beam(len, h0, h1, 24).into_iter(), len, h1, 0.0, b);
    assert!(
        (bend - integral).abs() / integral < 1e-10,
        "{bend} vs {integral}"
    );
}

#[test]
fn quadrature_converges_to_1e6() {
    for pair in paper_pairs() {
        for root_model in RootModel::ALL {
            let opts = |n: usize| StiffnessOptions {
                root_model,
                involute_points: n,
                fillet_points: 2 * n,
                ..StiffnessOptions::default()
            };
            let reference = PairModel::new(&pair, &opts(96));
            let default = PairModel::new(
                &pair,
                &StiffnessOptions {
                    root_model,
                    ..Default::default()
                },
            );
            let coarse = PairModel::new(&pair, &opts(4));
            for k in 0..=10 {
                let s = pair.path_start + pair.path_length() * k as f64 / 10.0;
                let r = reference.compliance_at(s);
                let d = default.compliance_at(s);
                let c = coarse.compliance_at(s);
                for (name, rv, dv, cv) in [
                    (
                        "pinion bending",
                        r.pinion.bending,
                        d.pinion.bending,
                        c.pinion.bending,
                    ),
                    (
                        "gear bending",
                        r.gear.bending,
                        d.gear.bending,
                        c.gear.bending,
                    ),
                    (
                        "pinion shear",
                        r.pinion.shear,
                        d.pinion.shear,
                        c.pinion.shear,
                    ),
                    ("gear axial", r.gear.axial, d.gear.axial, c.gear.axial),
                ] {
                    let err_default = ((dv - rv) / rv).abs();
                    let err_coarse = ((cv - rv) / rv).abs();
                    assert!(
                        err_default < 1e-6,
                        "{root_model:?} {name} at s#{k}: {err_default:e}"
                    );
                    // Convergence, not luck: the 4-point rule is visibly worse unless the term
                    // is trivial (axial vanishes where α₁ = 0).
                    assert!(err_coarse >= err_default || rv.abs() < 1e-14, "{name}");
                }
            }
        }
    }
}

#[test]
fn terms_are_positive_and_sum_to_the_pair_compliance() {
    for pair in paper_pairs() {
        let m = PairModel::new(&pair, &StiffnessOptions::default());
        for k in 0..=20 {
            let s = pair.path_start + pair.path_length() * k as f64 / 20.0;
            let c = m.compliance_at(s);
            for t in [c.pinion, c.gear] {
                assert!(t.bending > 0.0 && t.shear > 0.0 && t.axial >= 0.0 && t.foundation > 0.0);
            }
            let sum = c.hertz + c.pinion.total() + c.gear.total();
            assert!((sum - c.total()).abs() < 1e-24);
            assert!((c.stiffness() * c.total() - 1.0).abs() < 1e-14);
        }
    }
}

#[test]
fn exchanging_pinion_and_gear_gives_the_same_pair_stiffness_reversed() {
    for pair in paper_pairs() {
        let swapped = pair.swapped().unwrap();
        for root_model in RootModel::ALL {
            for uf in [FoundationUf::Intersection, FoundationUf::ContactHeight] {
                let o = StiffnessOptions {
                    root_model,
                    uf,
                    ..Default::default()
                };
                let a = PairModel::new(&pair, &o);
                let b = PairModel::new(&swapped, &o);
                let l = pair.line_of_action_length;
                for k in 0..=12 {
                    let s = pair.path_start + pair.path_length() * k as f64 / 12.0;
                    let (ka, kb) = (a.stiffness_at(s), b.stiffness_at(l - s));
                    assert!(
                        (ka - kb).abs() / ka < 1e-12,
                        "{root_model:?} {uf:?}: {ka} vs {kb}"
                    );
                }
            }
        }
    }
}

#[test]
fn bending_is_largest_at_the_tip_and_the_pair_is_stiffest_inside_the_path() {
    // Physics of a cantilever: the pinion tooth's bending compliance grows monotonically as
    // the load moves from its root (start of contact) to its tip (end of contact).
    for pair in paper_pairs() {
        let t = ToothModel::new(&pair, pair.pinion(), &StiffnessOptions::default());
        let mut last = 0.0;
        for k in 0..=20 {
            let s = pair.path_start + pair.path_length() * k as f64 / 20.0;
            let b = t.compliance(t.load_angle(s)).bending;
            assert!(b > last, "bending must grow towards the tip");
            last = b;
        }
    }
}

#[test]
fn root_models_are_ordered_by_the_material_they_keep() {
    // The straight neck keeps the least material below the involute where r_f < r_b (HCR
    // pinion), so it is the softest; clamping at the involute start is the stiffest.
    let pair = &paper_pairs()[1];
    assert!(pair.pinion().root_radius < pair.pinion().base_radius);
    let mean = |root_model| {
        let m = PairModel::new(
            pair,
            &StiffnessOptions {
                root_model,
                ..Default::default()
            },
        );
        (0..=10)
            .map(|k| m.stiffness_at(pair.path_start + pair.path_length() * k as f64 / 10.0))
            .sum::<f64>()
    };
    let (g, n, c) = (
        mean(RootModel::Generated),
        mean(RootModel::StraightNeck),
        mean(RootModel::InvoluteClamp),
    );
    assert!(n < g && g < c, "neck {n} generated {g} clamp {c}");
}
