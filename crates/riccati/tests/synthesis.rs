//! Lemma 2 with Algorithm 1, the full-control (L, N) step and the robust state predictor,
//! checked against finite differences, the closed form, the independent closed-loop
//! evaluation, the nominal limits and the reference values of docs/theory.rst.

use faer::{mat, Mat, Scale};
use riccati::*;

use crate::common;
use common::{cancelling_sp, integrator_of, integrator_sp, rel};

/// The theory page's scalar predictor: a = 0.9, c = 0.3, B0 = B1 = [1, 0], D20 = D21 = [0, 1].
fn scalar_sp() -> Plant {
    let b = mat![[1.0, 0.0]];
    let d = mat![[0.0, 1.0]];
    Plant::state_prediction(
        mat![[0.9]].as_ref(),
        b.as_ref(),
        b.as_ref(),
        mat![[0.3]].as_ref(),
        d.as_ref(),
        d.as_ref(),
    )
    .unwrap()
}

/// A full-control point away from the minimizer: the hat system of the integrator at gamma,
/// `Y` and `Sigma` of its Kalman gains, and a gain perturbed off them.
fn off_optimum_point(with_d21: bool, gamma: f64) -> (FullControl, Mat<f64>, Mat<f64>, Mat<f64>) {
    let fc = hat_system(&integrator_of(0.5, with_d21), gamma)
        .unwrap()
        .full_control()
        .unwrap();
    let k0 = fc.kalman_gain().unwrap();
    let y = fc.riccati(k0.as_ref()).unwrap();
    let sigma = fc.covariance(k0.as_ref(), y.as_ref()).unwrap();
    let bump = Mat::from_fn(k0.nrows(), k0.ncols(), |i, j| 0.03 * (1.0 + i as f64 - 0.5 * j as f64));
    (fc, y, sigma, &k0 + &bump)
}

#[test]
fn gradient_matches_central_differences() {
    for (with_d21, gamma) in [(true, 25.0), (true, 9.0), (false, 25.0)] {
        let (fc, y, sigma, k) = off_optimum_point(with_d21, gamma);
        let g = fc.objective(k.as_ref(), y.as_ref(), sigma.as_ref()).unwrap().gradient;
        let h = 1e-5;
        let fd = Mat::from_fn(k.nrows(), k.ncols(), |i, j| {
            let mut kp = k.clone();
            let mut km = k.clone();
            kp[(i, j)] += h;
            km[(i, j)] -= h;
            let fp = fc.objective(kp.as_ref(), y.as_ref(), sigma.as_ref()).unwrap().value;
            let fm = fc.objective(km.as_ref(), y.as_ref(), sigma.as_ref()).unwrap().value;
            (fp - fm) / (2.0 * h)
        });
        let err = (&fd - &g).norm_l2() / g.norm_l2();
        assert!(
            err < 1e-6,
            "D21 {with_d21}, gamma {gamma}: relative gradient error {err:.3e}"
        );
        assert!(g.norm_l2() > 1e-3, "the test point must be off the minimizer");
    }
}

#[test]
fn gradient_matches_central_differences_on_a_random_plant() {
    let mut rng = common::rng(3);
    let plant = random_plant(&mut rng, 2, 2, 0.5);
    let gamma = 4.0 * gamma_min_state_feedback(&plant, 1e-6).unwrap().gamma;
    let fc = hat_system(&plant, gamma).unwrap().full_control().unwrap();
    let k0 = fc.kalman_gain().unwrap();
    let y = fc.riccati(k0.as_ref()).unwrap();
    let sigma = fc.covariance(k0.as_ref(), y.as_ref()).unwrap();
    let k = &k0 + common::randn(&mut rng, k0.nrows(), k0.ncols()) * Scale(0.01);
    let g = fc.objective(k.as_ref(), y.as_ref(), sigma.as_ref()).unwrap().gradient;
    let h = 1e-5;
    let fd = Mat::from_fn(k.nrows(), k.ncols(), |i, j| {
        let (mut kp, mut km) = (k.clone(), k.clone());
        kp[(i, j)] += h;
        km[(i, j)] -= h;
        let f = |k: &Mat<f64>| fc.objective(k.as_ref(), y.as_ref(), sigma.as_ref()).unwrap().value;
        (f(&kp) - f(&km)) / (2.0 * h)
    });
    let err = (&fd - &g).norm_l2() / g.norm_l2();
    assert!(err < 1e-6, "relative gradient error {err:.3e}");
}

