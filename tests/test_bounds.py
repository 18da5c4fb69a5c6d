"""The paper's tradeoff bounds (advrob.paper.bounds): ingredients, identities, and the bounds
themselves against the true gap on seeded grids of systems."""

from __future__ import annotations

import numpy as np
import pytest

import advrob
import advrob.paper.bounds as bd
from advrob.examples import scalar

from conftest import spectral_radius


def _spd(rng, n, floor=0.1):
    M = rng.standard_normal((n, n))
    return M.T @ M + floor * np.eye(n)


def _scaled(rng, n, radius):
    A = rng.standard_normal((n, n))
    return A * radius / spectral_radius(A)


# ------------------------------------------------------------------------------------------
# Supporting quantities
# ------------------------------------------------------------------------------------------


def test_gramian_steps_are_the_sum(rng):
    A, B = rng.standard_normal((3, 3)), rng.standard_normal((3, 2))
    W3 = sum(np.linalg.matrix_power(A, t) @ B @ B.T @ np.linalg.matrix_power(A, t).T for t in range(3))
    assert np.allclose(bd.controllability_gramian(A, B, 3), W3, rtol=1e-13, atol=1e-13)
    assert np.allclose(bd.controllability_gramian(A, B, 1), B @ B.T)
    C = rng.standard_normal((1, 3))
    assert np.allclose(bd.observability_gramian(A, C, 2), C.T @ C + A.T @ C.T @ C @ A)


def test_infinite_gramian_is_the_limit(rng):
    A, B = _scaled(rng, 3, 0.8), rng.standard_normal((3, 1))
    W = bd.controllability_gramian(A, B)
    assert np.allclose(W, A @ W @ A.T + B @ B.T, rtol=1e-12, atol=1e-12)
    assert np.allclose(bd.controllability_gramian(A, B, 400), W, rtol=1e-10)
    with pytest.raises(advrob.NotStableError):
        bd.controllability_gramian(1.1 * A / 0.8, B)
    with pytest.raises(advrob.InvalidArgumentError):
        bd.controllability_gramian(A, B, 0)


def test_tau_matches_brute_force(rng):
    sym = rng.standard_normal((3, 3))
    sym = sym + sym.T
    r = spectral_radius(sym)
    assert bd.tau(sym, 1.01 * r) == pytest.approx(1.0)  # normal matrix: ||A^k|| = r^k
    for _ in range(5):
        A, rate = _scaled(rng, 3, 0.9), 0.95
        brute = max(np.linalg.norm(np.linalg.matrix_power(A, k), 2) / rate**k for k in range(3000))
        assert bd.tau(A, rate) == pytest.approx(brute, rel=1e-12)
    with pytest.raises(advrob.InvalidArgumentError):
        bd.tau(np.array([[1.0, 0.5], [0.0, 1.0]]), 1.0)


def test_gamma_inf():
    plant = advrob.examples.integrator("state_feedback", 0.5)
    assert bd.gamma_inf(plant) == pytest.approx(advrob.gamma_min(plant), rel=1e-6)
    # Scalar predictor with the adversary on the state only: L = -a/c makes the error map the
    # static gain b1, and no predictor does better (its first Markov parameter is b1).
    p = advrob.Plant.state_prediction([[0.8]], [[1.0, 0.0]], [[0.7]], [[2.0]], [[0.0, 1.0]], [[0.0]])
    assert bd.gamma_inf(p, rel_tol=1e-6) == pytest.approx(0.7, rel=1e-5)
    assert bd.nominal_hinf_norm(p) > 0.7


# ------------------------------------------------------------------------------------------
# The identities the reductions rest on
# ------------------------------------------------------------------------------------------


def test_state_feedback_cost_gap_identity(rng):
    """Section 3 (Fazel et al.): NC(F) - NC(F*) = tr(Sigma(F) (F-F*)'(R + B'P*B)(F-F*))."""
    A, B, Q, R = _scaled(rng, 3, 1.1), rng.standard_normal((3, 2)), _spd(rng, 3), _spd(rng, 2)
    plant = advrob.Plant.state_feedback(A, 0.7 * np.eye(3), np.eye(3), B, Q, R)
    F_star = advrob.lqr(plant).D
    P_star = advrob.dare(A, B, Q, R).x
    for gamma in [1.2 * bd.gamma_inf(plant), 3 * bd.gamma_inf(plant)]:
        F = advrob.lemma1(plant, gamma).F
        Sigma = advrob.dlyap(A + B @ F, 0.49 * np.eye(3))
        dF = F - F_star
        expected = np.trace(Sigma @ dF.T @ (R + B.T @ P_star @ B) @ dF)
        assert bd.excess_nominal_cost(plant, gamma) == pytest.approx(expected, rel=1e-8)


