//! The command line's arguments, as clap parses them (raw values: the commands check them
//! against the field table before use).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use crate::sim::gearbox::SteadyMethod;
use crate::sim::stiffness::{FoundationUf, RootModel};
use crate::study::Study;

/// Mesh stiffness and gearbox dynamics of standard and high contact ratio spur gears.
#[derive(Debug, Parser)]
#[command(name = "hcr-explorer", version, about, long_about = None)]
pub struct Cli {
    /// What to do; without a command the explorer window opens.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Options of the window.
    #[command(flatten)]
    pub window: WindowArgs,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Time-varying mesh stiffness of every pair of the study: the paper's Table 2 beside ours.
    Tvms(TvmsArgs),
    /// Natural frequencies, mode labels and predicted critical speeds of the gearbox.
    Modes(ModesArgs),
    /// One run at one speed to steady state: summary, and the time history as CSV.
    Run(RunArgs),
    /// The speed sweep of every pair: the paper's Tables 3–5 beside ours, CSV and PNG plots.
    Sweep(SweepArgs),
    /// Parametric stability over speed and mesh damping ratio (Floquet multipliers): CSV and PNG.
    Stability(StabilityArgs),
    /// Loaded tooth contact: the static transmission error and load sharing under torque, with
    /// tip relief; the Harris map (--map) and the relief that minimises the STE (--optimise).
    Ste(SteArgs),
    /// A design map: every cell of a grid over two fields of a pair (e.g. pressure angle ×
    /// addendum coefficient) with its contact ratio, tip thickness, failing checks, mesh
    /// stiffness, loaded STE and dynamics over speed: CSV, heat-map PNGs, the best cells.
    Map(MapArgs),
    /// Render the explorer without a window (no X server) to a PNG, once at steady state.
    Screenshot(ScreenshotArgs),
    /// One of the explorer's plots alone as a figure for a report: PNG at any scale or SVG, with
    /// its data as CSV beside it (FILE.csv).
    Figure(FigureArgs),
}

/// `hcr-explorer figure`.
#[derive(Debug, clap::Args)]
pub struct FigureArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Which plot: the mesh stiffness over a mesh cycle, the dynamic mesh force or the housing
    /// acceleration over one steady-state mesh period at --speed, or the DMF RMS over the
    /// study's speed sweep.
    #[arg(long, value_enum)]
    pub plot: FigurePlot,
    /// Only this design (default: every pair of the study, one curve each).
    #[arg(long, value_name = "NAME")]
    pub design: Option<String>,
    /// Pinion speed of the dmf and accel plots, rpm.
    #[arg(
        long,
        value_name = "RPM",
        default_value_t = 3000.0,
        allow_negative_numbers = true
    )]
    pub speed: f64,
    /// The figure to write: FILE.png or FILE.svg (the format from the extension); its data goes
    /// to FILE.csv beside it.
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub out: PathBuf,
    /// Size of the figure against its 1100 × 650 base (fonts and lines grow with it): 2.25
    /// gives 2,475 px, the width of A4 at 300 dpi.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub scale: f64,
    /// The housing point and direction of the accel plot, e.g. M1x (default: the study's first
    /// output channel).
    #[arg(long, value_name = "POINT")]
    pub channel: Option<String>,
}

/// The plots `figure` draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FigurePlot {
    /// Mesh stiffness over one mesh cycle (N/µm).
    Stiffness,
    /// Dynamic mesh force over one steady-state mesh period (N).
    Dmf,
    /// Housing acceleration over one steady-state mesh period (m/s²).
    Accel,
    /// DMF RMS over the study's speed sweep (N).
    Sweep,
}

