"""The verified solves as host callbacks: numpy in, numpy out, batched over leading axes.

:func:`~advrob.jax._hostcall.host_call` (``vmap_method="expand_dims"``) hands a vmapped call its arrays with the
batch axes in front (size 1 for an argument that is not batched); :func:`broadcast_batch`
broadcasts them, and the batched forms go to the core's batch entry points, so a ``vmap`` of a
DARE is one parallel call into Rust rather than a Python loop.
"""

from __future__ import annotations

import functools
import threading
from typing import Any, Callable, List, Optional, Sequence, Tuple, TypeVar, cast

import numpy as np

from .. import _core
from .._batching import _raise_first, _tag
from ..batch import dare_batch

#: The advrob exception a callback raised last on this thread: JAX wraps exceptions raised in
#: callbacks into its own runtime error, and the eager wrappers re-raise the typed original.
_failure = threading.local()

F = TypeVar("F", bound=Callable[..., Any])


def recording(fn: F) -> F:
    """``fn`` that records the exception it raises (see :func:`reraise_typed`)."""

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except Exception as err:
            _failure.error = err
            raise

    return cast(F, call)


def reraise_typed(fn: F) -> F:
    """``fn`` raising the advrob exception behind a JAX runtime error from one of our callbacks.

    Under ``jax.jit`` the error surfaces where the compiled call runs, outside this wrapper, and
    stays JAX's (its message starts with the advrob one).
    """

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        _failure.error = None
        try:
            return fn(*args, **kwargs)
        except Exception as err:
            # JAX's wrapper type depends on the transformation (JaxRuntimeError, ValueError):
            # what identifies ours is that one of our callbacks recorded its error in this call.
            original = getattr(_failure, "error", None)
            if original is None or original is err:
                raise
            _failure.error = None
            raise original from err

    return cast(F, call)


def broadcast_batch(arrays: Sequence[np.ndarray], core_ndim: int = 2) -> Tuple[Tuple[int, ...], List[np.ndarray]]:
    """The common batch shape of ``arrays`` (all but their last ``core_ndim`` axes) and the
    arrays broadcast to it and flattened to one batch axis."""
    batch = np.broadcast_shapes(*(a.shape[:-core_ndim] for a in arrays))
    flat = [np.broadcast_to(a, batch + a.shape[-core_ndim:]).reshape((-1,) + a.shape[-core_ndim:]) for a in arrays]
    return batch, flat


#: :func:`advrob.dare`'s defaults, which the JAX functions solve with.
RESIDUAL_TOL, METHOD = 1e-8, "auto"


@recording
def dare_x_gain(
    a: Any, b: Any, q: Any, r: Any, s: Any, maximizer_inputs: Optional[int]
) -> Tuple[np.ndarray, np.ndarray]:
    """``(X, K)`` of the verified DARE, for one problem or a batch along leading axes.

    One problem goes straight to the core: the arrays are XLA's float64 buffers of the shapes
    checked at trace time, and ``maximizer_inputs`` was checked there too (``_solves._dare``);
    the core checks shapes, finiteness and symmetry again and verifies the answer.
    """
    if a.ndim == 2:
        sol = _core.dare(a, b, q, r, s, RESIDUAL_TOL, METHOD, maximizer_inputs)
        return sol.x, sol.gain
    a, b, q, r, s = (np.asarray(m, dtype=np.float64) for m in (a, b, q, r, s))
    batch, (a, b, q, r, s) = broadcast_batch([a, b, q, r, s])
    out = dare_batch(a, b, q, r, s, maximizer_inputs=maximizer_inputs)
    n, m = a.shape[-1], b.shape[-1]
    return out.x.reshape(batch + (n, n)), out.gain.reshape(batch + (m, n))


@recording
def stein(a: Any, w: Any) -> Tuple[np.ndarray]:
    """``(X,)``, the verified ``X = A X A' + W``, for one problem or a batch along leading axes
    (one parallel core call; the first failed problem's error is raised with its position in
    the flattened batch in ``details["batch_index"]``, as :func:`advrob.dare_batch` does)."""
    if a.ndim == 2:  # float64 buffers of checked shapes, as in dare_x_gain
        return (_core.dlyap(a, w, "covariance")[0],)
    a, w = np.asarray(a, dtype=np.float64), np.asarray(w, dtype=np.float64)
    batch, (a, w) = broadcast_batch([a, w])
    x, errors = _core.dlyap_batch(np.ascontiguousarray(a), np.ascontiguousarray(w), False, None)
    for i, err in enumerate(errors):
        _tag([err], i)
    _raise_first(errors)
    return (x.reshape(batch + w.shape[-2:]),)
