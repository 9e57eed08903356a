//! The Floquet machinery against cases with a known answer: the damped Meissner equation
//! (rectangular parametric stiffness, monodromy in closed form), the constant system (the
//! trapezoidal rule's own multipliers), and a forced periodic solution against a long run.

use hcr_explorer::sim::floquet::{
    least_stable, multipliers, BlockBasis, PeriodMap, RankOneSystem, Segment,
};
use nalgebra::{DMatrix, DVector, Matrix2};

/// ẍ + 2ζω₀ẋ + ω₀²(1 + ε s(t)) x = 0 with s = +1 on the first half period, −1 on the second.
fn meissner(omega0: f64, zeta: f64) -> RankOneSystem {
    RankOneSystem {
        a0: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -omega0 * omega0, -2.0 * zeta * omega0]),
        e: DVector::from_row_slice(&[0.0, -1.0]),
        f: DVector::from_row_slice(&[1.0, 0.0]),
        b0: DVector::zeros(2),
        d: 0.0,
    }
}

/// Exact largest |μ| of the damped Meissner equation with period `t`: x = e^{−ζω₀t} y turns
/// it into ÿ + (ω₀²(1 ± ε) − ζ²ω₀²) y = 0, piecewise constant, whose half-period transfer
/// matrices are rotations.
fn meissner_exact(omega0: f64, zeta: f64, eps: f64, t: f64) -> f64 {
    let half = |sign: f64| {
        let w2 = omega0 * omega0 * (1.0 + sign * eps) - (zeta * omega0).powi(2);
        assert!(w2 > 0.0);
        let w = w2.sqrt();
        let (s, c) = (w * t / 2.0).sin_cos();
        Matrix2::new(c, s / w, -w * s, c)
    };
    let m = half(-1.0) * half(1.0);
    let tr = m.trace();
    // det = 1: μ = (tr ± √(tr² − 4)) / 2.
    let rho = if tr.abs() > 2.0 {
        (tr.abs() + (tr * tr - 4.0).sqrt()) / 2.0
    } else {
        1.0
    };
    (-zeta * omega0 * t).exp() * rho
}

/// One period T of the rectangular parameter, κ = +εω₀² on the first half and −εω₀² on the
/// second: two segments of n/2 steps, so that both jumps (T/2 and T) sit on nodes and each
/// step sees a constant κ.
fn rectangular(basis: &BlockBasis, omega0: f64, eps: f64, t: f64, n: usize) -> PeriodMap<'_> {
    let k = eps * omega0 * omega0;
    let half = |v: f64| Segment::new(basis, t / n as f64, vec![v; n / 2 + 1]).unwrap();
    PeriodMap::new(basis, vec![half(k), half(-k)]).unwrap()
}

#[test]
fn damped_meissner_multipliers_match_the_closed_form_inside_and_outside_the_first_tongue() {
    let omega0 = 2.0 * std::f64::consts::PI * 100.0;
    let (zeta, eps) = (0.01, 0.2);
    let basis = BlockBasis::new(&meissner(omega0, zeta)).unwrap();
    let n = 4000;
    let mut unstable_seen = 0;
    let mut stable_seen = 0;
    // Parametric frequency Ω = 2π/T from 1.6 ω₀ to 2.4 ω₀: the first tongue sits at Ω ≈ 2ω₀,
    // half-width ≈ (2/π)·ε·ω₀·… in the rectangular case.
    for k in 0..=40 {
        let big_omega = omega0 * (1.6 + 0.02 * f64::from(k));
        let t = 2.0 * std::f64::consts::PI / big_omega;
        let phi = rectangular(&basis, omega0, eps, t, n).monodromy().unwrap();
        let ours = multipliers(&phi).unwrap()[0].norm();
        let exact = meissner_exact(omega0, zeta, eps, t);
        assert!(
            (ours - exact).abs() < 1e-4,
            "Ω/ω₀ = {:.2}: |μ| = {ours:.6}, exact {exact:.6}",
            big_omega / omega0
        );
        if exact > 1.0 + 1e-3 {
            assert!(ours > 1.0);
            unstable_seen += 1;
        } else if exact < 1.0 - 1e-3 {
            assert!(ours < 1.0);
            stable_seen += 1;
        }
    }
    // The scan crosses the tongue: both sides are represented.
    assert!(
        unstable_seen >= 5 && stable_seen >= 5,
        "{unstable_seen} {stable_seen}"
    );
}

