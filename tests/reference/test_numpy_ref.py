"""Tests of the pure numpy/scipy reference implementation itself.

Reference values are the theory page's (``docs/theory.rst``: the reference values, what
Algorithm 1 reports when D21 != 0, where Algorithm 1 starts, where the usual tools fail);
identities are its sanity facts and the paper's.  Every test compares
against a number or an independent computation, so each can fail.
"""

import os
import sys

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.optimize as sopt

try:
    from . import numpy_ref as R
except ImportError:  # collected without package context
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import numpy_ref as R

RTOL = 1e-6


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


# ---------------------------------------------------------------------------------------
# shared designs (computed once)
# ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def sf():
    return R.integrator_state_feedback(0.5)


@pytest.fixture(scope="module")
def sp():
    return R.integrator_state_prediction(0.5)


@pytest.fixture(scope="module")
def of():
    return R.integrator_output_feedback(0.5)


@pytest.fixture(scope="module")
def sf_design(sf):
    return R.adv_control(sf, 0.05, "state_feedback")


@pytest.fixture(scope="module")
def sp_design(sp):
    return R.adv_control(sp, 0.05, "state_prediction")


def scalar_predictor(a=0.9, c=0.3):
    """The theory page's scalar predictor: x+ = a x + w1 + d1, y = c x + w2 + d2."""
    return R.Plant(A=[[a]], B0=[[1.0, 0.0]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0]],
                   D12=[[0.0]], C2=[[c]], D20=[[0.0, 1.0]], D21=[[0.0, 1.0]])


# ---------------------------------------------------------------------------------------
# dare / dlyap
# ---------------------------------------------------------------------------------------

def _res(X, A, B, Q, Rm, S):
    return np.linalg.norm(R._dare_residual(X, A, B, Q, Rm, S))


def test_dare_lqr_and_game_verified(sf):
    A, B2, Q, Rm = sf.A, sf.B2, sf.Q, sf.R
    X = R.dare(A, B2, Q, Rm)
    assert _res(X, A, B2, Q, Rm, np.zeros((2, 1))) < 1e-10
    K = np.linalg.solve(B2.T @ X @ B2 + Rm, B2.T @ X @ A)
    assert R.spectral_radius(A - B2 @ K) < 1
    # game equation with indefinite R and a cross term
    Bc = np.hstack([sf.B1, B2])
    Rc = sla.block_diag(-49.0 * np.eye(2), Rm)
    S = np.array([[0.1, 0.0, 0.2], [0.0, 0.1, 0.0]])
    X = R.dare(A, Bc, Q + 0.5 * np.eye(2), Rc, S)
    assert _res(X, A, Bc, Q + 0.5 * np.eye(2), Rc, S) < 1e-9
    K = np.linalg.solve(Bc.T @ X @ Bc + Rc, Bc.T @ X @ A + S.T)
    assert R.spectral_radius(A - Bc @ K) < 1


def test_dare_recovers_when_scipy_is_wrong(sf, monkeypatch):
    A, Bc = sf.A, np.hstack([sf.B1, sf.B2])
    Rc = sla.block_diag(-49.0 * np.eye(2), sf.R)
    X_true = R.dare(A, Bc, sf.Q, Rc)
    real = sla.solve_discrete_are
    # scipy returns a silently wrong matrix -> Newton refinement from it
    monkeypatch.setattr(R.sla, "solve_discrete_are",
                        lambda *a, **k: real(*a, **k) + 0.05 * np.eye(2))
    X = R.dare(A, Bc, sf.Q, Rc)
    np.testing.assert_allclose(X, X_true, rtol=1e-10, atol=1e-10)
    # scipy raises -> doubling iteration
    def boom(*a, **k):
        raise np.linalg.LinAlgError("boom")
    monkeypatch.setattr(R.sla, "solve_discrete_are", boom)
    X = R.dare(A, Bc, sf.Q, Rc)
    np.testing.assert_allclose(X, X_true, rtol=1e-10, atol=1e-10)
    # scipy returns garbage far away -> still the verified answer or an error, never garbage
    monkeypatch.setattr(R.sla, "solve_discrete_are", lambda *a, **k: -100.0 * np.eye(2))
    X = R.dare(A, Bc, sf.Q, Rc)
    np.testing.assert_allclose(X, X_true, rtol=1e-10, atol=1e-10)


