//! The design map panel: the edited design's neighbourhood in pressure angle × addendum
//! coefficient, one metric at a time, the feasibility boundary, the edited design marked;
//! hovering a cell shows its numbers, clicking it loads it into the editor.

use egui::{Color32, Pos2, RichText, Sense, Stroke};

use super::design_map::MapView;
use super::{DesignEditor, Intent};
use crate::output::heatmap::{scale_colour, ColourScale};
use crate::study::map::{CellResult, MapSpec, METRICS};
use crate::units::significant;

/// Width of the heat map, points, where the 3D view is tall enough; a shorter view (a small
/// window) gets a smaller map, so that the window fits inside the view and leaves the plots.
const MAP_WIDTH: f32 = 290.0;

/// The heat map's width for a 3D view `view_height` points tall: its window (the map is
/// ¾ as tall as wide, the rest about 170 points) within the view.
fn map_width(view_height: f32) -> f32 {
    ((view_height - 200.0) / 0.75).clamp(140.0, MAP_WIDTH)
}

/// The cells a metric is shown on: the fine grid (static metrics) or the coarse one
/// (dynamics, as they land).
fn shown(map: &MapView, dynamic: bool) -> Option<(&MapSpec, Vec<Option<&CellResult>>)> {
    if dynamic {
        let s = map.coarse.as_ref()?;
        Some((s, map.dynamic.iter().map(Option::as_ref).collect()))
    } else {
        let s = map.fine.as_ref()?;
        if map.cells.is_empty() {
            return None;
        }
        Some((s, map.cells.iter().map(Some).collect()))
    }
}

/// A cell's numbers, for the hover text.
fn cell_text(c: &CellResult) -> String {
    let mut t = format!(
        "α = {}°, ha* = {}\n{}",
        significant(c.x, 5),
        significant(c.y, 5),
        c.status.key()
    );
    let mut line = |label: &str, v: f64, unit: &str| {
        if v.is_finite() {
            t.push_str(&format!("\n{label} {}{unit}", significant(v, 4)));
        }
    };
    line("ε =", c.contact_ratio, "");
    line(
        "s_a / m =",
        c.tip_per_module[0].min(c.tip_per_module[1]),
        "",
    );
    line("k̄ =", c.mean_stiffness * 1e-6, " N/µm");
    line("ΔK / k̄ =", c.stiffness_variation, "");
    line("STE P-P =", c.ste_pp * 1e6, " µm");
    if let Some(d) = &c.dynamics {
        line("largest DMF RMS =", d.dmf_rms_max, " N");
        line("mean DMF RMS =", d.dmf_rms_mean, " N");
        line("unstable speeds:", d.unstable_share * 100.0, " %");
        line(
            "teeth apart at:",
            d.separating_share * 100.0,
            " % of speeds",
        );
    }
    if !c.reason.is_empty() {
        t.push('\n');
        t.push_str(&c.reason);
    }
    t
}

/// The switch of the map window, for the left panel.
pub fn map_toggle_ui(map: &MapView, ui: &mut egui::Ui) -> Vec<Intent> {
    let mut open = map.open;
    ui.checkbox(&mut open, "Design map of the neighbourhood (α × ha*)")
        .on_hover_text(
            "Every design within ±4° and ±0.3 of the edited one: what limits it, its stiffness \
             and loaded STE at once, its dynamics in the background",
        );
    if open == map.open {
        Vec::new()
    } else {
        vec![Intent::MapOpen(open)]
    }
}

/// The map window over the 3D view `view` (while open), at its top right. Returns the
/// intents (closed, metric, a cell to load).
pub fn map_window(
    map: &MapView,
    editor: &DesignEditor,
    ctx: &egui::Context,
    view: egui::Rect,
) -> Vec<Intent> {
    let mut out = Vec::new();
    if !map.open {
        return out;
    }
    let w = map_width(view.height());
    let at = Pos2::new(view.right() - w - 82.0, view.top() + 34.0);
    let mut open = true;
    egui::Window::new("Design map (α × ha*)")
        .open(&mut open)
        .default_pos(at)
        .default_width(w + 62.0)
        .resizable(false)
        .collapsible(true)
        .show(ctx, |ui| body(map, editor, w, ui, &mut out));
    if !open {
        out.push(Intent::MapOpen(false));
    }
    out
}

