"""Deprecated: the demo is :mod:`advrob.paper.demo`.

Kept for one release of the new layout; importing it warns."""

from ._modules import deprecated_alias

__all__ = deprecated_alias(globals(), "advrob.paper.demo")
