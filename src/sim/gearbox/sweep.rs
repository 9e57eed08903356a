//! The speed sweep: every speed of a range for every design, in parallel over speeds (rayon).
//!
//! By default each point is the periodic steady state of the reduced model by shooting, with
//! its Floquet multipliers ([`super::periodic`]); `method = "newmark"`, or the nonlinear contact
//! law (which the linear periodic solver cannot represent), integrates the full model instead.
//!
//! Each (design, speed) run is independent and deterministic, and results are collected in
//! input order, so a sweep gives bit-identical results from run to run whatever the thread
//! count.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use super::continuation::{Branch, BranchPoint};
use super::model::GearboxModel;
use super::modes::Modes;
use super::newmark::SimError;
use super::periodic::periodic_steady_state;
use super::reduced::ReducedModel;
use super::response::{
    static_state, steady_state, RunSettings, StaticState, SteadyMethod, SteadyState,
};
use super::spec::ContactLaw;

/// One design ready to run: its model, modes and static state.
#[derive(Debug, Clone)]
pub struct PreparedDesign {
    /// Design name.
    pub name: String,
    /// The model.
    pub model: GearboxModel,
    /// Its modes at mean mesh stiffness.
    pub modes: Modes,
    /// Its static state.
    pub static_state: StaticState,
    /// The reduced models built so far, by number of kept modes (shared by clones: a model is
    /// built once per design and basis, however many runs, sweeps and threads ask for it).
    reduced: Arc<Mutex<Vec<(usize, SharedReduced)>>>,
}

/// A reduced model shared between the runs of a design.
pub type SharedReduced = Arc<ReducedModel>;

impl PreparedDesign {
    /// Computes the modes and the static state of `model`.
    pub fn new(name: &str, model: GearboxModel) -> Result<Self, SimError> {
        let modes = Modes::compute(&model)?;
        let static_state = static_state(&model, &modes)?;
        Ok(Self {
            name: name.to_string(),
            model,
            modes,
            static_state,
            reduced: Arc::default(),
        })
    }

    /// True when `settings` choose the periodic solver for this design (linear or nonlinear
    /// mesh): it needs the average-acceleration rule (γ = ½, β = ¼) it reproduces exactly;
    /// otherwise the full model is integrated by Newmark.
    pub fn uses_periodic(&self, settings: &RunSettings) -> bool {
        settings.method == SteadyMethod::Periodic
            && settings.newmark == super::newmark::NewmarkParams::AVERAGE_ACCELERATION
    }

    /// The number of elastic modes the reduced model keeps at `speed_rpm`
    /// ([`RunSettings::cutoff_hz`]): a function of the design and the speed only.
    pub fn kept_modes(&self, settings: &RunSettings, speed_rpm: f64) -> usize {
        let cutoff = settings.cutoff_hz(&self.modes, self.model.teeth[0], speed_rpm);
        self.modes
            .elastic
            .iter()
            .take_while(|m| m.frequency_hz <= cutoff)
            .count()
    }

    /// The reduced model for `speed_rpm` by the cut-off rule of `settings`. Two speeds that
    /// keep the same modes get the same model, bit for bit: it is built on the first request
    /// (its `cutoff_hz` is that request's) and shared after.
    pub fn reduced(
        &self,
        settings: &RunSettings,
        speed_rpm: f64,
    ) -> Result<SharedReduced, SimError> {
        let kept = self.kept_modes(settings, speed_rpm);
        let built = |list: &[(usize, SharedReduced)]| {
            list.iter()
                .find(|(k, _)| *k == kept)
                .map(|(_, m)| m.clone())
        };
        if let Some(m) = self.reduced.lock().ok().and_then(|l| built(&l)) {
            return Ok(m);
        }
        // Built outside the lock; a second thread that raced to the same model keeps the first.
        let cutoff = settings.cutoff_hz(&self.modes, self.model.teeth[0], speed_rpm);
        let model = Arc::new(ReducedModel::new(&self.model, &self.modes, cutoff)?);
        Ok(match self.reduced.lock() {
            Ok(mut list) => match built(&list) {
                Some(first) => first,
                None => {
                    list.push((kept, model.clone()));
                    model
                }
            },
            Err(_) => model,
        })
    }

