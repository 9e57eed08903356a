//! Design maps: a grid of designs over two fields of a pair (pressure angle and addendum
//! coefficient, profile shifts, tip relief, torque…), every other value from a base design of
//! the study, and per cell what limits it and how it behaves (docs/maps.md).
//!
//! A cell is a design like any other: its pair as written ([`PairConfig`]) with the two fields
//! set, checked against the field table, its geometry assessed with every check
//! ([`GearPair::assess`]), then its mesh stiffness, loaded STE and (unless the map is static)
//! its speed sweep. A cell that fails any of these is a row with its reason, never an abort.
//!
//! Cells are numbered row by row, `index = iy · nx + ix`, and each is computed from the study
//! and its own values only: a map computed in shards (`index % N == K − 1`) is the same as one
//! computed whole, cell for cell.

use rayon::prelude::*;

use super::fields::{self as f, Field};
use super::{Design, GearboxConfig, PairConfig, ReliefConfig, Study};
use crate::sim::gearbox::{sweep_parts, RunSettings, SteadyState, SweepParts};
use crate::sim::geometry::{GearPair, GeometryError, GeometryWarning, Member};
use crate::sim::iso6336::iso6336;
use crate::sim::ste::LoadedContact;
use crate::sim::tvms::Tvms;

/// The ±band of the ISO 6336 cross-check beyond which a cell carries the `iso_band` warning
/// (the PEM mean mesh stiffness against c_γα·b; the `tvms` report's sanity band).
pub const ISO_BAND: f64 = 0.25;

/// The default smallest tip thickness of a feasible cell, × the module (the usual limit
/// against a brittle, through-hardened tip; the geometry's thin-tip warning uses it too).
pub const DEFAULT_MIN_TIP: f64 = 0.25;

/// Which of the two gears (or both) a relief variable sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gears {
    /// The pinion's tip.
    Pinion,
    /// The gear's tip.
    Gear,
    /// Both, the same value.
    Both,
}

/// A design variable a map's axis may vary: a field of a `[[pair]]` (or its `[pair.relief]`),
/// or the gearbox's input torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variable {
    /// `module_mm`.
    Module,
    /// `pressure_angle_deg`.
    PressureAngle,
    /// `addendum_coefficient`.
    Addendum,
    /// `tip_clearance_coefficient`.
    Clearance,
    /// `profile_shift[0]` (pinion) or `profile_shift[1]` (gear).
    ProfileShift(usize),
    /// `face_width_mm`.
    FaceWidth,
    /// `rack_tip_radius_coefficient`.
    RackTipRadius,
    /// `teeth[0]` or `teeth[1]` (rounded to whole teeth).
    Teeth(usize),
    /// `backlash_um`.
    Backlash,
    /// `relief.pinion_um`, `relief.gear_um`, or `relief_um` for both.
    ReliefAmount(Gears),
    /// `relief.pinion_length_mm`, `relief.gear_length_mm`, or `relief_length_mm` for both.
    ReliefLength(Gears),
    /// `input_torque_nm` (of `[gearbox]`).
    Torque,
}

/// The names a map axis accepts, as written in a study file.
pub const VARIABLE_NAMES: &[&str] = &[
    "module_mm",
    "pressure_angle_deg",
    "addendum_coefficient",
    "tip_clearance_coefficient",
    "profile_shift[0]",
    "profile_shift[1]",
    "face_width_mm",
    "rack_tip_radius_coefficient",
    "teeth[0]",
    "teeth[1]",
    "backlash_um",
    "relief_um",
    "relief.pinion_um",
    "relief.gear_um",
    "relief_length_mm",
    "relief.pinion_length_mm",
    "relief.gear_length_mm",
    "input_torque_nm",
];

impl Variable {
    /// The variable called `name` (a study file's key; `profile_shift[0]` for the pinion).
    pub fn parse(name: &str) -> Option<Self> {
        use Variable as V;
        Some(match name.trim() {
            "module_mm" => V::Module,
            "pressure_angle_deg" => V::PressureAngle,
            "addendum_coefficient" => V::Addendum,
            "tip_clearance_coefficient" => V::Clearance,
            "profile_shift[0]" => V::ProfileShift(0),
            "profile_shift[1]" => V::ProfileShift(1),
            "face_width_mm" => V::FaceWidth,
            "rack_tip_radius_coefficient" => V::RackTipRadius,
            "teeth[0]" => V::Teeth(0),
            "teeth[1]" => V::Teeth(1),
            "backlash_um" => V::Backlash,
            "relief_um" => V::ReliefAmount(Gears::Both),
            "relief.pinion_um" => V::ReliefAmount(Gears::Pinion),
            "relief.gear_um" => V::ReliefAmount(Gears::Gear),
            "relief_length_mm" => V::ReliefLength(Gears::Both),
            "relief.pinion_length_mm" => V::ReliefLength(Gears::Pinion),
            "relief.gear_length_mm" => V::ReliefLength(Gears::Gear),
            "input_torque_nm" => V::Torque,
            _ => return None,
        })
    }

