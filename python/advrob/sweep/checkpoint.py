"""Resuming a sweep: an append-only JSON-lines record of its finished design points."""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from ..errors import InvalidArgumentError
from .grid import (
    _BOOLEAN,
    _CHECKPOINT_FORMAT,
    _FLOAT,
    _INTEGER,
    RESULT_COLUMNS,
    STATUSES,
    Grid,
    Point,
    Row,
    _bad,
    plant_digest,
)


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

    def __init__(self, path: Union[str, os.PathLike[str]], grid: Grid) -> None:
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
    checks: List[Tuple[str, Callable[[Any], bool]]] = [(c, _is_float) for c in _FLOAT] + [(c, _is_flag) for c in _BOOLEAN] + [(c, _is_count) for c in _INTEGER]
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

