r"""Figure 2: the integrator's tradeoff curves and envelopes in its three settings (Section 6).

Tradeoff curves -- :math:`(NC(K_\varepsilon), AC_{0.1}(K_\varepsilon))` for designs
:math:`\varepsilon \in [0, 0.1]` -- of the integrator (:func:`advrob.paper.examples.integrator`)
for several :math:`\rho`, and the envelopes: the nominal and the :math:`\varepsilon = 0.1`
designs for :math:`\rho \in [0.15, 1]`. The data (:func:`figure2_data`), the paper's claim
(:func:`figure2_claim`) and the picture (:func:`plot_figure2`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, List, Tuple

import numpy as np

from ..plant import Plant
from .curves import _curve_jobs, _curve_rows, _widening, curves_monotone
from .designs import DesignCache, Table, _k
from .examples import SETTINGS, integrator
from .extras import require
from .grids import FULL, Claim, GridSizes, _yes
from .plotting import FONT, _arrows, _column, _curve_colors, _figure, _groups, _plot_curves, _save, panel_titles, styled

if TYPE_CHECKING:
    from matplotlib.axes import Axes

FIG2_EPS = 0.1
FIG2_RHO_RANGE = (0.15, 1.0)

_SETTING_TITLES = {
    "state_feedback": "state feedback",
    "state_prediction": "state prediction",
    "output_feedback": "output feedback",
}


def _integrator_plant(key: Tuple[str, float]) -> Plant:
    setting, rho = key
    return integrator(setting, rho)


def figure2_data(sizes: GridSizes = FULL, progress: bool = True) -> Table:
    r"""Figure 2: the integrator's tradeoff curves and envelopes, in its three settings.

    ``panel = "curve"`` rows: for each setting and each :math:`\rho` of
    ``sizes.curve_rhos``, designs for ``sizes.designs_per_curve`` budgets in
    :math:`[0, 0.1]`, evaluated by :math:`NC` and :math:`AC_{0.1}`. ``panel = "envelope"``
    rows: the nominal (:math:`\varepsilon = 0`) and robust (:math:`\varepsilon = 0.1`) designs
    for ``sizes.envelope_rhos`` values of :math:`\rho` in :data:`FIG2_RHO_RANGE`.

    Parameters
    ----------
    sizes : GridSizes, default FULL
        ``curve_rhos``, ``designs_per_curve`` and ``envelope_rhos`` are used.
    progress : bool, default True
        A tqdm progress bar, drawn only when stderr is a terminal (:func:`advrob._progress.wanted`).

    Returns
    -------
    Table
        Columns ``panel, setting, rho, eps_design, eps_eval, gamma, nominal_cost,
        adversarial_cost, status``.

    Raises
    ------
    ImportError
        ``progress`` on a terminal without tqdm (the ``figures`` extra).
    InvalidArgumentError
        ``sizes.designs_per_curve < 2``.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from advrob.paper.experiments import QUICK
    >>> from advrob.paper.figure2 import figure2_data
    >>> rows = figure2_data(replace(QUICK, curve_rhos=(0.5,), designs_per_curve=2, envelope_rhos=2), progress=False)
    >>> [(r["eps_design"], round(r["nominal_cost"], 4), round(r["adversarial_cost"], 4))
    ...  for r in rows if r["panel"] == "curve" and r["setting"] == "state_feedback"]
    [(0.0, 7.0, 13.1947), (0.1, 7.147, 12.8428)]
    >>> sorted({r["rho"] for r in rows if r["panel"] == "envelope"})
    [0.15, 1.0]
    """
    cache = DesignCache(_integrator_plant)
    curve_keys = [(s, _k(r)) for s in SETTINGS for r in sizes.curve_rhos]
    env_keys = [(s, _k(r)) for s in SETTINGS for r in np.linspace(*FIG2_RHO_RANGE, sizes.envelope_rhos)]
    jobs = _curve_jobs(curve_keys, FIG2_EPS, sizes.designs_per_curve) + _curve_jobs(env_keys, FIG2_EPS, 2)
    cache.run(jobs, "Figure 2", progress)
    def rows(keys: List[Tuple[str, float]], n: int, panel: str) -> Table:
        return [row for s, r in keys for row in _curve_rows(cache, (s, r), FIG2_EPS, n, panel=panel, setting=s, rho=r)]

    return rows(curve_keys, sizes.designs_per_curve, "curve") + rows(env_keys, 2, "envelope")


def figure2_claim(rows: Table) -> Claim:
    r"""The paper's Figure 2 claim: the tradeoff widens as :math:`\rho` decreases (poorer
    controllability and/or observability), monotonically along the envelope, in all three
    settings; and every curve trades nominal for adversarial cost.

    Parameters
    ----------
    rows : Table
        As :func:`figure2_data` returns it.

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
    >>> from advrob.paper.figure2 import figure2_claim, figure2_data
    >>> claim = figure2_claim(figure2_data(replace(QUICK, curve_rhos=(0.5,), designs_per_curve=2, envelope_rhos=2), progress=False))
    >>> claim.holds, "state feedback: yes, width 0.858 at rho = 0.15" in claim.text
    (True, True)
    """
    env = [r for r in rows if r["panel"] == "envelope"]
    curves = [r for r in rows if r["panel"] == "curve"]
    verdicts = [_widening([r for r in env if r["setting"] == s], "rho", s.replace("_", " ")) for s in SETTINGS]
    monotone = all(curves_monotone([r for r in curves if r["setting"] == s], "rho") for s in SETTINGS)
    holds = all(v for v, _ in verdicts) and monotone
    text = "Figure 2: tradeoff (width NC(K_0.1) - NC(K_0)) widens as rho decreases -- " + "; ".join(t for _, t in verdicts)
    return Claim(holds, text + f"; curves monotone in the design budget: {_yes(monotone)}")


def _plot_envelope(ax: Axes, rows: Table) -> None:
    """The envelopes: the nominal and the robust designs for every rho, with arrows toward
    increasing rho and a thin grey line from each rho's nominal design to its robust design."""
    by_rho = _groups(rows, "rho")
    nominal = [g[0] for _, g in by_rho]
    robust = [g[-1] for _, g in by_rho]
    for pair in zip(nominal, robust):  # each rho's tradeoff, end to end
        ax.plot(_column(list(pair), "nominal_cost"), _column(list(pair), "adversarial_cost"), "-", color="0.82", lw=0.8, zorder=1)
    for pts, color in ((nominal, _ENVELOPE_COLORS[0]), (robust, _ENVELOPE_COLORS[1])):
        x, y = _column(pts, "nominal_cost"), _column(pts, "adversarial_cost")
        ax.plot(x, y, "-", color=color, lw=1.3, alpha=0.8, zorder=2)
        _arrows(ax, x, y, color)
    for (rho, _), point, offset in ((by_rho[0], nominal[0], (6, 2)), (by_rho[-1], robust[-1], (6, -12))):
        ax.annotate(f"$\\rho$ = {rho:g}", (point["nominal_cost"], point["adversarial_cost"]), fontsize=FONT["note"],
                    xytext=offset, textcoords="offset points")


