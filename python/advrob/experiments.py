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
qualitative statement on the data and words the verdict with the numbers.

Grid sizes are parameters (:class:`GridSizes`): :data:`FULL` for the figures, :data:`QUICK`
for tests. Designs are cached per (plant, budget), so each figure computes exactly the
designs it plots, once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Hashable, Iterable, List, Sequence, Tuple, Union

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


@dataclass(frozen=True)
class Claim:
    """A figure's qualitative claim checked on its data.

    Attributes
    ----------
    holds : bool
    text : str
        One line: the claim, yes/no, and the numbers behind the verdict.
    """

    holds: bool
    text: str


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


def figure1_claim(rows: Table) -> Claim:
    r"""The paper's Figure 1 claims, each checked: (i) the excess cost grows as :math:`c`
    (observability) decreases; (ii) the bounds bracket it where their conditions hold; (iii)
    both bounds grow as :math:`c` decreases too; (iv) the lower bound closely tracks the true
    gap, the upper bound is orders of magnitude above it."""
    ok = sorted((r for r in rows if np.isfinite(r["true_gap"])), key=lambda r: r["c"])
    if len(ok) < 2:
        return Claim(False, "Figure 1: fewer than two feasible values of c")
    gaps = [r["true_gap"] for r in ok]
    grows = _nonincreasing(gaps)
    low = [r for r in ok if r["lower_valid"]]
    up = [r for r in ok if r["upper_valid"]]
    bracket = all(r["lower"] <= r["true_gap"] * (1 + 1e-6) for r in low) and all(r["upper"] >= r["true_gap"] for r in up)
    low_grows, up_grows = (_nonincreasing([r[k] for r in g]) for g, k in ((low, "lower"), (up, "upper")))
    ratios = [r["lower"] / r["true_gap"] for r in low]
    text = (
        f"Figure 1: excess filtering cost grows as c decreases: {_yes(grows)}, {gaps[0]:.3g} at c = {ok[0]['c']:.3g} "
        f"vs {gaps[-1]:.3g} at c = {ok[-1]['c']:.3g}; lower <= true <= upper where the conditions hold: {_yes(bracket)}; "
        f"upper bound grows as c decreases: {_yes(up_grows)} (its condition holds for c >= {_min_c(up)}, "
        f"{len(up)}/{len(ok)} c; median upper/true {_median([r['upper'] / r['true_gap'] for r in up]):.3g}); "
        f"lower bound grows as c decreases and tracks the true gap: {_yes(low_grows)} (non-vacuous for "
        f"c >= {_min_c(low)}, {len(low)}/{len(ok)} c; lower/true {_first(ratios):.2g} at its smallest c, "
        f"{_last(ratios):.2g} at c = {ok[-1]['c']:.3g})"
    )
    return Claim(grows and bracket and up_grows and low_grows, text)


def _median(values: Sequence[float]) -> float:
    return float(np.median(values)) if len(values) else math.nan


def _first(values: Sequence[float]) -> float:
    return values[0] if len(values) else math.nan


def _last(values: Sequence[float]) -> float:
    return values[-1] if len(values) else math.nan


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
    r"""The paper's Figure 4 claim: for every :math:`\ell_0` the robust controller's running-average
    cost ends below LQG's (mean over seeds; the count of seeds where it does is given), and it
    performs like the mixed H2/H-infinity controller; the gap to LQG grows as :math:`\ell_0` decreases."""
    designs = [r for r in rows if r["panel"] == "design" and r["controller"] == "mixed"]
    l0s = sorted({r["l0"] for r in rows if r["panel"] == "final"})
    parts, beats, gaps = [], [], []
    for l0 in l0s:
        nom, adv, mix = (_finals(rows, l0, n) for n in FIG4_CONTROLLERS)
        wins = int(np.sum(adv < nom))
        beat = bool(len(adv) and np.all(np.isfinite(adv)) and adv.mean() < nom.mean())
        beats.append(beat)
        gaps.append(nom.mean() - adv.mean())
        parts.append(
            f"l0 = {l0:g}: adv beats nom: {_yes(beat)} (final running-average cost, mean +- std over {len(adv)} seeds: "
            f"nom {nom.mean():.3g} +- {_spread(nom):.2g}, adv {adv.mean():.3g} +- {_spread(adv):.2g}, "
            f"mixed {mix.mean():.3g} +- {_spread(mix):.2g}; adv < nom in {wins}/{len(adv)} seeds; adv/mixed {adv.mean() / mix.mean():.2f})"
        )
    bounds_text = ", ".join(
        f"{r['hinf_bound']:.4g} at l0 = {r['l0']:g} (H-inf optimum {r['hinf_optimum']:.4g}, achieved H-inf {r['hinf_norm']:.4g})"
        for r in sorted(designs, key=lambda r: r["l0"])
    )
    infeasible = [r for r in designs if not r["hinf_bound"] <= r["hinf_bound_requested"]]
    mixed_text = (
        f"mixed H2/H-inf bound {FIG4_HINF_BOUND:g} "
        + (f"infeasible ({_why_infeasible(infeasible)}); nearest feasible bound of the mixed LMIs used: {bounds_text}"
           if infeasible else "feasible")
    )
    grows = len(gaps) > 1 and _nonincreasing(gaps, 0.0)
    text = f"Figure 4 (nonlinear cart-pole, eps = {FIG4_EPS:g}): " + "; ".join(parts) + f"; {mixed_text}"
    if len(gaps) > 1:
        text += f"; gap nom - adv grows as l0 decreases: {_yes(grows)}"
    return Claim(bool(beats) and all(beats), text)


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
    "Claim",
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
    "tradeoff_widths",
    "curves_monotone",
    "load_plant",
    "tradeoff_data",
    "tradeoff_claim",
    "require",
]
