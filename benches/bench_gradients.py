"""Gradient of the DARE: advrob's adjoint (one Stein solve) against the Kronecker-product method.

For each n, on a seeded random problem (A scaled to spectral radius 1.2, m = max(1, n/4),
Q = I, R = I), the medians of:

* ``forward``: ``advrob.dare`` alone;
* ``vjp``: ``advrob.sensitivity.dare_vjp`` (forward solve plus the adjoint Stein solve);
* ``jax grad``: ``jax.jit(jax.grad(lambda A: sum(W * advrob.jax.dare(A, ...))))``;
* ``kronecker``: the same gradient by the method in circulation, the implicit-function theorem
  with the n^2 x n^2 matrix ``I - Ac' (x) Ac'`` formed and solved in JAX (jit-compiled, the
  forward solution given), which costs O(n^6).

Both jitted functions get JAX arrays made once, outside the timing (a numpy argument would time
its host-to-device copy, about 50 us on a loaded 2-core machine).

    .venv/bin/python benches/bench_gradients.py [--sizes 2 4 8 16 32 64] [--repeat 15]

Run with ``OPENBLAS_NUM_THREADS=1`` for one-thread comparisons; the ratios are measured in one
process, interleaved.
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
from advrob.sensitivity import dare_vjp  # noqa: E402


def problem(n: int):
    rng = np.random.default_rng(n)
    m = max(1, n // 4)
    a = rng.standard_normal((n, n))
    a *= 1.2 / max(abs(np.linalg.eigvals(a)))
    return a, rng.standard_normal((n, m)), np.eye(n), np.eye(m), rng.standard_normal((n, n))


@jax.jit
def kronecker_grad_a(a, b, r, x, k, w):
    """dL/dA for L = <W, X> by the Kronecker-product implicit function theorem."""
    n = a.shape[0]
    ac = a - b @ k
    # vec(dX) = (I - Ac' (x) Ac')^-1 vec(E), E = Ac' X dA + dA' X Ac: transpose for the VJP.
    big = jnp.eye(n * n) - jnp.kron(ac.T, ac.T)
    y = jnp.linalg.solve(big.T, ((w + w.T) / 2).reshape(-1)).reshape(n, n)
    return 2 * x @ ac @ y.T


def median_time(fn, repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[2, 4, 8, 16, 32, 64])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    print(f"{'n':>4} {'forward':>11} {'vjp':>11} {'jax grad':>11} {'kronecker':>11} {'vjp/fwd':>8} {'kron/jax':>9}")
    for n in args.sizes:
        a, b, q, r, w = problem(n)
        grad = jax.jit(jax.grad(lambda a: jnp.sum(w * aj.dare(a, b, q, r))))
        sol = advrob.dare(a, b, q, r)
        x, k = jnp.asarray(sol.x), jnp.asarray(sol.gain)
        ja, jb, jr, jw = map(jnp.asarray, (a, b, r, w))
        ours = np.asarray(grad(ja))
        kron = np.asarray(kronecker_grad_a(ja, jb, jr, x, k, jw))
        agree = np.linalg.norm(ours - kron) / np.linalg.norm(kron)
        t = {
            "forward": median_time(lambda: advrob.dare(a, b, q, r), args.repeat),
            "vjp": median_time(lambda: dare_vjp(a, b, q, r, x_bar=w), args.repeat),
            "jax": median_time(lambda: grad(ja), args.repeat),
            "kron": median_time(lambda: kronecker_grad_a(ja, jb, jr, x, k, jw), args.repeat),
        }
        print(f"{n:>4} {t['forward'] * 1e6:>9.1f}us {t['vjp'] * 1e6:>9.1f}us {t['jax'] * 1e6:>9.1f}us "
              f"{t['kron'] * 1e6:>9.1f}us {t['vjp'] / t['forward']:>8.2f} {t['kron'] / t['jax']:>9.2f}"
              f"   (gradients agree to {agree:.1e})")


if __name__ == "__main__":
    main()
