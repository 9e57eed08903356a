//! The nonlinear mesh with backlash on the reduced model: equal to the linear mesh where the
//! teeth stay in contact, second order through contact loss and regain, a Jacobian (with its
//! saltation terms) that matches finite differences, and orbits that long runs converge to.

use hcr_explorer::sim::gearbox::nonlinear::{
    nonlinear_steady_state, orbit, Contact, NonlinearPeriod, PeriodEvents,
};
use hcr_explorer::sim::gearbox::periodic::default_grid;
use hcr_explorer::sim::gearbox::{periodic_steady_state, PeriodGrid, ReducedModel, RunSettings};
use hcr_explorer::sim::geometry::{GearPair, GeometryError};
use hcr_explorer::sim::tvms::MeshStiffnessLookup;
use nalgebra::DMatrix;

use super::dynamics::design;

/// Design `i` at `rpm`: the design, its reduced model, the Floquet grid and the linear mesh's
/// periodic solution on it (a start for Newton).
fn setup(
    i: usize,
    rpm: f64,
) -> (
    hcr_explorer::sim::gearbox::PreparedDesign,
    std::sync::Arc<ReducedModel>,
    PeriodGrid,
    Vec<f64>,
) {
    let d = design(i);
    let (red, grid, start) = periodic_setup(&d, rpm);
    (d, red, grid, start)
}

/// The reduced model of `d` at `rpm`, its Floquet grid and the linear mesh's periodic solution
/// on it (a start for Newton).
pub(super) fn periodic_setup(
    d: &hcr_explorer::sim::gearbox::PreparedDesign,
    rpm: f64,
) -> (std::sync::Arc<ReducedModel>, PeriodGrid, Vec<f64>) {
    let s = RunSettings::default();
    let red = d.reduced(&s, rpm).unwrap();
    let grid = default_grid(&red, &d.modes, rpm, &s);
    let start = red.period_map(&grid).unwrap().periodic_start().unwrap().0;
    (red, grid, start)
}

pub(super) fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// DMF RMS of the orbit of `period` from `start`, measured over its own grid (time averages,
/// events as nodes), and what its period did.
pub(super) fn orbit_rms(period: &NonlinearPeriod<'_>, start: &[f64]) -> (f64, PeriodEvents) {
    let o = orbit(period, start).unwrap();
    let mut z = o.z0.clone();
    let (mut t, mut s1, mut s2, mut last, mut first) = (0.0, 0.0, 0.0, 0.0, true);
    period
        .run(&mut z, None, |pt| {
            let f = period.values(pt).force;
            if !first && !pt.starts {
                t += pt.dt;
                s1 += 0.5 * pt.dt * (last + f);
                s2 += 0.5 * pt.dt * (last * last + f * f);
            }
            first = false;
            last = f;
        })
        .unwrap();
    let mean = s1 / t;
    ((s2 / t - mean * mean).sqrt(), o.events)
}

#[test]
fn where_the_teeth_stay_in_contact_the_nonlinear_answer_is_the_linear_one() {
    let s = RunSettings::default();
    for (i, rpm) in [(0, 1000.0), (0, 6000.0), (1, 3000.0), (1, 12000.0)] {
        let d = design(i);
        let red = d.reduced(&s, rpm).unwrap();
        let (lin, _) = periodic_steady_state(&red, &d.modes, rpm, &s, false).unwrap();
        let nl = nonlinear_steady_state(&red, &d.modes, rpm, &s, None, false).unwrap();
        let c = nl.state.contact.unwrap();
        assert_eq!(c.events, 0, "{rpm} rpm: the teeth stay in contact");
        assert_eq!(c.free_fraction, 0.0);
        assert!(
            rel(nl.state.dmf.rms, lin.dmf.rms) < 1e-12,
            "{rpm} rpm DMF RMS"
        );
        assert!(
            rel(nl.state.dmf.pp, lin.dmf.pp) < 1e-12,
            "{rpm} rpm DMF P-P"
        );
        for (a, b) in nl.state.accel.iter().zip(&lin.accel) {
            assert!(rel(a.rms, b.rms) < 1e-10, "{rpm} rpm acceleration");
        }
        let (ml, mn) = (
            lin.floquet.unwrap().max_multiplier,
            nl.state.floquet.unwrap().max_multiplier,
        );
        assert!((ml - mn).abs() < 1e-10, "{rpm} rpm multiplier {ml} vs {mn}");
    }
}

