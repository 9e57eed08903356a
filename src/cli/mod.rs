//! The command line's commands: `tvms`, `modes`, `run`, `sweep`, `stability`, `ste`, `map`,
//! `figure`, and their reports. The explorer's window and screenshot are launched by the binary (`src/main.rs`):
//! the command line and the explorer both stand on the study layer and neither imports the
//! other.
//!
//! Arguments are parsed by clap into raw values ([`args`]), then checked against the field
//! table ([`crate::study::fields`]) and validated into a study and options ("parse, don't
//! validate"); every failure is an error naming the value, never a panic.

/// `eprintln!` that never panics: a closed or full standard error loses the line, not the run
/// (its files are still written).
macro_rules! note {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// `eprint!` (no newline: a progress line that redraws itself) that never panics.
macro_rules! note_inline {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stderr(), $($t)*);
    }};
}

/// `println!` that never panics: output piped into `head` ends early without stopping the
/// command from writing its files.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

pub mod args;
pub mod figure;
pub mod map_report;
pub mod modes_report;
pub mod stability_report;
pub mod ste_report;
pub mod sweep_report;
pub mod tvms_report;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;

pub use args::{Cli, Command};
use args::{Format, ReportFormat};
use args::{ModesArgs, RangeArgs, RunArgs, RunFormat, StabilityArgs, SweepArgs, TvmsArgs};

use crate::output::plot::render_png;
use crate::output::write::write_atomic;
use crate::sim::gearbox::{speed_grid, sweep};
use crate::study::fields::{self, Field};
use crate::study::{prepare_all, Study};
use modes_report::{modes_json, modes_table};
use sweep_report::{
    history_csv, run_summary, steady_json, sweep_csv, sweep_json, sweep_plots, sweep_table,
};
use tvms_report::{tvms_csv, tvms_json, tvms_table, PairTvms};

/// Runs a command (every one but the explorer's window and screenshot).
pub fn run(command: &Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Tvms(args) => tvms(args),
        Command::Modes(args) => modes(args),
        Command::Run(args) => run_one(args),
        Command::Sweep(args) => sweep_cmd(args),
        Command::Stability(args) => stability_cmd(args),
        Command::Ste(args) => ste_report::ste_cmd(args),
        Command::Map(args) => map_report::map_cmd(args),
        Command::Figure(args) => figure::figure_cmd(args),
        Command::Screenshot(_) => {
            anyhow::bail!("the screenshot is rendered by the explorer, not the command line")
        }
    }
}

/// `value` of the command-line option `option` checked against `field` (the message names
/// the option: "--speed = -5 is outside the allowed range [10, 100000] rpm").
pub fn check_option(option: &'static str, field: Field, value: f64) -> anyhow::Result<f64> {
    Ok(field.keyed(option).check(value)?)
}

