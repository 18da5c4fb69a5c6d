"""Discrete H-infinity synthesis: SLICOT SB10DD agreement and closed-loop norms checked with numpy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import advrob
from advrob.errors import InvalidArgumentError, NoSolutionError

from conftest import spectral_radius

# SLICOT SB10DD example (examples/data/SB10DD.dat): n=6, m=5, np=5, ncon=2, nmeas=2.
SB10DD_A = np.array(
    [
        [-0.7, 0.0, 0.3, 0.0, -0.5, -0.1],
        [-0.6, 0.2, -0.4, -0.3, 0.0, 0.0],
        [-0.5, 0.7, -0.1, 0.0, 0.0, -0.8],
        [-0.7, 0.0, 0.0, -0.5, -1.0, 0.0],
        [0.0, 0.3, 0.6, -0.9, 0.1, -0.4],
        [0.5, -0.8, 0.0, 0.0, 0.2, -0.9],
    ]
)
SB10DD_B = np.array(
    [
        [-1.0, -2.0, -2.0, 1.0, 0.0],
        [1.0, 0.0, 1.0, -2.0, 1.0],
        [-3.0, -4.0, 0.0, 2.0, -2.0],
        [1.0, -2.0, 1.0, 0.0, -1.0],
        [0.0, 1.0, -2.0, 0.0, 3.0],
        [1.0, 0.0, 3.0, -1.0, -2.0],
    ]
)
SB10DD_C = np.array(
    [
        [1.0, -1.0, 2.0, -2.0, 0.0, -3.0],
        [-3.0, 0.0, 1.0, -1.0, 1.0, 0.0],
        [0.0, 2.0, 0.0, -4.0, 0.0, -2.0],
        [1.0, -3.0, 0.0, 0.0, 3.0, 1.0],
        [0.0, 1.0, -2.0, 1.0, 0.0, -2.0],
    ]
)
SB10DD_D = np.array(
    [
        [1.0, -1.0, -2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 1.0, 0.0],
        [2.0, -1.0, -3.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0, -1.0],
        [0.0, 0.0, 1.0, 2.0, 1.0],
    ]
)
SB10DD_GAMMA = 111.294
# The controller SB10DD prints (examples/results/SB10DD.res), four decimals.
SB10DD_DK = np.array([[9.0317, 7.5348], [-3.4006, -2.8219]])
SB10DD_CK = np.array(
    [
        [-9.1941, 27.5165, 13.7364, -0.3639, -21.5983, 9.6025],
        [3.6490, -10.6194, -5.2772, 0.2432, 8.1108, -3.6293],
    ]
)
SB10DD_BK = np.array(
    [[16.9788, 14.1648], [-18.9215, -15.6726], [25.2046, 21.2848], [20.1122, 16.8322], [1.4104, 1.2040], [5.3181, 4.5149]]
)
SB10DD_AK = np.array(
    [
        [-18.0030, 52.0376, 26.0831, -0.4271, -40.9022, 18.0857],
        [18.8203, -57.6244, -29.0938, 0.5870, 45.3309, -19.8644],
        [-26.5994, 77.9693, 39.0368, -1.4020, -60.1129, 26.6910],
        [-21.4163, 62.1719, 30.7507, -0.9201, -48.6221, 21.8351],
        [-0.8911, 4.2787, 2.3286, -0.2424, -3.0376, 1.2169],
        [-5.3286, 16.1955, 8.4824, -0.2489, -12.2348, 5.1590],
    ]
)


def sb10dd_plant() -> advrob.GeneralizedPlant:
    B, C, D = SB10DD_B, SB10DD_C, SB10DD_D
    return advrob.GeneralizedPlant(
        A=SB10DD_A,
        B1=B[:, :3],
        B2=B[:, 3:],
        C1=C[:3],
        C2=C[3:],
        D11=D[:3, :3],
        D12=D[:3, 3:],
        D21=D[3:, :3],
        D22=D[3:, 3:],
    )


def closed_loop(g: advrob.GeneralizedPlant, Ak, Bk, Ck, Dk):
    """``F_l(P, K)`` from w to z with D22, written out in numpy."""
    V = np.linalg.inv(np.eye(g.nu) - Dk @ g.D22)
    ux, uk, uw = V @ Dk @ g.C2, V @ Ck, V @ Dk @ g.D21
    A = np.block([[g.A + g.B2 @ ux, g.B2 @ uk], [Bk @ (g.C2 + g.D22 @ ux), Ak + Bk @ g.D22 @ uk]])
    B = np.vstack([g.B1 + g.B2 @ uw, Bk @ (g.D21 + g.D22 @ uw)])
    C = np.hstack([g.C1 + g.D12 @ ux, g.D12 @ uk])
    D = g.D11 + g.D12 @ uw
    return A, B, C, D


def grid_norm(A, B, C, D, n: int = 3000) -> float:
    """``max_theta sigma_max(G(e^{j theta}))`` on a uniform grid, refined around the peak."""
    eye = np.eye(A.shape[0])

    def gain(t: float) -> float:
        G = C @ np.linalg.solve(np.exp(1j * t) * eye - A, B) + D
        return float(np.linalg.svd(G, compute_uv=False)[0])

    thetas = np.linspace(0.0, np.pi, n)
    gains = [gain(t) for t in thetas]
    k = int(np.argmax(gains))
    lo, hi = thetas[max(k - 1, 0)], thetas[min(k + 1, n - 1)]
    best = minimize_scalar(lambda t: -gain(t), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
    return max(gains[k], -best.fun)


def design_norm(g, design) -> float:
    k = design.controller
    A, B, C, D = closed_loop(g, k.A, k.B, k.C, k.D)
    assert spectral_radius(A) < 1.0
    return grid_norm(A, B, C, D)


def test_sb10dd_example_reproduces_the_documented_controller():
    g = sb10dd_plant()
    d = advrob.hinf_controller(g, SB10DD_GAMMA)
    k = d.controller
    for ours, doc in [(k.A, SB10DD_AK), (k.B, SB10DD_BK), (k.C, SB10DD_CK), (k.D, SB10DD_DK)]:
        # Half a unit of the printed fourth decimal.
        assert np.max(np.abs(ours - doc)) <= 5e-5
    grid = design_norm(g, d)
    assert grid < SB10DD_GAMMA
    assert abs(grid - d.closed_loop_norm) <= 1e-6 * grid
    assert (SB10DD_GAMMA - d.closed_loop_norm) / SB10DD_GAMMA < 1e-4


#: What the README states of the SB10DD comparison: relative agreement (largest entry difference
#: over the largest entry of SB10DD's matrix) of Ak, Bk and of Ck, Dk, and the two closed-loop
#: norms (numpy grid norm, ours and SB10DD's).
README_AK_BK_REL, README_CK_DK_REL = 8.8e-8, 6.8e-11
README_NORM_OURS, README_NORM_SB10DD = 111.29389064725, 111.29389064729
#: Headroom over the README's figures, which are measured values (8.84e-8, 6.80e-11, a norm
#: difference of 3.1e-13 relative) rounded to two digits: a factor 2 leaves room for another
#: BLAS's rounding and still fails on a real loss of agreement (the bounds this test had, 1e-5
#: on the matrices and 1e-4 on the norms, were 280 to 3e4 and 8e7 times the README's figures).
HEADROOM = 2.0


def _rel_max(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_sb10dd_agrees_with_slycot_at_the_readme_precision():
    slycot = pytest.importorskip("slycot")
    g = sb10dd_plant()
    _, Ak, Bk, Ck, Dk, X, Z, _ = slycot.sb10dd(6, 5, 5, 2, 2, SB10DD_GAMMA, SB10DD_A, SB10DD_B, SB10DD_C, SB10DD_D)
    d = advrob.hinf_controller(g, SB10DD_GAMMA)
    k = d.controller
    # SB10DD returns the same realization. Near the optimum Ak, Bk are ill-conditioned in the
    # data (the README's 8.8e-8), Ck, Dk much less so (6.8e-11).
    for ours, theirs, stated in [(k.A, Ak, README_AK_BK_REL), (k.B, Bk, README_AK_BK_REL),
                                 (k.C, Ck, README_CK_DK_REL), (k.D, Dk, README_CK_DK_REL)]:
        assert _rel_max(ours, theirs) <= HEADROOM * stated
    # Both Riccati solutions are SB10DD's: X as is, Z scaled by gamma^2 (SB10DD poses the
    # transformed problem at level gamma, this package at level 1). Measured 4.4e-14 and 3.9e-9.
    assert _rel_max(d.X, X) <= 1e-13
    assert _rel_max(SB10DD_GAMMA**2 * d.Z, Z) <= 1e-8
    # The closed-loop norms, both from the numpy grid: the README's digits (to twice half a
    # unit of their last digit) and their difference (3.1e-13 relative).
    ours, ref = design_norm(g, d), grid_norm(*closed_loop(g, Ak, Bk, Ck, Dk))
    assert abs(ours - README_NORM_OURS) <= HEADROOM * 0.5e-11 and abs(ref - README_NORM_SB10DD) <= HEADROOM * 0.5e-11
    assert abs(ours - ref) <= HEADROOM * (abs(README_NORM_OURS - README_NORM_SB10DD) + 0.5e-11), (ours, ref)
    # The grid is a lower bound on the norm; advrob's is an upper bound within 3e-9
    # (HinfDesign): the bisection's 1e-9 plus the levels refused because their game loop lies
    # within riccati's GAME_MARGIN (1e-7) of the unit circle, where a double eigenvalue
    # on the circle cannot be told apart (measured 2.44e-9 here).
    assert d.closed_loop_norm * (1 - 3e-9) <= ours <= d.closed_loop_norm * (1 + 1e-15)


def test_sb10dd_gamma_iteration_brackets_the_documented_level():
    g = sb10dd_plant()
    d = advrob.hinf_synthesis(g, rel_tol=1e-6)
    assert d.gamma - d.gamma_lo <= 1e-6 * d.gamma
    assert d.gamma <= SB10DD_GAMMA and (SB10DD_GAMMA - d.gamma) / d.gamma < 1e-4
    assert d.gamma_lo * (1 - 1e-9) <= design_norm(g, d) <= d.gamma
    with pytest.raises(NoSolutionError):
        advrob.hinf_controller(g, d.gamma_lo)


def random_generalized(rng, nx=4, nw=3, nu=2, nz=3, ny=2) -> advrob.GeneralizedPlant:
    A = rng.standard_normal((nx, nx))
    A *= 1.15 / spectral_radius(A)
    r = rng.standard_normal
    return advrob.GeneralizedPlant(
        A=A,
        B1=r((nx, nw)),
        B2=r((nx, nu)),
        C1=r((nz, nx)),
        C2=r((ny, nx)),
        D11=0.3 * r((nz, nw)),
        D12=r((nz, nu)),
        D21=r((ny, nw)),
        D22=0.3 * r((ny, nu)),
    )


def test_random_plants_norm_below_gamma_on_a_numpy_grid(rng):
    for _ in range(4):
        g = random_generalized(rng)
        opt = advrob.hinf_synthesis(g, rel_tol=1e-5)
        for gamma in (opt.gamma, 1.1 * opt.gamma, 3.0 * opt.gamma):
            d = advrob.hinf_controller(g, gamma)
            grid = design_norm(g, d)
            assert grid < gamma
            assert grid <= d.closed_loop_norm * (1 + 1e-9) and grid >= d.closed_loop_norm * (1 - 1e-4)
        # A level just above the norm the optimal design achieves is admissible; below the
        # bracket it is not.
        achieved = design_norm(g, opt)
        assert advrob.hinf_controller(g, achieved * (1 + 1e-3)).closed_loop_norm < achieved * (1 + 1e-3)
        with pytest.raises(NoSolutionError):
            advrob.hinf_controller(g, opt.gamma_lo * (1 - 1e-3))


def test_plant_input_uses_the_adversary_channel():
    plant = advrob.examples.integrator("output_feedback", rho=0.5)
    d = advrob.hinf_synthesis(plant, rel_tol=1e-6)
    # advrob.hinf_norm measures the same channel (delta -> z) on advrob's own closed loop.
    assert abs(advrob.hinf_norm(plant, d.controller) - d.closed_loop_norm) <= 1e-8 * d.closed_loop_norm
    g = advrob.GeneralizedPlant.from_plant(plant, "noise_and_adversary")
    assert g.nw == plant.nw + plant.nd
    # Adding the noise to the disturbance can only raise the optimal level.
    assert advrob.hinf_synthesis(g, rel_tol=1e-6).gamma >= d.gamma * (1 - 1e-5)


def test_bad_input_is_named():
    g = sb10dd_plant()
    m = g.matrices()
    with pytest.raises(InvalidArgumentError, match="D12"):
        advrob.GeneralizedPlant(**{**m, "D12": np.zeros((3, 2))})
    with pytest.raises(InvalidArgumentError, match="D21"):
        advrob.GeneralizedPlant(**{**m, "D21": np.ones((2, 3))})
    with pytest.raises(advrob.ShapeError, match="D22"):
        advrob.GeneralizedPlant(**{**m, "D22": np.zeros((3, 3))})
    with pytest.raises(InvalidArgumentError, match="gamma"):
        advrob.hinf_controller(g, -1.0)
    with pytest.raises(InvalidArgumentError, match="plant"):
        advrob.hinf_controller("not a plant", 1.0)
    with pytest.raises(InvalidArgumentError, match="disturbance"):
        advrob.GeneralizedPlant.from_plant(advrob.examples.integrator("output_feedback"), "both")


# -- lightly damped loops (damping margin 1 - rho down to 1e-8) and tiny/huge norms ----------

MARGINS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]


def open_loop(A, B1, Q):
    """The plant x+ = A x + B1 d under u = 0, so that the loop is (A, B1, Q^(1/2))."""
    n = A.shape[0]
    plant = advrob.Plant.state_feedback(A, np.eye(n)[:, :1], B1, np.ones((n, 1)), Q, np.eye(1))
    return plant, advrob.Controller.static(np.zeros((1, n)))


def resonant_peak_mpmath(p: float, q: float, m: float) -> float:
    """max |e1'(zI - A)^-1 e1| on the circle, A = [[p, -q], [q, p]] (exact float entries), i.e.
    |(z - p) / ((z - p)^2 + q^2)|: numpy sweep near the pole angle, then a 60-digit golden
    section on the peak (unimodal on a width-m window)."""
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 60
    P, Q = mpmath.mpf(p), mpmath.mpf(q)

    def gain(t):
        z = mpmath.expj(t)
        return abs((z - P) / ((z - P) ** 2 + Q**2))

    w = float(mpmath.atan2(Q, P))
    ts = w + m * np.linspace(-20, 20, 4001)
    t0 = ts[int(np.argmax([float(gain(mpmath.mpf(t))) for t in ts]))]
    lo, hi = mpmath.mpf(t0) - m / 50, mpmath.mpf(t0) + m / 50
    phi = (mpmath.sqrt(5) - 1) / 2
    for _ in range(200):
        a, b = hi - phi * (hi - lo), lo + phi * (hi - lo)
        lo, hi = (lo, b) if gain(a) > gain(b) else (a, hi)
    return float(gain((lo + hi) / 2))


@pytest.mark.parametrize("m", MARGINS)
def test_lightly_damped_resonance_norm_matches_mpmath(m):
    r = 1.0 - m
    p, q = r * np.cos(0.7), r * np.sin(0.7)
    A = np.array([[p, -q], [q, p]])
    plant, k = open_loop(A, np.array([[1.0], [0.0]]), np.diag([1.0, 0.0]))
    ref = resonant_peak_mpmath(p, q, m)
    # The peak is off the pole angle: the level-set iteration has to move to it.
    for tol in (1e-9, 1e-6):
        got = advrob.hinf_norm(plant, k, rel_tol=tol)
        # Evaluating the response at the peak cancels to 1 - r: rounding ~ n eps / (1 - r).
        assert abs(got / ref - 1) <= tol + 4 * np.finfo(float).eps / m, (m, tol, got / ref - 1)


@pytest.mark.parametrize("m", MARGINS)
def test_lightly_damped_scalar_norm_is_the_closed_form(m):
    a = 1.0 - m
    plant, k = open_loop(np.array([[a]]), np.array([[1.0]]), np.eye(1))
    for tol in (1e-9, 1e-6):
        assert abs(advrob.hinf_norm(plant, k, rel_tol=tol) * (1.0 - a) - 1) <= tol


@pytest.mark.parametrize("b", [1e-120, 1e-40, 1e40, 1e120])
def test_tiny_and_huge_norms_are_the_closed_form(b):
    plant, k = open_loop(np.array([[0.5]]), np.array([[b]]), np.eye(1))
    assert abs(advrob.hinf_norm(plant, k, rel_tol=1e-9) / (2 * b) - 1) <= 1e-9
