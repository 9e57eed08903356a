//! The headless study layer: what the command line and the explorer both stand on.
//!
//! - [`file`]: the study file as written (TOML, engineering units) and its conversion to SI;
//! - [`fields`]: every number's key, unit and allowed range, in one table;
//! - [`paper`]: the paper's printed results, looked up by a design's role;
//! - [`designs`]: designs prepared for the dynamics (mesh stiffness, gearbox model, modes);
//! - [`map`]: design maps, a grid of designs over two of a pair's fields and their metrics.
//!
//! A [`Study`] holds validated [`Design`]s: each has its own name and, where it stands for one
//! of the paper's two designs, that role as a typed field ([`PaperRole`]). Comparisons and
//! tables look designs up by role or name, never by position.

pub mod designs;
pub mod fields;
pub mod file;
pub mod map;
pub mod paper;

use std::path::{Path, PathBuf};

use crate::sim::gearbox::{check_structure, GearboxSpec, ModelError, RunSettings};
use crate::sim::geometry::{GearPair, GeometryError};
use crate::sim::relief::Relief;

pub use designs::{prepare, prepare_all, prepare_named, prepare_with, DesignError, PrepareError};
pub use fields::{Field, RangeError};
pub use file::{
    FieldError, GearboxConfig, MeshStiffnessConfig, PairConfig, PaperRole, PaperTable2,
    ReliefConfig, ReliefConfigError, StudyConfig, SweepConfig,
};

/// The embedded default study: the paper's Standard and HCR pairs (Table 1).
pub const DEFAULT_STUDY_TOML: &str = include_str!("../../assets/default_study.toml");

