//! The egui panels. Each `*_ui` function draws one part of the explorer's state into a `Ui`
//! and returns intents; none touches a channel or computes physics.

use egui::{Color32, RichText};
use egui_plot::{Line, Plot, PlotPoints, VLine};

use super::{
    Comparison, DesignChoice, DesignEditor, ExportState, Intent, LiveRun, SteView, SweepView,
    ViewState,
};
use crate::output::figures;
use crate::sim::gearbox::{Channel, ContactLaw, GearboxSpec, RunStatus, SteadyState};
use crate::sim::relief::ReliefShape;
use crate::study::fields::{self, Field};
use crate::units::{m_to_mm, rad_to_deg};

/// The periodic steady state under the live trace.
const STEADY_COLOR: Color32 = Color32::from_gray(150);

/// Colours of the compared designs in every plot, in the study's order (repeating).
pub const DESIGN_COLORS: [Color32; 4] = {
    let c = crate::output::figures::DESIGN_RGB;
    [
        Color32::from_rgb(c[0].0, c[0].1, c[0].2),
        Color32::from_rgb(c[1].0, c[1].1, c[1].2),
        Color32::from_rgb(c[2].0, c[2].1, c[2].2),
        Color32::from_rgb(c[3].0, c[3].1, c[3].2),
    ]
};

/// Colour of the design being edited, and of the live run.
pub const EDITED_COLOR: Color32 = {
    let c = super::EDITED_RGB;
    Color32::from_rgb(c.0, c.1, c.2)
};

/// The colour of compared design `i`.
pub fn design_color(i: usize) -> Color32 {
    DESIGN_COLORS[i % DESIGN_COLORS.len()]
}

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

/// A slider over a field's whole range (logarithmic where it spans decades); `label` names the
/// quantity as the panel shows it.
fn field_slider(ui: &mut egui::Ui, value: &mut f64, field: Field, label: &str) -> egui::Response {
    let unit = if field.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", field.unit)
    };
    ui.add(
        egui::Slider::new(value, field.range())
            .text(label)
            .suffix(unit)
            .logarithmic(super::logarithmic_slider(field))
            .clamping(egui::SliderClamping::Always),
    )
    .on_hover_text(format!(
        "{}: {} to {}{}",
        field.what,
        field.min,
        field.max,
        if field.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", field.unit)
        }
    ))
}

/// A field's slider with its geometry limits marked on the track and said on hover.
fn limited_slider(
    ui: &mut egui::Ui,
    value: &mut f64,
    field: Field,
    label: &str,
    limit: &super::SliderLimit,
) -> egui::Response {
    let r = field_slider(ui, value, field, label);
    mark_limits(ui, &r, field, limit);
    r.on_hover_text(limit_text(field, limit))
}

/// Marks on a slider's track the values that fail a geometry check for the design as it is
/// otherwise (a red bar under the track).
fn mark_limits(ui: &egui::Ui, r: &egui::Response, field: Field, limit: &super::SliderLimit) {
    let width = ui.spacing().slider_width;
    let handle = r.rect.height() / 2.5;
    let (left, right) = (r.rect.left() + handle, r.rect.left() + width - handle);
    let x = |v: f64| left + super::slider_position(field, v) as f32 * (right - left);
    let y = r.rect.bottom() - 2.0;
    for &(a, b) in &limit.invalid {
        ui.painter().line_segment(
            [egui::pos2(x(a), y), egui::pos2(x(b), y)],
            egui::Stroke::new(3.0, Color32::from_rgb(210, 50, 40)),
        );
    }
}

/// A slider's hover text: its valid range for the design as it is otherwise, and what fails
/// beyond each end, in the quantity's name and unit.
fn limit_text(field: Field, limit: &super::SliderLimit) -> String {
    let unit = field.unit;
    let num = |v: f64| crate::units::significant(v, 4);
    let mut text = match limit.valid {
        Some((a, b)) => format!(
            "{}: valid for this design from {}{unit} to {}{unit} (red on the track: a geometry \
             check fails)",
            field.what,
            num(a),
            num(b)
        ),
        None => format!(
            "{}: no value gives a valid design with the other values",
            field.what
        ),
    };
    for (side, reason) in ["below", "above"].iter().zip(&limit.reasons) {
        if let (Some(why), Some((a, b))) = (reason, limit.valid) {
            let bound = if *side == "below" { a } else { b };
            text.push_str(&format!("\n{side} {}{unit}: {why}", num(bound)));
        }
    }
    text
}

/// The export-folder picker: a window that browses folders (subfolders listed, ".." goes up) and
/// sets the export folder; folders that cannot be read or written say so.
fn folder_picker_ui(export: &mut ExportState, ctx: &egui::Context) {
    let Some(current) = export.folder_picker.clone() else {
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
        export.dir = c;
        export.folder_picker = None;
    } else if !open {
        export.folder_picker = None;
    } else if let Some(n) = next {
        export.folder_picker = Some(n);
    }
}

/// The design editor: which design, its sliders, its geometry read-outs and checks.
pub fn editor_ui(
    editor: &mut DesignEditor,
    gearbox: &mut GearboxSpec,
    names: &[String],
    ui: &mut egui::Ui,
) -> Vec<Intent> {
    let mut out = Vec::new();
    ui.heading("Design");
    ui.horizontal_wrapped(|ui| {
        for (i, name) in names.iter().enumerate() {
            let on = editor.choice == DesignChoice::Study(i);
            if ui.selectable_label(on, name).clicked() && !on {
                out.push(Intent::SelectDesign(i));
            }
        }
        let custom = editor.choice == DesignChoice::Custom;
        if ui.selectable_label(custom, "Custom").clicked() && !custom {
            out.push(Intent::SelectCustom);
        }
    });
    ui.add_space(4.0);
    // A slider's change shows at once (geometry, stiffness); the run restarts on release.
    let released = |r: &egui::Response| r.drag_stopped() || (r.changed() && !r.dragged());
    let p = &mut editor.params;
    for ((value, field, label), limit) in [
        (
            &mut p.pressure_angle_deg,
            fields::PRESSURE_ANGLE,
            "pressure angle α",
        ),
        (
            &mut p.addendum_coefficient,
            fields::ADDENDUM,
            "addendum coefficient ha*",
        ),
    ]
    .into_iter()
    .zip(&editor.limits)
    {
        let r = limited_slider(ui, value, field, label, limit);
        if r.changed() || released(&r) {
            out.push(Intent::DesignEdited {
                restart: released(&r),
            });
        }
    }
    let r = field_slider(ui, &mut editor.speed_rpm, fields::SPEED, "pinion speed");
    if released(&r) {
        out.push(Intent::RunEdited { restart: true });
    }
    egui::CollapsingHeader::new("More geometry and gearbox").show(ui, |ui| {
        let p = &mut editor.params;
        let mut z = p.teeth.map(f64::from);
        let [x1, x2] = &mut p.profile_shift;
        let [z1, z2] = &mut z;
        // Each with its limits marked (in the order of LIMITED_FIELDS from its third), but
        // the face width, which no geometry check limits.
        let limited = [
            (&mut p.module_mm, fields::MODULE, "module"),
            (z1, fields::TEETH, "pinion teeth z₁"),
            (z2, fields::TEETH, "gear teeth z₂"),
            (x1, fields::PROFILE_SHIFT, "profile shift x₁"),
            (x2, fields::PROFILE_SHIFT, "profile shift x₂"),
        ];
        let mut edits: Vec<egui::Response> = limited
            .into_iter()
            .zip(&editor.limits[2..7])
            .map(|((value, field, label), limit)| limited_slider(ui, value, field, label, limit))
            .collect();
        edits.push(field_slider(
            ui,
            &mut p.face_width_mm,
            fields::FACE_WIDTH,
            "face width b",
        ));
        edits.push(limited_slider(
            ui,
            &mut p.tip_clearance_coefficient,
            fields::CLEARANCE,
            "tip clearance c*",
            &editor.limits[7],
        ));
        p.teeth = z.map(|v| v.round() as u32);
        for r in edits.drain(..) {
            if r.changed() || released(&r) {
                out.push(Intent::DesignEdited {
                    restart: released(&r),
                });
            }
        }
        // The mesh's contact law, and the backlash the nonlinear one needs.
        let mut nonlinear = gearbox.contact == ContactLaw::Nonlinear;
        if ui
            .checkbox(
                &mut nonlinear,
                "teeth may separate (nonlinear mesh with backlash)",
            )
            .on_hover_text(
                "Off: the paper's linear mesh, F = k δ + c δ̇ whatever the sign of δ. On: free \
                 flight across the backlash and back-side contact beyond it (docs/nonlinear.md).",
            )
            .changed()
        {
            gearbox.contact = if nonlinear {
                ContactLaw::Nonlinear
            } else {
                ContactLaw::Linear
            };
            out.push(Intent::RunEdited { restart: true });
        }
        if nonlinear {
            match editor.params.center_distance_mm {
                None => {
                    let mut b = editor
                        .params
                        .backlash_um
                        .unwrap_or(crate::sim::geometry::DEFAULT_BACKLASH * 1e6);
                    let r = field_slider(ui, &mut b, fields::BACKLASH, "backlash");
                    if r.changed() || released(&r) {
                        editor.params.backlash_um = Some(b);
                        out.push(Intent::DesignEdited {
                            restart: released(&r),
                        });
                    }
                }
                Some(_) => {
                    let derived = editor
                        .geometry
                        .as_ref()
                        .map_or(f64::NAN, |g| g.backlash * 1e6);
                    ui.label(format!(
                        "backlash {derived:.1} µm (from the centre distance of the study file)"
                    ));
                }
            }
        }
        for (value, field, label) in [
            (&mut gearbox.input_torque, fields::TORQUE, "input torque"),
            (
                &mut gearbox.mesh_damping_ratio,
                fields::MESH_DAMPING,
                "mesh damping ζ",
            ),
        ] {
            let r = field_slider(ui, value, field, label);
            if released(&r) {
                out.push(Intent::RunEdited { restart: true });
            }
        }
    });
    out.extend(relief_ui(
        editor,
        gearbox.contact == ContactLaw::Nonlinear,
        ui,
    ));
    ui.separator();
    geometry_ui(editor, ui);
    out
}

