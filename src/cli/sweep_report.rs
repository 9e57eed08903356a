//! Reports of the dynamics at one speed and over a sweep: a run's summary and time history, the
//! sweep's tables (the paper's Tables 3–5 beside ours), CSV, JSON and plots.
//!
//! Designs are found by their role and name, never by position: the paper's rows go beside the
//! design that stands for that paper design, and reductions are against the baseline (the
//! paper's standard design, else the first). Output channels (the measurement points'
//! accelerations) come from the model: every column, key and label is made from its list.

use std::fmt::Write as _;

use crate::output::plot::{Arrow, LinePlot, Series};
use crate::sim::gearbox::nonlinear::{LongRun, Periodicity};
use crate::sim::gearbox::{
    Channel, DesignSweep, History, PreparedDesign, RunStatus, SimError, SteadyState,
};
use crate::study::designs::critical_speeds;
use crate::study::paper::{PaperTable, Quantity, TABLES};
use crate::study::{PaperRole, Study};
use crate::units::{m_to_mm, percent_difference};

use super::modes_report::pct;

/// A one-paragraph summary of a run (`channels`: the model's output channels).
pub fn run_summary(
    design: &str,
    s: &SteadyState,
    static_force: f64,
    channels: &[Channel],
) -> String {
    let mut out = String::new();
    match &s.floquet {
        Some(f) => {
            let _ = writeln!(
                out,
                "{design} at {:.0} rpm: {}; periodic steady state by shooting ({} steps per mesh \
                 period)",
                s.speed_rpm,
                s.status_text(),
                s.steps_per_period,
            );
            let _ = writeln!(
                out,
                "  largest Floquet multiplier |μ| = {:.6} ({}), growth rate {:+.2} 1/s{}",
                f.max_multiplier,
                f.mode,
                f.growth_rate_per_s,
                if f.max_multiplier > 1.0 {
                    ": no steady state exists, the numbers below describe an orbit the system leaves"
                } else {
                    ""
                }
            );
            if let Some(c) = &s.contact {
                let _ = writeln!(
                    out,
                    "  nonlinear mesh: free flight {} of the period, back-side contact {}, {} back-side impact(s) per period ({} Newton iterations)",
                    pct(c.free_fraction),
                    pct(c.back_fraction),
                    c.back_impacts,
                    c.newton_iterations
                );
                if c.pair_events > 0 {
                    let _ = writeln!(
                        out,
                        "  tip relief: a pair takes up or gives off load {} time(s) per period where its gap closes or opens",
                        c.pair_events
                    );
                }
            }
        }
        None => {
            let _ = writeln!(
                out,
                "{design} at {:.0} rpm: {} after {} mesh periods of Newmark ({} steps per \
                 period); window {} periods",
                s.speed_rpm,
                s.status_text(),
                s.periods,
                s.steps_per_period,
                s.window_periods
            );
        }
    }
    let _ = writeln!(
        out,
        "  mean mesh force {:.1} N (static {:.1} N); DMF RMS {:.1} N, P-P {:.1} N",
        s.mean_force, static_force, s.dmf.rms, s.dmf.pp
    );
    for (c, a) in channels.iter().zip(&s.accel) {
        let _ = writeln!(
            out,
            "  {}: RMS {:.3} P-P {:.3} {}",
            c.label(),
            a.rms,
            a.pp,
            Channel::UNIT
        );
    }
    if s.separated_steps > 0 && s.contact.is_none() {
        let _ = writeln!(
            out,
            "  tooth separation (F_m < 0) in {} of {} steps of the window: the linear result is not physical there",
            s.separated_steps, s.window_steps
        );
    }
    out
}

/// The column of a channel in CSV files: `m1_x_m_s2`.
fn channel_column(c: &Channel, suffix: &str) -> String {
    format!("{}{suffix}_m_s2", c.key())
}

/// The time history of a run's window as CSV, units in the header.
pub fn history_csv(h: &History, channels: &[Channel]) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec![
        "t_s".to_string(),
        "delta_um".into(),
        "k_n_per_m".into(),
        "mesh_force_n".into(),
        "dmf_n".into(),
    ];
    header.extend(channels.iter().map(|c| channel_column(c, "")));
    w.write_record(&header)?;
    // DMF about the time mean (the rows are not equally spaced: two share each jump's time).
    let mean = h.mean_force();
    for i in 0..h.t.len() {
        let mut rec = vec![
            format!("{:.12e}", h.t[i]),
            format!("{:.6}", m_to_mm(h.delta[i]) * 1e3),
            format!("{:.1}", h.stiffness[i]),
            format!("{:.3}", h.force[i]),
            format!("{:.3}", h.force[i] - mean),
        ];
        rec.extend(h.channels.iter().map(|c| format!("{:.5}", c[i])));
        w.write_record(&rec)?;
    }
    crate::output::write::csv_text(w)
}

/// A steady state as JSON, its channels keyed by name (`"m1_x": {"rms", "pp"}`).
pub fn steady_json(s: &SteadyState, channels: &[Channel]) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap_or_default();
    let accel: serde_json::Map<String, serde_json::Value> = channels
        .iter()
        .zip(&s.accel)
        .map(|(c, a)| (c.key(), serde_json::json!({ "rms": a.rms, "pp": a.pp })))
        .collect();
    if let Some(o) = v.as_object_mut() {
        o.insert("accel".into(), serde_json::Value::Object(accel));
        o.insert("accel_unit".into(), serde_json::json!(Channel::UNIT));
    }
    v
}

