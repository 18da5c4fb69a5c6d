"""Sweep throughput: the integrator study (examples/sweep_integrator.toml) locally and on Dask.

Run: ``.venv/bin/python benches/bench_sweep.py`` (add ``--settings state_feedback`` for the
cheap third of the study, where per-task overhead matters most). Prints design points per
second (one point = Algorithm 2's design, its NC and its AC at every evaluation budget) with 1
and 2 local threads and on a ``LocalCluster`` of two single-threaded worker processes, checks
that the three tables are identical, and measures the overhead per task two ways:

* null tasks: wall time of ``client.gather(client.map(identity, range(n)))`` divided by ``n``
  (and the same for the local thread pool);
* ``(cluster time - ideal) / tasks`` with ideal = 1-thread time / 2 workers.

Every time is a median over ``--repeat`` rounds, each round running the three backends in
turn; the cluster's start-up is timed separately.
The "cores busy" column is CPU time (this process, plus the workers' on the cluster) over wall
time: on a machine shared with other jobs it shows how much of the two cores a run got. "CPU
time per design" (wall x busy / designs) is the work each backend spends per design, less
sensitive to the machine's load.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import importlib
import math
import os
import resource
import statistics
import time
from pathlib import Path

import pandas as pd

sw = importlib.import_module("advrob.sweep")

ROOT = Path(__file__).resolve().parents[1]


def cpu_seconds():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed(fn, cpu):
    """Wall time of ``fn()``, CPU time over wall time, and the result."""
    c0, t0 = cpu(), time.perf_counter()
    out = fn()
    wall = time.perf_counter() - t0
    return wall, (cpu() - c0) / wall, out


def identity(x):
    return x


def null_local(n):
    with cf.ThreadPoolExecutor(2) as pool:
        t0 = time.perf_counter()
        list(pool.map(identity, range(n)))
        return time.perf_counter() - t0


def null_dask(client, n):
    t0 = time.perf_counter()
    client.gather(client.map(identity, range(n), pure=False))
    return time.perf_counter() - t0


BACKENDS = ("local, 1 thread", "local, 2 threads", "LocalCluster, 2 worker processes")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default=str(ROOT / "examples" / "sweep_integrator.toml"))
    p.add_argument("--settings", nargs="+", help="restrict the integrator settings")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--null-tasks", type=int, default=2000)
    p.add_argument("--chunk-size", type=int, help="points per task (default: sweep's automatic choice)")
    args = p.parse_args(argv)
    from distributed import Client, LocalCluster

    g = sw.load_study(args.config).grid
    plants = [q for q in g.plants if not args.settings or q.get("setting") in args.settings]
    n = len(plants) * len(g.eps_design)

    def run(**kw):
        grid = (g.factory, plants, g.eps_design, g.eps_eval)
        return sw.sweep(*grid, rel_tol=g.rel_tol, progress=False, chunk_size=args.chunk_size, **kw)

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None)
    with cluster, Client(cluster) as client:
        startup = time.perf_counter() - t0

        def cluster_cpu():
            return cpu_seconds() + sum(client.run(cpu_seconds).values())

        ref = run(workers=1)
        run(client=client)  # warm-up: imports advrob on the workers
        # Backends interleaved within each repeat, so a change in the machine's load hits all alike.
        samples = {b: [] for b in BACKENDS}
        for _ in range(args.repeat):
            options = ({"workers": 1}, {"workers": 2}, {"client": client})
            for backend, kw, cpu in zip(BACKENDS, options, (cpu_seconds, cpu_seconds, cluster_cpu)):
                wall, busy, table = timed(lambda: run(**kw), cpu)
                pd.testing.assert_frame_equal(table, ref, check_exact=True)
                samples[backend].append((wall, busy))
        tasks = math.ceil(n / (args.chunk_size or max(1, math.ceil(n / (16 * 2)))))  # sweep's chunking
        null_d = statistics.median(null_dask(client, args.null_tasks) for _ in range(args.repeat)) / args.null_tasks
    null_l = statistics.median(null_local(args.null_tasks) for _ in range(args.repeat)) / args.null_tasks
    med = {b: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for b, v in samples.items()}
    t1, tc = med[BACKENDS[0]][0], med[BACKENDS[2]][0]

    print(f"{n} design points ({len(ref)} rows), {os.cpu_count()} cores, median of {args.repeat}; tables identical")
    print("| backend | time (median) | designs/s | speed-up | cores busy | CPU time per design |")
    print("|---|---:|---:|---:|---:|---:|")
    for backend, (t, busy) in med.items():
        print(f"| {backend} | {t:.2f} s | {n / t:.1f} | {t1 / t:.2f}x | {busy:.2f} | {t * busy / n * 1e3:.1f} ms |")
    print(f"LocalCluster start-up: {startup:.2f} s; tasks per run: {tasks}")
    print(f"overhead per null task: LocalCluster {null_d * 1e3:.3f} ms, thread pool {null_l * 1e6:.1f} us")
    print(f"(cluster time - 1-thread time / 2) / tasks: {(tc - t1 / 2) / tasks * 1e3:.1f} ms")
    print(f"load average at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
