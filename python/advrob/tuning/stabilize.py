r"""Moving a parameter vector into the stabilizing set: the first phase of :func:`advrob.tune`.

The spectral radius :math:`\rho(A_{cl}(\theta))` of the closed loop is not smooth (nor even
Lipschitz where eigenvalues coalesce), so quasi-Newton methods stall on its kinks. The search
first minimizes the smooth upper bound

.. math:: f_m(\theta) = \tfrac{1}{m}\log\|A_{cl}(\theta)^m\|_F \ \ge\ \log\rho(A_{cl}(\theta)),

(:math:`\rho^m = \rho(A^m) \le \|A^m\|_F`; the bound tightens as :math:`m` grows, by Gelfand's
formula) by BFGS with continuation :math:`m = 8, 64, 512`, then polishes with Nelder-Mead on
:math:`\max(\rho, 0.98)` (a plateau once stable, like HIFOO's first phase). Each stage stops as
soon as :math:`\rho \le 0.98`. :math:`A^m` is formed by :math:`\log_2 m` squarings, each
rescaled to unit norm so that nothing overflows; gradients are central differences (a few
dozen parameters at most, so cheap next to one cost evaluation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..plant import Plant
from .structures import Structure

#: The spectral radius the search aims below (a margin, so the loop is robustly stable).
TARGET_RADIUS = 0.98
#: The powers :math:`m` of the continuation (squarings: 3, 6, 9).
POWERS = (8, 64, 512)
#: What the search does, for the failure's diagnostics.
METHOD = "BFGS on log||A_cl^m||_F / m (m = 8, 64, 512), then Nelder-Mead on the spectral radius"


@dataclass(frozen=True)
class Search:
    """The end of a stabilization search.

    Attributes
    ----------
    theta : ndarray
        The parameters with the smallest spectral radius seen.
    radius : float
        That radius (``inf`` if no point evaluated).
    """

    theta: np.ndarray
    radius: float

    @property
    def stable(self) -> bool:
        """Whether the search reached :data:`TARGET_RADIUS`."""
        return self.radius <= TARGET_RADIUS


class _Reached(Exception):
    """Raised inside an optimizer's objective to stop it at the first stabilizing point."""


def log_power_norm(a: np.ndarray, power: int) -> float:
    r""":math:`\frac{1}{m}\log\|A^m\|_F` for :math:`m = 2^j`, by rescaled squaring.

    Parameters
    ----------
    a : ndarray, shape (n, n)
    power : int
        A power of two.

    Returns
    -------
    float
        ``-inf`` for a nilpotent ``a`` whose power vanishes, ``inf`` for non-finite entries.

    Raises
    ------
    None
        Non-finite input gives ``inf``.

    Examples
    --------
    >>> import numpy as np
    >>> round(float(np.exp(log_power_norm(np.diag([0.5, 2.0]), 512))), 6)
    2.0
    """
    if not np.all(np.isfinite(a)):
        return np.inf
    log_scale, x = 0.0, np.array(a, dtype=np.float64)
    for _ in range(int(round(np.log2(power)))):
        norm = np.linalg.norm(x)
        if norm == 0.0:
            return -np.inf
        x = x / norm
        log_scale = 2.0 * (log_scale + np.log(norm))
        x = x @ x
    norm = np.linalg.norm(x)
    return -np.inf if norm == 0.0 else float((log_scale + np.log(norm)) / power)


def stabilize(plant: Plant, structure: Structure, theta: np.ndarray, maxiter: int = 100) -> Search:
    r"""Search for a stabilizing point from ``theta`` (module docstring); the best point seen.

    The caller verifies the result again with the core's evaluation.

    Parameters
    ----------
    plant : Plant
    structure : Structure
    theta : ndarray
        The start, stabilizing or not.
    maxiter : int, default 100
        BFGS iterations per power :math:`m`; Nelder-Mead gets ten times as many.

    Returns
    -------
    Search
        Stops at the first point with :math:`\rho \le` :data:`TARGET_RADIUS` (``theta`` itself
        if it is one).

    Raises
    ------
    None
        Points where the closed loop cannot be formed count as :math:`\rho = \infty`.

    Examples
    --------
    >>> import advrob
    >>> from advrob.tuning import fixed_order
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> stabilize(plant, fixed_order(1, 1, 1), np.array([1.5, 1.0, 1.0, 1.0])).stable
    True
    """
    import scipy.optimize as so

    from ..evaluation import closed_loop

    best = Search(np.array(theta, dtype=np.float64), np.inf)

    def loop(th: np.ndarray) -> Optional[np.ndarray]:
        try:
            return closed_loop(plant, structure.controller(th)).A
        except (ValueError, np.linalg.LinAlgError):  # non-finite entries far out
            return None

    def radius(th: np.ndarray) -> float:
        nonlocal best
        a = loop(th)
        if a is None or not np.all(np.isfinite(a)):
            return np.inf
        r = float(np.max(np.abs(np.linalg.eigvals(a)), initial=0.0))
        if r < best.radius:
            best = Search(np.array(th, dtype=np.float64), r)
        if r <= TARGET_RADIUS:
            raise _Reached
        return r

    def smooth(power: int) -> Callable[[np.ndarray], float]:
        def f(th: np.ndarray) -> float:
            radius(th)
            a = loop(th)
            return np.inf if a is None else log_power_norm(a, power)
        return f

    try:
        radius(best.theta)
        for power in POWERS:
            f = smooth(power)
            so.minimize(f, best.theta, jac=lambda th, f=f: _central_gradient(f, th), method="BFGS",
                        options={"maxiter": maxiter, "gtol": 1e-10})
        so.minimize(lambda th: max(radius(th), TARGET_RADIUS), best.theta, method="Nelder-Mead",
                    options={"maxiter": 10 * maxiter, "xatol": 1e-10, "fatol": 0.0})
    except _Reached:
        pass
    return best


def _central_gradient(f: Callable[[np.ndarray], float], theta: np.ndarray) -> np.ndarray:
    """Central differences with steps relative to each parameter's size."""
    g = np.empty(theta.size)
    for i in range(theta.size):
        h = 1e-6 * max(1.0, abs(theta[i]))
        e = np.zeros(theta.size)
        e[i] = h
        g[i] = (f(theta + e) - f(theta - e)) / (2 * h)
    return np.where(np.isfinite(g), g, 0.0)


__all__ = ["TARGET_RADIUS", "POWERS", "METHOD", "Search", "log_power_norm", "stabilize"]
