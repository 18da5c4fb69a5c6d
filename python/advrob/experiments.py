r"""The data of the paper's figures (Section 6), computed from scratch as tidy tables.

Every function here is pure computation: it returns a :data:`Table` (a list of rows, each a
dict of column -> value) and draws nothing; :mod:`advrob.figures` plots and writes them.

* Figure 1 (:func:`figure1_data`): Theorem 7's upper bound, Theorem 8's lower bound and the
  true excess filtering cost :math:`\Sigma_{L_\gamma} - \Sigma_\star` of the scalar predictor
  (:func:`advrob.examples.scalar`) against :math:`c`, for :math:`a = 0.9`, :math:`\gamma = 4`.
* Figure 2 (:func:`figure2_data`): tradeoff curves -- :math:`(NC(K_\varepsilon),
  AC_{0.1}(K_\varepsilon))` for designs :math:`\varepsilon \in [0, 0.1]` -- of the integrator
  in its three settings for several :math:`\rho`, and the envelopes: the nominal and the
  :math:`\varepsilon = 0.1` designs for :math:`\rho \in [0.15, 1]`.
* Figure 3 (:func:`figure3_data`): cart-pole tradeoff curves (evaluation budget 0.125) for
  several fixation points :math:`\ell_0`.
* Figure 4 (:func:`figure4_data`): the nonlinear cart-pole simulated under LQG ("nom"), the robust
  design for :math:`\varepsilon = 0.015` ("adv") and a mixed H2/H-infinity design ("mixed"),
  adversary entering all states and the measurement (:mod:`advrob.cartpole_sim`, :mod:`advrob.mixed`).

Each figure has a claim function (:func:`figure1_claim`, ...) that checks the paper's
qualitative statement on the data and words the verdict with the numbers. A figure supports
the paper only when every sub-claim holds; each sub-claim's criterion is a stated number
(:data:`FIG1_TRACK_RATIO`, :data:`FIG1_UPPER_FACTOR`, :data:`FIG4_LIKE_MIXED_RTOL`).

Grid sizes are parameters (:class:`GridSizes`): :data:`FULL` for the figures, :data:`QUICK`
for tests. A verdict is a statement about the grid it was computed on (Figure 2's output
feedback envelope is monotone on the quick grid's four values of rho and not on the full
grid's eighteen), so :func:`on_grid` labels every verdict not computed on :data:`FULL` as a
check of that grid, not the paper's verdict. Designs are cached per (plant, budget), so each
figure computes exactly the designs it plots, once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Dict, Hashable, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import bounds
from .batch import DesignPoint, robust_design_batch
from .errors import AdvrobError, InvalidArgumentError
from .evaluation import adversarial_cost, hinf_norm, nominal_cost
from .examples import cartpole, integrator, SETTINGS
from .plant import MATRIX_NAMES, Plant
from .synthesis import lqg, robust_controller

Row = Dict[str, Any]
Table = List[Row]

#: The paper's parameters (Section 6).
FIG1_A, FIG1_GAMMA = 0.9, 4.0
#: The paper does not give the c range; gamma = 4 is feasible for c above about 0.243.
FIG1_C_RANGE = (0.25, 2.0)
FIG2_EPS = 0.1
FIG2_RHO_RANGE = (0.15, 1.0)
FIG3_EPS = 0.125
FIG4_EPS = 0.015
#: The paper's H-infinity bound for its (continuous-time) mixed design; raised to the nearest
#: feasible bound when the discrete LMIs are infeasible at it.
FIG4_HINF_BOUND = 20.0
FIG4_ACT_NOISE_STD = 0.002
#: Every this many sampling steps a running-average point goes into the table (and the last one).
FIG4_STRIDE = 5
#: "adv performs like mixed": adv's mean final running-average cost within this relative
#: distance of mixed's, both ways (adv/mixed in [1/1.1, 1.1]). A stated choice: the paper's claim
#: is read off a log-scale plot, where 10% is 0.04 decade, while the nom/adv gaps the figure is
#: about are factors of 2 to 17 in our full run; "like" is symmetric, so adv far below mixed
#: is not "like" it either.
FIG4_LIKE_MIXED_RTOL = 0.10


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
    """:data:`QUICK` or :data:`FULL`."""
    return QUICK if quick else FULL


def grid_name(sizes: GridSizes) -> str:
    """``"full"`` for :data:`FULL` (the grid of the paper's verdicts), ``"quick"`` for
    :data:`QUICK`, ``"custom"`` for any other grid, however close to these.

    By value, not by a name stored in the grid: a copy of :data:`FULL` with one field changed
    must not pass for it.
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
    empty for ``"full"``."""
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


def require(module: str):
    """Import an optional dependency of the figures, or fail naming the ``figures`` extra.

    Parameters
    ----------
    module : str
        ``"tqdm"`` or ``"matplotlib"``.

    Raises
    ------
    ImportError
        With the install command ``pip install 'advrob[figures]'``.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise ImportError(
            f"advrob's figures need {module}, which is not installed: pip install 'advrob[figures]'"
        ) from err


def _progress(items: Sequence[Any], desc: str, enabled: bool, unit: str = "design") -> Iterable[Any]:
    if not enabled:
        return items
    return require("tqdm").tqdm(items, desc=desc, unit=unit, leave=False, dynamic_ncols=True)


# ------------------------------------------------------------------------------------------
# Designs and their evaluation, cached
# ------------------------------------------------------------------------------------------


@dataclass
class Designer:
    r"""Robust designs (Algorithm 2) and their costs, each computed once.

    Parameters
    ----------
    make_plant : callable
        ``key -> Plant`` for the hashable plant keys the sweeps use.

    Notes
    -----
    :meth:`point` designs :math:`K_\varepsilon` = ``robust_controller(plant, eps)`` (the
    nominal design for ``eps = 0``) and evaluates :math:`NC(K_\varepsilon)` and
    :math:`AC_{\varepsilon_{eval}}(K_\varepsilon)`. A failure (no admissible design, say) is
    recorded in the row's ``status`` with NaN costs rather than aborting the sweep.
    """

    make_plant: Callable[[Hashable], Plant]
    _plants: Dict[Hashable, Plant] = field(default_factory=dict)
    _points: Dict[Tuple[Hashable, float, float], Row] = field(default_factory=dict)

    def plant(self, key: Hashable) -> Plant:
        """The plant for ``key`` (built once)."""
        if key not in self._plants:
            self._plants[key] = self.make_plant(key)
        return self._plants[key]

    def point(self, key: Hashable, eps: float, eps_eval: float) -> Row:
        """``{eps_design, gamma, nominal_cost, adversarial_cost, status}`` for one design."""
        job = (key, _k(eps), _k(eps_eval))
        if job not in self._points:
            self.run([job], "", progress=False)
        return dict(self._points[job])

    def run(self, jobs: Sequence[Tuple[Hashable, float, float]], desc: str, progress: bool) -> None:
        """Compute the distinct ``(key, eps, eps_eval)`` jobs on every core, with a progress bar.

        Jobs go to :func:`advrob.robust_design_batch` in chunks (the progress bar advances per
        chunk); results are the bits the one-at-a-time functions give.
        """
        todo = [j for j in dict.fromkeys((k, _k(e), _k(v)) for k, e, v in jobs) if j not in self._points]
        chunks = [todo[i : i + _CHUNK] for i in range(0, len(todo), _CHUNK)]
        bar = _progress_bar(len(todo), desc, progress)
        try:
            for chunk in chunks:
                points = robust_design_batch(
                    [self.plant(k) for k, _, _ in chunk], [e for _, e, _ in chunk], [v for _, _, v in chunk],
                    errors="return",
                )
                for job, point in zip(chunk, points):
                    self._points[job] = _row(job[1], point)
                if bar is not None:
                    bar.update(len(chunk))
        finally:
            if bar is not None:
                bar.close()


#: Designs per batch call: enough to keep both cores busy, small enough for a live progress bar.
_CHUNK = 32


def _row(eps: float, point: Union[DesignPoint, AdvrobError]) -> Row:
    """A table row for one design: costs, or NaN costs and the error as ``status``."""
    row: Row = {"eps_design": eps, "gamma": math.nan, "nominal_cost": math.nan, "adversarial_cost": math.nan}
    if isinstance(point, AdvrobError):
        row["status"] = f"{type(point).__name__}: {point}"
        return row
    row["gamma"] = point.design.gamma
    row["nominal_cost"] = point.nominal_cost
    row["adversarial_cost"] = point.adversarial_cost
    row["status"] = "at_boundary" if point.design.at_boundary else "ok"
    return row


def _progress_bar(total: int, desc: str, enabled: bool):
    if not enabled or total == 0:
        return None
    return require("tqdm").tqdm(total=total, desc=desc, unit="design", leave=False, dynamic_ncols=True)


def _k(x: float) -> float:
    # Grid values from linspace differ from their literals in the last bits (0.30000000000000004);
    # rounding makes them the same cache key.
    return round(float(x), 12)


def design_budgets(eps_eval: float, n: int) -> List[float]:
    r"""The design budgets of a tradeoff curve: ``n`` values evenly spaced in
    :math:`[0, \varepsilon_{eval}]`, both ends included."""
    if n < 2:
        raise InvalidArgumentError(f"a tradeoff curve needs at least 2 designs, got {n}", {"argument": "n"})
    return [_k(e) for e in np.linspace(0.0, eps_eval, n)]


def _curve_jobs(keys: Iterable[Hashable], eps_eval: float, n: int) -> List[Tuple[Hashable, float, float]]:
    return [(key, eps, eps_eval) for key in keys for eps in design_budgets(eps_eval, n)]


def _curve_rows(designer: Designer, key: Hashable, eps_eval: float, n: int, **labels: Any) -> Table:
    return [{**labels, **designer.point(key, eps, eps_eval), "eps_eval": eps_eval} for eps in design_budgets(eps_eval, n)]


# ------------------------------------------------------------------------------------------
# Figure 1: scalar filtering bounds
# ------------------------------------------------------------------------------------------


def figure1_data(sizes: GridSizes = FULL, progress: bool = True, a: float = FIG1_A, gamma: float = FIG1_GAMMA) -> Table:
    r"""Figure 1: bounds and true excess filtering cost of the scalar predictor against :math:`c`.

    For each :math:`c` (log-spaced in :data:`FIG1_C_RANGE`): the true
    :math:`\Sigma_{L_\gamma} - \Sigma_\star`, Theorem 8's lower bound and Theorem 7's upper
    bound, both with the true :math:`\xi` and :math:`Y_\gamma` (as the paper does).

    Returns
    -------
    Table
        Columns ``a, gamma, c, true_gap, lower, lower_formula, lower_valid, upper,
        upper_formula, upper_valid, xi, status``; ``lower``/``upper`` are NaN where the
        theorem's conditions fail, ``*_formula`` the formula's value regardless.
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


def _nonincreasing(values: Sequence[float], rtol: float = 1e-9) -> bool:
    v = np.asarray(values, dtype=float)
    return bool(len(v) > 1 and np.all(np.isfinite(v)) and np.all(np.diff(v) <= rtol * np.abs(v[:-1])))


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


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


# ------------------------------------------------------------------------------------------
# Figure 2: integrator tradeoff curves and envelopes
# ------------------------------------------------------------------------------------------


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

    Returns
    -------
    Table
        Columns ``panel, setting, rho, eps_design, eps_eval, gamma, nominal_cost,
        adversarial_cost, status``.
    """
    designer = Designer(_integrator_plant)
    curve_keys = [(s, _k(r)) for s in SETTINGS for r in sizes.curve_rhos]
    env_keys = [(s, _k(r)) for s in SETTINGS for r in np.linspace(*FIG2_RHO_RANGE, sizes.envelope_rhos)]
    jobs = _curve_jobs(curve_keys, FIG2_EPS, sizes.designs_per_curve) + _curve_jobs(env_keys, FIG2_EPS, 2)
    designer.run(jobs, "Figure 2", progress)
    def rows(keys, n, panel):
        return [row for s, r in keys for row in _curve_rows(designer, (s, r), FIG2_EPS, n, panel=panel, setting=s, rho=r)]

    return rows(curve_keys, sizes.designs_per_curve, "curve") + rows(env_keys, 2, "envelope")


def tradeoff_widths(rows: Table, by: str) -> List[Tuple[float, float]]:
    r"""Per curve (grouped by column ``by``), the width :math:`NC(K_{\varepsilon_{eval}}) - NC(K_0)`:
    the nominal cost given up for robustness to the evaluation budget. Sorted by ``by``."""
    groups: Dict[float, Dict[float, float]] = {}
    for r in rows:
        groups.setdefault(r[by], {})[r["eps_design"]] = r["nominal_cost"]
    return sorted((key, g[max(g)] - g[min(g)]) for key, g in groups.items())


def curves_monotone(rows: Table, by: str) -> bool:
    r"""Each curve trades off: :math:`NC` nondecreasing and :math:`AC` nonincreasing in the
    design budget (to a relative 1e-6, the design's bisection tolerance)."""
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


def figure2_claim(rows: Table) -> Claim:
    r"""The paper's Figure 2 claim: the tradeoff widens as :math:`\rho` decreases (poorer
    controllability and/or observability), monotonically along the envelope, in all three
    settings; and every curve trades nominal for adversarial cost."""
    env = [r for r in rows if r["panel"] == "envelope"]
    curves = [r for r in rows if r["panel"] == "curve"]
    verdicts = [_widening([r for r in env if r["setting"] == s], "rho", s.replace("_", " ")) for s in SETTINGS]
    monotone = all(curves_monotone([r for r in curves if r["setting"] == s], "rho") for s in SETTINGS)
    holds = all(v for v, _ in verdicts) and monotone
    text = "Figure 2: tradeoff (width NC(K_0.1) - NC(K_0)) widens as rho decreases -- " + "; ".join(t for _, t in verdicts)
    return Claim(holds, text + f"; curves monotone in the design budget: {_yes(monotone)}")


# ------------------------------------------------------------------------------------------
# Figure 3: cart-pole tradeoff curves
# ------------------------------------------------------------------------------------------


def figure3_data(sizes: GridSizes = FULL, progress: bool = True, meas_noise_std: float = 0.1) -> Table:
    r"""Figure 3: the cart-pole's tradeoff curves for the fixation points ``sizes.fixation_points``.

    Designs for ``sizes.designs_per_curve`` budgets in :math:`[0, 0.125]`, evaluated by
    :math:`NC` and :math:`AC_{0.125}` (:func:`advrob.examples.cartpole`, adversary with the
    input).

    Returns
    -------
    Table
        Columns ``l0, meas_noise_std, eps_design, eps_eval, gamma, nominal_cost,
        adversarial_cost, status``.
    """
    designer = Designer(lambda l0: cartpole(l0, meas_noise_std=meas_noise_std))
    keys = [_k(l0) for l0 in sizes.fixation_points]
    designer.run(_curve_jobs(keys, FIG3_EPS, sizes.designs_per_curve), "Figure 3", progress)
    n = sizes.designs_per_curve
    return [row for l0 in keys for row in _curve_rows(designer, l0, FIG3_EPS, n, l0=l0, meas_noise_std=meas_noise_std)]


def figure3_claim(rows: Table) -> Claim:
    r"""The paper's Figure 3 claim: the tradeoff becomes more severe as the fixation point
    :math:`\ell_0` decreases (poorer observability)."""
    widens, text = _widening(rows, "l0", "Figure 3: tradeoff widens as l0 decreases")
    monotone = curves_monotone(rows, "l0")
    return Claim(widens and monotone, text + f"; curves monotone in the design budget: {_yes(monotone)}")


# ------------------------------------------------------------------------------------------
# Figure 4: nonlinear cart-pole simulations
# ------------------------------------------------------------------------------------------

FIG4_CONTROLLERS = ("nom", "adv", "mixed")


def _figure4_plant(l0: float, meas_noise_std: float) -> Plant:
    return cartpole(l0, meas_noise_std=meas_noise_std, adversary="all")


def _figure4_designs(l0: float, meas_noise_std: float, adv, mixed) -> Tuple[Dict[str, Any], Table]:
    """The three controllers for one fixation point and their design rows (independent evaluation)."""
    plant = _figure4_plant(l0, meas_noise_std)
    controllers = {"nom": lqg(plant), "adv": adv.controller, "mixed": mixed.controller}
    zoh = _zoh_cartpole()
    rows = []
    for name, K in controllers.items():
        rows.append({
            "panel": "design", "l0": l0, "controller": name, "meas_noise_std": meas_noise_std,
            "eps_design": FIG4_EPS if name == "adv" else (0.0 if name == "nom" else math.nan),
            "gamma": adv.gamma if name == "adv" else math.nan,
            "hinf_bound_requested": FIG4_HINF_BOUND if name == "mixed" else math.nan,
            "hinf_bound": mixed.bound if name == "mixed" else math.nan,
            "nominal_cost": nominal_cost(plant, K), "hinf_norm": hinf_norm(plant, K),
            "lmi_h2_bound": mixed.lmi_h2_bound if name == "mixed" else math.nan,
            "hinf_optimum": mixed.hinf_optimum if name == "mixed" and mixed.hinf_optimum is not None else math.nan,
            "spectral_radius_euler": _loop_radius(plant.A, plant.B2, plant.C2, K),
            "spectral_radius_zoh": _loop_radius(zoh[0], zoh[1], plant.C2, K),
            "status": "ok" if name != "mixed" or mixed.feasible_at_request else "bound raised: " + "; ".join(
                f"{g:.4g}: {o}" for g, o in mixed.history),
        })
    return controllers, rows


def _zoh_cartpole(dt: float = 0.04) -> Tuple[np.ndarray, np.ndarray]:
    r"""The exact zero-order-hold discretization of the linearized cart-pole, the linear model the
    simulation actually is near the upright equilibrium (the design uses Euler)."""
    from scipy.linalg import expm

    from .examples import cartpole_matrices

    A, B = cartpole_matrices(dt=1.0)  # I + Ac, Bc
    n = A.shape[0]
    E = expm(dt * np.block([[A - np.eye(n), B], [np.zeros((1, n + 1))]]))
    return E[:n, :n], E[:n, n:]


def _loop_radius(A: np.ndarray, B: np.ndarray, C: np.ndarray, K) -> float:
    Acl = np.block([[A + B @ K.D @ C, B @ K.C], [K.B @ C, K.A]])
    return float(max(abs(np.linalg.eigvals(Acl))))


def _run_designs(l0s: Sequence[float], meas_noise_std: float, progress: bool):
    # Algorithm 2 runs on every core (the batch API releases the GIL) in a helper thread while
    # this thread solves the mixed LMIs one after another (cvxpy is not made to run concurrently).
    from concurrent.futures import ThreadPoolExecutor

    from .mixed import mixed_h2_hinf

    plants = [_figure4_plant(l0, meas_noise_std) for l0 in l0s]
    with ThreadPoolExecutor(max_workers=1) as pool:
        advs = pool.submit(robust_design_batch, plants, FIG4_EPS)
        mixed = [mixed_h2_hinf(plant, FIG4_HINF_BOUND) for plant in _progress(plants, "Figure 4 mixed designs", progress, unit="l0")]
        designs = [point.design for point in advs.result()]
    return [_figure4_designs(l0, meas_noise_std, a, m) for l0, a, m in zip(l0s, designs, mixed)]


def figure4_data(sizes: GridSizes = FULL, progress: bool = True, meas_noise_std: float = 0.1, seeds_from: int = 0) -> Table:
    r"""Figure 4: running-average cost of the nonlinear cart-pole under "nom", "adv" and "mixed".

    For each :math:`\ell_0` of ``sizes.sim_fixation_points``, on the plant
    ``cartpole(l0, meas_noise_std, adversary="all")`` (Euler, step 0.04): "nom" is LQG, "adv"
    Algorithm 2 at :math:`\varepsilon` = :data:`FIG4_EPS`, "mixed" :func:`advrob.mixed.mixed_h2_hinf`
    at bound :data:`FIG4_HINF_BOUND` (raised to the nearest feasible bound if needed). Each is
    simulated on the nonlinear continuous-time model (:func:`advrob.cartpole_sim.simulate`, zero-order
    hold, actuation noise std :data:`FIG4_ACT_NOISE_STD`, no measurement noise, from rest upright)
    for ``sizes.sim_seconds`` with ``sizes.sim_seeds`` seeds (the same noise for all three).

    The costs are comparable: every design uses the plant's weights :math:`Q = I`, :math:`R = 1`,
    the simulation's stage cost is :math:`|x_k|^2 + u_k^2`, and the mixed design's H2 objective is
    the nominal cost :math:`NC` (:mod:`advrob.mixed`).

    Parameters
    ----------
    sizes : GridSizes
        ``sim_fixation_points``, ``sim_seeds`` and ``sim_seconds`` are used.
    progress : bool, default True
    meas_noise_std : float, default 0.1
        The design model's measurement noise (as in Figure 3); the simulation has none.
    seeds_from : int, default 0
        First noise seed.

    Returns
    -------
    Table
        ``panel = "design"`` rows: ``l0, controller, eps_design, gamma, hinf_bound_requested,
        hinf_bound, nominal_cost`` (= squared H2 norm from w to z) ``, hinf_norm`` (from the
        adversary to z) ``, spectral_radius_euler, spectral_radius_zoh, status``.
        ``panel = "running_average"`` rows: ``l0, controller, time, mean, std, min, max, fallen``
        over the seeds, every :data:`FIG4_STRIDE` steps and the last.
        ``panel = "final"`` rows: ``l0, controller, seed, final_running_average, fallen_step``.
    """
    from .cartpole_sim import simulate

    l0s = [_k(l0) for l0 in sizes.sim_fixation_points]
    designs = _run_designs(l0s, meas_noise_std, progress)
    rows: Table = [r for _, design_rows in designs for r in design_rows]
    loops = [(controllers[name], l0) for l0, (controllers, _) in zip(l0s, designs) for name in FIG4_CONTROLLERS]
    steps = int(round(sizes.sim_seconds / 0.04))
    seeds = list(range(seeds_from, seeds_from + sizes.sim_seeds))
    sim = simulate(loops, seeds, steps, act_noise_std=FIG4_ACT_NOISE_STD, progress=progress)
    keep = sorted(set(range(0, steps, FIG4_STRIDE)) | {steps - 1})
    for i, (_, l0) in enumerate(loops):
        name = FIG4_CONTROLLERS[i % len(FIG4_CONTROLLERS)]
        ra = sim.running_average[i]
        for k in keep:
            col = ra[:, k]
            rows.append({"panel": "running_average", "l0": l0, "controller": name, "time": float(sim.time[k]),
                         "mean": float(np.mean(col)), "std": float(np.std(col)), "min": float(np.min(col)),
                         "max": float(np.max(col)), "fallen": int(np.sum(sim.fallen_step[i] >= 0))})
        for j, seed in enumerate(seeds):
            rows.append({"panel": "final", "l0": l0, "controller": name, "seed": seed,
                         "final_running_average": float(ra[j, -1]), "fallen_step": int(sim.fallen_step[i, j])})
    return rows


def _finals(rows: Table, l0: float, name: str) -> np.ndarray:
    """Final running-average costs per seed; a run whose pole fell (NaN) counts as infinite cost."""
    mine = sorted((r for r in rows if r["panel"] == "final" and r["l0"] == l0 and r["controller"] == name), key=lambda r: r["seed"])
    values = np.array([r["final_running_average"] for r in mine], dtype=float)
    return np.where(np.isnan(values), np.inf, values)


def _spread(values: np.ndarray) -> float:
    """Standard deviation over seeds (infinite when a run fell)."""
    return float(np.std(values)) if np.all(np.isfinite(values)) else math.inf


def _why_infeasible(designs: Table) -> str:
    below = all(r["hinf_bound_requested"] < r["hinf_optimum"] for r in designs)
    return "below the H-infinity optimum: no controller meets it" if below else "for the mixed LMIs"


def figure4_claim(rows: Table) -> Claim:
    r"""The paper's Figure 4 claim, three sub-claims, each checked on the final running-average
    costs (mean over seeds; a run whose pole fell counts as infinite cost).

    (i) For every :math:`\ell_0` the robust controller beats LQG: adv's mean below nom's (the
    count of seeds where it is, is given). (ii) For every :math:`\ell_0` it performs like the
    mixed H2/H-infinity controller: adv/mixed within :data:`FIG4_LIKE_MIXED_RTOL` of 1, both
    ways. (iii) The gap nom - adv grows as :math:`\ell_0` decreases; with one fixation point
    this cannot be checked and does not hold. The claim holds only when all three do.
    """
    l0s = sorted({r["l0"] for r in rows if r["panel"] == "final"})
    stats = [_figure4_stats(rows, l0) for l0 in l0s]
    beats = bool(stats) and all(st["beats"] for st in stats)
    like = bool(stats) and all(st["like"] for st in stats)
    gaps = [st["gap"] for st in stats]
    # Not _nonincreasing: a gap is infinite where nom's pole fell, and that is the largest gap.
    grows = len(gaps) > 1 and all(a >= b for a, b in zip(gaps, gaps[1:]))
    grows_text = _yes(grows) if len(gaps) > 1 else f"not checked ({len(gaps)} fixation point), so no"
    text = (
        f"Figure 4 (nonlinear cart-pole, eps = {FIG4_EPS:g}): " + "; ".join(st["text"] for st in stats)
        + f"; {_figure4_mixed_text(rows)}; adv beats nom at every l0: {_yes(beats)}; adv performs like mixed "
        f"(adv/mixed within {FIG4_LIKE_MIXED_RTOL:.0%}) at every l0: {_yes(like)}; "
        f"gap nom - adv grows as l0 decreases: {grows_text}"
    )
    return Claim(beats and like and grows, text)


def _figure4_stats(rows: Table, l0: float) -> Dict[str, Any]:
    """One fixation point's sub-claims (i) and (ii), its gap nom - adv, and their line of text."""
    nom, adv, mix = (_finals(rows, l0, n) for n in FIG4_CONTROLLERS)
    wins = int(np.sum(adv < nom))
    finite = bool(len(adv) and np.all(np.isfinite(adv)))
    beats = finite and bool(adv.mean() < nom.mean())
    ratio = adv.mean() / mix.mean() if finite and np.all(np.isfinite(mix)) else math.nan
    like = bool(1 / (1 + FIG4_LIKE_MIXED_RTOL) <= ratio <= 1 + FIG4_LIKE_MIXED_RTOL)
    text = (
        f"l0 = {l0:g}: adv beats nom: {_yes(beats)} (final running-average cost, mean +- std over {len(adv)} seeds: "
        f"nom {nom.mean():.3g} +- {_spread(nom):.2g}, adv {adv.mean():.3g} +- {_spread(adv):.2g}, "
        f"mixed {mix.mean():.3g} +- {_spread(mix):.2g}; adv < nom in {wins}/{len(adv)} seeds); "
        f"adv like mixed: {_yes(like)} (adv/mixed {ratio:.3f})"
    )
    return {"beats": beats, "like": like, "gap": nom.mean() - adv.mean(), "text": text}


def _figure4_mixed_text(rows: Table) -> str:
    """Whether the paper's H-infinity bound was feasible, and the bounds used where it was not."""
    designs = sorted((r for r in rows if r["panel"] == "design" and r["controller"] == "mixed"), key=lambda r: r["l0"])
    infeasible = [r for r in designs if not r["hinf_bound"] <= r["hinf_bound_requested"]]
    if not infeasible:
        return f"mixed H2/H-inf bound {FIG4_HINF_BOUND:g} feasible"
    used = ", ".join(
        f"{r['hinf_bound']:.4g} at l0 = {r['l0']:g} (H-inf optimum {r['hinf_optimum']:.4g}, achieved H-inf {r['hinf_norm']:.4g})"
        for r in designs
    )
    return (f"mixed H2/H-inf bound {FIG4_HINF_BOUND:g} infeasible ({_why_infeasible(infeasible)}); "
            f"nearest feasible bound of the mixed LMIs used: {used}")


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
            return getattr(Plant, kind)(*(mats[k] for k in names))
    raise InvalidArgumentError(
        f"{path}: keys {sorted(mats)} match no plant form; need {list(MATRIX_NAMES)} or one of "
        + ", ".join(str(list(v)) for v in _SHORTHANDS.values()),
        {"argument": "path"},
    )


def tradeoff_data(
    plant: Plant, eps_evals: Sequence[float] = (FIG2_EPS,), designs: int = 11, progress: bool = True
) -> Table:
    r"""Tradeoff curves of any plant: for each evaluation budget :math:`\varepsilon_{eval}`,
    designs for ``designs`` budgets in :math:`[0, \varepsilon_{eval}]`, evaluated by
    :math:`NC` and :math:`AC_{\varepsilon_{eval}}`.

    Returns
    -------
    Table
        Columns ``eps_eval, eps_design, gamma, nominal_cost, adversarial_cost, status``.
    """
    designer = Designer(lambda _key: plant)
    evals = [_k(e) for e in eps_evals]
    designer.run([job for e in evals for job in _curve_jobs(["plant"], e, designs)], "tradeoff", progress)
    return [row for e in evals for row in _curve_rows(designer, "plant", e, designs)]


def tradeoff_claim(rows: Table) -> Claim:
    """Summary of a user's tradeoff curves: the width of each and whether each trades off."""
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
    "Designer",
    "design_budgets",
    "figure1_data",
    "figure1_claim",
    "figure2_data",
    "figure2_claim",
    "figure3_data",
    "figure3_claim",
    "figure4_data",
    "figure4_claim",
    "FIG1_TRACK_RATIO",
    "FIG1_UPPER_FACTOR",
    "FIG4_LIKE_MIXED_RTOL",
    "tradeoff_widths",
    "curves_monotone",
    "load_plant",
    "tradeoff_data",
    "tradeoff_claim",
    "require",
]
