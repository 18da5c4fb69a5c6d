"""Coercion of user arrays to the float64 matrices the core takes, with named errors."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InvalidArgumentError, ShapeError


def real_array(name: str, value: Any) -> np.ndarray:
    """``np.asarray(value)``, refusing ragged nesting and non-real dtypes by ``name``."""
    try:
        arr = np.asarray(value)
    except ValueError as exc:  # ragged sequences
        raise ShapeError(
            f"argument `{name}` must be an array of equally shaped rows: {exc}", {"argument": name}
        ) from None
    if arr.dtype.kind not in "fiub":
        raise InvalidArgumentError(
            f"argument `{name}` must be real numeric, got dtype {arr.dtype}",
            {"argument": name, "dtype": str(arr.dtype)},
        )
    return arr


def as_matrix(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as a 2-D float64 array, or raise an error naming ``name``.

    Scalars become 1 x 1 matrices. Integer, boolean and float arrays of any memory order are
    accepted; complex, object and string data are refused rather than silently truncated.
    The result never aliases a caller's array that the core could modify (the core never
    writes to its inputs; the copy only happens where a dtype change requires one).
    """
    if value is None:
        raise InvalidArgumentError(f"argument `{name}` is required, got None", {"argument": name})
    arr = real_array(name, value)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise ShapeError(
            f"argument `{name}` must be a 2-D matrix, got an array of shape {arr.shape}",
            {"argument": name, "expected": "2-D", "got": str(arr.shape)},
        )
    return np.asarray(arr, dtype=np.float64)


def as_scalar(name: str, value: Any) -> float:
    """Return ``value`` as a Python float, or raise :class:`InvalidArgumentError` naming ``name``.

    Accepts real numbers and 0-d or one-element real arrays; refuses strings, complex numbers,
    ``None`` and arrays of several elements (which ``float()`` would reject with an error that
    does not say which argument was wrong). Finiteness and range are the core's to check.
    """
    arr = np.asarray(value) if value is not None else None
    if arr is None or arr.dtype.kind not in "fiub" or arr.size != 1:
        raise InvalidArgumentError(
            f"argument `{name}` must be a real number, got {value!r}", {"argument": name}
        )
    return float(arr.reshape(()))
