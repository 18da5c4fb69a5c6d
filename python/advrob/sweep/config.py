"""Studies: a sweep read from a TOML file (the ``advrob sweep CONFIG.toml`` command), its plant
file, and :func:`run_study`, which runs it with a checkpoint and writes its table."""

from __future__ import annotations

import importlib
import os
import sys
import zipfile
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Callable, Mapping, Union

import numpy as np

from ..errors import AdvrobError, InvalidArgumentError, NoSolutionError
from ..evaluation import DEFAULT_REL_TOL
from ..paper.experiments import load_plant
from ..plant import Plant
from .diagnosis import failure_reason
from .engine import sweep
from .grid import MAX_ROWS, Factory, Grid, _bad, make_grid, require
from .tables import _table_name, check_output, removing_new_directories, write_table

if TYPE_CHECKING:
    import pandas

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


def read_plant_file(path: Union[str, os.PathLike[str]]) -> Plant:
    """:func:`advrob.paper.experiments.load_plant`, with every mistake in the file refused by name.

    Parameters
    ----------
    path : path-like
        An ``.npz`` of the matrices (the key sets of :func:`advrob.paper.experiments.load_plant`).

    Returns
    -------
    Plant

    Raises
    ------
    InvalidArgumentError
        The file is missing or not a file, is not an ``.npz`` archive of numeric arrays
        (``numpy.savez`` writes one), its keys match no plant form, or its matrices make no
        valid plant (wrong shapes, NaN, ...).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> import advrob
    >>> from advrob.sweep.config import read_plant_file
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "plant.npz"
    ...     np.savez(path, A=[[0.9]], B0=[[1.0, 0.0]], B1=[[1.0, 0.0]], C2=[[0.5]], D20=[[0.0, 1.0]], D21=[[0.0, 1.0]])
    ...     print(read_plant_file(path).kind)
    ...     try:
    ...         read_plant_file(Path(tmp) / "missing.npz")
    ...     except advrob.InvalidArgumentError as err:
    ...         print(err.details["argument"])
    state_prediction
    plant_file
    """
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


def _toml() -> ModuleType:
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    return require("tomli", "sweep")


def load_study(path: Union[str, os.PathLike[str]], output: Union[str, os.PathLike[str], None] = None) -> Study:
    """Read a study configuration.

    The file names one plant source -- ``example = "integrator"`` (a name in
    :data:`EXAMPLES`), ``factory = "module:function"`` (imported; the config's directory is
    searched first) or ``plant_file = "plant.npz"`` (one plant, :func:`advrob.paper.experiments.load_plant`)
    -- and ``[params]`` (name = value, list, ``{linspace = [start, stop, n]}`` or
    ``{geomspace = [start, stop, n]}``; a Cartesian product), ``[budgets]`` with ``design``
    and ``eval`` (same forms), and optionally ``output`` (``.csv`` or ``.parquet``, default
    ``<config name>.csv``; relative to the current directory) and ``rel_tol``. Grid points
    from ``linspace``/``geomspace`` are rounded to 12 significant digits so that 0.03 is 0.03.

    Parameters
    ----------
    path : path-like
        The TOML file.
    output : path-like, optional
        Overrides the file's ``output`` (the CLI's ``--out``).

    Returns
    -------
    Study
        The validated grid and the output path (whose directory is checked by :func:`run_study`).

    Raises
    ------
    InvalidArgumentError
        Unknown keys, not exactly one plant source, a plant file :func:`read_plant_file`
        refuses, an output name that is no .csv or .parquet file, a grid :func:`make_grid` refuses,
        or a malformed value (naming it).

    Examples
    --------
    >>> from advrob.sweep.config import load_study
    >>> import tempfile
    >>> from pathlib import Path
    >>> tmp = tempfile.TemporaryDirectory()
    >>> config = Path(tmp.name) / "study.toml"
    >>> _ = config.write_text('''
    ... example = "integrator"
    ... [params]
    ... rho = [0.5, 1.0]
    ... [budgets]
    ... design = {linspace = [0, 0.05, 2]}
    ... eval = [0.1]
    ... ''')
    >>> study = load_study(config)
    >>> study.grid.plants, study.grid.eps_design, study.output.name
    (({'rho': 0.5}, {'rho': 1.0}), (0.0, 0.05), 'study.csv')
    >>> tmp.cleanup()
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


def _output(cfg: Mapping[str, Any], path: Path) -> Path:
    value = cfg.get("output", path.stem + ".csv")
    if not isinstance(value, str):
        raise _config_error(path, f"`output` must be a file name ending in .csv or .parquet, got {value!r}")
    try:
        return _table_name(value, "output")
    except InvalidArgumentError as err:
        raise _config_error(path, str(err)) from None


def _table(cfg: Mapping[str, Any], key: str, path: Path) -> Mapping[str, Any]:
    value = cfg.get(key, {})
    if not isinstance(value, Mapping):
        raise _config_error(path, f"`{key}` must be a table ([{key}])")
    return value


def _plant_source(cfg: Mapping[str, Any], path: Path) -> Factory:
    given = [k for k in ("example", "factory", "plant_file") if k in cfg]
    if len(given) != 1:
        raise _config_error(path, f"give exactly one of `example`, `factory`, `plant_file` (found {given or 'none'})")
    key, value = given[0], cfg[given[0]]
    if key == "example":
        example: Factory = value  # a name of EXAMPLES; make_grid refuses anything else
        return example
    if key == "plant_file":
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
        factory: Callable[..., Plant] = getattr(importlib.import_module(module), name)
        return factory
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


def run_study(study: Study, *, restart: bool = False, write_failed: bool = True, **options: Any) -> pandas.DataFrame:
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

    Examples
    --------
    >>> from advrob.sweep.config import load_study, run_study
    >>> import tempfile
    >>> from pathlib import Path
    >>> tmp = tempfile.TemporaryDirectory()
    >>> config = Path(tmp.name) / "study.toml"
    >>> _ = config.write_text('''
    ... example = "integrator"
    ... [params]
    ... rho = [0.5, 1.0]
    ... [budgets]
    ... design = {linspace = [0, 0.05, 2]}
    ... eval = [0.1]
    ... ''')
    >>> study = load_study(config, output=Path(tmp.name) / "out" / "study.csv")
    >>> table = run_study(study, progress=False)
    >>> list(table["status"]), study.output.exists(), study.checkpoint.exists()
    (['ok', 'ok', 'ok', 'ok'], True, False)
    >>> tmp.cleanup()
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

