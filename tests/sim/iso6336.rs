//! ISO 6336-1 method B against the standard's worked example: m_n = 8 mm, α_n = 20°,
//! z = 17/103, x = 0.145/0, β = 15.8°, h_fP = 1.4 m_n (ha* = 1, c* = 0.4), which prints
//! c'_th = 17.8558, c' = 12.3705 and c_γα = 17.4648 N/(mm·µm) with ε_α = 1.5491.

use hcr_explorer::sim::geometry::{GearPair, GearPairSpec};
use hcr_explorer::sim::iso6336::{iso6336, iso6336_with_contact_ratio};
use hcr_explorer::units::{deg_to_rad, mm_to_m, n_per_m2_to_n_per_mm_um};

fn example() -> GearPair {
    GearPair::new(GearPairSpec {
        module: mm_to_m(8.0),
        teeth: [17, 103],
        pressure_angle: deg_to_rad(20.0),
        addendum_coefficient: 1.0,
        tip_clearance_coefficient: 0.4,
        profile_shift: [0.145, 0.0],
        face_width: mm_to_m(100.0),
        rack_tip_radius_coefficient: None,
        bore_radius: [mm_to_m(30.0), mm_to_m(150.0)],
        youngs_modulus: 206e9,
        poisson_ratio: 0.3,
        center_distance: None,
        backlash: None,
        helix_angle: deg_to_rad(15.8),
    })
    .expect("the ISO example is a valid pair")
}

#[test]
fn iso6336_example_single_and_mesh_stiffness() {
    let pair = example();
    let iso = iso6336_with_contact_ratio(&pair, 1.5491);
    // Printed to 4 decimals: agree to half a unit of the last digit (relative 5e-6 … 3e-6).
    assert!((n_per_m2_to_n_per_mm_um(iso.c_prime_th) - 17.8558).abs() < 6e-5);
    assert!((n_per_m2_to_n_per_mm_um(iso.c_prime) - 12.3705).abs() < 6e-5);
    // c_γα carries the rounding of c' and ε_α in the printed example (12.3705 × 1.411825 =
    // 17.4650): agree to 2e-4 (relative 1.2e-5).
    assert!((n_per_m2_to_n_per_mm_um(iso.c_gamma_alpha) - 17.4648).abs() < 2e-4);
    assert!((iso.c_b - 0.9).abs() < 1e-12);
}

#[test]
fn iso6336_example_transverse_contact_ratio() {
    // Our zero-backlash geometry gives ε_α = 1.5495; the example prints 1.5491 (its centre
    // distance and tip diameters are rounded). Agreement to 0.05 % checks the transverse
    // geometry (α_t, m_t, r_b, α_wt) of a helical pair.
    let pair = example();
    assert!(
        (pair.contact_ratio - 1.5491).abs() / 1.5491 < 5e-4,
        "{}",
        pair.contact_ratio
    );
    let iso = iso6336(&pair);
    assert!((n_per_m2_to_n_per_mm_um(iso.c_gamma_alpha) - 17.4648).abs() / 17.4648 < 5e-4);
}
