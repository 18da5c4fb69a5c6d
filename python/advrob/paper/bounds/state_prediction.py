r"""Section 4: state prediction, Theorems 5 (upper bound) and 6 (lower bound) on
:math:`\mathrm{tr}\,\Sigma_{L_\gamma} - \mathrm{tr}\,\Sigma_\star`, adversary on the state only."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from ...errors import NoSolutionError
from ...evaluation import closed_loop, nominal_cost, soft_cost
from ...lyapunov import dlyap
from ...plant import Plant
from ...synthesis import kalman_predictor, soft_robust_controller
from .bound import (
    Bound,
    Condition,
    _bound,
    _finite,
    _infeasible,
    _kappa,
    _norm,
    _positive,
    _require_close,
    _require_kind,
    _smin,
)
from .ingredients import (
    _best_over_ell,
    _default_rate,
    _riccati_perturbation,
)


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
        out: np.ndarray = T @ self.Sigma @ T.T
        return out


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


def _y_bar(Y: np.ndarray, y_bar: Optional[float]) -> Tuple[float, List[Condition]]:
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

    Returns
    -------
    Bound

    Raises
    ------
    InvalidArgumentError
        The plant is not a state prediction plant with :math:`D_{21} = 0`, or ``ell`` is
        outside :math:`[1, n_x]`.

    Notes
    -----
    Differences from the printed statement, following its proof: the exponents of
    :math:`(\|C_2\|+1)` and :math:`\kappa` are 4 and 2 (the printed 2 and 1 are those of the
    unsquared DARE perturbation bound); :math:`X` is the observability-form gramian, as in the
    printed theorem (Section 4's intermediate display uses the other form); the proof's
    :math:`x^2 \le x` needs :math:`x \le 1`, checked.

    Examples
    --------
    >>> import advrob, advrob.paper.bounds as b
    >>> plant = advrob.Plant.state_prediction(     # x+ = 0.9 x + w1 + d + u, y = x + w2
    ...     [[0.9]], [[1.0, 0.0]], [[1.0]], [[1.0]], [[0.0, 1.0]], [[0.0]])
    >>> bd = b.state_prediction_upper_bound(plant, 20.0)
    >>> bd.holds_condition, bool(bd.value >= bd.actual)
    (True, True)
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

    Returns
    -------
    Bound

    Raises
    ------
    InvalidArgumentError
        The plant is not a state prediction plant with :math:`D_{21} = 0`.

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

    Examples
    --------
    >>> import advrob, advrob.paper.bounds as b
    >>> plant = advrob.Plant.state_prediction(     # x+ = 0.9 x + w1 + d + u, y = x + w2
    ...     [[0.9]], [[1.0, 0.0]], [[1.0]], [[1.0]], [[0.0, 1.0]], [[0.0]])
    >>> bd = b.state_prediction_lower_bound(plant, 20.0)
    >>> bd.holds_condition, bool(0 < bd.value <= bd.actual)
    (True, True)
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
    root: np.ndarray = (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T
    return root