    /// True when `other` sets some of what this one sets (the same field, or one gear's relief
    /// and the relief of both).
    pub fn overlaps(self, other: Variable) -> bool {
        use Variable as V;
        match (self, other) {
            (V::ReliefAmount(a), V::ReliefAmount(b)) | (V::ReliefLength(a), V::ReliefLength(b)) => {
                a == b || a == Gears::Both || b == Gears::Both
            }
            _ => self == other,
        }
    }

    /// Its name as written in a study file (and in the map's CSV header).
    pub fn name(self) -> &'static str {
        use Variable as V;
        match self {
            V::Module => "module_mm",
            V::PressureAngle => "pressure_angle_deg",
            V::Addendum => "addendum_coefficient",
            V::Clearance => "tip_clearance_coefficient",
            V::ProfileShift(0) => "profile_shift[0]",
            V::ProfileShift(_) => "profile_shift[1]",
            V::FaceWidth => "face_width_mm",
            V::RackTipRadius => "rack_tip_radius_coefficient",
            V::Teeth(0) => "teeth[0]",
            V::Teeth(_) => "teeth[1]",
            V::Backlash => "backlash_um",
            V::ReliefAmount(Gears::Both) => "relief_um",
            V::ReliefAmount(Gears::Pinion) => "relief.pinion_um",
            V::ReliefAmount(Gears::Gear) => "relief.gear_um",
            V::ReliefLength(Gears::Both) => "relief_length_mm",
            V::ReliefLength(Gears::Pinion) => "relief.pinion_length_mm",
            V::ReliefLength(Gears::Gear) => "relief.gear_length_mm",
            V::Torque => "input_torque_nm",
        }
    }

    /// Its entry in the field table (meaning, unit, range).
    pub fn field(self) -> Field {
        use Variable as V;
        match self {
            V::Module => f::MODULE,
            V::PressureAngle => f::PRESSURE_ANGLE,
            V::Addendum => f::ADDENDUM,
            V::Clearance => f::CLEARANCE,
            V::ProfileShift(_) => f::PROFILE_SHIFT,
            V::FaceWidth => f::FACE_WIDTH,
            V::RackTipRadius => f::RACK_TIP_RADIUS,
            V::Teeth(_) => f::TEETH,
            V::Backlash => f::BACKLASH,
            V::ReliefAmount(_) => f::RELIEF_AMOUNT,
            V::ReliefLength(_) => f::RELIEF_LENGTH,
            V::Torque => f::TORQUE,
        }
    }

    /// Its label on a plot axis: "pressure angle α (°)".
    pub fn label(self) -> String {
        let field = self.field();
        let what = match self {
            Variable::ProfileShift(0) => "pinion profile shift x₁".to_string(),
            Variable::ProfileShift(_) => "gear profile shift x₂".to_string(),
            Variable::Teeth(0) => "pinion teeth z₁".to_string(),
            Variable::Teeth(_) => "gear teeth z₂".to_string(),
            Variable::PressureAngle => "pressure angle α".to_string(),
            Variable::Addendum => "addendum coefficient ha*".to_string(),
            Variable::ReliefAmount(g) | Variable::ReliefLength(g) => {
                let whose = match g {
                    Gears::Pinion => "pinion ",
                    Gears::Gear => "gear ",
                    Gears::Both => "",
                };
                format!("{whose}{}", field.what)
            }
            _ => field.what.to_string(),
        };
        if field.unit.is_empty() {
            format!("{what} (–)")
        } else {
            format!("{what} ({})", field.unit)
        }
    }

    /// Its value in a pair and gearbox as written (a relief variable for both gears: the
    /// pinion's).
    pub fn get(self, pair: &PairConfig, gearbox: &GearboxConfig) -> f64 {
        use Variable as V;
        let relief = pair.relief.unwrap_or_default();
        match self {
            V::Module => pair.module_mm,
            V::PressureAngle => pair.pressure_angle_deg,
            V::Addendum => pair.addendum_coefficient,
            V::Clearance => pair.tip_clearance_coefficient,
            V::ProfileShift(i) => pair.profile_shift[i],
            V::FaceWidth => pair.face_width_mm,
            V::RackTipRadius => pair.rack_tip_radius_coefficient.unwrap_or(f64::NAN),
            V::Teeth(i) => f64::from(pair.teeth[i]),
            V::Backlash => pair.backlash_um.unwrap_or(f64::NAN),
            V::ReliefAmount(Gears::Gear) => relief.gear_um,
            V::ReliefAmount(_) => relief.pinion_um,
            V::ReliefLength(Gears::Gear) => relief.gear_length_mm,
            V::ReliefLength(_) => relief.pinion_length_mm,
            V::Torque => gearbox.input_torque_nm,
        }
    }

    /// Sets its value `v` in a pair and gearbox as written (teeth rounded to whole teeth).
    pub fn set(self, pair: &mut PairConfig, gearbox: &mut GearboxConfig, v: f64) {
        use Variable as V;
        fn relief(pair: &mut PairConfig) -> &mut ReliefConfig {
            pair.relief.get_or_insert_with(ReliefConfig::default)
        }
        match self {
            V::Module => pair.module_mm = v,
            V::PressureAngle => pair.pressure_angle_deg = v,
            V::Addendum => pair.addendum_coefficient = v,
            V::Clearance => pair.tip_clearance_coefficient = v,
            V::ProfileShift(i) => pair.profile_shift[i] = v,
            V::FaceWidth => pair.face_width_mm = v,
            V::RackTipRadius => pair.rack_tip_radius_coefficient = Some(v),
            // The axis' values were checked against [5, 1000]: the cast keeps them.
            V::Teeth(i) => pair.teeth[i] = v.round() as u32,
            V::Backlash => {
                pair.backlash_um = Some(v);
                // A given backlash replaces the one a centre distance would fix.
                pair.center_distance_mm = None;
            }
            V::ReliefAmount(g) => {
                let r = relief(pair);
                if g != Gears::Gear {
                    r.pinion_um = v;
                }
                if g != Gears::Pinion {
                    r.gear_um = v;
                }
            }
            V::ReliefLength(g) => {
                let r = relief(pair);
                if g != Gears::Gear {
                    r.pinion_length_mm = v;
                }
                if g != Gears::Pinion {
                    r.gear_length_mm = v;
                }
            }
            V::Torque => gearbox.input_torque_nm = v,
        }
    }
}

