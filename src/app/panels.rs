//! The egui panels. Each `*_ui` function draws into a `Ui` and returns intents; none touches a
//! channel.

use egui::{Color32, RichText};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};

use super::{App, DesignChoice, Intent};
use crate::sim::geometry::GeometryWarning;
use crate::units::{m_to_mm, n_per_m_to_n_per_mm, rad_to_deg};

/// The periodic steady state under the live trace.
const STEADY_COLOR: Color32 = Color32::from_gray(150);

/// Colours of the designs in every plot: Standard, HCR, the edited design.
pub const DESIGN_COLORS: [Color32; 3] = [
    Color32::from_rgb(200, 60, 40),
    Color32::from_rgb(30, 100, 200),
    Color32::from_rgb(40, 150, 60),
];

fn slider(
    ui: &mut egui::Ui,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    unit: &str,
) -> egui::Response {
    ui.add(
        egui::Slider::new(value, range)
            .text(label)
            .suffix(unit)
            .clamping(egui::SliderClamping::Always),
    )
}

/// The export-folder picker: a window that browses folders (subfolders listed, ".." goes up) and
/// sets the export folder; folders that cannot be read or written say so.
fn folder_picker_ui(app: &mut App, ctx: &egui::Context) {
    let Some(current) = app.folder_picker.clone() else {
        return;
    };
    let mut open = true;
    let mut next = None;
    let mut chosen = None;
    egui::Window::new("Export folder")
        .open(&mut open)
        .collapsible(false)
        .default_size([380.0, 320.0])
        .show(ctx, |ui| {
            ui.label(RichText::new(current.display().to_string()).monospace());
            let mut dirs: Vec<std::path::PathBuf> = match std::fs::read_dir(&current) {
                Ok(rd) => rd
                    .filter_map(Result::ok)
                    .map(|e| e.path())
                    .filter(|p| p.is_dir())
                    .filter(|p| {
                        p.file_name()
                            .and_then(|n| n.to_str())
                            .is_some_and(|n| !n.starts_with('.'))
                    })
                    .collect(),
                Err(e) => {
                    ui.colored_label(
                        Color32::from_rgb(200, 30, 30),
                        format!("cannot read this folder: {e}"),
                    );
                    Vec::new()
                }
            };
            dirs.sort();
            egui::ScrollArea::vertical()
                .max_height(200.0)
                .show(ui, |ui| {
                    if let Some(parent) = current.parent() {
                        if ui.selectable_label(false, ".. (up one folder)").clicked() {
                            next = Some(parent.to_path_buf());
                        }
                    }
                    for d in &dirs {
                        let name = d
                            .file_name()
                            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
                        if ui.selectable_label(false, format!("{name}/")).clicked() {
                            next = Some(d.clone());
                        }
                    }
                });
            let writable = std::fs::metadata(&current).is_ok_and(|m| !m.permissions().readonly());
            ui.horizontal(|ui| {
                if ui
                    .add_enabled(writable, egui::Button::new("Use this folder"))
                    .clicked()
                {
                    chosen = Some(current.clone());
                }
                if !writable {
                    ui.small("read-only: pick another folder");
                }
            });
        });
    if let Some(c) = chosen {
        app.export_dir = c;
        app.folder_picker = None;
    } else if !open {
        app.folder_picker = None;
    } else if let Some(n) = next {
        app.folder_picker = Some(n);
    }
}

