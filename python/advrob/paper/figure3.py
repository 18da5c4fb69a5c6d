r"""Figure 3: the cart-pole's tradeoff curves for several fixation points (Section 6).

Designs for :math:`\varepsilon \in [0, 0.125]` of the linearized cart-pole
(:func:`advrob.paper.examples.cartpole`, adversary with the input) observed at the fixation
point :math:`\ell_0`, evaluated by :math:`NC` and :math:`AC_{0.125}`: the data
(:func:`figure3_data`), the paper's claim (:func:`figure3_claim`) and the picture
(:func:`plot_figure3`).
"""

from __future__ import annotations

import math
from pathlib import Path

from .curves import _curve_jobs, _curve_rows, _widening, curves_monotone
from .designs import DesignCache, Table, _k
from .examples import cartpole
from .grids import FULL, Claim, GridSizes, _yes
from .plotting import _figure, _plot_curves, _save, styled

FIG3_EPS = 0.125


def figure3_data(sizes: GridSizes = FULL, progress: bool = True, meas_noise_std: float = 0.1) -> Table:
    r"""Figure 3: the cart-pole's tradeoff curves for the fixation points ``sizes.fixation_points``.

    Designs for ``sizes.designs_per_curve`` budgets in :math:`[0, 0.125]`, evaluated by
    :math:`NC` and :math:`AC_{0.125}` (:func:`advrob.paper.examples.cartpole`, adversary with the
    input).

    Parameters
    ----------
    sizes : GridSizes, default FULL
        ``fixation_points`` and ``designs_per_curve`` are used.
    progress : bool, default True
        A tqdm progress bar, drawn only when stderr is a terminal (:func:`advrob._progress.wanted`).
    meas_noise_std : float, default 0.1
        The measurement noise of :func:`advrob.paper.examples.cartpole`.

    Returns
    -------
    Table
        Columns ``l0, meas_noise_std, eps_design, eps_eval, gamma, nominal_cost,
        adversarial_cost, status``.

    Raises
    ------
    ImportError
        ``progress`` on a terminal without tqdm (the ``figures`` extra).
    InvalidArgumentError
        ``sizes.designs_per_curve < 2``, or ``meas_noise_std <= 0``.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from advrob.paper.experiments import QUICK
    >>> from advrob.paper.figure3 import figure3_data
    >>> rows = figure3_data(replace(QUICK, fixation_points=(0.95,), designs_per_curve=2), progress=False)  # doctest: +SKIP
    >>> [(r["eps_design"], r["status"]) for r in rows]  # doctest: +SKIP
    [(0.0, 'ok'), (0.125, 'ok')]

    Skipped in the doctest run: Algorithm 2 on the output-feedback cart-pole takes about 2 s
    per robust design.
    """
    cache = DesignCache[float](lambda l0: cartpole(l0, meas_noise_std=meas_noise_std))
    keys = [_k(l0) for l0 in sizes.fixation_points]
    cache.run(_curve_jobs(keys, FIG3_EPS, sizes.designs_per_curve), "Figure 3", progress)
    n = sizes.designs_per_curve
    return [row for l0 in keys for row in _curve_rows(cache, l0, FIG3_EPS, n, l0=l0, meas_noise_std=meas_noise_std)]


def figure3_claim(rows: Table) -> Claim:
    r"""The paper's Figure 3 claim: the tradeoff becomes more severe as the fixation point
    :math:`\ell_0` decreases (poorer observability).

    Parameters
    ----------
    rows : Table
        As :func:`figure3_data` returns it.

    Returns
    -------
    Claim

    Raises
    ------
    KeyError
        ``rows`` lacks a column the data function writes.

    Examples
    --------
    On two hand-made curves, widths 10 at :math:`\ell_0 = 0.5` and 2 at :math:`\ell_0 = 0.95`
    (:func:`figure3_data` computes the real ones):

    >>> from advrob.paper.figure3 import figure3_claim
    >>> rows = [{"l0": l0, "eps_design": e, "nominal_cost": nc, "adversarial_cost": ac}   # two curves
    ...         for l0, e, nc, ac in [(0.5, 0.0, 50.0, 90.0), (0.5, 0.125, 60.0, 80.0),
    ...                               (0.95, 0.0, 20.0, 40.0), (0.95, 0.125, 22.0, 38.0)]]
    >>> claim = figure3_claim(rows)
    >>> claim.holds, claim.text.split(";")[0]
    (True, 'Figure 3: tradeoff widens as l0 decreases: yes, width 10 at l0 = 0.5 vs 2 at l0 = 0.95')
    """
    widens, text = _widening(rows, "l0", "Figure 3: tradeoff widens as l0 decreases")
    monotone = curves_monotone(rows, "l0")
    return Claim(widens and monotone, text + f"; curves monotone in the design budget: {_yes(monotone)}")


@styled
def plot_figure3(rows: Table, path: Path) -> Path:
    r"""Figure 3: cart-pole tradeoff curves, one per fixation point :math:`\ell_0`.

    Parameters
    ----------
    rows : Table
        As :func:`figure3_data` returns it.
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
    On two hand-made curves (:func:`figure3_data` computes the real ones):

    >>> import tempfile
    >>> from pathlib import Path
    >>> from advrob.paper.figure3 import plot_figure3
    >>> rows = [{"l0": l0, "eps_design": e, "nominal_cost": nc, "adversarial_cost": ac}   # two curves
    ...         for l0, e, nc, ac in [(0.5, 0.0, 50.0, 90.0), (0.5, 0.125, 60.0, 80.0),
    ...                               (0.95, 0.0, 20.0, 40.0), (0.95, 0.125, 22.0, 38.0)]]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     png = plot_figure3(rows, Path(tmp) / "figure3.png")
    ...     print(png.name, png.stat().st_size > 0)
    figure3.png True
    """
    fig, axes = _figure(figsize=(8, 6))
    _plot_curves(axes[0, 0], rows, "l0", lambda v: f"$\\ell_0$ = {v:g}", "0.125")
    sigma = rows[0].get("meas_noise_std", math.nan)
    fig.suptitle(f"Figure 3: the cart-pole's tradeoff curves, one per fixation point $\\ell_0$\n"
                 f"designs for $\\varepsilon$ in [0, 0.125], measurement noise std {sigma:g}")
    return _save(fig, path)


__all__ = ["FIG3_EPS", "figure3_data", "figure3_claim", "plot_figure3"]
