"""Tangents and cotangents of plants and controllers as dicts of numpy arrays."""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np

from .._arrays import as_matrix
from ..errors import ArgumentTypeError, InvalidArgumentError

#: The fields of a plant's tangent or cotangent, in the core's order.
PLANT_FIELDS = ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21")
#: The fields of a controller's tangent or cotangent.
CONTROLLER_FIELDS = ("A", "B", "C", "D")

#: A tangent or cotangent: one array per field name.
Dual = Dict[str, np.ndarray]


def tangent(name: str, value: Optional[Mapping[str, Any]], like: Any, fields: Sequence[str]) -> List[np.ndarray]:
    """The tangent ``value`` of ``like`` (a Plant or Controller) as the core's list of matrices.

    Omitted fields (or ``value=None``) are zero; an unknown field name is an error naming
    ``name`` (a misspelt ``"b0"`` would otherwise be a silently zero tangent).
    """
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise ArgumentTypeError(
            f"argument `{name}` must be a mapping of field names ({', '.join(fields)}) to arrays, "
            f"got {type(value).__name__}",
            {"argument": name},
        )
    unknown = sorted(set(value) - set(fields))
    if unknown:
        raise InvalidArgumentError(
            f"argument `{name}` has unknown fields {unknown}; the fields are {', '.join(fields)}",
            {"argument": name, "unknown": unknown},
        )
    return [
        as_matrix(f"{name}[{f!r}]", value[f]) if f in value else np.zeros_like(getattr(like, f))
        for f in fields
    ]


def dual(matrices: Sequence[np.ndarray], fields: Sequence[str]) -> Dual:
    """The core's list of matrices as a dict by field name."""
    return dict(zip(fields, matrices))
