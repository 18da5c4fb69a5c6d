"""How long Ctrl-C takes to stop a running solve.

Runs each long call in a child process (``subprocess.Popen``: a shell's background job would
ignore SIGINT), sends SIGINT after ``--after`` seconds and reports the time until the child has
exited, with its last line (``KeyboardInterrupt after ...`` when the interrupt took effect).

    .venv/bin/python benches/bench_interrupt.py [design] [cart] [batch] [dare800] [dlyap1200]
        [nominal700] [--after 3]
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import time

CALLS = {
    # Algorithm 2 on the output-feedback integrator with a huge budget (about a minute).
    "design": "advrob.robust_controller(advrob.examples.integrator('output_feedback'), 1e100)",
    # The cart-pole design the sweep tests found slow (minutes at l0 = 0.1).
    "cart": "advrob.robust_controller(advrob.examples.cartpole(0.1), 0.25)",
    # Two of those cart-pole designs as one batch on two rayon workers.
    "batch": "advrob.robust_design_batch([advrob.examples.cartpole(0.1), advrob.examples.cartpole(0.12)], 0.25, threads=2)",
    # An unsolvable n = 800 DARE (an uncontrollable unit mode): most time inside faer's QZ.
    "dare800": ("rng = np.random.default_rng(0); n = 800; A = rng.standard_normal((n, n)); "
                "A[0, :] = 0; A[:, 0] = 0; A[0, 0] = 1.0; B = rng.standard_normal((n, 3)); B[0, :] = 0; "
                "advrob.dare(A, B, np.eye(n), np.eye(3))"),
    # Stein equations and closed-loop evaluation of large stable loops: most time in the
    # stability certificate's eigenvalue solves (QR iteration, symmetric EVD, squarings).
    "dlyap1200": "advrob.dlyap(A, np.eye(n))",
    "nominal700": "advrob.nominal_cost(p, k)",
}

#: Set-up of a call, run before the clock starts (numpy's own eigenvalue solves ignore SIGINT).
SETUP = {
    "dlyap1200": ("rng = np.random.default_rng(0); n = 1200; A = rng.standard_normal((n, n)); "
                  "A *= 0.9 / max(abs(np.linalg.eigvals(A)))"),
    "nominal700": ("rng = np.random.default_rng(0); n = 700; A = rng.standard_normal((n, n)); "
                   "A *= 0.9 / max(abs(np.linalg.eigvals(A))); I = np.eye(n); Z = np.zeros((n, n)); "
                   "p = advrob.Plant(A=A, B0=I, B1=I, B2=I, C1=np.vstack([I, Z]), D12=np.vstack([Z, I]), "
                   "C2=I, D20=Z, D21=Z); k = advrob.Controller.static(np.zeros((n, n)))"),
}

CHILD = """
import time, numpy as np, advrob
{setup}
t0 = time.perf_counter()
print("start", flush=True)
try:
    {call}
    print("finished after", round(time.perf_counter() - t0, 2))
except KeyboardInterrupt:
    print("KeyboardInterrupt after", round(time.perf_counter() - t0, 2))
except advrob.errors.AdvrobError as e:
    print(type(e).__name__, "after", round(time.perf_counter() - t0, 2))
"""


def latency(name: str, after: float) -> tuple[float, str]:
    """Seconds from SIGINT to the child's exit, and the child's last line."""
    code = CHILD.format(setup=SETUP.get(name, ""), call=CALLS[name])
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    assert child.stdout is not None
    child.stdout.readline()
    time.sleep(after)
    sent = time.perf_counter()
    child.send_signal(signal.SIGINT)
    out = child.communicate(timeout=3600)[0]
    last = out.strip().splitlines()[-1] if out.strip() else ""
    return time.perf_counter() - sent, last


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("calls", nargs="*", default=["design", "cart", "batch"], choices=sorted(CALLS))
    parser.add_argument("--after", type=float, default=3.0, help="seconds before SIGINT (default 3)")
    args = parser.parse_args()
    for name in args.calls:
        seconds, last = latency(name, args.after)
        print(f"{name}: exited {seconds:.2f} s after SIGINT ({last})")


if __name__ == "__main__":
    main()
