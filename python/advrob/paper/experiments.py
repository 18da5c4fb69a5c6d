r"""The shared engine of the paper's figures (Section 6) and of a user's tradeoff curves.

Every function of the engine is pure computation: it returns a :data:`Table` (a list of rows,
each a dict of column -> value) and draws nothing. The figures are one module each
(:mod:`advrob.paper.figure1` ... :mod:`advrob.paper.figure4`: data, claim and picture);
:mod:`advrob.paper.figures` registers them and writes their files. The engine is one module
per concept, and this module gives all their public names in one place:

* :mod:`~advrob.paper.grids`: the grid sizes (:class:`GridSizes`, :data:`FULL` for the figures,
  :data:`QUICK` for tests) and the verdicts on a grid (a :class:`Claim`, labelled by
  :func:`on_grid` as a check of its grid unless computed on :data:`FULL`);
* :mod:`~advrob.paper.designs`: :class:`DesignCache`, robust designs (Algorithm 2) and their
  costs computed once per (plant, budget) through the core's study engine
  (:func:`advrob.study_batch`) on every core;
* :mod:`~advrob.paper.curves`: tradeoff curves (:func:`design_budgets`) and the criteria the
  tradeoff figures' claims share (:func:`tradeoff_widths`, :func:`curves_monotone`);
* :mod:`~advrob.paper.tradeoff`: the same curves for a user's plant (:func:`load_plant`,
  :func:`tradeoff_data`, :func:`tradeoff_claim`);
* :mod:`~advrob.paper.extras`: the figures' optional dependencies (:func:`require`).

Patch a function where it is looked up: the design cache calls the study engine as
``advrob.paper.designs._study_jobs``.
"""

from __future__ import annotations

from typing import Any

from .curves import curves_monotone, design_budgets, tradeoff_widths
from .designs import DesignCache, Row, Table
from .extras import require
from .grids import FULL, QUICK, Claim, GridSizes, grid_label, grid_name, grid_sizes, on_grid
from .tradeoff import load_plant, tradeoff_claim, tradeoff_data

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
