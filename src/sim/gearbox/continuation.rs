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
//! where that lands (then, failing that, from the linear mesh's solution); a stable orbit found
//! that differs from the branch's, the response has jumped between these two speeds. Neither
//! found, no stable period-1 orbit exists here: the point is reported with the unstable orbit
//! (or the reason none was found), and the next speed continues from that unstable orbit.
//!
//! Fixed-speed Newton can also step over a fold without failing, onto the stable orbit of the
//! branch beyond it; a step where the contact regime changes, and every jump flagged, is
//! therefore checked against the curve of orbits between its two speeds (`check_fold`).
//!
//! Where the up and down branches give two different stable orbits at one speed, both coexist:
//! the hysteresis band is the set of such speeds, bounded by the jump-up and jump-down speeds.

use super::newmark::SimError;
use super::nonlinear::{nonlinear_steady_state, nonlinear_steady_state_from, NonlinearSteady};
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
    /// Where no stable periodic orbit was found: the long run from the static state that
    /// classifies the response (period-n or not periodic) and measures it.
    pub long_run: Option<super::nonlinear::LongRun>,
    /// The orbit's block state at the start of the period (on the Floquet grid of this
    /// speed's reduced model); empty where none was found.
    pub z0: Vec<f64>,
}

impl BranchPoint {
    /// A point without a steady state: `e` says why.
    fn failed(e: SimError) -> Self {
        Self {
            state: Err(e),
            continued: false,
            jumped: false,
            long_run: None,
            z0: Vec::new(),
        }
    }

    /// True where the point is a stable periodic orbit.
    pub fn is_stable(&self) -> bool {
        self.state.as_ref().is_ok_and(stable)
    }
}

/// Relative difference of DMF RMS above which two stable orbits at one speed are different
/// steady states (coexisting, or the two sides of a jump).
pub const DIFFERENT: f64 = 0.01;

/// The relative change of DMF RMS from the last stable orbit (another speed) above which a new
/// orbit found past a turning point counts as a jump.
pub const JUMP_ACROSS_SPEEDS: f64 = 0.1;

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
    follow_with(design, speeds, settings, branch, cancelled, visit, true)
}

/// [`follow`], with the fold checks of its steps (`check_folds`) or without them: the orbits
/// are the same either way, only the jump flags of steps over a fold differ.
pub fn follow_with(
    design: &PreparedDesign,
    speeds: &[f64],
    settings: &RunSettings,
    branch: Branch,
    cancelled: &dyn Fn() -> bool,
    visit: &mut dyn FnMut(usize, &BranchPoint),
    check_folds: bool,
) -> Vec<BranchPoint> {
    let order: Vec<usize> = match branch {
        Branch::Up => (0..speeds.len()).collect(),
        Branch::Down => (0..speeds.len()).rev().collect(),
    };
    let mut out: Vec<Option<BranchPoint>> = vec![None; speeds.len()];
    // The last orbit found (stable or not) and the DMF RMS of the last stable one.
    let mut last: Option<Last> = None;
    for i in order {
        let rpm = speeds[i];
        // The previous speed's orbit, where it was stable: the start of the fold check.
        let before = last
            .as_ref()
            .filter(|l| check_folds && l.stable)
            .map(|l| Before {
                rpm: l.rpm,
                z0: l.z0.clone(),
                regime: l.regime,
                dmf_rms: l.stable_rms.unwrap_or(f64::NAN),
            });
        let point = if cancelled() {
            BranchPoint::failed(SimError::Cancelled)
        } else {
            match design.reduced(settings, rpm) {
                Err(e) => BranchPoint::failed(e),
                Ok(red) => {
                    let mut p = step(design, &red, rpm, settings, &mut last);
                    if let (Ok(_), Some(l)) = (&p.state, &last) {
                        p.z0.clone_from(&l.z0);
                    }
                    if let Some(b) = before.as_ref().filter(|_| !cancelled()) {
                        check_fold(design, settings, b, rpm, &mut p);
                    }
                    p
                }
            }
        };
        visit(i, &point);
        out[i] = Some(point);
    }
    out.into_iter()
        .map(|p| p.unwrap_or_else(|| BranchPoint::failed(SimError::Cancelled)))
        .collect()
}

