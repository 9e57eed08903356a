//! Pseudo-arclength continuation of a nonlinear periodic orbit over speed, through its turning
//! points (docs/nonlinear.md).
//!
//! The sweep's continuation ([`super::continuation::follow`]) holds the speed fixed and solves
//! for the orbit; at a turning point (a fold: a Floquet multiplier through +1) the orbit it
//! follows ends and the sweep jumps to another one. Here the speed is an unknown too: the orbits
//! are the curve G(u) = P(z; Ω) − z = 0 of u = (z, Ω), followed by its arclength. Each step
//! predicts along the tangent τ (the null vector of DG = [DP − I, ∂P/∂Ω]) and corrects by
//! Newton's method on G = 0 together with τᵀ(u − u_pred) = 0; that system stays regular at a
//! fold, where DP − I alone is singular. The speed's direction along the curve reverses at each
//! fold, and there the orbit's stability changes: the curve carries the unstable branch that
//! joins the two stable ones of a hysteresis band.
//!
//! The curve is traced on the reduced model and Floquet grid of the speed it starts from, with
//! the grid's step counts held and its step lengths scaled with the speed (so that P is smooth
//! in Ω), and its points are measured on that grid; the sweep's own states are measured on the
//! finer grid, so the two differ by the Floquet grid's error (a few tenths of a percent).

use nalgebra::{DMatrix, DVector};

use super::grid::PeriodGrid;
use super::newmark::SimError;
use super::nonlinear::{measure, orbit, NonlinearPeriod};
use super::periodic::margin;
use super::reduced::ReducedModel;
use super::response::{RunSettings, SteadyState};
use super::sweep::PreparedDesign;
use crate::sim::floquet::{multipliers, FloquetError};
use crate::units::rpm_to_rad_s;

/// One orbit on the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// The orbit measured on the curve's grid, its Floquet margin included.
    pub state: SteadyState,
    /// Its block state at the start of the period (reduced model and step counts of the
    /// trace's start speed).
    pub z0: Vec<f64>,
}

impl CurvePoint {
    /// True where the orbit is stable (largest multiplier without the rigid rotation ≤ 1).
    pub fn is_stable(&self) -> bool {
        self.state.max_multiplier().is_some_and(|m| m <= 1.0)
    }
}

/// A turning point of the curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fold {
    /// Speed at the turn, rpm (the vertex of the parabola through the three points around it).
    pub speed_rpm: f64,
    /// DMF RMS there, N (interpolated).
    pub dmf_rms: f64,
}

/// Why a trace ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceEnd {
    /// The curve left the speed window asked for.
    LeftWindow,
    /// The step length fell below its minimum (the corrector failed there).
    StepTooSmall,
    /// The most points allowed ([`MAX_POINTS`] for [`trace`]) were taken.
    MaxPoints,
}

/// A traced piece of the solution curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Its orbits in the order of the curve.
    pub points: Vec<CurvePoint>,
    /// Its turning points, in the order met.
    pub folds: Vec<Fold>,
    /// Why it ended.
    pub end: TraceEnd,
}

/// Points a trace may take.
pub const MAX_POINTS: usize = 160;
/// Corrector iterations per step.
const CORRECTOR_ITERATIONS: usize = 12;
/// Relative residual at which a corrected point is on the curve.
const TOLERANCE: f64 = 1e-9;
/// Step lengths (scaled units: one speed step of the sweep, or a change of the orbit as large
/// as its start).
const STEP_START: f64 = 0.5;
const STEP_MIN: f64 = 1e-3;
const STEP_MAX: f64 = 3.0;

/// The curve through the orbit `z0` (block state on the Floquet grid of the reduced model at
/// `start_rpm`), leaving it towards higher speeds where `upward`, until it leaves `window`
/// (rpm). `rpm_scale` (rpm) weighs speed against the orbit in the arclength: the sweep's speed
/// step.
pub fn trace(
    design: &PreparedDesign,
    settings: &RunSettings,
    start_rpm: f64,
    z0: &[f64],
    upward: bool,
    window: (f64, f64),
    rpm_scale: f64,
) -> Result<Curve, SimError> {
    trace_limited(
        design,
        settings,
        (start_rpm, z0, upward),
        window,
        rpm_scale,
        (MAX_POINTS, TOLERANCE),
    )
}

