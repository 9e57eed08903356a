//! The sim thread's loop: wait for a configuration, build it, run it live paced to wall time,
//! answer commands between slices.

use std::panic::AssertUnwindSafe;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TrySendError};
use rayon::prelude::*;

use super::cache::BuiltDesign;
use super::RunError;
use super::{
    Command, Event, Frame, RunConfig, RunId, RunInfo, SampleBatch, Shared, SweepLane, SweepPoint,
    SweepRequest,
};
use crate::sim::gearbox::{
    sweep, Dof, Newmark, NodeId, PreparedDesign, RunSettings, ShaftId, SimError, State,
    SteadyState, SweepObserver,
};
use crate::sim::tvms::Tvms;
use crate::units::rpm_to_rad_s;

/// CPU time the live simulation may use per slice.
const SLICE_BUDGET: Duration = Duration::from_millis(8);
/// Wall time between slices (about one display frame).
const SLICE_PERIOD: Duration = Duration::from_millis(16);
/// Most samples in one batch (decimated beyond).
const MAX_BATCH: usize = 512;
/// A run must live this long before its steady state is computed (quick key presses restart
/// runs; a drag restarts on release only): none for the periodic solver (tens of milliseconds
/// of work, and the wait is the user's), longer for Newmark (seconds).
const STATS_DEBOUNCE_PERIODIC: Duration = Duration::ZERO;
const STATS_DEBOUNCE_NEWMARK: Duration = Duration::from_millis(150);

struct Controls {
    running: bool,
    time_scale: f64,
}

enum Flow {
    Continue,
    Restart,
    Exit,
}

/// A built run: the design and its TVMS (shared with the cache), and what the UI is told.
struct Built {
    design: BuiltDesign,
    info: RunInfo,
}

impl Built {
    fn design(&self) -> &PreparedDesign {
        &self.design.0
    }

    fn tvms(&self) -> &Tvms {
        &self.design.1
    }
}

pub(crate) fn main(
    rx: Receiver<Command>,
    tx: Sender<Event>,
    shared: Arc<Shared>,
    waker: Box<dyn Fn() + Send + Sync>,
) {
    let result = std::panic::catch_unwind(AssertUnwindSafe(|| {
        run_loop(&rx, &tx, &shared, &*waker);
    }));
    if let Err(p) = result {
        let message = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let _ = tx.try_send(Event::Panicked { message });
        waker();
    }
}

fn send(tx: &Sender<Event>, shared: &Shared, e: Event) {
    match tx.try_send(e) {
        Ok(()) | Err(TrySendError::Disconnected(_)) => {}
        Err(TrySendError::Full(e)) => {
            if matches!(e, Event::Samples { .. }) {
                shared.dropped_batches.fetch_add(1, Ordering::Relaxed);
            } else {
                // Control events matter: wait a little for the UI to drain.
                let _ = tx.send_timeout(e, Duration::from_millis(100));
            }
        }
    }
}

/// Reports a failed run and wakes the UI; the thread lives on.
fn fail(
    tx: &Sender<Event>,
    shared: &Shared,
    waker: &(dyn Fn() + Send + Sync),
    run_id: RunId,
    error: RunError,
) {
    send(tx, shared, Event::Failed { run_id, error });
    waker();
}

fn handle(
    cmd: Command,
    c: &mut Controls,
    tx: &Sender<Event>,
    shared: &Arc<Shared>,
    waker: &(dyn Fn() + Send + Sync),
) -> Flow {
    match cmd {
        // A wake-up whose configuration was already taken (the one running) restarts nothing.
        Command::Reconfigure => {
            let pending = shared.config.lock().map(|s| s.is_some()).unwrap_or(false);
            if pending {
                return Flow::Restart;
            }
        }
        Command::SetRunning(r) => c.running = r,
        Command::SetTimeScale(s) => {
            if s.is_finite() && s > 0.0 {
                c.time_scale = s.clamp(1e-7, 10.0);
            }
        }
        Command::StartSweep(req) => {
            start_sweep(req.id, req, tx.clone(), shared.clone());
            waker();
        }
        Command::CancelSweep => {
            if let Ok(flag) = shared.sweep_cancel[SweepLane::Speed.index()].lock() {
                flag.store(true, Ordering::Relaxed);
            }
        }
        Command::Shutdown => return Flow::Exit,
    }
    Flow::Continue
}

