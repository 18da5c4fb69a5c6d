"""Derivatives of the costs and designs (``advrob.sensitivity``) against central finite
differences of the forward evaluations (which share nothing with the adjoint formulas), reverse
mode against forward mode through the Frobenius pairing, and the typed failures.

Each function is checked on 100 seeded random problems. A finite difference is compared with
the derivative relative to the scale ``|grad| |t|`` of the directional derivative (the
derivative along a random unit direction can be near zero by chance).
"""

from __future__ import annotations

from typing import Callable, Dict, Tuple

import numpy as np
import pytest

import advrob
from advrob import sensitivity as sens
from advrob.errors import InvalidArgumentError, NotDifferentiableError, NotStableError, ShapeError

PF, CF = sens.PLANT_FIELDS, sens.CONTROLLER_FIELDS
N_PROBLEMS = 100
FD_RTOL = 1e-6


def _radius(a: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(a)))) if a.size else 0.0


def _scaled(rng: np.random.Generator, n: int, rho: float) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return rho * a / max(_radius(a), 1e-12)


def _random_loop(seed: int) -> Tuple[advrob.Plant, advrob.Controller]:
    """An output-feedback plant and a dynamic controller whose closed loop is stable (radius < 0.9)."""
    rng = np.random.default_rng(seed)
    nx, nu, ny, nw, nd, nz, nk = (int(rng.integers(1, 4)) for _ in range(7))
    while True:
        m = {
            "A": _scaled(rng, nx, 0.8), "B0": rng.standard_normal((nx, nw)), "B1": rng.standard_normal((nx, nd)),
            "B2": rng.standard_normal((nx, nu)), "C1": rng.standard_normal((nz, nx)),
            "D12": rng.standard_normal((nz, nu)), "C2": rng.standard_normal((ny, nx)),
            "D20": 0.5 * rng.standard_normal((ny, nw)), "D21": 0.5 * rng.standard_normal((ny, nd)),
        }
        k = advrob.Controller(_scaled(rng, nk, 0.5), 0.3 * rng.standard_normal((nk, ny)),
                              0.3 * rng.standard_normal((nu, nk)), 0.3 * rng.standard_normal((nu, ny)))
        p = advrob.Plant(**m)
        if _radius(advrob.closed_loop(p, k).A) < 0.9:
            return p, k


def _state_feedback(seed: int) -> advrob.Plant:
    """A state-feedback plant with ``C1'D12 = 0`` (``C1 = [Cq; 0]``, ``D12 = [0; Rh]``)."""
    rng = np.random.default_rng(seed)
    nx, nu, nw, nd = (int(rng.integers(1, 4)) for _ in range(4))
    cq = rng.standard_normal((nx, nx))
    rh = np.eye(nu) + 0.3 * rng.standard_normal((nu, nu))
    return advrob.Plant.state_feedback(
        _scaled(rng, nx, 1.2), rng.standard_normal((nx, nw)), 0.5 * rng.standard_normal((nx, nd)),
        rng.standard_normal((nx, nu)), cq.T @ cq + 0.1 * np.eye(nx), rh.T @ rh,
    )


def _direction(rng: np.random.Generator, obj: object, fields: Tuple[str, ...], only=None) -> Dict[str, np.ndarray]:
    keep = fields if only is None else only
    return {f: rng.standard_normal(getattr(obj, f).shape) for f in fields if f in keep}


def _moved_plant(p: advrob.Plant, t: Dict[str, np.ndarray], h: float) -> advrob.Plant:
    return advrob.Plant(**{f: getattr(p, f) + h * t.get(f, 0.0) for f in PF})


def _moved_controller(k: advrob.Controller, t: Dict[str, np.ndarray], h: float) -> advrob.Controller:
    return advrob.Controller(*(getattr(k, f) + h * t.get(f, 0.0) for f in CF))


def _pair(u: Dict[str, np.ndarray], v: Dict[str, np.ndarray]) -> float:
    return float(sum(np.sum(u[f] * v[f]) for f in v))


def _norm(*duals: Dict[str, np.ndarray]) -> float:
    return float(np.sqrt(sum(np.sum(m**2) for d in duals for m in d.values())))


def _central(f: Callable[[float], float], h: float) -> float:
    return (f(h) - f(-h)) / (2 * h)


def _assert_close(fd: float, derivative: float, scale: float, what: str) -> None:
    assert abs(fd - derivative) <= FD_RTOL * scale, f"{what}: fd {fd!r} vs derivative {derivative!r} (scale {scale:.3e})"