/// [`trace`] from `(start_rpm, z0, upward)` that ends after `max_points` points, its points
/// corrected to the relative residual `tolerance`.
pub(crate) fn trace_limited(
    design: &PreparedDesign,
    settings: &RunSettings,
    (start_rpm, z0, upward): (f64, &[f64], bool),
    window: (f64, f64),
    rpm_scale: f64,
    (max_points, tolerance): (usize, f64),
) -> Result<Curve, SimError> {
    let red = design.reduced(settings, start_rpm)?;
    let steps = settings.steps_at(&design.modes, red.teeth_pinion, start_rpm);
    let n = z0.len();
    if n != red.len() {
        return Err(SimError::NoOrbit {
            iterations: 0,
            residual: f64::NAN,
        });
    }
    let z_scale = DVector::from_column_slice(z0).norm().max(1e-30);
    let mut t = Tracer {
        tolerance,
        red: &red,
        design,
        steps,
        z_scale,
        rpm_scale: rpm_scale.abs().max(1e-9),
        metric: [DVector::zeros(n), DVector::zeros(n)],
    };
    // The start, corrected at its speed by Newton's method at fixed speed (it is a stable orbit
    // of the sweep: DP − I is regular there).
    let start = orbit(&t.period(&t.grid(start_rpm)?)?, z0)?;
    let mut u = t.scaled(&start.z0, start_rpm);
    let mut jac = t.jacobian(&u)?;
    let first = t.point(&u, &jac)?;
    // The metric's rows: the mesh deflection over the static one, its rate over the static one
    // times the mesh frequency in rad/s.
    let x_static = (first.state.mean_force / red.mean_stiffness)
        .abs()
        .max(1e-12);
    let v_static = x_static * std::f64::consts::TAU / jac.period.grid().period;
    let row =
        |r: &[f64], scale: f64| DVector::from_iterator(n, r.iter().map(|c| c * z_scale / scale));
    t.metric = [
        row(red.basis().f(), x_static),
        row(red.velocity_row(), v_static),
    ];
    let mut tau = t.tangent(&jac, None, if upward { 1.0 } else { -1.0 })?;
    let mut points = vec![first];
    let mut arclength = vec![0.0];
    let mut folds = Vec::new();
    let mut h = STEP_START;
    let end = loop {
        if points.len() >= max_points {
            break TraceEnd::MaxPoints;
        }
        if h < STEP_MIN {
            break TraceEnd::StepTooSmall;
        }
        let predicted = &u + &tau * h;
        let Some(next) = t.correct(&predicted, &tau, &jac)? else {
            h *= 0.5;
            continue;
        };
        let (v, iterations) = next;
        let next_jac = t.jacobian(&v)?;
        let next_tau = t.tangent(&next_jac, Some(&tau), 0.0)?;
        // A step that turned the tangent too far is retaken shorter (it may have cut a fold).
        if next_tau.dot(&t.weigh(&tau)) < MIN_COSINE && h > STEP_MIN {
            h *= 0.5;
            continue;
        }
        let rpm = t.rpm(&v);
        let d = &v - &u;
        arclength.push(arclength[arclength.len() - 1] + d.dot(&t.weigh(&d)).sqrt());
        points.push(t.point(&v, &next_jac)?);
        // A turning point between the last two points: the speed's direction reversed.
        if tau[n] * next_tau[n] < 0.0 && points.len() >= 3 {
            let k = points.len();
            folds.push(fold_between(&points[k - 3..], &arclength[k - 3..]));
        }
        u = v;
        jac = next_jac;
        tau = next_tau;
        h = if iterations <= 4 {
            (h * 1.5).min(STEP_MAX)
        } else {
            h
        };
        if !(window.0..=window.1).contains(&rpm) {
            break TraceEnd::LeftWindow;
        }
    };
    Ok(Curve { points, folds, end })
}

/// The fold among three consecutive points (s, Ω): the vertex of the parabola through them.
fn fold_between(p: &[CurvePoint], s: &[f64]) -> Fold {
    let (s0, s1, s2) = (s[0], s[1], s[2]);
    let (w0, w1, w2) = (p[0].speed_rpm, p[1].speed_rpm, p[2].speed_rpm);
    let (f0, f1, f2) = (p[0].state.dmf.rms, p[1].state.dmf.rms, p[2].state.dmf.rms);
    // Divided differences of Ω(s).
    let d01 = (w1 - w0) / (s1 - s0);
    let d12 = (w2 - w1) / (s2 - s1);
    let c = (d12 - d01) / (s2 - s0);
    let vertex = if c.abs() > 0.0 {
        // dΩ/ds = d01 + c (2s − s0 − s1) = 0.
        ((s0 + s1) - d01 / c) * 0.5
    } else {
        s1
    };
    let v = vertex.clamp(s0, s2);
    let speed = w0 + d01 * (v - s0) + c * (v - s0) * (v - s1);
    let dmf = if v <= s1 {
        f0 + (f1 - f0) * (v - s0) / (s1 - s0)
    } else {
        f1 + (f2 - f1) * (v - s1) / (s2 - s1)
    };
    Fold {
        speed_rpm: speed,
        dmf_rms: dmf,
    }
}

