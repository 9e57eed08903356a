//! The speed targets of the dynamic model, side by side in one run (see the README's table):
//!
//! - one time step: the full model with one factorization and the rank-one mesh update, the
//!   straightforward full model that assembles and factors K_eff(t) at every step (the
//!   baseline), and the reduced model (mesh force only, and with the eight housing
//!   accelerations);
//! - one steady state: the periodic solver (reduced model, shooting, Floquet multipliers)
//!   against the Newmark run of the full model until it settles;
//! - the default sweep (1,000–15,000 rpm every 100 rpm, both designs) by the periodic solver.
//!
//! `cargo bench --bench steady_state` (add `-- step` for one group).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use faer::sparse::{SparseColMat, Triplet};
use hcr_explorer::sim::gearbox::newmark::{sparse_sum, SparseCholesky};
use hcr_explorer::sim::gearbox::periodic::periodic_steady_state;
use hcr_explorer::sim::gearbox::{
    speed_grid, steady_state, sweep, GearboxModel, Newmark, PeriodGrid, PreparedDesign,
    RunSettings, SteadyMethod,
};
use hcr_explorer::sim::stiffness::StiffnessOptions;
use hcr_explorer::sim::tvms::Tvms;
use hcr_explorer::study::Study;

fn designs() -> Vec<PreparedDesign> {
    // The linear mesh (the nonlinear benches below say so where they use the other law).
    let study = Study::embedded_default()
        .expect("embedded study")
        .with_contact(hcr_explorer::sim::gearbox::ContactLaw::Linear);
    study
        .designs
        .iter()
        .map(|p| {
            let t = Tvms::compute(&p.pair, &StiffnessOptions::default(), 128).expect("tvms");
            let model = GearboxModel::new(&study.gearbox, &p.pair, t.lookup()).expect("model");
            PreparedDesign::new(&p.name, model).expect("design")
        })
        .collect()
}

/// The baseline: average-acceleration Newmark that assembles K_eff(t) = K₀ + k(t) v vᵀ + a₀M
/// + a₁(C₀ + c_m v vᵀ) and factors it at every step.
///
/// It steps the first piece of the grid (between the pair entry and the first pair exit) over
/// and over, which costs what any step costs.
struct RefactorNewmark<'a> {
    d: &'a PreparedDesign,
    grid: PeriodGrid,
    i: usize,
    dt: f64,
    vv: SparseColMat<usize, f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

impl<'a> RefactorNewmark<'a> {
    fn new(d: &'a PreparedDesign, grid: PeriodGrid, nm: &Newmark<'_>) -> Self {
        let m = &d.model.mesh;
        let mut trip = Vec::new();
        for (a, &i) in m.dofs.iter().enumerate() {
            for (b, &j) in m.dofs.iter().enumerate() {
                trip.push(Triplet::new(i, j, m.v[a] * m.v[b]));
            }
        }
        let n = d.model.len();
        let vv = SparseColMat::try_new_from_triplets(n, n, &trip).expect("v vᵀ");
        let s = nm.initial_state(d.static_state.u.clone()).expect("state");
        Self {
            d,
            dt: grid.pieces[0].dt,
            grid,
            i: 0,
            vv,
            u: s.u,
            v: s.v,
            a: s.a,
        }
    }