#[test]
fn contact_loss_converges_at_second_order() {
    // Orbits that lose contact twice per period (Standard and HCR at 4,000 rpm, HCR at 10,000
    // rpm, an unstable orbit: shooting finds it all the same) on grids 2, 4, 8, 16 times finer
    // than the Floquet grid (on that grid itself HCR's shallow loss of contact at 4,000 rpm
    // does not happen: its orbit there is off by the coarse grid's 1.5 %): with the events
    // located inside the steps the differences fall by about 4 per halving.
    for (i, rpm) in [(0, 4000.0), (1, 4000.0), (1, 10000.0)] {
        let (_d, red, grid, start) = setup(i, rpm);
        let x: Vec<(f64, PeriodEvents)> = [2, 4, 8, 16]
            .iter()
            .map(|&r| {
                let p = NonlinearPeriod::new(&red, &grid.refined(r), red.backlash).unwrap();
                orbit_rms(&p, &start)
            })
            .collect();
        assert!(
            x.iter().all(|(_, e)| e.events == 2),
            "{rpm} rpm: two events: {x:?}"
        );
        let d1 = (x[1].0 - x[2].0).abs();
        let d2 = (x[2].0 - x[3].0).abs();
        let ratio = d1 / d2;
        assert!(
            (3.0..6.0).contains(&ratio),
            "design {i} {rpm} rpm: ratio {ratio:.2} ({x:?})"
        );
    }
}

#[test]
fn the_jacobian_with_saltation_terms_matches_finite_differences() {
    let (_d, red, grid, start) = setup(0, 4000.0);
    let p = NonlinearPeriod::new(&red, &grid, red.backlash).unwrap();
    let o = orbit(&p, &start).unwrap();
    assert_eq!(o.events.events, 2);
    let n = o.z0.len();
    let scale = o.z0.iter().map(|x| x * x).sum::<f64>().sqrt();
    let h = 1e-7 * scale;
    let mut fd = DMatrix::zeros(n, n);
    for j in 0..n {
        let (mut a, mut b) = (o.z0.clone(), o.z0.clone());
        a[j] += h;
        b[j] -= h;
        let (ya, yb) = (p.map(&a).unwrap(), p.map(&b).unwrap());
        for i in 0..n {
            fd[(i, j)] = (ya[i] - yb[i]) / (2.0 * h);
        }
    }
    // The saltation matrix is the continuous one; the discrete map differs by O(Δt).
    let diff = (&fd - &o.monodromy).norm() / fd.norm();
    assert!(diff < 1e-2, "relative difference {diff:.2e}");
    // The largest multiplier agrees closely.
    let top = |m: &DMatrix<f64>| {
        let mut v: Vec<f64> = m.complex_eigenvalues().iter().map(|c| c.norm()).collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v[0]
    };
    assert!((top(&fd) - top(&o.monodromy)).abs() < 1e-6);
}

#[test]
fn a_long_run_from_the_static_state_settles_on_the_stable_orbit() {
    // Standard at 4,000 rpm: a stable orbit with contact loss. A transient from the static
    // state (the same grid, the same events) approaches it at the rate of its least stable
    // Floquet multiplier (the torsion mode, ζ ≈ 0.002: thousands of periods).
    let (_d, red, grid, start) = setup(0, 4000.0);
    let p = NonlinearPeriod::new(&red, &grid, red.backlash).unwrap();
    let o = orbit(&p, &start).unwrap();
    let dist = |z: &[f64]| {
        let d: f64 = z.iter().zip(&o.z0).map(|(a, b)| (a - b).powi(2)).sum();
        let n: f64 = o.z0.iter().map(|a| a * a).sum();
        (d / n).sqrt()
    };
    let mut z = red.static_z().to_vec();
    let mut at = Vec::new();
    for k in 1..=6000 {
        p.run(&mut z, None, |_| {}).unwrap();
        if k % 2000 == 0 {
            at.push(dist(&z));
        }
    }
    assert!(at[2] < 1e-3, "distance to the orbit {at:?}");
    assert!(at[2] < at[1] && at[1] < at[0], "{at:?}");
    // The contraction over 2,000 periods against the least stable multiplier's.
    let mu = {
        let mut v: Vec<f64> = o
            .monodromy
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    };
    let seen = at[2] / at[1];
    // The largest multiplier may be the rigid rotation (not excited); one of the leading few
    // sets the rate.
    let predicted: Vec<f64> = mu.iter().take(4).map(|m| m.powi(2000)).collect();
    assert!(
        predicted.iter().any(|p| (seen / p).ln().abs() < 0.35),
        "contraction {seen:.3} against {predicted:?}"
    );
    // The law is a function of the state: the orbit starts in drive contact.
    assert_eq!(p.law_of(&o.z0), Contact::Drive);
}

