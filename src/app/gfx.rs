//! One frame of the explorer: lay out the panels, draw the 3D view into its texture, paint the
//! panels over the target. The window and the headless screenshot both call [`FrameRenderer::frame`].

use egui::{Color32, RichText, Sense};

use super::panels::{live_ui, params_ui, stats_ui, sweep_ui, tvms_ui};
use super::{App, Intent};
use crate::render::{Gpu, OrbitCamera, SceneRenderer};

/// The egui renderer, the scene renderer and the 3D view's egui texture.
pub struct FrameRenderer {
    egui: egui_wgpu::Renderer,
    scene: SceneRenderer,
    view_texture: Option<egui::TextureId>,
    view_size: [u32; 2],
    view_scale: f32,
}

impl std::fmt::Debug for FrameRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameRenderer")
            .field("view_size", &self.view_size)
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

/// An 8-bit colour channel as a clear-colour channel (the targets are not sRGB: egui's gamma-space
/// values are stored as they are).
fn unit(c: u8) -> f64 {
    f64::from(c) / 255.0
}

impl FrameRenderer {
    /// Renderers for a target of `format`.
    pub fn new(gpu: &Gpu, format: wgpu::TextureFormat, predictable: bool) -> Self {
        let options = if predictable {
            egui_wgpu::RendererOptions::PREDICTABLE
        } else {
            egui_wgpu::RendererOptions::default()
        };
        Self {
            egui: egui_wgpu::Renderer::new(&gpu.device, format, options),
            scene: SceneRenderer::new(gpu),
            view_texture: None,
            view_size: [640, 400],
            view_scale: 1.0,
        }
    }

    /// Renders the 3D view at `scale` (0.25–1) of the panel's pixels, shown scaled up: on a
    /// software adapter the window uses 0.7 (half the pixels to shade); screenshots use 1.
    pub fn set_view_scale(&mut self, scale: f32) {
        self.view_scale = scale.clamp(0.25, 1.0);
    }

    /// MSAA samples of the 3D view.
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
        let view_texture = self.view_texture;
        let view_scale = self.view_scale;
        let mut want_view = self.view_size;
        // Software rasterisers pay for every covered pixel: the target is cleared to the panel
        // colour and the panels draw no background of their own (one full-screen layer less);
        // the 3D view's image covers the central panel.
        let panel_fill = ctx.global_style().visuals.panel_fill;
        let bare = |m: f32| egui::Frame::NONE.inner_margin(m);
        let full = ctx.run_ui(raw_input, |ui| {
            egui::Panel::left("params").resizable(false).exact_size(330.0).frame(bare(8.0)).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    ui.label(RichText::new("hcr-explorer").size(20.0).strong());
                    ui.label("How much smoother is a high contact ratio spur pair?");
                    ui.separator();
                    intents.extend(params_ui(app, ui));
                });
            });
            egui::Panel::bottom("plots").resizable(false).exact_size(330.0).frame(bare(8.0)).show(ui, |ui| {
                ui.columns(3, |cols| {
                    tvms_ui(app, &mut cols[0], 250.0);
                    live_ui(app, &mut cols[1], 130.0);
                    stats_ui(app, &mut cols[2]);
                    cols[2].separator();
                    intents.extend(sweep_ui(app, &mut cols[2], 132.0));
                });
            });
            egui::CentralPanel::default().frame(bare(4.0)).show(ui, |ui| {
                let avail = ui.available_size();
                let px = ppp * view_scale;
                want_view = [((avail.x * px) as u32).max(16), ((avail.y * px) as u32).max(16)];
                let (rect, response) = ui.allocate_exact_size(avail, Sense::drag());
                if let Some(tex) = view_texture {
                    ui.painter().image(
                        tex,
                        rect,
                        egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                        Color32::WHITE,
                    );
                }
                if let Some(cam) = app.camera.as_mut() {
                    if response.dragged() {
                        let d = response.drag_delta();
                        cam.drag(d.x, d.y);
                    }
                    if response.hovered() {
                        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                        if scroll != 0.0 {
                            cam.zoom(scroll);
                        }
                    }
                }
                let painter = ui.painter_at(rect);
                let info = match (&app.geometry, &app.run) {
                    (Ok(p), Some((_, r))) => format!(
                        "{} · ε = {:.3} · {:.0} rpm · deflection ×{:.0} · slow motion {:.2} ms/s",
                        r.name,
                        p.contact_ratio,
                        r.speed_rpm,
                        app.amplification,
                        app.time_scale * 1e3
                    ),
                    _ => "starting...".into(),
                };
                painter.text(rect.left_top() + egui::vec2(10.0, 8.0), egui::Align2::LEFT_TOP, info, egui::FontId::proportional(16.0), Color32::from_gray(20));
                let pairs = app.frame.as_ref().map_or(0, |f| f.contacts.len());
                painter.text(
                    rect.left_top() + egui::vec2(10.0, 30.0),
                    egui::Align2::LEFT_TOP,
                    format!("line of action (black): {pairs} tooth pair(s) in contact, coloured by their share of the load"),
                    egui::FontId::proportional(14.0),
                    Color32::from_gray(40),
                );
                // Load colour legend.
                let base = rect.left_bottom() + egui::vec2(10.0, -26.0);
                for k in 0..=10 {
                    let c = crate::scene::load_color(k as f32 / 10.0);
                    let col = Color32::from_rgb((c.x * 255.0) as u8, (c.y * 255.0) as u8, (c.z * 255.0) as u8);
                    painter.rect_filled(egui::Rect::from_min_size(base + egui::vec2(k as f32 * 14.0, 0.0), egui::vec2(14.0, 12.0)), 0.0, col);
                }
                painter.text(base + egui::vec2(160.0, 6.0), egui::Align2::LEFT_CENTER, "share of the mesh force: 0 to 100 %", egui::FontId::proportional(13.0), Color32::from_gray(40));
                if response.double_clicked() {
                    app.camera = None;
                }
            });
        });
        for intent in &intents {
            if *intent == Intent::ResetCamera {
                app.camera = None;
            }
        }
        self.view_size = want_view;

        // The 3D view.
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        if let (Some(pair), Some(frame)) = (&app.last_valid, &app.frame) {
            let scene = crate::scene::build(
                pair,
                frame,
                app.amplification,
                [&app.bearing_positions[0], &app.bearing_positions[1]],
            );
            let cam = *app
                .camera
                .get_or_insert_with(|| OrbitCamera::framing(scene.bounds.0, scene.bounds.1));
            let recreated = self
                .scene
                .render(gpu, &mut encoder, want_view, &scene, &cam);
            if recreated || self.view_texture.is_none() {
                if let Some(old) = self.view_texture.take() {
                    self.egui.free_texture(&old);
                }
                if let Some(view) = self.scene.color_view() {
                    self.view_texture = Some(self.egui.register_native_texture(
                        &gpu.device,
                        view,
                        wgpu::FilterMode::Linear,
                    ));
                }
            }
        }

        // The panels.
        let mut full = full;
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
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: unit(panel_fill.r()),
                            g: unit(panel_fill.g()),
                            b: unit(panel_fill.b()),
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let mut pass = pass.forget_lifetime();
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
