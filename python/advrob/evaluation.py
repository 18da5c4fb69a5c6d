r"""Evaluation of any LTI controller on any plant (the paper's Algorithm 3 and Theorem 2).

With the closed loop :math:`(A_{cl}, B_{0,cl}, B_{1,cl}, C_{cl}, D_{0,cl}, D_{1,cl})` from
:math:`(w, \delta)` to :math:`z` and a level :math:`\gamma`:

.. math::

    P &= \mathrm{dare}(A_{cl}, B_{1,cl}, C_{cl}^\top C_{cl}, D_{1,cl}^\top D_{1,cl} - \gamma^2 I,
         C_{cl}^\top D_{1,cl}) \\
    \Phi &= \gamma^2 I - D_{1,cl}^\top D_{1,cl} - B_{1,cl}^\top P B_{1,cl} \\
    \Gamma_x &= D_{1,cl}^\top C_{cl} + B_{1,cl}^\top P A_{cl}, \quad
    \Gamma_w = D_{1,cl}^\top D_{0,cl} + B_{1,cl}^\top P B_{0,cl} \\
    J_\gamma &= \mathrm{tr}(D_{0,cl}^\top D_{0,cl} + B_{0,cl}^\top P B_{0,cl} + \Gamma_w^\top \Phi^{-1} \Gamma_w) \\
    p_\gamma &= \mathrm{tr}(\Gamma_w^\top \Phi^{-2} \Gamma_w) + \mathrm{tr}(\Gamma_x^\top \Phi^{-2} \Gamma_x \Sigma)

with :math:`\Sigma` the state covariance under the worst-case adversary
:math:`\delta_t = \Phi^{-1}(\Gamma_x x_t + \Gamma_w w_t)`. (The paper's Algorithm 3 omits
:math:`D_{1,cl}^\top D_{1,cl}` in :math:`\Phi`; this is the corrected form.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Tuple

import numpy as np

from . import _core
from ._arrays import level, real_scalar
from ._boundary import from_core
from .controller import Controller, core_controller
from .plant import Plant, core_plant

DEFAULT_REL_TOL = 1e-9


@dataclass(frozen=True)
class ClosedLoop:
    r"""Closed-loop realization :math:`F_l(G, K)` from :math:`(w, \delta)` to :math:`z`."""

    A: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    C: np.ndarray
    D0: np.ndarray
    D1: np.ndarray


def closed_loop(plant: Plant, controller: Controller) -> ClosedLoop:
    r"""The closed loop of ``plant`` with ``controller``.

    .. math::

        A_{cl} = \begin{bmatrix} A + B_2 D_k C_2 & B_2 C_k \\ B_k C_2 & A_k \end{bmatrix},\;
        B_{0,cl} = \begin{bmatrix} B_0 + B_2 D_k D_{20} \\ B_k D_{20} \end{bmatrix},\;
        B_{1,cl} = \begin{bmatrix} B_1 + B_2 D_k D_{21} \\ B_k D_{21} \end{bmatrix},

    :math:`C_{cl} = [C_1 + D_{12} D_k C_2,\; D_{12} C_k]`, :math:`D_{0,cl} = D_{12} D_k D_{20}`,
    :math:`D_{1,cl} = D_{12} D_k D_{21}`, on the joint state :math:`(x_t, x^k_t)`.

    Parameters
    ----------
    plant : Plant
        The plant :math:`G` with ``nx`` states, ``nw`` noise, ``nd`` adversary, ``nu`` input,
        ``nz`` output and ``ny`` measurement channels.
    controller : Controller
        :math:`K` from :math:`y` to :math:`u` with ``nk`` states (``nk = 0`` for a static gain).

    Returns
    -------
    ClosedLoop
        Fields ``A`` (shape ``(nx + nk, nx + nk)``), ``B0`` (``(nx + nk, nw)``), ``B1``
        (``(nx + nk, nd)``), ``C`` (``(nz, nx + nk)``), ``D0`` (``(nz, nw)``) and ``D1``
        (``(nz, nd)``), float64 arrays. Stability is not required (nor checked) here.

    Raises
    ------
    ArgumentTypeError
        ``controller`` is not a :class:`~advrob.Controller` (wrap a gain matrix with
        :meth:`~advrob.Controller.static`).
    InvalidArgumentError
        ``plant`` is not a :class:`~advrob.Plant`.
    ShapeError
        The controller does not fit the plant: its ``D`` is not ``nu x ny``
        (``details['expected']``, ``details['got']``).

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> cl = advrob.closed_loop(plant, advrob.lqg(plant))   # LQG has 2 states
    >>> cl.A.shape, cl.B1.shape, cl.C.shape
    ((4, 4), (4, 3), (3, 4))
    """
    return from_core(ClosedLoop, _core.closed_loop_matrices(core_plant(plant), core_controller(controller)))


def nominal_cost(plant: Plant, controller: Controller) -> float:
    r"""Nominal cost :math:`NC(K) = \lim_T \frac1T \mathbb E \sum_t |z_t|^2` with no adversary
    (:math:`\delta = 0`).

    .. math::

        NC(K) = \mathrm{tr}(C_{cl} \Sigma C_{cl}^\top + D_{0,cl} D_{0,cl}^\top), \qquad
        \Sigma = \mathrm{dlyap}(A_{cl}, B_{0,cl} B_{0,cl}^\top),

    on the closed loop of :func:`closed_loop`; :math:`NC = AC_0` (theory page, "The problem").

    Parameters
    ----------
    plant : Plant
    controller : Controller
        Must stabilize ``plant``.

    Returns
    -------
    float
        :math:`NC(K) \ge 0`.

    Raises
    ------
    NotStableError
        The closed loop is unstable: :math:`\rho(A_{cl}) \ge 1` (``details['spectral_radius']``).
    NoSolutionError
        Finite data produced a non-finite cost (float64 overflow; ``details['what']``).
    ArgumentTypeError, InvalidArgumentError, ShapeError
        As :func:`closed_loop`.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> round(advrob.nominal_cost(plant, advrob.lqr(plant)), 6)
    7.0
    """
    return _core.nominal_cost(core_plant(plant), core_controller(controller))


@dataclass(frozen=True)
class SoftCost:
    r"""Soft cost :math:`J_\gamma`, the worst-case adversary's power and its gains.

    Attributes
    ----------
    cost : float
        :math:`J_\gamma = \lim \frac1T E \max_\delta \sum |z_t|^2 - \gamma^2 |\delta_t|^2`.
    power : float
        :math:`\lim E|\delta_t|^2` of the maximizing adversary.
    gamma : float
    P : ndarray
        The game Riccati solution.
    adversary_state_gain, adversary_noise_gain : ndarray
        :math:`\delta_t = K_x x^{cl}_t + K_w w_t`.
    phi_min_eig : float
        Smallest eigenvalue of :math:`\Phi` (positive).
    spectral_radius : float
        Of the loop under the adversary.
    residual : float
        Relative residual of the Riccati solve.
    """

    cost: float
    power: float
    gamma: float
    P: np.ndarray
    adversary_state_gain: np.ndarray
    adversary_noise_gain: np.ndarray
    phi_min_eig: float
    spectral_radius: float
    residual: float


def soft_cost(plant: Plant, controller: Controller, gamma: float) -> SoftCost:
    r"""Soft cost :math:`J_\gamma(K)` and the power :math:`p_\gamma(K)` of the maximizing adversary.

    :math:`J_\gamma(K) = \lim_T \frac1T \mathbb E \max_\delta \sum_t |z_t|^2 - \gamma^2 |\delta_t|^2`,
    computed as in Algorithm 3 (corrected; theory page, "Evaluating any controller") on the
    closed loop of :func:`closed_loop`:

    .. math::

        P &= \mathrm{dare}(A_{cl}, B_{1,cl}, C_{cl}^\top C_{cl},
             D_{1,cl}^\top D_{1,cl} - \gamma^2 I, C_{cl}^\top D_{1,cl}), \qquad
        \Phi = \gamma^2 I - D_{1,cl}^\top D_{1,cl} - B_{1,cl}^\top P B_{1,cl} \\
        J_\gamma &= \mathrm{tr}(D_{0,cl}^\top D_{0,cl} + B_{0,cl}^\top P B_{0,cl}
             + \Gamma_w^\top \Phi^{-1} \Gamma_w), \qquad
        p_\gamma = \mathrm{tr}(\Gamma_w^\top \Phi^{-2} \Gamma_w)
             + \mathrm{tr}(\Gamma_x^\top \Phi^{-2} \Gamma_x \Sigma)

    with :math:`\Gamma_x, \Gamma_w, \Sigma` as in the module docstring; valid only where
    :math:`P \succeq 0`, :math:`\Phi \succ 0` and the loop under the adversary is stable,
    i.e. for :math:`\gamma` above :func:`hinf_norm`. :math:`dJ_\gamma/d(\gamma^2) = -p_\gamma`.

    Parameters
    ----------
    plant : Plant
    controller : Controller
        Must stabilize ``plant``.
    gamma : float
        The level :math:`\gamma > 0`, the price per unit of adversary energy.

    Returns
    -------
    SoftCost
        ``cost`` (:math:`J_\gamma`), ``power`` (:math:`p_\gamma`), ``gamma``, ``P`` (shape
        ``(nx + nk, nx + nk)``), the adversary's gains ``adversary_state_gain``
        (:math:`\Phi^{-1}\Gamma_x`, shape ``(nd, nx + nk)``) and ``adversary_noise_gain``
        (:math:`\Phi^{-1}\Gamma_w`, shape ``(nd, nw)``), and the diagnostics ``phi_min_eig``,
        ``spectral_radius``, ``residual``.

    Raises
    ------
    NotAdmissibleError, NoSolutionError
        :math:`\gamma` is at or below the closed loop's H-infinity norm from :math:`\delta`
        to :math:`z`: the adversary's gain is unbounded (``details`` has the Riccati solve's
        ``residual`` and ``spectral_radius``). A ``NoSolutionError`` also reports a cost or
        power that overflowed float64.
    NotStableError
        The nominal closed loop is unstable (``details['spectral_radius']``).
    ArgumentTypeError
        ``gamma`` is not a real number (a bool, a string, an array), or as :func:`closed_loop`.
    InvalidArgumentError
        ``gamma`` is not finite and positive, or outside about ``[1.5e-154, 9.5e153]``, where
        :math:`\gamma^2` (which the equations hold) under- or overflows float64.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> s = advrob.soft_cost(plant, advrob.lqr(plant), 6.0)
    >>> round(s.cost, 6), round(s.power, 6)
    (9.62795, 0.127885)
    """
    p, k = core_plant(plant), core_controller(controller)
    return from_core(SoftCost, _core.soft_cost(p, k, level("gamma", gamma)))


@dataclass(frozen=True)
class AdversarialCost:
    r"""Hard adversarial cost and where it is attained.

    Attributes
    ----------
    cost : float
        :math:`AC_\varepsilon = \min_\gamma J_\gamma + \gamma^2 \varepsilon`.
    gamma : float
        The minimizing level (``inf`` at :math:`\varepsilon = 0`).
    power : float
        Adversary power there (equals :math:`\varepsilon` unless ``at_boundary``).
    at_boundary : bool
        The power stays below :math:`\varepsilon` down to the H-infinity norm: the minimum sits
        at that boundary.
    history : list of (gamma, lo, hi)
        The bisection steps.
    """

    cost: float
    gamma: float
    power: float
    at_boundary: bool
    history: List[Tuple[float, float, float]] = field(default_factory=list)


def adversarial_cost_details(plant: Plant, controller: Controller, eps: float, rel_tol: float = DEFAULT_REL_TOL) -> AdversarialCost:
    r"""Hard adversarial cost :math:`AC_\varepsilon(K) = \lim \frac1T E \max_{\|\delta\|^2 \le T\varepsilon} \sum |z_t|^2`
    with the level and bracket history (bisection on :math:`\gamma` for :math:`p_\gamma = \varepsilon`).

    .. math::

        AC_\varepsilon(K) = \min_{\gamma > \|G_{\delta z}\|_\infty} J_\gamma(K) + \gamma^2\varepsilon,

    attained where :math:`p_\gamma(K) = \varepsilon` (the power decreases in :math:`\gamma`).
    The search first computes :func:`hinf_norm`; if the power there is already at most
    :math:`\varepsilon`, the minimum is at that boundary (``at_boundary``). ``eps = 0`` gives
    :math:`AC_0 = NC` without a search.

    Parameters
    ----------
    plant : Plant
    controller : Controller
        Must stabilize ``plant``.
    eps : float
        Adversary budget (average power), :math:`\ge 0`.
    rel_tol : float, default 1e-9
        Relative width of the final :math:`\gamma` bracket.

    Returns
    -------
    AdversarialCost
        ``cost`` (:math:`AC_\varepsilon`), ``gamma`` (the minimizing level, the bracket's
        upper end; ``inf`` for ``eps = 0``), ``power`` (:math:`p_\gamma` there, at most
        ``eps``), ``at_boundary`` and ``history`` (a list of ``(gamma, lo, hi)`` tuples, empty
        for ``eps = 0``).

    Raises
    ------
    NotStableError
        The nominal closed loop is unstable (``details['spectral_radius']``).
    NotConvergedError
        The bisection did not close its bracket within its iteration bound
        (``details['history']``).
    NoSolutionError
        The soft cost at the level found has no admissible solution, or the cost overflowed
        float64.
    ArgumentTypeError
        ``eps`` or ``rel_tol`` is not a real number, or as :func:`closed_loop`.
    InvalidArgumentError
        ``eps`` is negative or not finite, ``rel_tol`` not positive and finite
        (``details['argument']``), or as :func:`closed_loop`.
    ShapeError
        As :func:`closed_loop`.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> d = advrob.adversarial_cost_details(plant, advrob.lqr(plant), 0.1)
    >>> round(d.cost, 6), round(d.gamma, 4), d.at_boundary
    (13.194689, 6.2089, False)
    """
    p, k = core_plant(plant), core_controller(controller)
    eps, rel_tol = real_scalar("eps", eps), real_scalar("rel_tol", rel_tol)
    return from_core(AdversarialCost, _core.adversarial_cost(p, k, eps, rel_tol))


def adversarial_cost(plant: Plant, controller: Controller, eps: float, rel_tol: float = DEFAULT_REL_TOL) -> float:
    r"""Hard adversarial cost :math:`AC_\varepsilon(K) = \min_\gamma J_\gamma(K) + \gamma^2\varepsilon`.

    Parameters
    ----------
    plant : Plant
    controller : Controller
    eps : float
        Adversary budget (average power), :math:`\ge 0`; ``eps = 0`` gives the nominal cost.
    rel_tol : float, default 1e-9
        Relative width of the final :math:`\gamma` bracket.

    Returns
    -------
    float
        :math:`AC_\varepsilon(K) \ge NC(K)`; the ``cost`` of :func:`adversarial_cost_details`,
        which also gives the level, the power and the search history.

    Raises
    ------
    NotStableError, NotConvergedError, NoSolutionError
        As :func:`adversarial_cost_details`.
    ArgumentTypeError
        ``eps`` or ``rel_tol`` is not a real number, or as :func:`closed_loop`.
    InvalidArgumentError
        ``eps`` is negative or not finite, ``rel_tol`` not positive and finite, or as
        :func:`closed_loop`.
    ShapeError
        As :func:`closed_loop`.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> K = advrob.lqr(plant)
    >>> round(advrob.adversarial_cost(plant, K, 0.1), 6)
    13.194689
    >>> advrob.adversarial_cost(plant, K, 0.0) == advrob.nominal_cost(plant, K)   # AC_0 = NC
    True
    """
    return adversarial_cost_details(plant, controller, eps, rel_tol).cost


def hinf_norm(plant: Plant, controller: Controller, rel_tol: float = DEFAULT_REL_TOL) -> float:
    r"""H-infinity norm of the closed loop from :math:`\delta` to :math:`z`.

    Computed as the smallest :math:`\gamma` at which the game Riccati equation above has an
    admissible stabilizing solution (bounded real lemma), by bisection on verified DAREs; no
    frequency grid is involved. The returned value is an upper bound within ``rel_tol``:

    .. math::

        \|G_{\delta z}\|_\infty = \inf\{\gamma > 0 : P = \mathrm{dare}(A_{cl}, B_{1,cl},
        C_{cl}^\top C_{cl}, D_{1,cl}^\top D_{1,cl} - \gamma^2 I, C_{cl}^\top D_{1,cl})
        \text{ exists with } P \succeq 0,\ \Phi \succ 0\},

    bracketed from below by :math:`\sigma_{\max}(D_{1,cl})`. Below it no :func:`soft_cost`
    exists; :func:`adversarial_cost` minimizes over the levels above it.

    Parameters
    ----------
    plant : Plant
    controller : Controller
        Must stabilize ``plant``.
    rel_tol : float, default 1e-9
        Relative width of the final bisection bracket.

    Returns
    -------
    float
        The upper (admissible) end of the final bracket, :math:`\ge \|G_{\delta z}\|_\infty`.

    Raises
    ------
    NotStableError
        The closed loop is unstable (the norm is infinite; ``details['spectral_radius']``).
    NotConvergedError
        The bisection did not close its bracket within its iteration bound
        (``details['history']``).
    ArgumentTypeError
        ``rel_tol`` is not a real number, or as :func:`closed_loop`.
    InvalidArgumentError
        ``rel_tol`` is not positive and finite, or as :func:`closed_loop`.
    ShapeError
        As :func:`closed_loop`.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> round(advrob.hinf_norm(plant, advrob.lqr(plant)), 4)
    4.8442
    """
    p, k = core_plant(plant), core_controller(controller)
    norm, _lo = _core.hinf_norm(p, k, real_scalar("rel_tol", rel_tol))
    return norm
