//! ISO 6336-1 method B: single stiffness c' and mesh stiffness c_γα, an independent sanity band
//! for the potential energy model's mean (±25 %, not a target).
//!
//! q' = C1 + C2/z_n1 + C3/z_n2 + C4 x1 + C5 x1/z_n1 + C6 x2 + C7 x2/z_n2 + C8 x1² + C9 x2²
//! (mm·µm/N), with the virtual numbers of teeth z_n = z / (cos² β_b cos β);
//! c'_th = 1/q'; c' = c'_th C_M C_R C_B cos β with C_M = 0.8, C_R = 1 (solid gear bodies),
//! C_B = [1 + 0.5 (1.2 − h_fP/m_n)] [1 − 0.02 (20° − α_n)], h_fP = (ha* + c*) m_n;
//! c_γα = c' (0.75 ε_α + 0.25). All per unit face width.

use super::geometry::GearPair;

const C: [f64; 9] = [
    0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182,
];

/// ISO 6336-1 stiffness values of a pair, per unit face width, N/m² (= 1e−9 N/(mm·µm)).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Iso6336Stiffness {
    /// Theoretical single stiffness c'_th, N/m².
    pub c_prime_th: f64,
    /// Single stiffness c', N/m².
    pub c_prime: f64,
    /// Mesh stiffness c_γα, N/m².
    pub c_gamma_alpha: f64,
    /// Transverse contact ratio used, ε_α.
    pub contact_ratio: f64,
    /// Basic rack factor C_B.
    pub c_b: f64,
}

impl Iso6336Stiffness {
    /// Mesh stiffness of the whole face width c_γα b, N/m.
    pub fn mesh_stiffness(&self, face_width: f64) -> f64 {
        self.c_gamma_alpha * face_width
    }

    /// Single stiffness of the whole face width c' b, N/m.
    pub fn single_stiffness(&self, face_width: f64) -> f64 {
        self.c_prime * face_width
    }
}

/// The sanity band of the cross-check: the potential energy model's mean mesh stiffness and
/// ISO 6336's c_γα·b differ by more than this share only where one of them is used outside
/// what it was made for (a module far from the rack's, a very thin or a very stubby tooth).
pub const ISO_BAND: f64 = 0.25;

/// The warning the reports and the window show where the mean mesh stiffness `pem_mean` (N/m)
/// of a pair of `face_width` (m) is outside [`ISO_BAND`] of ISO 6336-1 method B's c_γα·b
/// (`iso`, the pair's [`iso6336`]); `None` inside it.
pub fn band_warning(iso: &Iso6336Stiffness, face_width: f64, pem_mean: f64) -> Option<String> {
    let iso = iso.mesh_stiffness(face_width);
    let off = (pem_mean - iso) / iso;
    (off.abs() > ISO_BAND).then(|| {
        format!(
            "the mean mesh stiffness is {:+.1} % from ISO 6336-1 method B (c_γα·b = {:.0} N/µm), \
             outside the ±{:.0} % sanity band: treat the numbers with care",
            100.0 * off,
            iso * 1e-6,
            100.0 * ISO_BAND
        )
    })
}

/// ISO 6336-1 method B for `pair`, with the pair's own transverse contact ratio.
pub fn iso6336(pair: &GearPair) -> Iso6336Stiffness {
    iso6336_with_contact_ratio(pair, pair.contact_ratio)
}

/// As [`iso6336`], with a given transverse contact ratio ε_α.
pub fn iso6336_with_contact_ratio(pair: &GearPair, contact_ratio: f64) -> Iso6336Stiffness {
    let s = &pair.spec;
    let beta = s.helix_angle;
    let beta_b = (beta.sin() * s.pressure_angle.cos()).asin();
    let zn = |z: u32| f64::from(z) / (beta_b.cos().powi(2) * beta.cos());
    let (zn1, zn2) = (zn(s.teeth[0]), zn(s.teeth[1]));
    let [x1, x2] = s.profile_shift;
    let q = C[0]
        + C[1] / zn1
        + C[2] / zn2
        + C[3] * x1
        + C[4] * x1 / zn1
        + C[5] * x2
        + C[6] * x2 / zn2
        + C[7] * x1 * x1
        + C[8] * x2 * x2;
    // q' is in mm·µm/N, so 1/q' is in N/(mm·µm).
    let c_th = crate::units::n_per_mm_um_to_n_per_m2(1.0 / q);
    let h_fp_over_m = s.addendum_coefficient + s.tip_clearance_coefficient;
    let alpha_deg = crate::units::rad_to_deg(s.pressure_angle);
    let c_b = (1.0 + 0.5 * (1.2 - h_fp_over_m)) * (1.0 - 0.02 * (20.0 - alpha_deg));
    let (c_m, c_r) = (0.8, 1.0);
    let c_prime = c_th * c_m * c_r * c_b * beta.cos();
    Iso6336Stiffness {
        c_prime_th: c_th,
        c_prime,
        c_gamma_alpha: c_prime * (0.75 * contact_ratio + 0.25),
        contact_ratio,
        c_b,
    }
}