/// The parameter panel: design, sliders, read-outs and checks.
pub fn params_ui(app: &mut App, ui: &mut egui::Ui) -> Vec<Intent> {
    let mut out = Vec::new();
    ui.heading("Design");
    let mut changed = false;
    ui.horizontal(|ui| {
        for (c, label) in [
            (DesignChoice::Standard, "Standard"),
            (DesignChoice::Hcr, "HCR"),
            (DesignChoice::Custom, "Custom"),
        ] {
            if ui.selectable_label(app.choice == c, label).clicked() && app.choice != c {
                if c == DesignChoice::Custom {
                    app.choice = c;
                    app.params.name = format!("custom from {}", app.params.name);
                } else {
                    app.select(c);
                }
                changed = true;
            }
        }
    });
    ui.add_space(4.0);
    let p = &mut app.params;
    let before = (p.pressure_angle_deg, p.addendum_coefficient);
    let r1 = slider(
        ui,
        &mut p.pressure_angle_deg,
        14.0..=30.0,
        "pressure angle α",
        "°",
    );
    let r2 = slider(
        ui,
        &mut p.addendum_coefficient,
        0.8..=1.6,
        "addendum coefficient ha*",
        "",
    );
    let r3 = slider(
        ui,
        &mut app.speed_rpm,
        1000.0..=15000.0,
        "pinion speed",
        " rpm",
    );
    if (p.pressure_angle_deg, p.addendum_coefficient) != before {
        if app.choice != DesignChoice::Custom {
            app.choice = DesignChoice::Custom;
            p.name = format!("custom from {}", p.name);
        }
        // The TVMS plot follows the slider at once; the dynamics restart on release.
        app.revalidate();
    }
    for r in [&r1, &r2, &r3] {
        if r.drag_stopped() || (r.changed() && !r.dragged()) {
            changed = true;
        }
    }
    egui::CollapsingHeader::new("More geometry and gearbox").show(ui, |ui| {
        let p = &mut app.params;
        let mut c = false;
        c |= slider(ui, &mut p.module_mm, 1.0..=8.0, "module", " mm").changed();
        let mut z1 = f64::from(p.teeth[0]);
        let mut z2 = f64::from(p.teeth[1]);
        c |= slider(ui, &mut z1, 12.0..=120.0, "pinion teeth z₁", "").changed();
        c |= slider(ui, &mut z2, 12.0..=200.0, "gear teeth z₂", "").changed();
        p.teeth = [z1.round() as u32, z2.round() as u32];
        c |= slider(
            ui,
            &mut p.profile_shift[0],
            -0.5..=1.0,
            "profile shift x₁",
            "",
        )
        .changed();
        c |= slider(
            ui,
            &mut p.profile_shift[1],
            -1.0..=1.0,
            "profile shift x₂",
            "",
        )
        .changed();
        c |= slider(ui, &mut p.face_width_mm, 5.0..=100.0, "face width b", " mm").changed();
        c |= slider(
            ui,
            &mut p.tip_clearance_coefficient,
            0.1..=0.4,
            "tip clearance c*",
            "",
        )
        .changed();
        let mut torque = app.study.gearbox.input_torque;
        if slider(ui, &mut torque, 10.0..=1000.0, "input torque", " N·m").changed() {
            app.study.gearbox.input_torque = torque;
            c = true;
        }
        let mut zeta = app.study.gearbox.mesh_damping_ratio;
        if slider(ui, &mut zeta, 0.0..=0.1, "mesh damping ζ", "").changed() {
            app.study.gearbox.mesh_damping_ratio = zeta;
            c = true;
        }
        if c {
            if app.choice != DesignChoice::Custom {
                app.choice = DesignChoice::Custom;
                p.name = format!("custom from {}", p.name);
            }
            app.revalidate();
            changed = true;
        }
    });
    if changed {
        out.push(Intent::Reconfigure);
    }
    ui.separator();
    ui.heading("Geometry");
    match &app.geometry {
        Ok(pair) => {
            let eps = pair.contact_ratio;
            let kind = if eps >= 2.0 {
                "HCR: 2 to 3 pairs share the load"
            } else {
                "standard: 1 to 2 pairs share the load"
            };
            ui.label(
                RichText::new(format!("contact ratio ε = {eps:.4}"))
                    .strong()
                    .size(16.0),
            );
            ui.label(kind);
            egui::Grid::new("geometry").num_columns(2).show(ui, |ui| {
                ui.label("working pressure angle α_w");
                ui.label(format!("{:.3}°", rad_to_deg(pair.working_pressure_angle)));
                ui.end_row();
                ui.label("centre distance a_w");
                ui.label(format!("{:.3} mm", m_to_mm(pair.center_distance)));
                ui.end_row();
                ui.label("tip thickness pinion / gear");
                ui.label(format!(
                    "{:.3} / {:.3} mm",
                    m_to_mm(pair.gears[0].tip_thickness),
                    m_to_mm(pair.gears[1].tip_thickness)
                ));
                ui.end_row();
            });
            if pair.warnings.is_empty() {
                ui.colored_label(
                    Color32::from_rgb(30, 130, 50),
                    "OK: all geometry checks pass",
                );
            }
            for w in &pair.warnings {
                let text = match w {
                    GeometryWarning::ThinTip { .. } | GeometryWarning::SainsotRange { .. } => {
                        w.to_string()
                    }
                };
                ui.colored_label(Color32::from_rgb(190, 120, 0), format!("Warning: {text}"));
            }
        }
        Err(e) => {
            ui.colored_label(Color32::from_rgb(200, 30, 30), format!("Error: {e}"));
            ui.label("The last valid design keeps running.");
        }
    }
    ui.separator();
    ui.heading("View");
    let mut amp = app.amplification;
    if slider(ui, &mut amp, 1.0..=3000.0, "deflection ×", "").changed() {
        app.amplification = amp;
    }
    let mut ts = app.time_scale * 1e3;
    if ui
        .add(
            egui::Slider::new(&mut ts, 0.01..=10.0)
                .logarithmic(true)
                .text("slow motion")
                .suffix(" ms per s"),
        )
        .on_hover_text("simulated milliseconds per second of wall time")
        .changed()
    {
        out.push(Intent::SetTimeScale(ts * 1e-3));
    }
    ui.horizontal(|ui| {
        let label = if app.running { "Pause" } else { "Run" };
        if ui.button(label).clicked() {
            out.push(Intent::SetRunning(!app.running));
        }
        if ui.button("Reset camera").clicked() {
            out.push(Intent::ResetCamera);
        }
    });
    ui.separator();
    ui.heading("Export");
    ui.horizontal(|ui| {
        if ui
            .button("PNG (F12)")
            .on_hover_text("the whole window at native resolution")
            .clicked()
        {
            out.push(Intent::ExportPng);
        }
        if ui.button("CSV").on_hover_text("the plotted data").clicked() {
            out.push(Intent::ExportCsv);
        }
    });
    ui.horizontal(|ui| {
        let label = ui.label("folder:");
        let mut dir = app.export_dir.display().to_string();
        let edit = egui::TextEdit::singleline(&mut dir).desired_width(170.0);
        if ui.add(edit).labelled_by(label.id).changed() {
            app.export_dir = dir.into();
        }
        if ui.button("Choose…").clicked() {
            let start = std::fs::canonicalize(&app.export_dir)
                .or_else(|_| std::env::current_dir())
                .unwrap_or_else(|_| std::path::PathBuf::from("."));
            app.folder_picker = Some(start);
        }
    });
    folder_picker_ui(app, ui.ctx());
    if !app.status.is_empty() {
        ui.small(&app.status);
    }
    if let Some(e) = &app.error {
        ui.separator();
        ui.colored_label(Color32::from_rgb(200, 30, 30), format!("Error: {e}"));
        if app.runner.as_ref().is_none_or(|r| !r.is_alive())
            && ui.button("Restart simulation").clicked()
        {
            out.push(Intent::RestartRunner);
        }
    }
    out
}