fn take_config(shared: &Shared) -> Option<RunConfig> {
    shared.config.lock().ok().and_then(|mut s| s.take())
}

/// Builds the model, modes and static state of a configuration.
fn run_loop(
    rx: &Receiver<Command>,
    tx: &Sender<Event>,
    shared: &Arc<Shared>,
    waker: &(dyn Fn() + Send + Sync),
) {
    let mut c = Controls {
        running: true,
        time_scale: 1e-3,
    };
    let mut run_id: RunId = 0;
    loop {
        // Wait for a configuration.
        let config = loop {
            if let Some(cfg) = take_config(shared) {
                break cfg;
            }
            match rx.recv() {
                Ok(cmd) => {
                    if let Flow::Exit = handle(cmd, &mut c, tx, shared, waker) {
                        return;
                    }
                }
                Err(_) => return,
            }
        };
        run_id += 1;
        shared.current_run.store(run_id, Ordering::Relaxed);
        let built = match shared.designs.get(&config) {
            Ok(design) => {
                let m = &design.0.model;
                let omega = rpm_to_rad_s(config.speed_rpm);
                let info = RunInfo {
                    name: config.name.clone(),
                    pair: Arc::new(config.pair.clone()),
                    speed_rpm: config.speed_rpm,
                    mesh_period: m.mesh_period(omega),
                    static_force: m.static_mesh_force(),
                    mean_stiffness: m.mesh.mean_stiffness,
                    frequencies_hz: design
                        .0
                        .modes
                        .elastic
                        .iter()
                        .take(60)
                        .map(|m| m.frequency_hz)
                        .collect(),
                    channels: m.channels.clone(),
                    layout: super::ModelLayout::of(m),
                };
                Built { design, info }
            }
            Err(error) => {
                fail(tx, shared, waker, run_id, error);
                continue;
            }
        };
        send(
            tx,
            shared,
            Event::Started {
                run_id,
                info: built.info.clone(),
            },
        );
        waker();
        match live(
            run_id,
            &config,
            Arc::new(built),
            rx,
            tx,
            shared,
            waker,
            &mut c,
        ) {
            Flow::Exit => return,
            Flow::Restart | Flow::Continue => {}
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn live(
    run_id: RunId,
    config: &RunConfig,
    built: Arc<Built>,
    rx: &Receiver<Command>,
    tx: &Sender<Event>,
    shared: &Arc<Shared>,
    waker: &(dyn Fn() + Send + Sync),
    c: &mut Controls,
) -> Flow {
    let d = built.design();
    let omega = rpm_to_rad_s(config.speed_rpm);
    let grid = config.settings.grid(
        &d.modes,
        &d.model.mesh.stiffness,
        d.model.teeth[0],
        config.speed_rpm,
    );
    let dt = grid.max_dt();
    let mut nm = match Newmark::new(d.model.system(), grid, config.settings.newmark) {
        Ok(nm) => nm,
        Err(e) => {
            fail(tx, shared, waker, run_id, e.into());
            return Flow::Continue;
        }
    };
    let mut state = match nm.initial_state(d.static_state.u.clone()) {
        Ok(s) => s,
        Err(e) => {
            fail(tx, shared, waker, run_id, e.into());
            return Flow::Continue;
        }
    };
    let mut last_force = nm.mesh_output(&state).force;
    let started = Instant::now();
    let mut stats_started = false;
    let mut last = Instant::now();
    let mut sim_debt = 0.0;
    loop {
        for cmd in rx.try_iter() {
            match handle(cmd, c, tx, shared, waker) {
                Flow::Continue => {}
                other => return other,
            }
        }
        let debounce = if built.design().uses_periodic(&config.settings) {
            STATS_DEBOUNCE_PERIODIC
        } else {
            STATS_DEBOUNCE_NEWMARK
        };
        if !stats_started && started.elapsed() >= debounce {
            stats_started = true;
            start_stats(
                run_id,
                config.clone(),
                built.clone(),
                tx.clone(),
                shared.clone(),
            );
        }
        if !c.running {
            if let Some(flow) = wait_command(rx, Duration::from_millis(50), c, tx, shared, waker) {
                return flow;
            }
            last = Instant::now();
            continue;
        }
        let slice_start = Instant::now();
        sim_debt += (slice_start - last).as_secs_f64() * c.time_scale;
        last = slice_start;
        let wanted = (sim_debt / dt).floor().max(0.0) as usize;
        let mut batch = SampleBatch::new(d.model.channels.len());
        let stride = wanted.div_ceil(MAX_BATCH).max(1);
        let mut done = 0;
        let t_start = state.t;
        // Steps differ a little in size (the grid has a node at every stiffness jump): step by
        // simulated time, not by count.
        while state.t - t_start + 0.5 * nm.next_dt(&state) < sim_debt {
            match nm.step(&mut state) {
                Ok(out) => {
                    last_force = out.force;
                    if done % stride == 0 {
                        batch.t.push(state.t);
                        batch.force.push(out.force);
                        batch.stiffness.push(out.stiffness);
                        for (q, c) in batch.channels.iter_mut().zip(&d.model.channels) {
                            q.push(state.a[c.dof]);
                        }
                    }
                }
                Err(e) => {
                    fail(tx, shared, waker, run_id, e.into());
                    // Keep the thread alive: wait for the next configuration.
                    return wait_for_restart(rx, tx, shared, waker, c);
                }
            }
            done += 1;
            if done % 64 == 0 && slice_start.elapsed() > SLICE_BUDGET {
                break;
            }
        }
        // What the budget did not allow is dropped, not owed: the view slows down instead of
        // falling ever further behind.
        sim_debt = 0.0_f64.max(sim_debt - (state.t - t_start)).min(dt);
        if !batch.t.is_empty() {
            send(tx, shared, Event::Samples { run_id, batch });
        }
        if let Ok(mut f) = shared.frame.lock() {
            *f = Some(frame(
                run_id,
                &built,
                omega,
                &state,
                last_force,
                nm.contact(),
            ));
        }
        waker();
        let used = slice_start.elapsed();
        if used < SLICE_PERIOD {
            if let Some(flow) = wait_command(rx, SLICE_PERIOD - used, c, tx, shared, waker) {
                return flow;
            }
        }
    }
}

/// Waits up to `timeout` for a command and handles it: `Some` when the run must end (restart or
/// exit; a closed channel is an exit).
fn wait_command(
    rx: &Receiver<Command>,
    timeout: Duration,
    c: &mut Controls,
    tx: &Sender<Event>,
    shared: &Arc<Shared>,
    waker: &(dyn Fn() + Send + Sync),
) -> Option<Flow> {
    match rx.recv_timeout(timeout) {
        Ok(cmd) => match handle(cmd, c, tx, shared, waker) {
            Flow::Continue => None,
            other => Some(other),
        },
        Err(RecvTimeoutError::Timeout) => None,
        Err(RecvTimeoutError::Disconnected) => Some(Flow::Exit),
    }
}

fn wait_for_restart(
    rx: &Receiver<Command>,
    tx: &Sender<Event>,
    shared: &Arc<Shared>,
    waker: &(dyn Fn() + Send + Sync),
    c: &mut Controls,
) -> Flow {
    loop {
        match rx.recv() {
            Ok(cmd) => match handle(cmd, c, tx, shared, waker) {
                Flow::Continue => {}
                other => return other,
            },
            Err(_) => return Flow::Exit,
        }
    }
}

/// The scene frame of a state whose last step gave the mesh force `mesh_force` (the contact law
/// applied: zero while the teeth are apart).
fn frame(
    run_id: RunId,
    built: &Built,
    omega: f64,
    state: &State,
    mesh_force: f64,
    contact: crate::sim::gearbox::nonlinear::Contact,
) -> Frame {
    let m = &built.design().model;
    let mut shaft_xy: [Vec<[f64; 2]>; 2] = [vec![], vec![]];
    for (s, xy) in shaft_xy.iter_mut().enumerate() {
        for index in 0..m.dofs.nodes(ShaftId(s)) {
            let node = NodeId {
                shaft: ShaftId(s),
                index,
            };
            xy.push([
                state.u[m.dofs.shaft(node, Dof::X)],
                state.u[m.dofs.shaft(node, Dof::Y)],
            ]);
        }
    }
    let theta = omega * state.t;
    let t = built.tvms();
    let sigma = t.cycle_position(theta);
    let ks = t.pairs_stiffness_at(theta);
    let total: f64 = ks.iter().sum();
    let contacts = ks
        .iter()
        .enumerate()
        .map(|(j, k)| (t.path_start + sigma + j as f64 * t.base_pitch, k / total))
        .collect();
    Frame {
        run_id,
        t: state.t,
        pinion_angle: theta,
        shaft_xy,
        node_z: m.dofs.node_positions.clone(),
        gear_twist: [
            state.u[m.dofs.shaft(m.gear_nodes[0], Dof::Rz)],
            state.u[m.dofs.shaft(m.gear_nodes[1], Dof::Rz)],
        ],
        mesh_force,
        contacts,
        contact,
    }
}

/// The steady state of `d` at `speed_rpm` by the method of `settings` (the periodic solver of
/// the reduced model by default), with its time history when `record`.
fn steady_of(
    d: &PreparedDesign,
    speed_rpm: f64,
    settings: &crate::sim::gearbox::RunSettings,
    record: bool,
) -> Result<
    (
        crate::sim::gearbox::SteadyState,
        Option<crate::sim::gearbox::History>,
    ),
    SimError,
> {
    let red = if d.uses_periodic(settings) {
        Some(d.reduced(settings, speed_rpm)?)
    } else {
        None
    };
    d.steady_state(red.as_deref(), speed_rpm, settings, record)
}

/// Computes the steady state of a run at full speed on a worker thread; the result is sent
/// only if the run is still current.
fn start_stats(
    run_id: RunId,
    config: RunConfig,
    built: Arc<Built>,
    tx: Sender<Event>,
    shared: Arc<Shared>,
) {
    let tx_err = tx.clone();
    let spawned = std::thread::Builder::new()
        .name("hcr-stats".into())
        .spawn(move || {
            let d = built.design();
            let r = steady_of(d, config.speed_rpm, &config.settings, true);
            if shared.current_run.load(Ordering::Relaxed) != run_id {
                return;
            }
            let e = match r {
                Ok((steady, history)) => Event::Stats {
                    run_id,
                    steady,
                    history: history.map(Box::new),
                },
                Err(e) => Event::Failed {
                    run_id,
                    error: e.into(),
                },
            };
            send(&tx, &shared, e);
        });
    if let Err(e) = spawned {
        let _ = tx_err.try_send(Event::Failed {
            run_id,
            error: RunError::Thread {
                what: "steady-state",
                message: e.to_string(),
            },
        });
    }
}

/// Lowers the calling thread's scheduling priority (nice 10 on Linux, a per-thread value there):
/// a background sweep then yields the cores to the window's drawing, which on a software
/// rasteriser needs both. Elsewhere a no-op.
pub fn lower_priority_of_this_thread() {
    #[cfg(target_os = "linux")]
    // SAFETY: gettid and setpriority take plain integers and touch no memory of ours; a failure
    // (e.g. a sandbox that forbids it) leaves the priority as it was, which is harmless.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        let _ = libc::setpriority(libc::PRIO_PROCESS, tid, 10);
    }
}

/// The threads of the user's speed sweeps: as many as cores, at a lower priority
/// ([`lower_priority_of_this_thread`]). `None` if the pool cannot be built (the sweep then
/// runs in rayon's global pool).
pub(super) fn background_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: std::sync::OnceLock<Option<rayon::ThreadPool>> = std::sync::OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .thread_name(|i| format!("hcr-sweep-{i}"))
            .start_handler(|_| lower_priority_of_this_thread())
            .build()
            .ok()
    })
    .as_ref()
}

