r"""Extra figure ``tune-orders`` (not a figure of the paper): :func:`advrob.tune` by controller order.

:math:`AC_{0.1}` and :math:`NC` of the controller :func:`advrob.tune` returns for every order
:math:`0 \dots n_x` on the output-feedback integrator (:math:`\rho = 0.5`) and the cart-pole
(:math:`\ell_0 = 0.7`), with Algorithm 2 (:func:`advrob.robust_controller`) and LQG
(:func:`advrob.lqg`) as horizontal reference lines; orders where ``tune`` found no stabilizing
controller are marked as such. Issue 16's picture of what a fixed-order controller gives up.

It is registered as an extra of :mod:`advrob.paper.figures` (``advrob reproduce --extra
tune-orders``), never made by the default ``advrob reproduce`` (the paper's Figures 1-4): it
takes minutes (every order is tuned from every start). Needs the ``jax`` extra.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence

from ..errors import NoSolutionError
from ..plant import Plant
from .designs import Table
from .examples import cartpole, integrator
from .extras import _progress
from .grids import FULL, Claim, GridSizes, _yes
from .plotting import _figure, _save, panel_titles, styled

#: The budget of the design and of the evaluation.
TUNE_EPS = 0.1
#: What every title and verdict of this figure says first.
NOT_THE_PAPER = "not a figure of the paper"
#: Status of an order where ``tune`` found no stabilizing controller.
NO_STABILIZING = "no stabilizing controller found"


@dataclass(frozen=True)
class Case:
    """A plant of the figure: its name and how to build it."""

    name: str
    plant: Callable[[], Plant]


CASES = (Case("integrator (output feedback, rho = 0.5)", lambda: integrator("output_feedback", rho=0.5)),
         Case("cart-pole (l0 = 0.7)", lambda: cartpole(0.7)))


def _row(case: str, controller: str, order: int, status: str, plant: Plant, k: Any, seconds: float = math.nan,
         start: str = "") -> Dict[str, Any]:
    from ..evaluation import adversarial_cost, nominal_cost

    ac, nc = (adversarial_cost(plant, k, TUNE_EPS), nominal_cost(plant, k)) if k is not None else (math.nan, math.nan)
    return {"plant": case, "controller": controller, "order": order, "status": status, "adversarial_cost": ac,
            "nominal_cost": nc, "seconds": seconds, "start": start}


def _tuned(case: str, plant: Plant, order: int, tune_kwargs: Dict[str, Any]) -> Dict[str, Any]:
    from ..tuning import tune

    begin = time.perf_counter()
    try:
        res = tune(plant, TUNE_EPS, order=order, **tune_kwargs)
    except NoSolutionError as err:
        status = NO_STABILIZING if "no stabilizing" in str(err) else "no run improved on its start"
        return _row(case, "tune", order, status, plant, None, time.perf_counter() - begin)
    return _row(case, "tune", order, "ok", plant, res.controller, time.perf_counter() - begin, res.start)


def tuning_orders_data(sizes: GridSizes = FULL, progress: bool = True, cases: Sequence[Case] = CASES,
                       orders: Optional[Sequence[int]] = None, **tune_kwargs: Any) -> Table:
    r"""The figure's rows: Algorithm 2, LQG and ``tune`` at every order, per plant.

    Parameters
    ----------
    sizes : GridSizes, default FULL
        On any grid but :data:`~advrob.paper.experiments.FULL` each ``tune`` runs from the
        design starts only (``n_random=0``) for at most 30 steps per stage, unless
        ``tune_kwargs`` say otherwise.
    progress : bool, default True
        A tqdm progress bar, drawn only when stderr is a terminal.
    cases : sequence of Case, default CASES
    orders : sequence of int, optional
        The orders (default ``0 .. nx`` of each plant).
    **tune_kwargs
        Passed to :func:`advrob.tune` (``maxiter``, ``n_random``, ...).

    Returns
    -------
    Table
        Columns ``plant, controller, order, status, adversarial_cost, nominal_cost, seconds,
        start``; ``status`` is ``"ok"``, :data:`NO_STABILIZING` or ``"no run improved on its
        start"`` (costs NaN).

    Raises
    ------
    InvalidArgumentError
        An order outside ``0 .. nx`` or a bad ``tune`` argument (:func:`advrob.tune`).
    ImportError
        JAX is not installed (``pip install 'advrob[jax]'``).

    Examples
    --------
    >>> from advrob.paper.tuning_orders import CASES, tuning_orders_data
    >>> rows = tuning_orders_data(cases=CASES[:1], orders=[0], progress=False, n_random=0)
    >>> [(r["controller"], r["status"]) for r in rows]
    [('Algorithm 2', 'ok'), ('LQG', 'ok'), ('tune', 'no stabilizing controller found')]
    """
    from ..synthesis import lqg, robust_controller

    if sizes != FULL:
        tune_kwargs = {"n_random": 0, "maxiter": 30, **tune_kwargs}
    rows: Table = []
    for case in cases:
        plant = case.plant()
        rows.append(_row(case.name, "Algorithm 2", plant.nx, "ok", plant, robust_controller(plant, TUNE_EPS).controller))
        rows.append(_row(case.name, "LQG", plant.nx, "ok", plant, lqg(plant)))
        todo = list(range(plant.nx + 1)) if orders is None else list(orders)
        for order in _progress(todo, f"tune by order, {case.name}", progress, unit="order"):
            rows.append(_tuned(case.name, plant, order, tune_kwargs))
    return rows


def _plants(rows: Table) -> List[str]:
    return list(dict.fromkeys(r["plant"] for r in rows))


def _reference(rows: Table, plant: str, controller: str) -> Dict[str, Any]:
    return next(r for r in rows if r["plant"] == plant and r["controller"] == controller)


def tuning_orders_claim(rows: Table) -> Claim:
    r"""A check of :func:`advrob.tune` on the data (not a claim of the paper).

    Where the full order :math:`n_x` was tuned, its :math:`AC` is at most Algorithm 2's
    (within a relative 1e-6: Algorithm 2's design is one of the starts, and ``tune``'s result
    is never worse than a start that evaluates); every tuned controller has finite costs; the
    text lists the orders without a stabilizing controller.

    Parameters
    ----------
    rows : Table
        As :func:`tuning_orders_data` returns it.

    Returns
    -------
    Claim

    Raises
    ------
    KeyError, StopIteration
        ``rows`` lacks a column or a reference row the data function writes.

    Examples
    --------
    >>> rows = [{"plant": "p", "controller": c, "order": o, "status": s, "adversarial_cost": ac, "nominal_cost": 1.0}
    ...         for c, o, s, ac in [("Algorithm 2", 1, "ok", 2.0), ("LQG", 1, "ok", 3.0),
    ...                             ("tune", 0, NO_STABILIZING, math.nan), ("tune", 1, "ok", 2.0)]]
    >>> claim = tuning_orders_claim(rows)
    >>> claim.holds, claim.text.split(": ", 1)[1]
    (True, 'p: no stabilizing controller at orders [0]; full-order AC 2 <= Algorithm 2 AC 2: yes')
    """
    holds, parts = True, []
    for plant in _plants(rows):
        alg2 = _reference(rows, plant, "Algorithm 2")
        tuned = [r for r in rows if r["plant"] == plant and r["controller"] == "tune"]
        ok = [r for r in tuned if r["status"] == "ok"]
        finite = all(math.isfinite(r["adversarial_cost"]) and math.isfinite(r["nominal_cost"]) for r in ok)
        text = f"{plant}: no stabilizing controller at orders {[r['order'] for r in tuned if r['status'] == NO_STABILIZING]}"
        full = [r for r in ok if r["order"] == alg2["order"]]
        if full:
            below = full[0]["adversarial_cost"] <= alg2["adversarial_cost"] * (1 + 1e-6)
            text += f"; full-order AC {full[0]['adversarial_cost']:.8g} <= Algorithm 2 AC {alg2['adversarial_cost']:.8g}: {_yes(below)}"
            holds &= below
        holds &= finite
        parts.append(text if finite else text + "; a tuned cost is not finite")
    return Claim(holds, f"tune-orders ({NOT_THE_PAPER}): " + "; ".join(parts))


def _panel(ax: Any, rows: Table, plant: str, key: str) -> None:
    """One plant's ``key`` against the order: tuned points, reference lines, failed orders."""
    tuned = [r for r in rows if r["plant"] == plant and r["controller"] == "tune"]
    orders = [r["order"] for r in tuned]
    lo, hi = min(orders + [0]) - 0.5, max(orders + [_reference(rows, plant, "Algorithm 2")["order"]]) + 0.5
    ok = [r for r in tuned if r["status"] == "ok"]
    for controller, style in (("Algorithm 2", dict(color="C3", ls="--")), ("LQG", dict(color="C0", ls=":"))):
        y = _reference(rows, plant, controller)[key]
        ax.plot([lo, hi], [y, y], lw=1.5, label=f"{controller} (full order)", **style)
    ax.plot([r["order"] for r in ok], [r[key] for r in ok], "o-", color="k", label="tune, by order")
    for r in tuned:
        if r["status"] != "ok":  # a mark at the bottom of the panel, in axes coordinates (not data)
            ax.text(r["order"], 0.04, "×", transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                    color="C1", fontsize=14)
    ax.set_xlim(lo, hi)
    ax.set_xticks(range(math.ceil(lo), math.floor(hi) + 1))
    ax.set_xlabel("controller order")
    ax.set_ylabel({"adversarial_cost": r"$AC_{0.1}$", "nominal_cost": "NC"}[key])