/// The map and its derivatives on the fixed reduced model and step counts.
struct Tracer<'a> {
    /// Relative residual at which a corrected point is on the curve.
    tolerance: f64,
    red: &'a ReducedModel,
    design: &'a PreparedDesign,
    steps: usize,
    /// Scale of the orbit's block state.
    z_scale: f64,
    /// Scale of the speed, rpm.
    rpm_scale: f64,
    /// The rows that weigh the orbit's change in the arclength (scaled units): the mesh
    /// deflection and its rate, each over its static value. The block state itself would not
    /// do: its drivetrain rotation is nearly free (a multiplier near 1) and moves far with the
    /// speed, so steps measured in it would crawl.
    metric: [DVector<f64>; 2],
}

/// DG = [DP − I, ∂P/∂Ω] in scaled units at a point, and DP itself.
struct Jacobian<'r> {
    dg: DMatrix<f64>,
    monodromy: DMatrix<f64>,
    /// The period at the point (its grid measures the point).
    period: NonlinearPeriod<'r>,
}

/// Weight of the whole block state in the arclength metric, beside the two rows (it keeps the
/// metric positive definite).
const STATE_WEIGHT: f64 = 1e-6;
/// Smallest cosine between successive tangents (in the metric) a step may turn by.
const MIN_COSINE: f64 = 0.9;

/// The bordered matrix [DG; borderᵀ], factored.
fn bordered(
    jac: &Jacobian<'_>,
    border: &DVector<f64>,
) -> nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn> {
    let n = jac.dg.nrows();
    let mut a = DMatrix::<f64>::zeros(n + 1, n + 1);
    a.view_mut((0, 0), (n, n + 1)).copy_from(&jac.dg);
    a.row_mut(n).copy_from(&border.transpose());
    a.lu()
}

impl<'a> Tracer<'a> {
    /// W τ: the arclength metric applied to a scaled vector.
    fn weigh(&self, tau: &DVector<f64>) -> DVector<f64> {
        let n = tau.len() - 1;
        let mut out = tau * STATE_WEIGHT;
        out[n] = tau[n];
        for m in &self.metric {
            let c = m.dot(&tau.rows(0, n));
            for i in 0..n {
                out[i] += c * m[i];
            }
        }
        out
    }