#[test]
fn damping_closes_the_tongue_below_its_threshold() {
    // At the tongue's centre Ω = 2ω₀ the undamped growth per period is ρ₀; damping ζ keeps
    // the system stable while e^{−ζω₀T} ρ₀ < 1, i.e. below ζ* = ln ρ₀ / (ω₀ T).
    let omega0 = 2.0 * std::f64::consts::PI * 50.0;
    let eps = 0.1;
    let t = 2.0 * std::f64::consts::PI / (2.0 * omega0);
    let rho0 = meissner_exact(omega0, 0.0, eps, t);
    let zeta_star = rho0.ln() / (omega0 * t);
    let n = 4000;
    for (zeta, want_unstable) in [(0.8 * zeta_star, true), (1.2 * zeta_star, false)] {
        let basis = BlockBasis::new(&meissner(omega0, zeta)).unwrap();
        let phi = rectangular(&basis, omega0, eps, t, n).monodromy().unwrap();
        let mu = multipliers(&phi).unwrap()[0].norm();
        assert_eq!(
            mu > 1.0,
            want_unstable,
            "ζ = {zeta:.5} (ζ* = {zeta_star:.5}): |μ| = {mu}"
        );
    }
}

#[test]
fn constant_system_multipliers_are_the_trapezoidal_rules_own() {
    // κ ≡ 0: Φ = ((1 + hλ)/(1 − hλ))^N for every eigenvalue λ of A₀, h = Δt/2.
    let a0 = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, //
            -2.0e4, 1.0e4, -3.0, 1.0, //
            1.0e4, -1.5e4, 1.0, -2.0,
        ],
    );
    let sys = RankOneSystem {
        a0: a0.clone(),
        e: DVector::from_row_slice(&[0.0, 0.0, -1.0, 1.0]),
        f: DVector::from_row_slice(&[1.0, -1.0, 0.0, 0.0]),
        b0: DVector::zeros(4),
        d: 0.0,
    };
    let basis = BlockBasis::new(&sys).unwrap();
    let (dt, n) = (1e-3, 50);
    let map = PeriodMap::new(
        &basis,
        vec![Segment::new(&basis, dt, vec![0.0; n + 1]).unwrap()],
    );
    let phi = map.unwrap().monodromy().unwrap();
    let mut ours: Vec<f64> = multipliers(&phi)
        .unwrap()
        .iter()
        .map(|m| m.norm())
        .collect();
    let h = dt / 2.0;
    let mut want: Vec<f64> = basis
        .eigenvalues()
        .iter()
        .flat_map(|&l| {
            let one = nalgebra::Complex::new(1.0, 0.0);
            let m = ((one + l * h) / (one - l * h)).powi(n as i32).norm();
            if l.im != 0.0 {
                vec![m, m]
            } else {
                vec![m]
            }
        })
        .collect();
    ours.sort_by(f64::total_cmp);
    want.sort_by(f64::total_cmp);
    assert_eq!(ours.len(), want.len());
    for (a, b) in ours.iter().zip(&want) {
        assert!((a - b).abs() < 1e-10, "{ours:?} vs {want:?}");
    }
}

#[test]
fn forced_periodic_solution_is_the_limit_of_a_long_run_and_closes_on_itself() {
    // A damped 2-DOF system under constant force with a sinusoidal rank-one stiffness.
    let a0 = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, //
            -4.0e4, 1.0e4, -20.0, 5.0, //
            1.0e4, -2.5e4, 5.0, -15.0,
        ],
    );
    let sys = RankOneSystem {
        a0,
        e: DVector::from_row_slice(&[0.0, 0.0, -1.0, 1.0]),
        f: DVector::from_row_slice(&[1.0, -1.0, 0.0, 0.0]),
        b0: DVector::from_row_slice(&[0.0, 0.0, 3.0, -1.0]),
        d: 1e-3,
    };
    let basis = BlockBasis::new(&sys).unwrap();
    let n = 80;
    let period = 0.02;
    let kappa: Vec<f64> = (0..=n)
        .map(|i| 3.0e3 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).sin())
        .collect();
    let map = PeriodMap::new(
        &basis,
        vec![Segment::new(&basis, period / n as f64, kappa).unwrap()],
    )
    .unwrap();
    let (z0, phi) = map.periodic_start().unwrap();
    assert!(multipliers(&phi).unwrap()[0].norm() < 1.0);
    // Closure: one period from z₀ returns to z₀.
    let mut z = z0.clone();
    map.run(&mut z, true, |_, _, _, _| {}).unwrap();
    let scale = z0.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for (a, b) in z.iter().zip(&z0) {
        assert!((a - b).abs() < 1e-9 * scale);
    }
    // A long run from rest converges to it.
    let mut z = vec![0.0; 4];
    for _ in 0..400 {
        map.run(&mut z, true, |_, _, _, _| {}).unwrap();
    }
    for (a, b) in z.iter().zip(&z0) {
        assert!((a - b).abs() < 1e-7 * scale, "{z:?} vs {z0:?}");
    }
    // And the state is the real one: back in y, the constant-force static part is there.
    let y = basis.from_block(&z0);
    assert!(y.iter().all(|v| v.is_finite()));
    // The same orbit from a grid 8 times finer, found with the coarse monodromy as Jacobian,
    // closes on itself to the tolerance asked and differs from the coarse one by O(Δt²).
    let kappa_fine: Vec<f64> = (0..=8 * n)
        .map(|i| 3.0e3 * (2.0 * std::f64::consts::PI * i as f64 / (8 * n) as f64).sin())
        .collect();
    let fine = PeriodMap::new(
        &basis,
        vec![Segment::new(&basis, period / (8 * n) as f64, kappa_fine).unwrap()],
    )
    .unwrap();
    let lu = (DMatrix::<f64>::identity(4, 4) - &phi).lu();
    let (zf, iterations) = fine
        .periodic_start_with(&lu, z0.clone(), 1e-12, 30)
        .unwrap();
    assert!(iterations <= 10, "{iterations} iterations");
    let mut z = zf.clone();
    fine.run(&mut z, true, |_, _, _, _| {}).unwrap();
    for (a, b) in z.iter().zip(&zf) {
        assert!((a - b).abs() < 1e-10 * scale);
    }
    let (zf_direct, _) = fine.periodic_start().unwrap();
    for (a, b) in zf.iter().zip(&zf_direct) {
        assert!((a - b).abs() < 1e-9 * scale, "{zf:?} vs {zf_direct:?}");
    }
}