    /// The steady state at one speed by the method `settings` choose (`reduced`: the design's
    /// reduced model when that method is periodic).
    pub fn steady_state(
        &self,
        reduced: Option<&ReducedModel>,
        speed_rpm: f64,
        settings: &RunSettings,
        record: bool,
    ) -> Result<(SteadyState, Option<super::response::History>), SimError> {
        match reduced {
            Some(r) if self.uses_periodic(settings) => match self.model.spec.contact {
                ContactLaw::Linear => {
                    periodic_steady_state(r, &self.modes, speed_rpm, settings, record)
                }
                ContactLaw::Nonlinear => {
                    let s = super::nonlinear::nonlinear_steady_state(
                        r,
                        &self.modes,
                        speed_rpm,
                        settings,
                        None,
                        record,
                    )?;
                    Ok((s.state, s.history))
                }
            },
            _ => steady_state(
                &self.model,
                &self.modes,
                &self.static_state,
                speed_rpm,
                settings,
                record,
            ),
        }
    }
}

/// The speeds from `min` to `max` (inclusive when on the grid) every `step`, rpm.
pub fn speed_grid(min: f64, max: f64, step: f64) -> Vec<f64> {
    let n = ((max - min) / step + 1e-9).floor() as usize;
    (0..=n).map(|i| min + step * i as f64).collect()
}

/// Results of one design over the speeds.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSweep {
    /// Design name.
    pub name: String,
    /// One result per speed, in order; a failed run carries its error (a cancelled sweep leaves
    /// [`SimError::Cancelled`] where it did not run). With the nonlinear mesh: the up branch.
    pub points: Vec<Result<SteadyState, SimError>>,
    /// With the nonlinear mesh on the periodic solver: the branches followed up and down
    /// ([`super::continuation`]); `None` for the linear mesh (one answer per speed).
    pub branches: Option<Branches>,
}

/// The two branches of a nonlinear sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Branches {
    /// Up from the lowest speed.
    pub up: Vec<BranchPoint>,
    /// Down from the highest.
    pub down: Vec<BranchPoint>,
    /// The solution curve through the turning points of each jump, by pseudo-arclength
    /// continuation from the last stable orbit before it (stable and unstable orbits).
    pub curves: Vec<super::arclength::Curve>,
}

impl Branches {
    /// The hysteresis bands: speed index ranges where the two branches differ.
    pub fn hysteresis_bands(&self) -> Vec<(usize, usize)> {
        super::continuation::hysteresis_bands(&self.up, &self.down)
    }
}

/// What a sweep tells as it runs: each point as it lands, and whether to go on. Progress
/// bars, the explorer's runner (which streams the points to the window and can cancel) and
/// tests are observers; a closure `Fn(done, total)` is one.
pub trait SweepObserver: Sync {
    /// Point `speed_index` of design `design` landed (points land in any order); `done` of
    /// `total` have.
    fn point(
        &self,
        design: usize,
        speed_index: usize,
        result: &Result<SteadyState, SimError>,
        done: usize,
        total: usize,
    );

    /// A point of a nonlinear design's branch landed (`branch` up or down; the up branch is
    /// also the design's `points`). By default it is told as [`SweepObserver::point`] for the
    /// up branch and counted only for the down branch.
    fn branch_point(
        &self,
        design: usize,
        speed_index: usize,
        branch: Branch,
        point: &BranchPoint,
        done: usize,
        total: usize,
    ) {
        if branch == Branch::Up {
            self.point(design, speed_index, &point.state, done, total);
        } else {
            self.progress(done, total);
        }
    }

    /// Progress only (`done` of `total` points).
    fn progress(&self, done: usize, total: usize) {
        let _ = (done, total);
    }

    /// Every periodic orbit is found, with its stability, and the curves through the turning
    /// points are traced: what follows are the long runs where no stable orbit exists (the
    /// slow part, told by [`SweepObserver::progress`]).
    fn orbits_done(&self) {}

