//! Every number a study file, the command line or the explorer's sliders may hold, in one
//! table: the key as written in the file, what it is in words, its unit and its allowed range.
//!
//! The study file checks each field here as it converts it to SI ([`super::file`]); the command
//! line checks its numbers against the same entries (`--speed` is [`SPEED`]); the explorer's
//! sliders take their ranges from them. Past this layer the numerical core assumes valid input:
//! it checks the physics (a pointed tip, undercut, interference, a part between nodes), not the
//! ranges.
//!
//! A bound that depends on another value (an inner diameter below the outer one, a position on
//! the shaft, the second Rayleigh frequency above the first) is checked with
//! [`Field::check_within`], so its message still names this field and its unit.

use std::ops::RangeInclusive;

use crate::units::{figures_apart, six_figures};

/// A number of the study file (or of the command line): its key, meaning, unit and range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    /// The key as written in the file, with its unit suffix: `pressure_angle_deg`.
    pub key: &'static str,
    /// What it is, in words: "pressure angle".
    pub what: &'static str,
    /// The unit as shown after a number ("°", "mm"; empty for a pure number).
    pub unit: &'static str,
    /// Smallest allowed value, in the file's unit.
    pub min: f64,
    /// Largest allowed value, in the file's unit.
    pub max: f64,
}

/// A value outside its field's range (or not a finite number).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{key}{} = {} is outside the allowed range [{}, {}]{}",
    index.map_or(String::new(), |i| format!("[{i}]")),
    figures_apart(*value, if *value < *min { *min } else { *max }),
    six_figures(*min),
    six_figures(*max),
    if unit.is_empty() { String::new() } else { format!(" {unit}") }
)]
pub struct RangeError {
    /// The field's key.
    pub key: &'static str,
    /// The element of an array field, if it is one.
    pub index: Option<usize>,
    /// The value given, in the file's unit.
    pub value: f64,
    /// Smallest allowed.
    pub min: f64,
    /// Largest allowed.
    pub max: f64,
    /// The unit.
    pub unit: &'static str,
}

impl Field {
    /// `value` if it is finite and within the range.
    pub fn check(&self, value: f64) -> Result<f64, RangeError> {
        self.check_within(value, self.min, self.max)
    }

    /// `values[i]` of an array field, each checked.
    pub fn check_each<const N: usize>(&self, values: [f64; N]) -> Result<[f64; N], RangeError> {
        for (i, &v) in values.iter().enumerate() {
            self.check(v).map_err(|e| RangeError {
                index: Some(i),
                ..e
            })?;
        }
        Ok(values)
    }

    /// The same range under another key (the paper's several stiffness values).
    pub const fn keyed(self, key: &'static str) -> Self {
        Self { key, ..self }
    }

    /// `value` if it is finite and within [`min`, `max`] (bounds that depend on other values,
    /// clipped to the field's own range).
    pub fn check_within(&self, value: f64, min: f64, max: f64) -> Result<f64, RangeError> {
        let (min, max) = (min.max(self.min), max.min(self.max));
        if value.is_finite() && value >= min && value <= max {
            Ok(value)
        } else {
            Err(RangeError {
                key: self.key,
                index: None,
                value,
                min,
                max,
                unit: self.unit,
            })
        }
    }

    /// The range, for a slider.
    pub fn range(&self) -> RangeInclusive<f64> {
        self.min..=self.max
    }
}

