r"""The paper's performance-robustness tradeoff bounds (Sections 3 and 4) and their ingredients.

Each theorem bounds the excess nominal cost of the soft-constrained robust design at level
:math:`\gamma` over the nominal design,

.. math:: \Delta(\gamma) = NC(K_\gamma) - NC(K_\star),

(:math:`K_\star` = LQR or Kalman predictor, :math:`K_\gamma` = :func:`advrob.soft_robust_controller`).
Every bound function returns a :class:`Bound` that carries the theorem's conditions on
:math:`\gamma` with their numbers: when one fails, ``holds_condition`` is ``False``, ``value`` is
NaN and ``reason`` names the failed condition (the formula's number is still in ``expression``
for diagnostics, clearly not a bound). Misuse -- a plant outside the theorem's standing
assumptions, such as :math:`B_1 \ne I` for Theorem 3 -- raises
:class:`~advrob.errors.InvalidArgumentError` instead.

Constants the paper leaves as :math:`O(1)` are parameters ``constant`` defaulting to 1.

Where the printed statement does not follow from its own proof (exponents dropped when a bound
is squared, a Lyapunov equation in the wrong form, a norm inequality that fails for
non-commuting matrices), the implementation follows the proof; each function's *Notes* say
exactly what differs. The tests check every bound against the true gap on seeded grids of
systems.

Conventions: :math:`\|\cdot\|` is the spectral norm, :math:`\sigma_{\min}` the smallest singular
value; gramians follow :func:`controllability_gramian`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import synthesis
from ._arrays import as_matrix, real_scalar
from .controller import Controller
from .errors import InvalidArgumentError, NoSolutionError, NotConvergedError
from .evaluation import closed_loop, hinf_norm, nominal_cost, soft_cost
from .lyapunov import dlyap
from .plant import Plant
from .riccati import dare
from .synthesis import gamma_min, kalman_predictor, lemma1, lqg, lqr, soft_robust_controller

XiMode = Union[str, float]


# ------------------------------------------------------------------------------------------
# Result types
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Condition:
    r"""One hypothesis of a theorem, in the form ``lhs >= rhs`` (e.g. :math:`\gamma^2 \ge \dots`).

    Attributes
    ----------
    name : str
        The inequality in words, as the paper states it.
    lhs, rhs : float
    """

    name: str
    lhs: float
    rhs: float

    @property
    def ok(self) -> bool:
        """Whether ``lhs >= rhs`` (NaN on either side counts as failed)."""
        return bool(self.lhs >= self.rhs)

    def describe(self) -> str:
        """``name: lhs >= rhs`` with the numbers, for messages."""
        verdict = "holds" if self.ok else "fails"
        return f"{self.name} {verdict}: {self.lhs:.6g} vs {self.rhs:.6g}"


@dataclass(frozen=True)
class Bound:
    r"""A theorem's bound at one level :math:`\gamma`, with its conditions checked.

    Attributes
    ----------
    value : float
        The bound; NaN unless every condition holds.
    holds_condition : bool
        All conditions hold, so ``value`` is the theorem's bound.
    reason : str
        Empty when the conditions hold; otherwise the failed conditions with their numbers.
    expression : float
        The bound's formula evaluated whatever the conditions (NaN if it cannot be evaluated);
        a diagnostic, not a bound when ``holds_condition`` is false.
    actual : float
        The true value of the bounded quantity (the excess nominal cost
        :math:`NC(K_\gamma) - NC(K_\star)`, or :math:`|\xi|` for :func:`filter_gain_remainder`).
    gamma : float
    conditions : tuple of Condition
    terms : dict
        Intermediate quantities of the formula (norms, gramian singular values, ...).
    """

    value: float
    holds_condition: bool
    reason: str
    expression: float
    actual: float
    gamma: float
    conditions: Tuple[Condition, ...] = ()
    terms: Dict[str, float] = field(default_factory=dict)


def _bound(expression: float, actual: float, gamma: float, conditions: Sequence[Condition], **terms: float) -> Bound:
    failed = [c for c in conditions if not c.ok]
    return Bound(
        value=float("nan") if failed else float(expression),
        holds_condition=not failed,
        reason="; ".join(c.describe() for c in failed),
        expression=float(expression),
        actual=float(actual),
        gamma=float(gamma),
        conditions=tuple(conditions),
        terms={k: float(v) for k, v in terms.items()},
    )


def _infeasible(gamma: float, err: Exception, actual: float = float("nan")) -> Bound:
    # gamma at or below the smallest admissible level: the robust design does not exist, which
    # is the theorems' first hypothesis (gamma > gamma_inf) failing.
    cond = Condition(f"robust design exists at gamma ({type(err).__name__}: {err})", 0.0, 1.0)
    return _bound(float("nan"), actual, gamma, [cond])


# ------------------------------------------------------------------------------------------
# Matrix helpers
# ------------------------------------------------------------------------------------------


def _norm(M: np.ndarray) -> float:
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def _smin(M: np.ndarray) -> float:
    return float(np.linalg.svd(M, compute_uv=False).min())


def _spectral_radius(A: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0


def _kappa(X: np.ndarray, Y: np.ndarray) -> float:
    r""":math:`\kappa(X, Y) = \max(\sigma_{\max}X, \sigma_{\max}Y) / \min(\sigma_{\min}X, \sigma_{\min}Y)`."""
    low = min(_smin(X), _smin(Y))
    return max(_norm(X), _norm(Y)) / low if low > 0 else float("inf")


def _positive(name: str, value: float) -> Condition:
    # A lower bound of the form (bracket)^2 needs bracket > 0; otherwise it is vacuous (the
    # square of a negative number bounds nothing).
    return Condition(f"{name} > 0 (else the bound is vacuous)", value, np.nextafter(0.0, 1.0))


def _finite(name: str, value: float) -> Condition:
    # "lhs >= rhs" form of "value < inf" (a singular weight makes kappa infinite).
    return Condition(f"{name} finite", 0.0 if np.isfinite(value) else -1.0, 0.0)


def _require_kind(plant: Plant, kind: str, theorem: str) -> None:
    if plant.kind != kind:
        raise InvalidArgumentError(
            f"{theorem} needs a {kind} plant, got kind {plant.kind!r}", {"argument": "plant", "kind": plant.kind}
        )


def _require_close(name: str, M: np.ndarray, target: np.ndarray, theorem: str) -> None:
    if M.shape != target.shape or not np.allclose(M, target, rtol=0, atol=1e-12 * max(1.0, _norm(target))):
        raise InvalidArgumentError(
            f"{theorem} assumes {name}; the plant's matrix differs", {"argument": name}
        )


# ------------------------------------------------------------------------------------------
# Supporting quantities
# ------------------------------------------------------------------------------------------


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
    >>> import numpy as np, advrob.bounds as b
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
    """
    return synthesis.gamma_inf(plant, rel_tol)