#[test]
fn hessian_matches_differences_of_the_gradient() {
    let (fc, y, sigma, k) = off_optimum_point(true, 9.0);
    let hess = fc.hessian(k.as_ref(), y.as_ref(), sigma.as_ref()).unwrap();
    let (p, h) = (k.nrows(), 1e-5);
    let grad = |k: &Mat<f64>| fc.objective(k.as_ref(), y.as_ref(), sigma.as_ref()).unwrap().gradient;
    for col in 0..p * k.ncols() {
        let (i, j) = (col % p, col / p);
        let (mut kp, mut km) = (k.clone(), k.clone());
        kp[(i, j)] += h;
        km[(i, j)] -= h;
        let fd = (grad(&kp) - grad(&km)) * Scale(0.5 / h);
        let exact = Mat::from_fn(p, k.ncols(), |r, c| hess[(r + c * p, col)]);
        let err = (&fd - &exact).norm_l2() / exact.norm_l2();
        assert!(err < 1e-6, "Hessian column {col}: relative error {err:.3e}");
    }
}

#[test]
fn closed_form_equals_newton_when_d21_is_zero() {
    for gamma in [9.0, 25.0] {
        let (fc, y, sigma, k_start) = off_optimum_point(false, gamma);
        let closed = fc.closed_form(sigma.as_ref()).unwrap();
        let newton = fc
            .minimize(y.as_ref(), sigma.as_ref(), k_start.as_ref(), &NewtonOptions::default())
            .unwrap();
        let err = (&newton.k - &closed).norm_l2() / closed.norm_l2();
        assert!(err < 1e-10, "gamma {gamma}: Newton vs closed form {err:.3e}");
        // f is quadratic here, so Newton lands in one step (plus the stationarity check).
        assert!(newton.iterations <= 2, "{} Newton steps", newton.iterations);
    }
    let (fc, _, sigma, _) = off_optimum_point(true, 25.0);
    assert!(matches!(
        fc.closed_form(sigma.as_ref()),
        Err(Error::InvalidArgument { name: "D21", .. })
    ));
}

#[test]
fn newton_reaches_a_stationary_point_when_d21_is_nonzero() {
    let (fc, y, sigma, k_start) = off_optimum_point(true, 9.0);
    let min = fc
        .minimize(y.as_ref(), sigma.as_ref(), k_start.as_ref(), &NewtonOptions::default())
        .unwrap();
    let start = fc.objective(k_start.as_ref(), y.as_ref(), sigma.as_ref()).unwrap();
    assert!(min.value < start.value);
    assert!(
        min.gradient_norm < 1e-8 * start.gradient.norm_l2(),
        "gradient {:.3e}",
        min.gradient_norm
    );
    // Convexity: every probe around the minimizer that stays in the domain is no lower.
    for (i, j) in [(0, 0), (1, 0), (2, 0)] {
        for s in [-1e-3, 1e-3] {
            let mut k = min.k.clone();
            k[(i, j)] += s;
            let v = fc.objective(k.as_ref(), y.as_ref(), sigma.as_ref()).unwrap().value;
            assert!(v >= min.value - 1e-12 * min.value);
        }
    }
}

#[test]
fn algorithm_value_equals_closed_loop_soft_cost_when_d21_is_zero() {
    for (rho, gammas) in [
        (0.15, [15.0, 25.0, 100.0]),
        (0.5, [10.0, 25.0, 100.0]),
        (1.0, [12.0, 25.0, 100.0]),
    ] {
        let plant = integrator_of(rho, false);
        for gamma in gammas {
            let of = output_feedback(&plant, gamma, &OutputFeedbackOptions::default()).unwrap();
            let err = rel(of.algorithm_value, of.soft_cost.cost);
            assert!(
                err < 1e-10,
                "rho {rho}, gamma {gamma}: {} vs {} ({err:.2e})",
                of.algorithm_value,
                of.soft_cost.cost
            );
            assert!(
                of.convergence.gradient_norm < 1e-8,
                "rho {rho}, gamma {gamma}: gradient {:.2e}",
                of.convergence.gradient_norm
            );
        }
    }
}

#[test]
fn d21_finding_at_rho_half_gamma_25() {
    let of = output_feedback(&integrator_of(0.5, true), 25.0, &OutputFeedbackOptions::default()).unwrap();
    println!(
        "algorithm value {:.10}, closed-loop soft cost {:.10}",
        of.algorithm_value, of.soft_cost.cost
    );
    assert!(
        (of.algorithm_value - 22.8672).abs() < 1e-4,
        "algorithm value {}",
        of.algorithm_value
    );
    assert!(
        (of.soft_cost.cost - 22.8839).abs() < 1e-4,
        "closed-loop soft cost {}",
        of.soft_cost.cost
    );
    // The feedthrough Dk D21 lets the causal adversary reach u_t: the truth is higher.
    assert!(of.soft_cost.cost > of.algorithm_value + 1e-2);
    assert!(of.controller.dk.norm_l2() > 0.0);
}

