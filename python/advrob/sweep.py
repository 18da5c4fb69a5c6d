r"""Sweeps: robust designs for a grid of design budgets on a grid of systems, as a tidy table.

A sweep is the grid (plant factory) x (parameters) x (design budgets :math:`\varepsilon`) x
(evaluation budgets :math:`\varepsilon_{eval}`). For each plant :math:`G(\theta)` and design
budget it computes Algorithm 2's design :math:`K_\varepsilon` = ``robust_controller(G, eps)``
(the nominal LQR / Kalman / LQG design at :math:`\varepsilon = 0`) once, then evaluates

.. math::

    NC(K_\varepsilon), \qquad AC_{\varepsilon_{eval}}(K_\varepsilon)
    = \min_\gamma J_\gamma(K_\varepsilon) + \gamma^2 \varepsilon_{eval}

for every evaluation budget: one row per (parameters, :math:`\varepsilon`,
:math:`\varepsilon_{eval}`), ordered by the grid (parameters in the order given, the last one
varying fastest, then the design budget, then the evaluation budget).

* Failures are rows: ``status`` is ``"ok"``, ``"plant_failed"``, ``"design_failed"`` or
  ``"evaluation_failed"``, ``message`` says why (the exception's type and text), the costs
  are NaN. Mistakes in the grid itself (an unknown example or parameter, a negative budget)
  raise :class:`~advrob.errors.InvalidArgumentError` before anything is computed.
* Work is split into chunks of consecutive design points. Locally the chunks run on a thread
  pool (every core call releases the GIL); with a ``dask.distributed.Client`` they run on its
  workers. The table does not depend on the backend, the worker count or completion order.
* With ``checkpoint=PATH`` every finished design point is appended to a JSON-lines file; an
  interrupted sweep (Ctrl-C, a crash, a killed job) called again with the same grid, the same
  plant data and path computes only what is missing and returns exactly the uninterrupted
  table. Ctrl-C stops a local sweep within about a second (:data:`STOP_GRACE`), keeping every
  point finished by then.

pandas (the ``sweep`` extra), tqdm (progress bars), pyarrow (Parquet, the ``parquet`` extra)
and dask (the ``distributed`` extra) are imported only when used.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import inspect
import itertools
import json
import math
import numbers
import os
import queue
import sys
import tempfile
import threading
import time
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import examples
from .errors import AdvrobError, InvalidArgumentError, NoSolutionError
from .evaluation import DEFAULT_REL_TOL, adversarial_cost_details, nominal_cost
from .plant import Plant, plant_args
from .synthesis import robust_controller

Row = Dict[str, Any]
Params = Dict[str, Union[str, bool, int, float]]
Factory = Union[str, Callable[..., Plant]]

#: Plant factories a sweep (and a TOML config) can name.
EXAMPLES: Dict[str, Callable[..., Plant]] = {
    "integrator": examples.integrator,
    "scalar": examples.scalar,
    "cartpole": examples.cartpole,
}
# Keyword parameters an example accepts through its **params, checked before a sweep starts.
_PASSED_ON = {"cartpole": examples.cartpole_matrices}

#: Columns after the parameters, in order.
RESULT_COLUMNS = (
    "eps_design", "eps_eval", "gamma", "nominal_cost", "adversarial_cost",
    "design_power", "design_at_boundary", "design_gamma_lo", "design_evaluations",
    "eval_gamma", "eval_power", "eval_at_boundary", "status", "message",
)
STATUSES = ("ok", "plant_failed", "design_failed", "evaluation_failed")
_BOOLEAN = ("design_at_boundary", "eval_at_boundary")
_INTEGER = ("design_evaluations",)
_TEXT = ("status", "message")
_FLOAT = tuple(c for c in RESULT_COLUMNS if c not in _BOOLEAN + _INTEGER + _TEXT)
# 2: the header also holds the digest of the plant data (:func:`plant_digest`).
_CHECKPOINT_FORMAT = 2
#: Most rows a grid may have. A bigger one is a typo (``n = 1e12`` in a linspace) far more often
#: than a study: it would be refused only when its lists no longer fit in memory.
MAX_ROWS = 10_000_000
#: Seconds a stopped local sweep (Ctrl-C, an error) waits for the points its threads are
#: computing; those finished by then are kept, the others abandoned.
STOP_GRACE = 1.0


def _bad(argument: str, message: str) -> InvalidArgumentError:
    return InvalidArgumentError(message, {"argument": argument})


def require(module: str, extra: str):
    """Import an optional dependency of sweeps, or fail naming the extra that installs it.

    Raises
    ------
    ImportError
        With the install command, e.g. ``pip install 'advrob[sweep]'``.
    """
    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise ImportError(f"advrob sweeps need {module}, which is not installed: pip install 'advrob[{extra}]'") from err


# ------------------------------------------------------------------------------------------
# The grid
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Point:
    """One design: the grid index, the plant's parameters and the design budget."""

    index: int
    params: Tuple[Tuple[str, Any], ...]
    eps_design: float


@dataclass(frozen=True)
class Grid:
    r"""A validated sweep grid (build it with :func:`make_grid`).

    Attributes
    ----------
    factory : str or callable
        A name in :data:`EXAMPLES` or ``callable(**params) -> Plant``.
    plants : tuple of dict
        Parameter sets, in grid order.
    eps_design, eps_eval : tuple of float
        Design and evaluation budgets, :math:`\ge 0`.
    rel_tol : float
        Relative tolerance of Algorithm 2's and the evaluation's level searches.
    """

    factory: Factory
    plants: Tuple[Params, ...]
    eps_design: Tuple[float, ...]
    eps_eval: Tuple[float, ...]
    rel_tol: float = DEFAULT_REL_TOL

    @property
    def parameter_names(self) -> List[str]:
        """Parameter columns, in order of first appearance."""
        return list(dict.fromkeys(k for p in self.plants for k in p))

    def points(self) -> List[Point]:
        """The design points, in grid order (each gives ``len(eps_eval)`` rows)."""
        pairs = itertools.product(self.plants, self.eps_design)
        return [Point(i, tuple(p.items()), e) for i, (p, e) in enumerate(pairs)]

    def fingerprint(self) -> str:
        """SHA-256 of the grid's specification (factory name, parameters, budgets, tolerance,
        advrob version), to refuse resuming a different sweep. The plant data behind the
        factory's name is :func:`plant_digest`'s."""
        from . import __version__

        name = self.factory if isinstance(self.factory, str) else _qualified_name(self.factory)
        spec = [_CHECKPOINT_FORMAT, __version__, name, self.plants, self.eps_design, self.eps_eval, self.rel_tol]
        return hashlib.sha256(json.dumps(spec).encode()).hexdigest()


def _qualified_name(fn: Callable) -> str:
    inner = getattr(fn, "func", fn)  # functools.partial
    name = f"{getattr(inner, '__module__', '?')}.{getattr(inner, '__qualname__', repr(inner))}"
    extra = (getattr(fn, "args", ()), getattr(fn, "keywords", {})) if inner is not fn else ()
    return name + (repr(extra) if extra else "")


