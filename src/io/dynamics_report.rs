//! Reports of the gearbox dynamics: modes, one run's time history, the speed sweep with the
//! paper's Tables 3–5 beside ours, CSV and PNG plots.

use std::fmt::Write as _;

use serde::Serialize;

use crate::io::plot::{LinePlot, Series};
use crate::sim::gearbox::{
    CriticalSpeed, DesignSweep, History, PreparedDesign, RunStatus, SteadyState,
};
use crate::units::{m_to_mm, n_per_m_to_n_per_mm, percent_difference};

/// The speed range in which critical speeds are listed, rpm.
pub const CRITICAL_RANGE_RPM: (f64, f64) = (1000.0, 15000.0);
/// A mode counts for the interference table when at least this share of its strain energy is in
/// the mesh.
pub const CRITICAL_MESH_SHARE: f64 = 0.05;

/// The paper's Table 3 (DMF, N) at its speeds: (rpm, Standard RMS, Standard P-P, HCR RMS, HCR P-P).
pub const PAPER_TABLE3: [(f64, f64, f64, f64, f64); 5] = [
    (1000.0, 145.2, 810.5, 131.9, 612.3),
    (3000.0, 412.7, 2850.1, 328.5, 694.8),
    (5000.0, 255.1, 1520.4, 215.8, 1460.2),
    (10000.0, 188.3, 1120.8, 158.6, 850.9),
    (15000.0, 205.5, 1250.3, 179.2, 980.6),
];
/// The paper's Table 4 (M1, x, m/s²): (rpm, Standard RMS, P-P, HCR RMS, P-P).
pub const PAPER_TABLE4: [(f64, f64, f64, f64, f64); 3] = [
    (1000.0, 0.85, 5.10, 0.52, 3.15),
    (3000.0, 9.25, 56.0, 2.26, 18.4),
    (10000.0, 3.15, 19.8, 1.98, 12.5),
];
/// The paper's Table 5 (M4, y, m/s²): (rpm, Standard RMS, P-P, HCR RMS, P-P).
pub const PAPER_TABLE5: [(f64, f64, f64, f64, f64); 3] = [
    (1000.0, 0.78, 4.65, 0.48, 2.95),
    (3000.0, 12.45, 78.5, 2.65, 17.7),
    (10000.0, 2.88, 18.2, 1.75, 11.1),
];

/// The critical speeds of a design in [`CRITICAL_RANGE_RPM`].
pub fn critical_speeds(d: &PreparedDesign) -> Vec<CriticalSpeed> {
    d.modes.critical_speeds(
        d.model.teeth[0],
        CRITICAL_RANGE_RPM.0,
        CRITICAL_RANGE_RPM.1,
        3,
        CRITICAL_MESH_SHARE,
    )
}

fn pct(x: f64) -> String {
    format!("{:>3.0}%", 100.0 * x)
}

