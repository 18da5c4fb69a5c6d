"""A host callback that hands the verified solves XLA's own numpy buffers.

``jax.pure_callback`` first turns every argument into a ``jax.Array`` on the CPU device
(``device_put``) and only then calls the function, which converts them back: on a 2-core machine
that cost about 150 us a call, more than a 16 x 16 Stein solve. :func:`host_call` binds a
primitive whose lowering emits the same XLA FFI host callback that ``pure_callback`` lowers to,
but calls the function directly on the numpy arrays XLA passes, and whose batching rule is
``pure_callback``'s ``vmap_method="expand_dims"`` (batch axes in front, size 1 where an argument
is not batched). Called outside ``jit`` the function runs at once on numpy arrays, so its advrob
exception propagates unwrapped.

The lowering helper is JAX-internal; where it is missing (another JAX version),
:func:`host_call` falls back to ``jax.pure_callback`` with the same semantics.
"""

from __future__ import annotations

from typing import Any, Callable, List, NamedTuple, Optional, Sequence, Tuple, cast

import jax
import jax.numpy as jnp
import numpy as np

_emit: Optional[Callable[..., Any]]
try:  # the lowering helper behind jax.pure_callback (JAX-internal)
    from jax._src.callback import emit_python_callback as _emit
    from jax.extend.core import Primitive
    from jax.interpreters import batching, mlir
except ImportError:  # pragma: no cover - depends on the JAX version
    _emit = None

#: Whether :func:`host_call` uses the primitive (True) or ``jax.pure_callback`` (False, also
#: what the tests switch to when they compare the two).
USE_PRIMITIVE = _emit is not None


class _Call(NamedTuple):
    """The callback as a hashable primitive parameter (equal calls share JAX's caches)."""

    fn: Callable[..., Sequence[Any]]
    kwargs: Tuple[Tuple[str, Any], ...]

    def __call__(self, *arrays: Any) -> Tuple[Any, ...]:
        # numpy already, except through jax.pure_callback (which passes jax.Array)
        return tuple(self.fn(*(np.asarray(a) for a in arrays), **dict(self.kwargs)))


def _abstract_eval(*avals: Any, call: _Call, result_avals: Tuple[Any, ...]) -> Tuple[Any, ...]:
    del avals, call
    return result_avals


def _impl(*args: Any, call: _Call, result_avals: Tuple[Any, ...]) -> List[jax.Array]:
    outs = call(*args)
    return [jnp.asarray(o, dtype=aval.dtype) for o, aval in zip(outs, result_avals)]


def _lowering(ctx: Any, *args: Any, call: _Call, result_avals: Tuple[Any, ...]) -> Any:
    del result_avals
    assert _emit is not None, "registered only where the helper exists"
    results, _, _ = _emit(
        ctx, call, None, list(args), ctx.avals_in, ctx.avals_out, has_side_effect=False, returns_token=False
    )
    return results


def _batching(
    args: Sequence[Any], dims: Sequence[Any], *, call: _Call, result_avals: Tuple[Any, ...]
) -> Tuple[Any, List[int]]:
    """``vmap_method="expand_dims"``: the batch axis moved to the front, or a new axis of size 1."""
    size = next(a.shape[d] for a, d in zip(args, dims) if d is not None)
    args = [jnp.expand_dims(a, 0) if d is None else jnp.moveaxis(a, d, 0) for a, d in zip(args, dims)]
    avals = tuple(jax.core.ShapedArray((size,) + aval.shape, aval.dtype) for aval in result_avals)
    return host_p.bind(*args, call=call, result_avals=avals), [0] * len(avals)


if USE_PRIMITIVE:
    host_p = Primitive("advrob_host_call")
    host_p.multiple_results = True
    host_p.def_impl(_impl)
    host_p.def_abstract_eval(_abstract_eval)
    mlir.register_lowering(host_p, _lowering, cacheable=False)
    batching.primitive_batchers[host_p] = _batching


def host_call(
    fn: Callable[..., Sequence[Any]], shapes: Sequence[jax.ShapeDtypeStruct], *args: Any, **kwargs: Any
) -> List[jax.Array]:
    """``fn(*args, **kwargs)`` on the host, as ``jax.pure_callback(..., vmap_method="expand_dims")``.

    Parameters
    ----------
    fn : callable
        Takes numpy arrays (with leading batch axes under ``vmap``) and the static ``kwargs``;
        returns a sequence of arrays of exactly ``shapes``.
    shapes : sequence of jax.ShapeDtypeStruct
    *args : array_like
    **kwargs
        Static, hashable arguments of ``fn``.

    Returns
    -------
    list of jax.Array

    Examples
    --------
    >>> import jax, jax.numpy as jnp
    >>> jax.config.update("jax_enable_x64", True)
    >>> twice = lambda x, k: (k * x,)
    >>> spec = jax.ShapeDtypeStruct((2,), jnp.float64)
    >>> [float(v) for v in jax.jit(lambda x: host_call(twice, [spec], x, k=2.0)[0])(jnp.ones(2))]
    [2.0, 2.0]
    """
    call = _Call(fn, tuple(sorted(kwargs.items())))
    if not USE_PRIMITIVE:
        outs: Sequence[jax.Array] = jax.pure_callback(
            cast(Callable[..., Any], call), tuple(shapes), *args, vmap_method="expand_dims"
        )
        return list(outs)
    avals = tuple(jax.core.ShapedArray(s.shape, s.dtype) for s in shapes)
    bound: List[jax.Array] = host_p.bind(*(jnp.asarray(a) for a in args), call=call, result_avals=avals)
    return bound
