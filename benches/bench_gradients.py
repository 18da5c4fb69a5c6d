"""Gradient of the DARE: advrob's adjoint (one Stein solve) against the Kronecker-product method.

For each n, on a seeded random problem (A scaled to spectral radius 1.2, m = max(1, n/4),
Q = I, R = I), the medians of:

* ``forward``: ``advrob.dare`` alone;
* ``vjp``: ``advrob.sensitivity.dare_vjp`` (forward solve plus the adjoint Stein solve);
* ``jax grad``: ``jax.jit(jax.grad(lambda A: sum(W * advrob.jax.dare(A, ...))))``;
* ``kronecker``: the same gradient by the method in circulation, the implicit-function theorem
  with the n^2 x n^2 matrix ``I - Ac' (x) Ac'`` formed and solved in JAX (jit-compiled, the
  forward solution given), which costs O(n^6);
* ``adjoint``: advrob's part of the gradient that the Kronecker method replaces, given the same
  forward solution: one verified Stein solve on the closed loop (a host callback into the core)
  and two products, jit-compiled the same way. ``kron/adj`` compares the two adjoint steps;
  ``kron/jax`` compares the Kronecker adjoint alone with advrob's whole gradient, forward
  solve included.

* ``pytensor``: ``pytensor.grad`` of the same ``L`` through pytensor's ``solve_discrete_are``
  (scipy's forward solve and pytensor's own adjoint), compiled once; the column appears when
  pytensor is installed (``pip install -r benches/requirements.txt``) and compares with ``vjp``
  (both the gradient from scratch, forward solve included).

``--costs`` times the paper's costs instead: ``advrob.nominal_cost``, ``soft_cost`` and
``adversarial_cost`` against their reverse mode in :mod:`advrob.sensitivity` (forward
evaluation plus the adjoint), on an output-feedback plant with ``n`` states and the LQG
controller (``n`` more), at ``gamma = 1.5 ||G||_inf`` and the budget met there.

Both jitted functions get JAX arrays made once, outside the timing (a numpy argument would time
its host-to-device copy, about 50 us on a loaded 2-core machine).

    .venv/bin/python benches/bench_gradients.py [--sizes 2 4 8 16 32 64] [--repeat 15] [--costs]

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
from advrob import sensitivity  # noqa: E402
from advrob.jax._solves import _stein_solve  # noqa: E402
from advrob.sensitivity import dare_vjp  # noqa: E402

try:  # optional: the pytensor column
    import pytensor
    import pytensor.tensor as pt
    from pytensor.tensor.linalg import solve_discrete_are as pt_dare
except ImportError:  # pragma: no cover - depends on the environment
    pytensor = None


def pytensor_grad_a():
    """A compiled ``(A, B, Q, R, W) -> dL/dA`` for ``L = <W, X>`` through pytensor's DARE."""
    a, b, q, r, w = (pt.dmatrix(name) for name in "ABQRW")
    loss = (w * pt_dare(a, b, q, r)).sum()
    return pytensor.function([a, b, q, r, w], pytensor.grad(loss, a))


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


@jax.jit
def adjoint_grad_a(a, b, x, k, w):
    """dL/dA for L = <W, X> by advrob's adjoint: Y = Ac Y Ac' + sym(W), dL/dA = 2 X Ac Y."""
    ac = a - b @ k
    y = _stein_solve(ac, (w + w.T) / 2)
    return 2 * x @ ac @ y