#[test]
fn backlash_follows_from_the_centre_distance() {
    let pair = super::common::paper_pairs()[0].clone();
    // The zero-backlash centre distance gives none.
    let mut spec = pair.spec.clone();
    spec.center_distance = Some(pair.center_distance);
    let p = GearPair::new(spec.clone()).unwrap();
    assert!(p.backlash.abs() < 1e-12, "backlash {}", p.backlash);
    // 0.1 mm further apart: j_n ≈ 2 Δa sin α_w (first order in Δa).
    spec.center_distance = Some(pair.center_distance + 1e-4);
    let p = GearPair::new(spec.clone()).unwrap();
    let expected = 2.0 * 1e-4 * pair.working_pressure_angle.sin();
    assert!(
        rel(p.backlash, expected) < 0.01,
        "{} vs {expected}",
        p.backlash
    );
    // Closer than zero backlash: the teeth overlap.
    spec.center_distance = Some(pair.center_distance - 1e-4);
    assert!(matches!(
        GearPair::new(spec.clone()),
        Err(GeometryError::NegativeBacklash { .. })
    ));
    // Both given: refused.
    spec.center_distance = Some(pair.center_distance + 1e-4);
    spec.backlash = Some(50e-6);
    assert!(matches!(
        GearPair::new(spec),
        Err(GeometryError::BacklashTwice { .. })
    ));
    // Neither: the default.
    assert_eq!(pair.backlash, 100e-6);
}

/// The single-degree-of-freedom gear pair with backlash of the literature (Kahraman and Singh):
/// m δ̈ + F_m(δ, δ̇, t) = F, a rectangular mesh stiffness k̄ (1 ± 5 %) (two pairs over the first
/// half of the mesh period, one over the second), ζ = 0.02, static deflection 10 µm, backlash
/// 20 µm. Near the primary resonance it softens: a no-impact and a contact-loss orbit coexist.
struct Sdof {
    m: f64,
    kbar: f64,
    c: f64,
    f: f64,
    b: f64,
    red: ReducedModel,
    lookup: MeshStiffnessLookup,
}

impl Sdof {
    fn new() -> Self {
        let (m, kbar, zeta, f, b) = (0.1, 1e8, 0.02, 1000.0, 20e-6);
        let c = 2.0 * zeta * f64::sqrt(kbar * m);
        let pb = 0.01;
        let rb = pb * 20.0 / (2.0 * std::f64::consts::PI);
        let lookup = MeshStiffnessLookup::rectangular(1.05 * kbar, 0.95 * kbar, 0.5, pb, rb);
        let red = ReducedModel::single_dof(m, lookup.clone(), c, f, b, 20).unwrap();
        Self {
            m,
            kbar,
            c,
            f,
            b,
            red,
            lookup,
        }
    }

