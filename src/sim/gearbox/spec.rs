//! The gearbox description, in SI units: shafts, gears, bearings, housing, drive, load, damping,
//! and the points where the housing vibration is measured.
//!
//! The reference gearbox of `docs/gearbox.md` is [`GearboxSpec::reference`]; every value is a
//! field a study file can change. Ranges are checked where the file is read (`study::fields`);
//! the model built from a spec checks its structure (parts on nodes, bearings present).

/// A shaft segment: a length of constant cross-section, meshed into equal elements.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SegmentSpec {
    /// Length, m.
    pub length: f64,
    /// Outer diameter, m.
    pub outer_diameter: f64,
    /// Inner diameter (0: solid), m.
    pub inner_diameter: f64,
    /// Number of Timoshenko elements.
    pub elements: usize,
}

/// A bearing: a diagonal spring–damper between a shaft node and its pedestal (or ground).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BearingSpec {
    /// Axial position along the shaft from its start, m.
    pub position: f64,
    /// Stiffness in x, y, z (N/m) and θx, θy, θz (N·m/rad).
    pub stiffness: [f64; 6],
    /// Damping in x, y, z (N·s/m) and θx, θy, θz (N·m·s/rad).
    pub damping: [f64; 6],
}

/// One shaft with its gear, bearings and the drive (motor) or load inertia at one node.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShaftSpec {
    /// Segments from the shaft's start (z = 0, the motor end) onwards.
    pub segments: Vec<SegmentSpec>,
    /// Position of the gear along the shaft, m.
    pub gear_position: f64,
    /// Bearings, in order of position.
    pub bearings: Vec<BearingSpec>,
    /// Position of the motor (input shaft) or load (output shaft) inertia, m.
    pub inertia_position: f64,
    /// Motor or load polar inertia, kg·m² (0 removes it).
    pub inertia: f64,
}

impl ShaftSpec {
    /// Total length, m.
    pub fn length(&self) -> f64 {
        self.segments.iter().map(|s| s.length).sum()
    }
}

/// How the bearings are held.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Housing {
    /// A pedestal of `mass` under each bearing, on springs and dampers to ground in x, y, z.
    Pedestals {
        /// Pedestal mass, kg.
        mass: f64,
        /// Stiffness to ground in x, y, z, N/m.
        stiffness: f64,
        /// Damping to ground in x, y, z, N·s/m.
        damping: f64,
    },
    /// Bearings straight to ground.
    Rigid,
}

/// The linear or piecewise-linear contact law of the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactLaw {
    /// F = k δ + c δ̇ always (the paper's model, and the reference gearbox's of
    /// [`GearboxSpec::reference`]; a study file's default is [`ContactLaw::Nonlinear`]);
    /// separations are counted.
    #[default]
    Linear,
    /// Drive-side contact for δ > 0, free flight (no force) for −b ≤ δ ≤ 0, back-side contact
    /// for δ < −b, b the backlash.
    Nonlinear,
}

impl ContactLaw {
    /// "linear" or "nonlinear", as in the study file.
    pub fn label(self) -> &'static str {
        match self {
            ContactLaw::Linear => "linear",
            ContactLaw::Nonlinear => "nonlinear",
        }
    }
}

/// What a measurement point is attached to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointOn {
    /// The pedestal under the bearing at the point's position (with a rigid housing, the
    /// bearing's journal node).
    #[default]
    Pedestal,
    /// The shaft node at the point's position.
    Shaft,
}

/// A point whose accelerations in x and y are outputs (the paper's housing points M1–M4).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeasurementPointSpec {
    /// Name, as the outputs label it: "M1".
    pub name: String,
    /// The shaft: 0 input (pinion), 1 output (gear).
    pub shaft: usize,
    /// Position along the shaft, m (a bearing's position for a pedestal point).
    pub position: f64,
    /// What it is attached to.
    pub on: PointOn,
}

impl MeasurementPointSpec {
    /// The paper's four housing points: M1 and M2 the pedestals of the input shaft's bearings,
    /// M3 and M4 those of the output shaft, each pair in the order of position.
    pub fn paper_points(shafts: &[ShaftSpec; 2]) -> Vec<Self> {
        let mut out = Vec::new();
        for (s, shaft) in shafts.iter().enumerate() {
            let mut positions: Vec<f64> = shaft.bearings.iter().map(|b| b.position).collect();
            positions.sort_by(f64::total_cmp);
            for position in positions.into_iter().take(2) {
                out.push(Self {
                    name: format!("M{}", out.len() + 1),
                    shaft: s,
                    position,
                    on: PointOn::Pedestal,
                });
            }
        }
        out
    }
}

/// The whole gearbox.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GearboxSpec {
    /// Young's modulus of shafts and gears, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density, kg/m³.
    pub density: f64,
    /// Input (pinion) and output (gear) shafts.
    pub shafts: [ShaftSpec; 2],
    /// Bearing support.
    pub housing: Housing,
    /// Input torque about +z at the motor node, N·m (the load torque balances it).
    pub input_torque: f64,
    /// Mesh damping ratio ζ_m.
    pub mesh_damping_ratio: f64,
    /// Rayleigh damping ratio of the shaft elements.
    pub rayleigh_damping_ratio: f64,
    /// The two frequencies at which the Rayleigh damping ratio is met, Hz.
    pub rayleigh_frequencies_hz: [f64; 2],
    /// Mesh contact law.
    pub contact: ContactLaw,
    /// The measurement points (each gives an x and a y acceleration channel).
    pub measurement_points: Vec<MeasurementPointSpec>,
}

impl GearboxSpec {
    /// The reference gearbox of `docs/gearbox.md`.
    pub fn reference() -> Self {
        let bearing = |position: f64, axial: f64| BearingSpec {
            position,
            stiffness: [2.0e8, 2.0e8, axial, 0.0, 0.0, 0.0],
            damping: [1.0e3, 1.0e3, 0.0, 0.0, 0.0, 0.0],
        };
        let shaft = |d: f64, inertia_position: f64, inertia: f64| ShaftSpec {
            segments: vec![SegmentSpec {
                length: 0.3,
                outer_diameter: d,
                inner_diameter: 0.0,
                elements: 12,
            }],
            gear_position: 0.15,
            bearings: vec![bearing(0.05, 1.0e8), bearing(0.25, 0.0)],
            inertia_position,
            inertia,
        };
        let shafts = [shaft(0.04, 0.0, 0.01), shaft(0.05, 0.3, 0.1)];
        Self {
            youngs_modulus: 206e9,
            poisson_ratio: 0.3,
            density: 7850.0,
            measurement_points: MeasurementPointSpec::paper_points(&shafts),
            shafts,
            housing: Housing::Pedestals {
                mass: 3.0,
                stiffness: 1.0e9,
                damping: 2.0e3,
            },
            input_torque: 200.0,
            mesh_damping_ratio: 0.02,
            rayleigh_damping_ratio: 0.01,
            rayleigh_frequencies_hz: [500.0, 5000.0],
            contact: ContactLaw::Linear,
        }
    }
}
