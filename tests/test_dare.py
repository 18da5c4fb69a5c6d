"""advrob.dare against scipy.linalg.solve_discrete_are and the DAREX benchmark collection."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import advrob
import advrob.paper.demo

from conftest import dare_residual, random_system, spectral_radius
from darex_cases import CASES

EPS = np.finfo(float).eps


@pytest.mark.parametrize("n", [2, 4, 8, 16, 32, 64, 128])
def test_matches_scipy_on_random_systems(rng, n):
    A, B, Q, R = random_system(rng, n, max(1, n // 4))
    sol = advrob.dare(A, B, Q, R)
    ref = sla.solve_discrete_are(A, B, Q, R)
    res_adv = dare_residual(A, B, Q, R, sol.x)
    res_ref = dare_residual(A, B, Q, R, ref)
    assert res_adv <= max(res_ref, 64 * EPS), (res_adv, res_ref)
    assert np.linalg.norm(sol.x - ref) <= 1e-8 * np.linalg.norm(ref)
    assert spectral_radius(A - B @ sol.gain) < 1
    assert sol.spectral_radius == pytest.approx(spectral_radius(A - B @ sol.gain), abs=1e-10)
    assert sol.residual == pytest.approx(res_adv, rel=0.5, abs=64 * EPS)


def assert_reported_radius_is_numpys(rng, n, trials, max_inputs):
    """``advrob.dare``'s reported radius against LAPACK's on random loops with 1..``max_inputs``
    inputs, every other one with its states scaled by ``D`` from 1e-4 to 1e4 (``x -> D x`` leaves
    the loop's spectrum unchanged)."""
    d = np.logspace(-4, 4, n)
    for trial in range(trials):
        A, B, Q, R = random_system(rng, n, 1 + trial % max_inputs)
        if trial % 2:
            A, B, Q = A * d[:, None] / d[None, :], B * d[:, None], Q / d[:, None] / d[None, :]
        sol = advrob.dare(A, B, Q, R)
        want = max(abs(np.linalg.eigvals(A - B @ sol.gain)))
        assert sol.spectral_radius == pytest.approx(want, rel=1e-10), (n, trial)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8])
def test_reported_radius_of_small_loops_is_numpys(rng, n):
    # n <= 8 takes the fixed-size path, whose radius comes from its own Hessenberg-QR
    # eigenvalues (riccati_fixed::eigenvalue_radius).
    assert_reported_radius_is_numpys(rng, n, trials=20, max_inputs=4)


@pytest.mark.parametrize("n", [9, 16, 40, 96, 97])
def test_reported_radius_of_general_path_loops_is_numpys(rng, n):
    # n > 8 takes the general path: balanced as LAPACK's dgebal, then its radius from
    # riccati_fixed::eigenvalue_radius_in_place up to order 96 and from faer's eigenvalue solver
    # beyond (97 is the first order of the other solver).
    assert_reported_radius_is_numpys(rng, n, trials=4 if n < 40 else 2, max_inputs=3)


def test_cross_term_matches_scipy(rng):
    n, m = 6, 2
    A, B, _, _ = random_system(rng, n, m)
    C, D = rng.standard_normal((n, n)), 0.3 * rng.standard_normal((n, m))
    Q, S, R = C.T @ C + np.eye(n), C.T @ D, D.T @ D + np.eye(m)
    sol = advrob.dare(A, B, Q, R, S)
    ref = sla.solve_discrete_are(A, B, Q, R, s=S)
    assert np.allclose(sol.x, ref, rtol=1e-9, atol=0)
    assert dare_residual(A, B, Q, R, sol.x, S) <= max(dare_residual(A, B, Q, R, ref, S), 64 * EPS)


@pytest.mark.parametrize("name", sorted(CASES))
def test_darex_residual_no_worse_than_scipy(name):
    A, B, Q, R = CASES[name]
    sol = advrob.dare(A, B, Q, R)
    res_adv = dare_residual(A, B, Q, R, sol.x)
    ref = sla.solve_discrete_are(A, B, Q, R)
    res_ref = dare_residual(A, B, Q, R, ref)
    assert res_adv <= max(res_ref, 64 * EPS), f"{name}: advrob {res_adv:.2e} vs scipy {res_ref:.2e}"
    assert spectral_radius(A - B @ sol.gain) < 1


