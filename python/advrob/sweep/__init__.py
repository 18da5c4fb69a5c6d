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

The package's modules, in the order a sweep uses them: :mod:`~advrob.sweep.grid` (the grid
and the row schema), :mod:`~advrob.sweep.backends` (a design point's rows, chunks, local
threads and Dask), :mod:`~advrob.sweep.checkpoint` (resuming), :mod:`~advrob.sweep.engine`
(:func:`sweep`), :mod:`~advrob.sweep.tables` (files), :mod:`~advrob.sweep.config` (TOML
studies) and :mod:`~advrob.sweep.diagnosis` (why a study failed). Everything public is
re-exported here: ``import advrob.sweep as sw; sw.sweep(...)``.
"""

from __future__ import annotations

from .backends import STOP_GRACE, Chunk, LocalRun, iter_chunk, point_rows, run_chunk, run_dask, run_local
from .checkpoint import Checkpoint, CheckpointWarning
from .config import Study, StudyFailedError, load_study, read_plant_file, run_study
from .diagnosis import DIAGNOSIS_TOL, diagnose_plant, failure_reason
from .engine import sweep
from .grid import EXAMPLES, MAX_ROWS, RESULT_COLUMNS, STATUSES, Grid, Point, make_grid, plant_digest, require
from .tables import check_output, read_table, removing_new_directories, to_frame, writable_directory, write_table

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
