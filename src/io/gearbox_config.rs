//! The `[gearbox]`, `[simulation]` and `[sweep]` sections of a study file, in engineering units.
//!
//! Every section and field is optional: what is missing is the reference gearbox of
//! `shared/model/gearbox.md`. Example (the defaults):
//!
//! ```toml
//! [gearbox]
//! youngs_modulus_gpa = 206.0
//! poisson_ratio = 0.3
//! density_kg_m3 = 7850.0
//! housing = "pedestals"              # pedestals | rigid
//! pedestal_mass_kg = 3.0
//! pedestal_stiffness_n_per_m = 1.0e9
//! pedestal_damping_ns_per_m = 2.0e3
//! input_torque_nm = 200.0
//! mesh_damping_ratio = 0.02
//! rayleigh_damping_ratio = 0.01
//! rayleigh_frequencies_hz = [500.0, 5000.0]
//! contact = "linear"                 # linear | nonlinear
//!
//! [gearbox.input_shaft]
//! segments = [{ length_mm = 300.0, outer_diameter_mm = 40.0, inner_diameter_mm = 0.0, elements = 12 }]
//! gear_position_mm = 150.0
//! inertia_position_mm = 0.0          # the motor
//! inertia_kg_m2 = 0.01
//! bearings = [
//!   { position_mm = 50.0, radial_stiffness_n_per_m = 2.0e8, radial_damping_ns_per_m = 1.0e3, axial_stiffness_n_per_m = 1.0e8 },
//!   { position_mm = 250.0, radial_stiffness_n_per_m = 2.0e8, radial_damping_ns_per_m = 1.0e3 },
//! ]
//!
//! [simulation]
//! steps_per_mesh_period = 64         # at least; raised to resolve the mesh-coupled modes
//! newmark_gamma = 0.5
//! newmark_beta = 0.25
//!
//! [sweep]
//! speed_min_rpm = 1000.0
//! speed_max_rpm = 15000.0
//! speed_step_rpm = 100.0
//! ```

use serde::{Deserialize, Serialize};

use crate::sim::gearbox::{
    BearingSpec, ContactLaw, GearboxSpec, Housing, NewmarkParams, RunSettings, SegmentSpec,
    ShaftSpec, SteadyMethod,
};
use crate::units::{gpa_to_pa, mm_to_m};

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
    pub rayleigh_frequencies_hz: [f64; 2],
    /// Contact law.
    pub contact: ContactLaw,
    /// Input (pinion) shaft.
    pub input_shaft: ShaftConfig,
    /// Output (gear) shaft.
    pub output_shaft: ShaftConfig,
}

fn reference_shaft(d_mm: f64, inertia_position_mm: f64, inertia: f64) -> ShaftConfig {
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
        bearings: vec![
            BearingConfig {
                position_mm: 50.0,
                radial_stiffness_n_per_m: 2.0e8,
                radial_damping_ns_per_m: 1.0e3,
                axial_stiffness_n_per_m: 1.0e8,
                axial_damping_ns_per_m: 0.0,
                tilt_stiffness_nm_per_rad: 0.0,
                torsion_stiffness_nm_per_rad: 0.0,
            },
            BearingConfig {
                position_mm: 250.0,
                radial_stiffness_n_per_m: 2.0e8,
                radial_damping_ns_per_m: 1.0e3,
                axial_stiffness_n_per_m: 0.0,
                axial_damping_ns_per_m: 0.0,
                tilt_stiffness_nm_per_rad: 0.0,
                torsion_stiffness_nm_per_rad: 0.0,
            },
        ],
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
            contact: ContactLaw::Linear,
            input_shaft: reference_shaft(40.0, 0.0, 0.01),
            output_shaft: reference_shaft(50.0, 300.0, 0.1),
        }
    }
}

