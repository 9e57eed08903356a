//! The two-node Timoshenko beam element with 6 DOF per node, axis along z.
//!
//! Node DOFs in the order x, y, z, θx, θy, θz. Axial (z) and torsion (θz) are linear bars. Bending
//! in the xz plane uses (x, θy) with dx/dz = θy; bending in the yz plane uses (y, −θx), since a
//! positive θx turns the axis towards −y. Each plane takes the classical Timoshenko element
//! (Przemieniecki 1968; Friedman and Kosmatka 1993) with the shear parameter
//! Φ = 12 E I / (κ G A L²):
//!
//! K = E I / ((1 + Φ) L³) · [12, 6L, −12, 6L; 6L, (4 + Φ)L², −6L, (2 − Φ)L²; …]
//!
//! and the consistent mass = translational inertia ρ A L (…) / (1 + Φ)² plus rotary inertia
//! ρ I (…) / ((1 + Φ)² L). The shear coefficient of a (hollow) circle is Cowper's
//! κ = 6 (1 + ν)(1 + m²)² / ((7 + 6ν)(1 + m²)² + (20 + 12ν) m²), m = d_i / d_o.
//! An end-loaded cantilever of these elements is exact: δ = P L³ / (3 E I) + P L / (κ G A).

use nalgebra::{SMatrix, SMatrix as M};

/// A 12 × 12 element matrix.
pub type Mat12 = SMatrix<f64, 12, 12>;

/// Cross-section and material of a shaft element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamSection {
    /// Outer diameter, m.
    pub outer_diameter: f64,
    /// Inner diameter (0 for a solid shaft), m.
    pub inner_diameter: f64,
    /// Young's modulus, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density, kg/m³.
    pub density: f64,
}

impl BeamSection {
    /// Area A, m².
    pub fn area(&self) -> f64 {
        std::f64::consts::PI / 4.0 * (self.outer_diameter.powi(2) - self.inner_diameter.powi(2))
    }

    /// Second moment of area I about a diameter, m⁴.
    pub fn second_moment(&self) -> f64 {
        std::f64::consts::PI / 64.0 * (self.outer_diameter.powi(4) - self.inner_diameter.powi(4))
    }

    /// Polar moment J = 2 I, m⁴.
    pub fn polar_moment(&self) -> f64 {
        2.0 * self.second_moment()
    }

    /// Shear modulus G, Pa.
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Cowper's shear coefficient κ for a hollow circle.
    pub fn shear_coefficient(&self) -> f64 {
        let nu = self.poisson_ratio;
        let m = self.inner_diameter / self.outer_diameter;
        let q = (1.0 + m * m).powi(2);
        6.0 * (1.0 + nu) * q / ((7.0 + 6.0 * nu) * q + (20.0 + 12.0 * nu) * m * m)
    }

    /// Shear parameter Φ = 12 E I / (κ G A L²) of an element of length `len`.
    pub fn shear_parameter(&self, len: f64) -> f64 {
        12.0 * self.youngs_modulus * self.second_moment()
            / (self.shear_coefficient() * self.shear_modulus() * self.area() * len * len)
    }
}

/// Planar bending stiffness on (w₁, θ₁, w₂, θ₂) with θ = dw/dz.
fn bending_stiffness(ei: f64, len: f64, phi: f64) -> M<f64, 4, 4> {
    let l = len;
    let c = ei / ((1.0 + phi) * l * l * l);
    M::<f64, 4, 4>::from_row_slice(&[
        12.0,
        6.0 * l,
        -12.0,
        6.0 * l,
        6.0 * l,
        (4.0 + phi) * l * l,
        -6.0 * l,
        (2.0 - phi) * l * l,
        -12.0,
        -6.0 * l,
        12.0,
        -6.0 * l,
        6.0 * l,
        (2.0 - phi) * l * l,
        -6.0 * l,
        (4.0 + phi) * l * l,
    ]) * c
}

