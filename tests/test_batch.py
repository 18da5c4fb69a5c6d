"""The batch entry points: same bits as one-at-a-time solves, failures kept, interruptible."""

from __future__ import annotations

import _thread
import threading
import time

import numpy as np
import pytest

import advrob
from advrob.batch import _study_jobs
from advrob.errors import AdvrobError, InvalidArgumentError, NoSolutionError, ShapeError

from conftest import dare_residual, random_system

SETTINGS = ("state_feedback", "state_prediction", "output_feedback")


def _stacks(rng, k, n, m):
    systems = [random_system(rng, n, m) for _ in range(k)]
    return [np.stack(mats) for mats in zip(*systems)]


def test_dare_batch_equals_single_solves_bitwise(rng):
    A, B, Q, R = _stacks(rng, 40, 4, 2)
    out = advrob.dare_batch(A, B, Q, R)
    assert out.ok.all() and out.x.shape == (40, 4, 4) and out.gain.shape == (40, 2, 4)
    for i in range(40):
        single = advrob.dare(A[i], B[i], Q[i], R[i])
        np.testing.assert_array_equal(out.x[i], single.x)
        np.testing.assert_array_equal(out.gain[i], single.gain)
        assert out.residual[i] == single.residual
        # Independent check: the residual recomputed in numpy and the closed loop's stability.
        assert dare_residual(A[i], B[i], Q[i], R[i], out.x[i]) < 1e-10
        assert max(abs(np.linalg.eigvals(A[i] - B[i] @ out.gain[i]))) < 1


def test_dare_batch_same_bits_for_any_thread_count(rng):
    A, B, Q, R = _stacks(rng, 64, 6, 2)
    S = 0.1 * rng.standard_normal((64, 6, 2))
    runs = [advrob.dare_batch(A, B, Q, R, S, threads=t) for t in (1, 2, 3)]
    for other in runs[1:]:
        np.testing.assert_array_equal(runs[0].x, other.x)
        np.testing.assert_array_equal(runs[0].gain, other.gain)


def test_dare_batch_keeps_failures_apart(rng):
    A, B, Q, R = _stacks(rng, 5, 3, 1)
    # Problem 2: an unstable mode the input cannot reach has no stabilizing solution.
    A[2] = np.diag([2.0, 0.5, 0.3])
    B[2] = np.array([[0.0], [1.0], [1.0]])
    out = advrob.dare_batch(A, B, Q, R, errors="return")
    assert out.ok.tolist() == [True, True, False, True, True]
    assert isinstance(out.errors[2], NoSolutionError)
    assert np.isnan(out.x[2]).all() and np.isnan(out.residual[2])
    assert all(e is None for i, e in enumerate(out.errors) if i != 2)
    with pytest.raises(NoSolutionError) as info:
        advrob.dare_batch(A, B, Q, R)
    assert info.value.details["batch_index"] == 2


def test_dare_batch_bad_input_is_named(rng):
    A, B, Q, R = _stacks(rng, 3, 2, 1)
    with pytest.raises(ShapeError, match="`A`"):
        advrob.dare_batch(A[0], B, Q, R)
    with pytest.raises(AdvrobError, match="B"):
        advrob.dare_batch(A, B[:2], Q, R)
    with pytest.raises(InvalidArgumentError, match="threads"):
        advrob.dare_batch(A, B, Q, R, threads=0)
    with pytest.raises(InvalidArgumentError, match="errors"):
        advrob.dare_batch(A, B, Q, R, errors="ignore")
    with pytest.raises(InvalidArgumentError, match="`Q`"):
        advrob.dare_batch(A, B, Q.astype(complex), R)
    bad = A.copy()
    bad[1, 0, 0] = np.nan
    out = advrob.dare_batch(bad, B, Q, R, errors="return")
    assert out.ok.tolist() == [True, False, True]
    assert out.errors[1].details["argument"] == "A"


def test_dare_batch_names_a_cross_term_stack_of_another_length(rng):
    A, B, Q, R = _stacks(rng, 3, 2, 1)
    # A shorter S was an index out of bounds in the binding (a PanicException), a longer one
    # silently cut to the batch.
    for k in (2, 4):
        with pytest.raises(InvalidArgumentError, match="`S`"):
            advrob.dare_batch(A, B, Q, R, np.zeros((k, 2, 1)))


def test_dare_batch_reads_any_memory_order_as_c_order(rng):
    # C-contiguous stacks are read in place, others through one copy: the same bits.
    A, B, Q, R = _stacks(rng, 6, 3, 2)
    want = advrob.dare_batch(A, B, Q, R)
    fortran = [np.asfortranarray(m) for m in (A, B, Q, R)]
    strided = [np.repeat(m, 2, axis=0)[::2] for m in (A, B, Q, R)]
    transposed = [np.ascontiguousarray(m.transpose(0, 2, 1)).transpose(0, 2, 1) for m in (A, B, Q, R)]
    for stacks in (fortran, strided, transposed):
        got = advrob.dare_batch(*stacks)
        np.testing.assert_array_equal(got.x, want.x)
        np.testing.assert_array_equal(got.gain, want.gain)


def test_dare_batch_does_not_modify_inputs(rng):
    A, B, Q, R = _stacks(rng, 4, 3, 1)
    copies = [m.copy() for m in (A, B, Q, R)]
    advrob.dare_batch(A, B, Q, R)
    for m, c in zip((A, B, Q, R), copies):
        np.testing.assert_array_equal(m, c)


def _serial_point(plant, eps, eps_eval):
    d = advrob.robust_controller(plant, eps)
    return d, advrob.nominal_cost(plant, d.controller), advrob.adversarial_cost(plant, d.controller, eps_eval)