def loop(n: int):
    """An output-feedback plant with n states, its LQG controller, a level and a budget."""
    rng = np.random.default_rng(1000 + n)
    a = rng.standard_normal((n, n))
    a *= 1.1 / max(abs(np.linalg.eigvals(a)))
    nu, ny = max(1, n // 4), max(1, n // 4)
    p = advrob.Plant(A=a, B0=np.hstack([rng.standard_normal((n, n)), np.zeros((n, ny))]),
                     B1=0.3 * rng.standard_normal((n, 1)), B2=rng.standard_normal((n, nu)),
                     C1=np.vstack([np.eye(n), np.zeros((nu, n))]), D12=np.vstack([np.zeros((n, nu)), np.eye(nu)]),
                     C2=rng.standard_normal((ny, n)), D20=np.hstack([np.zeros((ny, n)), np.eye(ny)]),
                     D21=np.zeros((ny, 1)))
    k = advrob.lqg(p)
    gamma = 1.5 * advrob.hinf_norm(p, k)
    return p, k, gamma, advrob.soft_cost(p, k, gamma).power


def host_call_overhead(repeat: int) -> None:
    """The fixed cost of one host callback: a jitted identity through it against one without."""
    from advrob.jax._hostcall import host_call

    x = jnp.eye(4)
    spec = jax.ShapeDtypeStruct(x.shape, x.dtype)
    through = jax.jit(lambda v: host_call(lambda a: (a,), [spec], v)[0])
    plain = jax.jit(lambda v: 2 * v)
    t_through = median_time(lambda: through(x), 20 * repeat)
    t_plain = median_time(lambda: plain(x), 20 * repeat)
    print(f"host call: a jitted identity through advrob's host callback {t_through * 1e6:.1f} us, "
          f"a jitted function without one {t_plain * 1e6:.1f} us")


def cost_rows(sizes, repeat: int) -> None:
    print(f"{'n':>4} {'NC':>10} {'NC vjp':>10} {'ratio':>6} {'J':>10} {'J vjp':>10} {'ratio':>6} "
          f"{'AC':>10} {'AC vjp':>10} {'ratio':>6}")
    for n in sizes:
        p, k, gamma, eps = loop(n)
        t = {
            "nc": median_time(lambda: advrob.nominal_cost(p, k), repeat),
            "nc_vjp": median_time(lambda: sensitivity.nominal_cost_vjp(p, k), repeat),
            "j": median_time(lambda: advrob.soft_cost(p, k, gamma), repeat),
            "j_vjp": median_time(lambda: sensitivity.soft_cost_vjp(p, k, gamma), repeat),
            "ac": median_time(lambda: advrob.adversarial_cost(p, k, eps, rel_tol=1e-12), repeat),
            "ac_vjp": median_time(lambda: sensitivity.adversarial_cost_vjp(p, k, eps), repeat),
        }
        cells = []
        for f in ("nc", "j", "ac"):
            cells.append(f"{t[f] * 1e6:>8.1f}us {t[f + '_vjp'] * 1e6:>8.1f}us {t[f + '_vjp'] / t[f]:>6.2f}")
        print(f"{2 * n:>4} " + " ".join(cells))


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
    parser.add_argument("--costs", action="store_true", help="time the costs' reverse mode instead")
    args = parser.parse_args()
    if args.costs:
        cost_rows(args.sizes, args.repeat)
        return
    host_call_overhead(args.repeat)
    pt_grad = pytensor_grad_a() if pytensor is not None else None
    print(f"{'n':>4} {'forward':>11} {'vjp':>11} {'jax grad':>11} {'kronecker':>11} {'adjoint':>11} "
          f"{'vjp/fwd':>8} {'kron/jax':>9} {'kron/adj':>9}" + (f" {'pytensor':>11} {'pt/vjp':>7}" if pt_grad else ""))
    for n in args.sizes:
        a, b, q, r, w = problem(n)
        grad = jax.jit(jax.grad(lambda a: jnp.sum(w * aj.dare(a, b, q, r))))
        sol = advrob.dare(a, b, q, r)
        x, k = jnp.asarray(sol.x), jnp.asarray(sol.gain)
        ja, jb, jr, jw = map(jnp.asarray, (a, b, r, w))
        ours = np.asarray(grad(ja))
        kron = np.asarray(kronecker_grad_a(ja, jb, jr, x, k, jw))
        adj = np.asarray(adjoint_grad_a(ja, jb, x, k, jw))
        agree = max(np.linalg.norm(ours - kron), np.linalg.norm(adj - kron)) / np.linalg.norm(kron)
        if pt_grad is not None:
            agree = max(agree, np.linalg.norm(pt_grad(a, b, q, r, w) - kron) / np.linalg.norm(kron))
        t = {
            "forward": median_time(lambda: advrob.dare(a, b, q, r), args.repeat),
            "vjp": median_time(lambda: dare_vjp(a, b, q, r, x_bar=w), args.repeat),
            "jax": median_time(lambda: grad(ja), args.repeat),
            "kron": median_time(lambda: kronecker_grad_a(ja, jb, jr, x, k, jw), args.repeat),
            "adj": median_time(lambda: adjoint_grad_a(ja, jb, x, k, jw), args.repeat),
        }
        if pt_grad is not None:
            t["pt"] = median_time(lambda: pt_grad(a, b, q, r, w), args.repeat)
        print(f"{n:>4} {t['forward'] * 1e6:>9.1f}us {t['vjp'] * 1e6:>9.1f}us {t['jax'] * 1e6:>9.1f}us "
              f"{t['kron'] * 1e6:>9.1f}us {t['adj'] * 1e6:>9.1f}us {t['vjp'] / t['forward']:>8.2f} "
              f"{t['kron'] / t['jax']:>9.2f} {t['kron'] / t['adj']:>9.2f}"
              + (f" {t['pt'] * 1e6:>9.1f}us {t['pt'] / t['vjp']:>7.2f}" if "pt" in t else "")
              + f"   (gradients agree to {agree:.1e})")


if __name__ == "__main__":
    main()
