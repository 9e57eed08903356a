//! The explorer's plots as figures for a report: the same curves, axes and units from the
//! command line (`hcr-explorer figure`) and from the window's export, each with its data as
//! CSV.
//!
//! A figure is a [`LinePlot`] (drawn by [`crate::output::plot`] as PNG at any scale or as SVG)
//! and the CSV of exactly the points it draws, in long form (one row per point, the design
//! named in each row), so that a spreadsheet can redraw it.

use crate::output::plot::{LinePlot, Series};
use crate::sim::gearbox::{Channel, History, RunStatus, SteadyState};
use crate::sim::tvms::Tvms;
use crate::units::rad_to_deg;

/// The base size of a figure, pixels (scaled by the export's scale).
pub const BASE_SIZE: (u32, u32) = (1100, 650);

/// Colours of the designs in every figure and in the window, in the study's order (repeating).
pub const DESIGN_RGB: [(u8, u8, u8); 4] = [
    (200, 60, 40),
    (30, 100, 200),
    (150, 60, 160),
    (200, 140, 20),
];

/// The colour of design `i`.
pub fn design_rgb(i: usize) -> (u8, u8, u8) {
    DESIGN_RGB[i % DESIGN_RGB.len()]
}

/// A plot and the CSV of its points.
#[derive(Debug, Clone)]
pub struct Figure {
    /// What is drawn.
    pub plot: LinePlot,
    /// The drawn points, with units in the header.
    pub csv: String,
}

/// A design's curve: its name, colour and data.
#[derive(Debug, Clone, Copy)]
pub struct Curve<'a, T> {
    /// Design name.
    pub name: &'a str,
    /// Colour (r, g, b).
    pub color: (u8, u8, u8),
    /// Its data.
    pub data: &'a T,
}

/// A colour halfway to white (the one-pair curve beside the total).
fn paler((r, g, b): (u8, u8, u8)) -> (u8, u8, u8) {
    let mix = |c: u8| (f64::from(c) + 0.5 * (255.0 - f64::from(c))) as u8;
    (mix(r), mix(g), mix(b))
}

/// CSV rows under `header`, written by the csv crate (it quotes what needs quoting).
pub struct Rows(csv::Writer<Vec<u8>>);

impl Rows {
    /// Rows under `header`.
    pub fn new(header: &[&str]) -> Self {
        let mut w = csv::Writer::from_writer(Vec::new());
        // Writing into memory cannot fail.
        let _ = w.write_record(header);
        Self(w)
    }

    /// One row.
    pub fn row(&mut self, fields: &[String]) {
        let _ = self.0.write_record(fields);
    }

    /// The rows written, header first.
    pub fn text(self) -> String {
        self.0
            .into_inner()
            .ok()
            .and_then(|b| String::from_utf8(b).ok())
            .unwrap_or_default()
    }
}

/// A linear-axis plot of `series` with no markers, shading or arrows.
fn plain(title: String, x_label: &str, y_label: String, series: Vec<Series>) -> LinePlot {
    LinePlot {
        title,
        x_label: x_label.into(),
        y_label,
        series,
        markers: Vec::new(),
        shaded: Vec::new(),
        log_y: false,
        arrows: Vec::new(),
    }
}