/// One design of a sweep with what the reports need of it.
struct Row<'a> {
    sweep: &'a DesignSweep,
    design: &'a PreparedDesign,
    role: Option<PaperRole>,
    /// The linear mesh's sweep of the same design, beside a nonlinear one.
    linear: Option<&'a DesignSweep>,
}

impl Row<'_> {
    fn at(&self, speeds: &[f64], rpm: f64) -> Option<&SteadyState> {
        let i = speeds.iter().position(|s| (s - rpm).abs() < 1e-6)?;
        self.sweep.points.get(i)?.as_ref().ok()
    }

    /// The long run where neither branch has a stable periodic orbit at `rpm`.
    fn long_run(&self, speeds: &[f64], rpm: f64) -> Option<LongRun> {
        let i = speeds.iter().position(|s| (s - rpm).abs() < 1e-6)?;
        let b = self.sweep.branches.as_ref()?;
        b.up.get(i)?.long_run.or(b.down.get(i)?.long_run)
    }

    fn label(&self) -> String {
        match self.role {
            Some(r) if !r.name().eq_ignore_ascii_case(&self.sweep.name) => {
                format!("{} (paper: {})", self.sweep.name, r.name())
            }
            _ => self.sweep.name.clone(),
        }
    }
}

fn rows<'a>(
    sweeps: &'a [DesignSweep],
    linear: Option<&'a [DesignSweep]>,
    designs: &'a [PreparedDesign],
    study: &Study,
) -> Vec<Row<'a>> {
    sweeps
        .iter()
        .zip(designs)
        .map(|(sweep, design)| Row {
            sweep,
            design,
            role: study.design(&sweep.name).and_then(|d| d.role),
            linear: linear.and_then(|l| l.iter().find(|x| x.name == sweep.name)),
        })
        .collect()
}

/// Reads (RMS, P-P) of one quantity off a steady state.
type Reading = Box<dyn Fn(&SteadyState) -> (f64, f64)>;

/// How a table reads our value: the DMF, or a channel of the model.
fn measure(q: Quantity, channels: &[Channel]) -> Option<Reading> {
    match q {
        Quantity::Dmf => Some(Box::new(|s: &SteadyState| (s.dmf.rms, s.dmf.pp))),
        Quantity::Acceleration { point, axis } => {
            let i = channels
                .iter()
                .position(|c| c.point.eq_ignore_ascii_case(point) && c.axis == axis)?;
            Some(Box::new(move |s: &SteadyState| {
                s.accel
                    .get(i)
                    .map_or((f64::NAN, f64::NAN), |a| (a.rms, a.pp))
            }))
        }
    }
}

fn value_cell(s: Option<&SteadyState>, v: f64, decimals: usize) -> String {
    match s {
        Some(s) if s.status == RunStatus::Converged => format!("{v:.decimals$}"),
        Some(s) if s.status == RunStatus::Unstable => "unstable".into(),
        Some(_) => "n.c.".into(),
        None => "—".into(),
    }
}