def plant_digest(grid: Grid) -> str:
    """SHA-256 of the plant data of every parameter set of ``grid``, to refuse resuming a sweep
    whose plants changed.

    It hashes what the factory returns, not where it comes from: the nine matrices (shapes and
    float64 bits) and the kind of each parameter set's plant, or the type of the exception the
    factory raised (its text may hold addresses; a plant that still fails gives the same
    ``plant_failed`` rows). So an edited ``.npz``, an edited factory or an upgraded dependency
    it calls all change the digest, while re-saving the same matrices (``np.savez`` stamps the
    time into the archive) or moving the file does not.

    Each plant is built once, in the calling thread; the design budgets do not change it.
    """
    factory = _factory(grid.factory)
    digest = hashlib.sha256()
    for params in grid.plants:
        digest.update(_plant_bytes(factory, params))
    return digest.hexdigest()


def _plant_bytes(factory: Callable[..., Plant], params: Params) -> bytes:
    try:
        plant = factory(**params)
    except Exception as err:  # noqa: BLE001 -- user code; its failure is part of the data
        return f"failed:{type(err).__qualname__};".encode()
    if not isinstance(plant, Plant):
        return f"not a plant:{type(plant).__qualname__};".encode()
    matrices, kind = plant_args(plant)
    parts = [kind.encode()]
    for m in matrices:
        m = np.ascontiguousarray(m, dtype=np.float64)
        parts += [repr(m.shape).encode(), m.tobytes()]
    return b"|".join(parts) + b";"


def make_grid(
    plant: Factory,
    params: Union[Mapping[str, Any], Sequence[Mapping[str, Any]], None] = None,
    eps_design: Iterable[float] = (0.0,),
    eps_eval: Iterable[float] = (0.1,),
    rel_tol: float = DEFAULT_REL_TOL,
) -> Grid:
    """Validate a sweep's grid (the arguments of :func:`sweep`).

    Raises
    ------
    InvalidArgumentError
        Naming the argument: an unknown example, a parameter the factory does not take or a
        required one missing, a parameter value that is not a string, bool or finite number, a
        parameter named like a result column, an empty or negative budget list, more than
        :data:`MAX_ROWS` rows in all (checked before the parameter sets are expanded).
    """
    factory = _factory(plant)
    budgets = _budgets("eps_design", eps_design), _budgets("eps_eval", eps_eval)
    plants = tuple(_parameter_sets(params, lambda n: _check_size(n, *budgets)))
    for p in plants:
        _check_signature(plant, factory, p)
    return Grid(plant, plants, *budgets, _rel_tol(rel_tol))


def _check_size(plants: int, eps_design: Sequence[float], eps_eval: Sequence[float]) -> None:
    rows = plants * len(eps_design) * len(eps_eval)
    if rows > MAX_ROWS:
        counts = {"params": plants, "eps_design": len(eps_design), "eps_eval": len(eps_eval)}
        raise _bad(
            max(counts, key=counts.get),
            f"the grid has {rows:,} rows ({plants:,} parameter sets x {len(eps_design):,} design budgets x "
            f"{len(eps_eval):,} evaluation budgets), more than {MAX_ROWS:,}; split the study",
        )


def _factory(plant: Factory) -> Callable[..., Plant]:
    if isinstance(plant, str):
        if plant not in EXAMPLES:
            raise _bad("plant", f"argument `plant`: unknown example {plant!r}; known: {sorted(EXAMPLES)}")
        return EXAMPLES[plant]
    if not callable(plant):
        raise InvalidArgumentError(
            f"argument `plant` must be an example name or a callable returning a Plant, got {type(plant).__name__}",
            {"argument": "plant"},
        )
    return plant


def _parameter_sets(params, check_size: Callable[[int], None]) -> Iterator[Params]:
    # check_size(number of sets) runs before a Cartesian product is expanded.
    if params is None:
        check_size(1)
        yield {}
        return
    if isinstance(params, Mapping):
        names = list(params)
        values = [_values(f"params[{n!r}]", params[n]) for n in names]
        check_size(math.prod(len(v) for v in values))
        for combo in itertools.product(*values):
            yield dict(zip(names, combo))
        return
    sets = list(params)
    if not sets:
        raise _bad("params", "argument `params` is an empty list of parameter sets")
    check_size(len(sets))
    for i, p in enumerate(sets):
        if not isinstance(p, Mapping):
            raise _bad("params", f"argument `params[{i}]` must be a mapping, got {type(p).__name__}")
        yield {str(k): _scalar(f"params[{i}][{k!r}]", v) for k, v in p.items()}


def _values(where: str, values: Any) -> List[Any]:
    seq = list(values) if isinstance(values, (list, tuple, np.ndarray, range)) else [values]
    if not seq:
        raise _bad("params", f"argument `{where}` is an empty list")
    return [_scalar(where, v) for v in seq]


def _scalar(where: str, v: Any) -> Any:
    # Table columns and the JSON checkpoint need plain scalars; numpy scalars are converted.
    if isinstance(v, (str, bool, np.bool_)):
        return v if isinstance(v, str) else bool(v)
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real) and math.isfinite(float(v)):
        return float(v)
    raise _bad("params", f"argument `{where}`: parameter values must be strings, bools or finite numbers, got {v!r}")


def _check_signature(name: Factory, factory: Callable, p: Params) -> None:
    clash = sorted(set(p) & set(RESULT_COLUMNS))
    if clash:
        raise _bad("params", f"argument `params`: parameter names {clash} clash with result columns")
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return  # builtins without a signature: their own errors become plant_failed rows
    try:
        sig.bind(**p)
    except TypeError as err:
        raise _bad("params", f"argument `params` for plant {_label(name)}: {err}") from None
    passed_on = _PASSED_ON.get(name) if isinstance(name, str) else None
    if passed_on is not None:
        own = set(sig.parameters)
        unknown = sorted(set(p) - own - set(inspect.signature(passed_on).parameters))
        if unknown:
            raise _bad("params", f"argument `params` for plant {_label(name)}: unknown parameters {unknown}")


def _label(name: Factory) -> str:
    return repr(name) if isinstance(name, str) else _qualified_name(name)


def _budgets(name: str, values: Iterable[float]) -> Tuple[float, ...]:
    try:
        out = tuple(float(v) for v in np.atleast_1d(np.asarray(values, dtype=float)).ravel())
    except (TypeError, ValueError) as err:
        raise _bad(name, f"argument `{name}` must be numbers: {err}") from None
    if not out:
        raise _bad(name, f"argument `{name}` is empty")
    bad = [v for v in out if not (math.isfinite(v) and v >= 0)]
    if bad:
        raise _bad(name, f"argument `{name}`: budgets must be finite and >= 0, got {bad}")
    return out


def _rel_tol(rel_tol: float) -> float:
    if not (isinstance(rel_tol, numbers.Real) and 0 < rel_tol < 1):
        raise _bad("rel_tol", f"argument `rel_tol` must be in (0, 1), got {rel_tol!r}")
    return float(rel_tol)


# ------------------------------------------------------------------------------------------
# One design point
# ------------------------------------------------------------------------------------------