    /// The period at mesh frequency r ω_n, on `steps` steps.
    fn period(&self, r: f64, steps: usize) -> NonlinearPeriod<'_> {
        let wn = (self.kbar / self.m).sqrt();
        let omega = self.lookup.cycle_angle() * r * wn / (2.0 * std::f64::consts::PI);
        NonlinearPeriod::new(
            &self.red,
            &PeriodGrid::new(&self.lookup, omega, steps),
            self.b,
        )
        .unwrap()
    }

    /// (δ, δ̇) of block state `z`.
    fn physical(&self, z: &[f64]) -> (f64, f64) {
        let y = self.red.basis().from_block(z);
        let w = (self.kbar / self.m).sqrt();
        (y[0] / (w * self.m.sqrt()), y[1] / self.m.sqrt())
    }

    /// The mesh force of the pinned law.
    fn force(&self, k: f64, d: f64, v: f64) -> f64 {
        if d > 0.0 {
            k * d + self.c * v
        } else if d < -self.b {
            k * (d + self.b) + self.c * v
        } else {
            0.0
        }
    }

    /// An independent reference: classical RK4 at 4,000 steps per mesh period (the stiffness
    /// jumps on step boundaries, contact events not located) from (δ, δ̇) for `periods` mesh
    /// periods; the RMS of the mesh force over the last `measured` periods and the number of
    /// contact losses in them.
    fn rk4(&self, r: f64, start: (f64, f64), periods: usize, measured: usize) -> (f64, usize) {
        let wn = (self.kbar / self.m).sqrt();
        let t_mesh = 2.0 * std::f64::consts::PI / (r * wn);
        let n = 4000;
        let h = t_mesh / n as f64;
        let (mut d, mut v) = start;
        let (mut s1, mut s2, mut t, mut losses) = (0.0, 0.0, 0.0, 0);
        let kbar = self.kbar;
        for p in 0..periods {
            for i in 0..n {
                let k = if i < n / 2 { 1.05 * kbar } else { 0.95 * kbar };
                let acc = |d: f64, v: f64| (self.f - self.force(k, d, v)) / self.m;
                let (k1d, k1v) = (v, acc(d, v));
                let (k2d, k2v) = (v + 0.5 * h * k1v, acc(d + 0.5 * h * k1d, v + 0.5 * h * k1v));
                let (k3d, k3v) = (v + 0.5 * h * k2v, acc(d + 0.5 * h * k2d, v + 0.5 * h * k2v));
                let (k4d, k4v) = (v + h * k3v, acc(d + h * k3d, v + h * k3v));
                let f0 = self.force(k, d, v);
                let was = d > 0.0;
                d += h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
                v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
                if p >= periods - measured {
                    let f1 = self.force(k, d, v);
                    s1 += 0.5 * h * (f0 + f1);
                    s2 += 0.5 * h * (f0 * f0 + f1 * f1);
                    t += h;
                    losses += usize::from(was && d <= 0.0);
                }
            }
        }
        let mean = s1 / t;
        ((s2 / t - mean * mean).sqrt(), losses / measured)
    }
}

#[test]
fn a_single_degree_of_freedom_pair_with_backlash_has_two_stable_orbits_that_long_runs_reach() {
    let sys = Sdof::new();
    let r = 0.9;
    let stable = |o: &hcr_explorer::sim::gearbox::nonlinear::Orbit| {
        o.monodromy
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max)
            < 1.0
    };
    // The no-impact orbit: from the linear solution.
    let p = sys.period(r, 2000);
    let grid_lin = sys
        .red
        .period_map(p.grid())
        .unwrap()
        .periodic_start()
        .unwrap()
        .0;
    let low = orbit(&p, &grid_lin).unwrap();
    // The contact-loss orbit: followed down from r = 1.02, where it is the only one.
    let mut z = None;
    let mut rr = 1.02;
    while rr > r + 1e-9 {
        let q = sys.period(rr, 2000);
        let start = z.unwrap_or_else(|| {
            sys.red
                .period_map(q.grid())
                .unwrap()
                .periodic_start()
                .unwrap()
                .0
        });
        let o = orbit(&q, &start).unwrap();
        assert!(stable(&o), "r = {rr}: the branch is stable");
        z = Some(o.z0);
        rr -= 0.012;
    }
    let high = orbit(&p, &z.unwrap()).unwrap();
    assert!(stable(&low) && stable(&high));
    assert_eq!(low.events.events, 0, "the low orbit keeps contact");
    assert_eq!(
        high.events.events, 2,
        "the high orbit loses and regains contact"
    );
    let (rms_low, _) = orbit_rms(&p, &low.z0);
    let (rms_high, _) = orbit_rms(&p, &high.z0);
    assert!(rms_high > 1.5 * rms_low, "{rms_low} vs {rms_high}");
    // Independent long runs: from rest at the static deflection the pair settles on the low
    // orbit; from (near) the high orbit's state it stays on the high one. Each within 0.1 % (measured: 1e-5).
    let (ref_low, loss_low) = sys.rk4(r, (sys.f / sys.kbar, 0.0), 600, 200);
    let (d, v) = sys.physical(&high.z0);
    let (ref_high, loss_high) = sys.rk4(r, (d * 1.01, v), 600, 200);
    assert!(
        rel(rms_low, ref_low) < 1e-3,
        "low {rms_low} vs RK4 {ref_low}"
    );
    assert!(
        rel(rms_high, ref_high) < 1e-3,
        "high {rms_high} vs RK4 {ref_high}"
    );
    assert_eq!((loss_low, loss_high), (0, 1), "contact losses per period");
}

