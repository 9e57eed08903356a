//! Frame time of the explorer rendered offscreen at 1280×800 (the software adapter in CI) with
//! the simulation running, drawn as the window draws on this adapter; the same with a speed
//! sweep running in the background; the cost of feathering measured side by side (alternate
//! frames with and without); and the time from a slider release to the first frame of the new
//! run and to the new steady-state table. Prints a table; see the README for the numbers.
//!
//! `FRAMES=N` sets the frames per measurement (default 300).

use std::time::{Duration, Instant};

use hcr_explorer::app::gfx::interactive_feathering;
use hcr_explorer::app::headless::Headless;
use hcr_explorer::app::{App, Intent};
use hcr_explorer::study::Study;

/// Draws one frame and waits for the GPU, so that the time is the frame's, not the submission's.
fn timed_frame(h: &mut Headless) -> f64 {
    let t0 = Instant::now();
    h.frame();
    let _ = h.gpu.device.poll(wgpu::PollType::Wait {
        submission_index: None,
        timeout: None,
    });
    t0.elapsed().as_secs_f64() * 1e3
}

/// Median and 95th percentile, ms.
fn stats(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() as f64 * q) as usize).min(v.len() - 1)];
    (at(0.5), at(0.95))
}

fn main() -> anyhow::Result<()> {
    let frames: usize = std::env::var("FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let app = App::new(Study::embedded_default()?, Some("HCR"), 3000.0, None)?;
    let mut h = Headless::new(app, 1280, 800)?;
    let feathering = interactive_feathering(&h.gpu);
    h.set_feathering(feathering);
    println!(
        "adapter: {}, MSAA {}×, feathering {} (as the window on this adapter)",
        h.gpu.adapter_name(),
        h.samples(),
        if feathering { "on" } else { "off" }
    );
    h.settle(Duration::from_millis(500), Duration::from_secs(120));

    let times: Vec<f64> = (0..frames).map(|_| timed_frame(&mut h)).collect();
    let (m, p95) = stats(times);
    println!("frame time at 1280×800, simulation running: median {m:.1} ms, p95 {p95:.1} ms");

    // Feathering on and off on alternate frames: one run, the same conditions for both.
    let (mut on, mut off) = (Vec::new(), Vec::new());
    for k in 0..frames {
        h.set_feathering(k % 2 == 0);
        let t = timed_frame(&mut h);
        if k % 2 == 0 {
            on.push(t)
        } else {
            off.push(t)
        }
    }
    h.set_feathering(feathering);
    let ((mon, _), (moff, _)) = (stats(on), stats(off));
    println!(
        "alternate frames: feathering on median {mon:.1} ms, off {moff:.1} ms (ratio {:.2})",
        mon / moff
    );

    // A sweep in the background (workers on both cores) while frames are drawn.
    let _ = h.app.apply(Intent::StartSweep);
    let start = Instant::now();
    let mut during = Vec::new();
    while h.app.sweep.running && start.elapsed() < Duration::from_secs(120) {
        during.push(timed_frame(&mut h));
    }
    if !during.is_empty() {
        let (dm, dp95) = stats(during.clone());
        let worst = during.iter().copied().fold(0.0, f64::max);
        println!(
            "during the sweep ({:.1} s, {} frames): median {dm:.1} ms, p95 {dp95:.1} ms, max {worst:.1} ms",
            start.elapsed().as_secs_f64(),
            during.len()
        );
    }

    // Slider release: a new pressure angle, then frames until the first frame of the new run.
    h.app.editor.params.pressure_angle_deg = 19.0;
    let old = h.app.live.run.as_ref().map(|r| r.0);
    let t0 = Instant::now();
    let _ = h.app.apply(Intent::DesignEdited { restart: true });
    loop {
        h.frame();
        let new_run = h.app.live.run.as_ref().map(|r| r.0) != old;
        if new_run
            && h.app
                .live
                .frame
                .as_ref()
                .is_some_and(|f| Some(f.run_id) != old)
        {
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
    while h.app.compare.designs.iter().any(|d| d.stats.is_none())
        && t0.elapsed() < Duration::from_secs(120)
    {
        h.frame();
        std::thread::sleep(Duration::from_millis(5));
    }
    println!(
        "slider release to the new steady-state table: {:.0} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}