/// The modes table of one design, up to `max_freq_hz`.
pub fn modes_table(d: &PreparedDesign, max_freq_hz: f64) -> String {
    let mut out = String::new();
    let m = &d.model.mesh;
    let _ = writeln!(
        out,
        "{}: natural frequencies at the mean mesh stiffness k̄ = {:.0} N/mm (mesh damping c_m = {:.0} N·s/m, gyroscopic terms off)",
        d.name,
        n_per_m_to_n_per_mm(m.mean_stiffness),
        m.damping
    );
    let _ = writeln!(
        out,
        "{} DOF; {} rigid-body mode(s) (the drivetrain's free rotation), not listed.\n",
        d.model.len(),
        d.modes.rigid.len()
    );
    let _ = writeln!(
        out,
        "{:>4} {:>10} {:>7}   {:>9} {:>9} {:>9} {:>7} {:>7}   description",
        "mode", "f (Hz)", "ζ", "lateral", "axial", "torsion", "housing", "mesh"
    );
    let _ = writeln!(
        out,
        "{:>4} {:>10} {:>7}   {:>9} {:>9} {:>9} {:>7} {:>7}",
        "", "", "", "in / out", "in / out", "in / out", "KE", "strain"
    );
    for (i, mode) in d.modes.elastic.iter().enumerate() {
        if mode.frequency_hz > max_freq_hz {
            break;
        }
        let l = &mode.label;
        let _ = writeln!(
            out,
            "{:>4} {:>10.1} {:>7.4}   {}/{} {}/{} {}/{} {:>7} {:>7}   {}",
            i + 1,
            mode.frequency_hz,
            mode.damping_ratio,
            pct(l.lateral[0]),
            pct(l.lateral[1]),
            pct(l.axial[0]),
            pct(l.axial[1]),
            pct(l.torsional[0]),
            pct(l.torsional[1]),
            pct(l.housing),
            pct(l.mesh_strain),
            l.describe()
        );
    }
    let crit = critical_speeds(d);
    let _ = writeln!(
        out,
        "\nPredicted critical speeds in {:.0}–{:.0} rpm: mesh harmonic h at h·z₁·n/60 = f of a mode with ≥ {:.0} % of its strain energy in the mesh",
        CRITICAL_RANGE_RPM.0,
        CRITICAL_RANGE_RPM.1,
        100.0 * CRITICAL_MESH_SHARE
    );
    let _ = writeln!(
        out,
        "{:>12} {:>9} {:>5} {:>10} {:>12}",
        "speed (rpm)", "harmonic", "mode", "f (Hz)", "mesh strain"
    );
    for c in &crit {
        let _ = writeln!(
            out,
            "{:>12.0} {:>9} {:>5} {:>10.1} {:>12}",
            c.speed_rpm,
            c.harmonic,
            c.mode,
            c.frequency_hz,
            pct(c.mesh_strain)
        );
    }
    out
}

/// JSON of the modes of several designs.
pub fn modes_json(designs: &[PreparedDesign], max_freq_hz: f64) -> String {
    #[derive(Serialize)]
    struct ModeJson<'a> {
        frequency_hz: f64,
        damping_ratio: f64,
        label: &'a crate::sim::gearbox::modes::ModeLabel,
        description: String,
    }
    #[derive(Serialize)]
    struct DesignJson<'a> {
        name: &'a str,
        dofs: usize,
        rigid_body_modes: usize,
        mean_mesh_stiffness_n_per_m: f64,
        mesh_damping_ns_per_m: f64,
        modes: Vec<ModeJson<'a>>,
        critical_speeds: Vec<CriticalSpeed>,
    }
    let doc: Vec<DesignJson<'_>> = designs
        .iter()
        .map(|d| DesignJson {
            name: &d.name,
            dofs: d.model.len(),
            rigid_body_modes: d.modes.rigid.len(),
            mean_mesh_stiffness_n_per_m: d.model.mesh.mean_stiffness,
            mesh_damping_ns_per_m: d.model.mesh.damping,
            modes: d
                .modes
                .elastic
                .iter()
                .take_while(|m| m.frequency_hz <= max_freq_hz)
                .map(|m| ModeJson {
                    frequency_hz: m.frequency_hz,
                    damping_ratio: m.damping_ratio,
                    label: &m.label,
                    description: m.label.describe(),
                })
                .collect(),
            critical_speeds: critical_speeds(d),
        })
        .collect();
    serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
}

/// Status text of a run.
pub fn status_text(s: RunStatus) -> &'static str {
    match s {
        RunStatus::Converged => "converged",
        RunStatus::NotConverged => "NOT CONVERGED",
        RunStatus::Unstable => "UNSTABLE (parametric resonance: the response grows)",
    }
}

