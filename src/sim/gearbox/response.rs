//! The static state and the steady-state response at one speed, measured as
//! `docs/gearbox.md` pins it.
//!
//! - Static state: K̄ u = f at the mean mesh stiffness. K̄ is singular along the rigid-body modes
//!   φ_r (the drivetrain's free rotation); the load is balanced (φ_rᵀ f = 0), so we solve
//!   (K̄ + λ Σ M φ_r φ_rᵀ M) u = f, whose solution is the particular one with φ_rᵀ M u = 0. Its
//!   mesh force k̄ vᵀ u must be T_in / r_b1.
//! - Dynamic run: Newmark from the static state at rest, Δt = T_mesh / N with N ≥ 64 and large
//!   enough to give 32 steps per period of the highest mode the mesh excites (a stiffness jump
//!   rings every mesh-coupled mode), in blocks of B mesh periods (B ≥ 20 and at least two periods
//!   of the lowest elastic mode). DMF is F_m minus its mean over a block; RMS and peak-to-peak
//!   over the block (every step is a sample, so the peaks right after each jump count).
//! - Steady state: a decaying transient changes little from block to block when its mode is
//!   lightly damped (the drivetrain's torsion mode, ζ ≈ 0.002), so blocks only count once the
//!   slowest mesh-coupled mode has decayed by the tolerance, t ≥ ln(1/tol) / min(ζω); then the
//!   run is settled when the RMS and the peak-to-peak of DMF change by less than the tolerance
//!   (0.1 %) over two successive pairs of blocks. The last block is the recorded window; the
//!   output channels (the measurement points' accelerations) are measured over it. A run that
//!   does not settle within the limit is "not converged"; one whose response keeps growing is
//!   "unstable" (parametric resonance: no steady state exists).

use nalgebra::DVector;

use super::grid::PeriodGrid;
use super::model::Channel;
use super::model::GearboxModel;
use super::modes::Modes;
use super::newmark::{Newmark, NewmarkParams, SimError, State};
use super::nonlinear::Contact;
use super::spec::ContactLaw;
use crate::sim::tvms::MeshStiffnessLookup;

/// The static solution under the load torque at mean mesh stiffness.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticState {
    /// Displacements.
    pub u: Vec<f64>,
    /// Static transmission error δ_s (mesh deflection), m.
    pub deflection: f64,
    /// Static mesh force k̄ δ_s, N.
    pub mesh_force: f64,
}

/// Solves the static state; `modes` supplies the rigid-body modes.
pub fn static_state(model: &GearboxModel, modes: &Modes) -> Result<StaticState, SimError> {
    let m = model.dense_mass();
    let mut k = model.dense_stiffness(model.mesh.mean_stiffness);
    let scale = modes.elastic.first().map_or(1.0, |e| {
        (2.0 * std::f64::consts::PI * e.frequency_hz).powi(2)
    });
    for r in &modes.rigid {
        let phi = DVector::from_column_slice(&r.shape);
        let mphi = &m * phi;
        k += scale * &mphi * mphi.transpose();
    }
    let f = DVector::from_column_slice(&model.force);
    let chol = k.cholesky().ok_or_else(|| SimError::NotPositiveDefinite {
        what: "the regularised static stiffness",
        detail: "a mode without stiffness that is not a rigid-body mode".into(),
    })?;
    let u: Vec<f64> = chol.solve(&f).iter().copied().collect();
    let deflection = model.mesh.deflection(&u);
    Ok(StaticState {
        mesh_force: model.mesh.mean_stiffness * deflection,
        deflection,
        u,
    })
}