#[test]
fn damped_meissner_growth_rate_converges_at_second_order_to_the_closed_form() {
    // Inside the first tongue (Ω = 2ω₀) the least stable Floquet mode grows at
    // ln|μ|/T = ln(ρ e^{−ζω₀T})/T. With the jumps on nodes the trapezoidal rule's error in it
    // falls by 4 per halving of the step (a uniform grid straddling a jump gives order 1).
    let omega0 = 2.0 * std::f64::consts::PI * 100.0;
    let (zeta, eps) = (0.005, 0.3);
    let t = 2.0 * std::f64::consts::PI / (2.0 * omega0);
    let exact = meissner_exact(omega0, zeta, eps, t).ln() / t;
    assert!(exact > 0.0, "unstable at the tongue's centre");
    let basis = BlockBasis::new(&meissner(omega0, zeta)).unwrap();
    let rate = |n: usize| {
        let phi = rectangular(&basis, omega0, eps, t, n).monodromy().unwrap();
        let mu = multipliers(&phi).unwrap();
        let (_, m, _) = least_stable(&phi, &mu, &[]).unwrap().unwrap();
        m.norm().ln() / t
    };
    let errors: Vec<f64> = [64, 128, 256, 512]
        .iter()
        .map(|&n| (rate(n) - exact).abs())
        .collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (3.5..4.5).contains(&ratio),
            "error ratio {ratio}: {errors:?}"
        );
    }
    assert!(errors[3] < 1e-3 * exact, "{errors:?} vs {exact}");
}

#[test]
fn monodromy_columns_are_exactly_the_homogeneous_runs_of_the_unit_vectors() {
    // Two complex pairs and two real eigenvalues (a damped 2-DOF system plus two first-order
    // lags), two segments of different step sizes: the batched monodromy must give each
    // column exactly what stepping that column alone gives.
    let a0 = DMatrix::from_row_slice(
        6,
        6,
        &[
            0.0, 0.0, 1.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, 0.0, 0.0, //
            -4.0e4, 1.0e4, -20.0, 5.0, 1.0, 0.0, //
            1.0e4, -2.5e4, 5.0, -15.0, 0.0, 2.0, //
            0.0, 0.0, 0.0, 0.0, -300.0, 0.0, //
            0.0, 0.0, 0.0, 0.0, 0.0, -700.0,
        ],
    );
    let sys = RankOneSystem {
        a0,
        e: DVector::from_row_slice(&[0.0, 0.0, -1.0, 1.0, 0.5, 0.0]),
        f: DVector::from_row_slice(&[1.0, -1.0, 0.0, 0.0, 0.0, 1.0]),
        b0: DVector::zeros(6),
        d: 0.0,
    };
    let basis = BlockBasis::new(&sys).unwrap();
    let kappa = |n: usize, phase: f64| -> Vec<f64> {
        (0..=n)
            .map(|i| 3.0e3 * (phase + 3.0 * i as f64 / n as f64).sin())
            .collect()
    };
    let map = PeriodMap::new(
        &basis,
        vec![
            Segment::new(&basis, 1e-4, kappa(37, 0.0)).unwrap(),
            Segment::new(&basis, 3e-4, kappa(23, 3.0)).unwrap(),
        ],
    )
    .unwrap();
    let phi = map.monodromy().unwrap();
    let n = basis.len();
    for c in 0..n {
        let mut z = vec![0.0; n];
        z[c] = 1.0;
        map.run(&mut z, false, |_, _, _, _| {}).unwrap();
        for (r, x) in z.iter().enumerate() {
            // Equal values (a zero's sign aside, which == ignores).
            assert_eq!(phi[(r, c)], *x, "Φ[{r}, {c}]");
        }
    }
    // And it is not the identity: the period did something.
    assert!((phi.clone() - DMatrix::identity(n, n)).norm() > 0.1);
}
