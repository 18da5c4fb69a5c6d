"""Derivatives of the DARE and the Stein equation (``advrob.sensitivity``).

The independent check is scipy: central differences of ``scipy.linalg.solve_discrete_are`` and
``solve_discrete_lyapunov`` (LAPACK's QZ and a Bartels-Stewart solve, nothing shared with
advrob's doubling or its adjoint formulas). Reverse mode is checked against forward mode through
the Frobenius pairing, which fails for any wrong term of either.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import advrob
from advrob.errors import NonFiniteError, NoSolutionError, ShapeError
from advrob.sensitivity import dare_jvp, dare_vjp, dlyap_jvp, dlyap_vjp

SEEDS = range(100)


def sym(m):
    return (m + m.T) / 2


def lq_problem(rng):
    n, m = rng.integers(1, 6), rng.integers(1, 3)
    a = rng.standard_normal((n, n))
    a *= 1.3 / max(abs(np.linalg.eigvals(a)))
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((n, n))
    r = np.eye(m) + 0.1 * sym(rng.standard_normal((m, m)))
    s = 0.1 * rng.standard_normal((n, m))
    q = c.T @ c + 1e-2 * np.eye(n) + s @ np.linalg.solve(r, s.T)
    return a, b, q, r, s


def tangent(rng, a, b, q, r, s):
    return (rng.standard_normal(a.shape), rng.standard_normal(b.shape), sym(rng.standard_normal(q.shape)),
            sym(rng.standard_normal(r.shape)), rng.standard_normal(s.shape))


def scipy_dare(a, b, q, r, s):
    x = sla.solve_discrete_are(a, b, q, r, s=s)
    return x, np.linalg.solve(b.T @ x @ b + r, b.T @ x @ a + s.T)


def central_difference(data, t, h=1e-5):
    plus = scipy_dare(*[d + h * e for d, e in zip(data, t)])
    minus = scipy_dare(*[d - h * e for d, e in zip(data, t)])
    return [(p - m) / (2 * h) for p, m in zip(plus, minus)]


def rel(got, want):
    return np.linalg.norm(got - want) / max(np.linalg.norm(want), 1e-300)


@pytest.mark.parametrize("seed", SEEDS)
def test_dare_jvp_matches_central_differences_of_scipy(seed):
    rng = np.random.default_rng(seed)
    data = lq_problem(rng)
    t = tangent(rng, *data)
    j = dare_jvp(*data, dA=t[0], dB=t[1], dQ=t[2], dR=t[3], dS=t[4])
    dx, dk = central_difference(data, t)
    assert rel(j.dx, dx) < 1e-6 and rel(j.dgain, dk) < 1e-6, (rel(j.dx, dx), rel(j.dgain, dk))


@pytest.mark.parametrize("seed", SEEDS)
def test_dare_vjp_is_the_transpose_of_the_jvp(seed):
    rng = np.random.default_rng(1000 + seed)
    data = lq_problem(rng)
    t = tangent(rng, *data)
    xb, kb = rng.standard_normal(data[2].shape), rng.standard_normal(data[1].T.shape)
    j = dare_jvp(*data, dA=t[0], dB=t[1], dQ=t[2], dR=t[3], dS=t[4])
    g = dare_vjp(*data, x_bar=xb, gain_bar=kb)
    lhs = np.vdot(xb, j.dx) + np.vdot(kb, j.dgain)
    rhs = sum(np.vdot(c, d) for c, d in zip((g.A, g.B, g.Q, g.R, g.S), t))
    assert abs(lhs - rhs) <= 1e-9 * max(abs(lhs), abs(rhs)), (lhs, rhs)


@pytest.mark.parametrize("seed", SEEDS)
def test_dlyap_derivatives_match_central_differences_of_scipy(seed):
    rng = np.random.default_rng(2000 + seed)
    n = rng.integers(1, 7)
    a = rng.standard_normal((n, n))
    a *= 0.95 / max(abs(np.linalg.eigvals(a)))
    c = rng.standard_normal((n, n))
    w = c @ c.T + np.eye(n)
    da, dw = rng.standard_normal((n, n)), sym(rng.standard_normal((n, n)))
    _, dx = dlyap_jvp(a, w, dA=da, dW=dw)
    h = 1e-6
    fd = (sla.solve_discrete_lyapunov(a + h * da, w + h * dw) - sla.solve_discrete_lyapunov(a - h * da, w - h * dw)) / (2 * h)
    assert rel(dx, fd) < 1e-6
    xb = rng.standard_normal((n, n))
    _, ab, wb = dlyap_vjp(a, w, x_bar=xb)
    lhs, rhs = np.vdot(xb, dx), np.vdot(ab, da) + np.vdot(wb, dw)
    assert abs(lhs - rhs) <= 1e-9 * max(abs(lhs), abs(rhs))


def test_game_derivative_matches_central_differences_at_an_admissible_level():
    # x+ = 0.5 x + d + u, cost x^2 + u^2 - gamma^2 d^2 at gamma = 3: the maximizer comes first.
    a, b, q = np.array([[0.5]]), np.array([[1.0, 1.0]]), np.eye(1)
    r = np.diag([-9.0, 1.0])
    j = dare_jvp(a, b, q, r, dA=np.eye(1), maximizer_inputs=1)
    h = 1e-6
    xp = advrob.dare(a + h, b, q, r, maximizer_inputs=1).x
    xm = advrob.dare(a - h, b, q, r, maximizer_inputs=1).x
    # The scalar game's X solves x = 1 + a^2 x - a^2 x^2 (1/(x+1) - 1/9 ...): checked against
    # scipy's (indefinite-R) solve at the same points instead of a closed form.
    xps = sla.solve_discrete_are(a + h, b, q, r)
    assert abs(xp[0, 0] - xps[0, 0]) < 1e-12 * xps[0, 0]
    assert rel(j.dx, (xp - xm) / (2 * h)) < 1e-6


def test_bad_tangents_are_typed_errors_naming_the_argument():
    one = np.eye(1)
    with pytest.raises(ShapeError, match="dB"):
        dare_jvp(one, one, one, one, dB=np.zeros((2, 1)))
    with pytest.raises(NonFiniteError, match="dQ"):
        dare_jvp(one, one, one, one, dQ=np.array([[np.nan]]))
    with pytest.raises(ShapeError, match="x_bar"):
        dare_vjp(one, one, one, one, x_bar=np.zeros((2, 2)))
    with pytest.raises(NoSolutionError):  # an unstabilizable mode: no solution, no derivative
        dare_jvp(np.diag([2.0, 0.5]), np.array([[0.0], [1.0]]), np.eye(2), one, dA=np.eye(2))
