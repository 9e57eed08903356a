//! The static state and the steady-state response at one speed, measured as
//! `shared/model/gearbox.md` pins it.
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
//!   (0.1 %) over two successive pairs of blocks. The last block is the recorded window;
//!   housing accelerations at M1–M4 (x, y) are measured over it. A run that does not settle
//!   within the limit is "not converged"; one whose response keeps growing is "unstable"
//!   (parametric resonance: no steady state exists).

use nalgebra::DVector;

use super::model::GearboxModel;
use super::modes::Modes;
use super::newmark::{Newmark, NewmarkParams, SimError, State};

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
    /// Modal cut-off of the reduced model as a multiple of the highest mesh frequency.
    #[serde(default = "default_cutoff_factor")]
    pub cutoff_factor: f64,
}

/// 4.5 × the highest mesh frequency: 3 × keeps DMF within 0.05 % of the full model but lets the
/// housing accelerations drift by up to 0.5 % at some speeds (the 27–40 kHz modes answer mesh
/// harmonics 5–8 dynamically); 4.5 × brings them within 0.15 % (see `examples/steady_compare.rs`).
fn default_cutoff_factor() -> f64 {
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
            cutoff_factor: default_cutoff_factor(),
        }
    }
}

impl RunSettings {
    /// Time steps per mesh period at pinion speed `speed_rpm` for `modes` and `teeth_pinion`.
    pub fn steps_at(&self, modes: &Modes, teeth_pinion: u32, speed_rpm: f64) -> usize {
        let f_mesh = f64::from(teeth_pinion) * speed_rpm / 60.0;
        let f_res = modes
            .highest_mesh_frequency(self.mode_mesh_share)
            .unwrap_or(0.0);
        let n = (self.steps_per_mode_period as f64 * f_res / f_mesh).ceil() as usize;
        self.steps_per_period.max(n)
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

/// RMS and peak-to-peak of a signal over the window.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Amplitude {
    /// Root mean square about the window mean.
    pub rms: f64,
    /// Max − min.
    pub pp: f64,
}

/// Running statistics of one signal over a block.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Acc {
    n: usize,
    sum: f64,
    sum2: f64,
    min: f64,
    max: f64,
}

impl Acc {
    pub(crate) fn new() -> Self {
        Self {
            n: 0,
            sum: 0.0,
            sum2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
    #[inline]
    pub(crate) fn push(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum2 += x * x;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }
    pub(crate) fn mean(&self) -> f64 {
        self.sum / self.n.max(1) as f64
    }
    pub(crate) fn amplitude(&self) -> Amplitude {
        let m = self.mean();
        Amplitude {
            rms: (self.sum2 / self.n.max(1) as f64 - m * m).max(0.0).sqrt(),
            pp: self.max - self.min,
        }
    }
}

/// Running statistics of a measured window: mesh force, the eight housing accelerations, and
/// the samples at which the teeth had separated.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window {
    pub(crate) force: Acc,
    pub(crate) accel: [[Acc; 2]; 4],
    pub(crate) separated: usize,
}

impl Window {
    pub(crate) fn new() -> Self {
        Self {
            force: Acc::new(),
            accel: [[Acc::new(); 2]; 4],
            separated: 0,
        }
    }

    /// Adds one sample: mesh force `f`, teeth apart or not, accelerations at M1…M4 (x, y).
    #[inline]
    pub(crate) fn push(&mut self, f: f64, separated: bool, accel: [[f64; 2]; 4]) {
        self.force.push(f);
        self.separated += usize::from(separated);
        for (w, a) in self.accel.iter_mut().zip(accel) {
            w[0].push(a[0]);
            w[1].push(a[1]);
        }
    }
}

/// The accelerations at the measurement DOFs of a full-model state.
#[inline]
pub(crate) fn measured(mdofs: &[[usize; 2]; 4], a: &[f64]) -> [[f64; 2]; 4] {
    mdofs.map(|d| [a[d[0]], a[d[1]]])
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

/// The sampled signals of the recorded window.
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
    /// Housing accelerations at M1…M4, x then y, m/s² (`accel[point][axis][sample]`).
    pub accel: [[Vec<f64>; 2]; 4],
}

impl History {
    /// Appends one sample: time, deflection, stiffness, force, accelerations at M1…M4 (x, y).
    pub(crate) fn push(&mut self, t: f64, delta: f64, k: f64, force: f64, a: [[f64; 2]; 4]) {
        self.t.push(t);
        self.delta.push(delta);
        self.stiffness.push(k);
        self.force.push(force);
        for (h, a) in self.accel.iter_mut().zip(a) {
            h[0].push(a[0]);
            h[1].push(a[1]);
        }
    }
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
    /// Mean mesh force over the window, N.
    pub mean_force: f64,
    /// Dynamic mesh force, N.
    pub dmf: Amplitude,
    /// Housing acceleration at M1…M4, [x, y], m/s².
    pub accel: [[Amplitude; 2]; 4],
    /// Time steps in the window at which the teeth had separated.
    pub separated_steps: usize,
    /// Time steps in the window.
    pub window_steps: usize,
    /// Largest Floquet multiplier modulus (periodic solver only): above 1, unstable.
    pub max_multiplier: Option<f64>,
}

/// Runs `model` at `speed_rpm` from the static state to steady state.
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
    if !(8..=100_000).contains(&settings.steps_per_period) {
        return Err(SimError::OutOfRange {
            field: "steps_per_period",
            value: settings.steps_per_period as f64,
            min: 8.0,
            max: 100_000.0,
        });
    }
    let omega = crate::units::rpm_to_rad_s(speed_rpm);
    let period = model.mesh_period(omega);
    let steps = settings.steps_at(modes, model.teeth[0], speed_rpm);
    let dt = period / steps as f64;
    let f_low = modes.elastic.first().map_or(1.0, |m| m.frequency_hz);
    let ring = (2.0 / (f_low * period)).ceil() as usize;
    let block = settings.min_window_periods.max(ring).max(1);
    let block_time = block as f64 * period;
    let settle_blocks = (settings.settling_time(modes) / block_time).ceil() as usize;
    let max_blocks = settle_blocks + ((settings.extra_time / block_time).ceil() as usize).max(4);
    let static_force = model.static_mesh_force().abs().max(1e-9);