/// Runs a sweep on a worker thread (rayon inside), one event per point. The user's speed
/// sweep runs at a lower priority than drawing; the steady-state table (two points, wanted at
/// once after a slider release) at the normal one.
fn start_sweep(sweep_id: u64, req: SweepRequest, tx: Sender<Event>, shared: Arc<Shared>) {
    let cancel = Arc::new(std::sync::atomic::AtomicBool::new(false));
    if let Ok(mut flag) = shared.sweep_cancel[req.lane.index()].lock() {
        flag.store(true, Ordering::Relaxed);
        *flag = cancel.clone();
    }
    let tx_err = tx.clone();
    let spawned = std::thread::Builder::new()
        .name(match req.lane {
            SweepLane::Speed => "hcr-sweep".into(),
            SweepLane::Table => "hcr-table".into(),
            SweepLane::Edited => "hcr-sweep-edited".into(),
        })
        .spawn(move || {
            let pool = match req.lane {
                SweepLane::Speed | SweepLane::Edited => {
                    lower_priority_of_this_thread();
                    background_pool()
                }
                SweepLane::Table => None,
            };
            match pool {
                Some(p) => p.install(|| run_sweep(sweep_id, &req, &tx, &shared, &cancel)),
                None => run_sweep(sweep_id, &req, &tx, &shared, &cancel),
            }
        });
    if let Err(e) = spawned {
        let _ = tx_err.try_send(Event::SweepFailed {
            sweep_id,
            error: RunError::Thread {
                what: "sweep",
                message: e.to_string(),
            },
        });
    }
}