@pytest.mark.parametrize("seed", range(N_PROBLEMS))
def test_nominal_cost_derivatives_match_finite_differences(seed: int) -> None:
    p, k = _random_loop(seed)
    rng = np.random.default_rng(10_000 + seed)
    tp, tk = _direction(rng, p, PF), _direction(rng, k, CF)
    value, d = sens.nominal_cost_jvp(p, k, dplant=tp, dcontroller=tk)
    g = sens.nominal_cost_vjp(p, k)
    assert value == pytest.approx(advrob.nominal_cost(p, k), rel=1e-12)
    fd = _central(lambda h: advrob.nominal_cost(_moved_plant(p, tp, h), _moved_controller(k, tk, h)), 1e-6)
    scale = _norm(g.plant, g.controller) * _norm(tp, tk)
    _assert_close(fd, d, scale, "jvp")
    _assert_close(d, _pair(g.plant, tp) + _pair(g.controller, tk), 1e-4 * scale, "vjp pairing")


def _soft_level(p: advrob.Plant, k: advrob.Controller) -> float:
    return 1.3 * advrob.hinf_norm(p, k)


@pytest.mark.parametrize("seed", range(N_PROBLEMS))
def test_soft_cost_derivatives_match_finite_differences(seed: int) -> None:
    p, k = _random_loop(seed)
    gamma = _soft_level(p, k)
    rng = np.random.default_rng(20_000 + seed)
    tp, tk, tg = _direction(rng, p, PF), _direction(rng, k, CF), float(rng.standard_normal())
    j = sens.soft_cost_jvp(p, k, gamma, dplant=tp, dcontroller=tk, dgamma=tg)
    ref = advrob.soft_cost(p, k, gamma)
    assert (j.cost, j.power) == (pytest.approx(ref.cost, rel=1e-10), pytest.approx(ref.power, rel=1e-10))

    def soft(h: float) -> advrob.SoftCost:
        return advrob.soft_cost(_moved_plant(p, tp, h), _moved_controller(k, tk, h), gamma + h * tg)

    h = 1e-6
    plus, minus = soft(h), soft(-h)
    fd_cost, fd_power = (plus.cost - minus.cost) / (2 * h), (plus.power - minus.power) / (2 * h)
    t_norm = np.sqrt(_norm(tp, tk) ** 2 + tg**2)
    for bar, fd, d in ((( 1.0, 0.0), fd_cost, j.dcost), ((0.0, 1.0), fd_power, j.dpower)):
        g = sens.soft_cost_vjp(p, k, gamma, cost_bar=bar[0], power_bar=bar[1])
        scale = np.sqrt(_norm(g.plant, g.controller) ** 2 + g.gamma**2) * t_norm
        _assert_close(fd, d, scale, f"jvp {bar}")
        _assert_close(d, _pair(g.plant, tp) + _pair(g.controller, tk) + g.gamma * tg, 1e-4 * scale, f"vjp {bar}")


def _interior_budget(p: advrob.Plant, k: advrob.Controller) -> float:
    """A budget whose minimizing level is 1.5 times the H-infinity norm (not at the boundary)."""
    return advrob.soft_cost(p, k, 1.5 * advrob.hinf_norm(p, k)).power


@pytest.mark.parametrize("seed", range(N_PROBLEMS))
def test_adversarial_cost_derivatives_match_finite_differences(seed: int) -> None:
    p, k = _random_loop(seed)
    eps = _interior_budget(p, k)
    rng = np.random.default_rng(30_000 + seed)
    tp, tk, te = _direction(rng, p, PF), _direction(rng, k, CF), float(rng.standard_normal()) * eps
    value, d = sens.adversarial_cost_jvp(p, k, eps, dplant=tp, dcontroller=tk, deps=te)
    g = sens.adversarial_cost_vjp(p, k, eps)
    assert value == pytest.approx(advrob.adversarial_cost(p, k, eps, rel_tol=1e-12), rel=1e-10)
    fd = _central(lambda h: advrob.adversarial_cost(_moved_plant(p, tp, h), _moved_controller(k, tk, h),
                                                     eps + h * te, rel_tol=1e-12), 1e-5)
    scale = np.sqrt(_norm(g.plant, g.controller) ** 2 + g.eps**2) * np.sqrt(_norm(tp, tk) ** 2 + te**2)
    _assert_close(fd, d, scale, "jvp")
    _assert_close(d, _pair(g.plant, tp) + _pair(g.controller, tk) + g.eps * te, 1e-4 * scale, "vjp pairing")
    assert g.eps == pytest.approx(g.gamma**2, rel=1e-14)


