//! The command line: `hcr-explorer tvms`, and (with the `gui` feature) the explorer.
//!
//! Arguments are parsed by clap into raw values, then validated into a study and options
//! ("parse, don't validate"); every failure is an error naming the value, never a panic.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};

use crate::io::config::Study;
use crate::io::dynamics_report::{
    history_csv, modes_json, modes_table, run_summary, sweep_csv, sweep_json, sweep_plots,
    sweep_table,
};
use crate::io::plot::render_png;
use crate::io::report::{tvms_csv, tvms_json, tvms_table, PairTvms};
use crate::io::write::write_atomic;
use crate::sim::gearbox::{speed_grid, sweep, GearboxModel, PreparedDesign, SteadyMethod};
use crate::sim::stiffness::{FoundationUf, RootModel};
use crate::sim::tvms::Tvms;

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
    /// Render the explorer without a window (no X server) to a PNG, once at steady state.
    #[cfg(feature = "gui")]
    Screenshot(ScreenshotArgs),
}

/// `hcr-explorer screenshot`.
#[cfg(feature = "gui")]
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
    #[arg(long, default_value_t = 3000.0)]
    pub speed: f64,
    /// Design: a pair of the study (Standard, HCR).
    #[arg(long, default_value = "HCR")]
    pub design: String,
    /// Leave the speed sweep out (the window runs it at start-up; by default the screenshot
    /// waits for it too, a few seconds, so that the sweep plot is filled).
    #[arg(long)]
    pub no_sweep: bool,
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
    #[arg(long, default_value_t = 30_000.0)]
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
    #[arg(long)]
    pub speed: f64,
    /// `csv`: the time history of the recorded window; `json`: the measured steady state.
    #[arg(long, value_enum, default_value_t = RunFormat::Csv)]
    pub format: RunFormat,
    /// Write to this file instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// The pairs and the speed range of `sweep` and `stability`.
#[derive(Debug, clap::Args)]
pub struct RangeArgs {
    /// Only these pairs (repeat the option; default: every pair of the study).
    #[arg(long)]
    pub pair: Vec<String>,
    /// Lowest speed, rpm (default: the study's, 1,000).
    #[arg(long)]
    pub from: Option<f64>,
    /// Highest speed, rpm (default: the study's, 15,000).
    #[arg(long)]
    pub to: Option<f64>,
    /// Speed step, rpm (default: the study's, 100).
    #[arg(long)]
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
    #[arg(long, default_value_t = 0.0)]
    pub zeta_min: f64,
    /// Largest mesh damping ratio ζ_m.
    #[arg(long, default_value_t = 0.1)]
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
        if let Some(m) = self.method {
            study.run_settings.method = match m {
                MethodArg::Periodic => SteadyMethod::Periodic,
                MethodArg::Newmark => SteadyMethod::Newmark,
            };
        }
        Ok(study)
    }
}

/// Parses the arguments and runs the command.
pub fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Tvms(args)) => tvms(&args),
        Some(Command::Modes(args)) => modes(&args),
        Some(Command::Run(args)) => run_one(&args),
        Some(Command::Sweep(args)) => sweep_cmd(&args),
        Some(Command::Stability(args)) => stability_cmd(&args),
        #[cfg(feature = "gui")]
        Some(Command::Screenshot(args)) => screenshot(&args),
        None => open_window(&cli.window),
    }
}

#[cfg(feature = "gui")]
fn check_design(study: &Study, name: &str) -> anyhow::Result<()> {
    if study.pair(name).is_none() {
        anyhow::bail!(unknown_pair(study, name));
    }
    Ok(())
}

#[cfg(feature = "gui")]
fn screenshot(args: &ScreenshotArgs) -> anyhow::Result<ExitCode> {
    check_speed("--speed", args.speed)?;
    if !(64..=8192).contains(&args.width) || !(64..=8192).contains(&args.height) {
        anyhow::bail!(
            "--width {} × --height {} is outside the allowed range [64, 8192] pixels",
            args.width,
            args.height
        );
    }
    let study = args.study.load()?;
    check_design(&study, &args.design)?;
    let app = crate::app::App::new(study, Some(&args.design), args.speed, None)?;
    crate::app::headless::screenshot(app, args.width, args.height, &args.out, !args.no_sweep)?;
    eprintln!("wrote {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}

#[cfg(feature = "gui")]
fn open_window(args: &WindowArgs) -> anyhow::Result<ExitCode> {
    let study = match &args.config {
        Some(p) => Study::from_file(p)?,
        None => Study::embedded_default()?,
    };
    crate::app::window::run(
        |waker| {
            let mut app = crate::app::App::new(study, Some("HCR"), 3000.0, Some(waker))?;
            // The speed sweep of both designs is quick (seconds): run it at once, so that the
            // sweep plot is filled when the window opens.
            app.apply(crate::app::Intent::StartSweep);
            Ok(app)
        },
        args.bench_frames,
    )?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "gui"))]
fn open_window(_args: &WindowArgs) -> anyhow::Result<ExitCode> {
    use clap::CommandFactory;
    eprintln!("this build has no explorer window (built without the `gui` feature); the commands:");
    Cli::command().print_help()?;
    println!();
    Ok(ExitCode::SUCCESS)
}