def nominal_hinf_norm(plant: Plant) -> float:
    r""":math:`\tilde\gamma_\infty`: the closed-loop H-infinity norm from :math:`\delta` to
    :math:`z` under the nominal design (:func:`nominal_design`), :func:`advrob.hinf_norm`."""
    return hinf_norm(plant, nominal_design(plant))


def nominal_design(plant: Plant) -> Controller:
    r"""The nominal (:math:`\varepsilon = 0`) design :math:`K_\star`: LQR for state feedback, the
    Kalman predictor for state prediction, LQG for output feedback."""
    return synthesis.nominal_controller(plant)


def excess_nominal_cost(plant: Plant, gamma: float) -> float:
    r"""The quantity every theorem bounds:

    .. math:: \Delta(\gamma) = NC(K_\gamma) - NC(K_\star)

    with :math:`K_\gamma` the soft-constrained robust design at level :math:`\gamma` and
    :math:`K_\star` = :func:`nominal_design`.

    Raises
    ------
    NoSolutionError
        No robust design exists at ``gamma``.
    """
    return nominal_cost(plant, soft_robust_controller(plant, gamma)) - nominal_cost(plant, nominal_design(plant))


# ------------------------------------------------------------------------------------------
# Section 3: state feedback (Theorems 3 and 4)
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _StateFeedback:
    """Ingredients shared by Theorems 3 and 4 at one level gamma."""

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    sigma_w: float
    P_star: np.ndarray
    F_star: np.ndarray
    P: np.ndarray
    F: np.ndarray
    M: np.ndarray
    gap: float

    @property
    def R_star(self) -> np.ndarray:
        r""":math:`R + B^\top P_\star B`."""
        return self.R + self.B.T @ self.P_star @ self.B

    @property
    def R_gamma(self) -> np.ndarray:
        r""":math:`R + B^\top M_\gamma B`."""
        return self.R + self.B.T @ self.M @ self.B

    @property
    def A_star(self) -> np.ndarray:
        r""":math:`A + B F_\star`."""
        return self.A + self.B @ self.F_star


def _state_feedback(plant: Plant, gamma: float, theorem: str) -> _StateFeedback:
    _require_kind(plant, "state_feedback", theorem)
    n = plant.nx
    _require_close("B1 = I", plant.B1, np.eye(n), theorem)
    sigma_w = float(plant.B0[0, 0]) if plant.B0.shape == (n, n) else float("nan")
    _require_close("B0 = sigma_w I", plant.B0, sigma_w * np.eye(n), theorem)
    K_star = lqr(plant)
    game = lemma1(plant, gamma)  # raises NoSolutionError below gamma_inf
    gap = nominal_cost(plant, game.controller) - nominal_cost(plant, K_star)
    Q, R = plant.C1.T @ plant.C1, plant.D12.T @ plant.D12
    return _StateFeedback(
        A=plant.A, B=plant.B2, Q=Q, R=R, sigma_w=abs(sigma_w), P_star=dare(plant.A, plant.B2, Q, R).x,
        F_star=K_star.D, P=game.P, F=game.F, M=game.M, gap=gap,
    )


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


