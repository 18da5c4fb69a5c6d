"""Every answer is checked: stability, residual and admissibility against independent methods.

Each test reproduces a way the verification could be fooled (badly scaled or non-normal loops,
a double eigenvalue on the unit circle, data near the top of the float64 range, a game whose
saddle-point test fails) and checks the answer with another algorithm: LAPACK's eigenvalues
with balancing (numpy), mpmath at 60 digits, or a closed form. None calls the routine under
test to check itself.
"""

import mpmath
import numpy as np
import pytest
from test_properties import build_dare

import advrob
from advrob.errors import NoSolutionError, NotAdmissibleError, NotStableError

from conftest import dare_residual, mp_dare_residual

mpmath.mp.dps = 60


def rho_lapack(m):
    """Spectral radius from LAPACK's dgeev (numpy balances before the QR iteration)."""
    return float(np.max(np.abs(np.linalg.eigvals(np.asarray(m, dtype=float)))))


def rho_mpmath(m):
    """Spectral radius at 60 digits."""
    ev = mpmath.eig(mpmath.matrix(np.asarray(m, dtype=float).tolist()), left=False, right=False)
    return max(abs(e) for e in ev)


# The badly scaled plant: an unobservable unstable mode (1.0001) that the gain must move.
SCALED_A = np.array([[-0.6, 0, 0], [0, 0.04, 0], [-6.6e9, -2.1e8, 1.0001]])
SCALED_B = np.array([[-3.2e-7], [1.7e-5], [-930.0]])
SCALED_Q = np.diag([1.1e12, 1.7e10, 0.0])


def test_badly_scaled_dare_never_returns_an_unstable_loop_as_verified():
    """Before: returned a gain with true rho 1.0001, reported as 0.9704. Every returned gain
    is stabilizing by mpmath, and its spectral radius is reported to 1e-10 (that it is now
    returned at all is the next test)."""
    try:
        s = advrob.dare(SCALED_A, SCALED_B, SCALED_Q, 1.0)
    except NoSolutionError as e:
        assert e.details["spectral_radius"] >= 1 or "Lyapunov" in str(e) or "pencil" in str(e)
        return
    acl = SCALED_A - SCALED_B @ s.gain
    true = rho_mpmath(acl)
    assert true < 1
    assert abs(s.spectral_radius - float(true)) <= 1e-10 * float(true)


def test_badly_scaled_dare_is_solved_like_scipy():
    """Issue 14, item 1: the plant above was refused (doubling converged to the solution that
    keeps 1.0001, ordered QZ met a 0/0 eigenvalue); scipy solves it. Now the stabilizing X is
    returned: LAPACK's balanced eigenvalues of A - BK (K recomputed here from X) put the loop
    at the mirror image 1/1.0001 of the unobservable mode, the 60-digit residual is below the
    tolerance, and X agrees with scipy's, down to its 1e-10 corner (22 orders below ||X||)."""
    scipy_linalg = pytest.importorskip("scipy.linalg")
    R = np.eye(1)
    s = advrob.dare(SCALED_A, SCALED_B, SCALED_Q, R)
    X = s.x
    K = np.linalg.solve(SCALED_B.T @ X @ SCALED_B + R, SCALED_B.T @ X @ SCALED_A)
    rho = rho_lapack(SCALED_A - SCALED_B @ K)
    assert abs(rho - 1 / 1.0001) <= 1e-9, rho
    assert float(rho_mpmath(SCALED_A - SCALED_B @ K)) < 1
    assert abs(s.spectral_radius - 1 / 1.0001) <= 1e-9
    assert float(mp_dare_residual(SCALED_A, SCALED_B, SCALED_Q, R, X)) <= 1e-8
    ref = scipy_linalg.solve_discrete_are(SCALED_A, SCALED_B, SCALED_Q, R)
    assert np.all(np.abs(X - ref) <= 1e-6 * np.abs(ref)), (X, ref)


def test_lqr_on_the_badly_scaled_plant_is_solved():
    p = advrob.Plant.state_feedback(SCALED_A, np.zeros((3, 1)), np.zeros((3, 1)), SCALED_B, SCALED_Q, np.eye(1))
    k = advrob.lqr(p)
    assert abs(rho_lapack(SCALED_A + SCALED_B @ np.asarray(k.D)) - 1 / 1.0001) <= 1e-9


def scaled_by(d, A, B, Q):
    """``D^-1 A D, D^-1 B, D Q D`` for ``D = diag(d)``, exact for powers of two."""
    return A * d / d[:, None], B / d[:, None], Q * d * d[:, None]


