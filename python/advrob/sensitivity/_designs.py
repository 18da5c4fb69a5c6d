r"""Derivatives of Lemma 1 and of Algorithm 2's level (see :mod:`advrob.sensitivity`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Optional

import numpy as np

from .. import _core
from .._arrays import as_matrix, finite, real_scalar
from ..plant import Plant, core_plant
from ._costs import AC_REL_TOL
from ._duals import PLANT_FIELDS, Dual, dual, tangent


@dataclass(frozen=True)
class Lemma1Jvp:
    r"""Lemma 1's gains and cost (as :func:`advrob.lemma1`) and their derivatives.

    Attributes
    ----------
    F, E : ndarray
        Controller gain (:math:`u = Fx`) and adversary gain (:math:`d = Ex`).
    cost : float
        :math:`\operatorname{tr}(B_0^\top M B_0)`.
    dF, dE : ndarray
        Their derivatives along the tangent.
    dcost : float
    """

    F: np.ndarray
    E: np.ndarray
    cost: float
    dF: np.ndarray
    dE: np.ndarray
    dcost: float


@dataclass(frozen=True)
class Lemma1Vjp:
    r"""Lemma 1's gains and cost and the cotangents of the plant and of :math:`\gamma`.

    ``plant`` is zero in ``C2, D20, D21``, which Lemma 1 does not read.
    """

    F: np.ndarray
    E: np.ndarray
    cost: float
    plant: Dual
    gamma: float


@dataclass(frozen=True)
class RobustDesignJvp:
    r"""Algorithm 2's level :math:`\gamma^\star` and gain :math:`F^\star` (:math:`u = F^\star x`) and their derivatives."""

    gamma: float
    F: np.ndarray
    dgamma: float
    dF: np.ndarray


@dataclass(frozen=True)
class RobustDesignVjp:
    r"""Algorithm 2's level and gain and the cotangents of the plant and of :math:`\varepsilon`."""

    gamma: float
    F: np.ndarray
    plant: Dual
    eps: float


def lemma1_jvp(plant: Plant, gamma: float, *, dplant: Optional[Mapping[str, Any]] = None,
               dgamma: float = 0.0) -> Lemma1Jvp:
    r"""Forward mode of Lemma 1 along ``(dplant, dgamma)``.

    Lemma 1 is the game DARE with :math:`B = [B_1\ B_2]`, :math:`Q = C_1^\top C_1`,
    :math:`R = \operatorname{blkdiag}(-\gamma^2 I, D_{12}^\top D_{12})`, :math:`[E; F] = -K`, and the
    cost :math:`\operatorname{tr}(B_0^\top M B_0)` with :math:`M = P + L\Phi^{-1}L^\top`,
    :math:`L = PB_1`, :math:`\Phi = \gamma^2 I - B_1^\top P B_1`; its derivative is the DARE's
    (:func:`dare_jvp`) followed by
    :math:`\mathrm dM = \mathrm dP + \mathrm dL\,\Phi^{-1}L^\top + L\Phi^{-1}\mathrm dL^\top
    - L\Phi^{-1}\mathrm d\Phi\,\Phi^{-1}L^\top`. The cross weight :math:`C_1^\top D_{12}` is held
    at zero (synthesis requires it).

    Parameters
    ----------
    plant : Plant
        A plant with :math:`C_1^\top D_{12} = 0`.
    gamma : float
        Above Lemma 1's smallest admissible level.
    dplant : mapping, optional
        Tangents of plant fields by name; omitted fields are zero.
    dgamma : float

    Returns
    -------
    Lemma1Jvp

    Raises
    ------
    NoSolutionError, NotAdmissibleError
        ``gamma`` is at or below the smallest admissible level.

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> j = advrob.sensitivity.lemma1_jvp(p, 5.0, dgamma=1.0)
    >>> j.dcost < 0  # the soft cost falls as the level rises
    True
    """
    dp = tangent("dplant", dplant, plant, PLANT_FIELDS)
    (f, e, df, de), cost, dcost = _core.lemma1_jvp(core_plant(plant), real_scalar("gamma", gamma), dp,
                                                   finite("dgamma", dgamma))
    return Lemma1Jvp(f, e, cost, df, de, dcost)


