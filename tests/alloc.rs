//! The time steps allocate nothing: the full model's Newmark step (one factorization per piece of
//! the grid, rank-one mesh update) and the reduced model's steps over whole periods, counted by a
//! global allocator that tallies every allocation on this test's thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use hcr_explorer::sim::gearbox::{GearboxModel, Newmark, PreparedDesign, RunSettings};
use hcr_explorer::sim::stiffness::StiffnessOptions;
use hcr_explorer::sim::tvms::Tvms;
use hcr_explorer::study::Study;

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new) }
    }
}

#[global_allocator]
static A: Counting = Counting;

fn allocations() -> usize {
    COUNT.with(Cell::get)
}

#[test]
fn newmark_and_reduced_steps_allocate_nothing() {
    let mut study = Study::embedded_default().unwrap();
    // The linear mesh's steps (the nonlinear mesh's event search is not covered here).
    study.gearbox.contact = hcr_explorer::sim::gearbox::ContactLaw::Linear;
    let p = &study.designs[1];
    let t = Tvms::compute(&p.pair, &StiffnessOptions::default(), 128).unwrap();
    let model = GearboxModel::new(&study.gearbox, &p.pair, t.lookup()).unwrap();
    let d = PreparedDesign::new(&p.name, model).unwrap();
    let s = RunSettings::default();
    let rpm = 6000.0;
    let grid = s.grid(&d.modes, &d.model.mesh.stiffness, d.model.teeth[0], rpm);

    let mut nm = Newmark::new(d.model.system(), grid.clone(), s.newmark).unwrap();
    let mut state = nm.initial_state(d.static_state.u.clone()).unwrap();
    nm.step(&mut state).unwrap();
    let before = allocations();
    let mut f = 0.0;
    // Several periods: the steps at the stiffness jumps (acceleration jump, another piece's
    // factorization) are among them.
    for _ in 0..1000 {
        f += nm.step(&mut state).unwrap().force;
    }
    assert!(1000 > 3 * grid.steps(), "more than three periods");
    assert_eq!(allocations(), before, "the full-model step allocated");
    assert!(f.is_finite() && f > 0.0);

    let red = d.reduced(&s, rpm).unwrap();
    let map = red.period_map(&grid).unwrap();
    let mut z = red.static_z().to_vec();
    let mut a = vec![0.0; red.channels()];
    let before = allocations();
    let mut g = 0.0;
    for _ in 0..10 {
        map.run(&mut z, true, |p, i, z, fy| {
            let k = grid.stiffness(red.lookup(), p, i);
            g += red.sample(z, fy, k).force;
            red.accelerations(z, fy, map.segments()[p].kappa(i), &mut a);
            g += a[7] * 0.0;
        })
        .unwrap();
    }
    assert_eq!(allocations(), before, "the reduced step allocated");
    assert!(g.is_finite() && g > 0.0);
    // The counter counts: one allocation is seen.
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > before && v.len() == 64);
}
