r"""The paper's state-feedback designs as differentiable JAX functions (see :mod:`advrob.jax`).

* Lemma 1 at a level :math:`\gamma`: the game DARE with :math:`B = [B_1\ B_2]`,
  :math:`R = \operatorname{blkdiag}(-\gamma^2 I, D_{12}^\top D_{12})`, :math:`Q = C_1^\top C_1`;
  the controller :math:`u = Fx` and adversary :math:`d = Ex` from its gain, and the soft cost
  :math:`\operatorname{tr}(B_0^\top M B_0)`, :math:`M = P + PB_1(\gamma^2 I - B_1^\top P B_1)^{-1}B_1^\top P`.
* Algorithm 2's level :math:`\gamma^\star(\theta)`, where the adversary power of Lemma 1's design
  equals the budget, :math:`p(\gamma^\star, \theta) = \varepsilon`, differentiated by the
  implicit function theorem: :math:`\mathrm d\gamma^\star = -(\partial_\theta p\, \mathrm d\theta
  - \mathrm d\varepsilon) / \partial_\gamma p`, both derivatives from the core
  (``riccati::sensitivity::robust_level``).
"""

from __future__ import annotations

from typing import Any, Tuple

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import InvalidArgumentError
from ..plant import Plant
from ..sensitivity import robust_design_vjp
from . import _callbacks
from ._costs import PLANT_FIELDS, Arrays, _fields
from ._solves import _dare, _float64


def _lemma1(p: Arrays, gamma: jax.Array) -> Tuple[jax.Array, jax.Array, jax.Array]:
    """``(F, E, cost)`` of Lemma 1 for a plant dict (module docs)."""
    nd, nu = p["B1"].shape[1], p["B2"].shape[1]
    b = jnp.hstack([p["B1"], p["B2"]])
    r = jnp.block([[-(gamma**2) * jnp.eye(nd), jnp.zeros((nd, nu))], [jnp.zeros((nu, nd)), p["D12"].T @ p["D12"]]])
    x, gain = _dare(p["A"], b, p["C1"].T @ p["C1"], r, jnp.zeros_like(b), nd)
    b1p = p["B1"].T @ x
    m = x + b1p.T @ jnp.linalg.solve(gamma**2 * jnp.eye(nd) - b1p @ p["B1"], b1p)
    return -gain[nd:], -gain[:nd], jnp.trace(p["B0"].T @ m @ p["B0"])


def _state_feedback(plant: Any) -> Arrays:
    p = _fields("plant", plant, PLANT_FIELDS)
    n = p["A"].shape[0]
    sf = (p["C2"].shape == (n, n) and bool(jnp.all(p["C2"] == jnp.eye(n)))
          and not bool(jnp.any(p["D20"])) and not bool(jnp.any(p["D21"])))
    if not sf:
        raise InvalidArgumentError("advrob.jax's designs are for state-feedback plants (C2 = I, D20 = D21 = 0)",
                                   {"argument": "plant"})
    return p


@_callbacks.reraise_typed
def lemma1(plant: Any, gamma: Any) -> Tuple[jax.Array, jax.Array, jax.Array]:
    r"""Lemma 1's controller gain :math:`F` (:math:`u = Fx`), adversary gain :math:`E` and soft cost.

    Parameters
    ----------
    plant : Plant or mapping
        A state-feedback plant (:math:`C_2 = I`, :math:`D_{20} = D_{21} = 0`), fields as
        :func:`nominal_cost`; differentiable as a mapping.
    gamma : float or jax.Array
        The level, above Lemma 1's smallest admissible level (differentiable).

    Returns
    -------
    (jax.Array, jax.Array, jax.Array)
        ``(F, E, cost)``, equal to :func:`advrob.lemma1`'s.

    Raises
    ------
    InvalidArgumentError
        The plant is not state feedback (evaluated eagerly: the check needs values).
    NoSolutionError, NotAdmissibleError
        ``gamma`` is at or below the smallest admissible level.

    Examples
    --------
    >>> import jax, advrob
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> p = advrob.examples.integrator("state_feedback")
    >>> f, e, cost = aj.lemma1(p, 5.0)
    >>> abs(float(cost) - advrob.lemma1(p, 5.0).cost) < 1e-9 * float(cost)
    True
    """
    return _lemma1(_state_feedback(plant), _float64("gamma", gamma))


@_callbacks.reraise_typed
def robust_gamma(plant: Any, eps: Any) -> jax.Array:
    r"""Algorithm 2's level :math:`\gamma^\star` for the budget ``eps``, differentiable in the plant and ``eps``.

    The level and its derivatives come from the core in one call
    (:func:`advrob.sensitivity.robust_design_vjp`: Algorithm 2, then the implicit function
    theorem on :math:`p(\gamma^\star, \theta) = \varepsilon`, one reverse pass through the soft
    cost, the closed loop and Lemma 1). The returned value is
    :math:`\gamma^\star + \langle\bar\theta, \theta - \theta_0\rangle + \bar\varepsilon(\varepsilon - \varepsilon_0)`
    at :math:`(\theta, \varepsilon) = (\theta_0, \varepsilon_0)`: :math:`\gamma^\star` in value, the
    implicit derivatives in first order (``jax.grad`` and ``jax.jacfwd``; second derivatives are
    not provided). Evaluated eagerly (not under ``jit``).

    Parameters
    ----------
    plant : Plant or mapping
        A state-feedback plant; differentiable as a mapping.
    eps : float
        The budget, :math:`\varepsilon > 0`.

    Returns
    -------
    jax.Array, shape ()

    Raises
    ------
    NotDifferentiableError
        ``eps = 0`` (the level is infinite) or the search ended at the smallest admissible level
        with the power below ``eps`` (the map is not smooth there).
    InvalidArgumentError
        The plant is not state feedback.

    Examples
    --------
    >>> import jax, advrob
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> p = advrob.examples.integrator("state_feedback")
    >>> abs(float(aj.robust_gamma(p, 0.05)) - advrob.robust_controller(p, 0.05).gamma) < 1e-6
    True
    """
    p = _state_feedback(plant)
    eps = _float64("eps", eps)
    fixed = {f: jax.lax.stop_gradient(v) for f, v in p.items()}
    eps0 = jax.lax.stop_gradient(eps)
    g = robust_design_vjp(Plant(**{f: np.asarray(v) for f, v in fixed.items()}), float(eps0), rel_tol=1e-12)
    level: jax.Array = g.gamma + g.eps * (eps - eps0)
    for f in PLANT_FIELDS:
        level = level + jnp.vdot(jnp.asarray(g.plant[f]), p[f] - fixed[f])
    return level
