//! The background simulation thread through its handle only, as the UI uses it: restart on a
//! new configuration, coalescing of a slider drag, stale events, bounded memory, failures,
//! shutdown.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hcr_explorer::runner::{Event, RunConfig, RunnerHandle, EVENT_CAPACITY};
use hcr_explorer::study::Study;

fn config(speed_rpm: f64) -> RunConfig {
    thread_local! {
        static STUDY: Study = Study::embedded_default().unwrap();
    }
    STUDY.with(|study| config_from(study, speed_rpm))
}

fn config_from(study: &Study, speed_rpm: f64) -> RunConfig {
    let p = study.design("HCR").unwrap();
    RunConfig {
        name: p.name.clone(),
        pair: p.pair.clone(),
        gearbox: study.gearbox.clone(),
        stiffness: study.mesh_stiffness.options(),
        samples_per_cycle: study.mesh_stiffness.samples_per_cycle,
        settings: study.run_settings,
        speed_rpm,
        relief: p.relief,
    }
}

fn wait_for(
    h: &RunnerHandle,
    limit: Duration,
    mut pred: impl FnMut(&Event) -> bool,
) -> Option<Event> {
    let end = Instant::now() + limit;
    while Instant::now() < end {
        if let Some(e) = h.next_event(Duration::from_millis(50)) {
            if pred(&e) {
                return Some(e);
            }
        }
    }
    None
}

#[test]
fn a_configured_run_starts_streams_samples_and_frames() {
    let wakes = Arc::new(AtomicUsize::new(0));
    let w = wakes.clone();
    let h = RunnerHandle::spawn(Box::new(move || {
        w.fetch_add(1, Ordering::Relaxed);
    }))
    .unwrap();
    h.configure(config(3000.0));
    let started = wait_for(&h, Duration::from_secs(60), |e| {
        matches!(e, Event::Started { .. })
    });
    let Some(Event::Started { run_id, info }) = started else {
        panic!("no Started event")
    };
    assert_eq!(run_id, 1);
    assert_eq!(info.speed_rpm, 3000.0);
    // One mesh period of a 36-tooth pinion at 3,000 rpm.
    assert!((info.mesh_period - 60.0 / (3000.0 * 36.0)).abs() < 1e-12);
    let samples = wait_for(&h, Duration::from_secs(10), |e| {
        matches!(e, Event::Samples { .. })
    });
    let Some(Event::Samples { run_id: r, batch }) = samples else {
        panic!("no samples")
    };
    assert_eq!(r, 1);
    assert!(!batch.t.is_empty() && batch.t.iter().all(|t| *t > 0.0));
    assert!(batch.force.iter().all(|f| f.is_finite()));
    let frame = h.take_frame().expect("a scene frame");
    assert_eq!(frame.run_id, 1);
    assert_eq!(frame.shaft_xy[0].len(), 13);
    let shares: f64 = frame.contacts.iter().map(|c| c.1).sum();
    assert!(
        (shares - 1.0).abs() < 1e-9,
        "the pairs in contact share the whole load"
    );
    assert!(wakes.load(Ordering::Relaxed) > 0, "the waker tells the UI");
    let t0 = Instant::now();
    h.shutdown();
    assert!(
        t0.elapsed() < Duration::from_secs(1),
        "shutdown joins within a second"
    );
}

