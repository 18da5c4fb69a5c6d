"""Deprecated: the figures' shared engine is :mod:`advrob.paper.experiments`;
each figure's data and claim are in :mod:`advrob.paper.figure1` ... :mod:`advrob.paper.figure4`.

Kept for one release of the new layout; importing it warns."""

from ._modules import deprecated_alias

__all__ = deprecated_alias(
    globals(),
    "advrob.paper.experiments",
    "advrob.paper.figure1",
    "advrob.paper.figure2",
    "advrob.paper.figure3",
    "advrob.paper.figure4",
)

#: Release 0.1's name of :class:`~advrob.paper.experiments.DesignCache`.
Designer = globals()["DesignCache"]  # copied in by deprecated_alias
__all__.append("Designer")
