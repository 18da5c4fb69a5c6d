r"""Section 4.2: the scalar state and measurement, Lemma 4 (the filter gain remainder) and
Theorems 7 (upper bound) and 8 (lower bound)."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import List, Optional, Tuple, Union

import numpy as np

from ...errors import InvalidArgumentError, NoSolutionError
from ..examples import scalar
from .bound import Bound, Condition, _bound, _infeasible, _positive
from .state_prediction import _predictor, _y_bar

XiMode = Union[str, float]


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
    # result is immutable).
    pr = _predictor(scalar(a, c), gamma)
    return _Scalar(
        a=float(a), c=float(c), gamma=float(gamma), L=float(pr.L[0, 0]), L_star=float(pr.L_star[0, 0]),
        Y=float(pr.Y[0, 0]), Sigma=float(pr.Sigma[0, 0]), Sigma_star=float(pr.Sigma_star[0, 0]),
        Lam=float(pr.Lam[0, 0]), gap=pr.gap,
    )


def _remainder(sc: _Scalar) -> Tuple[float, List[Condition]]:
    r"""Lemma 4's bound on :math:`|\xi|` at :math:`\gamma` and its condition on :math:`\gamma`."""
    a, c, S, Y, g2 = sc.a, sc.c, sc.Sigma, sc.Y, sc.gamma**2
    need = max(2 * S * Y * (a**2 - c**2), 32 * S**2 * Y * a**2 * c**2, Y / 2)
    bound = 64 * abs(a * c) * S * Y / g2 * (S * abs(a**2 - c**2) + 1 + (a * c * S) ** 2)
    return bound, [Condition("gamma^2 >= max(2 S Y (a^2-c^2), 32 S^2 Y a^2 c^2, Y/2) (Lemma 4)", g2, need)]


def _xi(sc: _Scalar, xi: XiMode) -> Tuple[float, List[Condition]]:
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

    Raises
    ------
    None
        A level without a robust design gives a :class:`Bound` whose condition fails.

    Examples
    --------
    >>> import advrob.paper.bounds as b
    >>> bd = b.filter_gain_remainder(0.9, 0.5, 20.0)
    >>> bd.holds_condition, bool(bd.actual <= bd.value), round(bd.actual, 6)
    (True, True, 0.003343)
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

    Returns
    -------
    Bound

    Raises
    ------
    InvalidArgumentError
        ``xi`` is neither ``"true"`` nor ``"lemma"``.

    Notes
    -----
    The proof bounds :math:`|c|\,|\Sigma_\gamma - \tilde\Sigma_\gamma| \le 4|c|\bar x\tilde\Sigma_\gamma`;
    the printed :math:`16\bar x\tilde\Sigma_\gamma` absorbs :math:`|c|` only for :math:`|c| \le 4`,
    hence :math:`\max(1, |c|/4)` (equal to the printed form on that range). The proof takes
    :math:`\rho = 1` and :math:`\tau(a, 1) = 1`, which needs :math:`|a| < 1`: checked.

    Examples
    --------
    >>> import advrob.paper.bounds as b
    >>> bd = b.scalar_upper_bound(0.9, 0.5, 20.0)
    >>> bd.holds_condition, bool(bd.value >= bd.actual)
    (True, True)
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

    Returns
    -------
    Bound

    Raises
    ------
    InvalidArgumentError
        ``xi`` is neither ``"true"`` nor ``"lemma"``.

    Notes
    -----
    With the true :math:`\xi` no condition on :math:`\gamma` is needed (Lemma 4's condition
    only serves its bound on :math:`|\xi|`). :math:`\mathrm{dlyap}(a + L_\gamma c, 1) =
    1/(1 - (a + L_\gamma c)^2)`.

    Examples
    --------
    >>> import advrob.paper.bounds as b
    >>> bd = b.scalar_lower_bound(0.9, 0.5, 20.0)
    >>> bd.holds_condition, bool(0 < bd.value <= bd.actual)
    (True, True)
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