/// A one-paragraph summary of a run.
pub fn run_summary(design: &str, s: &SteadyState, static_force: f64) -> String {
    let mut out = String::new();
    match &s.floquet {
        Some(f) => {
            let _ = writeln!(
                out,
                "{design} at {:.0} rpm: {}; periodic steady state by shooting ({} steps per mesh \
                 period)",
                s.speed_rpm,
                status_text(s.status),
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
        }
        None => {
            let _ = writeln!(
                out,
                "{design} at {:.0} rpm: {} after {} mesh periods of Newmark ({} steps per \
                 period); window {} periods",
                s.speed_rpm,
                status_text(s.status),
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
    for (p, a) in s.accel.iter().enumerate() {
        let _ = writeln!(
            out,
            "  M{}: x RMS {:.3} P-P {:.3} m/s², y RMS {:.3} P-P {:.3} m/s²",
            p + 1,
            a[0].rms,
            a[0].pp,
            a[1].rms,
            a[1].pp
        );
    }
    if s.separated_steps > 0 {
        let _ = writeln!(
            out,
            "  tooth separation (F_m < 0) in {} of {} steps of the window: the linear result is not physical there",
            s.separated_steps, s.window_steps
        );
    }
    out
}

/// The time history of a run's window as CSV, units in the header.
pub fn history_csv(h: &History) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec![
        "t_s".to_string(),
        "delta_um".into(),
        "k_n_per_m".into(),
        "mesh_force_n".into(),
        "dmf_n".into(),
    ];
    for p in 1..=4 {
        header.push(format!("m{p}_x_m_s2"));
        header.push(format!("m{p}_y_m_s2"));
    }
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
        for p in 0..4 {
            rec.push(format!("{:.5}", h.accel[p][0][i]));
            rec.push(format!("{:.5}", h.accel[p][1][i]));
        }
        w.write_record(&rec)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The point of a sweep at `rpm`, if it converged.
fn at<'a>(sweep: &'a DesignSweep, speeds: &[f64], rpm: f64) -> Option<&'a SteadyState> {
    let i = speeds.iter().position(|s| (s - rpm).abs() < 1e-6)?;
    sweep.points[i].as_ref().ok()
}

fn value_cell(s: Option<&SteadyState>, f: &dyn Fn(&SteadyState) -> f64, decimals: usize) -> String {
    match s {
        Some(s) if s.status == RunStatus::Converged => format!("{:.decimals$}", f(s)),
        Some(s) if s.status == RunStatus::Unstable => "unstable".into(),
        Some(_) => "n.c.".into(),
        None => "—".into(),
    }
}

fn reduction(
    std: Option<&SteadyState>,
    hcr: Option<&SteadyState>,
    f: &dyn Fn(&SteadyState) -> f64,
) -> String {
    match (std, hcr) {
        (Some(a), Some(b))
            if a.status == RunStatus::Converged && b.status == RunStatus::Converged =>
        {
            format!("{:+.1}%", -percent_difference(f(b), f(a)))
        }
        _ => "—".into(),
    }
}

/// One of the paper's tables and how to read our value for it.
struct PaperTable<'a> {
    title: &'a str,
    unit: &'a str,
    rows: &'a [(f64, f64, f64, f64, f64)],
    rms: &'a dyn Fn(&SteadyState) -> f64,
    pp: &'a dyn Fn(&SteadyState) -> f64,
    decimals: usize,
}

/// One of the paper's tables with ours beside it.
fn paper_table(out: &mut String, t: &PaperTable<'_>, sweeps: &[DesignSweep], speeds: &[f64]) {
    let PaperTable {
        title,
        unit,
        rows,
        rms,
        pp,
        decimals,
    } = *t;
    let _ = writeln!(out, "{title}");
    let _ = writeln!(
        out,
        "{:>7}  {:<9} {:>10} {:>10} {:>9} {:>9}   {:>10} {:>10} {:>9} {:>9}",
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
    let (std, hcr) = (&sweeps[0], &sweeps[1]);
    for &(rpm, s_rms, s_pp, h_rms, h_pp) in rows {
        let (a, b) = (at(std, speeds, rpm), at(hcr, speeds, rpm));
        if a.is_none() && b.is_none() {
            let _ = writeln!(out, "{rpm:>7.0}  (not in this sweep)");
            continue;
        }
        let _ = writeln!(
            out,
            "{:>7.0}  {:<9} {:>10} {:>10} {:>9} {:>9}   {:>10} {:>10} {:>9} {:>9}",
            rpm,
            std.name,
            value_cell(a, rms, decimals),
            format!("{s_rms:.decimals$}"),
            "",
            "",
            value_cell(a, pp, decimals),
            format!("{s_pp:.decimals$}"),
            "",
            ""
        );
        let _ = writeln!(
            out,
            "{:>7}  {:<9} {:>10} {:>10} {:>9} {:>9}   {:>10} {:>10} {:>9} {:>9}",
            "",
            hcr.name,
            value_cell(b, rms, decimals),
            format!("{h_rms:.decimals$}"),
            reduction(a, b, rms),
            format!("{:.1}%", 100.0 * (1.0 - h_rms / s_rms)),
            value_cell(b, pp, decimals),
            format!("{h_pp:.decimals$}"),
            reduction(a, b, pp),
            format!("{:.1}%", 100.0 * (1.0 - h_pp / s_pp))
        );
    }
    let _ = writeln!(out);
}

/// The sweep report: the paper's Tables 3–5 with ours, the largest peaks, and how often HCR is
/// lower.
pub fn sweep_table(sweeps: &[DesignSweep], speeds: &[f64], designs: &[PreparedDesign]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Speed sweep {:.0}–{:.0} rpm, {} speeds, designs: {}. Reduction = (Standard − HCR) / Standard.",
        speeds.first().copied().unwrap_or(0.0),
        speeds.last().copied().unwrap_or(0.0),
        speeds.len(),
        sweeps.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        out,
        "Our gearbox is the reference gearbox of gearbox.md, not the paper's: compare trends, not digits."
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
    if sweeps.len() == 2 {
        paper_table(
            &mut out,
            &PaperTable {
                title: "Table 3: dynamic mesh force",
                unit: "N",
                rows: &PAPER_TABLE3,
                rms: &|s| s.dmf.rms,
                pp: &|s| s.dmf.pp,
                decimals: 1,
            },
            sweeps,
            speeds,
        );
        paper_table(
            &mut out,
            &PaperTable {
                title: "Table 4: housing acceleration at M1, x",
                unit: "m/s²",
                rows: &PAPER_TABLE4,
                rms: &|s| s.accel[0][0].rms,
                pp: &|s| s.accel[0][0].pp,
                decimals: 2,
            },
            sweeps,
            speeds,
        );
        paper_table(
            &mut out,
            &PaperTable {
                title: "Table 5: housing acceleration at M4, y",
                unit: "m/s²",
                rows: &PAPER_TABLE5,
                rms: &|s| s.accel[3][1].rms,
                pp: &|s| s.accel[3][1].pp,
                decimals: 2,
            },
            sweeps,
            speeds,
        );
        let (a, b) = (&sweeps[0], &sweeps[1]);
        let mut lower = 0;
        let mut both = 0;
        for (p, q) in a.points.iter().zip(&b.points) {
            if let (Ok(p), Ok(q)) = (p, q) {
                if p.status == RunStatus::Converged && q.status == RunStatus::Converged {
                    both += 1;
                    lower += usize::from(q.dmf.rms < p.dmf.rms);
                }
            }
        }
        let _ = writeln!(
            out,
            "{} has the lower DMF RMS at {lower} of {both} speeds where both converged.\n",
            b.name
        );
    }
    for (s, d) in sweeps.iter().zip(designs) {
        let mut peaks: Vec<&SteadyState> = s
            .points
            .iter()
            .filter_map(|p| p.as_ref().ok())
            .filter(|p| p.status == RunStatus::Converged)
            .collect();
        peaks.sort_by(|x, y| y.dmf.rms.total_cmp(&x.dmf.rms));
        let crit = critical_speeds(d);
        let _ = writeln!(out, "{}: the largest DMF RMS peaks", s.name);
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
            let sep = if p.separated_steps > 0 {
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
        let unstable: Vec<f64> = s
            .points
            .iter()
            .filter_map(|p| p.as_ref().ok())
            .filter(|p| p.status == RunStatus::Unstable)
            .map(|p| p.speed_rpm)
            .collect();
        let nc = s
            .points
            .iter()
            .filter_map(|p| p.as_ref().ok())
            .filter(|p| p.status == RunStatus::NotConverged)
            .count();
        let failed = s.points.iter().filter(|p| p.is_err()).count();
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
        let _ = writeln!(out);
    }
    out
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

/// Every speed and output of a sweep as CSV, units in the header.
pub fn sweep_csv(sweeps: &[DesignSweep]) -> Result<String, csv::Error> {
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
    for p in 1..=4 {
        for axis in ["x", "y"] {
            header.push(format!("m{p}_{axis}_rms_m_s2"));
            header.push(format!("m{p}_{axis}_pp_m_s2"));
        }
    }
    header.push("separated_steps".into());
    header.push("window_steps".into());
    header.push("max_floquet_multiplier".into());
    header.push("floquet_growth_rate_1_s".into());
    header.push("floquet_mode".into());
    header.push("error".into());
    w.write_record(&header)?;
    for s in sweeps {
        for p in &s.points {
            let mut rec: Vec<String> = vec![s.name.clone()];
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
                        for ax in a {
                            rec.push(format!("{:.5}", ax.rms));
                            rec.push(format!("{:.5}", ax.pp));
                        }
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
                    rec.push(String::new());
                }
                Err(e) => {
                    rec.extend(std::iter::repeat_n(String::new(), header.len() - 2));
                    rec.push(e.clone());
                }
            }
            w.write_record(&rec)?;
        }
    }
    let bytes = w
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// JSON of a sweep.
pub fn sweep_json(sweeps: &[DesignSweep], designs: &[PreparedDesign]) -> String {
    #[derive(Serialize)]
    struct J<'a> {
        name: &'a str,
        critical_speeds: Vec<CriticalSpeed>,
        points: Vec<serde_json::Value>,
    }
    let doc: Vec<J<'_>> = sweeps
        .iter()
        .zip(designs)
        .map(|(s, d)| J {
            name: &s.name,
            critical_speeds: critical_speeds(d),
            points: s
                .points
                .iter()
                .map(|p| match p {
                    Ok(p) => serde_json::to_value(p).unwrap_or_default(),
                    Err(e) => serde_json::json!({ "error": e }),
                })
                .collect(),
        })
        .collect();
    serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
}

/// The four sweep plots: (file name, plot).
pub fn sweep_plots(
    sweeps: &[DesignSweep],
    designs: &[PreparedDesign],
) -> Vec<(&'static str, LinePlot)> {
    let colors = [(200, 60, 40), (30, 100, 200), (40, 150, 60), (150, 60, 160)];
    let series = |f: &dyn Fn(&SteadyState) -> f64| -> Vec<Series> {
        sweeps
            .iter()
            .enumerate()
            .map(|(i, s)| Series {
                name: s.name.clone(),
                points: s
                    .points
                    .iter()
                    .filter_map(|p| p.as_ref().ok())
                    .map(|p| {
                        (
                            p.speed_rpm,
                            (p.status == RunStatus::Converged).then(|| f(p)),
                        )
                    })
                    .collect(),
                color: colors[i % colors.len()],
            })
            .collect()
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
    let plot = |title: &str, y: &str, f: &dyn Fn(&SteadyState) -> f64| LinePlot {
        title: title.to_string(),
        x_label: "pinion speed (rpm)".into(),
        y_label: y.to_string(),
        series: series(f),
        markers: markers.clone(),
        shaded: shaded.clone(),
        log_y: true,
    };
    vec![
        (
            "dmf_rms.png",
            plot(
                "Dynamic mesh force, RMS (grey: critical speeds, red: unstable)",
                "DMF RMS (N)",
                &|s| s.dmf.rms,
            ),
        ),
        (
            "dmf_pp.png",
            plot("Dynamic mesh force, peak-to-peak", "DMF P-P (N)", &|s| {
                s.dmf.pp
            }),
        ),
        (
            "m1x_rms.png",
            plot(
                "Housing acceleration at M1, x direction, RMS",
                "acceleration RMS (m/s²)",
                &|s| s.accel[0][0].rms,
            ),
        ),
        (
            "m4y_rms.png",
            plot(
                "Housing acceleration at M4, y direction, RMS",
                "acceleration RMS (m/s²)",
                &|s| s.accel[3][1].rms,
            ),
        ),
    ]
}
