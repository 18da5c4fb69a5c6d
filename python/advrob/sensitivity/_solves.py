"""Derivatives of the DARE and the Stein equation (see :mod:`advrob.sensitivity`)."""


from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Tuple

import numpy as np

from .. import _core
from .._arrays import as_matrix, choice, real_scalar
from ..riccati import _METHODS, _maximizer_count


@dataclass(frozen=True)
class DareJvp:
    r"""The DARE's solution and its derivative along a tangent of the data.

    Attributes
    ----------
    x, gain : ndarray
        :math:`X` and :math:`K` (as :class:`advrob.DareSolution`; the control law is
        :math:`u = -Kx`).
    dx : ndarray, shape (n, n)
        :math:`\mathrm{d}X`, symmetric.
    dgain : ndarray, shape (m, n)
        :math:`\mathrm{d}K`.
    """

    x: np.ndarray
    gain: np.ndarray
    dx: np.ndarray
    dgain: np.ndarray


@dataclass(frozen=True)
class DareVjp:
    r"""The DARE's solution and the cotangents of its data.

    Attributes
    ----------
    x, gain : ndarray
        :math:`X` and :math:`K`.
    A, B, Q, R, S : ndarray
        :math:`\bar A, \bar B, \bar Q, \bar R, \bar S`, shaped like the data (``S`` even when
        it was omitted, as the cotangent of a zero cross term). ``Q`` and ``R`` are symmetric.
    """

    x: np.ndarray
    gain: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    S: np.ndarray


def _dare_data(A: Any, B: Any, Q: Any, R: Any, S: Optional[Any]) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Optional[np.ndarray]]:
    a, b, q, r = as_matrix("A", A), as_matrix("B", B), as_matrix("Q", Q), as_matrix("R", R)
    return a, b, q, r, None if S is None else as_matrix("S", S)


def _tangent(name: str, value: Optional[Any], like: np.ndarray) -> np.ndarray:
    """A tangent argument, zero of ``like``'s shape when omitted."""
    return np.zeros_like(like) if value is None else as_matrix(name, value)


def dare_jvp(
    A: Any,
    B: Any,
    Q: Any,
    R: Any,
    S: Optional[Any] = None,
    *,
    dA: Optional[Any] = None,
    dB: Optional[Any] = None,
    dQ: Optional[Any] = None,
    dR: Optional[Any] = None,
    dS: Optional[Any] = None,
    residual_tol: float = 1e-8,
    method: str = "auto",
    maximizer_inputs: Optional[int] = None,
) -> DareJvp:
    r"""Forward mode: the DARE's solution and its derivative along ``(dA, dB, dQ, dR, dS)``.

    .. math::

        \mathrm{d}X = A_c^\top \mathrm{d}X A_c + \mathrm{d}Q + K^\top \mathrm{d}R K + N + N^\top,
        \quad N = A_c^\top X (\mathrm{d}A - \mathrm{d}B K) - K^\top \mathrm{d}S^\top,

        \mathrm{d}K = G^{-1}\big[B^\top X(\mathrm{d}A - \mathrm{d}B K) + \mathrm{d}B^\top X A_c
        + B^\top \mathrm{d}X A_c + \mathrm{d}S^\top - \mathrm{d}R K\big],
        \quad G = B^\top X B + R .

    Parameters
    ----------
    A, B, Q, R, S, residual_tol, method, maximizer_inputs
        As :func:`advrob.dare`.
    dA, dB, dQ, dR, dS : array_like, optional
        The tangent, shaped like the data; an omitted one is zero. ``dQ`` and ``dR`` enter
        through their symmetric parts.

    Returns
    -------
    DareJvp

    Raises
    ------
    ShapeError, NonFiniteError, ArgumentTypeError
        A data or tangent argument is malformed (the message names it, e.g. ``dB``).
    NoSolutionError, NotAdmissibleError
        The forward solve failed (see :func:`advrob.dare`); no derivative exists to return.
    NotStableError, NotConvergedError
        The Stein solve for the derivative could not be certified.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> one = np.eye(1)
    >>> j = advrob.sensitivity.dare_jvp(one, one, one, one, dQ=one)
    >>> round(float(j.dx[0, 0]), 10)  # d/dq of (q + sqrt(q^2 + 4q)) / 2 at q = 1
    1.1708203932
    """
    a, b, q, r, s = _dare_data(A, B, Q, R, S)
    ds = None if dS is None and s is None else _tangent("dS", dS, np.zeros_like(b))
    x, gain, dx, dgain = _core.dare_jvp(
        a, b, q, r, s,
        _tangent("dA", dA, a), _tangent("dB", dB, b), _tangent("dQ", dQ, q), _tangent("dR", dR, r), ds,
        real_scalar("residual_tol", residual_tol), choice("method", method, _METHODS),
        _maximizer_count(maximizer_inputs, b.shape[1]),
    )
    return DareJvp(x, gain, dx, dgain)


