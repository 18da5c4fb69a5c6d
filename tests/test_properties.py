"""Property tests (hypothesis) over hard random problems through the Python API.

Every call either returns an answer that passes verification *here*, with numpy alone
(residual recomputed from the returned matrix, closed-loop eigenvalues, ``X >= 0``, the
adversary's block ``gamma^2 I - B1'PB1 > 0``), or raises a typed :class:`advrob.NoSolutionError`.
Input errors on valid input, a ``PanicException``, NaN in an answer: all fail.

Case kinds mirror the Rust property tests (``crates/riccati/tests/properties.rs``):
well-conditioned, ill-conditioned, nearly unstabilizable, marginally stable, badly scaled,
and gamma within 1e-9 of the smallest admissible level. The examples are derandomized (the
same cases on every run); the tally of outcomes per kind is printed at the end of the module
and each kind must have produced enough verified answers to mean something.
"""

from __future__ import annotations

import os
import time
from collections import Counter, defaultdict

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import advrob

from conftest import dare_residual, mp_dare_residual, spectral_radius

#: Examples per case kind.
EXAMPLES = 150

#: The fixed profile: same examples on every run and machine, no deadline, no example database.
CI = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)

#: DareOptions' default residual tolerance (the bar every returned solution met).
RESIDUAL_TOL = 1e-8

TALLY: dict[str, Counter] = defaultdict(Counter)

#: Seconds per robust_controller call in the budget kind, printed with the tallies.
TIMINGS: dict[str, list] = defaultdict(list)


def refusal_rate(counts, refused=lambda k: k != "verified"):
    """Fraction of the counted cases whose outcome name satisfies ``refused``."""
    total = sum(v for k, v in counts.items() if not k.startswith("info/"))
    return sum(v for k, v in counts.items() if refused(k) and not k.startswith("info/")) / max(total, 1)


def rho_mpmath(m):
    """Spectral radius at 60 digits (mpmath's QR on the exact float entries)."""
    m = np.atleast_2d(np.asarray(m, dtype=float))
    if m.shape == (1, 1):
        return abs(mpmath.mpf(float(m[0, 0])))
    with mpmath.workdps(60):
        ev = mpmath.eig(mpmath.matrix(np.asarray(m, dtype=float).tolist()), left=False, right=False)
        return max(abs(e) for e in ev)


@pytest.fixture(scope="module", autouse=True)
def report_tally(request):
    """Print the outcome counts per kind when the module is done."""
    yield
    capture = request.config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled():
        for kind, counts in sorted(TALLY.items()):
            print(f"\nproperties: kind={kind} cases={sum(counts.values())} {dict(sorted(counts.items()))}", end="")
            if "verified" in counts:
                print(f" refusal_rate={refusal_rate(counts):.3f}", end="")
        for kind, secs in sorted(TIMINGS.items()):
            print(f"\nproperties: timings {kind}: n={len(secs)} max={max(secs):.2f}s total={sum(secs):.2f}s", end="")
        print()


def outcome_of_error(err: Exception) -> str:
    """Name a typed numerical failure; anything else is a bug."""
    assert isinstance(err, advrob.NoSolutionError), f"valid input refused with {type(err).__name__}: {err}"
    return type(err).__name__


def orthogonal(rng, n):
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return q


def spd(rng, n, log_cond=0.0):
    """``U diag(10^u) U'`` with ``u`` in ``[-log_cond, 0]``; ``C'C + 1e-2 I`` when ``log_cond = 0``."""
    if log_cond == 0.0:
        c = rng.standard_normal((n, n))
        return c.T @ c + 1e-2 * np.eye(n)
    u = orthogonal(rng, n)
    d = 10.0 ** rng.uniform(-log_cond, 0.0, n)
    d[0] = 1.0
    return (u * d) @ u.T


def with_radius(rng, n, rho):
    a = rng.standard_normal((n, n))
    return a * (rho / spectral_radius(a))


def _mp_matrix(m):
    return mpmath.matrix(np.atleast_2d(m).tolist())


def _mp_orthogonal(rng, n):
    q, _ = mpmath.qr(_mp_matrix(rng.standard_normal((n, n))))
    return q


def _mp_powers_of_ten(exponents):
    return mpmath.diag([mpmath.power(10, mpmath.mpf(float(e))) for e in exponents])