    fn step(&mut self) -> f64 {
        let model = &self.d.model;
        let (dt, n) = (self.dt, self.u.len());
        let (a0, a1) = (4.0 / (dt * dt), 2.0 / dt);
        let steps = self.grid.pieces[0].steps;
        let k1 = self
            .grid
            .stiffness(&model.mesh.stiffness, 0, self.i % steps + 1);
        let c_m = model.mesh.damping;
        let k_eff = sparse_sum(&[
            (1.0, &model.stiffness),
            (k1 + a1 * c_m, &self.vv),
            (a0, &model.mass),
            (a1, &model.damping),
        ]);
        let mut chol = SparseCholesky::new(&k_eff, "K_eff").expect("factor");
        // r = f + M (a₀u + (4/dt) v + a) + C (a₁u + v), C including the mesh damper.
        let mut tm = vec![0.0; n];
        let mut tc = vec![0.0; n];
        for i in 0..n {
            tm[i] = a0 * self.u[i] + 4.0 / dt * self.v[i] + self.a[i];
            tc[i] = a1 * self.u[i] + self.v[i];
        }
        let mut r = model.force.clone();
        let c_full = sparse_sum(&[(1.0, &model.damping), (c_m, &self.vv)]);
        spmv(&model.mass, &tm, &mut r);
        spmv(&c_full, &tc, &mut r);
        chol.solve_in_place(&mut r);
        for (((ri, u), v), a) in r.iter().zip(&self.u).zip(&mut self.v).zip(&mut self.a) {
            let a_new = a0 * (ri - u) - 4.0 / dt * *v - *a;
            *v += 0.5 * dt * (*a + a_new);
            *a = a_new;
        }
        self.u = r;
        self.i += 1;
        k1 * model.mesh.deflection(&self.u) + c_m * model.mesh.deflection(&self.v)
    }
}

fn spmv(a: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64]) {
    hcr_explorer::sim::gearbox::model::spmv_add(a, x, 1.0, y);
}

fn bench_step(c: &mut Criterion) {
    let ds = designs();
    let d = &ds[1];
    let s = RunSettings::default();
    let rpm = 6000.0;
    let grid = s.grid(&d.modes, &d.model.mesh.stiffness, d.model.teeth[0], rpm);
    let red = d.reduced(&s, rpm).expect("reduced");
    let mut group = c.benchmark_group(format!(
        "step_{}dof_full_vs_{}state_reduced",
        d.model.len(),
        red.len()
    ));
    const STEPS: u64 = 100;
    group.throughput(Throughput::Elements(STEPS));

    let mut nm = Newmark::new(d.model.system(), grid.clone(), s.newmark).expect("newmark");
    // The baseline agrees with the fast step over the first piece (a wrong baseline would make
    // the ratio meaningless).
    {
        let mut fast = nm.initial_state(d.static_state.u.clone()).expect("state");
        let mut slow = RefactorNewmark::new(d, grid.clone(), &nm);
        for _ in 0..grid.pieces[0].steps {
            let f = nm.step(&mut fast).expect("step").force;
            let g = slow.step();
            assert!((f - g).abs() < 1e-6 * f.abs(), "baseline {g} vs fast {f}");
        }
    }
    let mut state = nm.initial_state(d.static_state.u.clone()).expect("state");
    group.bench_function("full_one_factorization_rank_one", |b| {
        b.iter(|| {
            for _ in 0..STEPS {
                nm.step(&mut state).expect("step");
            }
        })
    });
    let mut slow = RefactorNewmark::new(d, grid.clone(), &nm);
    group.bench_function("full_refactor_every_step_baseline", |b| {
        b.iter(|| {
            for _ in 0..STEPS {
                std::hint::black_box(slow.step());
            }
        })
    });
    let map = red.period_map(&grid).expect("period map");
    let mut z = red.static_z().to_vec();
    // One period per iteration: the throughput is its steps.
    group.throughput(Throughput::Elements(grid.steps() as u64));
    group.bench_function("reduced_mesh_force_one_period", |b| {
        b.iter(|| {
            map.run(&mut z, true, |p, i, z, fy| {
                let k = grid.stiffness(red.lookup(), p, i);
                std::hint::black_box(red.sample(z, fy, k).force);
            })
            .expect("period")
        })
    });
    let mut a = vec![0.0; red.channels()];
    group.bench_function("reduced_mesh_force_and_8_accelerations_one_period", |b| {
        b.iter(|| {
            map.run(&mut z, true, |p, i, z, fy| {
                let k = grid.stiffness(red.lookup(), p, i);
                std::hint::black_box(red.sample(z, fy, k).force);
                red.accelerations(z, fy, map.segments()[p].kappa(i), &mut a);
                std::hint::black_box(&a);
            })
            .expect("period")
        })
    });
    group.finish();
}