def test_dare_trap_rho015_kalman_closed_loop():
    """The theory page's trap: scipy returns a residual-1.4 matrix for this game equation."""
    p = R.integrator_state_prediction(0.15)
    L, _ = R.kalman_predictor_gain(p.A, p.C2, p.B0, p.D20)
    Acl, _, B1, C, _, _ = R.closed_loop(p, L)
    Q, Rm, S = C.T @ C, -16.0 * np.eye(3), np.zeros((2, 3))
    # The trap is real: scipy returns a non-solution (relative residual ~1.47) or, where its BLAS
    # kernels round differently (seen on an AMD EPYC machine), refuses the equation.
    try:
        Xs = sla.solve_discrete_are(Acl, B1, Q, Rm)
    except np.linalg.LinAlgError:
        pass
    else:
        ok, rel_res, _ = R._dare_check(Xs, Acl, B1, Q, Rm, S, 1e-9)
        assert not ok and rel_res > 1.0
    with pytest.raises(ValueError):
        R.dare(Acl, B1, Q, Rm)
    with pytest.raises(ValueError):
        R.soft_cost_and_power(R.closed_loop(p, L), 4.0)
    assert R.hinf_norm(R.closed_loop(p, L)) > 4.0   # gamma = 4 really is inadmissible


def test_admissibility_is_bounded_real_lemma(sp):
    L, _ = R.kalman_predictor_gain(sp.A, sp.C2, sp.B0, sp.D20)
    cl = R.closed_loop(sp, L)
    h = R.hinf_norm(cl)
    R.soft_cost_and_power(cl, h * (1 + 1e-4))
    with pytest.raises(ValueError):
        R.soft_cost_and_power(cl, h * (1 - 1e-4))


def test_dlyap():
    with pytest.raises(ValueError):
        R.dlyap(1.5 * np.eye(2), np.eye(2))
    with pytest.raises(ValueError):
        R.dlyap(np.array([[1.0, 0.5], [0.0, 1.0]]), np.eye(2))
    A = np.array([[0.5, 0.3], [-0.2, 0.7]])
    W = np.array([[2.0, 0.1], [0.1, 1.0]])
    X = R.dlyap(A, W)
    np.testing.assert_allclose(X, A @ X @ A.T + W, atol=1e-13)


# ---------------------------------------------------------------------------------------
# The theory page's reference values
# ---------------------------------------------------------------------------------------

def test_reference_state_feedback_lqr(sf):
    F, _ = R.lqr(sf.A, sf.B2, sf.Q, sf.R)
    cl = R.closed_loop(sf, F)
    assert rel(R.nominal_cost(cl), 7.000000) < RTOL
    assert rel(R.adversarial_cost(cl, 0.1), 13.194689) < RTOL


def test_reference_state_feedback_design(sf, sf_design):
    d = sf_design
    assert rel(d.gamma, 6.661452) < RTOL
    assert rel(d.power, 0.05) < 1e-7
    assert rel(R.nominal_cost(d.closed_loop), 7.083380) < RTOL
    assert rel(R.adversarial_cost(d.closed_loop, 0.1), 12.863535) < RTOL


def test_reference_state_prediction_kalman(sp):
    L, Sigma = R.kalman_predictor_gain(sp.A, sp.C2, sp.B0, sp.D20)
    cl = R.closed_loop(sp, L)
    assert rel(R.nominal_cost(cl), 7.000000) < RTOL
    assert rel(np.trace(Sigma), 7.000000) < RTOL     # NC(Kalman) = tr Sigma*
    assert rel(R.adversarial_cost(cl, 0.1), 13.050009) < RTOL