def _structured_direction(rng: np.random.Generator, p: advrob.Plant) -> Dict[str, np.ndarray]:
    """A tangent that keeps the plant state feedback with ``C1'D12 = 0`` (Lemma 1's domain)."""
    nx, nu = p.A.shape[0], p.B2.shape[1]
    t = _direction(rng, p, PF, only=("A", "B0", "B1", "B2"))
    t["C1"] = np.vstack([rng.standard_normal((nx, nx)), np.zeros((nu, nx))])
    t["D12"] = np.vstack([np.zeros((nx, nu)), rng.standard_normal((nu, nu))])
    return t


def _lemma1_level(p: advrob.Plant) -> float:
    return 1.5 * advrob.gamma_min(p, rel_tol=1e-10)


@pytest.mark.parametrize("seed", range(N_PROBLEMS))
def test_lemma1_derivatives_match_finite_differences(seed: int) -> None:
    p = _state_feedback(seed)
    gamma = _lemma1_level(p)
    rng = np.random.default_rng(40_000 + seed)
    tp, tg = _structured_direction(rng, p), float(rng.standard_normal())
    j = sens.lemma1_jvp(p, gamma, dplant=tp, dgamma=tg)
    ref = advrob.lemma1(p, gamma)
    np.testing.assert_allclose(j.F, ref.F, rtol=1e-12, atol=1e-12 * np.abs(ref.F).max())

    def l1(h: float) -> advrob.Lemma1:
        return advrob.lemma1(_moved_plant(p, tp, h), gamma + h * tg)

    h = 1e-6
    plus, minus = l1(h), l1(-h)
    fb, eb = rng.standard_normal(ref.F.shape), rng.standard_normal(ref.E.shape)
    # One scalar output that weighs F, E and the cost: <fb, F> + <eb, E> + cost.
    fd = (np.sum(fb * (plus.F - minus.F)) + np.sum(eb * (plus.E - minus.E)) + plus.cost - minus.cost) / (2 * h)
    d = float(np.sum(fb * j.dF) + np.sum(eb * j.dE) + j.dcost)
    g = sens.lemma1_vjp(p, gamma, F_bar=fb, E_bar=eb, cost_bar=1.0)
    scale = np.sqrt(_norm(g.plant) ** 2 + g.gamma**2) * np.sqrt(_norm(tp) ** 2 + tg**2)
    _assert_close(fd, d, scale, "jvp")
    _assert_close(d, _pair(g.plant, tp) + g.gamma * tg, 1e-4 * scale, "vjp pairing")


def _robust_budget(p: advrob.Plant) -> Tuple[float, float]:
    """``(eps, gamma*)``: the power of Lemma 1's design at 1.5 gamma_min, met there."""
    g = _lemma1_level(p)
    f = advrob.lemma1(p, g).F
    return advrob.soft_cost(p, advrob.Controller.static(f), g).power, g


@pytest.mark.parametrize("seed", range(N_PROBLEMS))
def test_robust_design_derivatives_match_finite_differences(seed: int) -> None:
    p = _state_feedback(seed)
    eps, level = _robust_budget(p)
    rng = np.random.default_rng(50_000 + seed)
    tp, te = _structured_direction(rng, p), float(rng.standard_normal()) * eps
    j = sens.robust_design_jvp(p, eps, dplant=tp, deps=te)
    design = advrob.robust_controller(p, eps, rel_tol=1e-13)
    assert j.gamma == pytest.approx(level, rel=1e-9)
    np.testing.assert_allclose(j.F, design.controller.D, rtol=1e-7, atol=1e-9 * np.abs(j.F).max())
    fb = rng.standard_normal(j.F.shape)
    g = sens.robust_design_vjp(p, eps, gamma_bar=1.0, F_bar=fb)

    def weighed(h: float) -> float:
        d = advrob.robust_controller(_moved_plant(p, tp, h), eps + h * te, rel_tol=1e-13)
        return d.gamma + float(np.sum(fb * d.controller.D))

    fd = _central(weighed, 1e-5)
    d = j.dgamma + float(np.sum(fb * j.dF))
    scale = np.sqrt(_norm(g.plant) ** 2 + g.eps**2) * np.sqrt(_norm(tp) ** 2 + te**2)
    _assert_close(fd, d, scale, "jvp")
    _assert_close(d, _pair(g.plant, tp) + g.eps * te, 1e-4 * scale, "vjp pairing")


