//! The stability chart: the largest Floquet multiplier of the reduced model over pinion speed and
//! mesh damping ratio ζ_m. Where it exceeds 1 the periodic system is parametrically unstable.

use rayon::prelude::*;

use super::model::GearboxModel;
use super::newmark::SimError;
use super::periodic::floquet;
use super::response::RunSettings;
use super::spec::GearboxSpec;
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
}

impl StabilityChart {
    /// Growth rate ln|μ| / T of the least stable Floquet mode, 1/s (positive: unstable).
    pub fn growth_rate(&self, row: usize, col: usize) -> f64 {
        self.max_multiplier[row][col].ln() / self.mesh_period_s[col]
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
    let mut rows = Vec::with_capacity(zetas.len());
    let mut names = Vec::with_capacity(zetas.len());
    let mut period = Vec::new();
    for (i, &zeta) in zetas.iter().enumerate() {
        let mut s = spec.clone();
        s.mesh_damping_ratio = zeta;
        let model = GearboxModel::new(&s, pair, lookup.clone())
            .map_err(|source| SimError::Model { zeta, source })?;
        if period.is_empty() {
            period = speeds_rpm
                .iter()
                .map(|&r| model.mesh_period(crate::units::rpm_to_rad_s(r)))
                .collect();
        }
        let d = [PreparedDesign::new(name, model)?];
        let reduced = ReducedModels::build(&d, speeds_rpm, settings);
        let row: Vec<(f64, String)> = speeds_rpm
            .par_iter()
            .map(|&rpm| match reduced.get(&d, 0, rpm, settings) {
                Some(Ok(red)) => floquet(red, &d[0].modes, rpm, settings)
                    .map(|f| (f.margin.max_multiplier, f.margin.mode)),
                Some(Err(e)) => Err(e.clone()),
                None => Err(SimError::NeedsPeriodic),
            })
            .collect::<Result<_, _>>()?;
        let (mu, mode): (Vec<f64>, Vec<String>) = row.into_iter().unzip();
        rows.push(mu);
        names.push(mode);
        progress(i + 1, zetas.len());
    }
    Ok(StabilityChart {
        name: name.to_string(),
        speeds_rpm: speeds_rpm.to_vec(),
        zetas: zetas.to_vec(),
        max_multiplier: rows,
        mode: names,
        mesh_period_s: period,
    })
}