def _mp_spd(rng, n, log_cond):
    """``spd(rng, n, log_cond)`` (``log_cond > 0``) at 50 digits, before rounding."""
    u = _mp_orthogonal(rng, n)
    d = _mp_powers_of_ten(rng.uniform(-log_cond, 0.0, n))
    d[0, 0] = mpmath.mpf(1)
    return u * d * u.T


def _rounded(m, symmetric=False):
    """The float64 matrix nearest ``m``; ``symmetric``: its upper triangle mirrored."""
    out = np.array(m.tolist(), dtype=float)
    return np.triu(out) + np.triu(out, 1).T if symmetric else out


def ill_conditioned(rng, n, m):
    """``A = V A0 V^-1`` with ``cond(V)`` up to ``1e6`` and ``rho(A0) = 1.1``, ``Q`` and ``R`` of
    condition up to ``1e12`` and ``1e10``: formed at 50 digits and rounded once.

    Every product, inverse, QR factorization and power is taken in mpmath, so the matrices are
    the same bits on every machine: formed in float64, they depended on the BLAS kernels the
    machine selects (AVX2 or AVX-512) at rounding level, and on data this ill-conditioned that
    moved the solution's attainable residual across the tolerance (two cases that solved at
    1.1e-9 and 7.1e-9 on one machine had no float64 answer within 1e-8 on another).
    """
    with mpmath.workdps(50):
        v = _mp_orthogonal(rng, n) * _mp_powers_of_ten(rng.uniform(-3, 3, n))
        a0 = _mp_matrix(rng.standard_normal((n, n)))
        rho = abs(a0[0, 0]) if n == 1 else max(abs(e) for e in mpmath.eig(a0, left=False, right=False))
        a = v * (a0 * (mpmath.mpf("1.1") / rho)) * mpmath.inverse(v)
        b = rng.standard_normal((n, m))
        return _rounded(a), b, _rounded(_mp_spd(rng, n, 12.0), True), _rounded(_mp_spd(rng, m, 10.0), True)


def build_dare(kind, n, m, seed):
    """A DARE instance ``(A, B, Q, R)`` of the given kind."""
    rng = np.random.default_rng(seed)
    if kind == "well_conditioned":
        return with_radius(rng, n, 1.3), rng.standard_normal((n, m)), spd(rng, n), spd(rng, m)
    if kind == "ill_conditioned":
        return ill_conditioned(rng, n, m)
    if kind == "nearly_unstabilizable":
        a = with_radius(rng, n, 0.7)
        a[0, :] = 0.0
        a[0, 0] = 1.0 + 10.0 ** rng.uniform(-6, 0)
        b = rng.standard_normal((n, m))
        b[0, :] *= 10.0 ** rng.uniform(-12, -2)
        t = orthogonal(rng, n)
        return t.T @ a @ t, t.T @ b, np.eye(n), spd(rng, m)
    if kind == "marginally_stable":
        a = np.zeros((n, n))
        i = 0
        while i < n:
            off = [0.0, 10.0 ** rng.uniform(-12, -3), -(10.0 ** rng.uniform(-12, -3))][rng.integers(3)]
            rho = 1.0 + off
            if i + 1 < n:
                th = rng.uniform(0, np.pi)
                a[i:i + 2, i:i + 2] = rho * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
                i += 2
            else:
                a[i, i] = rho if rng.random() < 0.5 else -rho
                i += 1
        t = orthogonal(rng, n)
        c = rng.standard_normal((1, n))
        if rng.random() < 0.3:
            c[0, : min(n, 2)] = 0.0  # the first block unobservable in the cost
        c = c @ t
        return t.T @ a @ t, rng.standard_normal((n, m)), c.T @ c, spd(rng, m)
    if kind == "badly_scaled":
        d = 10.0 ** rng.uniform(-4, 4, n)
        a = (with_radius(rng, n, 1.2) * d) / d[:, None]
        b = (rng.standard_normal((n, m)) * 10.0 ** rng.uniform(-3, 3, m)) / d[:, None]
        qs = 10.0 ** rng.uniform(-4, 4, n)
        q = spd(rng, n) * qs * qs[:, None]
        r = spd(rng, m) * 10.0 ** rng.uniform(-8, 8)
        return a, b, (q + q.T) / 2, r
    raise AssertionError(kind)