def state_feedback_upper_bound(
    plant: Plant, gamma: float, *, ell: Optional[int] = None, rate: Optional[float] = None, constant: float = 1.0
) -> Bound:
    r"""Theorem 3: upper bound on :math:`NC(F_\gamma) - NC(F_\star)` for state feedback.

    Standing assumptions (Section 3): :math:`B_1 = I`, :math:`B_0 = \sigma_w I`; write
    :math:`B = B_2`, :math:`x = \gamma_\infty^2 / (\gamma^2 - \gamma_\infty^2)`,
    :math:`m = \max(\|A\|, \|B\|)`, :math:`\tau = \tau(A, \rho)`,
    :math:`\beta = \max(1, x\, m\, \tau + \rho)`. If

    .. math:: \gamma^2 \ge \gamma_\infty^2 + \tfrac32 \ell^{3/2}\beta^{\ell-1}
              \sigma_{\min}(W_\ell(A,B))^{-1/2}\tau^2(\|B\|+1)\, m\, \gamma_\infty^2

    then

    .. math::

        NC(F_\gamma) - NC(F_\star) \le C \sigma_w^2 x^2 n_u \ell^5 \beta^{4(\ell-1)}
        (1 + \sigma_{\min}(W_\ell)^{-1/2})^2 \|A + BF_\star\|^2 \|W_\infty(A + BF_\gamma, I)\|
        \tau^6 \frac{\|R + B^\top P_\star B\|}{\sigma_{\min}(R + B^\top P_\star B)^2}
        \kappa(Q,R)^2 \|B\|^2 (\|B\|+1)^4 (m^2\|P_\star\|^2 + \gamma_\infty^4).

    Parameters
    ----------
    plant : Plant
        State feedback with :math:`B_1 = I`, :math:`B_0 = \sigma_w I`, :math:`Q, R \succ 0`.
    gamma : float
    ell : int, optional
        :math:`1 \le \ell \le n_x`; by default the smallest valid bound over all :math:`\ell`
        (the theorem holds for each).
    rate : float, optional
        The paper's :math:`\rho > \rho(A)`; default :math:`1.1 \max(\rho(A), 0.1)`.
    constant : float, default 1
        The theorem's :math:`O(1)` (the proof gives at most 512).

    Returns
    -------
    Bound
        ``actual`` is the true gap.

    Raises
    ------
    InvalidArgumentError
        Not a state-feedback plant, or :math:`B_1 \ne I` or :math:`B_0 \ne \sigma_w I`.

    Notes
    -----
    The printed statement ends with :math:`(m^2\|P_\star\|^2 + \gamma_\infty^2)`; squaring the
    proof's :math:`\|M_\gamma - P_\star\| \le \|P_\gamma - P_\star\| + \gamma_\infty^4/(\gamma^2 -
    \gamma_\infty^2)` gives :math:`\gamma_\infty^4`, used here.
    """
    g2 = float(gamma) ** 2
    try:
        sf = _state_feedback(plant, gamma, "Theorem 3")
    except NoSolutionError as err:
        return _infeasible(gamma, err)
    g_inf2 = gamma_inf(plant, rel_tol=1e-9) ** 2  # an admissible upper estimate: conservative
    x = g_inf2 / (g2 - g_inf2) if g2 > g_inf2 else float("nan")
    rate = _default_rate(sf.A, rate)
    m = max(_norm(sf.A), _norm(sf.B))
    common = (
        constant * sf.sigma_w**2 * x**2 * plant.nu * _norm(sf.A_star) ** 2
        * _norm(controllability_gramian(sf.A + sf.B @ sf.F, np.eye(plant.nx)))
        * _norm(sf.R_star) / _smin(sf.R_star) ** 2 * _norm(sf.B) ** 2
        * (m**2 * _norm(sf.P_star) ** 2 + g_inf2**2)
    )
    kappa = _kappa(sf.Q, sf.R)

    def at(ell_: int) -> Bound:
        cond, factor, terms = _riccati_perturbation(sf.A, sf.B, g2, x, g_inf2, kappa, ell_, rate)
        conds = [Condition("gamma > gamma_inf", g2, g_inf2 * (1 + 1e-12)), _finite("kappa(Q, R)", kappa), cond]
        return _bound(common * factor**2, sf.gap, gamma, conds, gamma_inf=math.sqrt(g_inf2), kappa=kappa, **terms)

    return _best_over_ell(at, plant.nx, ell)