/// One of the paper's tables with ours beside it: a line per design at each of its speeds.
fn paper_table(out: &mut String, t: &PaperTable, rows: &[Row<'_>], speeds: &[f64]) {
    let Some(channels) = rows.first().map(|r| &r.design.model.channels) else {
        return;
    };
    let Some(f) = measure(t.quantity, channels) else {
        let _ = writeln!(
            out,
            "{}: the gearbox has no such measurement channel\n",
            t.title
        );
        return;
    };
    let base = crate::study::baseline(rows, |r| r.role);
    let d = t.decimals;
    let unit = t.unit;
    let _ = writeln!(out, "{}", t.title);
    let _ = writeln!(
        out,
        "{:>7}  {:<18} {:>10} {:>10} {:>9} {:>9}   {:>10} {:>10} {:>9} {:>9}",
        "rpm",
        "system",
        &format!("RMS ({unit})"),
        "paper",
        "reduct.",
        "paper",
        &format!("P-P ({unit})"),
        "paper",
        "reduct.",
        "paper"
    );
    for rpm in t.speeds() {
        if rows.iter().all(|r| r.at(speeds, rpm).is_none()) {
            let _ = writeln!(out, "{rpm:>7.0}  (not in this sweep)");
            continue;
        }
        let base_ours = base
            .and_then(|b| b.at(speeds, rpm))
            .filter(|s| s.status == RunStatus::Converged)
            .map(&f);
        for (k, r) in rows.iter().enumerate() {
            let s = r.at(speeds, rpm);
            let (rms, pp) = s.map_or((f64::NAN, f64::NAN), &f);
            let paper = r.role.and_then(|role| t.value(role, rpm));
            let is_base = base.is_some_and(|b| std::ptr::eq(b, r));
            let ours_reduction = |v: f64, b: f64| {
                if is_base || s.is_none_or(|s| s.status != RunStatus::Converged) {
                    String::new()
                } else {
                    format!("{:+.1}%", -percent_difference(v, b))
                }
            };
            let (red_rms, red_pp) = match base_ours {
                Some((b_rms, b_pp)) => (ours_reduction(rms, b_rms), ours_reduction(pp, b_pp)),
                // No baseline value (unstable or not converged there): no reduction.
                None if !is_base => ("—".into(), "—".into()),
                None => (String::new(), String::new()),
            };
            let paper_reduction = match (r.role, t.reduction(rpm)) {
                (Some(PaperRole::Hcr), Some((a, b))) if !is_base => {
                    (format!("{:.1}%", 100.0 * a), format!("{:.1}%", 100.0 * b))
                }
                _ => (String::new(), String::new()),
            };
            let _ = writeln!(
                out,
                "{:>7}  {:<18} {:>10} {:>10} {:>9} {:>9}   {:>10} {:>10} {:>9} {:>9}",
                if k == 0 {
                    format!("{rpm:.0}")
                } else {
                    String::new()
                },
                r.label(),
                value_cell(s, rms, d),
                paper.map_or("—".into(), |p| format!("{:.d$}", p.0)),
                red_rms,
                paper_reduction.0,
                value_cell(s, pp, d),
                paper.map_or("—".into(), |p| format!("{:.d$}", p.1)),
                red_pp,
                paper_reduction.1
            );
            // No stable periodic orbit: the long run's statistics (it measures the DMF only).
            if let (Quantity::Dmf, Some(l)) = (t.quantity, r.long_run(speeds, rpm)) {
                let _ = writeln!(
                    out,
                    "{:>7}  {:<18} {:>10} {:>10} {:>9} {:>9}   {:>10}   ({}, ± the RMS's statistical error)",
                    "",
                    "  long run",
                    format!("{:.d$}±{:.d$}", l.dmf_rms, l.dmf_rms_error),
                    "",
                    "",
                    "",
                    format!("{:.d$}", l.dmf_pp),
                    periodicity_text(l.periodicity),
                );
            }
            if let Some(l) = r.linear {
                let i = speeds.iter().position(|x| (x - rpm).abs() < 1e-6);
                let ls = i.and_then(|i| l.points.get(i)?.as_ref().ok());
                let (lr, lp) = ls.map_or((f64::NAN, f64::NAN), &f);
                let _ = writeln!(
                    out,
                    "{:>7}  {:<18} {:>10} {:>10} {:>9} {:>9}   {:>10}",
                    "",
                    "  linear mesh",
                    value_cell(ls, lr, d),
                    "",
                    "",
                    "",
                    value_cell(ls, lp, d),
                );
            }
        }
    }
    let _ = writeln!(out);
}

/// The sweep report: the paper's Tables 3–5 with ours, how often each design is lower than the
/// baseline, and each design's largest peaks and unstable speeds.
pub fn sweep_table(
    sweeps: &[DesignSweep],
    linear: Option<&[DesignSweep]>,
    speeds: &[f64],
    designs: &[PreparedDesign],
    study: &Study,
) -> String {
    let rows = rows(sweeps, linear, designs, study);
    let base = crate::study::baseline(&rows, |r| r.role);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Speed sweep {:.0}–{:.0} rpm, {} speeds, designs: {}.{}",
        speeds.first().copied().unwrap_or(0.0),
        speeds.last().copied().unwrap_or(0.0),
        speeds.len(),
        rows.iter().map(Row::label).collect::<Vec<_>>().join(", "),
        match base {
            Some(b) if rows.len() > 1 =>
                format!(" Reduction = ({0} − design) / {0}.", b.sweep.name),
            _ => String::new(),
        }
    );
    let _ = writeln!(
        out,
        "Our gearbox is the reference gearbox of docs/gearbox.md, not the paper's: compare trends, not digits."
    );
    let periodic = sweeps
        .iter()
        .flat_map(|s| &s.points)
        .any(|p| p.as_ref().is_ok_and(|p| p.floquet.is_some()));
    let _ = writeln!(
        out,
        "{}\n",
        if periodic {
            "Each point: the periodic steady state of the reduced model by shooting; stability from its Floquet multipliers."
        } else {
            "Each point: Newmark time integration of the full model until the DMF settled."
        }
    );
    let relieved: Vec<&str> = designs
        .iter()
        .filter(|d| {
            d.model
                .mesh
                .stiffness
                .relief()
                .is_some_and(|r| !r.relief.is_none())
        })
        .map(|d| d.name.as_str())
        .collect();
    if !relieved.is_empty() && linear.is_some() {
        let _ = writeln!(
            out,
            "With tip relief ({}): the nonlinear mesh loads each pair only where its gap is closed; the \"linear mesh\" rows are the paper's linear mesh on the unmodified involutes.\n",
            relieved.join(", ")
        );
    }
    if rows.iter().any(|r| r.role.is_some()) {
        for t in &TABLES {
            paper_table(&mut out, t, &rows, speeds);
        }
    }
    if let Some(b) = base {
        for r in rows.iter().filter(|r| !std::ptr::eq(*r, b)) {
            let mut lower = 0;
            let mut both = 0;
            for (p, q) in b.sweep.points.iter().zip(&r.sweep.points) {
                if let (Ok(p), Ok(q)) = (p, q) {
                    if p.status == RunStatus::Converged && q.status == RunStatus::Converged {
                        both += 1;
                        lower += usize::from(q.dmf.rms < p.dmf.rms);
                    }
                }
            }
            let _ = writeln!(
                out,
                "{} has a lower DMF RMS than {} at {lower} of {both} speeds where both converged.\n",
                r.sweep.name, b.sweep.name
            );
        }
    }
    for r in &rows {
        peaks_and_bands(&mut out, r, speeds);
    }
    out
}

