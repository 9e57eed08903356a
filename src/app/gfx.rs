//! One frame of the explorer: lay out the panels, then one render pass on the target: cleared to
//! the panels' colour, the 3D view drawn in its viewport, the panels painted around and over it.
//! The window and the headless screenshot both call [`FrameRenderer::frame`].
//!
//! A software rasteriser (lavapipe, llvmpipe: the CI machines, remote desktops) pays for every
//! pixel every shape covers, so the frame covers each pixel about once: no panel or plot
//! backgrounds (the clear colour is theirs), no intermediate texture for the 3D view, back faces
//! culled.

use egui::{Color32, RichText, Sense};

use super::panels::{
    editor_ui, error_ui, export_ui, live_ui, stats_ui, ste_ui, sweep_ui, tvms_ui, view_ui,
};
use super::{App, Intent};
use crate::render::{Gpu, SceneRenderer};

/// The egui renderer and the scene renderer, both drawing into one pass.
pub struct FrameRenderer {
    egui: egui_wgpu::Renderer,
    scene: SceneRenderer,
    format: wgpu::TextureFormat,
    feathering: bool,
}

impl std::fmt::Debug for FrameRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameRenderer")
            .field("format", &self.format)
            .finish_non_exhaustive()
    }
}

/// What a frame produced besides pixels.
#[derive(Default)]
pub struct FrameOutput {
    /// Intents of the panels.
    pub intents: Vec<Intent>,
    /// egui's platform output (cursor, clipboard…).
    pub platform: egui::PlatformOutput,
    /// egui asks for another frame this soon.
    pub repaint_after: Option<std::time::Duration>,
}

/// The egui context of the explorer: the light theme, whatever the desktop's (figures for
/// reports are printed on white, and a light room projects it better).
pub fn context() -> egui::Context {
    let ctx = egui::Context::default();
    ctx.set_theme(egui::Theme::Light);
    ctx
}

/// Whether the window feathers the panels' edges on `gpu`: not on a software rasteriser
/// (about 4 ms of its ~30 ms frame at 1280 × 800 on 2 cores), yes on a GPU. `HCR_FEATHERING=1`
/// or `=0` overrides.
pub fn interactive_feathering(gpu: &Gpu) -> bool {
    match std::env::var("HCR_FEATHERING").ok().as_deref() {
        Some("1") => true,
        Some("0") => false,
        _ => !gpu.is_software(),
    }
}

/// An 8-bit colour channel as a clear-colour channel (the targets are not sRGB: egui's gamma-space
/// values are stored as they are).
fn unit(c: u8) -> f64 {
    f64::from(c) / 255.0
}

impl FrameRenderer {
    /// Renderers for a target of `format`.
    pub fn new(gpu: &Gpu, format: wgpu::TextureFormat, predictable: bool) -> Self {
        Self::with_scene(gpu, format, predictable, SceneRenderer::new(gpu, format))
    }

    /// As [`Self::new`] with a given scene renderer (tests draw both faces with it).
    pub fn with_scene(
        gpu: &Gpu,
        format: wgpu::TextureFormat,
        predictable: bool,
        scene: SceneRenderer,
    ) -> Self {
        let base = if predictable {
            egui_wgpu::RendererOptions::PREDICTABLE
        } else {
            egui_wgpu::RendererOptions::default()
        };
        // The panels share the pass of the 3D view: same samples, a depth buffer they ignore.
        let options = egui_wgpu::RendererOptions {
            msaa_samples: scene.samples(),
            depth_stencil_format: Some(crate::render::DEPTH_FORMAT),
            ..base
        };
        Self {
            egui: egui_wgpu::Renderer::new(&gpu.device, format, options),
            scene,
            format,
            feathering: true,
        }
    }

    /// Anti-aliases the panels' shapes by feathering their edges (on by default; text is
    /// anti-aliased either way). Feathering adds a fringe of thin triangles to every line and
    /// shape edge, which a software rasteriser pays for: the window turns it off there
    /// ([`interactive_feathering`]); PNG exports and screenshots keep it.
    pub fn set_feathering(&mut self, on: bool) {
        self.feathering = on;
    }

