"""Command-line entry point: ``advrob [demo]``."""

from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the ``advrob`` command; returns the process exit code."""
    parser = argparse.ArgumentParser(
        prog="advrob", description="Adversarially robust control and estimation."
    )
    sub = parser.add_subparsers(dest="command")
    demo = sub.add_parser("demo", help="solve a robust LQ game on the paper's integrator")
    demo.add_argument("--rho", type=float, default=0.5, help="integrator coupling (default 0.5)")
    demo.add_argument("--gamma", type=float, default=5.0, help="adversary penalty level (default 5)")
    args = parser.parse_args(argv)
    if args.command in (None, "demo"):
        from .demo import run_demo

        return run_demo(rho=getattr(args, "rho", 0.5), gamma=getattr(args, "gamma", 5.0))
    parser.error(f"unknown command {args.command!r}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
