//! The background simulation thread and its channels.
//!
//! The UI talks to the simulation only through a [`RunnerHandle`]:
//!
//! - commands go on a bounded channel; a parameter change is a *latest-value slot* plus a wake-up,
//!   so a slider drag that configures a thousand times runs only the last configuration;
//! - events come back on a bounded channel, each with the `run_id` of the run it belongs to, so
//!   the UI drops stale ones after a restart; sample batches that do not fit are dropped and
//!   counted, never queued without bound;
//! - scene frames go to a latest-value slot (newest wins).
//!
//! The thread paces the live simulation to wall time × time scale, within a CPU budget per
//! slice, and answers commands between slices. Steady-state statistics (RMS, P-P) of a run and
//! speed sweeps are computed at full speed on worker threads and reported as events. The runner
//! knows nothing of egui, winit or wgpu: a waker closure tells the UI that something arrived.
//! The explorer's design map runs as its own background job ([`map`]).

mod cache;
pub mod map;
mod thread;

pub use thread::lower_priority_of_this_thread;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{bounded, Receiver, Sender, TrySendError};

use crate::sim::gearbox::{GearboxSpec, RunSettings, SteadyState};
use crate::sim::geometry::GearPair;
use crate::sim::relief::Relief;
use crate::sim::stiffness::StiffnessOptions;

/// Identifies one run: every configuration change starts a new one.
pub type RunId = u64;

/// Why a run, or a point of a sweep, failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The speed is outside its range.
    #[error(transparent)]
    Speed(#[from] crate::study::RangeError),
    /// The mesh stiffness of the pair.
    #[error(transparent)]
    Tvms(#[from] crate::sim::tvms::TvmsError),
    /// The gearbox model.
    #[error(transparent)]
    Model(#[from] crate::sim::gearbox::ModelError),
    /// The dynamics.
    #[error(transparent)]
    Sim(#[from] crate::sim::gearbox::SimError),
    /// A worker thread could not start.
    #[error("cannot start the {what} thread: {message}")]
    Thread {
        /// Which thread.
        what: &'static str,
        /// The system's account.
        message: String,
    },
}

/// One design in one gearbox at one speed: what the sim thread runs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Design name (shown in the UI).
    pub name: String,
    /// The validated gear pair.
    pub pair: GearPair,
    /// The gearbox.
    pub gearbox: GearboxSpec,
    /// Mesh stiffness options.
    pub stiffness: StiffnessOptions,
    /// Samples per mesh cycle of the TVMS.
    pub samples_per_cycle: usize,
    /// Time integration settings.
    pub settings: RunSettings,
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// Tip relief in the dynamics (the nonlinear mesh's per-pair law; the linear mesh runs the
    /// unmodified involutes).
    pub relief: Relief,
}

impl RunConfig {
    /// Whether `other` is the same design in the same gearbox (its speed and run settings
    /// aside): the prepared design, which depends on neither, can be shared.
    pub fn same_design(&self, other: &RunConfig) -> bool {
        self.name == other.name
            && self.pair == other.pair
            && self.gearbox == other.gearbox
            && self.stiffness == other.stiffness
            && self.samples_per_cycle == other.samples_per_cycle
            && self.relief == other.relief
    }
}

/// A speed sweep request.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    /// The caller's number for it: its events carry it (numbered by the caller, a request
    /// lost on a full queue shifts no other sweep's number).
    pub id: u64,
    /// Designs to sweep.
    pub designs: Vec<RunConfig>,
    /// Speeds, rpm.
    pub speeds: Vec<f64>,
    /// Which lane it runs in: a new request cancels only the previous one of its lane.
    pub lane: SweepLane,
}

/// Sweep lanes: the steady-state table and the user's speed sweep do not cancel each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepLane {
    /// The Standard/HCR table at the current speed (replaced at every restart).
    Table,
    /// The speed sweep the user started (cancelled by `CancelSweep` or a new speed sweep).
    Speed,
    /// The speed sweep of the design in the editor, started when an edit is released
    /// (cancelled by the next one).
    Edited,
}

impl SweepLane {
    pub(crate) fn index(self) -> usize {
        match self {
            SweepLane::Table => 0,
            SweepLane::Speed => 1,
            SweepLane::Edited => 2,
        }
    }
}

/// Commands to the sim thread.
#[derive(Debug)]
pub enum Command {
    /// A new configuration is in the slot: restart.
    Reconfigure,
    /// Run or pause the live simulation.
    SetRunning(bool),
    /// Simulated seconds per wall second (slow motion below 1).
    SetTimeScale(f64),
    /// Start a speed sweep (replaces a running one).
    StartSweep(SweepRequest),
    /// Cancel the running sweep.
    CancelSweep,
    /// Stop the thread.
    Shutdown,
}

