"""The documented dataclasses of the public API, filled from the core's result objects.

Each ``advrob._core`` result (``DareSolution``, ``SoftCost``, ...) is a frozen object wrapping
the Rust value with one getter per field. The public dataclass of the same name is built from
those getters by its own field names, so a field is named in the Rust getter and in the
dataclass, and nowhere else (``mypy.stubtest`` holds ``_core.pyi`` to the getters).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any, Type, TypeVar

T = TypeVar("T")


def from_core(cls: Type[T], obj: Any, **given: Any) -> T:
    """``cls`` with every init field read from ``obj``'s getter of that name, except ``given``.

    Parameters
    ----------
    cls : dataclass type
    obj : a core result object
    **given
        Fields that are not read from ``obj`` (nested objects wrapped by the caller).

    Returns
    -------
    cls
    """
    values = {f.name: given[f.name] if f.name in given else getattr(obj, f.name) for f in fields(cls) if f.init}  # type: ignore[arg-type]
    return cls(**values)
