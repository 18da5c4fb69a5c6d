r"""The ingredients of the tradeoff bounds: gramians, the transient constant :math:`\tau`, the
levels :math:`\gamma_\infty` and :math:`\tilde\gamma_\infty`, the nominal design and the excess
nominal cost every theorem bounds; and the DARE perturbation bound Theorems 3 and 5 share."""

from __future__ import annotations

from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np

from ... import synthesis
from ..._arrays import as_matrix
from ...controller import Controller
from ...errors import InvalidArgumentError, NotConvergedError
from ...evaluation import hinf_norm, nominal_cost
from ...lyapunov import dlyap
from ...plant import Plant
from ...synthesis import soft_robust_controller
from .bound import Bound, Condition, _norm, _smin, _spectral_radius


def controllability_gramian(A: Any, B: Any, steps: Optional[int] = None) -> np.ndarray:
    r"""The :math:`\ell`-step or infinite controllability gramian.

    .. math:: W_\ell(A, B) = \sum_{t=0}^{\ell-1} A^t B B^\top (A^t)^\top, \qquad
              W_\infty(A, B) = \lim_{\ell\to\infty} W_\ell(A, B) = \mathrm{dlyap}(A, BB^\top).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    steps : int, optional
        :math:`\ell \ge 1`; ``None`` gives :math:`W_\infty`, which needs :math:`\rho(A) < 1`.

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    NotStableError
        ``steps=None`` and :math:`\rho(A) \ge 1`.
    InvalidArgumentError
        ``steps < 1``.

    Notes
    -----
    The paper prints the sum up to :math:`t = \ell` (:math:`\ell + 1` terms). Its scalar
    specialization (Proposition for Theorem 7, ":math:`\ell = 1`", factor
    :math:`1 + |c|^{-1} = 1 + \sigma_{\min}(W_1)^{-1/2}`) and Mania et al.'s
    :math:`\ell`-step controllability matrix :math:`[B, AB, \dots, A^{\ell-1}B]` both use
    :math:`\ell` terms, so that is the definition here.

    Examples
    --------
    >>> import numpy as np, advrob.paper.bounds as b
    >>> A, B = np.array([[0.5, 1.0], [0.0, 0.5]]), np.array([[0.0], [1.0]])
    >>> b.controllability_gramian(A, B, steps=2)      # B B' + A B B' A'
    array([[1.  , 0.5 ],
           [0.5 , 1.25]])
    >>> W = b.controllability_gramian(A, B)            # the infinite sum
    >>> bool(np.allclose(W, A @ W @ A.T + B @ B.T))
    True
    """
    A, B = as_matrix("A", A), as_matrix("B", B)
    if steps is None:
        return dlyap(A, B @ B.T)
    if int(steps) < 1:
        raise InvalidArgumentError(f"argument `steps` must be >= 1, got {steps}", {"argument": "steps"})
    W, term = np.zeros((A.shape[0], A.shape[0])), B
    for _ in range(int(steps)):
        W += term @ term.T
        term = A @ term
    return W


def observability_gramian(A: Any, C: Any, steps: Optional[int] = None) -> np.ndarray:
    r"""The :math:`\ell`-step or infinite observability gramian, by duality.

    .. math:: W_\ell(A^\top, C^\top) = \sum_{t=0}^{\ell-1} (A^t)^\top C^\top C A^t

    (``steps=None``: the infinite sum, :math:`\mathrm{dlyap}(A^\top, C^\top C)`).

    Parameters
    ----------
    A : array_like, shape (n, n)
    C : array_like, shape (p, n)
    steps : int, optional
        As in :func:`controllability_gramian`.

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    NotStableError
        ``steps=None`` and :math:`\rho(A) \ge 1`.
    InvalidArgumentError
        ``steps < 1``.

    Examples
    --------
    >>> import numpy as np, advrob.paper.bounds as b
    >>> A, C = np.array([[0.5, 1.0], [0.0, 0.5]]), np.array([[1.0, 0.0]])
    >>> b.observability_gramian(A, C, steps=2)         # C'C + A'C'C A
    array([[1.25, 0.5 ],
           [0.5 , 1.  ]])
    """
    return controllability_gramian(as_matrix("A", A).T, as_matrix("C", C).T, steps)