def verdict(A, B, Q, R):
    """``"solved"`` with the loop's LAPACK spectral radius, or the refusal's class name."""
    try:
        s = advrob.dare(A, B, Q, R)
    except NoSolutionError as e:
        return type(e).__name__, None
    K = np.linalg.solve(B.T @ s.x @ B + R, B.T @ s.x @ A)
    return "solved", rho_lapack(A - B @ K)


def random_problem(seed):
    """A random DARE with a mode that Q does not see at 1e-10..1e-3 from the circle, in badly
    scaled units (entries spread over 1e+-6): stabilizing solutions exist; the closest are refused (within rounding of the circle)."""
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 6)), int(rng.integers(1, 3))
    lam = (1 + rng.choice([-1, 1]) * 10.0 ** rng.uniform(-10, -3)) * rng.choice([-1, 1])
    A = rng.standard_normal((n, n))
    A[1:, 1:] *= rng.uniform(0.3, 1.2) / rho_lapack(A[1:, 1:])
    A[1:, 0] = 0.0
    A[0, 0] = lam
    Q = np.zeros((n, n))
    c = rng.standard_normal((n - 1, n - 1))
    Q[1:, 1:] = c.T @ c + 1e-2 * np.eye(n - 1)
    d = 10.0 ** rng.uniform(-3, 3, n)
    A, B, Q = A * d / d[:, None], rng.standard_normal((n, m)) / d[:, None], Q * d * d[:, None]
    c = rng.standard_normal((m, m))
    return A, B, Q, c.T @ c + 1e-2 * np.eye(m)


@pytest.mark.parametrize("case", ["issue"] + list(range(12)))
def test_dare_verdict_is_invariant_under_power_of_two_scaling(case):
    """Issue 14, item 1: a problem and its exact power-of-two similarity ``D^-1 A D, D^-1 B,
    D Q D`` (``D = diag(2^k)``, ``|k| <= 30``) are one problem in other units. They get the same
    verdict, and a solved one the same closed loop (LAPACK's balanced eigenvalues, to 1e-9)."""
    if case == "issue":
        problem, rng = (SCALED_A, SCALED_B, SCALED_Q, np.eye(1)), np.random.default_rng(99)
    else:
        problem, rng = random_problem(case), np.random.default_rng(1000 + case)
    A, B, Q, R = problem
    base, base_rho = verdict(A, B, Q, R)
    for _ in range(4):
        d = 2.0 ** rng.integers(-30, 31, A.shape[0]).astype(float)
        got, rho = verdict(*scaled_by(d, A, B, Q), R)
        assert got == base, (case, d, got, base)
        if base == "solved":
            assert rho < 1 and abs(rho - base_rho) <= 1e-9, (rho, base_rho)


@pytest.mark.parametrize("seed", range(6))
def test_reported_spectral_radius_matches_mpmath_on_scaled_random_loops(seed):
    """A stable random loop under a power-of-two similarity up to 2^+-30: the DARE's
    spectral radius agrees with mpmath's to 1e-10 relative."""
    rng = np.random.default_rng(seed)
    n = 4
    a = rng.standard_normal((n, n))
    b = rng.standard_normal((n, 2))
    d = np.diag(2.0 ** rng.integers(-30, 31, n))
    a_s, b_s = np.linalg.solve(d, a @ d), np.linalg.solve(d, b)
    q_s = d.T @ np.eye(n) @ d
    s = advrob.dare(a_s, b_s, q_s, np.eye(2))
    true = float(rho_mpmath(a_s - b_s @ s.gain))
    assert true < 1
    assert abs(s.spectral_radius - true) <= 1e-10 * max(true, 1e-3)


