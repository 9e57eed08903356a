//! Spur (and, for the ISO cross-check only, helical) gear pair geometry.
//!
//! Conventions are those of `docs/mesh-stiffness.md` (ISO 21771 names, SI units):
//!
//! - reference radius r = m z / 2, base radius r_b = r cos α, base pitch p_b = π m cos α
//! - tip radius r_a = r + (ha* + x) m (no tip shortening), root radius r_f = r − (ha* + c* − x) m
//! - zero backlash: inv α_w = inv α + 2 (x₁ + x₂) tan α / (z₁ + z₂), a_w = (r₁ + r₂) cos α / cos α_w
//!   (or a given centre distance, then cos α_w = (r₁ + r₂) cos α / a_w)
//! - path of contact measured along the line of action from the pinion's tangent point T₁:
//!   s_A = a_w sin α_w − √(r_a2² − r_b2²) (start, at the gear tip), s_E = √(r_a1² − r_b1²) (end),
//!   ε = (s_E − s_A) / p_b
//! - half tooth angle on the base circle α₂ = (π/2 + 2 x tan α) / z + inv α
//! - the rack that generates each gear has the tip round ρ = ρ* m, by default
//!   ρ* = min(c* / (1 − sin α), w cos α / (2 (1 − sin α))) with w = π/2 − 2 (ha* + c*) tan α.
//!
//! For a helical pair (β ≠ 0) the transverse values are used (α_t, m_t = m_n / cos β); the mesh
//! stiffness model itself is for spur gears and refuses β ≠ 0.

use std::f64::consts::PI;
use std::fmt;

/// Which member of the pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Member {
    /// Gear 1, the driving pinion.
    Pinion,
    /// Gear 2, the driven gear.
    Gear,
}

impl Member {
    /// Index 0 for the pinion, 1 for the gear.
    pub fn index(self) -> usize {
        match self {
            Member::Pinion => 0,
            Member::Gear => 1,
        }
    }

    /// Both members, pinion first.
    pub const BOTH: [Member; 2] = [Member::Pinion, Member::Gear];
}

impl fmt::Display for Member {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Member::Pinion => write!(f, "pinion"),
            Member::Gear => write!(f, "gear"),
        }
    }
}

/// The inputs that define a gear pair, in SI units.
///
/// Build it from a configuration file at the edge; [`GearPair::new`] validates it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GearPairSpec {
    /// Normal module m, m.
    pub module: f64,
    /// Number of teeth z₁ (pinion), z₂ (gear).
    pub teeth: [u32; 2],
    /// Rack (generating) normal pressure angle α, rad.
    pub pressure_angle: f64,
    /// Addendum coefficient ha*.
    pub addendum_coefficient: f64,
    /// Tip clearance coefficient c* (the rack's dedendum is ha* + c*).
    pub tip_clearance_coefficient: f64,
    /// Profile shift coefficients x₁, x₂.
    pub profile_shift: [f64; 2],
    /// Face width b, m.
    pub face_width: f64,
    /// Rack tip radius coefficient ρ*; `None` takes the default of the module doc.
    pub rack_tip_radius_coefficient: Option<f64>,
    /// Bore radius r_int of each gear body (the shaft it sits on), m.
    pub bore_radius: [f64; 2],
    /// Young's modulus E, Pa (both gears).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν (both gears).
    pub poisson_ratio: f64,
    /// Operating centre distance, m; `None` means the zero-backlash centre distance.
    pub center_distance: Option<f64>,
    /// Total normal backlash along the line of action, m; `None`: derived from the teeth at
    /// `center_distance` where that is given, else [`DEFAULT_BACKLASH`].
    pub backlash: Option<f64>,
    /// Helix angle β, rad; 0 for spur gears (only the ISO cross-check accepts β ≠ 0).
    pub helix_angle: f64,
}

