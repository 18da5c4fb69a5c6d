r"""The paper's performance-robustness tradeoff bounds (Sections 3 and 4) and their ingredients.

Each theorem bounds the excess nominal cost of the soft-constrained robust design at level
:math:`\gamma` over the nominal design,

.. math:: \Delta(\gamma) = NC(K_\gamma) - NC(K_\star),

(:math:`K_\star` = LQR or Kalman predictor, :math:`K_\gamma` = :func:`advrob.soft_robust_controller`).
Every bound function returns a :class:`Bound` that carries the theorem's conditions on
:math:`\gamma` with their numbers: when one fails, ``holds_condition`` is ``False``, ``value`` is
NaN and ``reason`` names the failed condition (the formula's number is still in ``expression``
for diagnostics, clearly not a bound). Misuse -- a plant outside the theorem's standing
assumptions, such as :math:`B_1 \ne I` for Theorem 3 -- raises
:class:`~advrob.errors.InvalidArgumentError` instead.

Constants the paper leaves as :math:`O(1)` are parameters ``constant`` defaulting to 1.

Where the printed statement does not follow from its own proof (exponents dropped when a bound
is squared, a Lyapunov equation in the wrong form, a norm inequality that fails for
non-commuting matrices), the implementation follows the proof; each function's *Notes* say
exactly what differs. The tests check every bound against the true gap on seeded grids of
systems.

Conventions: :math:`\|\cdot\|` is the spectral norm, :math:`\sigma_{\min}` the smallest singular
value; gramians follow :func:`controllability_gramian`.

The package's modules follow the paper: :mod:`~advrob.paper.bounds.ingredients` (gramians,
:math:`\tau`, :math:`\gamma_\infty`, the excess nominal cost),
:mod:`~advrob.paper.bounds.state_feedback` (Section 3, Theorems 3 and 4),
:mod:`~advrob.paper.bounds.state_prediction` (Section 4, Theorems 5 and 6) and
:mod:`~advrob.paper.bounds.scalar` (Section 4.2, Lemma 4, Theorems 7 and 8); every public name
is re-exported here.
"""

from __future__ import annotations

from .bound import Bound, Condition
from .ingredients import (
    controllability_gramian,
    excess_nominal_cost,
    gamma_inf,
    nominal_design,
    nominal_hinf_norm,
    observability_gramian,
    tau,
)
from .scalar import filter_gain_remainder, scalar_lower_bound, scalar_upper_bound
from .state_feedback import state_feedback_lower_bound, state_feedback_upper_bound
from .state_prediction import state_prediction_lower_bound, state_prediction_upper_bound

__all__ = [
    "Bound",
    "Condition",
    "controllability_gramian",
    "observability_gramian",
    "tau",
    "gamma_inf",
    "nominal_hinf_norm",
    "nominal_design",
    "excess_nominal_cost",
    "state_feedback_upper_bound",
    "state_feedback_lower_bound",
    "state_prediction_upper_bound",
    "state_prediction_lower_bound",
    "filter_gain_remainder",
    "scalar_upper_bound",
    "scalar_lower_bound",
]