def state_feedback_lower_bound(plant: Plant, gamma: float) -> Bound:
    r"""Theorem 4: lower bound on :math:`NC(F_\gamma) - NC(F_\star)` for state feedback.

    With :math:`p = \sigma_{\min}(P_\star)`, :math:`s = p^2/(\gamma^2 - p)`,
    :math:`\sigma = \sigma_{\min}(A + BF_\star)`, :math:`r = \|R + B^\top M_\gamma B\|`, the
    observability gramians :math:`W = \sum_t ((A+BF_\star)^t)^\top (A+BF_\star)^t` and
    :math:`\tilde W` of :math:`\tilde A = (I + (\gamma^2 I - \tilde P_\gamma)^{-1}\tilde P_\gamma)(A+BF_\star)`
    (:math:`\tilde P_\gamma`: the game Riccati solution of LQR against the adversary, needs
    :math:`\gamma > \tilde\gamma_\infty`), :math:`b = \|B^\top W B\|/\|B\|` and
    :math:`\tilde b = (\|B^\top\tilde W B\|\,\|\tilde W\|)^{1/2}`: if

    .. math:: \gamma^2 \ge p + \tfrac12 p^2 \sigma^2 \tilde b\, b / r

    then

    .. math:: NC(F_\gamma) - NC(F_\star) \ge \frac{\sigma_w^2}{4}\, \sigma_{\min}(R + B^\top P_\star B)
              \Big(\frac{s\, b\, \sigma}{r}\Big)^2.

    Parameters
    ----------
    plant : Plant
        State feedback with :math:`B_1 = I`, :math:`B_0 = \sigma_w I`.
    gamma : float

    Returns
    -------
    Bound

    Notes
    -----
    Differences from the printed statement, all following its own proof:

    * the gramians are observability gramians (the proof sums
      :math:`((A+BF_\star)^t)^\top(\cdot)(A+BF_\star)^t`), the printed :math:`W_\infty(\cdot, I)`
      is the controllability one;
    * the proof's step ":math:`X \succeq sW \Rightarrow \|B^\top X\| \ge s\|B^\top W\|`" fails for
      non-commuting matrices; :math:`\|B^\top X\| \ge \|B^\top X B\|/\|B\| \ge s\|B^\top W B\|/\|B\|`
      and :math:`0 \preceq X \preceq \tilde W \Rightarrow \|B^\top X\| \le (\|B^\top\tilde W B\|\|\tilde W\|)^{1/2}`
      are valid, hence :math:`b` and :math:`\tilde b`;
    * the proof yields :math:`\|F_\gamma - F_\star\| \ge c/2`, whose square carries
      :math:`1/4`; the printed constant is :math:`1/2`.
    """
    g2 = float(gamma) ** 2
    try:
        sf = _state_feedback(plant, gamma, "Theorem 4")
        adv = soft_cost(plant, lqr(plant), gamma)  # P~_gamma and the adversary's reply
    except NoSolutionError as err:
        return _infeasible(gamma, err)
    A_tilde = sf.A_star + adv.adversary_state_gain  # B1 = I
    W = dlyap(sf.A_star, np.eye(plant.nx), form="observability")
    W_tilde = dlyap(A_tilde, np.eye(plant.nx), form="observability")
    p, sigma, r = _smin(sf.P_star), _smin(sf.A_star), _norm(sf.R_gamma)
    b = _norm(sf.B.T @ W @ sf.B) / _norm(sf.B)
    b_tilde = math.sqrt(_norm(sf.B.T @ W_tilde @ sf.B) * _norm(W_tilde))
    s = p**2 / (g2 - p)
    value = sf.sigma_w**2 / 4 * _smin(sf.R_star) * (s * b * sigma / r) ** 2
    cond = Condition("gamma^2 >= sigma_min(P*) + p^2 sigma^2 b~ b / (2 r)", g2, p + 0.5 * p**2 * sigma**2 * b_tilde * b / r)
    return _bound(value, sf.gap, gamma, [cond], b=b, b_tilde=b_tilde, sigma_min_P_star=p, sigma_min_A_star=sigma, r=r)


# ------------------------------------------------------------------------------------------
# Section 4: state prediction
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Predictor:
    r"""The robust predictor at level gamma and its Section 4 quantities."""

    L: np.ndarray
    L_star: np.ndarray
    Y: np.ndarray
    Sigma: np.ndarray  # Sigma_gamma, the covariance under the worst-case adversary
    Sigma_star: np.ndarray
    Sigma_L: np.ndarray  # nominal covariance of L_gamma
    Lam: np.ndarray  # Lambda_gamma = B1t Phi^-1 B1t' Y
    A_cl: np.ndarray  # A + L_gamma C2
    gap: float

    @property
    def Sigma_tilde(self) -> np.ndarray:
        r""":math:`\tilde\Sigma_\gamma = (I+\Lambda_\gamma)^{-1}\Sigma_\gamma(I+\Lambda_\gamma)^{-\top}`."""
        T = np.linalg.inv(np.eye(len(self.Lam)) + self.Lam)
        return T @ self.Sigma @ T.T


def _predictor(plant: Plant, gamma: float) -> _Predictor:
    K, K_star = soft_robust_controller(plant, gamma), kalman_predictor(plant)
    game = soft_cost(plant, K, gamma)  # game.P is Y_gamma (closed loop z = e, D1cl = 0)
    cl = closed_loop(plant, K)
    A_adv = cl.A + cl.B1 @ game.adversary_state_gain  # (I + Lambda)(A + L C2)
    B_adv = cl.B0 + cl.B1 @ game.adversary_noise_gain
    Phi = gamma**2 * np.eye(plant.nd) - cl.B1.T @ game.P @ cl.B1
    cl_star = closed_loop(plant, K_star)
    return _Predictor(
        L=K.D, L_star=K_star.D, Y=game.P,
        Sigma=dlyap(A_adv, B_adv @ B_adv.T),
        Sigma_star=dlyap(cl_star.A, cl_star.B0 @ cl_star.B0.T),
        Sigma_L=dlyap(cl.A, cl.B0 @ cl.B0.T),
        Lam=cl.B1 @ np.linalg.solve(Phi, cl.B1.T @ game.P),
        A_cl=cl.A,
        gap=nominal_cost(plant, K) - nominal_cost(plant, K_star),
    )


def _adversary_on_state_only(plant: Plant, theorem: str) -> None:
    _require_kind(plant, "state_prediction", theorem)
    _require_close("D21 = 0 (adversary on the state only)", plant.D21, np.zeros_like(plant.D21), theorem)


