//! The periodic steady state directly, by shooting: the monodromy matrix Φ of one mesh period of
//! the reduced model, the periodic start z₀ = (I − Φ)⁻¹ c, and from Φ the Floquet multipliers.
//!
//! The time grid is the one the Newmark path uses (N steps per mesh period, [`RunSettings::steps_at`])
//! and the integrator is the same average-acceleration rule, so a long Newmark run of the
//! reduced model converges to this solution; the full model differs from it only by the modal
//! truncation. Where the largest multiplier exceeds 1 the periodic system is parametrically
//! unstable: the status says so and the numbers describe an orbit the system leaves.

use nalgebra::Complex;

use super::modes::Modes;
use super::newmark::SimError;
use super::reduced::ReducedModel;
use super::response::{check_speed, History, RunSettings, RunStatus, SteadyState, Window};
use crate::sim::floquet::multipliers;

/// Floquet analysis at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct FloquetResult {
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// Multipliers, largest modulus first.
    pub multipliers: Vec<Complex<f64>>,
}

impl FloquetResult {
    /// Largest modulus |μ|.
    pub fn max_modulus(&self) -> f64 {
        self.multipliers.first().map_or(0.0, |m| m.norm())
    }

    /// True where the periodic system is parametrically unstable (|μ| > 1).
    pub fn unstable(&self) -> bool {
        self.max_modulus() > 1.0
    }
}

/// Time step and steps per mesh period at `speed_rpm`.
fn grid(red: &ReducedModel, modes: &Modes, speed_rpm: f64, settings: &RunSettings) -> (f64, usize) {
    let steps = settings.steps_at(modes, red.teeth_pinion, speed_rpm);
    let omega = crate::units::rpm_to_rad_s(speed_rpm);
    let period = 2.0 * std::f64::consts::PI / (omega * f64::from(red.teeth_pinion));
    (period / steps as f64, steps)
}

/// The Floquet multipliers of the reduced model at `speed_rpm`.
pub fn floquet(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
) -> Result<FloquetResult, SimError> {
    check_speed(speed_rpm)?;
    let (dt, steps) = grid(red, modes, speed_rpm, settings);
    let (kappa, _) = red.kappa(speed_rpm, steps);
    let stepper = red.stepper(dt)?;
    let phi = stepper.monodromy(&kappa)?;
    Ok(FloquetResult {
        speed_rpm,
        multipliers: multipliers(&phi)?,
    })
}

/// The periodic steady state of the reduced model at `speed_rpm`, measured over one mesh period
/// (`record` keeps its time history).
pub fn periodic_steady_state(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
    record: bool,
) -> Result<(SteadyState, Option<History>), SimError> {
    check_speed(speed_rpm)?;
    let (dt, steps) = grid(red, modes, speed_rpm, settings);
    let (kappa, k) = red.kappa(speed_rpm, steps);
    let stepper = red.stepper(dt)?;
    let (mut z, phi) = stepper.periodic_start(&kappa)?;
    let mu = multipliers(&phi)?;
    let max_mu = mu.first().map_or(0.0, |m| m.norm());
    let mut fy = red.modal_deflection(&z);
    let mut w = Window::new();
    let mut h = record.then(History::default);
    for i in 0..steps {
        let i1 = (i + 1) % steps;
        fy = stepper.step(&mut z, fy, kappa[i], kappa[i1], true)?;
        let s = red.sample(&z, fy, k[i1]);
        let a = red.accelerations(&z, fy, kappa[i1]);
        if !(s.force.is_finite() && a.iter().flatten().all(|x| x.is_finite())) {
            return Err(SimError::NonFinite {
                t: dt * (i + 1) as f64,
                dof: 0,
            });
        }
        w.push(s.force, s.force < 0.0, a);
        if let Some(h) = h.as_mut() {
            h.push(dt * (i + 1) as f64, s.delta, s.stiffness, s.force, a);
        }
    }
    let status = if max_mu > 1.0 {
        RunStatus::Unstable
    } else {
        RunStatus::Converged
    };
    Ok((
        SteadyState {
            speed_rpm,
            status,
            steps_per_period: steps,
            periods: 1,
            window_periods: 1,
            mean_force: w.force.mean(),
            dmf: w.force.amplitude(),
            accel: w.accel.map(|a| a.map(|x| x.amplitude())),
            separated_steps: w.separated,
            window_steps: steps,
            max_multiplier: Some(max_mu),
        },
        h,
    ))
}

/// A transient run of the reduced model from the static state over `periods` mesh periods,
/// every step recorded (the cross-check of the shooting solution and of the reduction).
pub fn reduced_transient(
    red: &ReducedModel,
    modes: &Modes,
    speed_rpm: f64,
    settings: &RunSettings,
    periods: usize,
) -> Result<History, SimError> {
    check_speed(speed_rpm)?;
    let (dt, steps) = grid(red, modes, speed_rpm, settings);
    let (kappa, k) = red.kappa(speed_rpm, steps);
    let stepper = red.stepper(dt)?;
    let mut z = red.static_z().to_vec();
    let mut fy = red.modal_deflection(&z);
    let mut h = History::default();
    for p in 0..periods {
        for i in 0..steps {
            let i1 = (i + 1) % steps;
            fy = stepper.step(&mut z, fy, kappa[i], kappa[i1], true)?;
            let s = red.sample(&z, fy, k[i1]);
            let a = red.accelerations(&z, fy, kappa[i1]);
            let t = dt * (p * steps + i + 1) as f64;
            h.push(t, s.delta, s.stiffness, s.force, a);
        }
    }
    Ok(h)
}
