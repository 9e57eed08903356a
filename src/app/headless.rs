//! The explorer rendered without a window: `hcr-explorer screenshot`, tests and benchmarks.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;

use super::gfx::FrameRenderer;
use super::App;
use crate::render::{Gpu, COLOR_FORMAT};

/// An offscreen window: the app, the GPU and a target texture of a fixed size.
pub struct Headless {
    /// The app.
    pub app: App,
    /// The GPU.
    pub gpu: Gpu,
    ctx: egui::Context,
    renderer: FrameRenderer,
    target: wgpu::Texture,
    size: [u32; 2],
}

impl std::fmt::Debug for Headless {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Headless")
            .field("size", &self.size)
            .finish_non_exhaustive()
    }
}

impl Headless {
    /// A `width` × `height` pixel explorer on `app`.
    pub fn new(app: App, width: u32, height: u32) -> anyhow::Result<Self> {
        let gpu = Gpu::headless()?;
        let renderer = FrameRenderer::new(&gpu, COLOR_FORMAT, true);
        let target = crate::render::offscreen_target(&gpu, [width, height], COLOR_FORMAT);
        let ctx = super::gfx::context();
        Ok(Self {
            app,
            gpu,
            ctx,
            renderer,
            target,
            size: [width, height],
        })
    }

    /// The egui context (style and tessellation options).
    pub fn ctx(&self) -> &egui::Context {
        &self.ctx
    }

    /// Draws the 3D view's triangles with `faces` from now on (tests compare culled with
    /// unculled pictures).
    pub fn set_faces(&mut self, faces: crate::render::Faces) {
        let scene = crate::render::SceneRenderer::with_faces(&self.gpu, COLOR_FORMAT, faces);
        self.renderer = FrameRenderer::with_scene(&self.gpu, COLOR_FORMAT, true, scene);
    }

    /// Draws whole frames with `samples` MSAA samples per pixel from now on, as on a GPU (where
    /// the adapter supports it; [`Self::samples`] tells).
    pub fn set_samples(&mut self, samples: u32) {
        let scene = crate::render::SceneRenderer::with_options(
            &self.gpu,
            COLOR_FORMAT,
            crate::render::Faces::Front,
            samples,
        );
        self.renderer = FrameRenderer::with_scene(&self.gpu, COLOR_FORMAT, true, scene);
    }

    /// Feathering of the panels' edges (see [`FrameRenderer::set_feathering`]; on by default,
    /// as screenshots want).
    pub fn set_feathering(&mut self, on: bool) {
        self.renderer.set_feathering(on);
    }

    /// The raw input of a frame: the whole target, no events.
    fn input(&self) -> egui::RawInput {
        egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(self.size[0] as f32, self.size[1] as f32),
            )),
            ..Default::default()
        }
    }

    /// Draws one frame.
    pub fn frame(&mut self) -> super::gfx::FrameOutput {
        let input = self.input();
        let view = self.target.create_view(&Default::default());
        let out = self.renderer.frame(
            &self.gpu,
            &self.ctx,
            input,
            &mut self.app,
            &view,
            self.size,
            1.0,
        );
        for i in out.intents.iter().cloned() {
            // A PNG export asked for from the panels is what `pixels` gives: nothing to do.
            let _ = self.app.apply(i);
        }
        out
    }

    /// Draws frames until the steady state of every compared design at the current speed is
    /// known and the live run has streamed for `live` of wall time, or `limit` passes.
    pub fn settle(&mut self, live: Duration, limit: Duration) -> bool {
        let start = Instant::now();
        let mut live_since = None;
        loop {
            self.frame();
            let framed = self.app.live.frame.is_some();
            let ready = self.app.compare.designs.iter().all(|d| d.stats.is_some())
                && framed
                && self.app.editor.harris_pending.is_none();
            if framed && live_since.is_none() {
                live_since = Some(Instant::now());
            }
            let live_ok = live_since.is_some_and(|t| t.elapsed() >= live);
            if ready && live_ok {
                // Two more passes so that every window has its final size.
                self.frame();
                self.frame();
                return true;
            }
            if start.elapsed() > limit {
                return false;
            }
            std::thread::sleep(Duration::from_millis(30));
        }
    }

    /// The current frame as tightly packed RGBA8 pixels, as a PNG export draws it
    /// ([`FrameRenderer::snapshot`]).
    pub fn pixels(&mut self) -> anyhow::Result<Vec<u8>> {
        let (out, px) = self.renderer.snapshot(
            &self.gpu,
            &self.ctx,
            self.input(),
            &mut self.app,
            self.size,
            1.0,
        )?;
        for i in out.intents {
            let _ = self.app.apply(i);
        }
        Ok(px)
    }

    /// Size in pixels.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// MSAA samples per pixel of the frame (the 3D view and the panels share its pass).
    pub fn samples(&self) -> u32 {
        self.renderer.samples()
    }
}