@styled
def plot_tuning_orders(rows: Table, path: Path) -> Path:
    r"""The extra figure ``tune-orders``: :math:`AC` and :math:`NC` against the order, per plant.

    Parameters
    ----------
    rows : Table
        As :func:`tuning_orders_data` returns it.
    path : path-like
        The PNG to write.

    Returns
    -------
    Path

    Raises
    ------
    ImportError
        matplotlib is not installed (the ``figures`` extra).
    KeyError, StopIteration
        ``rows`` lacks a column or a reference row the data function writes.

    Examples
    --------
    >>> import tempfile
    >>> rows = [{"plant": "p", "controller": c, "order": o, "status": s, "adversarial_cost": ac, "nominal_cost": nc}
    ...         for c, o, s, ac, nc in [("Algorithm 2", 1, "ok", 2.0, 1.5), ("LQG", 1, "ok", 3.0, 1.0),
    ...                                 ("tune", 0, NO_STABILIZING, math.nan, math.nan), ("tune", 1, "ok", 2.0, 1.4)]]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     print(plot_tuning_orders(rows, Path(tmp) / "t.png").name)
    t.png
    """
    from matplotlib.lines import Line2D

    plants = _plants(rows)
    fig, axes = _figure(len(plants), 2, figsize=(10, 3.6 * len(plants) + 0.8))
    titles = []
    for i, plant in enumerate(plants):
        for j, key in enumerate(("adversarial_cost", "nominal_cost")):
            _panel(axes[i, j], rows, plant, key)
            titles.append(f"{plant}: {'AC' if j == 0 else 'NC'}")
    panel_titles(axes.flat, titles)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    handles.append(Line2D([], [], ls="none", marker="x", color="C1", markersize=9))
    labels.append(f"× = {NO_STABILIZING} at that order")
    fig.legend(handles, labels, loc="outside lower center", ncols=2)
    fig.suptitle(f"advrob.tune by controller order, eps = {TUNE_EPS:g} ({NOT_THE_PAPER.upper()})")
    return _save(fig, path)


__all__ = ["TUNE_EPS", "NOT_THE_PAPER", "NO_STABILIZING", "Case", "CASES", "tuning_orders_data",
           "tuning_orders_claim", "plot_tuning_orders"]
