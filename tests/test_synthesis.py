"""Synthesis and evaluation: the theory page's reference values and the defining identities."""

from __future__ import annotations

import numpy as np
import pytest

import advrob
from advrob.examples import integrator

from reference import numpy_ref as ref


def rel(a, b):
    return abs(a - b) / abs(b)


@pytest.fixture(scope="module")
def sf():
    return integrator("state_feedback", 0.5)


@pytest.fixture(scope="module")
def sp():
    return integrator("state_prediction", 0.5)


def test_reference_lqr(sf):
    K = advrob.lqr(sf)
    assert rel(advrob.nominal_cost(sf, K), 7.000000) < 1e-6
    assert rel(advrob.adversarial_cost(sf, K, 0.1), 13.194689) < 1e-6


def test_reference_state_feedback_design(sf):
    d = advrob.robust_controller(sf, 0.05)
    assert rel(d.gamma, 6.661452) < 1e-6
    assert rel(advrob.nominal_cost(sf, d.controller), 7.083380) < 1e-6
    assert rel(advrob.adversarial_cost(sf, d.controller, 0.1), 12.863535) < 1e-6
    assert d.power == pytest.approx(0.05, rel=1e-6)
    assert len(d.history) > 5


def test_reference_kalman_predictor(sp):
    L = advrob.kalman_predictor(sp)
    assert rel(advrob.nominal_cost(sp, L), 7.000000) < 1e-6
    assert rel(advrob.adversarial_cost(sp, L, 0.1), 13.050009) < 1e-6


@pytest.mark.parametrize("gamma", [4.0, 6.0, 25.0])
def test_lemma1_cost_equals_closed_loop_soft_cost(sf, gamma):
    l1 = advrob.lemma1(sf, gamma)
    sc = advrob.soft_cost(sf, l1.controller, gamma)
    assert rel(sc.cost, l1.cost) < 1e-12
    assert rel(float(np.trace(l1.M @ sf.B0 @ sf.B0.T)), l1.cost) < 1e-14


def test_adversarial_cost_at_least_nominal_and_eps_zero(sf):
    K = advrob.lqr(sf)
    nc = advrob.nominal_cost(sf, K)
    for eps in [0.01, 0.1, 1.0]:
        assert advrob.adversarial_cost(sf, K, eps) >= nc
    assert advrob.adversarial_cost(sf, K, 0.0) == pytest.approx(nc, rel=1e-14)


def test_power_decreases_in_gamma(sf):
    K = advrob.lqr(sf)
    powers = [advrob.soft_cost(sf, K, g).power for g in (4.9, 5, 6, 8, 12, 20, 50)]  # H-inf norm is 4.84
    assert all(a > b for a, b in zip(powers, powers[1:]))


def test_eps_design_is_best_at_its_own_budget(sf):
    eps_eval = 0.1
    designs = {e: advrob.robust_controller(sf, e).controller for e in (0.0, 0.02, 0.05, 0.1, 0.2, 0.5)}
    ac = {e: advrob.adversarial_cost(sf, K, eps_eval) for e, K in designs.items()}
    assert min(ac, key=ac.get) == 0.1, ac


def test_small_eps_converges_to_lqr(sf):
    F = advrob.lqr(sf).D
    gaps = [np.linalg.norm(advrob.robust_controller(sf, e).controller.D - F) for e in (1e-2, 1e-3, 1e-4, 1e-5)]
    # The gap shrinks like sqrt(eps): at least a factor 2 per decade of budget.
    assert all(b < 0.5 * a for a, b in zip(gaps, gaps[1:])), gaps
    assert gaps[-1] < 3e-3 * np.linalg.norm(F)


def test_hinf_norm_is_admissibility_threshold(sf):
    K = advrob.lqr(sf)
    g = advrob.hinf_norm(sf, K)
    advrob.soft_cost(sf, K, g * (1 + 1e-7))
    with pytest.raises(advrob.NoSolutionError):
        advrob.soft_cost(sf, K, g * (1 - 1e-6))


