r"""The paper's figures: PNG pictures, CSV data and a one-line verdict per figure.

:func:`reproduce` computes each figure's data (the modules :mod:`~advrob.paper.figure1` ...
:mod:`~advrob.paper.figure4`), writes ``figureN_*.csv`` and ``figureN_*.png`` into the output
directory, checks the paper's qualitative claim on the data, writes to ``summary.txt`` one line
per figure saying whether the claim holds, with the numbers, and prints one short line per
figure (:func:`headline`: the figure, its verdict and its files). Only the full grid gives
verdicts on the paper's claims; on ``quick=True`` the lines say they are checks of the quick
grid (:func:`tally` words the count the same way).

matplotlib (Agg backend, no display needed) and tqdm are imported only when a figure is made,
so ``import advrob`` works without them; without them this module raises an ImportError that
names the ``figures`` extra.

Figures are registered in :data:`FIGURES`; a new figure is one more module with its data,
claim and plot functions and one more :class:`FigureSpec`. Figures that are not the paper's
are registered by name in :data:`EXTRA_FIGURES` and made only when named (``reproduce(...,
extras=[name])``, ``advrob reproduce --extra NAME``); their titles, verdict lines and the
listing (:func:`listing`, ``advrob reproduce --list``) say "not a figure of the paper".
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple

from ..errors import InvalidArgumentError
from . import experiments as ex
from . import figure1, figure2, figure3, figure4, tuning_orders
from .experiments import Claim, GridSizes, Table
from .plotting import plot_tradeoff, write_csv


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
    name : str, optional
        An extra's name (:data:`EXTRA_FIGURES`; its ``number`` is 0); empty for the paper's figures.
    description : str, optional
        What an extra shows, for the command line's listing.
    """

    number: int
    stem: str
    compute: Callable[[GridSizes, bool], Table]
    plot: Callable[[Table, Path], Path]
    claim: Callable[[Table], Claim]
    name: str = ""
    description: str = ""


#: The figures `advrob reproduce` makes. Figure 4 needs scipy (the simulation) and cvxpy with
#: Clarabel (the mixed H2/H-infinity baseline, the ``baselines`` extra).
FIGURES: Dict[int, FigureSpec] = {
    1: FigureSpec(1, "figure1_scalar_bounds", figure1.figure1_data, figure1.plot_figure1, figure1.figure1_claim),
    2: FigureSpec(2, "figure2_integrator_tradeoffs", figure2.figure2_data, figure2.plot_figure2, figure2.figure2_claim),
    3: FigureSpec(3, "figure3_cartpole_tradeoffs", figure3.figure3_data, figure3.plot_figure3, figure3.figure3_claim),
    4: FigureSpec(4, "figure4_cartpole_simulation", figure4.figure4_data, figure4.plot_figure4, figure4.figure4_claim),
}


#: Figures that are not the paper's, made only when named (``advrob reproduce --extra NAME``):
#: each says "not a figure of the paper" in its title, its verdict line and the listing.
EXTRA_FIGURES: Dict[str, FigureSpec] = {
    "tune-orders": FigureSpec(0, "extra_tune_orders", tuning_orders.tuning_orders_data, tuning_orders.plot_tuning_orders,
                              tuning_orders.tuning_orders_claim, name="tune-orders",
                              description="AC and NC of advrob.tune by controller order on the integrator and the "
                                          "cart-pole, Algorithm 2 and LQG as references (minutes; needs advrob[jax])"),
}


@dataclass(frozen=True)
class FigureResult:
    """What :func:`reproduce` made for one figure (``name``: an extra's, empty for the paper's)."""

    number: int
    claim: Claim
    png: Path
    csv: Path
    seconds: float
    name: str = ""