def _predictor_plant(rng, n, ny, nd, d21=False):
    A, C = _scaled(rng, n, rng.uniform(0.4, 1.2)), rng.standard_normal((ny, n))
    B0 = np.hstack([rng.uniform(0.3, 1.5) * np.eye(n), np.zeros((n, ny))])
    D20 = np.hstack([np.zeros((ny, n)), rng.uniform(0.3, 1.5) * np.eye(ny)])
    D21 = rng.standard_normal((ny, nd)) if d21 else np.zeros((ny, nd))
    return advrob.Plant.state_prediction(A, B0, rng.standard_normal((n, nd)), C, D20, D21)


def test_predictor_cost_gap_identity_needs_the_observability_form(rng):
    """Section 4: tr(Sigma_L) - tr(Sigma*) = tr(X (L-L*) D* (L-L*)'), X the observability-form
    gramian of A + L C2 (the paper's intermediate display has the covariance form)."""
    plant = _predictor_plant(rng, 3, 1, 2)
    pr = bd.state_prediction._predictor(plant, 1.5 * bd.nominal_hinf_norm(plant))
    dL = pr.L - pr.L_star
    D_star = plant.D20 @ plant.D20.T + plant.C2 @ pr.Sigma_star @ plant.C2.T
    M = dL @ D_star @ dL.T
    X_obs = advrob.dlyap(pr.A_cl, np.eye(3), form="observability")
    X_cov = advrob.dlyap(pr.A_cl, np.eye(3))
    assert pr.gap == pytest.approx(np.trace(X_obs @ M), rel=1e-7)
    assert abs(np.trace(X_cov @ M) - pr.gap) > 1e-3 * pr.gap