def _empty_row(params: Params, eps: float, eps_eval: float) -> Row:
    row: Row = {**params, **{c: math.nan for c in RESULT_COLUMNS}}
    row.update(eps_design=eps, eps_eval=eps_eval, status="ok", message="")
    row.update({c: None for c in _BOOLEAN + _INTEGER})
    return row


def _fail(rows: List[Row], status: str, err: BaseException) -> List[Row]:
    for row in rows:
        row.update(status=status, message=f"{type(err).__name__}: {err}")
    return rows


def point_rows(plant: Union[Plant, Exception], point: Point, eps_eval: Sequence[float], rel_tol: float) -> List[Row]:
    r"""The rows of one design point: :math:`K_\varepsilon`, its :math:`NC` and its
    :math:`AC_{\varepsilon_{eval}}` for each evaluation budget.

    Parameters
    ----------
    plant : Plant or Exception
        The plant, or the exception its factory raised (giving ``plant_failed`` rows).
    point : Point
    eps_eval : sequence of float
    rel_tol : float
    """
    params = dict(point.params)
    rows = [_empty_row(params, point.eps_design, e) for e in eps_eval]
    if isinstance(plant, Exception):
        return _fail(rows, "plant_failed", plant)
    try:
        design = robust_controller(plant, point.eps_design, rel_tol)
    except AdvrobError as err:
        return _fail(rows, "design_failed", err)
    for row in rows:
        row.update(
            gamma=design.gamma, design_power=design.power, design_at_boundary=bool(design.at_boundary),
            design_gamma_lo=design.gamma_lo, design_evaluations=int(design.evaluations),
        )
    try:
        nc = nominal_cost(plant, design.controller)
    except AdvrobError as err:
        return _fail(rows, "evaluation_failed", err)
    for row in rows:
        row["nominal_cost"] = nc
        try:
            ac = adversarial_cost_details(plant, design.controller, row["eps_eval"], rel_tol)
        except AdvrobError as err:
            _fail([row], "evaluation_failed", err)
            continue
        row.update(adversarial_cost=ac.cost, eval_gamma=ac.gamma, eval_power=ac.power, eval_at_boundary=bool(ac.at_boundary))
    return rows


@dataclass(frozen=True)
class Chunk:
    """Consecutive design points: the unit of work sent to a thread or a Dask worker."""

    factory: Factory
    points: Tuple[Point, ...]
    eps_eval: Tuple[float, ...]
    rel_tol: float


def run_chunk(chunk: Chunk) -> List[Tuple[int, List[Row]]]:
    """Compute a chunk: ``[(point index, rows), ...]``.

    Module-level so Dask workers can import it. A factory's exception becomes that plant's
    ``plant_failed`` rows: it is the user's code, and the other plants' work must not be lost.
    """
    return list(iter_chunk(chunk))


def iter_chunk(chunk: Chunk, halt: Optional[threading.Event] = None) -> Iterator[Tuple[int, List[Row]]]:
    """Compute a chunk point by point, yielding ``(point index, rows)`` as each finishes.

    Parameters
    ----------
    chunk : Chunk
    halt : threading.Event, optional
        Once set, no further point is started (the one running cannot be interrupted: the
        core does not return to Python before it is done).
    """
    factory = _factory(chunk.factory)
    plants: Dict[Tuple, Union[Plant, Exception]] = {}
    for point in chunk.points:
        if halt is not None and halt.is_set():
            return
        if point.params not in plants:
            try:
                plants[point.params] = factory(**dict(point.params))
            except Exception as err:  # noqa: BLE001 -- user code; recorded in the row, not hidden
                plants[point.params] = err
        yield point.index, point_rows(plants[point.params], point, chunk.eps_eval, chunk.rel_tol)


def _chunks(grid: Grid, points: Sequence[Point], size: int) -> List[Chunk]:
    starts = range(0, len(points), size)
    return [Chunk(grid.factory, tuple(points[i : i + size]), grid.eps_eval, grid.rel_tol) for i in starts]


# ------------------------------------------------------------------------------------------
# Backends: each yields finished points in any order and cancels what is left when closed
# ------------------------------------------------------------------------------------------


_FINISHED = object()  # a worker thread's last message


@dataclass(frozen=True)
class _Raised:
    # An exception in a worker thread, to be raised in the calling thread.
    error: BaseException


class LocalRun:
    """Chunks on local daemon threads; iterating yields lists of ``(point index, rows)`` as
    points finish (each list holds every point finished since the last one).

    Threads take chunks in order and check between points whether the run was stopped, so
    a finished point is delivered even when its chunk is not done. They are daemon threads: a
    point still running when the process exits (after Ctrl-C, say) does not hold it up.
    """

    def __init__(self, chunks: Sequence[Chunk], workers: int) -> None:
        self._todo: queue.SimpleQueue = queue.SimpleQueue()
        for chunk in chunks:
            self._todo.put(chunk)
        self._results: queue.SimpleQueue = queue.SimpleQueue()
        self._halt = threading.Event()
        self._error: Optional[BaseException] = None
        self._running = min(workers, len(chunks))
        for k in range(self._running):
            threading.Thread(target=self._work, name=f"advrob-sweep-{k}", daemon=True).start()

    def _work(self) -> None:
        try:
            while not self._halt.is_set():
                try:
                    chunk = self._todo.get_nowait()
                except queue.Empty:
                    return
                for result in iter_chunk(chunk, self._halt):
                    self._results.put(result)
        except BaseException as err:  # noqa: BLE001 -- re-raised in the calling thread
            self._results.put(_Raised(err))
        finally:
            self._results.put(_FINISHED)

    def _take(self, item: Any) -> List[Tuple[int, List[Row]]]:
        if item is _FINISHED:
            self._running -= 1
            return []
        if isinstance(item, _Raised):
            self._halt.set()
            if self._error is None:
                self._error = item.error
            return []
        return [item]

    def __iter__(self) -> "LocalRun":
        return self

    def __next__(self) -> List[Tuple[int, List[Row]]]:
        batch: List[Tuple[int, List[Row]]] = []
        while not batch and self._running and self._error is None:
            batch = self._take(self._results.get())  # blocks; Ctrl-C interrupts it
        while self._running:  # whatever else is finished goes into the same write
            try:
                batch += self._take(self._results.get_nowait())
            except queue.Empty:
                break
        if batch:
            return batch
        if self._error is not None:
            error, self._error = self._error, None
            raise error
        raise StopIteration

    def stop(self, grace: float = STOP_GRACE) -> List[Tuple[int, List[Row]]]:
        """Start no more points and give back those finished within ``grace`` seconds.

        Points still running after that are abandoned (their threads end when they finish).
        """
        self._halt.set()
        deadline = time.monotonic() + grace
        kept: List[Tuple[int, List[Row]]] = []
        while self._running:
            try:
                kept += self._take(self._results.get(timeout=max(0.0, deadline - time.monotonic())))
            except queue.Empty:
                break
        return kept

    def close(self) -> None:
        """Start no more points."""
        self._halt.set()


def run_local(chunks: Sequence[Chunk], workers: int) -> LocalRun:
    """Run chunks on ``workers`` threads, yielding finished points as they come (a
    :class:`LocalRun`). Closing it (an error downstream) or :meth:`LocalRun.stop` (Ctrl-C)
    starts no further point; a point already running cannot be interrupted."""
    return LocalRun(chunks, workers)