/// How a run is integrated and when it stops.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunSettings {
    /// Smallest number of time steps per mesh period (Δt = T_mesh / N, N an integer).
    pub steps_per_period: usize,
    /// Time steps per period of the highest mode that the mesh excites (mesh strain share
    /// ≥ `mode_mesh_share`): N is raised so that Δt resolves it.
    pub steps_per_mode_period: usize,
    /// Mesh strain energy share that makes a mode count for the step and the settling time.
    pub mode_mesh_share: f64,
    /// Newmark γ, β.
    pub newmark: NewmarkParams,
    /// Smallest window, mesh periods.
    pub min_window_periods: usize,
    /// Relative change of DMF RMS and P-P between blocks that counts as settled; also the
    /// factor by which the slowest mesh-coupled mode must have decayed before blocks count.
    pub tolerance: f64,
    /// Give up after this simulated time beyond the settling time, s.
    pub extra_time: f64,
    /// How the steady state is found.
    #[serde(default)]
    pub method: SteadyMethod,
    /// The steady state is measured on a grid this many times finer than the one the Floquet
    /// multipliers come from (the periodic path finds the fine orbit with the coarse
    /// monodromy; the Newmark path integrates on the fine grid).
    #[serde(default = "default_refinement")]
    pub refinement: usize,
    /// Modal cut-off of the reduced model, first part: every mode up to this multiple of the
    /// highest mesh-coupled natural frequency (the modes a stiffness jump rings).
    #[serde(default = "default_cutoff_mode_factor")]
    pub cutoff_mode_factor: f64,
    /// Modal cut-off, second part: and every mode up to this multiple of the mesh frequency at
    /// the speed (the mesh harmonics that drive the modes).
    #[serde(default = "default_cutoff_mesh_factor")]
    pub cutoff_mesh_factor: f64,
    /// Name the least stable Floquet mode from its eigenvector (one complex LU factorisation
    /// per speed). A design map, which reports only the multipliers' moduli, turns it off; it
    /// is not a study-file setting.
    #[serde(skip, default = "default_name_floquet_modes")]
    pub name_floquet_modes: bool,
}

/// Modes are named unless a caller says otherwise.
fn default_name_floquet_modes() -> bool {
    true
}

/// 16: the default grid's O(Δt²) error (up to 6 % at resonances) divided by 256.
fn default_refinement() -> usize {
    16
}

/// 5 × the highest mesh-coupled mode (40 kHz for the reference gearbox): the truncation
/// error it leaves is measured in `examples/convergence.rs` and stated in the README.
fn default_cutoff_mode_factor() -> f64 {
    5.0
}

/// 4.5 × the mesh frequency: matters only above the speed where it exceeds the first part
/// (about 15,000 rpm for the reference gearbox).
fn default_cutoff_mesh_factor() -> f64 {
    4.5
}

/// How the steady state is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SteadyMethod {
    /// Periodic solution of the reduced model by shooting (monodromy matrix), with its Floquet
    /// multipliers: exact for the discretised system, stability included.
    #[default]
    Periodic,
    /// Newmark time integration of the full model until the DMF settles.
    Newmark,
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            steps_per_period: 64,
            steps_per_mode_period: 32,
            mode_mesh_share: 0.01,
            newmark: NewmarkParams::AVERAGE_ACCELERATION,
            min_window_periods: 20,
            tolerance: 1e-3,
            extra_time: 1.0,
            method: SteadyMethod::Periodic,
            refinement: default_refinement(),
            cutoff_mode_factor: default_cutoff_mode_factor(),
            cutoff_mesh_factor: default_cutoff_mesh_factor(),
            name_floquet_modes: true,
        }
    }
}

impl RunSettings {
    /// Time steps per mesh period at pinion speed `speed_rpm` for `modes` and `teeth_pinion`.
    pub fn steps_at(&self, modes: &Modes, teeth_pinion: u32, speed_rpm: f64) -> usize {
        let f_mesh = f64::from(teeth_pinion) * crate::units::rpm_to_hz(speed_rpm);
        let f_res = modes
            .highest_mesh_frequency(self.mode_mesh_share)
            .unwrap_or(0.0);
        let n = (self.steps_per_mode_period as f64 * f_res / f_mesh).ceil() as usize;
        self.steps_per_period.max(n)
    }

    /// The time grid of one mesh period at `speed_rpm`: [`RunSettings::steps_at`] steps split
    /// at the stiffness jumps of `lookup`.
    pub fn grid(
        &self,
        modes: &Modes,
        lookup: &MeshStiffnessLookup,
        teeth_pinion: u32,
        speed_rpm: f64,
    ) -> PeriodGrid {
        let omega = crate::units::rpm_to_rad_s(speed_rpm);
        PeriodGrid::new(lookup, omega, self.steps_at(modes, teeth_pinion, speed_rpm))
    }

