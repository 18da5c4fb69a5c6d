r"""Tradeoff curves (Figures 2 and 3, and ``advrob tradeoff``): for an evaluation budget
:math:`\varepsilon_{eval}`, the designs :math:`K_\varepsilon` for budgets
:math:`\varepsilon \in [0, \varepsilon_{eval}]` (:func:`design_budgets`), each evaluated by
:math:`NC` and :math:`AC_{\varepsilon_{eval}}`.

The criteria the tradeoff figures' claims share are here: how wide each curve is
(:func:`tradeoff_widths`, the nominal cost given up for robustness) and whether each trades off
(:func:`curves_monotone`).
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, List, Tuple

import numpy as np

from ..errors import InvalidArgumentError
from .designs import DesignCache, K, Row, Table, _k
from .grids import _nonincreasing, _yes


def design_budgets(eps_eval: float, n: int) -> List[float]:
    r"""The design budgets of a tradeoff curve: ``n`` values evenly spaced in
    :math:`[0, \varepsilon_{eval}]`, both ends included.

    Parameters
    ----------
    eps_eval : float
        The evaluation budget, the largest design budget.
    n : int
        Designs per curve, at least 2.

    Returns
    -------
    list of float
        Rounded to 12 digits, so the same budget is the same cache key in every figure.

    Raises
    ------
    InvalidArgumentError
        ``n < 2``.

    Examples
    --------
    >>> design_budgets(0.1, 3)
    [0.0, 0.05, 0.1]
    >>> design_budgets(0.3, 4)  # linspace gives 0.09999999999999999 and 0.19999999999999998
    [0.0, 0.1, 0.2, 0.3]
    >>> design_budgets(0.1, 1)
    Traceback (most recent call last):
    ...
    advrob.errors.InvalidArgumentError: a tradeoff curve needs at least 2 designs, got 1
    """
    if n < 2:
        raise InvalidArgumentError(f"a tradeoff curve needs at least 2 designs, got {n}", {"argument": "n"})
    return [_k(e) for e in np.linspace(0.0, eps_eval, n)]


def _curve_jobs(keys: Iterable[K], eps_eval: float, n: int) -> List[Tuple[K, float, float]]:
    return [(key, eps, eps_eval) for key in keys for eps in design_budgets(eps_eval, n)]


def _curve_rows(cache: DesignCache[K], key: K, eps_eval: float, n: int, **labels: Any) -> Table:
    return [{**labels, **cache.point(key, eps, eps_eval), "eps_eval": eps_eval} for eps in design_budgets(eps_eval, n)]

def tradeoff_widths(rows: Table, by: str) -> List[Tuple[float, float]]:
    r"""Per curve (grouped by column ``by``), the width :math:`NC(K_{\varepsilon_{eval}}) - NC(K_0)`:
    the nominal cost given up for robustness to the evaluation budget. Sorted by ``by``.

    Parameters
    ----------
    rows : Table
        Curve rows with columns ``by``, ``eps_design`` and ``nominal_cost``.
    by : str
        The column that tells the curves apart (``"rho"``, ``"l0"``, ``"eps_eval"``).

    Returns
    -------
    list of (value, float)
        Each curve's ``by`` value and its width, sorted by the value.

    Raises
    ------
    KeyError
        A row lacks one of those columns.

    Examples
    --------
    >>> rows = [{"rho": 1.0, "eps_design": 0.0, "nominal_cost": 3.0},
    ...         {"rho": 1.0, "eps_design": 0.1, "nominal_cost": 3.25},
    ...         {"rho": 0.5, "eps_design": 0.1, "nominal_cost": 7.5},
    ...         {"rho": 0.5, "eps_design": 0.0, "nominal_cost": 7.0}]
    >>> tradeoff_widths(rows, "rho")
    [(0.5, 0.5), (1.0, 0.25)]
    """
    groups: Dict[float, Dict[float, float]] = {}
    for r in rows:
        groups.setdefault(r[by], {})[r["eps_design"]] = r["nominal_cost"]
    return sorted((key, g[max(g)] - g[min(g)]) for key, g in groups.items())


def curves_monotone(rows: Table, by: str) -> bool:
    r"""Each curve trades off: :math:`NC` nondecreasing and :math:`AC` nonincreasing in the
    design budget (to a relative 1e-6, the design's bisection tolerance).

    Parameters
    ----------
    rows : Table
        Curve rows with columns ``by``, ``eps_design``, ``nominal_cost`` and ``adversarial_cost``.
    by : str
        The column that tells the curves apart.

    Returns
    -------
    bool
        Every curve is monotone both ways (NaN costs make it False).

    Raises
    ------
    KeyError
        A row lacks one of those columns.

    Examples
    --------
    >>> rows = [{"rho": 0.5, "eps_design": eps, "nominal_cost": nc, "adversarial_cost": ac}
    ...         for eps, nc, ac in [(0.0, 7.0, 13.2), (0.05, 7.1, 12.9), (0.1, 7.2, 12.8)]]
    >>> curves_monotone(rows, "rho")
    True
    >>> rows[2]["adversarial_cost"] = 13.0  # AC rises again at the largest budget
    >>> curves_monotone(rows, "rho")
    False
    """
    groups: Dict[Any, List[Row]] = {}
    for r in rows:
        groups.setdefault(r[by], []).append(r)
    for g in groups.values():
        g = sorted(g, key=lambda r: r["eps_design"])
        nc = [-r["nominal_cost"] for r in g]
        if not (_nonincreasing(nc, 1e-6) and _nonincreasing([r["adversarial_cost"] for r in g], 1e-6)):
            return False
    return True


def _widening(rows: Table, by: str, label: str) -> Tuple[bool, str]:
    widths = tradeoff_widths(rows, by)
    shrinks = _nonincreasing([w for _, w in widths])
    (lo, w_lo), (hi, w_hi) = widths[0], widths[-1]
    text = f"{label}: {_yes(shrinks)}, width {w_lo:.3g} at {by} = {lo:.3g} vs {w_hi:.3g} at {by} = {hi:.3g}"
    if not shrinks and all(np.isfinite(w) for _, w in widths):
        # Say where the trend breaks, so a "no" is read with its size.
        at, w_min = min(widths, key=lambda kw: kw[1])
        text += f" (not monotone: minimum {w_min:.4g} at {by} = {at:.3g})"
    return shrinks, text


__all__ = ["design_budgets", "tradeoff_widths", "curves_monotone"]
