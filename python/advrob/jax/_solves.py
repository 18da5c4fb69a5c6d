"""The DARE and the Stein equation as differentiable JAX functions (see :mod:`advrob.jax`)."""

from __future__ import annotations

from functools import partial
from typing import Any, Optional, Tuple

try:
    import jax
    import jax.numpy as jnp
except ImportError as err:  # pragma: no cover - depends on the environment
    raise ImportError("advrob.jax needs jax, which is not installed: pip install 'advrob[jax]'") from err

from ..errors import ArgumentTypeError
from ..riccati import _maximizer_count
from . import _callbacks
from ._hostcall import host_call


def _sym(m: jax.Array) -> jax.Array:
    return (m + jnp.swapaxes(m, -1, -2)) / 2


def _float64(name: str, value: Any) -> jax.Array:
    """``value`` as a float64 JAX array; float32 is refused (module docs, Precision)."""
    arr = jnp.asarray(value)
    if arr.dtype != jnp.float64:
        raise ArgumentTypeError(
            f"argument `{name}` has dtype {arr.dtype}; advrob.jax computes and verifies in float64: "
            "enable it with jax.config.update('jax_enable_x64', True) and pass float64 arrays",
            {"argument": name, "dtype": str(arr.dtype)},
        )
    return arr


def _stein_solve(a: jax.Array, rhs: jax.Array) -> jax.Array:
    """``X = A X A' + rhs`` by the core's verified solver (a host callback)."""
    x: jax.Array = host_call(_callbacks.stein, [jax.ShapeDtypeStruct(rhs.shape, rhs.dtype)], a, rhs)[0]
    return x


def _stein(a: jax.Array, w: jax.Array) -> jax.Array:
    r"""The solution of :math:`X - A X A^\top = W`, differentiable in ``A`` and ``W``.

    ``custom_linear_solve`` differentiates through the linear map :math:`X \mapsto X - AXA^\top`
    (implicitly, in ``A``) and transposes the solve: the transpose of that map is
    :math:`Y \mapsto Y - A^\top Y A`, i.e. the Stein equation of :math:`A^\top`.
    """
    matvec = lambda x: x - a @ x @ jnp.swapaxes(a, -1, -2)  # noqa: E731
    solve = lambda _, rhs: _stein_solve(a, rhs)  # noqa: E731
    transpose_solve = lambda _, rhs: _stein_solve(jnp.swapaxes(a, -1, -2), rhs)  # noqa: E731
    x: jax.Array = jax.lax.custom_linear_solve(matvec, w, solve, transpose_solve)
    return x


@_callbacks.reraise_typed
def dlyap(A: Any, W: Any) -> jax.Array:
    r"""The verified solution of :math:`X = A X A^\top + W` as a JAX function.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Schur-stable (certified by the core).
    W : array_like, shape (n, n)

    Returns
    -------
    jax.Array, shape (n, n)
        :math:`X`; differentiable in ``A`` and ``W`` (each derivative one Stein solve).

    Raises
    ------
    ArgumentTypeError
        An argument is not float64 (enable ``jax_enable_x64``).
    NotStableError, NotConvergedError, ShapeError, NonFiniteError
        From the core's solve (under ``jit``, wrapped in JAX's runtime error).

    Examples
    --------
    >>> import jax, jax.numpy as jnp
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> float(jax.grad(lambda a: aj.dlyap(a, jnp.eye(1))[0, 0])(jnp.array([[0.5]]))[0, 0])  # 2a/(1-a^2)^2
    1.7777777777777777
    """
    return _stein(_float64("A", A), _float64("W", W))


@partial(jax.custom_jvp, nondiff_argnums=(5,))
def _dare(
    a: jax.Array, b: jax.Array, q: jax.Array, r: jax.Array, s: jax.Array, maximizer_inputs: Optional[int]
) -> Tuple[jax.Array, jax.Array]:
    n, m = a.shape[-1], b.shape[-1]
    # checked here, at trace time, so that the callback can hand it to the core unchecked
    maximizer_inputs = _maximizer_count(maximizer_inputs, m)
    batch = jnp.broadcast_shapes(a.shape[:-2], b.shape[:-2], q.shape[:-2], r.shape[:-2], s.shape[:-2])
    shapes = (jax.ShapeDtypeStruct(batch + (n, n), a.dtype), jax.ShapeDtypeStruct(batch + (m, n), a.dtype))
    x, gain = host_call(_callbacks.dare_x_gain, shapes, a, b, q, r, s, maximizer_inputs=maximizer_inputs)
    return x, gain


