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

from collections import Counter, defaultdict

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import advrob
from conftest import dare_residual, spectral_radius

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


@pytest.fixture(scope="module", autouse=True)
def report_tally(request):
    """Print the outcome counts per kind when the module is done."""
    yield
    capture = request.config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled():
        for kind, counts in sorted(TALLY.items()):
            print(f"\nproperties: kind={kind} cases={sum(counts.values())} {dict(sorted(counts.items()))}", end="")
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


def build_dare(kind, n, m, seed):
    """A DARE instance ``(A, B, Q, R)`` of the given kind."""
    rng = np.random.default_rng(seed)
    if kind == "well_conditioned":
        return with_radius(rng, n, 1.3), rng.standard_normal((n, m)), spd(rng, n), spd(rng, m)
    if kind == "ill_conditioned":
        v = orthogonal(rng, n) * 10.0 ** rng.uniform(-3, 3, n)
        a = v @ with_radius(rng, n, 1.1) @ np.linalg.inv(v)
        return a, rng.standard_normal((n, m)), spd(rng, n, 12.0), spd(rng, m, 10.0)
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
        res = dare_residual(A, B, Q, R, X)
    assert res <= RESIDUAL_TOL + 1e-13, f"independent residual {res:.3e}"
    K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A)
    rho = spectral_radius(A - B @ K)
    assert rho < 1.0, f"closed loop spectral radius {rho!r} (solver reported {sol.spectral_radius!r})"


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
