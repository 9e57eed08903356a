//! The study file as written: TOML in engineering units (the unit is in each key), and its
//! conversion to the SI descriptions of the numerical core, every number checked against
//! [`super::fields`] on the way.
//!
//! ```toml
//! [mesh_stiffness]             # optional; these are the defaults
//! root_model = "generated"     # generated | straight_neck | involute_clamp
//! uf = "intersection"          # intersection | contact_height
//! samples_per_cycle = 128
//!
//! [[pair]]
//! name = "Standard"
//! module_mm = 2.75
//! teeth = [36, 61]             # pinion, gear
//! pressure_angle_deg = 24.0
//! addendum_coefficient = 1.0
//! profile_shift = [0.25, -0.383]
//! face_width_mm = 33.0
//! bore_diameter_mm = [40.0, 50.0]
//! # optional: tip_clearance_coefficient = 0.25, rack_tip_radius_coefficient,
//! # youngs_modulus_gpa = 206, poisson_ratio = 0.3, center_distance_mm, helix_angle_deg = 0
//! [pair.paper]                 # optional: the paper's printed values for this design
//! design = "standard"          # standard | hcr: which of the paper's two designs it is
//! contact_ratio = 1.5549       # … and its Table 2 row (N/mm)
//! [pair.relief]                # optional tip relief (default none): amount along the line of
//! pinion_um = 0.0              # action at the tip, and length along it ending at the tip
//! pinion_length_mm = 0.0
//! gear_um = 0.0
//! gear_length_mm = 0.0
//! shape = "linear"             # linear | parabolic
//!
//! [gearbox]                    # optional; every value defaults to the reference gearbox
//! youngs_modulus_gpa = 206.0
//! poisson_ratio = 0.3
//! density_kg_m3 = 7850.0
//! housing = "pedestals"        # pedestals | rigid
//! pedestal_mass_kg = 3.0
//! pedestal_stiffness_n_per_m = 1.0e9
//! pedestal_damping_ns_per_m = 2.0e3
//! input_torque_nm = 200.0
//! mesh_damping_ratio = 0.02
//! rayleigh_damping_ratio = 0.01
//! rayleigh_frequencies_hz = [500.0, 5000.0]
//! contact = "nonlinear"        # nonlinear (teeth may separate, default) | linear (the paper's model)
//! # measurement points (default: M1, M2 on the input shaft's pedestals, M3, M4 on the output's)
//! measurement_points = [
//!   { name = "M1", shaft = "input", position_mm = 50.0 },    # on = "pedestal" (default) | "shaft"
//! ]
//!
//! [gearbox.input_shaft]
//! segments = [{ length_mm = 300.0, outer_diameter_mm = 40.0, inner_diameter_mm = 0.0, elements = 12 }]
//! gear_position_mm = 150.0
//! inertia_position_mm = 0.0    # the motor
//! inertia_kg_m2 = 0.01
//! bearings = [
//!   { position_mm = 50.0, radial_stiffness_n_per_m = 2.0e8, radial_damping_ns_per_m = 1.0e3, axial_stiffness_n_per_m = 1.0e8 },
//!   { position_mm = 250.0, radial_stiffness_n_per_m = 2.0e8, radial_damping_ns_per_m = 1.0e3 },
//! ]
//!
//! [simulation]
//! steps_per_mesh_period = 64   # at least; raised to resolve the mesh-coupled modes
//! refinement = 16              # the steady state on a grid this many times finer
//!
//! [sweep]
//! speed_min_rpm = 1000.0
//! speed_max_rpm = 15000.0
//! speed_step_rpm = 100.0
//! ```

use serde::{Deserialize, Serialize};

use super::fields::{self as f, Field, RangeError};
use crate::sim::gearbox::{
    BearingSpec, ContactLaw, GearboxSpec, Housing, MeasurementPointSpec, NewmarkParams, PointOn,
    RunSettings, SegmentSpec, ShaftSpec, SteadyMethod,
};
use crate::sim::geometry::GearPairSpec;
use crate::sim::relief::{Relief, ReliefShape, TipRelief};
use crate::sim::stiffness::{FoundationUf, RootModel, StiffnessOptions};
use crate::sim::tvms::DEFAULT_SAMPLES_PER_CYCLE;
use crate::units::{deg_to_rad, gpa_to_pa, mm_to_m, six_figures};

