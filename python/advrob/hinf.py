"""Deprecated: H-infinity synthesis is :mod:`advrob.baselines.hinf` (its names are also in ``advrob``).

Kept for one release of the new layout; importing it warns."""

from ._modules import deprecated_alias

__all__ = deprecated_alias(globals(), "advrob.baselines.hinf")