def tau(A: Any, rho: float, max_power: int = 1_000_000) -> float:
    r"""The transient constant :math:`\tau(A, \rho) = \sup_{k \ge 0} \|A^k\| \rho^{-k}`.

    Finite for :math:`\rho > \rho(A)`. Computed exactly: once :math:`\|(A/\rho)^{k_0}\| < 1`,
    submultiplicativity bounds every later power by an earlier one, so the supremum is the
    maximum over :math:`k < k_0`.

    Parameters
    ----------
    A : array_like, shape (n, n)
    rho : float
        Must exceed the spectral radius of ``A``.
    max_power : int, default 1e6
        Give up (``NotConvergedError``) if :math:`\|(A/\rho)^k\| \ge 1` up to this power.

    Returns
    -------
    float
        :math:`\ge 1` (the :math:`k = 0` term).

    Raises
    ------
    InvalidArgumentError
        :math:`\rho \le \rho(A)` (the supremum is infinite, or :math:`\rho \le 0`).
    NotConvergedError
        :math:`\rho` so close to :math:`\rho(A)` that ``max_power`` powers do not suffice.

    Examples
    --------
    >>> import numpy as np, advrob.paper.bounds as b
    >>> round(b.tau(np.array([[0.5, 1.0], [0.0, 0.5]]), 0.6), 4)
    4.0586
    """
    A = as_matrix("A", A)
    radius = _spectral_radius(A)
    if not rho > radius or rho <= 0:
        raise InvalidArgumentError(
            f"tau(A, rho) needs rho > spectral radius {radius:.6g}, got {rho}", {"argument": "rho"}
        )
    step, power, best = A / rho, np.eye(A.shape[0]), 1.0
    for _ in range(max_power):
        power = power @ step
        size = _norm(power)
        if size < 1.0:
            return best
        best = max(best, size)
    raise NotConvergedError(f"tau(A, {rho}) did not settle within {max_power} powers", {"max_power": max_power})


def gamma_inf(plant: Plant, rel_tol: float = 1e-6) -> float:
    r"""The smallest level :math:`\gamma_\infty` at which the soft-constrained design exists.

    State feedback: the smallest :math:`\gamma` admissible in Lemma 1 (the optimal closed-loop
    H-infinity norm from :math:`\delta` to :math:`z`), :func:`advrob.gamma_min`. Other plants: the
    smallest :math:`\gamma` at which :func:`advrob.soft_robust_controller` succeeds (the paper's
    :math:`\underline\gamma` in Section 4), by the core's bisection from :math:`0`
    (``riccati::gamma_inf``), assuming the feasible levels form a half line. Each probe is a
    design warm-started from the lowest level already solved (continuation). When every level
    is feasible (an adversary the predictor cancels) the result is a tiny upper bound,
    ``rel_tol`` times the first feasible level, not an error.

    Parameters
    ----------
    plant : Plant
    rel_tol : float, default 1e-6
        Relative width of the final bracket; its feasible end is returned.

    Returns
    -------
    float
        The feasible upper end of the final bracket.

    Raises
    ------
    NotConvergedError
        A probe's design did not converge (nothing was shown infeasible there);
        ``details['history']`` lists the levels probed.
    InvalidArgumentError
        ``rel_tol`` is not positive and finite.

    Examples
    --------
    >>> import advrob, advrob.paper.bounds as b
    >>> round(b.gamma_inf(advrob.examples.integrator("state_feedback", rho=0.5)), 4)
    3.284
    """
    return synthesis.gamma_inf(plant, rel_tol)


def nominal_hinf_norm(plant: Plant) -> float:
    r""":math:`\tilde\gamma_\infty`: the closed-loop H-infinity norm from :math:`\delta` to
    :math:`z` under the nominal design (:func:`nominal_design`), :func:`advrob.hinf_norm`.

    Parameters
    ----------
    plant : Plant

    Returns
    -------
    float

    Raises
    ------
    NoSolutionError
        The nominal design cannot be computed or its loop is unstable (:func:`advrob.hinf_norm`).

    Examples
    --------
    >>> import advrob, advrob.paper.bounds as b
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> round(b.nominal_hinf_norm(plant), 4), round(b.gamma_inf(plant), 4)   # LQR's norm exceeds gamma_inf
    (4.8442, 3.284)
    """
    return hinf_norm(plant, nominal_design(plant))


def nominal_design(plant: Plant) -> Controller:
    r"""The nominal (:math:`\varepsilon = 0`) design :math:`K_\star`: LQR for state feedback, the
    Kalman predictor for state prediction, LQG for output feedback.

    Parameters
    ----------
    plant : Plant

    Returns
    -------
    Controller

    Raises
    ------
    NoSolutionError
        No stabilizing nominal design exists (the Riccati equation has no stabilizing solution).

    Examples
    --------
    >>> import advrob, advrob.paper.bounds as b
    >>> b.nominal_design(advrob.examples.integrator("output_feedback", rho=0.5)).order  # LQG
    2
    """
    return synthesis.nominal_controller(plant)


