"""advrob.dare / advrob.dlyap vs scipy and SLICOT (slycot, python-control), same process, same systems.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benches/bench_solvers.py [--out FILE.md]`` (after
``./test.sh`` or ``./run.sh`` built the extension). Prints Markdown tables of medians, the
speed ratios and every residual: dare against

* ``scipy.linalg.solve_discrete_are``;
* ``control.dare(..., method="slycot")``: python-control's wrapper, which checks shapes and
  symmetry in Python, calls SLICOT **SG02AD** (the generalized-pencil solver, with ``E = I``),
  then forms the closed-loop eigenvalues in a Python loop and solves for the gain;
* ``slycot.sb02od(n, m, A, B, Q, R, "D")``: SLICOT **SB02OD** called directly, the Fortran
  solver with only slycot's argument handling around it;

and a flops-based estimate of how far each advrob solve is from the machine's single-core peak.
The machine is noisy: each cell is the median of ``--repeat`` timings of a loop sized so that
one timing takes about ``--target`` seconds; the solvers alternate per repeat so drift hits all
alike. ``--out`` also writes the tables, with the command and the versions, to a file.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import control
import numpy as np
import scipy
import scipy.linalg as sla
import slycot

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


def compare(*fns, repeat, target):
    """Median seconds per call of each of ``fns``, interleaved per repeat."""
    loops = [_loops_for(f, target) for f in fns]
    times = [[] for _ in fns]
    for _ in range(repeat):
        for f, n, t in zip(fns, loops, times):
            t.append(_time(f, n))
    return [statistics.median(t) for t in times]


def peak_flops():
    """Single-core peak in flop/s: FMA units x SIMD width x 2 x clock (from /proc/cpuinfo).

    Assumes two FMA units per core, AVX-512 (8 doubles) when the CPU reports ``avx512f``, else
    AVX2 (4 doubles); the clock is the reported MHz. An optimistic ceiling, not a measurement.
    """
    info = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    mhz = next((float(l.split(":")[1]) for l in info.splitlines() if l.startswith("cpu MHz")), 2000.0)
    width = 8 if "avx512f" in info else 4
    return 2 * width * 2 * mhz * 1e6


def dare_flops(n, m, iterations):
    """Flops of advrob's doubling path: per step ``I + GH`` (2n^3), its LU (2n^3/3), the solve
    for ``W^-1 [A G]`` (4n^3), ``H + A'HW^-1A`` (4n^3), ``G + AW^-1GA'`` (4n^3), ``AW^-1A``
    (2n^3); then the start-up transformation and verification (products, LU, the closed loop's
    eigenvalues: about 25n^3 + 10n^2 m)."""
    return (2 + 2 / 3 + 4 + 4 + 4 + 2) * n**3 * iterations + 25 * n**3 + 10 * n**2 * m


def stein_residual(A, W, X):
    axa = A @ X @ A.T
    return np.linalg.norm(axa + W - X) / (np.linalg.norm(axa) + np.linalg.norm(W) + np.linalg.norm(X))


def _control_dare(A, B, Q, R):
    """python-control's ``dare``: its Python checks around SLICOT SG02AD (not SB02OD)."""
    return control.dare(A, B, Q, R, method="slycot")[0]


def _sb02od(A, B, Q, R):
    """SLICOT SB02OD through slycot, nothing else: discrete, Q and R given (not factored)."""
    return slycot.sb02od(A.shape[0], B.shape[1], A, B, Q, R, "D")[0]


#: The dare competitors, in column order: (column label, solve(A, B, Q, R) -> X).
DARE_SOLVERS = (
    ("advrob", lambda A, B, Q, R: advrob.dare(A, B, Q, R).x),
    ("scipy", lambda A, B, Q, R: sla.solve_discrete_are(A, B, Q, R)),
    ("control.dare", _control_dare),
    ("sb02od", _sb02od),
)