#[test]
fn plain_algorithm_1_reaches_the_same_fixed_point() {
    let plant = integrator_of(0.5, true);
    let fc = hat_system(&plant, 25.0).unwrap().full_control().unwrap();
    let k0 = fc.kalman_gain().unwrap();
    let accelerated = fc.alternate(k0.as_ref(), &AlternationOptions::default()).unwrap();
    let mut plain_opts = AlternationOptions::default();
    plain_opts.anderson_depth = 0;
    let plain = fc.alternate(k0.as_ref(), &plain_opts).unwrap();
    assert!((&plain.k - &accelerated.k).norm_l2() < 1e-8 * plain.k.norm_l2());
    assert!(rel(plain.value, accelerated.value) < 1e-12);
    assert!(accelerated.iterations <= plain.iterations);
}

#[test]
fn continuation_reaches_a_level_where_the_kalman_start_is_infeasible() {
    let plant = integrator_of(0.15, false);
    let fc = hat_system(&plant, 10.0).unwrap().full_control().unwrap();
    assert!(
        fc.riccati(fc.kalman_gain().unwrap().as_ref()).is_err(),
        "the Kalman start must be infeasible here"
    );
    // The walk in gamma (from a level where the Kalman start is feasible), without the
    // central start that now reaches the level directly.
    let mut walk = OutputFeedbackOptions::default();
    walk.continuation.central_start = false;
    let of = output_feedback(&plant, 10.0, &walk).unwrap();
    assert!(
        of.convergence.levels.len() > 1 && *of.convergence.levels.last().unwrap() == 10.0,
        "levels {:?}",
        of.convergence.levels
    );
    assert!(rel(of.algorithm_value, of.soft_cost.cost) < 1e-10);
    // Default: the central H-infinity start is admissible at 10, and the same fixed point is
    // reached from it without a walk.
    let direct = output_feedback(&plant, 10.0, &OutputFeedbackOptions::default()).unwrap();
    assert_eq!(direct.convergence.levels, vec![10.0]);
    assert!(rel(direct.soft_cost.cost, of.soft_cost.cost) < 1e-8);
}

#[test]
fn large_gamma_output_feedback_approaches_lqg() {
    let plant = integrator_of(0.5, true);
    let nc_lqg = nominal_cost(&closed_loop(&plant, &lqg(&plant).unwrap()).unwrap()).unwrap();
    let mut gaps = Vec::new();
    for gamma in [1e2, 1e3, 1e4] {
        let of = output_feedback(&plant, gamma, &OutputFeedbackOptions::default()).unwrap();
        let nc = nominal_cost(&closed_loop(&plant, &of.controller).unwrap()).unwrap();
        assert!(
            nc >= nc_lqg * (1.0 - 1e-12),
            "LQG is nominally optimal: {nc} < {nc_lqg}"
        );
        gaps.push((nc - nc_lqg) / nc_lqg);
    }
    println!("LQG NC {nc_lqg:.10}, relative gaps {gaps:?}");
    assert!(
        gaps[0] > gaps[1] && gaps[1] > gaps[2] && gaps[2] < 1e-6,
        "gaps {gaps:?}"
    );
}

#[test]
fn large_gamma_predictor_approaches_kalman() {
    let plant = integrator_sp(0.5);
    let (_, l_star) = kalman_predictor_gain(&plant).unwrap();
    let mut gaps = Vec::new();
    for gamma in [1e2, 1e3, 1e4] {
        let pr = robust_predictor(&plant, gamma, &PredictorOptions::default()).unwrap();
        gaps.push((&pr.gain - &l_star).norm_l2() / l_star.norm_l2());
    }
    println!("relative gain gaps {gaps:?}");
    assert!(
        gaps[0] > gaps[1] && gaps[1] > gaps[2] && gaps[2] < 1e-6,
        "gaps {gaps:?}"
    );
}