/// A design's five largest DMF peaks with the nearest critical speed, and its unstable speeds.
fn peaks_and_bands(out: &mut String, r: &Row<'_>, speeds: &[f64]) {
    let mut peaks: Vec<&SteadyState> = r
        .sweep
        .points
        .iter()
        .filter_map(|p| p.as_ref().ok())
        .filter(|p| p.status == RunStatus::Converged)
        .collect();
    peaks.sort_by(|x, y| y.dmf.rms.total_cmp(&x.dmf.rms));
    let crit = critical_speeds(r.design);
    let _ = writeln!(out, "{}: the largest DMF RMS peaks", r.sweep.name);
    for p in peaks.iter().take(5) {
        let near = crit.iter().min_by(|x, y| {
            (x.speed_rpm - p.speed_rpm)
                .abs()
                .total_cmp(&(y.speed_rpm - p.speed_rpm).abs())
        });
        let why = near.map_or(String::new(), |c| {
            format!(
                "   nearest critical speed {:.0} rpm: harmonic {} × mode {} ({:.0} Hz, {} mesh strain)",
                c.speed_rpm, c.harmonic, c.mode, c.frequency_hz, pct(c.mesh_strain)
            )
        });
        let sep = if p.separated_steps > 0 && p.contact.is_none() {
            "  [teeth separate: the linear result is not physical]"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "  {:>7.0} rpm  DMF RMS {:>9.1} N  P-P {:>9.1} N{why}{sep}",
            p.speed_rpm, p.dmf.rms, p.dmf.pp
        );
    }
    let with_status = |status: RunStatus| -> Vec<f64> {
        r.sweep
            .points
            .iter()
            .filter_map(|p| p.as_ref().ok())
            .filter(|p| p.status == status)
            .map(|p| p.speed_rpm)
            .collect()
    };
    let unstable = with_status(RunStatus::Unstable);
    let nc = with_status(RunStatus::NotConverged).len();
    let failed = r.sweep.points.iter().filter(|p| p.is_err()).count();
    if !unstable.is_empty() {
        let _ = writeln!(
            out,
            "  unstable (Floquet multiplier > 1 or growing response, no steady state): {}",
            ranges(&unstable)
        );
    }
    if nc > 0 {
        let _ = writeln!(
            out,
            "  not converged within the time limit at {nc} speed(s)"
        );
    }
    if failed > 0 {
        let _ = writeln!(out, "  failed at {failed} speed(s)");
    }
    if let Some(b) = &r.sweep.branches {
        nonlinear_paragraph(out, r, b, speeds);
    }
    let _ = writeln!(out);
}

