"""Command-line entry point: ``advrob [reproduce | tradeoff | sweep | demo]``.

``advrob`` with no subcommand (or with only options, e.g. ``advrob --quick``) runs
``advrob reproduce``: every figure of the paper into ``figures/`` (``--extra NAME`` adds a
figure that is not the paper's, ``--list`` lists them all). ``python -m advrob`` is the same
command; ``advrob --version`` prints the version.

Exit status: 0 on success; 2 for a user mistake (a missing or malformed file, a bad option
value, an output that cannot be written), told in one line on stderr, never a traceback; 1
when the run itself produced no result (every design failed; the line says why); 130 after
Ctrl-C. A command whose optional dependencies are missing (a wheel installed without its
extras) says in one line which extra to install, with status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import time
import warnings
from typing import TYPE_CHECKING, ContextManager, Iterator, List, NoReturn, Optional, Sequence

if TYPE_CHECKING:  # imported where used, so that `advrob --help` stays fast
    import distributed

    from .errors import InvalidArgumentError

COMMANDS = ("reproduce", "tradeoff", "sweep", "demo")
#: Exit status for a user mistake (argparse's too).
USAGE = 2
#: Exit status of a run in which every design failed.
FAILED = 1
#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    # One line for a mistake on the command line too; argparse's usage block adds nothing
    # that `--help` does not say.
    def error(self, message: str) -> NoReturn:
        self.exit(USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _budget(text: str) -> float:
    """An evaluation budget: a finite number >= 0 (argparse ``type``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"a budget must be a finite number >= 0, got {text}")
    return value


def _designs(text: str) -> int:
    """Designs per tradeoff curve: an integer from 2 to :data:`advrob.sweep.MAX_ROWS`."""
    from .sweep import MAX_ROWS

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 2 <= value <= MAX_ROWS:
        raise argparse.ArgumentTypeError(f"a curve needs from 2 to {MAX_ROWS:,} designs, got {text}")
    return value


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="advrob", description="Adversarially robust control and estimation.")
    parser.add_argument("--version", action="version", version=f"advrob {_version()}")
    sub = parser.add_subparsers(dest="command")
    rep = sub.add_parser("reproduce", help="regenerate the paper's figures (default command)")
    rep.add_argument("--figure", type=int, action="append", metavar="N", help="figure number (repeatable; default: all)")
    rep.add_argument("--out", default="figures", help="output directory (default: figures)")
    rep.add_argument("--extra", action="append", metavar="NAME", choices=sorted(_extra_names()),
                     help="also make this extra figure, NOT A FIGURE OF THE PAPER (repeatable; alone, only the "
                          f"extras are made): {', '.join(sorted(_extra_names()))}; see --list")
    rep.add_argument("--list", action="store_true", help="list the paper's figures and the extras, then exit")
    rep.add_argument("--quick", action="store_true", help="small grids, for a fast check")
    rep.add_argument("--no-progress", action="store_true", help="no progress bars")
    tra = sub.add_parser("tradeoff", help="tradeoff curves of your own plant (.npz of matrices)")
    tra.add_argument("plant", help=".npz of A, B0, B1, B2, C1, D12, C2, D20, D21 (or of A, B0, B1, B2, Q, R)")
    tra.add_argument("--eps-eval", type=_budget, nargs="+", default=[0.1], metavar="EPS", help="evaluation budget(s)")
    tra.add_argument("--designs", type=_designs, default=11, help="designs per curve (default: 11)")
    tra.add_argument("--out", default="tradeoff", help="output directory (default: tradeoff)")
    tra.add_argument("--no-progress", action="store_true", help="no progress bars")
    swp = sub.add_parser("sweep", help="a study from a TOML config: robust designs for a grid of budgets on a grid of plants")
    swp.add_argument("config", nargs="?", help="TOML study configuration (see examples/sweep_integrator.toml)")
    swp.add_argument("--example", choices=sorted(EXAMPLE_CONFIGS), help="the shipped configuration of this study instead of CONFIG")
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


#: The study configurations shipped in the package (``advrob/configs``), by ``--example`` name.
EXAMPLE_CONFIGS = {"integrator": "sweep_integrator.toml"}

#: The extra that installs each optional dependency (pyproject.toml's optional-dependencies).
EXTRAS = {"matplotlib": "figures", "tqdm": "figures", "scipy": "figures", "cvxpy": "figures", "clarabel": "figures",
          "pandas": "sweep", "tomli": "sweep", "pyarrow": "parquet", "dask": "distributed",
          "distributed": "distributed", "control": "control"}


def _version() -> str:
    # From the installed metadata: importing advrob (and numpy) only to print it would be slow.
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("advrob")
    except PackageNotFoundError:
        return "unknown (not installed)"


def _missing_extra(err: ImportError) -> Optional[str]:
    """The one-line message for an optional dependency that is not installed, or None."""
    if "pip install 'advrob[" in str(err):  # advrob's own message names the extra
        return str(err)
    name = (getattr(err, "name", None) or "").split(".")[0]
    if name in EXTRAS:
        return f"needs {name}, which is not installed: pip install 'advrob[{EXTRAS[name]}]'"
    return None


def _with_default_command(argv: List[str]) -> List[str]:
    # `advrob` and `advrob --quick ...` mean `advrob reproduce ...`; top-level help and version stay.
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help", "--version")):
        return ["reproduce", *argv]
    return argv


def _say(command: str, kind: str, message: object) -> None:
    """One line on stderr: ``advrob COMMAND: KIND: MESSAGE`` (newlines in it folded)."""
    print(f"advrob {command}: {kind}: {' '.join(str(message).split())}", file=sys.stderr)