#[test]
fn scalar_predictor_at_gamma_4_beats_the_kalman_norm() {
    let plant = scalar_sp();
    let kalman_cl = closed_loop(&plant, &kalman_predictor(&plant).unwrap()).unwrap();
    let kalman_norm = hinf_norm(&kalman_cl, 1e-8).unwrap().norm;
    assert!(kalman_norm > 4.1, "Kalman H-infinity norm {kalman_norm}");
    let pr = robust_predictor(&plant, 4.0, &PredictorOptions::default()).unwrap();
    let norm = hinf_norm(&closed_loop(&plant, &pr.controller).unwrap(), 1e-8)
        .unwrap()
        .norm;
    println!(
        "Kalman norm {kalman_norm:.6}, robust norm {norm:.6}, L {:.6}, levels {:?}",
        pr.gain[(0, 0)],
        pr.convergence.levels
    );
    assert!(norm < 4.0, "closed-loop H-infinity norm {norm}");
    assert!(
        pr.convergence.levels.len() > 1,
        "the Kalman start is infeasible at 4, so continuation must run"
    );
    assert!(rel(pr.algorithm_value, pr.soft_cost.cost) < 1e-10);
}

#[test]
fn integrator_robust_predictor_reference_values() {
    let plant = integrator_sp(0.5);
    let pr = robust_predictor(&plant, 6.5403, &PredictorOptions::default()).unwrap();
    let cl = closed_loop(&plant, &pr.controller).unwrap();
    let nc = nominal_cost(&cl).unwrap();
    let ac = adversarial_cost(&cl, 0.1, 1e-10).unwrap().cost;
    println!(
        "NC {nc:.8}, AC_0.1 {ac:.8}, soft cost {:.10}, L {:?}",
        pr.soft_cost.cost, pr.gain
    );
    // The reference's L-step was derivative-free: equal or slightly better, never worse.
    assert!(nc <= 7.0989 * (1.0 + 1e-4) && rel(nc, 7.0989) < 1e-3, "NC {nc}");
    assert!(ac <= 12.6678 * (1.0 + 1e-4) && rel(ac, 12.6678) < 1e-3, "AC {ac}");
    // No feedthrough from d to e: the algorithm's value is the closed-loop soft cost.
    assert!(rel(pr.algorithm_value, pr.soft_cost.cost) < 1e-10);
    assert!(pr.convergence.gradient_norm < 1e-8);
}

#[test]
fn infeasible_gamma_is_a_typed_error() {
    // Far below Lemma 1's smallest level: Lemma 1 itself has no admissible P.
    let of = output_feedback(&integrator_of(0.5, true), 2.0, &OutputFeedbackOptions::default());
    assert!(
        matches!(
            of,
            Err(Error::NotAdmissible { .. } | Error::NoStabilizingSolution { .. })
        ),
        "{of:?}"
    );
    // Above Lemma 1's level (3.284) but below where any (L, N) is admissible (about 6.2).
    match output_feedback(&integrator_of(0.5, true), 5.0, &OutputFeedbackOptions::default()) {
        Err(Error::NoAdmissibleGain {
            gamma,
            lowest_gamma_reached,
            ..
        }) => assert!(gamma == 5.0 && lowest_gamma_reached > 6.0),
        other => panic!("expected NoAdmissibleGain, got {other:?}"),
    }
    // The predictor's Y >= I forces gamma^2 > |B1t'Y B1t| >= 1 for every gain.
    let pr = robust_predictor(&integrator_sp(0.5), 0.5, &PredictorOptions::default());
    match pr {
        Err(Error::NoAdmissibleGain {
            gamma,
            lowest_gamma_reached,
            ..
        }) => assert!(gamma == 0.5 && lowest_gamma_reached > 1.0),
        other => panic!("expected NoAdmissibleGain, got {other:?}"),
    }
}

/// A seeded random output-feedback plant (nx = 3, nd = 2) with `C1'D12 = 0`, `B0 D20' = 0`,
/// an unstable `A`, and `D21` scaled by `d21_scale`.
fn random_plant(rng: &mut rand_chacha::ChaCha8Rng, nu: usize, ny: usize, d21_scale: f64) -> Plant {
    let (nx, nd) = (3, 2);
    let a = common::with_radius(rng, nx, 1.05);
    let b0 = common::hcat(&common::randn(rng, nx, nx), &Mat::zeros(nx, ny));
    let b1 = common::randn(rng, nx, nd);
    let b2 = common::randn(rng, nx, nu);
    let c1 = Mat::from_fn(nx + nu, nx, |i, j| if i == j { 1.0 } else { 0.0 });
    let d12 = Mat::from_fn(nx + nu, nu, |i, j| if i == nx + j { 1.0 } else { 0.0 });
    let c2 = common::randn(rng, ny, nx);
    let d20 = Mat::from_fn(ny, nx + ny, |i, j| if j == nx + i { 1.0 } else { 0.0 });
    let d21 = common::randn(rng, ny, nd) * Scale(d21_scale);
    Plant::new(
        a.as_ref(),
        b0.as_ref(),
        b1.as_ref(),
        b2.as_ref(),
        c1.as_ref(),
        d12.as_ref(),
        c2.as_ref(),
        d20.as_ref(),
        d21.as_ref(),
    )
    .unwrap()
}

