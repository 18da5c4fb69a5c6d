r"""advrob inside JAX: the verified DARE and Stein solves with exact, :math:`O(n^3)` derivatives.

``advrob.jax.dare`` and ``advrob.jax.dlyap`` are JAX functions: ``jax.grad``, ``jax.jacfwd``,
``jax.jit`` and ``jax.vmap`` work through them. The forward solve runs in the Rust core (as
:func:`advrob.dare`, verified: residual, stability certificate, admissibility for games) through
a host callback (the XLA callback behind ``jax.pure_callback``, handed XLA's numpy buffers
directly). The derivative is the implicit one: differentiating the DARE at its
stabilizing solution gives a Stein equation on the closed loop :math:`A_c = A - BK`,

.. math::

    \mathrm{d}X - A_c^\top \mathrm{d}X A_c = \mathrm{d}Q + K^\top \mathrm{d}R K + N + N^\top,
    \qquad N = A_c^\top X(\mathrm{d}A - \mathrm{d}B K) - K^\top \mathrm{d}S^\top,

which is handed to ``jax.lax.custom_linear_solve`` with the core's verified Stein solver as its
``solve`` and the adjoint equation :math:`Y - A_c Y A_c^\top = \bar{\cdot}` as its
``transpose_solve``. Forward mode solves the first, reverse mode the second: one Stein solve per
derivative, never the :math:`n^2 \times n^2` Kronecker system. The equations are on the theory
page and in :mod:`advrob.sensitivity` (the same derivatives as numpy functions).

Precision: the core computes in float64 and verifies in float64. With JAX's default
``jax_enable_x64 = False`` arrays are float32, and a float32 result could not carry the
verified accuracy, so these functions raise :class:`~advrob.errors.ArgumentTypeError` on float32
input; enable x64 first (``jax.config.update("jax_enable_x64", True)``).

Failures: a failed forward or Stein solve raises inside the callback. Called eagerly, the typed
advrob exception propagates; under ``jax.jit`` JAX re-raises it as its runtime error whose
message starts with the advrob exception's. No NaN is ever returned for a failed solve.

The costs (:func:`nominal_cost`, :func:`soft_cost`, :func:`adversarial_cost`) are built on
these solves: a plant is a mapping of the ``Plant`` field names to arrays (or a ``Plant``, taken
as constant), a controller a mapping of ``A, B, C, D`` (or a ``Controller``); gradients come
back as dicts of the same fields. For state-feedback plants, Lemma 1's design
(:func:`lemma1`) and Algorithm 2's level (:func:`robust_gamma`, by the implicit function
theorem) are differentiable too.

Install with ``pip install 'advrob[jax]'``.
"""

from __future__ import annotations

from ._costs import adversarial_cost, closed_loop, nominal_cost, soft_cost
from ._designs import lemma1, robust_gamma
from ._solves import dare, dare_gain, dlyap

__all__ = [
    "dare", "dare_gain", "dlyap", "closed_loop", "nominal_cost", "soft_cost", "adversarial_cost", "lemma1",
    "robust_gamma",
]