/// What the nonlinear mesh did over a sweep: contact loss, jumps, hysteresis, no orbit.
fn nonlinear_paragraph(
    out: &mut String,
    r: &Row<'_>,
    b: &crate::sim::gearbox::Branches,
    speeds: &[f64],
) {
    let speed = |p: &crate::sim::gearbox::continuation::BranchPoint| {
        p.state.as_ref().ok().map(|s| s.speed_rpm)
    };
    let _ = writeln!(
        out,
        "  nonlinear mesh, backlash {:.1} µm: periodic orbits followed up and down in speed",
        m_to_mm(r.design.model.mesh.backlash) * 1e3
    );
    if let Some(m) = r.design.model.mesh.stiffness.relief() {
        let (p, g) = (m.relief.pinion, m.relief.gear);
        let _ = writeln!(
            out,
            "    tip relief: pinion {:.2} µm over {:.3} mm, gear {:.2} µm over {:.3} mm, {} (each pair loaded where its gap is closed)",
            p.amount * 1e6,
            p.length * 1e3,
            g.amount * 1e6,
            g.length * 1e3,
            m.relief.shape.name()
        );
    }
    for (label, br) in [("up", &b.up), ("down", &b.down)] {
        let loss: Vec<f64> = br
            .iter()
            .filter(|p| {
                p.state
                    .as_ref()
                    .is_ok_and(|s| s.contact.is_some_and(|c| c.free_fraction > 0.0))
            })
            .filter_map(speed)
            .collect();
        let back: Vec<f64> = br
            .iter()
            .filter(|p| {
                p.state
                    .as_ref()
                    .is_ok_and(|s| s.contact.is_some_and(|c| c.back_impacts > 0))
            })
            .filter_map(speed)
            .collect();
        let jumps: Vec<String> = br
            .iter()
            .filter(|p| p.jumped)
            .filter_map(speed)
            .map(|s| format!("{s:.0}"))
            .collect();
        let none = br.iter().filter(|p| p.state.is_err()).count();
        let _ = writeln!(
            out,
            "    {label:<4} {}; {}; {}{}",
            if loss.is_empty() {
                "the teeth stay in contact".into()
            } else {
                format!("contact lost at {}", ranges(&loss))
            },
            if back.is_empty() {
                "no back-side impacts".into()
            } else {
                format!("back-side impacts at {}", ranges(&back))
            },
            if jumps.is_empty() {
                "no jumps".into()
            } else {
                format!("jumps at {} rpm", jumps.join(", "))
            },
            if none > 0 {
                format!("; no periodic orbit found at {none} speed(s) (the response may not be periodic)")
            } else {
                String::new()
            }
        );
    }
    let unsettled: Vec<(f64, LongRun)> =
        b.up.iter()
            .zip(&b.down)
            .zip(speeds)
            .filter_map(|((u, d), &rpm)| Some((rpm, u.long_run.or(d.long_run)?)))
            .collect();
    if !unsettled.is_empty() {
        let _ = writeln!(
            out,
            "    no stable periodic orbit at {}; long runs from rest ({} mesh periods, the second half measured):",
            ranges(&unsettled.iter().map(|u| u.0).collect::<Vec<_>>()),
            unsettled[0].1.periods
        );
        for (rpm, l) in &unsettled {
            let _ = writeln!(
                out,
                "      {rpm:>7.0} rpm  {:<13} DMF RMS {:>9.1} ± {:.1} N  P-P {:>9.1} N  free flight {}{}",
                periodicity_text(l.periodicity),
                l.dmf_rms,
                l.dmf_rms_error,
                l.dmf_pp,
                pct(l.free_fraction),
                l.torus.map_or_else(String::new, |t| format!(
                    "  second frequency seen once a period at {:.3} × the mesh frequency{}",
                    t.line,
                    if t.half_share > 0.5 {
                        format!(
                            ", about a period-2 orbit ({} of the power at half the mesh frequency)",
                            pct(t.half_share).trim()
                        )
                    } else {
                        String::new()
                    }
                ))
            );
        }
    }
    for c in &b.curves {
        let unstable = c.points.iter().filter(|p| !p.is_stable()).count();
        let (lo, hi) = c
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, z), p| {
                (a.min(p.speed_rpm), z.max(p.speed_rpm))
            });
        let folds: Vec<String> = c
            .folds
            .iter()
            .map(|f| format!("{:.0} rpm ({:.0} N)", f.speed_rpm, f.dmf_rms))
            .collect();
        let _ = writeln!(
            out,
            "    curve traced through the turning points (pseudo-arclength, {lo:.0}–{hi:.0} rpm, {} orbits, {unstable} unstable): {}",
            c.points.len(),
            if folds.is_empty() {
                "no turning point".to_string()
            } else {
                format!("turning points at {}", folds.join(", "))
            }
        );
    }
    let bands = b.hysteresis_bands();
    if bands.is_empty() {
        let _ = writeln!(
            out,
            "    one stable steady state at every speed (no hysteresis)"
        );
    } else {
        let list: Vec<String> = bands
            .iter()
            .filter_map(|&(a, c)| Some(format!("{:.0}–{:.0}", speeds.get(a)?, speeds.get(c)?)))
            .collect();
        let _ = writeln!(
            out,
            "    two stable steady states coexist (hysteresis) at {} rpm: the up and down sweeps differ there",
            list.join(", ")
        );
    }
}

