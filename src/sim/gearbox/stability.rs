//! The stability chart: the largest Floquet multiplier of the reduced model over pinion speed and
//! mesh damping ratio ζ_m. Where it exceeds 1 the periodic system is parametrically unstable.
//!
//! With the linear mesh the multipliers are those of the periodic system itself (they do not
//! depend on the load). With the nonlinear mesh they are those of the steady-state orbit that
//! the up-sweep follows at each ζ_m (continuation over speed, as in `sweep`), the saltation at
//! every contact event included: where the teeth stay in contact they are the linear ones.

use rayon::prelude::*;

use super::continuation::{follow_with, Branch};
use super::model::GearboxModel;
use super::newmark::SimError;
use super::periodic::floquet;
use super::response::RunSettings;
use super::spec::{ContactLaw, GearboxSpec};
use super::sweep::{PreparedDesign, ReducedModels};
use crate::sim::geometry::GearPair;
use crate::sim::tvms::MeshStiffnessLookup;

/// The chart of one design.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityChart {
    /// Design name.
    pub name: String,
    /// Pinion speeds, rpm (columns).
    pub speeds_rpm: Vec<f64>,
    /// Mesh damping ratios (rows).
    pub zetas: Vec<f64>,
    /// Largest |μ| without the rigid-body rotation per (ζ row, speed column).
    pub max_multiplier: Vec<Vec<f64>>,
    /// The mode that Floquet multiplier belongs to, per (ζ row, speed column).
    pub mode: Vec<Vec<String>>,
    /// Mesh period at each speed, s (for growth rates).
    pub mesh_period_s: Vec<f64>,
    /// The contact law the multipliers are of.
    pub contact: ContactLaw,
    /// Nonlinear mesh: the fraction of the period the teeth are apart on the orbit, per
    /// (ζ row, speed column); 0 with the linear mesh; NaN where no orbit was found (its
    /// multiplier is NaN too and the mode says why).
    pub free_fraction: Vec<Vec<f64>>,
}

impl StabilityChart {
    /// Growth rate ln|μ| / T of the least stable Floquet mode, 1/s (positive: unstable).
    pub fn growth_rate(&self, row: usize, col: usize) -> f64 {
        self.max_multiplier[row][col].ln() / self.mesh_period_s[col]
    }

    /// Number of points without a periodic orbit (nonlinear mesh only).
    pub fn missing_points(&self) -> usize {
        self.max_multiplier
            .iter()
            .flatten()
            .filter(|m| m.is_nan())
            .count()
    }

    /// Number of points where the teeth separate on the orbit.
    pub fn separating_points(&self) -> usize {
        self.free_fraction
            .iter()
            .flatten()
            .filter(|&&f| f > 0.0)
            .count()
    }

    /// Number of unstable points.
    pub fn unstable_points(&self) -> usize {
        self.max_multiplier
            .iter()
            .flatten()
            .filter(|&&m| m > 1.0)
            .count()
    }
}

/// Computes the chart of `pair` in `spec` over `speeds_rpm` × `zetas`; `progress(done, total)`
/// after each damping ratio.
#[allow(clippy::too_many_arguments)] // each is one independent input of the chart
pub fn stability_chart(
    name: &str,
    spec: &GearboxSpec,
    pair: &GearPair,
    lookup: &MeshStiffnessLookup,
    speeds_rpm: &[f64],
    zetas: &[f64],
    settings: &RunSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<StabilityChart, SimError> {
    let nonlinear = spec.contact == ContactLaw::Nonlinear;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows = zetas
        .par_iter()
        .map(|&zeta| {
            let mut s = spec.clone();
            s.mesh_damping_ratio = zeta;
            let model = GearboxModel::new(&s, pair, lookup.clone())
                .map_err(|source| SimError::Model { zeta, source })?;
            let period: Vec<f64> = speeds_rpm
                .iter()
                .map(|&r| model.mesh_period(crate::units::rpm_to_rad_s(r)))
                .collect();
            let d = PreparedDesign::new(name, model)?;
            if !d.uses_periodic(settings) {
                return Err(SimError::NeedsPeriodic);
            }
            let row = if nonlinear {
                nonlinear_row(&d, speeds_rpm, settings)
            } else {
                linear_row(d, speeds_rpm, settings)?
            };
            progress(
                done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                zetas.len(),
            );
            Ok((row, period))
        })
        .collect::<Result<Vec<_>, SimError>>()?;
    let column = |f: &dyn Fn(&ChartPoint) -> f64| -> Vec<Vec<f64>> {
        rows.iter()
            .map(|(r, _)| r.iter().map(f).collect())
            .collect()
    };
    Ok(StabilityChart {
        name: name.to_string(),
        speeds_rpm: speeds_rpm.to_vec(),
        zetas: zetas.to_vec(),
        max_multiplier: column(&|p| p.multiplier),
        mode: rows
            .iter()
            .map(|(r, _)| r.iter().map(|p| p.mode.clone()).collect())
            .collect(),
        free_fraction: column(&|p| p.free_fraction),
        mesh_period_s: rows.first().map(|(_, t)| t.clone()).unwrap_or_default(),
        contact: spec.contact,
    })
}

/// One (speed, ζ_m) point of a chart.
struct ChartPoint {
    multiplier: f64,
    mode: String,
    free_fraction: f64,
}

/// The linear mesh: the multipliers of the periodic system at each speed (in parallel).
fn linear_row(
    design: PreparedDesign,
    speeds_rpm: &[f64],
    settings: &RunSettings,
) -> Result<Vec<ChartPoint>, SimError> {
    let d = [design];
    let reduced = ReducedModels::build(&d, speeds_rpm, settings);
    speeds_rpm
        .par_iter()
        .map(|&rpm| match reduced.get(&d, 0, rpm, settings) {
            Some(Ok(red)) => floquet(red, &d[0].modes, rpm, settings).map(|f| ChartPoint {
                multiplier: f.margin.max_multiplier,
                mode: f.margin.mode,
                free_fraction: 0.0,
            }),
            Some(Err(e)) => Err(e.clone()),
            None => Err(SimError::NeedsPeriodic),
        })
        .collect()
}

/// The nonlinear mesh: the orbit the up-sweep follows, speed by speed (a continuation is
/// sequential; the damping ratios run in parallel). A speed without an orbit is NaN.
fn nonlinear_row(
    design: &PreparedDesign,
    speeds_rpm: &[f64],
    settings: &RunSettings,
) -> Vec<ChartPoint> {
    // The orbits only: the fold checks change jump flags, which the stability map does not show.
    follow_with(
        design,
        speeds_rpm,
        settings,
        Branch::Up,
        &|| false,
        &mut |_, _| {},
        false,
    )
    .into_iter()
    .map(|p| match p.state {
        Ok(s) => {
            let free = s.contact.as_ref().map_or(0.0, |c| c.free_fraction);
            match s.floquet {
                Some(f) => ChartPoint {
                    multiplier: f.max_multiplier,
                    mode: f.mode,
                    free_fraction: free,
                },
                None => ChartPoint {
                    multiplier: f64::NAN,
                    mode: "no multipliers".into(),
                    free_fraction: free,
                },
            }
        }
        Err(e) => ChartPoint {
            multiplier: f64::NAN,
            mode: format!("no orbit: {e}"),
            free_fraction: f64::NAN,
        },
    })
    .collect()
}
