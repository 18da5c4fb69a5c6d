r"""The grids the paper's figures are computed on, and the verdicts (claims) checked on a grid.

Grid sizes are parameters (:class:`GridSizes`): :data:`FULL` for the figures, :data:`QUICK`
for tests. A verdict is a statement about the grid it was computed on (Figure 2's output
feedback envelope is monotone on the quick grid's four values of rho and not on the full
grid's eighteen), so :func:`on_grid` labels every verdict not computed on :data:`FULL` as a
check of that grid, not the paper's verdict.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional, Sequence, Tuple

import numpy as np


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

    Examples
    --------
    >>> grid_sizes(quick=True) is QUICK, grid_sizes() is FULL
    (True, True)
    >>> grid_sizes(quick=True).designs_per_curve, grid_sizes().designs_per_curve
    (4, 11)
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

    Examples
    --------
    >>> from dataclasses import replace
    >>> grid_name(FULL), grid_name(QUICK), grid_name(replace(FULL, sim_seeds=3))
    ('full', 'quick', 'custom')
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

    Examples
    --------
    >>> grid_label("full")
    ''
    >>> grid_label("quick")
    "[quick grid: a check of this grid's data, not the paper's verdict, which the full grid can reverse]"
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

    Examples
    --------
    >>> claim = Claim(True, "Figure 2: envelope monotone: yes")
    >>> on_grid(claim, FULL)
    Claim(holds=True, text='Figure 2: envelope monotone: yes', grid='full')
    >>> quick = on_grid(claim, QUICK)
    >>> print(quick.text)  # doctest: +ELLIPSIS
    Figure 2 [quick grid: a check of this grid's data, ...]: envelope monotone: yes
    >>> quick.grid, quick.is_paper_verdict
    ('quick', False)
    """
    grid = grid_name(sizes)
    label = grid_label(grid)
    if not label:
        return replace(claim, grid=grid)
    head, sep, rest = claim.text.partition(":")
    text = f"{head} {label}{sep}{rest}" if sep else f"{label} {claim.text}"
    return replace(claim, text=text, grid=grid)



# Wording a verdict: the trend a claim checks, and its yes/no.


def _nonincreasing(values: Sequence[float], rtol: float = 1e-9) -> bool:
    v = np.asarray(values, dtype=float)
    return bool(len(v) > 1 and np.all(np.isfinite(v)) and np.all(np.diff(v) <= rtol * np.abs(v[:-1])))


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


__all__ = ["GridSizes", "FULL", "QUICK", "grid_sizes", "grid_name", "Claim", "grid_label", "on_grid"]
