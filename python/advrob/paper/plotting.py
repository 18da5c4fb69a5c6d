"""Plotting shared by the paper's figures and a user's tradeoff curves: the lazily imported
matplotlib (Agg backend, no display needed), CSV tables, tradeoff curves.

matplotlib is the optional ``figures`` extra, imported only when a picture is drawn, so
``import advrob`` works without it.
"""

from __future__ import annotations

import csv
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Tuple

import numpy as np

from .experiments import Table, require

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


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout(rect=(0, 0, 1, 0.97))  # room for the suptitle
    fig.savefig(path, dpi=130)
    _pyplot().close(fig)
    return Path(path)


def _column(rows: Table, key: str) -> np.ndarray:
    return np.array([r[key] for r in rows], dtype=float)


def _groups(rows: Table, key: str) -> List[Tuple[Any, Table]]:
    out: Dict[Any, Table] = {}
    for r in rows:
        out.setdefault(r[key], []).append(r)
    return [(k, sorted(v, key=lambda r: r["eps_design"])) for k, v in sorted(out.items())]


def _plot_curves(ax: Axes, rows: Table, by: str, label: Callable[[Any], str], eps_label: str, relative: bool = False) -> None:
    r"""One tradeoff curve per value of ``by``, from the nominal design (circle) to the most
    robust design (square); the legend gives each curve's width
    :math:`NC(K_{\varepsilon_{max}}) - NC(K_0)`.

    ``relative=False``: x = nominal cost, y = adversarial cost (the paper's plane).
    ``relative=True``: both in percent of the nominal design's, so curves of very different
    cost levels can be compared at one scale.
    """
    groups = _groups(rows, by)
    colors = _pyplot().get_cmap("viridis")(np.linspace(0.0, 0.9, len(groups)))
    for (value, g), color in zip(groups, colors):
        x, y = _column(g, "nominal_cost"), _column(g, "adversarial_cost")
        width = x[-1] - x[0]
        if relative:
            x, y = 100 * (x / x[0] - 1), 100 * (y / y[0] - 1)
        ax.plot(x, y, "-", color=color, lw=1.8, marker=".", ms=5, label=f"{label(value)} (width {width:.3g})")
        ax.plot(x[:1], y[:1], "o", color=color, ms=7, mfc="white")
        ax.plot(x[-1:], y[-1:], "s", color=color, ms=6)
    if relative:
        ax.set(xlabel="nominal cost increase (% of the nominal design's)", ylabel="adversarial cost change (%)")
    else:
        ax.set(xlabel="nominal cost $NC(K_\\varepsilon)$", ylabel=f"adversarial cost $AC_{{{eps_label}}}(K_\\varepsilon)$")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, title="o: $\\varepsilon$ = 0,  \u25a0: $\\varepsilon$ = max", title_fontsize=7)


def _arrows(ax: Axes, x: np.ndarray, y: np.ndarray, color: str) -> None:
    # A few arrowheads along the line, pointing toward increasing rho (the paper's convention).
    for i in range(0, len(x) - 1, max(1, (len(x) - 1) // 4)):
        ax.annotate("", xy=(x[i + 1], y[i + 1]), xytext=(x[i], y[i]), arrowprops=dict(arrowstyle="->", color=color, lw=1.5))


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
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    _plot_curves(ax, rows, "eps_eval", lambda v: f"$\\varepsilon_{{eval}}$ = {v:g}", "\\varepsilon_{eval}")
    ax.set_title("tradeoff curves: designs for $\\varepsilon$ in [0, $\\varepsilon_{eval}$]")
    return _save(fig, path)


__all__ = ["write_csv", "plot_tradeoff"]