def test_gamma_below_feasible_is_refused(sf):
    g = advrob.gamma_min(sf)
    advrob.lemma1(sf, g * (1 + 1e-7))
    with pytest.raises(advrob.NoSolutionError) as info:
        advrob.lemma1(sf, 0.5 * g)
    assert info.value.details


def test_unstable_controller_nominal_cost_refused(sf):
    with pytest.raises(advrob.NotStableError) as info:
        advrob.nominal_cost(sf, advrob.Controller.static([[0.0, 0.0]]))
    assert info.value.details["spectral_radius"] >= 1


def test_controller_shape_mismatch_is_named(sf):
    with pytest.raises(advrob.ShapeError) as info:
        advrob.nominal_cost(sf, advrob.Controller.static([[0.0, 0.0, 0.0]]))
    assert info.value.details["argument"] == "controller"


def test_negative_budget_refused(sf):
    with pytest.raises(advrob.InvalidArgumentError) as info:
        advrob.robust_controller(sf, -0.1)
    assert info.value.details["argument"] == "eps"
    with pytest.raises(advrob.InvalidArgumentError):
        advrob.adversarial_cost(sf, advrob.lqr(sf), float("nan"))


@pytest.fixture(scope="module")
def of():
    return integrator("output_feedback", 0.5)


#: Relative width of Algorithm 2's final bracket on gamma, in advrob and in the numpy reference
#: alike (``robust_controller``'s and ``adv_control``'s ``rtol``).
BRACKET_RTOL = 1e-9


def _elasticity(plant, gamma, cost):
    """``|d log cost / d log gamma|`` of the soft design at ``gamma``, by central differences
    over a relative step 1e-6 (the costs' rounding, 1e-15, is 1e-9 of the differences)."""
    h = 1e-6
    lo, hi = (cost(advrob.soft_robust_controller(plant, gamma * (1 + s * h))) for s in (-1, 1))
    return abs(hi - lo) / (2 * h * cost(advrob.soft_robust_controller(plant, gamma)))


def test_reference_robust_predictor(sp):
    d = advrob.robust_controller(sp, 0.05)
    nc = advrob.nominal_cost(sp, d.controller)
    ac = advrob.adversarial_cost(sp, d.controller, 0.1)
    # The reference design's printed values (gamma, NC, AC), two-sided: within half a unit of their last digit.
    assert abs(d.gamma - 6.5403) <= 0.5e-4
    assert abs(nc - 7.0989) <= 0.5e-4
    assert abs(ac - 12.6678) <= 0.5e-4
    # The same design by the independent numpy reference. Both levels are roots of power = 0.05
    # bracketed to a relative BRACKET_RTOL, so they differ by at most 2 BRACKET_RTOL; a cost then
    # moves by its elasticity in gamma times that (measured here: 0.061 for NC, 0.025 for AC),
    # and by a factor 4 more for headroom (the reference's inner L-step stops at a gradient
    # tolerance, not at the exact minimizer).
    ref_plant = ref.integrator_state_prediction(0.5)
    r = ref.adv_control(ref_plant, 0.05, "state_prediction")
    cl = ref.closed_loop(ref_plant, r.controller)
    assert d.gamma == pytest.approx(r.gamma, rel=2 * BRACKET_RTOL)
    for cost, ours, theirs in [(lambda K: advrob.nominal_cost(sp, K), nc, ref.nominal_cost(cl)),
                               (lambda K: advrob.adversarial_cost(sp, K, 0.1), ac, ref.adversarial_cost(cl, 0.1))]:
        elasticity = _elasticity(sp, d.gamma, cost)
        assert 1e-3 < elasticity < 1.0  # the tolerance below is not vacuous, nor loose
        assert ours == pytest.approx(theirs, rel=4 * elasticity * 2 * BRACKET_RTOL + 1e-13)


def _with_d21(plant, d21):
    m = plant.matrices()
    m["D21"] = d21
    return advrob.Plant(**m)


