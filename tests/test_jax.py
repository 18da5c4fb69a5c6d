"""advrob.jax: the verified solves inside JAX (grad, jacfwd, jit, vmap).

Independent checks: central differences of scipy's solvers (LAPACK), and ``jax.jacfwd`` of a
pure-JAX doubling iteration for the DARE (unrolled, differentiated by JAX itself), which shares
neither the core's solver nor the implicit-function derivative.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

jax = pytest.importorskip("jax")
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402

import advrob  # noqa: E402
import advrob.jax as aj  # noqa: E402
from advrob.errors import ArgumentTypeError, NoSolutionError  # noqa: E402


def problem(seed, n=3, m=2):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    a *= 1.2 / max(abs(np.linalg.eigvals(a)))
    c = rng.standard_normal((n, n))
    r = np.eye(m)
    s = 0.1 * rng.standard_normal((n, m))
    return a, rng.standard_normal((n, m)), c.T @ c + np.eye(n) + s @ s.T, r, s


def doubling_dare(a, b, q, r, s, steps=30):
    """The DARE by structure-preserving doubling in plain JAX (the reference for jacfwd)."""
    ri = jnp.linalg.inv(r)
    eye = jnp.eye(a.shape[0])

    def step(_, state):
        a0, g, h = state
        w = jnp.linalg.solve((eye + g @ h).T, a0.T).T  # A (I + G H)^-1
        return w @ a0, g + w @ g @ a0.T, h + a0.T @ h @ jnp.linalg.solve(eye + g @ h, a0)

    start = (a - b @ ri @ s.T, b @ ri @ b.T, q - s @ ri @ s.T)
    return jax.lax.fori_loop(0, steps, step, start)[2]


@pytest.mark.parametrize("seed", range(20))
def test_grad_matches_central_differences_of_scipy(seed):
    data = problem(seed)
    weight = np.random.default_rng(100 + seed).standard_normal((3, 3))
    f = lambda *d: jnp.sum(weight * aj.dare(*d))  # noqa: E731
    grads = jax.grad(f, argnums=(0, 1, 2, 3, 4))(*map(jnp.asarray, data))
    h = 1e-6
    for i, g in enumerate(grads):
        direction = np.random.default_rng(seed * 7 + i).standard_normal(data[i].shape)
        if i in (2, 3):
            direction = (direction + direction.T) / 2
        plus = [d + h * direction if j == i else d for j, d in enumerate(data)]
        minus = [d - h * direction if j == i else d for j, d in enumerate(data)]
        fd = np.sum(weight * (sla.solve_discrete_are(*plus[:4], s=plus[4]) - sla.solve_discrete_are(*minus[:4], s=minus[4]))) / (2 * h)
        got = float(np.vdot(np.asarray(g), direction))
        assert abs(got - fd) <= 1e-6 * max(abs(fd), 1e-3), (i, got, fd)


#: Compiled once for all seeds: JAX's own derivative of the unrolled doubling.
REFERENCE_JACOBIAN = jax.jit(jax.jacfwd(doubling_dare, argnums=(0, 1, 2, 3, 4)))


@pytest.mark.parametrize("seed", range(5))
def test_jacfwd_and_jacrev_match_jax_differentiating_a_pure_jax_doubling(seed):
    a, b, q, r, s = map(jnp.asarray, problem(seed, n=3, m=1))
    args = (0, 1, 2, 3, 4)
    ours_fwd = jax.jacfwd(aj.dare, argnums=args)(a, b, q, r, s)
    ours_rev = jax.jacrev(aj.dare, argnums=args)(a, b, q, r, s)
    ref = REFERENCE_JACOBIAN(a, b, q, r, s)
    assert np.allclose(doubling_dare(a, b, q, r, s), aj.dare(a, b, q, r, s), rtol=1e-10)
    for i, (fwd, rev, want) in enumerate(zip(ours_fwd, ours_rev, ref)):
        if i in (2, 3):  # the solver uses sym(Q), sym(R): so is the reference, for comparison
            want = (want + jnp.swapaxes(want, -1, -2)) / 2
        for got in (fwd, rev):
            err = np.linalg.norm(np.asarray(got) - np.asarray(want)) / np.linalg.norm(np.asarray(want))
            assert err < 1e-8, (i, err)


def test_gain_derivative_matches_the_numpy_interface():
    a, b, q, r, s = problem(3)
    da = np.random.default_rng(0).standard_normal(a.shape)
    _, dk = jax.jvp(lambda a: aj.dare_gain(a, b, q, r, s), (jnp.asarray(a),), (jnp.asarray(da),))
    ref = advrob.sensitivity.dare_jvp(a, b, q, r, s, dA=da).dgain
    np.testing.assert_allclose(dk, ref, rtol=1e-10)


def test_jit_gives_the_verified_solution():
    data = problem(4)
    x = jax.jit(aj.dare)(*data)
    np.testing.assert_array_equal(np.asarray(x), advrob.dare(*data[:4], S=data[4]).x)


def test_vmap_is_one_batch_call_into_the_core(monkeypatch):
    from advrob.jax import _callbacks

    calls = []
    original = _callbacks.dare_batch
    monkeypatch.setattr(_callbacks, "dare_batch", lambda *a, **k: calls.append(len(a[0])) or original(*a, **k))
    stack = [problem(10 + i) for i in range(6)]
    a = jnp.stack([p[0] for p in stack])
    _, b, q, r, s = stack[0]
    xs = jax.vmap(aj.dare, in_axes=(0, None, None, None, None))(a, b, q, r, s)
    assert calls == [6]
    for i, p in enumerate(stack):
        np.testing.assert_array_equal(np.asarray(xs[i]), advrob.dare(p[0], b, q, r, S=s).x)
    # Gradients under vmap too: per-problem grads equal one-at-a-time grads.
    g = jax.vmap(jax.grad(lambda a: jnp.trace(aj.dare(a, b, q, r, s))))(a)
    for i in range(6):
        np.testing.assert_allclose(g[i], jax.grad(lambda a: jnp.trace(aj.dare(a, b, q, r, s)))(a[i]), rtol=1e-12)


def test_game_gradient_matches_central_differences():
    a, b, q = np.array([[0.5]]), np.array([[1.0, 1.0]]), np.eye(1)
    r = np.diag([-9.0, 1.0])  # the maximizer's input first, gamma = 3
    g = jax.grad(lambda a: aj.dare(a, b, q, r, maximizer_inputs=1)[0, 0])(jnp.asarray(a))
    h = 1e-6
    fd = (sla.solve_discrete_are(a + h, b, q, r) - sla.solve_discrete_are(a - h, b, q, r))[0, 0] / (2 * h)
    assert abs(float(g[0, 0]) - fd) <= 1e-6 * abs(fd)


@pytest.mark.parametrize("seed", range(10))
def test_dlyap_grad_matches_central_differences_of_scipy(seed):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((4, 4))
    a *= 0.9 / max(abs(np.linalg.eigvals(a)))
    w = np.eye(4) + 0.1 * np.ones((4, 4))
    weight = rng.standard_normal((4, 4))
    ga, gw = jax.grad(lambda a, w: jnp.sum(weight * aj.dlyap(a, w)), argnums=(0, 1))(jnp.asarray(a), jnp.asarray(w))
    da, dw = rng.standard_normal((4, 4)), rng.standard_normal((4, 4))
    h = 1e-6
    fd = np.sum(weight * (sla.solve_discrete_lyapunov(a + h * da, w + h * dw) - sla.solve_discrete_lyapunov(a - h * da, w - h * dw))) / (2 * h)
    got = float(np.vdot(ga, da) + np.vdot(gw, dw))
    assert abs(got - fd) <= 1e-6 * abs(fd)


def test_float32_is_refused_naming_the_argument():
    with pytest.raises(ArgumentTypeError, match="`A`.*float32.*jax_enable_x64"):
        aj.dare(jnp.eye(2, dtype=jnp.float32), jnp.eye(2), jnp.eye(2), jnp.eye(2))


def test_failures_are_typed_eagerly_and_named_under_jit():
    a, b = np.diag([2.0, 0.5]), np.array([[0.0], [1.0]])  # an unstabilizable mode
    with pytest.raises(NoSolutionError):
        aj.dare(a, b, np.eye(2), np.eye(1))
    with pytest.raises(Exception, match="NoSolutionError|no stabilizing solution") as info:
        jax.block_until_ready(jax.jit(aj.dare)(a, b, np.eye(2), np.eye(1)))
    assert "nan" not in str(info.value).lower()[:40]


# ---- costs --------------------------------------------------------------------------------

from advrob.errors import NotDifferentiableError  # noqa: E402

PLANT_FIELDS = ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21")


def plant_dict(plant):
    return {f: jnp.asarray(getattr(plant, f)) for f in PLANT_FIELDS}


def static(d):
    d = jnp.asarray(d)
    return {"A": jnp.zeros((0, 0)), "B": jnp.zeros((0, d.shape[1])), "C": jnp.zeros((d.shape[0], 0)), "D": jnp.asarray(d)}


def fd_directional(f, x, direction, h=1e-6):
    return (f(x + h * direction) - f(x - h * direction)) / (2 * h)


def test_nominal_cost_gradient_is_zero_at_the_lqr_gain_and_matches_differences_elsewhere():
    plant = advrob.examples.integrator("state_feedback", rho=0.5)
    f_lqr = np.asarray(advrob.lqr(plant).D)
    grad = jax.grad(lambda d: aj.nominal_cost(plant, static(d)))(jnp.asarray(f_lqr))
    scale = np.linalg.norm(jax.grad(lambda d: aj.nominal_cost(plant, static(d)))(jnp.asarray(0.8 * f_lqr)))
    assert np.linalg.norm(grad) <= 1e-7 * scale, (grad, scale)
    direction = np.random.default_rng(0).standard_normal(f_lqr.shape)
    at = 0.8 * f_lqr
    g = jax.grad(lambda d: aj.nominal_cost(plant, static(d)))(jnp.asarray(at))
    fd = fd_directional(lambda d: advrob.nominal_cost(plant, advrob.Controller.static(d)), at, direction)
    assert abs(float(np.vdot(g, direction)) - fd) <= 1e-6 * abs(fd)


def test_nominal_cost_gradient_in_the_plant_comes_back_as_a_dict_of_its_fields():
    plant = advrob.examples.integrator("output_feedback", rho=0.7)
    ctrl = advrob.lqg(plant)
    k = {f: jnp.asarray(getattr(ctrl, f)) for f in ("A", "B", "C", "D")}
    grads = jax.grad(aj.nominal_cost)(plant_dict(plant), k)
    assert set(grads) == set(PLANT_FIELDS)
    direction = np.random.default_rng(1).standard_normal(plant.A.shape)
    fields = {f: np.asarray(getattr(plant, f)) for f in PLANT_FIELDS}
    fd = fd_directional(lambda a: advrob.nominal_cost(advrob.Plant(**{**fields, "A": a}), ctrl), fields["A"], direction)
    assert abs(float(np.vdot(grads["A"], direction)) - fd) <= 1e-6 * abs(fd)
    assert abs(float(aj.nominal_cost(plant, ctrl)) - advrob.nominal_cost(plant, ctrl)) <= 1e-10 * advrob.nominal_cost(plant, ctrl)


def test_soft_cost_and_power_derivatives_in_gamma_and_the_controller():
    plant = advrob.examples.integrator("state_feedback", rho=0.5)
    f0 = np.asarray(advrob.lqr(plant).D)
    gamma = 1.5 * advrob.hinf_norm(plant, advrob.Controller.static(f0))
    cost_g, power_g = jax.jacfwd(lambda g: aj.soft_cost(plant, static(f0), g))(jnp.asarray(gamma))
    ref = lambda g: advrob.soft_cost(plant, advrob.Controller.static(f0), g)  # noqa: E731
    h = 1e-6
    assert abs(float(cost_g) - (ref(gamma + h).cost - ref(gamma - h).cost) / (2 * h)) <= 1e-6 * abs(float(cost_g))
    assert abs(float(power_g) - (ref(gamma + h).power - ref(gamma - h).power) / (2 * h)) <= 1e-6 * abs(float(power_g))
    # dJ/dgamma = -2 gamma p_gamma: the envelope theorem of the inner maximization.
    assert abs(float(cost_g) + 2 * gamma * ref(gamma).power) <= 1e-8 * abs(float(cost_g))
    direction = np.random.default_rng(2).standard_normal(f0.shape)
    g = jax.grad(lambda d: aj.soft_cost(plant, static(d), gamma)[1])(jnp.asarray(f0))
    fd = fd_directional(lambda d: advrob.soft_cost(plant, advrob.Controller.static(d), gamma).power, f0, direction)
    assert abs(float(np.vdot(g, direction)) - fd) <= 1e-6 * abs(fd)


def test_adversarial_cost_gradient_by_the_envelope_theorem():
    plant = advrob.examples.integrator("state_feedback", rho=0.5)
    f0 = np.asarray(advrob.lqr(plant).D)
    eps = 0.1
    g_d, g_eps = jax.grad(lambda d, e: aj.adversarial_cost(plant, static(d), e), argnums=(0, 1))(jnp.asarray(f0), jnp.asarray(eps))
    details = advrob.adversarial_cost_details(plant, advrob.Controller.static(f0), eps, rel_tol=1e-12)
    assert abs(float(g_eps) - details.gamma**2) <= 1e-9 * details.gamma**2
    direction = np.random.default_rng(3).standard_normal(f0.shape)
    ac = lambda d: advrob.adversarial_cost(plant, advrob.Controller.static(d), eps, rel_tol=1e-12)  # noqa: E731
    fd = fd_directional(ac, f0, direction, h=1e-5)
    assert abs(float(np.vdot(g_d, direction)) - fd) <= 1e-6 * abs(fd)


def test_adversarial_cost_at_the_hinf_boundary_is_not_differentiable():
    # z = d through a static feedthrough only: the adversary's power stays 0 down to gamma = 1.
    plant = advrob.Plant(A=[[0.5]], B0=[[1.0]], B1=[[0.0]], B2=[[0.0]], C1=[[0.0]], D12=[[1.0]], C2=[[0.0]],
                         D20=[[0.0]], D21=[[1.0]])
    assert advrob.adversarial_cost_details(plant, advrob.Controller.static([[1.0]]), 0.1).at_boundary
    with pytest.raises(NotDifferentiableError, match="boundary"):
        jax.grad(lambda d: aj.adversarial_cost(plant, static(d), 0.1))(jnp.ones((1, 1)))


def test_vmap_of_a_cost_over_plants_is_one_stein_batch_per_solve(monkeypatch):
    calls = []
    original = advrob._core.dlyap_batch
    monkeypatch.setattr(advrob._core, "dlyap_batch", lambda a, *rest: calls.append(len(a)) or original(a, *rest))
    plants = [advrob.examples.integrator("state_feedback", rho) for rho in np.linspace(0.3, 1.0, 8)]
    stacked = {f: jnp.stack([jnp.asarray(getattr(p, f)) for p in plants]) for f in PLANT_FIELDS}
    k = static(np.asarray(advrob.lqr(plants[0]).D))
    costs, grads = jax.vmap(jax.value_and_grad(aj.nominal_cost, argnums=1), in_axes=(0, None))(stacked, k)
    assert calls == [8, 8]  # the forward Stein solve and its transpose, each one batch of 8
    for i, p in enumerate(plants):
        assert abs(float(costs[i]) - advrob.nominal_cost(p, advrob.Controller.static(np.asarray(k["D"])))) <= 1e-10 * float(costs[i])
    one = jax.grad(aj.nominal_cost, argnums=1)(plants[3], k)
    np.testing.assert_allclose(grads["D"][3], one["D"], rtol=1e-12)


def test_the_policy_gradient_example_reaches_a_first_order_optimum():
    import pathlib
    import re
    import subprocess
    import sys

    script = pathlib.Path(__file__).resolve().parents[1] / "examples" / "policy_gradient.py"
    out = subprocess.run([sys.executable, str(script), "--plants", "200", "--steps", "60"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    start, end = map(float, re.search(r"gradient norm: (\S+) -> (\S+)", out.stdout).groups())
    assert end < 1e-4 * start, out.stdout


# ---- designs ------------------------------------------------------------------------------


def test_lemma1_gain_and_cost_derivatives_match_central_differences():
    plant = advrob.examples.integrator("state_feedback", rho=0.5)
    fields = {f: np.asarray(getattr(plant, f)) for f in PLANT_FIELDS}
    gamma = 5.0
    direction = np.random.default_rng(4).standard_normal(fields["A"].shape)

    def ref(a, g=gamma):
        lem = advrob.lemma1(advrob.Plant(**{**fields, "A": a}), g)
        return np.asarray(lem.F), lem.cost

    (df, _, dcost) = jax.jvp(lambda a: aj.lemma1({**plant_dict(plant), "A": a}, gamma), (jnp.asarray(fields["A"]),),
                             (jnp.asarray(direction),))[1]
    h = 1e-6
    (fp, cp), (fm, cm) = ref(fields["A"] + h * direction), ref(fields["A"] - h * direction)
    assert np.linalg.norm(np.asarray(df) - (fp - fm) / (2 * h)) <= 1e-6 * np.linalg.norm(df)
    assert abs(float(dcost) - (cp - cm) / (2 * h)) <= 1e-6 * abs(float(dcost))


def test_robust_gamma_derivatives_by_the_implicit_function_theorem():
    plant = advrob.examples.integrator("state_feedback", rho=0.5)
    fields = {f: np.asarray(getattr(plant, f)) for f in PLANT_FIELDS}
    eps = 0.05
    level = lambda a, e: advrob.robust_controller(advrob.Plant(**{**fields, "A": a}), e, rel_tol=1e-12).gamma  # noqa: E731
    g_a, g_eps = jax.grad(lambda a, e: aj.robust_gamma({**plant_dict(plant), "A": a}, e), argnums=(0, 1))(
        jnp.asarray(fields["A"]), jnp.asarray(eps))
    h = 1e-6
    fd_eps = (level(fields["A"], eps + h) - level(fields["A"], eps - h)) / (2 * h)
    assert abs(float(g_eps) - fd_eps) <= 1e-5 * abs(fd_eps), (float(g_eps), fd_eps)
    direction = np.random.default_rng(5).standard_normal(fields["A"].shape)
    fd_a = (level(fields["A"] + h * direction, eps) - level(fields["A"] - h * direction, eps)) / (2 * h)
    assert abs(float(np.vdot(g_a, direction)) - fd_a) <= 1e-5 * abs(fd_a), (float(np.vdot(g_a, direction)), fd_a)


def test_robust_gamma_at_eps_zero_is_not_differentiable():
    plant = advrob.examples.integrator("state_feedback", rho=0.5)
    with pytest.raises(NotDifferentiableError, match="infinite"):
        aj.robust_gamma(plant, 0.0)


# ---- the host callback ----------------------------------------------------------------------


def test_the_host_call_primitive_gives_what_pure_callback_gives(monkeypatch):
    from advrob.jax import _hostcall

    if not _hostcall.USE_PRIMITIVE:
        pytest.skip("this JAX lacks the lowering helper: host_call is jax.pure_callback")
    a, b, q, r, s = map(jnp.asarray, problem(6))
    stack = jnp.stack([a, 0.9 * a, 1.1 * a])

    def results():
        scalar = lambda a: jnp.sum(aj.dare(a, b, q, r, s) * q)  # noqa: E731
        return [
            jax.jit(jax.grad(scalar))(a), jax.jacfwd(aj.dare_gain)(a, b, q, r, s),
            jax.vmap(jax.grad(scalar))(stack), jax.jit(jax.grad(lambda a: jnp.sum(aj.dlyap(a / 2, q))))(a),
        ]

    fast = results()
    monkeypatch.setattr(_hostcall, "USE_PRIMITIVE", False)
    for got, want in zip(fast, results()):
        np.testing.assert_array_equal(np.asarray(got), np.asarray(want))


def test_maximizer_inputs_is_checked_at_trace_time_naming_it():
    from advrob.errors import InvalidArgumentError

    a, b, q, r, _ = problem(7)
    for run in (aj.dare, jax.jit(aj.dare, static_argnames="maximizer_inputs")):
        with pytest.raises(InvalidArgumentError, match="maximizer_inputs"):
            run(a, b, q, r, maximizer_inputs=3)