/// A geometry check that fails: the pair cannot mesh as specified.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// An input outside the range the model accepts.
    #[error(
        "{field} = {} is outside the allowed range [{}, {}]",
        crate::units::six_figures(*value),
        crate::units::six_figures(*min),
        crate::units::six_figures(*max)
    )]
    OutOfRange {
        /// The input's name (SI, as in [`GearPairSpec`]).
        field: &'static str,
        /// The value given.
        value: f64,
        /// Smallest value allowed.
        min: f64,
        /// Largest value allowed.
        max: f64,
    },
    /// The tooth is pointed: its thickness at the tip circle is zero or negative.
    #[error(
        "the {member}'s tooth is pointed: tip thickness {tip_thickness_mm:.4} mm must be > 0 \
         (reduce the addendum coefficient or the profile shift)"
    )]
    PointedTip {
        /// Which gear.
        member: Member,
        /// Tip thickness s_a, mm.
        tip_thickness_mm: f64,
    },
    /// The generating rack undercuts the tooth root.
    #[error(
        "the {member} is undercut: profile shift x = {profile_shift:.4} is below the limit \
         {min_profile_shift:.4} for z = {teeth} teeth"
    )]
    Undercut {
        /// Which gear.
        member: Member,
        /// The profile shift coefficient given.
        profile_shift: f64,
        /// The smallest profile shift free of undercut.
        min_profile_shift: f64,
        /// Number of teeth.
        teeth: u32,
    },
    /// Involute interference: contact would start below the involute (on the fillet).
    #[error(
        "involute interference on the {member}: the start of active profile (radius \
         {sap_radius_mm:.4} mm) lies below the form circle (radius {form_radius_mm:.4} mm), \
         so the mating tip digs into the fillet"
    )]
    Interference {
        /// Which gear's flank is interfered with.
        member: Member,
        /// Radius of the start of active profile, mm.
        sap_radius_mm: f64,
        /// Radius of the form circle (start of the involute), mm.
        form_radius_mm: f64,
    },
    /// The mating tip reaches past the tangent point of this gear's base circle.
    #[error(
        "involute interference on the {member}: the mating tip reaches {overshoot_mm:.4} mm past \
         the {member}'s base-circle tangent point on the line of action"
    )]
    BeyondTangentPoint {
        /// Which gear.
        member: Member,
        /// How far past the tangent point, mm.
        overshoot_mm: f64,
    },
    /// The tip of one gear touches the root of the other.
    #[error(
        "no tip clearance between the {member}'s tip and the mating root: clearance \
         {clearance_mm:.4} mm must be > 0"
    )]
    NoTipClearance {
        /// Whose tip.
        member: Member,
        /// Radial clearance, mm.
        clearance_mm: f64,
    },
    /// A centre distance so large that the tips never meet along the line of action.
    #[error(
        "the gears do not mesh at centre distance {center_distance_mm:.4} mm: their tips never \
         meet on the line of action (tip radii r_a1 + r_a2 = {tips_mm:.4} mm)"
    )]
    NoMesh {
        /// The operating centre distance, mm.
        center_distance_mm: f64,
        /// r_a1 + r_a2, mm.
        tips_mm: f64,
    },
    /// Less than one pair in contact on average: the gears do not transmit motion continuously.
    #[error("contact ratio ε = {contact_ratio:.4} is below the minimum 1.0")]
    ContactRatioBelowOne {
        /// The contact ratio.
        contact_ratio: f64,
    },
    /// A centre distance at which the teeth overlap (negative backlash).
    #[error(
        "at centre distance {center_distance_mm:.4} mm the teeth overlap by {overlap_um:.4} µm \
         along the line of action: the centre distance must be at least the zero-backlash one, \
         {zero_backlash_mm:.4} mm"
    )]
    NegativeBacklash {
        /// The given centre distance, mm.
        center_distance_mm: f64,
        /// The overlap, µm.
        overlap_um: f64,
        /// The zero-backlash centre distance, mm.
        zero_backlash_mm: f64,
    },
    /// Both the backlash and a centre distance that fixes it were given.
    #[error(
        "give either backlash_um or center_distance_mm, not both: the centre distance fixes the \
         backlash ({derived_um:.4} µm here)"
    )]
    BacklashTwice {
        /// The backlash the centre distance gives, µm.
        derived_um: f64,
    },
    /// A given centre distance at which the gears cannot mesh.
    #[error(
        "centre distance {center_distance_mm:.4} mm must exceed the sum of the base radii \
         {min_mm:.4} mm"
    )]
    CenterDistanceTooSmall {
        /// The given centre distance, mm.
        center_distance_mm: f64,
        /// Sum of the base radii, mm.
        min_mm: f64,
    },
}