/// The largest number of values along one axis.
pub const MAX_AXIS_COUNT: usize = 1000;

/// One axis of a map: a variable from `from` to `to` in `count` equal steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// What it varies.
    pub variable: Variable,
    /// First value (file units).
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (1: only `from`).
    pub count: usize,
}

/// Why an axis was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AxisError {
    /// Not `FIELD=FROM:TO:COUNT`.
    #[error(
        "{option} = \"{text}\": expected FIELD=FROM:TO:COUNT, e.g. pressure_angle_deg=16:28:25"
    )]
    Syntax {
        /// The option.
        option: &'static str,
        /// What was given.
        text: String,
    },
    /// A field a map cannot vary.
    #[error("{option}: \"{name}\" is not a field a map can vary; the fields are: {}", VARIABLE_NAMES.join(", "))]
    Unknown {
        /// The option.
        option: &'static str,
        /// The name given.
        name: String,
    },
    /// An end outside the field's range.
    #[error("{option}: {source}")]
    Range {
        /// The option.
        option: &'static str,
        /// The value and range.
        source: super::RangeError,
    },
    /// Values that are not equal steps (whole teeth), or one value asked for several times.
    #[error("{option}: {why}")]
    Steps {
        /// The option.
        option: &'static str,
        /// What is wrong.
        why: String,
    },
    /// A count outside 1 … [`MAX_AXIS_COUNT`].
    #[error("{option}: the count {count} must be a whole number from 1 to {MAX_AXIS_COUNT}")]
    Count {
        /// The option.
        option: &'static str,
        /// What was given.
        count: String,
    },
}

impl Axis {
    /// Parses `FIELD=FROM:TO:COUNT` given to `option` (`--x`), checking both ends against the
    /// field's range.
    pub fn parse(option: &'static str, text: &str) -> Result<Self, AxisError> {
        let syntax = || AxisError::Syntax {
            option,
            text: text.to_string(),
        };
        let (name, range) = text.split_once('=').ok_or_else(syntax)?;
        let variable = Variable::parse(name).ok_or_else(|| AxisError::Unknown {
            option,
            name: name.trim().to_string(),
        })?;
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let [from, to, count] = parts[..] else {
            return Err(syntax());
        };
        let number = |s: &str| s.parse::<f64>().map_err(|_| syntax());
        let field = variable.field().keyed(variable.name());
        let check = |v: f64| {
            field
                .check(v)
                .map_err(|source| AxisError::Range { option, source })
        };
        let (from, to) = (check(number(from)?)?, check(number(to)?)?);
        let bad_count = || AxisError::Count {
            option,
            count: count.to_string(),
        };
        let count: usize = count.parse().map_err(|_| bad_count())?;
        if !(1..=MAX_AXIS_COUNT).contains(&count) {
            return Err(bad_count());
        }
        if count > 1 && from == to {
            return Err(AxisError::Steps {
                option,
                why: format!("FROM = TO = {from} gives one value: COUNT must be 1"),
            });
        }
        if let Variable::Teeth(_) = variable {
            let step = (to - from) / (count.max(2) - 1) as f64;
            if from.fract() != 0.0 || to.fract() != 0.0 || (count > 1 && step.fract() != 0.0) {
                return Err(AxisError::Steps {
                    option,
                    why: format!(
                        "teeth from {from} to {to} in {count} values are not whole, equal steps"
                    ),
                });
            }
        }
        Ok(Self {
            variable,
            from,
            to,
            count,
        })
    }

