//! The desktop window: winit's event loop, a wgpu surface, egui-winit input.

use std::sync::Arc;
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::event::{ElementState, StartCause, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::gfx::FrameRenderer;
use super::{App, Followup, Intent};
use crate::render::Gpu;

/// Wakes the event loop from the sim thread.
#[derive(Debug, Clone, Copy)]
pub struct Wake;

struct Running {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    egui_state: egui_winit::State,
    renderer: FrameRenderer,
}

struct Handler {
    app: App,
    running: Option<Running>,
    error: Option<anyhow::Error>,
    export_next: bool,
    bench: Option<FrameBench>,
}

/// Frame timing for `--bench-frames`.
#[derive(Debug, Default)]
pub struct FrameBench {
    /// Frames to time with no sweep running.
    pub frames: usize,
    /// Frame times with no sweep running, s.
    pub times: Vec<f64>,
    /// Frame times while the speed sweep runs in the background (the first seconds), s.
    pub during_sweep: Vec<f64>,
    /// The first frame (the adapter compiles the pipelines, egui builds its font atlas), s.
    pub first: Option<f64>,
}

/// Opens the explorer's window on `study` (the design that stands for the paper's HCR design
/// at 3,000 rpm, its speed sweep started at once) and runs until it is closed.
pub fn run_explorer(
    study: crate::study::Study,
    bench_frames: Option<usize>,
    closeup: super::CloseupMode,
) -> anyhow::Result<()> {
    run(
        |waker| {
            let mut app = App::new(study, None, 3000.0, Some(waker))?;
            app.view.closeup = closeup;
            // The speed sweep of the study's designs: run it at once, so that the sweep plot
            // fills while the window opens (seconds on a GPU, about a minute on lavapipe with
            // the nonlinear mesh, whose frames share the cores).
            app.apply(Intent::StartSweep);
            Ok(app)
        },
        bench_frames,
    )
}

/// Opens the window and runs until it is closed.
pub fn run(
    make_app: impl FnOnce(Box<dyn Fn() + Send + Sync>) -> anyhow::Result<App>,
    bench_frames: Option<usize>,
) -> anyhow::Result<()> {
    let event_loop = EventLoop::<Wake>::with_user_event()
        .build()
        .map_err(|e| {
            anyhow::anyhow!(
                "cannot open a window ({e}). Without a display, `hcr-explorer screenshot --out F.png` \
                 renders the explorer to a file and `hcr-explorer --help` lists the command-line tools"
            )
        })?;
    let proxy: EventLoopProxy<Wake> = event_loop.create_proxy();
    let app = make_app(Box::new(move || {
        let _ = proxy.send_event(Wake);
    }))?;
    let mut handler = Handler {
        app,
        running: None,
        error: None,
        export_next: false,
        bench: bench_frames.map(|frames| FrameBench {
            frames,
            ..FrameBench::default()
        }),
    };
    event_loop
        .run_app(&mut handler)
        .map_err(|e| anyhow::anyhow!("event loop: {e}"))?;
    if let Some(e) = handler.error {
        return Err(e);
    }
    if let Some(b) = &handler.bench {
        report_bench(b);
    }
    Ok(())
}

fn report_bench(b: &FrameBench) {
    let stats = |v: &[f64]| {
        let mut t = v.to_vec();
        t.sort_by(f64::total_cmp);
        let at = |q: f64| t[((t.len() as f64 * q) as usize).min(t.len() - 1)] * 1e3;
        (at(0.5), at(0.95), t.last().copied().unwrap_or(0.0) * 1e3)
    };
    if let Some(t) = b.first {
        println!(
            "first frame (pipelines compiled, font atlas built): {:.0} ms",
            t * 1e3
        );
    }
    if !b.times.is_empty() {
        let (m, p95, _) = stats(&b.times);
        println!(
            "frames: {}, frame time median {m:.1} ms, p95 {p95:.1} ms",
            b.times.len()
        );
    }
    if !b.during_sweep.is_empty() {
        let (m, p95, max) = stats(&b.during_sweep);
        println!(
            "frames while the sweep ran: {}, median {m:.1} ms, p95 {p95:.1} ms, max {max:.1} ms",
            b.during_sweep.len()
        );
    }
}

impl Handler {
    fn start(&mut self, el: &ActiveEventLoop) -> anyhow::Result<Running> {
        let attrs = Window::default_attributes()
            .with_title("hcr-explorer: standard vs high contact ratio spur gears")
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 800.0));
        let window = Arc::new(el.create_window(attrs)?);
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(el.owned_display_handle()),
            ));
        let surface = instance.create_surface(window.clone())?;
        let gpu = Gpu::with_instance(instance, Some(&surface))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&gpu.adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| anyhow::anyhow!("the adapter cannot present to this window"))?;
        let caps = surface.get_capabilities(&gpu.adapter);
        if let Some(f) = caps.formats.iter().find(|f| !f.is_srgb()) {
            config.format = *f;
        }
        config.present_mode = wgpu::PresentMode::AutoVsync;
        surface.configure(&gpu.device, &config);
        let ctx = super::gfx::context();
        let egui_state = egui_winit::State::new(
            ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let mut renderer = FrameRenderer::new(&gpu, config.format, false);
        renderer.set_feathering(super::gfx::interactive_feathering(&gpu));
        eprintln!("adapter: {}", gpu.adapter_name());
        Ok(Running {
            window,
            surface,
            config,
            gpu,
            egui_state,
            renderer,
        })
    }

    fn redraw(&mut self, el: &ActiveEventLoop) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        let t0 = Instant::now();
        let sweeping = self.app.sweep.running;
        let texture = match r.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            _ => {
                r.surface.configure(&r.gpu.device, &r.config);
                r.window.request_redraw();
                return;
            }
        };
        let view = texture.texture.create_view(&Default::default());
        let raw = r.egui_state.take_egui_input(&r.window);
        let ctx = r.egui_state.egui_ctx().clone();
        // egui's zoom (the UI scale setting, Ctrl + / Ctrl −) on top of the screen's scale.
        let ppp = r.window.scale_factor() as f32 * ctx.zoom_factor();
        let out = r.renderer.frame(
            &r.gpu,
            &ctx,
            raw,
            &mut self.app,
            &view,
            [r.config.width, r.config.height],
            ppp,
        );
        r.gpu.queue.present(texture);
        r.egui_state.handle_platform_output(&r.window, out.platform);
        let mut export = self.export_next;
        self.export_next = false;
        let hold = self.app.hold_ends();
        for i in out.intents {
            if self.app.apply(i) == Followup::ExportPng {
                export = true;
            }
        }
        if self.app.hold_ends() != hold {
            // A release: one frame that shows its numbers pending before wakes are held.
            r.window.request_redraw();
        }
        if export {
            let raw = r.egui_state.take_egui_input(&r.window);
            export_png(r, &mut self.app, raw, ppp);
        }
        if let Some(b) = self.bench.as_mut() {
            let t = t0.elapsed().as_secs_f64();
            if b.first.is_none() {
                b.first = Some(t);
            } else if sweeping {
                b.during_sweep.push(t);
            } else {
                b.times.push(t);
            }
            if b.times.len() >= b.frames {
                el.exit();
            }
            r.window.request_redraw();
        }
    }
}

