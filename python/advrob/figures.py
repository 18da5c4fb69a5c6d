r"""The paper's figures: PNG pictures, CSV data and a one-line verdict per figure.

:func:`reproduce` computes each figure's data (:mod:`advrob.experiments`), writes
``figureN_*.csv`` and ``figureN_*.png`` into the output directory, checks the paper's
qualitative claim on the data and returns (and writes to ``summary.txt``) one line per figure
saying whether the claim holds, with the numbers. Only the full grid gives verdicts on the
paper's claims; ``quick=True`` lines say they are checks of the quick grid (:func:`tally`
words the count the same way).

matplotlib (Agg backend, no display needed) and tqdm are imported only when a figure is made,
so ``import advrob`` works without them; without them this module raises an ImportError that
names the ``figures`` extra.

Figures are registered in :data:`FIGURES`; a new figure is one more :class:`FigureSpec`.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from . import experiments as ex
from .errors import InvalidArgumentError
from .examples import SETTINGS
from .experiments import Claim, GridSizes, Table

_SETTING_TITLES = {
    "state_feedback": "state feedback",
    "state_prediction": "state prediction",
    "output_feedback": "output feedback",
}


def _pyplot():
    # Lazy: the plotting stack is the optional `figures` extra; Agg renders without a display.
    matplotlib = ex.require("matplotlib")
    matplotlib.use("Agg")
    return ex.require("matplotlib.pyplot")


# ------------------------------------------------------------------------------------------
# Data files
# ------------------------------------------------------------------------------------------


def write_csv(rows: Table, path: Path) -> Path:
    """Write a :data:`~advrob.experiments.Table` as CSV (columns in order of first appearance).

    Parameters
    ----------
    rows : Table
    path : path-like

    Returns
    -------
    Path
    """
    path = Path(path)
    columns = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _save(fig, path: Path) -> Path:
    fig.tight_layout(rect=(0, 0, 1, 0.97))  # room for the suptitle
    fig.savefig(path, dpi=130)
    _pyplot().close(fig)
    return Path(path)


def _column(rows: Table, key: str) -> np.ndarray:
    return np.array([r[key] for r in rows], dtype=float)


# ------------------------------------------------------------------------------------------
# Figure 1
# ------------------------------------------------------------------------------------------


def _masked(rows: Table, key: str, keep: Callable[[Dict[str, Any]], bool]) -> np.ndarray:
    # NaN where a point is not to be drawn: matplotlib breaks the line there.
    return np.array([r[key] if keep(r) and np.isfinite(r[key]) and r[key] > 0 else np.nan for r in rows])


def plot_figure1(rows: Table, path: Path) -> Path:
    r"""Figure 1: Theorem 8 (left) and Theorem 7 (right) against the true excess filtering
    cost, log-log in :math:`c`. Solid: the bound where its conditions hold; faint: the formula
    where they fail (not a bound)."""
    plt = _pyplot()
    rows = sorted(rows, key=lambda r: r["c"])
    c, true = _column(rows, "c"), _column(rows, "true_gap")
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 4.6), sharex=True)
    panels = [
        (axes[0], "lower", "Theorem 8 lower bound", "tab:blue", "(a) lower bound and true gap"),
        (axes[1], "upper", "Theorem 7 upper bound", "tab:red", "(b) upper bound and true gap"),
    ]
    for ax, kind, label, color, title in panels:
        ax.plot(c, true, "k-o", ms=3, lw=1.8, label=r"true $\Sigma_{L_\gamma} - \Sigma_*$")
        ax.plot(c, _masked(rows, kind, lambda r: r[f"{kind}_valid"]), "-", color=color, lw=2, label=f"{label} (conditions hold)")
        ax.plot(c, _masked(rows, f"{kind}_formula", lambda r: not r[f"{kind}_valid"]), ":", color=color, lw=1.5, alpha=0.6,
                label="formula where its conditions fail (not a bound)")
        ax.set(xscale="log", yscale="log", title=title)
        ax.set(xlabel="measurement gain $c$ (observability)", ylabel="excess filtering cost")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    a, gamma = rows[0]["a"], rows[0]["gamma"]
    fig.suptitle(
        f"Figure 1: scalar robust predictor vs Kalman predictor, a = {a:g}, $\\gamma$ = {gamma:g} (true $\\xi$, $Y_\\gamma$)"
    )
    return _save(fig, path)


# ------------------------------------------------------------------------------------------
# Tradeoff curves (Figures 2, 3 and user plants)
# ------------------------------------------------------------------------------------------


def _groups(rows: Table, key: str) -> List[Tuple[Any, Table]]:
    out: Dict[Any, Table] = {}
    for r in rows:
        out.setdefault(r[key], []).append(r)
    return [(k, sorted(v, key=lambda r: r["eps_design"])) for k, v in sorted(out.items())]


def _plot_curves(ax, rows: Table, by: str, label: Callable[[Any], str], eps_label: str, relative: bool = False) -> None:
    r"""One tradeoff curve per value of ``by``, from the nominal design (circle) to the most
    robust design (square); the legend gives each curve's width
    :math:`NC(K_{arepsilon_{max}}) - NC(K_0)`.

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


