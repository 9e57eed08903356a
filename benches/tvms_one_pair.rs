//! Full TVMS of one pair: the single-pair curve (≥ 200 points along the path) and the total
//! over one mesh cycle, for the paper's Standard and HCR pairs. Goal: ≤ 1 ms per pair.

use criterion::{criterion_group, criterion_main, Criterion};
use hcr_explorer::sim::stiffness::StiffnessOptions;
use hcr_explorer::sim::tvms::{Tvms, DEFAULT_SAMPLES_PER_CYCLE};
use hcr_explorer::study::Study;

fn bench(c: &mut Criterion) {
    let study = Study::embedded_default().expect("embedded study");
    let options = StiffnessOptions::default();
    for p in &study.designs {
        let t = Tvms::compute(&p.pair, &options, DEFAULT_SAMPLES_PER_CYCLE).expect("tvms");
        assert!(
            t.single.len() >= 200,
            "{} single-pair points",
            t.single.len()
        );
        c.bench_function(
            &format!("tvms_full/{}_{}pts", p.name, t.single.len()),
            |b| {
                b.iter(|| {
                    Tvms::compute(&p.pair, &options, DEFAULT_SAMPLES_PER_CYCLE).expect("tvms")
                })
            },
        );
    }
    let lookup = Tvms::compute(&study.designs[1].pair, &options, DEFAULT_SAMPLES_PER_CYCLE)
        .expect("tvms")
        .lookup();
    c.bench_function("tvms_lookup/HCR_1000_angles", |b| {
        b.iter(|| (0..1000).map(|k| lookup.at(k as f64 * 1e-3)).sum::<f64>())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
