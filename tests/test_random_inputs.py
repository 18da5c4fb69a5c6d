"""Seeded random inputs of random shapes and scales through every entry point.

Each call either returns finite numbers or raises an ``advrob.AdvrobError``; anything else
(a ``PanicException`` from Rust, a bare ``ValueError`` from numpy, a segfault) fails.
"""

from __future__ import annotations

import numpy as np
import pytest

import advrob

TRIALS = 150


def typed(f, *args, **kwargs):
    """Call ``f``; return its result, or None if it raised an advrob error."""
    try:
        return f(*args, **kwargs)
    except advrob.AdvrobError:
        return None


def random_dare_args(rng, trial):
    n, m = int(rng.integers(1, 5)), int(rng.integers(1, 4))
    shapes = [(n, n), (n, m), (n, n), (m, m)]
    if trial % 3 == 0:  # a wrong shape somewhere, sometimes empty
        shapes[int(rng.integers(0, 4))] = (int(rng.integers(0, 5)), int(rng.integers(0, 5)))
    mats = [rng.standard_normal(s) * 10.0 ** rng.uniform(-8, 8, size=s) for s in shapes]
    for i in (2, 3):
        if mats[i].shape[0] == mats[i].shape[1]:
            mats[i] = mats[i] @ mats[i].T
    if trial % 5 == 0:
        mats[3] = -mats[3]  # indefinite or negative R
    return mats


def random_plant_args(rng, trial):
    """Odd trials: arbitrary matrices (often violating the paper's assumptions); even trials:
    a well-posed plant (C1'D12 = 0, B0 D20' = 0, noise on every state and output)."""
    nx, nu, ny, nd = (int(rng.integers(1, 4)) for _ in range(4))
    if trial % 2 == 0:
        A = rng.standard_normal((nx, nx))
        A *= rng.uniform(0.5, 1.3) / max(abs(np.linalg.eigvals(A)))
        mats = dict(A=A, B0=np.hstack([np.eye(nx), np.zeros((nx, ny))]), B1=rng.standard_normal((nx, nd)),
                    B2=rng.standard_normal((nx, nu)), C1=np.vstack([np.eye(nx), np.zeros((nu, nx))]),
                    D12=np.vstack([np.zeros((nx, nu)), np.eye(nu)]), C2=rng.standard_normal((ny, nx)),
                    D20=np.hstack([np.zeros((ny, nx)), np.eye(ny)]), D21=0.3 * rng.standard_normal((ny, nd)))
        return mats, nu, ny
    nw, nz = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    shapes = dict(A=(nx, nx), B0=(nx, nw), B1=(nx, nd), B2=(nx, nu), C1=(nz, nx), D12=(nz, nu),
                  C2=(ny, nx), D20=(ny, nw), D21=(ny, nd))
    mats = {k: rng.standard_normal(sh) for k, sh in shapes.items()}
    if trial % 4 == 1:
        k = list(mats)[int(rng.integers(0, 9))]
        mats[k] = rng.standard_normal((int(rng.integers(0, 4)), int(rng.integers(0, 4))))
    return mats, nu, ny


@pytest.mark.parametrize("seed", [0, 1])
def test_solvers_on_random_inputs(seed):
    rng = np.random.default_rng(seed)
    for trial in range(TRIALS):
        mats = random_dare_args(rng, trial)
        sol = typed(advrob.dare, *mats)
        if sol is not None:
            assert np.all(np.isfinite(sol.x)) and sol.spectral_radius < 1
        W = mats[2] if mats[2].shape == mats[0].shape else mats[0]
        X = typed(advrob.dlyap, mats[0], W)
        if X is not None:
            assert np.all(np.isfinite(X))


@pytest.mark.parametrize("seed", [0, 1])
def test_synthesis_and_evaluation_on_random_plants(seed):
    rng = np.random.default_rng(100 + seed)
    solved = 0
    for trial in range(TRIALS // 3):
        mats, nu, ny = random_plant_args(rng, trial)
        plant = typed(advrob.Plant, **mats)
        if plant is None:
            continue
        K = typed(advrob.lqg, plant)
        if K is None:
            nk = int(rng.integers(0, 3))
            K = advrob.Controller(rng.standard_normal((nk, nk)), rng.standard_normal((nk, ny)),
                                  rng.standard_normal((nu, nk)), rng.standard_normal((nu, ny)))
        for f, extra in ((advrob.nominal_cost, ()), (advrob.adversarial_cost, (0.1,)), (advrob.hinf_norm, ())):
            r = typed(f, plant, K, *extra)
            assert r is None or np.isfinite(r)
        sc = typed(advrob.soft_cost, plant, K, 50.0)
        assert sc is None or (np.isfinite(sc.cost) and sc.power >= 0)
        d = typed(advrob.robust_controller, plant, 0.05)
        if d is not None:
            assert d.power <= 0.05 * (1 + 1e-6)
            assert advrob.adversarial_cost(plant, d.controller, 0.05) >= advrob.nominal_cost(plant, d.controller)
            solved += 1
    assert solved >= 5, "too few well-posed plants were solved for this test to mean anything"


def test_solvers_solve_a_fair_share():
    rng = np.random.default_rng(0)
    solved = sum(typed(advrob.dare, *random_dare_args(rng, t)) is not None for t in range(TRIALS))
    assert solved >= TRIALS // 4