/// What a branch carries from one speed to the next.
struct Last {
    /// The reduced model of the last orbit found.
    model: std::sync::Arc<ReducedModel>,
    /// Its block state at the start of the period.
    z0: Vec<f64>,
    /// Its orbit on the measuring grid less `z0` ([`NonlinearSteady::fine_offset`]).
    fine_offset: Vec<f64>,
    /// The orbit before it on the same model: its speed and fine offset.
    earlier: Option<(f64, Vec<f64>)>,
    /// Its speed, rpm.
    rpm: f64,
    /// Whether it is stable.
    stable: bool,
    /// Its contact regime.
    regime: Regime,
    /// DMF RMS of the last stable orbit, N.
    stable_rms: Option<f64>,
}

/// The previous speed's stable orbit, where the fold check starts.
struct Before {
    rpm: f64,
    z0: Vec<f64>,
    regime: Regime,
    /// Its DMF RMS on the measuring grid, N.
    dmf_rms: f64,
}

/// Whether the teeth separate on an orbit, and whether they strike the back flank.
type Regime = (bool, bool);

fn regime(s: &SteadyState) -> Regime {
    s.contact.as_ref().map_or((false, false), |c| {
        (c.free_fraction > 0.0, c.back_fraction > 0.0)
    })
}

/// Points a fold check may trace (one speed step takes a handful).
const CHECK_POINTS: usize = 24;

/// Relative residual of a fold check's points (it looks for the curve's turns, not for its
/// orbits to round-off).
const CHECK_TOLERANCE: f64 = 1e-6;

/// Relative difference of DMF RMS within which a point's orbit is the one the curve from the
/// previous speed reaches, beside twice the coarse and the measuring grids' difference at the
/// curve's start (the curve is measured on the coarse Floquet grid of its start, up to a few
/// per cent off near a resonance with contact loss, and interpolated linearly between its
/// points, which are up to a few rpm apart on a steep flank).
const SAME_ON_CURVE: f64 = 0.03;

/// Checks the step from the stable orbit `before` to the stable point `p` at `rpm` against
/// the curve of orbits between the two speeds, traced by pseudo-arclength
/// ([`super::arclength`]). Fixed-speed Newton can step over a fold without failing: past the
/// fold it converges to the orbit of the branch beyond, a stable orbit as well, and the step
/// looks continued. A fold sits only where the teeth separate (the mesh is linear while they
/// touch), and the branches a jump joins differ in how they separate, so a continued step is
/// checked where the contact regime changes between its two ends (separation or back-side
/// impacts begin or end): the curve turning on the way (or leaving behind the start, a turn
/// within its first step), or passing `rpm` on another orbit than `p`'s, the step is a jump. A
/// step whose two ends have the same regime is not checked (a fold between two separating
/// orbits goes unflagged there unless Newton fails). A flagged jump is checked too (Newton also
/// loses an orbit where it only stalls, near grazing): the curve passing to `rpm` without
/// turning, stable there and on `p`'s orbit, there was no jump. A check whose trace fails or
/// runs out of points leaves the point as it is.
fn check_fold(
    design: &PreparedDesign,
    settings: &RunSettings,
    before: &Before,
    rpm: f64,
    p: &mut BranchPoint,
) {
    let Ok(now) = &p.state else { return };
    if !stable(now) || before.z0.is_empty() {
        return;
    }
    let continued = p.continued && !p.jumped;
    if continued && regime(now) == before.regime {
        return;
    }
    if !continued && !p.jumped {
        return;
    }
    let gap = (rpm - before.rpm).abs();
    let upward = rpm > before.rpm;
    let window = if upward {
        (before.rpm - gap, rpm)
    } else {
        (rpm, before.rpm + gap)
    };
    let Ok(curve) = super::arclength::trace_limited(
        design,
        settings,
        (before.rpm, &before.z0, upward),
        window,
        gap,
        (CHECK_POINTS, CHECK_TOLERANCE),
    ) else {
        return;
    };
    // A turn: one the trace located, or one within its first step (the curve left the window
    // behind its start, which a fold needs three points to be located by).
    let behind = curve.points.last().is_some_and(|q| {
        if upward {
            q.speed_rpm < before.rpm
        } else {
            q.speed_rpm > before.rpm
        }
    });
    if !curve.folds.is_empty() || behind {
        p.jumped = true;
        p.continued = false;
        return;
    }
    if curve.end != super::arclength::TraceEnd::LeftWindow {
        return;
    }
    // The curve passed `rpm` without turning: is `p`'s orbit where it passed (its DMF RMS
    // interpolated in speed between the two points either side, within the interpolation's
    // error and twice the grids' difference at the start: the curve is measured on the coarse
    // grid, `p` on the measuring one), and is the curve stable there?
    let grid = curve
        .points
        .first()
        .map(|q| (q.state.dmf.rms - before.dmf_rms).abs() / before.dmf_rms.abs())
        .filter(|d| d.is_finite())
        .unwrap_or(0.0);
    let tolerance = SAME_ON_CURVE + 2.0 * grid;
    let reached = curve.points.windows(2).find_map(|w| {
        let (a, b) = (&w[0], &w[1]);
        let (lo, hi) = (a.speed_rpm.min(b.speed_rpm), a.speed_rpm.max(b.speed_rpm));
        (lo <= rpm && rpm <= hi && hi > lo).then(|| {
            let t = (rpm - a.speed_rpm) / (b.speed_rpm - a.speed_rpm);
            let r = a.state.dmf.rms + t * (b.state.dmf.rms - a.state.dmf.rms);
            let same = (r - now.dmf.rms).abs() <= tolerance * r.abs().max(now.dmf.rms.abs());
            (same, a.is_stable() && b.is_stable())
        })
    });
    match reached {
        // Continued to another orbit than the curve's: the step left the branch (the curve
        // turns or loses stability further on).
        Some((false, _)) if continued => {
            p.jumped = true;
            p.continued = false;
        }
        // A flagged jump to the stable orbit the curve reaches: no jump.
        Some((true, true)) if !continued => p.jumped = false,
        _ => {}
    }
}