    /// Lays out and draws one frame of `app` offscreen (`size` pixels, `ppp` pixels per point)
    /// with this renderer, feathered whatever [`Self::set_feathering`] says, and returns it as
    /// RGBA8 pixels: PNG exports and screenshots. This renderer, not a new one, because it holds
    /// the egui textures (the font atlas) that egui sent it once.
    #[allow(clippy::too_many_arguments)]
    pub fn snapshot(
        &mut self,
        gpu: &Gpu,
        ctx: &egui::Context,
        raw_input: egui::RawInput,
        app: &mut App,
        size: [u32; 2],
        ppp: f32,
    ) -> Result<(FrameOutput, Vec<u8>), crate::render::RenderError> {
        let target = crate::render::offscreen_target(gpu, size, self.format);
        let view = target.create_view(&Default::default());
        let interactive = self.feathering;
        self.feathering = true;
        let out = self.frame(gpu, ctx, raw_input, app, &view, size, ppp);
        self.feathering = interactive;
        Ok((out, crate::render::read_texture(gpu, &target, size)?))
    }

    /// MSAA samples per pixel of the frame (the 3D view and the panels share its pass).
    pub fn samples(&self) -> u32 {
        self.scene.samples()
    }

    /// Lays out and draws one frame of `app` into `target` (`size` pixels, `ppp` pixels per
    /// point).
    #[allow(clippy::too_many_arguments)]
    pub fn frame(
        &mut self,
        gpu: &Gpu,
        ctx: &egui::Context,
        raw_input: egui::RawInput,
        app: &mut App,
        target: &wgpu::TextureView,
        size: [u32; 2],
        ppp: f32,
    ) -> FrameOutput {
        app.pump();
        let mut intents = Vec::new();
        let mut view_rect = egui::Rect::NOTHING;
        // The target is cleared to the panel colour and the panels draw no background of their
        // own; the 3D view shares the colour as its background.
        let panel_fill = ctx.global_style().visuals.panel_fill;
        let screen = [size[0] as f32 / ppp, size[1] as f32 / ppp];
        let full = ctx.run_ui(raw_input, |ui| {
            let (i, r) = layout(app, ui, screen);
            intents = i;
            view_rect = r;
        });

        // The 3D view's viewport in pixels, inside the target.
        let px = |v: f32, max: u32| ((v * ppp).round().max(0.0) as u32).min(max);
        let (x0, y0) = (px(view_rect.min.x, size[0]), px(view_rect.min.y, size[1]));
        let (x1, y1) = (px(view_rect.max.x, size[0]), px(view_rect.max.y, size[1]));
        let viewport = [x0, y0, x1.saturating_sub(x0), y1.saturating_sub(y0)];
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let mut draw_scene = false;
        if let (Some(pair), Some(frame), Some((_, info)), true) = (
            &app.live.frame_pair,
            &app.live.frame,
            &app.live.run,
            viewport[2] > 0 && viewport[3] > 0,
        ) {
            let loaded = app.running_loaded();
            let build = |distance: Option<f32>| {
                crate::scene::build(
                    pair,
                    frame,
                    &info.layout,
                    app.view.amplification,
                    loaded,
                    distance,
                )
            };
            let mut scene = build(app.view.camera.map(|c| c.distance));
            // A new framing: its camera comes from the scene, and the markers' size from the
            // camera's distance, so the scene is built again for it (else the first frame
            // after a framing change draws them full size).
            let cam = match app.view.camera {
                Some(c) => c,
                None => {
                    let aspect = viewport[2] as f32 / viewport[3].max(1) as f32;
                    let c = app.view.framing.camera(&scene, aspect);
                    scene = build(Some(c.distance));
                    app.view.camera = Some(c);
                    c
                }
            };
            self.scene
                .prepare(gpu, [viewport[2], viewport[3]], &scene, &cam);
            draw_scene = true;
        }

        // The panels.
        let mut full = full;
        let feathering = self.feathering;
        ctx.tessellation_options_mut(|o| o.feathering = feathering);
        let jobs = ctx.tessellate(std::mem::take(&mut full.shapes), full.pixels_per_point);
        let set: Vec<_> = full.textures_delta.set.drain().collect();
        let free: Vec<_> = full.textures_delta.free.drain().collect();
        for (id, deltas) in &set {
            for delta in deltas {
                self.egui
                    .update_texture(&gpu.device, &gpu.queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: size,
            pixels_per_point: ppp,
        };
        let extra = self
            .egui
            .update_buffers(&gpu.device, &gpu.queue, &mut encoder, &jobs, &screen);
        {
            let clear = wgpu::Color {
                r: unit(panel_fill.r()),
                g: unit(panel_fill.g()),
                b: unit(panel_fill.b()),
                a: 1.0,
            };
            let mut pass = self.scene.begin_frame_pass(
                &gpu.device,
                &mut encoder,
                target,
                self.format,
                size,
                clear,
            );
            if draw_scene {
                self.scene.draw(&mut pass, viewport);
            }
            // egui resets the viewport and sets its own scissor rectangles.
            self.egui.render(&mut pass, &jobs, &screen);
        }
        gpu.queue
            .submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
        for id in &free {
            self.egui.free_texture(id);
        }
        let repaint_after = full
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map(|v| v.repaint_delay);
        FrameOutput {
            intents,
            platform: full.platform_output,
            repaint_after,
        }
    }
}

/// Text over the 3D view on a pale backing (readable over the teeth close up), wrapped at
/// `width`; `at` is its top left corner, or with `upward` its bottom left. Returns the rect it
/// covers.
fn caption(
    painter: &egui::Painter,
    at: egui::Pos2,
    text: String,
    size: f32,
    color: Color32,
    width: f32,
    upward: bool,
) -> egui::Rect {
    let galley = painter.layout(
        text,
        egui::FontId::proportional(size),
        color,
        width.max(60.0),
    );
    let top_left = if upward {
        at - egui::vec2(0.0, galley.size().y)
    } else {
        at
    };
    let covered = egui::Rect::from_min_size(top_left, galley.size()).expand(3.0);
    painter.rect_filled(covered, 3.0, Color32::from_white_alpha(190));
    painter.galley(top_left, galley, color);
    covered
}

/// The mesh close-up(s) in `rect`: the running design with its live contacts, or the study's
/// Standard and HCR designs one above the other at the run's pinion angle (their loaded
/// contacts' shares at the gearbox's torque).
fn closeup_ui(app: &App, ui: &egui::Ui, rect: egui::Rect) {
    use super::closeup::{draw, kinematic_contacts, Closeup};
    let painter = ui.painter_at(rect);
    let Some(frame) = &app.live.frame else {
        return;
    };
    let apart = frame.contact == crate::sim::gearbox::nonlinear::Contact::Free;
    match app.view.closeup {
        super::CloseupMode::Off => {}
        super::CloseupMode::Running => {
            let (Some(pair), Some((_, info))) = (&app.live.frame_pair, &app.live.run) else {
                return;
            };
            // The 3D view's shares: the loaded contact's where the editor holds the running
            // design, else the run's own.
            let contacts = match app.running_loaded() {
                Some(l) => l.shares_at(pair.gears[0].base_radius * frame.pinion_angle),
                None => frame.contacts.clone(),
            };
            let c = Closeup {
                name: &info.name,
                pair,
                pinion_angle: frame.pinion_angle,
                twist: frame.gear_twist,
                contacts,
                apart,
            };
            draw(&painter, rect, &c);
        }
        super::CloseupMode::PaperPair => {
            let shown: Vec<usize> = [
                crate::study::PaperRole::Standard,
                crate::study::PaperRole::Hcr,
            ]
            .iter()
            .filter_map(|r| app.study.designs.iter().position(|d| d.role == Some(*r)))
            .collect();
            let n = shown.len().max(1) as f32;
            for (k, &i) in shown.iter().enumerate() {
                let d = &app.study.designs[i];
                let h = rect.height() / n;
                let part = egui::Rect::from_min_size(
                    rect.min + egui::vec2(0.0, h * k as f32),
                    egui::vec2(rect.width(), h - 2.0),
                );
                let theta = frame.pinion_angle;
                let contacts = app
                    .compare
                    .designs
                    .get(i)
                    .and_then(|c| c.loaded.as_ref())
                    .map_or_else(
                        || kinematic_contacts(&d.pair, theta),
                        |l| l.shares_at(d.pair.gears[0].base_radius * theta),
                    );
                let c = Closeup {
                    name: &d.name,
                    pair: &d.pair,
                    pinion_angle: theta,
                    twist: [0.0, 0.0],
                    contacts,
                    apart: false,
                };
                draw(&painter, part, &c);
            }
        }
    }
}

/// The panels of one frame, laid out for a window of `screen` points: the parameters on the
/// left, the plots at the bottom, the 3D view and the mesh close-up in the centre (the 3D view's
/// pixels are drawn by the frame, into the rect returned). Pure egui: the layout tests drive it
/// with kittest at each window size.
pub fn layout(app: &mut App, ui: &mut egui::Ui, screen: [f32; 2]) -> (Vec<Intent>, egui::Rect) {
    let mut intents = Vec::new();
    let mut view_rect = egui::Rect::NOTHING;
    let bare = |m: f32| egui::Frame::NONE.inner_margin(m);

    // 330 points from 1,220 wide, narrower below (down to 270 at 1,000).
    let left = (screen[0] * 0.27).clamp(300.0, 330.0);
    egui::Panel::left("params")
        .resizable(false)
        .exact_size(left)
        .frame(bare(8.0))
        .show(ui, |ui| {
            // Shorter slider tracks in a narrow panel, so that every label fits.
            ui.spacing_mut().slider_width = 100.0 - (330.0 - left) * 1.2;
            egui::ScrollArea::vertical().show(ui, |ui| {
                ui.label(RichText::new("hcr-explorer").size(20.0).strong());
                ui.label("How much smoother is a high contact ratio spur pair?");
                ui.separator();
                let names: Vec<String> = app.study.designs.iter().map(|d| d.name.clone()).collect();
                intents.extend(editor_ui(
                    &mut app.editor,
                    &mut app.study.gearbox,
                    &names,
                    ui,
                ));
                ui.separator();

                let valid = app.editor.geometry.is_ok();
                intents.extend(super::panels::comparison_ui(&mut app.compare, valid, ui));
                ui.separator();
                intents.extend(view_ui(&mut app.view, ui));
                intents.extend(super::map_panel::map_toggle_ui(&app.map, ui));
                ui.separator();
                intents.extend(export_ui(&mut app.export, ui));
                let alive = app.runner.as_ref().is_some_and(|r| r.is_alive());
                intents.extend(error_ui(&app.live, alive, ui));
            });
        });
    // The plots grow with the window (a report wants them tall), the 3D view keeps the
    // rest: 330 points up to 800 high, 40 % of the height above.
    let plots_height = (screen[1] * 0.4).clamp(330.0, 560.0);
    let grow = plots_height - 330.0;
    egui::Panel::bottom("plots")
        .resizable(false)
        .exact_size(plots_height)
        .frame(bare(8.0))
        .show(ui, |ui| {
            // The table's column gets a little more: its numbers must not be clipped.
            weighted_columns(ui, &[0.3, 0.3, 0.4], |cols| {
                // Two plots share the column: each gets half of what the four text rows
                // above them leave.
                let h = ((cols[0].available_height() - 80.0) / 2.0).clamp(50.0, 125.0 + grow / 2.0);
                let angle = app.live.frame.as_ref().map(|f| f.pinion_angle);
                // The loaded-contact block's two rows of text wrap to three in a narrow column
                // (1024 wide). Its STE plot has the stiffness plot's x axis: that one's title is
                // left to it.
                let below = if cols[0].available_width() < 250.0 {
                    66.0
                } else {
                    44.0
                };
                let shared_x = app.view.ste_view == super::SteView::Ste;
                tvms_ui(
                    &app.compare,
                    &app.editor,
                    angle,
                    &mut cols[0],
                    h + 14.0,
                    below,
                    !shared_x,
                );
                let differs = app.editor_differs();
                ste_ui(
                    &app.compare,
                    &app.editor,
                    differs,
                    &mut app.view,
                    &mut cols[0],
                    // As tall as the stiffness plot, and its x title where that one has none.
                    h + 14.0
                        + if shared_x {
                            super::panels::X_TITLE
                        } else {
                            0.0
                        },
                );
                // Its two plots (the second 0.8 as tall) share what its text rows (up to five when
                // they wrap) leave.
                let rows = if cols[1].available_width() < 260.0 {
                    120.0
                } else {
                    90.0
                };
                let live_h =
                    ((cols[1].available_height() - rows) / 1.8).clamp(50.0, 130.0 + grow / 2.0);
                live_ui(&app.live, &mut app.view, &mut cols[1], live_h);
                let channels: &[crate::sim::gearbox::Channel] =
                    app.live.run.as_ref().map_or(&[], |(_, i)| &i.channels);
                stats_ui(
                    &app.compare,
                    app.edited_column(),
                    &app.sweep,
                    channels,
                    app.view.channel,
                    app.editor.speed_rpm,
                    &mut cols[2],
                );
                cols[2].separator();
                let s = &app.study.sweep;
                let range = (s.speed_min_rpm, s.speed_max_rpm, s.speed_step_rpm);
                // The plot takes what the table and its notes leave of the column.
                let h = 132.0 + grow;
                let edited = app.edited_sweep_shown().map(|v| (app.design_name(), v));
                intents.extend(sweep_ui(
                    &app.sweep,
                    edited,
                    &app.compare,
                    range,
                    &mut cols[2],
                    h,
                ));
            });
        });
    egui::CentralPanel::default().frame(bare(4.0)).show(ui, |ui| {
                // The mesh close-up (2D) takes the right part, the 3D view the left.
                let whole = ui.available_rect_before_wrap();
                let split = match app.view.closeup {
                    super::CloseupMode::Off => whole.right(),
                    _ => whole.left() + (whole.width() * 0.42).max(260.0).min(whole.width()),
                };
                let rect = egui::Rect::from_min_max(whole.min, egui::pos2(split, whole.max.y));
                let closeup_rect = egui::Rect::from_min_max(egui::pos2(split, whole.min.y), whole.max);
                let response = ui.allocate_rect(rect, Sense::drag());
                if closeup_rect.width() > 1.0 {
                    ui.allocate_rect(closeup_rect, Sense::hover());
                    closeup_ui(app, ui, closeup_rect.shrink(2.0));
                }
                view_rect = rect;
                if response.dragged() {
                    let d = response.drag_delta();
                    intents.push(Intent::Orbit(d.x, d.y));
                }
                if response.hovered() {
                    let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                    if scroll != 0.0 {
                        intents.push(Intent::Zoom(scroll));
                    }
                }
                let painter = ui.painter_at(rect);
                // The running design, also while an edit is dragged or fails a check.
                let info = match &app.live.run {
                    Some((_, r)) => format!(
                        "{} · ε = {:.3} · {:.0} rpm\ndeflection ×{:.0} · slow motion {:.2} ms/s",
                        r.name,
                        r.pair.contact_ratio,
                        r.speed_rpm,
                        app.view.amplification,
                        app.view.time_scale * 1e3
                    ),
                    _ => "starting...".into(),
                };
                // Wrapped to the view (300 points wide in a 1,024-point window).
                let wrap = rect.width() - 26.0;
                let above = caption(&painter, rect.left_top() + egui::vec2(10.0, 8.0), info, 16.0, Color32::from_gray(20), wrap, false);
                let pairs = app.live.frame.as_ref().map_or(0, |f| f.contacts.len());
                let state = app.live.frame.as_ref().map_or(crate::sim::gearbox::nonlinear::Contact::Drive, |f| f.contact);
                let text = match state {
                    crate::sim::gearbox::nonlinear::Contact::Drive => {
                        let relieved = app.running_loaded().is_some_and(|l| !l.relief.is_none());
                        format!(
                            "line of action: {} in mesh, coloured and sized by their share of the load{}",
                            super::closeup::pair_count(pairs),
                            if relieved { "; orange: tip relief zones" } else { "" }
                        )
                    }
                    crate::sim::gearbox::nonlinear::Contact::Free => format!("the teeth are APART (free flight across the backlash); {} in mesh, grey", super::closeup::pair_count(pairs)),
                    crate::sim::gearbox::nonlinear::Contact::Back => format!("BACK-SIDE contact (the back flanks hit, violet); {}", super::closeup::pair_count(pairs)),
                };
                caption(&painter, egui::pos2(rect.left() + 10.0, above.bottom() + 6.0), text, 14.0, Color32::from_gray(40), wrap, false);
                // Where the amplified deflection is no longer small beside the gears, the
                // picture stops showing a deflection: said so over the view.
                if let (Some(f), Some(pair)) = (&app.live.frame, &app.live.frame_pair) {
                    let largest = f
                        .shaft_xy
                        .iter()
                        .flatten()
                        .map(|p| p[0].hypot(p[1]))
                        .fold(0.0, f64::max);
                    let drawn = largest * app.view.amplification;
                    if drawn > 0.25 * pair.center_distance {
                        caption(
                            &painter,
                            rect.left_bottom() + egui::vec2(10.0, -44.0),
                            format!(
                                "deflection ×{:.0} draws {:.0} mm, a quarter of the centre distance: the shapes no longer show a small deflection",
                                app.view.amplification,
                                drawn * 1e3
                            ),
                            14.0,
                            Color32::from_rgb(190, 40, 30),
                            wrap,
                            true,
                        );
                    }
                }
                // Load colour legend.
                let base = rect.left_bottom() + egui::vec2(10.0, -26.0);
                for k in 0..=10 {
                    let c = crate::scene::load_color(k as f32 / 10.0);
                    let col = Color32::from_rgb((c.x * 255.0) as u8, (c.y * 255.0) as u8, (c.z * 255.0) as u8);
                    painter.rect_filled(egui::Rect::from_min_size(base + egui::vec2(k as f32 * 14.0, 0.0), egui::vec2(14.0, 12.0)), 0.0, col);
                }
                let key = if rect.width() > 380.0 { "share of the mesh force: 0 to 100 %" } else { "load share 0–100 %" };
                painter.text(base + egui::vec2(160.0, 6.0), egui::Align2::LEFT_CENTER, key, egui::FontId::proportional(13.0), Color32::from_gray(40));
                if response.double_clicked() {
                    intents.push(Intent::ResetCamera);
                }
            });
    // The design map floats over the 3D view's right side.
    intents.extend(super::map_panel::map_window(
        &app.map,
        &app.editor,
        ui.ctx(),
        view_rect,
    ));
    (intents, view_rect)
}

/// Columns of `weights` shares of the width (as `Ui::columns`, which makes them equal).
fn weighted_columns<R>(
    ui: &mut egui::Ui,
    weights: &[f32],
    add: impl FnOnce(&mut [egui::Ui]) -> R,
) -> R {
    let spacing = ui.spacing().item_spacing.x;
    let total: f32 = weights.iter().sum();
    let width = ui.available_width() - spacing * weights.len().saturating_sub(1) as f32;
    let top = ui.cursor().min;
    let height = ui.available_height();
    let mut x = top.x;
    let mut cols: Vec<egui::Ui> = weights
        .iter()
        .map(|w| {
            let rect = egui::Rect::from_min_size(
                egui::pos2(x, top.y),
                egui::vec2(width * w / total, height),
            );
            x += rect.width() + spacing;
            ui.new_child(
                egui::UiBuilder::new()
                    .max_rect(rect)
                    .layout(egui::Layout::top_down(egui::Align::Min)),
            )
        })
        .collect();
    let out = add(&mut cols);
    let bottom = cols
        .iter()
        .map(|c| c.min_rect().max.y)
        .fold(top.y, f32::max);
    ui.advance_cursor_after_rect(egui::Rect::from_min_max(
        top,
        egui::pos2(x - spacing, bottom),
    ));
    out
}
