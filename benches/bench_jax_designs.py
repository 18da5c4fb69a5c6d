"""``jax.grad`` through the designs of :mod:`advrob.jax`: Algorithm 2's level and Lemma 1's cost.

On the integrator (state feedback, rho = 0.5), the median and the first (tracing included) of
``--repeat`` calls of ``jax.grad`` of ``aj.robust_gamma(plant, eps)`` in ``(A, eps)`` and of
Lemma 1's cost in ``(A, gamma)``, each against central differences of the core's designs.

    .venv/bin/python benches/bench_jax_designs.py [--repeat 5] [--eps 0.05] [--gamma 5]
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)

import advrob  # noqa: E402
import advrob.jax as aj  # noqa: E402
from advrob.jax._costs import PLANT_FIELDS  # noqa: E402


def timed(fn, repeat: int):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = jax.block_until_ready(fn())
        times.append(time.perf_counter() - start)
    return out, float(np.median(times)), times[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--eps", type=float, default=0.05)
    parser.add_argument("--gamma", type=float, default=5.0)
    args = parser.parse_args()
    p = advrob.examples.integrator("state_feedback", rho=0.5)
    d = {f: jnp.asarray(getattr(p, f)) for f in PLANT_FIELDS}
    moved = lambda a: advrob.Plant(**{**{f: getattr(p, f) for f in PLANT_FIELDS}, "A": a})  # noqa: E731
    direction = np.random.default_rng(0).standard_normal(p.A.shape)
    h = 1e-6
    rows = [
        ("robust_gamma", jax.grad(lambda a, e: aj.robust_gamma({**d, "A": a}, e)), args.eps,
         lambda a: advrob.robust_controller(moved(a), args.eps, rel_tol=1e-12).gamma),
        ("lemma1 cost", jax.grad(lambda a, g: aj.lemma1({**d, "A": a}, g)[2]), args.gamma,
         lambda a: advrob.lemma1(moved(a), args.gamma).cost),
    ]
    for name, grad, level, forward in rows:
        g, median, first = timed(lambda: grad(d["A"], jnp.asarray(level)), args.repeat)
        fd = (forward(p.A + h * direction) - forward(p.A - h * direction)) / (2 * h)
        err = abs(float(np.vdot(g, direction)) - fd) / abs(fd)
        print(f"{name:>13}: median {median * 1e3:8.1f} ms, first {first:6.2f} s "
              f"(directional derivative vs central difference: {err:.1e} relative)")


if __name__ == "__main__":
    main()