def verify_dare(A, B, Q, R, sol):
    """Independent checks of a returned solution, from ``sol.x`` alone."""
    X = sol.x
    assert X.shape == A.shape and np.all(np.isfinite(X))
    assert np.array_equal(X, X.T)
    if np.linalg.norm(X) == 0.0 and np.linalg.norm(Q) == 0.0:
        res = 0.0  # X = 0 solves the equation exactly when Q = 0
    else:
        # At 60 digits: on ill-conditioned data a float64 evaluation errs by up to 1e-8 either way.
        res = mp_dare_residual(A, B, Q, R, X)
    assert res <= RESIDUAL_TOL + 1e-13, f"independent residual {res:.3e}"
    K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A)
    rho = spectral_radius(A - B @ K)
    assert rho < 1.0, f"closed loop spectral radius {rho!r} (solver reported {sol.spectral_radius!r})"


#: Largest accepted fraction of refusals (typed errors) per kind: on these kinds a stabilizing
#: solution exists (see the Rust twin, ``crates/riccati/tests/properties.rs``, for why per kind),
#: so the cap is what a correct solver achieves, a little above the rate measured with
#: ``.venv/bin/python -m pytest tests/test_properties.py -q -s`` (150 derandomized examples).
#: ill_conditioned: measured 32/150 (0.213), but scipy solves (residual <= 1e-8, loop >= 1e-6
#: inside by mpmath) 52 of 71 refused cases in 300 seeds and fails on 19 (0.063): solver failures,
#: so the cap is the reference rate and the test fails until fixed. nearly_unstabilizable:
#: measured 57/150 (0.380), at the edge of stabilizability (scipy fails on 152 of 167 refusals).
#: marginally_stable: 20/150 (0.133), every refusal scipy solves is < 1e-6 from the circle.
#: badly_scaled: 0/150; scipy fails on 3 of 300 (0.01).
MAX_REFUSED = {"well_conditioned": 0.0,
               "ill_conditioned": 0.07,
               "nearly_unstabilizable": 0.42,
               "marginally_stable": 0.15,
               "badly_scaled": 0.01}

#: ill_conditioned was a strict xfail at 0.073 (11/150) against the cap 0.07: the float64
#: residual's rounding reached the tolerance (one X measured 1.36e-7, 3.5e-9 at 50 digits), so
#: good candidates were refused and Newton steps chased noise. With the residual measured in
#: double-double where that rounding could matter, and up to 6 Newton steps, it is 0.047 (7/150),
#: measured with ``pytest tests/test_properties.py -q -s``; scipy solves 3 of the 7.
#: Since the kind's matrices are formed at 50 digits (the same bits on every machine; in float64
#: they followed the BLAS kernels the machine selects): 6/150 (0.040) in the
#: suite as ``./test.sh`` runs it (``pytest tests -q``), and scipy solves 3 of the 6 (50-digit
#: residual <= 1e-8, loop >= 1e-6 inside). Hypothesis's examples here depend on what ran
#: before them in the process: this module alone draws other cases, 5/150 refused there.
KINDS = ["well_conditioned", "ill_conditioned", "nearly_unstabilizable", "marginally_stable", "badly_scaled"]
#: Fraction of examples that must come back verified for the kind to have been exercised.
MIN_VERIFIED = {"well_conditioned": 1.0, "ill_conditioned": 0.25, "nearly_unstabilizable": 0.25,
                "marginally_stable": 0.25, "badly_scaled": 0.25}


@pytest.mark.parametrize("kind", KINDS)
def test_dare_verified_or_typed(kind):
    counts = TALLY[f"dare/{kind}"]

    @CI
    @given(n=st.integers(1, 5), m=st.integers(1, 3), seed=st.integers(0, 2**63 - 1))
    def prop(n, m, seed):
        A, B, Q, R = build_dare(kind, n, m, seed)
        copies = [x.copy() for x in (A, B, Q, R)]
        try:
            sol = advrob.dare(A, B, Q, R)
        except advrob.AdvrobError as err:
            counts[outcome_of_error(err)] += 1
        else:
            verify_dare(A, B, Q, R, sol)
            counts["verified"] += 1
        assert all(np.array_equal(x, c) for x, c in zip((A, B, Q, R), copies)), "input modified"

    prop()
    assert counts["verified"] >= MIN_VERIFIED[kind] * EXAMPLES, dict(counts)
    rate = refusal_rate(counts)
    print(f"\nproperties: kind=dare/{kind} refusal_rate={rate:.3f}")
    assert rate <= MAX_REFUSED[kind], f"refusal rate {rate:.3f} above the cap {MAX_REFUSED[kind]}: {dict(counts)}"