@pytest.mark.parametrize("gamma", [15.0, 25.0, 60.0])
def test_output_feedback_value_equals_closed_loop_when_d21_is_zero(of, gamma):
    plant = _with_d21(of, np.zeros_like(of.D21))
    d = advrob.soft_robust_design(plant, gamma)
    assert d.soft_cost == pytest.approx(d.algorithm_value, rel=1e-10)
    assert advrob.soft_cost(plant, d.controller, gamma).cost == pytest.approx(d.soft_cost, rel=1e-12)
    assert d.gradient_norm < 1e-6


def test_output_feedback_value_differs_from_closed_loop_when_d21_is_nonzero(of):
    d = advrob.soft_robust_design(of, 25.0)
    assert d.algorithm_value == pytest.approx(22.8672, abs=1e-4)
    assert d.soft_cost == pytest.approx(22.8839, abs=1e-4)


@pytest.mark.parametrize("kind, nominal", [("state_prediction", advrob.kalman_predictor), ("output_feedback", advrob.lqg)])
def test_small_eps_designs_approach_the_nominal_cost(kind, nominal):
    plant = integrator(kind, 0.5)
    nc0 = advrob.nominal_cost(plant, nominal(plant))
    gaps = [advrob.nominal_cost(plant, advrob.robust_controller(plant, e).controller) - nc0 for e in (1e-2, 1e-3, 1e-4)]
    assert all(g >= -1e-9 * nc0 for g in gaps), gaps  # the nominal design is nominally optimal
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-3 * nc0


def test_output_feedback_infeasible_level_is_refused(of):
    with pytest.raises(advrob.NoSolutionError) as info:
        advrob.soft_robust_controller(of, 2.0)
    assert info.value.details


def test_designs_are_admissible_at_their_level(sp, of):
    for plant, gamma in ((sp, 5.0), (of, 15.0)):
        K = advrob.soft_robust_controller(plant, gamma)
        assert advrob.hinf_norm(plant, K) < gamma


def test_statespace_round_trip(of):
    control = pytest.importorskip("control", reason="python-control is the optional `control` extra")
    K = advrob.lqg(of)
    sys = K.to_statespace(dt=1.0)
    assert isinstance(sys, control.StateSpace) and sys.dt == 1.0
    back = advrob.Controller.from_statespace(sys)
    assert np.array_equal(back.A, K.A) and np.array_equal(back.D, K.D)
    with pytest.raises(advrob.InvalidArgumentError):
        advrob.Controller.from_statespace(control.ss(-1.0, 1.0, 1.0, 0.0))  # continuous time


# --- issue "Verified means verified", items 6(a) and 7 --------------------------------------


def _cancelling_predictor(noise: float = 0.1) -> advrob.Plant:
    """x+ = 0.9 x + w1 + d, y = [x + w2; d + noise w3]: L = [l, -1] cancels d (B1 + L D21 = 0)."""
    return advrob.Plant.state_prediction(
        [[0.9]], [[1.0, 0.0, 0.0]], [[1.0]], [[1.0], [0.0]], [[0.0, 1.0, 0.0], [0.0, 0.0, noise]], [[0.0], [1.0]]
    )


def test_state_prediction_with_exact_state_measurement_is_usable():
    # Item 7: C2 = I, D20 = D21 = 0 also has the state-feedback structure; the requested kind
    # must be honoured by every call.
    A = np.array([[1.0, 0.5], [0.0, 0.8]])
    B0 = np.array([[1.0, 0.0], [0.3, 1.0]])
    B1 = np.array([[0.5], [1.0]])
    p = advrob.Plant.state_prediction(A, B0, B1, np.eye(2), np.zeros((2, 2)), np.zeros((2, 1)))
    assert p.kind == "state_prediction"
    L = advrob.kalman_predictor(p)
    # Measuring the state exactly, the one-step predictor is L = -A (error e+ = B0 w + B1 d).
    assert np.allclose(L.D, -A, atol=1e-9)
    # Independent closed form of the nominal cost: tr(B0 B0') with At = A + L = 0.
    assert advrob.nominal_cost(p, L) == pytest.approx(np.trace(B0 @ B0.T), rel=1e-9)
    K = advrob.soft_robust_controller(p, 10.0)
    At = A + K.D
    assert max(abs(np.linalg.eigvals(At))) < 1.0
    # The same matrices posed as state feedback remain state feedback when inferred.
    q = advrob.Plant(**p.matrices())
    assert q.kind == "state_feedback"


