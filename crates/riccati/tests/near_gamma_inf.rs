//! Issue 14, item 6(b): the plain (cold) soft design just above `gamma_inf` on seeded random
//! 3-state output-feedback plants with `D21 != 0`, and Algorithm 2 with huge budgets (item 8).

use faer::linalg::solvers::Solve;
use riccati::full_control::AlternationOptions;
use riccati::synth::feasibility_floor;
use riccati::*;
use std::time::Instant;

use crate::common;
use common::{cancelling_sp, random_of3};

/// Independent check of a design at `gamma`: the closed loop is stable (eigenvalues from the
/// test's own routine) and a frequency grid bounds its norm from d to z below gamma.
fn admissible(plant: &Plant, c: &Controller, gamma: f64) -> bool {
    let cl = closed_loop(plant, c).unwrap();
    common::spectral_radius(&cl.a) < 1.0 && common::hinf_grid_lower_bound(&cl.a, &cl.b1, &cl.c, &cl.d1, 2000) < gamma
}

/// The plain (cold) design at `f gamma_inf` for each `f`: `Ok(true)` solved and independently
/// admissible, `Ok(false)` solved but refused by the independent check, `Err` the design's error.
fn plain_designs(p: &Plant, gamma_inf: f64, factors: &[f64]) -> Vec<std::result::Result<bool, Error>> {
    factors
        .iter()
        .map(|f| soft_robust_design(p, f * gamma_inf, None).map(|d| admissible(p, &d.controller, f * gamma_inf)))
        .collect()
}

const FACTORS: [f64; 2] = [1.00001, 1.0003];

#[test]
#[ignore = "diagnostic: prints every plant's outcome"]
fn diagnose_plain_design_near_gamma_inf() {
    for seed in 0..40 {
        let p = random_of3(seed);
        let t = Instant::now();
        let floor = feasibility_floor(&p, 1e-9);
        let tf = t.elapsed().as_secs_f64();
        let Ok(floor) = floor else {
            println!("seed {seed}: floor failed: {}", floor.unwrap_err());
            continue;
        };
        let t = Instant::now();
        let r = plain_designs(&p, floor.hi, &FACTORS);
        let dt = t.elapsed().as_secs_f64();
        println!(
            "seed {seed}: floor [{:.9e}, {:.9e}] ({tf:.3}s) designs ({dt:.2}s): {r:?}",
            floor.lo, floor.hi
        );
    }
}