fn bench_steady(c: &mut Criterion) {
    let ds = designs();
    let d = &ds[1];
    let s = RunSettings::default();
    let mut group = c.benchmark_group("steady_state_one_speed_HCR");
    group.sample_size(10);
    for rpm in [3000.0, 12000.0] {
        let red = d.reduced(&s, rpm).expect("reduced");
        group.bench_function(format!("periodic_reduced_{rpm:.0}rpm"), |b| {
            b.iter(|| periodic_steady_state(&red, &d.modes, rpm, &s, false).expect("periodic"))
        });
        let nm = RunSettings {
            method: SteadyMethod::Newmark,
            ..RunSettings::default()
        };
        group.bench_function(format!("newmark_full_until_settled_{rpm:.0}rpm"), |b| {
            b.iter(|| {
                steady_state(&d.model, &d.modes, &d.static_state, rpm, &nm, false).expect("newmark")
            })
        });
    }
    // The nonlinear mesh (backlash): a speed where the teeth stay in contact and one where they
    // separate twice per period, Standard, beside the linear mesh at the same speeds.
    let st = &ds[0];
    for rpm in [3000.0, 4000.0] {
        let red = st.reduced(&s, rpm).expect("reduced");
        group.bench_function(format!("standard_linear_{rpm:.0}rpm"), |b| {
            b.iter(|| periodic_steady_state(&red, &st.modes, rpm, &s, false).expect("periodic"))
        });
        group.bench_function(format!("standard_nonlinear_{rpm:.0}rpm"), |b| {
            b.iter(|| {
                hcr_explorer::sim::gearbox::nonlinear::nonlinear_steady_state(
                    &red, &st.modes, rpm, &s, None, false,
                )
                .expect("nonlinear")
            })
        });
    }
    // With tip relief (the per-pair law, the pairs' events inside the step): each design with
    // its own relief of least STE P-P at 200 N·m (`ste --optimise`), at 3,000 rpm.
    let study = Study::embedded_default().expect("embedded study");
    for p in &study.designs {
        let relief =
            hcr_explorer::study::designs::optimal_relief(&study, p, 200.0).expect("relief");
        let t = Tvms::compute(&p.pair, &StiffnessOptions::default(), 128).expect("tvms");
        let model = GearboxModel::new(&study.gearbox, &p.pair, t.lookup_with_relief(&relief))
            .expect("model");
        let rd = PreparedDesign::new(&p.name, model).expect("design");
        let rpm = 3000.0;
        let red = rd.reduced(&s, rpm).expect("reduced");
        group.bench_function(
            format!("{}_relieved_nonlinear_3000rpm", p.name.to_lowercase()),
            |b| {
                b.iter(|| {
                    hcr_explorer::sim::gearbox::nonlinear::nonlinear_steady_state(
                        &red, &rd.modes, rpm, &s, None, false,
                    )
                    .expect("nonlinear")
                })
            },
        );
    }
    // Built anew each time (`PreparedDesign::reduced` builds once and shares).
    let cutoff = s.cutoff_hz(&d.modes, d.model.teeth[0], 15000.0);
    group.bench_function("reduced_model_build", |b| {
        b.iter(|| {
            hcr_explorer::sim::gearbox::reduced::ReducedModel::new(&d.model, &d.modes, cutoff)
                .expect("reduced")
        })
    });
    group.finish();
}

fn bench_sweep(c: &mut Criterion) {
    let ds = designs();
    let s = RunSettings::default();
    let speeds = speed_grid(1000.0, 15000.0, 100.0);
    let mut group = c.benchmark_group("sweep_both_designs");
    group.sample_size(10);
    group.bench_function("periodic_1000_15000_every_100rpm", |b| {
        b.iter_batched(
            || (),
            |()| sweep(&ds, &speeds, &s, &|_, _| {}),
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_step, bench_steady, bench_sweep);
criterion_main!(benches);