/// A geometry check that passes with a caveat.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GeometryWarning {
    /// The tip is thinner than the usual 0.25 m limit against breaking and hardening through.
    ThinTip {
        /// Which gear.
        member: Member,
        /// Tip thickness, mm.
        tip_thickness_mm: f64,
        /// The limit 0.25 m, mm.
        limit_mm: f64,
    },
    /// The Sainsot fillet-foundation fit is used outside the range it was fitted on.
    SainsotRange {
        /// Which gear.
        member: Member,
        /// h_fi = r_f / r_int.
        h_fi: f64,
        /// θ_f, rad.
        theta_f: f64,
    },
}

impl fmt::Display for GeometryWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GeometryWarning::ThinTip {
                member,
                tip_thickness_mm,
                limit_mm,
            } => write!(
                f,
                "thin tip on the {member}: tip thickness {tip_thickness_mm:.4} mm is below the \
                 usual limit 0.25 m = {limit_mm:.4} mm"
            ),
            GeometryWarning::SainsotRange {
                member,
                h_fi,
                theta_f,
            } => write!(
                f,
                "the Sainsot fillet-foundation fit is outside its range on the {member}: \
                 h_fi = r_f/r_int = {h_fi:.3} (fitted 1.4–7), θ_f = {theta_f:.4} rad (fitted \
                 0.01–0.12)"
            ),
        }
    }
}

/// The geometry of one gear of a pair, derived from the spec. SI units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GearGeometry {
    /// Which member.
    pub member: Member,
    /// Number of teeth z.
    pub teeth: u32,
    /// Profile shift coefficient x.
    pub profile_shift: f64,
    /// Reference (generating pitch) radius r = m_t z / 2, m.
    pub reference_radius: f64,
    /// Base radius r_b, m.
    pub base_radius: f64,
    /// Tip radius r_a, m.
    pub tip_radius: f64,
    /// Root radius r_f, m.
    pub root_radius: f64,
    /// Form circle radius (where the generated fillet meets the involute), m.
    pub form_radius: f64,
    /// Start of active profile radius (lowest contact point), m.
    pub sap_radius: f64,
    /// Half tooth angle on the base circle α₂, rad.
    pub half_tooth_angle_base: f64,
    /// Tooth thickness on the tip circle s_a (chordal arc), m.
    pub tip_thickness: f64,
    /// Bore radius of the gear body r_int, m.
    pub bore_radius: f64,
    /// Rack tip round radius ρ = ρ* m that generated the fillet, m.
    pub rack_tip_radius: f64,
    /// Smallest profile shift free of undercut.
    pub min_profile_shift: f64,
}

/// A pair's geometry with every check that fails ([`GearPair::assess`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Assessed {
    /// The derived geometry: valid only when `failed` is empty.
    pub pair: GearPair,
    /// The checks that fail, most fundamental first (the first is what [`GearPair::new`]
    /// reports).
    pub failed: Vec<GeometryError>,
}

/// A validated spur gear pair.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GearPair {
    /// The inputs.
    pub spec: GearPairSpec,
    /// Pinion and gear.
    pub gears: [GearGeometry; 2],
    /// Transverse (generating) pressure angle α_t, rad (= α for spur gears).
    pub transverse_pressure_angle: f64,
    /// Working transverse pressure angle α_w, rad.
    pub working_pressure_angle: f64,
    /// Operating centre distance a_w, m.
    pub center_distance: f64,
    /// Transverse base pitch p_b, m.
    pub base_pitch: f64,
    /// Length T₁T₂ of the line of action between the base-circle tangent points, m.
    pub line_of_action_length: f64,
    /// Start of contact s_A, measured from T₁ along the line of action, m.
    pub path_start: f64,
    /// End of contact s_E, measured from T₁, m.
    pub path_end: f64,
    /// Transverse contact ratio ε = (s_E − s_A) / p_b.
    pub contact_ratio: f64,
    /// Radial tip clearance [pinion tip to gear root, gear tip to pinion root], m.
    pub tip_clearance: [f64; 2],
    /// Total normal backlash along the line of action, m (given, or derived from the teeth at
    /// the operating centre distance: [`backlash_at`]).
    pub backlash: f64,
    /// Checks that passed with a caveat.
    pub warnings: Vec<GeometryWarning>,
}

