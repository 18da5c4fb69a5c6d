"""The documented dataclasses of the public API, filled from the core's result objects.

Each ``advrob._core`` result (``DareSolution``, ``SoftCost``, ...) is a frozen object wrapping
the Rust value with one getter per field, and ``_fields()``, all of them by name in one call.
The public dataclass of the same name is filled from those, so a field is named in the Rust
getter and in the dataclass, and nowhere else (``mypy.stubtest`` holds ``_core.pyi`` to the
getters, and :func:`from_core` refuses a result whose names differ from the dataclass's).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any, Dict, FrozenSet, Set, Tuple, Type, TypeVar

T = TypeVar("T")

_NAMES: Dict[type, FrozenSet[str]] = {}
#: The ``(dataclass, core type, given names)`` whose names :func:`from_core` has compared.
_MATCHED: Set[Tuple[type, type, Tuple[str, ...]]] = set()
_new = object.__new__
_set = object.__setattr__


def _field_names(cls: type) -> FrozenSet[str]:
    # dataclasses.fields() rebuilds its tuple on every call: a few microseconds per result,
    # as much as a small solve's whole binding, so the names are read once per class.
    names = _NAMES.get(cls)
    if names is None:
        names = _NAMES[cls] = frozenset(f.name for f in fields(cls) if f.init)
    return names


def from_core(cls: Type[T], obj: Any, **given: Any) -> T:
    """``cls`` with its fields from ``obj._fields()``, except those ``given``.

    The result dataclasses are frozen and have no ``__post_init__``: the instance gets the
    fresh dict of ``_fields()`` as its ``__dict__``, which is what their ``__init__`` would
    build (a frozen ``__init__`` pays an ``object.__setattr__`` per field).

    The names are compared once per ``(cls, core type, given names)``: a core type's
    ``_fields()`` sets the same keys on every call (one per getter, unconditionally), so later
    calls of that combination would compare the same names again. Comparing a ``dict_keys``
    with a set on every call cost 0.45 us of a 2 x 2 ``advrob.dare``'s 5.6 us.

    Parameters
    ----------
    cls : dataclass type
        A frozen dataclass without ``__post_init__``.
    obj : a core result object
    **given
        Fields wrapped by the caller (the nested controller) in place of the core's.

    Returns
    -------
    cls

    Raises
    ------
    TypeError
        The core's field names are not the dataclass's (a binding and its wrapper disagree).
    """
    values = obj._fields()
    if given:
        values.update(given)
    key = (cls, type(obj), tuple(given))
    if key not in _MATCHED:
        if values.keys() != _field_names(cls):
            raise TypeError(
                f"advrob._core.{type(obj).__name__} has fields {sorted(values)}, "
                f"{cls.__name__} {sorted(_field_names(cls))}"
            )
        _MATCHED.add(key)
    out = _new(cls)
    _set(out, "__dict__", values)
    return out