    /// The modal cut-off of the reduced model at `speed_rpm`, Hz: every mode up to
    /// max(`cutoff_mode_factor` × the highest mesh-coupled mode, `cutoff_mesh_factor` × the
    /// mesh frequency). A function of the design and the speed only, so that every command
    /// gives the same answer at the same speed whatever range it was asked for.
    pub fn cutoff_hz(&self, modes: &Modes, teeth_pinion: u32, speed_rpm: f64) -> f64 {
        let f_mesh = f64::from(teeth_pinion) * crate::units::rpm_to_hz(speed_rpm);
        let f_top = modes
            .highest_mesh_frequency(self.mode_mesh_share)
            .unwrap_or(0.0);
        (self.cutoff_mode_factor * f_top).max(self.cutoff_mesh_factor * f_mesh)
    }

    /// The time the slowest mesh-coupled mode needs to decay by `tolerance`, s.
    pub fn settling_time(&self, modes: &Modes) -> f64 {
        modes
            .slowest_decay_rate(self.mode_mesh_share.min(1e-3))
            .map_or(0.0, |rate| (1.0 / self.tolerance).ln() / rate)
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// A steady state was reached and measured.
    Converged,
    /// The response did not settle within the time limit: the numbers are not a steady state.
    NotConverged,
    /// The response grows: the periodic system is parametrically unstable here, and no steady
    /// state exists.
    Unstable,
}

impl RunStatus {
    /// How reports say it.
    pub fn text(self) -> &'static str {
        match self {
            RunStatus::Converged => "converged",
            RunStatus::NotConverged => "NOT CONVERGED",
            RunStatus::Unstable => "UNSTABLE (parametric resonance: the response grows)",
        }
    }
}

/// RMS and peak-to-peak of a signal over the window.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Amplitude {
    /// Root mean square about the window mean.
    pub rms: f64,
    /// Max − min.
    pub pp: f64,
}

/// Time statistics of one signal over a window: the trapezoidal rule of x and x² over every
/// step (the steps may differ in size), and its extremes over every node. At a jump node the
/// step that ends there and the step that starts there each see their own side.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Acc {
    /// Values are accumulated about the first one (no cancellation in x² for a small DMF on a
    /// large static force).
    shift: f64,
    last: f64,
    time: f64,
    sum: f64,
    sum2: f64,
    min: f64,
    max: f64,
    started: bool,
}

impl Acc {
    pub(crate) fn new() -> Self {
        Self {
            shift: 0.0,
            last: 0.0,
            time: 0.0,
            sum: 0.0,
            sum2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            started: false,
        }
    }

    /// The value at a node where the next step starts (after a jump: the side after it).
    #[inline]
    pub(crate) fn start(&mut self, x: f64) {
        if !self.started {
            self.shift = x;
            self.started = true;
        }
        self.last = x - self.shift;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// A step of `dt` ending with value `x`.
    #[inline]
    pub(crate) fn step(&mut self, dt: f64, x: f64) {
        let y = x - self.shift;
        self.time += dt;
        self.sum += 0.5 * dt * (self.last + y);
        self.sum2 += 0.5 * dt * (self.last * self.last + y * y);
        self.last = y;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Time mean.
    pub(crate) fn mean(&self) -> f64 {
        if self.time > 0.0 {
            self.shift + self.sum / self.time
        } else {
            self.shift + self.last
        }
    }

    /// RMS about the time mean, and max − min.
    pub(crate) fn amplitude(&self) -> Amplitude {
        let (m, m2) = if self.time > 0.0 {
            (self.sum / self.time, self.sum2 / self.time)
        } else {
            (0.0, 0.0)
        };
        Amplitude {
            rms: (m2 - m * m).max(0.0).sqrt(),
            pp: if self.started {
                self.max - self.min
            } else {
                0.0
            },
        }
    }
}

/// One sample of the measured signals: mesh force, teeth apart or not, and the value of every
/// output channel (the accelerations of the measurement points, in the model's order).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sample<'a> {
    pub(crate) force: f64,
    pub(crate) separated: bool,
    pub(crate) channels: &'a [f64],
}

/// Running statistics of a measured window: mesh force, every output channel, and the nodes
/// at which the teeth had separated.
#[derive(Debug, Clone)]
pub(crate) struct Window {
    pub(crate) force: Acc,
    pub(crate) channels: Vec<Acc>,
    pub(crate) separated: usize,
    pub(crate) steps: usize,
    /// The nonlinear mesh on the Newmark path: time in free flight and on the back flanks
    /// (by the law each step ended in), s, and the back-side impacts and contact events seen.
    pub(crate) contact: ContactTally,
}

/// What the nonlinear mesh did over a Newmark window, step by step.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ContactTally {
    pub(crate) free_time: f64,
    pub(crate) back_time: f64,
    pub(crate) back_impacts: usize,
    pub(crate) events: usize,
}