@pytest.mark.parametrize("setting", SETTINGS)
def test_design_batch_equals_serial_designs_bitwise(setting):
    plants = [advrob.examples.integrator(setting, rho) for rho in (0.3, 0.7)]
    budgets = [0.0, 0.05, 0.2]
    jobs = [(p, e) for p in plants for e in budgets]
    got = advrob.robust_design_batch([p for p, _ in jobs], [e for _, e in jobs], eps_eval=0.1)
    for (plant, eps), point in zip(jobs, got):
        design, nc, ac = _serial_point(plant, eps, 0.1)
        assert point.kind == setting
        assert point.design.gamma == design.gamma and point.nominal_cost == nc and point.adversarial_cost == ac
        np.testing.assert_array_equal(point.design.controller.D, design.controller.D)
        np.testing.assert_array_equal(point.design.controller.A, design.controller.A)


def test_design_batch_same_bits_for_any_thread_count():
    plants = [advrob.examples.integrator("output_feedback", rho) for rho in np.linspace(0.2, 1.0, 6)]
    runs = [advrob.robust_design_batch(plants, 0.1, eps_eval=0.1, threads=t) for t in (1, 2)]
    assert [p.nominal_cost for p in runs[0]] == [p.nominal_cost for p in runs[1]]
    assert [p.adversarial_cost for p in runs[0]] == [p.adversarial_cost for p in runs[1]]


def test_design_batch_returns_failures_in_place():
    plant = advrob.examples.integrator("state_feedback", 0.5)
    got = advrob.robust_design_batch(plant, [0.05, -1.0, 0.1], errors="return")
    assert isinstance(got[1], InvalidArgumentError) and got[1].details["argument"] == "eps"
    assert got[0].design.eps == 0.05 and got[2].design.eps == 0.1
    assert got[0].adversarial_cost is None
    with pytest.raises(InvalidArgumentError) as info:
        advrob.robust_design_batch(plant, [0.05, -1.0])
    assert info.value.details["batch_index"] == 1
    with pytest.raises(ShapeError, match="eps_eval"):
        advrob.robust_design_batch([plant, plant], [0.1, 0.2], eps_eval=[0.1, 0.1, 0.1])
    with pytest.raises(InvalidArgumentError, match="plants"):
        advrob.robust_design_batch([plant, "integrator"], 0.1)


def test_study_jobs_evaluate_each_design_at_its_own_budgets_bitwise():
    """Per-job evaluation budgets (the core's study engine) against one-at-a-time calls."""
    plants = [advrob.examples.integrator(s, 0.5) for s in SETTINGS]
    budgets = [[0.1], [0.0, 0.05, 0.2], []]
    got = _study_jobs(plants, [0.05, 0.1, 0.0], budgets, threads=2)
    for plant, eps, evals, point in zip(plants, [0.05, 0.1, 0.0], budgets, got):
        design = advrob.robust_controller(plant, eps)
        assert point.eps_eval == tuple(evals) and point.design.gamma == design.gamma
        assert point.nominal_cost == advrob.nominal_cost(plant, design.controller)
        assert [a.cost for a in point.adversarial] == [advrob.adversarial_cost(plant, design.controller, e) for e in evals]
    with pytest.raises(ShapeError, match="eps_eval"):
        _study_jobs(plants, 0.1, [[0.1], [0.1]])


def test_study_jobs_fail_an_invalid_budget_alone_naming_it():
    plant = advrob.examples.integrator("state_feedback", 0.5)
    good, bad = _study_jobs(plant, [0.05, -1.0], [[0.1, -0.5, float("nan"), 0.2]] * 2)
    assert good.eps_eval[0] == 0.1 and good.eps_eval[3] == 0.2 and np.isnan(good.eps_eval[2])
    first, last = good.adversarial[0], good.adversarial[3]
    design = advrob.robust_controller(plant, 0.05).controller
    assert (first.cost, last.cost) == (advrob.adversarial_cost(plant, design, 0.1), advrob.adversarial_cost(plant, design, 0.2))
    for err in good.adversarial[1:3]:
        assert isinstance(err, InvalidArgumentError) and err.details["argument"] == "eps_eval" and "`eps_eval`" in str(err)
    assert isinstance(bad, InvalidArgumentError) and bad.details["argument"] == "eps"  # the design fails first
    with pytest.raises(TypeError, match="eps_eval"):
        _study_jobs(plant, 0.05, [["0.1"]])


def test_design_batch_honours_ctrl_c():
    """Ctrl-C (simulated with interrupt_main) stops a long batch within a chunk or two."""
    plants = [advrob.examples.integrator("output_feedback", r) for r in np.linspace(0.2, 1.0, 16)]
    start = time.perf_counter()
    advrob.robust_design_batch(plants, 0.1)
    per_job = (time.perf_counter() - start) / len(plants)
    many = plants * 40  # 640 jobs: tens of seconds if the interrupt were only seen at the end
    timer = threading.Timer(0.2, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        advrob.robust_design_batch(many, 0.1)
    elapsed = time.perf_counter() - start
    timer.cancel()
    assert elapsed < 0.25 * per_job * len(many), (elapsed, per_job * len(many))


def test_ctrl_c_stops_the_designs_in_flight_not_only_between_them():
    """Two designs of minutes each: Ctrl-C must stop them where they are, within about a second."""
    slow = [advrob.examples.cartpole(0.1), advrob.examples.cartpole(0.12)]
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        advrob.robust_design_batch(slow, 0.25, threads=2)
    elapsed = time.perf_counter() - start
    timer.cancel()
    assert elapsed < 0.5 + 1.0, elapsed