def _arrows(ax, x: np.ndarray, y: np.ndarray, color: str) -> None:
    # A few arrowheads along the line, pointing toward increasing rho (the paper's convention).
    for i in range(0, len(x) - 1, max(1, (len(x) - 1) // 4)):
        ax.annotate("", xy=(x[i + 1], y[i + 1]), xytext=(x[i], y[i]), arrowprops=dict(arrowstyle="->", color=color, lw=1.5))


def _plot_envelope(ax, rows: Table) -> None:
    by_rho = _groups(rows, "rho")
    nominal = [g[0] for _, g in by_rho]
    robust = [g[-1] for _, g in by_rho]
    for pair in zip(nominal, robust):  # each rho's tradeoff, end to end
        ax.plot(_column(list(pair), "nominal_cost"), _column(list(pair), "adversarial_cost"), "-", color="0.8", lw=0.8, zorder=1)
    series = [
        (nominal, "tab:blue", "nominal design ($\\varepsilon$ = 0)"),
        (robust, "tab:orange", "robust design ($\\varepsilon$ = 0.1)"),
    ]
    for pts, color, label in series:
        x, y = _column(pts, "nominal_cost"), _column(pts, "adversarial_cost")
        ax.plot(x, y, "-o", color=color, ms=3.5, lw=1.6, label=label, zorder=2)
        _arrows(ax, x, y, color)
    first, last = by_rho[0][0], by_rho[-1][0]
    ax.annotate(f"$\\rho$ = {first:g}", (nominal[0]["nominal_cost"], nominal[0]["adversarial_cost"]), fontsize=8,
                xytext=(6, 0), textcoords="offset points")
    ax.annotate(f"$\\rho$ = {last:g}", (robust[-1]["nominal_cost"], robust[-1]["adversarial_cost"]), fontsize=8,
                xytext=(-4, -12), textcoords="offset points", ha="right")
    ax.set(xlabel="nominal cost", ylabel="adversarial cost $AC_{0.1}$")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, title="arrows: increasing $\\rho$", title_fontsize=7)


def plot_figure2(rows: Table, path: Path) -> Path:
    r"""Figure 2, one column per setting: (a) tradeoff curves per :math:`\rho` in the paper's
    plane, (b) envelopes over :math:`\rho`, (c) the curves of (a) relative to the nominal
    design (the small-cost curves of (a) are hard to see at its scale)."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 3, figsize=(16, 14))
    rho_label = lambda v: f"$\\rho$ = {v:g}"  # noqa: E731
    for col, setting in enumerate(SETTINGS):
        mine = [r for r in rows if r["setting"] == setting]
        curves = [r for r in mine if r["panel"] == "curve"]
        name = _SETTING_TITLES[setting]
        _plot_curves(axes[0, col], curves, "rho", rho_label, "0.1")
        axes[0, col].set_title(f"(a) tradeoff curves, {name}")
        _plot_envelope(axes[1, col], [r for r in mine if r["panel"] == "envelope"])
        axes[1, col].set_title(f"(b) envelopes over $\\rho$ in [0.15, 1], {name}")
        _plot_curves(axes[2, col], curves, "rho", rho_label, "0.1", relative=True)
        axes[2, col].set_title(f"(c) (a) relative to the nominal design, {name}")
    fig.suptitle("Figure 2: integrator, designs for $\\varepsilon$ in [0, 0.1], evaluated at $\\varepsilon$ = 0.1")
    return _save(fig, path)


def plot_figure3(rows: Table, path: Path) -> Path:
    r"""Figure 3: cart-pole tradeoff curves, one per fixation point :math:`\ell_0`."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    _plot_curves(ax, rows, "l0", lambda v: f"$\\ell_0$ = {v:g}", "0.125")
    sigma = rows[0].get("meas_noise_std", math.nan)
    ax.set_title(
        f"Figure 3: cart-pole tradeoff curves, designs for $\\varepsilon$ in [0, 0.125]\n(measurement noise std {sigma:g})"
    )
    return _save(fig, path)


_FIG4_STYLE = {
    "nom": ("tab:red", "-", "nom (LQG)"),
    "adv": ("tab:blue", "-", "adv ($\\varepsilon$ = 0.015)"),
    "mixed": ("tab:green", "--", "mixed H2/H$_\\infty$"),
}


def plot_figure4(rows: Table, path: Path) -> Path:
    r"""Figure 4: running-average cost against time on the nonlinear cart-pole, one panel per
    :math:`\ell_0`; lines are the mean over seeds, bands the min-max range. The legend gives each
    design's nominal cost (squared H2 norm) and H-infinity norm on the linear design model."""
    plt = _pyplot()
    series = [r for r in rows if r["panel"] == "running_average"]
    designs = {(r["l0"], r["controller"]): r for r in rows if r["panel"] == "design"}
    l0s = sorted({r["l0"] for r in series})
    fig, axes = plt.subplots(1, len(l0s), figsize=(5.2 * len(l0s), 4.6), squeeze=False)
    for ax, l0 in zip(axes[0], l0s):
        for name, (color, style, label) in _FIG4_STYLE.items():
            g = sorted((r for r in series if r["l0"] == l0 and r["controller"] == name), key=lambda r: r["time"])
            if not g:
                continue
            t = _column(g, "time")
            ax.fill_between(t, _column(g, "min"), _column(g, "max"), color=color, alpha=0.18, lw=0)
            d = designs.get((l0, name), {})
            extra = f"NC {d.get('nominal_cost', math.nan):.4g}, H$_\\infty$ {d.get('hinf_norm', math.nan):.4g}"
            if name == "mixed":
                extra += f", bound {d.get('hinf_bound', math.nan):.4g}"
            ax.plot(t, _column(g, "mean"), style, color=color, lw=1.8, label=f"{label}: {extra}")
        finals = [r["mean"] for r in series if r["l0"] == l0 and r["time"] == max(x["time"] for x in series)]
        ax.set(yscale="log", xlabel="time (s)", ylabel="running-average cost", title=f"$\\ell_0$ = {l0:g}")
        ax.set_ylim(bottom=min(finals) / 30)  # the first steps' tiny averages would squash the picture
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    n_seeds = len({r["seed"] for r in rows if r["panel"] == "final"})
    fig.suptitle(
        f"Figure 4: nonlinear cart-pole under discrete controllers (ZOH, 0.04 s), actuation noise std "
        f"{ex.FIG4_ACT_NOISE_STD:g}; mean and min-max over {n_seeds} seeds"
    )
    return _save(fig, path)


def plot_tradeoff(rows: Table, path: Path) -> Path:
    """A user's tradeoff curves, one per evaluation budget."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    _plot_curves(ax, rows, "eps_eval", lambda v: f"$\\varepsilon_{{eval}}$ = {v:g}", "\\varepsilon_{eval}")
    ax.set_title("tradeoff curves: designs for $\\varepsilon$ in [0, $\\varepsilon_{eval}$]")
    return _save(fig, path)


# ------------------------------------------------------------------------------------------
# The registry and the main command
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FigureSpec:
    """One reproducible figure.

    Attributes
    ----------
    number : int
    stem : str
        File name stem of its PNG and CSV.
    compute : callable
        ``(GridSizes, progress) -> Table``.
    plot : callable
        ``(Table, path) -> path``.
    claim : callable
        ``Table -> Claim``.
    """

    number: int
    stem: str
    compute: Callable[[GridSizes, bool], Table]
    plot: Callable[[Table, Path], Path]
    claim: Callable[[Table], Claim]


#: The figures `advrob reproduce` makes. Figure 4 needs scipy (the simulation) and cvxpy with
#: Clarabel (the mixed H2/H-infinity baseline, the ``baselines`` extra).
FIGURES: Dict[int, FigureSpec] = {
    1: FigureSpec(1, "figure1_scalar_bounds", ex.figure1_data, plot_figure1, ex.figure1_claim),
    2: FigureSpec(2, "figure2_integrator_tradeoffs", ex.figure2_data, plot_figure2, ex.figure2_claim),
    3: FigureSpec(3, "figure3_cartpole_tradeoffs", ex.figure3_data, plot_figure3, ex.figure3_claim),
    4: FigureSpec(4, "figure4_cartpole_simulation", ex.figure4_data, plot_figure4, ex.figure4_claim),
}


@dataclass(frozen=True)
class FigureResult:
    """What :func:`reproduce` made for one figure."""

    number: int
    claim: Claim
    png: Path
    csv: Path
    seconds: float


def make_figure(spec: FigureSpec, out: Path, sizes: GridSizes, progress: bool = True) -> FigureResult:
    """Compute, write and check one figure.

    The verdict is labelled with the grid it was computed on (:func:`advrob.experiments.on_grid`):
    on any grid but :data:`~advrob.experiments.FULL` it is a check of that grid's data, not a
    verdict on the paper's claim.
    """
    start = time.perf_counter()
    rows = spec.compute(sizes, progress)
    csv_path = write_csv(rows, out / f"{spec.stem}.csv")
    png = spec.plot(rows, out / f"{spec.stem}.png")
    claim = ex.on_grid(spec.claim(rows), sizes)
    return FigureResult(spec.number, claim, png, csv_path, time.perf_counter() - start)


def tally(results: Sequence[FigureResult]) -> str:
    """The count of figures whose claim holds, worded for the grid it was computed on.

    On :data:`~advrob.experiments.FULL`: ``"2/4 figures support the paper's claim"``. On any
    other grid the count is of checks of that grid's data, and the line says it is no verdict
    on the paper (Figure 2 holds on the quick grid and not on the full one).

    Parameters
    ----------
    results : sequence of FigureResult
        As :func:`reproduce` returns them.

    Returns
    -------
    str
    """
    held = sum(r.claim.holds for r in results)
    grids = sorted({r.claim.grid or "unlabelled" for r in results})
    if grids == ["full"]:
        return f"{held}/{len(results)} figures support the paper's claim"
    return (f"{held}/{len(results)} figures' checks hold on the {', '.join(grids)} grid; not a verdict on the "
            "paper's claims, which needs the full grid (run without --quick)")


def reproduce(
    figures: Optional[Sequence[int]] = None,
    out: Any = "figures",
    quick: bool = False,
    progress: bool = True,
    echo: Callable[[str], None] = print,
) -> List[FigureResult]:
    """Regenerate the paper's figures: PNG, CSV and a verdict line each, plus ``summary.txt``.

    Parameters
    ----------
    figures : sequence of int, optional
        Figure numbers (keys of :data:`FIGURES`); default all.
    out : path-like, default "figures"
        Output directory (created).
    quick : bool, default False
        Small grids (:data:`advrob.experiments.QUICK`), for tests; every verdict line then
        says it was computed on the quick grid and is no verdict on the paper's claim.
    progress : bool, default True
        tqdm progress bars on stderr.
    echo : callable, default print
        Receives each figure's summary line as it is done.

    Returns
    -------
    list of FigureResult
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    numbers = list(figures) if figures else sorted(FIGURES)
    unknown = [n for n in numbers if n not in FIGURES]
    if unknown:
        raise InvalidArgumentError(f"unknown figure(s) {unknown}; available: {sorted(FIGURES)}", {"argument": "figures"})
    results = []
    for n in numbers:
        result = make_figure(FIGURES[n], out, ex.grid_sizes(quick), progress)
        echo(_line(result))
        results.append(result)
    (out / "summary.txt").write_text("".join(_line(r) + "\n" for r in results))
    return results


def _line(result: FigureResult) -> str:
    return f"{result.claim.text} [{result.png.name}, {result.seconds:.1f} s]"


def tradeoff(
    plant_path: Any, eps_evals: Iterable[float], out: Any, designs: int = 11, progress: bool = True
) -> Tuple[Claim, Path, Path]:
    """`advrob tradeoff`: tradeoff curves of the plant in an ``.npz`` file, as CSV, PNG and a line.

    Parameters
    ----------
    plant_path : path-like
        See :func:`advrob.experiments.load_plant` for the accepted keys.
    eps_evals : iterable of float
        Evaluation budgets; one curve each.
    out : path-like
        Output directory (created); writes ``tradeoff.csv`` and ``tradeoff.png``.
    designs : int, default 11
        Designs per curve.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = ex.tradeoff_data(ex.load_plant(str(plant_path)), list(eps_evals), designs, progress)
    return ex.tradeoff_claim(rows), write_csv(rows, out / "tradeoff.csv"), plot_tradeoff(rows, out / "tradeoff.png")


__all__ = [
    "FIGURES",
    "FigureSpec",
    "FigureResult",
    "reproduce",
    "make_figure",
    "tally",
    "tradeoff",
    "write_csv",
    "plot_figure1",
    "plot_figure2",
    "plot_figure3",
    "plot_figure4",
    "plot_tradeoff",
]
