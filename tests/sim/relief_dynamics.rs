//! Tip relief in the dynamics: the per-pair mesh law on the nonlinear mesh of the reduced
//! model. Without relief it is the plain law; at low speed its deflection is the loaded static
//! transmission error of the quasi-static load sharing (an independent computation); its pair
//! events converge at second order; its Jacobian matches finite differences.

use hcr_explorer::sim::gearbox::nonlinear::{
    nonlinear_steady_state, orbit, NonlinearPeriod, PeriodEvents,
};
use hcr_explorer::sim::gearbox::{
    ContactLaw, GearboxModel, GearboxSpec, PreparedDesign, RunSettings,
};
use hcr_explorer::sim::geometry::GearPair;
use hcr_explorer::sim::harris::long_relief_length;
use hcr_explorer::sim::relief::{Relief, ReliefShape};
use hcr_explorer::sim::ste::LoadedContact;
use hcr_explorer::sim::stiffness::StiffnessOptions;
use hcr_explorer::sim::tvms::Tvms;
use nalgebra::DMatrix;

use super::common::paper_pairs;
use super::nonlinear::{orbit_rms, periodic_setup as setup, rel};

/// `pair` in the reference gearbox with the contact law `contact`, its lookup carrying tip
/// relief `relief` where given (the plain lookup otherwise), and its mesh stiffness.
fn prepared(
    pair: &GearPair,
    contact: ContactLaw,
    relief: Option<&Relief>,
) -> (PreparedDesign, Tvms) {
    let t = Tvms::compute(pair, &StiffnessOptions::default(), 128).unwrap();
    let lookup = relief.map_or_else(|| t.lookup(), |r| t.lookup_with_relief(r));
    let mut spec = GearboxSpec::reference();
    spec.contact = contact;
    let model = GearboxModel::new(&spec, pair, lookup).unwrap();
    (PreparedDesign::new("design", model).unwrap(), t)
}

/// Design `i` of the paper in the reference gearbox with tip relief `relief` carried by its
/// lookup, and its mesh stiffness.
fn relieved(i: usize, relief: &Relief) -> (PreparedDesign, Tvms) {
    prepared(
        &paper_pairs()[i],
        GearboxSpec::reference().contact,
        Some(relief),
    )
}

/// A long linear relief of `amount` (m) on both tips of design `i`: the zone where one pair
/// more is in contact.
fn long_relief(i: usize, amount: f64) -> Relief {
    let pair = &paper_pairs()[i];
    Relief::symmetric(amount, long_relief_length(pair), ReliefShape::Linear)
}

#[test]
fn without_relief_the_per_pair_law_is_the_plain_one() {
    // The per-pair law with every gap 0 loads every pair at once: K = Σ k_j = k(θ). Where the
    // teeth separate (4,000 rpm) and where they do not (3,000 and 12,000 rpm), both designs;
    // where they do not, it is also the linear mesh's answer.
    let s = RunSettings::default();
    for (i, rpm) in [(0, 4000.0), (0, 3000.0), (1, 4000.0), (1, 12000.0)] {
        let plain = super::dynamics::design(i);
        let (per_pair, _) = relieved(i, &Relief::NONE);
        let rp = plain.reduced(&s, rpm).unwrap();
        let rq = per_pair.reduced(&s, rpm).unwrap();
        let a = nonlinear_steady_state(&rp, &plain.modes, rpm, &s, None, false).unwrap();
        let b = nonlinear_steady_state(&rq, &per_pair.modes, rpm, &s, None, false).unwrap();
        let (ca, cb) = (a.state.contact.unwrap(), b.state.contact.unwrap());
        assert_eq!(ca.events, cb.events, "{rpm} rpm contact events");
        assert_eq!(cb.pair_events, 0, "{rpm} rpm: no gap to close");
        assert!(
            rel(b.state.dmf.rms, a.state.dmf.rms) < 1e-9,
            "{rpm} rpm DMF RMS"
        );
        assert!(
            rel(b.state.dmf.pp, a.state.dmf.pp) < 1e-9,
            "{rpm} rpm DMF P-P"
        );
        let (ma, mb) = (
            a.state.floquet.unwrap().max_multiplier,
            b.state.floquet.unwrap().max_multiplier,
        );
        assert!((ma - mb).abs() < 1e-9, "{rpm} rpm multiplier {ma} vs {mb}");
        if cb.events == 0 {
            // Where the teeth stay in contact, today's linear answer.
            let (lin, _) = hcr_explorer::sim::gearbox::periodic_steady_state(
                &rq,
                &per_pair.modes,
                rpm,
                &s,
                false,
            )
            .unwrap();
            assert!(rel(b.state.dmf.rms, lin.dmf.rms) < 1e-9, "{rpm} rpm linear");
            assert!(
                rel(b.state.dmf.pp, lin.dmf.pp) < 1e-9,
                "{rpm} rpm linear P-P"
            );
        }
    }
}