impl Window {
    pub(crate) fn new(channels: usize) -> Self {
        Self {
            force: Acc::new(),
            channels: vec![Acc::new(); channels],
            separated: 0,
            steps: 0,
            contact: ContactTally::default(),
        }
    }

    /// The sample at a node where the next step starts (the window's start, or a jump).
    #[inline]
    pub(crate) fn start(&mut self, s: &Sample<'_>) {
        self.force.start(s.force);
        for (w, &a) in self.channels.iter_mut().zip(s.channels) {
            w.start(a);
        }
    }

    /// A step of `dt` ending with sample `s`.
    #[inline]
    pub(crate) fn step(&mut self, dt: f64, s: &Sample<'_>) {
        self.force.step(dt, s.force);
        self.separated += usize::from(s.separated);
        self.steps += 1;
        for (w, &a) in self.channels.iter_mut().zip(s.channels) {
            w.step(dt, a);
        }
    }

    /// The amplitudes of the channels.
    pub(crate) fn channel_amplitudes(&self) -> Vec<Amplitude> {
        self.channels.iter().map(Acc::amplitude).collect()
    }
}

/// The channels' values of a full-model state: its accelerations at their DOFs.
#[inline]
fn measured(channels: &[Channel], a: &[f64], out: &mut [f64]) {
    for (o, c) in out.iter_mut().zip(channels) {
        *o = a[c.dof];
    }
}

/// The speed a run may have, rpm.
pub(crate) fn check_speed(speed_rpm: f64) -> Result<(), SimError> {
    if !(speed_rpm.is_finite() && (1.0..=1e6).contains(&speed_rpm)) {
        return Err(SimError::OutOfRange {
            field: "speed_rpm",
            value: speed_rpm,
            min: 1.0,
            max: 1e6,
        });
    }
    Ok(())
}

/// The sampled signals of the recorded window, one row per node of the time grid; at a
/// stiffness jump two rows share a time: the value before the jump, then the value after it.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct History {
    /// Time, s.
    pub t: Vec<f64>,
    /// Mesh deflection δ, m.
    pub delta: Vec<f64>,
    /// Mesh stiffness, N/m.
    pub stiffness: Vec<f64>,
    /// Mesh force, N.
    pub force: Vec<f64>,
    /// The output channels (the model's `channels`, in order), m/s²: `channels[channel][row]`.
    pub channels: Vec<Vec<f64>>,
}

impl History {
    /// Time mean of the mesh force over the recorded window (the trapezoidal rule over its
    /// nodes, both sides of each jump), N.
    pub fn mean_force(&self) -> f64 {
        let mut sum = 0.0;
        for (t, f) in self.t.windows(2).zip(self.force.windows(2)) {
            sum += 0.5 * (t[1] - t[0]) * (f[0] + f[1]);
        }
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) if b > a => sum / (b - a),
            _ => self.force.first().copied().unwrap_or(0.0),
        }
    }

    /// `values` (a column of this history, e.g. `force`) at time `t` of the periodic steady
    /// state whose one period this history is: linear between rows, at a jump the side after
    /// it. `None` for a history of less than two rows.
    pub fn periodic_value(&self, values: &[f64], t: f64) -> Option<f64> {
        let (&t0, &t1) = (self.t.first()?, self.t.last()?);
        let period = t1 - t0;
        if period.is_nan() || period <= 0.0 || values.len() != self.t.len() {
            return None;
        }
        let tau = t0 + (t - t0).rem_euclid(period);
        // The last row at or before τ (after a jump's second row: the side after it).
        let i = self
            .t
            .partition_point(|&x| x <= tau)
            .clamp(1, self.t.len() - 1)
            - 1;
        let (a, b) = (self.t[i], self.t[i + 1]);
        let f = if b > a { (tau - a) / (b - a) } else { 0.0 };
        Some(values[i] + (values[i + 1] - values[i]) * f)
    }

    /// An empty history of `channels` output channels.
    pub fn new(channels: usize) -> Self {
        Self {
            channels: vec![Vec::new(); channels],
            ..Self::default()
        }
    }

    /// Appends one row: time, deflection, stiffness, force, and the channels' values.
    pub(crate) fn push(&mut self, t: f64, delta: f64, k: f64, force: f64, channels: &[f64]) {
        self.t.push(t);
        self.delta.push(delta);
        self.stiffness.push(k);
        self.force.push(force);
        for (h, &a) in self.channels.iter_mut().zip(channels) {
            h.push(a);
        }
    }
}