/// Largest relief amount the sliders offer, µm (a larger one from the study file widens it).
const RELIEF_SLIDER_UM: f64 = 50.0;

/// The tip relief of the design in the editor and its loaded contact at the gearbox's torque:
/// amount and length of each tip, the shape, the relief search, the STE figures and the
/// Harris map.
fn relief_ui(editor: &mut DesignEditor, nonlinear: bool, ui: &mut egui::Ui) -> Vec<Intent> {
    let mut out = Vec::new();
    egui::CollapsingHeader::new("Tip relief and loaded contact")
        .default_open(true)
        .show(ui, |ui| {
            let path_mm = editor
                .geometry
                .as_ref()
                .map_or(0.0, |p| m_to_mm(p.path_length()));
            let mut c = editor.params.relief.unwrap_or_default();
            let before = c;
            let amount_max = RELIEF_SLIDER_UM.max(c.pinion_um).max(c.gear_um);
            let mut changed = false;
            let mut released = false;
            for (value, range, label, unit, hover) in [
                (
                    &mut c.pinion_um,
                    0.0..=amount_max,
                    "pinion tip C_a1",
                    " µm",
                    "relief amount at the pinion's tip, along the line of action",
                ),
                (
                    &mut c.pinion_length_mm,
                    0.0..=path_mm,
                    "pinion length L_a1",
                    " mm",
                    "extent along the line of action, ending where the pinion's tip meets the gear (s_E)",
                ),
                (
                    &mut c.gear_um,
                    0.0..=amount_max,
                    "gear tip C_a2",
                    " µm",
                    "relief amount at the gear's tip, along the line of action",
                ),
                (
                    &mut c.gear_length_mm,
                    0.0..=path_mm,
                    "gear length L_a2",
                    " mm",
                    "extent along the line of action, from where the gear's tip meets the pinion (s_A)",
                ),
            ] {
                let r = slider(ui, value, range, label, unit).on_hover_text(hover);
                changed |= r.changed();
                released |= r.drag_stopped() || (r.changed() && !r.dragged());
            }
            ui.horizontal(|ui| {
                ui.label("shape");
                for shape in [ReliefShape::Linear, ReliefShape::Parabolic] {
                    let r = ui.radio_value(&mut c.shape, shape, shape.name());
                    changed |= r.changed();
                    released |= r.changed();
                }
            });
            if (changed && c != before) || released {
                // No relief is written as none, as a study file without `[pair.relief]`.
                editor.params.relief = (c != crate::study::ReliefConfig::default()).then_some(c);
                out.push(Intent::ReliefEdited { map: released });
            }
            ui.horizontal(|ui| {
                if ui
                    .button("Optimise")
                    .on_hover_text(
                        "the relief (each tip's amount and length, linear or parabolic) of least \
                         STE peak to peak at the gearbox's torque",
                    )
                    .clicked()
                {
                    out.push(Intent::OptimiseRelief);
                }
                if ui.button("No relief").clicked() && editor.params.relief.is_some() {
                    editor.params.relief = None;
                    out.push(Intent::ReliefEdited { map: true });
                }
            });
            if let Some(e) = &editor.relief_error {
                ui.colored_label(Color32::from_rgb(200, 30, 30), format!("Error: {e}"));
            }
            if editor.params.relief.is_some() {
                ui.label(if nonlinear {
                    "In the dynamics: the live run loads each pair only where its gap is closed \
                     (the table and sweep: each study design with its file's relief)."
                } else {
                    "Not in the dynamics: the linear mesh runs the unmodified involutes (tick \
                     \"teeth may separate\" for the relief in the live run, table and sweep)."
                });
            }
            if let (Some(l), Ok(pair)) = (&editor.loaded, &editor.geometry) {
                egui::Grid::new("loaded").num_columns(2).show(ui, |ui| {
                    let mut row = |a: &str, b: String| {
                        ui.label(a);
                        ui.label(b);
                        ui.end_row();
                    };
                    row(
                        "STE mean / P-P",
                        format!("{:.3} / {:.3} µm", l.ste.mean * 1e6, l.ste.peak_to_peak * 1e6),
                    );
                    row(
                        "STE 1st harmonic",
                        format!("{:.3} µm", l.ste.harmonics[0] * 1e6),
                    );
                    row(
                        "loaded contact ratio",
                        format!("{:.3} (ε = {:.3})", l.loaded_contact_ratio, pair.contact_ratio),
                    );
                    row(
                        "largest load share",
                        format!("{:.0} %", l.max_load_share * 100.0),
                    );
                    row(
                        "largest Hertz pressure",
                        l.max_hertz_pressure
                            .map_or_else(|| "—".into(), |(p, _)| format!("{:.0} MPa", p * 1e-6)),
                    );
                });
                harris_ui(editor, l.torque, ui);
            }
            ui.label(
                RichText::new("the loaded contact and the map: at the gearbox's input torque")
                    .small()
                    .color(Color32::from_gray(90)),
            );
        });
    out
}

/// The Harris map of the design in the editor: STE P-P against torque for its relief scaled
/// 0 to 2× (its own curve black), the torque marked.
fn harris_ui(editor: &DesignEditor, torque: f64, ui: &mut egui::Ui) {
    let Some(map) = &editor.harris else {
        if editor.harris_pending.is_some() {
            // Its place kept while its thread computes it, marked pending.
            ui.label(
                RichText::new("STE P-P over torque for the relief family: computing…")
                    .color(Color32::from_gray(90)),
            );
            ui.add_space(130.0);
        }
        return;
    };
    let n = map.curves.len();
    let shown = plot("harris")
        .height(150.0)
        .x_axis_label("pinion torque (N·m)")
        .y_axis_label("STE P-P (µm)")
        .show(ui, |plot| {
            for (i, c) in map.curves.iter().enumerate() {
                let pts: Vec<[f64; 2]> = map
                    .torques
                    .iter()
                    .zip(&c.peak_to_peak)
                    .map(|(t, v)| [*t, v * 1e6])
                    .collect();
                // The design's own relief black (a family member only where it has one).
                let own = editor.loaded.as_ref().is_some_and(|l| l.relief == c.relief);
                let color = if own {
                    Color32::BLACK
                } else {
                    let (r, g, b) = crate::output::plot::family_colour(i, n);
                    Color32::from_rgb(r, g, b)
                };
                let name = format!(
                    "{:.1}/{:.1} µm",
                    c.relief.pinion.amount * 1e6,
                    c.relief.gear.amount * 1e6
                );
                plot.line(plot_line(plot, name, pts).color(color).width(if own {
                    2.0
                } else {
                    1.0
                }));
            }
            plot.vline(VLine::new("torque", torque).color(Color32::from_gray(120)));
        });
    outline(ui, &shown.response);
}

/// The edited design's geometry: contact ratio, working pressure angle, centre distance, tip
/// thicknesses, and the checks.
fn geometry_ui(editor: &DesignEditor, ui: &mut egui::Ui) {
    ui.heading("Geometry");
    match &editor.geometry {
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
            let texts = editor.warnings();
            if texts.is_empty() {
                ui.colored_label(
                    Color32::from_rgb(30, 130, 50),
                    "OK: all geometry checks pass",
                );
            }
            for text in texts {
                ui.colored_label(Color32::from_rgb(190, 120, 0), format!("Warning: {text}"));
            }
        }
        Err(e) => {
            ui.colored_label(Color32::from_rgb(200, 30, 30), format!("Error: {e}"));
            ui.label("The last valid design keeps running.");
        }
    }
}