/// A range error and where in the file the field is: `[gearbox.input_shaft.bearings[1]]`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{section}: {source}")]
pub struct FieldError {
    /// The section (and element) as a reader finds it in the file.
    pub section: String,
    /// The field and its range.
    pub source: RangeError,
}

fn at(section: impl Into<String>) -> impl FnOnce(RangeError) -> FieldError {
    let section = section.into();
    move |source| FieldError { section, source }
}

/// A study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// Mesh stiffness options.
    #[serde(default)]
    pub mesh_stiffness: MeshStiffnessConfig,
    /// The gear pairs.
    #[serde(rename = "pair")]
    pub pairs: Vec<PairConfig>,
    /// The gearbox (default: the reference gearbox, with the nonlinear mesh).
    #[serde(default)]
    pub gearbox: GearboxConfig,
    /// Time integration settings.
    #[serde(default)]
    pub simulation: SimulationConfig,
    /// The speed sweep.
    #[serde(default)]
    pub sweep: SweepConfig,
}

/// Options of the mesh stiffness model as written in a file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshStiffnessConfig {
    /// Root model.
    #[serde(default)]
    pub root_model: RootModel,
    /// u_f convention.
    #[serde(default)]
    pub uf: FoundationUf,
    /// Samples per mesh cycle.
    #[serde(default = "default_samples")]
    pub samples_per_cycle: usize,
}

fn default_samples() -> usize {
    DEFAULT_SAMPLES_PER_CYCLE
}

impl Default for MeshStiffnessConfig {
    fn default() -> Self {
        Self {
            root_model: RootModel::default(),
            uf: FoundationUf::default(),
            samples_per_cycle: DEFAULT_SAMPLES_PER_CYCLE,
        }
    }
}

impl MeshStiffnessConfig {
    /// The model options.
    pub fn options(&self) -> StiffnessOptions {
        StiffnessOptions {
            root_model: self.root_model,
            uf: self.uf,
            ..StiffnessOptions::default()
        }
    }

    /// Checks the sample count.
    pub fn check(&self) -> Result<(), FieldError> {
        f::SAMPLES_PER_CYCLE
            .check(self.samples_per_cycle as f64)
            .map(|_| ())
            .map_err(at("[mesh_stiffness]"))
    }
}

/// Which of the paper's two designs a pair stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PaperRole {
    /// The paper's standard pair (ε ≈ 1.55).
    Standard,
    /// The paper's high contact ratio pair (ε ≈ 2.37).
    Hcr,
}

impl PaperRole {
    /// The paper's name for it.
    pub fn name(self) -> &'static str {
        match self {
            PaperRole::Standard => "Standard",
            PaperRole::Hcr => "HCR",
        }
    }
}

/// A pair of values written as an array of exactly two (a longer or shorter array is an
/// error that says so; serde's fixed-size arrays ignore extra elements).
fn exactly_two<'de, D, T>(d: D) -> Result<[T; 2], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let v: Vec<T> = Vec::deserialize(d)?;
    let n = v.len();
    <[T; 2]>::try_from(v).map_err(|_| {
        serde::de::Error::custom(format!("expected an array of exactly 2 values, found {n}"))
    })
}

/// One gear pair as written in a study file (engineering units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairConfig {
    /// Name, unique in the study.
    pub name: String,
    /// Normal module, mm.
    pub module_mm: f64,
    /// Teeth [pinion, gear].
    #[serde(deserialize_with = "exactly_two")]
    pub teeth: [u32; 2],
    /// Rack pressure angle, degrees.
    pub pressure_angle_deg: f64,
    /// Addendum coefficient ha*.
    pub addendum_coefficient: f64,
    /// Tip clearance coefficient c*.
    #[serde(default = "default_clearance")]
    pub tip_clearance_coefficient: f64,
    /// Profile shift coefficients [x1, x2].
    #[serde(deserialize_with = "exactly_two")]
    pub profile_shift: [f64; 2],
    /// Face width, mm.
    pub face_width_mm: f64,
    /// Rack tip radius coefficient ρ*; default min(ISO 53, full round).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rack_tip_radius_coefficient: Option<f64>,
    /// Bore (shaft) diameters [pinion, gear], mm.
    #[serde(deserialize_with = "exactly_two")]
    pub bore_diameter_mm: [f64; 2],
    /// Young's modulus, GPa.
    #[serde(default = "default_e")]
    pub youngs_modulus_gpa: f64,
    /// Poisson's ratio.
    #[serde(default = "default_nu")]
    pub poisson_ratio: f64,
    /// Operating centre distance, mm; default zero backlash.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_distance_mm: Option<f64>,
    /// Total normal backlash along the line of action, µm; default: from the centre distance
    /// where one is given, else 100 µm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash_um: Option<f64>,
    /// Helix angle, degrees (spur: 0; only the ISO cross-check accepts other values).
    #[serde(default)]
    pub helix_angle_deg: f64,
    /// The paper's published values for this pair, for comparison only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper: Option<PaperTable2>,
    /// Tip relief of both gears (default: none, the perfect involute).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relief: Option<ReliefConfig>,
}