def dare_vjp(
    A: Any,
    B: Any,
    Q: Any,
    R: Any,
    S: Optional[Any] = None,
    *,
    x_bar: Any,
    gain_bar: Optional[Any] = None,
    residual_tol: float = 1e-8,
    method: str = "auto",
    maximizer_inputs: Optional[int] = None,
) -> DareVjp:
    r"""Reverse mode: the cotangents of the DARE's data for cotangents of :math:`X` and :math:`K`.

    With :math:`H = G^{-1}\bar K` and :math:`Y` solving
    :math:`Y = A_c Y A_c^\top + \operatorname{sym}(\bar X) + \operatorname{sym}(B H A_c^\top)`:

    .. math::

        \bar A = 2 X A_c Y + X B H, \quad
        \bar B = -2 X A_c Y K^\top - X B H K^\top + X A_c H^\top, \quad
        \bar Q = Y, \quad
        \bar R = K Y K^\top - \operatorname{sym}(H K^\top), \quad
        \bar S = -2 Y K^\top + H^\top .

    Parameters
    ----------
    A, B, Q, R, S, residual_tol, method, maximizer_inputs
        As :func:`advrob.dare`.
    x_bar : array_like, shape (n, n)
        Cotangent of :math:`X` (its symmetric part is used, :math:`X` being symmetric).
    gain_bar : array_like, shape (m, n), optional
        Cotangent of :math:`K`; zero when omitted.

    Returns
    -------
    DareVjp

    Raises
    ------
    ShapeError, NonFiniteError, ArgumentTypeError
        A data or cotangent argument is malformed (the message names it).
    NoSolutionError, NotAdmissibleError
        The forward solve failed.
    NotStableError, NotConvergedError
        The adjoint Stein solve could not be certified.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> one = np.eye(1)
    >>> g = advrob.sensitivity.dare_vjp(one, one, one, one, x_bar=one)
    >>> round(float(g.Q[0, 0]), 10)  # the same derivative as dare_jvp's example
    1.1708203932
    """
    a, b, q, r, s = _dare_data(A, B, Q, R, S)
    out = _core.dare_vjp(
        a, b, q, r, s, as_matrix("x_bar", x_bar), None if gain_bar is None else as_matrix("gain_bar", gain_bar),
        real_scalar("residual_tol", residual_tol), choice("method", method, _METHODS),
        _maximizer_count(maximizer_inputs, b.shape[1]),
    )
    return DareVjp(*out)


def dlyap_jvp(A: Any, W: Any, *, dA: Optional[Any] = None, dW: Optional[Any] = None) -> Tuple[np.ndarray, np.ndarray]:
    r"""Forward mode of :math:`X = A X A^\top + W`: ``(X, dX)`` with
    :math:`\mathrm{d}X = A\,\mathrm{d}X A^\top + \mathrm{d}A\, X A^\top + A X \mathrm{d}A^\top + \mathrm{d}W`.

    Parameters
    ----------
    A, W : array_like, shape (n, n)
        As :func:`advrob.dlyap` (covariance form); ``A`` Schur-stable.
    dA, dW : array_like, shape (n, n), optional
        The tangent; zero when omitted.

    Returns
    -------
    X, dX : ndarray, shape (n, n)

    Raises
    ------
    ShapeError, NonFiniteError, ArgumentTypeError
        An argument is malformed (the message names it).
    NotStableError
        ``A`` is not certified Schur-stable.
    NotConvergedError
        A Stein solve did not reach its tolerance.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> x, dx = advrob.sensitivity.dlyap_jvp(np.array([[0.5]]), np.eye(1), dA=np.eye(1))
    >>> round(float(dx[0, 0]), 12)  # d/da of 1 / (1 - a^2) at a = 0.5
    1.777777777778
    """
    a, w = as_matrix("A", A), as_matrix("W", W)
    return _core.dlyap_jvp(a, w, _tangent("dA", dA, a), _tangent("dW", dW, w))


def dlyap_vjp(A: Any, W: Any, *, x_bar: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Reverse mode of :math:`X = A X A^\top + W` for symmetric :math:`W`: ``(X, A_bar, W_bar)``
    with :math:`\bar A = 2 Y A X`, :math:`\bar W = Y`, :math:`Y = A^\top Y A + \operatorname{sym}\bar X`.

    Parameters
    ----------
    A, W : array_like, shape (n, n)
        As :func:`advrob.dlyap` (covariance form); ``W`` symmetric.
    x_bar : array_like, shape (n, n)
        Cotangent of :math:`X`.

    Returns
    -------
    X, A_bar, W_bar : ndarray, shape (n, n)

    Raises
    ------
    ShapeError, NonFiniteError, ArgumentTypeError
        An argument is malformed (the message names it).
    NotStableError
        ``A`` is not certified Schur-stable.
    NotConvergedError
        A Stein solve did not reach its tolerance.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> x, a_bar, w_bar = advrob.sensitivity.dlyap_vjp(np.array([[0.5]]), np.eye(1), x_bar=np.eye(1))
    >>> round(float(a_bar[0, 0]), 12)
    1.777777777778
    """
    a, w = as_matrix("A", A), as_matrix("W", W)
    return _core.dlyap_vjp(a, w, as_matrix("x_bar", x_bar))