/// A plot as the panels draw it: no background fill (the panel's colour shows through: on a
/// software rasteriser a fill costs as much as drawing all its pixels once more), no
/// panning by the mouse wheel, framed by [`outline`].
fn plot(id: &str) -> Plot<'_> {
    Plot::new(id).show_background(false).allow_scroll(false)
}

/// The thin frame around a plot's area.
fn outline(ui: &egui::Ui, plot: &egui::Response) {
    ui.painter().rect_stroke(
        plot.rect,
        2.0,
        ui.visuals().widgets.noninteractive.bg_stroke,
        egui::StrokeKind::Inside,
    );
}

/// The TVMS plot: total and single pair over one mesh cycle for Standard, HCR and the edited
/// design.
pub fn tvms_ui(app: &App, ui: &mut egui::Ui, height: f32) {
    ui.label(
        RichText::new("Mesh stiffness over one mesh cycle (total: thick; one pair: thin)").strong(),
    );
    let shown = plot("tvms")
        .height(height)
        .legend(Legend::default().position(egui_plot::Corner::RightBottom))
        .x_axis_label("pinion angle in the mesh cycle (°)")
        .y_axis_label("mesh stiffness (N/mm)")
        .show(ui, |plot| {
            let names = ["Standard", "HCR", "edited"];
            for (i, t) in app.tvms.iter().enumerate() {
                let Some(t) = t else { continue };
                if i == 2 && app.choice != DesignChoice::Custom {
                    continue;
                }
                let mut total = Vec::new();
                let mut single = Vec::new();
                for r in &t.regions {
                    for k in 0..r.len() {
                        let deg = rad_to_deg(r.sigma(k) / t.pinion_base_radius);
                        total.push([deg, n_per_m_to_n_per_mm(r.total[k])]);
                        if let Some(first) = r.pair_stiffness.first() {
                            single.push([deg, n_per_m_to_n_per_mm(first[k])]);
                        }
                    }
                }
                let eps = t.contact_ratio;
                plot.line(
                    Line::new(
                        format!("{} total (ε = {eps:.2})", names[i]),
                        PlotPoints::from(total),
                    )
                    .color(DESIGN_COLORS[i])
                    .width(2.5),
                );
                plot.line(
                    Line::new(format!("{} one pair", names[i]), PlotPoints::from(single))
                        .color(DESIGN_COLORS[i].gamma_multiply(0.6))
                        .width(1.0),
                );
            }
        });
    outline(ui, &shown.response);
}

