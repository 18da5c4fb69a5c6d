r"""Fixed-structure controllers tuned against the paper's adversarial cost (issue 16).

:func:`advrob.tune` minimizes :math:`AC_\varepsilon`, or :math:`NC` under a bound on
:math:`AC_\varepsilon` or on the H-infinity norm, over a static gain, a fixed-order controller, a
discrete PID or a user parametrization (in JAX, or in numpy with its own Jacobian,
:class:`Parametrization`), with the exact gradients of :mod:`advrob.jax` (needs
``pip install 'advrob[jax]'``; JAX is imported only when :func:`tune` runs).

The package is ``advrob.tuning`` rather than ``advrob.tune`` so that the function
``advrob.tune`` does not shadow a subpackage of the same name.
"""

from __future__ import annotations

from . import examples
from .api import tune
from .observer import reduced_observer
from .result import Run, TuneResult
from .starts import balanced_truncation
from .structures import Parametrization, Structure, custom, fixed_order, pid, pid_matrices

__all__ = ["tune", "TuneResult", "Run", "Structure", "Parametrization", "fixed_order", "pid", "pid_matrices", "custom",
           "balanced_truncation", "reduced_observer", "examples"]