/// The view: deflection amplification, slow motion, run or pause, the camera.
pub fn view_ui(view: &mut ViewState, ui: &mut egui::Ui) -> Vec<Intent> {
    let mut out = Vec::new();
    ui.heading("View");
    slider(
        ui,
        &mut view.amplification,
        1.0..=3000.0,
        "deflection ×",
        "",
    );
    let mut ts = view.time_scale * 1e3;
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
    let mut zoom = ui.ctx().zoom_factor();
    if ui
        .add(
            egui::DragValue::new(&mut zoom)
                .range(0.5..=2.5)
                .speed(0.01)
                .fixed_decimals(2)
                .prefix("UI scale ×"),
        )
        .on_hover_text("everything larger for a projector (Ctrl + and Ctrl − too)")
        .changed()
    {
        ui.ctx().set_zoom_factor(zoom);
    }
    ui.horizontal(|ui| {
        ui.label("mesh close-up:");
        ui.selectable_value(&mut view.closeup, super::CloseupMode::Running, "running")
            .on_hover_text("the running design, its contacts live");
        ui.selectable_value(
            &mut view.closeup,
            super::CloseupMode::PaperPair,
            "Standard & HCR",
        )
        .on_hover_text("the paper's two designs one above the other, at the same angle");
        ui.selectable_value(&mut view.closeup, super::CloseupMode::Off, "off");
    });
    ui.horizontal(|ui| {
        let label = if view.running { "Pause" } else { "Run" };
        if ui.button(label).clicked() {
            out.push(Intent::SetRunning(!view.running));
        }
        ui.label("3D view:");
        for (f, label, hover) in [
            (
                super::Framing::Mesh,
                "mesh",
                "the meshing teeth, close (double-click the view to come back)",
            ),
            (
                super::Framing::Gearbox,
                "whole gearbox",
                "both shafts, the gears, bearings and pedestals",
            ),
        ] {
            if ui
                .selectable_label(view.framing == f, label)
                .on_hover_text(hover)
                .clicked()
            {
                out.push(Intent::Frame(f));
            }
        }
    });
    out
}

/// Exports: PNG and CSV buttons, the folder and its picker, the last export's status.
pub fn export_ui(export: &mut ExportState, ui: &mut egui::Ui) -> Vec<Intent> {
    let mut out = Vec::new();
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
        if ui
            .button("Figures")
            .on_hover_text(
                "each plot alone for a report, as `hcr-explorer figure` draws it: PNG at the \
                 scale, SVG and the plot's CSV",
            )
            .clicked()
        {
            out.push(Intent::ExportFigures);
        }
        ui.add(
            egui::DragValue::new(&mut export.scale)
                .range(0.25..=8.0)
                .speed(0.05)
                .prefix("PNG scale ×"),
        )
        .on_hover_text("× the 1100 × 650 base: 2.25 is the width of A4 at 300 dpi");
    });
    ui.horizontal(|ui| {
        let label = ui.label("folder:");
        let mut dir = export.dir.display().to_string();
        let edit = egui::TextEdit::singleline(&mut dir).desired_width(170.0);
        if ui.add(edit).labelled_by(label.id).changed() {
            export.dir = dir.into();
        }
        if ui.button("Choose…").clicked() {
            let start = std::fs::canonicalize(&export.dir)
                .or_else(|_| std::env::current_dir())
                .unwrap_or_else(|_| std::path::PathBuf::from("."));
            export.folder_picker = Some(start);
        }
    });
    folder_picker_ui(export, ui.ctx());
    if !export.status.is_empty() {
        ui.small(&export.status);
    }
    out
}

/// The compared set: add the editor's design under a name, choose the baseline of the
/// reductions, remove a design of the user's, save the whole study.
pub fn comparison_ui(
    compare: &mut Comparison,
    editor_valid: bool,
    ui: &mut egui::Ui,
) -> Vec<Intent> {
    let mut out = Vec::new();
    ui.heading("Compared designs");
    let added = compare.designs.len() - compare.first_added.min(compare.designs.len());
    let mut baseline = compare.baseline;
    for (i, d) in compare.designs.iter().enumerate() {
        ui.horizontal(|ui| {
            ui.radio_value(&mut baseline, i, "")
                .on_hover_text("the baseline: the table's reductions are against it");
            ui.colored_label(design_color(i), &d.name);
            if let Some(t) = &d.tvms {
                ui.small(format!("ε = {:.3}", t.contact_ratio));
            }
            if i >= compare.first_added && ui.small_button("remove").clicked() {
                out.push(Intent::RemoveDesign(i));
            }
        });
    }
    if baseline != compare.baseline {
        out.push(Intent::SetBaseline(baseline));
    }
    ui.horizontal(|ui| {
        let label = ui.label("name:");
        ui.add(egui::TextEdit::singleline(&mut compare.new_name).desired_width(110.0))
            .labelled_by(label.id);
        let room = added < super::MAX_USER_DESIGNS;
        let button = ui.add_enabled(
            room && editor_valid,
            egui::Button::new("Add editor's design"),
        );
        let button = if !editor_valid {
            button.on_disabled_hover_text("the design in the editor fails a geometry check")
        } else if !room {
            button.on_disabled_hover_text(format!(
                "{} designs of yours at most: remove one first",
                super::MAX_USER_DESIGNS
            ))
        } else {
            button.on_hover_text("a column in the table and a curve in the sweep")
        };
        if button.clicked() {
            out.push(Intent::AddToComparison(compare.new_name.clone()));
        }
    });
    ui.horizontal(|ui| {
        let label = ui.label("study file:");
        ui.add(
            egui::TextEdit::singleline(&mut compare.open_path)
                .hint_text("path/to/study.toml")
                .desired_width(140.0),
        )
        .labelled_by(label.id);
        if ui
            .add_enabled(
                !compare.open_path.trim().is_empty(),
                egui::Button::new("Open"),
            )
            .on_hover_text("a study file (a saved one, or any): its designs are compared")
            .clicked()
        {
            out.push(Intent::OpenStudy(compare.open_path.trim().into()));
        }
    });
    if ui
        .button("Save study…")
        .on_hover_text(
            "every compared design, the gearbox and the settings as a study file in the export \
             folder (open it with hcr-explorer --config FILE)",
        )
        .clicked()
    {
        out.push(Intent::SaveStudy);
    }
    out
}

/// The run's error, if any, and the button that restarts a stopped simulation thread.
pub fn error_ui(live: &LiveRun, runner_alive: bool, ui: &mut egui::Ui) -> Vec<Intent> {
    let mut out = Vec::new();
    if let Some(e) = &live.error {
        ui.separator();
        ui.colored_label(Color32::from_rgb(200, 30, 30), format!("Error: {e}"));
        if !runner_alive && ui.button("Restart simulation").clicked() {
            out.push(Intent::RestartRunner);
        }
    }
    out
}

/// A plot as the panels draw it: no background fill (the panel's colour shows through: on a
/// software rasteriser a fill costs as much as drawing all its pixels once more), no
/// panning by the mouse wheel, framed by [`outline`].
fn plot(id: &str) -> Plot<'_> {
    Plot::new(id)
        // One of each in the window: an id of its own name, for the layout tests to find.
        .id(plot_id(id))
        .show_background(false)
        .allow_scroll(false)
        // x labels down to 30 points apart (egui_plot's 60 suit long numbers; a label wider
        // than its spacing is still left out): a 200-point plot keeps three or more. Thousands
        // separated, as on the y axes.
        .custom_x_axes(vec![egui_plot::AxisHints::new_x()
            .label_spacing(30.0..=45.0)
            .formatter(|mark, _| axis_number(mark.value, mark.step_size))])
        // Marks far enough apart for their labels: 34 points for a number under the axis,
        // 13 beside it, an 11-point label's height (egui_plot leaves out a label taller or
        // wider than its spacing).
        .x_grid_spacer(|input| nice_marks(input, 34.0))
        .y_grid_spacer(|input| nice_marks(input, 13.0))
        .y_axis_formatter(|mark, _| axis_number(mark.value, mark.step_size))
}

/// `pts` as a plot's points, less the points that draw nothing: those within a quarter of a
/// pixel of the line through their neighbours ([`crate::output::simplify`]). The scale is the
/// larger of the plot's last frame's and the plot's size over the line's own extent: at least
/// the scale it is drawn at, except in the frame of a zoom (egui_plot applies it after this
/// runs), which may be coarser by the zoom's factor until the next frame. A software
/// rasteriser pays for every segment, and the stiffness and STE curves are long smooth runs.
fn drawn(plot: &egui_plot::PlotUi<'_>, pts: Vec<[f64; 2]>) -> PlotPoints<'static> {
    if every_point() {
        return PlotPoints::from(pts);
    }
    let (lo, hi) = pts
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        );
    let size = plot.response().rect.size();
    let last = plot.transform().dpos_dvalue();
    let axis = |k: usize, px: f32| -> f64 {
        let extent = hi[k] - lo[k];
        if extent == 0.0 {
            // Every point on one line across this axis: no distance along it.
            return 1.0;
        }
        let own = f64::from(px) / extent;
        [own, last[k].abs()]
            .into_iter()
            .filter(|s| s.is_finite() && *s > 0.0)
            .fold(f64::NAN, f64::max)
    };
    let scale = [axis(0, size.x), axis(1, size.y)];
    let tolerance = 0.25 / f64::from(plot.ctx().pixels_per_point());
    PlotPoints::from(crate::output::simplify::simplify(&pts, scale, tolerance))
}