    /// The values, in order (teeth rounded).
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }

    /// Value `i`.
    pub fn value(&self, i: usize) -> f64 {
        let v = if self.count == 1 {
            self.from
        } else {
            self.from + (self.to - self.from) * i as f64 / (self.count - 1) as f64
        };
        match self.variable {
            Variable::Teeth(_) => v.round(),
            // To twelve significant figures: 1.18, not the 1.1800000000000002 of the sum.
            _ => format!("{v:.11e}").parse().unwrap_or(v),
        }
    }

    /// As given on the command line: `pressure_angle_deg=16:28:25`.
    pub fn text(&self) -> String {
        format!(
            "{}={}:{}:{}",
            self.variable.name(),
            self.from,
            self.to,
            self.count
        )
    }
}

/// What a map computes: its axes, the base design, the speeds of its dynamics (none: a static
/// map of geometry and stiffness only) and the smallest tip thickness of a feasible cell.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSpec {
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The study's pair every other value comes from.
    pub base: String,
    /// Pinion speeds of the dynamics, rpm; empty for a static map.
    pub speeds: Vec<f64>,
    /// Smallest tip thickness s_a of a feasible cell, × the module.
    pub min_tip: f64,
}

impl MapSpec {
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.x.count * self.y.count
    }

    /// The axis indices of cell `index`.
    pub fn position(&self, index: usize) -> (usize, usize) {
        (index % self.x.count, index / self.x.count)
    }

    /// True without dynamics.
    pub fn is_static(&self) -> bool {
        self.speeds.is_empty()
    }
}

/// What became of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellStatus {
    /// Every metric computed.
    Ok,
    /// A geometry check fails (its contact ratio and tip thicknesses are still given).
    Infeasible,
    /// A value outside its field's range, or a geometry that cannot be derived.
    Invalid,
    /// The mesh stiffness, the loaded contact or the dynamics could not be computed.
    Failed,
}

impl CellStatus {
    /// True when the geometry checks pass (a cell whose solver failed is still a feasible
    /// design).
    pub fn is_feasible(self) -> bool {
        matches!(self, CellStatus::Ok | CellStatus::Failed)
    }

    /// As in the CSV.
    pub fn key(self) -> &'static str {
        match self {
            CellStatus::Ok => "ok",
            CellStatus::Infeasible => "infeasible",
            CellStatus::Invalid => "invalid",
            CellStatus::Failed => "failed",
        }
    }

    /// From the CSV.
    pub fn from_key(key: &str) -> Option<Self> {
        [Self::Ok, Self::Infeasible, Self::Invalid, Self::Failed]
            .into_iter()
            .find(|s| s.key() == key)
    }
}

/// The dynamics of a cell over the map's speeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellDynamics {
    /// Largest DMF RMS over the speeds, N.
    pub dmf_rms_max: f64,
    /// Mean DMF RMS over the speeds, N.
    pub dmf_rms_mean: f64,
    /// Where the largest is, rpm.
    pub worst_speed_rpm: f64,
    /// Share of the speeds with an unstable orbit (largest Floquet multiplier above 1).
    pub unstable_share: f64,
    /// Share of the speeds at which the teeth separate.
    pub separating_share: f64,
    /// Largest RMS housing acceleration over the measurement points and speeds, m/s².
    pub accel_rms_max: f64,
    /// Speeds whose steady state could not be computed (left out of the statistics).
    pub failed_speeds: usize,
}

/// One cell of a map: its values, status, the checks that fail and its metrics (NaN where
/// not computed).
#[derive(Debug, Clone, PartialEq)]
pub struct CellResult {
    /// Cell number, `iy · nx + ix`.
    pub index: usize,
    /// Value of the x variable (file units).
    pub x: f64,
    /// Value of the y variable.
    pub y: f64,
    /// Status.
    pub status: CellStatus,
    /// Why it is not `Ok`: the checks that fail or the error, in words; empty when ok.
    pub reason: String,
    /// Short names of the failing checks (`pointed_tip`, `thin_tip`, `undercut`,
    /// `interference`, `root_clearance`, `contact_ratio`, …).
    pub checks: Vec<&'static str>,
    /// Short names of the model's validity warnings (`sainsot_range`, `iso_band`).
    pub warnings: Vec<&'static str>,
    /// Transverse contact ratio ε.
    pub contact_ratio: f64,
    /// Tip thickness s_a of pinion and gear, mm.
    pub tip_thickness_mm: [f64; 2],
    /// Tip thickness over the module, pinion and gear.
    pub tip_per_module: [f64; 2],
    /// Mean mesh stiffness, N/m.
    pub mean_stiffness: f64,
    /// Stiffness variation ΔK / k̄.
    pub stiffness_variation: f64,
    /// Loaded STE peak-to-peak at the study's torque, m.
    pub ste_pp: f64,
    /// The dynamics; `None` for a static map or a cell that did not get that far.
    pub dynamics: Option<CellDynamics>,
}

impl CellResult {
    fn empty(index: usize, x: f64, y: f64) -> Self {
        Self {
            index,
            x,
            y,
            status: CellStatus::Ok,
            reason: String::new(),
            checks: Vec::new(),
            warnings: Vec::new(),
            contact_ratio: f64::NAN,
            tip_thickness_mm: [f64::NAN; 2],
            tip_per_module: [f64::NAN; 2],
            mean_stiffness: f64::NAN,
            stiffness_variation: f64::NAN,
            ste_pp: f64::NAN,
            dynamics: None,
        }
    }