/// The name under which the embedded study reports errors.
pub const DEFAULT_STUDY_NAME: &str = "<embedded default study>";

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
    /// A value of a pair outside its allowed range.
    #[error("{file}: pair \"{pair}\": {source}")]
    PairField {
        /// The file.
        file: PathBuf,
        /// The pair's name.
        pair: String,
        /// The field and its range.
        source: RangeError,
    },
    /// A value of another section outside its allowed range.
    #[error("{file}: {source}")]
    Field {
        /// The file.
        file: PathBuf,
        /// Where and what.
        source: FieldError,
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
    /// The gearbox cannot be built (a part between nodes, a shaft without bearings).
    #[error("{file}: [gearbox]: {source}")]
    Gearbox {
        /// The file.
        file: PathBuf,
        /// Why.
        source: ModelError,
    },
    /// A study with no pairs, two pairs with one name, or two with one paper role.
    #[error("{file}: {message}")]
    Study {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A validated design: its name, its role against the paper, its geometry.
#[derive(Debug, Clone)]
pub struct Design {
    /// Name, unique in the study (case-insensitively).
    pub name: String,
    /// Which of the paper's designs it stands for, if any.
    pub role: Option<PaperRole>,
    /// Validated geometry.
    pub pair: GearPair,
    /// Tip relief of both gears ([`Relief::NONE`] for the perfect involute).
    pub relief: Relief,
    /// The paper's Table 2 row for it, for comparison.
    pub paper: Option<PaperTable2>,
    /// The pair as written (for the explorer's editor and for saving).
    pub config: PairConfig,
}

/// A validated study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Where it came from.
    pub source: PathBuf,
    /// Mesh stiffness options.
    pub mesh_stiffness: MeshStiffnessConfig,
    /// The designs, in file order.
    pub designs: Vec<Design>,
    /// The gearbox, SI.
    pub gearbox: GearboxSpec,
    /// The gearbox as written.
    pub gearbox_config: GearboxConfig,
    /// Time integration settings.
    pub run_settings: RunSettings,
    /// Time integration settings as written.
    pub simulation_config: file::SimulationConfig,
    /// The speed sweep.
    pub sweep: SweepConfig,
}

impl PairConfig {
    /// Checks every field, converts to SI and validates the geometry; errors name `file` and
    /// the pair.
    pub fn to_gear_pair(&self, file: &Path) -> Result<GearPair, ConfigError> {
        let spec = self.to_spec().map_err(|source| ConfigError::PairField {
            file: file.to_path_buf(),
            pair: self.name.clone(),
            source,
        })?;
        GearPair::new(spec).map_err(|source| {
            // A bound the geometry computes (a bore inside the root circle, a rack tip radius
            // that fits): said in the file's words and units.
            if let GeometryError::OutOfRange {
                field,
                value,
                min,
                max,
            } = &source
            {
                if let Some((f, index, scale)) = file::file_field(field) {
                    return ConfigError::PairField {
                        file: file.to_path_buf(),
                        pair: self.name.clone(),
                        source: RangeError {
                            key: f.key,
                            index,
                            value: value * scale,
                            min: min * scale,
                            max: max * scale,
                            unit: f.unit,
                        },
                    };
                }
            }
            ConfigError::Geometry {
                file: file.to_path_buf(),
                pair: self.name.clone(),
                source,
            }
        })
    }
}

impl PairConfig {
    /// The pair's tip relief in SI (none without a `[pair.relief]`), its lengths checked
    /// against the path of contact of `pair`.
    pub fn relief_of(&self, pair: &GearPair, file: &Path) -> Result<Relief, ConfigError> {
        match &self.relief {
            None => Ok(Relief::NONE),
            Some(r) => r.to_relief(pair.path_length() * 1e3).map_err(|e| match e {
                ReliefConfigError::Range(source) => ConfigError::PairField {
                    file: file.to_path_buf(),
                    pair: self.name.clone(),
                    source,
                },
                e @ ReliefConfigError::NoLength { .. } => ConfigError::Study {
                    file: file.to_path_buf(),
                    message: format!("pair \"{}\": {e}", self.name),
                },
            }),
        }
    }
}

impl Study {
    /// The embedded default study (the paper's two pairs).
    pub fn embedded_default() -> Result<Self, ConfigError> {
        Self::from_toml_str(DEFAULT_STUDY_TOML, Path::new(DEFAULT_STUDY_NAME))
    }

    /// This study with the mesh's contact law `law` (the gearbox and its file section both):
    /// `--contact` on the command line, and the linear mesh's benchmarks.
    pub fn with_contact(mut self, law: crate::sim::gearbox::ContactLaw) -> Self {
        self.gearbox.contact = law;
        self.gearbox_config.contact = law;
        self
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
            message: toml_message(text, &e),
        })?;
        Self::from_config(raw, file)
    }

    /// Validates a parsed study.
    pub fn from_config(raw: StudyConfig, file: &Path) -> Result<Self, ConfigError> {
        let file = file.to_path_buf();
        let study_err = |message: String| ConfigError::Study {
            file: file.clone(),
            message,
        };
        let field_err = |source: FieldError| ConfigError::Field {
            file: file.clone(),
            source,
        };
        if raw.pairs.is_empty() {
            return Err(study_err("the study has no [[pair]]".into()));
        }
        raw.mesh_stiffness.check().map_err(field_err)?;
        let mut designs: Vec<Design> = Vec::with_capacity(raw.pairs.len());
        for p in raw.pairs {
            if let Some(q) = designs
                .iter()
                .find(|q| q.name.eq_ignore_ascii_case(&p.name))
            {
                return Err(study_err(format!(
                    "two pairs are named \"{}\" and \"{}\" (names are compared without case)",
                    q.name, p.name
                )));
            }
            let role = p.paper.and_then(|t| t.design);
            if let Some(r) = role {
                if let Some(q) = designs.iter().find(|q| q.role == Some(r)) {
                    return Err(study_err(format!(
                        "pairs \"{}\" and \"{}\" both stand for the paper's {} design",
                        q.name,
                        p.name,
                        r.name()
                    )));
                }
            }
            let pair = p.to_gear_pair(&file)?;
            let relief = p.relief_of(&pair, &file)?;
            designs.push(Design {
                name: p.name.clone(),
                role,
                pair,
                relief,
                paper: p.paper,
                config: p,
            });
        }
        let run_settings = raw.simulation.to_settings().map_err(field_err)?;
        raw.sweep.check().map_err(field_err)?;
        let gearbox = raw.gearbox.to_spec().map_err(field_err)?;
        check_structure(&gearbox).map_err(|source| ConfigError::Gearbox {
            file: file.clone(),
            source,
        })?;
        Ok(Self {
            source: file,
            mesh_stiffness: raw.mesh_stiffness,
            designs,
            gearbox,
            gearbox_config: raw.gearbox,
            run_settings,
            simulation_config: raw.simulation,
            sweep: raw.sweep,
        })
    }

    /// The study as a file would write it: its sections as read and its designs as they are
    /// now (the explorer adds the user's).
    pub fn to_config(&self) -> StudyConfig {
        StudyConfig {
            mesh_stiffness: self.mesh_stiffness,
            pairs: self.designs.iter().map(|d| d.config.clone()).collect(),
            gearbox: self.gearbox_config.clone(),
            simulation: self.simulation_config,
            sweep: self.sweep,
        }
    }

    /// The study as TOML text that [`Self::from_toml_str`] reads back to the same study.
    pub fn to_toml(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(&self.to_config())
    }

    /// The design called `name` (case-insensitive).
    pub fn design(&self, name: &str) -> Option<&Design> {
        self.designs
            .iter()
            .find(|d| d.name.eq_ignore_ascii_case(name))
    }

    /// The design that stands for the paper's `role`, if any.
    pub fn by_role(&self, role: PaperRole) -> Option<&Design> {
        self.designs.iter().find(|d| d.role == Some(role))
    }

    /// The designs called `names` (every design when empty), or the message for a name the
    /// study does not have.
    pub fn select(&self, names: &[String]) -> Result<Vec<&Design>, UnknownDesign> {
        if names.is_empty() {
            return Ok(self.designs.iter().collect());
        }
        names
            .iter()
            .map(|n| {
                self.design(n).ok_or_else(|| UnknownDesign {
                    name: n.clone(),
                    known: self.designs.iter().map(|d| d.name.clone()).collect(),
                })
            })
            .collect()
    }
}

