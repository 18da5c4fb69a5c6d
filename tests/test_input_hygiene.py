"""Every public entry point on bad input: a typed exception naming the argument, never a crash.

For each array argument of each constructor/solver in ``advrob.__all__``: wrong shape, 1-D and
3-D arrays, empty arrays, complex/object/string data, NaN and infinities, huge values, a
non-symmetric matrix where symmetry is required; integer data, Fortran order and strided views
must give the same bits as the float64 C-ordered original. For the scalar arguments (levels,
budgets, tolerances): NaN, infinities, zero, negative values. No call may modify its inputs,
raise ``pyo3_runtime.PanicException`` (a ``BaseException``, so it escapes every
``pytest.raises`` below and fails the test) or return NaN. Finally, determinism: the same design
computed twice, and in several threads at once, gives identical bits.
"""

from __future__ import annotations

import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import fields, is_dataclass

import numpy as np
import pytest

import advrob

RNG = np.random.default_rng(7)
NX, NU, NY, ND, NW = 2, 1, 1, 2, 3


def _sym(n, shift=1.0):
    c = RNG.standard_normal((n, n))
    return c @ c.T + shift * np.eye(n)


A = np.array([[1.0, 0.5], [0.0, 1.0]])
B = np.array([[0.0], [1.0]])
PLANT = dict(
    A=A, B0=np.hstack([np.eye(NX), np.zeros((NX, NY))]), B1=RNG.standard_normal((NX, ND)), B2=B,
    C1=np.vstack([np.eye(NX), np.zeros((NU, NX))]), D12=np.vstack([np.zeros((NX, NU)), np.eye(NU)]),
    C2=RNG.standard_normal((NY, NX)), D20=np.hstack([np.zeros((NY, NX)), np.eye(NY)]),
    D21=0.3 * RNG.standard_normal((NY, ND)),
)

# name -> (callable taking keyword arrays, valid keyword arrays, arguments that must be symmetric,
#          arguments whose shape fixes the others', so that a wrong one may be reported on another)
ENTRY_POINTS = {
    "dare": (lambda **k: advrob.dare(**k), dict(A=A, B=B, Q=_sym(2), R=_sym(1), S=0.01 * np.ones((2, 1))),
             {"Q", "R"}, set()),
    "dlyap": (lambda **k: advrob.dlyap(**k), dict(A=0.5 * A, W=RNG.standard_normal((2, 2))), set(), set()),
    "Plant": (lambda **k: advrob.Plant(**k), PLANT, set(), set()),
    "Plant.state_feedback": (lambda **k: advrob.Plant.state_feedback(**k),
                             dict(A=A, B0=np.eye(2), B1=np.eye(2), B2=B, Q=_sym(2), R=_sym(1)), {"Q", "R"}, {"B2"}),
    "Plant.state_prediction": (lambda **k: advrob.Plant.state_prediction(**k),
                               dict(A=A, B0=PLANT["B0"], B1=PLANT["B1"], C2=PLANT["C2"], D20=PLANT["D20"],
                                    D21=PLANT["D21"]), set(), set()),
    "Controller": (lambda **k: advrob.Controller(**k),
                   dict(A=np.array([[0.5]]), B=np.array([[1.0]]), C=np.array([[0.2]]), D=np.array([[-0.1]])),
                   set(), {"A", "D"}),
    "Controller.static": (lambda **k: advrob.Controller.static(**k), dict(D=np.array([[-0.5, -1.0]])), set(), set()),
}
#: Arguments any 2-D shape of which is valid on its own (it only has to fit a plant later).
FREE_SHAPE = {("Controller.static", "D")}

CASES = [(ep, arg) for ep, (_, valid, _, _) in ENTRY_POINTS.items() for arg in valid]


def call(ep, **replace):
    """Call entry point ``ep`` with its valid arguments, some replaced; check inputs are untouched."""
    f, valid, _, _ = ENTRY_POINTS[ep]
    kwargs = {**valid, **replace}
    before = {k: np.array(v, copy=True) for k, v in kwargs.items()}
    try:
        return f(**kwargs)
    finally:
        for k, v in kwargs.items():
            v = np.asarray(v)
            numeric = v.dtype.kind in "fciub"
            same = v.shape == before[k].shape and np.array_equal(v, before[k], equal_nan=numeric)
            assert same, f"{ep}: argument {k} was modified in place"


def leaves(out):
    """Every array and float of a result, for bitwise comparison and NaN checks."""
    if isinstance(out, np.ndarray):
        return [out]
    if isinstance(out, (float, int, np.floating)):
        return [np.array(out, dtype=float)]
    if is_dataclass(out):
        return [x for f in fields(out) for x in leaves(getattr(out, f.name))]
    if isinstance(out, dict):
        return [x for k in sorted(out) for x in leaves(out[k])]
    if isinstance(out, (list, tuple)):
        return [x for v in out for x in leaves(v)]
    return []


def same_bits(a, b):
    la, lb = leaves(a), leaves(b)
    return len(la) == len(lb) and all(x.shape == y.shape and x.tobytes() == y.tobytes() for x, y in zip(la, lb))


def assert_names(err, ep, arg):
    """The error names ``arg`` (or, for a dimension-fixing argument, some argument of the call)."""
    named = err.details.get("argument")
    allowed = set(ENTRY_POINTS[ep][1]) if arg in ENTRY_POINTS[ep][3] else {arg}
    assert named in allowed, f"{ep}({arg}=...): error names {named!r}: {err}"
    assert f"`{named}`" in str(err)


@pytest.mark.parametrize("ep", ENTRY_POINTS)
def test_valid_call_is_finite(ep):
    for x in leaves(call(ep)):
        assert np.all(np.isfinite(x)), f"{ep} returned a non-finite figure"