/// Why a `[pair.relief]` was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReliefConfigError {
    /// A value outside its range (a length longer than the path of contact).
    #[error(transparent)]
    Range(#[from] RangeError),
    /// An amount without a length.
    #[error("[pair.relief] {amount_key} = {amount} µm needs {length_key} > 0 mm to spread over")]
    NoLength {
        /// The amount's key.
        amount_key: &'static str,
        /// The amount, µm.
        amount: f64,
        /// The length's key.
        length_key: &'static str,
    },
}

/// A pair's tip relief as written (µm and mm along the line of action).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReliefConfig {
    /// Pinion tip relief amount C_a1, µm.
    #[serde(default)]
    pub pinion_um: f64,
    /// Pinion tip relief length L_a1, mm, ending where the pinion's tip meets the gear.
    #[serde(default)]
    pub pinion_length_mm: f64,
    /// Gear tip relief amount C_a2, µm.
    #[serde(default)]
    pub gear_um: f64,
    /// Gear tip relief length L_a2, mm, ending where the gear's tip meets the pinion.
    #[serde(default)]
    pub gear_length_mm: f64,
    /// Shape of both reliefs.
    #[serde(default)]
    pub shape: ReliefShape,
}

impl ReliefConfig {
    /// As written, from a relief in SI.
    pub fn from_relief(r: &Relief) -> Self {
        Self {
            pinion_um: r.pinion.amount * 1e6,
            pinion_length_mm: r.pinion.length * 1e3,
            gear_um: r.gear.amount * 1e6,
            gear_length_mm: r.gear.length * 1e3,
            shape: r.shape,
        }
    }

    /// Checks every value (the lengths against the pair's path of contact, `path_mm`) and
    /// converts to SI.
    pub fn to_relief(&self, path_mm: f64) -> Result<Relief, ReliefConfigError> {
        let tip = |amount_key: &'static str,
                   amount: f64,
                   length_key: &'static str,
                   length: f64|
         -> Result<TipRelief, ReliefConfigError> {
            let amount = f::RELIEF_AMOUNT.keyed(amount_key).check(amount)?;
            // The path as an error message prints it (six figures) is accepted too, and taken
            // as the whole path.
            let shown: f64 = six_figures(path_mm).parse().unwrap_or(path_mm);
            let length = f::RELIEF_LENGTH
                .keyed(length_key)
                .check_within(length, 0.0, path_mm.max(shown))?
                .min(path_mm);
            if amount > 0.0 && length == 0.0 {
                return Err(ReliefConfigError::NoLength {
                    amount_key,
                    amount,
                    length_key,
                });
            }
            Ok(TipRelief {
                amount: amount * 1e-6,
                length: length * 1e-3,
            })
        };
        Ok(Relief {
            pinion: tip(
                "pinion_um",
                self.pinion_um,
                "pinion_length_mm",
                self.pinion_length_mm,
            )?,
            gear: tip(
                "gear_um",
                self.gear_um,
                "gear_length_mm",
                self.gear_length_mm,
            )?,
            shape: self.shape,
        })
    }
}

/// A pair's row of the paper's Tables 1 and 2 (stiffness in N/mm as printed), and which of the
/// paper's designs the pair is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTable2 {
    /// Which of the paper's designs this pair is (its Tables 3–5 rows are shown beside it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<PaperRole>,
    /// ε as printed in Table 1.
    pub contact_ratio: f64,
    /// Single pair max, N/mm.
    pub single_max_n_per_mm: f64,
    /// Single pair min, N/mm.
    pub single_min_n_per_mm: f64,
    /// Single pair mean, N/mm.
    pub single_mean_n_per_mm: f64,
    /// Total max, N/mm.
    pub total_max_n_per_mm: f64,
    /// Total min, N/mm.
    pub total_min_n_per_mm: f64,
    /// Total mean, N/mm.
    pub total_mean_n_per_mm: f64,
    /// ΔK, N/mm.
    pub delta_n_per_mm: f64,
    /// ΔK / mean.
    pub variation: f64,
}