impl GearboxConfig {
    /// The SI description.
    pub fn to_spec(&self) -> GearboxSpec {
        let shaft = |s: &ShaftConfig| ShaftSpec {
            segments: s
                .segments
                .iter()
                .map(|g| SegmentSpec {
                    length: mm_to_m(g.length_mm),
                    outer_diameter: mm_to_m(g.outer_diameter_mm),
                    inner_diameter: mm_to_m(g.inner_diameter_mm),
                    elements: g.elements,
                })
                .collect(),
            gear_position: mm_to_m(s.gear_position_mm),
            bearings: s
                .bearings
                .iter()
                .map(|b| BearingSpec {
                    position: mm_to_m(b.position_mm),
                    stiffness: [
                        b.radial_stiffness_n_per_m,
                        b.radial_stiffness_n_per_m,
                        b.axial_stiffness_n_per_m,
                        b.tilt_stiffness_nm_per_rad,
                        b.tilt_stiffness_nm_per_rad,
                        b.torsion_stiffness_nm_per_rad,
                    ],
                    damping: [
                        b.radial_damping_ns_per_m,
                        b.radial_damping_ns_per_m,
                        b.axial_damping_ns_per_m,
                        0.0,
                        0.0,
                        0.0,
                    ],
                })
                .collect(),
            inertia_position: mm_to_m(s.inertia_position_mm),
            inertia: s.inertia_kg_m2,
        };
        GearboxSpec {
            youngs_modulus: gpa_to_pa(self.youngs_modulus_gpa),
            poisson_ratio: self.poisson_ratio,
            density: self.density_kg_m3,
            shafts: [shaft(&self.input_shaft), shaft(&self.output_shaft)],
            housing: match self.housing {
                HousingKind::Pedestals => Housing::Pedestals {
                    mass: self.pedestal_mass_kg,
                    stiffness: self.pedestal_stiffness_n_per_m,
                    damping: self.pedestal_damping_ns_per_m,
                },
                HousingKind::Rigid => Housing::Rigid,
            },
            input_torque: self.input_torque_nm,
            mesh_damping_ratio: self.mesh_damping_ratio,
            rayleigh_damping_ratio: self.rayleigh_damping_ratio,
            rayleigh_frequencies_hz: self.rayleigh_frequencies_hz,
            contact: self.contact,
        }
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
            modal_cutoff_mode_factor: d.cutoff_mode_factor,
            modal_cutoff_mesh_factor: d.cutoff_mesh_factor,
        }
    }
}

impl SimulationConfig {
    /// The run settings.
    pub fn to_settings(&self) -> RunSettings {
        RunSettings {
            steps_per_period: self.steps_per_mesh_period,
            steps_per_mode_period: self.steps_per_mode_period,
            newmark: NewmarkParams {
                gamma: self.newmark_gamma,
                beta: self.newmark_beta,
            },
            min_window_periods: self.min_window_periods,
            tolerance: self.steady_state_tolerance,
            extra_time: self.extra_time_s,
            method: self.method,
            cutoff_mode_factor: self.modal_cutoff_mode_factor,
            cutoff_mesh_factor: self.modal_cutoff_mesh_factor,
            ..RunSettings::default()
        }
    }

    /// Checks the ranges; returns (field, value, min, max) of the first bad one.
    pub fn check(&self) -> Option<(&'static str, f64, f64, f64)> {
        let checks = [
            (
                "steps_per_mesh_period",
                self.steps_per_mesh_period as f64,
                16.0,
                100_000.0,
            ),
            (
                "steps_per_mode_period",
                self.steps_per_mode_period as f64,
                4.0,
                10_000.0,
            ),
            ("newmark_gamma", self.newmark_gamma, 0.5, 1.0),
            ("newmark_beta", self.newmark_beta, 0.1, 0.5),
            (
                "steady_state_tolerance",
                self.steady_state_tolerance,
                1e-8,
                0.1,
            ),
            (
                "min_window_periods",
                self.min_window_periods as f64,
                1.0,
                100_000.0,
            ),
            ("extra_time_s", self.extra_time_s, 0.0, 1000.0),
            (
                "modal_cutoff_mode_factor",
                self.modal_cutoff_mode_factor,
                1.0,
                100.0,
            ),
            (
                "modal_cutoff_mesh_factor",
                self.modal_cutoff_mesh_factor,
                1.0,
                100.0,
            ),
        ];
        checks
            .into_iter()
            .find(|&(_, v, lo, hi)| !(v.is_finite() && v >= lo && v <= hi))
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
    /// Checks the ranges; returns (field, value, min, max) of the first bad one.
    pub fn check(&self) -> Option<(&'static str, f64, f64, f64)> {
        let checks = [
            ("speed_min_rpm", self.speed_min_rpm, 10.0, 100_000.0),
            (
                "speed_max_rpm",
                self.speed_max_rpm,
                self.speed_min_rpm,
                100_000.0,
            ),
            ("speed_step_rpm", self.speed_step_rpm, 1.0, 100_000.0),
        ];
        checks
            .into_iter()
            .find(|&(_, v, lo, hi)| !(v.is_finite() && v >= lo && v <= hi))
    }
}