def test_nominal_gradient_agrees_with_the_jax_composition() -> None:
    """A different implementation: advrob.jax differentiates its own closed loop and Stein solve."""
    jax = pytest.importorskip("jax")
    jax.config.update("jax_enable_x64", True)
    import advrob.jax as aj

    for seed in range(5):
        p, k = _random_loop(seed)
        gp, gk = jax.grad(aj.nominal_cost, argnums=(0, 1))({f: getattr(p, f) for f in PF},
                                                             {f: getattr(k, f) for f in CF})
        g = sens.nominal_cost_vjp(p, k)
        for f in PF:
            np.testing.assert_allclose(g.plant[f], np.asarray(gp[f]), rtol=1e-8, atol=1e-10)
        for f in CF:
            np.testing.assert_allclose(g.controller[f], np.asarray(gk[f]), rtol=1e-8, atol=1e-10)


def test_adversarial_cost_at_the_boundary_is_not_differentiable() -> None:
    # z = d through a static feedthrough only: the adversary's power stays 0 down to gamma = 1.
    p = advrob.Plant(A=[[0.5]], B0=[[1.0]], B1=[[0.0]], B2=[[0.0]], C1=[[0.0]], D12=[[1.0]], C2=[[0.0]],
                     D20=[[0.0]], D21=[[1.0]])
    k = advrob.Controller.static([[1.0]])
    ac = advrob.adversarial_cost_details(p, k, 0.1)
    assert ac.at_boundary
    with pytest.raises(NotDifferentiableError, match="smallest admissible level") as e:
        sens.adversarial_cost_vjp(p, k, 0.1)
    assert e.value.details["gamma"] == pytest.approx(ac.gamma, rel=1e-6)
    with pytest.raises(NotDifferentiableError):
        sens.adversarial_cost_jvp(p, k, 0.1, deps=1.0)


def test_adversarial_cost_at_zero_budget_is_not_differentiable() -> None:
    p, k = _random_loop(4)
    with pytest.raises(NotDifferentiableError, match="eps = 0"):
        sens.adversarial_cost_vjp(p, k, 0.0)


def test_robust_design_at_zero_budget_and_off_state_feedback_raise() -> None:
    p = _state_feedback(5)
    with pytest.raises(NotDifferentiableError, match="infinite"):
        sens.robust_design_vjp(p, 0.0)
    q, _ = _random_loop(5)
    with pytest.raises(InvalidArgumentError, match="state-feedback"):
        sens.robust_design_jvp(q, 0.1)


def test_unstable_loop_is_refused_not_differentiated() -> None:
    p = advrob.examples.integrator("state_feedback")
    k = advrob.Controller.static(np.zeros((p.B2.shape[1], p.A.shape[0])))  # the open loop: radius 1
    with pytest.raises(NotStableError):
        sens.nominal_cost_vjp(p, k)
    with pytest.raises(NotStableError):
        sens.soft_cost_jvp(p, k, 10.0, dgamma=1.0)


def test_soft_cost_below_the_norm_is_refused() -> None:
    p, k = _random_loop(6)
    with pytest.raises(advrob.errors.AdvrobError) as e:
        sens.soft_cost_vjp(p, k, 0.5 * advrob.hinf_norm(p, k))
    assert type(e.value).__name__ in {"NotAdmissibleError", "NoSolutionError"}


def test_bad_tangents_are_named() -> None:
    p, k = _random_loop(7)
    with pytest.raises(InvalidArgumentError, match="unknown fields \\['b0'\\]"):
        sens.nominal_cost_jvp(p, k, dplant={"b0": np.ones(1)})
    with pytest.raises(ShapeError, match="dB0"):
        sens.nominal_cost_jvp(p, k, dplant={"B0": np.ones((7, 7))})
    with pytest.raises(advrob.errors.NonFiniteError, match="dD"):
        sens.nominal_cost_jvp(p, k, dcontroller={"D": np.full(k.D.shape, np.nan)})
    with pytest.raises(InvalidArgumentError, match="cost_bar"):
        sens.nominal_cost_vjp(p, k, float("nan"))
    with pytest.raises(ShapeError, match="F_bar"):
        sens.lemma1_vjp(_state_feedback(1), 10.0, F_bar=np.ones((5, 5)))