    /// True to stop: points not yet started are left out (as [`SimError::Cancelled`]).
    fn cancelled(&self) -> bool {
        false
    }
}

impl<F: Fn(usize, usize) + Sync> SweepObserver for F {
    fn point(
        &self,
        _: usize,
        _: usize,
        _: &Result<SteadyState, SimError>,
        done: usize,
        total: usize,
    ) {
        self(done, total)
    }

    fn progress(&self, done: usize, total: usize) {
        self(done, total)
    }
}

/// Which parts of a nonlinear design's sweep are computed (a linear design has one steady
/// state per speed, always).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepParts {
    /// The run-down (the down branch) beside the run-up.
    pub down: bool,
    /// The turning points: the fold checks of the branches' steps and the curves through the
    /// jumps.
    pub turning_points: bool,
    /// The long runs where neither branch followed has a stable periodic orbit (without the
    /// down branch: where the run-up has none).
    pub long_runs: bool,
}

impl SweepParts {
    /// Everything: both branches, the turning points and the long runs.
    pub const ALL: Self = Self {
        down: true,
        turning_points: true,
        long_runs: true,
    };
    /// The run-up's orbits and their stability only (what a design map's metrics read: the
    /// design's `points`).
    pub const RUN_UP: Self = Self {
        down: false,
        turning_points: false,
        long_runs: false,
    };
}

/// Runs every design at every speed, in parallel; `observer` sees each point as it lands and
/// may cancel.
pub fn sweep(
    designs: &[PreparedDesign],
    speeds: &[f64],
    settings: &RunSettings,
    observer: &dyn SweepObserver,
) -> Vec<DesignSweep> {
    sweep_parts(designs, speeds, settings, observer, SweepParts::ALL)
}

