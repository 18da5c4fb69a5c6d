"""Command-line entry point: ``advrob [reproduce | tradeoff | sweep | demo]``.

``advrob`` with no subcommand (or with only options, e.g. ``advrob --quick``) runs
``advrob reproduce``: every figure of the paper into ``figures/``.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from typing import List, Optional, Sequence

COMMANDS = ("reproduce", "tradeoff", "sweep", "demo")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="advrob", description="Adversarially robust control and estimation.")
    sub = parser.add_subparsers(dest="command")
    rep = sub.add_parser("reproduce", help="regenerate the paper's figures (default command)")
    rep.add_argument("--figure", type=int, action="append", metavar="N", help="figure number (repeatable; default: all)")
    rep.add_argument("--out", default="figures", help="output directory (default: figures)")
    rep.add_argument("--quick", action="store_true", help="small grids, for a fast check")
    rep.add_argument("--no-progress", action="store_true", help="no progress bars")
    tra = sub.add_parser("tradeoff", help="tradeoff curves of your own plant (.npz of matrices)")
    tra.add_argument("plant", help=".npz of A, B0, B1, B2, C1, D12, C2, D20, D21 (or of A, B0, B1, B2, Q, R)")
    tra.add_argument("--eps-eval", type=float, nargs="+", default=[0.1], metavar="EPS", help="evaluation budget(s)")
    tra.add_argument("--designs", type=int, default=11, help="designs per curve (default: 11)")
    tra.add_argument("--out", default="tradeoff", help="output directory (default: tradeoff)")
    tra.add_argument("--no-progress", action="store_true", help="no progress bars")
    swp = sub.add_parser("sweep", help="a study from a TOML config: robust designs for a grid of budgets on a grid of plants")
    swp.add_argument("config", help="TOML study configuration (see examples/sweep_integrator.toml)")
    swp.add_argument("--out", help="output .csv or .parquet (default: the config's `output`)")
    swp.add_argument("--workers", type=int, help="local threads (default: all cores)")
    swp.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (needs advrob[distributed])")
    swp.add_argument("--chunk-size", type=int, help="design points per task (default: automatic)")
    swp.add_argument("--restart", action="store_true", help="discard an interrupted run's checkpoint instead of resuming")
    swp.add_argument("--no-progress", action="store_true", help="no progress bar")
    demo = sub.add_parser("demo", help="solve a robust LQ game on the paper's integrator")
    demo.add_argument("--rho", type=float, default=0.5, help="integrator coupling (default 0.5)")
    demo.add_argument("--gamma", type=float, default=5.0, help="adversary penalty level (default 5)")
    return parser


def _with_default_command(argv: List[str]) -> List[str]:
    # `advrob` and `advrob --quick ...` mean `advrob reproduce ...`; top-level help stays.
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        return ["reproduce", *argv]
    return argv


def _reproduce(args: argparse.Namespace) -> int:
    from .figures import reproduce

    start = time.perf_counter()
    results = reproduce(args.figure, args.out, quick=args.quick, progress=not args.no_progress)
    held = sum(r.claim.holds for r in results)
    print(f"{held}/{len(results)} figures support the paper's claim; files in {args.out}/ ({time.perf_counter() - start:.1f} s)")
    return 0


def _tradeoff(args: argparse.Namespace) -> int:
    from .figures import tradeoff

    claim, csv_path, png = tradeoff(args.plant, args.eps_eval, args.out, args.designs, progress=not args.no_progress)
    print(f"{claim.text} [{png}, {csv_path}]")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from .errors import InvalidArgumentError
    from .sweep import load_study, run_study

    try:
        study = load_study(args.config, args.out)
    except InvalidArgumentError as err:
        print(f"advrob sweep: error: {err}", file=sys.stderr)
        return 2
    start = time.perf_counter()
    options = dict(workers=args.workers, chunk_size=args.chunk_size, progress=not args.no_progress)
    try:
        with _dask_client(args.scheduler) as client:
            table = run_study(study, restart=args.restart, client=client, **options)
    except InvalidArgumentError as err:
        print(f"advrob sweep: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"advrob sweep: interrupted; {study.saved()} finished design points kept in {study.checkpoint}; "
            "run the same command again to continue",
            file=sys.stderr,
        )
        return 130
    counts = ", ".join(f"{n} {s}" for s, n in table["status"].value_counts().items())
    print(f"{len(table)} rows ({counts}) in {time.perf_counter() - start:.1f} s -> {study.output}")
    return 0


def _dask_client(address: Optional[str]):
    # A context manager either way, so a client we open is closed.
    if address is None:
        return contextlib.nullcontext(None)
    from .sweep import require

    return require("distributed", "distributed").Client(address)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the ``advrob`` command; returns the process exit code."""
    args = _parser().parse_args(_with_default_command(list(sys.argv[1:] if argv is None else argv)))
    if args.command == "demo":
        from .demo import run_demo

        return run_demo(rho=args.rho, gamma=args.gamma)
    return {"reproduce": _reproduce, "tradeoff": _tradeoff, "sweep": _sweep}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