/// A line of `pts` in `plot` named `name`, [`drawn`]: without egui_plot's bands (a column of
/// pixels drawn as one span), which the simplified points do not need and which draw a jump
/// between two far-apart points as a slanted band.
fn plot_line(
    plot: &egui_plot::PlotUi<'_>,
    name: impl Into<String>,
    pts: Vec<[f64; 2]>,
) -> Line<'static> {
    Line::new(name, drawn(plot, pts)).allow_band(every_point())
}

/// `HCR_SIMPLIFY=0`: every point drawn, in egui_plot's bands where they are denser than the
/// pixels (as before the simplification, to measure what it saves).
fn every_point() -> bool {
    static EVERY_POINT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *EVERY_POINT.get_or_init(|| std::env::var("HCR_SIMPLIFY").is_ok_and(|v| v == "0"))
}

/// The id of the window's plot named `name` ("tvms", "ste", "dmf", "accel", "sweep",
/// "harris"): its egui_plot memory holds the frame it was drawn in.
pub fn plot_id(name: &str) -> egui::Id {
    egui::Id::unique(("hcr-explorer plot", name))
}

/// The y axis of a short plot (the column's two stacked plots in a small window): labels in
/// a smaller type, allowed 12 to 16 points apart (egui_plot's 20, and a label no taller than
/// its spacing, leave a plot of 40 points none).
///
/// The title, turned along the axis, is `label` where the plot (`height` with its x axis) is
/// long enough for it, else `short`: a title longer than its axis runs over the text above.
fn short_y_axis(label: &str, short: &str, height: f32) -> egui_plot::AxisHints<'static> {
    // 11-point text: about 6 points a character; the x axis takes about 34 points.
    let fits = |t: &str| t.chars().count() as f32 * 6.0 <= height - 34.0;
    let title = if fits(label) { label } else { short };
    egui_plot::AxisHints::new_y()
        .label(RichText::new(title).size(11.0))
        .formatter(|mark, _| axis_number(mark.value, mark.step_size))
        .label_spacing(12.0..=16.0)
        .tick_label_font(egui::FontId::proportional(11.0))
}

/// An axis label: thousands separated, with the decimals the grid step needs (0.5 steps: one).
fn axis_number(value: f64, step: f64) -> String {
    if step >= 1.0 || value == 0.0 {
        crate::units::group_thousands(value.round() as i64)
    } else {
        let decimals = (-step.log10().floor()).clamp(1.0, 6.0) as usize;
        format!("{value:.decimals$}")
    }
}

/// `plot` (`height` tall with an x axis, `titled` or with numbers only) with its y range out
/// to whole grid steps around `values`: two to four steps aimed at (one more where the values
/// straddle a step), each about 18 points of its frame or more, so that the axis has a
/// labelled mark at each end and three or more in all (the marks of [`nice_marks`] are then
/// that step or a finer one).
fn whole_steps<'a>(
    plot: Plot<'a>,
    values: impl Iterator<Item = f64>,
    height: f32,
    titled: bool,
) -> Plot<'a> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if hi <= lo {
        return plot;
    }
    let frame = height - if titled { 34.0 } else { 18.0 };
    let steps = (frame / 18.0).floor().clamp(2.0, 4.0);
    let step = nice_step((hi - lo) / f64::from(steps));
    let bottom = (lo / step).floor() * step;
    let mut top = (hi / step).ceil() * step;
    // All the values inside one step: a second, for a third mark.
    if top - bottom < 1.5 * step {
        top += step;
    }
    plot.include_y(bottom).include_y(top)
}

/// The height of an x axis title under its tick labels (points).
pub const X_TITLE: f32 = 16.0;

/// The thin frame around a plot's area.
fn outline(ui: &egui::Ui, plot: &egui::Response) {
    ui.painter().rect_stroke(
        plot.rect,
        2.0,
        ui.visuals().widgets.noninteractive.bg_stroke,
        egui::StrokeKind::Inside,
    );
}

/// The stiffness plot: total and one pair over a mesh cycle for every compared design and the
/// edited one, up to `height` tall. It and the loaded-contact plot under it share the column
/// (less `below`, that block's text rows) so that their data areas are as tall; without
/// `x_title` (the plot under it has the same x axis and says it) its x axis has only numbers.
pub fn tvms_ui(
    compare: &Comparison,
    editor: &DesignEditor,
    pinion_angle: Option<f64>,
    ui: &mut egui::Ui,
    height: f32,
    below: f32,
    x_title: bool,
) {
    let edited = (editor.choice == DesignChoice::Custom)
        .then_some(editor.tvms.as_ref())
        .flatten()
        // While the edit fails a check the curve is the last valid one, and says so.
        .map(|t| {
            let name = if editor.geometry.is_ok() {
                "edited"
            } else {
                "last valid edit"
            };
            (name.to_string(), t, EDITED_COLOR)
        });
    let curves: Vec<_> = compare
        .designs
        .iter()
        .enumerate()
        .filter_map(|(i, d)| {
            d.tvms
                .as_ref()
                .map(|t| (d.name.clone(), t, design_color(i)))
        })
        .chain(edited)
        .collect();
    // The title and the key above the plot, not over its curves; each design's contact ratio
    // beside its strip under the plot (a row of text fewer for the plots).
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 6.0;
        ui.label(RichText::new("Mesh stiffness:").strong())
            .on_hover_text(
                "thick lines: the mesh stiffness, all pairs in contact; thin: one pair along \
                 its path. Under the plot: the pairs in contact over the cycle, each design's \
                 contact ratio ε at the left",
            );
        for (name, _, color) in &curves {
            ui.add(
                egui::Label::new(RichText::new(name).color(*color))
                    .wrap_mode(egui::TextWrapMode::Extend),
            );
        }
    });
    // The pairs-in-contact strips under the plot, then the loaded-contact block: its rows and
    // a plot whose x title is the 16 points this one may leave out.
    let strip = 12.0;
    let strips = strip * curves.len() as f32 + 2.0;
    let untitled = if x_title { 0.0 } else { X_TITLE };
    let height = ((ui.available_height() - strips - below - 12.0 - untitled) / 2.0)
        .min(height)
        .max(40.0);
    // Each design's total and one pair's stiffness (degrees, N/µm), in the order of `curves`.
    let lines: Vec<[Vec<[f64; 2]>; 2]> = curves
        .iter()
        .map(|(_, t, _)| {
            let mut total = Vec::new();
            let mut single = Vec::new();
            for r in &t.regions {
                for k in 0..r.len() {
                    let deg = rad_to_deg(r.sigma(k) / t.pinion_base_radius);
                    total.push([deg, r.total[k] * 1e-6]);
                    if let Some(first) = r.pair_stiffness.first() {
                        single.push([deg, first[k] * 1e-6]);
                    }
                }
            }
            [total, single]
        })
        .collect();
    let values = lines.iter().flatten().flatten().map(|p| p[1]);
    let mut tvms_plot = whole_steps(plot("tvms"), values, height, x_title)
        .height(height)
        .custom_y_axes(vec![short_y_axis("mesh stiffness (N/µm)", "N/µm", height)]);
    if x_title {
        tvms_plot = tvms_plot.x_axis_label("pinion angle in the mesh cycle (°)");
    }
    let shown = tvms_plot.show(ui, |plot| {
        for ([total, single], (name, t, color)) in lines.into_iter().zip(&curves) {
            let (eps, color) = (t.contact_ratio, *color);
            plot.line(
                plot_line(plot, format!("{name} total (ε = {eps:.2})"), total)
                    .color(color)
                    .width(2.5),
            );
            plot.line(
                plot_line(plot, format!("{name} one pair"), single)
                    .color(color.gamma_multiply(0.6))
                    .width(1.0),
            );
        }
    });
    outline(ui, &shown.response);
    // Pairs in contact over the cycle, one strip per design under the plot's own x axis, with
    // the run's angle moving along it.
    let (rect, _) = ui.allocate_exact_size(
        egui::vec2(ui.available_width(), strip * curves.len() as f32 + 2.0),
        egui::Sense::hover(),
    );
    let painter = ui.painter_at(rect);
    let x = |deg: f64| shown.transform.position_from_point_x(deg);
    for (k, (_, t, color)) in curves.iter().enumerate() {
        let top = rect.top() + k as f32 * strip;
        for r in &t.regions {
            let (a, b) = (
                rad_to_deg(r.sigma_start / t.pinion_base_radius),
                rad_to_deg(r.sigma_end / t.pinion_base_radius),
            );
            let band = egui::Rect::from_min_max(
                egui::pos2(x(a), top + 1.0),
                egui::pos2(x(b), top + strip - 1.0),
            );
            painter.rect_filled(
                band,
                0.0,
                super::closeup::zone_color(r.pairs).gamma_multiply(0.8),
            );
            painter.text(
                band.center(),
                egui::Align2::CENTER_CENTER,
                super::closeup::pair_count(r.pairs),
                egui::FontId::proportional(10.0),
                Color32::WHITE,
            );
        }
        // The contact ratio in the gutter under the plot's y axis, in the design's colour.
        painter.text(
            egui::pos2(shown.response.rect.left() - 3.0, top + strip / 2.0),
            egui::Align2::RIGHT_CENTER,
            format!("ε {:.2}", t.contact_ratio),
            egui::FontId::proportional(10.5),
            *color,
        );
        if let Some(theta) = pinion_angle {
            let at = x(rad_to_deg(t.cycle_position(theta) / t.pinion_base_radius));
            painter.line_segment(
                [egui::pos2(at, top), egui::pos2(at, top + strip)],
                egui::Stroke::new(2.5, Color32::BLACK),
            );
        }
    }
}