    fn fail(mut self, status: CellStatus, reason: impl std::fmt::Display) -> Self {
        self.status = status;
        self.reason = reason.to_string();
        self
    }
}

/// The short name of a failing geometry check.
pub fn check_name(e: &GeometryError) -> &'static str {
    match e {
        GeometryError::OutOfRange { field, .. } if field.starts_with("bore") => "bore",
        GeometryError::OutOfRange { field, .. } if *field == "backlash" => "backlash",
        GeometryError::OutOfRange { .. } => "range",
        GeometryError::PointedTip { .. } => "pointed_tip",
        GeometryError::Undercut { .. } => "undercut",
        GeometryError::Interference { .. } | GeometryError::BeyondTangentPoint { .. } => {
            "interference"
        }
        GeometryError::NoTipClearance { .. } => "root_clearance",
        GeometryError::NoMesh { .. } | GeometryError::CenterDistanceTooSmall { .. } => "no_mesh",
        GeometryError::ContactRatioBelowOne { .. } => "contact_ratio",
        GeometryError::NegativeBacklash { .. } | GeometryError::BacklashTwice { .. } => "backlash",
    }
}

/// Why a map could not start (a cell's trouble is the cell's, never the map's).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// The base design is not in the study.
    #[error(transparent)]
    Unknown(#[from] super::UnknownDesign),
    /// Both axes vary the same thing.
    #[error("--x and --y both vary {0}: a map needs two different fields")]
    SameVariable(&'static str),
    /// An axis with no values or too many.
    #[error("an axis has {0} values: from 1 to {MAX_AXIS_COUNT}")]
    Count(usize),
    /// A smallest tip thickness outside its range.
    #[error("--min-tip = {0} must be a finite number from 0 to 2 (× the module)")]
    MinTip(f64),
}

/// A map ready to compute: the study, the spec and the base design.
#[derive(Debug, Clone)]
pub struct Map<'a> {
    study: &'a Study,
    spec: MapSpec,
    base: &'a Design,
}

impl<'a> Map<'a> {
    /// Checks `spec` against `study`.
    pub fn new(study: &'a Study, spec: MapSpec) -> Result<Self, MapError> {
        if spec.x.variable.overlaps(spec.y.variable) {
            return Err(MapError::SameVariable(spec.x.variable.name()));
        }
        for a in [&spec.x, &spec.y] {
            if !(1..=MAX_AXIS_COUNT).contains(&a.count) {
                return Err(MapError::Count(a.count));
            }
        }
        if !(spec.min_tip.is_finite() && (0.0..=2.0).contains(&spec.min_tip)) {
            return Err(MapError::MinTip(spec.min_tip));
        }
        let base = study
            .design(&spec.base)
            .ok_or_else(|| super::UnknownDesign {
                name: spec.base.clone(),
                known: study.designs.iter().map(|d| d.name.clone()).collect(),
            })?;
        Ok(Self { study, spec, base })
    }

    /// The spec.
    pub fn spec(&self) -> &MapSpec {
        &self.spec
    }

    /// The base design.
    pub fn base(&self) -> &Design {
        self.base
    }

    /// The pair and gearbox as written of cell `index`.
    pub fn cell_config(&self, index: usize) -> (PairConfig, GearboxConfig) {
        let (ix, iy) = self.spec.position(index);
        let mut pair = self.base.config.clone();
        pair.name = format!("{} cell {index}", self.base.name);
        // The base's relief as the study holds it (a command-line override included).
        pair.relief =
            (!self.base.relief.is_none()).then(|| ReliefConfig::from_relief(&self.base.relief));
        let mut gearbox = self.study.gearbox_config.clone();
        self.spec
            .x
            .variable
            .set(&mut pair, &mut gearbox, self.spec.x.value(ix));
        self.spec
            .y
            .variable
            .set(&mut pair, &mut gearbox, self.spec.y.value(iy));
        (pair, gearbox)
    }

