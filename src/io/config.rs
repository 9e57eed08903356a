//! The study file: named gear pairs (and, later, the gearbox) in engineering units.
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
//! ```
//!
//! Values are checked here, once, against the ranges in [`RANGES`]; the error names the file,
//! the pair, the field, the value and the allowed range. Inside the program everything is SI.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::io::gearbox_config::{GearboxConfig, SimulationConfig, SweepConfig};
use crate::sim::gearbox::{GearboxModel, GearboxSpec, ModelError, RunSettings};
use crate::sim::geometry::{GearPair, GearPairSpec, GeometryError};
use crate::sim::stiffness::{FoundationUf, RootModel, StiffnessOptions};
use crate::sim::tvms::MeshStiffnessLookup;
use crate::sim::tvms::DEFAULT_SAMPLES_PER_CYCLE;
use crate::units::{deg_to_rad, gpa_to_pa, mm_to_m, six_figures};

/// The embedded default study: the paper's Standard and HCR pairs (Table 1).
pub const DEFAULT_STUDY_TOML: &str = include_str!("../../assets/default_study.toml");

/// The name under which the embedded study reports errors.
pub const DEFAULT_STUDY_NAME: &str = "<embedded default study>";

/// Allowed ranges of the numeric fields of a pair, in the file's units: (field, min, max).
pub const RANGES: &[(&str, f64, f64)] = &[
    ("module_mm", 0.05, 100.0),
    ("teeth", 5.0, 1000.0),
    ("pressure_angle_deg", 10.0, 35.0),
    ("addendum_coefficient", 0.5, 2.0),
    ("tip_clearance_coefficient", 0.0, 0.6),
    ("profile_shift", -1.5, 1.5),
    ("face_width_mm", 0.1, 2000.0),
    ("rack_tip_radius_coefficient", 0.0, 1.0),
    ("bore_diameter_mm", 0.1, 10_000.0),
    ("youngs_modulus_gpa", 10.0, 1000.0),
    ("poisson_ratio", 0.0, 0.49),
    ("center_distance_mm", 0.1, 100_000.0),
    ("helix_angle_deg", -45.0, 45.0),
    ("samples_per_cycle", 8.0, 100_000.0),
];

/// The allowed range of `field`.
pub fn range_of(field: &str) -> (f64, f64) {
    RANGES
        .iter()
        .find(|(f, _, _)| *f == field)
        .map_or((f64::NEG_INFINITY, f64::INFINITY), |&(_, lo, hi)| (lo, hi))
}

/// Why a study file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {file}: {source}")]
    Read {
        /// The file.
        file: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid TOML, or a field of the wrong type or name.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A value outside its allowed range.
    #[error(
        "{file}: pair \"{pair}\": {field} = {} is outside the allowed range [{}, {}]",
        six_figures(*value),
        six_figures(*min),
        six_figures(*max)
    )]
    OutOfRange {
        /// The file.
        file: PathBuf,
        /// The pair's name.
        pair: String,
        /// The field (with its unit suffix), e.g. `pressure_angle_deg` or `profile_shift[1]`.
        field: String,
        /// The value given.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// The pair fails a geometry check.
    #[error("{file}: pair \"{pair}\": {source}")]
    Geometry {
        /// The file.
        file: PathBuf,
        /// The pair's name.
        pair: String,
        /// The failed check.
        source: GeometryError,
    },
    /// A value of the `[gearbox]`, `[simulation]` or `[sweep]` section outside its range.
    #[error(
        "{file}: [{section}] {field} = {} is outside the allowed range [{}, {}]",
        six_figures(*value),
        six_figures(*min),
        six_figures(*max)
    )]
    SectionOutOfRange {
        /// The file.
        file: PathBuf,
        /// The section.
        section: &'static str,
        /// The field.
        field: String,
        /// The value given.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// The gearbox cannot be built.
    #[error("{file}: [gearbox]: {source}")]
    Gearbox {
        /// The file.
        file: PathBuf,
        /// Why.
        source: crate::sim::gearbox::ModelError,
    },
    /// A study with no pairs, or two pairs with one name.
    #[error("{file}: {message}")]
    Study {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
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
    pub teeth: [u32; 2],
    /// Rack pressure angle, degrees.
    pub pressure_angle_deg: f64,
    /// Addendum coefficient ha*.
    pub addendum_coefficient: f64,
    /// Tip clearance coefficient c*.
    #[serde(default = "default_clearance")]
    pub tip_clearance_coefficient: f64,
    /// Profile shift coefficients [x1, x2].
    pub profile_shift: [f64; 2],
    /// Face width, mm.
    pub face_width_mm: f64,
    /// Rack tip radius coefficient ρ*; default min(ISO 53, full round).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rack_tip_radius_coefficient: Option<f64>,
    /// Bore (shaft) diameters [pinion, gear], mm.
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
    /// Helix angle, degrees (spur: 0; only the ISO cross-check accepts other values).
    #[serde(default)]
    pub helix_angle_deg: f64,
    /// The paper's published values for this pair, for comparison only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper: Option<PaperTable2>,
}

/// A pair's row of the paper's Tables 1 and 2 (stiffness in N/mm as printed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTable2 {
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
    /// The gearbox (default: the reference gearbox).
    #[serde(default)]
    pub gearbox: GearboxConfig,
    /// Time integration settings.
    #[serde(default)]
    pub simulation: SimulationConfig,
    /// The speed sweep.
    #[serde(default)]
    pub sweep: SweepConfig,
}