def listing() -> List[str]:
    """The lines of ``advrob reproduce --list``: the paper's figures, then the extras, marked.

    Returns
    -------
    list of str

    Raises
    ------
    None
        It only formats the registries.

    Examples
    --------
    >>> lines = listing()
    >>> lines[0]
    'figure 1: figure1_scalar_bounds (the paper)'
    >>> lines[-1].startswith("--extra tune-orders: NOT A FIGURE OF THE PAPER")
    True
    """
    lines = [f"figure {n}: {spec.stem} (the paper)" for n, spec in sorted(FIGURES.items())]
    return lines + [f"--extra {name}: NOT A FIGURE OF THE PAPER: {spec.description}" for name, spec in EXTRA_FIGURES.items()]


def make_figure(spec: FigureSpec, out: Path, sizes: GridSizes, progress: bool = True) -> FigureResult:
    """Compute, write and check one figure.

    The verdict is labelled with the grid it was computed on (:func:`advrob.paper.experiments.on_grid`):
    on any grid but :data:`~advrob.paper.experiments.FULL` it is a check of that grid's data, not a
    verdict on the paper's claim.

    Parameters
    ----------
    spec : FigureSpec
    out : Path
        The output directory (it must exist).
    sizes : GridSizes
    progress : bool, default True

    Returns
    -------
    FigureResult

    Raises
    ------
    ImportError
        As the figure's data and plot functions.

    Examples
    --------
    A figure of one's own, registered as :data:`FIGURES` registers the paper's: a user's
    tradeoff curves of the integrator.

    >>> import tempfile
    >>> from pathlib import Path
    >>> import advrob
    >>> from advrob.paper import experiments as ex
    >>> from advrob.paper.figures import FigureSpec, make_figure
    >>> from advrob.paper.plotting import plot_tradeoff
    >>> spec = FigureSpec(5, "integrator_tradeoff",
    ...                   lambda sizes, progress: ex.tradeoff_data(advrob.examples.integrator(), designs=2, progress=progress),
    ...                   plot_tradeoff, ex.tradeoff_claim)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     result = make_figure(spec, Path(tmp), ex.QUICK, progress=False)
    ...     print(result.png.name, result.csv.name, result.claim.holds)
    integrator_tradeoff.png integrator_tradeoff.csv True
    >>> result.claim.text.split(":")[0]     # not computed on the full grid: labelled so
    'tradeoff [quick grid'
    """
    start = time.perf_counter()
    rows = spec.compute(sizes, progress)
    csv_path = write_csv(rows, out / f"{spec.stem}.csv")
    png = spec.plot(rows, out / f"{spec.stem}.png")
    claim = ex.on_grid(spec.claim(rows), sizes)
    return FigureResult(spec.number, claim, png, csv_path, time.perf_counter() - start, spec.name)


def tally(results: Sequence[FigureResult]) -> str:
    """The count of figures whose claim holds, worded for the grid it was computed on.

    On :data:`~advrob.paper.experiments.FULL`: ``"2/4 figures support the paper's claim"``. On any
    other grid the count is of checks of that grid's data, and the line says it is no verdict
    on the paper (Figure 2 holds on the quick grid and not on the full one). Short enough for
    one terminal line (about 100 characters).

    Parameters
    ----------
    results : sequence of FigureResult
        As :func:`reproduce` returns them.

    Returns
    -------
    str

    Raises
    ------
    None
        It only counts and words.

    Examples
    --------
    >>> from pathlib import Path
    >>> from advrob.paper.experiments import Claim
    >>> from advrob.paper.figures import FigureResult, tally
    >>> done = [FigureResult(n, Claim(n != 3, f"Figure {n}: ...", grid="full"), Path(f"{n}.png"), Path(f"{n}.csv"), 0.0)
    ...         for n in (1, 2, 3)]
    >>> tally(done)
    "2/3 figures support the paper's claim"
    """
    held = sum(r.claim.holds for r in results)
    grids = sorted({r.claim.grid or "unlabelled" for r in results})
    if grids == ["full"]:
        return f"{held}/{len(results)} figures support the paper's claim"
    return (f"{held}/{len(results)} figures' checks hold on the {', '.join(grids)} grid; not a verdict on the "
            "paper's claims: run without --quick")