/// The live DMF trace and housing acceleration of the current run.
pub fn live_ui(app: &mut App, ui: &mut egui::Ui, height: f32) {
    let name = app.run.as_ref().map_or(String::from("—"), |(_, i)| {
        format!("{} at {:.0} rpm", i.name, i.speed_rpm)
    });
    ui.label(RichText::new(format!("Live: {name}, in slow motion")).strong())
        .on_hover_text(
            "The run starts from the static deflection: its first milliseconds are the start-up \
             transient, which settles onto the periodic steady state (grey).",
        );
    ui.horizontal(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        ui.colored_label(DESIGN_COLORS[2], "live DMF");
        ui.label("over");
        ui.colored_label(STEADY_COLOR, "the periodic steady state");
    });
    let mean = if app.traces.force.is_empty() {
        0.0
    } else {
        app.traces.force.iter().sum::<f64>() / app.traces.force.len() as f64
    };
    let t0 = app.traces.t.front().copied().unwrap_or(0.0);
    let dmf: Vec<[f64; 2]> = app
        .traces
        .t
        .iter()
        .zip(&app.traces.force)
        .map(|(t, f)| [(t - t0) * 1e3, f - mean])
        .collect();
    // The periodic steady state (one mesh period from the shooting solver) laid under the live
    // trace at the same times: the transient settles onto it.
    let steady: Option<Vec<[f64; 2]>> = app.own_history.as_ref().and_then(|h| {
        let mean = h.mean_force();
        app.traces
            .t
            .iter()
            .map(|&t| Some([(t - t0) * 1e3, h.periodic_value(&h.force, t)? - mean]))
            .collect()
    });
    let shown = plot("dmf")
        .height(height)
        .x_axis_label("time in the trace (ms)")
        .y_axis_label("DMF (N)")
        .show(ui, |plot| {
            if let Some(s) = steady {
                plot.line(
                    Line::new("steady state (periodic solution)", PlotPoints::from(s))
                        .color(STEADY_COLOR),
                );
            }
            plot.line(Line::new("live DMF", PlotPoints::from(dmf)).color(DESIGN_COLORS[2]));
        });
    outline(ui, &shown.response);
    ui.horizontal(|ui| {
        ui.label("housing");
        for p in 0..4 {
            ui.selectable_value(&mut app.accel_choice.0, p, format!("M{}", p + 1))
                .on_hover_text("housing points: M1, M2 the pinion shaft's bearing pedestals (z = 50, 250 mm); M3, M4 the gear shaft's");
        }
        ui.separator();
        for (d, name) in ["x", "y"].iter().enumerate() {
            ui.selectable_value(&mut app.accel_choice.1, d, *name)
                .on_hover_text("direction: x along the line of centres, y up");
        }
    });
    let (p, a) = app.accel_choice;
    let acc: Vec<[f64; 2]> = app
        .traces
        .t
        .iter()
        .zip(&app.traces.accel[2 * p + a])
        .map(|(t, v)| [(t - t0) * 1e3, *v])
        .collect();
    let shown = plot("accel")
        .height(height * 0.8)
        .x_axis_label("time in the trace (ms)")
        .y_axis_label(format!("M{} {} (m/s²)", p + 1, ["x", "y"][a]))
        .show(ui, |plot| {
            plot.line(
                Line::new("acceleration", PlotPoints::from(acc))
                    .color(Color32::from_rgb(120, 80, 160)),
            );
        });
    outline(ui, &shown.response);
}

/// Reads one number off a steady state.
type Measure = dyn Fn(&crate::sim::gearbox::SteadyState) -> f64;