/// `hcr-explorer map`.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Horizontal axis: a pair's field as written in a study file, its first and last value
    /// and the number of values, e.g. pressure_angle_deg=16:28:25.
    #[arg(
        long,
        value_name = "FIELD=FROM:TO:COUNT",
        required_unless_present = "merge"
    )]
    pub x: Option<String>,
    /// Vertical axis, e.g. addendum_coefficient=1.0:1.5:26.
    #[arg(
        long,
        value_name = "FIELD=FROM:TO:COUNT",
        required_unless_present = "merge"
    )]
    pub y: Option<String>,
    /// Geometry and mesh stiffness metrics only (no dynamics): seconds instead of minutes.
    #[arg(long = "static")]
    pub static_only: bool,
    /// Speeds of the dynamics, rpm, FROM:TO:STEP (default: the study's sweep, 1000:15000:100).
    #[arg(long, value_name = "FROM:TO:STEP", conflicts_with = "static_only")]
    pub speeds: Option<String>,
    /// The base design every other value comes from (default: the study's HCR pair, else its
    /// first).
    #[arg(long, value_name = "BASE")]
    pub pair: Option<String>,
    /// Smallest tip thickness of a feasible cell, × the module.
    #[arg(long, value_name = "× m", default_value_t = crate::study::map::DEFAULT_MIN_TIP, allow_negative_numbers = true)]
    pub min_tip: f64,
    /// Grid refinement of the steady states (overrides the study's [simulation] refinement,
    /// 16): 4 makes a dynamic map about 1.4× faster; docs/maps.md gives the error it costs.
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub refinement: Option<f64>,
    /// Compute only shard K of N (every N-th cell from cell K − 1) into
    /// map_shard_K_of_N.csv in --out-dir; a rerun computes only the cells not yet there.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Merge the shard files in DIR into one map (the same CSV and plots one run would give).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["x", "y", "shard", "speeds", "static_only"])]
    pub merge: Option<PathBuf>,
    /// Folder for map.csv, map.json and the heat maps (created if missing).
    #[arg(long, value_name = "DIR", default_value = "map-output")]
    pub out_dir: PathBuf,
    /// Output format of the summary on standard output.
    #[arg(long, value_enum, default_value_t = ReportFormat::Table)]
    pub format: ReportFormat,
    /// Do not draw the heat maps.
    #[arg(long)]
    pub no_plots: bool,
}

/// `hcr-explorer screenshot`.
#[derive(Debug, clap::Args)]
pub struct ScreenshotArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Height, pixels.
    #[arg(long, default_value_t = 800)]
    pub height: u32,
    /// Pinion speed, rpm.
    #[arg(long, default_value_t = 3000.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// Design: a pair of the study (Standard, HCR).
    #[arg(long, default_value = "HCR")]
    pub design: String,
    /// Leave the speed sweep out (the window runs it at start-up; by default the screenshot
    /// waits for it too, about 12 s on two cores with the nonlinear mesh, so that the sweep
    /// plot is filled).
    #[arg(long)]
    pub no_sweep: bool,
    /// Open the design map window on this metric (a column of `map.csv`, e.g. contact_ratio or
    /// dmf_rms_max_n) and wait for it: the static metrics take a second, the dynamics a few
    /// minutes.
    #[arg(long, value_name = "METRIC")]
    pub map: Option<String>,
    /// What the mesh close-up beside the 3D view shows: the running design, the paper's
    /// Standard and HCR pairs one above the other, or nothing.
    #[arg(long, value_enum, default_value_t = CloseupArg::Running)]
    pub closeup: CloseupArg,
    /// What the 3D view frames: the meshing teeth, close, or the whole gearbox.
    #[arg(long, value_enum, default_value_t = FramingArg::Mesh)]
    pub view: FramingArg,
}

/// What the 3D view of a screenshot frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FramingArg {
    /// The meshing teeth, seen from between the gears' front face and the bearings.
    Mesh,
    /// Both shafts, the gears, bearings and pedestals.
    Gearbox,
}

/// The mesh close-up of a screenshot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CloseupArg {
    /// The running design, its contacts live.
    Running,
    /// The paper's Standard and HCR designs one above the other at the same angle.
    Paper,
    /// None: the 3D view takes the centre.
    Off,
}

