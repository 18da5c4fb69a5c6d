"""advrob.dlyap against scipy.linalg.solve_discrete_lyapunov, and its refusals."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import advrob


def stein_residual(A, W, X):
    axa = A @ X @ A.T
    return np.linalg.norm(axa + W - X) / (np.linalg.norm(axa) + np.linalg.norm(W) + np.linalg.norm(X))


@pytest.mark.parametrize("n", [1, 2, 5, 16, 64])
def test_matches_scipy(rng, n):
    A = rng.standard_normal((n, n))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    C = rng.standard_normal((n, n))
    W = C @ C.T
    X = advrob.dlyap(A, W)
    ref = sla.solve_discrete_lyapunov(A, W)
    assert np.allclose(X, ref, rtol=1e-9, atol=0)
    assert stein_residual(A, W, X) <= max(stein_residual(A, W, ref), 1e-14)


def test_observability_form(rng):
    A = rng.standard_normal((4, 4))
    A *= 0.8 / max(abs(np.linalg.eigvals(A)))
    W = np.eye(4)
    X = advrob.dlyap(A, W, form="observability")
    assert np.allclose(A.T @ X @ A - X + W, 0, atol=1e-12)


def test_near_unit_spectral_radius():
    rho = 1 - 1e-7
    A = np.array([[rho, 1.0], [0.0, rho]])
    X = advrob.dlyap(A, np.eye(2))
    assert stein_residual(A, np.eye(2), X) < 1e-13
    assert np.all(np.linalg.eigvalsh((X + X.T) / 2) > 0)


def test_unstable_is_refused_where_scipy_returns_nonsense():
    A = 1.5 * np.eye(2)
    assert np.allclose(sla.solve_discrete_lyapunov(A, np.eye(2)), -0.8 * np.eye(2))  # scipy's answer
    with pytest.raises(advrob.NotStableError) as info:
        advrob.dlyap(A, np.eye(2))
    assert info.value.details["spectral_radius"] == pytest.approx(1.5)
    assert info.value.details["argument"] == "A"
