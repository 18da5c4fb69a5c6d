r"""Derivatives of the paper's costs of a closed loop (see :mod:`advrob.sensitivity`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Mapping, Optional, Tuple

import numpy as np

from .. import _core
from .._arrays import finite, real_scalar
from ..controller import Controller, core_controller
from ..plant import Plant, core_plant
from ._duals import CONTROLLER_FIELDS, PLANT_FIELDS, Dual, dual, tangent

#: Relative tolerance of the level search behind the adversarial cost's derivative: the
#: envelope gradient is exact at the exact minimizer and off by about this much at the one found.
AC_REL_TOL = 1e-12


@dataclass(frozen=True)
class CostGradient:
    r"""A scalar cost and the cotangents of its data (reverse mode).

    Attributes
    ----------
    value : float
        The cost (:math:`NC` or :math:`AC_\varepsilon`).
    plant : dict of ndarray
        :math:`\bar c\, \partial c/\partial\theta` for each plant field ``A, B0, ..., D21``.
    controller : dict of ndarray
        The same for the controller's ``A, B, C, D``.
    eps : float
        :math:`\bar c\, \partial AC/\partial\varepsilon = \bar c\,\gamma^{\star2}` (0 for the nominal cost).
    gamma : float
        The level the cost was evaluated at (:math:`\gamma^\star`; ``inf`` for the nominal cost).
    """

    value: float
    plant: Dual
    controller: Dual
    eps: float
    gamma: float


@dataclass(frozen=True)
class SoftCostJvp:
    r"""Forward mode of the soft cost: :math:`J_\gamma`, the power, and their derivatives."""

    cost: float
    power: float
    dcost: float
    dpower: float


@dataclass(frozen=True)
class SoftCostVjp:
    r"""Reverse mode of the soft cost: the values and the cotangents of plant, controller and :math:`\gamma`."""

    cost: float
    power: float
    plant: Dual
    controller: Dual
    gamma: float


def _tangents(plant: Plant, controller: Controller, dplant: Optional[Mapping[str, Any]],
              dcontroller: Optional[Mapping[str, Any]]) -> Tuple[List[np.ndarray], List[np.ndarray]]:
    return (tangent("dplant", dplant, plant, PLANT_FIELDS),
            tangent("dcontroller", dcontroller, controller, CONTROLLER_FIELDS))


def nominal_cost_jvp(plant: Plant, controller: Controller, *, dplant: Optional[Mapping[str, Any]] = None,
                     dcontroller: Optional[Mapping[str, Any]] = None) -> Tuple[float, float]:
    r"""Forward mode of the nominal cost: ``(NC, dNC)`` along ``(dplant, dcontroller)``.

    .. math::

        \mathrm dNC = 2\langle \mathrm dC, C\Sigma\rangle + \langle C^\top C, \mathrm d\Sigma\rangle
        + 2\langle D_0, \mathrm dD_0\rangle, \quad
        \mathrm d\Sigma = A\,\mathrm d\Sigma A^\top + \mathrm dA\,\Sigma A^\top + A\Sigma\,\mathrm dA^\top
        + \mathrm dB_0 B_0^\top + B_0\,\mathrm dB_0^\top

    on the closed loop :math:`(A, B_0, C, D_0)` and its tangent (one Stein solve).

    Parameters
    ----------
    plant : Plant
    controller : Controller
    dplant : mapping, optional
        Tangents of plant fields by name (``"A"``, ``"B0"``, ...); omitted fields are zero.
    dcontroller : mapping, optional
        Tangents of the controller's ``"A", "B", "C", "D"``.

    Returns
    -------
    (float, float)

    Raises
    ------
    InvalidArgumentError
        An unknown field name, or ``plant`` is not a Plant.
    ShapeError, NonFiniteError
        A tangent field is malformed (named, e.g. ``dB0``).
    NotStableError
        The closed loop is not certified stable.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> k = advrob.lqr(p)
    >>> nc, d = advrob.sensitivity.nominal_cost_jvp(p, k, dplant={"B0": p.B0})
    >>> abs(d - 2 * nc) < 1e-9 * nc  # NC is quadratic in B0 (no feedthrough of w here)
    True
    """
    dp, dk = _tangents(plant, controller, dplant, dcontroller)
    value, derivative = _core.nominal_cost_jvp(core_plant(plant), core_controller(controller), dp, dk)
    return value, derivative


def nominal_cost_vjp(plant: Plant, controller: Controller, cost_bar: float = 1.0) -> CostGradient:
    r"""Reverse mode of the nominal cost (with ``cost_bar = 1``: its gradient).

    With :math:`Y = A^\top Y A + C^\top C` on the closed loop:
    :math:`\bar A = 2YA\Sigma`, :math:`\bar B_0 = 2YB_0`, :math:`\bar C = 2C\Sigma`,
    :math:`\bar D_0 = 2D_0` (times ``cost_bar``), carried back to the plant and the controller
    through the closed loop's blocks.

    Parameters
    ----------
    plant : Plant
    controller : Controller
    cost_bar : float
        The cotangent of :math:`NC`.

    Returns
    -------
    CostGradient

    Raises
    ------
    NotStableError
        The closed loop is not certified stable.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> g = advrob.sensitivity.nominal_cost_vjp(p, advrob.lqr(p))
    >>> bool(np.abs(g.controller["D"]).max() < 1e-8)  # the LQR gain minimizes NC over static gains
    True
    """
    value, pb, kb = _core.nominal_cost_vjp(core_plant(plant), core_controller(controller),
                                           finite("cost_bar", cost_bar))
    return CostGradient(value, dual(pb, PLANT_FIELDS), dual(kb, CONTROLLER_FIELDS), 0.0, float("inf"))


def soft_cost_jvp(plant: Plant, controller: Controller, gamma: float, *,
                  dplant: Optional[Mapping[str, Any]] = None, dcontroller: Optional[Mapping[str, Any]] = None,
                  dgamma: float = 0.0) -> SoftCostJvp:
    r"""Forward mode of :math:`(J_\gamma, p_\gamma)` (:func:`advrob.soft_cost`) along ``(dplant, dcontroller, dgamma)``.

    The game DARE's derivative (:func:`dare_jvp`, one Stein solve on the adversarial loop
    :math:`A - B_1K`), then :math:`\mathrm dK_w = \Phi^{-1}(\mathrm dG_w - \mathrm d\Phi K_w)` and
    one Stein solve for :math:`\mathrm d\Sigma`; the equations are on the theory page.

    Parameters
    ----------
    plant, controller, dplant, dcontroller
        As :func:`nominal_cost_jvp`.
    gamma : float
        The level, above the closed loop's H-infinity norm.
    dgamma : float
        The level's tangent.

    Returns
    -------
    SoftCostJvp

    Raises
    ------
    NotStableError, NoSolutionError, NotAdmissibleError
        As :func:`advrob.soft_cost`.

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> j = advrob.sensitivity.soft_cost_jvp(p, advrob.lqr(p), 5.0, dgamma=1.0)
    >>> j.dcost < 0  # dJ/dgamma = -2 gamma power
    True
    """
    dp, dk = _tangents(plant, controller, dplant, dcontroller)
    out = _core.soft_cost_jvp(core_plant(plant), core_controller(controller), real_scalar("gamma", gamma),
                              dp, dk, finite("dgamma", dgamma))
    return SoftCostJvp(*out)


def soft_cost_vjp(plant: Plant, controller: Controller, gamma: float, *, cost_bar: float = 1.0,
                  power_bar: float = 0.0) -> SoftCostVjp:
    r"""Reverse mode of :math:`(J_\gamma, p_\gamma)` for the cotangents ``(cost_bar, power_bar)``.

    Transposes :func:`soft_cost_jvp` step by step: one adjoint Stein solve on the adversarial
    loop for :math:`\Sigma`, the solve with :math:`\Phi`, and the game DARE's adjoint
    (:func:`dare_vjp`).

    Parameters
    ----------
    plant, controller, gamma
        As :func:`soft_cost_jvp`.
    cost_bar, power_bar : float
        Cotangents of :math:`J_\gamma` and of the power.

    Returns
    -------
    SoftCostVjp

    Raises
    ------
    NotStableError, NoSolutionError, NotAdmissibleError
        As :func:`advrob.soft_cost`.
    InvalidArgumentError
        A cotangent is not finite.

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> g = advrob.sensitivity.soft_cost_vjp(p, advrob.lqr(p), 5.0)
    >>> abs(g.gamma + 2 * 5.0 * g.power) < 1e-8 * g.power  # dJ/dgamma = -2 gamma power
    True
    """
    cost, power, pb, kb, gb = _core.soft_cost_vjp(core_plant(plant), core_controller(controller),
                                                  real_scalar("gamma", gamma), finite("cost_bar", cost_bar),
                                                  finite("power_bar", power_bar))
    return SoftCostVjp(cost, power, dual(pb, PLANT_FIELDS), dual(kb, CONTROLLER_FIELDS), gb)


def adversarial_cost_jvp(plant: Plant, controller: Controller, eps: float, *,
                         dplant: Optional[Mapping[str, Any]] = None,
                         dcontroller: Optional[Mapping[str, Any]] = None, deps: float = 0.0,
                         rel_tol: float = AC_REL_TOL) -> Tuple[float, float]:
    r"""Forward mode of :math:`AC_\varepsilon = \min_\gamma J_\gamma + \gamma^2\varepsilon`: ``(AC, dAC)``.

    By the envelope theorem at the minimizing level :math:`\gamma^\star` (where the power equals
    :math:`\varepsilon`): :math:`\mathrm dAC = \mathrm dJ_{\gamma^\star}|_{\gamma^\star\ \mathrm{fixed}}
    + \gamma^{\star2}\,\mathrm d\varepsilon`.

    Parameters
    ----------
    plant, controller, dplant, dcontroller
        As :func:`nominal_cost_jvp`.
    eps : float
        The budget, :math:`\varepsilon > 0`.
    deps : float
        The budget's tangent.
    rel_tol : float
        Relative tolerance of the search for :math:`\gamma^\star`.

    Returns
    -------
    (float, float)

    Raises
    ------
    NotDifferentiableError
        ``eps = 0`` (:math:`\gamma^\star = \infty`, the slope in :math:`\varepsilon` is unbounded) or
        the minimum sits at the H-infinity boundary (a kink): ``details["gamma"]`` has the level.
    NotStableError
        The closed loop is not certified stable.

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> ac, d = advrob.sensitivity.adversarial_cost_jvp(p, advrob.lqr(p), 0.1, deps=1.0)
    >>> d > 0  # dAC/deps = gamma*^2
    True
    """
    dp, dk = _tangents(plant, controller, dplant, dcontroller)
    value, derivative = _core.adversarial_cost_jvp(core_plant(plant), core_controller(controller),
                                                   real_scalar("eps", eps), real_scalar("rel_tol", rel_tol),
                                                   dp, dk, finite("deps", deps))
    return value, derivative


def adversarial_cost_vjp(plant: Plant, controller: Controller, eps: float, cost_bar: float = 1.0, *,
                         rel_tol: float = AC_REL_TOL) -> CostGradient:
    r"""Reverse mode of :math:`AC_\varepsilon` (with ``cost_bar = 1``: its gradient, envelope theorem).

    Parameters
    ----------
    plant, controller, eps, rel_tol
        As :func:`adversarial_cost_jvp`.
    cost_bar : float
        The cotangent of :math:`AC_\varepsilon`.

    Returns
    -------
    CostGradient
        ``eps`` holds :math:`\bar c\,\gamma^{\star2}` and ``gamma`` the level :math:`\gamma^\star`.

    Raises
    ------
    NotDifferentiableError
        As :func:`adversarial_cost_jvp`.

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> g = advrob.sensitivity.adversarial_cost_vjp(p, advrob.lqr(p), 0.1)
    >>> abs(g.eps - g.gamma ** 2) < 1e-12 * g.eps
    True
    """
    value, pb, kb, eb, gamma = _core.adversarial_cost_vjp(core_plant(plant), core_controller(controller),
                                                          real_scalar("eps", eps), real_scalar("rel_tol", rel_tol),
                                                          finite("cost_bar", cost_bar))
    return CostGradient(value, dual(pb, PLANT_FIELDS), dual(kb, CONTROLLER_FIELDS), eb, gamma)