/// A validated pair: its name, its geometry and the paper's values if any.
#[derive(Debug, Clone)]
pub struct NamedPair {
    /// Name.
    pub name: String,
    /// Validated geometry.
    pub pair: GearPair,
    /// The paper's values, for comparison.
    pub paper: Option<PaperTable2>,
    /// The pair as written (for the GUI's editors and for saving).
    pub config: PairConfig,
}

/// A validated study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Where it came from.
    pub source: PathBuf,
    /// Mesh stiffness options.
    pub mesh_stiffness: MeshStiffnessConfig,
    /// The pairs, in file order.
    pub pairs: Vec<NamedPair>,
    /// The gearbox, SI.
    pub gearbox: GearboxSpec,
    /// The gearbox as written.
    pub gearbox_config: GearboxConfig,
    /// Time integration settings.
    pub run_settings: RunSettings,
    /// The speed sweep.
    pub sweep: SweepConfig,
}

impl Study {
    /// The embedded default study (the paper's two pairs).
    pub fn embedded_default() -> Result<Self, ConfigError> {
        Self::from_toml_str(DEFAULT_STUDY_TOML, Path::new(DEFAULT_STUDY_NAME))
    }

    /// Reads and validates a study file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            file: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and validates study text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, ConfigError> {
        let raw: StudyConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_config(raw, file)
    }

    /// Validates a parsed study.
    pub fn from_config(raw: StudyConfig, file: &Path) -> Result<Self, ConfigError> {
        let file = file.to_path_buf();
        if raw.pairs.is_empty() {
            return Err(ConfigError::Study {
                file,
                message: "the study has no [[pair]]".into(),
            });
        }
        let n = raw.mesh_stiffness.samples_per_cycle as f64;
        let (lo, hi) = range_of("samples_per_cycle");
        if !(lo..=hi).contains(&n) {
            return Err(ConfigError::OutOfRange {
                file,
                pair: "-".into(),
                field: "mesh_stiffness.samples_per_cycle".into(),
                value: n,
                min: lo,
                max: hi,
            });
        }
        let mut pairs: Vec<NamedPair> = Vec::with_capacity(raw.pairs.len());
        for p in raw.pairs {
            if pairs.iter().any(|q| q.name == p.name) {
                return Err(ConfigError::Study {
                    file,
                    message: format!("two pairs are named \"{}\"", p.name),
                });
            }
            let pair = p.to_gear_pair(&file)?;
            pairs.push(NamedPair {
                name: p.name.clone(),
                pair,
                paper: p.paper,
                config: p,
            });
        }
        let section_err =
            |section: &'static str, (field, value, min, max): (&str, f64, f64, f64)| {
                ConfigError::SectionOutOfRange {
                    file: file.clone(),
                    section,
                    field: field.to_string(),
                    value,
                    min,
                    max,
                }
            };
        if let Some(bad) = raw.simulation.check() {
            return Err(section_err("simulation", bad));
        }
        if let Some(bad) = raw.sweep.check() {
            return Err(section_err("sweep", bad));
        }
        let gearbox = raw.gearbox.to_spec();
        // Build the model once with a constant mesh stiffness: every gearbox error shows now.
        let pair = &pairs[0].pair;
        let probe = MeshStiffnessLookup::constant(1e9, pair.base_pitch, pair.pinion().base_radius);
        if let Err(source) = GearboxModel::new(&gearbox, pair, probe) {
            return Err(match source {
                ModelError::OutOfRange {
                    field,
                    value,
                    min,
                    max,
                } => ConfigError::SectionOutOfRange {
                    file,
                    section: "gearbox",
                    field,
                    value,
                    min,
                    max,
                },
                source => ConfigError::Gearbox { file, source },
            });
        }
        Ok(Self {
            source: file,
            mesh_stiffness: raw.mesh_stiffness,
            pairs,
            gearbox,
            gearbox_config: raw.gearbox,
            run_settings: raw.simulation.to_settings(),
            sweep: raw.sweep,
        })
    }

    /// The pair called `name` (case-insensitive).
    pub fn pair(&self, name: &str) -> Option<&NamedPair> {
        self.pairs
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name))
    }
}

