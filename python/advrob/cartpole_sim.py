"""Deprecated: the cart-pole simulation is :mod:`advrob.paper.cartpole_sim`.

Kept for one release of the new layout; importing it warns."""

from ._modules import deprecated_alias

__all__ = deprecated_alias(globals(), "advrob.paper.cartpole_sim")