/// The stability margin of a periodic steady state from its Floquet multipliers.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FloquetMargin {
    /// The largest |μ| once the drivetrain's rigid-body rotation is left out: above 1 the
    /// periodic system is parametrically unstable.
    pub max_multiplier: f64,
    /// Its growth rate ln|μ| / T, 1/s (negative: the decay rate of the least damped motion).
    pub growth_rate_per_s: f64,
    /// The mode or mode combination that Floquet mode belongs to: "2 × mode 33" (a real
    /// multiplier: inside the principal parametric tongue of mode 33), "mode 1 + mode 33" (a
    /// combination resonance, f₁ + f₃₃ near a mesh harmonic), "mode 1" (the least damped mode,
    /// no resonance), or "modes 9, 10" when it cannot be named one of these ways.
    pub mode: String,
    /// The multiplier of the drivetrain's rigid-body rotation that was left out (it is damped
    /// only by the Rayleigh mass term and says nothing of the parametric stability), if kept.
    pub rigid_multiplier: Option<f64>,
}

/// The measured steady state at one speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SteadyState {
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// How the run ended.
    pub status: RunStatus,
    /// Time steps per mesh period used.
    pub steps_per_period: usize,
    /// Mesh periods simulated until it settled (or the limit).
    pub periods: usize,
    /// Window length, mesh periods.
    pub window_periods: usize,
    /// Mean mesh force over the window (time mean), N.
    pub mean_force: f64,
    /// Dynamic mesh force, N (RMS as a time average over the window).
    pub dmf: Amplitude,
    /// RMS and P-P of every output channel (the model's `channels`, in order), m/s².
    pub accel: Vec<Amplitude>,
    /// Time steps in the window that ended with the teeth separated.
    pub separated_steps: usize,
    /// Time steps in the window.
    pub window_steps: usize,
    /// The Floquet stability margin (periodic solver only).
    pub floquet: Option<FloquetMargin>,
    /// What the nonlinear mesh did over the window (the nonlinear periodic solver only).
    pub contact: Option<ContactSummary>,
}

/// The contact of the nonlinear mesh over a periodic steady state's period.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ContactSummary {
    /// Share of the period in free flight (no flank in contact), 0–1.
    pub free_fraction: f64,
    /// Share of the period on the back flanks, 0–1.
    pub back_fraction: f64,
    /// Back-side impacts per mesh period.
    pub back_impacts: usize,
    /// Contact losses and regains per mesh period.
    pub events: usize,
    /// With tip relief: pairs taking up or giving off load per mesh period (the flanks
    /// staying in contact).
    pub pair_events: usize,
    /// Newton iterations the orbit took.
    pub newton_iterations: usize,
}

impl SteadyState {
    /// What its status means, in words: for the nonlinear mesh an unstable orbit is one the
    /// gearbox does not stay on (its response is another orbit, period-doubled or not
    /// periodic), not a growing one.
    pub fn status_text(&self) -> &'static str {
        match (self.status, self.contact.is_some()) {
            (RunStatus::Unstable, true) => {
                "UNSTABLE periodic orbit (the response leaves it: another orbit, a period \
                 doubling or no periodic response)"
            }
            (status, _) => status.text(),
        }
    }

    /// The largest Floquet multiplier without the rigid-body rotation (periodic solver only).
    pub fn max_multiplier(&self) -> Option<f64> {
        self.floquet.as_ref().map(|f| f.max_multiplier)
    }
}

