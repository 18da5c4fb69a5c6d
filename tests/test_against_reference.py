"""advrob's core against the independent numpy implementation in ``tests/reference``.

The reference was written separately from the Rust code, from the paper and the theory page
(docs/theory.rst), and is slow; here both compute the same designs on the paper's integrator, for all three settings,
and must agree on the level, the nominal cost and the adversarial cost.
"""

from __future__ import annotations

import numpy as np
import pytest

import advrob
from advrob.examples import integrator

from reference import numpy_ref as ref

BUILDERS = {
    "state_feedback": ref.integrator_state_feedback,
    "state_prediction": ref.integrator_state_prediction,
    "output_feedback": ref.integrator_output_feedback,
}


def _ref_costs(kind, rho, eps_design, eps_eval=0.1):
    plant = BUILDERS[kind](rho)
    res = ref.adv_control(plant, eps_design, kind)
    cl = ref.closed_loop(plant, res.controller)
    return res.gamma, ref.nominal_cost(cl), ref.adversarial_cost(cl, eps_eval)


@pytest.mark.parametrize("kind", sorted(BUILDERS))
@pytest.mark.parametrize("rho", [0.15, 0.5, 1.0])
def test_design_agrees_with_numpy_reference(kind, rho):
    eps = 0.05
    plant = integrator(kind, rho)
    d = advrob.robust_controller(plant, eps)
    nc = advrob.nominal_cost(plant, d.controller)
    ac = advrob.adversarial_cost(plant, d.controller, 0.1)
    g_ref, nc_ref, ac_ref = _ref_costs(kind, rho, eps)
    # Levels agree to the bracket tolerances; costs to what that level difference implies.
    assert d.gamma == pytest.approx(g_ref, rel=1e-6)
    assert nc == pytest.approx(nc_ref, rel=1e-6)
    assert ac == pytest.approx(ac_ref, rel=1e-6)


@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_nominal_design_agrees(kind):
    plant = integrator(kind, 0.5)
    K = advrob.robust_controller(plant, 0.0).controller
    ref_plant = BUILDERS[kind](0.5)
    ref_K = ref.nominal_controller(ref_plant, kind)
    nc_ref = ref.nominal_cost(ref.closed_loop(ref_plant, ref_K))
    assert advrob.nominal_cost(plant, K) == pytest.approx(nc_ref, rel=1e-10)


def test_soft_cost_and_power_agree_on_a_random_controller():
    rng = np.random.default_rng(7)
    plant = integrator("output_feedback", 0.5)
    base = advrob.lqg(plant)
    K = advrob.Controller(base.A + 0.01 * rng.standard_normal(base.A.shape), base.B, base.C, base.D)
    ref_plant = BUILDERS["output_feedback"](0.5)
    cl = ref.closed_loop(ref_plant, ref.Controller(K.A, K.B, K.C, K.D))
    for gamma in (60.0, 100.0):
        J, p = ref.soft_cost_and_power(cl, gamma)
        sc = advrob.soft_cost(plant, K, gamma)
        assert sc.cost == pytest.approx(J, rel=1e-9)
        assert sc.power == pytest.approx(p, rel=1e-8)