/// The loaded contact of every compared design (each its own relief) and of the editor's when it
/// differs: the STE over one mesh cycle, or one pair's load share along the path of contact.
pub fn ste_ui(
    compare: &Comparison,
    editor: &DesignEditor,
    editor_differs: bool,
    view: &mut ViewState,
    ui: &mut egui::Ui,
    height: f32,
) {
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new("Loaded:").strong())
            .on_hover_text("the loaded tooth contact of each design at the gearbox's torque");
        ui.radio_value(&mut view.ste_view, SteView::Ste, "STE")
            .on_hover_text("the loaded static transmission error over one mesh cycle");
        ui.radio_value(&mut view.ste_view, SteView::Share, "load share")
            .on_hover_text("the share of the load one pair carries along the path of contact");
    });
    // (name, loaded contact, colour, pinion base radius for the angle axis).
    let edited = editor_differs
        .then_some(editor.loaded.as_ref().zip(editor.tvms.as_ref()))
        .flatten()
        .map(|(l, t)| {
            (
                // As the stiffness legend and the table name it.
                "edited".to_string(),
                l,
                EDITED_COLOR,
                t.pinion_base_radius,
            )
        });
    let curves: Vec<_> = compare
        .designs
        .iter()
        .enumerate()
        .filter_map(|(i, d)| {
            let (l, t) = d.loaded.as_ref().zip(d.tvms.as_ref())?;
            Some((d.name.clone(), l, design_color(i), t.pinion_base_radius))
        })
        .chain(edited)
        .collect();
    let (x_label, y_label, y_short) = match view.ste_view {
        SteView::Ste => ("pinion angle in the mesh cycle (°)", "STE (µm)", "µm"),
        SteView::Share => (
            "position on the line of action from T₁ (mm)",
            "load share (%)",
            "share (%)",
        ),
    };
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 6.0;
        // The quantity once, then a number per design.
        ui.label(match view.ste_view {
            SteView::Ste => "P-P (µm):",
            SteView::Share => "loaded ε:",
        });
        for (name, l, color, _) in &curves {
            let text = match view.ste_view {
                SteView::Ste => format!("{name} {:.2}", l.ste.peak_to_peak * 1e6),
                SteView::Share => format!("{name} {:.2}", l.loaded_contact_ratio),
            };
            ui.colored_label(*color, text);
        }
        if let Some(l) = curves.first().map(|c| c.1) {
            ui.label(
                RichText::new(format!("at {:.0} N·m", l.torque)).color(Color32::from_gray(90)),
            );
        }
    });
    // What the column has left, up to `height` (narrow windows wrap the text rows above).
    let height = (ui.available_height() - 2.0).clamp(40.0, height);
    let lines: Vec<(String, Color32, Vec<[f64; 2]>)> = curves
        .iter()
        .map(|(name, l, color, r)| {
            let pts: Vec<[f64; 2]> = match view.ste_view {
                SteView::Ste => l
                    .positions
                    .iter()
                    .map(|p| [rad_to_deg(p.sigma / r), p.ste * 1e6])
                    .collect(),
                SteView::Share => l
                    .load_share_along_path()
                    .into_iter()
                    .map(|(s, share)| [m_to_mm(s), share * 100.0])
                    .collect(),
            };
            let label = match view.ste_view {
                SteView::Ste => format!("{name}: P-P {:.2} µm", l.ste.peak_to_peak * 1e6),
                SteView::Share => format!("{name}: loaded ε {:.2}", l.loaded_contact_ratio),
            };
            (label, *color, pts)
        })
        .collect();
    // A short plot (about 45 points of data at 1280 × 800): its y range out to whole steps
    // and a short plot's axis, so that it keeps three labels or more.
    let ste_plot = plot("ste")
        .height(height)
        .x_axis_label(x_label)
        .custom_y_axes(vec![short_y_axis(y_label, y_short, height)]);
    let shown = whole_steps(
        ste_plot,
        lines.iter().flat_map(|l| l.2.iter().map(|p| p[1])),
        height,
        true,
    )
    .show(ui, |plot| {
        for (label, color, pts) in lines {
            plot.line(plot_line(plot, label, pts).color(color).width(2.0));
        }
    });
    outline(ui, &shown.response);
}

/// The live DMF trace and a channel's acceleration of the current run, and the channel picker.
pub fn live_ui(live: &LiveRun, view: &mut ViewState, ui: &mut egui::Ui, height: f32) {
    let name = live.run.as_ref().map_or(String::from("—"), |(_, i)| {
        format!("{} at {:.0} rpm", i.name, i.speed_rpm)
    });
    ui.label(RichText::new(format!("Live: {name}, in slow motion")).strong())
        .on_hover_text(
            "The run starts from the static deflection: its first milliseconds are the start-up \
             transient, which settles onto the periodic steady state (grey).",
        );
    ui.horizontal(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        ui.colored_label(EDITED_COLOR, "live DMF");
        ui.label("over");
        ui.colored_label(STEADY_COLOR, "the periodic steady state");
    });
    let tr = &live.traces;
    let mean = if tr.force.is_empty() {
        0.0
    } else {
        tr.force.iter().sum::<f64>() / tr.force.len() as f64
    };
    let t0 = tr.t.front().copied().unwrap_or(0.0);
    let dmf: Vec<[f64; 2]> =
        tr.t.iter()
            .zip(&tr.force)
            .map(|(t, f)| [(t - t0) * 1e3, f - mean])
            .collect();
    // The periodic steady state (one mesh period) laid under the live trace at the same times:
    // the transient settles onto it.
    let steady: Option<Vec<[f64; 2]>> = live.history.as_ref().and_then(|h| {
        let mean = h.mean_force();
        tr.t.iter()
            .map(|&t| Some([(t - t0) * 1e3, h.periodic_value(&h.force, t)? - mean]))
            .collect()
    });
    let values = dmf.iter().chain(steady.iter().flatten()).map(|p| p[1]);
    let shown = whole_steps(plot("dmf"), values, height, true)
        .height(height)
        .x_axis_label("time in the trace (ms)")
        .custom_y_axes(vec![short_y_axis("DMF (N)", "N", height)])
        .show(ui, |plot| {
            if let Some(s) = steady {
                plot.line(
                    plot_line(plot, "steady state (periodic solution)", s).color(STEADY_COLOR),
                );
            }
            plot.line(plot_line(plot, "live DMF", dmf).color(EDITED_COLOR));
        });
    outline(ui, &shown.response);
    let channels: &[Channel] = live.run.as_ref().map_or(&[], |(_, i)| &i.channels);
    channel_picker_ui(channels, &mut view.channel, ui);
    let label = channels
        .get(view.channel)
        .map_or_else(|| "acceleration".to_string(), Channel::label);
    let acc: Vec<[f64; 2]> = tr
        .channels
        .get(view.channel)
        .map(|q| {
            tr.t.iter()
                .zip(q)
                .map(|(t, v)| [(t - t0) * 1e3, *v])
                .collect()
        })
        .unwrap_or_default();
    let shown = whole_steps(plot("accel"), acc.iter().map(|p| p[1]), height * 0.8, true)
        .height(height * 0.8)
        .x_axis_label("time in the trace (ms)")
        .custom_y_axes(vec![short_y_axis(
            &format!("{label} ({})", Channel::UNIT),
            Channel::UNIT,
            height * 0.8,
        )])
        .show(ui, |plot| {
            plot.line(plot_line(plot, "acceleration", acc).color(Color32::from_rgb(120, 80, 160)));
        });
    outline(ui, &shown.response);
}

