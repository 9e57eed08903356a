//! Shared fixtures: the paper's Table 1 pairs.

use hcr_explorer::sim::{GearPair, GearPairSpec};
use hcr_explorer::study::Study;

/// The paper's Standard (index 0) and HCR (index 1) pairs from the embedded study.
pub fn paper_pairs() -> [GearPair; 2] {
    let study = Study::embedded_default().expect("the embedded study is valid");
    [study.designs[0].pair.clone(), study.designs[1].pair.clone()]
}

/// A valid spur pair spec to start variations from (the paper's Standard pair, SI).
pub fn standard_spec() -> GearPairSpec {
    paper_pairs()[0].spec.clone()
}