def _y_bar(Y: np.ndarray, y_bar: Optional[float]) -> Tuple[float, list]:
    # Default: ||Y_gamma|| at this gamma (the paper's Figure 1 choice); a user-supplied uniform
    # bound must dominate it.
    if y_bar is None:
        return _norm(Y), []
    return float(y_bar), [Condition("y_bar >= ||Y_gamma||", float(y_bar), _norm(Y))]


def state_prediction_upper_bound(
    plant: Plant,
    gamma: float,
    *,
    ell: Optional[int] = None,
    rate: Optional[float] = None,
    y_bar: Optional[float] = None,
    constant: float = 1.0,
) -> Bound:
    r"""Theorem 5: upper bound on :math:`\mathrm{tr}\,\Sigma_{L_\gamma} - \mathrm{tr}\,\Sigma_\star`,
    adversary on the state only (:math:`D_{21} = 0`).

    With :math:`b = \|B_1\|^2\bar Y`, :math:`x = b/(\gamma^2 - b)`, :math:`m = \max(\|A\|, \|C_2\|)`,
    :math:`\beta = \max(1, x\, m\, \tau(A,\rho) + \rho)`, :math:`D_\star = D_{20}D_{20}^\top +
    C_2\Sigma_\star C_2^\top`, :math:`X = \sum_t ((A+L_\gamma C_2)^t)^\top (A+L_\gamma C_2)^t`: if
    :math:`x \le 1` and

    .. math:: \gamma^2 \ge b + \tfrac32\ell^{3/2}\beta^{\ell-1}\sigma_{\min}(W_\ell(A^\top,C_2^\top))^{-1/2}
              \tau^2(\|C_2\|+1)\, m\, b

    then

    .. math::

        \mathrm{tr}\,\Sigma_{L_\gamma} - \mathrm{tr}\,\Sigma_\star \le C \|X\|
        \frac{\|D_\star\|}{\sigma_{\min}(D_\star)^2} n_y \|A+L_\star C_2\|^2\|C_2\|^2
        (\|\tilde\Sigma_\gamma\| + m\|\Sigma_\star\|)^2 x^2 \ell^5\beta^{4(\ell-1)}
        (1+\sigma_{\min}(W_\ell)^{-1/2})^2\tau^6(\|C_2\|+1)^4\kappa(B_0B_0^\top, D_{20}D_{20}^\top)^2.

    Parameters
    ----------
    plant : Plant
        State prediction with :math:`D_{21} = 0`, :math:`B_0B_0^\top \succ 0`.
    gamma : float
    ell, rate : optional
        As in :func:`state_feedback_upper_bound` (for the dual pair :math:`(A^\top, C_2^\top)`).
    y_bar : float, optional
        The uniform bound :math:`\bar Y \ge \|Y_\gamma\|`; default :math:`\|Y_\gamma\|` at this
        :math:`\gamma`, as the paper does for its Figure 1.
    constant : float, default 1
        The theorem's :math:`O(1)` (the proof gives at most 256).

    Notes
    -----
    Differences from the printed statement, following its proof: the exponents of
    :math:`(\|C_2\|+1)` and :math:`\kappa` are 4 and 2 (the printed 2 and 1 are those of the
    unsquared DARE perturbation bound); :math:`X` is the observability-form gramian, as in the
    printed theorem (Section 4's intermediate display uses the other form); the proof's
    :math:`x^2 \le x` needs :math:`x \le 1`, checked.
    """
    _adversary_on_state_only(plant, "Theorem 5")
    try:
        pr = _predictor(plant, gamma)
    except NoSolutionError as err:
        return _infeasible(gamma, err)
    A, C2, g2 = plant.A, plant.C2, float(gamma) ** 2
    yb, conds = _y_bar(pr.Y, y_bar)
    base = _norm(plant.B1) ** 2 * yb
    x = base / (g2 - base) if g2 > base else float("nan")
    m = max(_norm(A), _norm(C2))
    D_star = plant.D20 @ plant.D20.T + C2 @ pr.Sigma_star @ C2.T
    kappa = _kappa(plant.B0 @ plant.B0.T, plant.D20 @ plant.D20.T)
    common = (
        constant * _norm(dlyap(pr.A_cl, np.eye(plant.nx), form="observability")) * _norm(D_star) / _smin(D_star) ** 2
        * plant.ny * _norm(A + pr.L_star @ C2) ** 2 * _norm(C2) ** 2
        * (_norm(pr.Sigma_tilde) + m * _norm(pr.Sigma_star)) ** 2 * x**2
    )
    conds += [Condition("x = b / (gamma^2 - b) <= 1", 1.0, x), _finite("kappa(B0B0', D20D20')", kappa)]

    def at(ell_: int) -> Bound:
        cond, factor, terms = _riccati_perturbation(A.T, C2.T, g2, x, base, kappa, ell_, _default_rate(A, rate))
        return _bound(common * factor**2, pr.gap, gamma, conds + [cond], y_bar=yb, x=x, kappa=kappa, **terms)

    return _best_over_ell(at, plant.nx, ell)