def test_adversary_on_state_gives_kalman_form_gain(rng):
    """D21 = 0: L_gamma = -A Sigma_gamma C2'(D20 D20' + C2 Sigma_gamma C2')^-1, and
    Sigma_gamma - Sigma_L = dlyap(A + L C2, Sigma_gamma - Sigma~) (covariance form)."""
    for _ in range(4):
        plant = _predictor_plant(rng, 3, 2, 2)
        pr = bd.state_prediction._predictor(plant, 1.3 * bd.nominal_hinf_norm(plant))
        A, C, D = plant.A, plant.C2, plant.D20 @ plant.D20.T
        kalman_form = -A @ pr.Sigma @ C.T @ np.linalg.inv(D + C @ pr.Sigma @ C.T)
        assert np.allclose(pr.L, kalman_form, rtol=1e-6, atol=1e-8)
        assert np.allclose(pr.Sigma - pr.Sigma_L, advrob.dlyap(pr.A_cl, pr.Sigma - pr.Sigma_tilde), rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("c", [0.3, 0.7, 2.0])
def test_scalar_gain_solves_the_papers_quadratic(c):
    """Section 4.2: 0 = gamma^2 (L(1 + c^2 S) + a c S) + ((a^2 - c^2) L + a c (L^2 - 1)) S Y, and
    the exact identity Sigma_L - Sigma* = (L - L*)^2 (1 + c^2 Sigma*) / (1 - (a + L c)^2)."""
    a, gamma = 0.9, 4.0
    sc = bd.scalar._scalar(a, c, gamma)
    L, S, Y = sc.L, sc.Sigma, sc.Y
    residual = gamma**2 * (L * (1 + c**2 * S) + a * c * S) + ((a**2 - c**2) * L + a * c * (L**2 - 1)) * S * Y
    assert abs(residual) < 1e-8 * gamma**2 * (1 + abs(L))
    assert sc.gap == pytest.approx(sc.fazel_factor * (L - sc.L_star) ** 2, rel=1e-8)


# ------------------------------------------------------------------------------------------
# The bounds hold where their conditions hold
# ------------------------------------------------------------------------------------------


def _check(bound: bd.Bound, lower: bool) -> bool:
    """Asserts the bound against the true gap; returns whether its conditions held."""
    if not bound.holds_condition:
        assert np.isnan(bound.value) and bound.reason
        return False
    assert bound.reason == ""
    # The gap is a difference of nominal costs (absolute error ~1e-15 of the cost), and in the
    # scalar D21 = 0 case the lower bound is tight to first order: allow that much.
    slack = 1e-6 * abs(bound.actual) + 1e-12
    if lower:
        assert bound.value <= bound.actual + slack, (bound.value, bound.actual, bound.gamma)
    else:
        assert bound.value >= bound.actual - slack, (bound.value, bound.actual, bound.gamma)
    return True


def test_state_feedback_bounds_hold_on_a_grid(rng):
    held = {"upper": 0, "lower": 0}
    for _ in range(30):
        n = int(rng.integers(1, 4))
        m = int(rng.integers(1, n + 1))
        A, B = _scaled(rng, n, rng.uniform(0.3, 1.3)), rng.standard_normal((n, m))
        plant = advrob.Plant.state_feedback(A, rng.uniform(0.3, 2.0) * np.eye(n), np.eye(n), B, _spd(rng, n), _spd(rng, m))
        g_inf = bd.gamma_inf(plant)
        for factor in [1.01, 1.1, 1.5, 3.0, 10.0, 100.0]:
            g = factor * g_inf
            held["upper"] += _check(bd.state_feedback_upper_bound(plant, g), lower=False)
            held["lower"] += _check(bd.state_feedback_lower_bound(plant, g), lower=True)
    assert held["upper"] >= 20 and held["lower"] >= 60, held


def test_state_prediction_bounds_hold_on_a_grid(rng):
    held = {"upper": 0, "lower": 0}
    for _ in range(25):
        n = int(rng.integers(1, 4))
        plant = _predictor_plant(rng, n, int(rng.integers(1, n + 1)), int(rng.integers(1, n + 1)))
        g_nom = bd.nominal_hinf_norm(plant)
        for factor in [0.9, 1.0001, 1.01, 1.1, 2.0, 10.0, 100.0]:
            g = factor * g_nom
            held["upper"] += _check(bd.state_prediction_upper_bound(plant, g), lower=False)
            held["lower"] += _check(bd.state_prediction_lower_bound(plant, g), lower=True)
    assert held["upper"] >= 20 and held["lower"] >= 10, held


def test_scalar_bounds_hold_on_a_grid():
    held = {"upper": 0, "upper_lemma": 0, "lower": 0, "xi": 0}
    for a in [-0.95, -0.5, 0.3, 0.9]:
        for c in [0.3, 0.6, 1.0, 2.0, 4.0, -1.0]:
            g_nom = bd.nominal_hinf_norm(scalar(a, c))
            for factor in [0.7, 0.9, 1.0001, 1.05, 1.5, 3.0, 10.0, 100.0]:
                g = factor * g_nom
                held["upper"] += _check(bd.scalar_upper_bound(a, c, g), lower=False)
                held["upper_lemma"] += _check(bd.scalar_upper_bound(a, c, g, xi="lemma"), lower=False)
                held["lower"] += _check(bd.scalar_lower_bound(a, c, g), lower=True)
                _check(bd.scalar_lower_bound(a, c, g, xi="lemma"), lower=True)
                held["xi"] += _check(bd.filter_gain_remainder(a, c, g), lower=False)
    assert min(held.values()) >= 20, held


# ------------------------------------------------------------------------------------------
# Conditions and misuse are reported
# ------------------------------------------------------------------------------------------


def test_failed_conditions_are_reported_not_numbers():
    plant = advrob.examples.integrator("state_feedback", 0.5)
    g_inf = bd.gamma_inf(plant)
    close = bd.state_feedback_upper_bound(plant, 1.01 * g_inf)
    assert not close.holds_condition and np.isnan(close.value) and "gamma^2" in close.reason
    assert np.isfinite(close.expression) and close.actual > 0
    below = bd.state_feedback_lower_bound(plant, 0.9 * g_inf)
    assert not below.holds_condition and "robust design exists" in below.reason
    vacuous = bd.scalar_lower_bound(0.9, 0.3, 4.0)  # the paper's Figure 1 at small c
    assert not vacuous.holds_condition and "bracket" in vacuous.reason and vacuous.terms["inner"] < 0


def test_misuse_raises():
    sp = advrob.examples.integrator("state_prediction", 0.5)
    with pytest.raises(advrob.InvalidArgumentError):
        bd.state_feedback_upper_bound(sp, 10.0)
    with pytest.raises(advrob.InvalidArgumentError, match="D21"):
        bd.state_prediction_upper_bound(sp, 10.0)  # the integrator's adversary hits y too
    A = np.array([[1.0, 0.5], [0.0, 1.0]])
    two_b1 = advrob.Plant.state_feedback(A, np.eye(2), 2 * np.eye(2), [[0.0], [1.0]], np.eye(2), 1.0)
    with pytest.raises(advrob.InvalidArgumentError, match="B1"):
        bd.state_feedback_lower_bound(two_b1, 20.0)
    with pytest.raises(advrob.InvalidArgumentError):
        bd.scalar_upper_bound(0.9, 1.0, 4.0, xi="bound")


def test_constant_and_ell_parameters():
    plant = advrob.examples.integrator("state_feedback", 0.5)
    g = 100 * bd.gamma_inf(plant)
    one, seven = bd.state_feedback_upper_bound(plant, g), bd.state_feedback_upper_bound(plant, g, constant=7.0)
    assert seven.value == pytest.approx(7 * one.value, rel=1e-12)
    per_ell = [bd.state_feedback_upper_bound(plant, g, ell=k) for k in (1, 2)]
    assert one.value == pytest.approx(min(b.value for b in per_ell if b.holds_condition))
    with pytest.raises(advrob.InvalidArgumentError):
        bd.state_feedback_upper_bound(plant, g, ell=3)
