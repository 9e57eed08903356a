//! Frame time of the explorer rendered offscreen at 1280×800 (the software adapter in CI) with
//! the simulation running, drawn as the window draws on this adapter; the same with a speed
//! sweep running in the background; the cost of feathering measured side by side (alternate
//! frames with and without); a tip relief slider dragged; the design map window while its grid
//! fills and its dynamics run; and the time from a slider release to the first frame of the new
//! run, to its steady state and to the new steady-state table (a design slider and the speed
//! slider, ten releases each, with frames drawn on the runner's wakes as the window draws them,
//! back to back, and not at all). Prints a table; see the README for the numbers.
//!
//! `FRAMES=N` sets the frames per measurement (default 300); `RELEASES_ONLY=1` measures the
//! slider releases alone, `FRAMES_ONLY=1` the plain frames alone (after the start-up sweep).

use std::sync::{Arc, Condvar, Mutex};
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

/// Slider releases of each kind measured.
const RELEASES: usize = 10;

/// Draws frames by `schedule` until `done`; the time since `t0`, ms, and the frames drawn.
fn frames_until(
    h: &mut Headless,
    wake: &Wake,
    schedule: Schedule,
    t0: Instant,
    done: impl Fn(&App) -> bool,
) -> (f64, usize) {
    let mut n = 0;
    while !done(&h.app) && t0.elapsed() < Duration::from_secs(60) {
        if let Schedule::OnWakes = schedule {
            // The release's own frame first; after it, wait for the runner (the window has
            // no other reason to draw: no input).
            if n > 0 {
                // As the window on a software rasteriser: while a release's result is
                // awaited, a wake only takes what the runner sent (`App::holds_frames`).
                let holding = h.gpu.is_software() && h.app.holds_frames();
                let wait = match (holding, h.app.hold_ends()) {
                    (true, Some(end)) => end.saturating_duration_since(Instant::now()),
                    _ => Duration::from_millis(500),
                };
                let (woken, cv) = &**wake;
                let mut w = woken.lock().unwrap_or_else(|e| e.into_inner());
                while !*w {
                    let (g, timeout) = cv.wait_timeout(w, wait).unwrap_or_else(|e| e.into_inner());
                    w = g;
                    if timeout.timed_out() {
                        break;
                    }
                }
                *w = false;
                drop(w);
                if holding {
                    h.app.pump();
                    if h.app.holds_frames() {
                        continue;
                    }
                }
            }
        }
        if let Schedule::NoFrames = schedule {
            std::thread::sleep(Duration::from_millis(2));
            h.app.pump();
        } else {
            h.frame();
        }
        n += 1;
    }
    (t0.elapsed().as_secs_f64() * 1e3, n)
}

/// How frames are drawn while a release is measured.
#[derive(Clone, Copy)]
enum Schedule {
    /// As the window: a frame for the release, then one each time the runner wakes the
    /// window (its events and live frames, about 60 a second while a run streams), except
    /// that on a software rasteriser the wakes draw nothing while the release's result is
    /// awaited (at most `FRAME_HOLD`).
    OnWakes,
    /// One after the other, whatever the runner does.
    BackToBack,
    /// None: the app takes the runner's events every 2 ms (the floor: what the simulation and
    /// the app's own work on a release take without drawing).
    NoFrames,
}

impl Schedule {
    fn words(self) -> &'static str {
        match self {
            Schedule::OnWakes => "frames on the runner's wakes, as the window",
            Schedule::BackToBack => "frames back to back",
            Schedule::NoFrames => "no frames drawn",
        }
    }
}

/// The runner's wakes: set by its waker, taken by a frame.
type Wake = Arc<(Mutex<bool>, Condvar)>;

