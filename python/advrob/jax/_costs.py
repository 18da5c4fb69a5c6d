r"""The paper's costs of a closed loop as differentiable JAX functions (see :mod:`advrob.jax`).

The closed loop of a plant and an LTI controller :math:`x^k_+ = A_k x^k + B_k y`,
:math:`u = C_k x^k + D_k y` (the ``Controller`` convention) is formed in JAX, the same
equations as :func:`advrob.closed_loop`, and the costs are built on the verified solves of
:mod:`advrob.jax`, so every derivative goes through their Stein solves:

* nominal cost :math:`NC = \operatorname{tr}(C \Sigma C^\top) + \|D_0\|_F^2`,
  :math:`\Sigma = A \Sigma A^\top + B_0 B_0^\top`;
* soft cost at a level :math:`\gamma` (Lemma 1's game for a fixed controller): the game DARE
  :math:`P` with :math:`R = D_1^\top D_1 - \gamma^2 I`, the adversary
  :math:`d = K_x x + K_w w`, its cost and power;
* adversarial cost :math:`AC_\varepsilon = \min_\gamma J_\gamma + \gamma^2\varepsilon`, by the
  envelope theorem: the minimizing level :math:`\gamma^\star` is found by the core and held
  fixed, and :math:`\partial AC/\partial\theta = \partial J_{\gamma^\star}/\partial\theta`,
  :math:`\partial AC/\partial\varepsilon = \gamma^{\star 2}`.
"""

from __future__ import annotations

from typing import Any, Dict, Mapping, Sequence, Tuple

import jax
import jax.numpy as jnp
import numpy as np

from ..controller import Controller
from ..errors import ArgumentTypeError, NotDifferentiableError
from ..evaluation import adversarial_cost_details
from ..plant import Plant
from . import _callbacks
from ._solves import _dare, _float64, _stein

PLANT_FIELDS = ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21")
CONTROLLER_FIELDS = ("A", "B", "C", "D")
#: Relative tolerance of the level search behind the adversarial cost: the envelope gradient is
#: exact at the exact minimizer and off by about this relative amount at an approximate one.
AC_REL_TOL = 1e-12

#: A plant, controller or closed loop: its matrices by name.
Arrays = Dict[str, jax.Array]


def _fields(name: str, value: Any, fields: Sequence[str]) -> Arrays:
    """A plant or controller as a dict of float64 arrays (from a mapping or the advrob object)."""
    if isinstance(value, Mapping):
        missing = [f for f in fields if f not in value]
        if missing:
            raise ArgumentTypeError(f"argument `{name}` lacks {missing}", {"argument": name, "missing": missing})
        return {f: _float64(f"{name}[{f!r}]", value[f]) for f in fields}
    if isinstance(value, (Plant, Controller)):
        return {f: jnp.asarray(getattr(value, f)) for f in fields}
    raise ArgumentTypeError(
        f"argument `{name}` must be a mapping of {', '.join(fields)} or an advrob object, got {type(value).__name__}",
        {"argument": name, "type": type(value).__name__},
    )


def closed_loop(plant: Any, controller: Any) -> Arrays:
    r"""The closed-loop matrices ``A, B0, B1, C, D0, D1`` as JAX arrays (as :func:`advrob.closed_loop`).

    Parameters
    ----------
    plant : Plant or mapping
        The fields ``A, B0, B1, B2, C1, D12, C2, D20, D21``.
    controller : Controller or mapping
        The fields ``A, B, C, D`` (:math:`u = C_k x^k + D_k y`).

    Returns
    -------
    dict of jax.Array

    Raises
    ------
    ArgumentTypeError
        A field is missing or not float64.

    Examples
    --------
    >>> import jax, jax.numpy as jnp, advrob
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> p = advrob.examples.integrator("state_feedback")
    >>> cl = aj.closed_loop(p, advrob.lqr(p))
    >>> cl["A"].shape
    (2, 2)
    """
    p, k = _fields("plant", plant, PLANT_FIELDS), _fields("controller", controller, CONTROLLER_FIELDS)
    b2dk, d12dk = p["B2"] @ k["D"], p["D12"] @ k["D"]
    a = jnp.block([[p["A"] + b2dk @ p["C2"], p["B2"] @ k["C"]], [k["B"] @ p["C2"], k["A"]]])
    return {
        "A": a,
        "B0": jnp.vstack([p["B0"] + b2dk @ p["D20"], k["B"] @ p["D20"]]),
        "B1": jnp.vstack([p["B1"] + b2dk @ p["D21"], k["B"] @ p["D21"]]),
        "C": jnp.hstack([p["C1"] + d12dk @ p["C2"], p["D12"] @ k["C"]]),
        "D0": d12dk @ p["D20"],
        "D1": d12dk @ p["D21"],
    }