def state_prediction_lower_bound(plant: Plant, gamma: float, *, kappa_bar: Optional[float] = None) -> Bound:
    r"""Theorem 6: lower bound on :math:`\mathrm{tr}\,\Sigma_{L_\gamma} - \mathrm{tr}\,\Sigma_\star`,
    adversary on the state only (:math:`D_{21} = 0`).

    With :math:`d = \gamma^2/(\gamma^2 - \sigma_n(Y_\gamma^{1/2}B_1)^2)` (:math:`\sigma_n` the
    :math:`n_x`-th singular value, 0 if :math:`B_1` has fewer columns),
    :math:`s = d^2\sigma_{\min}(\tilde\Sigma_\gamma)/\bar\kappa - \|\tilde\Sigma_\gamma\|`,
    :math:`X_o = \sum_t (A_L^t)^\top A_L^t` and :math:`X_c = \sum_t A_L^t (A_L^t)^\top`
    (:math:`A_L = A + L_\gamma C_2`), :math:`D_\star = D_{20}D_{20}^\top + C_2\Sigma_\star C_2^\top`,
    :math:`D_\gamma = D_{20}D_{20}^\top + C_2\Sigma_\gamma C_2^\top`: if :math:`s > 0`,

    .. math::

        \mathrm{tr}\,\Sigma_{L_\gamma} - \mathrm{tr}\,\Sigma_\star \ge \sigma_{\min}(X_o)\,
        \sigma_{\min}(X_c)^2 \frac{\sigma_{\min}(D_\star)}{\|D_\gamma\|^2}
        \sigma_{\min}(A + L_\star C_2)^2 \|C_2\|^2 s^2.

    Parameters
    ----------
    plant : Plant
        State prediction with :math:`D_{21} = 0`.
    gamma : float
    kappa_bar : float, optional
        :math:`\bar\kappa \ge \|Y_\gamma\|/\sigma_{\min}(Y_\gamma)`; default that ratio at this
        :math:`\gamma`.

    Notes
    -----
    The printed statement is not what its proof gives; this follows the proof, corrected:
    :math:`s` is squared (it enters through :math:`\|L_\gamma - L_\star\|^2`); the factor
    :math:`d` uses the smallest singular value of :math:`Y_\gamma^{1/2}B_1`, squared (the
    printed :math:`\|B_1^\top Y_\gamma^{1/2}\|`, unsquared, gives the largest factor, which
    does not bound a smallest singular value from below); one gramian factor is the
    observability form (from the cost identity), two the covariance form (from
    :math:`\Sigma_\gamma - \Sigma_{L_\gamma} = \mathrm{dlyap}(A_L, \Sigma_\gamma - \tilde\Sigma_\gamma)`);
    and the denominator uses :math:`\Sigma_\gamma`, the matrix of the perturbed gain's
    objective, not :math:`\Sigma_{L_\gamma}`. When :math:`s \le 0` the bound is vacuous (the
    printed form turns negative there too) and is reported as a failed condition.
    """
    _adversary_on_state_only(plant, "Theorem 6")
    try:
        pr = _predictor(plant, gamma)
    except NoSolutionError as err:
        return _infeasible(gamma, err)
    C2, g2, n = plant.C2, float(gamma) ** 2, plant.nx
    sv = np.linalg.svd(_sqrtm_psd(pr.Y) @ plant.B1, compute_uv=False)
    s_n = sv[n - 1] if len(sv) >= n else 0.0
    d = g2 / (g2 - s_n**2)
    kap = _norm(pr.Y) / _smin(pr.Y)
    conds = [] if kappa_bar is None else [Condition("kappa_bar >= ||Y|| / sigma_min(Y)", float(kappa_bar), kap)]
    kap = kap if kappa_bar is None else float(kappa_bar)
    s = d**2 * _smin(pr.Sigma_tilde) / kap - _norm(pr.Sigma_tilde)
    D_star = plant.D20 @ plant.D20.T + C2 @ pr.Sigma_star @ C2.T
    D_gam = plant.D20 @ plant.D20.T + C2 @ pr.Sigma @ C2.T
    X_o = dlyap(pr.A_cl, np.eye(n), form="observability")
    X_c = dlyap(pr.A_cl, np.eye(n))
    value = (
        _smin(X_o) * _smin(X_c) ** 2 * _smin(D_star) / _norm(D_gam) ** 2
        * _smin(plant.A + pr.L_star @ C2) ** 2 * _norm(C2) ** 2 * s**2
    )
    conds.append(_positive("s = d^2 sigma_min(Sigma~) / kappa - ||Sigma~||", s))
    return _bound(value, pr.gap, gamma, conds, s=s, d=d, kappa=kap)


def _sqrtm_psd(Y: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (Y + Y.T))
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