/// [`sweep`] of the nonlinear designs' `parts` only (the parts left out are empty: no down
/// branch, no curves, no long runs).
pub fn sweep_parts(
    designs: &[PreparedDesign],
    speeds: &[f64],
    settings: &RunSettings,
    observer: &dyn SweepObserver,
    parts: SweepParts,
) -> Vec<DesignSweep> {
    let nonlinear: Vec<bool> = designs
        .iter()
        .map(|d| d.uses_periodic(settings) && d.model.spec.contact == ContactLaw::Nonlinear)
        .collect();
    let jobs: Vec<(usize, usize)> = (0..designs.len())
        .filter(|&d| !nonlinear[d])
        .flat_map(|d| (0..speeds.len()).map(move |s| (d, s)))
        .collect();
    // Every design's up branch, then every design's down branch. Rayon splits the list in
    // halves and idle cores steal the halves not yet started; on two cores this order gives each
    // core one branch of every design (the designs differ in cost far more than a design's two
    // branches do; in the order by design one core drew both long branches). On more cores
    // every branch gets its own.
    let branch_jobs: Vec<(usize, Branch)> = [Branch::Up, Branch::Down]
        .into_iter()
        .filter(|&b| b == Branch::Up || parts.down)
        .flat_map(|b| {
            (0..designs.len())
                .filter(|&d| nonlinear[d])
                .map(move |d| (d, b))
        })
        .collect();
    let total = jobs.len() + branch_jobs.len() * speeds.len();
    let done = AtomicUsize::new(0);
    let reduced = ReducedModels::build(designs, speeds, settings);
    // The nonlinear designs' branches (each sequential in speed; the branches in parallel,
    // beside the linear designs' points).
    let followed: Vec<((usize, Branch), Vec<BranchPoint>)> = branch_jobs
        .par_iter()
        .map(|&(d, b)| {
            let cancelled = || observer.cancelled();
            let mut visit = |i: usize, p: &BranchPoint| {
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                observer.branch_point(d, i, b, p, n, total);
            };
            (
                (d, b),
                super::continuation::follow_with(
                    &designs[d],
                    speeds,
                    settings,
                    b,
                    &cancelled,
                    &mut visit,
                    parts.turning_points,
                ),
            )
        })
        .collect();
    let results: Vec<Result<SteadyState, SimError>> = jobs
        .par_iter()
        .map(|&(d, i)| {
            if observer.cancelled() {
                return Err(SimError::Cancelled);
            }
            let r = reduced.steady_state(designs, d, speeds[i], settings);
            observer.point(d, i, &r, done.fetch_add(1, Ordering::Relaxed) + 1, total);
            r
        })
        .collect();
    // The curves through the turning points, from the branches' orbits.
    let mut curves = if observer.cancelled() || !parts.turning_points {
        Vec::new()
    } else {
        turning_curves(designs, speeds, settings, &followed)
    };
    observer.orbits_done();
    // Where neither branch has a stable periodic orbit: the long run from the static state (one
    // per design and speed, shared by both branches).
    let unsettled: Vec<(usize, usize)> = (0..designs.len())
        .filter(|&d| nonlinear[d] && parts.long_runs)
        .flat_map(|d| (0..speeds.len()).map(move |i| (d, i)))
        .filter(|&(d, i)| {
            followed
                .iter()
                .filter(|((k, _), _)| *k == d)
                .all(|(_, br)| br.get(i).is_some_and(|p| !p.is_stable()))
        })
        .collect();
    let long_total = total + unsettled.len();
    let long: Vec<((usize, usize), Option<super::nonlinear::LongRun>)> = unsettled
        .par_iter()
        .map(|&(d, i)| {
            if observer.cancelled() {
                return ((d, i), None);
            }
            let design = &designs[d];
            let run = design.reduced(settings, speeds[i]).ok().and_then(|red| {
                super::nonlinear::long_run(
                    &red,
                    &design.modes,
                    speeds[i],
                    settings,
                    red.static_z(),
                    super::nonlinear::LONG_RUN_PERIODS,
                )
                .ok()
            });
            observer.progress(done.fetch_add(1, Ordering::Relaxed) + 1, long_total);
            ((d, i), run)
        })
        .collect();
    let mut followed = followed;
    for ((d, _), br) in &mut followed {
        for ((k, i), run) in &long {
            if k == d && !br[*i].is_stable() {
                br[*i].long_run = *run;
            }
        }
    }
    let mut it = results.into_iter();
    designs
        .iter()
        .enumerate()
        .map(|(i, d)| {
            if nonlinear[i] {
                let mut take = |b: Branch| {
                    followed
                        .iter()
                        .position(|(k, _)| *k == (i, b))
                        .map(|j| followed.swap_remove(j).1)
                        .unwrap_or_default()
                };
                let (up, down) = (take(Branch::Up), take(Branch::Down));
                let (mine, rest): (Vec<_>, Vec<_>) = std::mem::take(&mut curves)
                    .into_iter()
                    .partition(|(k, _)| *k == i);
                curves = rest;
                let curves = mine.into_iter().map(|(_, c)| c).collect();
                DesignSweep {
                    name: d.name.clone(),
                    points: up.iter().map(|p| p.state.clone()).collect(),
                    branches: Some(Branches { up, down, curves }),
                }
            } else {
                DesignSweep {
                    name: d.name.clone(),
                    points: it.by_ref().take(speeds.len()).collect(),
                    branches: None,
                }
            }
        })
        .collect()
}

