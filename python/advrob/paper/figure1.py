r"""Figure 1: the scalar predictor's excess filtering cost and its bounds (Section 4.2).

Theorem 7's upper bound, Theorem 8's lower bound and the true excess filtering cost
:math:`\Sigma_{L_\gamma} - \Sigma_\star` of the scalar predictor
(:func:`advrob.paper.examples.scalar`) against :math:`c`, for :math:`a = 0.9`,
:math:`\gamma = 4`: the data (:func:`figure1_data`), the paper's claim checked on it
(:func:`figure1_claim`) and the picture (:func:`plot_figure1`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable, Dict, List, Tuple

import numpy as np

from . import bounds
from .designs import Row, Table
from .extras import _progress
from .grids import FULL, Claim, GridSizes, _nonincreasing, _yes
from .plotting import _column, _figure, _save, decimal_log_ticks, panel_titles, styled

#: The paper's parameters (Section 6).
FIG1_A, FIG1_GAMMA = 0.9, 4.0
#: The paper does not give the c range; gamma = 4 is feasible for c above about 0.243.
FIG1_C_RANGE = (0.25, 2.0)


def figure1_data(sizes: GridSizes = FULL, progress: bool = True, a: float = FIG1_A, gamma: float = FIG1_GAMMA) -> Table:
    r"""Figure 1: bounds and true excess filtering cost of the scalar predictor against :math:`c`.

    For each :math:`c` (log-spaced in :data:`FIG1_C_RANGE`): the true
    :math:`\Sigma_{L_\gamma} - \Sigma_\star`, Theorem 8's lower bound and Theorem 7's upper
    bound, both with the true :math:`\xi` and :math:`Y_\gamma` (as the paper does).

    Parameters
    ----------
    sizes : GridSizes, default FULL
        ``scalar_c`` values of :math:`c` are used.
    progress : bool, default True
        A tqdm progress bar, drawn only when stderr is a terminal (:func:`advrob._progress.wanted`).
    a : float, default FIG1_A
    gamma : float, default FIG1_GAMMA

    Returns
    -------
    Table
        Columns ``a, gamma, c, true_gap, lower, lower_formula, lower_valid, upper,
        upper_formula, upper_valid, xi, status``; ``lower``/``upper`` are NaN where the
        theorem's conditions fail, ``*_formula`` the formula's value regardless.

    Raises
    ------
    ImportError
        ``progress`` on a terminal without tqdm (the ``figures`` extra).

    Examples
    --------
    >>> from dataclasses import replace
    >>> from advrob.paper.experiments import QUICK
    >>> from advrob.paper.figure1 import figure1_data
    >>> rows = figure1_data(replace(QUICK, scalar_c=3), progress=False)   # c = 0.25, 0.707, 2
    >>> [(round(r["c"], 3), r["lower_valid"], r["upper_valid"]) for r in rows]
    [(0.25, False, False), (0.707, True, False), (2.0, True, True)]
    >>> all(r["lower"] <= r["true_gap"] for r in rows if r["lower_valid"])
    True
    """
    cs = np.geomspace(*FIG1_C_RANGE, sizes.scalar_c)
    return [_figure1_row(a, float(c), gamma) for c in _progress(list(cs), "Figure 1", progress, unit="c")]


def _figure1_row(a: float, c: float, gamma: float) -> Row:
    lower = bounds.scalar_lower_bound(a, c, gamma)
    upper = bounds.scalar_upper_bound(a, c, gamma)
    return {
        "a": a, "gamma": gamma, "c": c, "true_gap": lower.actual,
        "lower": lower.value, "lower_formula": lower.expression, "lower_valid": lower.holds_condition,
        "upper": upper.value, "upper_formula": upper.expression, "upper_valid": upper.holds_condition,
        "xi": lower.terms.get("xi", math.nan), "status": "ok" if np.isfinite(lower.actual) else lower.reason,
    }


#: "The lower bound closely tracks the true gap": lower/true at least this at every c where
#: Theorem 8's conditions hold. A factor of 2 is 0.3 decade on the figure's log axis, against an
#: upper bound the paper calls orders of magnitude off; monotonicity alone cannot say "closely"
#: (a bound a thousand times too small can be monotone), and a rank correlation of two
#: monotone curves is 1 whatever their distance, so the criterion is a ratio.
FIG1_TRACK_RATIO = 0.5
#: "The upper bound is orders of magnitude above it": upper/true at least this (two decades) at
#: every c where Theorem 7's conditions hold.
FIG1_UPPER_FACTOR = 100.0


def figure1_claim(rows: Table) -> Claim:
    r"""The paper's Figure 1 claims, each checked.

    (i) The excess cost grows as :math:`c` (observability) decreases; (ii) the bounds bracket
    it where their conditions hold; (iii) both bounds grow as :math:`c` decreases too; (iv) the
    lower bound closely tracks the true gap: lower/true :math:`\ge` :data:`FIG1_TRACK_RATIO`
    (within a factor 2) at every :math:`c` where Theorem 8's conditions hold; (v) the upper
    bound is orders of magnitude above it: upper/true :math:`\ge` :data:`FIG1_UPPER_FACTOR`
    where Theorem 7's conditions hold. The claim holds only when all five do, each on at least
    two values of :math:`c`.

    Parameters
    ----------
    rows : Table
        As :func:`figure1_data` returns it.

    Returns
    -------
    Claim

    Raises
    ------
    KeyError
        ``rows`` lacks a column the data function writes.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from advrob.paper.experiments import QUICK
    >>> from advrob.paper.figure1 import figure1_claim, figure1_data
    >>> claim = figure1_claim(figure1_data(replace(QUICK, scalar_c=3), progress=False))
    >>> claim.holds, claim.text.split(";")[0]
    (False, 'Figure 1: excess filtering cost grows as c decreases: yes, 0.674 at c = 0.25 vs 0.000143 at c = 2')
    """
    ok = sorted((r for r in rows if np.isfinite(r["true_gap"])), key=lambda r: r["c"])
    if len(ok) < 2:
        return Claim(False, "Figure 1: fewer than two feasible values of c")
    gaps = [r["true_gap"] for r in ok]
    grows = _nonincreasing(gaps)
    low = [r for r in ok if r["lower_valid"]]
    up = [r for r in ok if r["upper_valid"]]
    bracket = all(r["lower"] <= r["true_gap"] * (1 + 1e-6) for r in low) and all(r["upper"] >= r["true_gap"] for r in up)
    low_grows, up_grows = (_nonincreasing([r[k] for r in g]) for g, k in ((low, "lower"), (up, "upper")))
    tracks, tracks_text = _ratio_at_least(low, "lower", FIG1_TRACK_RATIO, len(ok))
    far, far_text = _ratio_at_least(up, "upper", FIG1_UPPER_FACTOR, len(ok))
    text = (
        f"Figure 1: excess filtering cost grows as c decreases: {_yes(grows)}, {gaps[0]:.3g} at c = {ok[0]['c']:.3g} "
        f"vs {gaps[-1]:.3g} at c = {ok[-1]['c']:.3g}; lower <= true <= upper where the conditions hold: {_yes(bracket)}; "
        f"upper bound grows as c decreases: {_yes(up_grows)}; upper bound orders of magnitude above the true gap "
        f"(upper/true >= {FIG1_UPPER_FACTOR:g} wherever its condition holds): {_yes(far)} ({far_text}); "
        f"lower bound grows as c decreases: {_yes(low_grows)}; lower bound tracks the true gap "
        f"(lower/true >= {FIG1_TRACK_RATIO:g} wherever it is non-vacuous): {_yes(tracks)} ({tracks_text})"
    )
    return Claim(grows and bracket and up_grows and far and low_grows and tracks, text)


def _ratio_at_least(rows: Table, kind: str, bound: float, of: int) -> Tuple[bool, str]:
    """Whether ``rows[kind] / true_gap`` is ``>= bound`` on every row (at least two rows), and
    the numbers: where the bound's conditions hold, the ratio's range and where it is worst."""
    if not rows:
        return False, "its conditions hold at no c"
    ratios = [r[kind] / r["true_gap"] for r in rows]
    worst = int(np.argmin(ratios))
    passing = sum(x >= bound for x in ratios)
    holds = len(rows) >= 2 and passing == len(rows)
    text = (f"conditions hold for c >= {_min_c(rows)}, {len(rows)}/{of} c; {kind}/true >= {bound:g} at "
            f"{passing}/{len(rows)} of them; smallest {kind}/true {ratios[worst]:.3g} at c = {rows[worst]['c']:.3g}, "
            f"largest {max(ratios):.3g}")
    return holds, text


def _min_c(rows: Table) -> str:
    return f"{min(r['c'] for r in rows):.3g}" if rows else "none"


def _valid(kind: str, holds: bool) -> Callable[[Dict[str, Any]], bool]:
    """Whether a row's ``kind`` bound (``"lower"``, ``"upper"``) has its conditions hold, or fail."""
    return lambda r: bool(r[f"{kind}_valid"]) == holds


