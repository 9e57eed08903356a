//! Designs prepared for the dynamics: the mesh stiffness of the pair, the gearbox model that
//! carries it, its modes and static state; and the critical speeds the reports mark.

use super::{Design, Study};
use crate::sim::gearbox::{
    CriticalSpeed, GearboxModel, GearboxSpec, ModelError, PreparedDesign, SimError,
};
use crate::sim::tvms::{Tvms, TvmsError};

/// Why a design could not be prepared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// Its mesh stiffness.
    #[error("pair \"{design}\": {source}")]
    Tvms {
        /// The design.
        design: String,
        /// Why.
        source: TvmsError,
    },
    /// Its gearbox model.
    #[error("gearbox with pair \"{design}\": {source}")]
    Model {
        /// The design.
        design: String,
        /// Why.
        source: ModelError,
    },
    /// Its loaded contact (the relief search).
    #[error("pair \"{design}\": {source}")]
    Ste {
        /// The design.
        design: String,
        /// Why.
        source: crate::sim::ste::SteError,
    },
    /// Its modes or static state.
    #[error("pair \"{design}\": {source}")]
    Sim {
        /// The design.
        design: String,
        /// Why.
        source: SimError,
    },
}

/// The speed range in which the reports list critical speeds, rpm.
pub const CRITICAL_RANGE_RPM: (f64, f64) = (1000.0, 15000.0);
/// A mode counts for the critical-speed tables when at least this share of its strain energy is
/// in the mesh.
pub const CRITICAL_MESH_SHARE: f64 = 0.05;

/// The critical speeds a sweep plot marks, of every design (mesh strain share ≥ 0.2), labelled
/// with the design, the harmonic and the mode's frequency ("HCR h1 × 1712 Hz").
pub fn critical_speed_marks(designs: &[PreparedDesign]) -> Vec<(f64, String)> {
    let mut out = Vec::new();
    for d in designs {
        for c in critical_speeds(d) {
            if c.mesh_strain >= 0.2 {
                out.push((
                    c.speed_rpm,
                    format!("{} h{} × {:.0} Hz", d.name, c.harmonic, c.frequency_hz),
                ));
            }
        }
    }
    out
}

/// The critical speeds of a design in [`CRITICAL_RANGE_RPM`] (mesh harmonics 1–3).
pub fn critical_speeds(d: &PreparedDesign) -> Vec<CriticalSpeed> {
    d.modes.critical_speeds(
        d.model.teeth[0],
        CRITICAL_RANGE_RPM.0,
        CRITICAL_RANGE_RPM.1,
        3,
        CRITICAL_MESH_SHARE,
    )
}

/// The mesh stiffness of `design` under the study's options.
pub fn tvms(study: &Study, design: &Design) -> Result<Tvms, DesignError> {
    Tvms::compute(
        &design.pair,
        &study.mesh_stiffness.options(),
        study.mesh_stiffness.samples_per_cycle,
    )
    .map_err(|source| DesignError::Tvms {
        design: design.name.clone(),
        source,
    })
}

/// The tip relief of `design` that minimises its loaded STE P-P at pinion torque `torque`
/// (N·m) within the default bounds of the search (docs/ste.md): the relief a designer gives
/// each pair before comparing their dynamics.
pub fn optimal_relief(
    study: &Study,
    design: &Design,
    torque: f64,
) -> Result<crate::sim::relief::Relief, DesignError> {
    use crate::sim::harris::{default_bounds, optimise_relief, Objective};
    use crate::sim::ste::LoadedContact;
    let t = tvms(study, design)?;
    let ste = |source| DesignError::Ste {
        design: design.name.clone(),
        source,
    };
    let plain = LoadedContact::compute(&design.pair, &t, &crate::sim::relief::Relief::NONE, torque)
        .map_err(ste)?;
    let bounds = default_bounds(&design.pair, plain.ste.mean);
    let o =
        optimise_relief(&design.pair, &t, torque, &bounds, Objective::PeakToPeak).map_err(ste)?;
    Ok(o.relief)
}

/// `design` in the study's gearbox, with its modes and static state.
pub fn prepare(study: &Study, design: &Design) -> Result<PreparedDesign, DesignError> {
    let t = tvms(study, design)?;
    prepare_with(&study.gearbox, design, &t)
}

/// `design`, its mesh stiffness `t` already computed, in `gearbox` (a design map's cell: the
/// study's gearbox, or one with another torque), with its modes and static state.
pub fn prepare_with(
    gearbox: &GearboxSpec,
    design: &Design,
    t: &Tvms,
) -> Result<PreparedDesign, DesignError> {
    // With tip relief the lookup carries it: the nonlinear mesh loads each pair only where its
    // gap is closed (the linear mesh and every total stay those of the unmodified pair).
    let lookup = if design.relief.is_none() {
        t.lookup()
    } else {
        t.lookup_with_relief(&design.relief)
    };
    let model =
        GearboxModel::new(gearbox, &design.pair, lookup).map_err(|source| DesignError::Model {
            design: design.name.clone(),
            source,
        })?;
    PreparedDesign::new(&design.name, model).map_err(|source| DesignError::Sim {
        design: design.name.clone(),
        source,
    })
}

/// Why designs asked for by name could not be prepared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrepareError {
    /// A name the study does not have.
    #[error(transparent)]
    Unknown(#[from] super::UnknownDesign),
    /// A design that fails.
    #[error(transparent)]
    Design(#[from] DesignError),
}

/// The designs called `names` (every design when empty), prepared.
pub fn prepare_named(study: &Study, names: &[String]) -> Result<Vec<PreparedDesign>, PrepareError> {
    Ok(prepare_all(study, &study.select(names)?)?)
}

/// Every design of `designs`, prepared.
pub fn prepare_all(study: &Study, designs: &[&Design]) -> Result<Vec<PreparedDesign>, DesignError> {
    designs.iter().map(|d| prepare(study, d)).collect()
}
