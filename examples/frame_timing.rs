//! Frame time of the explorer rendered offscreen at 1280×800 (the software adapter in CI),
//! with the simulation running, and the time from a design change to the first frame of the
//! new run. Prints a table; see the README for the numbers measured.

use std::time::{Duration, Instant};

use hcr_explorer::app::headless::Headless;
use hcr_explorer::app::{App, Intent};
use hcr_explorer::io::config::Study;

fn main() -> anyhow::Result<()> {
    let app = App::new(Study::embedded_default()?, Some("HCR"), 3000.0, None)?;
    let mut h = Headless::new(app, 1280, 800)?;
    // As the window draws: the 3D view at the window's render scale for this adapter.
    let scale = hcr_explorer::app::window::window_view_scale(&h.gpu);
    h.set_view_scale(scale);
    println!(
        "adapter: {}, MSAA {}×, 3D view at {scale} of the panel's pixels",
        h.gpu.adapter_name(),
        h.samples()
    );
    h.settle(Duration::from_millis(500), Duration::from_secs(120));
    if std::env::var("PAUSE").is_ok() {
        h.app.apply(Intent::SetRunning(false));
    }
    let mut times = Vec::new();
    let mut scene_times = Vec::new();
    for _ in 0..120 {
        let t0 = Instant::now();
        if let (Some(pair), Some(frame)) = (&h.app.last_valid, &h.app.frame) {
            let s = Instant::now();
            let _ = hcr_explorer::scene::build(
                pair,
                frame,
                300.0,
                [&h.app.bearing_positions[0], &h.app.bearing_positions[1]],
            );
            scene_times.push(s.elapsed().as_secs_f64());
        }
        h.frame();
        // Wait for the GPU so that the time is the frame's, not the submission's.
        let _ = h.gpu.device.poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        });
        times.push(t0.elapsed().as_secs_f64());
    }
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (
            v[v.len() / 2] * 1e3,
            v[(v.len() * 95 / 100).min(v.len() - 1)] * 1e3,
        )
    };
    let (m, p95) = stats(&mut times);
    let (sm, _) = stats(&mut scene_times);
    println!(
        "frame time at 1280×800: median {m:.1} ms, p95 {p95:.1} ms (scene build {sm:.2} ms of it)"
    );
    // Slider release: a new pressure angle, then frames until the first frame of the new run.
    h.app.params.pressure_angle_deg = 19.0;
    h.app.revalidate();
    let t0 = Instant::now();
    h.app.apply(Intent::Reconfigure);
    let old = h.app.run.as_ref().map(|r| r.0);
    loop {
        h.frame();
        let new_run = h.app.run.as_ref().map(|r| r.0) != old;
        if new_run && h.app.frame.as_ref().is_some_and(|f| Some(f.run_id) != old) {
            break;
        }
        if t0.elapsed() > Duration::from_secs(60) {
            break;
        }
    }
    println!(
        "slider release to the first frame of the new run: {:.0} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
    let t1 = Instant::now();
    while h.app.stats.iter().any(Option::is_none) && t1.elapsed() < Duration::from_secs(120) {
        h.frame();
        std::thread::sleep(Duration::from_millis(20));
    }
    println!(
        "slider release to the new steady-state table: {:.0} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}