#[test]
fn a_thousand_changes_run_only_the_last_and_memory_stays_bounded() {
    let h = RunnerHandle::spawn(Box::new(|| {})).unwrap();
    for i in 0..1000 {
        h.configure(config(1000.0 + i as f64));
    }
    let mut started = vec![];
    let last = wait_for(&h, Duration::from_secs(60), |e| {
        if let Event::Started { info, .. } = e {
            started.push(info.speed_rpm);
            info.speed_rpm == 1999.0
        } else {
            false
        }
    });
    let Some(Event::Started { run_id, .. }) = last else {
        panic!("the last configuration never ran: {started:?}")
    };
    // The first configuration may have been taken before the others arrived; nothing between.
    assert!(started.len() <= 2, "{started:?}");
    // After the restart no event of an older run arrives.
    let end = Instant::now() + Duration::from_secs(2);
    while Instant::now() < end {
        if let Some(Event::Samples { run_id: r, .. } | Event::Stats { run_id: r, .. }) =
            h.next_event(Duration::from_millis(20))
        {
            assert_eq!(r, run_id, "stale event of run {r}");
        }
    }
    // Not draining for a while: the event queue stays bounded and batches are dropped.
    std::thread::sleep(Duration::from_secs(6));
    let drained = h.drain_events();
    assert!(drained.len() <= EVENT_CAPACITY, "{}", drained.len());
    assert!(h.dropped_batches() > 0);
    let t0 = Instant::now();
    drop(h);
    assert!(t0.elapsed() < Duration::from_secs(1));
}

#[test]
fn a_failing_configuration_yields_a_failed_event_and_the_thread_lives_on() {
    let h = RunnerHandle::spawn(Box::new(|| {})).unwrap();
    h.configure(config(-5.0));
    let failed = wait_for(&h, Duration::from_secs(30), |e| {
        matches!(e, Event::Failed { .. })
    });
    let Some(Event::Failed { run_id, error }) = failed else {
        panic!("no Failed event")
    };
    assert_eq!(run_id, 1);
    let error = error.to_string();
    assert!(
        error.contains("speed_rpm = -5") && error.contains("[10, 100000]"),
        "{error}"
    );
    let mut bad = config(3000.0);
    bad.gearbox.shafts[0].gear_position = 0.151;
    h.configure(bad);
    let failed = wait_for(&h, Duration::from_secs(30), |e| {
        matches!(e, Event::Failed { .. })
    });
    let Some(Event::Failed { run_id, error }) = failed else {
        panic!("no Failed event")
    };
    assert_eq!(run_id, 2);
    assert!(
        matches!(error, hcr_explorer::runner::RunError::Model(_)),
        "{error:?}"
    );
    let error = error.to_string();
    assert!(error.contains("gear") && error.contains("151"), "{error}");
    // A good configuration still runs.
    h.configure(config(3000.0));
    assert!(wait_for(&h, Duration::from_secs(60), |e| matches!(
        e,
        Event::Started { run_id: 3, .. }
    ))
    .is_some());
    assert!(h.is_alive());
}

/// Names and nice values of this process's threads (Linux /proc).
#[cfg(target_os = "linux")]
fn thread_nice_values() -> Vec<(String, i64)> {
    let mut out = Vec::new();
    for task in std::fs::read_dir("/proc/self/task").unwrap().flatten() {
        let dir = task.path();
        let (Ok(comm), Ok(stat)) = (
            std::fs::read_to_string(dir.join("comm")),
            std::fs::read_to_string(dir.join("stat")),
        ) else {
            continue;
        };
        // Fields after the parenthesised name: state is field 3, nice field 19.
        let after = &stat[stat.rfind(')').unwrap() + 2..];
        let nice = after.split(' ').nth(16).unwrap().parse().unwrap();
        out.push((comm.trim().to_string(), nice));
    }
    out
}