/// Renders the explorer on `study` (design `design` at `speed_rpm`) headless, once the run has
/// reached steady state (and, with `sweep`, once the speed sweep is done), and writes a PNG of
/// `size` pixels.
#[allow(clippy::too_many_arguments)]
pub fn screenshot_of(
    study: crate::study::Study,
    design: &str,
    speed_rpm: f64,
    size: [u32; 2],
    out: &Path,
    sweep: bool,
    map: Option<&str>,
    closeup: super::CloseupMode,
    framing: super::Framing,
) -> anyhow::Result<()> {
    let mut app = App::new(study, Some(design), speed_rpm, None)?;
    app.view.closeup = closeup;
    app.view.framing = framing;
    let mut dynamic = false;
    if let Some(key) = map {
        let metrics = crate::study::map::METRICS;
        let i = metrics.iter().position(|m| m.key == key).ok_or_else(|| {
            anyhow::anyhow!(
                "--map = \"{key}\" is not a metric of the design map; the metrics are: {}",
                metrics.iter().map(|m| m.key).collect::<Vec<_>>().join(", ")
            )
        })?;
        dynamic = metrics[i].dynamic;
        let _ = app.apply(super::Intent::MapMetric(i));
        let _ = app.apply(super::Intent::MapOpen(true));
    }
    let mut h = Headless::new(app, size[0], size[1])?;
    if map.is_some() {
        // The static metrics, and with a dynamic metric every cell of the coarse grid.
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(600) {
            h.frame();
            let m = &h.app.map;
            if m.error.is_some() || (!m.cells.is_empty() && (!dynamic || m.done)) {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    shoot(h, out, sweep)
}

/// Renders `app` headless once the run has reached steady state and writes a PNG.
pub fn screenshot(
    app: App,
    width: u32,
    height: u32,
    out: &Path,
    sweep: bool,
) -> anyhow::Result<()> {
    shoot(Headless::new(app, width, height)?, out, sweep)
}

/// Writes a PNG of `h` once the run has reached steady state (and, with `sweep`, once the
/// speed sweep is done).
fn shoot(mut h: Headless, out: &Path, sweep: bool) -> anyhow::Result<()> {
    let [width, height] = h.size();
    eprintln!("adapter: {}", h.gpu.adapter_name());
    if sweep {
        let _ = h.app.apply(super::Intent::StartSweep);
        let start = Instant::now();
        // The sweep's points are taken without drawing: on a software rasteriser the frames
        // would take the cores the sweep runs on (the picture is drawn once it is done).
        while (h.app.sweep.running || h.app.edited_sweep.running)
            && start.elapsed() < Duration::from_secs(300)
        {
            h.app.pump();
            std::thread::sleep(Duration::from_millis(30));
        }
        if h.app.sweep.running || h.app.edited_sweep.running {
            eprintln!("warning: the speed sweep was not done within 300 s; the picture shows what there is");
        }
    }
    if !h.settle(Duration::from_millis(1500), Duration::from_secs(300)) {
        eprintln!(
            "warning: the steady state was not ready within 300 s; the picture shows what there is"
        );
    }
    let px = h.pixels()?;
    let png = crate::output::plot::encode_png(&px, width, height, 4)?;
    crate::output::write::write_atomic(out, &png)
        .with_context(|| format!("screenshot {}", out.display()))?;
    Ok(())
}