@_dare.defjvp
def _dare_jvp(
    maximizer_inputs: Optional[int], primals: Tuple[jax.Array, ...], tangents: Tuple[jax.Array, ...]
) -> Tuple[Tuple[jax.Array, jax.Array], Tuple[jax.Array, jax.Array]]:
    """The DARE's tangent: one Stein solve on the closed loop (module docs)."""
    a, b, q, r, s = primals
    da, db, dq, dr, ds = tangents
    x, k = _dare(a, b, q, r, s, maximizer_inputs)
    t = _transpose
    ac = a - b @ k
    dq, dr = _sym(dq), _sym(dr)
    dcl = da - db @ k
    nn = t(ac) @ x @ dcl - t(k) @ t(ds)
    dx = _sym(_stein(t(ac), dq + t(k) @ dr @ k + nn + t(nn)))
    g = t(b) @ x @ b + _sym(r)
    rhs = t(b) @ x @ dcl + t(db) @ x @ ac + t(b) @ dx @ ac + t(ds) - dr @ k
    return (x, k), (dx, jnp.linalg.solve(g, rhs))


def _transpose(m: jax.Array) -> jax.Array:
    return jnp.swapaxes(m, -1, -2)


def _dare_args(
    A: Any, B: Any, Q: Any, R: Any, S: Optional[Any]
) -> Tuple[jax.Array, jax.Array, jax.Array, jax.Array, jax.Array]:
    a, b, q, r = (_float64(n, v) for n, v in (("A", A), ("B", B), ("Q", Q), ("R", R)))
    s = jnp.zeros(a.shape[:-1] + b.shape[-1:], a.dtype) if S is None else _float64("S", S)
    return a, b, q, r, s


@_callbacks.reraise_typed
def dare(A: Any, B: Any, Q: Any, R: Any, S: Optional[Any] = None, *, maximizer_inputs: Optional[int] = None) -> jax.Array:
    r"""The verified stabilizing DARE solution :math:`X` as a JAX function.

    .. math::

        X = Q + A^\top X A - (A^\top X B + S)(B^\top X B + R)^{-1}(B^\top X A + S^\top)

    Parameters
    ----------
    A, B, Q, R : array_like
        As :func:`advrob.dare`, float64. ``Q`` and ``R`` enter through their symmetric parts.
    S : array_like, optional
        Cross term, zero when omitted.
    maximizer_inputs : int, optional
        As :func:`advrob.dare` (games with indefinite ``R``); static under ``jit``.

    Returns
    -------
    jax.Array, shape (n, n)
        :math:`X`, differentiable in every argument (one Stein solve per derivative).

    Raises
    ------
    ArgumentTypeError
        An argument is not float64.
    NoSolutionError, NotAdmissibleError, ShapeError, NonFiniteError, NotSymmetricError
        From the core's verified solve (under ``jit``, wrapped in JAX's runtime error).

    Examples
    --------
    >>> import jax, jax.numpy as jnp
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> one = jnp.eye(1)
    >>> round(float(jax.grad(lambda q: aj.dare(one, one, q, one)[0, 0])(one)[0, 0]), 10)
    1.1708203932
    """
    return _dare(*_dare_args(A, B, Q, R, S), maximizer_inputs)[0]


@_callbacks.reraise_typed
def dare_gain(A: Any, B: Any, Q: Any, R: Any, S: Optional[Any] = None, *, maximizer_inputs: Optional[int] = None) -> jax.Array:
    r"""The DARE's gain :math:`K = (B^\top X B + R)^{-1}(B^\top X A + S^\top)` as a JAX function
    (the control law is :math:`u = -Kx`).

    Parameters
    ----------
    A, B, Q, R, S, maximizer_inputs
        As :func:`dare`.

    Returns
    -------
    jax.Array, shape (m, n)
        :math:`K`, differentiable in every argument.

    Raises
    ------
    ArgumentTypeError, NoSolutionError, NotAdmissibleError
        As :func:`dare`.

    Examples
    --------
    >>> import jax, jax.numpy as jnp
    >>> jax.config.update("jax_enable_x64", True)
    >>> import advrob.jax as aj
    >>> one = jnp.eye(1)
    >>> round(float(aj.dare_gain(one, one, one, one)[0, 0]), 10)  # X / (X + 1), X the golden ratio
    0.6180339887
    """
    return _dare(*_dare_args(A, B, Q, R, S), maximizer_inputs)[1]