def random_state_feedback(n, nd, nu, seed):
    rng = np.random.default_rng(seed)
    A = with_radius(rng, n, rng.uniform(0.5, 1.5))
    B1 = rng.standard_normal((n, nd)) * 10.0 ** rng.uniform(-1, 1)
    B2 = rng.standard_normal((n, nu))
    return advrob.Plant.state_feedback(A, np.eye(n), B1, B2, spd(rng, n), spd(rng, nu))


def verify_lemma1(plant, lem, gamma):
    """Saddle point of Lemma 1 at ``gamma``, checked with numpy."""
    m = plant.matrices()
    nd = plant.nd
    B = np.hstack([m["B1"], m["B2"]])
    Q = m["C1"].T @ m["C1"]
    R = np.block([[-gamma**2 * np.eye(nd), np.zeros((nd, plant.nu))],
                  [np.zeros((plant.nu, nd)), m["D12"].T @ m["D12"]]])
    P = lem.P
    assert np.all(np.isfinite(P)) and np.array_equal(P, P.T)
    res = dare_residual(m["A"], B, Q, R, P)
    assert res <= RESIDUAL_TOL + 1e-13, f"independent residual {res:.3e}"
    eig_p = np.linalg.eigvalsh(P)
    assert eig_p[0] >= -1e3 * np.finfo(float).eps * max(abs(eig_p[-1]), 1.0), f"P not >= 0: {eig_p[0]:.3e}"
    phi = gamma**2 * np.eye(nd) - m["B1"].T @ P @ m["B1"]
    assert np.linalg.eigvalsh(phi)[0] > 0.0, "gamma^2 I - B1'PB1 not > 0"
    rho = spectral_radius(m["A"] + m["B1"] @ lem.E + m["B2"] @ lem.F)
    assert rho < 1.0, f"game closed loop spectral radius {rho!r}"


@CI
@given(n=st.integers(1, 4), nd=st.integers(1, 2), nu=st.integers(1, 2), seed=st.integers(0, 2**63 - 1),
       delta=st.floats(-1e-9, 1e-9))
def test_lemma1_within_1e_9_of_gamma_min(n, nd, nu, seed, delta):
    counts = TALLY["lemma1/gamma_near_min"]
    plant = random_state_feedback(n, nd, nu, seed)
    try:
        gmin = advrob.gamma_min(plant, rel_tol=1e-12)
    except advrob.AdvrobError as err:
        counts[f"gamma_min/{outcome_of_error(err)}"] += 1
        return
    verify_lemma1(plant, advrob.lemma1(plant, gmin), gmin)
    counts["verified_at_gamma_min"] += 1
    gamma = gmin * (1.0 + delta)
    # Within the bisection's own 1e-12 the level is "at" gamma_min; "below" is genuinely under it.
    side = "at" if abs(delta) <= 1e-12 else "above" if delta > 0 else "below"
    try:
        lem = advrob.lemma1(plant, gamma)
    except advrob.AdvrobError as err:
        counts[f"{side}/{outcome_of_error(err)}"] += 1
    else:
        verify_lemma1(plant, lem, gamma)
        counts[f"{side}/verified"] += 1


def test_lemma1_near_gamma_min_was_exercised():
    """Runs after the property (file order): enough answers above the level were verified."""
    counts = TALLY["lemma1/gamma_near_min"]
    if not counts:
        pytest.skip("the property test did not run in this session")
    assert counts["verified_at_gamma_min"] >= EXAMPLES // 2, dict(counts)
    assert counts["above/verified"] >= EXAMPLES // 8, dict(counts)
    # gamma_min is the smallest level the solver accepted: a level above it is refused only if
    # acceptance is not monotone in gamma. Measured: 0 of 73.
    above = {k: v for k, v in counts.items() if k.startswith("above/")}
    rate = refusal_rate(above, lambda k: k != "above/verified")
    print(f"\nproperties: kind=lemma1/gamma_near_min above_refusal_rate={rate:.3f}")
    assert rate <= 0.0, dict(counts)