/// Checks the smallest step count of the settings.
fn check_steps(settings: &RunSettings) -> Result<(), SimError> {
    if !(8..=100_000).contains(&settings.steps_per_period) {
        return Err(SimError::OutOfRange {
            field: "steps_per_period",
            value: settings.steps_per_period as f64,
            min: 8.0,
            max: 100_000.0,
        });
    }
    Ok(())
}

/// Runs `model` at `speed_rpm` from the static state to steady state, on the default grid
/// refined `settings.refinement` times (the grid the periodic path measures its orbit on).
///
/// `record` keeps the recorded window's time history.
pub fn steady_state(
    model: &GearboxModel,
    modes: &Modes,
    stat: &StaticState,
    speed_rpm: f64,
    settings: &RunSettings,
    record: bool,
) -> Result<(SteadyState, Option<History>), SimError> {
    check_speed(speed_rpm)?;
    check_steps(settings)?;
    let grid = settings
        .grid(modes, &model.mesh.stiffness, model.teeth[0], speed_rpm)
        .refined(settings.refinement);
    let period = grid.period;
    let steps = grid.steps();
    let f_low = modes.elastic.first().map_or(1.0, |m| m.frequency_hz);
    let ring = (2.0 / (f_low * period)).ceil() as usize;
    let block = settings.min_window_periods.max(ring).max(1);
    let block_time = block as f64 * period;
    let settle_blocks = (settings.settling_time(modes) / block_time).ceil() as usize;
    let max_blocks = settle_blocks + ((settings.extra_time / block_time).ceil() as usize).max(4);
    let static_force = model.static_mesh_force().abs().max(1e-9);

    let mut nm = Newmark::new(model.system(), grid, settings.newmark)?;
    let mut state: State = nm.initial_state(stat.u.clone())?;
    let channels = &model.channels;

    let mut prev: Vec<Amplitude> = Vec::new();
    let mut last = None;
    let mut status = RunStatus::NotConverged;
    let mut blocks_run = 0;
    let mut history = None;
    let mut growing = 0;
    for b in 0..max_blocks {
        let mut h = record.then(|| History::new(channels.len()));
        let w = measure_block(&mut nm, &mut state, channels, block * steps, h.as_mut())?;
        blocks_run = b + 1;
        let dmf = w.force.amplitude();
        last = Some(SteadyState {
            speed_rpm,
            status: RunStatus::NotConverged,
            steps_per_period: steps,
            periods: blocks_run * block,
            window_periods: block,
            mean_force: w.force.mean(),
            dmf,
            accel: w.channel_amplitudes(),
            separated_steps: w.separated,
            window_steps: w.steps,
            floquet: None,
            contact: (model.spec.contact == ContactLaw::Nonlinear).then(|| {
                let time = block as f64 * period;
                ContactSummary {
                    free_fraction: w.contact.free_time / time,
                    back_fraction: w.contact.back_time / time,
                    back_impacts: w.contact.back_impacts / block.max(1),
                    events: w.contact.events / block.max(1),
                    pair_events: 0,
                    newton_iterations: 0,
                }
            }),
        });
        history = h;
        // Growth: the RMS rising block after block past many times the static load.
        if let Some(p) = prev.last() {
            growing = if dmf.rms > p.rms * 1.01 {
                growing + 1
            } else {
                0
            };
        }
        prev.push(dmf);
        if dmf.rms > 100.0 * static_force || (growing >= 10 && dmf.rms > 2.0 * static_force) {
            status = RunStatus::Unstable;
            break;
        }
        // Settled: past the settling time, two successive comparisons within tolerance.
        // Changes below tol × 1e-6 of the static force count as none (a decaying DMF → 0).
        let floor = 1e-6 * static_force;
        let close = |a: Amplitude, b: Amplitude| {
            let rel = |x: f64, y: f64| (x - y).abs() <= settings.tolerance * x.abs().max(floor);
            rel(a.rms, b.rms) && rel(a.pp, b.pp)
        };
        let k = prev.len();
        if blocks_run > settle_blocks
            && k >= 3
            && close(prev[k - 1], prev[k - 2])
            && close(prev[k - 2], prev[k - 3])
        {
            status = RunStatus::Converged;
            break;
        }
    }
    // max_blocks ≥ 4, so at least one block ran.
    let Some(mut ss) = last else {
        unreachable!("at least four blocks run")
    };
    ss.status = status;
    ss.periods = blocks_run * block;
    Ok((ss, history))
}

