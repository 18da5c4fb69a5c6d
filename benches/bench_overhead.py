"""Call overhead of small problems (the Python <-> core boundary), as medians.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benches/bench_overhead.py [REPEAT] > after.json``.
To compare two builds in one session, run it alternately against each (the other one put first
on the path, e.g. ``PYTHONPATH=/tmp/base/python``, a copy of ``python/advrob`` with its built
``_core``), several rounds, and take the median over rounds: the machine is shared and noisy, so
only interleaved runs compare. Prints ``{case: [seconds per call, one per repeat]}`` as JSON.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

import advrob
from advrob.examples import integrator


def cases():
    """The timed calls: tiny solves where the binding's share of the time is largest."""
    sf, of = integrator("state_feedback", rho=0.5), integrator("output_feedback", rho=0.5)
    K, lqg = advrob.lqr(sf), advrob.lqg(of)
    A, B, Q, R = np.array([[1.0, 0.5], [0.0, 1.0]]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1)
    return {
        "dare n=2": lambda: advrob.dare(A, B, Q, R),
        "nominal_cost sf": lambda: advrob.nominal_cost(sf, K),
        "Plant.state_feedback": lambda: advrob.Plant.state_feedback(A, np.eye(2), np.eye(2), B, Q, R),
        "Controller.static": lambda: advrob.Controller.static([[-0.5, -1.0]]),
        "lqr": lambda: advrob.lqr(sf),
        "soft_cost sf": lambda: advrob.soft_cost(sf, K, 6.0),
        "nominal_cost of (lqg)": lambda: advrob.nominal_cost(of, lqg),
        "robust_controller sf": lambda: advrob.robust_controller(sf, 0.05),
    }


def per_call(fn, loops):
    """Seconds per call of ``fn`` over ``loops`` calls."""
    t0 = time.perf_counter()
    for _ in range(loops):
        fn()
    return (time.perf_counter() - t0) / loops


def main(repeat: int = 5) -> None:
    out = {}
    for name, fn in cases().items():
        loops = max(1, int(0.1 / per_call(fn, 3)))  # about 0.1 s per timing
        out[name] = [per_call(fn, loops) for _ in range(repeat)]
    print(json.dumps(out))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
