"""Plotting shared by the paper's figures and a user's tradeoff curves: the lazily imported
matplotlib (Agg backend, no display needed), CSV tables, tradeoff curves.

matplotlib is the optional ``figures`` extra, imported only when a picture is drawn, so
``import advrob`` works without it.
"""

from __future__ import annotations

import csv
import functools
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Callable, Dict, Iterable, List, Sequence, Tuple

import numpy as np

from ..errors import InvalidArgumentError
from .designs import Table
from .extras import require

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def _pyplot() -> ModuleType:
    # Lazy: the plotting stack is the optional `figures` extra; Agg renders without a display.
    matplotlib = require("matplotlib")
    matplotlib.use("Agg")
    return require("matplotlib.pyplot")


# ------------------------------------------------------------------------------------------
# Data files
# ------------------------------------------------------------------------------------------


def write_csv(rows: Table, path: Path) -> Path:
    """Write a :data:`~advrob.paper.experiments.Table` as CSV (columns in order of first appearance).

    Parameters
    ----------
    rows : Table
    path : path-like

    Returns
    -------
    Path

    Raises
    ------
    OSError
        ``path`` cannot be written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from advrob.paper.plotting import write_csv
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_csv([{"c": 0.5, "gap": 1.25}, {"c": 2.0, "gap": 0.5, "status": "ok"}], Path(tmp) / "t.csv")
    ...     print(path.read_text().splitlines())
    ['c,gap,status', '0.5,1.25,', '2.0,0.5,ok']
    """
    path = Path(path)
    columns = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    return path


#: Font sizes (points) of the figures' text: legible at the PNG's size without zooming.
FONT = {"legend": 10, "title": 12, "label": 11, "tick": 10, "note": 9}


def _rc() -> Dict[str, Any]:
    return {"axes.titlesize": FONT["title"], "axes.labelsize": FONT["label"], "xtick.labelsize": FONT["tick"],
            "ytick.labelsize": FONT["tick"], "legend.fontsize": FONT["legend"], "legend.title_fontsize": FONT["legend"],
            "figure.titlesize": FONT["title"] + 1}


def styled(plot: Callable[..., Path]) -> Callable[..., Path]:
    """A plot function drawn in the figures' style (:data:`FONT`), without changing the user's
    matplotlib settings outside it.

    Parameters
    ----------
    plot : callable
        ``(rows, path) -> path``, one of the figures' plot functions.

    Returns
    -------
    callable
        ``plot`` run inside :func:`matplotlib.pyplot.rc_context` with the figures' font sizes.

    Raises
    ------
    None
        Calling the result raises what ``plot`` raises, and ImportError without matplotlib.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> @styled
    ... def title_size(rows, path):
    ...     fig, ax = plt.subplots()
    ...     size = ax.set_title("t").get_fontsize()
    ...     plt.close(fig)
    ...     return size
    >>> title_size([], None) == FONT["title"]
    True
    """

    @functools.wraps(plot)
    def drawn(*args: Any, **kwargs: Any) -> Path:
        with _pyplot().rc_context(_rc()):
            return plot(*args, **kwargs)

    return drawn


def _figure(nrows: int = 1, ncols: int = 1, figsize: Tuple[float, float] = (7.5, 5.5)) -> Tuple[Figure, np.ndarray]:
    """A figure and its axes (a 2-D array) with constrained layout, which makes room for titles,
    outside legends and the suptitle."""
    fig, axes = _pyplot().subplots(nrows, ncols, figsize=figsize, squeeze=False, layout="constrained")
    return fig, axes


def _save(fig: Figure, path: Path) -> Path:
    if fig.get_layout_engine() is None:
        fig.tight_layout(rect=(0, 0, 1, 0.97))  # room for the suptitle
    fig.savefig(path, dpi=130)
    _pyplot().close(fig)
    return Path(path)


def panel_titles(axes: Iterable[Axes], titles: Sequence[str]) -> None:
    """Title the panels of one figure ``"(a) ..."``, ``"(b) ..."``, ... in reading order.

    Each panel gets its letter once, so a figure's letters are unique; a figure of one panel
    gets no letter (there is nothing to tell apart).

    Parameters
    ----------
    axes : sequence of matplotlib Axes
        The panels in reading order (row by row: ``axes.flat`` of :func:`matplotlib.pyplot.subplots`).
    titles : sequence of str
        One title per panel, a phrase that reads on its own after its letter.

    Returns
    -------
    None

    Raises
    ------
    InvalidArgumentError
        ``titles`` and ``axes`` differ in length, or there are more than 26 panels.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> fig, axes = plt.subplots(1, 2)
    >>> panel_titles(axes.flat, ["Lower bound", "Upper bound"])
    >>> [ax.get_title() for ax in axes.flat]
    ['(a) Lower bound', '(b) Upper bound']
    >>> plt.close(fig)
    """
    panels, names = list(axes), list(titles)
    if len(panels) != len(names) or len(panels) > 26:
        raise InvalidArgumentError(f"argument `titles` must give one title to each of at most 26 panels, got {len(names)} "
                                   f"titles for {len(panels)} panels", {"argument": "titles"})
    for i, (ax, title) in enumerate(zip(panels, names)):
        ax.set_title(title if len(panels) == 1 else f"({chr(ord('a') + i)}) {title}")