def test_reference_state_prediction_robust(sp, sp_design):
    """Theory page: gamma ~ 6.5403, NC ~ 7.0989, AC_0.1 ~ 12.6678 (derivative-free reference;
    a correct solver may do slightly better, never worse).  This implementation gets
    gamma = 6.540345, NC = 7.098942, AC_0.1 = 12.667828."""
    d = sp_design
    assert rel(d.power, 0.05) < 1e-6
    assert abs(d.gamma - 6.5403) < 2e-4
    nc = R.nominal_cost(d.closed_loop)
    ac = R.adversarial_cost(d.closed_loop, 0.1)
    assert abs(nc - 7.0989) < 2e-4
    assert ac <= 12.6678 + 1e-4 and ac > 12.6678 - 1e-2
    # pin our own numbers (regression, tighter than the theory page's 4 decimals)
    assert abs(d.gamma - 6.540345) < 2e-6
    assert abs(nc - 7.098942) < 2e-6
    assert abs(ac - 12.667828) < 2e-6
    # the robust predictor beats the Kalman predictor on AC_0.05, its design objective
    Lk, _ = R.kalman_predictor_gain(sp.A, sp.C2, sp.B0, sp.D20)
    assert R.adversarial_cost(d.closed_loop, 0.05) < R.adversarial_cost(R.closed_loop(sp, Lk), 0.05)


# ---------------------------------------------------------------------------------------
# identities
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("gamma", [4.0, 6.661452, 20.0])
def test_lemma1_cost_equals_closed_loop_soft_cost(sf, gamma):
    lem = R.lemma1(sf.A, sf.B0, sf.B1, sf.B2, sf.Q, sf.R, gamma)
    cl = R.closed_loop(sf, lem.F)
    J, _, g = R.soft_cost_and_power(cl, gamma, return_details=True)
    assert rel(lem.cost, J) < 1e-12
    # the worst adversary of Lemma 1 is d = E x + Delta w
    np.testing.assert_allclose(np.linalg.solve(g.Phi, g.Gx), lem.E, atol=1e-10)
    np.testing.assert_allclose(np.linalg.solve(g.Phi, g.Gw), lem.Delta, atol=1e-10)


def test_lemma1_gain_is_soft_optimal(sf):
    gamma = 6.0
    lem = R.lemma1(sf.A, sf.B0, sf.B1, sf.B2, sf.Q, sf.R, gamma)
    rng = np.random.default_rng(0)
    for _ in range(10):
        F = lem.F + 1e-2 * rng.standard_normal(lem.F.shape)
        J, _ = R.soft_cost_and_power(R.closed_loop(sf, F), gamma)
        assert J > lem.cost


def test_lemma1_inadmissible_raises(sf):
    with pytest.raises(ValueError):
        R.lemma1(sf.A, sf.B0, sf.B1, sf.B2, sf.Q, sf.R, 1.0)


def _closed_loops(sf, sp, of):
    F, _ = R.lqr(sf.A, sf.B2, sf.Q, sf.R)
    L, _ = R.kalman_predictor_gain(sp.A, sp.C2, sp.B0, sp.D20)
    return {"lqr": R.closed_loop(sf, F), "kalman": R.closed_loop(sp, L),
            "lqg": R.closed_loop(of, R.lqg(of))}


def test_soft_cost_formula_matches_lyapunov_evaluation_of_worst_adversary(of):
    """J and power from Algorithm 3 equal a direct Lyapunov evaluation of the closed loop
    driven by d = Rx x + Rw w, and that linear adversary is the best one (perturbing it
    lowers the soft objective).  Uses the LQG loop (D0cl, D1cl != 0)."""
    cl = R.closed_loop(of, R.lqg(of))
    Acl, B0, B1, C, D0, D1 = cl
    assert np.linalg.norm(D1) > 0 and np.linalg.norm(D0) > 0
    gamma = 12.0

    def value(Rx, Rw):
        Aa, Ba = Acl + B1 @ Rx, B0 + B1 @ Rw
        Ca, Da = C + D1 @ Rx, D0 + D1 @ Rw
        S = R.dlyap(Aa, Ba @ Ba.T)
        pw = np.trace(Rx @ S @ Rx.T) + np.trace(Rw @ Rw.T)
        return np.trace(Ca @ S @ Ca.T + Da @ Da.T) - gamma ** 2 * pw, pw

    J, p, g = R.soft_cost_and_power(cl, gamma, return_details=True)
    Rx, Rw = np.linalg.solve(g.Phi, g.Gx), np.linalg.solve(g.Phi, g.Gw)
    v, pw = value(Rx, Rw)
    assert rel(v, J) < 1e-10 and rel(pw, p) < 1e-10
    rng = np.random.default_rng(1)
    for _ in range(5):
        v2, _ = value(Rx + 1e-3 * rng.standard_normal(Rx.shape), Rw + 1e-3 * rng.standard_normal(Rw.shape))
        assert v2 < v


