"""Deprecated: the tradeoff bounds are :mod:`advrob.paper.bounds`.

Kept for one release of the new layout; importing it warns."""

from ._modules import deprecated_alias

__all__ = deprecated_alias(globals(), "advrob.paper.bounds")