# ------------------------------------------------------------------------------------------
# Section 4.2: scalar state and measurement (Lemma 4, Theorems 7 and 8)
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Scalar:
    """Scalars of the robust predictor for x+ = a x + w1 + d1 + u, y = c x + w2 + d2."""

    a: float
    c: float
    gamma: float
    L: float
    L_star: float
    Y: float
    Sigma: float
    Sigma_star: float
    Lam: float
    gap: float

    @property
    def Sigma_tilde(self) -> float:
        return self.Sigma / (1 + self.Lam) ** 2

    @property
    def kalman_form(self) -> float:
        r""":math:`-a\Sigma_\gamma c / (c^2\Sigma_\gamma + 1)`, the Kalman-form gain at :math:`\Sigma_\gamma`."""
        return -self.a * self.Sigma * self.c / (self.c**2 * self.Sigma + 1)

    @property
    def xi(self) -> float:
        r"""The true remainder :math:`\xi = L_\gamma + a\Sigma_\gamma c/(c^2\Sigma_\gamma + 1)`."""
        return self.L - self.kalman_form

    @property
    def closed_loop(self) -> float:
        """a + L_gamma c."""
        return self.a + self.L * self.c

    @property
    def fazel_factor(self) -> float:
        r""":math:`(1 + c^2\Sigma_\star)/(1 - (a + L_\gamma c)^2)`: the exact scalar identity
        :math:`\Sigma_{L} - \Sigma_\star = (L - L_\star)^2 (1 + c^2\Sigma_\star)/(1 - (a + Lc)^2)`."""
        return (1 + self.c**2 * self.Sigma_star) / (1 - self.closed_loop**2)

    @property
    def kalman_gap_factor(self) -> float:
        r""":math:`|c||a + L_\star c|/(1 + c^2\Sigma_\gamma)`: the Kalman-form gain difference per
        unit :math:`|\Sigma_\gamma - \Sigma_\star|`."""
        return abs(self.c) * abs(self.a + self.L_star * self.c) / (1 + self.c**2 * self.Sigma)


@functools.lru_cache(maxsize=1024)
def _scalar(a: float, c: float, gamma: float) -> _Scalar:
    # Cached: Theorems 7 and 8 and Lemma 4 at the same (a, c, gamma) share one design (the
    # result is immutable). Imported here because examples imports nothing from bounds but
    # keeps the dependency one-way at module level.
    from .examples import scalar

    pr = _predictor(scalar(a, c), gamma)
    return _Scalar(
        a=float(a), c=float(c), gamma=float(gamma), L=float(pr.L[0, 0]), L_star=float(pr.L_star[0, 0]),
        Y=float(pr.Y[0, 0]), Sigma=float(pr.Sigma[0, 0]), Sigma_star=float(pr.Sigma_star[0, 0]),
        Lam=float(pr.Lam[0, 0]), gap=pr.gap,
    )


def _remainder(sc: _Scalar) -> Tuple[float, list]:
    r"""Lemma 4's bound on :math:`|\xi|` at :math:`\gamma` and its condition on :math:`\gamma`."""
    a, c, S, Y, g2 = sc.a, sc.c, sc.Sigma, sc.Y, sc.gamma**2
    need = max(2 * S * Y * (a**2 - c**2), 32 * S**2 * Y * a**2 * c**2, Y / 2)
    bound = 64 * abs(a * c) * S * Y / g2 * (S * abs(a**2 - c**2) + 1 + (a * c * S) ** 2)
    return bound, [Condition("gamma^2 >= max(2 S Y (a^2-c^2), 32 S^2 Y a^2 c^2, Y/2) (Lemma 4)", g2, need)]


def _xi(sc: _Scalar, xi: XiMode) -> Tuple[float, list]:
    if xi == "true":
        return abs(sc.xi), []
    if xi == "lemma":
        return _remainder(sc)
    raise InvalidArgumentError(f"argument `xi` must be 'true' or 'lemma', got {xi!r}", {"argument": "xi"})


def filter_gain_remainder(a: float, c: float, gamma: float) -> Bound:
    r"""Lemma 4: the robust gain is the Kalman form at :math:`\Sigma_\gamma` plus a small
    remainder.

    If :math:`\gamma^2 \ge \max(2\Sigma_\gamma Y_\gamma(a^2 - c^2),\ 32\Sigma_\gamma^2 Y_\gamma a^2c^2,\ Y_\gamma/2)`,

    .. math:: L_\gamma = -\frac{a\Sigma_\gamma c}{c^2\Sigma_\gamma + 1} + \xi, \qquad
              |\xi| \le 64|a||c|\frac{\Sigma_\gamma Y_\gamma}{\gamma^2}
              \big(\Sigma_\gamma|a^2 - c^2| + 1 + (ac\Sigma_\gamma)^2\big).

    Parameters
    ----------
    a, c : float
        The scalar system of :func:`advrob.examples.scalar`.
    gamma : float

    Returns
    -------
    Bound
        ``value`` bounds :math:`|\xi|`, ``actual`` is the true :math:`|\xi|`.
    """
    try:
        sc = _scalar(a, c, gamma)
    except NoSolutionError as err:
        return _infeasible(gamma, err)
    bound, conds = _remainder(sc)
    return _bound(bound, abs(sc.xi), gamma, conds, L=sc.L, Y=sc.Y, Sigma=sc.Sigma)


