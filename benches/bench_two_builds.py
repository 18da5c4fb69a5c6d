"""Two builds of advrob in one process, interleaved: small ``dare`` calls and ``dare_batch``.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benches/bench_two_builds.py BEFORE AFTER [--repeat 11]
[--sizes 2 4 8]`` (m = max(1, n/4)),
``BEFORE`` and ``AFTER`` each a ``python/advrob`` directory with its built ``_core`` (for
instance ``git archive <commit> python/advrob | tar -x -C /tmp/base`` plus that commit's wheel's
``advrob/_core.abi3.so``). Both are copied under other package names (the package imports
itself relatively, and each ``_core`` is its own shared library), so the two builds alternate
call by call in one process: on a shared, noisy machine only such timings compare. Prints the
median seconds per call of each build and their ratio, per case.
"""

from __future__ import annotations

import argparse
import importlib
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import random_system  # noqa: E402


def per_call(fn, loops):
    t0 = time.perf_counter()
    for _ in range(loops):
        fn()
    return (time.perf_counter() - t0) / loops


def cases(adv, batch, sizes):
    """The timed calls of one build: ``advrob.dare`` as in bench_small_dare.py, and a batch."""
    out = {}
    for n in sizes:
        system = random_system(np.random.default_rng(n), n, max(1, n // 4))
        out[f"dare n={n}"] = lambda s=system: adv.dare(*s)
    for threads in (1, 2):
        out[f"dare_batch {len(batch[0])} (n=2) threads={threads}"] = lambda t=threads: adv.dare_batch(*batch, threads=t)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    p.add_argument("--repeat", type=int, default=11)
    p.add_argument("--batch", type=int, default=50_000, help="n = 2 problems per dare_batch call")
    p.add_argument("--target", type=float, default=0.05, help="seconds per timing")
    p.add_argument("--sizes", type=int, nargs="+", default=[2, 4, 8], help="orders n of the dare cases")
    args = p.parse_args()
    rng = np.random.default_rng(2)
    systems = [random_system(rng, 2, 1, radius=1.2) for _ in range(args.batch)]
    batch = [np.stack([s[i] for s in systems]) for i in range(4)]
    root = Path(tempfile.mkdtemp())
    builds = {}
    for label, src in (("before", args.before), ("after", args.after)):
        shutil.copytree(src, root / f"advrob_{label}")
    sys.path.insert(0, str(root))
    for label in ("before", "after"):
        builds[label] = cases(importlib.import_module(f"advrob_{label}"), batch, args.sizes)
    fns = [(case, label, fn) for case in builds["before"] for label, fn in ((lb, builds[lb][case]) for lb in builds)]
    loops = {(c, lb): max(1, int(args.target / per_call(f, 3))) for c, lb, f in fns}
    times = {(c, lb): [] for c, lb, _ in fns}
    for _ in range(args.repeat):
        for c, lb, f in fns:
            times[(c, lb)].append(per_call(f, loops[(c, lb)]))
    print("| case | before | after | before / after |\n|---|---:|---:|---:|")
    for case in builds["before"]:
        b, a = (statistics.median(times[(case, lb)]) for lb in ("before", "after"))
        print(f"| {case} | {b * 1e6:.2f} us | {a * 1e6:.2f} us | {b / a:.2f} |")
    shutil.rmtree(root)


if __name__ == "__main__":
    main()