    /// Computes cell `index` (never fails: a cell that cannot be computed says why).
    pub fn cell(&self, index: usize) -> CellResult {
        let (ix, iy) = self.spec.position(index);
        let mut r = CellResult::empty(index, self.spec.x.value(ix), self.spec.y.value(iy));
        let (config, gearbox_config) = self.cell_config(index);
        let spec = match config.to_spec() {
            Ok(s) => s,
            Err(e) => return r.fail(CellStatus::Invalid, e),
        };
        let assessed = match GearPair::assess(spec) {
            Ok(a) => a,
            Err(e) => return r.fail(CellStatus::Invalid, e),
        };
        let pair = &assessed.pair;
        r.contact_ratio = pair.contact_ratio;
        let module = pair.spec.module;
        for i in 0..2 {
            r.tip_thickness_mm[i] = pair.gears[i].tip_thickness * 1e3;
            r.tip_per_module[i] = pair.gears[i].tip_thickness / module;
        }
        let mut reasons: Vec<String> = Vec::new();
        for e in &assessed.failed {
            let name = check_name(e);
            if !r.checks.contains(&name) {
                r.checks.push(name);
            }
            reasons.push(e.to_string());
        }
        let pointed = assessed
            .failed
            .iter()
            .any(|e| matches!(e, GeometryError::PointedTip { .. }));
        for (i, member) in Member::BOTH.into_iter().enumerate() {
            let s_a = pair.gears[i].tip_thickness;
            if !pointed && s_a < self.spec.min_tip * module {
                r.checks.push("thin_tip");
                reasons.push(format!(
                    "the {member}'s tip thickness {:.4} mm is below the map's limit {} m = {:.4} mm",
                    s_a * 1e3,
                    self.spec.min_tip,
                    self.spec.min_tip * module * 1e3
                ));
            }
        }
        if !reasons.is_empty() {
            r.checks.dedup();
            return r.fail(CellStatus::Infeasible, reasons.join("; "));
        }
        let design = match config.relief_of(pair, &self.study.source) {
            Ok(relief) => Design {
                name: config.name.clone(),
                role: None,
                pair: pair.clone(),
                relief,
                paper: None,
                config,
            },
            Err(e) => return r.fail(CellStatus::Invalid, e),
        };
        let tvms = match super::designs::tvms(self.study, &design) {
            Ok(t) => t,
            Err(e) => return r.fail(CellStatus::Failed, e),
        };
        self.stiffness_metrics(&mut r, &design, &tvms);
        // The study's torque as it holds it (the explorer's slider edits the SI gearbox), unless
        // the torque is an axis: the same torque as the dynamics below.
        let torque = if self.varies(Variable::Torque) {
            gearbox_config.input_torque_nm
        } else {
            self.study.gearbox.input_torque
        };
        match LoadedContact::compute(pair, &tvms, &design.relief, torque) {
            Ok(c) => r.ste_pp = c.ste.peak_to_peak,
            Err(e) => return r.fail(CellStatus::Failed, format!("loaded contact: {e}")),
        }
        if self.spec.is_static() {
            return r;
        }
        let gearbox = if self.varies(Variable::Torque) {
            match gearbox_config.to_spec() {
                Ok(g) => g,
                Err(e) => return r.fail(CellStatus::Invalid, e),
            }
        } else {
            self.study.gearbox.clone()
        };
        let prepared = match super::designs::prepare_with(&gearbox, &design, &tvms) {
            Ok(p) => p,
            Err(e) => return r.fail(CellStatus::Failed, e),
        };
        // The map reports the multipliers' moduli only: no mode names (an eigenvector each).
        let settings = RunSettings {
            name_floquet_modes: false,
            ..self.study.run_settings
        };
        // The metrics read the run-up's orbits and their stability (with the nonlinear mesh the
        // run-down, the turning points and the long runs are left out: they change no metric).
        let swept = sweep_parts(
            std::slice::from_ref(&prepared),
            &self.spec.speeds,
            &settings,
            &|_: usize, _: usize| {},
            SweepParts::RUN_UP,
        );
        let points = swept.first().map(|s| s.points.as_slice()).unwrap_or(&[]);
        match dynamics(&self.spec.speeds, points) {
            Some(d) => r.dynamics = Some(d),
            None => {
                let why = points
                    .iter()
                    .find_map(|p| p.as_ref().err())
                    .map_or_else(|| "no speed".to_string(), ToString::to_string);
                return r.fail(
                    CellStatus::Failed,
                    format!("no steady state at any speed: {why}"),
                );
            }
        }
        r
    }

    /// The mean stiffness, its variation and the model's validity warnings of a cell.
    fn stiffness_metrics(&self, r: &mut CellResult, design: &Design, tvms: &Tvms) {
        r.mean_stiffness = tvms.total_stats.mean;
        r.stiffness_variation = tvms.total_stats.variation();
        if tvms
            .warnings
            .iter()
            .any(|w| matches!(w, GeometryWarning::SainsotRange { .. }))
        {
            r.warnings.push("sainsot_range");
        }
        let iso = iso6336(&design.pair).mesh_stiffness(design.pair.spec.face_width);
        if ((r.mean_stiffness - iso) / iso).abs() > ISO_BAND {
            r.warnings.push("iso_band");
        }
    }

    /// True when one of the axes varies `v`.
    fn varies(&self, v: Variable) -> bool {
        self.spec.x.variable == v || self.spec.y.variable == v
    }

    /// Computes the cells `cells` (in parallel), telling `observer` of each as it lands;
    /// the results in the order of `cells`.
    pub fn run(&self, cells: &[usize], observer: &(dyn Fn(&CellResult) + Sync)) -> Vec<CellResult> {
        self.run_until(cells, observer, &|| false)
    }

