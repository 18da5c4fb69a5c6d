r"""Figure 4: the nonlinear cart-pole simulated under three discrete-time controllers (Section 6).

LQG ("nom"), the robust design for :math:`\varepsilon = 0.015` ("adv") and a mixed
H2/H-infinity design ("mixed", :mod:`advrob.baselines.mixed`), adversary entering all states
and the measurement, each simulated on the nonlinear continuous-time model
(:mod:`advrob.paper.cartpole_sim`): the data (:func:`figure4_data`), the paper's claim
(:func:`figure4_claim`) and the picture (:func:`plot_figure4`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Sequence, Tuple, Union

import numpy as np

from ..batch import DesignPoint, robust_design_batch
from ..controller import Controller
from ..errors import AdvrobError
from ..evaluation import hinf_norm, nominal_cost
from ..plant import Plant
from ..synthesis import RobustDesign, lqg
from .designs import Table, _k
from .examples import cartpole, cartpole_matrices
from .extras import _progress, require
from .grids import FULL, Claim, GridSizes, _yes
from .plotting import FONT, _column, _figure, _save, panel_titles, styled

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..baselines.mixed import MixedDesign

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

FIG4_CONTROLLERS = ("nom", "adv", "mixed")


def _figure4_plant(l0: float, meas_noise_std: float) -> Plant:
    return cartpole(l0, meas_noise_std=meas_noise_std, adversary="all")


def _figure4_designs(
    l0: float, meas_noise_std: float, adv: RobustDesign, mixed: MixedDesign
) -> Tuple[Dict[str, Any], Table]:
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
    expm = require("scipy.linalg").expm
    A, B = cartpole_matrices(dt=1.0)  # I + Ac, Bc
    n = A.shape[0]
    E = expm(dt * np.block([[A - np.eye(n), B], [np.zeros((1, n + 1))]]))
    return E[:n, :n], E[:n, n:]


def _loop_radius(A: np.ndarray, B: np.ndarray, C: np.ndarray, K: Controller) -> float:
    Acl = np.block([[A + B @ K.D @ C, B @ K.C], [K.B @ C, K.A]])
    return float(max(abs(np.linalg.eigvals(Acl))))


def _design(point: Union[DesignPoint, AdvrobError]) -> RobustDesign:
    """A batch job's design (robust_design_batch raises the first failure with errors="raise")."""
    if isinstance(point, AdvrobError):
        raise point
    return point.design


def _run_designs(l0s: Sequence[float], meas_noise_std: float, progress: bool) -> List[Tuple[Dict[str, Any], Table]]:
    # Algorithm 2 runs on every core (the batch API releases the GIL) in a helper thread while
    # this thread solves the mixed LMIs one after another (cvxpy is not made to run concurrently).
    from concurrent.futures import ThreadPoolExecutor

    from ..baselines.mixed import mixed_h2_hinf

    plants = [_figure4_plant(l0, meas_noise_std) for l0 in l0s]
    with ThreadPoolExecutor(max_workers=1) as pool:
        advs = pool.submit(robust_design_batch, plants, FIG4_EPS)
        mixed = [mixed_h2_hinf(plant, FIG4_HINF_BOUND) for plant in _progress(plants, "Figure 4 mixed designs", progress, unit="l0")]
        designs = [_design(point) for point in advs.result()]
    return [_figure4_designs(l0, meas_noise_std, a, m) for l0, a, m in zip(l0s, designs, mixed)]


