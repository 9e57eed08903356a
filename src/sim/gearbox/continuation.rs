//! Following the nonlinear mesh's periodic orbits over speed, up from the lowest speed and down
//! from the highest, as a run-up and a run-down of the gearbox would.
//!
//! At each speed the orbit of the previous speed (carried into this speed's reduced model) is
//! the start of Newton's method (a zeroth-order predictor; the corrector is the shooting of
//! [`super::nonlinear`]). The branch holds while the orbit found is stable. Where it is lost,
//! at a turning point (a multiplier through +1: Newton no longer converges nearby, or it
//! converges to the unstable orbit past the fold) or where the orbit turns unstable (period
//! doubling, a torus), the sweep does what the gearbox does: it leaves the branch. It integrates
//! the last orbit's state for [`SETTLE_PERIODS`] periods at the new speed and starts Newton from
//! where that lands (then, failing that, from the linear mesh's solution); a stable orbit found,
//! and different from the last one, the response has jumped between these two speeds. Neither found, no stable period-1 orbit exists
//! here: the point is reported with the unstable orbit (or the reason none was found) and the
//! next speed starts again from the last stable orbit.
//!
//! Where the up and down branches give two different stable orbits at one speed, both coexist:
//! the hysteresis band is the set of such speeds, bounded by the jump-up and jump-down speeds.

use super::newmark::SimError;
use super::nonlinear::nonlinear_steady_state;
use super::reduced::ReducedModel;
use super::response::{RunSettings, SteadyState};
use super::sweep::PreparedDesign;

/// The direction of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// Up from the lowest speed.
    Up,
    /// Down from the highest.
    Down,
}

impl Branch {
    /// "up" or "down".
    pub fn label(self) -> &'static str {
        match self {
            Branch::Up => "up",
            Branch::Down => "down",
        }
    }
}

/// One speed of a branch.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchPoint {
    /// The steady state, or why none was found.
    pub state: Result<SteadyState, SimError>,
    /// True where the orbit is the previous speed's, continued; false where the sweep left the
    /// branch here (a jump, or a restart after a speed without a stable orbit).
    pub continued: bool,
    /// True where the sweep jumped here: the previous speed's branch was lost and a different
    /// stable orbit was found.
    pub jumped: bool,
}

/// Relative difference of DMF RMS above which two stable orbits at one speed are different
/// steady states (coexisting, or the two sides of a jump).
pub const DIFFERENT: f64 = 0.01;

/// Follows the stable periodic orbits of `design` over `speeds` (ascending) in the direction
/// `branch`, calling `visit(speed_index, point)` as each lands; `cancelled` stops it.
pub fn follow(
    design: &PreparedDesign,
    speeds: &[f64],
    settings: &RunSettings,
    branch: Branch,
    cancelled: &dyn Fn() -> bool,
    visit: &mut dyn FnMut(usize, &BranchPoint),
) -> Vec<BranchPoint> {
    let order: Vec<usize> = match branch {
        Branch::Up => (0..speeds.len()).collect(),
        Branch::Down => (0..speeds.len()).rev().collect(),
    };
    let mut out: Vec<Option<BranchPoint>> = vec![None; speeds.len()];
    // The last stable orbit: its model, block state and DMF RMS.
    let mut last: Option<(std::sync::Arc<ReducedModel>, Vec<f64>, f64)> = None;
    for i in order {
        let rpm = speeds[i];
        let point = if cancelled() {
            BranchPoint {
                state: Err(SimError::Cancelled),
                continued: false,
                jumped: false,
            }
        } else {
            match design.reduced(settings, rpm) {
                Err(e) => BranchPoint {
                    state: Err(e),
                    continued: false,
                    jumped: false,
                },
                Ok(red) => {
                    let (p, next) = step(design, &red, rpm, settings, last.as_ref());
                    if let Some(n) = next {
                        last = Some(n);
                    }
                    p
                }
            }
        };
        visit(i, &point);
        out[i] = Some(point);
    }
    out.into_iter()
        .map(|p| {
            p.unwrap_or(BranchPoint {
                state: Err(SimError::Cancelled),
                continued: false,
                jumped: false,
            })
        })
        .collect()
}

type Stable = (std::sync::Arc<ReducedModel>, Vec<f64>, f64);

/// Mesh periods a lost branch's state is integrated before Newton starts again from it.
pub const SETTLE_PERIODS: usize = 400;