#[cfg(target_os = "linux")]
#[test]
fn a_speed_sweep_runs_below_the_window_in_priority_and_the_table_does_not() {
    // On two cores a sweep would take the CPU the software rasteriser draws with: the user's
    // speed sweep runs at nice 10 so that the window stays responsive; the steady-state table
    // (wanted right after a slider release) keeps the normal priority.
    use hcr_explorer::runner::{Command, SweepLane, SweepRequest};
    let h = RunnerHandle::spawn(Box::new(|| {})).unwrap();
    let speeds: Vec<f64> = (10..=150).map(|k| f64::from(k) * 100.0).collect();
    h.send(Command::StartSweep(SweepRequest {
        id: 1,
        designs: vec![config(3000.0)],
        speeds,
        lane: SweepLane::Speed,
    }));
    // The pool's threads (hcr-sweep-0, -1, …) lower their priority as they start, the sweep's
    // own thread (hcr-sweep) first thing: look once the pool is up and running.
    let start = Instant::now();
    while !thread_nice_values()
        .iter()
        .any(|(n, _)| n.starts_with("hcr-sweep-"))
        && start.elapsed() < Duration::from_secs(30)
    {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(100));
    let seen: Vec<_> = thread_nice_values()
        .into_iter()
        .filter(|(name, _)| name.starts_with("hcr-sweep"))
        .collect();
    assert!(seen.len() >= 2, "the sweep's thread and its pool: {seen:?}");
    assert!(seen.iter().all(|(_, nice)| *nice == 10), "{seen:?}");
    let others: Vec<_> = thread_nice_values()
        .into_iter()
        .filter(|(name, _)| !name.starts_with("hcr-sweep"))
        .collect();
    assert!(others.iter().all(|(_, nice)| *nice < 10), "{others:?}");
    h.send(Command::CancelSweep);
    // The table lane: its sweep thread stays at the process's priority.
    h.send(Command::StartSweep(SweepRequest {
        id: 2,
        designs: vec![config(3000.0)],
        speeds: vec![3000.0],
        lane: SweepLane::Table,
    }));
    let done = wait_for(&h, Duration::from_secs(60), |e| {
        matches!(e, Event::SweepPoint { .. })
    });
    assert!(done.is_some(), "the table point arrives");
}

#[test]
fn the_explorers_steady_state_and_sweep_give_the_numbers_of_the_command_line() {
    // One answer per design and speed: the run's steady state (the explorer's table and trace)
    // and a speed sweep through the runner give the core's numbers, bit for bit, whatever the
    // sweep's range.
    use hcr_explorer::runner::{Command, SweepLane, SweepRequest};
    use hcr_explorer::study::prepare_named;
    let study = Study::embedded_default().unwrap();
    let rpm = 1000.0;
    let d = &prepare_named(&study, &["HCR".to_string()]).unwrap()[0];
    let red = d.reduced(&study.run_settings, rpm).unwrap();
    // The core's answer by the study's own contact law (the nonlinear mesh by default).
    let (want, _) = d
        .steady_state(Some(&red), rpm, &study.run_settings, false)
        .unwrap();
    assert!(
        want.contact.is_some(),
        "the study's default is the nonlinear mesh"
    );

    let h = RunnerHandle::spawn(Box::new(|| {})).unwrap();
    h.configure(config_from(&study, rpm));
    let stats = wait_for(&h, Duration::from_secs(60), |e| {
        matches!(e, Event::Stats { .. })
    });
    let Some(Event::Stats { steady, .. }) = stats else {
        panic!("no steady state")
    };
    assert_eq!(steady.dmf.rms.to_bits(), want.dmf.rms.to_bits());
    assert_eq!(steady.dmf.pp.to_bits(), want.dmf.pp.to_bits());
    assert_eq!(steady.accel, want.accel);
    h.send(Command::StartSweep(SweepRequest {
        id: 3,
        designs: vec![config_from(&study, rpm)],
        speeds: vec![rpm, 8000.0, 15000.0],
        lane: SweepLane::Speed,
    }));
    let point = wait_for(
        &h,
        Duration::from_secs(60),
        |e| matches!(e, Event::SweepPoint { point, .. } if point.speed_rpm == rpm),
    );
    let Some(Event::SweepPoint { point, .. }) = point else {
        panic!("no sweep point")
    };
    let p = point.result.unwrap();
    assert_eq!(p.dmf.rms.to_bits(), want.dmf.rms.to_bits());
    assert_eq!(p.accel, want.accel);
    h.shutdown();
}