/// The curves through the turning points of every jump of the nonlinear designs' branches,
/// traced in parallel: from the last stable orbit before each jump of the up branch upwards
/// (out to the lowest speed, or a speed step past the jump), then from each jump of the down
/// branch whose turning point no up trace found, downwards. A trace that fails is left out.
fn turning_curves(
    designs: &[PreparedDesign],
    speeds: &[f64],
    settings: &RunSettings,
    followed: &[((usize, Branch), Vec<BranchPoint>)],
) -> Vec<(usize, super::arclength::Curve)> {
    use super::arclength::trace;
    let Some((&first, &last)) = speeds.first().zip(speeds.last()) else {
        return Vec::new();
    };
    let step = if speeds.len() >= 2 {
        (last - first) / (speeds.len() - 1) as f64
    } else {
        100.0
    };
    // (design, start index, upward, window, the start orbit).
    type Job<'a> = (usize, usize, bool, (f64, f64), &'a [f64]);
    let starts = |b: Branch| -> Vec<Job<'_>> {
        let mut out = Vec::new();
        for ((d, _), points) in followed.iter().filter(|((_, x), _)| *x == b) {
            for (i, _) in points.iter().enumerate().filter(|(_, p)| p.jumped) {
                let (from, upward, window) = match b {
                    Branch::Up if i >= 1 => (i - 1, true, (first, speeds[i] + step)),
                    Branch::Down if i + 1 < speeds.len() => {
                        (i + 1, false, (speeds[i] - step, last))
                    }
                    _ => continue,
                };
                let prev = &points[from];
                if prev.is_stable() && !prev.z0.is_empty() {
                    out.push((*d, from, upward, window, prev.z0.as_slice()));
                }
            }
        }
        out
    };
    let run = |jobs: Vec<Job<'_>>| -> Vec<(usize, super::arclength::Curve)> {
        jobs.par_iter()
            .filter_map(|&(d, from, upward, window, z0)| {
                trace(
                    &designs[d],
                    settings,
                    speeds[from],
                    z0,
                    upward,
                    window,
                    step,
                )
                .ok()
                .map(|c| (d, c))
            })
            .collect()
    };
    let mut curves = run(starts(Branch::Up));
    let found = |d: usize, lo: f64, hi: f64, curves: &[(usize, super::arclength::Curve)]| {
        curves.iter().any(|(k, c)| {
            *k == d
                && c.folds
                    .iter()
                    .any(|f| f.speed_rpm >= lo - 1e-9 && f.speed_rpm <= hi + 1e-9)
        })
    };
    let down: Vec<_> = starts(Branch::Down)
        .into_iter()
        .filter(|&(d, from, _, _, _)| !found(d, speeds[from - 1], speeds[from], &curves))
        .collect();
    curves.extend(run(down));
    curves
}

/// The reduced models a set of designs needs over a set of speeds: one per design and distinct
/// number of kept modes (the cut-off rule depends on the speed only), built in parallel.
#[derive(Debug, Default)]
pub struct ReducedModels {
    /// (design, kept modes) → the model, or why it could not be built.
    models: Vec<((usize, usize), Result<SharedReduced, SimError>)>,
}

impl ReducedModels {
    /// Builds the models `designs` need at `speeds` (none for designs that do not use the
    /// periodic solver).
    pub fn build(designs: &[PreparedDesign], speeds: &[f64], settings: &RunSettings) -> Self {
        let mut keys: Vec<(usize, usize, f64)> = Vec::new();
        for (i, d) in designs.iter().enumerate() {
            if !d.uses_periodic(settings) {
                continue;
            }
            for &s in speeds {
                let kept = d.kept_modes(settings, s);
                if !keys.iter().any(|k| k.0 == i && k.1 == kept) {
                    keys.push((i, kept, s));
                }
            }
        }
        let models = keys
            .par_iter()
            .map(|&(i, kept, s)| ((i, kept), designs[i].reduced(settings, s)))
            .collect();
        Self { models }
    }

    /// The reduced model of design `design` at `speed_rpm`, if it was built.
    pub fn get(
        &self,
        designs: &[PreparedDesign],
        design: usize,
        speed_rpm: f64,
        settings: &RunSettings,
    ) -> Option<&Result<SharedReduced, SimError>> {
        let kept = designs[design].kept_modes(settings, speed_rpm);
        self.models
            .iter()
            .find(|(k, _)| *k == (design, kept))
            .map(|(_, m)| m)
    }

    /// The steady state of design `design` at `speed_rpm` by the method `settings` choose.
    pub fn steady_state(
        &self,
        designs: &[PreparedDesign],
        design: usize,
        speed_rpm: f64,
        settings: &RunSettings,
    ) -> Result<SteadyState, SimError> {
        let d = &designs[design];
        let red = match self.get(designs, design, speed_rpm, settings) {
            Some(Ok(r)) => Some(&**r),
            Some(Err(e)) => return Err(e.clone()),
            None => None,
        };
        d.steady_state(red, speed_rpm, settings, false)
            .map(|(s, _)| s)
    }
}
