"""Shared measurements for the pytest suite, computed with numpy independently of advrob."""

from __future__ import annotations

import numpy as np
import pytest


def dare_residual(A, B, Q, R, X, S=None):
    """Relative DARE residual, the same normalization advrob reports (numpy, independent)."""
    A, B, Q, R, X = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, Q, R, X))
    S = np.zeros_like(B) if S is None else np.asarray(S, dtype=float)
    K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A + S.T)
    axa = A.T @ X @ A
    corr = (A.T @ X @ B + S) @ K
    res = Q + axa - corr - X
    scale = sum(np.linalg.norm(m) for m in (X, Q, axa, corr))
    return np.linalg.norm(res) / scale


def spectral_radius(M):
    """Largest eigenvalue modulus."""
    return float(max(abs(np.linalg.eigvals(M))))


def random_system(rng, n, m, radius=1.2):
    """Random ``(A, B, Q, R)`` with ``rho(A) = radius``, ``Q, R`` positive definite."""
    A = rng.standard_normal((n, n))
    A *= radius / spectral_radius(A)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n, n))
    D = rng.standard_normal((m, m))
    return A, B, C.T @ C + 1e-2 * np.eye(n), D.T @ D + 1e-2 * np.eye(m)


@pytest.fixture
def rng():
    """A seeded generator: every test sees the same systems on every run."""
    return np.random.default_rng(20261213)