@pytest.mark.parametrize("ep, arg", CASES)
def test_wrong_shape(ep, arg):
    wrong_2d = () if (ep, arg) in FREE_SHAPE else (np.ones((7, 5)),)
    for bad in (*wrong_2d, np.ones(3), np.ones((2, 2, 2))):
        with pytest.raises(advrob.ShapeError) as info:
            call(ep, **{arg: bad})
        assert_names(info.value, ep, arg)


@pytest.mark.parametrize("ep, arg", CASES)
def test_empty(ep, arg):
    if (ep, arg) in FREE_SHAPE:
        # A 0 x 0 gain is a controller from nothing to nothing: refused when it meets a plant.
        with pytest.raises(advrob.ShapeError):
            advrob.nominal_cost(advrob.examples.integrator("state_feedback"), call(ep, **{arg: np.zeros((0, 0))}))
        return
    with pytest.raises(advrob.AdvrobError) as info:
        call(ep, **{arg: np.zeros((0, 0))})
    assert isinstance(info.value, ValueError), f"{type(info.value).__name__}: {info.value}"
    assert info.value.details.get("argument") in ENTRY_POINTS[ep][1], str(info.value)


@pytest.mark.parametrize("ep, arg", CASES)
@pytest.mark.parametrize("dtype", [complex, object, str])
def test_wrong_dtype(ep, arg, dtype):
    valid = ENTRY_POINTS[ep][1][arg]
    bad = valid.astype(dtype) if dtype is not object else np.array(valid.tolist(), dtype=object)
    with pytest.raises(advrob.InvalidArgumentError) as info:
        call(ep, **{arg: bad})
    assert_names(info.value, ep, arg)


@pytest.mark.parametrize("ep, arg", CASES)
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite(ep, arg, value):
    bad = np.array(ENTRY_POINTS[ep][1][arg], dtype=float)
    bad[-1, -1] = value
    with pytest.raises(advrob.NonFiniteError) as info:
        call(ep, **{arg: bad})
    assert_names(info.value, ep, arg)


@pytest.mark.parametrize("ep, arg", CASES)
def test_huge_values_typed_or_finite(ep, arg):
    bad = np.array(ENTRY_POINTS[ep][1][arg], dtype=float) * 1e300
    bad[bad == 0] = 1e300
    try:
        out = call(ep, **{arg: bad})
    except advrob.AdvrobError:
        return
    for x in leaves(out):
        assert np.all(np.isfinite(x)), f"{ep}({arg} ~ 1e300) returned a non-finite figure"


@pytest.mark.parametrize("ep, arg", [(ep, a) for ep, (_, _, sym, _) in ENTRY_POINTS.items() for a in sym])
def test_non_symmetric(ep, arg):
    bad = np.array(ENTRY_POINTS[ep][1][arg], dtype=float)
    if bad.shape[0] == 1:
        pytest.skip("1 x 1 is always symmetric")
    bad[0, -1] += 1.0
    with pytest.raises(advrob.NotSymmetricError) as info:
        call(ep, **{arg: bad})
    assert_names(info.value, ep, arg)


def _layouts(m):
    m = np.asarray(m, dtype=float)
    big = np.zeros((2 * m.shape[0], 3 * m.shape[1]))
    big[::2, ::3] = m
    yield "fortran", np.asfortranarray(m)
    yield "strided", big[::2, ::3]
    yield "transposed view", np.ascontiguousarray(m.T).T
    if np.array_equal(m, np.round(m)):
        yield "int", m.astype(np.int64)


@pytest.mark.parametrize("ep", ENTRY_POINTS)
def test_layout_and_integer_data_give_the_same_bits(ep):
    valid = ENTRY_POINTS[ep][1]
    ref = call(ep)
    for arg, m in valid.items():
        for label, alt in _layouts(m):
            assert same_bits(call(ep, **{arg: alt}), ref), f"{ep}: {arg} as {label} changed the result"


# --- scalar arguments of the synthesis and evaluation entry points -------------------------

SF = advrob.examples.integrator("state_feedback", rho=0.5)
OF = advrob.examples.integrator("output_feedback", rho=0.5)
K_SF = advrob.lqr(SF)

SCALAR_CALLS = {
    "soft_cost.gamma": (lambda v: advrob.soft_cost(SF, K_SF, v), "gamma"),
    "adversarial_cost.eps": (lambda v: advrob.adversarial_cost(SF, K_SF, v), "eps"),
    "adversarial_cost.rel_tol": (lambda v: advrob.adversarial_cost(SF, K_SF, 0.1, rel_tol=v), "rel_tol"),
    "adversarial_cost_details.eps": (lambda v: advrob.adversarial_cost_details(SF, K_SF, v), "eps"),
    "hinf_norm.rel_tol": (lambda v: advrob.hinf_norm(SF, K_SF, rel_tol=v), "rel_tol"),
    "lemma1.gamma": (lambda v: advrob.lemma1(SF, v), "gamma"),
    "gamma_min.rel_tol": (lambda v: advrob.gamma_min(SF, rel_tol=v), "rel_tol"),
    "soft_robust_controller.gamma": (lambda v: advrob.soft_robust_controller(SF, v), "gamma"),
    "soft_robust_design.gamma": (lambda v: advrob.soft_robust_design(SF, v), "gamma"),
    "robust_controller.eps": (lambda v: advrob.robust_controller(SF, v), "eps"),
    "robust_controller.rel_tol": (lambda v: advrob.robust_controller(SF, 0.1, rel_tol=v), "rel_tol"),
}
# eps = 0 is valid (the nominal design); every other argument must be strictly positive.
ZERO_OK = {"adversarial_cost.eps", "adversarial_cost_details.eps", "robust_controller.eps"}


