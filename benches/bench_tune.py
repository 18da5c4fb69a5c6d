"""advrob.tune on the paper's integrator: AC and NC by controller order vs Algorithm 2 and LQG,
a PID tuned against the adversary vs a nominally tuned PID (on a plant with a slow disturbance,
advrob.tuning.examples), and the time per tuning run (the first call of a structure compiles
its costs with jax.jit; the second reuses the compilation).

Every cost in the tables is the core's independent evaluation (advrob.adversarial_cost,
advrob.nominal_cost) of the returned controller; "no stabilizing ..." rows are tune's typed
NoSolutionError. Prints markdown tables (the README's).

    nice -n 5 .venv/bin/python benches/bench_tune.py [--eps 0.1] [--sections orders,pid,refine,cartpole]
"""

from __future__ import annotations

import argparse
import time

import advrob
from advrob.errors import NoSolutionError


def row(name, plant, eps, controller, seconds="", detail=""):
    ac, nc = advrob.adversarial_cost(plant, controller, eps), advrob.nominal_cost(plant, controller)
    return f"| {name} | {ac:.8f} | {nc:.8f} | {seconds} | {detail} |"


def timed_tune(plant, eps, **kwargs):
    """The result and "first / warm" wall time: the first call of a structure compiles the costs."""
    times = []
    for _ in range(2):
        start = time.perf_counter()
        try:
            res = advrob.tune(plant, eps, **kwargs)
        except NoSolutionError as err:
            return None, f"{time.perf_counter() - start:.2f}", f"NoSolutionError: {str(err).split(';')[0]}"
        times.append(time.perf_counter() - start)
    return res, f"{times[0]:.2f} / {times[1]:.2f}", ""


def order_table(plant, eps, orders, label):
    print(f"\n{label}, eps = {eps}\n")
    print("| controller | AC_eps | NC | time (s) first / warm | winning start / runs |")
    print("|---|---|---|---|---|")
    alg2 = advrob.robust_controller(plant, eps).controller
    print(row(f"Algorithm 2 (order {alg2.order})", plant, eps, alg2))
    nominal = advrob.lqg(plant) if plant.kind != "state_feedback" else advrob.lqr(plant)
    print(row(f"{'LQG' if plant.kind != 'state_feedback' else 'LQR'} (order {nominal.order})", plant, eps, nominal))
    for order in orders:
        res, seconds, failure = timed_tune(plant, eps, order=order)
        if res is None:
            print(f"| tune, order {order} | - | - | {seconds} | {failure} |")
            continue
        detail = f"{res.start}; {len(res.runs)} runs, {res.iterations} steps, grad {res.grad_norm:.1e}"
        print(row(f"tune, order {order}", plant, eps, res.controller, seconds, detail))


def pid_table(eps):
    plant = advrob.tuning.examples.slow_disturbance()
    print(f"\nPID on advrob.tuning.examples.slow_disturbance(), eps = {eps}\n")
    print("| controller | AC_eps | NC | time (s) first / warm | (kp, ki, kd) |")
    print("|---|---|---|---|---|")
    print(row("Algorithm 2 (order 2)", plant, eps, advrob.robust_controller(plant, eps).controller))
    print(row("LQG (order 2)", plant, eps, advrob.lqg(plant)))
    for name, objective in (("PID tuned for AC", "adversarial"), ("PID tuned for NC", "nominal")):
        res, seconds, failure = timed_tune(plant, eps, structure="pid", objective=objective)
        if res is None:
            print(f"| {name} | - | - | {seconds} | {failure} |")
            continue
        gains = ", ".join(f"{g:.6f}" for g in res.theta)
        print(row(name, plant, eps, res.controller, seconds, f"({gains})"))


def refine_table(eps, rhos):
    """Full order from Algorithm 2's design: how much tune moves Figure 2's output-feedback points."""
    print(f"\nFigure 2 (output feedback, eps = {eps}): Algorithm 2 vs tune(order=2, start=Algorithm 2)\n")
    print("| rho | AC Algorithm 2 | AC tuned | relative change | NC Algorithm 2 | NC tuned | time (s) |")
    print("|---|---|---|---|---|---|---|")
    for rho in rhos:
        plant = advrob.examples.integrator("output_feedback", rho=rho)
        design = advrob.robust_controller(plant, eps)
        ac0, nc0 = advrob.adversarial_cost(plant, design.controller, eps), advrob.nominal_cost(plant, design.controller)
        start = time.perf_counter()
        try:
            res = advrob.tune(plant, eps, order=2, start=design)
        except NoSolutionError as err:
            print(f"| {rho} | {ac0:.8f} | - | - | {nc0:.8f} | - | {str(err).split(';')[0]} |")
            continue
        seconds = time.perf_counter() - start
        print(f"| {rho} | {ac0:.8f} | {res.adversarial_cost:.8f} | {(res.adversarial_cost - ac0) / ac0:.2e} | "
              f"{nc0:.8f} | {res.nominal_cost:.8f} | {seconds:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--eps", type=float, default=0.1)
    parser.add_argument("--sections", default="orders,pid",
                        help="comma-separated: orders, pid, refine (Figure 2's rho grid), cartpole (slow)")
    args = parser.parse_args()
    sections = set(args.sections.split(","))
    if "orders" in sections:
        orders(args.eps)
    if "pid" in sections:
        pid_table(args.eps)
    if "refine" in sections:
        refine_table(args.eps, (0.15, 0.3, 0.5, 0.75, 1.0))
    if "cartpole" in sections:
        plant = advrob.examples.cartpole(0.7)
        order_table(plant, args.eps, range(0, plant.nx + 1), "Cart-pole, l0 = 0.7")


def orders(eps):
    integrator = advrob.examples.integrator("output_feedback", rho=0.5)
    order_table(integrator, eps, (0, 1, 2), "Integrator (output feedback, rho = 0.5)")
    state_feedback = advrob.examples.integrator("state_feedback", rho=0.5)
    order_table(state_feedback, eps, (0,), "Integrator (state feedback, rho = 0.5)")


if __name__ == "__main__":
    main()