def _masked(rows: Table, key: str, keep: Callable[[Dict[str, Any]], bool]) -> np.ndarray:
    # NaN where a point is not to be drawn: matplotlib breaks the line there.
    return np.array([r[key] if keep(r) and np.isfinite(r[key]) and r[key] > 0 else np.nan for r in rows])


@styled
def plot_figure1(rows: Table, path: Path) -> Path:
    r"""Figure 1: Theorem 8 (left) and Theorem 7 (right) against the true excess filtering
    cost, log-log in :math:`c`. Solid: the bound where its conditions hold; dotted: the formula
    where they fail (not a bound). Each panel's legend is below it, off the data.

    Parameters
    ----------
    rows : Table
        As :func:`figure1_data` returns it.
    path : path-like
        The PNG to write.

    Returns
    -------
    Path

    Raises
    ------
    ImportError
        matplotlib is not installed (the ``figures`` extra).
    KeyError
        ``rows`` lacks a column the data function writes.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from advrob.paper.experiments import QUICK
    >>> from advrob.paper.figure1 import figure1_data, plot_figure1
    >>> with tempfile.TemporaryDirectory() as tmp:  # doctest: +SKIP
    ...     png = plot_figure1(figure1_data(QUICK, progress=False), Path(tmp) / "figure1.png")
    ...     print(png.name)
    figure1.png

    Skipped in the doctest run: laying out and rendering the two log-log panels takes about
    1.5 s whatever the data.
    """
    rows = sorted(rows, key=lambda r: r["c"])
    c, true = _column(rows, "c"), _column(rows, "true_gap")
    fig, axes = _figure(1, 2, figsize=(11.5, 5.8))
    for ax, kind, bound, color in [(axes[0, 0], "lower", "lower bound (Theorem 8)", "tab:blue"),
                                   (axes[0, 1], "upper", "upper bound (Theorem 7)", "tab:red")]:
        ax.plot(c, true, "k-o", ms=3, lw=1.8, label=r"true excess cost $\Sigma_{L_\gamma} - \Sigma_\star$")
        ax.plot(c, _masked(rows, kind, _valid(kind, True)), "-", color=color, lw=2,
                label=f"{bound}, where its conditions hold")
        ax.plot(c, _masked(rows, f"{kind}_formula", _valid(kind, False)), ":", color=color, lw=1.8,
                label="its formula where they fail (not a bound)")
        ax.set(xscale="log", yscale="log", xlabel="measurement gain $c$ (observability)", ylabel="excess filtering cost")
        decimal_log_ticks(ax.xaxis, _c_ticks(c))
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)  # below the axes, off the data
    panel_titles(axes.flat, ["Theorem 8's lower bound and the true excess cost",
                             "Theorem 7's upper bound and the true excess cost"])
    a, gamma = rows[0]["a"], rows[0]["gamma"]
    fig.suptitle(f"Figure 1: the scalar robust predictor against the Kalman predictor, a = {a:g}, $\\gamma$ = {gamma:g} "
                 "(bounds with the true $\\xi$ and $Y_\\gamma$)")
    return _save(fig, path)


def _c_ticks(c: np.ndarray) -> List[float]:
    # Round values, at least a factor 1.5 apart, so their labels never collide.
    lo, hi = float(np.min(c)), float(np.max(c))
    return [t for t in (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0) if lo * 0.999 <= t <= hi * 1.001]


__all__ = ["FIG1_A", "FIG1_GAMMA", "FIG1_C_RANGE", "FIG1_TRACK_RATIO", "FIG1_UPPER_FACTOR", "figure1_data", "figure1_claim", "plot_figure1"]