#[test]
fn the_full_model_nonlinear_newmark_path_converges_at_second_order_through_contact_loss() {
    // Standard at 4,000 rpm loses contact twice per period. The full model from the static
    // state for 60 mesh periods on grids 16, 32, 64 times finer than the Floquet grid: the
    // mesh deflection at the end (the same physical time) changes by about 4 times less per
    // halving (measured 4.1), with the contact events located inside the steps. The coarser
    // grids 4 and 8 are not yet asymptotic here: their differences do not shrink (2.7e-10,
    // then 4.9e-10), and the 8 × grid's end value moved by 1e-5 relative when k(θ) changed in
    // its last bits, a contact event that grazes the threshold on that grid.
    use hcr_explorer::sim::gearbox::{
        ContactLaw, GearboxModel, GearboxSpec, Newmark, NewmarkParams,
    };
    use hcr_explorer::sim::stiffness::StiffnessOptions;
    use hcr_explorer::sim::tvms::Tvms;
    let pair = super::common::paper_pairs()[0].clone();
    let t = Tvms::compute(&pair, &StiffnessOptions::default(), 128).unwrap();
    let mut spec = GearboxSpec::reference();
    spec.contact = ContactLaw::Nonlinear;
    let model = GearboxModel::new(&spec, &pair, t.lookup()).unwrap();
    let d = hcr_explorer::sim::gearbox::PreparedDesign::new("Standard", model).unwrap();
    let s = RunSettings::default();
    let rpm = 4000.0;
    let base = s.grid(&d.modes, &d.model.mesh.stiffness, d.model.teeth[0], rpm);
    let periods = 60;
    let run = |r: usize| {
        let grid = base.refined(r);
        let steps = grid.steps() * periods;
        let mut nm = Newmark::new(d.model.system(), grid, NewmarkParams::default()).unwrap();
        let mut st = nm.initial_state(d.static_state.u.clone()).unwrap();
        let mut apart = 0;
        let mut last = None;
        for _ in 0..steps {
            let out = nm.step(&mut st).unwrap();
            apart += usize::from(out.separated);
            last = Some(out.delta);
        }
        (last.unwrap(), apart)
    };
    let x: Vec<(f64, usize)> = [16, 32, 64].iter().map(|&r| run(r)).collect();
    assert!(x.iter().all(|&(_, a)| a > 0), "the teeth separate: {x:?}");
    let e1 = (x[0].0 - x[1].0).abs();
    let e2 = (x[1].0 - x[2].0).abs();
    let ratio = e1 / e2;
    assert!((3.0..6.0).contains(&ratio), "ratio {ratio:.2}: {x:?}");
}

#[test]
fn without_backlash_the_nonlinear_mesh_is_the_linear_one() {
    // b = 0: the back flanks take over where the drive flanks let go, with the same stiffness
    // and damping, so F = k δ + c δ̇ on both sides. At 4,000 rpm, where 100 µm of backlash lets
    // the teeth separate, both paths give the linear answer.
    use hcr_explorer::sim::gearbox::{
        ContactLaw, GearboxModel, GearboxSpec, Newmark, NewmarkParams,
    };
    use hcr_explorer::sim::stiffness::StiffnessOptions;
    use hcr_explorer::sim::tvms::Tvms;
    let pair = super::common::paper_pairs()[0].clone();
    let mut spec = pair.spec.clone();
    spec.backlash = Some(0.0);
    let pair = GearPair::new(spec).unwrap();
    assert_eq!(pair.backlash, 0.0);
    let t = Tvms::compute(&pair, &StiffnessOptions::default(), 128).unwrap();
    let mut gb = GearboxSpec::reference();
    let linear = GearboxModel::new(&gb, &pair, t.lookup()).unwrap();
    gb.contact = ContactLaw::Nonlinear;
    let nonlinear = GearboxModel::new(&gb, &pair, t.lookup()).unwrap();
    let d = hcr_explorer::sim::gearbox::PreparedDesign::new("b0", nonlinear).unwrap();
    let s = RunSettings::default();
    let rpm = 4000.0;
    let red = d.reduced(&s, rpm).unwrap();
    let (lin, _) = periodic_steady_state(&red, &d.modes, rpm, &s, false).unwrap();
    let nl = nonlinear_steady_state(&red, &d.modes, rpm, &s, None, false).unwrap();
    assert_eq!(nl.state.contact.unwrap().events, 0);
    assert!(rel(nl.state.dmf.rms, lin.dmf.rms) < 1e-12);
    assert!(rel(nl.state.dmf.pp, lin.dmf.pp) < 1e-12);
    // The full model, 20 mesh periods from the static state: the same deflections.
    let grid = s.grid(&d.modes, &d.model.mesh.stiffness, d.model.teeth[0], rpm);
    let steps = 20 * grid.steps();
    let mut a = Newmark::new(linear.system(), grid.clone(), NewmarkParams::default()).unwrap();
    let mut b = Newmark::new(d.model.system(), grid, NewmarkParams::default()).unwrap();
    let mut sa = a.initial_state(d.static_state.u.clone()).unwrap();
    let mut sb = b.initial_state(d.static_state.u.clone()).unwrap();
    let mut apart = 0;
    for _ in 0..steps {
        let (oa, ob) = (a.step(&mut sa).unwrap(), b.step(&mut sb).unwrap());
        apart += usize::from(oa.delta < 0.0);
        assert!((oa.delta - ob.delta).abs() <= 1e-12 * oa.delta.abs().max(1e-9));
    }
    assert!(apart > 0, "δ does go negative at this speed");
}