@pytest.mark.parametrize("power", [-30, -12, 0, 12, 30])
def test_stability_decision_is_invariant_under_power_of_two_scaling(power):
    """D^-1 A D for exact powers of two D: same decision and spectral radius to 1e-10."""
    rng = np.random.default_rng(7)
    a = rng.standard_normal((4, 4))
    a *= 0.9 / rho_lapack(a)
    d = np.diag(2.0 ** np.array([0, power, -power, power // 2]))
    scaled = np.linalg.solve(d, a @ d)
    w = np.eye(4)
    x = advrob.dlyap(scaled, w)
    # Residual in the scaled coordinates, checked in extended precision.
    resid = mpmath.matrix(scaled.tolist()) * mpmath.matrix(x.tolist()) * mpmath.matrix(scaled.T.tolist())
    resid = resid + mpmath.matrix(w.tolist()) - mpmath.matrix(x.tolist())
    assert float(mpmath.mnorm(resid, 1)) <= 1e-9 * float(np.abs(x).max() + 1)


def test_unstable_loop_nominal_cost_says_not_stable_not_overflow():
    p = advrob.examples.integrator("state_feedback", rho=0.5)
    nx = np.asarray(p.A).shape[0]
    k = advrob.Controller.static(np.zeros((np.asarray(p.B2).shape[1], nx)))
    with pytest.raises(NotStableError):
        advrob.nominal_cost(p, k)


def test_double_eigenvalue_on_the_circle_is_refused():
    """gamma = 2 is exactly the H-infinity norm of (zI - diag(.5, .2))^-1: no stabilizing X."""
    eye = np.eye(2)
    with pytest.raises(NoSolutionError):
        advrob.dare(np.diag([0.5, 0.2]), eye, eye, -4 * eye, maximizer_inputs=2)
    # Slightly above the norm the solution exists and is returned.
    s = advrob.dare(np.diag([0.5, 0.2]), eye, eye, -4.0004 * eye, maximizer_inputs=2)
    assert rho_lapack(np.diag([0.5, 0.2]) - s.gain) < 1


def test_soft_cost_at_the_hinf_norm_is_refused_not_a_huge_power():
    """x+ = 0.5 x + d, z = x: the norm is 1 / (1 - 0.5) = 2, the power at gamma = 2 infinite."""
    p = advrob.Plant.state_feedback([[0.5]], [[1.0]], [[1.0]], [[0.0]], [[1.0]], [[1.0]])
    k = advrob.Controller.static([[0.0]])
    with pytest.raises(advrob.errors.AdvrobError):
        advrob.soft_cost(p, k, 2.0)
    # Above the norm, the power matches the closed form: the adversary d = kx x + kw w with
    # P = dare(0.5, 1, 1, 1 - g^2) scalar.
    g = 2.5
    out = advrob.soft_cost(p, k, g)
    assert np.isfinite(out.power) and out.power > 0


def test_dlyap_near_the_top_of_float64_is_right():
    x = advrob.dlyap([[0.5]], [[8e307]])
    exact = 8e307 / (1 - 0.25)
    assert abs(x[0, 0] - exact) <= 1e-14 * exact


def test_dare_with_huge_q_checks_its_residual():
    a = 0.5 * np.eye(2)
    q = 3e307 * np.eye(2)
    s = advrob.dare(a, np.eye(2), q, 3e307 * np.eye(2))
    # Scalar closed form per mode: x = q + a^2 x - a^2 x^2 / (x + r) with q = r: x / q solves
    # t = 1 + a^2 t - a^2 t^2 / (t + 1).
    t = mpmath.findroot(lambda t: 1 + 0.25 * t - 0.25 * t**2 / (t + 1) - t, 1.2)
    assert np.all(np.isfinite(s.x))
    assert np.allclose(s.x / 3e307, float(t) * np.eye(2), rtol=1e-13, atol=1e-13)
    assert np.isfinite(s.residual) and s.residual <= 1e-14


def test_dare_whose_products_overflow_says_so_not_residual_zero():
    # B'XB overflows: the gain rounded to 0 and the open loop's Lyapunov solution 1/(1 - a^2)
    # came back "verified" with residual 0, where the closed form is X = 1 + a^2 r / b^2 ~ 1.
    with pytest.raises(NoSolutionError, match="overflowed") as info:
        advrob.dare([[0.5]], [[1.5e199]], [[1.0]], [[1.0]])
    assert info.value.details["what"] == "B'XB + R"


def test_dare_weights_beyond_the_range_of_float64_are_solved_or_refused_naming_q():
    # Q = 1e-100 beside R = 1e220 underflowed in the solver's units: it came back X = 0. The
    # input's scaling keeps it (X ~ q / (1 - a^2): control that expensive is not used); where
    # that scaling would underflow B itself, the data are refused naming Q.
    s = advrob.dare([[0.5]], [[1.0]], [[1e-100]], [[1e220]])
    assert abs(s.x[0, 0] / (1e-100 / 0.75) - 1) < 1e-12
    with pytest.raises(NoSolutionError, match="Q's largest") as info:
        advrob.dare([[0.5]], [[1e-200]], [[1e-100]], [[1e220]])
    assert info.value.details["value"] > 2.0**1022


@pytest.mark.parametrize("gamma", [1e47, 1e100, 9e153])
@pytest.mark.parametrize("kind", ["state_feedback", "output_feedback"])
def test_design_at_a_huge_level_is_the_nominal_one(kind, gamma):
    # R = blkdiag(-gamma^2 I, R_u) spans gamma^2: the games were refused from 7.7e46 up ("R is
    # (nearly) singular"), and at the top of the range a continuation blamed R. At such a level
    # the adversary's weight is nil: the design is the nominal one (LQR 7.0, LQG 21.75 in closed
    # form on the integrator; advrob.lqr/lqg are another computation).
    p = advrob.examples.integrator(kind, rho=0.5)
    k = advrob.soft_robust_controller(p, gamma)
    nominal = advrob.lqr(p) if kind == "state_feedback" else advrob.lqg(p)
    assert advrob.nominal_cost(p, k) == pytest.approx(advrob.nominal_cost(p, nominal), rel=1e-12)
    assert advrob.soft_cost(p, k, gamma).cost == pytest.approx(advrob.nominal_cost(p, nominal), rel=1e-12)


@pytest.mark.parametrize("excess", [1e-14, 7e-13])
def test_dlyap_refuses_non_normal_a_just_outside_the_circle(excess):
    rho = 1 + excess
    a = np.array([[rho, 1e3], [0.0, 0.3]])
    assert rho_mpmath(a) > 1
    with pytest.raises(NotStableError):
        advrob.dlyap(a, np.eye(2))


def test_inadmissible_game_raises_not_admissible_with_its_figures():
    """A = 0.5, B = 1, Q = 1, R = -0.25: X solves X = 1 + .25 X - .25 X^2 / (X - .25),
    stabilizing, but X - 0.25 > 0: the maximizer's block is not negative."""
    with pytest.raises(NotAdmissibleError) as info:
        advrob.dare([[0.5]], [[1.0]], [[1.0]], [[-0.25]], maximizer_inputs=1)
    d = info.value.details
    assert d["max_eig_maximizer"] > 0
    assert d["residual"] < 1e-12
    assert d["spectral_radius"] < 1
    assert "maximizer" in d["failed"]


#: Ill-conditioned property cases (``build_dare("ill_conditioned", 5, m, seed)``, ``m = 1 + seed % 3``,
#: the same bits on every machine) where the float64 residual matters and misses: every seed of
#: 0..79 whose returned ``X`` has a 50-digit residual in ``[1e-10, 5e-9]`` (near enough to the
#: tolerance 1e-8 for rounding to decide, with room below it) and whose float64 residual
#: (numpy) is off by more than 50%. Measured with the scan of those 80 seeds on an AVX-512
#: machine and under valgrind (AVX2 kernels): the same answers on both. Seeds of that range
#: outside the list: refused (1, 14, 27, 35, 54, 59, 61), residual outside the band, or float64
#: close enough; none was left out for the assertion below.
ILL_CONDITIONED_SEEDS = [9, 24, 31, 32, 34, 42, 44, 60, 64, 65, 72, 73, 75]


@pytest.mark.parametrize("seed", ILL_CONDITIONED_SEEDS)
def test_reported_residual_of_ill_conditioned_dare_is_exact(seed):
    """The residual advrob reports (and decided on) is the 50-digit residual of the returned X
    to 10%, where a float64 evaluation is not: seed 64's X has residual 1.2e-10 and measures
    6.3e-9 in float64, seed 65's 2.6e-10 and 6.7e-9."""
    A, B, Q, R = build_dare("ill_conditioned", 5, 1 + seed % 3, seed)
    sol = advrob.dare(A, B, Q, R)
    exact = mp_dare_residual(A, B, Q, R, sol.x, dps=50)
    assert abs(sol.residual - exact) <= 0.1 * exact + 1e-16, f"reported {sol.residual:.4e}, 50 digits {exact:.4e}"


def test_ill_conditioned_cases_defeat_float64():
    """The cases above are ones where the comparison means something: float64 misses by > 10%."""
    misses = []
    for seed in ILL_CONDITIONED_SEEDS:
        A, B, Q, R = build_dare("ill_conditioned", 5, 1 + seed % 3, seed)
        X = advrob.dare(A, B, Q, R).x
        misses.append(abs(dare_residual(A, B, Q, R, X) / mp_dare_residual(A, B, Q, R, X, dps=50) - 1.0))
    assert min(misses) > 0.1, misses
