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
  interrupted sweep (Ctrl-C, a crash, a killed job) called again with the same grid and path
  computes only what is missing and returns exactly the uninterrupted table.

pandas (the ``sweep`` extra), tqdm (progress bars), pyarrow (Parquet, the ``parquet`` extra)
and dask (the ``distributed`` extra) are imported only when used.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import importlib
import inspect
import itertools
import json
import math
import numbers
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import examples
from .errors import AdvrobError, InvalidArgumentError
from .evaluation import DEFAULT_REL_TOL, adversarial_cost_details, nominal_cost
from .plant import Plant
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
_CHECKPOINT_FORMAT = 1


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
        """SHA-256 of everything the table depends on, to refuse resuming a different sweep."""
        from . import __version__

        name = self.factory if isinstance(self.factory, str) else _qualified_name(self.factory)
        spec = [_CHECKPOINT_FORMAT, __version__, name, self.plants, self.eps_design, self.eps_eval, self.rel_tol]
        return hashlib.sha256(json.dumps(spec).encode()).hexdigest()


def _qualified_name(fn: Callable) -> str:
    inner = getattr(fn, "func", fn)  # functools.partial
    name = f"{getattr(inner, '__module__', '?')}.{getattr(inner, '__qualname__', repr(inner))}"
    extra = (getattr(fn, "args", ()), getattr(fn, "keywords", {})) if inner is not fn else ()
    return name + (repr(extra) if extra else "")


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
        parameter named like a result column, an empty or negative budget list.
    """
    factory = _factory(plant)
    plants = tuple(_parameter_sets(params))
    for p in plants:
        _check_signature(plant, factory, p)
    return Grid(plant, plants, _budgets("eps_design", eps_design), _budgets("eps_eval", eps_eval), _rel_tol(rel_tol))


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


def _parameter_sets(params) -> Iterator[Params]:
    if params is None:
        yield {}
        return
    if isinstance(params, Mapping):
        names = list(params)
        values = [_values(f"params[{n!r}]", params[n]) for n in names]
        for combo in itertools.product(*values):
            yield dict(zip(names, combo))
        return
    sets = list(params)
    if not sets:
        raise _bad("params", "argument `params` is an empty list of parameter sets")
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
    factory = _factory(chunk.factory)
    plants: Dict[Tuple, Union[Plant, Exception]] = {}
    out = []
    for point in chunk.points:
        if point.params not in plants:
            try:
                plants[point.params] = factory(**dict(point.params))
            except Exception as err:  # noqa: BLE001 -- user code; recorded in the row, not hidden
                plants[point.params] = err
        out.append((point.index, point_rows(plants[point.params], point, chunk.eps_eval, chunk.rel_tol)))
    return out


def _chunks(grid: Grid, points: Sequence[Point], size: int) -> List[Chunk]:
    starts = range(0, len(points), size)
    return [Chunk(grid.factory, tuple(points[i : i + size]), grid.eps_eval, grid.rel_tol) for i in starts]


# ------------------------------------------------------------------------------------------
# Backends: each yields finished chunks in any order and cancels what is left when closed
# ------------------------------------------------------------------------------------------


def run_local(chunks: Sequence[Chunk], workers: int) -> Iterator[List[Tuple[int, List[Row]]]]:
    """Run chunks on ``workers`` threads (in this thread for ``workers = 1``), yielding each as
    it finishes. Closing the generator (Ctrl-C, an error downstream) cancels chunks not started;
    a chunk already running finishes in the background and is discarded."""
    if workers == 1:
        for chunk in chunks:
            yield run_chunk(chunk)
        return
    pool = cf.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="advrob-sweep")
    try:
        futures = [pool.submit(run_chunk, c) for c in chunks]
        for fut in cf.as_completed(futures):
            yield fut.result()
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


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


class Checkpoint:
    """Append-only JSON-lines record of finished design points, for resuming a sweep.

    The first line holds the grid's :meth:`Grid.fingerprint`; each further line is
    ``{"point": i, "rows": [...]}``. JSON keeps floats exactly (``repr``), including ``NaN`` and
    ``Infinity``. A last line cut short by a killed process is dropped when resuming.

    Raises
    ------
    InvalidArgumentError
        The file belongs to a different sweep, or is corrupt before its last line.
    """

    def __init__(self, path: Union[str, os.PathLike], grid: Grid) -> None:
        self.path = Path(path)
        self.done: Dict[int, List[Row]] = {}
        header = {"advrob_sweep": _CHECKPOINT_FORMAT, "fingerprint": grid.fingerprint(), "points": len(grid.points())}
        if self.path.exists() and self.path.stat().st_size > 0:
            good = self._load(header)
            with self.path.open("r+b") as fh:
                fh.truncate(good)  # drop a torn last line before appending
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text(json.dumps(header) + "\n")
        self._fh = self.path.open("a")

    def _load(self, header: Row) -> int:
        good = 0
        with self.path.open("rb") as fh:
            lines = fh.readlines()
        for n, raw in enumerate(lines):
            try:
                record = json.loads(raw) if raw.endswith(b"\n") else None
            except json.JSONDecodeError:
                record = None
            if record is None:
                if n == len(lines) - 1:
                    break
                raise _bad("checkpoint", f"checkpoint {self.path}: line {n + 1} is corrupt")
            if n == 0:
                self._check_header(record, header)
            else:
                self.done[int(record["point"])] = record["rows"]
            good += len(raw)
        return good

    def _check_header(self, found: Row, expected: Row) -> None:
        if found.get("fingerprint") != expected["fingerprint"]:
            raise InvalidArgumentError(
                f"checkpoint {self.path} belongs to a different sweep (other grid, tolerance or advrob version); "
                "delete it or choose another path",
                {"argument": "checkpoint"},
            )

    def append(self, results: List[Tuple[int, List[Row]]]) -> None:
        """Record finished points and flush, so an interruption keeps them."""
        for index, rows in results:
            self._fh.write(json.dumps({"point": index, "rows": rows}) + "\n")
            self.done[index] = rows
        self._fh.flush()

    def close(self) -> None:
        """Close the file."""
        self._fh.close()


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
        call with the same grid) only the missing points are computed.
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
        Called with the rows of each finished chunk after they are checkpointed (in the
        calling thread; an exception it raises stops the sweep, keeping the checkpoint).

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
        A malformed grid (:func:`make_grid`), a checkpoint of another sweep, bad ``workers``
        or ``chunk_size``.
    KeyboardInterrupt
        Re-raised after pending work is cancelled; finished points stay in ``checkpoint``.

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
    record = Checkpoint(checkpoint, grid) if checkpoint is not None else _Memory()
    try:
        points = grid.points()
        todo = [p for p in points if p.index not in record.done]
        if todo:
            backend = _backend(client, workers, len(todo), chunk_size)
            _drive(record, backend(grid, todo), len(points), len(points) - len(todo), progress, on_chunk)
    finally:
        record.close()
    return to_frame([row for i in range(len(points)) for row in record.done[i]], grid.parameter_names, pd)


def _backend(client, workers: Optional[int], n: int, chunk_size: Optional[int]):
    if chunk_size is not None and not (isinstance(chunk_size, numbers.Integral) and chunk_size >= 1):
        raise _bad("chunk_size", f"argument `chunk_size` must be an integer >= 1, got {chunk_size!r}")
    if client is not None:
        if workers is not None:
            raise _bad("workers", "arguments `client` and `workers` exclude each other")
        threads = max(1, sum(client.nthreads().values()))
        size = chunk_size or max(1, math.ceil(n / (16 * threads)))
        return lambda grid, todo: run_dask(_chunks(grid, todo, size), client)
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, numbers.Integral) and workers >= 1):
        raise _bad("workers", f"argument `workers` must be an integer >= 1, got {workers!r}")
    size = chunk_size or max(1, math.ceil(n / (32 * workers)))
    return lambda grid, todo: run_local(_chunks(grid, todo, size), int(workers))


def _drive(record, results: Iterator, total: int, done: int, progress: bool, on_chunk) -> None:
    tqdm = require("tqdm", "sweep").tqdm if progress else None
    bar = tqdm(total=total, initial=done, unit="design", desc="sweep", dynamic_ncols=True) if tqdm else None
    try:
        with contextlib.closing(results):
            for chunk in results:
                record.append(chunk)
                if bar is not None:
                    bar.update(len(chunk))
                if on_chunk is not None:
                    on_chunk([row for _, rows in chunk for row in rows])
    finally:
        if bar is not None:
            bar.close()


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
        Another suffix.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        df.to_csv(path, index=False)
    elif path.suffix == ".parquet":
        require("pyarrow", "parquet")
        df.to_parquet(path, index=False)
    else:
        raise _bad("path", f"argument `path`: {path} must end in .csv or .parquet")
    return path


def read_table(path: Union[str, os.PathLike]):
    """Read a table written by :func:`write_table`, with the sweep's dtypes restored."""
    pd = require("pandas", "sweep")
    path = Path(path)
    if path.suffix == ".parquet":
        require("pyarrow", "parquet")
        df = pd.read_parquet(path)
    elif path.suffix == ".csv":
        df = pd.read_csv(path)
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
        Unknown keys, not exactly one plant source, or a malformed value (naming it).
    """
    path = Path(path)
    try:
        with path.open("rb") as fh:
            cfg = _toml().load(fh)
    except (OSError, ValueError) as err:  # tomllib.TOMLDecodeError is a ValueError
        raise _config_error(path, f"{err}") from err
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
    return Study(grid, Path(output if output is not None else cfg.get("output", path.stem + ".csv")))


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

        from .experiments import load_plant

        return partial(load_plant, str((path.parent / value).resolve()))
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
    if not (isinstance(spec, list) and len(spec) == 3 and isinstance(spec[2], int) and spec[2] >= 1):
        raise _config_error(path, f"`{where}.{kind}` must be [start, stop, n] with integer n >= 1, got {spec!r}")
    try:
        values = getattr(np, kind)(float(spec[0]), float(spec[1]), spec[2])
    except (ValueError, TypeError) as err:
        raise _config_error(path, f"`{where}.{kind}`: {err}") from err
    return [float(f"{v:.12g}") for v in values]


def run_study(study: Study, *, restart: bool = False, **options):
    """Run a :class:`Study` with its checkpoint, write its table and remove the checkpoint.

    Parameters
    ----------
    study : Study
    restart : bool, default False
        Discard an existing checkpoint instead of resuming it.
    **options
        Passed to :func:`sweep` (``client``, ``workers``, ``chunk_size``, ``progress``, ...).

    Returns
    -------
    pandas.DataFrame
    """
    if restart and study.checkpoint.exists():
        study.checkpoint.unlink()
    g = study.grid
    grid = (g.factory, list(g.plants), g.eps_design, g.eps_eval)
    table = sweep(*grid, rel_tol=g.rel_tol, checkpoint=study.checkpoint, **options)
    write_table(table, study.output)
    study.checkpoint.unlink()
    return table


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
    "sweep",
    "to_frame",
    "write_table",
    "read_table",
    "Study",
    "load_study",
    "run_study",
    "require",
]