def run_dask(chunks: Sequence[Chunk], client) -> Iterator[List[Tuple[int, List[Row]]]]:
    """Run chunks as tasks on a ``dask.distributed.Client``, yielding each as it finishes;
    closing the generator cancels the tasks still pending."""
    distributed = require("distributed", "distributed")
    futures = client.map(run_chunk, list(chunks), pure=False)
    try:
        for _fut, result in distributed.as_completed(futures, with_results=True):
            yield result
    finally:
        client.cancel(futures)


# ------------------------------------------------------------------------------------------
# Checkpoint: one JSON line per finished design point
# ------------------------------------------------------------------------------------------


class CheckpointWarning(UserWarning):
    """A checkpoint's last line was torn or invalid: it was dropped (the file repaired) and the
    point it held is computed again."""


class Checkpoint:
    """Append-only JSON-lines record of finished design points, for resuming a sweep.

    The first line holds the grid's :meth:`Grid.fingerprint` and :func:`plant_digest`; each
    further line is ``{"point": i, "rows": [...]}``. JSON keeps floats exactly (``repr``),
    including ``NaN`` and ``Infinity``. When resuming, every line is checked against the grid
    (a point of it, recorded once, one row per evaluation budget with that point's parameters
    and budgets and well-typed results). An invalid last line -- cut short by a killed process,
    or wrong in any other way -- is dropped with a :class:`CheckpointWarning` and the file
    repaired, so a torn header is rewritten; an invalid line before the last is refused.

    Raises
    ------
    InvalidArgumentError
        The file belongs to a different sweep or to other plant data, is not a checkpoint, or
        is corrupt before its last line.
    """

    def __init__(self, path: Union[str, os.PathLike], grid: Grid) -> None:
        self.path = Path(path)
        self.done: Dict[int, List[Row]] = {}
        self._points = grid.points()
        self._eps_eval = grid.eps_eval
        if self.path.is_dir():
            raise _bad("checkpoint", f"checkpoint {self.path} is a directory")
        self._header = {
            "advrob_sweep": _CHECKPOINT_FORMAT, "fingerprint": grid.fingerprint(),
            "plant_data": plant_digest(grid), "points": len(self._points),
        }
        if self.path.exists():
            self._repair(self._load())
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text(json.dumps(self._header) + "\n")
        self._fh = self.path.open("a")

    def _load(self) -> int:
        """Read the valid lines; return the length of the valid part of the file."""
        with self.path.open("rb") as fh:
            lines = fh.readlines()
        good = 0
        for n, raw in enumerate(lines):
            problem = self._accept(n, raw)
            if problem is None:
                good += len(raw)
                continue
            if n < len(lines) - 1:
                raise _bad("checkpoint", f"checkpoint {self.path}: line {n + 1} is corrupt ({problem})")
            if n == 0 and not _HEADER_START.startswith(raw[: len(_HEADER_START)]):
                raise _bad("checkpoint", f"{self.path} is not a sweep checkpoint ({problem}); choose another path")
            warnings.warn(
                f"checkpoint {self.path}: dropped its last line {n + 1} ({problem}); "
                + ("it held no finished point" if n == 0 else "that point is computed again"),
                CheckpointWarning, stacklevel=4,
            )
        return good

    def _accept(self, n: int, raw: bytes) -> Optional[str]:
        """Record line ``n`` if it is valid; otherwise say what is wrong with it."""
        try:
            record = json.loads(raw.decode("utf-8"))
        except UnicodeDecodeError:
            return "not UTF-8 text"
        except (ValueError, RecursionError):
            return "not JSON" if raw.endswith(b"\n") else "cut short"
        if n == 0:
            return self._check_header(record)
        problem = _record_problem(record, self._points, self._eps_eval, self.done)
        if problem is None:
            self.done[record["point"]] = record["rows"]
        return problem

    def _check_header(self, found: Any) -> Optional[str]:
        if not (isinstance(found, dict) and "advrob_sweep" in found):
            return "no sweep header"
        if found.get("fingerprint") != self._header["fingerprint"]:
            raise InvalidArgumentError(
                f"checkpoint {self.path} belongs to a different sweep (other grid, tolerance, advrob version or "
                "checkpoint format); delete it or choose another path",
                {"argument": "checkpoint"},
            )
        if found.get("plant_data") != self._header["plant_data"]:
            raise InvalidArgumentError(
                f"checkpoint {self.path} was written for other plant data: the plant file or factory now gives "
                "different matrices, so its finished points are out of date; delete it (advrob sweep: --restart) "
                "to start over",
                {"argument": "checkpoint"},
            )
        return None

    def _repair(self, good: int) -> None:
        # Cut what was dropped; a file left without its header gets one, a last line without
        # its newline (the process died between the two) gets it.
        with self.path.open("r+b") as fh:
            fh.truncate(good)
            if good == 0:
                fh.write((json.dumps(self._header) + "\n").encode())
                return
            fh.seek(good - 1)
            if fh.read(1) != b"\n":
                fh.write(b"\n")

    def append(self, results: List[Tuple[int, List[Row]]]) -> None:
        """Record finished points and flush, so an interruption keeps them."""
        for index, rows in results:
            self._fh.write(json.dumps({"point": index, "rows": rows}) + "\n")
            self.done[index] = rows
        self._fh.flush()

    def close(self) -> None:
        """Close the file."""
        self._fh.close()


# How a header line starts (json.dumps of the header): a torn first line that starts like
# this is our own interrupted write, any other is somebody else's file, not to be overwritten.
_HEADER_START = b'{"advrob_sweep"'


def _record_problem(
    record: Any, points: Sequence[Point], eps_eval: Sequence[float], done: Mapping[int, Any]
) -> Optional[str]:
    """What is wrong with a checkpoint line's record, or ``None``."""
    if not (isinstance(record, dict) and set(record) == {"point", "rows"}):
        return "not a {point, rows} record"
    index, rows = record["point"], record["rows"]
    if not (type(index) is int and 0 <= index < len(points)):
        return f"point {index!r} is not a point of this grid"
    if index in done:
        return f"point {index} is recorded twice"
    if not (isinstance(rows, list) and len(rows) == len(eps_eval)):
        got = f"{len(rows)} rows" if isinstance(rows, list) else f"rows {type(rows).__name__}"
        return f"point {index} has {got}, the grid has {len(eps_eval)} evaluation budgets"
    for row, e in zip(rows, eps_eval):
        problem = _row_problem(row, points[index], e)
        if problem is not None:
            return f"point {index}: {problem}"
    return None