fn default_clearance() -> f64 {
    0.25
}
fn default_e() -> f64 {
    206.0
}
fn default_nu() -> f64 {
    0.3
}

impl PaperTable2 {
    /// Checks every printed value.
    pub fn check(&self) -> Result<(), RangeError> {
        f::PAPER_CONTACT_RATIO.check(self.contact_ratio)?;
        for (key, v) in [
            ("single_max_n_per_mm", self.single_max_n_per_mm),
            ("single_min_n_per_mm", self.single_min_n_per_mm),
            ("single_mean_n_per_mm", self.single_mean_n_per_mm),
            ("total_max_n_per_mm", self.total_max_n_per_mm),
            ("total_min_n_per_mm", self.total_min_n_per_mm),
            ("total_mean_n_per_mm", self.total_mean_n_per_mm),
            ("delta_n_per_mm", self.delta_n_per_mm),
        ] {
            f::PAPER_STIFFNESS.keyed(key).check(v)?;
        }
        f::PAPER_VARIATION.check(self.variation)?;
        Ok(())
    }
}

impl PairConfig {
    /// Checks every field against the table and converts to SI (the geometry checks follow in
    /// [`crate::sim::geometry::GearPair::new`]).
    pub fn to_spec(&self) -> Result<GearPairSpec, RangeError> {
        f::TEETH.check_each(self.teeth.map(f64::from))?;
        if let Some(p) = &self.paper {
            p.check()?;
        }
        Ok(GearPairSpec {
            module: mm_to_m(f::MODULE.check(self.module_mm)?),
            teeth: self.teeth,
            pressure_angle: deg_to_rad(f::PRESSURE_ANGLE.check(self.pressure_angle_deg)?),
            addendum_coefficient: f::ADDENDUM.check(self.addendum_coefficient)?,
            tip_clearance_coefficient: f::CLEARANCE.check(self.tip_clearance_coefficient)?,
            profile_shift: f::PROFILE_SHIFT.check_each(self.profile_shift)?,
            face_width: mm_to_m(f::FACE_WIDTH.check(self.face_width_mm)?),
            // Its largest value is the full round that fits the rack's tip (of this α, ha*, c*).
            rack_tip_radius_coefficient: self
                .rack_tip_radius_coefficient
                .map(|r| {
                    let full = crate::sim::geometry::full_round_coefficient(
                        deg_to_rad(self.pressure_angle_deg),
                        self.addendum_coefficient,
                        self.tip_clearance_coefficient,
                    );
                    f::RACK_TIP_RADIUS.check_within(r, 0.0, full)
                })
                .transpose()?,
            bore_radius: f::BORE
                .check_each(self.bore_diameter_mm)?
                .map(|d| mm_to_m(d) / 2.0),
            youngs_modulus: gpa_to_pa(f::PAIR_YOUNGS_MODULUS.check(self.youngs_modulus_gpa)?),
            poisson_ratio: f::POISSON.check(self.poisson_ratio)?,
            center_distance: self
                .center_distance_mm
                .map(|a| f::CENTER_DISTANCE.check(a).map(mm_to_m))
                .transpose()?,
            backlash: self
                .backlash_um
                .map(|b| f::BACKLASH.check(b).map(|b| b * 1e-6))
                .transpose()?,
            helix_angle: deg_to_rad(f::HELIX_ANGLE.check(self.helix_angle_deg)?),
        })
    }
}

/// A shaft segment as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentConfig {
    /// Length, mm.
    pub length_mm: f64,
    /// Outer diameter, mm.
    pub outer_diameter_mm: f64,
    /// Inner diameter, mm (0: solid).
    #[serde(default)]
    pub inner_diameter_mm: f64,
    /// Timoshenko elements in the segment.
    pub elements: usize,
}