fn tvms(args: &TvmsArgs) -> anyhow::Result<ExitCode> {
    let study = args.study.load()?;
    let options = study.mesh_stiffness.options();
    let results = study
        .designs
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
            note!("wrote {}", path.display());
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

fn modes(args: &ModesArgs) -> anyhow::Result<ExitCode> {
    let study = args.study.load()?;
    let max_freq = check_option("--max-freq", fields::MAX_FREQUENCY, args.max_freq)?;
    let names: Vec<String> = args.pair.iter().cloned().collect();
    let designs = prepare_all(&study, &study.select(&names)?)?;
    let text = match args.format {
        ReportFormat::Table => designs
            .iter()
            .map(|d| modes_table(d, max_freq))
            .collect::<Vec<_>>()
            .join("\n"),
        ReportFormat::Json => modes_json(&designs, max_freq),
    };
    emit(&text, args.out.as_ref())?;
    Ok(ExitCode::SUCCESS)
}

fn run_one(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let speed = check_option("--speed", fields::SPEED, args.speed)?;
    let study = args.study.load()?;
    let selected = study.select(std::slice::from_ref(&args.pair))?;
    note_relief_in_dynamics(&study, &selected);
    let designs = prepare_all(&study, &selected)?;
    let d = &designs[0];
    let settings = &study.run_settings;
    let reduced = if d.uses_periodic(settings) {
        Some(d.reduced(settings, speed)?)
    } else {
        None
    };
    let record = args.format == RunFormat::Csv;
    let nonlinear = d.uses_periodic(settings)
        && d.model.spec.contact == crate::sim::gearbox::ContactLaw::Nonlinear;
    let (ss, history) = match (args.branch, nonlinear, &reduced) {
        (Some(b), true, Some(red)) => {
            let (state, note) = branch_run(&study, d, red, speed, b, record)?;
            note!("{note}");
            state
        }
        (Some(_), _, _) => anyhow::bail!(
            "--branch needs the nonlinear mesh on the periodic solver (--contact nonlinear)"
        ),
        _ => d.steady_state(reduced.as_deref(), speed, settings, record)?,
    };
    let channels = &d.model.channels;
    note_inline!(
        "{}",
        run_summary(&d.name, &ss, d.model.static_mesh_force(), channels)
    );
    if !d.uses_periodic(settings) {
        if let Some(n) = newmark_against_floquet(d, settings, speed, &ss) {
            note!("{n}");
        }
    }
    let text = match (args.format, history) {
        (RunFormat::Csv, Some(h)) => history_csv(&h, channels)?,
        _ => serde_json::to_string_pretty(&steady_json(&ss, channels))? + "\n",
    };
    emit(&text, args.out.as_ref())?;
    Ok(ExitCode::SUCCESS)
}

/// The steady state at `speed` on branch `b` of the nonlinear mesh (the run-up from the study's
/// lowest sweep speed, or the run-down from its highest, at the study's step), with a line that
/// says whether the other branch ends on a different stable steady state.
fn branch_run(
    study: &Study,
    d: &crate::sim::gearbox::PreparedDesign,
    red: &crate::sim::gearbox::ReducedModel,
    speed: f64,
    b: args::BranchArg,
    record: bool,
) -> anyhow::Result<(
    (
        crate::sim::gearbox::SteadyState,
        Option<crate::sim::gearbox::History>,
    ),
    String,
)> {
    use crate::sim::gearbox::continuation::{follow_with, Branch, BranchPoint};
    let settings = &study.run_settings;
    let step = study.sweep.speed_step_rpm;
    let mut up: Vec<f64> = speed_grid(study.sweep.speed_min_rpm.min(speed), speed, step)
        .into_iter()
        .filter(|s| *s < speed - 1e-6)
        .collect();
    up.push(speed);
    let mut down = vec![speed];
    down.extend(
        speed_grid(speed, study.sweep.speed_max_rpm.max(speed), step)
            .into_iter()
            .filter(|s| *s > speed + 1e-6),
    );
    note!(
        "following the run-up ({} speeds from {:.0} rpm) and the run-down ({} speeds from {:.0} rpm) to {speed:.0} rpm",
        up.len(),
        up[0],
        down.len(),
        down[down.len() - 1]
    );
    let never = || false;
    let mut quiet = |_: usize, _: &BranchPoint| {};
    // The orbits at the end of each branch only (no fold checks: they change jump flags).
    let up_end = follow_with(d, &up, settings, Branch::Up, &never, &mut quiet, false).pop();
    let down_end = follow_with(d, &down, settings, Branch::Down, &never, &mut quiet, false)
        .into_iter()
        .next();
    let (chosen, other) = match b {
        args::BranchArg::Up => (up_end, down_end),
        args::BranchArg::Down => (down_end, up_end),
    };
    let chosen = chosen.ok_or_else(|| anyhow::anyhow!("no speed to follow"))?;
    let state = chosen.state.clone()?;
    let stable = |p: &BranchPoint| p.is_stable();
    let note = match &other {
        Some(o) if stable(&chosen) && stable(o) => {
            let (a, c) = (
                state.dmf.rms,
                o.state.as_ref().map_or(f64::NAN, |s| s.dmf.rms),
            );
            if crate::sim::gearbox::continuation::DIFFERENT * a.abs().max(c.abs()) < (a - c).abs() {
                format!(
                    "two stable steady states coexist at {speed:.0} rpm: DMF RMS {a:.1} N on this branch, {c:.1} N on the other (--branch {})",
                    match b {
                        args::BranchArg::Up => "down",
                        args::BranchArg::Down => "up",
                    }
                )
            } else {
                format!("the run-up and the run-down reach the same steady state at {speed:.0} rpm")
            }
        }
        _ if !stable(&chosen) => format!(
            "no stable periodic orbit on this branch at {speed:.0} rpm: the numbers describe an orbit the gearbox leaves"
        ),
        _ => "the other branch has no stable periodic orbit here".to_string(),
    };
    // The recorded period: the orbit again from its start (one Newton iteration).
    let out = if record && !chosen.z0.is_empty() {
        let s = crate::sim::gearbox::nonlinear::nonlinear_steady_state(
            red,
            &d.modes,
            speed,
            settings,
            Some(&chosen.z0),
            true,
        )?;
        (s.state, s.history)
    } else {
        (state, None)
    };
    Ok((out, note))
}

fn sweep_cmd(args: &SweepArgs) -> anyhow::Result<ExitCode> {
    let study = args.study.load()?;
    let speeds = speed_range(&study, &args.range)?;
    let selected = study.select(&args.range.pair)?;
    note_relief_in_dynamics(&study, &selected);
    let designs = prepare_all(&study, &selected)?;
    let total = speeds.len() * designs.len();
    let (bar, lines) = progress("sweep", "runs", total);
    let started = std::time::Instant::now();
    let results = sweep(&designs, &speeds, &study.run_settings, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        lines.report(done, total);
    });
    // With the nonlinear mesh, the paper's linear one beside it (dashed in the plots).
    let linear = results.iter().any(|r| r.branches.is_some()).then(|| {
        let lin: Vec<_> = designs
            .iter()
            .map(|d| {
                let mut d = d.clone();
                d.model.spec.contact = crate::sim::gearbox::ContactLaw::Linear;
                d
            })
            .collect();
        sweep(&lin, &speeds, &study.run_settings, &|_, _| {})
    });
    let linear = linear.as_deref();
    bar.finish_and_clear();
    note!(
        "swept {} speeds × {} designs in {:.1} s",
        speeds.len(),
        designs.len(),
        started.elapsed().as_secs_f64()
    );
    // Held until the files are written: a second run into the same folder is refused.
    let _claim = crate::output::write::claim_dir(&args.out_dir)?;
    // The CSV and its plots appear together or not at all.
    let mut files = vec![(
        args.out_dir.join("sweep.csv"),
        sweep_csv(&results, linear, &designs)?.into_bytes(),
    )];
    if !args.no_plots {
        for (name, plot) in sweep_plots(&results, linear, &designs) {
            files.push((args.out_dir.join(name), render_png(&plot, 1100, 650)?));
        }
    }
    crate::output::write::write_set(&files)?;
    for (path, _) in &files {
        note!("wrote {}", path.display());
    }
    let text = match args.format {
        ReportFormat::Table => sweep_table(&results, linear, &speeds, &designs, &study),
        ReportFormat::Json => sweep_json(&results, linear, &designs, &study),
    };
    emit(&text, None)?;
    Ok(ExitCode::SUCCESS)
}

