r"""Synthesis: nominal baselines, the paper's soft-constrained designs and Algorithm 2.

* :func:`lqr`, :func:`lqg`, :func:`kalman_predictor`: the nominal controllers.
* :func:`soft_robust_controller`: the optimal controller against the soft-penalized
  adversary at level :math:`\gamma` (Lemma 1 for state feedback, the robust predictor for
  state prediction, Lemma 2 with Algorithm 1 for output feedback).
* :func:`robust_controller`: Algorithm 2, the optimal controller for a hard budget
  :math:`\varepsilon`, by bisection on :math:`\gamma` until the designed controller's
  worst-case adversary has power :math:`\varepsilon`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Tuple

import numpy as np

from . import _core
from ._arrays import level, real_scalar
from ._boundary import from_core
from .controller import Controller
from .plant import Plant, core_plant

DEFAULT_REL_TOL = 1e-9


def lqr(plant: Plant) -> Controller:
    r"""The LQR state feedback :math:`u = F_\star x`,
    :math:`F_\star = -(R + B_2^\top P_\star B_2)^{-1} B_2^\top P_\star A`,
    :math:`P_\star = \mathrm{dare}(A, B_2, Q, R)`, with :math:`Q = C_1^\top C_1`,
    :math:`R = D_{12}^\top D_{12}`; needs a state-feedback plant. The nominal (:math:`\varepsilon = 0`)
    design of that kind: it minimizes :math:`NC` (theory page, "Algorithm 2").

    The gain is advrob's positive-feedback one, ``controller.D`` :math:`= F_\star`;
    python-control's ``dlqr`` returns :math:`K = -F_\star` (:math:`u = -K x`), which
    :meth:`Controller.from_negative_feedback` takes as it is.

    Parameters
    ----------
    plant : Plant
        State measured: :math:`C_2 = I`, :math:`D_{20} = 0`, :math:`D_{21} = 0` (as
        :meth:`~advrob.Plant.state_feedback` builds it), and :math:`C_1^\top D_{12} = 0`.

    Returns
    -------
    Controller
        The static gain :math:`D_k = F_\star`, shape ``(nu, nx)`` (``order == 0``).

    Raises
    ------
    InvalidArgumentError
        ``plant`` is not a :class:`~advrob.Plant`, does not measure the state (argument ``plant``),
        or has a cross weight :math:`C_1^\top D_{12} \ne 0` (argument ``D12``).
    NoSolutionError
        The Riccati equation has no verified stabilizing solution (:math:`(A, B_2)` not
        stabilizable, say); ``details`` has the best ``residual`` and ``spectral_radius``.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> K = advrob.lqr(plant)
    >>> K.order, K.D.shape, round(advrob.nominal_cost(plant, K), 6)
    (0, (1, 2), 7.0)
    """
    return Controller._wrap(_core.lqr(core_plant(plant)))


def kalman_predictor(plant: Plant) -> Controller:
    r"""The Kalman predictor gain :math:`L_\star = -(A\Sigma_\star C_2^\top + B_0 D_{20}^\top)
    (C_2 \Sigma_\star C_2^\top + D_{20} D_{20}^\top)^{-1}` as the static gain :math:`u = L_\star y`
    of a state-prediction plant, :math:`\Sigma_\star = \mathrm{dare}(A^\top, C_2^\top, B_0 B_0^\top,
    D_{20} D_{20}^\top, B_0 D_{20}^\top)`: the nominal (:math:`\varepsilon = 0`) design of that
    kind, minimizing :math:`NC` (the error's covariance).

    The sign is advrob's positive feedback: the prediction error is
    :math:`e_{t+1} = (A + L_\star C_2) e_t + \dots`, so :math:`L_\star` is the negative of the
    textbook predictor gain :math:`L_p` in :math:`\hat x_{t+1} = A \hat x_t + L_p (y_t - C_2 \hat x_t)`.

    Parameters
    ----------
    plant : Plant
        A state-prediction plant, as :meth:`~advrob.Plant.state_prediction` builds it
        (:math:`B_2 = I`).

    Returns
    -------
    Controller
        The static gain :math:`D_k = L_\star`, shape ``(nx, ny)`` (``order == 0``).

    Raises
    ------
    InvalidArgumentError
        ``plant`` is not a :class:`~advrob.Plant`, or is not a state-prediction plant
        (``details['argument'] == 'plant'``).
    NoSolutionError
        The filter Riccati equation has no verified stabilizing solution (:math:`(A, C_2)` not
        detectable, say); the message says "Kalman filter Riccati equation".

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_prediction", rho=0.5)
    >>> L = advrob.kalman_predictor(plant)
    >>> L.D.shape, round(advrob.nominal_cost(plant, L), 6)
    ((2, 1), 7.0)
    """
    return Controller._wrap(_core.kalman_predictor(core_plant(plant)))


def lqg(plant: Plant) -> Controller:
    r"""LQG in the paper's current-estimate form:
    :math:`\hat x_{t+1} = (A + B_2 F_\star)(I - L C_2)\hat x_t + (A + B_2 F_\star) L y_t`,
    :math:`u_t = F_\star (I - L C_2)\hat x_t + F_\star L y_t`, with
    :math:`L = \Sigma_\star C_2^\top (C_2 \Sigma_\star C_2^\top + D_{20} D_{20}^\top)^{-1}`
    (requires :math:`B_0 D_{20}^\top = 0`), where :math:`F_\star` is :func:`lqr`'s gain and
    :math:`\Sigma_\star` the filter Riccati solution of :func:`kalman_predictor`. The nominal
    (:math:`\varepsilon = 0`) output-feedback design, minimizing :math:`NC`.

    The controller maps :math:`y` to :math:`u` with the sign as written (positive feedback);
    as a python-control system (:meth:`Controller.to_statespace`) it closes the loop with
    ``control.feedback(P, K, sign=1)``, not the default negative feedback.

    Parameters
    ----------
    plant : Plant
        Any kind, with :math:`B_0 D_{20}^\top = 0` and :math:`C_1^\top D_{12} = 0`.

    Returns
    -------
    Controller
        Of order ``nx``: :math:`A_k = (A + B_2 F_\star)(I - L C_2)`,
        :math:`B_k = (A + B_2 F_\star) L`, :math:`C_k = F_\star (I - L C_2)`,
        :math:`D_k = F_\star L`.

    Raises
    ------
    InvalidArgumentError
        ``plant`` is not a :class:`~advrob.Plant`, :math:`B_0 D_{20}^\top \ne 0` (argument ``D20``),
        or :math:`C_1^\top D_{12} \ne 0` (argument ``D12``).
    NoSolutionError
        The control or the filter Riccati equation has no verified stabilizing solution.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> K = advrob.lqg(plant)
    >>> K.order, round(advrob.nominal_cost(plant, K), 6)
    (2, 21.75)
    """
    return Controller._wrap(_core.lqg(core_plant(plant)))


@dataclass(frozen=True)
class Lemma1:
    r"""Lemma 1 at level :math:`\gamma`: :math:`u = F x`, worst case :math:`\delta = E x + \Delta w`.

    Both gains are positive feedback, with the signs as written (python-control's ``dlqr``
    convention :math:`u = -K x` has :math:`K = -F`).

    Attributes
    ----------
    P : ndarray
        :math:`\mathrm{dare}(A, [B_1\ B_2], Q, \mathrm{blkdiag}(-\gamma^2 I, R))`.
    F, E, Delta : ndarray
        :math:`[E; F] = -\Psi^{-1}[B_1\ B_2]^\top P A`,
        :math:`\Delta = (\gamma^2 I - B_1^\top P B_1)^{-1} B_1^\top P B_0`.
    M : ndarray
        :math:`P + P B_1(\gamma^2 I - B_1^\top P B_1)^{-1} B_1^\top P`.
    Psi : ndarray
    gamma, cost : float
        The level and the soft cost :math:`\mathrm{tr}(M B_0 B_0^\top)`.
    residual, spectral_radius : float
        Diagnostics of the Riccati solve.
    """

    P: np.ndarray
    F: np.ndarray
    E: np.ndarray
    Delta: np.ndarray
    M: np.ndarray
    Psi: np.ndarray
    gamma: float
    cost: float
    residual: float
    spectral_radius: float

    @property
    def controller(self) -> Controller:
        """The static state feedback :math:`u = F x`."""
        return Controller.static(self.F)


def lemma1(plant: Plant, gamma: float) -> Lemma1:
    r"""Lemma 1: soft-constrained robust state feedback at level :math:`\gamma`, with the
    admissibility conditions :math:`P \succeq 0`, :math:`\gamma^2 I - B_1^\top P B_1 \succ 0`
    checked.

    .. math::

        P = \mathrm{dare}\bigl(A, [B_1\ B_2], Q, \mathrm{blkdiag}(-\gamma^2 I, R)\bigr), \qquad
        \begin{bmatrix} E \\ F \end{bmatrix} = -\Psi^{-1} [B_1\ B_2]^\top P A,

    :math:`\Psi = [B_1\ B_2]^\top P [B_1\ B_2] + \mathrm{blkdiag}(-\gamma^2 I, R)`, and
    :math:`\Delta`, :math:`M` as in :class:`Lemma1`: the controller :math:`u_t = F x_t`, the
    worst-case adversary :math:`\delta_t = E x_t + \Delta w_t`, the soft cost
    :math:`\mathrm{tr}(M B_0 B_0^\top)` (theory page, "Lemma 1", which corrects the sign of
    :math:`[E; F]`). Only :math:`A, B_0, B_1, B_2, Q, R` enter.

    Parameters
    ----------
    plant : Plant
        With :math:`C_1^\top D_{12} = 0`; the measurement matrices are not used.
    gamma : float
        The level :math:`\gamma > 0`.

    Returns
    -------
    Lemma1
        ``P``, ``M`` (shape ``(nx, nx)``), ``F`` (``(nu, nx)``), ``E`` (``(nd, nx)``), ``Delta``
        (``(nd, nw)``), ``Psi`` (``(nd + nu, nd + nu)``), ``gamma``, ``cost`` and the Riccati
        solve's ``residual`` and ``spectral_radius``; ``.controller`` is :math:`u = F x`.

    Raises
    ------
    NotAdmissibleError, NoSolutionError
        :math:`\gamma` is below the smallest admissible level (:func:`gamma_min`): the game
        Riccati equation has no stabilizing solution, or it violates :math:`P \succeq 0`,
        :math:`\gamma^2 I - B_1^\top P B_1 \succ 0` (``details['failed']``).
    ArgumentTypeError
        ``gamma`` is not a real number (a bool, a string, an array).
    InvalidArgumentError
        ``gamma`` is not finite and positive, or outside about ``[1.5e-154, 9.5e153]``, where
        :math:`\gamma^2` (which the equations hold) under- or overflows float64; ``plant`` is
        not a :class:`~advrob.Plant`, or has :math:`C_1^\top D_{12} \ne 0` (argument ``D12``).

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> sol = advrob.lemma1(plant, 6.0)
    >>> round(sol.cost, 6), sol.F.shape
    (9.251996, (1, 2))
    >>> round(advrob.soft_cost(plant, sol.controller, 6.0).cost, 6)  # the closed loop agrees
    9.251996
    """
    p = core_plant(plant)
    return from_core(Lemma1, _core.lemma1(p, level("gamma", gamma)))


def gamma_min(plant: Plant, rel_tol: float = DEFAULT_REL_TOL) -> float:
    r"""Smallest level :math:`\gamma` at which Lemma 1 is admissible (state feedback), to
    relative tolerance ``rel_tol`` (an admissible upper bound is returned):
    :math:`\gamma_{\min} = \inf\{\gamma > 0 : P_\gamma \succeq 0,\ \gamma^2 I - B_1^\top P_\gamma B_1 \succ 0\}`
    with :math:`P_\gamma` the stabilizing solution of :func:`lemma1`'s game Riccati equation, by
    bisection. Below it the adversary's gain is unbounded; Algorithm 2's designs approach it as
    :math:`\varepsilon \to \infty`. For every plant kind see :func:`gamma_inf`.

    Parameters
    ----------
    plant : Plant
        With :math:`C_1^\top D_{12} = 0`; only :math:`A, B_0, B_1, B_2, Q, R` enter (as in
        :func:`lemma1`).
    rel_tol : float, default 1e-9
        Relative width of the final bracket.

    Returns
    -------
    float
        The admissible upper end of the final bracket.

    Raises
    ------
    NotConvergedError
        No admissible level was found, or the bracket did not close within the iteration bound
        (e.g. :math:`(A, B_2)` not stabilizable); ``details['history']`` lists the levels tried.
    ArgumentTypeError
        ``rel_tol`` is not a real number.
    InvalidArgumentError
        ``rel_tol`` is not positive and finite, ``plant`` is not a :class:`~advrob.Plant`, or
        it has :math:`C_1^\top D_{12} \ne 0`.

    Examples
    --------
    >>> import advrob
    >>> round(advrob.gamma_min(advrob.examples.integrator("state_feedback", rho=0.5)), 4)
    3.284
    """
    p = core_plant(plant)
    return _core.gamma_min_state_feedback(p, real_scalar("rel_tol", rel_tol)).gamma


def soft_robust_controller(plant: Plant, gamma: float) -> Controller:
    r"""The optimal controller against the soft-penalized adversary at level :math:`\gamma`.

    Dispatches on ``plant.kind``: Lemma 1 (``"state_feedback"``), the robust predictor
    (``"state_prediction"``), Lemma 2 with Algorithm 1 (``"output_feedback"``). The controller
    :math:`K_\gamma` minimizes the soft cost
    :math:`J_\gamma(K) = \lim_T \frac1T \mathbb E \max_\delta \sum_t |z_t|^2 - \gamma^2 |\delta_t|^2`
    (theory page: "Lemma 1", "Lemma 2 and Algorithm 1"); the equations of each case are there.
    Output feedback and prediction start from a large :math:`\gamma` and continue down to the
    requested level (:attr:`SoftDesign.levels`).

    Parameters
    ----------
    plant : Plant
        Any kind; synthesis needs :math:`C_1^\top D_{12} = 0`.
    gamma : float
        The level :math:`\gamma > 0`, above :func:`gamma_inf`.

    Returns
    -------
    Controller
        State feedback: the static gain :math:`F`, shape ``(nu, nx)``; state prediction: the
        static gain :math:`L`, shape ``(nx, ny)``; output feedback: a controller of order ``nx``.

    Raises
    ------
    NotAdmissibleError, NoSolutionError
        No admissible design exists at ``gamma`` (at or below :func:`gamma_inf`): a game
        Riccati equation has no admissible stabilizing solution, or the continuation found no
        admissible gain (``details['lowest_gamma_reached']``).
    NotConvergedError
        Algorithm 1's alternation or the continuation stopped at its iteration bound
        (``details['iterations']``, ``details['last_change']``).
    ArgumentTypeError
        ``gamma`` is not a real number (a bool, a string, an array).
    InvalidArgumentError
        ``gamma`` is out of range (as in :func:`lemma1`), ``plant`` is not a :class:`~advrob.Plant`,
        or a condition of its kind fails (the cross weight: argument ``D12``).

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> K = advrob.soft_robust_controller(plant, 25.0)
    >>> K.order, round(advrob.soft_cost(plant, K, 25.0).cost, 4)
    (2, 22.8839)
    """
    p = core_plant(plant)
    return Controller._wrap(_core.soft_robust_controller(p, level("gamma", gamma)))


@dataclass(frozen=True)
class SoftDesign:
    r"""A soft-constrained design at level :math:`\gamma` with the algorithm's diagnostics.

    The result of :func:`soft_robust_design` (the core's ``riccati::SoftDesignReport``);
    ``SoftRobustDesign`` is the same class under its former name.

    Attributes
    ----------
    controller : Controller
        From :math:`y` to :math:`u`, positive feedback (:class:`Controller`).
    gamma : float
    algorithm_value : float
        The design algorithm's own value of the soft cost (Lemma 1's
        :math:`\mathrm{tr}(M B_0 B_0^\top)`; Algorithm 1's value for prediction and output
        feedback). With :math:`D_{21} \ne 0` and a controller with feedthrough, Algorithm 1's
        value is not the true cost (the proof assumes :math:`u_t` independent of :math:`w_t`).
    soft_cost : float
        The independent closed-loop evaluation :math:`J_\gamma(K)`: the truth.
    iterations : int
        Alternations of Algorithm 1 at :math:`\gamma` (0 for Lemma 1).
    final_change : float
        Last relative change of the gains or the value.
    gradient_norm : float
        Norm of the value's gradient in the gains at the solution (stationarity).
    levels : list of float
        Levels solved by the continuation on the way to :math:`\gamma`.
    matrices : dict
        ``Y`` (and ``L``, ``N``, ``Sigma`` where they exist).
    """

    controller: Controller
    gamma: float
    algorithm_value: float
    soft_cost: float
    iterations: int
    final_change: float
    gradient_norm: float
    levels: List[float]
    matrices: Dict[str, np.ndarray] = field(default_factory=dict)


#: The former name of :class:`SoftDesign`.
SoftRobustDesign = SoftDesign


def soft_robust_design(plant: Plant, gamma: float) -> SoftDesign:
    r""":func:`soft_robust_controller` with the algorithm's diagnostics and matrices.

    The same design :math:`K_\gamma = \arg\min_K J_\gamma(K)` (Lemma 1, the robust predictor,
    or Lemma 2 with Algorithm 1, by the plant's kind), reported with two values of its soft
    cost: ``soft_cost``, the independent closed-loop evaluation :math:`J_\gamma(K_\gamma)` of
    :func:`~advrob.soft_cost` (the truth), and ``algorithm_value``, the design algorithm's own
    value (Lemma 1's :math:`\mathrm{tr}(M B_0 B_0^\top)`; Algorithm 1's, which differs when
    :math:`D_{21} \ne 0`: theory page, "What Algorithm 1 reports when :math:`D_{21} \neq 0`").

    Parameters
    ----------
    plant : Plant
        Any kind; synthesis needs :math:`C_1^\top D_{12} = 0`.
    gamma : float
        The level :math:`\gamma > 0`, above :func:`gamma_inf`.

    Returns
    -------
    SoftDesign
        ``controller``, ``gamma``, ``algorithm_value``, ``soft_cost``, ``iterations`` (0 for
        Lemma 1), ``final_change``, ``gradient_norm``, ``levels`` (the continuation's levels,
        ending at ``gamma``) and ``matrices`` (``Y``; with ``L``, ``N``, ``Sigma`` for
        Algorithm 1).

    Raises
    ------
    NotAdmissibleError, NoSolutionError, NotConvergedError, ArgumentTypeError, InvalidArgumentError
        As :func:`soft_robust_controller`.

    Examples
    --------
    >>> import advrob
    >>> d = advrob.soft_robust_design(advrob.examples.integrator("output_feedback", rho=0.5), 25.0)
    >>> round(d.algorithm_value, 4), round(d.soft_cost, 4)  # D21 != 0: they differ
    (22.8672, 22.8839)
    """
    p = core_plant(plant)
    out = _core.soft_robust_design(p, level("gamma", gamma))
    return from_core(SoftDesign, out, controller=Controller._wrap(out.controller))


@dataclass(frozen=True)
class RobustDesign:
    r"""Result of Algorithm 2.

    Attributes
    ----------
    controller : Controller
        From :math:`y` to :math:`u`, positive feedback (:class:`Controller`).
    gamma : float
        The design level (``inf`` for ``eps = 0``, the nominal design).
    power : float
        Worst-case adversary power of the design at ``gamma`` (:math:`\approx \varepsilon`).
    eps : float
    at_boundary : bool
        The power stayed below ``eps`` down to the smallest feasible level.
    gamma_lo : float
        Lower end of the final bracket: infeasible, or its design's power exceeds ``eps``
        (``inf`` for ``eps = 0``).
    evaluations : int
        Designs computed during the search.
    history : list of (gamma, lo, hi)
        Every level evaluated, with the bracket after it.
    """

    controller: Controller
    gamma: float
    power: float
    eps: float
    at_boundary: bool
    gamma_lo: float
    evaluations: int
    history: List[Tuple[float, float, float]] = field(default_factory=list)


def robust_controller(plant: Plant, eps: float, rel_tol: float = DEFAULT_REL_TOL) -> RobustDesign:
    r"""Algorithm 2: the controller minimizing the hard adversarial cost :math:`AC_\varepsilon`.

    .. math::

        K^\star_\varepsilon = K_{\gamma^\star}, \quad p_{\gamma^\star}(K_{\gamma^\star}) = \varepsilon,
        \quad K_\gamma = \arg\min_K J_\gamma(K),

    minimizing :math:`AC_\varepsilon(K) = \min_\gamma J_\gamma(K) + \gamma^2\varepsilon` (theory
    page, "Algorithm 2"): :math:`\gamma^\star` is bracketed from above, then found by Illinois
    regula falsi on :math:`\log p_\gamma` vs :math:`\log\gamma` (bisection where a level is
    infeasible). ``eps = 0`` gives :func:`nominal_controller`'s design; when the power stays below
    ``eps`` down to the smallest feasible level, the design sits there (``at_boundary``).

    Parameters
    ----------
    plant : Plant
    eps : float
        Adversary budget, :math:`\ge 0`.
    rel_tol : float, default 1e-9
        Relative width of the final :math:`\gamma` bracket.

    Returns
    -------
    RobustDesign
        ``controller`` (:math:`K_{\gamma^\star}`, of :func:`soft_robust_controller`'s form),
        ``gamma`` (the bracket's feasible upper end; ``inf`` for ``eps = 0``), ``power`` (at
        most ``eps``), ``eps``, ``at_boundary``, ``gamma_lo``, ``evaluations`` and ``history``
        (``(gamma, lo, hi)`` per level evaluated).

    Raises
    ------
    NoSolutionError
        No level has a design because the plant cannot be stabilized: the nominal design's
        error (a Riccati equation without a verified stabilizing solution), as for ``eps = 0``.
    NotConvergedError
        The level search hit its bound on designs although the nominal design exists
        (``details['history']`` lists the levels).
    ArgumentTypeError
        ``eps`` or ``rel_tol`` is not a real number.
    InvalidArgumentError
        ``eps`` is negative or not finite, ``rel_tol`` not positive and finite, ``plant`` is
        not a :class:`~advrob.Plant`, or a condition of its kind fails (as
        :func:`nominal_controller`, :func:`soft_robust_controller`).

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> d = advrob.robust_controller(plant, 0.05)
    >>> round(d.gamma, 5), round(d.power, 6), d.at_boundary
    (6.66145, 0.05, False)
    >>> round(advrob.nominal_cost(plant, d.controller), 6)
    7.08338
    """
    p = core_plant(plant)
    return _robust_design(_core.robust_controller(p, real_scalar("eps", eps), real_scalar("rel_tol", rel_tol)))


def _robust_design(out: _core.RobustDesign) -> RobustDesign:
    """The public :class:`RobustDesign` of a core design."""
    return from_core(RobustDesign, out, controller=Controller._wrap(out.controller))


def nominal_controller(plant: Plant) -> Controller:
    r"""The nominal (:math:`\varepsilon = 0`) design :math:`K_\star` of the plant's kind: LQR
    for state feedback, the Kalman predictor for state prediction, LQG for output feedback
    (``riccati::nominal_controller``; Algorithm 2's design at ``eps = 0``).

    Parameters
    ----------
    plant : Plant

    Returns
    -------
    Controller

    Raises
    ------
    InvalidArgumentError
        ``plant`` is not a :class:`~advrob.Plant`, or LQG's assumption
        :math:`B_0 D_{20}^\top = 0` fails.
    NoSolutionError
        A Riccati equation of the design has no stabilizing solution.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> advrob.nominal_controller(plant).order
    2
    """
    return Controller._wrap(_core.nominal_controller(core_plant(plant)))


def gamma_inf(plant: Plant, rel_tol: float = 1e-6) -> float:
    r"""The smallest level :math:`\gamma_\infty = \inf\{\gamma : K_\gamma \text{ exists}\}` at
    which the plant's soft-constrained design exists, for every kind (``riccati::gamma_inf``).

    State feedback: the smallest level admissible in Lemma 1 (:func:`gamma_min`). Other kinds:
    bisection from :math:`0` on the existence of :func:`soft_robust_controller`'s design, each
    probe warm-started from the lowest level solved; when every level is feasible (an
    adversary the design cancels) a tiny upper bound, ``rel_tol`` times the first feasible
    level.

    Parameters
    ----------
    plant : Plant
    rel_tol : float, default 1e-6
        Relative width of the final bracket; its feasible upper end is returned.

    Returns
    -------
    float

    Raises
    ------
    NotConvergedError
        A probe's design did not converge; ``details['history']`` lists the levels probed.
    ArgumentTypeError
        ``rel_tol`` is not a real number.
    InvalidArgumentError
        ``rel_tol`` is not positive and finite, or ``plant`` is not a :class:`~advrob.Plant`.

    Examples
    --------
    >>> import advrob
    >>> round(advrob.gamma_inf(advrob.examples.integrator("state_feedback", rho=0.5)), 4)
    3.284
    """
    p = core_plant(plant)
    return _core.gamma_inf(p, real_scalar("rel_tol", rel_tol)).gamma