/// Options of the window (no subcommand).
#[derive(Debug, clap::Args)]
pub struct WindowArgs {
    /// Study file (TOML); default: the embedded study with the paper's two pairs.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Draw this many frames after the start-up sweep, print the frame time (median, p95; and
    /// that of the frames drawn while the sweep ran) and exit.
    #[arg(long, value_name = "N")]
    pub bench_frames: Option<usize>,
    /// What the mesh close-up beside the 3D view shows at start (View changes it).
    #[arg(long, value_enum, default_value_t = CloseupArg::Running)]
    pub closeup: CloseupArg,
}

/// `hcr-explorer modes`.
#[derive(Debug, clap::Args)]
pub struct ModesArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Only this pair (default: every pair of the study).
    #[arg(long)]
    pub pair: Option<String>,
    /// List modes up to this frequency, Hz.
    #[arg(long, default_value_t = 30_000.0, allow_negative_numbers = true)]
    pub max_freq: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = ReportFormat::Table)]
    pub format: ReportFormat,
    /// Write to this file instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `hcr-explorer run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// The pair to run (a name from the study, e.g. Standard or HCR).
    #[arg(long)]
    pub pair: String,
    /// Pinion speed, rpm.
    #[arg(long, allow_negative_numbers = true)]
    pub speed: f64,
    /// `csv`: the time history of the recorded window; `json`: the measured steady state.
    #[arg(long, value_enum, default_value_t = RunFormat::Csv)]
    pub format: RunFormat,
    /// With the nonlinear mesh: the steady state reached by a run-up to this speed (`up`, from
    /// the study's lowest sweep speed) or a run-down (`down`, from its highest), and whether the
    /// other one differs (two coexisting steady states). Without it: the orbit found from the
    /// linear mesh's solution.
    #[arg(long, value_enum)]
    pub branch: Option<BranchArg>,
    /// Write to this file instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// A branch of the nonlinear mesh's steady states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BranchArg {
    /// Reached by a run-up in speed.
    Up,
    /// Reached by a run-down.
    Down,
}

/// The pairs and the speed range of `sweep` and `stability`.
#[derive(Debug, clap::Args)]
pub struct RangeArgs {
    /// Only these pairs (repeat the option; default: every pair of the study).
    #[arg(long)]
    pub pair: Vec<String>,
    /// Lowest speed, rpm (default: the study's, 1,000).
    #[arg(long, allow_negative_numbers = true)]
    pub from: Option<f64>,
    /// Highest speed, rpm (default: the study's, 15,000).
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Speed step, rpm (default: the study's, 100).
    #[arg(long, allow_negative_numbers = true)]
    pub step: Option<f64>,
}

/// `hcr-explorer stability`.
#[derive(Debug, clap::Args)]
pub struct StabilityArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Pairs and speeds.
    #[command(flatten)]
    pub range: RangeArgs,
    /// Smallest mesh damping ratio ζ_m.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub zeta_min: f64,
    /// Largest mesh damping ratio ζ_m.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub zeta_max: f64,
    /// Number of damping ratios from zeta-min to zeta-max.
    #[arg(long, default_value_t = 11)]
    pub zeta_count: usize,
    /// Folder for stability.csv and stability_<pair>.png (created if missing).
    #[arg(long, default_value = ".")]
    pub out_dir: PathBuf,
}

/// `hcr-explorer sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Pairs and speeds.
    #[command(flatten)]
    pub range: RangeArgs,
    /// Folder for sweep.csv and the PNG plots (created if missing).
    #[arg(long, value_name = "DIR", default_value = "sweep-output")]
    pub out_dir: PathBuf,
    /// Output format of the report on standard output.
    #[arg(long, value_enum, default_value_t = ReportFormat::Table)]
    pub format: ReportFormat,
    /// Do not draw the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// `hcr-explorer ste`.