@_callbacks.reraise_typed
def nominal_cost(plant: Any, controller: Any) -> jax.Array:
    r"""Nominal cost :math:`NC = \operatorname{tr}(C\Sigma C^\top) + \|D_0\|_F^2` as a JAX function.

    :math:`\Sigma = A\Sigma A^\top + B_0B_0^\top` on the closed loop (certified stable).

    Parameters
    ----------
    plant : Plant or mapping
        Mapping of ``A, B0, ..., D21`` to float64 arrays (differentiable), or a ``Plant``.
    controller : Controller or mapping
        Mapping of ``A, B, C, D`` (differentiable), or a ``Controller``.

    Returns
    -------
    jax.Array, shape ()
        Equal to :func:`advrob.nominal_cost`; gradients come back as dicts of the same fields.

    Raises
    ------
    ArgumentTypeError
        A field is missing or not float64.
    NotStableError
        The closed loop is not certified stable.

    Examples
    --------
    >>> import jax, advrob
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> p = advrob.examples.integrator("state_feedback")
    >>> k = advrob.lqr(p)
    >>> round(float(aj.nominal_cost(p, k)), 10) == round(advrob.nominal_cost(p, k), 10)
    True
    """
    cl = closed_loop(plant, controller)
    sigma = _stein(cl["A"], cl["B0"] @ cl["B0"].T)
    nc: jax.Array = jnp.trace(cl["C"] @ sigma @ cl["C"].T) + jnp.sum(cl["D0"] ** 2)
    return nc


def _soft(cl: Arrays, gamma: jax.Array) -> Tuple[jax.Array, jax.Array]:
    """``(J_gamma, power)`` of a closed loop (the equations of :func:`soft_cost`)."""
    nd = cl["B1"].shape[1]
    c, d0, d1, b0, b1 = cl["C"], cl["D0"], cl["D1"], cl["B0"], cl["B1"]
    r = d1.T @ d1 - gamma**2 * jnp.eye(nd)
    p, gain = _dare(cl["A"], b1, c.T @ c, r, c.T @ d1, nd)
    kx = -gain
    phi = -(b1.T @ p @ b1 + r)
    gw = d1.T @ d0 + b1.T @ p @ b0
    kw = jnp.linalg.solve(phi, gw)
    a_adv, b_adv = cl["A"] + b1 @ kx, b0 + b1 @ kw
    sigma = _stein(a_adv, b_adv @ b_adv.T)
    cost = jnp.trace(d0.T @ d0 + b0.T @ p @ b0 + gw.T @ kw)
    power = jnp.sum(kw**2) + jnp.trace(kx @ sigma @ kx.T)
    return cost, power


@_callbacks.reraise_typed
def soft_cost(plant: Any, controller: Any, gamma: Any) -> Tuple[jax.Array, jax.Array]:
    r"""Soft cost :math:`J_\gamma` and the maximizing adversary's power, as JAX functions.

    .. math::

        J_\gamma = \lim \tfrac1T E \max_d \textstyle\sum_t |z_t|^2 - \gamma^2 |d_t|^2,

    from the closed loop's game DARE with :math:`R = D_1^\top D_1 - \gamma^2 I`,
    :math:`S = C^\top D_1` (the same equations as :func:`advrob.soft_cost`).

    Parameters
    ----------
    plant, controller
        As :func:`nominal_cost`.
    gamma : float or jax.Array
        The level, above the closed loop's H-infinity norm (differentiable).

    Returns
    -------
    (jax.Array, jax.Array)
        ``(cost, power)``.

    Raises
    ------
    ArgumentTypeError
        A field is missing or not float64.
    NotStableError
        The closed loop is not certified stable.
    NoSolutionError, NotAdmissibleError
        ``gamma`` is at or below the H-infinity norm.

    Examples
    --------
    >>> import jax, advrob
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> p = advrob.examples.integrator("state_feedback")
    >>> k = advrob.lqr(p)
    >>> cost, power = aj.soft_cost(p, k, 5.0)
    >>> abs(float(cost) - advrob.soft_cost(p, k, 5.0).cost) < 1e-9 * float(cost)
    True
    """
    return _soft(closed_loop(plant, controller), _float64("gamma", gamma))


