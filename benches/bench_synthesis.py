"""One Algorithm 2 design (eps = 0.05) on the paper's integrator, through the Python API.

Run: ``.venv/bin/python benches/bench_synthesis.py``. Prints the median wall time of
``advrob.robust_controller`` per setting, with the number of designs the level search needed,
and the time of the independent numpy/scipy reference (``tests/reference``) on the same
problem as the baseline a researcher would otherwise write.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import advrob  # noqa: E402

from reference import numpy_ref as ref  # noqa: E402

SETTINGS = {
    "state_feedback": ref.integrator_state_feedback,
    "state_prediction": ref.integrator_state_prediction,
    "output_feedback": ref.integrator_output_feedback,
}


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rho", type=float, default=0.5)
    p.add_argument("--eps", type=float, default=0.05)
    p.add_argument("--repeat", type=int, default=21)
    p.add_argument("--ref-repeat", type=int, default=3)
    args = p.parse_args(argv)
    print("| setting | advrob (median) | designs | numpy/scipy reference (median) | ratio |")
    print("|---|---:|---:|---:|---:|")
    for kind, build in SETTINGS.items():
        plant = advrob.examples.integrator(kind, args.rho)
        d = advrob.robust_controller(plant, args.eps)
        t = median_time(lambda: advrob.robust_controller(plant, args.eps), args.repeat)
        rp = build(args.rho)
        tr = median_time(lambda: ref.adv_control(rp, args.eps, kind), args.ref_repeat)
        print(f"| {kind} | {t * 1e3:.2f} ms | {d.evaluations} | {tr * 1e3:.0f} ms | {tr / t:.0f}x |")


if __name__ == "__main__":
    main()