/// Slider releases, alternately a design slider (a new pressure angle: the run's design is
/// rebuilt, the table of the study's designs stays) and the speed slider (the table is
/// recomputed at the new speed), with frames drawn by `schedule`: the times to the first
/// frame of the new run, to the new design's steady state, to the speed's table and to the
/// run's steady state at that speed, ms.
fn releases(h: &mut Headless, wake: &Wake, schedule: Schedule) -> [Vec<f64>; 4] {
    let mut first_frame = Vec::new();
    let mut design_steady = Vec::new();
    let mut speed_table = Vec::new();
    let mut speed_steady = Vec::new();
    for i in 0..RELEASES {
        // A new value each time: nothing comes from the runner's cache of prepared designs.
        h.app.editor.params.pressure_angle_deg = 19.0 + 0.1 * i as f64;
        let t0 = Instant::now();
        let _ = h.app.apply(Intent::DesignEdited { restart: true });
        let old = h.app.live.run.as_ref().map(|r| r.0);
        let (frame_ms, _) = frames_until(h, wake, schedule, t0, |app| {
            let new_run = app.live.run.as_ref().map(|r| r.0) != old;
            new_run
                && app
                    .live
                    .frame
                    .as_ref()
                    .is_some_and(|f| Some(f.run_id) != old)
        });
        first_frame.push(frame_ms);
        let (ms, _) = frames_until(h, wake, schedule, t0, |app| app.live.stats.is_some());
        design_steady.push(ms);

        h.app.editor.speed_rpm = if i % 2 == 0 { 5000.0 } else { 3000.0 } + 10.0 * i as f64;
        let t0 = Instant::now();
        let _ = h.app.apply(Intent::RunEdited { restart: true });
        let (ms, _) = frames_until(h, wake, schedule, t0, |app| {
            app.compare.designs.iter().all(|d| d.stats.is_some())
        });
        speed_table.push(ms);
        let (ms, _) = frames_until(h, wake, schedule, t0, |app| app.live.stats.is_some());
        speed_steady.push(ms);
    }
    [first_frame, design_steady, speed_table, speed_steady]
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
    let wake: Wake = Arc::new((Mutex::new(false), Condvar::new()));
    let w = wake.clone();
    let waker = Box::new(move || {
        let (woken, cv) = &*w;
        *woken.lock().unwrap_or_else(|e| e.into_inner()) = true;
        cv.notify_one();
    });
    let app = App::new(Study::embedded_default()?, Some("HCR"), 3000.0, Some(waker))?;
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

    // App::new starts no sweep (the window starts its own), so the releases below are measured
    // with nothing else running; this loop only waits out a sweep that one did start.
    let start = Instant::now();
    while h.app.sweep.running && start.elapsed() < Duration::from_secs(120) {
        h.frame();
    }
    // Slider releases, drawn as in the window (frames on the runner's wakes), then with frames
    // back to back (the most drawing the cores can be asked for).
    let schedules = if std::env::var("FRAMES_ONLY").is_ok() {
        Vec::new()
    } else {
        vec![Schedule::OnWakes, Schedule::BackToBack, Schedule::NoFrames]
    };
    for schedule in schedules {
        let r = releases(&mut h, &wake, schedule);
        let line = |what: &str, v: &[f64]| {
            let max = v.iter().copied().fold(0.0, f64::max);
            let (m, _) = stats(v.to_vec());
            println!(
                "{what} ({}): median {m:.0} ms, max {max:.0} ms ({} releases)",
                schedule.words(),
                v.len()
            );
        };
        line(
            "design slider release to the first frame of the new run",
            &r[0],
        );
        line(
            "design slider release to the new design's steady state",
            &r[1],
        );
        line(
            "speed slider release to the new steady-state table (every study design)",
            &r[2],
        );
        line(
            "speed slider release to the run's steady state at the new speed",
            &r[3],
        );
    }
    if std::env::var("RELEASES_ONLY").is_ok() {
        return Ok(());
    }

    let times: Vec<f64> = (0..frames).map(|_| timed_frame(&mut h)).collect();
    let (m, p95) = stats(times);
    println!("frame time at 1280×800, simulation running: median {m:.1} ms, p95 {p95:.1} ms");
    if std::env::var("FRAMES_ONLY").is_ok() {
        return Ok(());
    }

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

    // A relief slider dragged: every frame a new pinion relief amount (the loaded contact is
    // recomputed, the Harris map waits for the release), then one release with the map.
    let mut drag = Vec::new();
    for k in 0..frames {
        let t0 = Instant::now();
        h.app.editor.params.relief = Some(hcr_explorer::study::ReliefConfig {
            pinion_um: 2.0 + 18.0 * (k % 50) as f64 / 50.0,
            pinion_length_mm: 6.0,
            gear_um: 8.0,
            gear_length_mm: 6.0,
            ..Default::default()
        });
        let _ = h.app.apply(Intent::ReliefEdited { map: false });
        h.frame();
        let _ = h.gpu.device.poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        });
        drag.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let (dm, dp95) = stats(drag);
    let t0 = Instant::now();
    let _ = h.app.apply(Intent::ReliefEdited { map: true });
    let release = t0.elapsed().as_secs_f64() * 1e3;
    println!(
        "relief slider dragged (a new relief every frame, the loaded contact recomputed): median {dm:.1} ms, p95 {dp95:.1} ms; its release (with the Harris map) {release:.1} ms before the next frame"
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

    // The design map window opened: frames while its static grid fills, then while its
    // dynamics run in the background, against plain frames just before.
    let plain: Vec<f64> = (0..frames).map(|_| timed_frame(&mut h)).collect();
    let _ = h.app.apply(Intent::MapOpen(true));
    let t0 = Instant::now();
    let mut filling = Vec::new();
    while h.app.map.cells.is_empty() && t0.elapsed() < Duration::from_secs(60) {
        filling.push(timed_frame(&mut h));
    }
    let fill_ms = t0.elapsed().as_secs_f64() * 1e3;
    // Alternate frames: the static metric (the fine grid drawn) and a dynamic one (the coarse
    // grid), the dynamics computing in the background all along.
    let (mut fine, mut coarse) = (Vec::new(), Vec::new());
    for k in 0..frames {
        let _ = h
            .app
            .apply(Intent::MapMetric(if k % 2 == 0 { 0 } else { 5 }));
        let t = timed_frame(&mut h);
        if k % 2 == 0 {
            fine.push(t)
        } else {
            coarse.push(t)
        }
    }
    let landed = h.app.map.dynamic_done();
    let ((mp, pp), (mf, _), (mfi, pfi), (mc, pc)) = (
        stats(plain),
        stats(filling.clone()),
        stats(fine),
        stats(coarse),
    );
    println!(
        "design map: plain frames median {mp:.1} ms (p95 {pp:.1}); its static grid filled in {fill_ms:.0} ms over {} frames (median {mf:.1} ms); with its dynamics running ({landed} cells landed), alternate frames: the fine grid shown median {mfi:.1} ms (p95 {pfi:.1}), the coarse grid {mc:.1} ms (p95 {pc:.1})",
        filling.len()
    );
    Ok(())
}