def _optimal_level(cl_numpy: Tuple[np.ndarray, ...], eps: float) -> Tuple[np.float64, np.float64, np.bool_]:
    """``(gamma*, power, at_boundary)`` of ``min_gamma J_gamma + gamma^2 eps`` by the core."""
    a, b0, b1, c, d0, d1 = (np.asarray(m, dtype=np.float64) for m in cl_numpy)
    n, nz = a.shape[0], c.shape[0]
    # The closed loop as a plant whose static controller u = y (D_k = I) adds nothing but the
    # feedthroughs: B2 = 0, C2 = 0, D12 = I, D20 = D0, D21 = D1 give back (A, B0, B1, C, D0, D1).
    plant = Plant(A=a, B0=b0, B1=b1, B2=np.zeros((n, nz)), C1=c, D12=np.eye(nz),
                  C2=np.zeros((nz, n)), D20=d0, D21=d1)
    k = Controller.static(np.eye(nz))
    ac = adversarial_cost_details(plant, k, float(eps), rel_tol=AC_REL_TOL)
    return np.float64(ac.gamma), np.float64(ac.power), np.bool_(ac.at_boundary)


@_callbacks.reraise_typed
def adversarial_cost(plant: Any, controller: Any, eps: Any) -> jax.Array:
    r"""Hard adversarial cost :math:`AC_\varepsilon = \min_\gamma J_\gamma + \gamma^2\varepsilon` as a JAX function.

    The minimizing level :math:`\gamma^\star` (power :math:`p_{\gamma^\star} = \varepsilon`) is
    found by the core to relative tolerance ``AC_REL_TOL`` and held fixed; by the envelope
    theorem the gradient is that of :math:`J_{\gamma^\star} + \gamma^{\star2}\varepsilon` at fixed
    :math:`\gamma^\star`. Evaluated eagerly (not under ``jit``: the level decides whether a
    derivative exists).

    Parameters
    ----------
    plant, controller
        As :func:`nominal_cost`.
    eps : float
        The budget :math:`\varepsilon > 0` (differentiable: :math:`\partial AC/\partial\varepsilon
        = \gamma^{\star 2}`).

    Returns
    -------
    jax.Array, shape ()

    Raises
    ------
    NotDifferentiableError
        The minimum sits at the H-infinity boundary (the adversary's power stays below
        ``eps`` down to the norm): the cost is not smooth there.
    NotStableError
        The closed loop is not certified stable.

    Examples
    --------
    >>> import jax, advrob
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> p = advrob.examples.integrator("state_feedback")
    >>> k = advrob.lqr(p)
    >>> abs(float(aj.adversarial_cost(p, k, 0.1)) - advrob.adversarial_cost(p, k, 0.1)) < 1e-8
    True
    """
    cl = closed_loop(plant, controller)
    eps = _float64("eps", eps)
    concrete = [np.asarray(jax.lax.stop_gradient(cl[f])) for f in ("A", "B0", "B1", "C", "D0", "D1")]
    gamma, power, at_boundary = _optimal_level(tuple(concrete), float(jax.lax.stop_gradient(eps)))
    if at_boundary:
        raise NotDifferentiableError(
            f"the adversarial cost at eps = {float(eps):g} is attained at the H-infinity boundary "
            f"(gamma = {gamma:.6g}, adversary power {power:.3g} < eps): it is not differentiable there",
            {"gamma": float(gamma), "power": float(power), "eps": float(eps)},
        )
    cost, _ = _soft(cl, jnp.asarray(gamma))
    ac: jax.Array = cost + gamma**2 * eps
    return ac