def scalar_upper_bound(a: float, c: float, gamma: float, *, xi: XiMode = "true", y_bar: Optional[float] = None) -> Bound:
    r"""Theorem 7: upper bound on :math:`\Sigma_{L_\gamma} - \Sigma_\star` for the scalar predictor.

    With :math:`q = 1 + ((|a|+1)/|c|)^2`, :math:`\bar x = \bar Y q/(\gamma^2 - \bar Y q)`: if
    :math:`|a| < 1`, :math:`c \ne 0` and

    .. math:: \gamma^2 \ge \bar Y q\,\big(1 + \tfrac32 |c|^{-1}(|c|+1)\max(|a|,|c|)\big),

    then

    .. math::

        \Sigma_{L_\gamma} - \Sigma_\star \le \frac{1 + c^2\Sigma_\star}{1 - (a + L_\gamma c)^2}
        \Big(16\frac{|a + L_\star c|}{1 + c^2\Sigma_\star}\bar x
        \big(\max(1, |c|/4)\tilde\Sigma_\gamma + \max(|a|,|c|)(|c|+1)^3\Sigma_\star\big) + |\xi|\Big)^2.

    Parameters
    ----------
    a, c : float
        The scalar system of :func:`advrob.examples.scalar`.
    gamma : float
    xi : {"true", "lemma"}, default "true"
        ``"true"``: the actual remainder :math:`|\xi|` of the computed gain (the paper's
        Figure 1); ``"lemma"``: Lemma 4's bound, which adds Lemma 4's condition on :math:`\gamma`.
    y_bar : float, optional
        :math:`\bar Y \ge Y_\gamma`; default :math:`Y_\gamma` (the paper's Figure 1 choice).

    Notes
    -----
    The proof bounds :math:`|c|\,|\Sigma_\gamma - \tilde\Sigma_\gamma| \le 4|c|\bar x\tilde\Sigma_\gamma`;
    the printed :math:`16\bar x\tilde\Sigma_\gamma` absorbs :math:`|c|` only for :math:`|c| \le 4`,
    hence :math:`\max(1, |c|/4)` (equal to the printed form on that range). The proof takes
    :math:`\rho = 1` and :math:`\tau(a, 1) = 1`, which needs :math:`|a| < 1`: checked.
    """
    try:
        sc = _scalar(a, c, gamma)
    except NoSolutionError as err:
        return _infeasible(gamma, err)
    g2, aa, ac = sc.gamma**2, abs(sc.a), abs(sc.c)
    yb, conds = _y_bar(np.array([[sc.Y]]), y_bar)
    q = 1 + ((aa + 1) / ac) ** 2
    x_bar = yb * q / (g2 - yb * q) if g2 > yb * q else float("nan")
    m = max(aa, ac)
    xi_abs, xi_conds = _xi(sc, xi)
    inner = 16 * abs(sc.a + sc.L_star * sc.c) / (1 + sc.c**2 * sc.Sigma_star) * x_bar * (
        max(1.0, ac / 4) * sc.Sigma_tilde + m * (ac + 1) ** 3 * sc.Sigma_star
    )
    conds += xi_conds + [
        Condition("1 > |a| (the proof takes rho = 1)", 1.0, aa * (1 + 1e-15) + 1e-300),
        Condition("gamma^2 >= Y q (1 + 1.5 (|c|+1) max(|a|,|c|) / |c|)", g2, yb * q * (1 + 1.5 * (ac + 1) * m / ac)),
    ]
    return _bound(sc.fazel_factor * (inner + xi_abs) ** 2, sc.gap, gamma, conds, x_bar=x_bar, xi=xi_abs, Y=sc.Y, L=sc.L)


def scalar_lower_bound(a: float, c: float, gamma: float, *, xi: XiMode = "true") -> Bound:
    r"""Theorem 8: lower bound on :math:`\Sigma_{L_\gamma} - \Sigma_\star` for the scalar predictor.

    .. math::

        \Sigma_{L_\gamma} - \Sigma_\star \ge \frac{1 + c^2\Sigma_\star}{1 - (a + L_\gamma c)^2}
        \Big(\frac{|c||a + L_\star c|}{1 + c^2\Sigma_\gamma}\,
        \frac{2(1 + L_\gamma^2)}{\gamma^2 - (1 + L_\gamma^2)}\,
        \frac{\Sigma_\star}{1 - (a + L_\gamma c)^2} - |\xi|\Big)^2

    provided the bracket is positive (otherwise the bound is vacuous and reported as a failed
    condition).

    Parameters
    ----------
    a, c : float
        The scalar system of :func:`advrob.examples.scalar`.
    gamma : float
    xi : {"true", "lemma"}, default "true"
        As in :func:`scalar_upper_bound`.

    Notes
    -----
    With the true :math:`\xi` no condition on :math:`\gamma` is needed (Lemma 4's condition
    only serves its bound on :math:`|\xi|`). :math:`\mathrm{dlyap}(a + L_\gamma c, 1) =
    1/(1 - (a + L_\gamma c)^2)`.
    """
    try:
        sc = _scalar(a, c, gamma)
    except NoSolutionError as err:
        return _infeasible(gamma, err)
    xi_abs, conds = _xi(sc, xi)
    lam_low = 2 * (1 + sc.L**2) / (sc.gamma**2 - (1 + sc.L**2))
    inner = sc.kalman_gap_factor * lam_low * sc.Sigma_star / (1 - sc.closed_loop**2) - xi_abs
    conds.append(_positive("the bracket", inner))
    return _bound(sc.fazel_factor * inner**2, sc.gap, gamma, conds, inner=inner, xi=xi_abs, Y=sc.Y, L=sc.L)


__all__ = [
    "Bound",
    "Condition",
    "controllability_gramian",
    "observability_gramian",
    "tau",
    "gamma_inf",
    "nominal_hinf_norm",
    "nominal_design",
    "excess_nominal_cost",
    "state_feedback_upper_bound",
    "state_feedback_lower_bound",
    "state_prediction_upper_bound",
    "state_prediction_lower_bound",
    "filter_gain_remainder",
    "scalar_upper_bound",
    "scalar_lower_bound",
]
