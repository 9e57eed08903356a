//! Prepared designs of the last few configurations, speed aside: after a slider release the
//! table's designs (the study's, unchanged) and a design dragged back to an earlier value are
//! not rebuilt (TVMS, FE model, modes, static state: most of a restart's time).

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use super::{RunConfig, RunError};
use crate::sim::gearbox::{GearboxModel, PreparedDesign};
use crate::sim::tvms::Tvms;

/// Designs kept: the study's (two for the paper) and a few edits.
const CAPACITY: usize = 6;

/// A built design and its mesh stiffness.
pub(crate) type BuiltDesign = Arc<(PreparedDesign, Tvms)>;

/// The cache; shared by the live run and both sweep lanes.
#[derive(Debug, Default)]
pub(crate) struct DesignCache {
    entries: Mutex<VecDeque<(RunConfig, BuiltDesign)>>,
}

impl DesignCache {
    /// The prepared design of `config` (whose speed it does not depend on): from the cache, or
    /// built (outside the lock, so builds of different designs run in parallel) and kept.
    pub(crate) fn get(&self, config: &RunConfig) -> Result<BuiltDesign, RunError> {
        crate::study::fields::SPEED.check(config.speed_rpm)?;
        if let Some(hit) = self.find(config) {
            return Ok(hit);
        }
        let tvms = Tvms::compute(&config.pair, &config.stiffness, config.samples_per_cycle)?;
        let lookup = if config.relief.is_none() {
            tvms.lookup()
        } else {
            tvms.lookup_with_relief(&config.relief)
        };
        let model = GearboxModel::new(&config.gearbox, &config.pair, lookup)?;
        let built = Arc::new((PreparedDesign::new(&config.name, model)?, tvms));
        if let Ok(mut e) = self.entries.lock() {
            if !e.iter().any(|(c, _)| c.same_design(config)) {
                if e.len() == CAPACITY {
                    e.pop_front();
                }
                e.push_back((config.clone(), built.clone()));
            }
        }
        Ok(built)
    }

    fn find(&self, config: &RunConfig) -> Option<BuiltDesign> {
        let mut e = self.entries.lock().ok()?;
        let i = e.iter().position(|(c, _)| c.same_design(config))?;
        // Most recently used last, so the oldest is the one dropped.
        let hit = e.remove(i)?;
        let built = hit.1.clone();
        e.push_back(hit);
        Some(built)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::Study;

    #[test]
    fn a_design_is_built_once_whatever_its_speed_and_an_edit_is_a_new_one() {
        let study = Study::embedded_default().expect("embedded study");
        let d = &study.designs[0];
        let config = |speed_rpm: f64, pair| RunConfig {
            name: d.name.clone(),
            pair,
            gearbox: study.gearbox.clone(),
            stiffness: study.mesh_stiffness.options(),
            samples_per_cycle: study.mesh_stiffness.samples_per_cycle,
            settings: study.run_settings,
            speed_rpm,
            relief: crate::sim::relief::Relief::NONE,
        };
        let cache = DesignCache::default();
        let a = cache.get(&config(3000.0, d.pair.clone())).expect("builds");
        let b = cache.get(&config(9000.0, d.pair.clone())).expect("builds");
        assert!(
            Arc::ptr_eq(&a, &b),
            "the same design at another speed is reused"
        );
        let mut edited = d.config.clone();
        edited.pressure_angle_deg += 1.0;
        let pair = edited
            .to_gear_pair(std::path::Path::new("edit"))
            .expect("a valid edit");
        let c = cache.get(&config(3000.0, pair)).expect("builds");
        assert!(!Arc::ptr_eq(&a, &c), "an edited design is built anew");
        assert!(c.0.model.mesh.mean_stiffness != a.0.model.mesh.mean_stiffness);
        assert!(
            cache.get(&config(0.0, d.pair.clone())).is_err(),
            "the speed is still checked"
        );
    }
}