/// inv φ = tan φ − φ.
pub fn involute(phi: f64) -> f64 {
    phi.tan() - phi
}

/// The angle φ ∈ (0, π/2) with inv φ = `value` (Newton's method from a cube-root start).
pub fn inverse_involute(value: f64) -> f64 {
    if value <= 0.0 {
        return 0.0;
    }
    let mut phi = (3.0 * value).cbrt();
    for _ in 0..60 {
        let t = phi.tan();
        let f = t - phi - value;
        let d = t * t;
        if d <= 0.0 {
            break;
        }
        let step = f / d;
        phi = (phi - step).clamp(1e-12, PI / 2.0 - 1e-12);
        if step.abs() < 1e-15 {
            break;
        }
    }
    phi
}

fn check_range(field: &'static str, value: f64, min: f64, max: f64) -> Result<(), GeometryError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(GeometryError::OutOfRange {
            field,
            value,
            min,
            max,
        })
    }
}

/// Default rack tip radius coefficient ρ*: the ISO 53 value c*/(1 − sin α), or the full round
/// of the rack tip where that does not fit.
pub fn default_rack_tip_radius_coefficient(
    pressure_angle: f64,
    addendum_coefficient: f64,
    tip_clearance_coefficient: f64,
) -> f64 {
    let sa = pressure_angle.sin();
    let iso = tip_clearance_coefficient / (1.0 - sa);
    iso.min(full_round_coefficient(
        pressure_angle,
        addendum_coefficient,
        tip_clearance_coefficient,
    ))
}

/// ρ*_full = w cos α / (2 (1 − sin α)), the largest round that fits the rack tip width w.
pub fn full_round_coefficient(
    pressure_angle: f64,
    addendum_coefficient: f64,
    tip_clearance_coefficient: f64,
) -> f64 {
    let w =
        PI / 2.0 - 2.0 * (addendum_coefficient + tip_clearance_coefficient) * pressure_angle.tan();
    w * pressure_angle.cos() / (2.0 * (1.0 - pressure_angle.sin()))
}

/// Millimetres, for messages only (the sim stays SI; this keeps error texts readable).
fn mm(v: f64) -> f64 {
    crate::units::m_to_mm(v)
}

/// The backlash of a pair that states none and no centre distance, m (100 µm).
pub const DEFAULT_BACKLASH: f64 = 100e-6;

/// The total normal backlash along the line of action of two involute gears (base radii `rb`,
/// half tooth angles at the base circle `psi_b`, base pitch `p_b`) meshing at working pressure
/// angle `alpha_w`: the base pitch less the two teeth's thicknesses on the line of action,
/// j_n = p_b − 2 r_b1 (ψ_b1 − inv α_w) − 2 r_b2 (ψ_b2 − inv α_w) (the transverse backlash on
/// the working circles times cos α_w). Zero at the zero-backlash centre distance; negative
/// where the teeth would overlap. m.
pub fn backlash_at(p_b: f64, rb: [f64; 2], psi_b: [f64; 2], alpha_w: f64) -> f64 {
    let inv = involute(alpha_w);
    p_b - 2.0 * rb[0] * (psi_b[0] - inv) - 2.0 * rb[1] * (psi_b[1] - inv)
}