/// Where the measuring grid's chord iteration starts at `rpm`, as an offset from the coarse
/// orbit, on `last`'s model: the last orbit's offset, extrapolated in speed through the one
/// before where there is one (the grid's error grows and shrinks with the orbit; the step
/// counts may differ by one or two between the speeds, which changes it by a few per cent).
fn predicted_offset(last: &Last, rpm: f64) -> Vec<f64> {
    let o1 = &last.fine_offset;
    match &last.earlier {
        Some((r0, o0))
            if o0.len() == o1.len()
                && (last.rpm - r0).abs() > 0.0
                && (rpm - last.rpm).abs() <= 2.0 * (last.rpm - r0).abs() =>
        {
            let t = (rpm - last.rpm) / (last.rpm - r0);
            o1.iter().zip(o0).map(|(a, b)| a + t * (a - b)).collect()
        }
        _ => o1.clone(),
    }
}

/// Mesh periods a lost branch's state is integrated before Newton starts again from it.
pub const SETTLE_PERIODS: usize = 150;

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

fn differs(a: f64, b: f64) -> bool {
    (a - b).abs() > DIFFERENT * a.abs().max(b.abs())
}

/// One speed. The orbit of the previous speed is continued; where that orbit is stable, the
/// branch holds. Where it is not (or Newton found none near it), the transient from it is
/// followed for [`SETTLE_PERIODS`] periods and Newton starts again from there, then from the
/// linear solution. A stable orbit found that differs
/// from the last stable one is a jump. None found: the unstable orbit is reported (and
/// followed to the next speed).
fn step(
    design: &PreparedDesign,
    red: &std::sync::Arc<ReducedModel>,
    rpm: f64,
    settings: &RunSettings,
    last: &mut Option<Last>,
) -> BranchPoint {
    let modes = &design.modes;
    let stable_rms = last.as_ref().and_then(|l| l.stable_rms);
    // `continued`: the orbit is the last one's, continued (the fine offsets of the two then
    // belong to one orbit, and the next speed may extrapolate through both).
    let remember = |s: &NonlinearSteady, last: &mut Option<Last>, continued: bool| {
        let st = stable(&s.state);
        let earlier = last
            .take()
            .filter(|l| continued && std::sync::Arc::ptr_eq(&l.model, red))
            .map(|l| (l.rpm, l.fine_offset));
        *last = Some(Last {
            model: red.clone(),
            z0: s.z0.clone(),
            fine_offset: s.fine_offset.clone(),
            earlier,
            rpm,
            stable: st,
            regime: regime(&s.state),
            stable_rms: if st {
                Some(s.state.dmf.rms)
            } else {
                stable_rms
            },
        });
    };
    let continued = last.as_ref().map(|l| {
        let start = red.transfer_from(&l.model, &l.z0);
        let offset = std::sync::Arc::ptr_eq(&l.model, red).then(|| predicted_offset(l, rpm));
        nonlinear_steady_state_from(
            red,
            modes,
            rpm,
            settings,
            (Some(&start), offset.as_deref()),
            false,
        )
    });
    match &continued {
        Some(Ok(s)) if stable(&s.state) => {
            remember(s, last, true);
            return BranchPoint {
                state: Ok(s.state.clone()),
                continued: true,
                jumped: false,
                long_run: None,
                z0: Vec::new(),
            };
        }
        _ => {}
    }
    // The branch is lost here (or this is the first speed, or Newton lost the orbit): where
    // the gearbox goes from the last orbit, then the linear solution.
    let mut tried = Vec::new();
    // The transient starts from the previous speed's orbit: off this speed's unstable orbit by
    // the speed step, so it leaves it (started on it, the growth from round-off would take
    // thousands of periods).
    let from = last.as_ref().map(|l| red.transfer_from(&l.model, &l.z0));
    if let Some(z) = from {
        if let Ok(settled) = settle(red, modes, rpm, settings, &z) {
            tried.push(nonlinear_steady_state(
                red,
                modes,
                rpm,
                settings,
                Some(&settled),
                false,
            ));
        }
    }
    // The linear solution where the branch was stable until here or there is none yet (inside
    // a range without a stable orbit the transients above look for one).
    let searched = tried
        .iter()
        .any(|t| t.as_ref().is_ok_and(|s| stable(&s.state)));
    if !searched {
        tried.push(nonlinear_steady_state(
            red, modes, rpm, settings, None, false,
        ));
    }
    if let Some(Ok(s)) = tried
        .iter()
        .find(|t| t.as_ref().is_ok_and(|s| stable(&s.state)))
    {
        // A jump: another orbit than the branch's. Against this speed's continued orbit where
        // Newton found it (same speed); past a turning point (none found) against the last
        // stable one, a speed step or more away, with a wider margin for the change between
        // neighbouring speeds.
        let jumped = match &continued {
            Some(Ok(c)) => differs(c.state.dmf.rms, s.state.dmf.rms),
            _ => stable_rms.is_some_and(|r| {
                (r - s.state.dmf.rms).abs()
                    > JUMP_ACROSS_SPEEDS * r.abs().max(s.state.dmf.rms.abs())
            }),
        };
        remember(s, last, false);
        return BranchPoint {
            state: Ok(s.state.clone()),
            continued: false,
            jumped,
            long_run: None,
            z0: Vec::new(),
        };
    }
    // No stable orbit: the continued one (unstable) where Newton found it, else any orbit
    // found, else the reason.
    let (found, from_branch) = match continued {
        Some(Ok(c)) => (Ok(c), true),
        other => {
            // An orbit found from the transient or the linear solution, else why the branch's
            // own Newton failed, else why those did.
            let (ok, failed): (Vec<_>, Vec<_>) = tried.into_iter().partition(|t| t.is_ok());
            (
                ok.into_iter()
                    .next()
                    .or(other)
                    .or(failed.into_iter().next())
                    .unwrap_or(Err(SimError::NoOrbit {
                        iterations: 0,
                        residual: f64::NAN,
                    })),
                false,
            )
        }
    };
    match found {
        Ok(s) => {
            remember(&s, last, from_branch);
            BranchPoint {
                state: Ok(s.state),
                continued: from_branch,
                jumped: false,
                long_run: None,
                z0: Vec::new(),
            }
        }
        Err(e) => BranchPoint::failed(e),
    }
}

/// The speeds where the up and down branches hold two different stable steady states (the
/// hysteresis bands), as ranges of consecutive speed indices (first, last).
pub fn hysteresis_bands(up: &[BranchPoint], down: &[BranchPoint]) -> Vec<(usize, usize)> {
    let both: Vec<bool> = up
        .iter()
        .zip(down)
        .map(|(u, d)| match (&u.state, &d.state) {
            (Ok(a), Ok(b)) if stable(a) && stable(b) => differs(a.dmf.rms, b.dmf.rms),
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
