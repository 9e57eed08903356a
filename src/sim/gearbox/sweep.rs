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

use rayon::prelude::*;

use super::model::GearboxModel;
use super::modes::Modes;
use super::newmark::SimError;
use super::periodic::periodic_steady_state;
use super::reduced::{default_cutoff_hz, ReducedModel};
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
}

impl PreparedDesign {
    /// Computes the modes and the static state of `model`.
    pub fn new(name: &str, model: GearboxModel) -> Result<Self, SimError> {
        let modes = Modes::compute(&model).map_err(|e| SimError::NotPositiveDefinite {
            what: "the mass matrix",
            detail: e.to_string(),
        })?;
        let static_state = static_state(&model, &modes)?;
        Ok(Self {
            name: name.to_string(),
            model,
            modes,
            static_state,
        })
    }

    /// True when `settings` choose the periodic solver for this design: it needs the linear
    /// contact law and the average-acceleration rule (γ = ½, β = ¼) it reproduces exactly;
    /// otherwise the full model is integrated by Newmark.
    pub fn uses_periodic(&self, settings: &RunSettings) -> bool {
        settings.method == SteadyMethod::Periodic
            && self.model.spec.contact == ContactLaw::Linear
            && settings.newmark == super::newmark::NewmarkParams::AVERAGE_ACCELERATION
    }

    /// The reduced model with the default cut-off for speeds up to `max_speed_rpm`.
    pub fn reduced(
        &self,
        settings: &RunSettings,
        max_speed_rpm: f64,
    ) -> Result<ReducedModel, SimError> {
        let cutoff = default_cutoff_hz(self.model.teeth[0], max_speed_rpm, settings.cutoff_factor);
        ReducedModel::new(&self.model, &self.modes, cutoff)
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
            Some(r) if self.uses_periodic(settings) => {
                periodic_steady_state(r, &self.modes, speed_rpm, settings, record)
            }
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
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DesignSweep {
    /// Design name.
    pub name: String,
    /// One result per speed, in order; a failed run carries its error.
    pub points: Vec<Result<SteadyState, String>>,
}

/// Runs every design at every speed; `progress(done, total)` is called after each run.
pub fn sweep(
    designs: &[PreparedDesign],
    speeds: &[f64],
    settings: &RunSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<DesignSweep> {
    let jobs: Vec<(usize, f64)> = (0..designs.len())
        .flat_map(|d| speeds.iter().map(move |&s| (d, s)))
        .collect();
    let total = jobs.len();
    let done = AtomicUsize::new(0);
    let max_speed = speeds.iter().copied().fold(0.0, f64::max);
    let reduced: Vec<Option<Result<ReducedModel, String>>> = designs
        .par_iter()
        .map(|d| {
            d.uses_periodic(settings)
                .then(|| d.reduced(settings, max_speed).map_err(|e| e.to_string()))
        })
        .collect();
    let results: Vec<Result<SteadyState, String>> = jobs
        .par_iter()
        .map(|&(d, speed)| {
            let p = &designs[d];
            let r = match &reduced[d] {
                Some(Err(e)) => Err(e.clone()),
                Some(Ok(red)) => p
                    .steady_state(Some(red), speed, settings, false)
                    .map(|(s, _)| s)
                    .map_err(|e| e.to_string()),
                None => p
                    .steady_state(None, speed, settings, false)
                    .map(|(s, _)| s)
                    .map_err(|e| e.to_string()),
            };
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            r
        })
        .collect();
    let mut it = results.into_iter();
    designs
        .iter()
        .map(|d| DesignSweep {
            name: d.name.clone(),
            points: it.by_ref().take(speeds.len()).collect(),
        })
        .collect()
}