/// A bearing as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingConfig {
    /// Position along the shaft, mm.
    pub position_mm: f64,
    /// Radial stiffness k_xx = k_yy, N/m.
    pub radial_stiffness_n_per_m: f64,
    /// Radial damping, N·s/m.
    #[serde(default)]
    pub radial_damping_ns_per_m: f64,
    /// Axial stiffness, N/m (0 for a floating bearing).
    #[serde(default)]
    pub axial_stiffness_n_per_m: f64,
    /// Axial damping, N·s/m.
    #[serde(default)]
    pub axial_damping_ns_per_m: f64,
    /// Tilt stiffness about x and y, N·m/rad.
    #[serde(default)]
    pub tilt_stiffness_nm_per_rad: f64,
    /// Torsional stiffness about z, N·m/rad (0: the shaft turns freely).
    #[serde(default)]
    pub torsion_stiffness_nm_per_rad: f64,
}

/// A shaft as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftConfig {
    /// Segments from the motor end.
    pub segments: Vec<SegmentConfig>,
    /// Gear position, mm.
    pub gear_position_mm: f64,
    /// Motor (input) or load (output) inertia position, mm.
    pub inertia_position_mm: f64,
    /// Motor or load polar inertia, kg·m².
    pub inertia_kg_m2: f64,
    /// Bearings.
    pub bearings: Vec<BearingConfig>,
}

/// Housing kinds as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HousingKind {
    /// Pedestals on springs.
    #[default]
    Pedestals,
    /// Bearings to ground.
    Rigid,
}

/// Which shaft, as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShaftName {
    /// The input (pinion) shaft.
    Input,
    /// The output (gear) shaft.
    Output,
}

/// A measurement point as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementPointConfig {
    /// Name ("M1"), unique.
    pub name: String,
    /// The shaft.
    pub shaft: ShaftName,
    /// Position along the shaft, mm (a bearing's, for a point on a pedestal).
    pub position_mm: f64,
    /// On the pedestal under the bearing there (default) or on the shaft node there.
    #[serde(default)]
    pub on: PointOn,
}

/// The `[gearbox]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GearboxConfig {
    /// Young's modulus, GPa.
    pub youngs_modulus_gpa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
    /// Housing kind.
    pub housing: HousingKind,
    /// Pedestal mass, kg.
    pub pedestal_mass_kg: f64,
    /// Pedestal stiffness to ground (x, y, z), N/m.
    pub pedestal_stiffness_n_per_m: f64,
    /// Pedestal damping to ground, N·s/m.
    pub pedestal_damping_ns_per_m: f64,
    /// Input torque, N·m.
    pub input_torque_nm: f64,
    /// Mesh damping ratio.
    pub mesh_damping_ratio: f64,
    /// Rayleigh damping ratio of the shafts.
    pub rayleigh_damping_ratio: f64,
    /// Frequencies at which the Rayleigh ratio holds, Hz.
    #[serde(deserialize_with = "exactly_two")]
    pub rayleigh_frequencies_hz: [f64; 2],
    /// Contact law.
    pub contact: ContactLaw,
    /// Input (pinion) shaft.
    pub input_shaft: ShaftConfig,
    /// Output (gear) shaft.
    pub output_shaft: ShaftConfig,
    /// The measurement points; empty: the paper's M1–M4 on the bearings' pedestals.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub measurement_points: Vec<MeasurementPointConfig>,
}

fn reference_shaft(d_mm: f64, inertia_position_mm: f64, inertia: f64) -> ShaftConfig {
    let bearing = |position_mm: f64, axial: f64| BearingConfig {
        position_mm,
        radial_stiffness_n_per_m: 2.0e8,
        radial_damping_ns_per_m: 1.0e3,
        axial_stiffness_n_per_m: axial,
        axial_damping_ns_per_m: 0.0,
        tilt_stiffness_nm_per_rad: 0.0,
        torsion_stiffness_nm_per_rad: 0.0,
    };
    ShaftConfig {
        segments: vec![SegmentConfig {
            length_mm: 300.0,
            outer_diameter_mm: d_mm,
            inner_diameter_mm: 0.0,
            elements: 12,
        }],
        gear_position_mm: 150.0,
        inertia_position_mm,
        inertia_kg_m2: inertia,
        bearings: vec![bearing(50.0, 1.0e8), bearing(250.0, 0.0)],
    }
}