/// Point and direction buttons over the model's channels (each point has an x and a y).
fn channel_picker_ui(channels: &[Channel], choice: &mut usize, ui: &mut egui::Ui) {
    let Some(current) = channels.get(*choice) else {
        return;
    };
    let (point, axis) = (current.point.clone(), current.axis);
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        ui.label("housing");
        let mut points: Vec<&str> = Vec::new();
        for c in channels {
            if !points.contains(&c.point.as_str()) {
                points.push(&c.point);
            }
        }
        for p in points {
            let on = p == point;
            if ui
                .selectable_label(on, p)
                .on_hover_text("a measurement point of the study's gearbox")
                .clicked()
            {
                if let Some(i) = channels.iter().position(|c| c.point == p && c.axis == axis) {
                    *choice = i;
                }
            }
        }
        ui.separator();
        for c in channels.iter().filter(|c| c.point == point) {
            let on = c.axis == axis;
            if ui
                .selectable_label(on, c.axis.name())
                .on_hover_text("direction: x along the line of centres, y up")
                .clicked()
            {
                if let Some(i) = channels.iter().position(|d| d == c) {
                    *choice = i;
                }
            }
        }
    });
}

/// Reads one number off a steady state.
type Measure = dyn Fn(&SteadyState) -> f64;

/// The steady-state table: RMS and P-P of every compared design at the current speed, with the
/// reduction of the others against the baseline.
pub fn stats_ui(
    compare: &Comparison,
    edited: Option<(String, Option<&SteadyState>)>,
    sweep: &SweepView,
    channels: &[Channel],
    channel: usize,
    editor_speed: f64,
    ui: &mut egui::Ui,
) {
    ui.horizontal_wrapped(|ui| {
        ui.label(
            RichText::new(format!(
                "Steady state at {} rpm",
                thousands(compare.speed_rpm)
            ))
            .strong(),
        );
        // While the speed slider is held the numbers stay those of the table's speed: said so.
        if (editor_speed - compare.speed_rpm).abs() > 1e-6 {
            ui.label(
                RichText::new(format!("({} rpm pending)", thousands(editor_speed)))
                    .color(Color32::from_rgb(170, 90, 0)),
            )
            .on_hover_text("the table follows the speed slider once it is released");
        }
    });
    let label = channels.get(channel).map(Channel::label);
    // Wider than its column (many compared designs, a narrow window): it scrolls sideways
    // rather than cut a column off.
    egui::ScrollArea::horizontal()
        .id_salt("stats_scroll")
        .show(ui, |ui| stats_grid(compare, edited, label, channel, ui));
    stats_notes(compare, sweep, ui);
}

/// The table's grid: a row per quantity, a column per design and its reduction; the edited
/// design (where it is not one compared) last, in the edited colour, pending until the live
/// run's steady state is in.
fn stats_grid(
    compare: &Comparison,
    edited: Option<(String, Option<&SteadyState>)>,
    label: Option<String>,
    channel: usize,
    ui: &mut egui::Ui,
) {
    let base = compare.baseline;
    let base_name = compare
        .designs
        .get(base)
        .map_or_else(String::new, |d| d.name.clone());
    // (name, colour, steady state, whether it is being computed).
    let mut columns: Vec<(String, Color32, Option<&SteadyState>)> = compare
        .designs
        .iter()
        .enumerate()
        .map(|(i, d)| (d.name.clone(), design_color(i), d.stats.as_ref()))
        .collect();
    let edited_hover = edited.as_ref().map(|(name, _)| {
        format!(
            "{name}: the design in the editor, not in the compared set (\"Add editor's design\" \
             keeps it); its steady state is the live run's"
        )
    });
    // Headed "edited", as the stiffness legend names it; the hover gives its name.
    if let Some((_, stats)) = edited {
        columns.push(("edited".into(), EDITED_COLOR, stats));
    }
    let n = columns.len();
    // Two designs: a column for each value and one for the reduction. Three or more: the
    // reduction under each value, so that the table keeps to its column (at 1,024 wide too).
    let stacked = n >= 3;
    let reduction_hover = format!("reduction against {base_name}, the baseline");
    egui::Grid::new("stats")
        .spacing([if stacked { 10.0 } else { 6.0 }, 3.0])
        .striped(true)
        .num_columns(if stacked { n + 1 } else { 2 * n })
        .show(ui, |ui| {
            if stacked {
                ui.label(
                    RichText::new(format!("under each: vs {base_name}"))
                        .small()
                        .color(Color32::from_gray(100)),
                )
                .on_hover_text(&reduction_hover);
            } else {
                ui.label("");
            }
            for (i, (name, color, _)) in columns.iter().enumerate() {
                // A long name (an added design's) is cut to the width of a number; the hover
                // gives it whole.
                let long = stacked && name.chars().count() > 9;
                let shown: String = if long {
                    name.chars().take(7).chain(['…']).collect()
                } else {
                    name.clone()
                };
                let r = ui.colored_label(*color, shown);
                let r = if long { r.on_hover_text(name) } else { r };
                if let (Some(h), true) = (&edited_hover, i == compare.designs.len()) {
                    r.on_hover_text(h);
                }
                if i != base && !stacked {
                    ui.label(format!("vs {base_name}"))
                        .on_hover_text(&reduction_hover);
                }
            }
            ui.end_row();
            let mut rows: Vec<(String, Box<Measure>)> = vec![
                ("DMF RMS (N)".into(), Box::new(|s: &SteadyState| s.dmf.rms)),
                ("DMF P-P (N)".into(), Box::new(|s: &SteadyState| s.dmf.pp)),
            ];
            if let Some(l) = &label {
                rows.push((
                    format!("{l} RMS (m/s²)"),
                    Box::new(move |s: &SteadyState| {
                        s.accel.get(channel).map_or(f64::NAN, |a| a.rms)
                    }),
                ));
                rows.push((
                    format!("{l} P-P (m/s²)"),
                    Box::new(move |s: &SteadyState| {
                        s.accel.get(channel).map_or(f64::NAN, |a| a.pp)
                    }),
                ));
            }
            for (label, f) in rows {
                ui.label(label);
                let value = |stats: Option<&SteadyState>| {
                    stats.and_then(|s| (s.status == RunStatus::Converged).then(|| f(s)))
                };
                let base_value = columns.get(base).and_then(|c| value(c.2));
                for (i, (_, _, stats)) in columns.iter().enumerate() {
                    let reduction = match (base_value, value(*stats)) {
                        (Some(b), Some(v)) => format!("{:+.1} %", 100.0 * (b - v) / b),
                        _ => "—".to_string(),
                    };
                    if stacked {
                        ui.vertical(|ui| {
                            ui.spacing_mut().item_spacing.y = 0.0;
                            value_cell(value(*stats), *stats, ui);
                            if i != base {
                                ui.label(
                                    RichText::new(&reduction)
                                        .small()
                                        .color(Color32::from_gray(90)),
                                );
                            }
                        });
                        continue;
                    }
                    value_cell(value(*stats), *stats, ui);
                    if i != base {
                        ui.label(reduction);
                    }
                }
                ui.end_row();
            }
        });
}

/// One value of the table: the number (flagged where the linear mesh's teeth separate), the
/// status where the run did not converge, a spinner while it is computed.
fn value_cell(value: Option<f64>, stats: Option<&SteadyState>, ui: &mut egui::Ui) {
    // The linear mesh's teeth separated: the flag the command line prints.
    let apart = stats.is_some_and(figures::linear_apart);
    match (value, stats) {
        (Some(v), _) if apart => ui
            .label(
                RichText::new(format!("{} (apart)", thousands(v)))
                    .color(Color32::from_rgb(190, 40, 30)),
            )
            .on_hover_text(
                "the teeth separate: the linear result is not physical (the nonlinear mesh, \
                 --contact nonlinear, models contact loss)",
            ),
        (Some(v), _) => ui.label(if v.abs() >= 10.0 {
            thousands(v)
        } else {
            format!("{v:.2}")
        }),
        (None, Some(s)) => ui.label(s.status_text()),
        (None, None) => ui.spinner(),
    };
}

/// Notes under the table: where two steady states coexist at its speed.
fn stats_notes(compare: &Comparison, sweep: &SweepView, ui: &mut egui::Ui) {
    // With the nonlinear mesh the sweep knows where two steady states coexist: say so at this
    // speed (the table shows the one found from the linear solution).
    let coexisting = sweep.coexisting();
    for (i, d) in compare.designs.iter().enumerate() {
        let here = coexisting
            .get(i)
            .is_some_and(|l| l.iter().any(|&s| (s - compare.speed_rpm).abs() < 1e-6));
        if here {
            let value = |list: &[(f64, Option<f64>)]| {
                list.iter()
                    .find(|x| (x.0 - compare.speed_rpm).abs() < 1e-6)
                    .and_then(|x| x.1)
            };
            let (up, down) = (
                sweep.points.get(i).and_then(|l| value(l)),
                sweep.down.get(i).and_then(|l| value(l)),
            );
            ui.label(
                RichText::new(format!(
                    "{}: 2 steady states (hysteresis): up {:.0} N, down {:.0} N",
                    d.name,
                    up.unwrap_or(f64::NAN),
                    down.unwrap_or(f64::NAN)
                ))
                .small()
                .color(Color32::from_rgb(170, 90, 0)),
            )
            .on_hover_text(
                "DMF RMS of the two stable steady states at this speed: reached by a run-up \
                 (the sweep's up branch) and by a run-down. The table shows the one found from \
                 the linear solution.",
            );
        }
    }
}