#[derive(Debug, clap::Args)]
pub struct SteArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Only these pairs (repeat the option; default: every pair of the study).
    #[arg(long)]
    pub pair: Vec<String>,
    /// Pinion torque, N·m (default: the study's input torque, 200).
    #[arg(long, value_name = "N·m", allow_negative_numbers = true)]
    pub torque: Option<f64>,
    /// Pinion tip relief amount C_a1 along the line of action, µm (overrides the file).
    #[arg(long, value_name = "µm", allow_negative_numbers = true)]
    pub pinion_relief_um: Option<f64>,
    /// Pinion tip relief length L_a1 along the line of action, mm (overrides the file).
    #[arg(long, value_name = "mm", allow_negative_numbers = true)]
    pub pinion_relief_length_mm: Option<f64>,
    /// Gear tip relief amount C_a2, µm (overrides the file).
    #[arg(long, value_name = "µm", allow_negative_numbers = true)]
    pub gear_relief_um: Option<f64>,
    /// Gear tip relief length L_a2, mm (overrides the file).
    #[arg(long, value_name = "mm", allow_negative_numbers = true)]
    pub gear_relief_length_mm: Option<f64>,
    /// Shape of both reliefs (overrides the file).
    #[arg(long, value_enum)]
    pub relief_shape: Option<ShapeArg>,
    /// Output format of the report: an aligned table, JSON, or CSV (the STE and the pair loads
    /// at every position of one mesh cycle).
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Write the report to this file instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also write the Harris map (STE peak to peak and first harmonic against torque, 0 to 2×
    /// the torque, for 11 relief amounts from 0 to 2× the relief) as CSV and PNG to --out-dir.
    #[arg(long)]
    pub map: bool,
    /// Find the relief (amount and length of each tip, linear or parabolic) that minimises the
    /// objective at the torque, report with it, and write its Harris map.
    #[arg(long, alias = "optimize")]
    pub optimise: bool,
    /// What --optimise minimises.
    #[arg(long, value_enum, default_value_t = ObjectiveArg::Pp, requires = "optimise")]
    pub objective: ObjectiveArg,
    /// Largest relief amount --optimise may use, µm (default: 4 × the unmodified mean STE).
    #[arg(
        long,
        value_name = "µm",
        allow_negative_numbers = true,
        requires = "optimise"
    )]
    pub max_relief_um: Option<f64>,
    /// Longest relief --optimise may use, mm (default: half the path of contact).
    #[arg(
        long,
        value_name = "mm",
        allow_negative_numbers = true,
        requires = "optimise"
    )]
    pub max_relief_length_mm: Option<f64>,
    /// Folder for the Harris map's CSV and PNG files (created if missing).
    #[arg(long, value_name = "DIR", default_value = "ste-output")]
    pub out_dir: PathBuf,
}

/// Relief shapes on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ShapeArg {
    /// The gap grows linearly towards the tip.
    Linear,
    /// The gap grows with the square of the distance into the relief.
    Parabolic,
}

/// Objectives of the relief search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveArg {
    /// STE peak to peak.
    Pp,
    /// Amplitude of the STE's first mesh harmonic.
    H1,
}

/// Formats of the modes and sweep reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReportFormat {
    /// Aligned text.
    Table,
    /// JSON.
    Json,
}

/// Formats of `run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RunFormat {
    /// Time history.
    Csv,
    /// Steady-state summary.
    Json,
}

/// Options shared by the commands that read a study.
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    /// Study file (TOML); default: the embedded study with the paper's two pairs.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Root model of the tooth (overrides the file).
    #[arg(long, value_enum)]
    pub root_model: Option<RootModelArg>,
    /// Where u_f of the fillet foundation is measured to (overrides the file).
    #[arg(long, value_enum)]
    pub uf: Option<UfArg>,
    /// How steady states are found (overrides the file): `periodic`, shooting on the reduced
    /// model with Floquet stability (default), or `newmark`, time integration of the full model.
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Contact law of the mesh (overrides the file): `nonlinear`, contact loss and back-side
    /// contact across the backlash (the default), or `linear`, the paper's model (the teeth
    /// never separate).
    #[arg(long, value_enum)]
    pub contact: Option<ContactArg>,
    /// Tip relief of every pair (overrides the file): `file`, the study file's [pair.relief]
    /// (default); `none`, the unmodified involutes; `optimal`, each pair's own relief that
    /// minimises its loaded STE P-P at the study's input torque (as `ste --optimise` finds
    /// it). The dynamics use it with the nonlinear mesh (the default; not with --contact
    /// linear).
    #[arg(long, value_enum)]
    pub relief: Option<ReliefArg>,
}