@pytest.mark.parametrize("which", SCALAR_CALLS)
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, -1.0, 0.0])
def test_bad_scalar(which, value):
    f, name = SCALAR_CALLS[which]
    if value == 0.0 and which in ZERO_OK:
        out = f(value)
        assert all(np.all(~np.isnan(x)) for x in leaves(out))
        return
    with pytest.raises(advrob.InvalidArgumentError) as info:
        f(value)
    assert info.value.details["argument"] == name, str(info.value)


# Non-numeric scalars and a wrong object for `plant` are refused naming the argument.


@pytest.mark.parametrize("which", SCALAR_CALLS)
@pytest.mark.parametrize("value", ["abc", 1 + 2j, np.array([1.0, 2.0]), None])
def test_non_numeric_scalar(which, value):
    f, name = SCALAR_CALLS[which]
    with pytest.raises(advrob.InvalidArgumentError) as info:
        f(value)
    assert info.value.details["argument"] == name


@pytest.mark.parametrize("f", [advrob.lqr, advrob.lqg, advrob.kalman_predictor, lambda p: advrob.lemma1(p, 5.0),
                               lambda p: advrob.nominal_cost(p, K_SF)])
def test_wrong_plant_object(f):
    with pytest.raises(advrob.InvalidArgumentError) as info:
        f(np.eye(2))
    assert info.value.details["argument"] == "plant"


def test_controller_that_does_not_fit_the_plant():
    wrong = advrob.Controller.static(np.ones((1, 3)))
    for f in (advrob.closed_loop, advrob.nominal_cost, advrob.hinf_norm):
        with pytest.raises(advrob.ShapeError):
            f(SF, wrong)


# --- bounded searches and determinism -------------------------------------------------------

def test_bisection_bound_raises_not_converged_with_history():
    """A bracket width below the spacing of doubles cannot close: the iteration bound stops it,
    and the error carries every level tried (doublings, then the bisection steps)."""
    with pytest.raises(advrob.NotConvergedError) as info:
        advrob.gamma_min(SF, rel_tol=1e-300)
    d = info.value.details
    history = d["history"]
    assert d["iterations"] == 200 and len(history) > 200
    assert all(np.isfinite(history)) and all(g > 0 for g in history)
    # The final levels are stuck between two adjacent doubles around gamma_min.
    g = advrob.gamma_min(SF)
    assert abs(history[-1] - g) <= 1e-8 * g


def test_zero_transfer_has_a_tiny_norm_not_an_error():
    """No path from d to z: every level is admissible, and the search stops at the floor."""
    p = SF.matrices()
    p["B1"] = np.zeros_like(p["B1"])
    plant = advrob.Plant(**p)
    norm = advrob.hinf_norm(plant, advrob.lqr(plant))
    assert 0.0 < norm <= 1e-8


def _designs():
    return (
        advrob.robust_controller(SF, 0.05),
        advrob.robust_controller(OF, 0.05),
        advrob.dare(*(m for m in (A, B, _FIXED_Q, _FIXED_R))),
        advrob.hinf_norm(SF, K_SF),
    )


_FIXED_Q, _FIXED_R = np.array([[2.0, 0.3], [0.3, 1.0]]), np.array([[0.7]])


def test_same_input_same_bits_sequential_and_threaded():
    first = _designs()
    assert same_bits(_designs(), first)
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(lambda _: _designs(), range(4)))
    for r in results:
        assert same_bits(r, first), "a concurrent run gave different bits"


def test_overflowing_cost_is_a_typed_error_not_inf():
    """Finite data whose cost overflows f64: D0cl = D12 Dk D20 = 1e160, squared in the cost, while
    the loop itself is tame (Acl = 0.5 + 1e-160, B0cl = 2)."""
    n = 1
    plant = advrob.Plant(A=0.5 * np.eye(n), B0=np.eye(n), B1=np.eye(n), B2=1e-160 * np.eye(n), C1=np.eye(n),
                         D12=np.eye(n), C2=np.eye(n), D20=1e160 * np.eye(n), D21=np.zeros((n, n)))
    with pytest.raises(advrob.NoSolutionError) as info:
        advrob.nominal_cost(plant, advrob.Controller.static(np.eye(n)))
    assert info.value.details["what"] == "nominal cost"


# --- argument types and ranges: typed errors naming the argument, no silent coercion ---------
#
# A wrong type is an advrob.errors.ArgumentTypeError: a TypeError and an InvalidArgumentError
# (so a ValueError), never a bare TypeError, AttributeError or OverflowError from float(), a
# missing attribute or the binding. A wrong value is an InvalidArgumentError naming the
# argument and, for counts, the allowed range.

G = advrob.GeneralizedPlant(A=[[1.2]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0], [0.0]], C2=[[1.0]],
                            D11=np.zeros((2, 2)), D12=[[0.0], [1.0]], D21=[[0.0, 1.0]], D22=[[0.0]])
SP = advrob.examples.integrator("state_prediction", rho=0.5)
_DARE = dict(A=A, B=B, Q=_FIXED_Q, R=_FIXED_R)
_STACK = {k: np.stack([v, v]) for k, v in _DARE.items()}

