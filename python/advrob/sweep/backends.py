r"""Where a sweep's work runs: one design point's rows, chunks of points, and the backends.

A design point is a plant and a design budget: :func:`point_rows` has the core's study engine
(:func:`advrob.study`) design :math:`K_\varepsilon` once and evaluate it at every evaluation
budget, and turns the result into rows. Points are grouped into :class:`Chunk`\ s,
the unit of work; :func:`run_local` runs them on local threads (every core call releases the
GIL) and :func:`run_dask` on a ``dask.distributed.Client``. Each backend yields finished
points in any order and cancels what is left when closed.
"""

from __future__ import annotations

import math
import numbers
import os
import queue
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Dict, Generator, Iterator, List, Optional, Sequence, Tuple, Union

from ..batch import study
from ..errors import AdvrobError
from ..plant import Plant
from .grid import _BOOLEAN, _INTEGER, RESULT_COLUMNS, Factory, Grid, Params, Point, Row, _bad, _factory, require

if TYPE_CHECKING:
    import distributed

#: Seconds a stopped local sweep (Ctrl-C, an error) waits for the points its threads are
#: computing; those finished by then are kept, the others abandoned.
STOP_GRACE = 1.0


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
    :math:`AC_{\varepsilon_{eval}}` for each evaluation budget, from one :func:`advrob.study`
    job (the design, then one closed loop for every evaluation).

    Parameters
    ----------
    plant : Plant or Exception
        The plant, or the exception its factory raised (giving ``plant_failed`` rows).
    point : Point
    eps_eval : sequence of float
    rel_tol : float

    Returns
    -------
    list of dict
        One row per evaluation budget, columns the parameters and :data:`RESULT_COLUMNS`.

    Raises
    ------
    None
        A failed plant, design or evaluation is a row's ``status`` and ``message``; only an
        error that is no :class:`~advrob.errors.AdvrobError` (a bug) propagates.

    Examples
    --------
    >>> import advrob
    >>> from advrob.sweep.backends import point_rows
    >>> from advrob.sweep.grid import make_grid
    >>> grid = make_grid("integrator", {"rho": [0.5]}, eps_design=[0.0, 0.05], eps_eval=[0.1])
    >>> point = grid.points()[1]                   # rho = 0.5, eps_design = 0.05
    >>> rows = point_rows(advrob.examples.integrator(rho=0.5), point, grid.eps_eval, grid.rel_tol)
    >>> [(r["status"], round(r["gamma"], 4), round(r["nominal_cost"], 4), round(r["adversarial_cost"], 4)) for r in rows]
    [('ok', 6.6615, 7.0834, 12.8635)]
    >>> failed = point_rows(ValueError("no such plant"), point, grid.eps_eval, grid.rel_tol)
    >>> failed[0]["status"], failed[0]["message"]
    ('plant_failed', 'ValueError: no such plant')
    """
    params = dict(point.params)
    rows = [_empty_row(params, point.eps_design, e) for e in eps_eval]
    if isinstance(plant, Exception):
        return _fail(rows, "plant_failed", plant)
    try:
        result = study(plant, point.eps_design, eps_eval, rel_tol=rel_tol)
    except AdvrobError as err:
        return _fail(rows, "design_failed", err)
    design = result.design
    for row in rows:
        row.update(
            gamma=design.gamma, design_power=design.power, design_at_boundary=bool(design.at_boundary),
            design_gamma_lo=design.gamma_lo, design_evaluations=int(design.evaluations),
        )
    if result.evaluation_error is not None:
        return _fail(rows, "evaluation_failed", result.evaluation_error)
    for row, ac in zip(rows, result.adversarial):
        row["nominal_cost"] = result.nominal_cost
        if isinstance(ac, AdvrobError):
            _fail([row], "evaluation_failed", ac)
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

    Parameters
    ----------
    chunk : Chunk

    Returns
    -------
    list of (int, list of dict)
        Each point's grid index and rows, in the chunk's order.

    Raises
    ------
    InvalidArgumentError
        The chunk names an unknown example.

    Examples
    --------
    >>> from advrob.sweep.backends import Chunk, run_chunk
    >>> from advrob.sweep.grid import make_grid
    >>> grid = make_grid("integrator", {"rho": [0.5]}, eps_design=[0.0, 0.05], eps_eval=[0.1])
    >>> chunk = Chunk(grid.factory, tuple(grid.points()), grid.eps_eval, grid.rel_tol)
    >>> [(index, [r["status"] for r in rows]) for index, rows in run_chunk(chunk)]
    [(0, ['ok']), (1, ['ok'])]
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

    Yields
    ------
    (int, list of dict)
        A point's grid index and rows (:func:`point_rows`).

    Raises
    ------
    InvalidArgumentError
        The chunk names an unknown example.

    Examples
    --------
    >>> import threading
    >>> from advrob.sweep.backends import Chunk, iter_chunk
    >>> from advrob.sweep.grid import make_grid
    >>> grid = make_grid("integrator", {"rho": [0.5]}, eps_design=[0.0, 0.05], eps_eval=[0.1])
    >>> chunk = Chunk(grid.factory, tuple(grid.points()), grid.eps_eval, grid.rel_tol)
    >>> [index for index, _rows in iter_chunk(chunk)]
    [0, 1]
    >>> halt = threading.Event()
    >>> halt.set()                                  # stopped: no point is started
    >>> list(iter_chunk(chunk, halt))
    []
    """
    factory = _factory(chunk.factory)
    plants: Dict[Tuple[Tuple[str, Any], ...], Union[Plant, Exception]] = {}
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
        self._todo: queue.SimpleQueue[Chunk] = queue.SimpleQueue()
        for chunk in chunks:
            self._todo.put(chunk)
        # Finished points, _Raised errors and _FINISHED, from the threads.
        self._results: queue.SimpleQueue[Any] = queue.SimpleQueue()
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

    def __iter__(self) -> LocalRun:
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
    starts no further point; a point already running cannot be interrupted.

    Parameters
    ----------
    chunks : sequence of Chunk
    workers : int
        Threads (at most one per chunk).

    Returns
    -------
    LocalRun

    Raises
    ------
    None
        An exception in a thread is raised when iterating, in the calling thread.

    Examples
    --------
    >>> from advrob.sweep.backends import Chunk, run_local
    >>> from advrob.sweep.grid import make_grid
    >>> grid = make_grid("integrator", {"rho": [0.5]}, eps_design=[0.0, 0.05], eps_eval=[0.1])
    >>> chunk = Chunk(grid.factory, tuple(grid.points()), grid.eps_eval, grid.rel_tol)
    >>> run = run_local([chunk], workers=1)
    >>> sorted(index for batch in run for index, _rows in batch)
    [0, 1]
    """
    return LocalRun(chunks, workers)


def run_dask(chunks: Sequence[Chunk], client: distributed.Client) -> Generator[List[Tuple[int, List[Row]]], None, None]:
    """Run chunks as tasks on a ``dask.distributed.Client``, yielding each as it finishes;
    closing the generator cancels the tasks still pending.

    Parameters
    ----------
    chunks : sequence of Chunk
    client : dask.distributed.Client

    Returns
    -------
    generator of list of (int, list of dict)
        Each finished chunk's :func:`run_chunk` result, in completion order.

    Raises
    ------
    ImportError
        dask's ``distributed`` is not installed (the ``distributed`` extra).

    Examples
    --------
    An in-process client (threads); a cluster's ``Client("tcp://...")`` is used the same way.

    >>> import distributed
    >>> from advrob.sweep.backends import Chunk, run_dask
    >>> from advrob.sweep.grid import make_grid
    >>> grid = make_grid("integrator", {"rho": [0.5]}, eps_design=[0.0, 0.05], eps_eval=[0.1])
    >>> chunk = Chunk(grid.factory, tuple(grid.points()), grid.eps_eval, grid.rel_tol)
    >>> with distributed.Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None) as client:
    ...     done = [index for result in run_dask([chunk], client) for index, _rows in result]
    >>> sorted(done)
    [0, 1]
    """
    distributed = require("distributed", "distributed")
    futures = client.map(run_chunk, list(chunks), pure=False)
    try:
        for _fut, result in distributed.as_completed(futures, with_results=True):
            yield result
    finally:
        client.cancel(futures)


#: What a backend returns: finished points as they come, closed to cancel the rest.
Results = Union[LocalRun, Generator[List[Tuple[int, List[Row]]], None, None]]


def _backend(
    client: Optional[distributed.Client], workers: Optional[int], chunk_size: Optional[int]
) -> Callable[[Grid, Sequence[Point]], Results]:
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