impl Default for GearboxConfig {
    fn default() -> Self {
        Self {
            youngs_modulus_gpa: 206.0,
            poisson_ratio: 0.3,
            density_kg_m3: 7850.0,
            housing: HousingKind::Pedestals,
            pedestal_mass_kg: 3.0,
            pedestal_stiffness_n_per_m: 1.0e9,
            pedestal_damping_ns_per_m: 2.0e3,
            input_torque_nm: 200.0,
            mesh_damping_ratio: 0.02,
            rayleigh_damping_ratio: 0.01,
            rayleigh_frequencies_hz: [500.0, 5000.0],
            contact: ContactLaw::Nonlinear,
            input_shaft: reference_shaft(40.0, 0.0, 0.01),
            output_shaft: reference_shaft(50.0, 300.0, 0.1),
            measurement_points: Vec::new(),
        }
    }
}

impl ShaftConfig {
    fn to_spec(&self, section: &str) -> Result<ShaftSpec, FieldError> {
        let mut length = 0.0;
        let mut segments = Vec::with_capacity(self.segments.len());
        for (i, g) in self.segments.iter().enumerate() {
            let err = || at(format!("[{section}] segments[{i}]"));
            let outer = f::OUTER_DIAMETER
                .check(g.outer_diameter_mm)
                .map_err(err())?;
            segments.push(SegmentSpec {
                length: mm_to_m(f::SEGMENT_LENGTH.check(g.length_mm).map_err(err())?),
                outer_diameter: mm_to_m(outer),
                inner_diameter: mm_to_m(
                    f::INNER_DIAMETER
                        .check_within(g.inner_diameter_mm, 0.0, 0.99 * outer)
                        .map_err(err())?,
                ),
                elements: f::ELEMENTS.check(g.elements as f64).map_err(err())? as usize,
            });
            length += g.length_mm;
        }
        let on_shaft = |field: Field, v: f64| field.check_within(v, 0.0, length);
        let top = || at(format!("[{section}]"));
        let mut bearings = Vec::with_capacity(self.bearings.len());
        for (i, b) in self.bearings.iter().enumerate() {
            let err = || at(format!("[{section}] bearings[{i}]"));
            let radial = f::RADIAL_STIFFNESS
                .check(b.radial_stiffness_n_per_m)
                .map_err(err())?;
            let radial_c = f::RADIAL_DAMPING
                .check(b.radial_damping_ns_per_m)
                .map_err(err())?;
            let tilt = f::TILT_STIFFNESS
                .check(b.tilt_stiffness_nm_per_rad)
                .map_err(err())?;
            bearings.push(BearingSpec {
                position: mm_to_m(on_shaft(f::BEARING_POSITION, b.position_mm).map_err(err())?),
                stiffness: [
                    radial,
                    radial,
                    f::AXIAL_STIFFNESS
                        .check(b.axial_stiffness_n_per_m)
                        .map_err(err())?,
                    tilt,
                    tilt,
                    f::TORSION_STIFFNESS
                        .check(b.torsion_stiffness_nm_per_rad)
                        .map_err(err())?,
                ],
                damping: [
                    radial_c,
                    radial_c,
                    f::AXIAL_DAMPING
                        .check(b.axial_damping_ns_per_m)
                        .map_err(err())?,
                    0.0,
                    0.0,
                    0.0,
                ],
            });
        }
        Ok(ShaftSpec {
            segments,
            gear_position: mm_to_m(
                on_shaft(f::GEAR_POSITION, self.gear_position_mm).map_err(top())?,
            ),
            bearings,
            inertia_position: mm_to_m(
                on_shaft(f::INERTIA_POSITION, self.inertia_position_mm).map_err(top())?,
            ),
            inertia: f::INERTIA.check(self.inertia_kg_m2).map_err(top())?,
        })
    }
}