#: Every real scalar argument of the public functions: label -> (call with the value, name).
REAL_CALLS = {
    **SCALAR_CALLS,
    "adversarial_cost_details.rel_tol": (lambda v: advrob.adversarial_cost_details(SF, K_SF, 0.1, rel_tol=v), "rel_tol"),
    "dare.residual_tol": (lambda v: advrob.dare(**_DARE, residual_tol=v), "residual_tol"),
    "dare_batch.residual_tol": (lambda v: advrob.dare_batch(**_STACK, residual_tol=v), "residual_tol"),
    "hinf_controller.gamma": (lambda v: advrob.hinf_controller(G, v), "gamma"),
    "hinf_synthesis.rel_tol": (lambda v: advrob.hinf_synthesis(G, rel_tol=v), "rel_tol"),
    "robust_design_batch.eps": (lambda v: advrob.robust_design_batch(SF, v), "eps"),
    "robust_design_batch.eps[1]": (lambda v: advrob.robust_design_batch(SF, [0.1, v]), "eps"),
    "robust_design_batch.eps_eval": (lambda v: advrob.robust_design_batch(SF, 0.1, eps_eval=v), "eps_eval"),
    "robust_design_batch.rel_tol": (lambda v: advrob.robust_design_batch(SF, 0.1, rel_tol=v), "rel_tol"),
}
NOT_REAL = [None, 1 + 2j, np.complex128(1.0), "1e-3", b"1", True, np.bool_(False), [0.1], (0.1,),
            np.array([0.1]), np.array([0.1, 0.2]), np.ma.masked, np.ma.array(0.1)]


def _is_sequence(value):
    return isinstance(value, (list, tuple)) or (type(value) is np.ndarray and value.ndim == 1)


def _valid_there(which, value):
    """A per-job budget of the batch may be a sequence (one entry per job); eps_eval=None skips
    the evaluation."""
    per_job = which in ("robust_design_batch.eps", "robust_design_batch.eps_eval")
    return (per_job and _is_sequence(value)) or (which == "robust_design_batch.eps_eval" and value is None)


_NOT_REAL_CASES = [pytest.param(w, v, id=f"{w}-{v!r}") for w in REAL_CALLS for v in NOT_REAL if not _valid_there(w, v)]


def assert_type_error(info, name):
    err = info.value
    assert isinstance(err, advrob.errors.ArgumentTypeError), f"{type(err).__name__}: {err}"
    assert isinstance(err, advrob.InvalidArgumentError) and isinstance(err, ValueError)
    assert err.details["argument"] == name and f"`{name}`" in str(err), str(err)


@pytest.mark.parametrize("which, value", _NOT_REAL_CASES)
def test_real_argument_of_wrong_type_is_a_type_error_naming_it(which, value):
    """Before: float(None) leaked a bare TypeError (dare), "1e-3" was parsed, True was 1.0 and
    [6.0] was 6.0 (as_scalar), np.ma.masked was 0.0."""
    f, name = REAL_CALLS[which]
    with pytest.raises(TypeError) as info:
        f(value)
    assert_type_error(info, name)


@pytest.mark.parametrize("which", REAL_CALLS)
def test_real_argument_beyond_float64_is_a_value_error_naming_it(which):
    f, name = REAL_CALLS[which]
    with pytest.raises(advrob.InvalidArgumentError) as info:
        f(10**400)
    assert not isinstance(info.value, TypeError), "10**400 is a real number, only out of range"
    assert info.value.details["argument"] == name and f"`{name}`" in str(info.value)


@pytest.mark.parametrize("which", ["dare.residual_tol", "soft_cost.gamma", "robust_controller.eps",
                                   "hinf_norm.rel_tol", "robust_design_batch.eps"])
@pytest.mark.parametrize("cast", [np.float32, np.float64, np.array, np.longdouble], ids=lambda c: c.__name__)
def test_real_argument_numpy_scalars_give_the_same_bits(which, cast):
    f, _ = REAL_CALLS[which]
    value = {"dare.residual_tol": 0.5, "soft_cost.gamma": 6.0, "hinf_norm.rel_tol": 0.5}.get(which, 0.25)
    assert same_bits(f(cast(value)), f(value)), f"{which}: {cast.__name__}({value}) changed the result"


#: Every integer argument: label -> (call with the value, name, largest valid value).
INT_CALLS = {
    "dare.maximizer_inputs": (lambda v: advrob.dare(**_DARE, maximizer_inputs=v), "maximizer_inputs", 1),
    "dare_batch.maximizer_inputs": (lambda v: advrob.dare_batch(**_STACK, maximizer_inputs=v), "maximizer_inputs", 1),
    "dare_batch.threads": (lambda v: advrob.dare_batch(**_STACK, threads=v), "threads", None),
    "robust_design_batch.threads": (lambda v: advrob.robust_design_batch(SF, 0.1, threads=v), "threads", None),
}


@pytest.mark.parametrize("which", INT_CALLS)
@pytest.mark.parametrize("value", [1.7, 1.0, np.float64(1.0), "1", True, np.bool_(True), [1], np.array([1]),
                                   1 + 0j, np.ma.masked], ids=repr)
def test_integer_argument_of_wrong_type_is_a_type_error_naming_it(which, value):
    """Before: dare_batch truncated int(1.7) = 1 and parsed int("1"); dare took True for 1."""
    f, name, _ = INT_CALLS[which]
    with pytest.raises(TypeError) as info:
        f(value)
    assert_type_error(info, name)


@pytest.mark.parametrize("which", INT_CALLS)
@pytest.mark.parametrize("value", [2**64, 10**30, -1], ids=repr)
def test_integer_argument_out_of_range_names_it_and_the_range(which, value):
    """Before: 2**64 and -1 reached the binding's usize conversion: a bare OverflowError."""
    f, name, _ = INT_CALLS[which]
    with pytest.raises(advrob.InvalidArgumentError) as info:
        f(value)
    err = info.value
    assert not isinstance(err, TypeError), f"{value} is an int, only out of range"
    lo, hi = err.details["range"]
    assert err.details["argument"] == name and f"`{name}`" in str(err) and f"[{lo}, {hi}]" in str(err)
    assert not lo <= value <= hi


