"""Discrete Lyapunov (Stein) equations (verified)."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from ._arrays import as_matrix, choice

_FORMS = ("covariance", "observability")


def dlyap(A: Any, W: Any, *, form: str = "covariance") -> np.ndarray:
    r"""Solve the discrete Lyapunov (Stein) equation for Schur-stable :math:`A`.

    ``form="covariance"`` (default, as ``scipy.linalg.solve_discrete_lyapunov``):

    .. math:: X = A X A^\top + W,

    the stationary covariance of :math:`x_{t+1} = A x_t + w_t`, :math:`E[w w^\top] = W`.

    ``form="observability"``: :math:`X = A^\top X A + W`, i.e.
    :math:`A^\top X A - X + W = 0` (the paper's ``dlyap(A, W)``).

    The answer is verified (relative residual at most 1e-9) before it is returned.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Must have spectral radius < 1.
    W : array_like, shape (n, n)
    form : {"covariance", "observability"}, default "covariance"

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    NotStableError
        :math:`\rho(A) \ge 1`: no stationary solution exists (``details['spectral_radius']``).
    ShapeError, NonFiniteError
        Bad input, naming the argument.
    ArgumentTypeError
        A masked or non-real matrix, or ``form`` not a string.
    InvalidArgumentError
        ``form`` is not one of the two.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> X = advrob.dlyap(np.array([[0.5]]), np.array([[1.0]]))
    >>> round(float(X[0, 0]), 12)  # 1 / (1 - 0.5**2)
    1.333333333333
    """
    form = choice("form", form, _FORMS)
    x, _residual, _iterations = _core.dlyap(as_matrix("A", A), as_matrix("W", W), form)
    return x
