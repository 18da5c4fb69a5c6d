"""advrob.dare / advrob.dlyap vs scipy, called from Python, same process, same systems.

Run: ``.venv/bin/python benches/bench_solvers.py`` (after ``./test.sh`` or ``./run.sh`` built
the extension). Prints a Markdown table of medians, the speed ratio and both residuals.
The machine is noisy: each cell is the median of ``--repeat`` timings of a loop sized so that
one timing takes about ``--target`` seconds; advrob and scipy alternate per repeat so drift hits
both alike.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy
import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import advrob  # noqa: E402
from conftest import dare_residual, random_system  # noqa: E402


def _loops_for(fn, target):
    t0 = time.perf_counter()
    fn()
    one = max(time.perf_counter() - t0, 1e-7)
    return max(1, int(target / one))


def _time(fn, loops):
    t0 = time.perf_counter()
    for _ in range(loops):
        fn()
    return (time.perf_counter() - t0) / loops


def compare(fa, fb, repeat, target):
    """Median seconds per call of ``fa`` and ``fb``, interleaved."""
    la, lb = _loops_for(fa, target), _loops_for(fb, target)
    ta, tb = [], []
    for _ in range(repeat):
        ta.append(_time(fa, la))
        tb.append(_time(fb, lb))
    return statistics.median(ta), statistics.median(tb)


def stein_residual(A, W, X):
    axa = A @ X @ A.T
    return np.linalg.norm(axa + W - X) / (np.linalg.norm(axa) + np.linalg.norm(W) + np.linalg.norm(X))


def bench_dare(sizes, repeat, target):
    rng = np.random.default_rng(0)
    rows = []
    for n in sizes:
        A, B, Q, R = random_system(rng, n, max(1, n // 4))
        t_adv, t_sp = compare(lambda: advrob.dare(A, B, Q, R), lambda: sla.solve_discrete_are(A, B, Q, R), repeat, target)
        r_adv = dare_residual(A, B, Q, R, advrob.dare(A, B, Q, R).x)
        r_sp = dare_residual(A, B, Q, R, sla.solve_discrete_are(A, B, Q, R))
        rows.append((n, max(1, n // 4), t_adv, t_sp, r_adv, r_sp))
    return rows


def bench_dlyap(sizes, repeat, target):
    rng = np.random.default_rng(1)
    rows = []
    for n in sizes:
        A = rng.standard_normal((n, n))
        A *= 0.95 / max(abs(np.linalg.eigvals(A)))
        W = np.eye(n)
        t_adv, t_sp = compare(lambda: advrob.dlyap(A, W), lambda: sla.solve_discrete_lyapunov(A, W), repeat, target)
        rows.append((n, n, t_adv, t_sp, stein_residual(A, W, advrob.dlyap(A, W)),
                     stein_residual(A, W, sla.solve_discrete_lyapunov(A, W))))
    return rows


def table(title, rows):
    out = [f"### {title}", "", "| n | m | advrob (median) | scipy (median) | speed-up | residual advrob | residual scipy |",
           "|---:|---:|---:|---:|---:|---:|---:|"]
    for n, m, ta, ts, ra, rs in rows:
        out.append(f"| {n} | {m} | {ta * 1e6:.1f} us | {ts * 1e6:.1f} us | {ts / ta:.1f}x | {ra:.1e} | {rs:.1e} |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[2, 4, 8, 16, 32, 64, 128])
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--target", type=float, default=0.2, help="seconds per timing")
    args = p.parse_args(argv)
    print(f"machine: {platform.machine()} {platform.processor() or ''}, python {platform.python_version()}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}, advrob {advrob.__version__}")
    print(table("dare (m = max(1, n/4))", bench_dare(args.sizes, args.repeat, args.target)))
    print()
    print(table("dlyap (W = I, rho(A) = 0.95)", bench_dlyap(args.sizes, args.repeat, args.target)))


if __name__ == "__main__":
    main()
