"""advrob.tune: fixed-structure controllers against the adversarial cost (issue 16).

Independent checks: every cost is re-evaluated by the core (advrob.adversarial_cost,
advrob.nominal_cost, advrob.hinf_norm), stability by numpy's eigenvalues of advrob.closed_loop,
stationarity by central differences of the core's AC, balanced truncation by the classical
Hankel-singular-value error bound on a frequency grid.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

pytest.importorskip("jax")

import advrob  # noqa: E402
from advrob.errors import InvalidArgumentError, NoSolutionError, NotStableError  # noqa: E402
from advrob.tuning import balanced_truncation, fixed_order, pid_matrices  # noqa: E402

EPS = 0.1


@pytest.fixture(scope="module")
def sf():
    return advrob.examples.integrator("state_feedback", rho=0.5)


@pytest.fixture(scope="module")
def of():
    return advrob.examples.integrator("output_feedback", rho=0.5)


def spectral_radius(plant, controller):
    return max(abs(np.linalg.eigvals(advrob.closed_loop(plant, controller).A)))


def test_full_structure_on_state_feedback_recovers_algorithm_2(sf):
    steps = []
    res = advrob.tune(sf, EPS, order=0, start=advrob.lqr(sf), progress=lambda *step: steps.append(step))
    alg2 = advrob.adversarial_cost(sf, advrob.robust_controller(sf, EPS).controller, EPS)
    assert len(steps) == res.iterations and steps[-1][2] == pytest.approx(res.history[-1])
    assert abs(advrob.adversarial_cost(sf, res.controller, EPS) - alg2) <= 1e-6
    assert abs(res.adversarial_cost - alg2) <= 1e-6
    assert res.start_value == pytest.approx(advrob.adversarial_cost(sf, advrob.lqr(sf), EPS), rel=1e-9)
    assert res.adversarial_cost < res.start_value and res.iterations > 0
    assert res.history[0] > res.history[-1]


def test_static_output_feedback_of_the_integrator_is_refused_with_what_was_tried(of):
    # u = k y closes A + B2 k C2 = [[1, rho], [k, 1]], trace 2: no static gain stabilizes.
    for k in (-3.0, -0.5, 0.5):
        assert spectral_radius(of, advrob.Controller.static([[k]])) >= 1
    with pytest.raises(NoSolutionError, match="no stabilizing static controller") as err:
        advrob.tune(of, EPS, order=0)
    assert len(err.value.details["tried"]) >= 3


def test_a_non_stabilizing_user_start_is_reported_not_replaced(sf):
    with pytest.raises(NotStableError, match="argument `start`") as err:
        advrob.tune(sf, EPS, order=0, start=advrob.Controller.static([[0.0, 0.0]]))
    assert err.value.details["argument"] == "start"


def test_order_one_on_the_integrator_is_stabilizing_improved_and_stationary(of):
    start = balanced_truncation(advrob.robust_controller(of, EPS).controller, 1)
    res = advrob.tune(of, EPS, order=1, start=start)
    k = res.controller
    assert k.order == 1 and spectral_radius(of, k) < 1
    assert res.adversarial_cost == pytest.approx(advrob.adversarial_cost(of, k, EPS), rel=1e-12)
    assert res.nominal_cost == pytest.approx(advrob.nominal_cost(of, k), rel=1e-12)
    assert res.adversarial_cost < res.start_value == pytest.approx(advrob.adversarial_cost(of, start, EPS), rel=1e-12)
    # Stationary: central differences of the core's AC along random directions are tiny next to
    # those at the winning start.
    s = fixed_order(1, 1, 1)
    start_theta = next(r for r in res.runs if r.start == res.start)
    assert start_theta.value == res.value
    rng = np.random.default_rng(3)
    h = 1e-5
    for _ in range(3):
        v = rng.standard_normal(s.size)
        v /= np.linalg.norm(v)
        fd = (advrob.adversarial_cost(of, s.controller(res.theta + h * v), EPS)
              - advrob.adversarial_cost(of, s.controller(res.theta - h * v), EPS)) / (2 * h)
        assert abs(fd) <= 1e-4 * res.adversarial_cost, fd


def test_pid_against_the_adversary_beats_the_nominal_pid_in_ac_and_loses_in_nc():
    of = advrob.tuning.examples.slow_disturbance()
    robust = advrob.tune(of, EPS, structure="pid")
    nominal = advrob.tune(of, EPS, structure="pid", objective="nominal")
    for res in (robust, nominal):
        m = pid_matrices(*res.theta)
        np.testing.assert_array_equal(res.controller.A, m["A"])
        np.testing.assert_array_equal(res.controller.D, m["D"])
        assert spectral_radius(of, res.controller) < 1
    ac = {name: advrob.adversarial_cost(of, r.controller, EPS) for name, r in (("rob", robust), ("nom", nominal))}
    nc = {name: advrob.nominal_cost(of, r.controller) for name, r in (("rob", robust), ("nom", nominal))}
    assert ac["rob"] < ac["nom"] and nc["nom"] < nc["rob"], (ac, nc)


def test_a_user_parametrization_matches_the_built_in_static_structure(sf):
    import jax.numpy as jnp

    def static(theta):
        return {"A": jnp.zeros((0, 0)), "B": jnp.zeros((0, 2)), "C": jnp.zeros((1, 0)), "D": theta.reshape(1, 2)}

    start = advrob.lqr(sf).D.ravel()
    mine = advrob.tune(sf, EPS, structure=static, size=2, start=start)
    built_in = advrob.tune(sf, EPS, order=0, start=advrob.lqr(sf))
    assert mine.adversarial_cost == pytest.approx(built_in.adversarial_cost, rel=1e-9)


def test_nc_under_an_ac_bound(sf):
    lqr, alg2 = advrob.lqr(sf), advrob.robust_controller(sf, EPS).controller
    ac_lqr, ac_alg2 = advrob.adversarial_cost(sf, lqr, EPS), advrob.adversarial_cost(sf, alg2, EPS)
    bound = 0.5 * (ac_lqr + ac_alg2)
    res = advrob.tune(sf, EPS, order=0, objective="nominal", ac_bound=bound, start=alg2)
    assert advrob.adversarial_cost(sf, res.controller, EPS) <= bound
    assert advrob.nominal_cost(sf, lqr) <= res.nominal_cost < advrob.nominal_cost(sf, alg2)


def test_nc_under_an_hinf_bound(sf):
    lqr, alg2 = advrob.lqr(sf), advrob.robust_controller(sf, EPS).controller
    h_lqr, h_alg2 = advrob.hinf_norm(sf, lqr), advrob.hinf_norm(sf, alg2)
    assert h_alg2 < h_lqr
    bound = 0.5 * (h_lqr + h_alg2)
    res = advrob.tune(sf, EPS, order=0, objective="nominal", hinf_bound=bound, start=alg2)
    assert advrob.hinf_norm(sf, res.controller) < bound and res.hinf_norm < bound
    assert advrob.nominal_cost(sf, lqr) <= res.nominal_cost < advrob.nominal_cost(sf, alg2)


def test_balanced_truncation_meets_the_hankel_error_bound():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((5, 5))
    a *= 0.9 / max(abs(np.linalg.eigvals(a)))
    full = advrob.Controller(a, rng.standard_normal((5, 2)), rng.standard_normal((1, 5)), np.zeros((1, 2)))
    p = sla.solve_discrete_lyapunov(a, full.B @ full.B.T)
    q = sla.solve_discrete_lyapunov(a.T, full.C.T @ full.C)
    hsv = np.sqrt(np.sort(np.linalg.eigvals(p @ q).real)[::-1])
    for order in (1, 3):
        red = balanced_truncation(full, order)
        worst = 0.0
        for w in np.linspace(0, np.pi, 400):
            z = np.exp(1j * w)
            g = full.C @ np.linalg.solve(z * np.eye(5) - a, full.B)
            gr = red.C @ np.linalg.solve(z * np.eye(order) - red.A, red.B)
            worst = max(worst, np.linalg.norm(g - gr, 2))
        assert worst <= 2 * hsv[order:].sum() * (1 + 1e-9)


@pytest.mark.parametrize("kwargs, argument", [
    ({"order": 3}, "order"), ({"order": 1.0}, "order"), ({"structure": "lead"}, "structure"),
    ({"order": 1, "structure": "pid"}, "structure"), ({"objective": "h2"}, "objective"),
])
def test_bad_arguments_are_named(of, kwargs, argument):
    with pytest.raises(InvalidArgumentError) as err:
        advrob.tune(of, EPS, **kwargs)
    assert err.value.details["argument"] == argument


def test_pid_needs_a_siso_loop(sf):
    with pytest.raises(InvalidArgumentError, match="SISO"):
        advrob.tune(sf, EPS, structure="pid")


def test_the_compiled_objective_is_advrob_jax_adversarial_cost_and_its_gradient(of):
    import jax
    import jax.numpy as jnp

    import advrob.jax as aj
    from advrob.tuning import objectives

    jax.config.update("jax_enable_x64", True)  # tune does this itself; objectives.make does not
    s = fixed_order(1, 1, 1)
    theta = s.project(balanced_truncation(advrob.robust_controller(of, EPS).controller, 1))
    value, grad = objectives.make(of, EPS, s, "adversarial", None, None).smooth(theta, 0.0)
    eager_value, eager_grad = jax.value_and_grad(lambda t: aj.adversarial_cost(of, s.matrices(t), EPS))(jnp.asarray(theta))
    assert value == pytest.approx(advrob.adversarial_cost(of, s.controller(theta), EPS), rel=1e-10)
    assert value == pytest.approx(float(eager_value), rel=1e-12)
    np.testing.assert_allclose(grad, np.asarray(eager_grad), rtol=1e-9)


def numpy_closed_loop(plant, k):
    """The loop x+ = A x + B2 u, y = C2 x, x^k+ = Ak x^k + Bk y, u = Ck x^k + Dk y, formed here."""
    a, b2, c2 = plant.A, plant.B2, plant.C2
    return np.block([[a + b2 @ k.D @ c2, b2 @ k.C], [k.B @ c2, k.A]])


def lapack_lqr_gain(plant):
    q, r, s = plant.C1.T @ plant.C1, plant.D12.T @ plant.D12, plant.C1.T @ plant.D12
    p = sla.solve_discrete_are(plant.A, plant.B2, q, r, s=s)
    return -np.linalg.solve(r + plant.B2.T @ p @ plant.B2, plant.B2.T @ p @ plant.A + s.T)


@pytest.mark.parametrize("name", ["cartpole", "integrator"])
@pytest.mark.parametrize("weight", [1.0, 0.1])
def test_the_reduced_order_observer_start_is_stabilizing_and_built_on_the_lqr_gain(name, weight):
    plant = advrob.examples.cartpole(l0=0.7) if name == "cartpole" else advrob.examples.integrator("output_feedback", 0.5)
    k = advrob.tuning.reduced_observer(plant, weight)
    assert k.order == plant.nx - plant.ny
    eig = np.linalg.eigvals(numpy_closed_loop(plant, k))
    assert max(abs(eig)) < 1
    # Separation: the loop's spectrum contains that of A + B2 F, F from LAPACK's DARE.
    for lam in np.linalg.eigvals(plant.A + plant.B2 @ lapack_lqr_gain(plant)):
        assert min(abs(eig - lam)) <= 1e-6 * max(1.0, abs(lam)), (lam, eig)


def test_cartpole_below_full_order_tunes_from_the_observer_start():
    plant = advrob.examples.cartpole(l0=0.7)
    start = advrob.tuning.reduced_observer(plant, 0.1)
    res = advrob.tune(plant, EPS, order=3, start=start, maxiter=30)
    k = res.controller
    assert k.order == 3 and max(abs(np.linalg.eigvals(numpy_closed_loop(plant, k)))) < 1
    ac = advrob.adversarial_cost(plant, k, EPS)
    assert np.isfinite(ac) and ac == pytest.approx(res.adversarial_cost, rel=1e-12)
    assert ac <= advrob.adversarial_cost(plant, start, EPS)


def test_cartpole_order_one_is_refused_saying_what_was_tried():
    with pytest.raises(NoSolutionError, match="no stabilizing order 1 controller found") as err:
        advrob.tune(advrob.examples.cartpole(l0=0.7), EPS, order=1, n_random=0)
    tried = err.value.details["tried"]
    assert any(t.startswith("reduced-order observer") and "stabilization search reached spectral radius" in t
               for t in tried), tried
    assert "Nelder-Mead" in str(err.value)


def test_the_stabilization_search_moves_a_random_draw_into_the_stabilizing_set(of):
    from advrob.tuning import stabilize

    s = fixed_order(1, 1, 1)
    theta = np.array([1.5, 1.0, 1.0, 1.0])
    assert max(abs(np.linalg.eigvals(numpy_closed_loop(of, s.controller(theta))))) > 1
    found = stabilize.stabilize(of, s, theta)
    radius = max(abs(np.linalg.eigvals(numpy_closed_loop(of, s.controller(found.theta)))))
    assert found.stable and radius == pytest.approx(found.radius, rel=1e-12) and radius <= stabilize.TARGET_RADIUS
    a = np.random.default_rng(1).standard_normal((5, 5))
    rho = max(abs(np.linalg.eigvals(a)))
    bounds = [np.exp(stabilize.log_power_norm(a, m)) for m in stabilize.POWERS]
    assert all(b >= rho * (1 - 1e-12) for b in bounds) and bounds[-1] <= rho * 1.01


def lead(xp):
    """k (z - z0) / (z - p) with the pole p = -exp(theta[0]) < 0, as (A, B, C, D) in module ``xp``."""
    def fn(t):
        p = -xp.exp(t[0])
        return {"A": xp.reshape(p, (1, 1)), "B": xp.ones((1, 1)), "C": xp.reshape(t[2] * (p - t[1]), (1, 1)),
                "D": xp.reshape(t[2], (1, 1))}
    return fn


def lead_jacobian(t):
    p = -np.exp(t[0])  # dp/dt0 = p
    return np.array([[p, 0.0, 0.0], [0.0, 0.0, 0.0], [t[2] * p, -t[2], p - t[1]], [0.0, 0.0, 1.0]])


def test_a_parametrization_with_its_own_jacobian_matches_the_jax_one(of):
    import jax.numpy as jnp

    bt = balanced_truncation(advrob.robust_controller(of, EPS).controller, 1)
    a, b, c, d = (float(m[0, 0]) for m in (bt.A, bt.B, bt.C, bt.D))
    theta0 = np.array([np.log(-a), a - c * b / d, d])  # the same transfer function as bt
    mine = advrob.tune(of, EPS, structure=advrob.tuning.Parametrization(lead(np), lead_jacobian, 3), start=theta0)
    pair = advrob.tune(of, EPS, structure=(lead(np), lead_jacobian), size=3, start=theta0)
    ref = advrob.tune(of, EPS, structure=lead(jnp), size=3, start=theta0)
    assert mine.start_value == pytest.approx(advrob.adversarial_cost(of, bt, EPS), rel=1e-9)
    for res in (mine, pair):
        assert res.adversarial_cost == pytest.approx(ref.adversarial_cost, rel=1e-8)
        np.testing.assert_allclose(res.theta, ref.theta, rtol=1e-8, atol=1e-8)
    assert mine.adversarial_cost < mine.start_value


@pytest.mark.parametrize("jacobian, fn", [
    (lambda t: np.zeros((3, 3)), lead(np)), (lambda t: np.zeros((4,)), lead(np)),
    (lead_jacobian, lambda t: (np.zeros((1, 1)), np.zeros((1, 2)), np.zeros((1, 1)), np.zeros((1, 1)))),
])
def test_wrong_jacobian_or_matrix_shapes_name_the_structure(of, jacobian, fn):
    with pytest.raises(InvalidArgumentError, match="argument `structure`") as err:
        advrob.tune(of, EPS, structure=advrob.tuning.Parametrization(fn, jacobian, 3), start=[-2.0, 0.5, -1.0])
    assert err.value.details["argument"] == "structure"


def test_a_stationary_start_is_kept_not_dropped():
    # On the cart-pole (D21 = 0) Algorithm 2's design is stationary at full order: its run ends
    # at its own cost up to rounding, and tune returns it instead of refusing it.
    plant = advrob.examples.cartpole(l0=0.7)
    alg2 = advrob.robust_controller(plant, EPS).controller
    res = advrob.tune(plant, EPS, order=4, start=alg2, maxiter=5)
    ac_alg2 = advrob.adversarial_cost(plant, alg2, EPS)
    assert advrob.adversarial_cost(plant, res.controller, EPS) <= ac_alg2
    assert res.value <= res.start_value == pytest.approx(ac_alg2, rel=1e-12)
    # Said, not hidden: the result is the start, unless a run lowered it.
    assert res.improved == (res.value < res.start_value)
    assert res.improved or res.runs[[r.start for r in res.runs].index(res.start)].stop.endswith("start kept")


def test_no_static_gain_stabilizes_the_cartpole_on_a_fine_scan():
    # What tune's NoSolutionError at order 0 on the cart-pole says, checked without advrob:
    # A + B2 k C2 over |k| from 1e-4 to 1e6, both signs (the minimum is 1.0945 near k = 3.66).
    p = advrob.examples.cartpole(l0=0.7)
    gains = np.concatenate([-np.logspace(-4, 6, 4000), np.logspace(-4, 6, 4000)])
    radii = [max(abs(np.linalg.eigvals(p.A + k * p.B2 @ p.C2))) for k in gains]
    assert min(radii) > 1.09
    with pytest.raises(NoSolutionError, match="no stabilizing static controller"):
        advrob.tune(p, EPS, order=0, n_random=0)