fn body(map: &MapView, editor: &DesignEditor, w: f32, ui: &mut egui::Ui, out: &mut Vec<Intent>) {
    let metric = &METRICS[map.metric.min(METRICS.len() - 1)];
    let label = |m: &crate::study::map::Metric| {
        if m.unit.is_empty() {
            m.what.to_string()
        } else {
            format!("{} ({})", m.what, m.unit)
        }
    };
    egui::ComboBox::from_id_salt("map-metric")
        .selected_text(label(metric))
        .width(w + 30.0)
        .show_ui(ui, |ui| {
            for (i, m) in METRICS.iter().enumerate() {
                if ui.selectable_label(i == map.metric, label(m)).clicked() {
                    out.push(Intent::MapMetric(i));
                }
            }
        });
    if let Some(e) = &map.error {
        ui.colored_label(Color32::from_rgb(170, 40, 30), e);
    }
    let Some((spec, cells)) = shown(map, metric.dynamic) else {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label("computing the map…");
        });
        return;
    };
    let (nx, ny) = (spec.x.count, spec.y.count);
    let values: Vec<f64> = cells
        .iter()
        .map(|c| c.map_or(f64::NAN, |c| (metric.value)(c)))
        .collect();
    let feasible = |i: usize| cells[i].is_some_and(|c| c.status.is_feasible());
    // The scale of the feasible cells (a pointed tip's negative thickness would stretch it).
    let scale = ColourScale::of(
        values
            .iter()
            .enumerate()
            .filter(|(i, _)| feasible(*i))
            .map(|(_, v)| *v),
    );
    let (lo, hi) = (scale.lo, scale.hi);

    let (outer, response) =
        ui.allocate_exact_size(egui::vec2(w + 52.0, w * 0.75 + 34.0), Sense::click());
    let rect =
        egui::Rect::from_min_size(outer.min + egui::vec2(40.0, 4.0), egui::vec2(w, w * 0.75));
    let painter = ui.painter_at(outer);
    let (x0, x1) = (spec.x.from, spec.x.to);
    let (y0, y1) = (spec.y.from, spec.y.to);
    let (dx, dy) = (
        (x1 - x0) / (nx.max(2) - 1) as f64,
        (y1 - y0) / (ny.max(2) - 1) as f64,
    );
    let to_screen = |x: f64, y: f64| {
        Pos2::new(
            rect.left() + ((x - x0 + dx / 2.0) / (x1 - x0 + dx)) as f32 * rect.width(),
            rect.bottom() - ((y - y0 + dy / 2.0) / (y1 - y0 + dy)) as f32 * rect.height(),
        )
    };
    let cell_rect = |ix: usize, iy: usize| {
        let (x, y) = (spec.x.value(ix), spec.y.value(iy));
        egui::Rect::from_two_pos(
            to_screen(x - dx / 2.0, y - dy / 2.0),
            to_screen(x + dx / 2.0, y + dy / 2.0),
        )
    };
    // The cells as one texture (a texel each, drawn unfiltered): a 60 × 60 grid of
    // rectangles costs the software rasteriser several milliseconds a frame, the texture
    // nothing; it is uploaded again only when its colours change.
    let pixels: Vec<Color32> = (0..ny)
        .rev()
        .flat_map(|iy| (0..nx).map(move |ix| iy * nx + ix))
        .map(|i| {
            let v = values[i];
            if v.is_finite() {
                let c = scale_colour(scale.position(v));
                let c = Color32::from_rgb(c.0, c.1, c.2);
                if feasible(i) {
                    c
                } else {
                    c.gamma_multiply(0.35).blend(Color32::from_white_alpha(166))
                }
            } else if cells[i].is_none() {
                Color32::from_gray(235)
            } else {
                Color32::from_gray(200)
            }
        })
        .collect();
    let id = ui.scope_id().with("design-map-texture");
    let key = {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        (nx, ny).hash(&mut h);
        for p in &pixels {
            p.to_array().hash(&mut h);
        }
        h.finish()
    };
    let cached: Option<(u64, egui::TextureHandle)> = ui.ctx().data(|d| d.get_temp(id));
    let texture = match cached {
        Some((k, t)) if k == key => t,
        _ => {
            let t = ui.ctx().load_texture(
                "design-map",
                egui::ColorImage::new([nx, ny], pixels),
                egui::TextureOptions::NEAREST,
            );
            ui.ctx().data_mut(|d| d.insert_temp(id, (key, t.clone())));
            t
        }
    };
    painter.image(
        texture.id(),
        rect,
        egui::Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
        Color32::WHITE,
    );
    // The feasibility boundary, along the cell edges.
    let edge = Stroke::new(2.0, Color32::BLACK);
    for iy in 0..ny {
        for ix in 0..nx {
            let i = iy * nx + ix;
            let r = cell_rect(ix, iy);
            if ix + 1 < nx
                && cells[i].is_some()
                && cells[i + 1].is_some()
                && feasible(i) != feasible(i + 1)
            {
                painter.line_segment([r.right_top(), r.right_bottom()], edge);
            }
            if iy + 1 < ny
                && cells[i].is_some()
                && cells[i + nx].is_some()
                && feasible(i) != feasible(i + nx)
            {
                painter.line_segment([r.left_top(), r.right_top()], edge);
            }
        }
    }
    // The edited design.
    let here = to_screen(
        editor.params.pressure_angle_deg,
        editor.params.addendum_coefficient,
    );
    if rect.expand(2.0).contains(here) {
        painter.circle_stroke(here, 6.0, Stroke::new(3.0, Color32::WHITE));
        painter.circle_stroke(here, 6.0, Stroke::new(1.5, Color32::from_rgb(220, 30, 30)));
    }
    // Axes: the ends and the middle of each.
    let font = egui::FontId::proportional(12.0);
    let ink = ui.visuals().text_color();
    for f in [0.0, 0.5, 1.0] {
        let x = x0 + f * (x1 - x0);
        let p = to_screen(x, y0 - dy / 2.0);
        painter.text(
            p + egui::vec2(0.0, 2.0),
            egui::Align2::CENTER_TOP,
            significant(x, 4),
            font.clone(),
            ink,
        );
        let y = y0 + f * (y1 - y0);
        let p = to_screen(x0 - dx / 2.0, y);
        painter.text(
            p - egui::vec2(3.0, 0.0),
            egui::Align2::RIGHT_CENTER,
            significant(y, 3),
            font.clone(),
            ink,
        );
    }
    painter.text(
        Pos2::new(rect.center().x, rect.bottom() + 16.0),
        egui::Align2::CENTER_TOP,
        "α (°) across, ha* up",
        font.clone(),
        ink,
    );
    // Hover and click.
    let pointer = response.hover_pos();
    let hovered = pointer.filter(|p| rect.contains(*p)).map(|p| {
        let fx = (p.x - rect.left()) / rect.width();
        let fy = (rect.bottom() - p.y) / rect.height();
        let ix = ((fx * nx as f32).floor() as usize).min(nx - 1);
        let iy = ((fy * ny as f32).floor() as usize).min(ny - 1);
        (ix, iy)
    });
    if let Some((ix, iy)) = hovered {
        painter.rect_stroke(
            cell_rect(ix, iy),
            0.0,
            Stroke::new(1.5, Color32::WHITE),
            egui::StrokeKind::Outside,
        );
    }
    let clicked = response.clicked();
    let response = match hovered {
        Some((ix, iy)) => response.on_hover_ui_at_pointer(|ui| match cells[iy * nx + ix] {
            Some(c) => {
                ui.label(cell_text(c));
                ui.label(RichText::new("click: load this design into the editor").italics());
            }
            None => {
                ui.label("not computed yet");
            }
        }),
        None => response,
    };
    if clicked {
        if let Some((ix, iy)) = hovered {
            out.push(Intent::MapLoadCell {
                alpha_deg: spec.x.value(ix),
                addendum: spec.y.value(iy),
            });
        }
    }
    let _ = response;
    // The scale and the state of the work.
    let unit = if metric.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", metric.unit)
    };
    if lo.is_finite() {
        ui.horizontal(|ui| {
            ui.label(format!("{}{unit}", significant(lo, 4)));
            let (bar, _) = ui.allocate_exact_size(egui::vec2(120.0, 10.0), Sense::hover());
            for k in 0..24 {
                let c = scale_colour(k as f64 / 23.0);
                let left = bar.left() + bar.width() * k as f32 / 24.0;
                ui.painter().rect_filled(
                    egui::Rect::from_min_size(
                        Pos2::new(left, bar.top()),
                        egui::vec2(bar.width() / 24.0 + 0.5, bar.height()),
                    ),
                    0.0,
                    Color32::from_rgb(c.0, c.1, c.2),
                );
            }
            ui.label(format!(
                "{}{unit}{}",
                significant(hi, 4),
                if scale.log { " (log scale)" } else { "" }
            ));
        });
    }
    let best = if metric.larger_is_better {
        "larger is better"
    } else {
        "smaller is better"
    };
    ui.label(
        RichText::new(format!(
            "{best}; pale: a geometry check fails; black line: feasibility boundary; ring: the edited design"
        ))
        .small(),
    );
    let status = match (metric.dynamic, map.static_seconds) {
        (false, Some(s)) => format!("{nx} × {ny} designs in {s:.2} s"),
        (false, None) => String::new(),
        (true, _) => format!(
            "dynamics over the sweep's speeds, {nx} × {ny} designs: {} of {} done{}",
            map.dynamic_done(),
            nx * ny,
            match map.dynamic_seconds {
                Some(s) => format!(" in {s:.0} s"),
                None => " (in the background, at low priority)".into(),
            }
        ),
    };
    ui.label(RichText::new(status).small());
}