def test_ac_ge_nc_and_ac0_eq_nc(sf, sp, of):
    for name, cl in _closed_loops(sf, sp, of).items():
        nc = R.nominal_cost(cl)
        assert R.adversarial_cost(cl, 0.0) == nc
        prev = nc
        for eps in [1e-4, 0.01, 0.1, 1.0]:
            ac = R.adversarial_cost(cl, eps)
            assert ac >= prev - 1e-12, name
            prev = ac


def test_power_decreasing_and_dJ_dgamma2(sf, sp, of):
    for name, cl in _closed_loops(sf, sp, of).items():
        g0 = R.hinf_norm(cl)
        gammas = g0 * np.array([1.05, 1.2, 1.5, 2.0, 4.0])
        powers = [R.soft_cost_and_power(cl, g)[1] for g in gammas]
        assert all(np.diff(powers) < 0), name
        for g in gammas:
            g2 = g * g
            h = 1e-5 * g2
            Jp, _ = R.soft_cost_and_power(cl, np.sqrt(g2 + h))
            Jm, _ = R.soft_cost_and_power(cl, np.sqrt(g2 - h))
            _, p = R.soft_cost_and_power(cl, g)
            assert abs((Jp - Jm) / (2 * h) + p) < 1e-6 * max(1.0, p), name


def test_adversarial_cost_is_min_over_gamma(sf):
    F, _ = R.lqr(sf.A, sf.B2, sf.Q, sf.R)
    cl = R.closed_loop(sf, F)
    info = R.adversarial_cost(cl, 0.1, return_info=True)
    assert not info.boundary and rel(info.power, 0.1) < 1e-8
    vals = []
    for g in np.linspace(info.gamma * 0.9, info.gamma * 1.2, 61):
        J, _ = R.soft_cost_and_power(cl, g)
        vals.append(J + g * g * 0.1)
    assert min(vals) >= info.value - 1e-10
    assert min(vals) - info.value < 1e-3


def test_adversarial_cost_boundary_case():
    """Static loop z = [w + d1; 2 d2]: admissible only for gamma > 2, where the power is
    1/(g^2-1)^2 <= 1/9.  For eps > 1/9 the minimum sits at the boundary gamma = 2 and
    AC = 4/3 + 4 eps; for eps < 1/9 it is interior and AC = (1 + sqrt(eps))^2 (both also
    follow from maximizing (1+c)^2 + 4 (eps - c^2) directly)."""
    cl = R.ClosedLoop(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 2)), np.zeros((2, 1)),
                      np.array([[1.0], [0.0]]), np.array([[1.0, 0.0], [0.0, 2.0]]))
    info = R.adversarial_cost(cl, 0.5, return_info=True)
    assert info.boundary
    assert abs(info.gamma - 2.0) < 1e-9
    assert abs(info.value - (4.0 / 3.0 + 4 * 0.5)) < 1e-8
    info = R.adversarial_cost(cl, 0.05, return_info=True)
    assert not info.boundary
    assert abs(info.value - (1 + np.sqrt(0.05)) ** 2) < 1e-9


# ---------------------------------------------------------------------------------------
# closed loop, LQG, Kalman
# ---------------------------------------------------------------------------------------

def test_closed_loop_matches_simulation(of):
    """The LFT formulas against a step-by-step simulation of plant + dynamic controller."""
    rng = np.random.default_rng(2)
    ctrl = R.Controller(Ak=rng.standard_normal((3, 3)) * 0.3, Bk=rng.standard_normal((3, 1)),
                        Ck=rng.standard_normal((1, 3)), Dk=rng.standard_normal((1, 1)))
    Acl, B0, B1, C, D0, D1 = R.closed_loop(of, ctrl)
    x, xk = rng.standard_normal(2), rng.standard_normal(3)
    xc = np.concatenate([x, xk])
    for _ in range(15):
        w, d = rng.standard_normal(3), rng.standard_normal(3)
        y = of.C2 @ x + of.D20 @ w + of.D21 @ d
        u = ctrl.Ck @ xk + ctrl.Dk @ y
        z = of.C1 @ x + of.D12 @ u
        x, xk = of.A @ x + of.B0 @ w + of.B1 @ d + of.B2 @ u, ctrl.Ak @ xk + ctrl.Bk @ y
        zc = C @ xc + D0 @ w + D1 @ d
        xc = Acl @ xc + B0 @ w + B1 @ d
        np.testing.assert_allclose(zc, z, atol=1e-10)
        np.testing.assert_allclose(xc, np.concatenate([x, xk]), atol=1e-10)