impl GearboxConfig {
    /// Checks every field against the table and converts to SI (the structure, parts on
    /// nodes and measurement points on bearings, is checked by
    /// [`crate::sim::gearbox::check_structure`]).
    pub fn to_spec(&self) -> Result<GearboxSpec, FieldError> {
        let top = || at("[gearbox]");
        let shafts = [
            self.input_shaft.to_spec("gearbox.input_shaft")?,
            self.output_shaft.to_spec("gearbox.output_shaft")?,
        ];
        // The two frequencies in order: the second above the first.
        let [f1, f2] = self.rayleigh_frequencies_hz;
        let indexed = |i: usize| {
            move |e: RangeError| FieldError {
                section: "[gearbox]".into(),
                source: RangeError {
                    index: Some(i),
                    ..e
                },
            }
        };
        let f1 = f::RAYLEIGH_FREQUENCY.check(f1).map_err(indexed(0))?;
        f::RAYLEIGH_FREQUENCY
            .check_within(f2, f1 * 1.0001, f64::INFINITY)
            .map_err(indexed(1))?;
        let measurement_points = if self.measurement_points.is_empty() {
            MeasurementPointSpec::paper_points(&shafts)
        } else {
            self.measurement_points
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let s = match p.shaft {
                        ShaftName::Input => 0,
                        ShaftName::Output => 1,
                    };
                    let length: f64 = shafts[s].length();
                    Ok(MeasurementPointSpec {
                        name: p.name.clone(),
                        shaft: s,
                        position: mm_to_m(
                            f::BEARING_POSITION
                                .keyed("position_mm")
                                .check_within(p.position_mm, 0.0, crate::units::m_to_mm(length))
                                .map_err(at(format!("[gearbox] measurement_points[{i}]")))?,
                        ),
                        on: p.on,
                    })
                })
                .collect::<Result<_, FieldError>>()?
        };
        Ok(GearboxSpec {
            youngs_modulus: gpa_to_pa(
                f::YOUNGS_MODULUS
                    .check(self.youngs_modulus_gpa)
                    .map_err(top())?,
            ),
            poisson_ratio: f::POISSON.check(self.poisson_ratio).map_err(top())?,
            density: f::DENSITY.check(self.density_kg_m3).map_err(top())?,
            shafts,
            housing: match self.housing {
                HousingKind::Pedestals => Housing::Pedestals {
                    mass: f::PEDESTAL_MASS
                        .check(self.pedestal_mass_kg)
                        .map_err(top())?,
                    stiffness: f::PEDESTAL_STIFFNESS
                        .check(self.pedestal_stiffness_n_per_m)
                        .map_err(top())?,
                    damping: f::PEDESTAL_DAMPING
                        .check(self.pedestal_damping_ns_per_m)
                        .map_err(top())?,
                },
                HousingKind::Rigid => Housing::Rigid,
            },
            input_torque: f::TORQUE.check(self.input_torque_nm).map_err(top())?,
            mesh_damping_ratio: f::MESH_DAMPING
                .check(self.mesh_damping_ratio)
                .map_err(top())?,
            rayleigh_damping_ratio: f::RAYLEIGH_RATIO
                .check(self.rayleigh_damping_ratio)
                .map_err(top())?,
            rayleigh_frequencies_hz: self.rayleigh_frequencies_hz,
            contact: self.contact,
            measurement_points,
        })
    }
}

/// The `[simulation]` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {
    /// Smallest number of steps per mesh period.
    pub steps_per_mesh_period: usize,
    /// Steps per period of the highest mesh-coupled mode.
    pub steps_per_mode_period: usize,
    /// Newmark γ.
    pub newmark_gamma: f64,
    /// Newmark β.
    pub newmark_beta: f64,
    /// Relative tolerance of the steady state.
    pub steady_state_tolerance: f64,
    /// Smallest recorded window, mesh periods.
    pub min_window_periods: usize,
    /// Time allowed beyond the settling time, s.
    pub extra_time_s: f64,
    /// How the steady state is found: `periodic` (shooting on the reduced model, with Floquet
    /// stability; the default) or `newmark` (time integration of the full model).
    pub method: SteadyMethod,
    /// The steady state is measured on a grid this many times finer than the Floquet grid.
    pub refinement: usize,
    /// Modal cut-off of the reduced model: every mode up to this multiple of the highest
    /// mesh-coupled natural frequency …
    pub modal_cutoff_mode_factor: f64,
    /// … and up to this multiple of the mesh frequency at the speed.
    pub modal_cutoff_mesh_factor: f64,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        let d = RunSettings::default();
        Self {
            steps_per_mesh_period: d.steps_per_period,
            steps_per_mode_period: d.steps_per_mode_period,
            newmark_gamma: d.newmark.gamma,
            newmark_beta: d.newmark.beta,
            steady_state_tolerance: d.tolerance,
            min_window_periods: d.min_window_periods,
            extra_time_s: d.extra_time,
            method: d.method,
            refinement: d.refinement,
            modal_cutoff_mode_factor: d.cutoff_mode_factor,
            modal_cutoff_mesh_factor: d.cutoff_mesh_factor,
        }
    }
}