/// Item 6(b): just above the smallest feasible level, the plain call succeeds. The level is the
/// accepted end of [`feasibility_floor`] (an admissible gain was computed and checked there, so
/// a solution exists at every level above it); every success is checked independently.
#[test]
fn plain_design_just_above_gamma_inf_succeeds_on_random_plants() {
    let (mut failed, mut total) = (Vec::new(), 0);
    for seed in 0..40 {
        let p = random_of3(seed);
        let floor = feasibility_floor(&p, 1e-9).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        for (f, r) in FACTORS.iter().zip(plain_designs(&p, floor.hi, &FACTORS)) {
            total += 1;
            match r {
                Ok(true) => {}
                Ok(false) => panic!("seed {seed}, {f}: a returned design fails the independent check"),
                // Above an accepted level nothing may be called infeasible: a failure is one to
                // converge, with its history.
                Err(e @ (Error::SearchNotConverged { .. } | Error::NotConverged { .. })) => {
                    failed.push(format!("seed {seed}, {f}: {e}"));
                }
                Err(e) => panic!("seed {seed}, {f}: a feasible level refused as {e:?}"),
            }
        }
    }
    println!(
        "plain design at 1.00001 and 1.0003 gamma_inf: {} of {total} failed",
        failed.len()
    );
    // Measured 0 of 80 since the alternation stops at its rounding floor (8 of 80 before, all
    // SearchNotConverged at 1.00001; before that, 20 of the 34 calls on seeds 0..17 failed, at
    // the old, higher gamma_inf levels, all as "no admissible gain"). The cap is the measured
    // count: more is a regression.
    assert!(
        failed.is_empty(),
        "{} of {total} failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
}

/// Item 8: a huge budget is met all the way down to `gamma_inf`, so Algorithm 2 must find the
/// boundary from the `gamma_inf` side instead of bisecting towards it through failed designs.
/// Cost is counted in designs (wall time depends on the machine's load); the answer is checked
/// against the floor and independently.
#[test]
fn huge_budgets_cost_no_more_designs_than_a_moderate_one() {
    let rel_tol = 1e-9;
    for (name, plant) in [
        ("state feedback", common::integrator_sf(0.5)),
        ("state prediction", common::integrator_sp(0.5)),
        ("output feedback", common::integrator_of(0.5, true)),
    ] {
        let moderate = robust_controller(&plant, 1e10, rel_tol).unwrap();
        let floor = feasibility_floor(&plant, rel_tol).unwrap();
        for eps in [1e20, 1e100] {
            let t = Instant::now();
            let d = robust_controller(&plant, eps, rel_tol).unwrap_or_else(|e| panic!("{name} {eps:e}: {e}"));
            println!(
                "{name}: eps {eps:e}: {} designs ({:.2}s), eps 1e10: {} designs; gamma {:.12e} power {:.3e}",
                d.evaluations,
                t.elapsed().as_secs_f64(),
                moderate.evaluations,
                d.gamma,
                d.power
            );
            assert!(
                d.evaluations <= moderate.evaluations,
                "{name} {eps:e}: {} designs",
                d.evaluations
            );
            assert!(d.at_boundary && d.power <= eps, "{name} {eps:e}: {d:?}");
            // The level is the floor's, to the search's tolerance, and the moderate budget's
            // level lies above it (its power is finite and larger).
            assert!(
                d.gamma >= floor.lo && d.gamma - d.gamma_lo <= rel_tol * d.gamma,
                "{name}: {d:?}"
            );
            assert!(
                d.gamma <= moderate.gamma * (1.0 + rel_tol),
                "{name}: {} > {}",
                d.gamma,
                moderate.gamma
            );
            let cl = closed_loop(&plant, &d.controller).unwrap();
            assert!(common::spectral_radius(&cl.a) < 1.0);
            let lower = common::hinf_grid_lower_bound(&cl.a, &cl.b1, &cl.c, &cl.d1, 2000);
            assert!(lower < d.gamma, "{name}: grid norm {lower} >= gamma {}", d.gamma);
        }
    }
}

/// Item 6(b)/Algorithm 2 with `gamma_inf = 0`: the power stays below the budget as gamma goes
/// to 0, so the budget never binds. Before, the downward walk halved gamma to 1e-60 and ended
/// in `SearchNotConverged`; now the design at the floor's smallest accepted level is returned,
/// flagged `at_boundary` with `gamma_lo = 0`.
#[test]
fn budget_that_never_binds_returns_the_design_at_the_floor() {
    let p = cancelling_sp();
    for eps in [30.0, 1e100] {
        let d = robust_controller(&p, eps, 1e-6).unwrap_or_else(|e| panic!("eps {eps}: {e}"));
        assert!(d.at_boundary && d.gamma_lo == 0.0 && d.power <= eps, "{d:?}");
        assert!(d.gamma > 0.0 && d.gamma <= 1e-6, "gamma {}", d.gamma);
        // Independently: the gain nearly cancels the adversary, |B1 + L D21| < gamma.
        let l = &d.controller.dk;
        let b1t = &p.b1 + l * &p.d21;
        assert!(
            b1t.norm_l2() < d.gamma,
            "|B1t| = {:e}, gamma {}",
            b1t.norm_l2(),
            d.gamma
        );
        // Levels 1, 1/2, 1/8, 1/128, 1/32768, then the floor rel_tol / 4 = 2.5e-7: six designs
        // (before: 200, then SearchNotConverged at gamma 1e-60).
        assert!(d.evaluations <= 6, "{} designs", d.evaluations);
    }
}

/// A 2-state predictor measuring the state exactly (`C2` invertible, `D20 = D21 = 0`): the
/// one-step predictor `L = -A C2^-1` is optimal, `gamma_inf = sigma_max(B1)`, and Algorithm 1's
/// value at `gamma` is `tr(B0' (I - B1 B1' / gamma^2)^-1 B0)` (each `w` met by the adversary's
/// best response).
fn exact_measurement_sp() -> Plant {
    let m = |v: [f64; 4]| faer::Mat::from_fn(2, 2, |i, j| v[2 * i + j]);
    let a = m([
        -0.5856577998413593,
        -0.47258767675848407,
        0.5863372815313004,
        -0.663535198304047,
    ]);
    let b0 = m([
        -1.6051493968851136,
        0.7293494040178566,
        0.8061393585150219,
        -0.476376747401162,
    ]);
    let b1 = m([
        0.16333994554129863,
        -1.2926461227593415,
        -0.4718131547409021,
        1.377950952722521,
    ]);
    let c2 = m([
        0.13573073406713437,
        2.310363486795888,
        -0.7871927421571577,
        0.5802844167243075,
    ]);
    let z = faer::Mat::<f64>::zeros(2, 2);
    Plant::state_prediction(
        a.as_ref(),
        b0.as_ref(),
        b1.as_ref(),
        c2.as_ref(),
        z.as_ref(),
        z.as_ref(),
    )
    .unwrap()
}

#[test]
fn alternation_stops_at_its_rounding_floor_just_above_gamma_inf() {
    // Before, the alternation from the Kalman (one-step) gain cycled with gain residuals of
    // 1e-9 (period 2 at 1.003 gamma_inf, period 6 at 1.002) and hit its 500-iteration bound.
    let p = exact_measurement_sp();
    let (_, kalman) = kalman_predictor_gain(&p).unwrap();
    let b1 = &p.b1;
    let sigma_max = b1.singular_values().unwrap()[0];
    for margin in [3e-5, 1e-4, 3e-4, 1e-3, 2e-3, 3e-3, 1e-2] {
        let gamma = sigma_max * (1.0 + margin);
        let problem = predictor_problem(&p, gamma).unwrap();
        let run = problem
            .alternate(kalman.as_ref(), &AlternationOptions::default())
            .unwrap();
        assert!(run.iterations < 100 && run.last_change <= 1e-4, "{margin}: {run:?}");
        let (b0, g2) = (&p.b0, gamma * gamma);
        let shrink = faer::Mat::<f64>::identity(2, 2) - b1 * b1.transpose() * faer::Scale(1.0 / g2);
        let m = b0.transpose() * shrink.partial_piv_lu().solve(b0);
        let closed_form = m[(0, 0)] + m[(1, 1)];
        assert!(
            (run.value - closed_form).abs() <= 1e-10 * closed_form,
            "{margin}: {} vs {closed_form}",
            run.value
        );
    }
}

#[test]
fn alternation_stalled_above_its_floor_fails_early() {
    // Closer to gamma_inf the map's jitter exceeds the floor's bound; before, each such
    // alternation ran all 500 iterations (and a continuation tens of them) before failing.
    let p = exact_measurement_sp();
    let (_, kalman) = kalman_predictor_gain(&p).unwrap();
    let sigma_max = p.b1.singular_values().unwrap()[0];
    let opts = AlternationOptions::default();
    for margin in [1e-6, 3e-6, 1e-5] {
        let problem = predictor_problem(&p, sigma_max * (1.0 + margin)).unwrap();
        match problem.alternate(kalman.as_ref(), &opts) {
            Ok(run) => assert!(run.last_change <= 1e-4, "{margin}: {run:?}"),
            Err(Error::NotConverged { iterations, .. }) => {
                assert!(iterations < opts.max_iter / 4, "{margin}: {iterations} iterations");
            }
            Err(e) => panic!("{margin}: {e:?}"),
        }
    }
}