@CI
@given(n=st.integers(1, 3), seed=st.integers(0, 2**63 - 1), eps=st.floats(1e-4, 10.0))
def test_robust_controller_meets_its_budget(n, seed, eps):
    """Algorithm 2 on random state-feedback plants: the design's power is at most eps, checked by
    re-evaluating the returned controller (soft cost at its level) through the evaluation API."""
    counts = TALLY["robust_controller/state_feedback"]
    plant = random_state_feedback(n, 1, 1, seed)
    try:
        d = advrob.robust_controller(plant, eps)
    except advrob.AdvrobError as err:
        counts[outcome_of_error(err)] += 1
        return
    assert np.isfinite(d.gamma) and d.gamma > 0
    sc = advrob.soft_cost(plant, d.controller, d.gamma)
    assert sc.power <= eps * (1 + 1e-6), (sc.power, eps)
    m = plant.matrices()
    acl = m["A"] + m["B2"] @ d.controller.D
    assert spectral_radius(acl) < 1.0
    counts["verified"] += 1


def test_robust_controller_budget_was_exercised():
    """Runs after the property (file order): the random state-feedback plants have a design for
    every budget (Algorithm 2 falls back to the smallest feasible level), so refusals are
    failures. Measured: 0/150."""
    counts = TALLY["robust_controller/state_feedback"]
    if not counts:
        pytest.skip("the property test did not run in this session")
    rate = refusal_rate(counts)
    print(f"\nproperties: kind=robust_controller/state_feedback refusal_rate={rate:.3f}")
    assert rate <= 0.0, dict(counts)


# ---------------------------------------------------------------------------------------------
# Kinds added for "Verified means verified". Independent checks: mpmath at 60 digits, LAPACK's
# eigenvalues (numpy balances), closed forms; never the routine under test.
# ---------------------------------------------------------------------------------------------

#: Examples per new kind (mpmath's 60-digit eigenvalues keep these slower than the others).
NEW_EXAMPLES = 60
CI_NEW = settings(CI, max_examples=NEW_EXAMPLES)


#: Cases of the power-of-two kind whose decision differed from the unscaled problem's.
MISMATCHES: list = []


def unobservable_near_circle(rng, n, m, delta, outside):
    """A harmless DARE with one mode at distance ``delta`` inside or outside the circle that ``Q``
    does not see: ``A = [[lam, a12], [0, A1]]``, ``Q = blkdiag(0, Q1)``, random ``B``, ``R > 0``.
    A stabilizing solution exists; its loop is within about ``delta`` of the circle."""
    lam = (1.0 + delta if outside else 1.0 - delta) * (1.0 if rng.random() < 0.5 else -1.0)
    A = np.zeros((n, n))
    A[0, 0] = lam
    A[0, 1:] = rng.standard_normal(n - 1)
    A[1:, 1:] = with_radius(rng, n - 1, rng.uniform(0.3, 1.2))
    Q = np.zeros((n, n))
    Q[1:, 1:] = spd(rng, n - 1)
    return A, rng.standard_normal((n, m)), Q, spd(rng, m)


