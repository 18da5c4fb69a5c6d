"""Deprecated: the mixed H2/H-infinity baseline is :mod:`advrob.baselines.mixed`.

Kept for one release of the new layout; importing it warns."""

from ._modules import deprecated_alias

__all__ = deprecated_alias(globals(), "advrob.baselines.mixed")
