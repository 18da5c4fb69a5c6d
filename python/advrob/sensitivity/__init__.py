r"""Derivatives of the verified DARE and Stein solves, as plain functions of numpy arrays.

Forward mode (``*_jvp``) returns the directional derivative of the solution along a tangent of
the data; reverse mode (``*_vjp``) returns the cotangents of the data for a cotangent of the
solution, in the Frobenius pairing :math:`\langle U, V\rangle = \operatorname{tr}(U^\top V)`:

.. math::

    \langle \bar X, \mathrm{d}X\rangle + \langle \bar K, \mathrm{d}K\rangle
    = \langle \bar A, \mathrm{d}A\rangle + \langle \bar B, \mathrm{d}B\rangle
    + \langle \bar Q, \mathrm{d}Q\rangle + \langle \bar R, \mathrm{d}R\rangle
    + \langle \bar S, \mathrm{d}S\rangle .

Differentiating the DARE at its stabilizing solution gives a Stein equation on the closed loop
:math:`A_c = A - BK` (the terms in :math:`\mathrm{d}(B^\top X B + R)` cancel because :math:`K`
is the minimizer):

.. math::

    \mathrm{d}X = A_c^\top\, \mathrm{d}X\, A_c + \mathrm{d}Q + K^\top \mathrm{d}R\, K + N + N^\top,
    \qquad N = A_c^\top X (\mathrm{d}A - \mathrm{d}B\, K) - K^\top \mathrm{d}S^\top,

and reverse mode solves the adjoint equation :math:`Y = A_c Y A_c^\top + \operatorname{sym}\bar X
+ \dots` on the same loop. Each derivative therefore costs one forward solve plus one Stein solve,
:math:`O(n^3)`, and is verified like the forward solve (residual, stability certificate). The
solver symmetrizes :math:`Q` and :math:`R`, so their cotangents are symmetric. The formulas hold
for indefinite :math:`R` (games, with ``maximizer_inputs``) at every level where the forward
solve succeeds; where it fails, its typed error is raised and no derivative is returned. The
full equations are in the Rust documentation of ``riccati::sensitivity`` and on the theory page.

Costs and designs have the same two modes, in every plant matrix (a mapping by field name,
``"A", "B0", ..., "D21"``), every controller matrix (``"A", "B", "C", "D"``) and the level or
the budget: :func:`nominal_cost_jvp` / :func:`nominal_cost_vjp`, :func:`soft_cost_jvp` /
:func:`soft_cost_vjp` (cost and power), :func:`adversarial_cost_jvp` /
:func:`adversarial_cost_vjp` (envelope theorem at the minimizing level :math:`\gamma^\star`;
at the H-infinity boundary or at :math:`\varepsilon = 0` the map is not differentiable and
:class:`advrob.errors.NotDifferentiableError` says so), :func:`lemma1_jvp` / :func:`lemma1_vjp`,
and :func:`robust_design_jvp` / :func:`robust_design_vjp` (Algorithm 2's level and gain, implicit
function theorem on :math:`p(\gamma^\star, \theta) = \varepsilon`). Each is one forward
evaluation plus one or two verified Stein solves, :math:`O(n^3)`; the equations are in each
function's docstring and in the Rust documentation of ``riccati::sensitivity``. Plain numpy in
and out, so any framework can wrap them; :mod:`advrob.jax` is the JAX interface.
"""

from ._costs import (
    AC_REL_TOL,
    CostGradient,
    SoftCostJvp,
    SoftCostVjp,
    adversarial_cost_jvp,
    adversarial_cost_vjp,
    nominal_cost_jvp,
    nominal_cost_vjp,
    soft_cost_jvp,
    soft_cost_vjp,
)
from ._designs import (
    Lemma1Jvp,
    Lemma1Vjp,
    RobustDesignJvp,
    RobustDesignVjp,
    lemma1_jvp,
    lemma1_vjp,
    robust_design_jvp,
    robust_design_vjp,
)
from ._duals import CONTROLLER_FIELDS, PLANT_FIELDS
from ._solves import DareJvp, DareVjp, dare_jvp, dare_vjp, dlyap_jvp, dlyap_vjp

__all__ = [
    "AC_REL_TOL", "CONTROLLER_FIELDS", "PLANT_FIELDS",
    "CostGradient", "SoftCostJvp", "SoftCostVjp", "Lemma1Jvp", "Lemma1Vjp", "RobustDesignJvp", "RobustDesignVjp",
    "DareJvp", "DareVjp", "dare_jvp", "dare_vjp", "dlyap_jvp", "dlyap_vjp",
    "nominal_cost_jvp", "nominal_cost_vjp", "soft_cost_jvp", "soft_cost_vjp",
    "adversarial_cost_jvp", "adversarial_cost_vjp", "lemma1_jvp", "lemma1_vjp",
    "robust_design_jvp", "robust_design_vjp",
]