/// Streams a sweep's points to the UI as they land, and stops it when the lane's flag is set.
struct Streamer<'a> {
    sweep_id: u64,
    tx: &'a Sender<Event>,
    shared: &'a Shared,
    cancel: &'a std::sync::atomic::AtomicBool,
    /// The request's index of each design of the sweep.
    index: Vec<usize>,
    speeds: &'a [f64],
    done: &'a std::sync::atomic::AtomicUsize,
    total: usize,
}

impl Streamer<'_> {
    fn send_point(
        &self,
        design: usize,
        speed_index: usize,
        result: &Result<SteadyState, SimError>,
        total: usize,
        down: bool,
        jumped: bool,
    ) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        send(
            self.tx,
            self.shared,
            Event::SweepPoint {
                sweep_id: self.sweep_id,
                point: SweepPoint {
                    design: self.index[design],
                    speed_rpm: self.speeds[speed_index],
                    result: result.clone().map_err(RunError::from),
                    down,
                    jumped,
                },
                done,
                total: self.total.max(total),
            },
        );
    }
}

impl SweepObserver for Streamer<'_> {
    fn point(
        &self,
        design: usize,
        speed_index: usize,
        result: &Result<SteadyState, SimError>,
        _done: usize,
        total: usize,
    ) {
        self.send_point(design, speed_index, result, total, false, false);
    }

    fn branch_point(
        &self,
        design: usize,
        speed_index: usize,
        branch: crate::sim::gearbox::continuation::Branch,
        point: &crate::sim::gearbox::continuation::BranchPoint,
        _done: usize,
        total: usize,
    ) {
        let down = branch == crate::sim::gearbox::continuation::Branch::Down;
        self.send_point(design, speed_index, &point.state, total, down, point.jumped);
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// The body of [`start_sweep`], in whichever rayon pool it is installed: the request's designs
/// built, then [`sweep`] of the core, once per group of designs that share their settings.
fn run_sweep(
    sweep_id: u64,
    req: &SweepRequest,
    tx: &Sender<Event>,
    shared: &Arc<Shared>,
    cancel: &std::sync::atomic::AtomicBool,
) {
    let built: Vec<Result<BuiltDesign, RunError>> = req
        .designs
        .par_iter()
        .map(|c| shared.designs.get(c))
        .collect();
    let total = req.designs.len() * req.speeds.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let mut groups: Vec<(RunSettings, Vec<usize>)> = Vec::new();
    for (i, (c, b)) in req.designs.iter().zip(&built).enumerate() {
        if let Err(e) = b {
            // Every point of a design that cannot be built fails with its reason.
            for &speed in &req.speeds {
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                send(
                    tx,
                    shared,
                    Event::SweepPoint {
                        sweep_id,
                        point: SweepPoint {
                            design: i,
                            speed_rpm: speed,
                            result: Err(e.clone()),
                            down: false,
                            jumped: false,
                        },
                        done: n,
                        total,
                    },
                );
            }
            continue;
        }
        match groups.iter_mut().find(|(s, _)| *s == c.settings) {
            Some((_, members)) => members.push(i),
            None => groups.push((c.settings, vec![i])),
        }
    }
    for (settings, members) in groups {
        let designs: Vec<PreparedDesign> = members
            .iter()
            .filter_map(|&i| built[i].as_ref().ok().map(|b| b.0.clone()))
            .collect();
        let streamer = Streamer {
            sweep_id,
            tx,
            shared,
            cancel,
            index: members,
            speeds: &req.speeds,
            done: &done,
            total,
        };
        let _ = sweep(&designs, &req.speeds, &settings, &streamer);
    }
    let cancelled = cancel.load(Ordering::Relaxed);
    send(
        tx,
        shared,
        Event::SweepFinished {
            sweep_id,
            cancelled,
        },
    );
}
