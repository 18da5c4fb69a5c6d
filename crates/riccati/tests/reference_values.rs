//! The theory page's (docs/theory.rst) reference values on the paper's integrator, and the evaluation identities.

use crate::common;
use common::{integrator_sf, integrator_sp, rel};

use riccati::*;

#[test]
fn lqr_nominal_and_adversarial_cost() {
    let plant = integrator_sf(0.5);
    assert_eq!(plant.kind, PlantKind::StateFeedback);
    let k = lqr(&plant).unwrap();
    let cl = closed_loop(&plant, &k).unwrap();
    let nc = nominal_cost(&cl).unwrap();
    assert!(rel(nc, 7.0) < 1e-6, "NC = {nc}");
    let ac = adversarial_cost(&cl, 0.1, 1e-10).unwrap();
    assert!(rel(ac.cost, 13.194689) < 1e-6, "AC = {}", ac.cost);
    assert!(ac.cost >= nc);
    assert!((ac.power - 0.1).abs() < 1e-6 || ac.at_boundary);
}

#[test]
fn kalman_predictor_costs() {
    let plant = integrator_sp(0.5);
    assert_eq!(plant.kind, PlantKind::StatePrediction);
    let cl = closed_loop(&plant, &kalman_predictor(&plant).unwrap()).unwrap();
    let nc = nominal_cost(&cl).unwrap();
    assert!(rel(nc, 7.0) < 1e-6, "NC = {nc}");
    let ac = adversarial_cost(&cl, 0.1, 1e-10).unwrap();
    assert!(rel(ac.cost, 13.050009) < 1e-6, "AC = {}", ac.cost);
}

#[test]
fn lemma1_cost_equals_closed_loop_soft_cost() {
    let plant = integrator_sf(0.5);
    for gamma in [4.0, 6.661452, 25.0] {
        let l1 = lemma1(&plant, gamma).unwrap();
        let cl = closed_loop(&plant, &Controller::static_gain(l1.f.as_ref()).unwrap()).unwrap();
        let sc = soft_cost(&cl, gamma).unwrap();
        assert!(
            rel(sc.cost, l1.cost) < 1e-12,
            "gamma {gamma}: {} vs {}",
            sc.cost,
            l1.cost
        );
        // The worst-case adversary of the closed loop is Lemma 1's d = E x + Delta w.
        assert!((&sc.adversary_state_gain - &l1.e).norm_l2() < 1e-9 * l1.e.norm_l2().max(1.0));
        assert!((&sc.adversary_noise_gain - &l1.delta).norm_l2() < 1e-9 * l1.delta.norm_l2().max(1.0));
    }
}

#[test]
fn soft_cost_derivative_is_minus_power() {
    let plant = integrator_sf(0.5);
    let cl = closed_loop(&plant, &lqr(&plant).unwrap()).unwrap();
    let mut last_power = f64::INFINITY;
    for gamma in [5.0f64, 6.0, 8.0, 12.0, 20.0] {
        let s2 = gamma * gamma;
        let h = 1e-4 * s2;
        let jp = soft_cost(&cl, (s2 + h).sqrt()).unwrap().cost;
        let jm = soft_cost(&cl, (s2 - h).sqrt()).unwrap().cost;
        let p = soft_cost(&cl, gamma).unwrap().power;
        let fd = -(jp - jm) / (2.0 * h);
        assert!(rel(fd, p) < 1e-5, "gamma {gamma}: -dJ/dg2 = {fd}, power = {p}");
        assert!(p < last_power, "power must decrease in gamma");
        last_power = p;
    }
}

#[test]
fn hinf_norm_brackets_admissibility() {
    let plant = integrator_sf(0.5);
    let cl = closed_loop(&plant, &lqr(&plant).unwrap()).unwrap();
    let h = hinf_norm(&cl, 1e-10).unwrap();
    assert!(soft_cost(&cl, h.norm * (1.0 + 1e-8)).is_ok());
    assert!(soft_cost(&cl, h.bracket.lo * (1.0 - 1e-8)).is_err());
    // The frequency response at a dense grid never exceeds the computed norm.
    let peak = common::hinf_grid_lower_bound(&cl.a, &cl.b1, &cl.c, &cl.d1, 2000);
    assert!(peak <= h.norm * (1.0 + 1e-9), "grid peak {peak} above norm {}", h.norm);
    assert!(
        peak >= h.norm * (1.0 - 1e-3),
        "grid peak {peak} far below norm {}",
        h.norm
    );
}

#[test]
fn gamma_min_of_lemma1() {
    let plant = integrator_sf(0.5);
    let g = gamma_min_state_feedback(&plant, 1e-10).unwrap();
    assert!(lemma1(&plant, g.gamma).is_ok());
    assert!(lemma1(&plant, g.bracket.lo * (1.0 - 1e-9)).is_err());
}

#[test]
fn algorithm2_state_feedback_reference_design() {
    let plant = integrator_sf(0.5);
    let design = |g: f64, w: Option<&WarmStart>| soft_robust_design(&plant, g, w);
    let nominal = || lqr(&plant);
    let d = algorithm2(&plant, 0.05, 1e-10, &design, &nominal).unwrap();
    assert!(rel(d.gamma, 6.661452) < 1e-6, "gamma = {}", d.gamma);
    let cl = closed_loop(&plant, &d.controller).unwrap();
    let nc = nominal_cost(&cl).unwrap();
    assert!(rel(nc, 7.083380) < 1e-6, "NC = {nc}");
    let ac = adversarial_cost(&cl, 0.1, 1e-10).unwrap().cost;
    assert!(rel(ac, 12.863535) < 1e-6, "AC = {ac}");
    // The eps = 0.1 design beats this one (and LQR) at eps = 0.1.
    let d01 = algorithm2(&plant, 0.1, 1e-10, &design, &nominal).unwrap();
    let ac01 = adversarial_cost(&closed_loop(&plant, &d01.controller).unwrap(), 0.1, 1e-10)
        .unwrap()
        .cost;
    assert!(ac01 <= ac && ac01 <= 13.194689);
    // eps = 0 is the nominal controller.
    let d0 = algorithm2(&plant, 0.0, 1e-10, &design, &nominal).unwrap();
    assert!((&d0.controller.dk - &lqr(&plant).unwrap().dk).norm_l2() == 0.0);
}