def figure4_data(sizes: GridSizes = FULL, progress: bool = True, meas_noise_std: float = 0.1, seeds_from: int = 0) -> Table:
    r"""Figure 4: running-average cost of the nonlinear cart-pole under "nom", "adv" and "mixed".

    For each :math:`\ell_0` of ``sizes.sim_fixation_points``, on the plant
    ``cartpole(l0, meas_noise_std, adversary="all")`` (Euler, step 0.04): "nom" is LQG, "adv"
    Algorithm 2 at :math:`\varepsilon` = :data:`FIG4_EPS`, "mixed" :func:`advrob.baselines.mixed.mixed_h2_hinf`
    at bound :data:`FIG4_HINF_BOUND` (raised to the nearest feasible bound if needed). Each is
    simulated on the nonlinear continuous-time model (:func:`advrob.paper.cartpole_sim.simulate`, zero-order
    hold, actuation noise std :data:`FIG4_ACT_NOISE_STD`, no measurement noise, from rest upright)
    for ``sizes.sim_seconds`` with ``sizes.sim_seeds`` seeds (the same noise for all three).

    The costs are comparable: every design uses the plant's weights :math:`Q = I`, :math:`R = 1`,
    the simulation's stage cost is :math:`|x_k|^2 + u_k^2`, and the mixed design's H2 objective is
    the nominal cost :math:`NC` (:mod:`advrob.baselines.mixed`).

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

    Raises
    ------
    ImportError
        scipy, cvxpy or Clarabel is not installed (the ``figures`` and ``baselines`` extras).
    NoSolutionError
        The robust or the mixed design does not exist for a fixation point.
    InvalidArgumentError
        A simulation argument is out of range (:func:`advrob.paper.cartpole_sim.simulate`).

    Examples
    --------
    >>> from dataclasses import replace
    >>> from advrob.paper.experiments import QUICK
    >>> from advrob.paper.figure4 import figure4_data
    >>> rows = figure4_data(replace(QUICK, sim_seeds=1, sim_seconds=0.4), progress=False)  # doctest: +SKIP
    >>> sorted({r["panel"] for r in rows})  # doctest: +SKIP
    ['design', 'final', 'running_average']

    Skipped in the doctest run: the mixed H2/H-infinity design (cvxpy, a bisection on its
    bound) and the robust design of the cart-pole take about 10 s.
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

    Parameters
    ----------
    rows : Table
        As :func:`figure4_data` returns it.

    Returns
    -------
    Claim

    Raises
    ------
    KeyError
        ``rows`` lacks a column the data function writes.

    Examples
    --------
    On hand-made final costs for one fixation point, two seeds each (:func:`figure4_data`
    computes the real ones):

    >>> from advrob.paper.figure4 import figure4_claim
    >>> mixed = {"panel": "design", "l0": 0.9, "controller": "mixed", "hinf_bound": 20.0, "hinf_bound_requested": 20.0}
    >>> finals = [{"panel": "final", "l0": 0.9, "controller": name, "seed": seed, "final_running_average": cost}
    ...           for name, costs in {"nom": (2.0, 2.2), "adv": (1.0, 1.1), "mixed": (1.02, 1.08)}.items()
    ...           for seed, cost in enumerate(costs)]
    >>> claim = figure4_claim([mixed] + finals)
    >>> claim.holds          # (i) and (ii) hold; (iii) needs two fixation points
    False
    >>> claim.text.split("; ")[-3:]
    ['adv beats nom at every l0: yes', 'adv performs like mixed (adv/mixed within 10%) at every l0: yes', 'gap nom - adv grows as l0 decreases: not checked (1 fixation point), so no']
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


_FIG4_STYLE = {
    "nom": ("tab:red", "-", "nom (LQG)"),
    "adv": ("tab:blue", "-", "adv ($\\varepsilon$ = 0.015)"),
    "mixed": ("tab:green", "--", "mixed H2/H$_\\infty$"),
}


@styled
def plot_figure4(rows: Table, path: Path) -> Path:
    r"""Figure 4: running-average cost against time on the nonlinear cart-pole, one panel per
    :math:`\ell_0`; lines are the mean over seeds, bands the min-max range. The legend, below
    each panel, gives each design's nominal cost (squared H2 norm) and H-infinity norm on the
    linear design model.

    The cost axis is logarithmic and starts at :data:`FIG4_FLOOR` times the smallest final
    mean: the first steps' averages (zero at the upright start) would squash the picture, so
    values below it are not drawn (the panel says so).

    Parameters
    ----------
    rows : Table
        As :func:`figure4_data` returns it.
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
    >>> from dataclasses import replace
    >>> from pathlib import Path
    >>> from advrob.paper.experiments import QUICK
    >>> from advrob.paper.figure4 import figure4_data, plot_figure4
    >>> rows = figure4_data(replace(QUICK, sim_seeds=1, sim_seconds=0.4), progress=False)  # doctest: +SKIP
    >>> with tempfile.TemporaryDirectory() as tmp:  # doctest: +SKIP
    ...     print(plot_figure4(rows, Path(tmp) / "figure4.png").name)
    figure4.png

    Skipped in the doctest run: its data take about 10 s (:func:`figure4_data`).
    """
    series = [r for r in rows if r["panel"] == "running_average"]
    designs = {(r["l0"], r["controller"]): r for r in rows if r["panel"] == "design"}
    l0s = sorted({r["l0"] for r in series})
    fig, axes = _figure(1, len(l0s), figsize=(max(8.0, 5.6 * len(l0s)), 6.4))
    for ax, l0 in zip(axes[0], l0s):
        mine = [r for r in series if r["l0"] == l0]
        last = max(r["time"] for r in mine)
        floor = FIG4_FLOOR * min(r["mean"] for r in mine if r["time"] == last)
        for name, (color, style, label) in _FIG4_STYLE.items():
            g = sorted((r for r in mine if r["controller"] == name), key=lambda r: r["time"])
            if g:
                _plot_run(ax, g, floor, color, style, f"{label}: {_design_text(designs.get((l0, name), {}), name)}")
        ax.set(yscale="log", xlabel="time (s)", ylabel="running-average cost", ylim=(floor, None), xlim=(0, math.ceil(last)))
        ax.grid(True, which="both", alpha=0.3)
        ax.text(0.99, 0.02, f"not drawn: values below 1/{1 / FIG4_FLOOR:.0f} of the lowest final mean", transform=ax.transAxes,
                ha="right", va="bottom", fontsize=FONT["note"], color="0.35")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)  # below the axes, off the data
    panel_titles(axes.flat, [f"Fixation point $\\ell_0$ = {l0:g}" for l0 in l0s])
    n_seeds = len({r["seed"] for r in rows if r["panel"] == "final"})
    fig.suptitle(f"Figure 4: the nonlinear cart-pole under three discrete-time controllers (ZOH, 0.04 s)\n"
                 f"actuation noise std {FIG4_ACT_NOISE_STD:g}; mean and min-max range over {n_seeds} seeds")
    return _save(fig, path)


#: The cost axis of :func:`plot_figure4` starts at this fraction of the smallest final mean.
FIG4_FLOOR = 1 / 30


def _plot_run(ax: Axes, g: Table, floor: float, color: str, style: str, label: str) -> None:
    # Values below the axis are masked (mean) or clipped to it (band), not left to matplotlib's
    # clipping, so what is drawn is what the axis shows.
    t, mean = _column(g, "time"), _column(g, "mean")
    low, high = np.maximum(_column(g, "min"), floor), _column(g, "max")
    band = high > floor
    ax.fill_between(t, low, np.maximum(high, floor), where=band, color=color, alpha=0.18, lw=0)
    ax.plot(t, np.where(mean >= floor, mean, np.nan), style, color=color, lw=1.8, label=label)


def _design_text(design: Dict[str, Any], name: str) -> str:
    text = f"NC {design.get('nominal_cost', math.nan):.4g}, H$_\\infty$ {design.get('hinf_norm', math.nan):.4g}"
    if name == "mixed":
        text += f", bound {design.get('hinf_bound', math.nan):.4g}"
    return text


__all__ = [
    "FIG4_EPS",
    "FIG4_HINF_BOUND",
    "FIG4_ACT_NOISE_STD",
    "FIG4_STRIDE",
    "FIG4_LIKE_MIXED_RTOL",
    "FIG4_CONTROLLERS",
    "FIG4_FLOOR",
    "figure4_data",
    "figure4_claim",
    "plot_figure4",
]