def test_integer_argument_bounds_are_exact():
    """maximizer_inputs is at most B's column count; threads at most what the pool supports
    (rayon silently caps a larger count: refused instead). Values beyond are refused before any
    thread is started."""
    for which in ("dare.maximizer_inputs", "dare_batch.maximizer_inputs"):
        f, name, hi = INT_CALLS[which]
        for same in (np.int64(0), np.uint8(0), np.array(0)):  # numpy integers are integers
            assert same_bits(f(same), f(0)), f"{which}: {same!r}"
        # The largest count reaches the core, which finds that this R (positive) is no game.
        with pytest.raises(advrob.NoSolutionError):
            f(hi)
        with pytest.raises(advrob.InvalidArgumentError) as info:
            f(hi + 1)
        assert info.value.details == {"argument": name, "range": (0, hi)}
    for which in ("dare_batch.threads", "robust_design_batch.threads"):
        f, name, _ = INT_CALLS[which]
        for bad in (0, advrob.batch.MAX_THREADS + 1):
            with pytest.raises(advrob.InvalidArgumentError) as info:
                f(bad)
            assert info.value.details == {"argument": name, "range": (1, advrob.batch.MAX_THREADS)}
        assert same_bits(f(np.int32(2)), f(1))


#: Every entry point that takes a controller.
CONTROLLER_CALLS = {
    "closed_loop": lambda k: advrob.closed_loop(SF, k),
    "nominal_cost": lambda k: advrob.nominal_cost(SF, k),
    "soft_cost": lambda k: advrob.soft_cost(SF, k, 6.0),
    "adversarial_cost": lambda k: advrob.adversarial_cost(SF, k, 0.1),
    "adversarial_cost_details": lambda k: advrob.adversarial_cost_details(SF, k, 0.1),
    "hinf_norm": lambda k: advrob.hinf_norm(SF, k),
}


@pytest.mark.parametrize("which", CONTROLLER_CALLS)
@pytest.mark.parametrize("value", [K_SF.D, None, "lqr", SF, advrob.lemma1(SF, 6.0)],
                         ids=["gain ndarray", "None", "str", "Plant", "Lemma1"])
def test_non_controller_is_a_type_error_naming_it(which, value):
    """Before: AttributeError: 'numpy.ndarray' object has no attribute '_args'."""
    with pytest.raises(TypeError) as info:
        CONTROLLER_CALLS[which](value)
    assert_type_error(info, "controller")


def _masked_variants(m):
    m = np.asarray(m, dtype=float)
    one = np.zeros(m.shape, dtype=bool)
    one.flat[-1] = True
    return {"one entry masked": np.ma.array(m, mask=one), "nothing masked": np.ma.array(m)}


_MATRIX_CASES = CASES + [("GeneralizedPlant", n) for n in advrob.baselines.hinf.GENERALIZED_NAMES]


def _call_matrix(ep, arg, value):
    if ep == "GeneralizedPlant":
        return advrob.GeneralizedPlant(**{**G.matrices(), arg: value})
    return ENTRY_POINTS[ep][0](**{**ENTRY_POINTS[ep][1], arg: value})


@pytest.mark.parametrize("ep, arg", _MATRIX_CASES)
def test_masked_matrix_is_refused_naming_it(ep, arg):
    """Before: np.asarray dropped the mask and the hidden entries were used. Refused whether or
    not an entry is masked, so that success depends on the type, not on the mask's contents."""
    valid = G.matrices()[arg] if ep == "GeneralizedPlant" else ENTRY_POINTS[ep][1][arg]
    for bad in _masked_variants(valid).values():
        with pytest.raises(TypeError) as info:
            _call_matrix(ep, arg, bad)
        assert_type_error(info, arg)


@pytest.mark.parametrize("arg", list(_STACK) + ["S"])
def test_masked_stack_is_refused_naming_it(arg):
    stacks = {**_STACK, "S": np.zeros((2, 2, 1))}
    for bad in _masked_variants(stacks[arg]).values():
        with pytest.raises(TypeError) as info:
            advrob.dare_batch(**{**stacks, arg: bad})
        assert_type_error(info, arg)


@pytest.mark.parametrize("arg", ["eps", "eps_eval"])
def test_masked_budget_sequence_is_refused_naming_it(arg):
    """Before: list() of a masked array handed out the hidden value of the masked entry."""
    budgets = dict(eps=[0.05, 0.1], eps_eval=[0.1, 0.1])
    budgets[arg] = np.ma.array(budgets[arg], mask=[False, True])
    with pytest.raises(TypeError) as info:
        advrob.robust_design_batch(SF, **budgets)
    assert_type_error(info, arg)


#: Every entry point that takes a level gamma (which the core squares).
LEVEL_CALLS = {
    "soft_cost": lambda g: advrob.soft_cost(SF, K_SF, g),
    "lemma1": lambda g: advrob.lemma1(SF, g),
    "soft_robust_controller.state_feedback": lambda g: advrob.soft_robust_controller(SF, g),
    "soft_robust_controller.state_prediction": lambda g: advrob.soft_robust_controller(SP, g),
    "soft_robust_controller.output_feedback": lambda g: advrob.soft_robust_controller(OF, g),
    "soft_robust_design": lambda g: advrob.soft_robust_design(SF, g),
    "hinf_controller.GeneralizedPlant": lambda g: advrob.hinf_controller(G, g),
    "hinf_controller.Plant": lambda g: advrob.hinf_controller(OF, g),
}
# The core forms gamma**2 and adds it to itself ((R + R')/2): 2 gamma**2 must be finite, and
# gamma**2 normal (a subnormal or zero square makes R singular).
_LO, _HI = np.sqrt(np.finfo(float).tiny), np.sqrt(np.finfo(float).max / 2)