fn tvms(args: &TvmsArgs) -> anyhow::Result<ExitCode> {
    let study = args.study.load()?;
    let options = study.mesh_stiffness.options();
    let results = study
        .pairs
        .iter()
        .map(|p| {
            PairTvms::compute(p, &options, study.mesh_stiffness.samples_per_cycle)
                .with_context(|| format!("pair \"{}\"", p.name))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let text = match args.format {
        Format::Table => tvms_table(&results, &options),
        Format::Json => tvms_json(&results, &options),
        Format::Csv => tvms_csv(&results)?,
    };
    emit(&text, args.out.as_ref())?;
    Ok(ExitCode::SUCCESS)
}

/// Writes `text` to `out` atomically, or to standard output.
pub fn emit(text: &str, out: Option<&PathBuf>) -> anyhow::Result<()> {
    match out {
        Some(path) => {
            write_atomic(path, text.as_bytes())?;
            eprintln!("wrote {}", path.display());
        }
        None => {
            let mut stdout = std::io::stdout().lock();
            // A closed pipe (`| head`) is not an error worth a message.
            if let Err(e) = stdout.write_all(text.as_bytes()) {
                if e.kind() != std::io::ErrorKind::BrokenPipe {
                    return Err(e.into());
                }
            }
        }
    }
    Ok(())
}

/// Builds the gearbox of `study` for each named pair (all when `names` is empty).
pub fn prepare_designs(study: &Study, names: &[String]) -> anyhow::Result<Vec<PreparedDesign>> {
    let pairs: Vec<&crate::io::config::NamedPair> = if names.is_empty() {
        study.pairs.iter().collect()
    } else {
        names
            .iter()
            .map(|n| study.pair(n).with_context(|| unknown_pair(study, n)))
            .collect::<anyhow::Result<_>>()?
    };
    let options = study.mesh_stiffness.options();
    pairs
        .into_iter()
        .map(|p| {
            let t = Tvms::compute(&p.pair, &options, study.mesh_stiffness.samples_per_cycle)
                .with_context(|| format!("pair \"{}\"", p.name))?;
            let model = GearboxModel::new(&study.gearbox, &p.pair, t.lookup())
                .with_context(|| format!("gearbox with pair \"{}\"", p.name))?;
            PreparedDesign::new(&p.name, model).with_context(|| format!("pair \"{}\"", p.name))
        })
        .collect()
}

fn check_speed(name: &str, v: f64) -> anyhow::Result<()> {
    if v.is_finite() && (10.0..=100_000.0).contains(&v) {
        Ok(())
    } else {
        anyhow::bail!("{name} = {v} rpm is outside the allowed range [10, 100000] rpm")
    }
}

fn modes(args: &ModesArgs) -> anyhow::Result<ExitCode> {
    let study = args.study.load()?;
    let names: Vec<String> = args.pair.iter().cloned().collect();
    let designs = prepare_designs(&study, &names)?;
    let text = match args.format {
        ReportFormat::Table => designs
            .iter()
            .map(|d| modes_table(d, args.max_freq))
            .collect::<Vec<_>>()
            .join("\n"),
        ReportFormat::Json => modes_json(&designs, args.max_freq),
    };
    emit(&text, args.out.as_ref())?;
    Ok(ExitCode::SUCCESS)
}

fn run_one(args: &RunArgs) -> anyhow::Result<ExitCode> {
    check_speed("--speed", args.speed)?;
    let study = args.study.load()?;
    let designs = prepare_designs(&study, std::slice::from_ref(&args.pair))?;
    let d = &designs[0];
    let settings = &study.run_settings;
    let reduced = if d.uses_periodic(settings) {
        Some(d.reduced(settings, args.speed)?)
    } else {
        None
    };
    let (ss, history) = d.steady_state(
        reduced.as_ref(),
        args.speed,
        settings,
        args.format == RunFormat::Csv,
    )?;
    eprint!("{}", run_summary(&d.name, &ss, d.model.static_mesh_force()));
    let text = match (args.format, history) {
        (RunFormat::Csv, Some(h)) => history_csv(&h)?,
        _ => serde_json::to_string_pretty(&ss)? + "\n",
    };
    emit(&text, args.out.as_ref())?;
    Ok(ExitCode::SUCCESS)
}

fn sweep_cmd(args: &SweepArgs) -> anyhow::Result<ExitCode> {
    let study = args.study.load()?;
    let r = &args.range;
    let speeds = speed_range(&study, r.from, r.to, r.step)?;
    let designs = prepare_designs(&study, &args.range.pair)?;
    let total = speeds.len() * designs.len();
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new(total as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} runs, {elapsed_precise} elapsed, ~{eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message("sweep");
    let started = std::time::Instant::now();
    let results = sweep(&designs, &speeds, &study.run_settings, &|done, _| {
        bar.set_position(done as u64)
    });
    bar.finish_and_clear();
    eprintln!(
        "swept {} speeds × {} designs in {:.1} s",
        speeds.len(),
        designs.len(),
        started.elapsed().as_secs_f64()
    );
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("cannot create {}", args.out_dir.display()))?;
    let csv_path = args.out_dir.join("sweep.csv");
    write_atomic(&csv_path, sweep_csv(&results)?.as_bytes())?;
    eprintln!("wrote {}", csv_path.display());
    if !args.no_plots {
        for (name, plot) in sweep_plots(&results, &designs) {
            let path = args.out_dir.join(name);
            write_atomic(&path, &render_png(&plot, 1100, 650)?)?;
            eprintln!("wrote {}", path.display());
        }
    }
    let text = match args.format {
        ReportFormat::Table => sweep_table(&results, &speeds, &designs),
        ReportFormat::Json => sweep_json(&results, &designs),
    };
    emit(&text, None)?;
    Ok(ExitCode::SUCCESS)
}

fn speed_range(
    study: &Study,
    from: Option<f64>,
    to: Option<f64>,
    step: Option<f64>,
) -> anyhow::Result<Vec<f64>> {
    let from = from.unwrap_or(study.sweep.speed_min_rpm);
    let to = to.unwrap_or(study.sweep.speed_max_rpm);
    let step = step.unwrap_or(study.sweep.speed_step_rpm);
    check_speed("--from", from)?;
    check_speed("--to", to)?;
    if to < from {
        anyhow::bail!("--to = {to} rpm must not be below --from = {from} rpm");
    }
    if !(step.is_finite() && step >= 1.0) {
        anyhow::bail!(
            "--step = {step} rpm is outside the allowed range [1, {}] rpm",
            (to - from).max(1.0)
        );
    }
    Ok(speed_grid(from, to, step))
}

fn stability_cmd(args: &StabilityArgs) -> anyhow::Result<ExitCode> {
    use crate::io::stability_report::{stability_csv, stability_png};
    use crate::sim::gearbox::stability::stability_chart;
    let study = args.study.load()?;
    let r = &args.range;
    let speeds = speed_range(&study, r.from, r.to, r.step)?;
    if speeds.len() < 2 {
        anyhow::bail!(
            "the speed range gives {} speed(s); a map needs at least 2",
            speeds.len()
        );
    }
    for (name, v) in [("--zeta-min", args.zeta_min), ("--zeta-max", args.zeta_max)] {
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            anyhow::bail!("{name} = {v} is outside the allowed range [0, 1]");
        }
    }
    if args.zeta_max < args.zeta_min {
        anyhow::bail!(
            "--zeta-max = {} must not be below --zeta-min = {}",
            args.zeta_max,
            args.zeta_min
        );
    }
    if !(1..=201).contains(&args.zeta_count) {
        anyhow::bail!(
            "--zeta-count = {} is outside the allowed range [1, 201]",
            args.zeta_count
        );
    }
    let n = args.zeta_count;
    let zetas: Vec<f64> = (0..n)
        .map(|i| {
            if n == 1 {
                args.zeta_min
            } else {
                args.zeta_min + (args.zeta_max - args.zeta_min) * i as f64 / (n - 1) as f64
            }
        })
        .collect();
    let pairs: Vec<&crate::io::config::NamedPair> = if args.range.pair.is_empty() {
        study.pairs.iter().collect()
    } else {
        args.range
            .pair
            .iter()
            .map(|n| study.pair(n).with_context(|| unknown_pair(&study, n)))
            .collect::<anyhow::Result<_>>()?
    };
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("cannot create {}", args.out_dir.display()))?;
    let options = study.mesh_stiffness.options();
    let started = std::time::Instant::now();
    let mut charts = Vec::new();
    for p in pairs {
        let t = Tvms::compute(&p.pair, &options, study.mesh_stiffness.samples_per_cycle)
            .with_context(|| format!("pair \"{}\"", p.name))?;
        let chart = stability_chart(
            &p.name,
            &study.gearbox,
            &p.pair,
            &t.lookup(),
            &speeds,
            &zetas,
            &study.run_settings,
            &|done, total| eprint!("\r{}: {done}/{total} damping ratios", p.name),
        )
        .with_context(|| format!("stability of pair \"{}\"", p.name))?;
        eprintln!();
        let png = args
            .out_dir
            .join(format!("stability_{}.png", file_stem(&p.name)));
        write_atomic(&png, &stability_png(&chart, 1100, 600)?)?;
        eprintln!("wrote {}", png.display());
        println!(
            "{}: {} of {} (speed, ζ_m) points unstable",
            p.name,
            chart.unstable_points(),
            speeds.len() * zetas.len()
        );
        charts.push(chart);
    }
    let csv_path = args.out_dir.join("stability.csv");
    write_atomic(&csv_path, stability_csv(&charts)?.as_bytes())?;
    eprintln!(
        "wrote {} ({:.1} s)",
        csv_path.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// A design name as a file name part (letters, digits, '-' and '_'; others become '_').
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The message for a pair name the study does not have.
fn unknown_pair(study: &Study, name: &str) -> String {
    let names: Vec<&str> = study.pairs.iter().map(|p| p.name.as_str()).collect();
    format!(
        "no pair named \"{name}\" in the study; its pairs are: {}",
        names.join(", ")
    )
}
