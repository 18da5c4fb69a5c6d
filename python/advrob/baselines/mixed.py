r"""Mixed H2/H-infinity output-feedback synthesis by linear matrix inequalities (a baseline).

For the plant of :class:`advrob.Plant` and a full-order controller :math:`K`, the two closed-loop
maps are

* :math:`T_{wz}`, from the unit white noise :math:`w \sim \mathcal N(0, I)` (through :math:`B_0`,
  :math:`D_{20}`) to :math:`z`. Its squared H2 norm is the paper's nominal cost,

  .. math::

      \|T_{wz}\|_2^2 = \mathrm{tr}(C_{cl}\Sigma C_{cl}^\top + D_{0,cl} D_{0,cl}^\top) = NC(K), \qquad
      \Sigma = A_{cl}\Sigma A_{cl}^\top + B_{0,cl} B_{0,cl}^\top,

  with the same weights :math:`|z|^2 = x^\top Q x + u^\top R u` as every other design here;
* :math:`T_{\delta z}`, from the adversary :math:`\delta` (through :math:`B_1`, :math:`D_{21}`) to
  :math:`z`, whose H-infinity norm is bounded.

:func:`mixed_h2_hinf` solves :math:`\min \|T_{wz}\|_2` subject to :math:`\|T_{\delta z}\|_\infty < \gamma`
with one closed-loop Lyapunov matrix for both (the multiobjective LMI approach of Scherer, Gahinet
and Chilali, 1997, discrete time). With :math:`\mathbf X = [[X, U], [U^\top, \cdot]]`,
:math:`\mathbf X^{-1} = [[Y, V], [V^\top, \cdot]]` and the change of variables

.. math::

    \hat D = D_k,\quad \hat C = C_k V^\top + D_k C_2 Y,\quad \hat B = U B_k + X B_2 D_k,\quad
    \hat K = X(A + B_2 D_k C_2)Y + X B_2 C_k V^\top + U B_k C_2 Y + U A_k V^\top,

the congruence :math:`\Pi_1 = [[Y, I], [V^\top, 0]]` makes the closed-loop data affine:
:math:`\mathcal X = [[Y, I], [I, X]]`,
:math:`\mathcal A = [[AY + B_2\hat C,\ A + B_2\hat D C_2], [\hat K,\ XA + \hat B C_2]]`,
:math:`\mathcal B_i = [B_i + B_2\hat D D_{2i};\ XB_i + \hat B D_{2i}]`,
:math:`\mathcal C = [C_1 Y + D_{12}\hat C,\ C_1 + D_{12}\hat D C_2]`,
:math:`\mathcal D_i = D_{12}\hat D D_{2i}`, and the constraints are

.. math::

    \begin{bmatrix} \mathcal X & \mathcal A & \mathcal B_1 & 0 \\ \cdot & \mathcal X & 0 & \mathcal C^\top \\
    \cdot & \cdot & \gamma I & \mathcal D_1^\top \\ \cdot & \cdot & \cdot & \gamma I \end{bmatrix} \succ 0
    \quad (\text{bounded real lemma}), \qquad
    \begin{bmatrix} \mathcal X & \mathcal A & \mathcal B_0 \\ \cdot & \mathcal X & 0 \\ \cdot & \cdot & I \end{bmatrix} \succ 0,
    \quad
    \begin{bmatrix} Z & \mathcal C & \mathcal D_0 \\ \cdot & \mathcal X & 0 \\ \cdot & \cdot & I \end{bmatrix} \succ 0,

minimizing :math:`\mathrm{tr}\, Z \ge \|T_{wz}\|_2^2`. The controller is recovered from
:math:`UV^\top = I - XY` (balanced SVD factors). The common Lyapunov matrix makes the LMI value an
upper bound only, and it couples the objectives: the LMIs are feasible only for bounds
somewhat above the H-infinity optimum (:func:`hinf_optimum`, the bounded real lemma alone), and
the result depends on the scale of the noise relative to the adversary. This is the method of
MATLAB's ``h2hinfsyn`` too. So the reported norms (:class:`MixedDesign`) come from an independent
closed-loop evaluation of the recovered controller: :func:`advrob.nominal_cost` (H2) and
:func:`advrob.hinf_norm` (H-infinity, verified Riccati bisection).

cvxpy and Clarabel are the optional ``baselines`` extra (``pip install 'advrob[baselines]'``);
they are imported only when a design is computed.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from types import ModuleType
from typing import TYPE_CHECKING, Any, List, Optional, Tuple, Union

import numpy as np

from .. import _optional
from ..controller import Controller
from ..errors import AdvrobError, InvalidArgumentError, NoSolutionError
from ..evaluation import closed_loop, hinf_norm, nominal_cost
from ..plant import Plant

if TYPE_CHECKING:
    # For annotations only: cvxpy is imported at run time through _cvxpy(), so that a missing
    # `baselines` extra gives one line naming it.
    from cvxpy import Expression, Problem, Variable
    from cvxpy.constraints.constraint import Constraint

#: Strictness margin of the LMIs (solvers return boundary points): relative to gamma for the
#: bounded real lemma, absolute for the H2 inequalities.
LMI_MARGIN = 1e-7
#: A recovered controller counts as meeting the bound when its verified norm is at most this
#: factor above it (the solver's tolerance; the LMI itself is strict).
BOUND_SLACK = 1.0 + 1e-4


def _cvxpy() -> ModuleType:
    cvxpy = _optional.require("cvxpy", "baselines", "advrob.baselines.mixed")
    if "CLARABEL" not in cvxpy.installed_solvers():
        raise ImportError("advrob.baselines.mixed needs the Clarabel solver for cvxpy: pip install 'advrob[baselines]'")
    return cvxpy


@dataclass(frozen=True)
class MixedLmiSolution:
    r"""One solve of the mixed LMIs at a fixed level (before independent evaluation).

    Attributes
    ----------
    controller : Controller
        The recovered full-order controller.
    gamma : float
        The H-infinity level imposed.
    h2_bound : float
        :math:`\sqrt{\mathrm{tr}\,Z}`, the LMI's upper bound on :math:`\|T_{wz}\|_2`.
    status : str
        The solver's status.
    xy_condition : float
        Condition number of :math:`I - XY` (large means the recovery lost digits).
    """

    controller: Controller
    gamma: float
    h2_bound: float
    status: str
    xy_condition: float


class _Lmis:
    """The affine closed-loop data of the change of variables (module docstring) and its LMIs."""

    def __init__(self, cp: ModuleType, plant: Plant) -> None:
        names = ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21")
        A, B0, B1, B2, C1, D12, C2, D20, D21 = (np.asarray(getattr(plant, k)) for k in names)
        self.cp, self.A, self.B2, self.C2 = cp, A, B2, C2
        n, nu, ny = A.shape[0], B2.shape[1], C2.shape[0]
        self.n, self.nw, self.nd, self.nz = n, B0.shape[1], B1.shape[1], C1.shape[0]
        self.X, self.Y = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True)
        self.Kh, self.Bh = cp.Variable((n, n)), cp.Variable((n, ny))
        self.Ch, self.Dh = cp.Variable((nu, n)), cp.Variable((nu, ny))
        X, Y, Kh, Bh, Ch, Dh, I = self.X, self.Y, self.Kh, self.Bh, self.Ch, self.Dh, np.eye(n)
        self.Xc = cp.bmat([[Y, I], [I, X]])
        self.Ac = cp.bmat([[A @ Y + B2 @ Ch, A + B2 @ Dh @ C2], [Kh, X @ A + Bh @ C2]])
        self.Cc = cp.bmat([[C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2]])
        self.B0c = cp.bmat([[B0 + B2 @ Dh @ D20], [X @ B0 + Bh @ D20]])
        self.B1c = cp.bmat([[B1 + B2 @ Dh @ D21], [X @ B1 + Bh @ D21]])
        self.D0c, self.D1c = D12 @ Dh @ D20, D12 @ Dh @ D21

    def hinf(self, gamma: Union[float, Variable]) -> Expression:
        """Bounded real lemma, :math:`\\|T_{\\delta z}\\|_\\infty < \\gamma` (``gamma`` may be a variable)."""
        cp, n, nd, nz, O = self.cp, self.n, self.nd, self.nz, np.zeros
        lmi: Expression = cp.bmat([
            [self.Xc, self.Ac, self.B1c, O((2 * n, nz))],
            [self.Ac.T, self.Xc, O((2 * n, nd)), self.Cc.T],
            [self.B1c.T, O((nd, 2 * n)), gamma * np.eye(nd), self.D1c.T],
            [O((nz, 2 * n)), self.Cc, self.D1c, gamma * np.eye(nz)],
        ])
        return lmi

    def h2(self, Z: Variable) -> List[Expression]:
        r""":math:`\mathrm{tr}\, Z > \|T_{wz}\|_2^2` (the Gramian and output LMIs)."""
        cp, n, nw, O = self.cp, self.n, self.nw, np.zeros
        state = cp.bmat([[self.Xc, self.Ac, self.B0c], [self.Ac.T, self.Xc, O((2 * n, nw))], [self.B0c.T, O((nw, 2 * n)), np.eye(nw)]])
        out = cp.bmat([[Z, self.Cc, self.D0c], [self.Cc.T, self.Xc, O((2 * n, nw))], [self.D0c.T, O((nw, 2 * n)), np.eye(nw)]])
        return [state, out]

    def controller(self) -> Tuple[Controller, float]:
        return _recover(self.A, self.B2, self.C2, *(v.value for v in (self.X, self.Y, self.Kh, self.Bh, self.Ch, self.Dh)))


def _solve(cp: ModuleType, problem: Problem, what: str, gamma: float) -> None:
    try:
        with warnings.catch_warnings():
            # "optimal_inaccurate" is accepted here: every controller is verified independently.
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver="CLARABEL")
    except cp.error.SolverError as err:
        raise NoSolutionError(f"{what}: solver failed: {err}", {"gamma": gamma, "status": "solver_error"}) from err
    if problem.status not in ("optimal", "optimal_inaccurate"):
        raise NoSolutionError(f"{what}: solver status {problem.status}", {"gamma": gamma, "status": problem.status})


def _strict(cp: ModuleType, M: Expression, margin: float) -> Constraint:
    constraint: Constraint = (M + M.T) / 2 >> margin * np.eye(M.shape[0])
    return constraint


def _check_positive(name: str, value: Any) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InvalidArgumentError(f"argument `{name}` must be a positive finite number, got {value!r}", {"argument": name})


def mixed_lmi(plant: Plant, gamma: float) -> MixedLmiSolution:
    r"""Solve the mixed LMIs (module docstring) at level ``gamma`` and recover the controller.

    Parameters
    ----------
    plant : Plant
        Any kind (the LMIs use all nine matrices).
    gamma : float
        H-infinity bound on :math:`T_{\delta z}`, > 0.

    Returns
    -------
    MixedLmiSolution

    Raises
    ------
    NoSolutionError
        The LMIs are infeasible at ``gamma`` or the solver failed (``details['status']``).
    InvalidArgumentError
        ``gamma`` is not a positive finite number.
    ImportError
        cvxpy/Clarabel are missing (the ``baselines`` extra).

    Examples
    --------
    >>> import advrob
    >>> from advrob.baselines.mixed import mixed_lmi
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> sol = mixed_lmi(plant, 50.0)
    >>> K = sol.controller
    >>> sol.status, K.order, bool(advrob.hinf_norm(plant, K) < 50.0)
    ('optimal', 2, True)
    >>> bool(advrob.nominal_cost(plant, K) <= sol.h2_bound**2)   # NC = ||T_wz||_2^2
    True
    """
    _check_positive("gamma", gamma)
    cp = _cvxpy()
    lmis = _Lmis(cp, plant)
    Z = cp.Variable((lmis.nz, lmis.nz), symmetric=True)
    # Strictness margins scaled to each inequality's own level.
    constraints = [_strict(cp, lmis.hinf(gamma), LMI_MARGIN * gamma)] + [_strict(cp, M, LMI_MARGIN) for M in lmis.h2(Z)]
    problem = cp.Problem(cp.Minimize(cp.trace(Z)), constraints)
    _solve(cp, problem, f"mixed LMIs at gamma = {gamma:.6g}", gamma)
    controller, cond = _recovered(lmis, gamma)
    return MixedLmiSolution(controller, float(gamma), float(np.sqrt(max(np.trace(Z.value), 0.0))), problem.status, cond)


def _recover(
    A: np.ndarray, B2: np.ndarray, C2: np.ndarray, X: np.ndarray, Y: np.ndarray, Kh: np.ndarray, Bh: np.ndarray,
    Ch: np.ndarray, Dh: np.ndarray,
) -> Tuple[Controller, float]:
    r"""Invert the change of variables: :math:`UV^\top = I - XY` by a balanced SVD split.

    Returns the controller and the condition number of :math:`I - XY`."""
    Us, s, Vt = np.linalg.svd(np.eye(A.shape[0]) - X @ Y)
    if not s[-1] > 0:
        raise NoSolutionError("LMIs: I - XY is singular, no full-order controller can be recovered", {"status": "singular"})
    U, V = Us * np.sqrt(s), Vt.T * np.sqrt(s)
    Dk = Dh
    Ck = np.linalg.solve(V, (Ch - Dk @ C2 @ Y).T).T
    Bk = np.linalg.solve(U, Bh - X @ B2 @ Dk)
    rest = Kh - X @ (A + B2 @ Dk @ C2) @ Y - X @ B2 @ Ck @ V.T - U @ Bk @ C2 @ Y
    Ak = np.linalg.solve(V, np.linalg.solve(U, rest).T).T
    return Controller(Ak, Bk, Ck, Dk), float(s[0] / s[-1])


def _recovered(lmis: _Lmis, gamma: float) -> Tuple[Controller, float]:
    try:
        return lmis.controller()
    except (np.linalg.LinAlgError, TypeError) as err:
        raise NoSolutionError(f"LMIs at gamma = {gamma:.6g}: controller recovery failed: {err}",
                              {"gamma": gamma, "status": "recovery_failed"}) from err


@dataclass(frozen=True)
class HinfOptimum:
    r"""The smallest H-infinity level of the bounded real lemma LMI alone (no H2 objective).

    Attributes
    ----------
    gamma : float
        The LMI's optimal level :math:`\gamma_\star`: within the solver's tolerance, no LTI
        controller achieves :math:`\|T_{\delta z}\|_\infty < \gamma_\star` (the single-objective LMI
        is exact for full-order controllers, and full order suffices).
    controller : Controller
        A controller recovered slightly inside the optimum, at :math:`\gamma_\star(1 + \text{margin})`
        (the optimum itself is a boundary point where the recovery is ill-conditioned).
    hinf_norm : float
        Its verified norm (:func:`advrob.hinf_norm`): an achieved level, :math:`\ge \gamma_\star`.
    status : str
    """

    gamma: float
    controller: Controller
    hinf_norm: float
    status: str


def _verified(plant: Plant, controller: Controller, level: float) -> Optional[Tuple[Controller, float]]:
    """``(controller, verified norm)`` if the controller stabilizes and meets ``level``, else None."""
    try:
        norm = hinf_norm(plant, controller)
    except AdvrobError:
        return None
    return (controller, norm) if norm <= level * BOUND_SLACK else None


def hinf_optimum(plant: Plant, margin: float = 1e-3) -> HinfOptimum:
    r"""Minimize :math:`\gamma` subject to the bounded real lemma LMI (module docstring): the optimal
    discrete-time output-feedback H-infinity level from :math:`\delta` to :math:`z`.

    Parameters
    ----------
    plant : Plant
    margin : float, default 1e-3
        Relative margin above :math:`\gamma_\star` at which the returned controller is recovered
        (at 3 or 10 times it where the LMI solver fails at that level:
        :data:`RECOVERY_WIDENING`).

    Returns
    -------
    HinfOptimum
        The optimal level, the controller recovered at the margin above it and its verified norm.

    Raises
    ------
    NoSolutionError
        The solver failed on the optimum's LMI, or no controller recovered at
        :math:`\gamma_\star(1 + k\,\text{margin})`, :math:`k \in \{1, 3, 10\}`, meets its level on
        independent evaluation.

    Examples
    --------
    >>> import advrob
    >>> from advrob.baselines.mixed import hinf_optimum
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> opt = hinf_optimum(plant)
    >>> round(opt.gamma, 2), bool(opt.gamma <= opt.hinf_norm <= opt.gamma * (1 + 1e-3))
    (6.19, True)
    """
    _check_positive("margin", margin)
    cp = _cvxpy()
    lmis = _Lmis(cp, plant)
    gamma = cp.Variable()
    problem = cp.Problem(cp.Minimize(gamma), [_strict(cp, lmis.hinf(gamma), 0.0)])
    _solve(cp, problem, "H-infinity LMI", math.nan)
    optimum, level = float(gamma.value), float(gamma.value) * (1 + margin)
    found = _verified(plant, *_recovered(lmis, optimum)[:1], level)
    for widen in RECOVERY_WIDENING:
        if found is not None:
            break
        level = optimum * (1 + widen * margin)
        found = _recovered_inside(cp, plant, level)
    if found is None:
        raise NoSolutionError(f"H-infinity LMI: no controller recovered near gamma = {optimum:.6g} meets {level:.6g}",
                              {"gamma": level, "status": "bound_not_met"})
    controller, norm = found
    return HinfOptimum(optimum, controller, norm, problem.status)


#: Multiples of ``margin`` at which :func:`hinf_optimum` recovers a controller from a strictly
#: feasible point. Clarabel can fail on that problem just above the optimum (measured on Figure
#: 4's cart-pole at l0 = 0.9: solver error at 1e-3, solved at 3e-3 with norm 1097.54 against the
#: optimum 1095.59), so two wider levels are tried before giving up.
RECOVERY_WIDENING = (1.0, 3.0, 10.0)


def _recovered_inside(cp: ModuleType, plant: Plant, level: float) -> Optional[Tuple[Controller, float]]:
    """A verified controller recovered from a strictly feasible point of the H-infinity LMI at
    ``level`` (the optimum itself is a boundary point; the trace objective keeps the solver's
    iterates bounded), or None when the solver fails there or the controller misses ``level``."""
    inner = _Lmis(cp, plant)
    check = cp.Problem(cp.Minimize(cp.trace(inner.X) + cp.trace(inner.Y)), [_strict(cp, inner.hinf(level), LMI_MARGIN * level)])
    try:
        _solve(cp, check, f"H-infinity LMI at gamma = {level:.6g}", level)
    except NoSolutionError:
        return None
    return _verified(plant, _recovered(inner, level)[0], level)


@dataclass(frozen=True)
class MixedDesign:
    r"""A mixed H2/H-infinity design, with norms from an independent closed-loop evaluation.

    Attributes
    ----------
    controller : Controller
    requested_bound : float
        The H-infinity bound asked for.
    bound : float
        The bound actually imposed: ``requested_bound`` if feasible, otherwise the nearest
        feasible bound above it found by bisection (within ``rel_tol``).
    feasible_at_request : bool
    h2_norm : float
        :math:`\|T_{wz}\|_2 = \sqrt{NC(K)}`, evaluated by :func:`advrob.nominal_cost`.
    nominal_cost : float
        :math:`NC(K) = \|T_{wz}\|_2^2`, comparable with every other design's nominal cost.
    hinf_norm : float
        :math:`\|T_{\delta z}\|_\infty`, evaluated by :func:`advrob.hinf_norm`.
    lmi_h2_bound : float
        The LMI's own bound :math:`\sqrt{\mathrm{tr}\, Z}` (a diagnostic, :math:`\ge` ``h2_norm``).
    spectral_radius : float
        Of the closed loop.
    hinf_optimum : float or None
        :math:`\gamma_\star` of :func:`hinf_optimum` when the requested bound was infeasible (no
        controller at all meets a bound below it); None when it was not needed.
    history : list of (bound, outcome)
        Every level tried: ``"feasible"``, the solver's status (``"infeasible"`` is a
        certificate; ``"solver_error"`` is a numerical failure, treated as infeasible), or why
        the recovered controller was refused.
    """

    controller: Controller
    requested_bound: float
    bound: float
    feasible_at_request: bool
    h2_norm: float
    nominal_cost: float
    hinf_norm: float
    lmi_h2_bound: float
    spectral_radius: float
    hinf_optimum: Optional[float]
    history: List[Tuple[float, str]] = field(default_factory=list)


def _attempt(plant: Plant, gamma: float) -> Tuple[Optional[Tuple[MixedLmiSolution, float, float]], str]:
    """A verified design at ``gamma`` (or None) and the outcome: the solver's word is not enough,
    the recovered controller must stabilize and meet the bound on independent evaluation."""
    try:
        sol = mixed_lmi(plant, gamma)
    except NoSolutionError as err:
        return None, str(err.details.get("status", "no_solution"))
    try:
        norm = hinf_norm(plant, sol.controller)
        nc = nominal_cost(plant, sol.controller)
    except AdvrobError as err:
        return None, f"recovered controller fails evaluation ({type(err).__name__})"
    if not (norm <= gamma * BOUND_SLACK and math.isfinite(nc)):
        return None, f"recovered controller has H-infinity norm {norm:.6g} above the bound"
    return (sol, norm, nc), "feasible"


def mixed_h2_hinf(plant: Plant, hinf_bound: float, rel_tol: float = 1e-2, max_doublings: int = 30) -> MixedDesign:
    r"""Minimize :math:`\|T_{wz}\|_2` subject to :math:`\|T_{\delta z}\|_\infty < \gamma` (discrete time,
    full-order output feedback; module docstring for the LMIs).

    If ``hinf_bound`` is infeasible, the bound is raised to the nearest feasible one: the search
    starts at the H-infinity optimum :math:`\gamma_\star` (:func:`hinf_optimum`; no bound below it is
    feasible), grows the bound by factors of 1.25 until feasible, then bisects to relative
    width ``rel_tol``; the design returned is at the feasible end. "Feasible" means the solver
    found a point *and* the recovered controller's verified H-infinity norm is at most the bound
    (times :data:`BOUND_SLACK`).

    Parameters
    ----------
    plant : Plant
    hinf_bound : float
        :math:`\gamma > 0`.
    rel_tol : float, default 1e-2
        Relative width of the final bracket when the requested bound is infeasible.
    max_doublings : int, default 30
        Growth steps allowed before giving up.

    Returns
    -------
    MixedDesign

    Raises
    ------
    NoSolutionError
        No feasible bound found.
    InvalidArgumentError
        ``hinf_bound`` or ``rel_tol`` out of range.

    Examples
    --------
    >>> import advrob
    >>> from advrob.baselines.mixed import mixed_h2_hinf
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> d = mixed_h2_hinf(plant, 50.0)
    >>> d.feasible_at_request, d.hinf_norm < 50.0, d.nominal_cost >= advrob.nominal_cost(plant, advrob.lqg(plant))
    (True, True, True)
    """
    _check_positive("hinf_bound", hinf_bound)
    if not 0 < rel_tol < 1:
        raise InvalidArgumentError(f"argument `rel_tol` must be in (0, 1), got {rel_tol!r}", {"argument": "rel_tol"})
    history: List[Tuple[float, str]] = []

    def attempt(gamma: float) -> Optional[Tuple[MixedLmiSolution, float, float]]:
        out, outcome = _attempt(plant, gamma)
        history.append((gamma, outcome))
        return out

    requested = float(hinf_bound)
    best, optimum = attempt(requested), None
    lo = hi = requested
    if best is None:
        optimum = hinf_optimum(plant).gamma
        lo = max(requested, optimum)
        hi = lo
        for _ in range(max_doublings):
            hi *= 1.25
            best = attempt(hi)
            if best is not None:
                break
            lo = hi
        if best is None:
            raise NoSolutionError(f"mixed H2/H-infinity: no feasible bound up to {hi:.6g}",
                                  {"requested_bound": requested, "history": history})
        while hi - lo > rel_tol * hi:
            mid = math.sqrt(lo * hi)
            out = attempt(mid)
            if out is None:
                lo = mid
            else:
                hi, best = mid, out
    sol, norm, nc = best
    rho = float(max(abs(np.linalg.eigvals(closed_loop(plant, sol.controller).A))))
    return MixedDesign(
        controller=sol.controller, requested_bound=requested, bound=hi, feasible_at_request=history[0][1] == "feasible",
        h2_norm=math.sqrt(nc), nominal_cost=nc, hinf_norm=norm, lmi_h2_bound=sol.h2_bound, spectral_radius=rho,
        hinf_optimum=optimum, history=history,
    )


__all__ = [
    "MixedDesign", "MixedLmiSolution", "HinfOptimum", "mixed_lmi", "mixed_h2_hinf", "hinf_optimum", "LMI_MARGIN", "BOUND_SLACK",
]