def excess_nominal_cost(plant: Plant, gamma: float) -> float:
    r"""The quantity every theorem bounds:

    .. math:: \Delta(\gamma) = NC(K_\gamma) - NC(K_\star)

    with :math:`K_\gamma` the soft-constrained robust design at level :math:`\gamma` and
    :math:`K_\star` = :func:`nominal_design`.

    Parameters
    ----------
    plant : Plant
    gamma : float
        The level of the soft-constrained design.

    Returns
    -------
    float
        :math:`\Delta(\gamma) \ge 0` up to rounding.

    Raises
    ------
    NoSolutionError
        No robust design exists at ``gamma``.

    Examples
    --------
    >>> import advrob, advrob.paper.bounds as b
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> round(b.excess_nominal_cost(plant, 6.0), 6), round(b.excess_nominal_cost(plant, 60.0), 6)
    (0.133145, 1.1e-05)
    """
    # Not the study engine (advrob.study): it designs for a budget eps by Algorithm 2, while the
    # theorems bound the soft design at a given level gamma, a job riccati::study does not take.
    return nominal_cost(plant, soft_robust_controller(plant, gamma)) - nominal_cost(plant, nominal_design(plant))


def _default_rate(A: np.ndarray, rate: Optional[float]) -> float:
    # Any rho > rho(A) is allowed; 10% above the spectral radius keeps tau moderate while
    # keeping beta (which contains rho) small. A parameter because the bound depends on it.
    return float(rate) if rate is not None else 1.1 * max(_spectral_radius(A), 0.1)


def _riccati_perturbation(
    A: np.ndarray, B: np.ndarray, gamma2: float, x: float, base: float, kappa: float, ell: int, rate: float
) -> Tuple[Condition, float, Dict[str, float]]:
    r"""Mania et al.'s DARE perturbation bound as Theorems 3 and 5 use it.

    With :math:`m = \max(\|A\|, \|B\|)`, :math:`\beta = \max(1, x\, m\, \tau(A, \rho) + \rho)`:
    condition :math:`\gamma^2 \ge b + \tfrac32 \ell^{3/2}\beta^{\ell-1}\sigma_{\min}(W_\ell(A,B))^{-1/2}
    \tau^2 (\|B\|+1)\, m\, b` and factor :math:`\ell^{5/2}\beta^{2(\ell-1)}(1 + \sigma_{\min}(W_\ell)^{-1/2})
    \tau^3 (\|B\|+1)^2 \kappa`. Theorem 3 passes :math:`(A, B)`, :math:`b = \gamma_\infty^2`;
    Theorem 5 the dual pair :math:`(A^\top, C_2^\top)`, :math:`b = \|B_1\|^2\bar Y`.
    """
    m, nb, t = max(_norm(A), _norm(B)), _norm(B), tau(A, rate)
    beta = max(1.0, x * m * t + rate)
    s_w = _smin(controllability_gramian(A, B, ell))
    inv = s_w**-0.5 if s_w > 0 else float("inf")
    need = base + 1.5 * ell**1.5 * beta ** (ell - 1) * inv * t**2 * (nb + 1) * m * base
    factor = ell**2.5 * beta ** (2 * (ell - 1)) * (1 + inv) * t**3 * (nb + 1) ** 2 * kappa
    cond = Condition(f"gamma^2 >= the Riccati-perturbation level (ell = {ell})", gamma2, need)
    return cond, factor, {"tau": t, "beta": beta, "sigma_min_W_ell": s_w, "ell": ell, "rate": rate}


def _best_over_ell(evaluate: Callable[[int], Bound], n: int, ell: Optional[int]) -> Bound:
    # The theorems hold for every 1 <= ell <= n_x, so the smallest valid bound over ell is
    # itself a valid bound; without a valid ell, report the smallest expression.
    if ell is not None:
        if not 1 <= int(ell) <= n:
            raise InvalidArgumentError(f"argument `ell` must be in [1, {n}], got {ell}", {"argument": "ell"})
        return evaluate(int(ell))
    results = [evaluate(k) for k in range(1, n + 1)]
    valid = [b for b in results if b.holds_condition]
    return min(valid or results, key=lambda b: b.expression if np.isfinite(b.expression) else np.inf)