@pytest.mark.parametrize("_kind", ["power_of_two_scaled_unobservable_mode"])
def test_dare_power_of_two_scaling_with_unobservable_mode(_kind):
    """``D^-1 A D``, ``D^-1 B``, ``D Q D`` with ``D = diag(2^k)``, ``|k| <= 30`` (exact): a
    returned gain's loop is stable by mpmath at 60 digits, and the decision is the unscaled
    problem's."""
    counts = TALLY["dare/power_of_two_scaled_unobservable_mode"]

    @CI_NEW
    @given(n=st.integers(2, 5), m=st.integers(1, 2), seed=st.integers(0, 2**63 - 1),
           log_delta=st.floats(-10, -3), outside=st.booleans())
    def prop(n, m, seed, log_delta, outside):
        rng = np.random.default_rng(seed)
        A, B, Q, R = unobservable_near_circle(rng, n, m, 10.0**log_delta, outside)
        d = 2.0 ** rng.integers(-30, 31, n).astype(float)
        As, Bs, Qs = A * d / d[:, None], B / d[:, None], Q * d * d[:, None]
        decade = f"1e{int(np.floor(log_delta))}"
        side = "outside" if outside else "inside"
        try:
            base = advrob.dare(A, B, Q, R)
        except advrob.AdvrobError as err:
            outcome_of_error(err)
            base = None
        try:
            sol = advrob.dare(As, Bs, Qs, R)
        except advrob.AdvrobError as err:
            counts[f"refused/{side}/{decade}"] += 1
            outcome_of_error(err)
            if base is not None:
                counts["info/mismatch/scaled_refused_unscaled_solved"] += 1
                MISMATCHES.append((n, m, seed, log_delta, outside))
            return
        X = sol.x
        assert np.all(np.isfinite(X)) and np.array_equal(X, X.T)
        assert dare_residual(As, Bs, Qs, R, X) <= RESIDUAL_TOL + 1e-13
        K = np.linalg.solve(Bs.T @ X @ Bs + R, Bs.T @ X @ As)
        acl = As - Bs @ K
        true = rho_mpmath(acl)
        assert true < 1, f"returned loop has rho {true} at 60 digits (solver said {sol.spectral_radius}); seed {seed}"
        if (spectral_radius(acl) < 1) != (true < 1):
            counts["info/lapack_disagrees_with_mpmath"] += 1
        if base is None:
            counts["info/mismatch/scaled_solved_unscaled_refused"] += 1
            MISMATCHES.append((n, m, seed, log_delta, outside))
        counts["verified"] += 1

    prop()
    rate = refusal_rate(counts)
    print(f"\nproperties: kind=dare/power_of_two_scaled_unobservable_mode refusal_rate={rate:.3f} "
          f"mismatches={MISMATCHES[:3]}")
    # Measured: 21/60 refused (0.350), all within 1e-8 outside the circle, no mismatch (before the
    # solver ran in balanced units: 33/68, 0.483, 8 of them solved unscaled); the unscaled rate
    # (25/68 = 0.37 when the cap was set) is what a scaling-invariant solver achieves.
    assert rate <= 0.40, dict(counts)
    # The scaled problem is exactly similar to the unscaled one: same decision, always.
    assert not MISMATCHES, f"the decision depends on the power-of-two scaling (n, m, seed, log_delta, outside): {MISMATCHES}"


def closed_form_norm_system(rng, n, kmax=20):
    """Modes ``x+ = a x + b d``, ``z = c x`` with ``a = +-(1 - 2^-k)``, ``b, c`` powers of two: the
    H-infinity norm is ``max |b c| / (1 - |a|)``, a power of two (``gamma^2`` exact); for
    ``n = 2, 4`` mixed by an exact Hadamard similarity. Returns ``A, B1, C'C, norm, modes``."""
    a = (1.0 - 2.0 ** -rng.integers(1, kmax + 1, n).astype(float)) * rng.choice([-1.0, 1.0], n)
    b = 2.0 ** rng.integers(-3, 4, n).astype(float)
    c = 2.0 ** rng.integers(-3, 4, n).astype(float)
    norm = float(np.max(b * c / (1.0 - np.abs(a))))
    A, B1, C = np.diag(a), np.diag(b), np.diag(c)
    if n > 1 and rng.random() < 0.7:
        h = np.array([[1.0, 1.0], [1.0, -1.0]])
        h = h if n == 2 else np.kron(h, h)
        A, B1, C = h @ A @ h / n, h @ B1 / n, C @ h
    return A, B1, C.T @ C, norm, list(zip(a, b * c))


def scalar_game_gap(a, bc, gamma):
    """``1 - |a_cl|`` of one mode's game loop at ``gamma``, from the scalar closed form."""
    g2 = (gamma / bc) ** 2
    p = (1.0 - a * a) * g2 + 1.0
    x = 2.0 * g2 / (p + np.sqrt(max(p * p - 4.0 * g2, 0.0)))
    return 1.0 - abs(a * g2 / (g2 - x))


#: Games solvable beyond the solver's documented margin that were refused: (n, seed, gap).
GAME_FAULTS: list = []

#: riccati::dare::GAME_MARGIN (1e-7, the QZ path's on-circle band): the solver refuses a game loop
#: that close to the circle.
GAME_MARGIN = 1e-7