#[test]
fn pseudo_arclength_turns_where_fixed_speed_newton_loses_the_branch() {
    use hcr_explorer::sim::gearbox::arclength::trace;
    use hcr_explorer::sim::gearbox::continuation::{follow, Branch};
    let s = RunSettings::default();
    let d = design(0);
    // The Standard's stable orbit at 2,500 rpm: the lower branch of a softening resonance whose
    // overhang lies between two grid speeds of the default sweep.
    let start = follow(&d, &[2500.0], &s, Branch::Up, &|| false, &mut |_, _| {});
    assert!(start[0].is_stable());
    let c = trace(&d, &s, 2500.0, &start[0].z0, true, (2450.0, 2620.0), 100.0).unwrap();
    assert_eq!(c.folds.len(), 2, "folds {:?}", c.folds);
    let (f1, f2) = (c.folds[0].speed_rpm, c.folds[1].speed_rpm);
    assert!(f1 > f2 + 10.0, "an overhang: {f1} then {f2}");
    // Between the folds the curve carries the unstable middle branch (a multiplier passes +1
    // at each fold): the points where the speed turns back (i1) and turns again (i2).
    let speed: Vec<f64> = c.points.iter().map(|p| p.speed_rpm).collect();
    let i1 = (0..speed.len() - 1)
        .find(|&k| speed[k + 1] < speed[k])
        .unwrap();
    let i2 = (i1..speed.len() - 1)
        .find(|&k| speed[k + 1] > speed[k])
        .unwrap();
    assert!(speed[i1] <= f1 + 1e-9 && speed[i2] >= f2 - 1e-9);
    assert!(i2 > i1 + 2, "points on the middle branch");
    assert!(
        c.points[i1 + 1..i2].iter().all(|p| !p.is_stable()),
        "the middle branch is unstable"
    );
    assert!(
        c.points[..i1].iter().all(|p| p.is_stable()),
        "the lower branch up to the fold is stable"
    );
    // Independent: plain Newton at fixed speeds, stepping 1 rpm up the lower branch on the same
    // reduced model and step counts, finds it up to the first fold and not past it. It starts
    // where the teeth already separate for part of the period (Newton's Jacobian is singular at
    // the grazing speed where that begins, a few rpm lower).
    let from = c.points[..i1]
        .iter()
        .rfind(|p| p.speed_rpm < f1 - 8.0)
        .unwrap();
    assert!(from.state.contact.unwrap().free_fraction > 0.0);
    let red = d.reduced(&s, 2500.0).unwrap();
    let steps = s.steps_at(&d.modes, red.teeth_pinion, 2500.0);
    let period = |rpm: f64| {
        let grid = PeriodGrid::new(red.lookup(), hcr_explorer::units::rpm_to_rad_s(rpm), steps);
        NonlinearPeriod::new(&red, &grid, red.backlash).unwrap()
    };
    let mut z = from.z0.clone();
    let mut rms = orbit_rms(&period(from.speed_rpm), &z).0;
    let mut last_found = from.speed_rpm;
    let mut rpm = from.speed_rpm;
    while rpm < f1 + 10.0 {
        rpm += 1.0;
        let p = period(rpm);
        match orbit(&p, &z) {
            Ok(o) => {
                let r = orbit_rms(&p, &o.z0).0;
                if rel(r, rms) > 0.05 {
                    break; // landed on another branch
                }
                z = o.z0;
                rms = r;
                last_found = rpm;
            }
            Err(_) => break,
        }
    }
    assert!(
        last_found <= f1 && last_found >= f1 - 3.0,
        "fixed-speed Newton holds the branch to {last_found} rpm, the fold is at {f1:.2} rpm"
    );
}