#: The nominal (epsilon = 0) and robust (epsilon = 0.1) envelopes.
_ENVELOPE_COLORS = ("tab:blue", "tab:orange")


def _legend_handles(rows: Table) -> List[Any]:
    """Figure 2's shared legend, in two rows: the colour of each rho's curve; the end markers and
    the envelopes. Ordered for matplotlib's column-by-column filling of a two-row legend."""
    Line2D = require("matplotlib.lines").Line2D
    rhos = sorted({r["rho"] for r in rows if r["panel"] == "curve"})
    first = [Line2D([], [], color=c, lw=1.8, marker=".", label=f"tradeoff curve, $\\rho$ = {rho:g}")
             for rho, c in zip(rhos, _curve_colors(len(rhos)))]
    span = "$\\rho$ in [{:g}, {:g}]".format(*FIG2_RHO_RANGE)
    second = [
        Line2D([], [], ls="", marker="o", mfc="white", mec="0.2", ms=7, label="nominal design ($\\varepsilon$ = 0)"),
        Line2D([], [], ls="", marker="s", color="0.2", ms=6, label="robust design ($\\varepsilon$ = 0.1)"),
        Line2D([], [], color=_ENVELOPE_COLORS[0], lw=1.3, label=f"nominal designs, {span} (arrows: $\\rho$ up)"),
        Line2D([], [], color=_ENVELOPE_COLORS[1], lw=1.3, label=f"robust designs, {span}"),
        Line2D([], [], color="0.82", lw=0.8, label="one $\\rho$'s nominal to robust design"),
    ]
    n = max(len(first), len(second))
    blank = [Line2D([], [], ls="", label=" ")]
    first, second = first + blank * (n - len(first)), second + blank * (n - len(second))
    return [h for pair in zip(first, second) for h in pair]


@styled
def plot_figure2(rows: Table, path: Path) -> Path:
    r"""Figure 2, one column per setting. Top row: the tradeoff curves for several
    :math:`\rho` in the paper's plane (nominal cost, adversarial cost), on the envelopes they
    run between (the nominal and the robust designs for :math:`\rho` in [0.15, 1]). Bottom
    row: the same curves relative to their nominal design, where curves of very different cost
    levels compare at one scale; its legends give each curve's width
    :math:`NC(K_{0.1}) - NC(K_0)`. One legend, below the panels, for colours and markers.

    Parameters
    ----------
    rows : Table
        As :func:`figure2_data` returns it.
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
    >>> from advrob.paper.figure2 import figure2_data, plot_figure2
    >>> with tempfile.TemporaryDirectory() as tmp:  # doctest: +SKIP
    ...     png = plot_figure2(figure2_data(QUICK, progress=False), Path(tmp) / "figure2.png")
    ...     print(png.name)
    figure2.png

    Skipped in the doctest run: laying out and rendering the nine panels takes about 2 s
    whatever the data.
    """
    fig, axes = _figure(2, len(SETTINGS), figsize=(16, 11))
    rho_label = lambda v: f"$\\rho$ = {v:g}"  # noqa: E731
    for col, setting in enumerate(SETTINGS):
        mine = [r for r in rows if r["setting"] == setting]
        curves = [r for r in mine if r["panel"] == "curve"]
        _plot_envelope(axes[0, col], [r for r in mine if r["panel"] == "envelope"])
        _plot_curves(axes[0, col], curves, "rho", rho_label, "0.1", legend=False)
        _plot_curves(axes[1, col], curves, "rho", rho_label, "0.1", relative=True, legend=False)
        axes[1, col].legend(loc="best", title="curve widths $NC(K_{0.1}) - NC(K_0)$")
    names = [_SETTING_TITLES[s].capitalize() for s in SETTINGS]
    panel_titles(axes.flat, [f"{n}: curves and envelopes" for n in names] + [f"{n}: relative to the nominal design" for n in names])
    handles = _legend_handles(rows)
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles) // 2, frameon=False)
    fig.suptitle("Figure 2: the integrator's tradeoffs, designs for $\\varepsilon$ in [0, 0.1] evaluated at $\\varepsilon$ = 0.1")
    return _save(fig, path)


__all__ = ["FIG2_EPS", "FIG2_RHO_RANGE", "figure2_data", "figure2_claim", "plot_figure2"]