def bench_dare(sizes, repeat, target):
    rng = np.random.default_rng(0)
    rows = []
    for n in sizes:
        m = max(1, n // 4)
        A, B, Q, R = random_system(rng, n, m)
        # f=f: a comprehension's variable is read when the lambda runs, so each keeps its own solver.
        calls = [lambda f=f: f(A, B, Q, R) for _, f in DARE_SOLVERS]
        times = compare(*calls, repeat=repeat if n <= 64 else max(3, repeat // 2), target=target)
        residuals = [dare_residual(A, B, Q, R, call()) for call in calls]
        rows.append((n, m, times, residuals, dare_flops(n, m, advrob.dare(A, B, Q, R).iterations)))
    return rows


def bench_dlyap(sizes, repeat, target):
    rng = np.random.default_rng(1)
    rows = []
    for n in sizes:
        A = rng.standard_normal((n, n))
        A *= 0.95 / max(abs(np.linalg.eigvals(A)))
        W = np.eye(n)
        t_adv, t_sp = compare(lambda: advrob.dlyap(A, W), lambda: sla.solve_discrete_lyapunov(A, W),
                              repeat=repeat, target=target)
        rows.append((n, n, t_adv, t_sp, stein_residual(A, W, advrob.dlyap(A, W)),
                     stein_residual(A, W, sla.solve_discrete_lyapunov(A, W))))
    return rows


def dare_table(rows):
    """Markdown: per n the median times, advrob's speed-up against each competitor, every
    solver's residual (our normalization, recomputed in numpy) and advrob's share of peak."""
    peak = peak_flops()
    names = [name for name, _ in DARE_SOLVERS]
    others = names[1:]
    header = (["n", "m"] + [f"`{x}`" for x in names] + [f"advrob vs `{x}`" for x in others]
              + [f"residual `{x}`" for x in names] + ["advrob GFLOP/s", "peak-bound time", "of peak"])
    out = ["### dare (m = max(1, n/4)): advrob vs scipy vs control.dare (SG02AD) vs slycot.sb02od (SB02OD)", "",
           "| " + " | ".join(header) + " |", "|" + "---:|" * len(header)]
    for n, m, times, residuals, flops in rows:
        ta = times[0]
        cells = ([str(n), str(m)] + [_us(t) for t in times] + [f"{t / ta:.1f}x" for t in times[1:]]
                 + [f"{r:.1e}" for r in residuals]
                 + [f"{flops / ta / 1e9:.2f}", _us(flops / peak), f"{100 * flops / peak / ta:.1f}%"])
        out.append("| " + " | ".join(cells) + " |")
    out.append("")
    out.append(f"Peak-bound time: advrob's flop count (`dare_flops`) at the single-core peak "
               f"{peak / 1e9:.0f} GFLOP/s (`peak_flops`).")
    return "\n".join(out)


def _us(seconds):
    return f"{seconds * 1e6:.1f} us" if seconds < 1e-2 else f"{seconds * 1e3:.1f} ms"


def table(title, rows):
    out = [f"### {title}", "", "| n | m | advrob (median) | scipy (median) | speed-up | residual advrob | residual scipy |",
           "|---:|---:|---:|---:|---:|---:|---:|"]
    for n, m, ta, ts, ra, rs in rows:
        out.append(f"| {n} | {m} | {ta * 1e6:.1f} us | {ts * 1e6:.1f} us | {ts / ta:.1f}x | {ra:.1e} | {rs:.1e} |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[2, 4, 8, 16, 32, 64, 128, 256])
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--target", type=float, default=0.2, help="seconds per timing")
    p.add_argument("--out", type=Path, help="also write the report (command, versions, tables) here")
    args = p.parse_args(argv)
    report = "\n".join([
        f"command: OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', '(unset)')} "
        f".venv/bin/python benches/bench_solvers.py {' '.join(sys.argv[1:] if argv is None else argv)}",
        f"date: {time.strftime('%Y-%m-%d %H:%M')}; load average before: {_load()}",
        f"machine: {platform.machine()} {platform.processor() or ''}, python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}, control {control.__version__}, "
        f"slycot {slycot.__version__}, advrob {advrob.__version__}",
        "",
        dare_table(bench_dare(args.sizes, args.repeat, args.target)),
        "",
        table("dlyap (W = I, rho(A) = 0.95)", bench_dlyap(args.sizes, args.repeat, args.target)),
        "",
        f"load average after: {_load()}",
    ])
    print(report)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(report + "\n")


def _load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"


if __name__ == "__main__":
    main()