#[test]
fn random_plants_value_equals_closed_loop_when_d21_is_zero() {
    let mut rng = common::rng(7);
    let mut solved = 0;
    for trial in 0..8 {
        let plant = random_plant(&mut rng, 1 + trial % 2, 1 + (trial / 2) % 2, 0.0);
        let gamma = 2.0 * gamma_min_state_feedback(&plant, 1e-6).unwrap().gamma;
        match output_feedback(&plant, gamma, &OutputFeedbackOptions::default()) {
            Ok(of) => {
                let err = rel(of.algorithm_value, of.soft_cost.cost);
                assert!(
                    err < 1e-10,
                    "trial {trial}: {} vs {} ({err:.2e})",
                    of.algorithm_value,
                    of.soft_cost.cost
                );
                solved += 1;
            }
            Err(Error::NoAdmissibleGain { .. }) => {}
            Err(e) => panic!("trial {trial}: {e}"),
        }
    }
    assert!(solved >= 6, "only {solved} of 8 random plants solved");
}

/// An unstabilizable plant (rho = 0 leaves x_1 an uncontrolled integrator): Algorithm 2 ends
/// with the nominal design's "no stabilizing solution", not a search that ran out of levels.
#[test]
fn unstabilizable_plant_is_reported_as_such() {
    let plant = common::integrator_sf(0.0);
    let err = robust_controller(&plant, 0.1, 1e-6).unwrap_err();
    assert!(matches!(err, Error::NoStabilizingSolution { .. }), "{err}");
}

// --- issue "Verified means verified", item 6 -------------------------------------------------

#[test]
fn predictor_that_cancels_the_adversary_is_designed_at_tiny_levels() {
    // Refused at 1e-6 before: the cold start doubled up from gamma only to 1e6 gamma, below
    // the Kalman gain's own norm.
    let p = cancelling_sp();
    for gamma in [1e-3, 1e-6] {
        let l = soft_robust_design(&p, gamma, None).unwrap().controller.dk;
        let b1t = &p.b1 + &l * &p.d21;
        let at = &p.a + &l * &p.c2;
        // Y >= I, so Phi = gamma^2 - B1t'Y B1t > 0 needs |B1t| < gamma (closed form).
        assert!(b1t.norm_l2() < gamma, "gamma {gamma}: |B1t| = {:e}", b1t.norm_l2());
        assert!(at[(0, 0)].abs() < 1.0);
    }
    let g = gamma_inf(&p, 1e-6).unwrap();
    assert!(g.gamma > 0.0 && g.gamma <= 1e-5, "gamma_inf {}", g.gamma);
}

/// A 3-state output-feedback plant with `D21 != 0` (random, seed 3) on which the cold design
/// just above `gamma_inf` stalls.
fn of3() -> Plant {
    common::random_of3(3)
}

#[test]
fn design_above_a_solved_level_continues_from_it() {
    let p = of3();
    let g = gamma_inf(&p, 1e-6).unwrap();
    let warm = g.warm.clone().expect("an iterative design has a warm start");
    for f in [1.00001, 1.0003, 1.01] {
        let gamma = f * g.gamma;
        let d = soft_robust_design(&p, gamma, Some(&warm)).unwrap_or_else(|e| panic!("{f}: {e}"));
        // Independent checks: the closed loop is stable and a frequency grid bounds its
        // H-infinity norm from d to z below gamma (the soft cost exists only then).
        let cl = closed_loop(&p, &d.controller).unwrap();
        assert!(common::spectral_radius(&cl.a) < 1.0);
        let lower = common::hinf_grid_lower_bound(&cl.a, &cl.b1, &cl.c, &cl.d1, 2000);
        assert!(lower < gamma, "{f}: grid norm {lower} >= gamma {gamma}");
    }
}

#[test]
fn alternation_at_its_bound_is_not_converged_with_the_levels_tried() {
    // One alternation cannot converge: the continuation must say so, not "no admissible gain".
    let p = scalar_sp();
    let mut opts = PredictorOptions::default();
    opts.continuation.alternation.max_iter = 1;
    match robust_predictor(&p, 4.0, &opts) {
        Err(Error::SearchNotConverged { history, .. }) => {
            // The levels tried (the Kalman gain's own level first: it is infeasible at 4).
            assert!(!history.is_empty() && history.iter().all(|&g| g >= 4.0), "{history:?}");
        }
        other => panic!("expected SearchNotConverged, got {other:?}"),
    }
}