/// Compresses a sorted list of speeds into "a–b, c" ranges (grid step inferred).
fn ranges(speeds: &[f64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let step = speeds
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let mut start = speeds[0];
    let mut prev = speeds[0];
    for &s in &speeds[1..] {
        if s - prev > step * 1.5 {
            parts.push(if start == prev {
                format!("{start:.0}")
            } else {
                format!("{start:.0}–{prev:.0}")
            });
            start = s;
        }
        prev = s;
    }
    parts.push(if start == prev {
        format!("{start:.0} rpm")
    } else {
        format!("{start:.0}–{prev:.0} rpm")
    });
    parts.join(", ")
}

/// "period-2", "torus", "not periodic".
fn periodicity_text(p: Periodicity) -> String {
    match p {
        Periodicity::Period(n) => format!("period-{n}"),
        Periodicity::Settling(n) => format!("settling (period-{n})"),
        Periodicity::Growing => "growing".into(),
        Periodicity::Torus => "torus".into(),
        Periodicity::NotPeriodic => "not periodic".into(),
    }
}

/// Every speed and output of a sweep as CSV, units in the header (the channel columns from the
/// designs' model).
pub fn sweep_csv(
    sweeps: &[DesignSweep],
    linear: Option<&[DesignSweep]>,
    designs: &[PreparedDesign],
) -> Result<String, csv::Error> {
    let channels: &[Channel] = designs.first().map_or(&[], |d| &d.model.channels);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = [
        "design",
        "speed_rpm",
        "status",
        "periods",
        "steps_per_period",
        "mean_force_n",
        "dmf_rms_n",
        "dmf_pp_n",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for c in channels {
        header.push(channel_column(c, "_rms"));
        header.push(channel_column(c, "_pp"));
    }
    header.extend(
        [
            "separated_steps",
            "window_steps",
            "max_floquet_multiplier",
            "floquet_growth_rate_1_s",
            "floquet_mode",
            "branch",
            "free_flight_fraction",
            "back_contact_fraction",
            "back_impacts_per_period",
            "jumped_here",
            "periodicity",
            "long_run_periods",
            "long_run_dmf_rms_n",
            "long_run_dmf_rms_error_n",
            "long_run_dmf_pp_n",
            "error",
        ]
        .map(String::from),
    );
    w.write_record(&header)?;
    // Rows: each design's points (with the nonlinear mesh its up branch, then its down
    // branch), then the linear mesh's comparison points where there are any.
    type CsvRow<'a> = (
        &'a str,
        &'a str,
        &'a Result<SteadyState, SimError>,
        bool,
        Option<LongRun>,
    );
    let mut rows: Vec<CsvRow<'_>> = Vec::new();
    for s in sweeps {
        match &s.branches {
            Some(b) => {
                for (label, br) in [("up", &b.up), ("down", &b.down)] {
                    rows.extend(
                        br.iter()
                            .map(|p| (s.name.as_str(), label, &p.state, p.jumped, p.long_run)),
                    );
                }
            }
            None => rows.extend(
                s.points
                    .iter()
                    .map(|p| (s.name.as_str(), "", p, false, None)),
            ),
        }
    }
    for s in linear.unwrap_or_default() {
        rows.extend(
            s.points
                .iter()
                .map(|p| (s.name.as_str(), "linear", p, false, None)),
        );
    }
    let long_cells = |l: Option<LongRun>| -> [String; 5] {
        match l {
            Some(l) => [
                periodicity_text(l.periodicity),
                l.periods.to_string(),
                format!("{:.4}", l.dmf_rms),
                format!("{:.4}", l.dmf_rms_error),
                format!("{:.4}", l.dmf_pp),
            ],
            None => Default::default(),
        }
    };
    for (name, branch, p, jumped, long) in rows {
        {
            let mut rec: Vec<String> = vec![name.to_string()];
            match p {
                Ok(p) => {
                    rec.extend([
                        format!("{:.1}", p.speed_rpm),
                        format!("{:?}", p.status).to_lowercase(),
                        p.periods.to_string(),
                        p.steps_per_period.to_string(),
                        format!("{:.3}", p.mean_force),
                        format!("{:.4}", p.dmf.rms),
                        format!("{:.4}", p.dmf.pp),
                    ]);
                    for a in &p.accel {
                        rec.push(format!("{:.5}", a.rms));
                        rec.push(format!("{:.5}", a.pp));
                    }
                    rec.push(p.separated_steps.to_string());
                    rec.push(p.window_steps.to_string());
                    match &p.floquet {
                        Some(f) => rec.extend([
                            format!("{:.8}", f.max_multiplier),
                            format!("{:.5}", f.growth_rate_per_s),
                            f.mode.clone(),
                        ]),
                        None => rec.extend([String::new(), String::new(), String::new()]),
                    }
                    rec.push(branch.to_string());
                    match &p.contact {
                        Some(c) => rec.extend([
                            format!("{:.5}", c.free_fraction),
                            format!("{:.5}", c.back_fraction),
                            c.back_impacts.to_string(),
                        ]),
                        None => rec.extend([String::new(), String::new(), String::new()]),
                    }
                    rec.push(if jumped { "yes".into() } else { String::new() });
                    rec.extend(long_cells(long));
                    rec.push(String::new());
                }
                Err(e) => {
                    rec.extend(std::iter::repeat_n(String::new(), header.len() - 12));
                    rec.push(branch.to_string());
                    rec.extend(std::iter::repeat_n(String::new(), 4));
                    rec.extend(long_cells(long));
                    rec.push(e.to_string());
                }
            }
            w.write_record(&rec)?;
        }
    }
    crate::output::write::csv_text(w)
}

/// JSON of a sweep: a list of designs, each with its critical speeds and its points.
pub fn sweep_json(
    sweeps: &[DesignSweep],
    linear: Option<&[DesignSweep]>,
    designs: &[PreparedDesign],
    study: &Study,
) -> String {
    let doc: Vec<serde_json::Value> = sweeps
        .iter()
        .zip(designs)
        .map(|(s, d)| {
            let points = |list: &mut dyn Iterator<Item = &Result<SteadyState, SimError>>| {
                list.map(|p| match p {
                    Ok(p) => steady_json(p, &d.model.channels),
                    Err(e) => serde_json::json!({ "error": e.to_string() }),
                })
                .collect::<Vec<_>>()
            };
            let mut v = serde_json::json!({
                "name": s.name,
                "paper_design": study.design(&s.name).and_then(|x| x.role),
                "contact_law": d.model.spec.contact,
                "backlash_um": d.model.mesh.backlash * 1e6,
                "critical_speeds": critical_speeds(d),
                "points": points(&mut s.points.iter()),
            });
            if let (Some(b), Some(o)) = (&s.branches, v.as_object_mut()) {
                let speeds: Vec<f64> = s
                    .points
                    .iter()
                    .zip(&b.down)
                    .map(|(p, q)| {
                        p.as_ref()
                            .or(q.state.as_ref())
                            .map_or(f64::NAN, |x| x.speed_rpm)
                    })
                    .collect();
                o.insert(
                    "down_points".into(),
                    serde_json::json!(points(&mut b.down.iter().map(|p| &p.state))),
                );
                // Where no stable periodic orbit exists: the long run's classification and
                // statistics (the same for both branches: it starts from rest).
                o.insert(
                    "long_runs".into(),
                    serde_json::json!(b
                        .up
                        .iter()
                        .zip(&b.down)
                        .enumerate()
                        .filter_map(|(i, (u, d))| {
                            let l = u.long_run.or(d.long_run)?;
                            Some(serde_json::json!({ "speed_rpm": speeds[i], "long_run": l }))
                        })
                        .collect::<Vec<_>>()),
                );
                let jumps = |br: &[crate::sim::gearbox::continuation::BranchPoint]| {
                    br.iter()
                        .enumerate()
                        .filter(|(_, p)| p.jumped)
                        .map(|(i, _)| speeds[i])
                        .collect::<Vec<_>>()
                };
                o.insert("jumps_up_rpm".into(), serde_json::json!(jumps(&b.up)));
                o.insert("jumps_down_rpm".into(), serde_json::json!(jumps(&b.down)));
                o.insert(
                    "turning_points".into(),
                    serde_json::json!(b
                        .curves
                        .iter()
                        .flat_map(|c| c.folds.clone())
                        .collect::<Vec<_>>()),
                );
                o.insert(
                    "traced_curves".into(),
                    serde_json::json!(b
                        .curves
                        .iter()
                        .map(|c| serde_json::json!({
                            "end": c.end,
                            "turning_points": c.folds,
                            "points": c.points.iter().map(|p| serde_json::json!({
                                "speed_rpm": p.speed_rpm,
                                "dmf_rms_n": p.state.dmf.rms,
                                "dmf_pp_n": p.state.dmf.pp,
                                "stable": p.is_stable(),
                                "max_floquet_multiplier": p.state.max_multiplier(),
                                "free_flight_fraction": p.state.contact.map(|x| x.free_fraction),
                            })).collect::<Vec<_>>(),
                        }))
                        .collect::<Vec<_>>()),
                );
                o.insert(
                    "hysteresis_bands_rpm".into(),
                    serde_json::json!(b
                        .hysteresis_bands()
                        .iter()
                        .map(|&(a, c)| [speeds[a], speeds[c]])
                        .collect::<Vec<_>>()),
                );
            }
            if let (Some(l), Some(o)) = (
                linear.and_then(|l| l.iter().find(|x| x.name == s.name)),
                v.as_object_mut(),
            ) {
                o.insert(
                    "linear_points".into(),
                    serde_json::json!(points(&mut l.points.iter())),
                );
            }
            v
        })
        .collect();
    serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
}

/// The sweep plots: DMF RMS and P-P, and the RMS of the channels the paper's tables report
/// (M1 x, M4 y) where the gearbox has them: (file name, plot).
pub fn sweep_plots(
    sweeps: &[DesignSweep],
    linear: Option<&[DesignSweep]>,
    designs: &[PreparedDesign],
) -> Vec<(String, LinePlot)> {
    let colors = [(200, 60, 40), (30, 100, 200), (40, 150, 60), (150, 60, 160)];
    let darker = |(r, g, b): (u8, u8, u8)| {
        let mix = |c: u8| (f64::from(c) * 0.45) as u8;
        (mix(r), mix(g), mix(b))
    };
    let lighter = |(r, g, b): (u8, u8, u8)| {
        let mix = |c: u8| (f64::from(c) + 0.55 * (255.0 - f64::from(c))) as u8;
        (mix(r), mix(g), mix(b))
    };
    // The speeds of a nonlinear design's branches (from either branch's points).
    let speeds_of = |s: &DesignSweep, b: &crate::sim::gearbox::Branches| -> Vec<f64> {
        s.points
            .iter()
            .zip(&b.down)
            .map(|(p, q)| {
                p.as_ref()
                    .or(q.state.as_ref())
                    .map_or(f64::NAN, |x| x.speed_rpm)
            })
            .collect()
    };
    let series =
        |f: &dyn Fn(&SteadyState) -> f64, long_value: Option<fn(LongRun) -> f64>| -> Vec<Series> {
            let line = |name: String,
                        points: &mut dyn Iterator<Item = &Result<SteadyState, SimError>>,
                        color,
                        dashed| Series {
                name,
                points: points
                    .filter_map(|p| p.as_ref().ok())
                    .map(|p| {
                        (
                            p.speed_rpm,
                            (p.status == RunStatus::Converged).then(|| f(p)),
                        )
                    })
                    .collect(),
                color,
                dashed,
            };
            let mut out = Vec::new();
            for (i, s) in sweeps.iter().enumerate() {
                let color = colors[i % colors.len()];
                match &s.branches {
                    Some(b) => {
                        out.push(line(
                            format!("{} (up)", s.name),
                            &mut b.up.iter().map(|p| &p.state),
                            color,
                            false,
                        ));
                        out.push(line(
                            format!("{} (down)", s.name),
                            &mut b.down.iter().map(|p| &p.state),
                            lighter(color),
                            false,
                        ));
                        // The traced curves: unstable orbits dashed (stable ones are the
                        // branches' own, drawn above).
                        for (k, c) in b.curves.iter().enumerate() {
                            let points: Vec<(f64, Option<f64>)> = c
                                .points
                                .iter()
                                .map(|p| (p.speed_rpm, (!p.is_stable()).then(|| f(&p.state))))
                                .collect();
                            if points.iter().any(|p| p.1.is_some()) {
                                out.push(Series {
                                    name: if k == 0 {
                                        format!("{} (unstable orbits, traced)", s.name)
                                    } else {
                                        String::new()
                                    },
                                    points,
                                    color: darker(color),
                                    dashed: true,
                                });
                            }
                        }
                        // DMF RMS only: where no stable orbit exists, the long run's.
                        if let Some(g) = long_value {
                            let points: Vec<(f64, Option<f64>)> =
                                b.up.iter()
                                    .zip(&b.down)
                                    .zip(&speeds_of(s, b))
                                    .map(|((u, d), &x)| (x, u.long_run.or(d.long_run).map(g)))
                                    .collect();
                            if points.iter().any(|p| p.1.is_some()) {
                                out.push(Series {
                                    name: format!("{} (no stable orbit: long run)", s.name),
                                    points,
                                    color: lighter(color),
                                    dashed: true,
                                });
                            }
                        }
                    }
                    None => out.push(line(s.name.clone(), &mut s.points.iter(), color, false)),
                }
                if let Some(l) = linear.and_then(|l| l.iter().find(|x| x.name == s.name)) {
                    let relieved = designs.iter().any(|d| {
                        d.name == s.name
                            && d.model
                                .mesh
                                .stiffness
                                .relief()
                                .is_some_and(|r| !r.relief.is_none())
                    });
                    out.push(line(
                        if relieved {
                            format!("{} (linear mesh, no relief)", s.name)
                        } else {
                            format!("{} (linear mesh)", s.name)
                        },
                        &mut l.points.iter(),
                        color,
                        true,
                    ));
                }
            }
            out
        };
    // Critical speeds of the first-harmonic and higher, from every design (labelled).
    let mut markers = Vec::new();
    for d in designs {
        for c in critical_speeds(d)
            .into_iter()
            .filter(|c| c.mesh_strain >= 0.2)
        {
            markers.push((
                c.speed_rpm,
                format!("{}×{:.0}Hz", c.harmonic, c.frequency_hz),
            ));
        }
    }
    markers.sort_by(|a, b| a.0.total_cmp(&b.0));
    markers.dedup_by(|a, b| (a.0 - b.0).abs() < 150.0);
    let mut shaded = Vec::new();
    for s in sweeps {
        for p in s.points.iter().filter_map(|p| p.as_ref().ok()) {
            if p.status == RunStatus::Unstable {
                shaded.push((p.speed_rpm - 50.0, p.speed_rpm + 50.0));
            }
        }
    }
    // The jumps of each branch: from the last orbit of the branch that was lost to the orbit
    // the sweep jumped to (up: from the speed below, down: from the speed above).
    let arrows = |f: &dyn Fn(&SteadyState) -> f64| -> Vec<Arrow> {
        let mut out = Vec::new();
        for (k, s) in sweeps.iter().enumerate() {
            let Some(b) = &s.branches else { continue };
            let color = colors[k % colors.len()];
            let value = |p: &crate::sim::gearbox::continuation::BranchPoint| {
                p.state
                    .as_ref()
                    .ok()
                    .filter(|x| x.status == RunStatus::Converged)
                    .map(|x| (x.speed_rpm, f(x)))
            };
            for (points, before, color) in
                [(&b.up, -1isize, color), (&b.down, 1isize, lighter(color))]
            {
                for (i, p) in points.iter().enumerate().filter(|(_, p)| p.jumped) {
                    let j = i as isize + before;
                    let Some(prev) = usize::try_from(j).ok().and_then(|j| points.get(j)) else {
                        continue;
                    };
                    if let (Some(from), Some(to)) = (value(prev), value(p)) {
                        out.push(Arrow { from, to, color });
                    }
                }
            }
        }
        out
    };
    let plot = |title: String,
                y: &str,
                f: &dyn Fn(&SteadyState) -> f64,
                long: Option<fn(LongRun) -> f64>| LinePlot {
        title,
        x_label: "pinion speed (rpm)".into(),
        y_label: y.to_string(),
        series: series(f, long),
        markers: markers.clone(),
        shaded: shaded.clone(),
        log_y: true,
        arrows: arrows(f),
    };
    let mut out = vec![
        (
            "dmf_rms.png".to_string(),
            plot(
                "Dynamic mesh force, RMS (grey: critical speeds, red: unstable)".into(),
                "DMF RMS (N)",
                &|s| s.dmf.rms,
                Some(|l: LongRun| l.dmf_rms),
            ),
        ),
        (
            "dmf_pp.png".to_string(),
            plot(
                "Dynamic mesh force, peak-to-peak".into(),
                "DMF P-P (N)",
                &|s| s.dmf.pp,
                Some(|l: LongRun| l.dmf_pp),
            ),
        ),
    ];
    let channels: &[Channel] = designs.first().map_or(&[], |d| &d.model.channels);
    for t in &TABLES {
        if let Quantity::Acceleration { point, axis } = t.quantity {
            if let Some(i) = channels
                .iter()
                .position(|c| c.point.eq_ignore_ascii_case(point) && c.axis == axis)
            {
                let c = &channels[i];
                out.push((
                    format!("{}{}_rms.png", c.point.to_lowercase(), c.axis.name()),
                    plot(
                        format!(
                            "Housing acceleration at {}, {} direction, RMS",
                            c.point,
                            c.axis.name()
                        ),
                        "acceleration RMS (m/s²)",
                        &move |s| s.accel.get(i).map_or(f64::NAN, |a| a.rms),
                        None,
                    ),
                ));
            }
        }
    }
    out
}