/// The speeds of `--from`, `--to`, `--step` (or the study's `[sweep]`), checked.
fn speed_range(study: &Study, r: &RangeArgs) -> anyhow::Result<Vec<f64>> {
    let from = check_option(
        "--from",
        fields::SPEED,
        r.from.unwrap_or(study.sweep.speed_min_rpm),
    )?;
    let to = r.to.unwrap_or(study.sweep.speed_max_rpm);
    let to = fields::SPEED
        .keyed("--to")
        .check_within(to, from, f64::INFINITY)?;
    let step = check_option(
        "--step",
        fields::SPEED_STEP,
        r.step.unwrap_or(study.sweep.speed_step_rpm),
    )?;
    Ok(speed_grid(from, to, step))
}

fn stability_cmd(args: &StabilityArgs) -> anyhow::Result<ExitCode> {
    use crate::sim::gearbox::stability::stability_chart;
    use stability_report::{stability_csv, stability_png};
    let study = args.study.load()?;
    let speeds = speed_range(&study, &args.range)?;
    if speeds.len() < 2 {
        anyhow::bail!(
            "the speed range gives {} speed(s); a map needs at least 2",
            speeds.len()
        );
    }
    let zeta_min = check_option("--zeta-min", fields::ZETA, args.zeta_min)?;
    let zeta_max =
        fields::ZETA
            .keyed("--zeta-max")
            .check_within(args.zeta_max, zeta_min, f64::INFINITY)?;
    let n = check_option("--zeta-count", fields::ZETA_COUNT, args.zeta_count as f64)? as usize;
    let zetas: Vec<f64> = (0..n)
        .map(|i| {
            if n == 1 {
                zeta_min
            } else {
                zeta_min + (zeta_max - zeta_min) * i as f64 / (n - 1) as f64
            }
        })
        .collect();
    let designs = study.select(&args.range.pair)?;
    note_relief_in_dynamics(&study, &designs);
    // Held until the files are written: a second run into the same folder is refused.
    let _claim = crate::output::write::claim_dir(&args.out_dir)?;
    let started = std::time::Instant::now();
    let mut charts = Vec::new();
    let mut files = Vec::new();
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    for p in designs {
        let t = crate::study::designs::tvms(&study, p)?;
        let lines = ProgressLines::new(
            format!("stability of {}", p.name),
            "damping ratios",
            !terminal,
        );
        let chart = stability_chart(
            &p.name,
            &study.gearbox,
            &p.pair,
            &if p.relief.is_none() {
                t.lookup()
            } else {
                t.lookup_with_relief(&p.relief)
            },
            &speeds,
            &zetas,
            &study.run_settings,
            &|done, total| {
                if terminal {
                    note_inline!("\r{}: {done}/{total} damping ratios", p.name);
                } else {
                    lines.report(done, total);
                }
            },
        )
        .with_context(|| format!("stability of pair \"{}\"", p.name))?;
        if terminal {
            note!();
        }
        let png = args
            .out_dir
            .join(format!("stability_{}.png", file_stem(&p.name)));
        files.push((png, stability_png(&chart, 1100, 600)?));
        match chart.contact {
            crate::sim::gearbox::ContactLaw::Linear => say!(
                "{}: {} of {} (speed, ζ_m) points unstable (linear mesh)",
                p.name,
                chart.unstable_points(),
                speeds.len() * zetas.len()
            ),
            crate::sim::gearbox::ContactLaw::Nonlinear => say!(
                "{}: {} of {} (speed, ζ_m) points unstable on the up-sweep orbit (nonlinear mesh); \
                 teeth separate at {}; no orbit found at {}",
                p.name,
                chart.unstable_points(),
                speeds.len() * zetas.len(),
                chart.separating_points(),
                chart.missing_points()
            ),
        }
        charts.push(chart);
    }
    // The charts and their CSV appear together or not at all.
    files.push((
        args.out_dir.join("stability.csv"),
        stability_csv(&charts)?.into_bytes(),
    ));
    crate::output::write::write_set(&files)?;
    for (path, _) in &files {
        note!("wrote {}", path.display());
    }
    note!("{:.1} s", started.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

/// The progress of `total` pieces of work (`unit`: "runs", "cells"): a bar on a terminal's
/// standard error; without a terminal (a log, a pipe) a line at each tenth of the work instead.
pub(crate) fn progress(
    what: &'static str,
    unit: &'static str,
    total: usize,
) -> (indicatif::ProgressBar, ProgressLines) {
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = if terminal {
        indicatif::ProgressBar::new(total as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{elapsed_precise}} elapsed, ~{{eta}} left"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(what);
    (bar, ProgressLines::new(what, unit, !terminal))
}

/// Progress as lines on a standard error that is not a terminal: one at each tenth of the
/// work, with the time so far.
pub(crate) struct ProgressLines {
    what: String,
    unit: &'static str,
    on: bool,
    tenths: std::sync::atomic::AtomicUsize,
    started: std::time::Instant,
}

impl ProgressLines {
    pub(crate) fn new(what: impl Into<String>, unit: &'static str, on: bool) -> Self {
        Self {
            what: what.into(),
            unit,
            on,
            tenths: std::sync::atomic::AtomicUsize::new(0),
            started: std::time::Instant::now(),
        }
    }

    /// `done` of `total` finished (called from any thread).
    pub(crate) fn report(&self, done: usize, total: usize) {
        if !self.on || total == 0 {
            return;
        }
        let tenth = (10 * done / total).min(10);
        let before = self
            .tenths
            .fetch_max(tenth, std::sync::atomic::Ordering::Relaxed);
        if tenth > before {
            note!(
                "{}: {done}/{total} {} ({} %), {:.1} s",
                self.what,
                self.unit,
                100 * done / total,
                self.started.elapsed().as_secs_f64()
            );
        }
    }
}

/// The Newmark path stops when two blocks of its response agree, which a slowly growing response
/// (the drivetrain torsion mode has ζ ≈ 0.002) can do: where it says "converged", the periodic
/// solver's Floquet multipliers at the same speed are checked, and a disagreement is said.
fn newmark_against_floquet(
    d: &crate::sim::gearbox::PreparedDesign,
    settings: &crate::sim::gearbox::RunSettings,
    speed: f64,
    ss: &crate::sim::gearbox::SteadyState,
) -> Option<String> {
    use crate::sim::gearbox::{RunStatus, SteadyMethod};
    if ss.status != RunStatus::Converged {
        return None;
    }
    let mut periodic = *settings;
    periodic.method = SteadyMethod::Periodic;
    periodic.newmark = crate::sim::gearbox::NewmarkParams::AVERAGE_ACCELERATION;
    let verdict = d
        .reduced(&periodic, speed)
        .and_then(|red| d.steady_state(Some(&red), speed, &periodic, false));
    match verdict.map(|(s, _)| s.floquet) {
        Ok(Some(f)) if f.max_multiplier > 1.0 => Some(format!(
            "note: the Floquet multipliers at {speed:.0} rpm say no steady state exists (largest |μ| = {:.6}, {}, growth rate {:+.2} 1/s): the Newmark run's two blocks agreed, but its response grows slowly; the numbers above are a window of it, not a steady state",
            f.max_multiplier,
            f.mode,
            f.growth_rate_per_s
        )),
        Ok(_) => None,
        Err(e) => Some(format!(
            "note: the Floquet check at {speed:.0} rpm failed ({e}): the Newmark result stands unchecked"
        )),
    }
}

/// Says, once per design with tip relief, whether the dynamics of this run carry it: the
/// per-pair mesh law sits on the nonlinear mesh (docs/nonlinear.md).
fn note_relief_in_dynamics(study: &Study, designs: &[&crate::study::Design]) {
    use crate::sim::gearbox::ContactLaw;
    for d in designs.iter().filter(|d| !d.relief.is_none()) {
        let r = &d.relief;
        let what = format!(
            "pinion {:.2} µm over {:.3} mm, gear {:.2} µm over {:.3} mm, {}",
            r.pinion.amount * 1e6,
            r.pinion.length * 1e3,
            r.gear.amount * 1e6,
            r.gear.length * 1e3,
            r.shape.name()
        );
        let how = match study.gearbox.contact {
            ContactLaw::Linear => {
                "not in these dynamics: the linear mesh runs the unmodified involutes (tip relief enters with --contact nonlinear)"
            }
            ContactLaw::Nonlinear => {
                "in the dynamics: each pair is loaded only where its gap is closed"
            }
        };
        note!("note: pair \"{}\": tip relief ({what}) {how}", d.name);
    }
}

/// A design name as a file name part (letters, digits, '-' and '_'; others become '_').
pub fn file_stem(name: &str) -> String {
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

/// The study of `config` (or the embedded default).
pub fn load_study(config: Option<&Path>) -> anyhow::Result<Study> {
    Ok(match config {
        Some(path) => Study::from_file(path)?,
        None => Study::embedded_default()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--relief optimal` and `--relief none` change the pairs as written too: the explorer's
    /// editor shows those (it once showed no relief beside loaded contacts that had one).
    #[test]
    fn a_relief_override_is_in_the_pair_as_written() {
        #[derive(clap::Parser)]
        struct Args {
            #[command(flatten)]
            study: args::StudyArgs,
        }
        use clap::Parser;
        let optimal = Args::parse_from(["test", "--relief", "optimal"])
            .study
            .load()
            .expect("study");
        for d in &optimal.designs {
            assert!(d.relief.pinion.amount > 0.0, "{}: a relief found", d.name);
            let written = d.config.relief.as_ref().expect("written");
            let path_mm = (d.pair.path_end - d.pair.path_start) * 1e3;
            let back = written.to_relief(path_mm).expect("valid");
            for (a, b) in [
                (back.pinion.amount, d.relief.pinion.amount),
                (back.pinion.length, d.relief.pinion.length),
                (back.gear.amount, d.relief.gear.amount),
                (back.gear.length, d.relief.gear.length),
            ] {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1e-9),
                    "{}: {a} vs {b}",
                    d.name
                );
            }
        }
        let none = Args::parse_from(["test", "--relief", "none"])
            .study
            .load()
            .expect("study");
        assert!(none.designs.iter().all(|d| d.config.relief.is_none()));
    }

    #[test]
    fn a_converged_newmark_run_at_an_unstable_speed_is_flagged() {
        // Standard at 10,300 rpm: the Newmark run's stopping rule says "converged" after
        // 10,944 mesh periods (its blocks agree while the response grows at 0.44 1/s); the
        // Floquet multipliers say no steady state exists. At 3,000 rpm both agree. The paper's
        // linear mesh, as the Newmark run and the stability verdict compared here are.
        let study = Study::embedded_default()
            .expect("study")
            .with_contact(crate::sim::gearbox::ContactLaw::Linear);
        let design = study.design("Standard").expect("Standard");
        let d = crate::study::designs::prepare(&study, design).expect("design");
        let mut settings = study.run_settings;
        settings.method = crate::sim::gearbox::SteadyMethod::Newmark;
        let converged = |rpm: f64| {
            let red = d.reduced(&study.run_settings, rpm).expect("reduced");
            let (mut s, _) = d
                .steady_state(Some(&red), rpm, &study.run_settings, false)
                .expect("steady state");
            // As the Newmark path reports it: converged, no multipliers.
            s.status = crate::sim::gearbox::RunStatus::Converged;
            s.floquet = None;
            s
        };
        let note = newmark_against_floquet(&d, &settings, 10300.0, &converged(10300.0));
        assert!(
            note.as_deref()
                .is_some_and(|n| n.contains("no steady state exists")),
            "{note:?}"
        );
        assert_eq!(
            newmark_against_floquet(&d, &settings, 3000.0, &converged(3000.0)),
            None
        );
    }
}
