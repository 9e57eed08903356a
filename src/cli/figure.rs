//! `hcr-explorer figure`: one of the explorer's plots alone, for a report, without a window.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;

use super::args::{FigureArgs, FigurePlot};
use super::check_option;
use crate::output::figures::{self, Curve, Figure, PeriodQuantity, SweepCurve, BASE_SIZE};
use crate::output::plot::{render_png_scaled, render_svg};
use crate::sim::gearbox::sweep;
use crate::study::fields;
use crate::study::{prepare_all, Study};

/// The two formats a figure is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureFormat {
    /// PNG, pixels at the scale.
    Png,
    /// SVG (vector).
    Svg,
}

/// The format `path` asks for by its extension, or the message that names the choices.
pub fn figure_format(path: &Path) -> anyhow::Result<FigureFormat> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(FigureFormat::Png),
        Some("svg") => Ok(FigureFormat::Svg),
        _ => anyhow::bail!(
            "--out = {} must end in .png or .svg (the figure's format)",
            path.display()
        ),
    }
}

/// The figure's bytes in `format` at `scale`.
pub fn figure_bytes(figure: &Figure, format: FigureFormat, scale: f64) -> anyhow::Result<Vec<u8>> {
    let (w, h) = BASE_SIZE;
    Ok(match format {
        FigureFormat::Png => render_png_scaled(&figure.plot, w, h, scale)?,
        FigureFormat::Svg => render_svg(&figure.plot, w, h, scale)?.into_bytes(),
    })
}

/// The CSV beside a figure: FILE.png → FILE.csv.
pub fn csv_beside(path: &Path) -> PathBuf {
    path.with_extension("csv")
}

pub(super) fn figure_cmd(args: &FigureArgs) -> anyhow::Result<ExitCode> {
    let format = figure_format(&args.out)?;
    let scale = check_option("--scale", fields::FIGURE_SCALE, args.scale)?;
    let speed = check_option("--speed", fields::SPEED, args.speed)?;
    let study = args.study.load()?;
    let names: Vec<String> = args.design.iter().cloned().collect();
    let selected = study.select(&names)?;
    let figure = match args.plot {
        FigurePlot::Stiffness => {
            let tvms = selected
                .iter()
                .map(|d| crate::study::designs::tvms(&study, d).with_context(|| d.name.clone()))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let curves: Vec<_> = selected
                .iter()
                .zip(&tvms)
                .map(|(d, t)| Curve {
                    name: &d.name,
                    color: color_of(&study, &d.name),
                    data: t,
                })
                .collect();
            figures::stiffness(&curves)
        }
        FigurePlot::Dmf | FigurePlot::Accel => period_figure(&study, &selected, args, speed)?,
        FigurePlot::Sweep => sweep_figure(&study, &selected)?,
    };
    let bytes = figure_bytes(&figure, format, scale)?;
    let csv = csv_beside(&args.out);
    crate::output::write::write_set(&[
        (args.out.clone(), bytes),
        (csv.clone(), figure.csv.into_bytes()),
    ])?;
    note!("wrote {}", args.out.display());
    note!("wrote {}", csv.display());
    Ok(ExitCode::SUCCESS)
}

/// The colour of a design: its place in the study, as in the window.
fn color_of(study: &Study, name: &str) -> (u8, u8, u8) {
    figures::design_rgb(
        study
            .designs
            .iter()
            .position(|d| d.name == name)
            .unwrap_or(0),
    )
}

/// One steady-state mesh period of each selected design at `speed`.
fn period_figure(
    study: &Study,
    selected: &[&crate::study::Design],
    args: &FigureArgs,
    speed: f64,
) -> anyhow::Result<Figure> {
    let designs = prepare_all(study, selected)?;
    let settings = &study.run_settings;
    let mut histories = Vec::new();
    for d in &designs {
        let reduced = if d.uses_periodic(settings) {
            Some(d.reduced(settings, speed)?)
        } else {
            None
        };
        let (state, history) = d.steady_state(reduced.as_deref(), speed, settings, true)?;
        let history = history
            .ok_or_else(|| anyhow::anyhow!("{}: the steady state kept no time history", d.name))?;
        if let Err(why) = figures::shown_dmf_rms(&state) {
            note!("{} at {speed:.0} rpm: {why}", d.name);
        }
        histories.push(history);
    }
    let channels = designs.first().map_or(&[][..], |d| &d.model.channels[..]);
    let quantity = match args.plot {
        FigurePlot::Accel => {
            let i = match &args.channel {
                None => 0,
                Some(name) => {
                    let wanted: String = name.chars().filter(|c| !c.is_whitespace()).collect();
                    channels
                        .iter()
                        .position(|c| c.label().replace(' ', "").eq_ignore_ascii_case(&wanted))
                        .ok_or_else(|| {
                            anyhow::anyhow!(
                                "--channel = {name} is none of the study's output channels ({})",
                                channels
                                    .iter()
                                    .map(|c| c.label().replace(' ', ""))
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            )
                        })?
                }
            };
            let ch = channels
                .get(i)
                .ok_or_else(|| anyhow::anyhow!("the study has no output channels"))?;
            PeriodQuantity::Acceleration(i, ch)
        }
        _ => PeriodQuantity::MeshForce,
    };
    let curves: Vec<_> = designs
        .iter()
        .zip(&histories)
        .map(|(d, h)| Curve {
            name: &d.name,
            color: color_of(study, &d.name),
            data: h,
        })
        .collect();
    Ok(figures::period(&curves, quantity, speed))
}

/// The study's speed sweep of each selected design.
fn sweep_figure(study: &Study, selected: &[&crate::study::Design]) -> anyhow::Result<Figure> {
    let designs = prepare_all(study, selected)?;
    let speeds = crate::sim::gearbox::speed_grid(
        study.sweep.speed_min_rpm,
        study.sweep.speed_max_rpm,
        study.sweep.speed_step_rpm,
    );
    let (bar, lines) = super::progress("sweep", "runs", speeds.len() * designs.len());
    let results = sweep(&designs, &speeds, &study.run_settings, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        lines.report(done, total);
    });
    bar.finish_and_clear();
    let data: Vec<SweepCurve> = results
        .iter()
        .map(|r| SweepCurve {
            points: speeds
                .iter()
                .zip(&r.points)
                .map(|(s, p)| {
                    (
                        *s,
                        p.as_ref()
                            .map_err(ToString::to_string)
                            .and_then(figures::shown_dmf_rms),
                    )
                })
                .collect(),
        })
        .collect();
    let curves: Vec<_> = results
        .iter()
        .zip(&data)
        .map(|(r, c)| Curve {
            name: &r.name,
            color: color_of(study, &r.name),
            data: c,
        })
        .collect();
    let critical = crate::study::designs::critical_speed_marks(&designs);
    Ok(figures::sweep(&curves, &critical))
}