fn export_png(r: &mut Running, app: &mut App, raw: egui::RawInput, ppp: f32) {
    let size = [r.config.width, r.config.height];
    let ctx = r.egui_state.egui_ctx().clone();
    let path = app
        .export
        .dir
        .join(super::export_name(&app.design_name(), "png"));
    // The window's own renderer, into an offscreen texture of the window's format.
    let result = r
        .renderer
        .snapshot(&r.gpu, &ctx, raw, app, size, ppp)
        .map_err(anyhow::Error::from)
        .and_then(|(_, px)| crate::output::plot::encode_png(&px, size[0], size[1], 4))
        .and_then(|png| crate::output::write::write_atomic(&path, &png));
    app.export.status = match result {
        Ok(()) => format!("wrote {}", path.display()),
        Err(e) => format!("screenshot failed: {e:#}"),
    };
}

impl ApplicationHandler<Wake> for Handler {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match self.start(el) {
            Ok(r) => {
                r.window.request_redraw();
                self.running = Some(r);
            }
            Err(e) => {
                self.error = Some(e);
                el.exit();
            }
        }
    }

    fn user_event(&mut self, el: &ActiveEventLoop, _event: Wake) {
        let Some(r) = &self.running else { return };
        // On a software rasteriser a release's result is awaited without drawing (see
        // `App::holds_frames`): what the runner sent is taken, and the frame drawn once the
        // result is in or the hold ends.
        if r.gpu.is_software() && self.app.holds_frames() {
            self.app.pump();
            if self.app.holds_frames() {
                if let Some(end) = self.app.hold_ends() {
                    el.set_control_flow(ControlFlow::WaitUntil(end));
                }
                return;
            }
        }
        // The hold is over (if there was one): no timer left to draw again.
        el.set_control_flow(ControlFlow::Wait);
        r.window.request_redraw();
    }

    fn new_events(&mut self, el: &ActiveEventLoop, cause: StartCause) {
        // A hold's end (above): draw, and wait for events again.
        if let StartCause::ResumeTimeReached { .. } = cause {
            el.set_control_flow(ControlFlow::Wait);
            if let Some(r) = &self.running {
                r.window.request_redraw();
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        let response = r.egui_state.on_window_event(&r.window, &event);
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(size) => {
                r.config.width = size.width.max(1);
                r.config.height = size.height.max(1);
                r.surface.configure(&r.gpu.device, &r.config);
                r.window.request_redraw();
            }
            WindowEvent::KeyboardInput { event: ref k, .. }
                if k.state == ElementState::Pressed
                    && k.logical_key == Key::Named(NamedKey::F12) =>
            {
                self.export_next = true;
                r.window.request_redraw();
            }
            WindowEvent::RedrawRequested => self.redraw(el),
            _ => {}
        }
        if response.repaint {
            if let Some(r) = &self.running {
                r.window.request_redraw();
            }
        }
    }
}