def test_lqg_nominal_cost(of):
    c = R.lqg(of)
    cl = R.closed_loop(of, c)
    nc = R.nominal_cost(cl)
    F, P = R.lqr(of.A, of.B2, of.Q, of.R)
    V = of.D20 @ of.D20.T
    S = R.dare(of.A.T, of.C2.T, of.B0 @ of.B0.T, V)
    Sf = S - S @ of.C2.T @ np.linalg.solve(of.C2 @ S @ of.C2.T + V, of.C2 @ S)
    expected = np.trace(of.B0.T @ P @ of.B0) + np.trace(F.T @ (of.R + of.B2.T @ P @ of.B2) @ F @ Sf)
    assert rel(nc, expected) < 1e-10
    assert abs(nc - 21.75) < 1e-9
    # optimal: no perturbation of the controller matrices does better
    rng = np.random.default_rng(3)
    for _ in range(8):
        c2 = R.Controller(*(M + 1e-3 * rng.standard_normal(M.shape) for M in (c.Ak, c.Bk, c.Ck, c.Dk)))
        assert R.nominal_cost(R.closed_loop(of, c2)) > nc
    # the predictor-form LQG (u = F xhat_{t|t-1}) is strictly worse
    Lp, _ = R.kalman_predictor_gain(of.A, of.C2, of.B0, of.D20)
    cp = R.Controller(Ak=of.A + of.B2 @ F + Lp @ of.C2, Bk=-Lp, Ck=F, Dk=np.zeros((1, 1)))
    assert R.nominal_cost(R.closed_loop(of, cp)) > nc + 1e-3


def test_kalman_predictor_is_nominally_optimal(sp):
    L, Sigma = R.kalman_predictor_gain(sp.A, sp.C2, sp.B0, sp.D20)
    nc = R.nominal_cost(R.closed_loop(sp, L))
    for dL in ([[1e-3], [0]], [[0], [1e-3]], [[-1e-3], [1e-3]]):
        assert R.nominal_cost(R.closed_loop(sp, L + np.array(dL))) > nc


# ---------------------------------------------------------------------------------------
# full-control step (Algorithm 1), robust predictor, output feedback
# ---------------------------------------------------------------------------------------

def test_fc_objective_gradient_finite_differences(sp, of):
    rng = np.random.default_rng(4)
    fc_sp = R._predictor_fc(sp)
    fc_of = R._hat_system(of, 25.0)[0]
    for fc, g2, K in [(fc_sp, 6.5 ** 2, fc_sp.kalman()), (fc_of, 1.0, fc_of.kalman())]:
        game = R._fc_admissible(fc, K, g2)
        assert game is not None
        k = K.ravel() + 1e-3 * rng.standard_normal(K.size)
        f, G = R._fc_objective(fc, k, game.P, game.Sigma, g2)
        h = 1e-6
        Gfd = np.array([(R._fc_objective(fc, k + h * e, game.P, game.Sigma, g2)[0]
                         - R._fc_objective(fc, k - h * e, game.P, game.Sigma, g2)[0]) / (2 * h)
                        for e in np.eye(k.size)])
        np.testing.assert_allclose(G, Gfd, rtol=1e-5, atol=1e-6)
        # envelope theorem: the gradient of the true soft cost J(K) equals that of the
        # convex model f(.; Y(K), Sigma(K)) at K
        Jfd = np.array([(R._fc_true(fc, K.ravel() + h * e, g2)[0]
                         - R._fc_true(fc, K.ravel() - h * e, g2)[0]) / (2 * h) for e in np.eye(K.size)])
        np.testing.assert_allclose(R._fc_true(fc, K.ravel(), g2)[1], Jfd, rtol=1e-5, atol=1e-6)


