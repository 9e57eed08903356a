//! The periodic steady state directly, by shooting: the monodromy matrix Φ of one mesh period of
//! the reduced model, the periodic start z₀ = (I − Φ)⁻¹ c, and from Φ the Floquet multipliers.
//!
//! The time grid is the one the Newmark path uses ([`RunSettings::grid`]: a node at every
//! stiffness jump) and the integrator is the same average-acceleration rule, so a long Newmark
//! run of the reduced model converges to this solution; the full model differs from it only by
//! the modal truncation. Where the largest multiplier exceeds 1 the periodic system is
//! parametrically unstable: the status says so and the numbers describe an orbit the system
//! leaves.
//!
//! # The stability margin
//!
//! The drivetrain can turn freely: its rigid-body rotation is a neutral motion, damped only by
//! the Rayleigh mass term of the shafts, and its multiplier (0.998 at 1,000 rpm, 0.9996 at
//! 5,000 rpm) is the largest at every stable speed while it says nothing of the parametric
//! stability. It is identified by its eigenvector (the one whose energy lies mostly in the
//! rigid rotation's coordinate) and left out; the margin is the largest remaining |μ|, its
//! growth rate ln|μ| / T, and the mode it belongs to, named from its eigenvector's energy shares
//! ([`ReducedModel::shares`]):
//!
//! - one mode j carries ≥ 70 % and μ is real: "2 × mode j", the principal parametric resonance
//!   (inside its tongue the two multipliers of a mode are real; outside they are a complex
//!   pair of equal modulus);
//! - the largest contributor j and another k with ≥ 1 % of the energy have f_j + f_k within
//!   3 % of a mesh harmonic h f_mesh (h ≥ 1): "mode j + mode k", a combination resonance (its
//!   Floquet mode couples the two; the lightly damped torsion mode can hold most of the energy);
//! - one mode carries ≥ 70 %: "mode j" (the least damped motion, no resonance);
//! - otherwise the two largest contributors: "modes j, k".

use nalgebra::Complex;

use super::grid::PeriodGrid;
use super::modes::Modes;
use super::newmark::SimError;
use super::reduced::{ModalCoordinate, ReducedModel};
use super::response::{
    check_speed, FloquetMargin, History, RunSettings, RunStatus, Sample, SteadyState, Window,
};
use crate::sim::floquet::{least_stable, multipliers};

/// Floquet analysis at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct FloquetResult {
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// Multipliers, largest modulus first (the rigid-body one included).
    pub multipliers: Vec<Complex<f64>>,
    /// The margin without the rigid-body rotation.
    pub margin: FloquetMargin,
}

impl FloquetResult {
    /// Largest modulus |μ| without the rigid-body rotation.
    pub fn max_modulus(&self) -> f64 {
        self.margin.max_multiplier
    }

    /// True where the periodic system is parametrically unstable (|μ| > 1).
    pub fn unstable(&self) -> bool {
        self.max_modulus() > 1.0
    }
}

/// The default time grid of `red` at `speed_rpm`.
pub fn default_grid(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
) -> PeriodGrid {
    settings.grid(modes, red.lookup(), red.teeth_pinion, speed_rpm)
}