/// What a run is, once built.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Design name.
    pub name: String,
    /// The running pair (the 3D view draws this one, whatever the editor holds meanwhile).
    pub pair: Arc<GearPair>,
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// Mesh period, s.
    pub mesh_period: f64,
    /// Static mesh force, N.
    pub static_force: f64,
    /// Mean mesh stiffness, N/m.
    pub mean_stiffness: f64,
    /// Lowest elastic natural frequencies (Hz), ascending.
    pub frequencies_hz: Vec<f64>,
    /// The output channels of the model, in the order of every sample and steady state.
    pub channels: Vec<crate::sim::gearbox::Channel>,
    /// Where the parts sit, for the 3D view.
    pub layout: ModelLayout,
}

/// Where the gearbox's parts sit, for drawing it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelLayout {
    /// The gear's node on each shaft (an index into [`Frame::node_z`]).
    pub gear_node: [usize; 2],
    /// Bearing positions along each shaft, m.
    pub bearings: [Vec<f64>; 2],
    /// Whether the bearings sit on pedestals (false: a rigid housing).
    pub pedestals: bool,
}

impl ModelLayout {
    /// The layout of `model`.
    pub fn of(model: &crate::sim::gearbox::GearboxModel) -> Self {
        Self {
            gear_node: model.gear_nodes.map(|n| n.index),
            bearings: [0, 1].map(|s| {
                model.spec.shafts[s]
                    .bearings
                    .iter()
                    .map(|b| b.position)
                    .collect()
            }),
            pedestals: matches!(
                model.spec.housing,
                crate::sim::gearbox::Housing::Pedestals { .. }
            ),
        }
    }
}

/// A batch of live samples.
#[derive(Debug, Clone, Default)]
pub struct SampleBatch {
    /// Time, s.
    pub t: Vec<f64>,
    /// Mesh force, N.
    pub force: Vec<f64>,
    /// Mesh stiffness, N/m.
    pub stiffness: Vec<f64>,
    /// The output channels (the model's `channels`, in order; [`RunInfo::channels`] names
    /// them), m/s².
    pub channels: Vec<Vec<f64>>,
}

impl SampleBatch {
    /// An empty batch of `channels` output channels.
    pub fn new(channels: usize) -> Self {
        Self {
            channels: vec![Vec::new(); channels],
            ..Self::default()
        }
    }
}

/// One point of a sweep.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// Index of the design in the request.
    pub design: usize,
    /// Speed, rpm.
    pub speed_rpm: f64,
    /// The result or the error.
    pub result: Result<SteadyState, RunError>,
    /// With the nonlinear mesh: a point of the down branch (the run-down); the up branch and
    /// the linear mesh's points are not.
    pub down: bool,
    /// With the nonlinear mesh: the branch jumped here (from the speed before it in the
    /// branch's direction, to a different stable orbit).
    pub jumped: bool,
}

/// Events from the sim thread.
#[derive(Debug, Clone)]
pub enum Event {
    /// A run was built and started.
    Started {
        /// Run.
        run_id: RunId,
        /// What it is.
        info: RunInfo,
    },
    /// Live samples.
    Samples {
        /// Run.
        run_id: RunId,
        /// The samples.
        batch: SampleBatch,
    },
    /// The steady state of the run, computed at full speed.
    Stats {
        /// Run.
        run_id: RunId,
        /// The measured steady state.
        steady: SteadyState,
        /// Its time history over the measured window (one mesh period for the periodic solver).
        history: Option<Box<crate::sim::gearbox::History>>,
    },
    /// A sweep point.
    SweepPoint {
        /// Sweep number (increments per request).
        sweep_id: u64,
        /// The point.
        point: SweepPoint,
        /// Points done so far.
        done: usize,
        /// Points in all.
        total: usize,
    },
    /// The sweep finished or was cancelled.
    SweepFinished {
        /// Sweep number.
        sweep_id: u64,
        /// Whether it was cancelled.
        cancelled: bool,
    },
    /// The run failed (bad configuration, non-finite state); the previous good state stays in
    /// the UI.
    Failed {
        /// Run.
        run_id: RunId,
        /// What went wrong.
        error: RunError,
    },
    /// A sweep could not start.
    SweepFailed {
        /// Sweep number.
        sweep_id: u64,
        /// Why.
        error: RunError,
    },
    /// The sim thread panicked; restart it from the UI.
    Panicked {
        /// The panic message.
        message: String,
    },
}