def test_robust_predictor_is_stationary_for_true_cost(sp):
    """At gamma = 4 the plain alternation falls into a 2-cycle (J 16.93 / 17.80); the
    safeguarded Algorithm 1 reaches the true minimum J = 16.212728."""
    r = R.robust_state_predictor(sp, 4.0)
    assert r.converged
    fc = R._predictor_fc(sp)
    res = sopt.minimize(lambda k: R._fc_true(fc, k, 16.0), r.L.ravel(), jac=True, method="BFGS")
    assert res.fun >= r.value - 1e-8
    assert abs(r.value - 16.212728) < 1e-5
    J, _ = R.soft_cost_and_power(R.closed_loop(sp, r.L), 4.0)
    assert rel(J, r.value) < 1e-12
    # the safeguarded alternation itself (no final BFGS polish) converges from the
    # gamma = 4.362 solution, where the plain alternation 2-cycles
    K0 = R.robust_state_predictor(sp, 4.362031).L
    sol = R._fc_alternate(fc, K0, 16.0, polish=False)
    assert sol.converged and abs(sol.game.J - 16.212728) < 1e-5


def test_predictor_continuation_scalar():
    """Theory page, where Algorithm 1 starts: a = 0.9, c = 0.3, gamma = 4."""
    p = scalar_predictor()
    Lk, _ = R.kalman_predictor_gain(p.A, p.C2, p.B0, p.D20)
    clk = R.closed_loop(p, Lk)
    assert abs(R.hinf_norm(clk) - 4.14) < 5e-3
    with pytest.raises(ValueError):
        R.soft_cost_and_power(clk, 4.0)
    r = R.robust_state_predictor(p, 4.0)
    J, _ = R.soft_cost_and_power(R.closed_loop(p, r.L), 4.0)
    # brute-force scan of the scalar gain
    scan = []
    for l in np.linspace(-1.2, -0.6, 601):
        try:
            scan.append(R.soft_cost_and_power(R.closed_loop(p, [[l]]), 4.0)[0])
        except ValueError:
            pass
    assert J <= min(scan) + 1e-9 and J > min(scan) - 1e-5
    # best achievable H-inf norm is sqrt(10) = 3.162 (at L = -3): feasible just above ...
    R.robust_state_predictor(p, 3.17)
    # ... and reported infeasible below
    with pytest.raises(ValueError):
        R.robust_state_predictor(p, 3.15)


def test_output_feedback_D21_zero_value_equals_closed_loop(of):
    p = of.replace(D21=np.zeros((1, 3)))
    for gamma in [25.0, 10.0]:
        r = R.output_feedback_controller(p, gamma)
        cl = R.closed_loop(p, r.controller)
        J, _ = R.soft_cost_and_power(cl, gamma)
        assert rel(r.value, J) < 1e-10
        assert R.spectral_radius(cl.Acl) < 1


def test_output_feedback_D21_nonzero_finding(of):
    """Theory page: rho = 0.5, gamma = 25: algorithm 22.8672 vs closed loop 22.8839.
    This implementation: 22.867238 vs 22.883917."""
    r = R.output_feedback_controller(of, 25.0)
    J, _ = R.soft_cost_and_power(R.closed_loop(of, r.controller), 25.0)
    assert abs(r.value - 22.8672) < 1e-4
    assert abs(J - 22.8839) < 1e-4
    assert J > r.value


def random_mimo_plant(D21_scale=0.0, seed=7):
    """n = 3, nu = ny = nd = 2, open-loop unstable, C1'D12 = 0, B0 D20' = 0."""
    rng = np.random.default_rng(seed)
    n, nu, ny, nd = 3, 2, 2, 2
    A = rng.standard_normal((n, n))
    A = 1.05 * A / R.spectral_radius(A)
    Bw = 0.5 * rng.standard_normal((n, n))
    return R.Plant(A=A, B0=np.hstack([Bw, np.zeros((n, ny))]), B1=0.5 * rng.standard_normal((n, nd)),
                   B2=rng.standard_normal((n, nu)),
                   C1=np.vstack([rng.standard_normal((n, n)), np.zeros((nu, n))]),
                   D12=np.vstack([np.zeros((n, nu)), np.eye(nu) + 0.2 * rng.standard_normal((nu, nu))]),
                   C2=rng.standard_normal((ny, n)), D20=np.hstack([np.zeros((ny, n)), 0.7 * np.eye(ny)]),
                   D21=D21_scale * rng.standard_normal((ny, nd)))


