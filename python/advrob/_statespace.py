"""python-control interop: the checks behind the ``from_statespace`` / ``to_statespace`` methods.

:meth:`advrob.Plant.from_statespace`, :meth:`advrob.GeneralizedPlant.from_statespace` and
:meth:`advrob.Controller.from_statespace` read a discrete-time ``control.StateSpace``; their
``to_statespace`` methods write one with labelled signals. python-control is optional (the
``control`` extra): it is imported here, on first use, through :func:`advrob._optional.require`.
"""

from __future__ import annotations

import math
import numbers
from types import ModuleType
from typing import Any, Dict, List, Sequence, Tuple

import numpy as np

from . import _optional
from ._arrays import _describe, _is_bool, as_matrix
from .errors import ArgumentTypeError, InvalidArgumentError

#: What a partition argument may be, for the messages.
SPEC_FORMS = "an int, a slice, a signal name, or a list of ints and names"


def require_control() -> ModuleType:
    """python-control, or a one-line ImportError naming the extra that installs it.

    Returns
    -------
    module
        ``control``.

    Raises
    ------
    ImportError
        python-control is not installed; the message ends in ``pip install 'advrob[control]'``.

    Examples
    --------
    >>> require_control().StateSpace.__name__
    'StateSpace'
    """
    return _optional.require("control", "control", "advrob's python-control interop")


def timebase(dt: Any, argument: str = "dt") -> Any:
    """``dt`` if it is a discrete timebase: ``True`` (unspecified period) or a positive finite period.

    Parameters
    ----------
    dt : True or float
        python-control's ``dt`` of a discrete-time system.
    argument : str
        The name the messages give it.

    Returns
    -------
    True or float

    Raises
    ------
    ArgumentTypeError
        ``dt`` is not ``True``, ``None`` or a real number.
    InvalidArgumentError
        ``dt`` is ``0`` or ``False`` (continuous time), ``None`` (python-control's unspecified
        timebase) or not a positive finite number.

    Examples
    --------
    >>> timebase(True), timebase(0.1)
    (True, 0.1)
    >>> timebase(0)
    Traceback (most recent call last):
    ...
    advrob.errors.InvalidArgumentError: argument `dt`: dt = 0 is continuous time; advrob's plants and controllers are discrete-time: use dt=True or the sampling period
    """
    if _is_bool(dt) and dt:  # numpy's True too
        return True
    name = "dt" if argument == "dt" else f"{argument}.dt"
    if dt is None:
        raise InvalidArgumentError(
            f"argument `{argument}` has python-control's unspecified timebase ({name} = None); advrob "
            "needs discrete time: set dt=True or the sampling period",
            {"argument": argument, "dt": None},
        )
    if not (_is_bool(dt) or isinstance(dt, numbers.Real)):
        raise ArgumentTypeError(
            f"argument `{argument}`: {name} must be True or a positive sampling period, got {_describe(dt)}",
            {"argument": argument, "type": type(dt).__name__},
        )
    if _is_bool(dt) or dt == 0:
        raise InvalidArgumentError(
            f"argument `{argument}`: {name} = {dt!r} is continuous time; advrob's plants and controllers "
            "are discrete-time: use dt=True or the sampling period",
            {"argument": argument, "dt": dt},
        )
    if not (math.isfinite(dt) and dt > 0):
        raise InvalidArgumentError(
            f"argument `{argument}`: {name} must be True or a positive finite sampling period, got {dt!r}",
            {"argument": argument, "dt": dt},
        )
    return float(dt)