/// `SETTLE_PERIODS` forced periods of the nonlinear mesh on the Floquet grid from `z`.
fn settle(
    red: &ReducedModel,
    modes: &super::modes::Modes,
    rpm: f64,
    settings: &RunSettings,
    z: &[f64],
) -> Result<Vec<f64>, SimError> {
    let grid = super::periodic::default_grid(red, modes, rpm, settings);
    let p = super::nonlinear::NonlinearPeriod::new(red, &grid, red.backlash)?;
    let mut z = z.to_vec();
    for _ in 0..SETTLE_PERIODS {
        p.run(&mut z, None, |_| {})?;
    }
    Ok(z)
}

fn stable(s: &SteadyState) -> bool {
    s.max_multiplier().is_some_and(|m| m <= 1.0)
}

/// One speed: continue from `last`, or leave the branch. Returns the point and the new last
/// stable orbit (if one was found).
fn step(
    design: &PreparedDesign,
    red: &std::sync::Arc<ReducedModel>,
    rpm: f64,
    settings: &RunSettings,
    last: Option<&Stable>,
) -> (BranchPoint, Option<Stable>) {
    let keep =
        |s: &super::nonlinear::NonlinearSteady| Some((red.clone(), s.z0.clone(), s.state.dmf.rms));
    let continued = last.map(|(m, z, _)| {
        let start = red.transfer_from(m, z);
        nonlinear_steady_state(red, &design.modes, rpm, settings, Some(&start), false)
    });
    if let Some(Ok(s)) = &continued {
        if stable(&s.state) {
            return (
                BranchPoint {
                    state: Ok(s.state.clone()),
                    continued: true,
                    jumped: false,
                },
                keep(s),
            );
        }
    }
    // The branch is lost: where the gearbox goes from the last orbit, a transient of
    // `SETTLE_PERIODS` periods at this speed, then Newton from there.
    if let Some((m, z, rms)) = last {
        if let Ok(settled) = settle(red, &design.modes, rpm, settings, &red.transfer_from(m, z)) {
            if let Ok(s) =
                nonlinear_steady_state(red, &design.modes, rpm, settings, Some(&settled), false)
            {
                if stable(&s.state) {
                    let jumped = (s.state.dmf.rms - rms).abs()
                        > DIFFERENT * rms.abs().max(s.state.dmf.rms.abs());
                    return (
                        BranchPoint {
                            state: Ok(s.state.clone()),
                            continued: false,
                            jumped,
                        },
                        keep(&s),
                    );
                }
            }
        }
    }
    // The first speed, or nothing stable near the last orbit: from the linear mesh's solution.
    let fresh = nonlinear_steady_state(red, &design.modes, rpm, settings, None, false);
    match (fresh, continued) {
        (Ok(s), _) if stable(&s.state) => {
            let jumped = last.is_some_and(|(_, _, rms)| {
                (s.state.dmf.rms - rms).abs() > DIFFERENT * rms.abs().max(s.state.dmf.rms.abs())
            });
            (
                BranchPoint {
                    state: Ok(s.state.clone()),
                    continued: false,
                    jumped,
                },
                keep(&s),
            )
        }
        // No stable orbit: report the continued one where it converged (unstable), else the
        // fresh one, else the error.
        (fresh, Some(Ok(c))) => {
            let _ = fresh;
            (
                BranchPoint {
                    state: Ok(c.state),
                    continued: true,
                    jumped: false,
                },
                None,
            )
        }
        (fresh, _) => (
            BranchPoint {
                state: fresh.map(|s| s.state),
                continued: false,
                jumped: false,
            },
            None,
        ),
    }
}

/// The speeds where the up and down branches hold two different stable steady states (the
/// hysteresis bands), as ranges of consecutive speed indices (first, last).
pub fn hysteresis_bands(up: &[BranchPoint], down: &[BranchPoint]) -> Vec<(usize, usize)> {
    let both: Vec<bool> = up
        .iter()
        .zip(down)
        .map(|(u, d)| match (&u.state, &d.state) {
            (Ok(a), Ok(b)) if stable(a) && stable(b) => {
                (a.dmf.rms - b.dmf.rms).abs() > DIFFERENT * a.dmf.rms.abs().max(b.dmf.rms.abs())
            }
            _ => false,
        })
        .collect();
    let mut bands = Vec::new();
    let mut start = None;
    for (i, &b) in both.iter().enumerate() {
        match (b, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                bands.push((s, i - 1));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        bands.push((s, both.len() - 1));
    }
    bands
}
