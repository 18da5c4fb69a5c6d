"""Mixed H2/H-infinity synthesis by LMIs: every norm it reports checked by an independent
closed-loop evaluation in numpy/scipy (Lyapunov equation for H2, a frequency sweep for H-infinity)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import solve_discrete_lyapunov

import advrob
from advrob.baselines.mixed import hinf_optimum, mixed_h2_hinf, mixed_lmi

pytest.importorskip("cvxpy")


def closed_loop_numpy(plant, K):
    """(Acl, B0cl, B1cl, Ccl, D0cl, D1cl), built here from the plant and controller matrices."""
    p = plant
    A = np.block([[p.A + p.B2 @ K.D @ p.C2, p.B2 @ K.C], [K.B @ p.C2, K.A]])
    B0 = np.vstack([p.B0 + p.B2 @ K.D @ p.D20, K.B @ p.D20])
    B1 = np.vstack([p.B1 + p.B2 @ K.D @ p.D21, K.B @ p.D21])
    C = np.hstack([p.C1 + p.D12 @ K.D @ p.C2, p.D12 @ K.C])
    return A, B0, B1, C, p.D12 @ K.D @ p.D20, p.D12 @ K.D @ p.D21


def h2_squared(plant, K):
    A, B0, _, C, D0, _ = closed_loop_numpy(plant, K)
    assert max(abs(np.linalg.eigvals(A))) < 1
    S = solve_discrete_lyapunov(A, B0 @ B0.T)
    return float(np.trace(C @ S @ C.T + D0 @ D0.T))


def hinf_grid(plant, K, points=4000):
    """Largest singular value of the adversary-to-z map on a frequency grid: a lower bound."""
    A, _, B1, C, _, D1 = closed_loop_numpy(plant, K)
    n = A.shape[0]
    best = 0.0
    for w in np.linspace(0.0, np.pi, points):
        G = C @ np.linalg.solve(np.exp(1j * w) * np.eye(n) - A, B1) + D1
        best = max(best, float(np.linalg.svd(G, compute_uv=False)[0]))
    return best


@pytest.fixture(scope="module")
def integrator():
    return advrob.examples.integrator("output_feedback", rho=0.5)


def test_loose_bound_gives_the_h2_optimum_lqg(integrator):
    lqg_cost = advrob.nominal_cost(integrator, advrob.lqg(integrator))
    d = mixed_h2_hinf(integrator, 1e4)
    assert d.feasible_at_request and d.bound == 1e4
    assert d.nominal_cost == pytest.approx(lqg_cost, rel=1e-3)  # 21.75, the theory page's LQG value
    assert d.nominal_cost >= lqg_cost * (1 - 1e-9)  # nothing beats the H2 optimum


def test_reported_norms_match_an_independent_evaluation(integrator):
    d = mixed_h2_hinf(integrator, 50.0)
    assert d.feasible_at_request
    assert d.nominal_cost == pytest.approx(h2_squared(integrator, d.controller), rel=1e-8)
    assert d.h2_norm == pytest.approx(np.sqrt(d.nominal_cost), rel=1e-12)
    grid = hinf_grid(integrator, d.controller)
    assert grid <= d.hinf_norm * (1 + 1e-7) and grid >= d.hinf_norm * (1 - 1e-3)
    assert d.hinf_norm < 50.0
    # The LMI value is only an upper bound on the H2 cost (the common Lyapunov matrix).
    assert d.lmi_h2_bound**2 >= d.nominal_cost * (1 - 1e-6)
    assert d.spectral_radius < 1


def test_tighter_bound_costs_more_h2(integrator):
    # Here w and the adversary enter alike, so the common Lyapunov matrix ties the H2 cost to the
    # bound even where the bound exceeds the achieved norm (the LMIs' conservatism).
    loose, tight = mixed_h2_hinf(integrator, 1e3), mixed_h2_hinf(integrator, 40.0)
    assert loose.hinf_norm <= 1e3 and tight.hinf_norm <= 40.0
    assert tight.nominal_cost > loose.nominal_cost * (1 + 1e-3)
    assert tight.nominal_cost == pytest.approx(h2_squared(integrator, tight.controller), rel=1e-8)


def test_infeasible_bound_is_raised_to_the_nearest_feasible_one(integrator):
    opt = hinf_optimum(integrator)
    # No controller beats the optimum: the nominal and robust designs' verified norms are above it.
    assert advrob.hinf_norm(integrator, advrob.lqg(integrator)) >= opt.gamma
    assert opt.gamma <= opt.hinf_norm <= opt.gamma * (1 + 1e-3) * (1 + 1e-4)
    assert hinf_grid(integrator, opt.controller) <= opt.hinf_norm * (1 + 1e-7)
    d = mixed_h2_hinf(integrator, 0.5 * opt.gamma, rel_tol=1e-2)
    assert not d.feasible_at_request and d.history[0][1] != "feasible"
    assert d.hinf_optimum == pytest.approx(opt.gamma, rel=1e-6)
    assert d.bound >= opt.gamma and d.hinf_norm <= d.bound * (1 + 1e-4)
    assert d.nominal_cost == pytest.approx(h2_squared(integrator, d.controller), rel=1e-8)
    # Nearest: a bound 2 % lower was tried and refused, the returned one passed.
    refused = [g for g, outcome in d.history if outcome != "feasible"]
    assert max(refused) >= d.bound * (1 - 2e-2)
    assert (d.bound, "feasible") in d.history


def test_lmi_solution_at_an_infeasible_level_is_refused(integrator):
    with pytest.raises(advrob.NoSolutionError) as err:
        mixed_lmi(integrator, 2.0)  # below the H-infinity optimum (about 6.19)
    assert err.value.details["status"] in ("infeasible", "infeasible_inaccurate", "solver_error")


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "20"])
def test_bad_bound_is_a_typed_error(integrator, bad):
    with pytest.raises(advrob.InvalidArgumentError, match="hinf_bound"):
        mixed_h2_hinf(integrator, bad)
    with pytest.raises(advrob.InvalidArgumentError, match="gamma"):
        mixed_lmi(integrator, bad)


def test_missing_cvxpy_names_the_extra(integrator, monkeypatch):
    monkeypatch.setitem(sys.modules, "cvxpy", None)  # makes `import cvxpy` raise ImportError
    with pytest.raises(ImportError, match=r"advrob\[baselines\]"):
        mixed_lmi(integrator, 50.0)


def test_core_package_does_not_import_cvxpy():
    code = "import sys, advrob, advrob.baselines.mixed, advrob.paper.experiments, advrob.paper.figure4; print('cvxpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False"]


def test_hinf_optimum_recovers_a_controller_where_the_solver_fails_at_the_first_margin():
    """Figure 4's cart-pole at l0 = 0.9: the controller at the LMI optimum is unstable (a
    boundary point), and Clarabel failed on the strictly feasible problem at 1e-3 above it on
    this project's AMD EPYC machine, which ended `./run.sh` in a traceback; a wider level is
    tried instead. The norm is advrob.hinf_norm's, an independent evaluation of the loop."""
    from advrob.baselines.mixed import BOUND_SLACK, RECOVERY_WIDENING, hinf_optimum
    from advrob.paper.figure4 import _figure4_plant

    plant = _figure4_plant(0.9, 0.1)
    opt = hinf_optimum(plant)
    assert 1090 < opt.gamma < 1100  # measured 1095.587
    assert opt.gamma * (1 - 1e-6) <= opt.hinf_norm <= opt.gamma * (1 + max(RECOVERY_WIDENING) * 1e-3) * BOUND_SLACK
    assert opt.hinf_norm == advrob.hinf_norm(plant, opt.controller)