/// Integrates `steps` steps of the full model from `state` (a period boundary) and measures
/// them: every node once, both sides of every stiffness jump (`history` records the same).
fn measure_block(
    nm: &mut Newmark<'_>,
    state: &mut State,
    channels: &[Channel],
    steps: usize,
    mut history: Option<&mut History>,
) -> Result<Window, SimError> {
    let mut w = Window::new(channels.len());
    let mut values = vec![0.0; channels.len()];
    for i in 0..steps {
        if i == 0 || nm.at_piece_start(state) {
            let out = nm.node_output(state);
            measured(channels, &state.a, &mut values);
            w.start(&Sample {
                force: out.force,
                separated: out.separated,
                channels: &values,
            });
            if let Some(h) = history.as_deref_mut() {
                h.push(state.t, out.delta, out.stiffness, out.force, &values);
            }
        }
        let dt = nm.next_dt(state);
        let before = nm.contact();
        let out = nm.step(state)?;
        let after = nm.contact();
        match after {
            Contact::Free => w.contact.free_time += dt,
            Contact::Back => w.contact.back_time += dt,
            Contact::Drive => {}
        }
        if after != before {
            w.contact.events += 1;
            w.contact.back_impacts += usize::from(after == Contact::Back);
        }
        measured(channels, &state.a, &mut values);
        w.step(
            dt,
            &Sample {
                force: out.force,
                separated: out.separated,
                channels: &values,
            },
        );
        if let Some(h) = history.as_deref_mut() {
            h.push(state.t, out.delta, out.stiffness, out.force, &values);
        }
    }
    Ok(w)
}

/// A long Newmark run of the full model at `speed_rpm` on `grid` for a fixed simulated time:
/// `settle` seconds from the static state, then two windows of `window` mesh periods each. The
/// second window is measured; the status is `Converged` when the two agree within
/// `settings.tolerance` (RMS and P-P of DMF), `NotConverged` otherwise. The reference the fast
/// paths are checked against (on refined grids, to a step-converged value).
#[allow(clippy::too_many_arguments)] // each is one independent input of the reference run
pub fn fixed_time_run(
    model: &GearboxModel,
    stat: &StaticState,
    speed_rpm: f64,
    grid: PeriodGrid,
    settings: &RunSettings,
    settle: f64,
    window: usize,
) -> Result<SteadyState, SimError> {
    let period = grid.period;
    let steps = grid.steps();
    let mut nm = Newmark::new(model.system(), grid, settings.newmark)?;
    let mut state: State = nm.initial_state(stat.u.clone())?;
    let settle_periods = (settle / period).ceil() as usize;
    for _ in 0..settle_periods * steps {
        nm.step(&mut state)?;
    }
    let channels = &model.channels;
    let first = measure_block(&mut nm, &mut state, channels, window * steps, None)?;
    let second = measure_block(&mut nm, &mut state, channels, window * steps, None)?;
    let (a, b) = (first.force.amplitude(), second.force.amplitude());
    let rel = |x: f64, y: f64| (x - y).abs() <= settings.tolerance * y.abs().max(1e-9);
    let status = if rel(a.rms, b.rms) && rel(a.pp, b.pp) {
        RunStatus::Converged
    } else if b.rms > a.rms * (1.0 + 10.0 * settings.tolerance) {
        RunStatus::Unstable
    } else {
        RunStatus::NotConverged
    };
    Ok(SteadyState {
        speed_rpm,
        status,
        steps_per_period: steps,
        periods: settle_periods + 2 * window,
        window_periods: window,
        mean_force: second.force.mean(),
        dmf: b,
        accel: second.channel_amplitudes(),
        separated_steps: second.separated,
        window_steps: second.steps,
        floquet: None,
        contact: None,
    })
}
