"""Domain-randomized policy gradient through advrob.jax.

A static state-feedback gain u = F x for the paper's double integrator is tuned to minimize the
mean nominal cost over plants sampled around the nominal one (A and B2 perturbed entrywise), by
gradient steps through ``advrob.jax.nominal_cost`` under ``jax.vmap``: each step is one batched
Stein solve in the Rust core for the costs and one for their gradients. It prints the time per
step, the final mean cost, and the gradient norm at the end relative to the start (the optimum's
first-order condition).

    .venv/bin/python examples/policy_gradient.py [--plants 10000] [--steps 200]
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

FIELDS = ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21")


def sampled_plants(count: int, spread: float, seed: int = 0) -> dict:
    """``count`` plants around the integrator, stacked field by field (A and B2 perturbed)."""
    nominal = advrob.examples.integrator("state_feedback", rho=0.5)
    rng = np.random.default_rng(seed)
    out = {f: np.broadcast_to(getattr(nominal, f), (count,) + getattr(nominal, f).shape).copy() for f in FIELDS}
    out["A"] += spread * rng.standard_normal(out["A"].shape)
    out["B2"] += spread * rng.standard_normal(out["B2"].shape)
    return {f: jnp.asarray(v) for f, v in out.items()}, nominal


def static(gain):
    return {"A": jnp.zeros((0, 0)), "B": jnp.zeros((0, gain.shape[1])), "C": jnp.zeros((gain.shape[0], 0)), "D": gain}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plants", type=int, default=10_000)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--spread", type=float, default=0.02)
    args = parser.parse_args()
    plants, nominal = sampled_plants(args.plants, args.spread)

    def mean_cost(gain):
        return jnp.mean(jax.vmap(aj.nominal_cost, in_axes=(0, None))(plants, static(gain)))

    step = jax.jit(jax.value_and_grad(mean_cost))
    gain = jnp.asarray(advrob.lqr(nominal).D)  # start from the nominal plant's LQR gain
    cost0, grad0 = step(gain)
    lr, times = 0.05, []
    for _ in range(args.steps):
        start = time.perf_counter()
        cost, grad = step(gain)
        gain = gain - lr * grad
        times.append(time.perf_counter() - start)
    cost, grad = step(gain)
    print(f"{args.plants} plants, {args.steps} steps of gradient descent (step size {lr})")
    print(f"time per step: median {1e3 * np.median(times):.1f} ms (cost and gradient over all plants)")
    print(f"mean nominal cost: {float(cost0):.6f} at the nominal LQR gain -> {float(cost):.6f}")
    print(f"gradient norm: {float(jnp.linalg.norm(grad0)):.3e} -> {float(jnp.linalg.norm(grad)):.3e}")
    print(f"gain: {np.asarray(gain).round(6).tolist()}")


if __name__ == "__main__":
    main()