/// The sweep panel: start/cancel, progress, DMF RMS against speed with critical speeds; with
/// `edited` (its name and sweep), the design in the editor's curve too.
pub fn sweep_ui(
    sweep: &SweepView,
    edited: Option<(String, &SweepView)>,
    compare: &Comparison,
    speed_range: (f64, f64, f64),
    ui: &mut egui::Ui,
    height: f32,
) -> Vec<Intent> {
    let mut out = Vec::new();
    ui.horizontal(|ui| {
        ui.label(RichText::new("Speed sweep").strong())
            .on_hover_text("DMF RMS against pinion speed, logarithmic axis");
        if sweep.running {
            if ui.button("Cancel").clicked() {
                out.push(Intent::CancelSweep);
            }
            let (d, t) = sweep.progress;
            ui.add(
                egui::ProgressBar::new(if t > 0 { d as f32 / t as f32 } else { 0.0 })
                    .desired_width(200.0)
                    .text(format!("{d}/{t} runs")),
            );
        } else if ui
            .button("Run sweep")
            .on_hover_text(format!(
                "the study's speed range, {:.0}–{:.0} rpm every {:.0} rpm, periodic solver, in \
                 the background",
                speed_range.0, speed_range.1, speed_range.2
            ))
            .clicked()
        {
            out.push(Intent::StartSweep);
        }
        // The edited design's own sweep, started by the release of an edit.
        if let Some((name, e)) = &edited {
            if e.running {
                let (d, t) = e.progress;
                ui.label(
                    RichText::new(format!("{name}: {d}/{t}"))
                        .color(EDITED_COLOR)
                        .small(),
                )
                .on_hover_text("the edited design's sweep, in the background");
            }
        }
    });
    for e in [
        sweep.error.as_ref(),
        edited.as_ref().and_then(|e| e.1.error.as_ref()),
    ]
    .into_iter()
    .flatten()
    {
        ui.colored_label(Color32::from_rgb(200, 30, 30), format!("Sweep error: {e}"));
    }
    // No legend over the small plot: the colours are the table's (Standard red, HCR blue).
    let down = std::iter::once(sweep)
        .chain(edited.as_ref().map(|e| e.1))
        .any(|v| v.down.iter().any(|d| !d.is_empty()));
    // The key in as few words as say it (a row of text is a fifth of the plot at 1,024 × 640);
    // the colours are the table's, its column heads name them.
    ui.small(if down {
        "pale: run-down · grey: critical speeds · crosses: no stable orbit · diamonds: \
         hysteresis · arrows: jumps · dashed: the table's speed"
    } else {
        "grey: critical speeds · crosses: unstable · circles: teeth apart (a gap) · dashed: \
         the table's speed"
    })
    .on_hover_text(
        "colours as in the table's column heads (green: the edited design, while it is not \
         in the compared set)",
    );
    // What is drawn: the compared designs' sweep, then the edited design's, each with the
    // names and colours of its designs.
    let compared: Vec<(String, Color32)> = compare
        .designs
        .iter()
        .enumerate()
        .map(|(i, d)| (d.name.clone(), design_color(i)))
        .collect();
    let mut views: Vec<(&SweepView, Vec<(String, Color32)>)> = vec![(sweep, compared)];
    if let Some((name, e)) = edited {
        views.push((e, vec![(name, EDITED_COLOR)]));
    }
    // Markers sit on the bottom of the data.
    let floor = views
        .iter()
        .flat_map(|(v, _)| v.points.iter().chain(&v.down))
        .flatten()
        .filter_map(|(_, v)| log_n((*v)?))
        .fold(f64::INFINITY, f64::min);
    let marker_floor = if floor.is_finite() { floor - 0.1 } else { 0.0 };
    let ui_text_color = ui.visuals().strong_text_color();
    // What the header and caption leave of the column, never past its bottom.
    let height = height.min(ui.available_height() - 4.0).max(60.0);
    // The study's speed range whatever has been computed; before anything has, 100 to
    // 10,000 N (the decades a spur pair's DMF lies in), so that the axes are labelled.
    let mut sweep_plot = plot("sweep")
        .include_x(speed_range.0)
        .include_x(speed_range.1);
    if !floor.is_finite() {
        sweep_plot = sweep_plot.include_y(2.0).include_y(4.0);
    }
    let shown = sweep_plot
        .height(height)
        .x_axis_label("pinion speed (rpm)")
        .custom_y_axes(vec![
            short_y_axis("DMF RMS (N)", "RMS (N)", height).formatter(|mark, _| log_label(mark))
        ])
        .y_grid_spacer(log_marks)
        .label_formatter(|hover| {
            let p = match hover {
                egui_plot::HoverPosition::NearDataPoint { position, .. } => position,
                egui_plot::HoverPosition::Elsewhere { position } => position,
            };
            Some(format!("{:.0} rpm\n{} N", p.x, thousands(10f64.powf(p.y))))
        })
        .show(ui, |plot| {
            for (view, styles) in &views {
                sweep_items(plot, view, styles, marker_floor);
            }
            // The table's speed: where the numbers beside the plot are. It and the critical
            // speeds only inside the sweep's range (a line outside would stretch the axis).
            let inside = |s: f64| (speed_range.0..=speed_range.1).contains(&s);
            if inside(compare.speed_rpm) {
                plot.vline(
                    VLine::new("table speed", compare.speed_rpm)
                        .color(ui_text_color)
                        .width(1.5)
                        .style(egui_plot::LineStyle::dashed_loose()),
                );
            }
            for (s, _) in sweep.critical.iter().filter(|c| inside(c.0)) {
                plot.vline(VLine::new("", *s).color(Color32::GRAY));
            }
        });
    outline(ui, &shown.response);
    out
}

/// log₁₀ of a DMF for the sweep plot's logarithmic axis; None for what it cannot show.
fn log_n(v: f64) -> Option<f64> {
    (v > 0.0 && v.is_finite()).then(|| v.log10())
}

/// The curves and markers of one sweep, its designs named and coloured by `styles`, markers
/// on `floor` (log₁₀ N).
fn sweep_items(
    plot: &mut egui_plot::PlotUi<'_>,
    sweep: &SweepView,
    styles: &[(String, Color32)],
    floor: f64,
) {
    // A speed without a physical steady state is a gap: the curve is drawn in pieces.
    let curve = |pts: &[(f64, Option<f64>)]| -> Vec<Vec<[f64; 2]>> {
        let mut pieces: Vec<Vec<[f64; 2]>> = vec![Vec::new()];
        for (s, v) in pts {
            match v.and_then(log_n) {
                Some(y) => {
                    if let Some(p) = pieces.last_mut() {
                        p.push([*s, y]);
                    }
                }
                None => pieces.push(Vec::new()),
            }
        }
        pieces.retain(|p| !p.is_empty());
        pieces
    };
    for ((name, color), pts) in styles.iter().zip(&sweep.points) {
        for piece in curve(pts) {
            plot.line(
                plot_line(plot, name.clone(), piece)
                    .color(*color)
                    .width(2.0),
            );
        }
    }
    for ((name, color), pts) in styles.iter().zip(&sweep.down) {
        for piece in curve(pts) {
            plot.line(
                plot_line(plot, format!("{name} (run-down)"), piece)
                    .color(color.gamma_multiply(0.45))
                    .width(2.0),
            );
        }
    }
    // Unnamed items stay out of the legend; the caption above explains them.
    for (i, (_, color)) in styles.iter().enumerate() {
        let (from, to): (Vec<[f64; 2]>, Vec<[f64; 2]>) = sweep
            .jump_arrows(i)
            .into_iter()
            .filter_map(|(a, b)| Some(([a[0], log_n(a[1])?], [b[0], log_n(b[1])?])))
            .unzip();
        if !from.is_empty() {
            plot.arrows(
                egui_plot::Arrows::new("", from, to)
                    .color(*color)
                    .tip_length(12.0),
            );
        }
    }
    let at_floor = |list: &[f64]| -> Vec<[f64; 2]> { list.iter().map(|&s| [s, floor]).collect() };
    for ((_, color), list) in styles.iter().zip(&sweep.coexisting()) {
        let pts = at_floor(list);
        if !pts.is_empty() {
            plot.points(
                egui_plot::Points::new("", pts)
                    .shape(egui_plot::MarkerShape::Diamond)
                    .radius(5.0)
                    .color(*color),
            );
        }
    }
    for ((_, color), (unstable, separated)) in styles
        .iter()
        .zip(sweep.unstable.iter().zip(&sweep.separated))
    {
        for (list, shape) in [
            (unstable, egui_plot::MarkerShape::Cross),
            (separated, egui_plot::MarkerShape::Circle),
        ] {
            let pts = at_floor(list);
            if !pts.is_empty() {
                plot.points(
                    egui_plot::Points::new("", pts)
                        .shape(shape)
                        .radius(4.0)
                        .color(*color),
                );
            }
        }
    }
}

