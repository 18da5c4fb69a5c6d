"""Coercion of user arguments to what the core takes, with errors naming the argument.

Every public entry point converts its arguments here, so that a wrong type is an
:class:`~advrob.errors.ArgumentTypeError` (a ``TypeError``) and a wrong value an
:class:`~advrob.errors.InvalidArgumentError` (a ``ValueError``), both naming the argument,
instead of whatever ``float()``, ``np.asarray`` or the binding would raise (or silently do).
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Sequence

import numpy as np

from .errors import ArgumentTypeError, InvalidArgumentError, ShapeError

_F64 = np.finfo(np.float64)
#: numpy's native float64 descriptor: the arrays that :func:`as_matrix` passes on unchanged.
_FLOAT64 = np.dtype(np.float64)
#: The levels gamma the core can represent: it forms gamma**2 (R = -gamma**2 I) and adds that
#: to itself when it symmetrizes R as (R + R')/2, so 2 gamma**2 must be finite; below the lower
#: end gamma**2 is subnormal or zero and R singular.
LEVEL_RANGE = (math.sqrt(float(_F64.tiny)), math.sqrt(float(_F64.max) / 2))


def _describe(value: Any) -> str:
    """A short description of ``value`` for an error message (never a whole array)."""
    if isinstance(value, np.ndarray):
        return f"{type(value).__name__} of shape {value.shape} and dtype {value.dtype}"
    text = repr(value)
    return f"{type(value).__name__} {text if len(text) <= 40 else text[:37] + '...'}"


def refuse_masked(name: str, value: Any) -> None:
    """Refuse a masked array: ``np.asarray`` drops the mask and would compute with the hidden data.

    Refused whatever its mask, so that whether a call succeeds depends on the argument's type,
    not on which entries happen to be masked.
    """
    if isinstance(value, np.ma.MaskedArray):  # np.ma.masked is one too
        raise ArgumentTypeError(
            f"argument `{name}` is a masked array; advrob would ignore the mask and use the hidden "
            f"values: pass `{name}.filled(value)` or a plain ndarray",
            {"argument": name, "type": type(value).__name__},
        )


def _unwrap_0d(value: Any) -> Any:
    """The element of a 0-d array (numpy's scalar-as-array), so the type checks see the element."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value[()]
    return value


def _is_bool(value: Any) -> bool:
    # bool is an int subclass: True would pass for the number 1 without this.
    return isinstance(value, (bool, np.bool_))


def real_array(name: str, value: Any) -> np.ndarray:
    """``np.asarray(value)``, refusing masked arrays, ragged nesting and non-real dtypes by ``name``.

    Raises
    ------
    ArgumentTypeError
        A masked array, or complex, object or string data.
    ShapeError
        Ragged nesting.
    """
    refuse_masked(name, value)
    try:
        arr = np.asarray(value)
    except ValueError as exc:  # ragged sequences
        raise ShapeError(
            f"argument `{name}` must be an array of equally shaped rows: {exc}", {"argument": name}
        ) from None
    if arr.dtype.kind not in "fiub":
        raise ArgumentTypeError(
            f"argument `{name}` must be real numeric, got dtype {arr.dtype}",
            {"argument": name, "dtype": str(arr.dtype)},
        )
    return arr


def as_matrix(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as a 2-D float64 array, or raise an error naming ``name``.

    Scalars become 1 x 1 matrices. Integer, boolean and float arrays of any memory order are
    accepted; complex, object and string data, masked arrays and ``None`` are refused rather
    than silently truncated or unmasked. The result never aliases a caller's array that the
    core could modify (the core never writes to its inputs; the copy only happens where a
    dtype change requires one).

    Raises
    ------
    ArgumentTypeError
        ``None``, a masked array, or data that is not real numeric.
    ShapeError
        Not 0-d or 2-D, or ragged.
    """
    # A plain float64 matrix is what the slow path below would return unchanged; checking for
    # it first saves a small solve a microsecond per argument.
    if type(value) is np.ndarray and value.ndim == 2 and value.dtype is _FLOAT64:
        return value
    if value is None:
        raise ArgumentTypeError(f"argument `{name}` is required, got None", {"argument": name})
    arr = real_array(name, value)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise ShapeError(
            f"argument `{name}` must be a 2-D matrix, got an array of shape {arr.shape}",
            {"argument": name, "expected": "2-D", "got": str(arr.shape)},
        )
    return to_float64(name, arr)


def to_float64(name: str, arr: np.ndarray) -> np.ndarray:
    """``arr`` (real numeric) as float64, refusing finite entries beyond the float64 range.

    Only a wider float (``np.longdouble``) can hold such an entry; numpy's cast would turn it
    into an infinity with a ``RuntimeWarning``, and the core would then report a NaN or
    infinity the caller never passed.

    Raises
    ------
    InvalidArgumentError
        A finite entry with magnitude above ``np.finfo(np.float64).max``; ``details['index']``
        is the first one.
    """
    if arr.dtype.kind == "f" and arr.dtype.itemsize > 8:
        beyond = np.isfinite(arr) & (np.abs(arr) > _F64.max)
        if beyond.any():
            index = tuple(int(i) for i in np.argwhere(beyond)[0])
            raise InvalidArgumentError(
                f"argument `{name}` has an entry outside the float64 range (|x| <= {float(_F64.max):.4e}) "
                f"at {index}: {arr[index]!r}",
                {"argument": name, "index": index},
            )
    return np.asarray(arr, dtype=np.float64)


def nonempty(name: str, arr: np.ndarray, axis: int) -> np.ndarray:
    """``arr`` if its dimension ``axis`` is not zero, else a :class:`ShapeError` giving its shape.

    A plant's signals each need at least one channel (the core's rule); the core, which is
    handed the matrices, reports only the empty dimension, this the whole shape.

    Raises
    ------
    ShapeError
        ``arr.shape[axis] == 0``.
    """
    if arr.shape[axis] == 0:
        what = "column" if axis == 1 else "row"
        raise ShapeError(
            f"argument `{name}` has shape {arr.shape}, expected at least one {what}",
            {"argument": name, "expected": f"at least one {what}", "got": str(arr.shape)},
        )
    return arr


def real_scalar(name: str, value: Any) -> float:
    """Return the real number ``value`` as a Python float, or raise an error naming ``name``.

    Accepts ints, floats, numpy real scalars and 0-d real arrays. Refuses bools, strings
    (``"1e-3"`` is not parsed), complex numbers, ``None``, lists and arrays of any size and
    masked values, none of which is a real number even where ``float()`` would convert it.
    NaN and infinities pass: finiteness and range are checked by the caller or the core,
    which know the argument's domain.

    Raises
    ------
    ArgumentTypeError
        ``value`` is not a real number.
    InvalidArgumentError
        A finite number beyond the float64 range (``10**400``).
    """
    if type(value) is float:  # what the checks below would return it as
        return value
    refuse_masked(name, value)
    x = _unwrap_0d(value)
    if _is_bool(x) or not isinstance(x, numbers.Real):
        raise ArgumentTypeError(
            f"argument `{name}` must be a real number (int or float), got {_describe(value)}",
            {"argument": name, "type": type(value).__name__},
        )
    try:
        out = float(x)
    except OverflowError:  # an int or Fraction beyond float64
        out = math.inf
    if math.isinf(out) and not (isinstance(x, (float, np.floating)) and np.isinf(x)):
        raise InvalidArgumentError(
            f"argument `{name}` is outside the float64 range (|x| <= {float(_F64.max):.4e}), "
            f"got {_describe(value)}",
            {"argument": name},
        )
    return out


def finite(name: str, value: Any) -> float:
    """Return the real number ``value`` as a float, refusing NaN and infinities by ``name``.

    For parameters that have no other domain restriction (a model's coefficients), so that a
    NaN is reported as the parameter given, not as the matrix it ends up in.

    Raises
    ------
    ArgumentTypeError
        Not a real number (:func:`real_scalar`).
    InvalidArgumentError
        NaN, infinite, or a finite number beyond the float64 range.
    """
    x = real_scalar(name, value)
    if not math.isfinite(x):
        raise InvalidArgumentError(f"argument `{name}` must be finite, got {x}", {"argument": name})
    return x


def integer(name: str, value: Any, lo: int, hi: int) -> int:
    """Return ``value`` as a Python int in ``[lo, hi]``, or raise an error naming ``name``.

    Accepts Python and numpy integers and 0-d integer arrays. Refuses bools, floats (also
    integral ones such as ``1.0``: a count given as a float is usually a computed value whose
    truncation would go unnoticed), strings, ``None`` and arrays. The explicit upper bound keeps
    values that do not fit the core's integer type from reaching the binding, which would raise
    a bare ``OverflowError``.

    Raises
    ------
    ArgumentTypeError
        ``value`` is not an integer.
    InvalidArgumentError
        Outside ``[lo, hi]`` (``details['range']``).
    """
    refuse_masked(name, value)
    x = _unwrap_0d(value)
    if _is_bool(x) or not isinstance(x, numbers.Integral):
        raise ArgumentTypeError(
            f"argument `{name}` must be an int, got {_describe(value)}",
            {"argument": name, "type": type(value).__name__},
        )
    n = int(x)
    if not lo <= n <= hi:
        raise InvalidArgumentError(
            f"argument `{name}` must be an int in [{lo}, {hi}], got {n}",
            {"argument": name, "range": (lo, hi)},
        )
    return n


def level(name: str, value: Any) -> float:
    r"""Return the level :math:`\gamma` as a float: finite, positive and within :data:`LEVEL_RANGE`.

    The core forms :math:`\gamma^2` (in :math:`R = -\gamma^2 I` and :math:`\Phi`) and
    :math:`R + R^\top`; where those overflow it reports a non-finite ``R`` the caller never
    passed (or no solution), and a square that underflows to zero makes ``R`` singular. Both
    are refused here, naming ``name``: :math:`\gamma` must lie in :data:`LEVEL_RANGE`, about
    ``[1.5e-154, 9.5e153]``.

    Raises
    ------
    ArgumentTypeError
        Not a real number.
    InvalidArgumentError
        NaN, infinite, not positive, or outside :data:`LEVEL_RANGE`.
    """
    g = real_scalar(name, value)
    if not (math.isfinite(g) and g > 0):
        raise InvalidArgumentError(
            f"argument `{name}` must be finite and positive, got {g}", {"argument": name}
        )
    square = g * g  # float multiplication gives inf on overflow, 0 on underflow
    if not (math.isfinite(2 * square) and square >= _F64.tiny):
        lo, hi = LEVEL_RANGE
        raise InvalidArgumentError(
            f"argument `{name}` = {g:.6e} is outside [{lo:.4e}, {hi:.4e}]: the equations hold "
            f"gamma**2 = {square:.6e}, which float64 cannot carry through them",
            {"argument": name, "range": LEVEL_RANGE},
        )
    return g


def budget(name: str, value: Any) -> float:
    """Return the adversary budget ``value`` as a float: finite and ``>= 0``.

    Raises
    ------
    ArgumentTypeError
        Not a real number.
    InvalidArgumentError
        NaN, infinite or negative.
    """
    eps = real_scalar(name, value)
    if not (math.isfinite(eps) and eps >= 0):
        raise InvalidArgumentError(
            f"argument `{name}` must be finite and >= 0, got {eps}", {"argument": name}
        )
    return eps


def choice(name: str, value: Any, options: Sequence[str]) -> str:
    """Return ``value`` if it is one of the strings ``options``, else raise an error naming ``name``.

    The type is checked first: ``value in options`` with an array compares elementwise and
    raises numpy's ambiguous-truth ``ValueError`` instead.

    Raises
    ------
    ArgumentTypeError
        Not a string.
    InvalidArgumentError
        Not one of ``options``.
    """
    if not isinstance(value, str):
        raise ArgumentTypeError(
            f"argument `{name}` must be one of {tuple(options)}, got {_describe(value)}",
            {"argument": name, "type": type(value).__name__},
        )
    if value not in options:
        raise InvalidArgumentError(
            f"argument `{name}` must be one of {tuple(options)}, got {value!r}", {"argument": name}
        )
    return value