/// The stability margin of the monodromy matrix `phi` (multipliers `mu`, largest first) of one
/// mesh period `period` (s) at mesh frequency `f_mesh` (Hz); `name`: name the least stable
/// mode from its eigenvector (otherwise its name is empty).
pub fn margin(
    red: &ReducedModel,
    modes: &Modes,
    phi: &nalgebra::DMatrix<f64>,
    mu: &[Complex<f64>],
    (period, f_mesh): (f64, f64),
    name: bool,
) -> Result<FloquetMargin, SimError> {
    let rigid = rigid_index(red, phi, mu, period)?;
    let rigid_multiplier = rigid.map(|i| mu[i].norm());
    let found = if name {
        least_stable(phi, mu, rigid.as_slice())?.map(|(_, m, x)| (m, Some(x)))
    } else {
        (0..mu.len())
            .find(|i| rigid != Some(*i))
            .map(|i| (mu[i], None))
    };
    Ok(match found {
        Some((m, x)) => {
            let max = m.norm();
            FloquetMargin {
                max_multiplier: max,
                growth_rate_per_s: max.ln() / period,
                mode: x.map_or_else(String::new, |x| {
                    name_floquet_mode(&red.shares(&x), m, modes, f_mesh)
                }),
                rigid_multiplier,
            }
        }
        None => FloquetMargin {
            max_multiplier: 0.0,
            growth_rate_per_s: f64::NEG_INFINITY,
            mode: String::new(),
            rigid_multiplier,
        },
    })
}

/// The index in `mu` of the drivetrain's rigid-body rotation, identified from the rigid-body
/// mode of the mean system: alone, its velocity decays as e^{−c_r t} (c_r = φ_rᵀ C φ_r), so
/// its multiplier over a period is e^{−c_r T} up to the weak damping coupling to the elastic
/// modes. The one real multiplier within 1e-4 of that is it; where there is none or more than
/// one, the candidates' eigenvectors decide (the one whose energy lies mostly, > 50 %, in the
/// rigid coordinate). `None` when the reduced model keeps no rigid velocity.
fn rigid_index(
    red: &ReducedModel,
    phi: &nalgebra::DMatrix<f64>,
    mu: &[Complex<f64>],
    period: f64,
) -> Result<Option<usize>, SimError> {
    let Some(&c_r) = red.rigid_decay.first() else {
        return Ok(None);
    };
    let target = (-c_r * period).exp();
    let near: Vec<usize> = (0..mu.len())
        .filter(|&i| mu[i].im == 0.0 && (mu[i].re - target).abs() <= 1e-4 * target)
        .collect();
    if let [i] = near.as_slice() {
        return Ok(Some(*i));
    }
    let candidates: Vec<usize> = if near.is_empty() {
        (0..mu.len().min(8)).collect()
    } else {
        near
    };
    for i in candidates {
        let x = crate::sim::floquet::eigenvector(phi, mu[i])?;
        let share = red
            .shares(&x)
            .iter()
            .find(|(c, _)| *c == ModalCoordinate::Rigid)
            .map_or(0.0, |s| s.1);
        if share > 0.5 {
            return Ok(Some(i));
        }
    }
    Ok(None)
}

/// The name of a Floquet mode from its energy shares (see the module documentation).
fn name_floquet_mode(
    shares: &[(ModalCoordinate, f64)],
    mu: Complex<f64>,
    modes: &Modes,
    f_mesh: f64,
) -> String {
    let elastic: Vec<(usize, f64)> = shares
        .iter()
        .filter_map(|&(c, s)| match c {
            ModalCoordinate::Mode(j) => Some((j, s)),
            ModalCoordinate::Rigid => None,
        })
        .collect();
    let Some(&(j, s1)) = elastic.first() else {
        return "rigid rotation".into();
    };
    let freq = |j: usize| modes.elastic.get(j - 1).map_or(0.0, |m| m.frequency_hz);
    // A partner k (≥ 1 % of the energy) with f_j + f_k within 3 % of a mesh harmonic.
    let partner = elastic[1..]
        .iter()
        .take_while(|&&(_, s)| s >= 0.01)
        .map(|&(k, _)| {
            let r = (freq(j) + freq(k)) / f_mesh;
            (k, (r - r.round()).abs(), r.round())
        })
        .filter(|&(_, off, h)| h >= 1.0 && off < 0.03)
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if s1 >= 0.7 && mu.im == 0.0 {
        return format!("2 × mode {j}");
    }
    if let Some((k, _, _)) = partner {
        let (a, b) = (j.min(k), j.max(k));
        return format!("mode {a} + mode {b}");
    }
    match elastic.get(1) {
        Some(&(k, _)) if s1 < 0.7 => format!("modes {j}, {k}"),
        _ => format!("mode {j}"),
    }
}

