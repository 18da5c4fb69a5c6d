"""The generalized discrete algebraic Riccati equation (verified)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from . import _core
from ._arrays import as_matrix
from .errors import InvalidArgumentError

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
        the left-hand side of the equation.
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
        Number of leading columns of ``B`` that belong to the maximizing player of a game;
        enables the admissibility check.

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
    if method not in _METHODS:
        raise InvalidArgumentError(
            f"argument `method` must be one of {_METHODS}, got {method!r}", {"argument": "method"}
        )
    if maximizer_inputs is not None and (
        not isinstance(maximizer_inputs, (int, np.integer)) or maximizer_inputs < 0
    ):
        raise InvalidArgumentError(
            f"argument `maximizer_inputs` must be a non-negative int, got {maximizer_inputs!r}",
            {"argument": "maximizer_inputs"},
        )
    out = _core.dare(
        as_matrix("A", A),
        as_matrix("B", B),
        as_matrix("Q", Q),
        as_matrix("R", R),
        None if S is None else as_matrix("S", S),
        float(residual_tol),
        method,
        None if maximizer_inputs is None else int(maximizer_inputs),
    )
    return DareSolution(**out)
