"""The nonlinear cart-pole simulation: physics checks (energy and momentum conservation, the
small-angle period of the hanging pendulum, the linearization the designs use) and the sampled
closed loop against an exact zero-order-hold linear model."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import advrob
from advrob.examples import cartpole, cartpole_matrices
from advrob.paper.cartpole_sim import CartPoleParams, derivative, energy, integrate_held, simulate

FREE = CartPoleParams(d_h=0.0, d_theta=0.0)  # no damping: a conservative system


def _free_run(theta0, seconds, params=FREE):
    sol = solve_ivp(lambda t, x: derivative(x, 0.0, params), (0.0, seconds), [0.0, 0.0, theta0, 0.0],
                    method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    assert sol.success
    return sol


def test_energy_and_momentum_are_conserved_without_force_and_damping():
    sol = _free_run(np.pi - 1.0, 20.0)  # a large swing about the hanging position
    E = energy(sol.y, FREE)
    assert np.max(np.abs(E - E[0])) <= 1e-8 * abs(E[0])
    momentum = (FREE.M + FREE.m) * sol.y[1] + FREE.m * FREE.l * sol.y[3] * np.cos(sol.y[2])
    assert np.max(np.abs(momentum)) <= 1e-9


def test_damping_dissipates_energy():
    sol = _free_run(np.pi - 1.0, 10.0, CartPoleParams())
    E = energy(sol.y)
    assert E[-1] < E[0] - 0.05 and np.all(np.diff(E) <= 1e-9)


def test_small_angle_period_of_the_hanging_pendulum():
    # About theta = pi with a free cart: omega^2 = (M + m) g / (M l).
    sol = _free_run(np.pi - 1e-3, 12.0)
    t = np.linspace(0.0, 12.0, 200001)
    offset = sol.sol(t)[2] - np.pi
    crossings = t[:-1][np.sign(offset[:-1]) != np.sign(offset[1:])]
    period = 2 * np.mean(np.diff(crossings))
    expected = 2 * np.pi * np.sqrt(FREE.M * FREE.l / ((FREE.M + FREE.m) * FREE.g))
    assert len(crossings) >= 6
    assert period == pytest.approx(expected, rel=1e-5)


def test_linearization_at_upright_is_the_design_model():
    dt, h = 0.04, 1e-6
    A, B = cartpole_matrices(dt=dt)
    f = lambda x, u: derivative(np.asarray(x, dtype=float), u)  # noqa: E731
    Ac = np.column_stack([(f(h * e, 0.0) - f(-h * e, 0.0)) / (2 * h) for e in np.eye(4)])
    Bc = (f(np.zeros(4), h) - f(np.zeros(4), -h)) / (2 * h)
    assert np.allclose(np.eye(4) + dt * Ac, A, atol=1e-8) and np.allclose(dt * Bc, B[:, 0], atol=1e-8)


def test_batched_integration_equals_one_at_a_time():
    rng = np.random.default_rng(3)
    x = rng.normal(scale=0.3, size=(4, 5))
    F = rng.normal(size=5)
    batch = integrate_held(x, F, 0.04)
    for i in range(5):
        assert np.allclose(batch[:, i], integrate_held(x[:, i:i + 1], F[i:i + 1], 0.04)[:, 0], rtol=1e-7, atol=1e-10)


def _zoh(dt=0.04):
    A, B = cartpole_matrices(dt=1.0)
    E = expm(dt * np.block([[A - np.eye(4), B], [np.zeros((1, 5))]]))
    return E[:4, :4], E[:4, 4:]


def test_small_signal_closed_loop_matches_the_exact_zoh_linear_model():
    l0, steps, std = 0.95, 150, 1e-6
    K = advrob.lqg(cartpole(l0))
    sim = simulate([(K, l0)], [7], steps, act_noise_std=std)
    # The same loop on the linear ZOH model, with the same noise draw as the simulation.
    Az, Bz = _zoh()
    w = np.random.default_rng(7).standard_normal(steps) * std
    C2 = np.array([[1.0, 0.0, l0, 0.0]])
    x, xk, cost = np.zeros(4), np.zeros(K.order), []
    for k in range(steps):
        y = C2 @ x
        u = K.C @ xk + K.D @ y
        xk = K.A @ xk + K.B @ y
        cost.append(float(x @ x + u @ u))
        x = Az @ x + Bz[:, 0] * (u[0] + w[k])
    cost = np.array(cost)
    assert np.max(cost) > 0
    # Nonlinear terms are cubic: relative to the quadratic cost they are O(|x|^2) ~ 1e-10.
    assert np.allclose(sim.cost[0, 0], cost, rtol=1e-6, atol=1e-9 * np.max(cost))
    assert sim.running_average[0, 0, -1] == pytest.approx(np.mean(cost), rel=1e-6)


def test_seeds_are_reproducible_and_shared_by_the_loops():
    K = advrob.lqg(cartpole(0.9))
    a = simulate([(K, 0.9), (K, 0.9)], [1, 2], 30)
    b = simulate([(K, 0.9)], [1, 2], 30)
    assert np.array_equal(a.cost[0], a.cost[1])
    # One solve_ivp integrates all loops' states stacked, and its error norm over 8 rows rounds
    # otherwise than over 4: the adaptive steps (so the costs) then differ in the last bits,
    # by how much depends on the machine's reduction kernels (1e-14 relative on an AMD EPYC).
    # Different noise would differ at order one.
    np.testing.assert_allclose(a.cost[0], b.cost[0], rtol=1e-12, atol=0)
    assert not np.array_equal(a.cost[0, 0], a.cost[0, 1])  # different seeds, different noise
    assert np.all(a.fallen_step == -1)


def test_an_uncontrolled_pole_falls_and_the_run_stops_there():
    zero = advrob.Controller.static([[0.0]])
    sim = simulate([(zero, 0.9)], [0], 200, x0=[0.0, 0.0, 0.05, 0.0])
    k = int(sim.fallen_step[0, 0])
    assert 0 < k < 200
    assert np.all(np.isfinite(sim.cost[0, 0, :k])) and np.all(np.isnan(sim.cost[0, 0, k:]))
    assert abs(sim.final_state[0, 0, 2]) > np.pi / 2


def test_bad_arguments_are_typed_errors():
    K = advrob.lqg(cartpole(0.9))
    with pytest.raises(advrob.InvalidArgumentError, match="steps"):
        simulate([(K, 0.9)], [0], 0)
    with pytest.raises(advrob.InvalidArgumentError, match="seeds"):
        simulate([(K, 0.9)], [], 10)
    with pytest.raises(advrob.InvalidArgumentError, match="one output to one input"):
        simulate([(advrob.Controller.static(np.zeros((1, 2))), 0.9)], [0], 10)
    with pytest.raises(advrob.InvalidArgumentError, match="act_noise_std"):
        simulate([(K, 0.9)], [0], 10, act_noise_std=-1.0)