def _row_problem(row: Any, point: Point, eps_eval: float) -> Optional[str]:
    """What is wrong with one recorded row of ``point`` at ``eps_eval``, or ``None``."""
    keys = dict(point.params)
    if not (isinstance(row, dict) and set(row) == set(keys) | set(RESULT_COLUMNS)):
        return "a row without the sweep's columns"
    keys.update(eps_design=point.eps_design, eps_eval=eps_eval)
    for name, value in keys.items():
        # By type too: JSON keeps str, bool, int and float apart, and True == 1.
        if not (type(row[name]) is type(value) and row[name] == value):
            return f"`{name}` is {row[name]!r}, the grid says {value!r}"
    checks = [(c, _is_float) for c in _FLOAT] + [(c, _is_flag) for c in _BOOLEAN] + [(c, _is_count) for c in _INTEGER]
    checks += [("status", STATUSES.__contains__), ("message", lambda v: isinstance(v, str))]
    for name, valid in checks:
        if not valid(row[name]):
            return f"`{name}` is {row[name]!r}"
    return None


def _is_float(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_flag(value: Any) -> bool:
    return value is None or isinstance(value, bool)


def _is_count(value: Any) -> bool:
    return value is None or type(value) is int


class _Memory:
    # The checkpoint interface without a file.
    def __init__(self) -> None:
        self.done: Dict[int, List[Row]] = {}

    def append(self, results: List[Tuple[int, List[Row]]]) -> None:
        self.done.update(results)

    def close(self) -> None:
        pass


# ------------------------------------------------------------------------------------------
# The sweep
# ------------------------------------------------------------------------------------------


def sweep(
    plant: Factory,
    params: Union[Mapping[str, Any], Sequence[Mapping[str, Any]], None] = None,
    eps_design: Iterable[float] = (0.0,),
    eps_eval: Iterable[float] = (0.1,),
    *,
    rel_tol: float = DEFAULT_REL_TOL,
    checkpoint: Union[str, os.PathLike, None] = None,
    client=None,
    workers: Optional[int] = None,
    chunk_size: Optional[int] = None,
    progress: bool = True,
    on_chunk: Optional[Callable[[List[Row]], None]] = None,
):
    r"""Robust designs for every (parameters, design budget), evaluated at every evaluation
    budget: a tidy table.

    For each plant :math:`G(\theta)` and :math:`\varepsilon` in ``eps_design``:
    :math:`K_\varepsilon` = ``robust_controller(G, eps)`` (Algorithm 2), then
    :math:`NC(K_\varepsilon)` and :math:`AC_{\varepsilon_{eval}}(K_\varepsilon) = \min_\gamma
    J_\gamma(K_\varepsilon) + \gamma^2\varepsilon_{eval}` for each :math:`\varepsilon_{eval}`.

    Parameters
    ----------
    plant : str or callable
        A name in :data:`EXAMPLES` (``"integrator"``, ``"scalar"``, ``"cartpole"``) or
        ``callable(**params) -> Plant``. With a Dask client a callable must be importable
        (or picklable) on the workers.
    params : mapping of name -> value(s), or sequence of mappings, optional
        A mapping is a Cartesian product in the order given (the last name varies fastest),
        e.g. ``{"setting": ["state_feedback"], "rho": [0.15, 0.5]}``; a sequence lists the
        parameter sets explicitly. Values are strings, bools or finite numbers.
    eps_design : iterable of float, default (0,)
        Design budgets :math:`\varepsilon \ge 0` (0: the nominal design).
    eps_eval : iterable of float, default (0.1,)
        Evaluation budgets :math:`\varepsilon_{eval} \ge 0`.
    rel_tol : float, default 1e-9
        Relative tolerance of the level searches (design and evaluation).
    checkpoint : path, optional
        JSON-lines file recording finished design points. If it exists (from an interrupted
        call with the same grid and plant data, :class:`Checkpoint`) only the missing points
        are computed. Building the checkpoint's :func:`plant_digest` calls the factory once per
        parameter set in this thread.
    client : dask.distributed.Client, optional
        Run on this cluster instead of local threads.
    workers : int, optional
        Local threads (default ``os.cpu_count()``); not with ``client``.
    chunk_size : int, optional
        Design points per task. Default: about 32 chunks per local thread, 16 per Dask worker
        thread (fewer, larger tasks amortize the scheduler's overhead).
    progress : bool, default True
        A tqdm progress bar over design points.
    on_chunk : callable, optional
        Called with the rows of each batch of finished design points after they are
        checkpointed (locally the points finished since the last call, with Dask a chunk; in
        the calling thread; an exception it raises stops the sweep, keeping the checkpoint).

    Returns
    -------
    pandas.DataFrame
        One row per (parameters, ``eps_design``, ``eps_eval``) in grid order. Columns: the
        parameters, then :data:`RESULT_COLUMNS`: ``gamma`` (design level, ``inf`` at
        :math:`\varepsilon = 0`), ``nominal_cost``, ``adversarial_cost``, the design's
        ``design_power``, ``design_at_boundary``, ``design_gamma_lo``, ``design_evaluations``,
        the evaluation's ``eval_gamma``, ``eval_power``, ``eval_at_boundary``, and ``status``,
        ``message``. Failed rows have NaN (or NA) results and say why.

    Raises
    ------
    InvalidArgumentError
        A malformed grid (:func:`make_grid`), a checkpoint of another sweep or of other plant
        data, or corrupt (:class:`Checkpoint`), bad ``workers`` or ``chunk_size``.
    KeyboardInterrupt
        Re-raised after pending work is cancelled, within about :data:`STOP_GRACE` seconds
        locally; every point finished by then stays in ``checkpoint``.

    Examples
    --------
    >>> import advrob.sweep as sw
    >>> df = sw.sweep("integrator", {"rho": [0.5]}, eps_design=[0.0, 0.05], eps_eval=[0.1], progress=False)
    >>> df[["eps_design", "nominal_cost", "adversarial_cost"]].round(4).values.tolist()
    [[0.0, 7.0, 13.1947], [0.05, 7.0834, 12.8635]]
    >>> list(df["status"])
    ['ok', 'ok']
    """
    pd = require("pandas", "sweep")
    grid = make_grid(plant, params, eps_design, eps_eval, rel_tol)
    backend = _backend(client, workers, chunk_size)  # checked before a checkpoint is written
    record = Checkpoint(checkpoint, grid) if checkpoint is not None else _Memory()
    try:
        points = grid.points()
        todo = [p for p in points if p.index not in record.done]
        if todo:
            _drive(record, backend(grid, todo), len(points), len(points) - len(todo), progress, on_chunk)
    finally:
        record.close()
    return to_frame([row for i in range(len(points)) for row in record.done[i]], grid.parameter_names, pd)


def _backend(client, workers: Optional[int], chunk_size: Optional[int]):
    if chunk_size is not None and not (isinstance(chunk_size, numbers.Integral) and chunk_size >= 1):
        raise _bad("chunk_size", f"argument `chunk_size` must be an integer >= 1, got {chunk_size!r}")
    if client is not None:
        if workers is not None:
            raise _bad("workers", "arguments `client` and `workers` exclude each other")
        threads = max(1, sum(client.nthreads().values()))
        return lambda grid, todo: run_dask(_chunks(grid, todo, _size(chunk_size, len(todo), 16 * threads)), client)
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, numbers.Integral) and workers >= 1):
        raise _bad("workers", f"argument `workers` must be an integer >= 1, got {workers!r}")
    return lambda grid, todo: run_local(_chunks(grid, todo, _size(chunk_size, len(todo), 32 * workers)), int(workers))