/// The Floquet multipliers of the reduced model at `speed_rpm` on the default grid.
pub fn floquet(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
) -> Result<FloquetResult, SimError> {
    check_speed(speed_rpm)?;
    floquet_on(
        red,
        modes,
        speed_rpm,
        &default_grid(red, modes, speed_rpm, settings),
    )
}

/// The Floquet multipliers of the reduced model at `speed_rpm` on `grid`.
pub fn floquet_on(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    grid: &PeriodGrid,
) -> Result<FloquetResult, SimError> {
    let map = red.period_map(grid)?;
    let phi = map.monodromy()?;
    let (mu, margin) = multipliers_on(red, modes, &phi, grid, true)?;
    Ok(FloquetResult {
        speed_rpm,
        multipliers: mu,
        margin,
    })
}

/// The multipliers of the monodromy matrix `phi` of one period of `grid`, largest first, and
/// their stability margin (the least stable mode named when `name`).
fn multipliers_on(
    red: &ReducedModel,
    modes: &Modes,
    phi: &nalgebra::DMatrix<f64>,
    grid: &PeriodGrid,
    name: bool,
) -> Result<(Vec<Complex<f64>>, FloquetMargin), SimError> {
    let mu = multipliers(phi)?;
    let m = margin(red, modes, phi, &mu, (grid.period, 1.0 / grid.period), name)?;
    Ok((mu, m))
}

/// The periodic steady state of the reduced model at `speed_rpm` by the default rule, measured
/// over one mesh period (`record` keeps its time history): the Floquet multipliers on the
/// default grid, the orbit on a grid `settings.refinement` times finer.
pub fn periodic_steady_state(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
    record: bool,
) -> Result<(SteadyState, Option<History>), SimError> {
    check_speed(speed_rpm)?;
    let grid = default_grid(red, modes, speed_rpm, settings);
    orbit_on(
        red,
        modes,
        speed_rpm,
        &grid,
        (settings.refinement, settings.name_floquet_modes),
        record,
    )
}

/// The periodic steady state of the reduced model at `speed_rpm`: the monodromy matrix and the
/// Floquet multipliers on `grid`, the orbit on `grid.refined(refinement)` (found with the
/// coarse monodromy as its Jacobian, [`crate::sim::floquet::PeriodMap::periodic_start_with`];
/// refinement 1 solves it on `grid` directly). A convergence study passes refined grids.
pub fn periodic_steady_state_on(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    grid: &PeriodGrid,
    refinement: usize,
    record: bool,
) -> Result<(SteadyState, Option<History>), SimError> {
    orbit_on(red, modes, speed_rpm, grid, (refinement, true), record)
}

/// [`periodic_steady_state_on`], the least stable Floquet mode named when `name`.
fn orbit_on(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    grid: &PeriodGrid,
    (refinement, name): (usize, bool),
    record: bool,
) -> Result<(SteadyState, Option<History>), SimError> {
    let coarse = red.period_map(grid)?;
    let (mut z, phi, fine_grid) = if refinement <= 1 {
        let (z, phi) = coarse.periodic_start()?;
        (z, phi, grid.clone())
    } else {
        let phi = coarse.monodromy()?;
        let n = phi.nrows();
        let lu = (nalgebra::DMatrix::<f64>::identity(n, n) - &phi).lu();
        // The coarse periodic solution is the first guess.
        let mut c = vec![0.0; n];
        coarse.run(&mut c, true, |_, _, _, _| {})?;
        let start = lu
            .solve(&nalgebra::DVector::from_vec(c))
            .ok_or(crate::sim::floquet::FloquetError::Resonant)?;
        let fine_grid = grid.refined(refinement);
        let fine = red.period_map(&fine_grid)?;
        let (z, _) = fine.periodic_start_with(
            &lu,
            start.iter().copied().collect(),
            FINE_ORBIT_TOLERANCE,
            FINE_ORBIT_ITERATIONS,
        )?;
        (z, phi, fine_grid)
    };
    let (_, margin) = multipliers_on(red, modes, &phi, grid, name)?;
    let map = red.period_map(&fine_grid)?;
    let mut h = record.then(|| History::new(red.channels()));
    let w = measure_period(red, &fine_grid, &map, &mut z, 0, h.as_mut())?;
    Ok((orbit_state(speed_rpm, &fine_grid, &w, margin, None), h))
}