/// A design name the study does not have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("no pair named \"{name}\" in the study; its pairs are: {}", known.join(", "))]
pub struct UnknownDesign {
    /// The name asked for.
    pub name: String,
    /// The study's names.
    pub known: Vec<String>,
}

/// The design against which the others' reductions are given: the one that stands for the
/// paper's standard design, else the first.
pub fn baseline<T>(items: &[T], role: impl Fn(&T) -> Option<PaperRole>) -> Option<&T> {
    items
        .iter()
        .find(|t| role(t) == Some(PaperRole::Standard))
        .or_else(|| items.first())
}

/// A TOML error in one line: where (line, column, and the section it is in, with the pair's
/// name for a pair), then the parser's cause.
fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let cause = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    let Some(before) = e.span().and_then(|s| text.get(..s.start)) else {
        return cause;
    };
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    // The last table header at or before the error, and for a pair its name.
    // Byte offsets of each line's start (a CRLF line is two bytes longer than its text).
    let headers: Vec<(usize, &str)> = text
        .split_inclusive('\n')
        .scan(0usize, |at, l| {
            let start = *at;
            *at += l.len();
            Some((start, l.trim()))
        })
        .filter(|(_, l)| l.starts_with('['))
        .collect();
    let at = before.len();
    let header = headers.iter().rev().find(|(start, _)| *start <= at);
    let section = match header {
        Some((_, h)) if h.starts_with("[[pair]]") || h.starts_with("[pair.") => {
            // The pair: the last [[pair]] at or before the error, its name from its lines.
            let pair_start = headers
                .iter()
                .rev()
                .find(|(start, l)| *start <= at && l.starts_with("[[pair]]"))
                .map_or(0, |(start, _)| *start);
            let name = text
                .get(pair_start..)
                .unwrap_or_default()
                .lines()
                .skip(1)
                .take_while(|l| !l.trim().starts_with("[[pair]]"))
                .find_map(|l| {
                    let (k, v) = l.split_once('=')?;
                    (k.trim() == "name").then(|| v.trim().trim_matches('"').to_string())
                });
            let table = h.split('#').next().unwrap_or(h).trim();
            match name {
                Some(n) => format!(" (pair \"{n}\", {table})"),
                None => format!(" ({table})"),
            }
        }
        Some((_, h)) => format!(" ({})", h.split('#').next().unwrap_or(h).trim()),
        None => String::new(),
    };
    format!("line {line}, column {column}{section}: {cause}")
}
