"""Synthesis and evaluation: MATH.md's reference values and the defining identities."""

from __future__ import annotations

import numpy as np
import pytest

import advrob
from advrob.examples import integrator


def rel(a, b):
    return abs(a - b) / abs(b)


@pytest.fixture(scope="module")
def sf():
    return integrator("state_feedback", 0.5)


@pytest.fixture(scope="module")
def sp():
    return integrator("state_prediction", 0.5)


def test_reference_lqr(sf):
    K = advrob.lqr(sf)
    assert rel(advrob.nominal_cost(sf, K), 7.000000) < 1e-6
    assert rel(advrob.adversarial_cost(sf, K, 0.1), 13.194689) < 1e-6


def test_reference_state_feedback_design(sf):
    d = advrob.robust_controller(sf, 0.05)
    assert rel(d.gamma, 6.661452) < 1e-6
    assert rel(advrob.nominal_cost(sf, d.controller), 7.083380) < 1e-6
    assert rel(advrob.adversarial_cost(sf, d.controller, 0.1), 12.863535) < 1e-6
    assert d.power == pytest.approx(0.05, rel=1e-6)
    assert len(d.history) > 5


def test_reference_kalman_predictor(sp):
    L = advrob.kalman_predictor(sp)
    assert rel(advrob.nominal_cost(sp, L), 7.000000) < 1e-6
    assert rel(advrob.adversarial_cost(sp, L, 0.1), 13.050009) < 1e-6


@pytest.mark.parametrize("gamma", [4.0, 6.0, 25.0])
def test_lemma1_cost_equals_closed_loop_soft_cost(sf, gamma):
    l1 = advrob.lemma1(sf, gamma)
    sc = advrob.soft_cost(sf, l1.controller, gamma)
    assert rel(sc.cost, l1.cost) < 1e-12
    assert rel(float(np.trace(l1.M @ sf.B0 @ sf.B0.T)), l1.cost) < 1e-14


def test_adversarial_cost_at_least_nominal_and_eps_zero(sf):
    K = advrob.lqr(sf)
    nc = advrob.nominal_cost(sf, K)
    for eps in [0.01, 0.1, 1.0]:
        assert advrob.adversarial_cost(sf, K, eps) >= nc
    assert advrob.adversarial_cost(sf, K, 0.0) == pytest.approx(nc, rel=1e-14)


def test_power_decreases_in_gamma(sf):
    K = advrob.lqr(sf)
    powers = [advrob.soft_cost(sf, K, g).power for g in (4.9, 5, 6, 8, 12, 20, 50)]  # H-inf norm is 4.84
    assert all(a > b for a, b in zip(powers, powers[1:]))


def test_eps_design_is_best_at_its_own_budget(sf):
    eps_eval = 0.1
    designs = {e: advrob.robust_controller(sf, e).controller for e in (0.0, 0.02, 0.05, 0.1, 0.2, 0.5)}
    ac = {e: advrob.adversarial_cost(sf, K, eps_eval) for e, K in designs.items()}
    assert min(ac, key=ac.get) == 0.1, ac


def test_small_eps_converges_to_lqr(sf):
    F = advrob.lqr(sf).D
    gaps = [np.linalg.norm(advrob.robust_controller(sf, e).controller.D - F) for e in (1e-2, 1e-3, 1e-4, 1e-5)]
    # The gap shrinks like sqrt(eps): at least a factor 2 per decade of budget.
    assert all(b < 0.5 * a for a, b in zip(gaps, gaps[1:])), gaps
    assert gaps[-1] < 3e-3 * np.linalg.norm(F)


def test_hinf_norm_is_admissibility_threshold(sf):
    K = advrob.lqr(sf)
    g = advrob.hinf_norm(sf, K)
    advrob.soft_cost(sf, K, g * (1 + 1e-7))
    with pytest.raises(advrob.NoSolutionError):
        advrob.soft_cost(sf, K, g * (1 - 1e-6))


def test_gamma_below_feasible_is_refused(sf):
    g = advrob.gamma_min(sf)
    advrob.lemma1(sf, g * (1 + 1e-7))
    with pytest.raises(advrob.NoSolutionError) as info:
        advrob.lemma1(sf, 0.5 * g)
    assert info.value.details


def test_unstable_controller_nominal_cost_refused(sf):
    with pytest.raises(advrob.NotStableError) as info:
        advrob.nominal_cost(sf, advrob.Controller.static([[0.0, 0.0]]))
    assert info.value.details["spectral_radius"] >= 1


def test_controller_shape_mismatch_is_named(sf):
    with pytest.raises(advrob.ShapeError) as info:
        advrob.nominal_cost(sf, advrob.Controller.static([[0.0, 0.0, 0.0]]))
    assert info.value.details["argument"] == "controller"


def test_negative_budget_refused(sf):
    with pytest.raises(advrob.InvalidArgumentError) as info:
        advrob.robust_controller(sf, -0.1)
    assert info.value.details["argument"] == "eps"
    with pytest.raises(advrob.InvalidArgumentError):
        advrob.adversarial_cost(sf, advrob.lqr(sf), float("nan"))
