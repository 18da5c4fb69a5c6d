"""The full Figure 2 data (three settings, every rho and eps design, NC and AC): advrob vs numpy.

Run: ``.venv/bin/python benches/bench_figure2.py``. Prints

- the median wall time of ``advrob.paper.figure2.figure2_data`` (all designs through the batch
  path, both cores) and of the same call with one rayon thread (``RAYON_NUM_THREADS=1`` in a
  child process, so the pool is fresh);
- the independent numpy/scipy implementation of the same algorithms (``tests/reference``:
  Algorithm 2, closed-loop NC and AC) on a deterministic sample of the figure's jobs, its time
  per job against advrob's on the same sample, and the whole figure extrapolated from it
  (labelled as such: the reference needs minutes for the whole figure).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import advrob  # noqa: E402
from advrob.paper import designs, figure2  # noqa: E402

from reference import numpy_ref as ref  # noqa: E402

REF_PLANTS = {
    "state_feedback": ref.integrator_state_feedback,
    "state_prediction": ref.integrator_state_prediction,
    "output_feedback": ref.integrator_output_feedback,
}


def figure2_seconds(repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        figure2.figure2_data(progress=False)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def figure2_jobs():
    """Every (setting, rho, eps, eps_eval) design job of Figure 2, captured from the real run."""
    jobs = []
    real = designs._study_jobs

    def spy(plants, eps, eps_eval, **kw):
        jobs.extend((p.kind, float(p.A[0, 1]), e, v) for p, e, evals in zip(plants, eps, eps_eval) for v in evals)
        return real(plants, eps, eps_eval, **kw)

    designs._study_jobs = spy  # where DesignCache looks it up
    try:
        figure2.figure2_data(progress=False)
    finally:
        designs._study_jobs = real
    return jobs


def reference_job(kind, rho, eps, eps_eval):
    plant = REF_PLANTS[kind](rho)
    cl = ref.adv_control(plant, eps, kind).closed_loop
    return ref.nominal_cost(cl), ref.adversarial_cost(cl, eps_eval)


def advrob_jobs(sample, threads):
    plants = [advrob.examples.integrator(k, r) for k, r, _, _ in sample]
    return advrob.robust_design_batch(plants, [e for *_, e, _ in sample], [v for *_, v in sample],
                                      threads=threads, errors="return")


def child_single_thread(repeat: int) -> float:
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    out = subprocess.run([sys.executable, __file__, "--child", "--repeat", str(repeat)], env=env,
                         capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--sample", type=int, default=12, help="jobs run by the numpy reference")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        print(figure2_seconds(args.repeat))
        return
    jobs = figure2_jobs()
    both = figure2_seconds(args.repeat)
    single = child_single_thread(args.repeat)
    sample = jobs[:: max(1, len(jobs) // args.sample)][: args.sample]
    t0 = time.perf_counter()
    ref_values = [reference_job(*j) for j in sample]
    t_ref = (time.perf_counter() - t0) / len(sample)
    t_adv = statistics.median(_timed(lambda: advrob_jobs(sample, 1)) for _ in range(args.repeat)) / len(sample)
    ours = advrob_jobs(sample, 1)
    worst = max(abs(o.nominal_cost - r[0]) / r[0] for o, r in zip(ours, ref_values))
    print(f"Figure 2: {len(jobs)} designs (each with NC and AC_0.1)")
    print("| run | wall time (median) |")
    print("|---|---:|")
    print(f"| advrob, 2 threads (rayon, default) | {both:.2f} s |")
    print(f"| advrob, 1 thread | {single:.2f} s |")
    print(f"| numpy reference, extrapolated from {len(sample)} sampled jobs | {t_ref * len(jobs):.0f} s |")
    print()
    print(f"per job on the sample: numpy reference {t_ref * 1e3:.1f} ms, advrob (1 thread) {t_adv * 1e3:.2f} ms: "
          f"{t_ref / t_adv:.0f}x; whole figure vs extrapolated reference: {t_ref * len(jobs) / both:.0f}x; "
          f"2-thread scaling {single / both:.2f}x; largest NC disagreement with the reference {worst:.1e}")


def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
