"""Ctrl-C takes effect within about a second in any single call, including inside a library
routine without checkpoints of its own (faer's QZ iteration, which the core runs where a stop
request can abandon it)."""

from __future__ import annotations

import _thread
import threading
import time

import numpy as np
import pytest

import advrob


def _unsolvable_dare(n: int):
    """An n-state DARE with an uncontrollable unit mode: the doubling fails, then the QZ of the
    2n x 2n pencil runs for seconds (about 13 s in all at n = 300 on the development machine)
    before reporting that no stabilizing solution exists."""
    rng = np.random.default_rng(0)
    A = rng.standard_normal((n, n))
    A[0, :] = 0.0
    A[:, 0] = 0.0
    A[0, 0] = 1.0
    B = rng.standard_normal((n, 3))
    B[0, :] = 0.0
    return A, B, np.eye(n), np.eye(3)


def test_ctrl_c_stops_a_large_dare_inside_its_qz():
    A, B, Q, R = _unsolvable_dare(300)
    after = 2.0
    timer = threading.Timer(after, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        advrob.dare(A, B, Q, R)
    elapsed = time.perf_counter() - start
    timer.cancel()
    assert elapsed < after + 1.0, elapsed


def test_ctrl_c_stops_a_large_dlyap_inside_its_stability_certificate():
    """A stable n = 1000 Stein equation: seconds of eigenvalue work (faer's QR iteration and
    symmetric eigensolver, Gelfand squarings) certify the loop before and after the solve."""
    rng = np.random.default_rng(0)
    n = 1000
    A = rng.standard_normal((n, n))
    A *= 0.9 / np.max(np.abs(np.linalg.eigvals(A)))
    after = 1.0
    timer = threading.Timer(after, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        advrob.dlyap(A, np.eye(n))
    elapsed = time.perf_counter() - start
    timer.cancel()
    assert elapsed < after + 1.0, elapsed