@pytest.mark.parametrize("which", LEVEL_CALLS)
@pytest.mark.parametrize("gamma", [1e308, 1e200, 1e154, np.nextafter(_HI, np.inf), 1e-200, np.nextafter(_LO, 0.0)],
                         ids=repr)
def test_level_beyond_what_its_square_can_hold_is_named_gamma(which, gamma):
    """Before: gamma = 1e308 made R = -gamma**2 I infinite in the core, reported as
    NonFiniteError naming `R` (an argument the caller never passed)."""
    with pytest.raises(advrob.InvalidArgumentError) as info:
        LEVEL_CALLS[which](gamma)
    assert info.value.details["argument"] == "gamma" and "`gamma`" in str(info.value), str(info.value)
    assert info.value.details["range"] == (_LO, _HI)


@pytest.mark.parametrize("which", LEVEL_CALLS)
@pytest.mark.parametrize("gamma", [_HI, _LO], ids=["largest", "smallest"])
def test_level_at_the_ends_of_its_range_is_not_blamed_on_another_argument(which, gamma):
    """At the ends of the range the core computes: an answer, or no verified one (a numerical
    outcome), never an input error about a matrix the caller did not pass."""
    try:
        out = LEVEL_CALLS[which](gamma)
    except advrob.NoSolutionError:
        return
    for x in leaves(out):
        assert not np.any(np.isnan(x)), f"{which}({gamma!r}) returned NaN"


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, -1.0])
def test_invalid_eps_eval_is_named_eps_eval(value):
    """Before: the core's evaluation reported a NaN eps_eval as `eps`. As a job's failure: the
    other jobs keep their results, and errors="raise" names the job."""
    good = advrob.robust_design_batch(SF, [0.05, 0.1], eps_eval=0.1)
    with pytest.raises(advrob.InvalidArgumentError) as info:
        advrob.robust_design_batch(SF, [0.05, 0.1], eps_eval=[0.1, value])
    assert info.value.details == {"argument": "eps_eval", "batch_index": 1}, str(info.value)
    assert "`eps_eval`" in str(info.value)
    out = advrob.robust_design_batch(SF, [0.05, 0.1], eps_eval=[0.1, value], errors="return")
    assert same_bits(out[0], good[0])
    assert isinstance(out[1], advrob.InvalidArgumentError) and out[1].details["argument"] == "eps_eval"
    # A design that fails keeps its own error (the design comes before its evaluation).
    out = advrob.robust_design_batch(SF, [-1.0, 0.1], eps_eval=value, errors="return")
    assert [e.details["argument"] for e in out] == ["eps", "eps_eval"]


#: Every string option: label -> (call with the value, name).
CHOICE_CALLS = {
    "dare.method": (lambda v: advrob.dare(**_DARE, method=v), "method"),
    "dare_batch.method": (lambda v: advrob.dare_batch(**_STACK, method=v), "method"),
    "dare_batch.errors": (lambda v: advrob.dare_batch(**_STACK, errors=v), "errors"),
    "robust_design_batch.errors": (lambda v: advrob.robust_design_batch(SF, 0.1, errors=v), "errors"),
    "dlyap.form": (lambda v: advrob.dlyap(0.5 * A, np.eye(2), form=v), "form"),
    "GeneralizedPlant.from_plant.disturbance": (lambda v: advrob.GeneralizedPlant.from_plant(OF, v), "disturbance"),
}


@pytest.mark.parametrize("which", CHOICE_CALLS)
@pytest.mark.parametrize("value", [None, 3, np.array(["auto", "raise"]), np.array(["covariance"]), ["adversary"]],
                         ids=repr)
def test_option_of_wrong_type_is_a_type_error_naming_it(which, value):
    """Before: `value in options` compared an array elementwise, so ["auto"] passed to the
    binding (a bare TypeError) and a longer array raised numpy's ambiguous-truth ValueError."""
    f, name = CHOICE_CALLS[which]
    with pytest.raises(TypeError) as info:
        f(value)
    assert_type_error(info, name)


#: A finite number no float64 holds; only where np.longdouble is wider than float64 (x86).
_BEYOND_F64 = np.longdouble("1e400")
_WIDE = bool(np.isfinite(_BEYOND_F64))
_LONGDOUBLE_CASES = _MATRIX_CASES + [("dare_batch", k) for k in _STACK]


def _call_any(ep, arg, value):
    if ep == "dare_batch":
        return advrob.dare_batch(**{**_STACK, arg: value})
    return _call_matrix(ep, arg, value)


def _valid_matrix(ep, arg):
    if ep == "dare_batch":
        return _STACK[arg]
    return G.matrices()[arg] if ep == "GeneralizedPlant" else ENTRY_POINTS[ep][1][arg]


@pytest.mark.skipif(not _WIDE, reason="np.longdouble is float64 here: 1e400 is not a finite longdouble")
@pytest.mark.parametrize("ep, arg", _LONGDOUBLE_CASES)
def test_finite_longdouble_beyond_float64_is_out_of_range_not_non_finite(ep, arg):
    """Before: numpy's cast made the entry inf (with a RuntimeWarning) and the core reported a
    NaN or infinity the caller never passed."""
    bad = np.array(_valid_matrix(ep, arg), dtype=np.longdouble)
    bad[(0,) * bad.ndim] = -_BEYOND_F64
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's overflow warning would mean the cast happened
        with pytest.raises(advrob.InvalidArgumentError) as info:
            _call_any(ep, arg, bad)
    err = info.value
    assert not isinstance(err, advrob.NonFiniteError), str(err)
    assert err.details["argument"] == arg and f"`{arg}`" in str(err) and "float64 range" in str(err)
    assert err.details["index"] == (0,) * bad.ndim