def _size(chunk_size: Optional[int], points: int, tasks: int) -> int:
    # The default makes about `tasks` chunks: fewer, larger tasks amortize a scheduler's overhead.
    return chunk_size or max(1, math.ceil(points / tasks))


def _drive(record, results: Iterator, total: int, done: int, progress: bool, on_chunk) -> None:
    tqdm = require("tqdm", "sweep").tqdm if progress else None
    bar = tqdm(total=total, initial=done, unit="design", desc="sweep", dynamic_ncols=True) if tqdm else None
    try:
        with contextlib.closing(results):
            try:
                for batch in results:
                    _keep(record, batch, bar)
                    if on_chunk is not None:
                        on_chunk([row for _, rows in batch for row in rows])
            except BaseException:
                # Ctrl-C or an error: the points the threads finish within STOP_GRACE are kept
                # too (Dask's results stay on the cluster and are cancelled).
                if isinstance(results, LocalRun):
                    _keep(record, results.stop(), bar)
                raise
    finally:
        if bar is not None:
            bar.close()


def _keep(record, batch: List[Tuple[int, List[Row]]], bar) -> None:
    record.append(batch)
    if bar is not None:
        bar.update(len(batch))


# ------------------------------------------------------------------------------------------
# Tables on disk
# ------------------------------------------------------------------------------------------


def to_frame(rows: List[Row], parameter_names: Sequence[str], pd=None):
    """Rows as a DataFrame with the sweep's column order and dtypes (nullable ``boolean`` for
    the boundary flags, ``Int64`` for the design's evaluation count)."""
    pd = pd or require("pandas", "sweep")
    columns = list(parameter_names) + list(RESULT_COLUMNS)
    return _typed(pd.DataFrame(rows, columns=columns), pd)


def _typed(df, pd):
    for c in _BOOLEAN:
        df[c] = df[c].astype("boolean")
    for c in _INTEGER:
        df[c] = df[c].astype("Int64")
    for c in _TEXT:
        df[c] = df[c].astype(object).fillna("").astype(str)  # an all-empty CSV column reads as NaN
    return df