    /// [`Map::run`] that stops starting cells once `stop` says so: the cells computed by
    /// then, in the order of `cells`.
    pub fn run_until(
        &self,
        cells: &[usize],
        observer: &(dyn Fn(&CellResult) + Sync),
        stop: &(dyn Fn() -> bool + Sync),
    ) -> Vec<CellResult> {
        let done: Vec<Option<CellResult>> = cells
            .par_iter()
            .map(|&i| {
                if stop() {
                    return None;
                }
                let r = self.cell(i);
                observer(&r);
                Some(r)
            })
            .collect();
        done.into_iter().flatten().collect()
    }
}

/// The dynamic metrics over the speeds (`None` when no speed has a steady state).
fn dynamics(
    speeds: &[f64],
    points: &[Result<SteadyState, crate::sim::gearbox::SimError>],
) -> Option<CellDynamics> {
    let mut n = 0usize;
    let (mut sum, mut max, mut worst) = (0.0, f64::NEG_INFINITY, f64::NAN);
    let (mut unstable, mut separating, mut accel) = (0usize, 0usize, 0.0f64);
    for (s, p) in speeds.iter().zip(points) {
        let Ok(p) = p else { continue };
        n += 1;
        sum += p.dmf.rms;
        if p.dmf.rms > max {
            max = p.dmf.rms;
            worst = *s;
        }
        if p.floquet.as_ref().is_some_and(|f| f.max_multiplier > 1.0) {
            unstable += 1;
        }
        // The nonlinear mesh: free flight on the orbit; the linear one: F_m < 0 somewhere.
        let apart = match &p.contact {
            Some(c) => c.free_fraction > 0.0,
            None => p.separated_steps > 0,
        };
        if apart {
            separating += 1;
        }
        for a in &p.accel {
            accel = accel.max(a.rms);
        }
    }
    (n > 0).then(|| CellDynamics {
        dmf_rms_max: max,
        dmf_rms_mean: sum / n as f64,
        worst_speed_rpm: worst,
        unstable_share: unstable as f64 / n as f64,
        separating_share: separating as f64 / n as f64,
        accel_rms_max: accel,
        failed_speeds: points.len() - n,
    })
}

/// The cells of shard `k` of `n` (1-based `k`): every `n`-th cell from cell `k − 1`.
pub fn shard_cells(total: usize, k: usize, n: usize) -> Vec<usize> {
    (k.saturating_sub(1)..total).step_by(n.max(1)).collect()
}

/// A metric a map shows: its CSV column, its name in words, its unit, and which way is best.
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// CSV column and file name: `contact_ratio`.
    pub key: &'static str,
    /// In words: "contact ratio ε".
    pub what: &'static str,
    /// Unit as shown ("" for a pure number).
    pub unit: &'static str,
    /// True when larger is better.
    pub larger_is_better: bool,
    /// True for a metric of the dynamics (absent from a static map).
    pub dynamic: bool,
    /// Its value in a cell (file units; NaN where not computed).
    pub value: fn(&CellResult) -> f64,
}

fn dyn_value(r: &CellResult, f: fn(&CellDynamics) -> f64) -> f64 {
    r.dynamics.as_ref().map_or(f64::NAN, f)
}

/// Every metric of a map, in the order of the CSV's columns.
pub const METRICS: &[Metric] = &[
    Metric {
        key: "contact_ratio",
        what: "contact ratio ε",
        unit: "",
        larger_is_better: true,
        dynamic: false,
        value: |r| r.contact_ratio,
    },
    Metric {
        key: "tip_thickness_per_module",
        what: "smaller tip thickness s_a / m",
        unit: "",
        larger_is_better: true,
        dynamic: false,
        value: |r| r.tip_per_module[0].min(r.tip_per_module[1]),
    },
    Metric {
        key: "mean_stiffness_n_per_um",
        what: "mean mesh stiffness k̄",
        unit: "N/µm",
        larger_is_better: true,
        dynamic: false,
        value: |r| r.mean_stiffness * 1e-6,
    },
    Metric {
        key: "stiffness_variation",
        what: "stiffness variation ΔK / k̄",
        unit: "",
        larger_is_better: false,
        dynamic: false,
        value: |r| r.stiffness_variation,
    },
    Metric {
        key: "ste_pp_um",
        what: "loaded STE peak-to-peak",
        unit: "µm",
        larger_is_better: false,
        dynamic: false,
        value: |r| r.ste_pp * 1e6,
    },
    Metric {
        key: "dmf_rms_max_n",
        what: "largest DMF RMS over the speeds",
        unit: "N",
        larger_is_better: false,
        dynamic: true,
        value: |r| dyn_value(r, |d| d.dmf_rms_max),
    },
    Metric {
        key: "dmf_rms_mean_n",
        what: "mean DMF RMS over the speeds",
        unit: "N",
        larger_is_better: false,
        dynamic: true,
        value: |r| dyn_value(r, |d| d.dmf_rms_mean),
    },
    Metric {
        key: "unstable_share",
        what: "share of speeds with an unstable orbit",
        unit: "",
        larger_is_better: false,
        dynamic: true,
        value: |r| dyn_value(r, |d| d.unstable_share),
    },
    Metric {
        key: "separating_share",
        what: "share of speeds where the teeth separate",
        unit: "",
        larger_is_better: false,
        dynamic: true,
        value: |r| dyn_value(r, |d| d.separating_share),
    },
    Metric {
        key: "accel_rms_max_m_s2",
        what: "largest housing acceleration RMS",
        unit: "m/s²",
        larger_is_better: false,
        dynamic: true,
        value: |r| dyn_value(r, |d| d.accel_rms_max),
    },
];