/// The steady-state table: RMS and P-P of Standard and HCR at the current speed.
pub fn stats_ui(app: &App, ui: &mut egui::Ui) {
    ui.label(
        RichText::new(format!(
            "Steady state at {:.0} rpm, HCR vs Standard",
            app.speed_rpm
        ))
        .strong(),
    );
    let (p, a) = app.accel_choice;
    egui::Grid::new("stats")
        .striped(true)
        .num_columns(4)
        .show(ui, |ui| {
            ui.label("");
            ui.label("Standard");
            ui.label("HCR");
            ui.label("reduction");
            ui.end_row();
            let rows: [(&str, &Measure); 4] = [
                ("DMF RMS (N)", &|s| s.dmf.rms),
                ("DMF P-P (N)", &|s| s.dmf.pp),
                ("RMS (m/s²)", &move |s| s.accel[p][a].rms),
                ("P-P (m/s²)", &move |s| s.accel[p][a].pp),
            ];
            for (label, f) in rows {
                ui.label(if label.starts_with("DMF") {
                    label.to_string()
                } else {
                    format!("M{}-{} {label}", p + 1, ["x", "y"][a])
                });
                let vals: Vec<Option<f64>> = app
                    .stats
                    .iter()
                    .map(|s| {
                        s.as_ref().and_then(|s| {
                            (s.status == crate::sim::gearbox::RunStatus::Converged).then(|| f(s))
                        })
                    })
                    .collect();
                for (i, v) in vals.iter().enumerate() {
                    match (v, &app.stats[i]) {
                        (Some(v), _) => ui.label(format!("{v:.2}")),
                        (None, Some(s)) => {
                            ui.label(crate::io::dynamics_report::status_text(s.status))
                        }
                        (None, None) => ui.spinner(),
                    };
                }
                match (vals[0], vals[1]) {
                    (Some(s), Some(h)) => ui.label(format!("{:+.1} %", 100.0 * (s - h) / s)),
                    _ => ui.label("—"),
                };
                ui.end_row();
            }
        });
}

/// The sweep panel: start/cancel, progress, DMF RMS against speed with critical speeds.
pub fn sweep_ui(app: &App, ui: &mut egui::Ui, height: f32) -> Vec<Intent> {
    let mut out = Vec::new();
    ui.horizontal(|ui| {
        ui.label(RichText::new("Speed sweep, Standard vs HCR").strong());
        if app.sweep.running {
            if ui.button("Cancel").clicked() {
                out.push(Intent::CancelSweep);
            }
            let (d, t) = app.sweep.progress;
            ui.add(
                egui::ProgressBar::new(if t > 0 { d as f32 / t as f32 } else { 0.0 })
                    .desired_width(200.0)
                    .text(format!("{d}/{t} runs")),
            );
        } else if ui
            .button("Run sweep")
            .on_hover_text("the study's speed range and step (1,000–15,000 rpm every 100 rpm), periodic solver, in the background")
            .clicked()
        {
            out.push(Intent::StartSweep);
        }
    });
    if let Some(e) = &app.sweep.error {
        ui.colored_label(Color32::from_rgb(200, 30, 30), format!("Sweep error: {e}"));
    }
    ui.small("grey: critical speeds · ×: unstable (Floquet) · ○: teeth separate");
    let shown = plot("sweep")
        .height(height)
        .legend(Legend::default().position(egui_plot::Corner::LeftTop))
        .x_axis_label("pinion speed (rpm)")
        .y_axis_label("DMF RMS (N)")
        .show(ui, |plot| {
            for (i, name) in ["Standard", "HCR"].iter().enumerate() {
                let pts: Vec<[f64; 2]> = app.sweep.points[i]
                    .iter()
                    .filter_map(|(s, v)| v.map(|v| [*s, v]))
                    .collect();
                plot.line(
                    Line::new(*name, PlotPoints::from(pts))
                        .color(DESIGN_COLORS[i])
                        .width(2.0),
                );
            }
            // Unnamed items stay out of the legend; the caption above explains them.
            for (s, _) in &app.sweep.critical {
                plot.vline(VLine::new("", *s).color(Color32::GRAY));
            }
            for ((unstable, separated), color) in app
                .sweep
                .unstable
                .iter()
                .zip(&app.sweep.separated)
                .zip(DESIGN_COLORS)
            {
                for (list, shape) in [
                    (unstable, egui_plot::MarkerShape::Cross),
                    (separated, egui_plot::MarkerShape::Circle),
                ] {
                    let pts: Vec<[f64; 2]> = list.iter().map(|&s| [s, 0.0]).collect();
                    if !pts.is_empty() {
                        plot.points(
                            egui_plot::Points::new("", pts)
                                .shape(shape)
                                .radius(4.0)
                                .color(color),
                        );
                    }
                }
            }
        });
    outline(ui, &shown.response);
    out
}