def discrete_matrices(sys: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of the discrete-time ``control.StateSpace`` ``sys``.

    Raises
    ------
    ImportError
        python-control is not installed.
    ArgumentTypeError
        ``sys`` is not a ``control.StateSpace`` (a transfer function: convert it with
        ``control.ss`` first), or its matrices are not real.
    InvalidArgumentError
        ``sys`` is continuous-time or of unspecified timebase.
    """
    control = require_control()
    if not isinstance(sys, control.StateSpace):
        raise ArgumentTypeError(
            f"argument `sys` must be a control.StateSpace, got {type(sys).__name__}"
            " (convert a transfer function with control.ss(sys))",
            {"argument": "sys", "type": type(sys).__name__},
        )
    timebase(sys.dt, "sys")
    return tuple(as_matrix(f"sys.{name}", getattr(sys, name)) for name in "ABCD")  # type: ignore[return-value]


def labels(prefix: str, n: int) -> List[str]:
    """python-control's vector labels ``prefix[0]``, ..., ``prefix[n-1]``.

    Examples
    --------
    >>> labels("w", 2)
    ['w[0]', 'w[1]']
    """
    return [f"{prefix}[{i}]" for i in range(n)]


def _vector_index(label: str) -> int:
    """``i`` of a vector signal's label ``base[i]`` (the only labels a base name or slice matches)."""
    return int(label[label.rindex("[") + 1 : -1])


def _select(group: str, spec: Any, names: List[str], find: Any, side: str) -> List[int]:
    """The indices that ``spec`` (argument ``group``) selects among the ``side`` signals ``names``."""
    n = len(names)
    if isinstance(spec, slice):
        items: List[Any] = list(range(n)[spec])
    elif isinstance(spec, (str, numbers.Integral)):
        items = [spec]
    elif isinstance(spec, (list, tuple, range, np.ndarray)):
        items = list(np.asarray(spec).ravel()) if isinstance(spec, np.ndarray) else list(spec)
    else:
        raise ArgumentTypeError(
            f"argument `{group}` must be {SPEC_FORMS}, got {_describe(spec)}",
            {"argument": group, "type": type(spec).__name__},
        )
    out: List[int] = []
    for item in items:
        if isinstance(item, str):
            found = find([item])
            if found is None:
                raise InvalidArgumentError(
                    f"argument `{group}`: {item!r} is not the name of an {side} of `sys` (its {side}s: "
                    f"{', '.join(map(repr, names))})",
                    {"argument": group, "unknown": item},
                )
            # python-control lists a base name's or slice's matches in the system's order; the
            # vector w is w[0], w[1], ... whatever order the system holds them in.
            out.extend(found if item in names else sorted(found, key=lambda i: _vector_index(names[i])))
        elif isinstance(item, numbers.Integral) and not _is_bool(item):
            if not 0 <= int(item) < n:
                raise InvalidArgumentError(
                    f"argument `{group}`: index {int(item)} is out of range for the {n} {side}s of `sys`",
                    {"argument": group, "index": int(item)},
                )
            out.append(int(item))
        else:
            raise ArgumentTypeError(
                f"argument `{group}` must be {SPEC_FORMS}; it holds {_describe(item)}",
                {"argument": group, "type": type(item).__name__},
            )
    if not out:
        raise InvalidArgumentError(
            f"argument `{group}` selects no {side} of `sys`; every group needs at least one signal",
            {"argument": group},
        )
    return out


def partition(sys: Any, side: str, groups: Dict[str, Any]) -> Dict[str, List[int]]:
    """The indices of each group of ``sys``'s inputs (``side="input"``) or outputs (``"output"``).

    A group is given by :data:`SPEC_FORMS`; a name is a label of ``sys``, a vector's base name
    (``"w"`` for ``w[0]``, ``w[1]``, ...) or python-control's slice form ``"w[0:2]"``
    (``StateSpace.find_inputs``), a vector's signals in the order of their index whatever
    their order in ``sys``. Every signal must be selected exactly once.

    Parameters
    ----------
    sys : control.StateSpace
    side : {"input", "output"}
    groups : dict
        Argument name to its selection, in the order of the plant's blocks.

    Returns
    -------
    dict
        Argument name to its list of indices, in the order given.

    Raises
    ------
    ArgumentTypeError
        A selection of the wrong type, naming its argument.
    InvalidArgumentError
        An unknown name or index, an empty group, or signals selected twice or by no group
        (``details['duplicated']``, ``details['missing']``: their labels).

    Examples
    --------
    >>> import control
    >>> sys = control.ss([[0.5]], [[1.0, 1.0, 1.0]], [[1.0]], [[0.0, 0.0, 0.0]], True,
    ...                  inputs=["w", "d", "u"], outputs=["y"])
    >>> partition(sys, "input", {"w": "w", "d": 1, "u": [2]})
    {'w': [0], 'd': [1], 'u': [2]}
    """
    names = list(sys.input_labels if side == "input" else sys.output_labels)
    find = sys.find_inputs if side == "input" else sys.find_outputs
    chosen = {group: _select(group, spec, names, find, side) for group, spec in groups.items()}
    owners: List[List[str]] = [[] for _ in names]
    for group, indices in chosen.items():
        for i in indices:
            owners[i].append(group)
    duplicated = [i for i, o in enumerate(owners) if len(o) > 1]
    missing = [i for i, o in enumerate(owners) if not o]
    problems = [
        f"{names[i]!r} ({side} {i}) is selected {len(owners[i])} times, by {' and '.join(f'`{g}`' for g in owners[i])}"
        for i in duplicated
    ]
    if missing:
        problems.append(
            f"{', '.join(f'{names[i]!r} ({side} {i})' for i in missing)} "
            f"{'is' if len(missing) == 1 else 'are'} selected by none of {', '.join(f'`{g}`' for g in groups)}"
        )
    if problems:
        raise InvalidArgumentError(
            f"every {side} of `sys` must be selected exactly once: {'; '.join(problems)}",
            {
                "argument": owners[duplicated[0]][0] if duplicated else "sys",
                "duplicated": [names[i] for i in duplicated],
                "missing": [names[i] for i in missing],
            },
        )
    return chosen


def require_zero(sys: Any, D: np.ndarray, rows: Sequence[int], cols: Sequence[int], rule: str) -> None:
    """Refuse a nonzero feedthrough ``D[rows, cols]`` of ``sys``, which the plant has no matrix for.

    Parameters
    ----------
    sys : control.StateSpace
        For the signal labels.
    D : ndarray
        ``sys.D``.
    rows, cols : sequence of int
        The outputs and the inputs whose feedthrough must vanish.
    rule : str
        The plant's equation that has no such term, for the message.

    Returns
    -------
    None

    Raises
    ------
    InvalidArgumentError
        An entry is nonzero (exactly: the plant would drop it); the message and
        ``details`` name the largest one's input and output.
    """
    block = D[np.ix_(list(rows), list(cols))]
    if block.size == 0 or not np.any(block != 0):
        return
    r, c = np.unravel_index(int(np.argmax(np.where(np.isnan(block), np.inf, np.abs(block)))), block.shape)
    i, j = rows[int(r)], cols[int(c)]
    source, target = sys.input_labels[j], sys.output_labels[i]
    raise InvalidArgumentError(
        f"argument `sys` has a direct feedthrough from input {source!r} to output {target!r} "
        f"(D[{i}, {j}] = {D[i, j]:.6g}), which the plant cannot represent: {rule}",
        {"argument": "sys", "input": source, "output": target, "value": float(D[i, j])},
    )


def statespace(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, dt: Any,
               inputs: List[str], outputs: List[str], states: List[str]) -> Any:
    """A labelled ``control.StateSpace`` of discrete timebase ``dt``.

    Raises
    ------
    ImportError
        python-control is not installed.
    InvalidArgumentError
        ``dt`` is not a discrete timebase (:func:`timebase`).
    """
    control = require_control()
    dt = timebase(dt)
    return control.StateSpace(A, B, C, D, dt, inputs=inputs, outputs=outputs, states=states)