def test_outputs_do_not_alias_or_modify_inputs(rng):
    A, B, Q, R = random_system(rng, 4, 2)
    copies = [m.copy() for m in (A, B, Q, R)]
    advrob.dare(np.asfortranarray(A), B[:, ::1], Q, R)
    for m, c in zip((A, B, Q, R), copies):
        assert np.array_equal(m, c)


def test_any_memory_order_and_integer_dtype():
    A = np.array([[1, 1], [0, 1]])  # int64
    B = np.array([[0], [1]])
    big = np.zeros((4, 4))
    big[::2, ::2] = np.eye(2)
    Q = big[::2, ::2]  # non-contiguous view
    sol_int = advrob.dare(A, B, Q, 1)
    sol_f = advrob.dare(np.asfortranarray(A, dtype=float), B.astype(float), np.eye(2), np.eye(1))
    assert np.array_equal(sol_int.x, sol_f.x)


def _kalman_predictor_closed_loop(rho):
    """The state-prediction closed loop of the theory page's trap, built with scipy."""
    A = np.array([[1.0, rho], [0.0, 1.0]])
    B0 = np.hstack([np.eye(2), np.zeros((2, 1))])
    C2 = np.array([[1.0, 0.0]])
    D20 = np.array([[0.0, 0.0, 1.0]])
    Sig = sla.solve_discrete_are(A.T, C2.T, B0 @ B0.T, D20 @ D20.T)
    L = -(A @ Sig @ C2.T) @ np.linalg.inv(C2 @ Sig @ C2.T + D20 @ D20.T)
    return A + L @ C2, B0 + L @ D20


def test_scipy_trap_is_solved_or_refused():
    """scipy returns a non-solution here silently (theory page: where the usual tools fail); advrob must not."""
    Acl, B1cl = _kalman_predictor_closed_loop(0.15)
    Q, R = np.eye(2), -16.0 * np.eye(3)
    # The trap is still there in scipy: it returns a non-solution, or, where its BLAS kernels
    # round differently (seen on an AMD EPYC machine), refuses the equation.
    try:
        ref = sla.solve_discrete_are(Acl, B1cl, Q, R)
    except np.linalg.LinAlgError:
        pass
    else:
        assert dare_residual(Acl, B1cl, Q, R, ref) > 1e-3
    try:
        sol = advrob.dare(Acl, B1cl, Q, R, maximizer_inputs=3)
    except advrob.NoSolutionError as err:
        assert err.details  # refused, with the figures attached
    else:
        assert dare_residual(Acl, B1cl, Q, R, sol.x) < 1e-10
        assert spectral_radius(Acl - B1cl @ sol.gain) < 1
        assert min(np.linalg.eigvalsh(sol.x)) >= -1e-10 * np.linalg.norm(sol.x)
        assert max(np.linalg.eigvalsh(R + B1cl.T @ sol.x @ B1cl)) < 0


def test_game_above_optimal_level_is_admissible():
    A, B, Q, R = advrob.paper.demo.integrator_game(0.5, 5.0)
    sol = advrob.dare(A, B, Q, R, maximizer_inputs=2)
    P = sol.x
    assert min(np.linalg.eigvalsh(P)) >= 0
    assert max(np.linalg.eigvalsh(P - 25.0 * np.eye(2))) < 0
    assert dare_residual(A, B, Q, R, P) < 1e-12


def test_game_below_optimal_level_is_refused():
    A, B, Q, R = advrob.paper.demo.integrator_game(0.5, 1.0)
    with pytest.raises(advrob.NoSolutionError) as info:
        advrob.dare(A, B, Q, R, maximizer_inputs=2)
    assert "residual" in info.value.details or "min_eig_x" in info.value.details


@pytest.mark.parametrize("method", ["doubling", "ordered-qz"])
def test_each_method_alone(rng, method):
    A, B, Q, R = random_system(rng, 5, 2)
    sol = advrob.dare(A, B, Q, R, method=method)
    assert sol.method == method
    assert dare_residual(A, B, Q, R, sol.x) < 1e-12


def test_no_stabilizing_solution_raises():
    A = np.diag([0.5, 1.0])  # the second mode is undriven and on the unit circle
    with pytest.raises(advrob.NoSolutionError) as info:
        advrob.dare(A, np.array([[1.0], [0.0]]), np.eye(2), 1.0)
    assert "spectral_radius" in info.value.details