    let mut nm = Newmark::new(model.system(), omega, dt, settings.newmark)?;
    let mut state: State = nm.initial_state(stat.u.clone())?;
    let mdofs = model.measurement_dofs;

    let mut prev: Vec<Amplitude> = Vec::new();
    let mut last = None;
    let mut status = RunStatus::NotConverged;
    let mut blocks_run = 0;
    let mut history = None;
    let mut growing = 0;
    for b in 0..max_blocks {
        let mut h = record.then(History::default);
        let mut w = Window::new();
        for _ in 0..block * steps {
            let out = nm.step(&mut state)?;
            w.push(out.force, out.separated, measured(&mdofs, &state.a));
            if let Some(h) = h.as_mut() {
                let a = measured(&mdofs, &state.a);
                h.push(state.t, out.delta, out.stiffness, out.force, a);
            }
        }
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
            accel: w.accel.map(|a| a.map(|x| x.amplitude())),
            separated_steps: w.separated,
            window_steps: block * steps,
            max_multiplier: None,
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

/// A long Newmark run of the full model at `speed_rpm` for a fixed simulated time: `settle`
/// seconds from the static state, then two windows of `window` mesh periods each. The second
/// window is measured; the status is `Converged` when the two agree within `settings.tolerance`
/// (RMS and P-P of DMF), `NotConverged` otherwise. The reference the fast paths are checked
/// against.
pub fn fixed_time_run(
    model: &GearboxModel,
    modes: &Modes,
    stat: &StaticState,
    speed_rpm: f64,
    settings: &RunSettings,
    settle: f64,
    window: usize,
) -> Result<SteadyState, SimError> {
    let omega = crate::units::rpm_to_rad_s(speed_rpm);
    let period = model.mesh_period(omega);
    let steps = settings.steps_at(modes, model.teeth[0], speed_rpm);
    let dt = period / steps as f64;
    let mut nm = Newmark::new(model.system(), omega, dt, settings.newmark)?;
    let mut state: State = nm.initial_state(stat.u.clone())?;
    let settle_periods = (settle / period).ceil() as usize;
    for _ in 0..settle_periods * steps {
        nm.step(&mut state)?;
    }
    let mdofs = model.measurement_dofs;
    let mut windows = [Window::new(); 2];
    for w in &mut windows {
        for _ in 0..window * steps {
            let out = nm.step(&mut state)?;
            w.push(out.force, out.separated, measured(&mdofs, &state.a));
        }
    }
    let (a, b) = (windows[0].force.amplitude(), windows[1].force.amplitude());
    let rel = |x: f64, y: f64| (x - y).abs() <= settings.tolerance * y.abs().max(1e-9);
    let status = if rel(a.rms, b.rms) && rel(a.pp, b.pp) {
        RunStatus::Converged
    } else if b.rms > a.rms * (1.0 + 10.0 * settings.tolerance) {
        RunStatus::Unstable
    } else {
        RunStatus::NotConverged
    };
    let Window {
        force,
        accel: acc,
        separated: sep,
    } = windows[1];
    Ok(SteadyState {
        speed_rpm,
        status,
        steps_per_period: steps,
        periods: settle_periods + 2 * window,
        window_periods: window,
        mean_force: force.mean(),
        dmf: b,
        accel: acc.map(|a| a.map(|x| x.amplitude())),
        separated_steps: sep,
        window_steps: window * steps,
        max_multiplier: None,
    })
}