@pytest.mark.parametrize("ep, arg", _LONGDOUBLE_CASES)
def test_longdouble_within_float64_gives_the_float64_bits(ep, arg):
    valid = np.asarray(_valid_matrix(ep, arg), dtype=float)
    assert same_bits(_call_any(ep, arg, valid.astype(np.longdouble)), _call_any(ep, arg, valid))


#: The matrices whose columns (1) or rows (0) are a signal's channels, of which there must be one.
_SIGNAL_AXES = {"B0": 1, "B1": 1, "B2": 1, "C1": 0, "C2": 0}
_SIGNAL_CASES = [(ep, arg) for ep, arg in _MATRIX_CASES if arg in _SIGNAL_AXES]


@pytest.mark.parametrize("ep, arg", _SIGNAL_CASES)
def test_signal_without_a_channel_is_reported_with_its_shape(ep, arg):
    """Before: a (1, 0) B1 was "has shape 0" (the core reported the empty dimension alone)."""
    shape = list(np.shape(_valid_matrix(ep, arg)))
    shape[_SIGNAL_AXES[arg]] = 0
    with pytest.raises(advrob.ShapeError) as info:
        _call_matrix(ep, arg, np.zeros(shape))
    err = info.value
    assert err.details["argument"] == arg and err.details["got"] == str(tuple(shape))
    assert f"`{arg}` has shape {tuple(shape)}" in str(err), str(err)


def _cartpole_param(name):
    return lambda v: advrob.examples.cartpole(0.8, **{name: v})


def _cartpole_matrices_param(name):
    return lambda v: advrob.examples.cartpole_matrices(**{name: v})


#: Every parameter of every example factory, called with one value replaced.
EXAMPLE_CALLS = {
    "integrator.rho": lambda v: advrob.examples.integrator("state_feedback", rho=v),
    "scalar.a": lambda v: advrob.examples.scalar(v, 0.5),
    "scalar.c": lambda v: advrob.examples.scalar(0.9, v),
    "cartpole.l0": lambda v: advrob.examples.cartpole(v),
    **{f"cartpole.{n}": _cartpole_param(n) for n in ("meas_noise_std", "dt", "M", "m", "l", "g", "d_h", "d_theta")},
    **{f"cartpole_matrices.{n}": _cartpole_matrices_param(n) for n in ("dt", "M", "m", "l", "g", "d_h", "d_theta")},
}
_EXAMPLE_DEFAULTS = {"integrator.rho": 0.5, "scalar.a": 0.9, "scalar.c": 0.5, "cartpole.l0": 0.8,
                     "cartpole.meas_noise_std": 0.1, "dt": 0.04, "M": 1.0, "m": 0.1, "l": 1.0, "g": 10.0,
                     "d_h": 0.2, "d_theta": 0.2}


def _example_default(which):
    return _EXAMPLE_DEFAULTS.get(which, _EXAMPLE_DEFAULTS.get(which.split(".")[1]))


@pytest.mark.parametrize("which", EXAMPLE_CALLS)
@pytest.mark.parametrize("value", ["abc", "0.5", None, 1j, True, np.bool_(False), [0.5], np.array([0.5, 0.5])],
                         ids=repr)
def test_example_parameter_of_wrong_type_is_a_type_error_naming_it(which, value):
    """Before: float() raised a bare ValueError/TypeError, or parsed "0.5" and took True for 1."""
    with pytest.raises(TypeError) as info:
        EXAMPLE_CALLS[which](value)
    assert_type_error(info, which.split(".")[1])


@pytest.mark.parametrize("which", EXAMPLE_CALLS)
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_example_parameter_not_finite_is_named(which, value):
    with pytest.raises(advrob.InvalidArgumentError) as info:
        EXAMPLE_CALLS[which](value)
    name = which.split(".")[1]
    assert info.value.details["argument"] == name and f"`{name}`" in str(info.value)


@pytest.mark.parametrize("which", EXAMPLE_CALLS)
def test_example_parameter_as_int_or_numpy_scalar_gives_the_float_bits(which):
    x = _example_default(which)
    f = EXAMPLE_CALLS[which]
    as_int = [int(x)] if float(int(x)) == x and x != 0 else []
    for other in [np.float64(x), np.array(x), *as_int]:
        assert same_bits(_example_result(f(other)), _example_result(f(x)))


def _example_result(out):
    return out.matrices() if isinstance(out, advrob.Plant) else out


@pytest.mark.parametrize("which", ["cartpole.M", "cartpole.l", "cartpole_matrices.M", "cartpole_matrices.l"])
def test_cartpole_divisor_zero_is_named(which):
    """Before: a ZeroDivisionError."""
    with pytest.raises(advrob.InvalidArgumentError) as info:
        EXAMPLE_CALLS[which](0.0)
    assert info.value.details["argument"] == which.split(".")[1]


@pytest.mark.parametrize("which, name", [(lambda v: advrob.examples.integrator(v), "setting"),
                                         (lambda v: advrob.examples.cartpole(0.8, adversary=v), "adversary")],
                         ids=["integrator.setting", "cartpole.adversary"])
def test_example_option_of_wrong_type_is_a_type_error_naming_it(which, name):
    for value in (None, 3, ["input"], np.array(["state_feedback"])):
        with pytest.raises(TypeError) as info:
            which(value)
        assert_type_error(info, name)