@CI_NEW
@given(n=st.sampled_from([1, 2, 4]), seed=st.integers(0, 2**63 - 1))
def test_game_dare_at_closed_form_hinf_norm(n, seed):
    """At gamma = the norm no stabilizing solution exists: a typed error. At norm (1 + 1e-6) one
    does; it must be returned unless the closed form puts its loop within 2 GAME_MARGIN of the
    circle (the solver's documented refusal zone, tallied)."""
    counts = TALLY["game_dare/at_closed_form_norm"]
    rng = np.random.default_rng(seed)
    A, B1, Q, norm, modes = closed_form_norm_system(rng, n)
    eye = np.eye(n)
    with pytest.raises(advrob.NoSolutionError):
        advrob.dare(A, B1, Q, -norm**2 * eye, maximizer_inputs=n)
    counts["at_norm/refused"] += 1
    gamma = norm * (1 + 1e-6)
    gap = min(scalar_game_gap(a, bc, gamma) for a, bc in modes)
    R = -gamma**2 * eye
    try:
        sol = advrob.dare(A, B1, Q, R, maximizer_inputs=n)
    except advrob.AdvrobError as err:
        outcome_of_error(err)
        if gap < 2 * GAME_MARGIN:
            counts["above/refused_within_2_game_margins"] += 1
        else:
            counts[f"above/refused_gap_1e{int(np.floor(np.log10(gap)))}"] += 1
            GAME_FAULTS.append((n, seed, gap))
        return
    X = sol.x
    assert dare_residual(A, B1, Q, R, X) <= RESIDUAL_TOL + 1e-13
    ev = np.linalg.eigvalsh(X)
    assert ev[0] >= -1e3 * np.finfo(float).eps * max(abs(ev[-1]), 1.0)
    assert np.linalg.eigvalsh(gamma**2 * eye - B1.T @ X @ B1)[0] > 0
    K = np.linalg.solve(B1.T @ X @ B1 + R, B1.T @ X @ A)
    rho = float(rho_mpmath(A - B1 @ K))
    assert rho < 1 and abs(1 - rho - gap) <= 1e-3 * gap, (rho, gap)
    counts["above/verified"] += 1


#: Budgets for Algorithm 2 on the integrator examples, up to 1e100: a verified design or a typed
#: error, within seconds (never a hang).
BUDGETS = [1e-3, 1.0, 1e6, 1e20, 1e50, 1e100]


#: Output feedback at eps >= 1e20 takes 64-84 s per call on the 2-core CI machine (34 designs,
#: each ~2.5 s near the smallest feasible level; measured with ADVROB_SLOW=1): run only on request.
SLOW = os.environ.get("ADVROB_SLOW") == "1"
BUDGET_CASES = [(s, e) for s in ("state_feedback", "output_feedback", "state_prediction") for e in BUDGETS
                if SLOW or s != "output_feedback" or e <= 1e6]


@pytest.mark.parametrize("setting, eps", BUDGET_CASES)
def test_robust_controller_huge_budgets(setting, eps):
    counts = TALLY[f"robust_controller/integrator_budgets/{setting}"]
    plant = advrob.examples.integrator(setting)
    t0 = time.perf_counter()
    try:
        d = advrob.robust_controller(plant, eps)
    except advrob.AdvrobError as err:
        TIMINGS[f"robust_controller/{setting}"].append(time.perf_counter() - t0)
        counts[f"eps=1e{int(np.log10(eps))}/{outcome_of_error(err)}"] += 1
        return
    secs = time.perf_counter() - t0
    TIMINGS[f"robust_controller/{setting}"].append(secs)
    assert secs < 30, f"robust_controller took {secs:.1f} s at eps = {eps}"
    assert np.isfinite(d.gamma) and d.gamma > 0 and np.isfinite(d.power)
    sc = advrob.soft_cost(plant, d.controller, d.gamma)
    assert sc.power <= eps * (1 + 1e-6), (sc.power, eps)
    m, k = plant.matrices(), d.controller
    # Closed loop of plant and controller, formed here: [[A + B2 Dk C2, B2 Ck], [Bk C2, Ak]].
    top = np.hstack([m["A"] + m["B2"] @ k.D @ m["C2"], m["B2"] @ k.C])
    bottom = np.hstack([k.B @ m["C2"], k.A])
    acl = np.vstack([top, bottom])
    assert rho_mpmath(acl) < 1
    counts["verified"] += 1


