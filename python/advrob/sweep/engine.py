r"""The sweep itself: :func:`sweep` drives a grid's design points through a backend, records
each finished point (in memory or in a :class:`~advrob.sweep.checkpoint.Checkpoint`) and
returns the tidy table."""

from __future__ import annotations

import contextlib
import os
from typing import TYPE_CHECKING, Any, Callable, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

from .. import _progress
from ..evaluation import DEFAULT_REL_TOL
from .backends import LocalRun, Results, _backend
from .checkpoint import Checkpoint, _Memory
from .grid import Factory, Row, make_grid, require
from .tables import to_frame

if TYPE_CHECKING:
    import distributed
    import pandas


def sweep(
    plant: Factory,
    params: Union[Mapping[str, Any], Sequence[Mapping[str, Any]], None] = None,
    eps_design: Iterable[float] = (0.0,),
    eps_eval: Iterable[float] = (0.1,),
    *,
    rel_tol: float = DEFAULT_REL_TOL,
    checkpoint: Union[str, os.PathLike[str], None] = None,
    client: Optional[distributed.Client] = None,
    workers: Optional[int] = None,
    chunk_size: Optional[int] = None,
    progress: bool = True,
    on_chunk: Optional[Callable[[List[Row]], None]] = None,
) -> pandas.DataFrame:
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
        A tqdm progress bar over design points, drawn only when stderr is a terminal.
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


def _drive(
    record: Union[Checkpoint, _Memory], results: Results, total: int, done: int, progress: bool,
    on_chunk: Optional[Callable[[List[Row]], None]],
) -> None:
    bar = _progress.bar(progress, "sweep", "advrob sweeps", total=total, initial=done, unit="design", desc="sweep", leave=True)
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


def _keep(record: Union[Checkpoint, _Memory], batch: List[Tuple[int, List[Row]]], bar: Any) -> None:  # bar: tqdm or None
    record.append(batch)
    if bar is not None:
        bar.update(len(batch))

