"""Sweep tables on disk: the typed DataFrame, CSV and Parquet files, and output paths checked
before anything is computed."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Iterator, List, Optional, Sequence, Union

from .grid import _BOOLEAN, _INTEGER, _TEXT, RESULT_COLUMNS, Row, _bad, require

if TYPE_CHECKING:
    import pandas


def to_frame(rows: List[Row], parameter_names: Sequence[str], pd: Optional[ModuleType] = None) -> pandas.DataFrame:
    """Rows as a DataFrame with the sweep's column order and dtypes (nullable ``boolean`` for
    the boundary flags, ``Int64`` for the design's evaluation count).

    Parameters
    ----------
    rows : list of dict
        Sweep rows (:func:`point_rows`).
    parameter_names : sequence of str
        The parameter columns, first, in this order.
    pd : module, optional
        pandas, if already imported.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ImportError
        pandas is not installed (the ``sweep`` extra).

    Examples
    --------
    >>> import advrob
    >>> from advrob.sweep.backends import point_rows
    >>> from advrob.sweep.grid import make_grid
    >>> from advrob.sweep.tables import to_frame
    >>> grid = make_grid("integrator", {"rho": [0.5]}, eps_design=[0.05])
    >>> rows = point_rows(advrob.examples.integrator(rho=0.5), grid.points()[0], grid.eps_eval, grid.rel_tol)
    >>> df = to_frame(rows, grid.parameter_names)
    >>> list(df.columns[:4]), str(df["design_at_boundary"].dtype), str(df["design_evaluations"].dtype)
    (['rho', 'eps_design', 'eps_eval', 'gamma'], 'boolean', 'Int64')
    """
    pd = pd or require("pandas", "sweep")
    columns = list(parameter_names) + list(RESULT_COLUMNS)
    return _typed(pd.DataFrame(rows, columns=columns), pd)


def _typed(df: pandas.DataFrame, pd: ModuleType) -> pandas.DataFrame:
    for c in _BOOLEAN:
        df[c] = df[c].astype("boolean")
    for c in _INTEGER:
        df[c] = df[c].astype("Int64")
    for c in _TEXT:
        df[c] = df[c].astype(object).fillna("").astype(str)  # an all-empty CSV column reads as NaN
    return df


def write_table(df: pandas.DataFrame, path: Union[str, os.PathLike[str]]) -> Path:
    """Write a sweep table as ``.csv`` or ``.parquet`` (by the suffix; Parquet needs the
    ``parquet`` extra). Floats are written so that :func:`read_table` gives them back exactly.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep table.
    path : path-like
        ``.csv`` or ``.parquet``.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    InvalidArgumentError
        :func:`check_output` refuses ``path``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import advrob.sweep as sw
    >>> df = sw.sweep("integrator", {"rho": [0.5]}, eps_design=[0.0, 0.05], progress=False)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = sw.write_table(df, Path(tmp) / "new" / "study.csv")     # the directory is created
    ...     print(path.name, sw.read_table(path).equals(df))
    study.csv True
    """
    path = check_output(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        df.to_csv(path, index=False)
    else:
        df.to_parquet(path, index=False)
    return path


def check_output(path: Union[str, os.PathLike[str]], argument: str = "path") -> Path:
    """``path`` as a :class:`~pathlib.Path` if a table can be written there, checked before
    anything is computed.

    Parameters
    ----------
    path : path-like
        The table to write, ``.csv`` or ``.parquet``.
    argument : str, default "path"
        The argument's name in messages (``"--out"`` for the CLI).

    Returns
    -------
    Path

    Raises
    ------
    InvalidArgumentError
        Naming ``argument``: a suffix other than ``.csv`` or ``.parquet``, ``.parquet`` without
        pyarrow, an existing directory, or a directory that cannot be created or written in
        (:func:`writable_directory`).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import advrob
    >>> from advrob.sweep.tables import check_output
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     print(check_output(Path(tmp) / "not" / "yet" / "study.csv").name)   # nothing is created
    ...     try:
    ...         check_output(Path(tmp) / "study.txt", "--out")
    ...     except advrob.InvalidArgumentError as err:
    ...         print(err.details["argument"])
    study.csv
    --out
    """
    path = _table_name(path, argument)
    problem = _directory_problem(path.parent)
    if problem is not None:
        raise _bad(argument, f"{argument} {path} cannot be written: {problem}")
    return path


def _table_name(path: Union[str, os.PathLike[str]], argument: str) -> Path:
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


def writable_directory(path: Union[str, os.PathLike[str]], argument: str = "path") -> Path:
    """``path`` as a :class:`~pathlib.Path` if it is, or can be created as, a directory this
    process can write in. Nothing is created: the nearest existing ancestor is probed with a
    temporary file (permission bits do not tell, e.g. for root or on a read-only mount).

    Parameters
    ----------
    path : path-like
    argument : str, default "path"
        The argument's name in messages.

    Returns
    -------
    Path

    Raises
    ------
    InvalidArgumentError
        Naming ``argument`` and the ancestor in the way.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import advrob
    >>> from advrob.sweep.tables import writable_directory
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     target = writable_directory(Path(tmp) / "figures")
    ...     print(target.name, target.exists())                      # can be created; not created
    ...     _ = (Path(tmp) / "file").write_text("")
    ...     try:
    ...         writable_directory(Path(tmp) / "file" / "figures", "--out")
    ...     except advrob.InvalidArgumentError as err:
    ...         print(err.details["argument"])
    figures False
    --out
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
def removing_new_directories(path: Union[str, os.PathLike[str]]) -> Iterator[None]:
    """Remove the directories of ``path`` that did not exist before the block and are empty
    after it, when it raises: a failed run leaves no empty output directory behind.

    Parameters
    ----------
    path : path-like
        A directory that may not exist yet.

    Returns
    -------
    context manager

    Raises
    ------
    BaseException
        Whatever the block raises, after the empty new directories are removed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from advrob.sweep.tables import removing_new_directories
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = Path(tmp) / "a" / "b"
    ...     try:
    ...         with removing_new_directories(out):
    ...             out.mkdir(parents=True)
    ...             raise RuntimeError("the run failed")
    ...     except RuntimeError:
    ...         pass
    ...     print((Path(tmp) / "a").exists())                        # no empty directory left
    False
    """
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


def read_table(path: Union[str, os.PathLike[str]]) -> pandas.DataFrame:
    """Read a table written by :func:`write_table`, with the sweep's dtypes restored.

    In a CSV only the result columns' empty fields are missing values: string parameters
    such as ``"None"``, ``"NA"``, ``"null"`` or ``""`` come back as those strings.

    Parameters
    ----------
    path : path-like
        A ``.csv`` or ``.parquet`` file written by :func:`write_table`.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    InvalidArgumentError
        ``path`` ends in neither ``.csv`` nor ``.parquet``.
    ImportError
        pandas, or for Parquet pyarrow, is not installed (the ``sweep``, ``parquet`` extras).
    OSError
        The file cannot be read.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import advrob.sweep as sw
    >>> df = sw.sweep("integrator", {"rho": [0.5]}, eps_design=[0.0, 0.05], progress=False)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     back = sw.read_table(sw.write_table(df, Path(tmp) / "study.csv"))
    >>> back.equals(df), back["adversarial_cost"].tolist() == df["adversarial_cost"].tolist()   # bit for bit
    (True, True)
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
