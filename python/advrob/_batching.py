"""Argument handling shared by the batch functions of :mod:`advrob.batch`.

Per-job arguments are lists (or one value for every job, broadcast), stacks are 3-D float64
arrays, and the exceptions of a batch carry their problem's position.
"""

from __future__ import annotations

from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from ._arrays import real_array, real_scalar, refuse_masked, to_float64
from .errors import AdvrobError, ArgumentTypeError, ShapeError
from .plant import Plant


def _stack(name: str, value: Any) -> np.ndarray:
    """``value`` as a ``(k, rows, cols)`` float64 stack (a sequence of matrices is stacked)."""
    arr = real_array(name, value)
    if arr.ndim != 3:
        raise ShapeError(
            f"argument `{name}` must be a 3-D stack (k, rows, cols), got an array of shape {arr.shape}",
            {"argument": name, "expected": "3-D", "got": str(arr.shape)},
        )
    return to_float64(name, arr)


def _tag(errors: Sequence[object], i: int) -> None:
    """Record the batch position ``i`` in the details of problem ``i``'s exceptions (the
    other entries of ``errors``, results or ``None``, are passed over).

    Under its own key: ``details["index"]`` already means something for some of them (the
    offending entry of a :class:`~advrob.errors.NonFiniteError`).
    """
    for err in errors:
        if isinstance(err, AdvrobError):
            err.details["batch_index"] = i


def _raise_first(errors: Sequence[Optional[BaseException]]) -> None:
    for err in errors:
        if err is not None:
            raise err


def _entries(name: str, value: Any) -> List[Any]:
    """The entries of a per-job argument: a list, tuple or array, or one value for every job."""
    refuse_masked(name, value)  # list() would hand out the masked entries' hidden values
    if isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim > 0):
        return list(value)
    return [value]


def _length(*counts: int) -> int:
    """The number of jobs of per-job arguments with ``counts`` entries: a single entry is
    broadcast to the others' count, an empty batch's too (numpy's rule). Where the others'
    counts differ, the largest: :func:`_broadcast` then names the argument that does not fit."""
    others = [c for c in counts if c != 1]
    return max(others, default=1)


def _broadcast(name: str, items: List[Any], k: int) -> List[Any]:
    if len(items) == 1:
        items = items * k
    if len(items) != k:
        raise ShapeError(
            f"argument `{name}` has {len(items)} entries but the batch has {k}",
            {"argument": name, "expected": str(k), "got": str(len(items))},
        )
    return items


def _plant_entries(items: List[Any]) -> List[Plant]:
    for i, p in enumerate(items):
        if not isinstance(p, Plant):
            raise ArgumentTypeError(
                f"argument `plants` must hold advrob.Plant objects, entry {i} is {type(p).__name__}",
                {"argument": "plants", "index": i},
            )
    return items


def _jobs(plants: Any, eps: Any) -> Tuple[List[Plant], List[float]]:
    """The plants and design budgets of a batch, a single one broadcast against the other.

    The entries are checked before the broadcast: a single one of the wrong type is refused
    also when the other argument is empty (a batch of no jobs).
    """
    plant_list = _plant_entries(_entries("plants", plants))
    eps_list = [real_scalar("eps", e) for e in _entries("eps", eps)]
    k = _length(len(plant_list), len(eps_list))
    return _broadcast("plants", plant_list, k), _broadcast("eps", eps_list, k)
