//! The design map panel's state: the edited design's neighbourhood in pressure angle ×
//! addendum coefficient, the static metrics of a fine grid (at once) and the dynamics of a
//! coarse one (cell by cell, in the background), computed by a [`MapJob`].

use std::sync::Arc;

use crate::runner::map::{MapJob, MapUpdate};
use crate::sim::gearbox::speed_grid;
use crate::study::map::{Axis, CellResult, MapSpec, Variable, DEFAULT_MIN_TIP};
use crate::study::{Design, PairConfig, Study};

/// Cells along each axis of the static (fine) grid.
pub const FINE_CELLS: usize = 60;
/// Cells along each axis of the dynamic (coarse) grid.
pub const COARSE_CELLS: usize = 7;
/// Half the width of the map in pressure angle, degrees.
pub const HALF_ALPHA_DEG: f64 = 4.0;
/// Half the height of the map in addendum coefficient.
pub const HALF_ADDENDUM: f64 = 0.3;
/// The name the edited design has in the map's study.
const EDITED: &str = "(edited design)";

/// The design map of the edited design's neighbourhood.
#[derive(Debug, Default)]
pub struct MapView {
    /// The panel is open (the map is computed only then).
    pub open: bool,
    /// The metric shown: an index into [`crate::study::map::METRICS`].
    pub metric: usize,
    /// The fine grid of the static metrics.
    pub fine: Option<MapSpec>,
    /// Its cells, in cell order (empty while computing).
    pub cells: Vec<CellResult>,
    /// Seconds the fine grid took.
    pub static_seconds: Option<f64>,
    /// The coarse grid of the dynamics.
    pub coarse: Option<MapSpec>,
    /// Its cells as they land.
    pub dynamic: Vec<Option<CellResult>>,
    /// The dynamics are complete.
    pub done: bool,
    /// Seconds from the start to the last dynamic cell.
    pub dynamic_seconds: Option<f64>,
    /// Why there is no map.
    pub error: Option<String>,
    /// The design the map is about, its two variables left out (another value of them moves
    /// the marker, not the map).
    basis: Option<PairConfig>,
    job: Option<MapJob>,
}

/// `pair` with the map's two variables set to zero: what the map depends on besides them.
fn without_axes(pair: &PairConfig) -> PairConfig {
    let mut p = pair.clone();
    p.pressure_angle_deg = 0.0;
    p.addendum_coefficient = 0.0;
    p.name = String::new();
    p
}

/// The axis of `variable` about `centre`, `half` either side, clipped to its field's range.
fn axis(variable: Variable, centre: f64, half: f64, count: usize) -> Axis {
    let f = variable.field();
    let (mut from, mut to) = (centre - half, centre + half);
    if from < f.min {
        (from, to) = (f.min, f.min + 2.0 * half);
    }
    if to > f.max {
        (from, to) = ((f.max - 2.0 * half).max(f.min), f.max);
    }
    Axis {
        variable,
        from,
        to,
        count,
    }
}

impl MapView {
    /// True when (α, ha*) lies on the fine grid.
    fn covers(&self, alpha: f64, ha: f64) -> bool {
        self.fine.as_ref().is_some_and(|s| {
            let inside = |a: &Axis, v: f64| v >= a.from.min(a.to) && v <= a.from.max(a.to);
            inside(&s.x, alpha) && inside(&s.y, ha)
        })
    }

    /// Starts the map about the edited design `params` (valid: `pair`), unless the one shown
    /// is already about it (`force` starts it anyway). Only while the panel is open.
    pub fn refresh(
        &mut self,
        study: &Study,
        params: &PairConfig,
        design: Option<Design>,
        waker: &Arc<dyn Fn() + Send + Sync>,
        force: bool,
    ) {
        if !self.open {
            return;
        }
        let basis = without_axes(params);
        let (alpha, ha) = (params.pressure_angle_deg, params.addendum_coefficient);
        if !force && self.basis.as_ref() == Some(&basis) && self.covers(alpha, ha) {
            // The map shown is this design's (an error of an invalid edit in between is gone).
            if self.job.is_some() {
                self.error = None;
            }
            return;
        }
        let Some(mut design) = design else {
            self.error =
                Some("the edited design fails a check: the map waits for a valid one".into());
            return;
        };
        design.name = EDITED.into();
        design.config.name = EDITED.into();
        design.role = None;
        let mut study = study.clone();
        study.designs.retain(|d| d.name != EDITED);
        study.designs.push(design);
        let grid = |count: usize, speeds: Vec<f64>| MapSpec {
            x: axis(Variable::PressureAngle, alpha, HALF_ALPHA_DEG, count),
            y: axis(Variable::Addendum, ha, HALF_ADDENDUM, count),
            base: EDITED.into(),
            speeds,
            min_tip: DEFAULT_MIN_TIP,
        };
        let s = &study.sweep;
        let speeds = speed_grid(s.speed_min_rpm, s.speed_max_rpm, s.speed_step_rpm);
        let fine = grid(FINE_CELLS, Vec::new());
        let coarse = grid(COARSE_CELLS, speeds);
        self.job = None;
        self.cells.clear();
        self.static_seconds = None;
        self.dynamic = vec![None; coarse.cells()];
        self.done = false;
        self.dynamic_seconds = None;
        self.error = None;
        let w = waker.clone();
        match MapJob::start(
            study,
            fine.clone(),
            Some(coarse.clone()),
            Arc::new(move || w()),
        ) {
            Ok(job) => self.job = Some(job),
            Err(e) => self.error = Some(format!("cannot start the map thread: {e}")),
        }
        self.fine = Some(fine);
        self.coarse = Some(coarse);
        self.basis = Some(basis);
    }

    /// Closes the panel: the job stops between cells; the map is kept for when it reopens.
    pub fn close(&mut self) {
        self.open = false;
        if !self.done {
            // Unfinished: computed again on reopening.
            self.job = None;
            self.basis = None;
        }
    }

    /// Takes what the job sent.
    pub fn pump(&mut self) {
        let Some(job) = &self.job else { return };
        for u in job.drain() {
            match u {
                MapUpdate::Static(cells, s) => {
                    self.cells = cells;
                    self.static_seconds = Some(s);
                }
                MapUpdate::Dynamic(c) => {
                    if let Some(slot) = self.dynamic.get_mut(c.index) {
                        *slot = Some(c);
                    }
                }
                MapUpdate::Done(s) => {
                    self.done = true;
                    self.dynamic_seconds = Some(s);
                }
                MapUpdate::Failed(e) => self.error = Some(e),
            }
        }
    }

    /// Cells of the dynamics that have landed.
    pub fn dynamic_done(&self) -> usize {
        self.dynamic.iter().flatten().count()
    }
}
