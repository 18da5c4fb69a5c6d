r"""The paper, reproduced: its example systems, its bounds and its four figures.

Lee, Zhang, Hassani, Matni, *Performance-Robustness Tradeoffs in Adversarially Robust Control
and Estimation*. The library (:mod:`advrob`) implements the paper's designs and costs; this
package holds what is specific to the paper, one module per object:

* :mod:`~advrob.paper.examples`: the integrator, the scalar predictor and the cart-pole
  (Section 6, and Section 4.2 for the scalar system); also reachable as ``advrob.examples``;
* :mod:`~advrob.paper.bounds`: the tradeoff bounds of Sections 3 and 4 (Theorems 3 to 8,
  Lemma 4);
* :mod:`~advrob.paper.figure1` ... :mod:`~advrob.paper.figure4`: each figure's data, the
  paper's claim checked on it, and its picture; :mod:`~advrob.paper.figures` registers them
  (``advrob reproduce``) and :mod:`~advrob.paper.plotting` holds the shared plotting;
* :mod:`~advrob.paper.experiments`: the engine the figures share, all its public names in one
  place, one module per concept under it: :mod:`~advrob.paper.grids` (grid sizes and the
  verdicts on a grid), :mod:`~advrob.paper.designs` (designs cached per plant and budget),
  :mod:`~advrob.paper.curves` (tradeoff curves and their criteria),
  :mod:`~advrob.paper.tradeoff` (a user's tradeoff curves, ``advrob tradeoff``) and
  :mod:`~advrob.paper.extras` (the figures' optional dependencies);
* :mod:`~advrob.paper.cartpole_sim`: the nonlinear cart-pole of Figure 4;
* :mod:`~advrob.paper.tuning_orders`: the extra figure ``tune-orders`` (not a figure of the
  paper: :func:`advrob.tune` by controller order; ``advrob reproduce --extra tune-orders``);
* :mod:`~advrob.paper.demo`: the ``advrob demo`` command.

Submodules are imported on first use (``advrob.paper.figure2`` works after ``import advrob``).
The conventions and the corrections to the printed paper are on the theory page
(``docs/theory.rst``).
"""

from __future__ import annotations

from .._modules import lazy_submodules

_SUBMODULES = (
    "bounds",
    "cartpole_sim",
    "curves",
    "demo",
    "designs",
    "examples",
    "experiments",
    "extras",
    "figure1",
    "figure2",
    "figure3",
    "figure4",
    "figures",
    "grids",
    "plotting",
    "tradeoff",
    "tuning_orders",
)

__getattr__ = lazy_submodules(__name__, _SUBMODULES)
__all__ = list(_SUBMODULES)