def write_table(df, path: Union[str, os.PathLike]) -> Path:
    """Write a sweep table as ``.csv`` or ``.parquet`` (by the suffix; Parquet needs the
    ``parquet`` extra). Floats are written so that :func:`read_table` gives them back exactly.

    Raises
    ------
    InvalidArgumentError
        :func:`check_output` refuses ``path``.
    """
    path = check_output(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        df.to_csv(path, index=False)
    else:
        df.to_parquet(path, index=False)
    return path


def check_output(path: Union[str, os.PathLike], argument: str = "path") -> Path:
    """``path`` as a :class:`~pathlib.Path` if a table can be written there, checked before
    anything is computed.

    Raises
    ------
    InvalidArgumentError
        Naming ``argument``: a suffix other than ``.csv`` or ``.parquet``, ``.parquet`` without
        pyarrow, an existing directory, or a directory that cannot be created or written in
        (:func:`writable_directory`).
    """
    path = _table_name(path, argument)
    problem = _directory_problem(path.parent)
    if problem is not None:
        raise _bad(argument, f"{argument} {path} cannot be written: {problem}")
    return path


def _table_name(path: Union[str, os.PathLike], argument: str) -> Path:
    # What can be said of a table's name without writing anything.
    path = Path(path)
    if path.suffix not in (".csv", ".parquet"):
        raise _bad(argument, f"{argument} {path} must end in .csv or .parquet")
    if path.is_dir():
        raise _bad(argument, f"{argument} {path} is a directory; give a file name ending in {path.suffix}")
    if path.suffix == ".parquet":
        try:
            require("pyarrow", "parquet")
        except ImportError as err:
            raise _bad(argument, f"{argument} {path}: {err}") from None
    return path


def writable_directory(path: Union[str, os.PathLike], argument: str = "path") -> Path:
    """``path`` as a :class:`~pathlib.Path` if it is, or can be created as, a directory this
    process can write in. Nothing is created: the nearest existing ancestor is probed with a
    temporary file (permission bits do not tell, e.g. for root or on a read-only mount).

    Raises
    ------
    InvalidArgumentError
        Naming ``argument`` and the ancestor in the way.
    """
    path = Path(path)
    problem = _directory_problem(path)
    if problem is not None:
        raise _bad(argument, f"{argument} {path} cannot be used as a directory: {problem}")
    return path


def _directory_problem(path: Path) -> Optional[str]:
    """Why ``path`` cannot be (made) a writable directory, or ``None``."""
    probe = path
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if not probe.is_dir():
        return f"{probe} is not a directory"
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as err:
        return f"cannot write in {probe} ({err.strerror or err})"
    return None


@contextlib.contextmanager
def removing_new_directories(path: Union[str, os.PathLike]) -> Iterator[None]:
    """Remove the directories of ``path`` that did not exist before the block and are empty
    after it, when it raises: a failed run leaves no empty output directory behind."""
    missing = []
    probe = Path(path)
    while not probe.exists() and probe.parent != probe:
        missing.append(probe)
        probe = probe.parent
    try:
        yield
    except BaseException:
        for directory in missing:  # deepest first
            with contextlib.suppress(OSError):  # not empty (a checkpoint kept), or never made
                directory.rmdir()
        raise


def read_table(path: Union[str, os.PathLike]):
    """Read a table written by :func:`write_table`, with the sweep's dtypes restored.

    In a CSV only the result columns' empty fields are missing values: string parameters
    such as ``"None"``, ``"NA"``, ``"null"`` or ``""`` come back as those strings.
    """
    pd = require("pandas", "sweep")
    path = Path(path)
    if path.suffix == ".parquet":
        require("pyarrow", "parquet")
        df = pd.read_parquet(path)
    elif path.suffix == ".csv":
        # write_table writes NaN and NA as empty fields; pandas' default list of NA spellings
        # ("None", "NA", "null", "", ...) would also swallow string parameters.
        missing = {c: [""] for c in RESULT_COLUMNS if c not in _TEXT}
        df = pd.read_csv(path, keep_default_na=False, na_values=missing)
    else:
        raise _bad("path", f"argument `path`: {path} must end in .csv or .parquet")
    return _typed(df, pd)


# ------------------------------------------------------------------------------------------
# TOML study configurations (the `advrob sweep CONFIG.toml` command)
# ------------------------------------------------------------------------------------------

_CONFIG_KEYS = {"example", "factory", "plant_file", "params", "budgets", "output", "rel_tol"}


@dataclass(frozen=True)
class Study:
    """A sweep read from a TOML file (:func:`load_study`): the grid and where to write it."""

    grid: Grid
    output: Path

    @property
    def checkpoint(self) -> Path:
        """``OUTPUT.checkpoint.jsonl`` next to the output."""
        return self.output.with_name(self.output.name + ".checkpoint.jsonl")

    def saved(self) -> int:
        """Finished design points in the checkpoint (0 without one)."""
        if not self.checkpoint.exists():
            return 0
        with self.checkpoint.open("rb") as fh:
            return max(0, sum(raw.endswith(b"\n") for raw in fh) - 1)


def read_plant_file(path: Union[str, os.PathLike]) -> Plant:
    """:func:`advrob.experiments.load_plant`, with every mistake in the file refused by name.

    Raises
    ------
    InvalidArgumentError
        The file is missing or not a file, is not an ``.npz`` archive of numeric arrays
        (``numpy.savez`` writes one), its keys match no plant form, or its matrices make no
        valid plant (wrong shapes, NaN, ...).
    """
    from .experiments import load_plant

    path = Path(path)
    if not path.is_file():
        raise _bad("plant_file", f"plant file {path} {'is a directory' if path.is_dir() else 'does not exist'}")
    _check_npz(path)
    try:
        return load_plant(str(path))
    except AdvrobError as err:
        text = str(err)
        raise _bad("plant_file", text if text.startswith(str(path)) else f"plant file {path}: {text}") from None


def _check_npz(path: Path) -> None:
    # np.load's own errors name pickles and zip internals; the user needs to hear "not an .npz".
    not_npz = _bad("plant_file", f"plant file {path} is not an .npz archive of numeric matrices (numpy.savez writes one)")
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        raise not_npz from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise not_npz  # a single .npy array
    with data:
        try:
            arrays = [data[k] for k in data.files]
        except (OSError, ValueError, EOFError, zipfile.BadZipFile):
            raise not_npz from None
    if not all(a.dtype.kind in "biufc" for a in arrays):  # text or records: not matrices
        raise not_npz


def _config_error(path: Path, message: str) -> InvalidArgumentError:
    return InvalidArgumentError(f"config {path}: {message}", {"argument": "config"})


def _toml():
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    return require("tomli", "sweep")


def load_study(path: Union[str, os.PathLike], output: Union[str, os.PathLike, None] = None) -> Study:
    """Read a study configuration.

    The file names one plant source -- ``example = "integrator"`` (a name in
    :data:`EXAMPLES`), ``factory = "module:function"`` (imported; the config's directory is
    searched first) or ``plant_file = "plant.npz"`` (one plant, :func:`advrob.experiments.load_plant`)
    -- and ``[params]`` (name = value, list, ``{linspace = [start, stop, n]}`` or
    ``{geomspace = [start, stop, n]}``; a Cartesian product), ``[budgets]`` with ``design``
    and ``eval`` (same forms), and optionally ``output`` (``.csv`` or ``.parquet``, default
    ``<config name>.csv``; relative to the current directory) and ``rel_tol``. Grid points
    from ``linspace``/``geomspace`` are rounded to 12 significant digits so that 0.03 is 0.03.

    Raises
    ------
    InvalidArgumentError
        Unknown keys, not exactly one plant source, a plant file :func:`read_plant_file`
        refuses, an output name that is no .csv or .parquet file, a grid :func:`make_grid` refuses,
        or a malformed value (naming it).
    """
    path = Path(path)
    try:
        with path.open("rb") as fh:
            cfg = _toml().load(fh)
    except OSError as err:
        raise _config_error(path, f"{err.strerror or err}") from None
    except ValueError as err:  # tomllib.TOMLDecodeError; a config that is not UTF-8
        raise _config_error(path, f"{err}") from None
    unknown = sorted(set(cfg) - _CONFIG_KEYS)
    if unknown:
        raise _config_error(path, f"unknown keys {unknown}; allowed: {sorted(_CONFIG_KEYS)}")
    budgets = _table(cfg, "budgets", path)
    unknown = sorted(set(budgets) - {"design", "eval"})
    if unknown:
        raise _config_error(path, f"unknown keys {unknown} in [budgets]; allowed: design, eval")
    params = {k: _expand(f"params.{k}", v, path) for k, v in _table(cfg, "params", path).items()}
    grid = make_grid(
        _plant_source(cfg, path), params or None,
        _expand("budgets.design", budgets.get("design", [0.0]), path),
        _expand("budgets.eval", budgets.get("eval", [0.1]), path),
        cfg.get("rel_tol", DEFAULT_REL_TOL),
    )
    # Only the name is checked here (a study can be loaded to be looked at); run_study checks
    # that it can be written before computing.
    return Study(grid, _output(cfg, path) if output is None else _table_name(output, "output"))


def _output(cfg: Mapping, path: Path) -> Path:
    value = cfg.get("output", path.stem + ".csv")
    if not isinstance(value, str):
        raise _config_error(path, f"`output` must be a file name ending in .csv or .parquet, got {value!r}")
    try:
        return _table_name(value, "output")
    except InvalidArgumentError as err:
        raise _config_error(path, str(err)) from None


def _table(cfg: Mapping, key: str, path: Path) -> Mapping:
    value = cfg.get(key, {})
    if not isinstance(value, Mapping):
        raise _config_error(path, f"`{key}` must be a table ([{key}])")
    return value


def _plant_source(cfg: Mapping, path: Path) -> Factory:
    given = [k for k in ("example", "factory", "plant_file") if k in cfg]
    if len(given) != 1:
        raise _config_error(path, f"give exactly one of `example`, `factory`, `plant_file` (found {given or 'none'})")
    key, value = given[0], cfg[given[0]]
    if key == "example":
        return value
    if key == "plant_file":
        from functools import partial

        if not isinstance(value, str):
            raise _config_error(path, f"`plant_file` must be a file name, got {value!r}")
        plant_file = str((path.parent / value).resolve())
        try:
            read_plant_file(plant_file)  # refuse a missing or malformed file now, not as failed rows
        except InvalidArgumentError as err:
            raise _config_error(path, str(err)) from None
        return partial(read_plant_file, plant_file)
    return _import_factory(value, path)


def _import_factory(spec: Any, path: Path) -> Callable[..., Plant]:
    module, _, name = str(spec).partition(":")
    if not module or not name:
        raise _config_error(path, f"`factory` must be 'module:function', got {spec!r}")
    here = str(path.parent.resolve())
    if here not in sys.path:
        sys.path.insert(0, here)
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as err:
        raise _config_error(path, f"cannot import factory {spec!r}: {err}") from err


def _expand(where: str, value: Any, path: Path) -> Any:
    if not isinstance(value, Mapping):
        return value
    if len(value) != 1 or next(iter(value)) not in ("linspace", "geomspace"):
        forms = "a value, a list, {linspace = [a, b, n]} or {geomspace = [a, b, n]}"
        raise _config_error(path, f"`{where}` must be {forms}")
    (kind, spec), = value.items()
    n = spec[2] if isinstance(spec, list) and len(spec) == 3 else None
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise _config_error(path, f"`{where}.{kind}` must be [start, stop, n] with integer n >= 1, got {spec!r}")
    if n > MAX_ROWS:  # before numpy allocates it
        raise _config_error(path, f"`{where}.{kind}`: n = {n:,} values, more than a grid may have ({MAX_ROWS:,} rows)")
    try:
        values = getattr(np, kind)(float(spec[0]), float(spec[1]), spec[2])
    except (ValueError, TypeError) as err:
        raise _config_error(path, f"`{where}.{kind}`: {err}") from err
    return [float(f"{v:.12g}") for v in values]


class StudyFailedError(NoSolutionError):
    """Every row of a study failed; the message says why in plain words (:func:`failure_reason`)."""


def run_study(study: Study, *, restart: bool = False, write_failed: bool = True, **options):
    """Run a :class:`Study` with its checkpoint, write its table and remove the checkpoint.

    The output is checked (:func:`check_output`) before anything is computed. Directories
    created for the output are removed again when the run fails and leaves them empty.

    Parameters
    ----------
    study : Study
    restart : bool, default False
        Discard an existing checkpoint instead of resuming it.
    write_failed : bool, default True
        Whether to write the table when every row failed. If False such a run writes nothing,
        removes its checkpoint and raises :class:`StudyFailedError`.
    **options
        Passed to :func:`sweep` (``client``, ``workers``, ``chunk_size``, ``progress``, ...).

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    InvalidArgumentError
        As :func:`sweep`, or an output that cannot be written.
    StudyFailedError
        With ``write_failed=False``, when every row failed.
    """
    output = check_output(study.output, "output")
    with removing_new_directories(output.parent):
        if restart and study.checkpoint.exists():
            study.checkpoint.unlink()
        g = study.grid
        grid = (g.factory, list(g.plants), g.eps_design, g.eps_eval)
        table = sweep(*grid, rel_tol=g.rel_tol, checkpoint=study.checkpoint, **options)
        reason = None if write_failed else failure_reason(table, g)
        if reason is not None:
            study.checkpoint.unlink()  # nothing worth resuming: the same grid fails the same way
            raise StudyFailedError(reason, {"rows": len(table)})
        write_table(table, output)
        study.checkpoint.unlink()
    return table


# ------------------------------------------------------------------------------------------
# Why a run failed, in plain words
# ------------------------------------------------------------------------------------------


def failure_reason(table, grid: Grid) -> Optional[str]:
    """Why every row of a sweep table failed, in plain words; ``None`` if a row succeeded.

    Parameter sets are grouped by reason. For a failed design the plant is rebuilt and
    :func:`diagnose_plant` names an unstabilizable or undetectable plant where it is one;
    otherwise the row's message is the reason.

    Parameters
    ----------
    table : pandas.DataFrame
        As :func:`sweep` returned it for ``grid`` (grid order).
    grid : Grid
    """
    if (table["status"] == "ok").any():
        return None
    per_plant = len(grid.eps_design) * len(grid.eps_eval)
    groups: Dict[str, List[Params]] = {}
    for k, params in enumerate(grid.plants):
        rows = table.iloc[k * per_plant : (k + 1) * per_plant]
        groups.setdefault(_plain_reason(grid, params, rows), []).append(params)
    parts = [f"{_params_text(sets)}: {reason}" for reason, sets in itertools.islice(groups.items(), 3)]
    more = f"; and {len(groups) - 3} other reasons" if len(groups) > 3 else ""
    return f"all {len(table)} rows failed; " + "; ".join(parts) + more


def _plain_reason(grid: Grid, params: Params, rows) -> str:
    first = rows.iloc[0]
    if first["status"] == "design_failed":
        try:
            plant = _factory(grid.factory)(**params)
        except Exception:  # noqa: BLE001 -- it built in the sweep; if not now, say what the row says
            plant = None
        diagnosis = diagnose_plant(plant) if isinstance(plant, Plant) else None
        if diagnosis is not None:
            return diagnosis
    return f"{first['status'].replace('_', ' ')}: {first['message']}"


def _params_text(sets: List[Params]) -> str:
    shown = ", ".join(f"{k} = {v!r}" for k, v in sets[0].items()) or "the plant"
    return shown + (f" and {len(sets) - 1} other parameter sets" if len(sets) > 1 else "")


#: Relative tolerance of :func:`diagnose_plant`'s tests: an eigenvalue within this of the unit
#: circle counts as on it, a PBH matrix whose smallest singular value is within this of its
#: largest as rank deficient (the square root of the rounding unit: eigenvalues of a
#: Jordan block are only that accurate).
DIAGNOSIS_TOL = math.sqrt(np.finfo(float).eps)


def diagnose_plant(plant: Plant) -> Optional[str]:
    r"""Why no stabilizing design can exist for ``plant``, in plain words, or ``None``.

    The Popov-Belevitch-Hautus tests: :math:`(A, B_2)` is stabilizable iff
    :math:`[A - \lambda I,\ B_2]` has full row rank for every eigenvalue :math:`\lambda` of
    :math:`A` with :math:`|\lambda| \ge 1`; :math:`(A, C_2)` is detectable iff
    :math:`[A - \lambda I;\ C_2]` has full column rank for those. Both are necessary for the
    LQR / Kalman / LQG design and for Algorithm 2 (within :data:`DIAGNOSIS_TOL`).

    Examples
    --------
    >>> from advrob.examples import integrator
    >>> print(diagnose_plant(integrator("state_feedback", 0.0)).replace(" (", "\n("))
    (A, B2) is not stabilizable: the mode of A at eigenvalue 1
    (on or outside the unit circle) cannot be moved by the input u
    >>> diagnose_plant(integrator("state_feedback", 0.5)) is None
    True
    """
    problems = []
    mode = _pbh_mode(plant.A, plant.B2)
    if mode is not None:
        problems.append(f"(A, B2) is not stabilizable: the mode of A at eigenvalue {_eig_text(mode)} "
                        "(on or outside the unit circle) cannot be moved by the input u")
    mode = _pbh_mode(plant.A.T, plant.C2.T)
    if mode is not None:
        problems.append(f"(A, C2) is not detectable: the mode of A at eigenvalue {_eig_text(mode)} "
                        "(on or outside the unit circle) does not show in the measurement y")
    return "; ".join(problems) or None


def _pbh_mode(A: np.ndarray, B: np.ndarray) -> Optional[complex]:
    """An eigenvalue of ``A`` on or outside the unit circle that ``B`` cannot reach, or ``None``."""
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(A, 2)), float(np.linalg.norm(B, 2)) if B.size else 0.0)
    for lam in np.linalg.eigvals(A):
        if abs(lam) < 1 - DIAGNOSIS_TOL:
            continue
        sigma = np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)
        if sigma[n - 1] <= DIAGNOSIS_TOL * scale:
            return complex(lam)
    return None


def _eig_text(lam: complex) -> str:
    return f"{lam.real:.6g}" if abs(lam.imag) <= DIAGNOSIS_TOL * max(1.0, abs(lam)) else f"{lam:.6g}"


__all__ = [
    "EXAMPLES",
    "RESULT_COLUMNS",
    "STATUSES",
    "Point",
    "Grid",
    "make_grid",
    "point_rows",
    "Chunk",
    "run_chunk",
    "run_local",
    "run_dask",
    "Checkpoint",
    "CheckpointWarning",
    "LocalRun",
    "iter_chunk",
    "plant_digest",
    "sweep",
    "to_frame",
    "write_table",
    "read_table",
    "check_output",
    "writable_directory",
    "removing_new_directories",
    "read_plant_file",
    "Study",
    "load_study",
    "run_study",
    "StudyFailedError",
    "failure_reason",
    "diagnose_plant",
    "DIAGNOSIS_TOL",
    "MAX_ROWS",
    "STOP_GRACE",
    "require",
]