impl GearPair {
    /// Validates `spec` and derives the geometry, or says which check fails and why (the first,
    /// most fundamental one: [`GearPair::assess`] lists them all).
    pub fn new(spec: GearPairSpec) -> Result<Self, GeometryError> {
        let Assessed { pair, failed } = Self::assess(spec)?;
        match failed.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(pair),
        }
    }

    /// Derives the geometry of `spec` and runs every check, collecting the ones that fail in
    /// order (most fundamental first) instead of stopping at the first: a design map reports
    /// the contact ratio and tip thicknesses of a design that fails. An error only where the
    /// geometry cannot be derived at all (an input outside the formulas' domain).
    pub fn assess(spec: GearPairSpec) -> Result<Assessed, GeometryError> {
        // The domain of the formulas (the study file's ranges, narrower, are checked where it
        // is read): a pressure angle and helix angle below 90°, a positive module and width,
        // teeth enough for an involute, finite shifts and bores.
        let half_pi = PI / 2.0;
        check_range("module", spec.module, f64::MIN_POSITIVE, f64::MAX)?;
        for (i, field) in ["teeth[0]", "teeth[1]"].into_iter().enumerate() {
            check_range(field, f64::from(spec.teeth[i]), 3.0, f64::MAX)?;
        }
        check_range("pressure_angle", spec.pressure_angle, 1e-3, half_pi - 1e-3)?;
        check_range(
            "addendum_coefficient",
            spec.addendum_coefficient,
            0.0,
            f64::MAX,
        )?;
        check_range(
            "tip_clearance_coefficient",
            spec.tip_clearance_coefficient,
            0.0,
            f64::MAX,
        )?;
        for (i, field) in ["profile_shift[0]", "profile_shift[1]"]
            .into_iter()
            .enumerate()
        {
            check_range(field, spec.profile_shift[i], -f64::MAX, f64::MAX)?;
        }
        check_range("face_width", spec.face_width, f64::MIN_POSITIVE, f64::MAX)?;
        check_range(
            "youngs_modulus",
            spec.youngs_modulus,
            f64::MIN_POSITIVE,
            f64::MAX,
        )?;
        check_range("poisson_ratio", spec.poisson_ratio, 0.0, 0.4999)?;
        check_range(
            "helix_angle",
            spec.helix_angle,
            1e-3 - half_pi,
            half_pi - 1e-3,
        )?;
        for (i, field) in ["bore_radius[0]", "bore_radius[1]"].into_iter().enumerate() {
            check_range(field, spec.bore_radius[i], 0.0, f64::MAX)?;
        }

        let alpha_n = spec.pressure_angle;
        let beta = spec.helix_angle;
        let alpha_t = (alpha_n.tan() / beta.cos()).atan();
        let m_n = spec.module;
        let m_t = m_n / beta.cos();
        let ha = spec.addendum_coefficient;
        let cc = spec.tip_clearance_coefficient;

        let rho_full = full_round_coefficient(alpha_n, ha, cc);
        if rho_full <= 0.0 {
            // The rack tooth is pointed: no rack of this α, ha*, c* exists.
            return Err(GeometryError::OutOfRange {
                field: "addendum_coefficient",
                value: ha,
                min: 0.3,
                max: PI / (4.0 * alpha_n.tan()) - cc,
            });
        }
        let rho_star = match spec.rack_tip_radius_coefficient {
            Some(r) => {
                check_range("rack_tip_radius_coefficient", r, 0.0, rho_full)?;
                r
            }
            None => default_rack_tip_radius_coefficient(alpha_n, ha, cc),
        };
        let rho = rho_star * m_n;

        let z = [f64::from(spec.teeth[0]), f64::from(spec.teeth[1])];
        let x = spec.profile_shift;
        let r = [m_t * z[0] / 2.0, m_t * z[1] / 2.0];
        let rb = [r[0] * alpha_t.cos(), r[1] * alpha_t.cos()];
        let ra = [r[0] + (ha + x[0]) * m_n, r[1] + (ha + x[1]) * m_n];
        let rf = [r[0] - (ha + cc - x[0]) * m_n, r[1] - (ha + cc - x[1]) * m_n];

        let (alpha_w, a_w) = match spec.center_distance {
            None => {
                let inv_w = involute(alpha_t) + 2.0 * (x[0] + x[1]) * alpha_n.tan() / (z[0] + z[1]);
                if inv_w <= 0.0 {
                    return Err(GeometryError::OutOfRange {
                        field: "profile_shift sum",
                        value: x[0] + x[1],
                        min: -involute(alpha_t) * (z[0] + z[1]) / (2.0 * alpha_n.tan()),
                        max: 6.0,
                    });
                }
                let aw = inverse_involute(inv_w);
                (aw, (r[0] + r[1]) * alpha_t.cos() / aw.cos())
            }
            Some(a) => {
                let min = rb[0] + rb[1];
                if !(a.is_finite() && a > min) {
                    return Err(GeometryError::CenterDistanceTooSmall {
                        center_distance_mm: mm(a),
                        min_mm: mm(min),
                    });
                }
                (((r[0] + r[1]) * alpha_t.cos() / a).acos(), a)
            }
        };

        let p_b = PI * m_t * alpha_t.cos();
        let loa = a_w * alpha_w.sin();
        let tip_len = [
            (ra[0] * ra[0] - rb[0] * rb[0]).max(0.0).sqrt(),
            (ra[1] * ra[1] - rb[1] * rb[1]).max(0.0).sqrt(),
        ];
        let s_a = loa - tip_len[1];
        let s_e = tip_len[0];
        let eps = (s_e - s_a) / p_b;

        let make = |i: usize| {
            let member = Member::BOTH[i];
            let alpha2 = (PI / 2.0 + 2.0 * x[i] * alpha_n.tan()) / z[i] + involute(alpha_t);
            let alpha_a = (rb[i] / ra[i]).clamp(-1.0, 1.0).acos();
            let tip_thickness = 2.0 * ra[i] * (alpha2 - involute(alpha_a));
            // Form circle: the point of the involute generated by the tangent point of the rack
            // flank and its tip round. Its distance from the base tangent point, along the
            // line of action of generation: r sin α_t − (h_fP − x m − ρ (1 − sin α)) / sin α.
            let h_fp = (ha + cc) * m_n;
            let depth = h_fp - x[i] * m_n - rho * (1.0 - alpha_n.sin());
            let form_len = r[i] * alpha_t.sin() - depth / alpha_t.sin();
            let min_profile_shift =
                (h_fp - rho * (1.0 - alpha_n.sin())) / m_n - z[i] * alpha_t.sin().powi(2) / 2.0;
            let form_radius = (rb[i] * rb[i] + form_len.max(0.0).powi(2)).sqrt();
            // The lowest contact point on this gear: the mating tip's end of the path.
            let sap_len = if i == 0 { s_a } else { loa - s_e };
            let sap_radius = (rb[i] * rb[i] + sap_len.max(0.0).powi(2)).sqrt();
            (
                GearGeometry {
                    member,
                    teeth: spec.teeth[i],
                    profile_shift: x[i],
                    reference_radius: r[i],
                    base_radius: rb[i],
                    tip_radius: ra[i],
                    root_radius: rf[i],
                    form_radius,
                    sap_radius,
                    half_tooth_angle_base: alpha2,
                    tip_thickness,
                    bore_radius: spec.bore_radius[i],
                    rack_tip_radius: rho,
                    min_profile_shift,
                },
                form_len,
                sap_len,
            )
        };
        let gears = [make(0), make(1)];

        // Checks, most fundamental first.
        let mut failed = Vec::new();
        for (g, form_len, sap_len) in &gears {
            if g.tip_thickness <= 0.0 {
                failed.push(GeometryError::PointedTip {
                    member: g.member,
                    tip_thickness_mm: mm(g.tip_thickness),
                });
            }
            if *form_len < 0.0 {
                failed.push(GeometryError::Undercut {
                    member: g.member,
                    profile_shift: g.profile_shift,
                    min_profile_shift: g.min_profile_shift,
                    teeth: g.teeth,
                });
            }
            if *sap_len < 0.0 {
                failed.push(GeometryError::BeyondTangentPoint {
                    member: g.member,
                    overshoot_mm: mm(-*sap_len),
                });
            }
        }
        for i in 0..2 {
            // The Sainsot foundation needs a rim: the bore must lie inside the root circle.
            if let Err(e) = check_range(
                ["bore_radius[0]", "bore_radius[1]"][i],
                spec.bore_radius[i],
                1e-4,
                rf[i] / 1.05,
            ) {
                failed.push(e);
            }
        }
        let clearance = [a_w - ra[0] - rf[1], a_w - ra[1] - rf[0]];
        for (i, member) in Member::BOTH.into_iter().enumerate() {
            if clearance[i] <= 0.0 {
                failed.push(GeometryError::NoTipClearance {
                    member,
                    clearance_mm: mm(clearance[i]),
                });
            }
        }
        if eps.is_nan() || eps <= 0.0 {
            // The tip circles do not reach each other's path: the gears do not mesh at all.
            failed.push(GeometryError::NoMesh {
                center_distance_mm: mm(a_w),
                tips_mm: mm(ra[0] + ra[1]),
            });
        } else if eps < 1.0 {
            failed.push(GeometryError::ContactRatioBelowOne { contact_ratio: eps });
        }
        for (g, _, _) in &gears {
            // A relative tolerance absorbs round-off where SAP and form circle coincide.
            if g.sap_radius < g.form_radius * (1.0 - 1e-12) {
                failed.push(GeometryError::Interference {
                    member: g.member,
                    sap_radius_mm: mm(g.sap_radius),
                    form_radius_mm: mm(g.form_radius),
                });
            }
        }

        let mut warnings = Vec::new();
        for (g, _, _) in &gears {
            if g.tip_thickness < 0.25 * m_n {
                warnings.push(GeometryWarning::ThinTip {
                    member: g.member,
                    tip_thickness_mm: mm(g.tip_thickness),
                    limit_mm: mm(0.25 * m_n),
                });
            }
        }

        let derived = backlash_at(
            p_b,
            [rb[0], rb[1]],
            [
                gears[0].0.half_tooth_angle_base,
                gears[1].0.half_tooth_angle_base,
            ],
            alpha_w,
        );
        let backlash = match (spec.backlash, spec.center_distance) {
            (Some(_), Some(_)) => Err(GeometryError::BacklashTwice {
                derived_um: derived * 1e6,
            }),
            (Some(b), None) => check_range("backlash", b, 0.0, f64::MAX).map(|()| b),
            (None, None) => Ok(DEFAULT_BACKLASH),
            (None, Some(a)) => {
                if derived < -1e-12 * p_b {
                    let inv_w =
                        involute(alpha_t) + 2.0 * (x[0] + x[1]) * alpha_n.tan() / (z[0] + z[1]);
                    let aw0 = inverse_involute(inv_w.max(1e-12));
                    Err(GeometryError::NegativeBacklash {
                        center_distance_mm: mm(a),
                        overlap_um: -derived * 1e6,
                        zero_backlash_mm: mm((r[0] + r[1]) * alpha_t.cos() / aw0.cos()),
                    })
                } else {
                    Ok(derived.max(0.0))
                }
            }
        };
        let backlash = backlash.unwrap_or_else(|e| {
            failed.push(e);
            DEFAULT_BACKLASH
        });

        let [(g0, _, _), (g1, _, _)] = gears;
        let pair = Self {
            spec,
            gears: [g0, g1],
            transverse_pressure_angle: alpha_t,
            working_pressure_angle: alpha_w,
            center_distance: a_w,
            base_pitch: p_b,
            line_of_action_length: loa,
            path_start: s_a,
            path_end: s_e,
            contact_ratio: eps,
            tip_clearance: clearance,
            backlash,
            warnings,
        };
        Ok(Assessed { pair, failed })
    }

    /// The pinion (gear 1).
    pub fn pinion(&self) -> &GearGeometry {
        &self.gears[0]
    }

    /// The gear (gear 2).
    pub fn gear(&self) -> &GearGeometry {
        &self.gears[1]
    }

    /// Length of the path of contact s_E − s_A, m.
    pub fn path_length(&self) -> f64 {
        self.path_end - self.path_start
    }

    /// The largest number of tooth pairs in contact at once, ⌈ε⌉.
    pub fn max_pairs_in_contact(&self) -> usize {
        self.contact_ratio.ceil() as usize
    }

    /// The same pair with pinion and gear exchanged (the gear becomes the driver).
    ///
    /// The path of contact along the line of action is then measured from the other tangent
    /// point: s' = T₁T₂ − s.
    pub fn swapped(&self) -> Result<Self, GeometryError> {
        let mut spec = self.spec.clone();
        spec.teeth.swap(0, 1);
        spec.profile_shift.swap(0, 1);
        spec.bore_radius.swap(0, 1);
        Self::new(spec)
    }
}