/// Planar bending consistent mass (translational plus rotary inertia) on (w₁, θ₁, w₂, θ₂).
fn bending_mass(rho_a: f64, rho_i: f64, len: f64, phi: f64) -> M<f64, 4, 4> {
    let l = len;
    let p2 = phi * phi;
    let d = (1.0 + phi).powi(2);
    let t = rho_a * l / d;
    let m11 = 13.0 / 35.0 + 7.0 * phi / 10.0 + p2 / 3.0;
    let m12 = (11.0 / 210.0 + 11.0 * phi / 120.0 + p2 / 24.0) * l;
    let m13 = 9.0 / 70.0 + 3.0 * phi / 10.0 + p2 / 6.0;
    let m14 = -(13.0 / 420.0 + 3.0 * phi / 40.0 + p2 / 24.0) * l;
    let m22 = (1.0 / 105.0 + phi / 60.0 + p2 / 120.0) * l * l;
    let m24 = -(1.0 / 140.0 + phi / 60.0 + p2 / 120.0) * l * l;
    let mt = M::<f64, 4, 4>::from_row_slice(&[
        m11, m12, m13, m14, //
        m12, m22, -m14, m24, //
        m13, -m14, m11, -m12, //
        m14, m24, -m12, m22,
    ]) * t;
    let r = rho_i / (d * l);
    let r11 = 6.0 / 5.0;
    let r12 = (1.0 / 10.0 - phi / 2.0) * l;
    let r22 = (2.0 / 15.0 + phi / 6.0 + p2 / 3.0) * l * l;
    let r24 = (-1.0 / 30.0 - phi / 6.0 + p2 / 6.0) * l * l;
    let mr = M::<f64, 4, 4>::from_row_slice(&[
        r11, r12, -r11, r12, //
        r12, r22, -r12, r24, //
        -r11, -r12, r11, -r12, //
        r12, r24, -r12, r22,
    ]) * r;
    mt + mr
}

/// Places a planar 4 × 4 matrix on (w, θ) DOFs of both nodes, with a sign on θ.
fn place_plane(out: &mut Mat12, m: &M<f64, 4, 4>, w: usize, theta: usize, theta_sign: f64) {
    let idx = [w, theta, 6 + w, 6 + theta];
    let sgn = [1.0, theta_sign, 1.0, theta_sign];
    for i in 0..4 {
        for j in 0..4 {
            out[(idx[i], idx[j])] += sgn[i] * sgn[j] * m[(i, j)];
        }
    }
}

/// Places a bar (axial or torsion) 2 × 2 matrix a·[1, −1; −1, 1] or a·[2, 1; 1, 2].
fn place_bar(out: &mut Mat12, dof: usize, diag: f64, off: f64) {
    out[(dof, dof)] += diag;
    out[(dof + 6, dof + 6)] += diag;
    out[(dof, dof + 6)] += off;
    out[(dof + 6, dof)] += off;
}

/// Stiffness matrix of an element of length `len`.
pub fn stiffness(sec: &BeamSection, len: f64) -> Mat12 {
    let mut k = Mat12::zeros();
    let e = sec.youngs_modulus;
    let phi = sec.shear_parameter(len);
    let kb = bending_stiffness(e * sec.second_moment(), len, phi);
    place_plane(&mut k, &kb, 0, 4, 1.0);
    place_plane(&mut k, &kb, 1, 3, -1.0);
    let ea = e * sec.area() / len;
    place_bar(&mut k, 2, ea, -ea);
    let gj = sec.shear_modulus() * sec.polar_moment() / len;
    place_bar(&mut k, 5, gj, -gj);
    k
}

/// Consistent mass matrix of an element of length `len`.
pub fn mass(sec: &BeamSection, len: f64) -> Mat12 {
    let mut m = Mat12::zeros();
    let rho = sec.density;
    let phi = sec.shear_parameter(len);
    let mb = bending_mass(rho * sec.area(), rho * sec.second_moment(), len, phi);
    place_plane(&mut m, &mb, 0, 4, 1.0);
    place_plane(&mut m, &mb, 1, 3, -1.0);
    let ma = rho * sec.area() * len / 6.0;
    place_bar(&mut m, 2, 2.0 * ma, ma);
    let mj = rho * sec.polar_moment() * len / 6.0;
    place_bar(&mut m, 5, 2.0 * mj, mj);
    m
}