impl SimulationConfig {
    /// Checks every field against the table and gives the run settings.
    pub fn to_settings(&self) -> Result<RunSettings, FieldError> {
        let e = || at("[simulation]");
        let count = |field: Field, v: usize| field.check(v as f64).map(|_| v);
        Ok(RunSettings {
            steps_per_period: count(f::STEPS_PER_PERIOD, self.steps_per_mesh_period).map_err(e())?,
            steps_per_mode_period: count(f::STEPS_PER_MODE, self.steps_per_mode_period)
                .map_err(e())?,
            newmark: NewmarkParams {
                gamma: f::NEWMARK_GAMMA.check(self.newmark_gamma).map_err(e())?,
                beta: f::NEWMARK_BETA.check(self.newmark_beta).map_err(e())?,
            },
            min_window_periods: count(f::WINDOW, self.min_window_periods).map_err(e())?,
            tolerance: f::TOLERANCE
                .check(self.steady_state_tolerance)
                .map_err(e())?,
            extra_time: f::EXTRA_TIME.check(self.extra_time_s).map_err(e())?,
            method: self.method,
            refinement: count(f::REFINEMENT, self.refinement).map_err(e())?,
            cutoff_mode_factor: f::CUTOFF_MODE
                .check(self.modal_cutoff_mode_factor)
                .map_err(e())?,
            cutoff_mesh_factor: f::CUTOFF_MESH
                .check(self.modal_cutoff_mesh_factor)
                .map_err(e())?,
            ..RunSettings::default()
        })
    }
}

/// The `[sweep]` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SweepConfig {
    /// Lowest pinion speed, rpm.
    pub speed_min_rpm: f64,
    /// Highest pinion speed, rpm.
    pub speed_max_rpm: f64,
    /// Step, rpm.
    pub speed_step_rpm: f64,
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            speed_min_rpm: 1000.0,
            speed_max_rpm: 15000.0,
            speed_step_rpm: 100.0,
        }
    }
}

impl SweepConfig {
    /// Checks the range and step.
    pub fn check(&self) -> Result<(), FieldError> {
        let e = || at("[sweep]");
        let min = f::SPEED
            .keyed("speed_min_rpm")
            .check(self.speed_min_rpm)
            .map_err(e())?;
        f::SPEED
            .keyed("speed_max_rpm")
            .check_within(self.speed_max_rpm, min, f64::INFINITY)
            .map_err(e())?;
        f::SPEED_STEP.check(self.speed_step_rpm).map_err(e())?;
        Ok(())
    }
}

/// The study file's field, array index and unit factor (SI → file) for an input of
/// [`GearPairSpec`] named as the geometry names it, e.g. `bore_radius[1]`.
pub fn file_field(si_field: &str) -> Option<(Field, Option<usize>, f64)> {
    let (base, index) = match si_field.split_once('[') {
        Some((b, rest)) => (b, rest.trim_end_matches(']').parse::<usize>().ok()),
        None => (si_field, None),
    };
    let deg = crate::units::rad_to_deg(1.0);
    let (field, scale) = match base {
        "module" => (f::MODULE, 1e3),
        "teeth" => (f::TEETH, 1.0),
        "pressure_angle" => (f::PRESSURE_ANGLE, deg),
        "addendum_coefficient" => (f::ADDENDUM, 1.0),
        "tip_clearance_coefficient" => (f::CLEARANCE, 1.0),
        "profile_shift" => (f::PROFILE_SHIFT, 1.0),
        "face_width" => (f::FACE_WIDTH, 1e3),
        "rack_tip_radius_coefficient" => (f::RACK_TIP_RADIUS, 1.0),
        "bore_radius" => (f::BORE, 2e3),
        "youngs_modulus" => (f::PAIR_YOUNGS_MODULUS, 1e-9),
        "poisson_ratio" => (f::POISSON, 1.0),
        "center_distance" => (f::CENTER_DISTANCE, 1e3),
        "backlash" => (f::BACKLASH, 1e6),
        "helix_angle" => (f::HELIX_ANGLE, deg),
        _ => return None,
    };
    Some((field, index, scale))
}