/// The metrics a map with (or without) dynamics shows.
pub fn metrics(with_dynamics: bool) -> impl Iterator<Item = &'static Metric> {
    METRICS.iter().filter(move |m| with_dynamics || !m.dynamic)
}

/// The best of `cells` — (cell number, feasible, value) — that is feasible and has a value:
/// the largest value when `larger_is_better`, else the smallest; ties go to the lower cell
/// number, so the answer does not depend on the order the cells were computed in.
pub fn best_of(
    cells: impl Iterator<Item = (usize, bool, f64)>,
    larger_is_better: bool,
) -> Option<usize> {
    cells
        .filter(|(_, ok, v)| *ok && v.is_finite())
        .min_by(|a, b| {
            let order = if larger_is_better {
                b.2.total_cmp(&a.2)
            } else {
                a.2.total_cmp(&b.2)
            };
            order.then(a.0.cmp(&b.0))
        })
        .map(|(i, _, _)| i)
}

/// True when `v` lies within the axis' range (half a step beyond its ends included).
fn within(a: &Axis, v: f64) -> bool {
    let half = if a.count > 1 {
        (a.to - a.from).abs() / (a.count - 1) as f64 / 2.0
    } else {
        0.0
    };
    v.is_finite() && v >= a.from.min(a.to) - half && v <= a.from.max(a.to) + half
}

/// The values of the map's two variables in each design of the study that lies on the map:
/// the designs to mark.
pub fn study_points(study: &Study, spec: &MapSpec) -> Vec<(String, f64, f64)> {
    study
        .designs
        .iter()
        .map(|d| {
            (
                d.name.clone(),
                spec.x.variable.get(&d.config, &study.gearbox_config),
                spec.y.variable.get(&d.config, &study.gearbox_config),
            )
        })
        .filter(|(_, x, y)| within(&spec.x, *x) && within(&spec.y, *y))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_cell_is_feasible_and_ties_go_to_the_lower_cell() {
        let cells = [
            (0, true, 3.0),
            (1, false, 1.0),
            (2, true, 2.0),
            (3, true, 2.0),
            (4, true, f64::NAN),
        ];
        assert_eq!(best_of(cells.into_iter(), false), Some(2));
        assert_eq!(best_of(cells.into_iter(), true), Some(0));
        assert_eq!(best_of(std::iter::empty(), true), None);
    }

    #[test]
    fn shards_cover_every_cell_once() {
        let total = 37;
        let mut all: Vec<usize> = (1..=4).flat_map(|k| shard_cells(total, k, 4)).collect();
        all.sort_unstable();
        assert_eq!(all, (0..total).collect::<Vec<_>>());
        assert_eq!(shard_cells(3, 5, 5), Vec::<usize>::new());
    }

    #[test]
    fn axis_parses_and_refuses_with_the_field_range() {
        let a = Axis::parse("--x", "pressure_angle_deg=16:28:4").unwrap();
        assert_eq!(a.values(), vec![16.0, 20.0, 24.0, 28.0]);
        let e = Axis::parse("--x", "pressure_angle_deg=5:28:4").unwrap_err();
        assert!(e.to_string().contains("[10, 35] °"), "{e}");
        let e = Axis::parse("--y", "modul_mm=1:2:3").unwrap_err();
        assert!(e.to_string().contains("module_mm"), "{e}");
        assert!(Axis::parse("--x", "addendum_coefficient=1:1.4:0").is_err());
        assert!(Axis::parse("--x", "addendum_coefficient=1:1.4").is_err());
        assert!(Axis::parse("--x", "addendum_coefficient=1:nan:3").is_err());
        // Whole, equal steps of teeth only; one value asked for several times is refused.
        assert!(Axis::parse("--x", "teeth[0]=20:30:4").is_err());
        assert_eq!(
            Axis::parse("--x", "teeth[0]=20:30:6").unwrap().values(),
            vec![20.0, 22.0, 24.0, 26.0, 28.0, 30.0]
        );
        assert!(Axis::parse("--x", "addendum_coefficient=1.2:1.2:3").is_err());
        assert!(Variable::parse("relief_um")
            .unwrap()
            .overlaps(Variable::parse("relief.gear_um").unwrap()));
        assert!(!Variable::parse("relief.pinion_um")
            .unwrap()
            .overlaps(Variable::parse("relief.gear_um").unwrap()));
    }

    #[test]
    fn every_variable_name_round_trips() {
        for n in VARIABLE_NAMES {
            assert_eq!(Variable::parse(n).map(Variable::name), Some(*n));
        }
    }
}