macro_rules! fields {
    ($($(#[$doc:meta])* $name:ident = $key:literal, $what:literal, $unit:literal, [$min:expr, $max:expr];)*) => {
        $(
            $(#[$doc])*
            pub const $name: Field = Field {
                key: $key,
                what: $what,
                unit: $unit,
                min: $min,
                max: $max,
            };
        )*
        /// Every field of the table, for tests that go through all of them.
        pub const ALL: &[Field] = &[$($name),*];
    };
}

fields! {
    // [[pair]]
    /// Normal module.
    MODULE = "module_mm", "module", "mm", [0.05, 100.0];
    /// Teeth of the pinion and of the gear.
    TEETH = "teeth", "number of teeth", "", [5.0, 1000.0];
    /// Rack (generating) pressure angle.
    PRESSURE_ANGLE = "pressure_angle_deg", "pressure angle", "°", [10.0, 35.0];
    /// Addendum coefficient ha*.
    ADDENDUM = "addendum_coefficient", "addendum coefficient", "", [0.5, 2.0];
    /// Tip clearance coefficient c*.
    CLEARANCE = "tip_clearance_coefficient", "tip clearance coefficient", "", [0.0, 0.6];
    /// Profile shift coefficients x₁, x₂.
    PROFILE_SHIFT = "profile_shift", "profile shift coefficient", "", [-1.5, 1.5];
    /// Face width.
    FACE_WIDTH = "face_width_mm", "face width", "mm", [0.1, 2000.0];
    /// Rack tip radius coefficient ρ* (its largest value is the full round of the rack tip).
    RACK_TIP_RADIUS = "rack_tip_radius_coefficient", "rack tip radius coefficient", "", [0.0, 1.0];
    /// Bore diameters of the gear bodies (the shafts).
    BORE = "bore_diameter_mm", "bore diameter", "mm", [0.1, 10_000.0];
    /// Young's modulus of the gears.
    PAIR_YOUNGS_MODULUS = "youngs_modulus_gpa", "Young's modulus", "GPa", [10.0, 1000.0];
    /// Poisson's ratio of the gears (or of the gearbox's steel).
    POISSON = "poisson_ratio", "Poisson's ratio", "", [0.0, 0.49];
    /// Operating centre distance (default: zero backlash).
    CENTER_DISTANCE = "center_distance_mm", "centre distance", "mm", [0.1, 100_000.0];
    /// Total normal backlash along the line of action (default: from the centre distance where
    /// one is given, else 100 µm).
    BACKLASH = "backlash_um", "backlash", "µm", [0.0, 5000.0];
    /// Helix angle (the mesh stiffness model needs 0; the ISO cross-check accepts others).
    HELIX_ANGLE = "helix_angle_deg", "helix angle", "°", [-45.0, 45.0];
    // [pair.relief]
    /// Tip relief amount of the pinion or the gear (`pinion_um`, `gear_um`), along the line of
    /// action.
    RELIEF_AMOUNT = "relief_um", "tip relief amount", "µm", [0.0, 1000.0];
    /// Tip relief length along the line of action (`pinion_length_mm`, `gear_length_mm`; at
    /// most the path of contact).
    RELIEF_LENGTH = "relief_length_mm", "tip relief length", "mm", [0.0, 1000.0];
    // [mesh_stiffness]
    /// Samples of the mesh stiffness per mesh cycle.
    SAMPLES_PER_CYCLE = "samples_per_cycle", "mesh stiffness samples per cycle", "", [8.0, 100_000.0];
    // [pair.paper]
    /// The paper's printed contact ratio.
    PAPER_CONTACT_RATIO = "contact_ratio", "the paper's contact ratio", "", [1.0, 10.0];
    /// The paper's printed stiffness values (each of the `*_n_per_mm` keys).
    PAPER_STIFFNESS = "n_per_mm", "the paper's stiffness", "N/mm", [0.0, 1e9];
    /// The paper's printed variation coefficient.
    PAPER_VARIATION = "variation", "the paper's variation coefficient", "", [0.0, 10.0];
    // [gearbox]
    /// Young's modulus of shafts and gear bodies.
    YOUNGS_MODULUS = "youngs_modulus_gpa", "Young's modulus", "GPa", [1.0, 10_000.0];
    /// Density.
    DENSITY = "density_kg_m3", "density", "kg/m³", [100.0, 100_000.0];
    /// Pedestal mass.
    PEDESTAL_MASS = "pedestal_mass_kg", "pedestal mass", "kg", [1e-3, 1e6];
    /// Pedestal stiffness to ground.
    PEDESTAL_STIFFNESS = "pedestal_stiffness_n_per_m", "pedestal stiffness", "N/m", [1.0, 1e14];
    /// Pedestal damping to ground.
    PEDESTAL_DAMPING = "pedestal_damping_ns_per_m", "pedestal damping", "N·s/m", [0.0, 1e10];
    /// Input torque.
    TORQUE = "input_torque_nm", "input torque", "N·m", [0.0, 1e7];
    /// Mesh damping ratio ζ_m.
    MESH_DAMPING = "mesh_damping_ratio", "mesh damping ratio", "", [0.0, 1.0];
    /// Rayleigh damping ratio of the shafts.
    RAYLEIGH_RATIO = "rayleigh_damping_ratio", "Rayleigh damping ratio", "", [0.0, 1.0];
    /// The two frequencies at which the Rayleigh ratio holds.
    RAYLEIGH_FREQUENCY = "rayleigh_frequencies_hz", "Rayleigh damping frequency", "Hz", [1e-3, 1e6];
    // [[gearbox.*_shaft.segments]]
    /// Segment length.
    SEGMENT_LENGTH = "length_mm", "segment length", "mm", [0.1, 100_000.0];
    /// Segment outer diameter.
    OUTER_DIAMETER = "outer_diameter_mm", "shaft outer diameter", "mm", [0.1, 10_000.0];
    /// Segment inner diameter (below 0.99 of the outer one).
    INNER_DIAMETER = "inner_diameter_mm", "shaft inner diameter", "mm", [0.0, 10_000.0];
    /// Timoshenko elements of a segment.
    ELEMENTS = "elements", "beam elements", "", [1.0, 1000.0];
    // [gearbox.*_shaft]
    /// Gear position along its shaft.
    GEAR_POSITION = "gear_position_mm", "gear position", "mm", [0.0, 100_000.0];
    /// Position of the motor or load inertia.
    INERTIA_POSITION = "inertia_position_mm", "inertia position", "mm", [0.0, 100_000.0];
    /// Motor or load polar inertia (0 removes it).
    INERTIA = "inertia_kg_m2", "polar inertia", "kg·m²", [0.0, 1e6];
    // [[gearbox.*_shaft.bearings]]
    /// Bearing position along its shaft.
    BEARING_POSITION = "position_mm", "bearing position", "mm", [0.0, 100_000.0];
    /// Radial bearing stiffness (x and y).
    RADIAL_STIFFNESS = "radial_stiffness_n_per_m", "radial bearing stiffness", "N/m", [0.0, 1e14];
    /// Radial bearing damping.
    RADIAL_DAMPING = "radial_damping_ns_per_m", "radial bearing damping", "N·s/m", [0.0, 1e10];
    /// Axial bearing stiffness (0 for a floating bearing).
    AXIAL_STIFFNESS = "axial_stiffness_n_per_m", "axial bearing stiffness", "N/m", [0.0, 1e14];
    /// Axial bearing damping.
    AXIAL_DAMPING = "axial_damping_ns_per_m", "axial bearing damping", "N·s/m", [0.0, 1e10];
    /// Bearing tilt stiffness about x and y.
    TILT_STIFFNESS = "tilt_stiffness_nm_per_rad", "bearing tilt stiffness", "N·m/rad", [0.0, 1e12];
    /// Bearing torsional stiffness about z (0: the shaft turns freely).
    TORSION_STIFFNESS = "torsion_stiffness_nm_per_rad", "bearing torsional stiffness", "N·m/rad", [0.0, 1e12];
    // [simulation]
    /// Smallest number of time steps per mesh period.
    STEPS_PER_PERIOD = "steps_per_mesh_period", "time steps per mesh period", "", [16.0, 100_000.0];
    /// Time steps per period of the highest mesh-coupled mode.
    STEPS_PER_MODE = "steps_per_mode_period", "time steps per mode period", "", [4.0, 10_000.0];
    /// Newmark γ.
    NEWMARK_GAMMA = "newmark_gamma", "Newmark γ", "", [0.5, 1.0];
    /// Newmark β.
    NEWMARK_BETA = "newmark_beta", "Newmark β", "", [0.1, 0.5];
    /// Relative tolerance of the Newmark path's steady state.
    TOLERANCE = "steady_state_tolerance", "steady-state tolerance", "", [1e-8, 0.1];
    /// Smallest recorded window of the Newmark path.
    WINDOW = "min_window_periods", "window", "mesh periods", [1.0, 100_000.0];
    /// Time the Newmark path may run beyond the settling time.
    EXTRA_TIME = "extra_time_s", "extra simulated time", "s", [0.0, 1000.0];
    /// Refinement of the grid the steady state is measured on.
    REFINEMENT = "refinement", "grid refinement", "", [1.0, 256.0];
    /// Modal cut-off, × the highest mesh-coupled mode.
    CUTOFF_MODE = "modal_cutoff_mode_factor", "modal cut-off factor (modes)", "", [1.0, 100.0];
    /// Modal cut-off, × the mesh frequency.
    CUTOFF_MESH = "modal_cutoff_mesh_factor", "modal cut-off factor (mesh frequency)", "", [1.0, 100.0];
    // [sweep], and every speed of the command line
    /// A pinion speed.
    SPEED = "speed_rpm", "pinion speed", "rpm", [10.0, 100_000.0];
    /// A speed step.
    SPEED_STEP = "speed_step_rpm", "speed step", "rpm", [1.0, 100_000.0];
    // the command line
    /// The highest frequency `modes` lists.
    MAX_FREQUENCY = "max_freq", "highest frequency listed", "Hz", [1.0, 1e7];
    /// A mesh damping ratio of the stability map.
    ZETA = "zeta", "mesh damping ratio", "", [0.0, 1.0];
    /// Damping ratios of the stability map.
    ZETA_COUNT = "zeta_count", "number of damping ratios", "", [1.0, 201.0];
    /// Width or height of a rendered picture.
    PIXELS = "pixels", "picture size", "pixels", [64.0, 8192.0];
    /// Size of a figure against its base size.
    FIGURE_SCALE = "scale", "figure scale", "×", [0.25, 8.0];
}