/// The mesh stiffness over one mesh cycle of each design: the total (solid) and one pair's
/// (dashed, paler), against the pinion angle from the start of the cycle, in N/µm.
pub fn stiffness(designs: &[Curve<'_, Tvms>]) -> Figure {
    let mut series = Vec::new();
    let mut csv = Rows::new(&[
        "design",
        "pinion_angle_deg",
        "total_n_per_um",
        "one_pair_n_per_um",
    ]);
    for c in designs {
        let t = c.data;
        let mut total = Vec::new();
        let mut single = Vec::new();
        for r in &t.regions {
            for k in 0..r.len() {
                let deg = rad_to_deg(r.sigma(k) / t.pinion_base_radius);
                let k_total = r.total[k] * 1e-6;
                let k_one = r.pair_stiffness.first().map(|p| p[k] * 1e-6);
                total.push((deg, Some(k_total)));
                single.push((deg, k_one));
                csv.row(&[
                    c.name.to_string(),
                    deg.to_string(),
                    k_total.to_string(),
                    k_one.map_or_else(String::new, |v| v.to_string()),
                ]);
            }
        }
        series.push(Series {
            name: format!("{} total (ε = {:.3})", c.name, t.contact_ratio),
            points: total,
            color: c.color,
            dashed: false,
        });
        series.push(Series {
            name: format!("{} one pair", c.name),
            points: single,
            color: paler(c.color),
            dashed: true,
        });
    }
    Figure {
        plot: plain(
            "Mesh stiffness over one mesh cycle".into(),
            "pinion angle in the mesh cycle (°)",
            "mesh stiffness (N/µm)".into(),
            series,
        ),
        csv: csv.text(),
    }
}

/// What a period figure shows of a steady state's recorded mesh period.
#[derive(Debug, Clone, Copy)]
pub enum PeriodQuantity<'a> {
    /// The dynamic mesh force, N.
    MeshForce,
    /// The acceleration of an output channel (its index in the model's channels), m/s².
    Acceleration(usize, &'a Channel),
}

/// One steady-state mesh period of each design at `speed_rpm`: the dynamic mesh force or a
/// housing acceleration against the time from the start of the period, in ms.
pub fn period(
    designs: &[Curve<'_, History>],
    quantity: PeriodQuantity<'_>,
    speed_rpm: f64,
) -> Figure {
    let (title, y_label, column) = match quantity {
        PeriodQuantity::MeshForce => (
            format!("Dynamic mesh force over one mesh period at {speed_rpm:.0} rpm"),
            "dynamic mesh force (N)".to_string(),
            "mesh_force_n".to_string(),
        ),
        PeriodQuantity::Acceleration(_, ch) => (
            format!(
                "Housing acceleration at {} over one mesh period at {speed_rpm:.0} rpm",
                ch.label()
            ),
            format!("acceleration at {} (m/s²)", ch.label()),
            format!("{}_m_per_s2", ch.key()),
        ),
    };
    let mut csv = Rows::new(&["design", "speed_rpm", "time_ms", &column]);
    let mut series = Vec::new();
    for c in designs {
        let h = c.data;
        let values: &[f64] = match quantity {
            PeriodQuantity::MeshForce => &h.force,
            PeriodQuantity::Acceleration(i, _) => h.channels.get(i).map_or(&[], Vec::as_slice),
        };
        let t0 = h.t.first().copied().unwrap_or(0.0);
        let mut points = Vec::with_capacity(values.len());
        for (t, v) in h.t.iter().zip(values) {
            let ms = (t - t0) * 1e3;
            points.push((ms, Some(*v)));
            csv.row(&[
                c.name.to_string(),
                speed_rpm.to_string(),
                ms.to_string(),
                v.to_string(),
            ]);
        }
        series.push(Series {
            name: c.name.to_string(),
            points,
            color: c.color,
            dashed: false,
        });
    }
    Figure {
        plot: plain(title, "time in the mesh period (ms)", y_label, series),
        csv: csv.text(),
    }
}

/// Why a linear steady state is left out of a curve where its teeth separate.
pub const LINEAR_APART: &str = "teeth separate: the linear result is not physical";

/// The DMF RMS a sweep curve shows for a steady state, or why it shows none: not converged,
/// unstable, or the linear mesh's teeth separated (its force would pull them together). The
/// command line's figure and the explorer's sweep both take their points from here.
pub fn shown_dmf_rms(state: &SteadyState) -> Result<f64, String> {
    if state.status != RunStatus::Converged {
        return Err(state.status_text().to_string());
    }
    if linear_apart(state) {
        return Err(LINEAR_APART.to_string());
    }
    Ok(state.dmf.rms)
}

/// Whether a steady state of the linear mesh separates the teeth (F_m < 0 in its window): not
/// physical. The nonlinear mesh's contact loss is.
pub fn linear_apart(state: &SteadyState) -> bool {
    state.separated_steps > 0 && state.contact.is_none()
}

/// A design's speed sweep as the explorer holds it: DMF RMS per speed (None where there is no
/// physical steady state, with the reason).
#[derive(Debug, Clone, Default)]
pub struct SweepCurve {
    /// (speed rpm, DMF RMS N or why there is none).
    pub points: Vec<(f64, Result<f64, String>)>,
}

/// The DMF RMS over speed of each design, on a logarithmic axis, with the critical speeds
/// marked; a speed without a steady state is a gap in the curve and a row with its reason in
/// the CSV.
pub fn sweep(designs: &[Curve<'_, SweepCurve>], critical: &[(f64, String)]) -> Figure {
    let mut csv = Rows::new(&["design", "speed_rpm", "dmf_rms_n", "note"]);
    let mut series = Vec::new();
    for c in designs {
        let mut points = Vec::new();
        for (speed, v) in &c.data.points {
            points.push((*speed, v.as_ref().ok().copied()));
            let (value, note) = match v {
                Ok(v) => (v.to_string(), String::new()),
                Err(why) => (String::new(), why.clone()),
            };
            csv.row(&[c.name.to_string(), speed.to_string(), value, note]);
        }
        series.push(Series {
            name: c.name.to_string(),
            points,
            color: c.color,
            dashed: false,
        });
    }
    Figure {
        plot: LinePlot {
            markers: critical.to_vec(),
            log_y: true,
            ..plain(
                "Dynamic mesh force RMS over speed (grey: critical speeds)".into(),
                "pinion speed (rpm)",
                "DMF RMS (N, log scale)".into(),
                series,
            )
        },
        csv: csv.text(),
    }
}