    /// τ scaled to unit length in the metric.
    fn normalized(&self, tau: DVector<f64>) -> Result<DVector<f64>, SimError> {
        let norm = tau.dot(&self.weigh(&tau)).sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(FloquetError::Resonant.into());
        }
        Ok(tau / norm)
    }

    fn scaled(&self, z: &[f64], rpm: f64) -> DVector<f64> {
        let mut u = DVector::<f64>::zeros(z.len() + 1);
        for (i, x) in z.iter().enumerate() {
            u[i] = x / self.z_scale;
        }
        u[z.len()] = rpm / self.rpm_scale;
        u
    }

    fn rpm(&self, u: &DVector<f64>) -> f64 {
        u[u.len() - 1] * self.rpm_scale
    }

    fn state(&self, u: &DVector<f64>) -> Vec<f64> {
        u.rows(0, u.len() - 1)
            .iter()
            .map(|x| x * self.z_scale)
            .collect()
    }

    fn grid(&self, rpm: f64) -> Result<PeriodGrid, SimError> {
        super::response::check_speed(rpm)?;
        Ok(PeriodGrid::new(
            self.red.lookup(),
            rpm_to_rad_s(rpm),
            self.steps,
        ))
    }

    /// The unit tangent at `jac`: the null vector of DG, oriented along `previous` (or with its
    /// speed component of the sign of `sign` at the start).
    fn tangent(
        &self,
        jac: &Jacobian,
        previous: Option<&DVector<f64>>,
        sign: f64,
    ) -> Result<DVector<f64>, SimError> {
        let n = jac.dg.nrows();
        let border = match previous {
            Some(p) => self.weigh(p),
            // At the start: the speed component set, the orbit's change solved for.
            None => {
                let mut e = DVector::<f64>::zeros(n + 1);
                e[n] = 1.0;
                e
            }
        };
        let mut rhs = DVector::<f64>::zeros(n + 1);
        rhs[n] = 1.0;
        let solved = bordered(jac, &border).solve(&rhs);
        let tau = self.normalized(solved.ok_or(FloquetError::Resonant)?)?;
        let flip = match previous {
            Some(p) => tau.dot(&self.weigh(p)) < 0.0,
            None => tau[n] * sign < 0.0,
        };
        Ok(if flip { -tau } else { tau })
    }

    /// One period on `grid` with the trace's reduced model.
    fn period(&self, grid: &PeriodGrid) -> Result<NonlinearPeriod<'a>, SimError> {
        NonlinearPeriod::new(self.red, grid, self.red.backlash)
    }

    /// P(z; Ω) − z in scaled units, and its size relative to the state.
    fn residual(&self, u: &DVector<f64>) -> Result<(DVector<f64>, f64), SimError> {
        let z = self.state(u);
        let grid = self.grid(self.rpm(u))?;
        let p = self.period(&grid)?.map(&z)?;
        let r = DVector::from_iterator(z.len(), p.iter().zip(&z).map(|(a, b)| a - b));
        let scale = DVector::from_column_slice(&z)
            .norm()
            .max(DVector::from_column_slice(&p).norm())
            .max(f64::MIN_POSITIVE);
        let size = r.norm() / scale;
        if !size.is_finite() {
            return Err(SimError::NonFinite {
                t: grid.period,
                dof: None,
            });
        }
        Ok((r / self.z_scale, size))
    }

    /// DG at `u`: DP by the tangent run, ∂P/∂Ω by a central difference of two maps.
    fn jacobian(&self, u: &DVector<f64>) -> Result<Jacobian<'a>, SimError> {
        let z = self.state(u);
        let n = z.len();
        let rpm = self.rpm(u);
        let period = self.period(&self.grid(rpm)?)?;
        let mut monodromy = DMatrix::<f64>::identity(n, n);
        let mut y = z.clone();
        period.run(&mut y, Some(&mut monodromy), |_| {})?;
        let d = 1e-6 * rpm;
        let at = |w: f64| -> Result<Vec<f64>, SimError> { self.period(&self.grid(w)?)?.map(&z) };
        let (plus, minus) = (at(rpm + d)?, at(rpm - d)?);
        let mut dg = DMatrix::<f64>::zeros(n, n + 1);
        dg.view_mut((0, 0), (n, n))
            .copy_from(&(&monodromy - DMatrix::<f64>::identity(n, n)));
        for i in 0..n {
            // ∂P/∂Ω · rpm_scale / z_scale: the scaled speed's column.
            dg[(i, n)] = (plus[i] - minus[i]) / (2.0 * d) * self.rpm_scale / self.z_scale;
        }
        Ok(Jacobian {
            dg,
            monodromy,
            period,
        })
    }

    /// Newton's chord iteration from `predicted` on G = 0, τᵀ(u − predicted) = 0 with the
    /// Jacobian of the last point; the point and the iterations it took, or None.
    fn correct(
        &self,
        predicted: &DVector<f64>,
        tau: &DVector<f64>,
        jac: &Jacobian,
    ) -> Result<Option<(DVector<f64>, usize)>, SimError> {
        let n = tau.len() - 1;
        let w = self.weigh(tau);
        let lu = bordered(jac, &w);
        let mut u = predicted.clone();
        let mut last = f64::INFINITY;
        for it in 1..=CORRECTOR_ITERATIONS {
            let (r, size) = match self.residual(&u) {
                Ok(x) => x,
                Err(SimError::Cancelled) => return Err(SimError::Cancelled),
                Err(_) => return Ok(None),
            };
            if size <= self.tolerance {
                return Ok(Some((u, it - 1)));
            }
            if size > 0.9 * last {
                return Ok(None);
            }
            last = size;
            let mut rhs = DVector::<f64>::zeros(n + 1);
            rhs.rows_mut(0, n).copy_from(&r);
            rhs[n] = w.dot(&(&u - predicted));
            let Some(du) = lu.solve(&rhs) else {
                return Ok(None);
            };
            u -= du;
        }
        Ok(None)
    }

    /// The orbit at `u` measured on its grid, with its Floquet margin.
    fn point(&self, u: &DVector<f64>, jac: &Jacobian) -> Result<CurvePoint, SimError> {
        let rpm = self.rpm(u);
        let mu = multipliers(&jac.monodromy)?;
        let t = jac.period.grid().period;
        let m = margin(
            self.red,
            &self.design.modes,
            &jac.monodromy,
            &mu,
            (t, 1.0 / t),
            true,
        )?;
        let z0 = self.state(u);
        let mut z = z0.clone();
        let (state, _) = measure(&jac.period, &mut z, rpm, m, 0, false)?;
        Ok(CurvePoint {
            speed_rpm: rpm,
            state,
            z0,
        })
    }
}