def near_unit_block(rng):
    """``F = [[f11, 2^p], [X 2^-p, f22]]`` (entries on the ``2^-52`` grid) with one eigenvalue
    within about 1e-14 of +-1 and the other in (-0.9, 0.9); ``|f11 - f22|`` large against the
    balanced off-diagonal makes it non-normal. The same construction as the Rust kind."""
    grid = lambda x: np.round(x * 2.0**52) / 2.0**52  # noqa: E731
    lam2 = rng.uniform(-0.9, 0.9)
    h = rng.uniform(0.25, 1.0)
    delta = 10.0 ** rng.uniform(-16.5, -14.0) * rng.choice([-1.0, 1.0])
    f11 = grid(1.0 + h)
    f22 = grid(1.0 - delta + lam2 - f11)
    l2 = f11 + f22 - (1.0 - delta)
    x = grid((1.0 - f11) * (1.0 - f22) - delta * (1.0 - l2))
    p = int(rng.integers(-30, 31))
    F = np.array([[f11, 2.0**p], [x * 2.0**-p, f22]])
    return F if rng.random() < 0.5 else -F


@CI
@given(n=st.integers(2, 5), seed=st.integers(0, 2**63 - 1))
def test_dlyap_non_normal_within_1e_14_of_the_circle(n, seed):
    """``A = [[F, N], [0, U]]``, ``N`` up to 1e6, ``||U||_inf <= 0.9``: the exact spectral radius
    (mpmath, 60 digits) is within about 1e-14 of one. Every ``A`` with true rho >= 1 must be
    refused; refused stable ones are counted."""
    counts = TALLY["dlyap/non_normal_within_1e-14"]
    rng = np.random.default_rng(seed)
    F = near_unit_block(rng)
    k = n - 2
    N = rng.standard_normal((2, k)) * 10.0 ** rng.uniform(0, 6)
    U = rng.standard_normal((k, k))
    if k:
        U *= rng.uniform(0.1, 0.9) / np.abs(U).sum(axis=1).max()
    A = np.block([[F, N], [np.zeros((k, 2)), U]])
    true = rho_mpmath(A)
    stable = true < 1
    near = "within_1e-14" if abs(true - 1) <= 1e-14 else "beyond_1e-14"
    truth = "stable" if stable else "unstable"
    try:
        X = advrob.dlyap(A, np.eye(n))
    except advrob.AdvrobError as err:
        outcome_of_error(err)
        counts[f"{truth}/refused/{near}"] += 1
        return
    assert stable, f"dlyap solved A with true rho = {mpmath.nstr(true, 20)} >= 1 (seed {seed}): A = {A.tolist()}"
    axa = A @ X @ A.T
    res = np.linalg.norm(axa + np.eye(n) - X) / (np.linalg.norm(axa) + np.linalg.norm(np.eye(n)) + np.linalg.norm(X))
    assert res <= 1e-9 + 1e-13, res
    counts[f"{truth}/solved/{near}"] += 1


def test_dlyap_non_normal_was_exercised():
    counts = TALLY["dlyap/non_normal_within_1e-14"]
    if not counts:
        pytest.skip("the property test did not run in this session")
    stable = sum(v for k, v in counts.items() if k.startswith("stable/"))
    refused = sum(v for k, v in counts.items() if k.startswith("stable/refused"))
    print(f"\nproperties: kind=dlyap/non_normal_within_1e-14 stable={stable} stable_refused={refused} "
          f"rate={refused / max(stable, 1):.3f}")
    assert any(k.startswith("unstable/") for k in counts) and stable > 0, dict(counts)


def test_game_dare_at_closed_form_hinf_norm_was_exercised():
    """Runs after the property: a game whose closed-form loop is at least 2 GAME_MARGIN inside the
    circle is refused only by a solver fault (strict: none)."""
    counts = TALLY["game_dare/at_closed_form_norm"]
    if not counts:
        pytest.skip("the property test did not run in this session")
    above = {k: v for k, v in counts.items() if k.startswith("above/")}
    print(f"\nproperties: kind=game_dare/at_closed_form_norm above_refusal_rate="
          f"{refusal_rate(above, lambda k: k != 'above/verified'):.3f} outside_margin_faults={GAME_FAULTS}")
    assert counts["above/verified"] > 0
    assert not GAME_FAULTS, f"refused beyond the margin (n, seed, closed-form gap): {GAME_FAULTS}"