impl PairConfig {
    /// Checks every field against [`RANGES`], converts to SI and validates the geometry.
    pub fn to_gear_pair(&self, file: &Path) -> Result<GearPair, ConfigError> {
        let out_of_range =
            |field: String, value: f64, (min, max): (f64, f64)| ConfigError::OutOfRange {
                file: file.to_path_buf(),
                pair: self.name.clone(),
                field,
                value,
                min,
                max,
            };
        let mut scalars: Vec<(String, f64)> = vec![
            ("module_mm".into(), self.module_mm),
            ("pressure_angle_deg".into(), self.pressure_angle_deg),
            ("addendum_coefficient".into(), self.addendum_coefficient),
            (
                "tip_clearance_coefficient".into(),
                self.tip_clearance_coefficient,
            ),
            ("face_width_mm".into(), self.face_width_mm),
            ("youngs_modulus_gpa".into(), self.youngs_modulus_gpa),
            ("poisson_ratio".into(), self.poisson_ratio),
            ("helix_angle_deg".into(), self.helix_angle_deg),
        ];
        for i in 0..2 {
            scalars.push((format!("teeth[{i}]"), f64::from(self.teeth[i])));
            scalars.push((format!("profile_shift[{i}]"), self.profile_shift[i]));
            scalars.push((format!("bore_diameter_mm[{i}]"), self.bore_diameter_mm[i]));
        }
        if let Some(r) = self.rack_tip_radius_coefficient {
            scalars.push(("rack_tip_radius_coefficient".into(), r));
        }
        if let Some(a) = self.center_distance_mm {
            scalars.push(("center_distance_mm".into(), a));
        }
        for (field, value) in scalars {
            let base = field.split('[').next().unwrap_or(&field);
            let range = range_of(base);
            if !(value.is_finite() && value >= range.0 && value <= range.1) {
                return Err(out_of_range(field, value, range));
            }
        }
        let spec = GearPairSpec {
            module: mm_to_m(self.module_mm),
            teeth: self.teeth,
            pressure_angle: deg_to_rad(self.pressure_angle_deg),
            addendum_coefficient: self.addendum_coefficient,
            tip_clearance_coefficient: self.tip_clearance_coefficient,
            profile_shift: self.profile_shift,
            face_width: mm_to_m(self.face_width_mm),
            rack_tip_radius_coefficient: self.rack_tip_radius_coefficient,
            bore_radius: self.bore_diameter_mm.map(|d| mm_to_m(d) / 2.0),
            youngs_modulus: gpa_to_pa(self.youngs_modulus_gpa),
            poisson_ratio: self.poisson_ratio,
            center_distance: self.center_distance_mm.map(mm_to_m),
            helix_angle: deg_to_rad(self.helix_angle_deg),
        };
        GearPair::new(spec).map_err(|source| match source {
            // Range errors of the core are in SI: say them in the file's words and units.
            GeometryError::OutOfRange {
                field,
                value,
                min,
                max,
            } => {
                let (name, scale) = file_field(field);
                out_of_range(name, value * scale, (min * scale, max * scale))
            }
            source => ConfigError::Geometry {
                file: file.to_path_buf(),
                pair: self.name.clone(),
                source,
            },
        })
    }
}

/// The file's name and unit factor for a field of [`GearPairSpec`].
fn file_field(si_field: &str) -> (String, f64) {
    let (base, index) = match si_field.split_once('[') {
        Some((b, rest)) => (b, format!("[{rest}")),
        None => (si_field, String::new()),
    };
    let (name, scale) = match base {
        "module" => ("module_mm", 1e3),
        "pressure_angle" => ("pressure_angle_deg", crate::units::rad_to_deg(1.0)),
        "face_width" => ("face_width_mm", 1e3),
        "bore_radius" => ("bore_diameter_mm", 2e3),
        "youngs_modulus" => ("youngs_modulus_gpa", 1e-9),
        "helix_angle" => ("helix_angle_deg", crate::units::rad_to_deg(1.0)),
        other => (other, 1.0),
    };
    (format!("{name}{index}"), scale)
}