def lemma1_vjp(plant: Plant, gamma: float, *, F_bar: Optional[Any] = None, E_bar: Optional[Any] = None,
               cost_bar: float = 0.0) -> Lemma1Vjp:
    r"""Reverse mode of Lemma 1 for cotangents of :math:`F`, :math:`E` and the cost.

    Parameters
    ----------
    plant, gamma
        As :func:`lemma1_jvp`.
    F_bar, E_bar : array_like, optional
        Cotangents of :math:`F` (shape ``(nu, nx)``) and :math:`E` (``(nd, nx)``); zero when omitted.
    cost_bar : float
        Cotangent of the cost.

    Returns
    -------
    Lemma1Vjp

    Raises
    ------
    NoSolutionError, NotAdmissibleError
        ``gamma`` is at or below the smallest admissible level.
    ShapeError, NonFiniteError
        ``F_bar`` or ``E_bar`` is malformed (named).

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> g = advrob.sensitivity.lemma1_vjp(p, 5.0, cost_bar=1.0)
    >>> g.gamma < 0
    True
    """
    fb = None if F_bar is None else as_matrix("F_bar", F_bar)
    eb = None if E_bar is None else as_matrix("E_bar", E_bar)
    (f, e), cost, pb, gb = _core.lemma1_vjp(core_plant(plant), real_scalar("gamma", gamma), fb, eb,
                                            finite("cost_bar", cost_bar))
    return Lemma1Vjp(f, e, cost, dual(pb, PLANT_FIELDS), gb)


def robust_design_jvp(plant: Plant, eps: float, *, dplant: Optional[Mapping[str, Any]] = None,
                      deps: float = 0.0, rel_tol: float = AC_REL_TOL) -> RobustDesignJvp:
    r"""Forward mode of Algorithm 2's design on a state-feedback plant: the level :math:`\gamma^\star` and the gain.

    By the implicit function theorem on :math:`p(\gamma^\star, \theta) = \varepsilon`, where
    :math:`p` is the worst-case adversary power against Lemma 1's controller at the level:

    .. math::

        \mathrm d\gamma^\star = \frac{\mathrm d\varepsilon - \langle\nabla_\theta p, \mathrm d\theta\rangle}{\partial p/\partial\gamma},
        \qquad \mathrm dF^\star = \partial_\theta F\,\mathrm d\theta + \partial_\gamma F\,\mathrm d\gamma^\star,

    the derivatives of :math:`p` total (through :math:`F(\gamma, \theta)` and the soft cost),
    from one reverse pass; :math:`\mathrm dF^\star` is Lemma 1's forward mode (:func:`lemma1_jvp`).

    Parameters
    ----------
    plant : Plant
        A state-feedback plant.
    eps : float
        The budget, :math:`\varepsilon > 0`.
    dplant : mapping, optional
        Tangents of plant fields by name.
    deps : float
    rel_tol : float
        Relative tolerance of Algorithm 2's search (:func:`advrob.robust_controller`).

    Returns
    -------
    RobustDesignJvp

    Raises
    ------
    NotDifferentiableError
        ``eps = 0`` (infinite level), the design at the smallest admissible level, or a zero slope.
    InvalidArgumentError
        The plant is not state feedback.

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> j = advrob.sensitivity.robust_design_jvp(p, 0.05, deps=1.0)
    >>> j.dgamma < 0  # a larger budget is met at a lower level
    True
    """
    dp = tangent("dplant", dplant, plant, PLANT_FIELDS)
    out = _core.robust_design_jvp(core_plant(plant), real_scalar("eps", eps), real_scalar("rel_tol", rel_tol), dp,
                                  finite("deps", deps))
    return RobustDesignJvp(*out)


def robust_design_vjp(plant: Plant, eps: float, *, gamma_bar: float = 1.0, F_bar: Optional[Any] = None,
                      rel_tol: float = AC_REL_TOL) -> RobustDesignVjp:
    r"""Reverse mode of Algorithm 2's design (with the defaults: the gradient of :math:`\gamma^\star`).

    For cotangents :math:`\bar\gamma` of the level and :math:`\bar F` of the gain, Lemma 1's
    adjoint (:func:`lemma1_vjp`) carries :math:`\bar F` to the plant and to a level cotangent
    :math:`\bar\gamma_F`; then with :math:`\bar g = \bar\gamma + \bar\gamma_F`,
    :math:`\bar\theta \mathrel{+}= -\bar g\,\nabla_\theta p / \partial_\gamma p` and
    :math:`\bar\varepsilon = \bar g / \partial_\gamma p`.

    Parameters
    ----------
    plant, eps, rel_tol
        As :func:`robust_design_jvp`.
    gamma_bar : float
        Cotangent of :math:`\gamma^\star`.
    F_bar : array_like, shape (nu, nx), optional
        Cotangent of :math:`F^\star`; zero when omitted.

    Returns
    -------
    RobustDesignVjp

    Raises
    ------
    NotDifferentiableError, InvalidArgumentError
        As :func:`robust_design_jvp`.
    ShapeError, NonFiniteError
        ``F_bar`` is malformed.

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback")
    >>> g = advrob.sensitivity.robust_design_vjp(p, 0.05)
    >>> g.eps < 0
    True
    """
    fb = None if F_bar is None else as_matrix("F_bar", F_bar)
    gamma, f, pb, eb = _core.robust_design_vjp(core_plant(plant), real_scalar("eps", eps),
                                               real_scalar("rel_tol", rel_tol), finite("gamma_bar", gamma_bar), fb)
    return RobustDesignVjp(gamma, f, dual(pb, PLANT_FIELDS), eb)