@pytest.mark.parametrize("gamma", [0.031, 1e-3, 1e-6])
def test_predictor_that_cancels_the_adversary_is_feasible_at_small_levels(gamma):
    # Item 6(a): refused at 1e-6 before (the cold start gave up at 1e6 * gamma).
    p = _cancelling_predictor()
    L = advrob.soft_robust_controller(p, gamma).D
    At, B1t = p.A + L @ p.C2, p.B1 + L @ p.D21
    assert max(abs(np.linalg.eigvals(At))) < 1.0
    # Independent admissibility check: Y = I + At'(Y + Y B1t Phi^-1 B1t'Y) At >= I, so
    # Phi = gamma^2 - B1t'Y B1t > 0 needs |B1t| < gamma.
    assert np.linalg.norm(B1t) < gamma


def test_gamma_inf_is_about_zero_when_the_adversary_is_cancelled():
    from advrob.paper import bounds as bd

    g = bd.gamma_inf(_cancelling_predictor(), rel_tol=1e-6)
    assert 0.0 < g <= 1e-5
    L = advrob.soft_robust_controller(_cancelling_predictor(), g).D
    assert np.linalg.norm(_cancelling_predictor().B1 + L @ _cancelling_predictor().D21) < g


def _exact_measurement_predictor():
    """A 2-state predictor that measures the state exactly (C2 invertible, D20 = D21 = 0).

    Its optimal predictor is the one-step one, L = -A C2^-1 (error e+ = B0 w + B1 d), so
    gamma_inf = sigma_max(B1) and the soft cost at gamma has the closed form
    tr(B0' (I - B1 B1' / gamma^2)^-1 B0) (the adversary's best response to each w).
    """
    A = np.array([[-0.5856577998413593, -0.47258767675848407], [0.5863372815313004, -0.663535198304047]])
    B0 = np.array([[-1.6051493968851136, 0.7293494040178566], [0.8061393585150219, -0.476376747401162]])
    B1 = np.array([[0.16333994554129863, -1.2926461227593415], [-0.4718131547409021, 1.377950952722521]])
    C2 = np.array([[0.13573073406713437, 2.310363486795888], [-0.7871927421571577, 0.5802844167243075]])
    return advrob.Plant.state_prediction(A, B0, B1, C2, np.zeros((2, 2)), np.zeros((2, 2)))


@pytest.mark.parametrize("margin", [3e-5, 1e-4, 3e-4, 1e-3, 2e-3, 3e-3, 1e-2])
def test_predictor_design_just_above_gamma_inf_matches_the_closed_form(margin):
    # Before, Algorithm 1's alternation cycled at its map's rounding floor (gain residual
    # 1e-9..1e-5, above its 1e-10 tolerance) and the levels 3e-5..1e-3 above gamma_inf were
    # refused after a 41-level continuation (NotConvergedError).
    p = _exact_measurement_predictor()
    gamma = np.linalg.svd(p.B1, compute_uv=False)[0] * (1.0 + margin)
    design = advrob.soft_robust_design(p, gamma)
    closed_form = np.trace(p.B0.T @ np.linalg.solve(np.eye(2) - p.B1 @ p.B1.T / gamma**2, p.B0))
    assert design.soft_cost == pytest.approx(closed_form, rel=1e-10)
    # The one-step predictor, whatever the conditioning of Y near the boundary.
    assert np.allclose(design.controller.D @ p.C2, -p.A, atol=1e-6)
    assert design.final_change <= 1e-4