@pytest.mark.parametrize("which", ["integrator", "mimo"])
def test_output_feedback_T_factorization(of, which):
    p = of if which == "integrator" else random_mimo_plant()
    _, lem, T11, T21, T22, _ = R._hat_system(p, 15.0)
    nd, nu = p.nd, p.nu
    T = np.block([[T11, np.zeros((nd, nu))], [T21, T22]])
    np.testing.assert_allclose(T.T @ np.diag([-1.0] * nd + [1.0] * nu) @ T, lem.Psi, atol=1e-10)
    assert np.allclose(T11, np.triu(T11)) and np.allclose(T22, np.triu(T22))


def test_output_feedback_mimo_D21_zero_identity():
    """Random MIMO plant (nu = 2): with D21 = 0 the algorithm's value equals the closed-loop
    soft cost; with D21 != 0 they differ (recorded at gamma = 15: algorithm 2.774967 vs closed
    loop 2.763738, i.e. here the algorithm's value is the larger one)."""
    p = random_mimo_plant()
    r = R.output_feedback_controller(p, 15.0)
    J, _ = R.soft_cost_and_power(R.closed_loop(p, r.controller), 15.0)
    assert rel(r.value, J) < 1e-10
    p2 = random_mimo_plant(D21_scale=0.3)
    r2 = R.output_feedback_controller(p2, 15.0)
    J2, _ = R.soft_cost_and_power(R.closed_loop(p2, r2.controller), 15.0)
    assert abs(r2.value - J2) > 1e-4
    assert abs(r2.value - 2.774967) < 1e-5 and abs(J2 - 2.763738) < 1e-5


# ---------------------------------------------------------------------------------------
# Algorithm 2
# ---------------------------------------------------------------------------------------

def test_adv_control_eps0_is_nominal(sf, sp, of):
    d = R.adv_control(sf, 0.0, "state_feedback")
    F, _ = R.lqr(sf.A, sf.B2, sf.Q, sf.R)
    np.testing.assert_allclose(d.controller.Dk, F)
    d = R.adv_control(sp, 0.0, "state_prediction")
    L, _ = R.kalman_predictor_gain(sp.A, sp.C2, sp.B0, sp.D20)
    np.testing.assert_allclose(d.controller.Dk, L)
    d = R.adv_control(of, 0.0, "output_feedback")
    assert abs(R.nominal_cost(d.closed_loop) - 21.75) < 1e-9


def test_adv_control_output_feedback(of):
    """eps = 0.05, rho = 0.5 (no theory page anchor; recorded: gamma = 12.23324,
    NC = 22.24199, AC_0.1 = 41.62013 vs LQG NC = 21.75, AC_0.1 = 43.32797)."""
    d = R.adv_control(of, 0.05, "output_feedback", rtol=1e-7)
    assert rel(d.power, 0.05) < 1e-5
    assert R.spectral_radius(d.closed_loop.Acl) < 1
    cl_lqg = R.closed_loop(of, R.lqg(of))
    # the robust design trades nominal cost for adversarial cost
    assert R.nominal_cost(d.closed_loop) > R.nominal_cost(cl_lqg)
    assert R.adversarial_cost(d.closed_loop, 0.05) < R.adversarial_cost(cl_lqg, 0.05)
    assert abs(d.gamma - 12.23324) < 1e-4
    assert abs(R.adversarial_cost(d.closed_loop, 0.1) - 41.62013) < 1e-3


def test_adv_control_beats_nominal_on_design_budget(sf, sf_design):
    F, _ = R.lqr(sf.A, sf.B2, sf.Q, sf.R)
    ac_lqr = R.adversarial_cost(R.closed_loop(sf, F), 0.05)
    ac_rob = R.adversarial_cost(sf_design.closed_loop, 0.05)
    assert ac_rob < ac_lqr
    # and, by Theorem 2, no other Lemma-1 design does better on AC_0.05
    for g in [5.5, 6.3, 7.0, 9.0]:
        lem = R.lemma1(sf.A, sf.B0, sf.B1, sf.B2, sf.Q, sf.R, g)
        assert R.adversarial_cost(R.closed_loop(sf, lem.F), 0.05) >= ac_rob - 1e-9