#[test]
fn a_fixed_speed_step_over_a_fold_is_a_jump_on_both_branches() {
    use hcr_explorer::sim::gearbox::continuation::{follow, Branch};
    // Standard at 2,400-2,700 rpm in 100 rpm steps: the softening overhang of the previous test
    // lies inside one step, the lower branch ending at the fold near 2,561 rpm and the upper one
    // at the fold near 2,520 rpm. Fixed-speed Newton steps from one branch onto the other
    // without failing (both orbits are stable), so the jump must come from the fold check: the
    // run-up can only jump between 2,500 and 2,600 rpm (it holds the lower branch at 2,500 and
    // is on the upper one at 2,600), and the run-down in the same interval (the other way), so
    // each flags it at the speed it lands on, and nowhere else.
    let s = RunSettings::default();
    let d = design(0);
    let speeds = [2400.0, 2500.0, 2600.0, 2700.0];
    let jumps = |b: Branch| -> Vec<f64> {
        follow(&d, &speeds, &s, b, &|| false, &mut |_, _| {})
            .iter()
            .zip(speeds)
            .filter(|(p, _)| p.jumped)
            .map(|(_, v)| v)
            .collect()
    };
    assert_eq!(jumps(Branch::Up), vec![2600.0], "the run-up");
    assert_eq!(jumps(Branch::Down), vec![2500.0], "the run-down");
}

#[test]
fn the_run_down_impact_orbit_that_coexists_at_6000_rpm_is_stable_on_every_floquet_grid() {
    use hcr_explorer::sim::gearbox::continuation::{follow, Branch};
    use hcr_explorer::sim::gearbox::nonlinear::nonlinear_steady_state;
    use hcr_explorer::sim::gearbox::speed_grid;
    // Standard, the run-down of the default sweep from 15,000 rpm to 6,000 rpm: below the
    // jump at 7,700 rpm it rides a large impact orbit (contact lost and back flanks hit every
    // period) beside the run-up's small orbit with the teeth in contact. Whether a run-down
    // lands on it depends on the transient after the jump; the orbit itself, once found, must
    // not be an artefact of the Floquet grid: on grids 2 and 4 times finer (the measuring grid
    // kept) Newton from it finds the same orbit, stable each time, its largest multiplier
    // converging with a margin to 1 far above the change from grid to grid.
    let s = RunSettings::default();
    let d = design(0);
    let speeds = speed_grid(6000.0, 15000.0, 100.0);
    let down = follow(&d, &speeds, &s, Branch::Down, &|| false, &mut |_, _| {});
    let at = &down[0];
    let large = at.state.as_ref().unwrap();
    assert!(
        at.is_stable(),
        "the run-down's orbit at 6,000 rpm is stable"
    );
    assert!(
        large.contact.as_ref().unwrap().back_impacts > 0,
        "the run-down is on the impact orbit at 6,000 rpm: {large:?}"
    );
    let up = follow(&d, &[6000.0], &s, Branch::Up, &|| false, &mut |_, _| {});
    let small = up[0].state.as_ref().unwrap();
    assert!(up[0].is_stable() && small.dmf.rms * 5.0 < large.dmf.rms);
    let mut mu = Vec::new();
    for f in [1usize, 2, 4] {
        let mut sf = s;
        sf.steps_per_period *= f;
        sf.steps_per_mode_period *= f;
        sf.refinement = s.refinement / f;
        let red = d.reduced(&sf, 6000.0).unwrap();
        let o = nonlinear_steady_state(&red, &d.modes, 6000.0, &sf, Some(&at.z0), false).unwrap();
        assert!(
            rel(o.state.dmf.rms, large.dmf.rms) < 1e-5,
            "grid ×{f}: DMF RMS {} against {}",
            o.state.dmf.rms,
            large.dmf.rms
        );
        assert!(o.state.contact.unwrap().back_impacts > 0);
        mu.push(o.state.max_multiplier().unwrap());
    }
    let (d1, d2) = ((mu[1] - mu[0]).abs(), (mu[2] - mu[1]).abs());
    assert!(d2 < 0.5 * d1, "the multiplier converges: {mu:?}");
    assert!(
        1.0 - mu[2] > 5.0 * d1,
        "stable by a margin above the grid's effect: {mu:?}"
    );
}

