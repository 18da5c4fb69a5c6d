"""Cost of the residual measurement in ``advrob.dare``: medians per call, well and ill conditioned.

The compensated (double-double) residual runs only where the plain float64 residual's rounding
bound could reach the tolerance; on well-conditioned problems it must not run, so their time
should not change. Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benches/bench_dare_measure.py
[CALLS]``; to compare two builds, run it alternately with each first on ``PYTHONPATH`` (a copy
of ``python/advrob`` with its built ``_core``), several rounds, as ``bench_overhead.py`` says.
Prints ``{case: median seconds per call}`` as JSON.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_properties import build_dare  # noqa: E402

import advrob  # noqa: E402

from conftest import random_system  # noqa: E402


def cases():
    """The timed problems: random well-conditioned (``n = 4, 50``) and one ill-conditioned."""
    rng = np.random.default_rng(20261213)
    return {
        "well n=4": random_system(rng, 4, 2),
        "well n=50": random_system(rng, 50, 10),
        "ill n=5 (seed 3)": build_dare("ill_conditioned", 5, 2, 3),
    }


def median_call(args, calls):
    """Median seconds of ``calls`` single calls of ``advrob.dare(*args)``."""
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        advrob.dare(*args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(calls: int = 400) -> None:
    out = {}
    for name, args in cases().items():
        advrob.dare(*args)  # warm up
        out[name] = median_call(args, calls if "50" not in name else max(calls // 10, 20))
    print(json.dumps(out))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 400)