/// Where the tip relief comes from on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReliefArg {
    /// The study file's [pair.relief].
    File,
    /// No relief.
    None,
    /// Each pair's relief of least STE P-P at the input torque.
    Optimal,
}

/// Mesh contact laws on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ContactArg {
    /// Drive flank, free flight across the backlash, back flank.
    Nonlinear,
    /// F = k δ + c δ̇ always (the paper's model).
    Linear,
}

/// Steady-state methods on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Periodic solution of the reduced model by shooting, Floquet stability (fast, default).
    Periodic,
    /// Newmark integration of the full model until the DMF settles (slow).
    Newmark,
}

/// `hcr-explorer tvms`.
#[derive(Debug, clap::Args)]
pub struct TvmsArgs {
    /// Study and model options.
    #[command(flatten)]
    pub study: StudyArgs,
    /// Output format: an aligned table, JSON statistics, or CSV curves over one mesh cycle.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Write to this file (whole or not at all) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Aligned text table.
    Table,
    /// JSON.
    Json,
    /// CSV.
    Csv,
}

/// Root models on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum RootModelArg {
    /// Trochoidal fillet generated by the rack (default).
    Generated,
    /// The paper's straight neck from r_f to r_b.
    StraightNeck,
    /// Clamped where the involute starts.
    InvoluteClamp,
}

impl From<RootModelArg> for RootModel {
    fn from(a: RootModelArg) -> Self {
        match a {
            RootModelArg::Generated => RootModel::Generated,
            RootModelArg::StraightNeck => RootModel::StraightNeck,
            RootModelArg::InvoluteClamp => RootModel::InvoluteClamp,
        }
    }
}

/// u_f conventions on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum UfArg {
    /// To where the line of action crosses the tooth centreline (default).
    Intersection,
    /// To the height of the contact point.
    ContactHeight,
}

impl From<UfArg> for FoundationUf {
    fn from(a: UfArg) -> Self {
        match a {
            UfArg::Intersection => FoundationUf::Intersection,
            UfArg::ContactHeight => FoundationUf::ContactHeight,
        }
    }
}

impl StudyArgs {
    /// Loads the study and applies the overrides.
    pub fn load(&self) -> anyhow::Result<Study> {
        let mut study = match &self.config {
            Some(path) => Study::from_file(path)?,
            None => Study::embedded_default()?,
        };
        if let Some(r) = self.root_model {
            study.mesh_stiffness.root_model = r.into();
        }
        if let Some(u) = self.uf {
            study.mesh_stiffness.uf = u.into();
        }
        if let Some(c) = self.contact {
            let law = match c {
                ContactArg::Nonlinear => crate::sim::gearbox::ContactLaw::Nonlinear,
                ContactArg::Linear => crate::sim::gearbox::ContactLaw::Linear,
            };
            study = study.with_contact(law);
        }
        if let Some(m) = self.method {
            study.run_settings.method = match m {
                MethodArg::Periodic => SteadyMethod::Periodic,
                MethodArg::Newmark => SteadyMethod::Newmark,
            };
        }
        match self.relief {
            None | Some(ReliefArg::File) => {}
            // The pair as written follows (the explorer's editor shows it, a saved study
            // keeps it).
            Some(ReliefArg::None) => {
                for d in &mut study.designs {
                    d.relief = crate::sim::relief::Relief::NONE;
                    d.config.relief = None;
                }
            }
            Some(ReliefArg::Optimal) => {
                let torque = study.gearbox_config.input_torque_nm;
                for i in 0..study.designs.len() {
                    let d = &study.designs[i];
                    let relief = crate::study::designs::optimal_relief(&study, d, torque)?;
                    study.designs[i].relief = relief;
                    study.designs[i].config.relief =
                        Some(crate::study::ReliefConfig::from_relief(&relief));
                }
            }
        }
        Ok(study)
    }
}
