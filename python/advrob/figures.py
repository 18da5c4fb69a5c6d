"""Deprecated: the figure registry and ``reproduce`` are :mod:`advrob.paper.figures`; the
plots are in :mod:`advrob.paper.figure1` ... :mod:`advrob.paper.figure4` and :mod:`advrob.paper.plotting`.

Kept for one release of the new layout; importing it warns."""

from ._modules import deprecated_alias

__all__ = deprecated_alias(
    globals(),
    "advrob.paper.figures",
    "advrob.paper.plotting",
    "advrob.paper.figure1",
    "advrob.paper.figure2",
    "advrob.paper.figure3",
    "advrob.paper.figure4",
)
