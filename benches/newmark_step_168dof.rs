//! Newmark steps per second on the reference gearbox (168 DOF, full model, one factorization,
//! rank-one mesh update), for the Standard and HCR pairs at 6,000 rpm.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hcr_explorer::sim::gearbox::{
    GearboxModel, Newmark, NewmarkParams, PeriodGrid, PreparedDesign,
};
use hcr_explorer::sim::stiffness::StiffnessOptions;
use hcr_explorer::sim::tvms::Tvms;
use hcr_explorer::study::Study;
use hcr_explorer::units::rpm_to_rad_s;

fn bench(c: &mut Criterion) {
    // The linear mesh's step (tests/alloc.rs pins the same).
    let study = Study::embedded_default()
        .expect("embedded study")
        .with_contact(hcr_explorer::sim::gearbox::ContactLaw::Linear);
    let mut group = c.benchmark_group("newmark_full_168dof");
    const STEPS: u64 = 1000;
    group.throughput(Throughput::Elements(STEPS));
    for p in &study.designs {
        let t = Tvms::compute(&p.pair, &StiffnessOptions::default(), 128).expect("tvms");
        let model = GearboxModel::new(&study.gearbox, &p.pair, t.lookup()).expect("model");
        let d = PreparedDesign::new(&p.name, model).expect("design");
        let omega = rpm_to_rad_s(6000.0);
        let grid = PeriodGrid::new(&d.model.mesh.stiffness, omega, 64);
        let mut nm =
            Newmark::new(d.model.system(), grid, NewmarkParams::default()).expect("newmark");
        let mut state = nm.initial_state(d.static_state.u.clone()).expect("state");
        group.bench_function(format!("{}_1000_steps", p.name), |b| {
            b.iter(|| {
                for _ in 0..STEPS {
                    nm.step(&mut state).expect("step");
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
