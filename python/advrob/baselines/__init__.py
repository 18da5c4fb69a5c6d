"""Baselines the paper's designs are compared with.

* :mod:`~advrob.baselines.hinf`: discrete-time H-infinity output-feedback synthesis (SLICOT's
  SB10DD construction in the Rust core); its public names are also ``advrob.hinf_synthesis``,
  ``advrob.hinf_controller``, ``advrob.GeneralizedPlant`` and ``advrob.HinfDesign``;
* :mod:`~advrob.baselines.mixed`: mixed H2/H-infinity synthesis by LMIs (Figure 4's "mixed"
  controller; cvxpy and Clarabel, the ``baselines`` extra).

Submodules are imported on first use, so ``import advrob`` does not load the LMI baseline.
"""

from __future__ import annotations

from .._modules import lazy_submodules

_SUBMODULES = ("hinf", "mixed")

__getattr__ = lazy_submodules(__name__, _SUBMODULES)
__all__ = list(_SUBMODULES)