#[test]
fn at_low_speed_the_dynamic_deflection_is_the_loaded_static_transmission_error() {
    // At 10 rpm the mesh frequency (6 Hz for the Standard pair) is far below every mode
    // coupled to the mesh, so the dynamic δ(t) is quasi-static: the loaded STE of the
    // quasi-static load sharing at the same cycle position (an independent computation: an
    // exact solve of Σ k_j max(δ − e_j, 0) = T₁ / r_b1 per position, no dynamics). What is
    // left is the mesh damping force c_m δ̇ (first order in the speed) and inertia (second
    // order): three times the speed, at least twice the difference. Both reliefs are deeper
    // than the deflection, so no pair takes up load the instant it enters contact: a relief
    // shallower than that leaves a jump of the force at the path's ends, which rings the
    // lightly damped modes at any speed (the unmodified pair does the same).
    let s = RunSettings::default();
    let torque = GearboxSpec::reference().input_torque;
    let parabolic = |i: usize| {
        let mut r = long_relief(i, 14e-6);
        r.shape = ReliefShape::Parabolic;
        r.gear.amount = 12e-6;
        r
    };
    for i in [0, 1] {
        for relief in [long_relief(i, 10e-6), parabolic(i)] {
            let (d, t) = relieved(i, &relief);
            let ste = LoadedContact::compute(&paper_pairs()[i], &t, &relief, torque).unwrap();
            // The static solve at cycle position σ: each pair's stiffness there (the same
            // single-pair curve) and its gap, from the left or the right of a jump.
            let force = torque / t.pinion_base_radius;
            let side = |sigma: f64, right: bool| {
                let sigma = if right {
                    sigma
                } else {
                    sigma - 1e-12 * t.base_pitch
                };
                let theta = sigma.max(0.0) / t.pinion_base_radius;
                let k = t.pairs_stiffness_at(theta);
                let at = t.cycle_position(theta);
                let e: Vec<f64> = (0..k.len())
                    .map(|j| {
                        let s = (t.path_start + at + j as f64 * t.base_pitch).min(t.path_end);
                        relief.gap(s, t.path_start, t.path_end)
                    })
                    .collect();
                let mut f = vec![0.0; k.len()];
                hcr_explorer::sim::ste::share_load(&k, &e, force, &mut f).0
            };
            let worst_at = |rpm: f64| {
                let red = d.reduced(&s, rpm).unwrap();
                let nl = nonlinear_steady_state(&red, &d.modes, rpm, &s, None, true).unwrap();
                let c = nl.state.contact.unwrap();
                assert!(c.pair_events >= 1, "pairs take up or give off load");
                assert_eq!(c.events, 0, "the flanks stay in contact");
                let h = nl.history.unwrap();
                let period = t.cycle_angle() / hcr_explorer::units::rpm_to_rad_s(rpm);
                h.t.iter()
                    .zip(&h.delta)
                    .map(|(tt, delta)| {
                        let sigma = t.base_pitch * (tt / period).min(1.0);
                        (delta - side(sigma, false))
                            .abs()
                            .min((delta - side(sigma, true)).abs())
                    })
                    .fold(0.0_f64, f64::max)
            };
            let (w30, w10) = (worst_at(30.0), worst_at(10.0));
            let pp = ste.ste.peak_to_peak;
            assert!(pp > 0.2e-6, "a relief that shapes the STE");
            assert!(
                w10 < 0.01 * pp,
                "design {i}: {w10:e} m against P-P {pp:e} m"
            );
            assert!(
                w10 < 0.5 * w30,
                "design {i}: {w10:e} m at 10 rpm, {w30:e} at 30"
            );
        }
    }
}

