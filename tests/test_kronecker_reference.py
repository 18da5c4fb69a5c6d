"""Derivatives against ``jax.jacfwd`` of pure-JAX Kronecker-product references at n <= 4.

The references share no formula with advrob's derivatives: for the DARE, the implicit function
theorem on the residual ``F(X, theta) = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S') - X``
with both Jacobians taken by JAX's own autodiff of ``F`` (``dF/dX`` as the ``n^2 x n^2`` matrix
the Kronecker method forms); for the nominal cost, ``vec(Sigma) = (I - A (x) A)^-1 vec(B0 B0')``
differentiated by ``jax.jacfwd`` end to end.
"""

from __future__ import annotations

import numpy as np
import pytest

jax = pytest.importorskip("jax")
jnp = pytest.importorskip("jax.numpy")
jax.config.update("jax_enable_x64", True)

import advrob  # noqa: E402
import advrob.jax as aj  # noqa: E402
from advrob import sensitivity as sens  # noqa: E402


def _residual(x, a, b, q, r, s):
    g = b.T @ x @ b + r
    n = a.T @ x @ b + s
    return q + a.T @ x @ a - n @ jnp.linalg.solve(g, n.T) - x


def _kronecker_dx(x, theta, dtheta):
    """``dX`` along ``dtheta`` by the implicit function theorem with autodiff Jacobians of ``F``."""
    n = x.shape[0]
    j_x = jax.jacfwd(lambda xx: _residual(xx, *theta))(x).reshape(n * n, n * n)
    _, f_dot = jax.jvp(lambda *t: _residual(x, *t), theta, dtheta)
    return -jnp.linalg.solve(j_x, f_dot.reshape(-1)).reshape(n, n)


def _problem(seed: int, game: bool):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(1, 5)), (2 if game else int(rng.integers(1, 3)))
    a = rng.standard_normal((n, n))
    a *= 1.1 / max(abs(np.linalg.eigvals(a)))
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((n, n))
    q = c.T @ c + 0.1 * np.eye(n)
    r = np.eye(m)
    s = 0.1 * rng.standard_normal((n, m))
    if game:  # the first input a maximizer with -gamma^2, gamma^2 ten times b1'X b1 of the LQR solution
        s[:] = 0.0  # with a cross weight X can be indefinite, which a game refuses
        x_lqr = advrob.dare(a, b[:, 1:], q, r[1:, 1:]).x
        r[0, 0] = -10.0 * (1.0 + b[:, 0] @ x_lqr @ b[:, 0])
    return a, b, q, r, s


def _sym(m: np.ndarray) -> np.ndarray:
    return (m + m.T) / 2


@pytest.mark.parametrize("game", [False, True], ids=["control", "game"])
@pytest.mark.parametrize("seed", range(10))
def test_dare_derivative_matches_the_kronecker_reference(seed: int, game: bool) -> None:
    a, b, q, r, s = _problem(seed, game)
    maximizer = 1 if game else None
    x = advrob.dare(a, b, q, r, s, maximizer_inputs=maximizer).x
    rng = np.random.default_rng(100 + seed)
    t = [rng.standard_normal(m.shape) for m in (a, b, q, r, s)]
    t[2], t[3] = _sym(t[2]), _sym(t[3])
    theta = tuple(map(jnp.asarray, (a, b, q, r, s)))
    ref = np.asarray(_kronecker_dx(jnp.asarray(x), theta, tuple(map(jnp.asarray, t))))
    ours = sens.dare_jvp(a, b, q, r, s, dA=t[0], dB=t[1], dQ=t[2], dR=t[3], dS=t[4], maximizer_inputs=maximizer).dx
    _, through_jax = jax.jvp(lambda *th: aj.dare(*th, maximizer_inputs=maximizer), theta, tuple(map(jnp.asarray, t)))
    scale = np.abs(ref).max()
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(np.asarray(through_jax), ref, rtol=0, atol=1e-9 * scale)


def _kronecker_nominal_cost(a, b2, b0, c1, d12, gain):
    """NC of ``u = D x`` on a state-feedback plant, by the Kronecker solve of the covariance."""
    acl, ccl = a + b2 @ gain, c1 + d12 @ gain
    n = a.shape[0]
    sigma = jnp.linalg.solve(jnp.eye(n * n) - jnp.kron(acl, acl), (b0 @ b0.T).reshape(-1)).reshape(n, n)
    return jnp.trace(ccl @ sigma @ ccl.T)


@pytest.mark.parametrize("seed", range(10))
def test_nominal_cost_gradient_matches_the_kronecker_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, nu = int(rng.integers(1, 5)), int(rng.integers(1, 3))
    a = rng.standard_normal((n, n))
    a *= 0.9 / max(abs(np.linalg.eigvals(a)))
    b0, b1, b2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1)), rng.standard_normal((n, nu))
    p = advrob.Plant.state_feedback(a, b0, b1, b2, np.eye(n), np.eye(nu))
    gain = 0.1 * rng.standard_normal((nu, n))
    while max(abs(np.linalg.eigvals(a + b2 @ gain))) >= 0.95:
        gain /= 2
    g = sens.nominal_cost_vjp(p, advrob.Controller.static(gain))
    args = tuple(map(jnp.asarray, (p.A, p.B2, p.B0, p.C1, p.D12, gain)))
    ref = jax.jacfwd(_kronecker_nominal_cost, argnums=(0, 1, 2, 3, 4, 5))(*args)
    ours = (g.plant["A"], g.plant["B2"], g.plant["B0"], g.plant["C1"], g.plant["D12"], g.controller["D"])
    for name, o, rf in zip(("A", "B2", "B0", "C1", "D12", "D"), ours, ref):
        np.testing.assert_allclose(o, np.asarray(rf), rtol=1e-9, atol=1e-10 * np.abs(np.asarray(rf)).max(), err_msg=name)
