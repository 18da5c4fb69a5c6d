"""Bad input gets a typed exception naming the argument; nothing crashes or leaks NaN."""

from __future__ import annotations

import numpy as np
import pytest

import advrob

A = np.array([[1.0, 0.5], [0.0, 1.0]])
B = np.array([[0.0], [1.0]])
Q = np.eye(2)
R = np.eye(1)


def test_hierarchy():
    assert issubclass(advrob.ShapeError, advrob.AdvrobError)
    assert issubclass(advrob.ShapeError, ValueError)
    assert issubclass(advrob.NotStableError, advrob.NoSolutionError)
    assert not issubclass(advrob.NoSolutionError, ValueError)


@pytest.mark.parametrize(
    "args, name",
    [
        ((np.ones((2, 3)), B, Q, R), "A"),
        ((A, np.ones((3, 1)), Q, R), "B"),
        ((A, B, np.eye(3), R), "Q"),
        ((A, B, Q, np.eye(2)), "R"),
        ((A, B, Q, R, np.ones((2, 2))), "S"),
        ((A, np.ones(2), Q, R), "B"),  # 1-D is ambiguous: refused
    ],
)
def test_dare_shape_errors_name_the_argument(args, name):
    with pytest.raises(advrob.ShapeError) as info:
        advrob.dare(*args)
    assert info.value.details["argument"] == name
    assert f"`{name}`" in str(info.value)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("which", ["A", "B", "Q", "R"])
def test_dare_non_finite(bad, which):
    args = {"A": A.copy(), "B": B.copy(), "Q": Q.copy(), "R": R.copy()}
    args[which][0, 0] = bad
    with pytest.raises(advrob.NonFiniteError) as info:
        advrob.dare(**args)
    assert info.value.details["argument"] == which


def test_non_symmetric_q():
    with pytest.raises(advrob.NotSymmetricError) as info:
        advrob.dare(A, B, np.array([[1.0, 1.0], [0.0, 1.0]]), R)
    assert info.value.details["argument"] == "Q"
    assert info.value.details["asymmetry"] > 0.1


def test_tiny_asymmetry_is_symmetrized():
    Qn = Q + np.array([[0.0, 1e-12], [0.0, 0.0]])
    sol = advrob.dare(A, B, Qn, R)
    assert np.array_equal(sol.x, sol.x.T)


@pytest.mark.parametrize("value", [np.array([[1 + 1j]]), np.array([["a"]]), np.array([[None]], dtype=object)])
def test_wrong_dtypes_are_refused(value):
    with pytest.raises(advrob.InvalidArgumentError) as info:
        advrob.dare(A, B, Q, value)
    assert info.value.details["argument"] == "R"


def test_empty_arrays():
    with pytest.raises(advrob.ShapeError):
        advrob.dare(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((0, 0)), R)
    with pytest.raises(advrob.ShapeError):
        advrob.dlyap(np.zeros((0, 0)), np.zeros((0, 0)))


def test_bad_options():
    with pytest.raises(advrob.InvalidArgumentError):
        advrob.dare(A, B, Q, R, method="newton")
    with pytest.raises(advrob.InvalidArgumentError):
        advrob.dare(A, B, Q, R, residual_tol=-1.0)
    with pytest.raises(advrob.InvalidArgumentError):
        advrob.dare(A, B, Q, R, maximizer_inputs=5)
    with pytest.raises(advrob.InvalidArgumentError):
        advrob.dlyap(0.5 * A, Q, form="continuous")


def test_dlyap_errors():
    with pytest.raises(advrob.ShapeError) as info:
        advrob.dlyap(0.5 * A, np.eye(3))
    assert info.value.details["argument"] == "W"
    with pytest.raises(advrob.NonFiniteError):
        advrob.dlyap(np.array([[np.nan]]), np.eye(1))