#[test]
fn a_quasi_periodic_sequence_has_a_line_spectrum_and_a_chaotic_one_does_not() {
    use hcr_explorer::sim::gearbox::nonlinear::{poincare_lines, TORUS_LINES, TORUS_RESIDUAL};
    // A point turning on a smooth closed curve by an irrational angle each period (the golden
    // mean): a pure point spectrum, lines at ρ, 2ρ, 3ρ folded into 0 to 0.5.
    let rho = (5f64.sqrt() - 1.0) / 2.0;
    let phase = |k: usize| std::f64::consts::TAU * rho * k as f64;
    let torus: Vec<f64> = (0..400)
        .map(|k| {
            2.0 + phase(k).cos()
                + 0.3 * (2.0 * phase(k) + 1.0).cos()
                + 0.05 * (3.0 * phase(k)).sin()
        })
        .collect();
    let t = poincare_lines(&torus, TORUS_LINES).unwrap();
    assert!(t.residual < 0.1 * TORUS_RESIDUAL, "{t:?}");
    // The strongest line is ρ folded: 1 − 0.618 = 0.382 cycles per period.
    assert!((t.line - (1.0 - rho)).abs() < 1e-3, "{t:?}");
    assert!(t.half_share < 1e-3);
    // The logistic map at r = 4 (fully chaotic, a continuous spectrum): far from a few lines.
    let mut x = 0.2345;
    let chaos: Vec<f64> = (0..400)
        .map(|_| {
            x = 4.0 * x * (1.0 - x);
            x
        })
        .collect();
    let c = poincare_lines(&chaos, TORUS_LINES).unwrap();
    assert!(c.residual > 100.0 * TORUS_RESIDUAL, "{c:?}");
    // A period-2 sequence with a small quasi-periodic modulation: lines, most of the power at
    // half the mesh frequency, the modulation's line at ρ folded.
    let p2: Vec<f64> = (0..400)
        .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 } * (1.0 + 0.01 * phase(k).cos()))
        .collect();
    let q = poincare_lines(&p2, TORUS_LINES).unwrap();
    assert!(q.residual < TORUS_RESIDUAL && q.half_share > 0.99, "{q:?}");
    // Equal mean squares in the period-2 part and the quasi-periodic one: half the power at
    // half the mesh frequency (the one-sided spectrum counts each interior bin's ± pair).
    let even: Vec<f64> = (0..400)
        .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 } + 2f64.sqrt() * phase(k).cos())
        .collect();
    let e = poincare_lines(&even, TORUS_LINES).unwrap();
    assert!((e.half_share - 0.5).abs() < 0.02, "{e:?}");
}

#[test]
fn where_the_orbit_lost_stability_by_a_complex_pair_the_long_run_is_a_torus_at_its_angle() {
    use hcr_explorer::sim::floquet::multipliers;
    use hcr_explorer::sim::gearbox::nonlinear::{long_run, Periodicity, LONG_RUN_PERIODS};
    // HCR at 10,000 rpm, inside the band without a stable period-1 orbit: the orbit is unstable
    // through a complex pair of Floquet multipliers outside the unit circle (a Neimark–Sacker
    // bifurcation), after which theory expects the motion on a torus whose rotation once a mesh
    // period is near arg μ / 2π. The long run from rest classifies its Poincaré samples without
    // the multipliers: it must find the torus and its line there.
    let s = RunSettings::default();
    let d = design(1);
    let rpm = 10_000.0;
    let red = d.reduced(&s, rpm).unwrap();
    let steady = nonlinear_steady_state(&red, &d.modes, rpm, &s, None, false).unwrap();
    let grid = default_grid(&red, &d.modes, rpm, &s);
    let period = NonlinearPeriod::new(&red, &grid, red.backlash).unwrap();
    let o = orbit(&period, &steady.z0).unwrap();
    let mu = multipliers(&o.monodromy).unwrap();
    let critical = mu[0];
    assert!(
        critical.norm() > 1.0 && critical.im.abs() > 1e-3,
        "the least stable multiplier is a complex pair outside the unit circle: {:?}",
        &mu[..4]
    );
    let angle = (critical.arg() / std::f64::consts::TAU).abs();
    let folded = angle.min(1.0 - angle);
    let run = long_run(&red, &d.modes, rpm, &s, red.static_z(), LONG_RUN_PERIODS).unwrap();
    assert_eq!(run.periodicity, Periodicity::Torus, "{run:?}");
    let line = run.torus.unwrap().line;
    assert!(
        (line - folded).abs() < 0.03,
        "the torus's line at {line:.4} cycles per period, the critical multiplier's angle {folded:.4}"
    );
}