/// The steady state of a periodic orbit measured over one period `w` of `grid`, stable or not
/// by its Floquet `margin` (`contact`: the nonlinear mesh's summary).
pub(crate) fn orbit_state(
    speed_rpm: f64,
    grid: &PeriodGrid,
    w: &Window,
    margin: FloquetMargin,
    contact: Option<super::response::ContactSummary>,
) -> SteadyState {
    SteadyState {
        speed_rpm,
        status: if margin.max_multiplier > 1.0 {
            RunStatus::Unstable
        } else {
            RunStatus::Converged
        },
        steps_per_period: grid.steps(),
        periods: 1,
        window_periods: 1,
        mean_force: w.force.mean(),
        dmf: w.force.amplitude(),
        accel: w.channel_amplitudes(),
        separated_steps: w.separated,
        window_steps: w.steps,
        floquet: Some(margin),
        contact,
    }
}

/// Relative residual at which the fine orbit counts as periodic: against 1e-11, no output of
/// the default sweep moves by more than 1.4e-6 relative (the accuracy asked is 2e-3).
const FINE_ORBIT_TOLERANCE: f64 = 1e-8;
/// Iterations allowed for the fine orbit.
const FINE_ORBIT_ITERATIONS: usize = 40;

/// Steps one period of `map` from `z` (forced) and measures it; `period_index` places it in
/// time for `history`.
fn measure_period(
    red: &ReducedModel,
    grid: &PeriodGrid,
    map: &crate::sim::floquet::PeriodMap<'_>,
    z: &mut [f64],
    period_index: u64,
    mut history: Option<&mut History>,
) -> Result<Window, SimError> {
    let mut w = Window::new(red.channels());
    let mut a = vec![0.0; red.channels()];
    let mut bad = None;
    map.run(z, true, |p, i, z, fy| {
        let seg = &map.segments()[p];
        let k = grid.stiffness(red.lookup(), p, i);
        let s = red.sample(z, fy, k);
        red.accelerations(z, fy, seg.kappa(i), &mut a);
        if !(s.force.is_finite() && a.iter().all(|x| x.is_finite())) {
            bad.get_or_insert(grid.time(period_index, p, i));
        }
        let sample = Sample {
            force: s.force,
            separated: s.force < 0.0,
            channels: &a,
        };
        if i == 0 {
            w.start(&sample);
        } else {
            w.step(seg.dt(), &sample);
        }
        if let Some(h) = history.as_deref_mut() {
            h.push(grid.time(period_index, p, i), s.delta, k, s.force, &a);
        }
    })?;
    if let Some(t) = bad {
        return Err(SimError::NonFinite { t, dof: None });
    }
    Ok(w)
}

/// A transient run of the reduced model from the static state over `periods` mesh periods on
/// `grid`, every node recorded (the cross-check of the shooting solution and of the reduction).
pub fn reduced_transient(
    red: &ReducedModel,
    grid: &PeriodGrid,
    periods: usize,
) -> Result<History, SimError> {
    let map = red.period_map(grid)?;
    let mut z = red.static_z().to_vec();
    let mut h = History::new(red.channels());
    for p in 0..periods {
        measure_period(red, grid, &map, &mut z, p as u64, Some(&mut h))?;
    }
    Ok(h)
}