def reproduce(
    figures: Optional[Sequence[int]] = None,
    out: Any = "figures",
    quick: bool = False,
    progress: bool = True,
    echo: Callable[[str], None] = print,
    extras: Sequence[str] = (),
) -> List[FigureResult]:
    """Regenerate the paper's figures: PNG, CSV and a verdict line each, plus ``summary.txt``.

    Parameters
    ----------
    figures : sequence of int, optional
        Figure numbers (keys of :data:`FIGURES`); default all, or none when ``extras`` are given.
    out : path-like, default "figures"
        Output directory (created).
    quick : bool, default False
        Small grids (:data:`advrob.paper.experiments.QUICK`), for tests; every verdict line then
        says it was computed on the quick grid and is no verdict on the paper's claim.
    progress : bool, default True
        tqdm progress bars on stderr, drawn only when it is a terminal.
    echo : callable, default print
        Receives each figure's short line (:func:`headline`) as it is done; the detailed
        line, with the numbers behind the verdict, goes to ``summary.txt``.
    extras : sequence of str, default ()
        Names in :data:`EXTRA_FIGURES` (not figures of the paper), made after the figures.

    Returns
    -------
    list of FigureResult

    Raises
    ------
    InvalidArgumentError
        An unknown figure number or extra name.
    ImportError
        A figure's optional dependency is missing (the ``figures`` extra; Figure 4 also
        ``baselines``).

    Examples
    --------
    >>> import tempfile
    >>> from advrob.paper.figures import reproduce
    >>> with tempfile.TemporaryDirectory() as tmp:  # doctest: +SKIP
    ...     results = reproduce([2], out=tmp, quick=True, progress=False, echo=lambda line: None)
    ...     print([r.png.name for r in results], results[0].claim.grid)
    ['figure2_integrator_tradeoffs.png'] quick

    Skipped in the doctest run: even the quick grid of Figure 2 takes several seconds (its
    designs and its nine-panel picture). ``advrob reproduce --quick --figure 2`` is the same
    from the command line.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    numbers = list(figures) if figures else ([] if extras else sorted(FIGURES))
    unknown = [n for n in numbers if n not in FIGURES]
    if unknown:
        raise InvalidArgumentError(f"unknown figure(s) {unknown}; available: {sorted(FIGURES)}", {"argument": "figures"})
    unknown_extras = [name for name in extras if name not in EXTRA_FIGURES]
    if unknown_extras:
        raise InvalidArgumentError(f"unknown extra figure(s) {unknown_extras}; available: {sorted(EXTRA_FIGURES)}",
                                   {"argument": "extras"})
    results = []
    for spec in [FIGURES[n] for n in numbers] + [EXTRA_FIGURES[name] for name in extras]:
        result = make_figure(spec, out, ex.grid_sizes(quick), progress)
        echo(headline(result))
        results.append(result)
    (out / "summary.txt").write_text("".join(details(r) + "\n" for r in results))
    return results


def headline(result: FigureResult) -> str:
    """The short terminal line for one figure: its number, verdict and files.

    ``"claim"`` on :data:`~advrob.paper.experiments.FULL`, where the verdict is on the paper's
    claim; ``"check"`` with the grid's name in brackets on any other grid. Files are named
    relative to the output directory; the numbers behind the verdict are in :func:`details`.

    Parameters
    ----------
    result : FigureResult
        As :func:`make_figure` returns it.

    Returns
    -------
    str
        About 60 to 100 characters.

    Raises
    ------
    None
        It only formats ``result``.

    Examples
    --------
    >>> from advrob.paper.experiments import Claim
    >>> claim = Claim(True, "Figure 3 [quick grid: ...]: tradeoff widens ...", grid="quick")
    >>> headline(FigureResult(3, claim, Path("out/fig3.png"), Path("out/fig3.csv"), 2.04))
    'Figure 3 [quick grid]: check holds; fig3.png and .csv (2.0 s)'
    >>> headline(FigureResult(3, Claim(False, "Figure 3: ...", grid="full"), Path("a.png"), Path("b.csv"), 9.0))
    'Figure 3: claim does not hold; a.png, b.csv (9.0 s)'
    >>> headline(FigureResult(0, Claim(True, "...", grid="full"), Path("t.png"), Path("t.csv"), 1.0, "tune-orders"))
    'Extra tune-orders (not a figure of the paper): check holds; t.png and .csv (1.0 s)'
    """
    claim = result.claim
    tag = "" if claim.grid in (None, "full") else f" [{claim.grid} grid]"
    noun = "claim" if claim.is_paper_verdict and not result.name else "check"
    verdict = "holds" if claim.holds else "does not hold"
    same_stem = result.csv == result.png.with_suffix(".csv")
    files = f"{result.png.name} and .csv" if same_stem else f"{result.png.name}, {result.csv.name}"
    what = f"Extra {result.name} (not a figure of the paper)" if result.name else f"Figure {result.number}"
    return f"{what}{tag}: {noun} {verdict}; {files} ({result.seconds:.1f} s)"


def details(result: FigureResult) -> str:
    """The line of ``summary.txt`` for one figure: the claim's full text, the PNG and the time.

    Parameters
    ----------
    result : FigureResult
        As :func:`make_figure` returns it.

    Returns
    -------
    str
        ``"<claim text> [<png name>, <seconds> s]"``: every sub-claim with its yes/no and the
        numbers behind it, often several hundred characters.

    Raises
    ------
    None
        It only formats ``result``.

    Examples
    --------
    >>> from advrob.paper.experiments import Claim
    >>> details(FigureResult(3, Claim(True, "Figure 3: widens: yes, 205 vs 42.4"), Path("f.png"), Path("f.csv"), 2.0))
    'Figure 3: widens: yes, 205 vs 42.4 [f.png, 2.0 s]'
    """
    return f"{result.claim.text} [{result.png.name}, {result.seconds:.1f} s]"


def tradeoff(
    plant_path: Any, eps_evals: Iterable[float], out: Any, designs: int = 11, progress: bool = True
) -> Tuple[Claim, Path, Path]:
    """`advrob tradeoff`: tradeoff curves of the plant in an ``.npz`` file, as CSV, PNG and a line.

    Parameters
    ----------
    plant_path : path-like
        See :func:`advrob.paper.experiments.load_plant` for the accepted keys.
    eps_evals : iterable of float
        Evaluation budgets; one curve each.
    out : path-like
        Output directory (created); writes ``tradeoff.csv`` and ``tradeoff.png``.
    designs : int, default 11
        Designs per curve.

    Returns
    -------
    claim : Claim
    csv : Path
    png : Path

    Raises
    ------
    InvalidArgumentError
        The file's keys match no plant form (:func:`advrob.paper.experiments.load_plant`), or
        ``designs < 2``.
    ImportError
        matplotlib is not installed (the ``figures`` extra).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from advrob.paper.figures import tradeoff
    >>> A = np.array([[1.0, 0.5], [0.0, 1.0]])    # the integrator, as Plant.state_feedback's arguments
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     np.savez(Path(tmp) / "plant.npz", A=A, B0=np.eye(2), B1=np.eye(2), B2=[[0.0], [1.0]], Q=np.eye(2), R=np.eye(1))
    ...     claim, csv, png = tradeoff(Path(tmp) / "plant.npz", [0.1], Path(tmp) / "out", designs=2, progress=False)
    ...     print(csv.name, png.name, claim.holds)
    tradeoff.csv tradeoff.png True
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = ex.tradeoff_data(ex.load_plant(str(plant_path)), list(eps_evals), designs, progress)
    return ex.tradeoff_claim(rows), write_csv(rows, out / "tradeoff.csv"), plot_tradeoff(rows, out / "tradeoff.png")


__all__ = [
    "FIGURES",
    "EXTRA_FIGURES",
    "listing",
    "FigureSpec",
    "FigureResult",
    "reproduce",
    "make_figure",
    "headline",
    "details",
    "tally",
    "tradeoff",
]