def _extra_names() -> List[str]:
    # The registry's keys, without importing the figures (matplotlib) for `advrob --help`.
    return ["tune-orders"]


def _reproduce(args: argparse.Namespace) -> int:
    from .paper.figures import EXTRA_FIGURES, FIGURES, listing, reproduce, tally
    from .sweep import removing_new_directories, writable_directory

    assert sorted(EXTRA_FIGURES) == sorted(_extra_names()), "cli._extra_names must list advrob.paper.figures.EXTRA_FIGURES"
    if args.list:
        print("\n".join(listing()))
        return 0
    unknown = sorted(set(args.figure or ()) - set(FIGURES))
    if unknown:
        raise _mistake(f"argument --figure: no figure {unknown}; the figures are {sorted(FIGURES)}")
    out = writable_directory(args.out, "--out")
    start = time.perf_counter()
    with removing_new_directories(out):
        results = reproduce(args.figure, out, quick=args.quick, progress=not args.no_progress, extras=args.extra or ())
    # The count is worded for the grid it was computed on: a quick grid's checks are no verdict.
    # Short lines for a terminal; the numbers behind each verdict are in summary.txt. Extras
    # are not the paper's: they are not counted with its figures.
    paper = [r for r in results if not r.name]
    if paper:
        print(tally(paper))
    extras = [r for r in results if r.name]
    if extras:
        print(f"{sum(r.claim.holds for r in extras)}/{len(extras)} checks of extra figures hold (not figures of the paper)")
    print(f"files and details (summary.txt) in {out}/ ({time.perf_counter() - start:.1f} s)")
    return 0


def _tradeoff(args: argparse.Namespace) -> int:
    from .paper import experiments as ex
    from .paper.plotting import plot_tradeoff, write_csv
    from .sweep import MAX_ROWS, diagnose_plant, read_plant_file, removing_new_directories, writable_directory

    plant = read_plant_file(args.plant)
    out = writable_directory(args.out, "--out")
    if args.designs * len(args.eps_eval) > MAX_ROWS:
        raise _mistake(f"{args.designs:,} designs for each of {len(args.eps_eval)} budgets is more than {MAX_ROWS:,}")
    rows = ex.tradeoff_data(plant, args.eps_eval, args.designs, progress=not args.no_progress)
    if not any(r["status"] in ("ok", "at_boundary") for r in rows):
        # Nothing to draw: say why and write nothing (no empty directory, no NaN curves).
        reason = diagnose_plant(plant) or rows[0]["status"]
        _say("tradeoff", "error", f"all {len(rows)} designs failed: {reason}; nothing written")
        return FAILED
    with removing_new_directories(out):
        out.mkdir(parents=True, exist_ok=True)
        csv_path, png = write_csv(rows, out / "tradeoff.csv"), plot_tradeoff(rows, out / "tradeoff.png")
    print(f"{ex.tradeoff_claim(rows).text} [{png}, {csv_path}]")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import StudyFailedError, load_study, run_study

    if (args.config is None) == (args.example is None):
        raise _mistake("give a CONFIG file or --example NAME (not both)")
    if args.example is not None:
        from importlib.resources import as_file, files

        with as_file(files("advrob") / "configs" / EXAMPLE_CONFIGS[args.example]) as config:
            study = load_study(config, args.out)
    else:
        study = load_study(args.config, args.out)
    start = time.perf_counter()
    options = dict(workers=args.workers, chunk_size=args.chunk_size, progress=not args.no_progress)
    try:
        with _dask_client(args.scheduler) as client:
            table = run_study(study, restart=args.restart, write_failed=False, client=client, **options)
    except StudyFailedError as err:
        _say("sweep", "error", f"{err}; nothing written")
        return FAILED
    except KeyboardInterrupt:
        _say("sweep", "interrupted", f"{study.saved()} finished design points kept in {study.checkpoint}; "
             "run the same command again to continue")
        return INTERRUPTED
    counts = ", ".join(f"{n} {s}" for s, n in table["status"].value_counts().items())
    print(f"{len(table)} rows ({counts}) in {time.perf_counter() - start:.1f} s -> {study.output}")
    return 0


def _dask_client(address: Optional[str]) -> ContextManager[Optional[distributed.Client]]:
    # A context manager either way, so a client we open is closed.
    if address is None:
        return contextlib.nullcontext(None)
    from .sweep import require

    client: distributed.Client = require("distributed", "distributed").Client(address)
    return client


def _mistake(message: str) -> InvalidArgumentError:
    from .errors import InvalidArgumentError

    return InvalidArgumentError(message, {"argument": "command line"})


@contextlib.contextmanager
def _one_line_warnings(command: str) -> Iterator[None]:
    """Warnings (a checkpoint repaired, say) as one line each, like the errors."""
    with warnings.catch_warnings():
        warnings.showwarning = lambda message, *_args, **_kw: _say(command, "warning", message)
        yield


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the ``advrob`` command; returns the process exit code (see the module docstring)."""
    from .errors import InvalidArgumentError

    args = _parser().parse_args(_with_default_command(list(sys.argv[1:] if argv is None else argv)))
    if args.command == "demo":
        from .paper.demo import run_demo

        return run_demo(rho=args.rho, gamma=args.gamma)
    try:
        with _one_line_warnings(args.command):
            return {"reproduce": _reproduce, "tradeoff": _tradeoff, "sweep": _sweep}[args.command](args)
    except InvalidArgumentError as err:  # every user mistake the commands detect
        _say(args.command, "error", err)
        return USAGE
    except ImportError as err:
        message = _missing_extra(err)
        if message is None:
            raise
        _say(args.command, "error", message)
        return USAGE


if __name__ == "__main__":
    sys.exit(main())