/// The largest 1, 2 or 5 × 10ⁿ not above `raw` (> 0).
fn nice_floor(raw: f64) -> f64 {
    let decade = 10f64.powf(raw.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|s| *s <= raw * (1.0 + 1e-9))
        .unwrap_or(decade)
}

/// The smallest of 1, 2 and 5 × 10ⁿ at least `raw` (> 0).
fn nice_step(raw: f64) -> f64 {
    let decade = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * decade)
}

/// Grid marks of a linear axis at 1, 2 or 5 × 10ⁿ, about four over the visible range and at
/// least `min_points` apart, so that a small plot labels its axis whatever the range (the
/// default marks at powers of ten leave a range like 4–10 with no label at all).
fn nice_marks(input: egui_plot::GridInput, min_points: f64) -> Vec<egui_plot::GridMark> {
    let (lo, hi) = input.bounds;
    let range = hi - lo;
    if !(lo.is_finite() && hi.is_finite() && range > 0.0) {
        return Vec::new();
    }
    // Three to five marks where that spacing allows: the coarser of 1-2-5 steps that gives
    // five intervals or fewer, unless it leaves fewer than three, then the finer one that
    // gives three or more. Never closer than `min_points` (the base step is the value of
    // egui_plot's smallest grid spacing, 8 points).
    let coarse = nice_step(range / 5.0);
    let wanted = if range / coarse >= 3.0 {
        coarse
    } else {
        nice_floor(range / 3.0)
    };
    let step = wanted.max(nice_step(input.base_step_size * min_points / 8.0));
    // (A degenerate range or frame: no marks rather than endless ones.)
    if !(step.is_finite() && step > 0.0) {
        return Vec::new();
    }
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|i| egui_plot::GridMark {
            value: i as f64 * step,
            step_size: step,
        })
        .collect()
}

/// The mantissas a logarithmic axis labels, richest first: where a decade is tall enough for
/// more labels (a range under a decade, as a short sweep's), more of them.
const LOG_LABELS: [&[i32]; 6] = [
    &[1, 2, 3, 4, 5, 6, 7, 8, 9],
    &[1, 2, 3, 4, 5, 6, 8],
    &[1, 2, 3, 5, 7],
    &[1, 2, 5],
    &[1, 3],
    &[1],
];

/// The step size of the unlabelled marks of a logarithmic axis (below every labelled gap).
const LOG_UNLABELLED_STEP: f64 = 0.01;

/// The smallest gap in log₁₀ between two neighbouring labels of `mantissas` (the last one to
/// the next decade's first included).
fn log_gap(mantissas: &[i32]) -> f64 {
    let logs: Vec<f64> = mantissas.iter().map(|&k| f64::from(k).log10()).collect();
    logs.windows(2)
        .map(|w| w[1] - w[0])
        .chain(logs.last().map(|l| 1.0 - l))
        .fold(1.0, f64::min)
}

/// Grid marks of a logarithmic axis (values log₁₀): labelled marks at the richest set of
/// mantissas ([`LOG_LABELS`]: 1–9, …, 1-2-5, 1-3, the powers of ten alone) whose labels are
/// 14 points apart or more; unlabelled lines at the other integers. A labelled mark's step
/// size is the smallest gap between two labels (the sweep's short axis shows a label when that
/// gap is over 12 points), an unlabelled one's [`LOG_UNLABELLED_STEP`].
fn log_marks(input: egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    let (lo, hi) = input.bounds;
    if !(lo.is_finite() && hi.is_finite()) || hi - lo > 30.0 || input.base_step_size <= 0.0 {
        return Vec::new();
    }
    // Points per decade: the base step is the plot's smallest grid spacing, 8 points.
    let per_decade = 8.0 / input.base_step_size;
    // Labels in the short axis's 11-point type, 14 points apart or more.
    let labelled = LOG_LABELS
        .iter()
        .copied()
        .find(|m| log_gap(m) * per_decade > 14.0)
        .unwrap_or(&[1]);
    let gap = log_gap(labelled);
    let mut out = Vec::new();
    for n in (lo.floor() as i32)..=(hi.ceil() as i32) {
        for k in 1..=9 {
            let value = f64::from(n) + f64::from(k).log10();
            if (lo..=hi).contains(&value) {
                let step_size = if labelled.contains(&k) {
                    gap
                } else {
                    LOG_UNLABELLED_STEP
                };
                out.push(egui_plot::GridMark { value, step_size });
            }
        }
    }
    out
}

/// A logarithmic axis's label: the value in N with thousands separated at the marks
/// [`log_marks`] labels, nothing at the others.
fn log_label(mark: egui_plot::GridMark) -> String {
    if mark.step_size > LOG_UNLABELLED_STEP {
        thousands(10f64.powf(mark.value))
    } else {
        String::new()
    }
}

/// `v` rounded to a whole number with commas between thousands ("3,000,000"); below 10
/// with up to two decimals.
fn thousands(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    if v.abs() < 10.0 {
        return format!("{v:.2}");
    }
    crate::units::group_thousands(v.round() as i64)
}

#[cfg(test)]
mod tests {
    #[test]
    fn thousands_are_separated() {
        assert_eq!(super::thousands(3_000_000.0), "3,000,000");
        assert_eq!(super::thousands(999.6), "1,000");
        assert_eq!(super::thousands(100.0), "100");
        assert_eq!(super::thousands(2.5), "2.50");
    }

    /// A logarithmic axis's labels are 14 points apart or more, and a plot 62 points tall (the
    /// sweep plot at its smallest) gets three or more over any of these ranges, less than a
    /// decade included (a short sweep's: 1-2-5 alone gave 500 and 1,000).
    #[test]
    fn log_axis_marks_label_three_where_they_fit() {
        for &(lo, hi) in &[
            (400.0f64, 1500.0f64),
            (800.0, 1200.0),
            (100.0, 1e6),
            (2.0, 60.0),
        ] {
            let (lo, hi) = (lo.log10(), hi.log10());
            for &points in &[45.0f64, 62.0, 80.0, 200.0] {
                let marks = super::log_marks(egui_plot::GridInput {
                    bounds: (lo, hi),
                    base_step_size: (hi - lo) / points * 8.0,
                });
                let labels: Vec<f64> = marks
                    .iter()
                    .filter(|m| !super::log_label(**m).is_empty())
                    .map(|m| m.value)
                    .collect();
                let per_unit = points / (hi - lo);
                // (Where not even a decade is 14 points, the powers of ten are all there is.)
                assert!(
                    per_unit <= 14.0
                        || labels
                            .windows(2)
                            .all(|w| (w[1] - w[0]) * per_unit >= 14.0 - 1e-9),
                    "{lo}..{hi} over {points}: {labels:?}"
                );
                if points >= 62.0 {
                    assert!(
                        labels.len() >= 3,
                        "{lo}..{hi} over {points} points: {labels:?}"
                    );
                }
            }
        }
    }

    /// A linear axis of any range over a plot of any size gets marks at a 1-2-5 step that are
    /// at least the asked spacing apart; three or more of them wherever the plot is tall
    /// enough for three at that spacing.
    #[test]
    fn linear_axis_marks_are_nice_apart_and_three_where_they_fit() {
        for &(lo, range) in &[
            (0.0, 0.07),
            (0.0, 0.09),
            (-0.83, 1.7),
            (4.0, 6.0),
            (180.0, 650.0),
            (1000.0, 14000.0),
            (-1234.5, 2469.0),
        ] {
            for &points in &[40.0f64, 52.0, 80.0, 200.0, 400.0] {
                for &min in &[13.0f64, 34.0] {
                    let marks = super::nice_marks(
                        egui_plot::GridInput {
                            bounds: (lo, lo + range),
                            base_step_size: range / points * 8.0,
                        },
                        min,
                    );
                    let Some(step) = marks.first().map(|m| m.step_size) else {
                        // A step of the spacing asked for puts no mark in the range.
                        assert!(points < 3.0 * min * 2.5, "{lo}+{range} over {points}");
                        continue;
                    };
                    let mantissa = step / 10f64.powf(step.log10().floor());
                    assert!(
                        [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9),
                        "step {step}"
                    );
                    assert!(step / range * points >= min - 1e-9, "{lo} {range} {points}");
                    assert!(marks.iter().all(|m| (lo..=lo + range).contains(&m.value)));
                    // A 1-2-5 step is at most 2.5 times the spacing: three steps fit in 7.5.
                    if points >= 7.5 * min {
                        assert!(
                            marks.len() >= 3,
                            "{lo}+{range} over {points} points: {marks:?}"
                        );
                    }
                }
            }
        }
    }
}