#[test]
fn pair_events_converge_at_second_order() {
    // With tip relief each pair takes up its load where its gap closes, inside a step: located
    // there, the orbit's DMF RMS converges at second order on grids 2, 4, 8, 16 times finer
    // (the differences fall by 4.0–4.6 per halving; at 9,000 rpm the Standard pair's entering
    // pair takes up load in contact and gives it off only when it leaves at s_E, a node).
    for (i, rpm) in [(0, 2500.0), (0, 9000.0), (1, 7000.0), (1, 9000.0)] {
        let (d, _) = relieved(i, &long_relief(i, 10e-6));
        let (red, grid, start) = setup(&d, rpm);
        let x: Vec<(f64, PeriodEvents)> = [2, 4, 8, 16]
            .iter()
            .map(|&r| {
                let p = NonlinearPeriod::new(&red, &grid.refined(r), red.backlash).unwrap();
                orbit_rms(&p, &start)
            })
            .collect();
        assert!(
            x.iter().all(|(_, e)| e.pair_events >= 1),
            "{rpm} rpm: pair events {x:?}"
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
fn the_jacobian_with_relief_matches_finite_differences() {
    // Pair events (a kink of the force: no saltation) at 4,000 rpm; at 7,700 rpm (the
    // Standard pair's resonance) with a 20 µm relief also contact loss, free flight and a
    // back-side impact in each period, with the pairs' gaps moving the drive flanks'
    // threshold (the saltation divides by ẋ − Ẋ).
    for (amount, rpm, contact_events) in [(10e-6, 4000.0, 0), (20e-6, 7700.0, 4)] {
        let (d, _) = relieved(0, &long_relief(0, amount));
        let (red, grid, start) = setup(&d, rpm);
        let p = NonlinearPeriod::new(&red, &grid, red.backlash).unwrap();
        let o = orbit(&p, &start).unwrap();
        assert!(o.events.pair_events >= 1, "{rpm} rpm: {:?}", o.events);
        assert_eq!(o.events.events, contact_events, "{rpm} rpm: {:?}", o.events);
        let n = o.z0.len();
        let scale = o.z0.iter().map(|x| x * x).sum::<f64>().sqrt();
        let h = 1e-7 * scale;
        let mut fd = DMatrix::zeros(n, n);
        for j in 0..n {
            let mut a = o.z0.clone();
            let mut b = o.z0.clone();
            a[j] += h;
            b[j] -= h;
            let (ya, yb) = (p.map(&a).unwrap(), p.map(&b).unwrap());
            for k in 0..n {
                fd[(k, j)] = (ya[k] - yb[k]) / (2.0 * h);
            }
        }
        // The saltation matrix is the continuous one; the discrete map differs by O(Δt)
        // (measured: 3e-4 and 5e-4).
        let diff = (&fd - &o.monodromy).norm() / fd.norm();
        assert!(diff < 1e-2, "{rpm} rpm: relative difference {diff:.2e}");
        let top = |m: &DMatrix<f64>| {
            let mut v: Vec<f64> = m.complex_eigenvalues().iter().map(|c| c.norm()).collect();
            v.sort_by(|a, b| b.total_cmp(a));
            v[0]
        };
        assert!(
            (top(&fd) - top(&o.monodromy)).abs() < 1e-6,
            "{rpm} rpm: largest multiplier"
        );
    }
}

/// Design `i` with `relief` on the nonlinear mesh (the Newmark path reads the contact law from
/// the model).
fn relieved_nonlinear(i: usize, relief: &Relief) -> PreparedDesign {
    prepared(&paper_pairs()[i], ContactLaw::Nonlinear, Some(relief)).0
}

/// The mesh force at the end of each of `periods` mesh periods of the full model's Newmark
/// path from the static state at `rpm`.
fn newmark_forces(d: &PreparedDesign, rpm: f64, periods: usize) -> Vec<f64> {
    use hcr_explorer::sim::gearbox::{Newmark, NewmarkParams};
    let s = RunSettings::default();
    let grid = s.grid(&d.modes, &d.model.mesh.stiffness, d.model.teeth[0], rpm);
    let steps = grid.steps();
    let mut nm = Newmark::new(d.model.system(), grid, NewmarkParams::default()).unwrap();
    let mut st = nm.initial_state(d.static_state.u.clone()).unwrap();
    let mut out = Vec::new();
    for k in 1..=periods * steps {
        let o = nm.step(&mut st).unwrap();
        if k % steps == 0 {
            out.push(o.force);
        }
    }
    out
}

#[test]
fn the_full_model_carries_the_relief_as_the_reduced_one_does() {
    // The Newmark path of the full model integrates the same per-pair law on δ directly (its
    // thresholds the gaps e_j(t)). Without relief it is the plain law; with one, its
    // transient from the static state follows the reduced model's (a different model: every
    // mode, no static correction) period by period.
    let rpm = 3000.0;
    let plain = prepared(&paper_pairs()[0], ContactLaw::Nonlinear, None).0;
    let a = newmark_forces(&plain, 4000.0, 10);
    let b = newmark_forces(&relieved_nonlinear(0, &Relief::NONE), 4000.0, 10);
    for (x, y) in a.iter().zip(&b) {
        assert!(rel(*y, *x) < 1e-9, "{x} vs {y}");
    }

    let relief = long_relief(0, 10e-6);
    let d = relieved_nonlinear(0, &relief);
    let full = newmark_forces(&d, rpm, 30);
    let s = RunSettings::default();
    let red = d.reduced(&s, rpm).unwrap();
    let grid = s.grid(&d.modes, &d.model.mesh.stiffness, d.model.teeth[0], rpm);
    let p = NonlinearPeriod::new(&red, &grid, red.backlash).unwrap();
    let mut z = red.static_z().to_vec();
    let mut reduced = Vec::new();
    for _ in 0..30 {
        let mut last = 0.0;
        p.run(&mut z, None, |pt| last = p.values(pt).force).unwrap();
        reduced.push(last);
    }
    let swing = full.iter().fold(0.0_f64, |m, f| m.max((f - full[0]).abs()));
    let worst = full
        .iter()
        .zip(&reduced)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    // Measured: 0.011 N over a 685 N swing.
    assert!(
        worst < 1e-3 * swing,
        "{worst} N apart over a {swing} N swing"
    );
    // And the relief does change the answer: the unmodified pair's transient is another one.
    let plain_full = newmark_forces(&plain, rpm, 30);
    let apart = full
        .iter()
        .zip(&plain_full)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(apart > 0.2 * swing, "{apart} N");
}

#[test]
fn without_backlash_the_per_pair_law_is_the_plain_one_too() {
    // b = 0: the back flanks' threshold is a gapless pair's, and a crossing passes both (no
    // zero-width free flight in between). With every gap 0 the per-pair law is the plain
    // law of zero backlash (F = k δ + c δ̇ on both sides), on the reduced model and on the
    // full model's Newmark path, at 4,000 rpm where 100 µm of backlash lets the teeth part.
    let pair = {
        let mut spec = paper_pairs()[0].spec.clone();
        spec.backlash = Some(0.0);
        GearPair::new(spec).unwrap()
    };
    let plain = prepared(&pair, ContactLaw::Nonlinear, None).0;
    let per_pair = prepared(&pair, ContactLaw::Nonlinear, Some(&Relief::NONE)).0;
    let s = RunSettings::default();
    let rpm = 4000.0;
    let (rp, rq) = (
        plain.reduced(&s, rpm).unwrap(),
        per_pair.reduced(&s, rpm).unwrap(),
    );
    let a = nonlinear_steady_state(&rp, &plain.modes, rpm, &s, None, false).unwrap();
    let b = nonlinear_steady_state(&rq, &per_pair.modes, rpm, &s, None, false).unwrap();
    assert_eq!(a.state.contact.unwrap().events, 0);
    assert_eq!(
        b.state.contact.unwrap().free_fraction,
        0.0,
        "no free flight"
    );
    // The per-pair law calls δ < 0 the back flanks (8 % of the period here) and splits the
    // step where δ crosses 0; the force is the same on both sides, so the split moves the
    // answer only by the step's own error (measured 2e-7).
    assert!(rel(b.state.dmf.rms, a.state.dmf.rms) < 1e-6);
    assert!(rel(b.state.dmf.pp, a.state.dmf.pp) < 1e-6);
    // The Newmark transient from the static state: its splits at δ = 0 change the discrete
    // answer by far less than the step itself does (measured at the tenth period: 1.9 N apart,
    // while halving the step moves the plain answer by 135 N; the gap then shrinks 6 and 10
    // times per halving, to the same limit).
    let run = |d: &PreparedDesign, refine: usize| {
        use hcr_explorer::sim::gearbox::{Newmark, NewmarkParams};
        let grid = s
            .grid(&d.modes, &d.model.mesh.stiffness, d.model.teeth[0], rpm)
            .refined(refine);
        let steps = grid.steps();
        let mut nm = Newmark::new(d.model.system(), grid, NewmarkParams::default()).unwrap();
        let mut st = nm.initial_state(d.static_state.u.clone()).unwrap();
        let mut last = 0.0;
        for _ in 0..10 * steps {
            last = nm.step(&mut st).unwrap().force;
        }
        last
    };
    let (p1, p2) = (run(&plain, 1), run(&plain, 2));
    let (q1, q2) = (run(&per_pair, 1), run(&per_pair, 2));
    assert!(
        (q1 - p1).abs() < 0.05 * (p2 - p1).abs(),
        "{q1} vs {p1} ({p2})"
    );
    assert!((q2 - p2).abs() < 0.5 * (q1 - p1).abs(), "{q2} vs {p2}");
}