/// Plain data for the 3D view, built by the sim thread (newest wins).
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// Run.
    pub run_id: RunId,
    /// Simulated time, s.
    pub t: f64,
    /// Rigid rotation of the pinion (Ω t), rad; the gear turns by −θ z₁/z₂.
    pub pinion_angle: f64,
    /// Lateral displacements (x, y) of the shaft nodes, m: `[shaft][node]`.
    pub shaft_xy: [Vec<[f64; 2]>; 2],
    /// Node positions along each shaft, m.
    pub node_z: [Vec<f64>; 2],
    /// Elastic torsion θz of the gear nodes, rad.
    pub gear_twist: [f64; 2],
    /// Mesh force, N.
    pub mesh_force: f64,
    /// The pairs in mesh: position along the line of action from T₁ (m) and the share of the
    /// mesh force each carries.
    pub contacts: Vec<(f64, f64)>,
    /// Which flanks touch (drive always for the linear mesh; free flight: none).
    pub contact: crate::sim::gearbox::nonlinear::Contact,
}

/// Sizes of the channels.
pub const COMMAND_CAPACITY: usize = 64;
/// Events kept before sample batches are dropped.
pub const EVENT_CAPACITY: usize = 256;

/// Shared between the handle and the thread.
#[derive(Debug, Default)]
pub(crate) struct Shared {
    pub(crate) config: Mutex<Option<RunConfig>>,
    pub(crate) frame: Mutex<Option<Frame>>,
    pub(crate) dropped_batches: AtomicU64,
    pub(crate) current_run: AtomicU64,
    /// Cancel flag of the running sweep of each lane (a new sweep cancels the previous one of
    /// its lane).
    pub(crate) sweep_cancel: [Mutex<Arc<AtomicBool>>; 3],
    /// Prepared designs of recent configurations.
    pub(crate) designs: cache::DesignCache,
}

/// The UI's side of the runner.
pub struct RunnerHandle {
    commands: Sender<Command>,
    events: Receiver<Event>,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for RunnerHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunnerHandle").finish_non_exhaustive()
    }
}

impl RunnerHandle {
    /// Starts the named sim thread; `waker` is called when events or a frame arrive.
    pub fn spawn(waker: Box<dyn Fn() + Send + Sync>) -> std::io::Result<Self> {
        let (ctx, crx) = bounded(COMMAND_CAPACITY);
        let (etx, erx) = bounded(EVENT_CAPACITY);
        let shared = Arc::new(Shared::default());
        let s2 = shared.clone();
        let thread = std::thread::Builder::new()
            .name("hcr-sim".into())
            .spawn(move || thread::main(crx, etx, s2, waker))?;
        Ok(Self {
            commands: ctx,
            events: erx,
            shared,
            thread: Some(thread),
        })
    }

    /// Puts `config` in the slot and wakes the thread: the run restarts with it. Calls during a
    /// drag coalesce: only the newest configuration is ever built.
    pub fn configure(&self, config: RunConfig) {
        if let Ok(mut slot) = self.shared.config.lock() {
            *slot = Some(config);
        }
        self.send(Command::Reconfigure);
    }

    /// Sends a command without blocking; a full queue drops wake-ups only (they are redundant).
    pub fn send(&self, command: Command) {
        match self.commands.try_send(command) {
            Ok(()) | Err(TrySendError::Disconnected(_)) => {}
            Err(TrySendError::Full(c)) => {
                if !matches!(c, Command::Reconfigure) {
                    // Block briefly for a real command; the thread drains every slice.
                    let _ = self.commands.send_timeout(c, Duration::from_millis(50));
                }
            }
        }
    }

    /// Events received so far (non-blocking).
    pub fn drain_events(&self) -> Vec<Event> {
        self.events.try_iter().collect()
    }

    /// Waits up to `timeout` for the next event.
    pub fn next_event(&self, timeout: Duration) -> Option<Event> {
        self.events.recv_timeout(timeout).ok()
    }

    /// The newest scene frame, if a new one arrived since the last call.
    pub fn take_frame(&self) -> Option<Frame> {
        self.shared.frame.lock().ok().and_then(|mut f| f.take())
    }

    /// The run the thread is on now.
    pub fn current_run(&self) -> RunId {
        self.shared.current_run.load(Ordering::Relaxed)
    }

    /// Sample batches dropped because the UI did not keep up.
    pub fn dropped_batches(&self) -> u64 {
        self.shared.dropped_batches.load(Ordering::Relaxed)
    }

    /// Whether the thread is still alive.
    pub fn is_alive(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stops the thread and waits for it.
    pub fn shutdown(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        for lane in &self.shared.sweep_cancel {
            if let Ok(flag) = lane.lock() {
                flag.store(true, Ordering::Relaxed);
            }
        }
        let _ = self
            .commands
            .send_timeout(Command::Shutdown, Duration::from_millis(200));
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for RunnerHandle {
    fn drop(&mut self) {
        self.stop();
    }
}
