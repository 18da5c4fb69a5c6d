r"""The shared engine of the paper's figures (Section 6) and of a user's tradeoff curves.

Every function here is pure computation: it returns a :data:`Table` (a list of rows, each a
dict of column -> value) and draws nothing. The figures are one module each
(:mod:`advrob.paper.figure1` ... :mod:`advrob.paper.figure4`: data, claim and picture);
:mod:`advrob.paper.figures` registers them and writes their files.

* :class:`DesignCache` computes robust designs (Algorithm 2) and their costs once per
  (plant, budget), through the core's study engine (:func:`advrob.study_batch`) on every core,
  so each figure computes exactly the designs it plots.
* A figure's claim function checks the paper's qualitative statement on the data and words the
  verdict with the numbers (a :class:`Claim`); the criteria shared by the tradeoff figures are
  :func:`tradeoff_widths` and :func:`curves_monotone`.
* Grid sizes are parameters (:class:`GridSizes`): :data:`FULL` for the figures, :data:`QUICK`
  for tests. A verdict is a statement about the grid it was computed on (Figure 2's output
  feedback envelope is monotone on the quick grid's four values of rho and not on the full
  grid's eighteen), so :func:`on_grid` labels every verdict not computed on :data:`FULL` as a
  check of that grid, not the paper's verdict.
* :func:`tradeoff_data` and :func:`tradeoff_claim` are the same curves for a user's plant
  (:func:`load_plant`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from types import ModuleType
from typing import Any, Callable, Dict, Generic, Hashable, Iterable, List, Optional, Sequence, Tuple, TypeVar, Union

import numpy as np

from .. import _optional
from .._progress import bar as _bar
from ..batch import DesignPoint, _design_point, _study_jobs
from ..errors import AdvrobError, InvalidArgumentError
from ..plant import MATRIX_NAMES, Plant

Row = Dict[str, Any]
Table = List[Row]
K = TypeVar("K", bound=Hashable)  # a plant's key in a DesignCache


@dataclass(frozen=True)
class GridSizes:
    """How many points each sweep takes.

    Attributes
    ----------
    scalar_c : int
        Values of :math:`c` in Figure 1.
    designs_per_curve : int
        Design budgets :math:`\\varepsilon` per tradeoff curve (both ends included).
    envelope_rhos : int
        Values of :math:`\\rho` on Figure 2's envelopes.
    curve_rhos : tuple of float
        The :math:`\\rho` of Figure 2's tradeoff curves.
    fixation_points : tuple of float
        The :math:`\\ell_0` of Figure 3's curves.
    sim_fixation_points : tuple of float
        The :math:`\\ell_0` of Figure 4's simulations.
    sim_seeds : int
        Noise seeds per simulated controller in Figure 4.
    sim_seconds : float
        Simulated time in Figure 4.
    """

    scalar_c: int
    designs_per_curve: int
    envelope_rhos: int
    curve_rhos: Tuple[float, ...]
    fixation_points: Tuple[float, ...]
    sim_fixation_points: Tuple[float, ...] = (0.85, 0.9, 0.95)
    sim_seeds: int = 10
    sim_seconds: float = 60.0


FULL = GridSizes(40, 11, 18, (0.15, 0.3, 0.5, 1.0), (0.5, 0.7, 0.85, 0.95))
QUICK = GridSizes(8, 4, 4, (0.15, 0.5, 1.0), (0.5, 0.7, 0.95), sim_fixation_points=(0.95,), sim_seeds=3, sim_seconds=12.0)


def grid_sizes(quick: bool = False) -> GridSizes:
    """:data:`QUICK` or :data:`FULL`.

    Parameters
    ----------
    quick : bool, default False
        The small grid, for tests.

    Returns
    -------
    GridSizes

    Raises
    ------
    None
        It only chooses between two constants.
    """
    return QUICK if quick else FULL


def grid_name(sizes: GridSizes) -> str:
    """``"full"`` for :data:`FULL` (the grid of the paper's verdicts), ``"quick"`` for
    :data:`QUICK`, ``"custom"`` for any other grid, however close to these.

    By value, not by a name stored in the grid: a copy of :data:`FULL` with one field changed
    must not pass for it.

    Parameters
    ----------
    sizes : GridSizes

    Returns
    -------
    str
        ``"full"``, ``"quick"`` or ``"custom"``.

    Raises
    ------
    TypeError
        ``sizes`` is not hashable (not a :class:`GridSizes`).
    """
    return {FULL: "full", QUICK: "quick"}.get(sizes, "custom")


@dataclass(frozen=True)
class Claim:
    """A figure's qualitative claim checked on its data.

    Attributes
    ----------
    holds : bool
        Every sub-claim holds on the data it was computed from.
    text : str
        One line: the claim, yes/no, and the numbers behind the verdict.
    grid : str, optional
        :func:`grid_name` of the grid the data came from, once :func:`on_grid` has labelled
        the claim; ``None`` before.
    """

    holds: bool
    text: str
    grid: Optional[str] = None

    @property
    def is_paper_verdict(self) -> bool:
        """Whether this is a verdict on the paper's claim: computed on :data:`FULL`."""
        return self.grid == "full"


def grid_label(grid: str) -> str:
    """The tag a verdict computed on the grid named ``grid`` (:func:`grid_name`) carries;
    empty for ``"full"``.

    Parameters
    ----------
    grid : str
        A :func:`grid_name`.

    Returns
    -------
    str
        ``""`` for ``"full"``, otherwise ``"[<grid> grid: a check of this grid's data, ...]"``.

    Raises
    ------
    None
        It only formats ``grid``.
    """
    if grid == "full":
        return ""
    return f"[{grid} grid: a check of this grid's data, not the paper's verdict, which the full grid can reverse]"


def on_grid(claim: Claim, sizes: GridSizes) -> Claim:
    """``claim`` labelled with the grid its data were computed on.

    A verdict on a smaller grid can differ from the full grid's (Figure 2's output feedback
    envelope is monotone on four values of rho and not on eighteen), so a verdict not computed
    on :data:`FULL` says so right after its ``"Figure N"``: the text then reads
    ``"Figure 2 [quick grid: ...]: ..."``.

    Parameters
    ----------
    claim : Claim
        As a claim function returns it.
    sizes : GridSizes
        The grid the claim's data were computed on.

    Returns
    -------
    Claim
        With ``grid = grid_name(sizes)`` and, unless ``sizes`` is :data:`FULL`, the label in
        its text.

    Raises
    ------
    TypeError
        ``sizes`` is not hashable (:func:`grid_name`).
    """
    grid = grid_name(sizes)
    label = grid_label(grid)
    if not label:
        return replace(claim, grid=grid)
    head, sep, rest = claim.text.partition(":")
    text = f"{head} {label}{sep}{rest}" if sep else f"{label} {claim.text}"
    return replace(claim, text=text, grid=grid)


# ------------------------------------------------------------------------------------------
# Optional dependencies
# ------------------------------------------------------------------------------------------


def require(module: str) -> ModuleType:
    """Import an optional dependency of the figures, or fail naming the ``figures`` extra
    (:func:`advrob._optional.require`).

    Parameters
    ----------
    module : str
        ``"tqdm"``, ``"matplotlib"``, ``"scipy.linalg"``, ...

    Returns
    -------
    module

    Raises
    ------
    ImportError
        With the install command ``pip install 'advrob[figures]'``.
    """
    return _optional.require(module, "figures", "advrob's figures")


def _progress(items: Sequence[Any], desc: str, enabled: bool, unit: str = "design") -> Iterable[Any]:
    shown = _bar(enabled, "figures", "advrob's figures", iterable=items, desc=desc, unit=unit)
    return items if shown is None else shown


# ------------------------------------------------------------------------------------------
# Designs and their evaluation, cached
# ------------------------------------------------------------------------------------------


@dataclass
class DesignCache(Generic[K]):
    r"""Robust designs (Algorithm 2) and their costs, each computed once.

    Named for what it is, a cache: release 0.1 called it ``Designer``, the name the Rust core
    gives the function type ``riccati::synth::Designer`` (one soft-constrained design at a
    level, which Algorithm 2 calls).

    Parameters
    ----------
    make_plant : callable
        ``key -> Plant`` for the hashable plant keys the sweeps use.
    """

    make_plant: Callable[[K], Plant]
    _plants: Dict[K, Plant] = field(default_factory=dict)
    _points: Dict[Tuple[K, float, float], Row] = field(default_factory=dict)

    def plant(self, key: K) -> Plant:
        """The plant for ``key`` (built once)."""
        if key not in self._plants:
            self._plants[key] = self.make_plant(key)
        return self._plants[key]

    def point(self, key: K, eps: float, eps_eval: float) -> Row:
        """``{eps_design, gamma, nominal_cost, adversarial_cost, status}`` for one design."""
        job = (key, _k(eps), _k(eps_eval))
        if job not in self._points:
            self.run([job], "", progress=False)
        return dict(self._points[job])

    def run(self, jobs: Sequence[Tuple[K, float, float]], desc: str, progress: bool) -> None:
        r"""Compute the distinct ``(key, eps, eps_eval)`` jobs on every core: each
        :math:`K_\varepsilon` = ``robust_controller(plant, eps)`` designed once by the core's study
        engine (:func:`advrob.study_batch`), evaluated by :math:`NC` and :math:`AC_{\varepsilon_{eval}}`
        at every ``eps_eval`` asked of it, in chunks of designs (the progress bar advances per chunk).

        Parameters
        ----------
        jobs : sequence of (key, float, float)
            Plant key, design and evaluation budget; repeats and computed jobs are skipped.
        desc, progress : str, bool
            The progress bar's label, and whether to show one.

        Returns
        -------
        None
            The rows are kept for :meth:`point`, in the bits the one-at-a-time functions give;
            a failure (no admissible design, say) is a row's ``status``, with NaN costs.

        Raises
        ------
        ArgumentTypeError, ImportError
            A budget is not a real number or ``make_plant`` gave no :class:`~advrob.Plant`;
            ``progress`` without tqdm (the ``figures`` extra).

        Examples
        --------
        >>> import advrob
        >>> cache = DesignCache(lambda rho: advrob.examples.integrator("state_feedback", rho))
        >>> cache.run([(0.5, 0.05, 0.0), (0.5, 0.05, 0.1)], "", progress=False)
        >>> round(cache.point(0.5, 0.05, 0.1)["adversarial_cost"], 6)
        12.863535
        """
        designs: Dict[Tuple[K, float], List[float]] = {}
        for key, eps, eps_eval in dict.fromkeys((k, _k(e), _k(v)) for k, e, v in jobs):
            if (key, eps, eps_eval) not in self._points:
                designs.setdefault((key, eps), []).append(eps_eval)
        todo = list(designs.items())
        bar = _progress_bar(len(todo), desc, progress)
        try:
            for chunk in (todo[i : i + _CHUNK] for i in range(0, len(todo), _CHUNK)):
                plants = [self.plant(key) for (key, _), _ in chunk]
                points = _study_jobs(plants, [eps for (_, eps), _ in chunk], [evals for _, evals in chunk])
                for ((key, eps), evals), plant, point in zip(chunk, plants, points):
                    for j, eps_eval in enumerate(evals):
                        self._points[(key, eps, eps_eval)] = _row(eps, _design_point(point, plant.kind, j))
                if bar is not None:
                    bar.update(len(chunk))
        finally:
            if bar is not None:
                bar.close()


#: Designs per batch call: enough to keep both cores busy, small enough for a live progress bar.
_CHUNK = 32


def _row(eps: float, point: Union[DesignPoint, AdvrobError]) -> Row:
    """A table row for one design: costs, or NaN costs and the error as ``status``."""
    if isinstance(point, AdvrobError):
        nan = dict.fromkeys(("gamma", "nominal_cost", "adversarial_cost"), math.nan)
        return {"eps_design": eps, **nan, "status": f"{type(point).__name__}: {point}"}
    status = "at_boundary" if point.design.at_boundary else "ok"
    return {"eps_design": eps, "gamma": point.design.gamma, "nominal_cost": point.nominal_cost,
            "adversarial_cost": point.adversarial_cost, "status": status}


def _progress_bar(total: int, desc: str, enabled: bool) -> Any:  # a tqdm bar, or None
    return _bar(enabled and total > 0, "figures", "advrob's figures", total=total, desc=desc, unit="design")


def _k(x: float) -> float:
    # Grid values from linspace differ from their literals in the last bits (0.30000000000000004);
    # rounding makes them the same cache key.
    return round(float(x), 12)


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
    """
    if n < 2:
        raise InvalidArgumentError(f"a tradeoff curve needs at least 2 designs, got {n}", {"argument": "n"})
    return [_k(e) for e in np.linspace(0.0, eps_eval, n)]


def _curve_jobs(keys: Iterable[K], eps_eval: float, n: int) -> List[Tuple[K, float, float]]:
    return [(key, eps, eps_eval) for key in keys for eps in design_budgets(eps_eval, n)]


def _curve_rows(cache: DesignCache[K], key: K, eps_eval: float, n: int, **labels: Any) -> Table:
    return [{**labels, **cache.point(key, eps, eps_eval), "eps_eval": eps_eval} for eps in design_budgets(eps_eval, n)]


def _nonincreasing(values: Sequence[float], rtol: float = 1e-9) -> bool:
    v = np.asarray(values, dtype=float)
    return bool(len(v) > 1 and np.all(np.isfinite(v)) and np.all(np.diff(v) <= rtol * np.abs(v[:-1])))


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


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


# ------------------------------------------------------------------------------------------
# A user's plant
# ------------------------------------------------------------------------------------------

_SHORTHANDS = {
    "state_feedback": ("A", "B0", "B1", "B2", "Q", "R"),
    "state_prediction": ("A", "B0", "B1", "C2", "D20", "D21"),
}


def load_plant(path: str) -> Plant:
    r"""A plant from an ``.npz`` file of matrices.

    Accepted key sets: the nine matrices ``A, B0, B1, B2, C1, D12, C2, D20, D21``
    (:class:`advrob.Plant`); ``A, B0, B1, B2, Q, R`` (:meth:`advrob.Plant.state_feedback`);
    ``A, B0, B1, C2, D20, D21`` (:meth:`advrob.Plant.state_prediction`).

    Parameters
    ----------
    path : str
        The ``.npz`` file (``numpy.savez`` writes one).

    Returns
    -------
    Plant

    Raises
    ------
    InvalidArgumentError
        The file's keys match none of these sets.
    """
    with np.load(path) as data:
        mats = {k: np.asarray(data[k]) for k in data.files}
    if set(MATRIX_NAMES) <= set(mats):
        return Plant(**{k: mats[k] for k in MATRIX_NAMES})
    for kind, names in _SHORTHANDS.items():
        if set(names) <= set(mats):
            plant: Plant = getattr(Plant, kind)(*(mats[k] for k in names))
            return plant
    raise InvalidArgumentError(
        f"{path}: keys {sorted(mats)} match no plant form; need {list(MATRIX_NAMES)} or one of "
        + ", ".join(str(list(v)) for v in _SHORTHANDS.values()),
        {"argument": "path"},
    )


def tradeoff_data(
    plant: Plant, eps_evals: Sequence[float] = (0.1,), designs: int = 11, progress: bool = True
) -> Table:
    r"""Tradeoff curves of any plant: for each evaluation budget :math:`\varepsilon_{eval}`,
    designs for ``designs`` budgets in :math:`[0, \varepsilon_{eval}]`, evaluated by
    :math:`NC` and :math:`AC_{\varepsilon_{eval}}`.

    Parameters
    ----------
    plant : Plant
    eps_evals : sequence of float, default (0.1,)
        Evaluation budgets, one curve each (0.1 is Figure 2's).
    designs : int, default 11
        Designs per curve.
    progress : bool, default True
        A tqdm progress bar, drawn only when stderr is a terminal (:func:`advrob._progress.wanted`).

    Returns
    -------
    Table
        Columns ``eps_eval, eps_design, gamma, nominal_cost, adversarial_cost, status``.

    Raises
    ------
    InvalidArgumentError
        ``designs < 2`` (:func:`design_budgets`).
    ImportError
        ``progress`` on a terminal without tqdm (the ``figures`` extra).
    """
    cache = DesignCache[str](lambda _key: plant)
    evals = [_k(e) for e in eps_evals]
    cache.run([job for e in evals for job in _curve_jobs(["plant"], e, designs)], "tradeoff", progress)
    return [row for e in evals for row in _curve_rows(cache, "plant", e, designs)]


def tradeoff_claim(rows: Table) -> Claim:
    """Summary of a user's tradeoff curves: the width of each and whether each trades off.

    Parameters
    ----------
    rows : Table
        As :func:`tradeoff_data` returns it.

    Returns
    -------
    Claim
        Holds when every curve is monotone (:func:`curves_monotone`).

    Raises
    ------
    KeyError
        ``rows`` lacks a column of :func:`tradeoff_data`'s.
    """
    parts = [f"eps_eval = {e:.3g}: width {w:.4g}" for e, w in tradeoff_widths(rows, "eps_eval")]
    monotone = curves_monotone(rows, "eps_eval")
    return Claim(monotone, "tradeoff: " + "; ".join(parts) + f"; curves monotone in the design budget: {_yes(monotone)}")


__all__ = [
    "Row",
    "Table",
    "GridSizes",
    "FULL",
    "QUICK",
    "grid_sizes",
    "grid_name",
    "Claim",
    "grid_label",
    "on_grid",
    "DesignCache",
    "design_budgets",
    "tradeoff_widths",
    "curves_monotone",
    "load_plant",
    "tradeoff_data",
    "tradeoff_claim",
    "require",
]


def __getattr__(name: str) -> Any:
    # Release 0.1's name of DesignCache, kept for one release.
    if name == "Designer":
        import warnings

        warnings.warn("advrob.paper.experiments.Designer is deprecated: use DesignCache", DeprecationWarning, stacklevel=2)
        return DesignCache
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
