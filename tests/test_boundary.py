"""``advrob._boundary.from_core``: core results into the public dataclasses."""

from __future__ import annotations

from dataclasses import FrozenInstanceError, dataclass

import numpy as np
import pytest

import advrob
from advrob._boundary import from_core


@dataclass(frozen=True)
class _Pair:
    a: float
    b: float


class _Core:
    """A stand-in for a core result type: ``_fields()`` with the given names."""

    def __init__(self, **values: float) -> None:
        self.values = values

    def _fields(self) -> dict:
        return dict(self.values)


class _Other(_Core):
    """A second core type, so its names are compared on their own."""


class _Third(_Core):
    """A third core type."""


def test_fields_fill_the_frozen_dataclass() -> None:
    out = from_core(_Pair, _Core(a=1.0, b=2.0))
    assert out == _Pair(1.0, 2.0) and repr(out) == "_Pair(a=1.0, b=2.0)"
    with pytest.raises(FrozenInstanceError):
        out.a = 3.0  # type: ignore[misc]


def test_names_that_differ_are_refused_for_every_core_type() -> None:
    with pytest.raises(TypeError, match="has fields"):
        from_core(_Pair, _Other(a=1.0, c=2.0))
    # A refused combination is not remembered as matched: refused again.
    with pytest.raises(TypeError, match="has fields"):
        from_core(_Pair, _Other(a=1.0, c=2.0))
    with pytest.raises(TypeError, match="has fields"):
        from_core(_Pair, _Third(a=1.0, b=2.0, c=3.0))


def test_a_core_types_names_are_its_getters() -> None:
    """The premise of comparing names once per core type: ``_fields()`` has one key per getter."""
    sol = advrob._core.dare(np.eye(2) * 0.5, np.eye(2), np.eye(2), np.eye(2), None, 1e-8, "auto", None)
    getters = {k for k, v in vars(type(sol)).items() if type(v).__name__ == "getset_descriptor"}
    assert sol._fields().keys() == getters


def test_given_fields_replace_the_cores_and_are_checked_as_names() -> None:
    assert from_core(_Pair, _Core(a=1.0), b=5.0) == _Pair(1.0, 5.0)
    with pytest.raises(TypeError, match="has fields"):
        from_core(_Pair, _Other(a=1.0, b=2.0), c=5.0)


def test_each_result_owns_its_arrays() -> None:
    one = advrob.dare(np.eye(2) * 0.5, np.eye(2), np.eye(2), np.eye(2))
    two = advrob.dare(np.eye(2) * 0.5, np.eye(2), np.eye(2), np.eye(2))
    assert one == one and one.x is not two.x and vars(one) is not vars(two)
    np.testing.assert_array_equal(one.x, two.x)
