"""The generalized discrete algebraic Riccati equation (verified)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from . import _core
from ._arrays import as_matrix, choice, integer, real_scalar
from ._boundary import from_core

_METHODS = ("auto", "doubling", "ordered-qz")


@dataclass(frozen=True)
class DareSolution:
    r"""A verified stabilizing solution of the DARE, with its diagnostics.

    Attributes
    ----------
    x : ndarray, shape (n, n)
        The stabilizing solution :math:`X = X^\top`.
    gain : ndarray, shape (m, n)
        :math:`K = (B^\top X B + R)^{-1}(B^\top X A + S^\top)`; the closed loop is
        :math:`A - BK` (so the control law is :math:`u = -Kx`).
    spectral_radius : float
        :math:`\rho(A - BK) < 1`.
    residual : float
        Relative residual :math:`\|\mathcal{R}(X)\|_F / (\|X\|_F + \|Q\|_F + \|A^\top X A\|_F
        + \|(A^\top X B + S)K\|_F)`, where :math:`\mathcal{R}(X)` is the right-hand side minus
        the left-hand side of the equation. Computed in double-double where a first-order
        bound on the float64 figure's rounding error could reach 1/16 of ``residual_tol`` or of
        the residual, so that it can decide against the tolerance (the theory page, "What is
        verified"); elsewhere the float64 figure, whose error is below that bound (far under the
        tolerance, not always under the residual: an ill-conditioned case reports 7.3e-14 for
        a 50-digit residual of 7.6e-15).
    method : str
        ``"doubling"`` or ``"ordered-qz"``: the algorithm whose answer was accepted.
    iterations : int
        Doubling steps (0 for the QZ path).
    refinement_steps : int
        Newton steps applied to polish the answer.
    """

    x: np.ndarray
    gain: np.ndarray
    spectral_radius: float
    residual: float
    method: str
    iterations: int
    refinement_steps: int


def dare(
    A: Any,
    B: Any,
    Q: Any,
    R: Any,
    S: Optional[Any] = None,
    *,
    residual_tol: float = 1e-8,
    method: str = "auto",
    maximizer_inputs: Optional[int] = None,
) -> DareSolution:
    r"""Solve the generalized discrete algebraic Riccati equation for its stabilizing solution.

    .. math::

        X = Q + A^\top X A - (A^\top X B + S)(B^\top X B + R)^{-1}(B^\top X A + S^\top),

    with :math:`\rho(A - BK) < 1`, :math:`K = (B^\top X B + R)^{-1}(B^\top X A + S^\top)`.
    :math:`R` may be indefinite, as in H-infinity games where
    :math:`R = \mathrm{blkdiag}(-\gamma^2 I, R_u)`.

    The answer is verified before it is returned: relative residual at most ``residual_tol``,
    closed loop stable and, when ``maximizer_inputs`` is given, the saddle-point conditions
    :math:`X \succeq 0` and :math:`(R + B^\top X B)_{11} \prec 0` on the maximizing player's
    block. Structure-preserving doubling is tried first; the ordered generalized Schur form of
    the extended pencil is the fallback; a Newton step polishes either.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    Q : array_like, shape (n, n)
        Symmetric (to relative tolerance 1e-8; then symmetrized).
    R : array_like, shape (m, m)
        Symmetric, possibly indefinite. A scalar is taken as a 1 x 1 matrix.
    S : array_like, shape (n, m), optional
        Cross term; zero when omitted.
    residual_tol : float, default 1e-8
        Largest accepted relative residual (see :class:`DareSolution`).
    method : {"auto", "doubling", "ordered-qz"}, default "auto"
    maximizer_inputs : int, optional
        Number of leading columns of ``B`` that belong to the maximizing player of a game,
        ``0 <= maximizer_inputs <= m``; enables the admissibility check.

    Returns
    -------
    DareSolution

    Raises
    ------
    ShapeError
        An argument has the wrong shape (the message names it).
    NonFiniteError
        An argument has NaN or infinity.
    NotSymmetricError
        ``Q`` or ``R`` is not symmetric.
    ArgumentTypeError
        ``residual_tol`` is not a real number, ``maximizer_inputs`` not an int (a bool or a
        float is refused, not truncated), ``method`` not a string, or a matrix is masked or
        not real numeric.
    InvalidArgumentError
        ``residual_tol`` is not positive and finite, ``maximizer_inputs`` is outside
        ``[0, m]``, or ``method`` is not one of the three.
    NoSolutionError
        No candidate passed verification (no stabilizing solution, or too ill-conditioned);
        ``.details`` holds the best residual and spectral radius seen.
    NotAdmissibleError
        The stabilizing solution violates the game's saddle-point conditions.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> sol = advrob.dare(np.array([[1.0]]), np.array([[1.0]]), np.eye(1), 1.0)
    >>> round(float(sol.x[0, 0]), 12)  # the golden ratio
    1.61803398875
    """
    b = as_matrix("B", B)
    out = _core.dare(
        as_matrix("A", A),
        b,
        as_matrix("Q", Q),
        as_matrix("R", R),
        None if S is None else as_matrix("S", S),
        real_scalar("residual_tol", residual_tol),
        choice("method", method, _METHODS),
        _maximizer_count(maximizer_inputs, b.shape[1]),
    )
    return from_core(DareSolution, out)


def _maximizer_count(value: Optional[int], m: int) -> Optional[int]:
    """``maximizer_inputs`` checked against the ``m`` columns of ``B`` (``None`` passes)."""
    return None if value is None else integer("maximizer_inputs", value, 0, m)
