r"""Section 3: state feedback, Theorems 3 (upper bound) and 4 (lower bound) on
:math:`NC(F_\gamma) - NC(F_\star)`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ...errors import NoSolutionError
from ...evaluation import nominal_cost, soft_cost
from ...lyapunov import dlyap
from ...plant import Plant
from ...riccati import dare
from ...synthesis import lemma1, lqr
from .bound import (
    Bound,
    Condition,
    _bound,
    _finite,
    _infeasible,
    _kappa,
    _norm,
    _require_close,
    _require_kind,
    _smin,
)
from .ingredients import _best_over_ell, _default_rate, _riccati_perturbation, controllability_gramian, gamma_inf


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
        out: np.ndarray = self.R + self.B.T @ self.P_star @ self.B
        return out

    @property
    def R_gamma(self) -> np.ndarray:
        r""":math:`R + B^\top M_\gamma B`."""
        out: np.ndarray = self.R + self.B.T @ self.M @ self.B
        return out

    @property
    def A_star(self) -> np.ndarray:
        r""":math:`A + B F_\star`."""
        out: np.ndarray = self.A + self.B @ self.F_star
        return out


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

    Examples
    --------
    >>> import advrob, advrob.paper.bounds as b
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)   # B1 = B0 = I
    >>> bd = b.state_feedback_upper_bound(plant, 100.0)
    >>> bd.holds_condition, bool(bd.value >= bd.actual)
    (True, True)
    >>> b.state_feedback_upper_bound(plant, 20.0).holds_condition      # gamma too small for the theorem
    False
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

    Raises
    ------
    InvalidArgumentError
        The plant is not a state feedback plant with :math:`B_1 = I` and :math:`B_0 = \sigma_w I`.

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

    Examples
    --------
    >>> import advrob, advrob.paper.bounds as b
    >>> bd = b.state_feedback_lower_bound(advrob.examples.integrator("state_feedback", rho=0.5), 20.0)
    >>> bd.holds_condition, bool(0 < bd.value <= bd.actual)
    (True, True)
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

