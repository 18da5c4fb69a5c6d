"""Small DAREs through Python: ``advrob.dare`` vs scipy, its overhead, and ``dare_batch`` throughput.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benches/bench_small_dare.py [--repeat 11]``.
Prints Markdown tables of medians:

* ``advrob.dare`` against ``scipy.linalg.solve_discrete_are`` at n = 2, 4, 8, 16, 32
  (m = max(1, n/4), the systems of ``benches/bench_solvers.py``), interleaved per repeat;
  the same table splits ``advrob.dare`` into the binding and core (``advrob._core.dare`` on
  prepared arguments) and the Python wrapper around it (the difference);
* ``advrob.dare_batch`` on ``--batch`` random n = 2, m = 1 problems on 1 and 2 threads:
  verified solutions per second (every one checked ``ok``).

The machine is shared and noisy: each cell is the median of ``--repeat`` timings of a loop
sized to take about ``--target`` seconds.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import advrob  # noqa: E402
from advrob import _core  # noqa: E402

from conftest import random_system  # noqa: E402


def _per_call(fn, loops):
    t0 = time.perf_counter()
    for _ in range(loops):
        fn()
    return (time.perf_counter() - t0) / loops


def interleaved(fns, repeat, target):
    """Median seconds per call of each of ``fns``, the functions alternating per repeat."""
    loops = [max(1, int(target / max(_per_call(f, 3), 1e-7))) for f in fns]
    times = [[] for _ in fns]
    for _ in range(repeat):
        for f, n, t in zip(fns, loops, times):
            t.append(_per_call(f, n))
    return [statistics.median(t) for t in times]


def single_table(repeat, target):
    rows = ["| n | m | `advrob.dare` | `scipy` | speed-up | `_core.dare` | wrapper |", "|---:|---:|---:|---:|---:|---:|---:|"]
    for n in (2, 4, 8, 16, 32):
        m = max(1, n // 4)
        A, B, Q, R = random_system(np.random.default_rng(n), n, m)
        adv, sp, core = interleaved(
            [
                lambda: advrob.dare(A, B, Q, R),
                lambda: sla.solve_discrete_are(A, B, Q, R),
                lambda: _core.dare(A, B, Q, R, None, 1e-8, "auto", None),
            ],
            repeat,
            target,
        )
        rows.append(f"| {n} | {m} | {adv * 1e6:.2f} us | {sp * 1e6:.1f} us | {sp / adv:.1f}x | {core * 1e6:.2f} us | {(adv - core) * 1e6:.2f} us |")
    return "\n".join(rows)


def batch_table(repeat, k):
    rng = np.random.default_rng(2)
    systems = [random_system(rng, 2, 1, radius=1.2) for _ in range(k)]
    A, B, Q, R = (np.stack([s[i] for s in systems]) for i in range(4))
    rows = ["| threads | problems | time (median) | verified DAREs/s |", "|---:|---:|---:|---:|"]
    for threads in (1, 2):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            out = advrob.dare_batch(A, B, Q, R, threads=threads)
            times.append(time.perf_counter() - t0)
            assert bool(np.all(out.ok)), "every problem of the batch must be solved"
        t = statistics.median(times)
        rows.append(f"| {threads} | {k} | {t * 1e3:.1f} ms | {k / t:,.0f} |")
    return "\n".join(rows)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=11)
    p.add_argument("--target", type=float, default=0.05, help="seconds per timing")
    p.add_argument("--batch", type=int, default=200_000, help="problems per dare_batch call")
    args = p.parse_args()
    load = os.getloadavg()
    print(f"load average before: {load[0]:.2f}; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}\n")
    print(single_table(args.repeat, args.target), "\n")
    print(batch_table(args.repeat, args.batch), "\n")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