def _units(nx: int, spread: float) -> Tuple[np.ndarray, np.ndarray]:
    t = np.diag(10.0 ** np.linspace(-spread / 2, spread / 2, nx))
    return t, np.diag(1 / np.diag(t))


def _in_units(m: Dict[str, np.ndarray], t: np.ndarray, ti: np.ndarray) -> Dict[str, np.ndarray]:
    """Plant fields (or their tangents) in the states x' = T x: A -> T A T^-1, B -> T B, C -> C T^-1."""
    left = {"A", "B0", "B1", "B2"}
    right = {"A", "C1", "C2"}
    return {f: (t if f in left else np.eye(v.shape[0])) @ v @ (ti if f in right else np.eye(v.shape[1]))
            for f, v in m.items()}


def _plant_fields(p: advrob.Plant) -> Dict[str, np.ndarray]:
    return {f: getattr(p, f) for f in PF}


def _richardson(f: Callable[[float], float], h: float) -> float:
    """Central difference extrapolated to order h^4 (loops near instability curve sharply)."""
    return (4 * _central(f, h / 2) - _central(f, h)) / 3


def _hard_problem(kind: str, seed: int):
    """``(plant, controller, plant tangent, controller tangent)`` of one hard kind."""
    p, k = _random_loop(seed)
    rng = np.random.default_rng(60_000 + seed)
    tp, tk = _direction(rng, p, PF), _direction(rng, k, CF)
    if kind == "loop radius 0.995":
        # A scaled so that the closed loop's radius is 0.995 (bisection on the scale).
        lo, hi = 0.0, 1.0
        while _radius(advrob.closed_loop(advrob.Plant(**{**_plant_fields(p), "A": hi * p.A}), k).A) < 0.995:
            lo, hi = hi, 2 * hi
        for _ in range(60):
            mid = (lo + hi) / 2
            q = advrob.Plant(**{**_plant_fields(p), "A": mid * p.A})
            lo, hi = (mid, hi) if _radius(advrob.closed_loop(q, k).A) < 0.995 else (lo, mid)
        return advrob.Plant(**{**_plant_fields(p), "A": lo * p.A}), k, tp, tk
    t, ti = _units(p.A.shape[0], 6.0)
    return advrob.Plant(**_in_units(_plant_fields(p), t, ti)), k, _in_units(tp, t, ti), tk


HARD_KINDS = ("loop radius 0.995", "states in units over 6 decades")


@pytest.mark.parametrize("kind", HARD_KINDS)
@pytest.mark.parametrize("seed", range(20))
def test_cost_derivatives_on_hard_loops(kind: str, seed: int) -> None:
    """Badly scaled states and loops near instability: NC and (J, power) against central differences."""
    p, k, tp, tk = _hard_problem(kind, seed)
    h = 1e-6

    def moved(s: float) -> Tuple[advrob.Plant, advrob.Controller]:
        return _moved_plant(p, tp, s), _moved_controller(k, tk, s)

    _, d = sens.nominal_cost_jvp(p, k, dplant=tp, dcontroller=tk)
    g = sens.nominal_cost_vjp(p, k)
    scale = _norm(g.plant, g.controller) * _norm(tp, tk)
    _assert_close(_richardson(lambda s: advrob.nominal_cost(*moved(s)), h), d, scale, f"NC, {kind}")
    _assert_close(d, _pair(g.plant, tp) + _pair(g.controller, tk), 1e-4 * scale, f"NC pairing, {kind}")
    gamma = 1.05 * advrob.hinf_norm(p, k)
    j = sens.soft_cost_jvp(p, k, gamma, dplant=tp, dcontroller=tk)
    for bar, field, d in (((1.0, 0.0), "cost", j.dcost), ((0.0, 1.0), "power", j.dpower)):
        gs = sens.soft_cost_vjp(p, k, gamma, cost_bar=bar[0], power_bar=bar[1])
        scale = _norm(gs.plant, gs.controller) * _norm(tp, tk)
        fd = _richardson(lambda s, field=field: getattr(advrob.soft_cost(*moved(s), gamma), field), h)
        _assert_close(fd, d, scale, f"{field}, {kind}")
        _assert_close(d, _pair(gs.plant, tp) + _pair(gs.controller, tk), 1e-4 * scale, f"{field} pairing, {kind}")