@pytest.mark.parametrize("ep, arg", [c for c in _MATRIX_CASES if c not in FREE_SHAPE])
@pytest.mark.parametrize("shape", [(1, 0), (0, 1)])
def test_matrix_with_an_empty_dimension_is_named_with_the_expected_shape(ep, arg, shape):
    """Before: a (1, 0) signal matrix was "has shape 0", without the argument's shape."""
    with pytest.raises(advrob.ShapeError) as info:
        _call_matrix(ep, arg, np.zeros(shape))
    err, fixing = info.value, ENTRY_POINTS.get(ep, (None, None, None, set()))[3]
    named = err.details["argument"]
    assert named == arg or arg in fixing, str(err)
    assert f"argument `{named}` has shape " in str(err) and "expected" in str(err) and err.details["expected"]
    if named == arg:
        assert err.details["got"] == str(shape) and str(shape) in str(err)


def test_batch_failure_keeps_its_own_details_and_adds_batch_index():
    """Before: errors="raise" overwrote details["index"] (a NonFiniteError's offending entry)
    with the problem's position; errors="return" gave no position."""
    stacks = {k: v.copy() for k, v in _STACK.items()}
    stacks["A"][1, 0, 1] = np.nan
    with pytest.raises(advrob.NonFiniteError) as single:
        advrob.dare(**{k: v[1] for k, v in stacks.items()})
    expected = {**single.value.details, "batch_index": 1}
    assert expected["index"] == (0, 1) and expected["argument"] == "A"
    with pytest.raises(advrob.NonFiniteError) as raised:
        advrob.dare_batch(**stacks)
    assert raised.value.details == expected
    assert advrob.dare_batch(**stacks, errors="return").errors[1].details == expected


def test_every_failure_of_a_design_or_study_job_has_its_batch_index():
    from advrob.batch import _study_jobs

    with pytest.raises(advrob.InvalidArgumentError) as single:
        advrob.robust_controller(SF, -1.0)
    failed = advrob.robust_design_batch(SF, [0.05, -1.0], errors="return")[1]
    assert failed.details == {**single.value.details, "batch_index": 1}, failed.details
    points = _study_jobs(SF, [0.05, 0.1], [[0.1], [0.1, -1.0]])
    assert points[1].adversarial[1].details == {"argument": "eps_eval", "batch_index": 1}


def test_stein_batch_keeps_the_offending_entry_and_adds_batch_index():
    """The JAX callback's batch of Stein equations overwrote details["index"] as dare_batch did."""
    pytest.importorskip("jax")
    from advrob.jax._callbacks import stein

    a, w = np.stack([0.5 * np.eye(2)] * 3), np.stack([np.eye(2)] * 3)
    w[2, 1, 0] = np.inf
    with pytest.raises(advrob.NonFiniteError) as info:
        stein(a, w)
    assert info.value.details["index"] == (1, 0) and info.value.details["batch_index"] == 2


@pytest.mark.parametrize("errors", ["raise", "return"])
def test_empty_dare_batch_has_the_shapes_of_a_non_empty_one(errors):
    """Before: x and gain of shape (0, 0, 0) whatever n and m."""
    n, m = 3, 2
    stacks = [np.zeros((k, *s)) for k in (0, 1) for s in ((n, n), (n, m), (n, n), (m, m))]
    out, one = advrob.dare_batch(*stacks[:4], errors=errors), advrob.dare_batch(*stacks[4:], errors="return")
    assert out.x.shape == (0, *one.x.shape[1:]) and out.gain.shape == (0, *one.gain.shape[1:])
    assert one.x.shape == (1, n, n) and one.gain.shape == (1, m, n)
    assert out.residual.shape == out.spectral_radius.shape == out.ok.shape == (0,) and out.errors == []


#: Batches of no jobs: an empty list of plants or budgets, the other one entry or empty too.
NO_JOBS = {
    "robust_design_batch([], eps)": lambda **k: advrob.robust_design_batch([], 0.1, eps_eval=0.1, **k),
    "robust_design_batch(plant, [])": lambda **k: advrob.robust_design_batch(SF, [], **k),
    "robust_design_batch([], [])": lambda **k: advrob.robust_design_batch([], [], eps_eval=[], **k),
    "study_batch([], eps)": lambda **k: advrob.study_batch([], 0.1, eps_eval=[0.1], **k),
    "study_batch(plant, [])": lambda **k: advrob.study_batch(SF, [], **k),
}


@pytest.mark.parametrize("which", NO_JOBS)
def test_batch_of_no_jobs_is_an_empty_list(which):
    """Before: with one plant, "`eps` has 0 entries but the batch has 1", with one budget the
    same of `plants`, while no plants and no budgets gave []."""
    assert NO_JOBS[which]() == [] and NO_JOBS[which](errors="return", threads=1) == []


@pytest.mark.parametrize("which", NO_JOBS)
def test_batch_of_no_jobs_still_checks_its_options(which):
    for option, value in [("threads", 0), ("errors", "ignore"), ("rel_tol", "1e-9")]:
        with pytest.raises(advrob.InvalidArgumentError) as info:
            NO_JOBS[which](**{option: value})
        assert info.value.details["argument"] == option, str(info.value)


@pytest.mark.parametrize("call, name", [
    (lambda: advrob.robust_design_batch([], "0.1"), "eps"),
    (lambda: advrob.study_batch([], True), "eps"),
    (lambda: advrob.robust_design_batch("integrator", []), "plants"),
    (lambda: advrob.robust_design_batch(SF, [], eps_eval="0.1"), "eps_eval"),
], ids=["eps-str", "eps-bool", "plants-str", "eps_eval-str"])
def test_single_entry_of_the_wrong_type_is_refused_also_for_no_jobs(call, name):
    """A single entry broadcast to no jobs is checked as it is for one job or more."""
    with pytest.raises(TypeError) as info:
        call()
    assert_type_error(info, name)