def decimal_log_ticks(axis: Any, ticks: Sequence[float]) -> None:
    """Label a log axis at ``ticks`` only, as plain decimals (``0.25``, ``1``, ``2``).

    matplotlib's default labels on a log axis spanning less than a decade are
    ``3 \u00d7 10^-1``-style minor labels, which collide; these are short and few.

    Parameters
    ----------
    axis : matplotlib Axis
        ``ax.xaxis`` or ``ax.yaxis`` of a log-scaled axes.
    ticks : sequence of float
        The labelled values (positive).

    Returns
    -------
    None

    Raises
    ------
    None
        matplotlib accepts any tick values; those outside the view are not drawn.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> _ = ax.plot([0.25, 2.0], [1.0, 2.0]); ax.set_xscale("log")
    >>> decimal_log_ticks(ax.xaxis, [0.25, 0.5, 1.0, 2.0])
    >>> [t.get_text() for t in ax.get_xticklabels()]
    ['0.25', '0.5', '1', '2']
    >>> plt.close(fig)
    """
    ticker = require("matplotlib.ticker")
    axis.set_major_locator(ticker.FixedLocator(list(ticks)))
    axis.set_major_formatter(ticker.FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(ticker.NullFormatter())


def _column(rows: Table, key: str) -> np.ndarray:
    return np.array([r[key] for r in rows], dtype=float)


def _groups(rows: Table, key: str) -> List[Tuple[Any, Table]]:
    out: Dict[Any, Table] = {}
    for r in rows:
        out.setdefault(r[key], []).append(r)
    return [(k, sorted(v, key=lambda r: r["eps_design"])) for k, v in sorted(out.items())]


def _curve_colors(n: int) -> np.ndarray:
    colors: np.ndarray = _pyplot().get_cmap("viridis")(np.linspace(0.0, 0.9, n))
    return colors


def _plot_curves(ax: Axes, rows: Table, by: str, label: Callable[[Any], str], eps_label: str, relative: bool = False,
                 legend: bool = True) -> None:
    r"""One tradeoff curve per value of ``by``, from the nominal design (circle) to the most
    robust design (square); the legend gives each curve's width
    :math:`NC(K_{\varepsilon_{max}}) - NC(K_0)`.

    ``relative=False``: x = nominal cost, y = adversarial cost (the paper's plane).
    ``relative=True``: both in percent of the nominal design's, so curves of very different
    cost levels can be compared at one scale. ``legend=False`` leaves the legend to the caller
    (a figure's shared one).
    """
    groups = _groups(rows, by)
    for (value, g), color in zip(groups, _curve_colors(len(groups))):
        x, y = _column(g, "nominal_cost"), _column(g, "adversarial_cost")
        width = x[-1] - x[0]
        if relative:
            x, y = 100 * (x / x[0] - 1), 100 * (y / y[0] - 1)
        ax.plot(x, y, "-", color=color, lw=1.8, marker=".", ms=5, label=f"{label(value)}: width {width:.3g}")
        ax.plot(x[:1], y[:1], "o", color=color, ms=7, mfc="white")
        ax.plot(x[-1:], y[-1:], "s", color=color, ms=6)
    if relative:
        ax.set(xlabel="nominal cost increase (%)", ylabel="adversarial cost change (%)")
    else:
        ax.set(xlabel="nominal cost $NC(K_\\varepsilon)$", ylabel=f"adversarial cost $AC_{{{eps_label}}}(K_\\varepsilon)$")
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="best", title="\u25cb $\\varepsilon$ = 0 (nominal),  \u25a0 $\\varepsilon$ = max")


def _arrows(ax: Axes, x: np.ndarray, y: np.ndarray, color: str) -> None:
    # A few arrowheads along the line, pointing toward increasing rho (the paper's convention).
    for i in range(0, len(x) - 1, max(1, (len(x) - 1) // 4)):
        ax.annotate("", xy=(x[i + 1], y[i + 1]), xytext=(x[i], y[i]), arrowprops=dict(arrowstyle="->", color=color, lw=1.5))


@styled
def plot_tradeoff(rows: Table, path: Path) -> Path:
    """A user's tradeoff curves, one per evaluation budget.

    Parameters
    ----------
    rows : Table
        As :func:`advrob.paper.experiments.tradeoff_data` returns it.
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
        ``rows`` lacks a column of the tradeoff table.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import advrob
    >>> from advrob.paper.experiments import tradeoff_data
    >>> from advrob.paper.plotting import plot_tradeoff
    >>> rows = tradeoff_data(advrob.examples.integrator("state_feedback"), designs=2, progress=False)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     png = plot_tradeoff(rows, Path(tmp) / "tradeoff.png")
    ...     print(png.name, png.stat().st_size > 0)
    tradeoff.png True
    """
    fig, axes = _figure()
    ax = axes[0, 0]
    _plot_curves(ax, rows, "eps_eval", lambda v: f"$\\varepsilon_{{eval}}$ = {v:g}", "\\varepsilon_{eval}")
    ax.set_title("Tradeoff curves: designs for $\\varepsilon$ in [0, $\\varepsilon_{eval}$]")
    return _save(fig, path)


__all__ = ["FONT", "styled", "write_csv", "plot_tradeoff", "panel_titles", "decimal_log_ticks"]
