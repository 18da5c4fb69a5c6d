r"""A sweep's grid: (plant factory) x (parameters) x (design budgets) x (evaluation budgets).

:func:`make_grid` validates a grid before anything is computed; :func:`plant_digest` hashes
the plant data behind it, which a checkpoint is tied to. The row schema of a sweep table
(:data:`RESULT_COLUMNS`, :data:`STATUSES`) is defined here, next to the grid whose points the
rows describe.
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import json
import math
import numbers
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Sequence, Tuple, Union

import numpy as np

from .. import _optional
from ..errors import InvalidArgumentError
from ..evaluation import DEFAULT_REL_TOL
from ..paper import examples
from ..plant import Plant, plant_args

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


def _bad(argument: str, message: str) -> InvalidArgumentError:
    return InvalidArgumentError(message, {"argument": argument})


def require(module: str, extra: str) -> ModuleType:
    """Import an optional dependency of sweeps, or fail naming the extra that installs it
    (:func:`advrob._optional.require`).

    Parameters
    ----------
    module : str
        E.g. ``"pandas"``.
    extra : str
        The extra installing it, e.g. ``"sweep"``.

    Returns
    -------
    module

    Raises
    ------
    ImportError
        With the install command, e.g. ``pip install 'advrob[sweep]'``.

    Examples
    --------
    >>> from advrob.sweep.grid import require
    >>> require("math", "sweep").sqrt(9.0)
    3.0
    >>> require("not_a_module_anywhere", "sweep")
    Traceback (most recent call last):
    ...
    ImportError: advrob sweeps need not_a_module_anywhere, which is not installed: pip install 'advrob[sweep]'
    """
    return _optional.require(module, extra, "advrob sweeps")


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
        from .. import __version__

        name = self.factory if isinstance(self.factory, str) else _qualified_name(self.factory)
        spec = [_CHECKPOINT_FORMAT, __version__, name, self.plants, self.eps_design, self.eps_eval, self.rel_tol]
        return hashlib.sha256(json.dumps(spec).encode()).hexdigest()


def _qualified_name(fn: Callable[..., Any]) -> str:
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

    Parameters
    ----------
    grid : Grid

    Returns
    -------
    str
        A hexadecimal SHA-256 digest.

    Raises
    ------
    InvalidArgumentError
        The grid names an unknown example. A factory's own exception is hashed, not raised.

    Examples
    --------
    >>> from advrob.sweep.grid import make_grid, plant_digest
    >>> digest = plant_digest(make_grid("integrator", {"rho": [0.5]}))
    >>> len(digest), digest == plant_digest(make_grid("integrator", {"rho": [0.5]}))
    (64, True)
    >>> digest == plant_digest(make_grid("integrator", {"rho": [0.6]}))   # other matrices
    False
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

    Parameters
    ----------
    plant : str or callable
    params : mapping or sequence of mappings, optional
    eps_design, eps_eval : iterable of float
    rel_tol : float, default 1e-9
        As in :func:`sweep`.

    Returns
    -------
    Grid

    Raises
    ------
    InvalidArgumentError
        Naming the argument: an unknown example, a parameter the factory does not take or a
        required one missing, a parameter value that is not a string, bool or finite number, a
        parameter named like a result column, an empty or negative budget list, more than
        :data:`MAX_ROWS` rows in all (checked before the parameter sets are expanded).

    Examples
    --------
    >>> import advrob
    >>> from advrob.sweep.grid import make_grid
    >>> grid = make_grid("integrator", {"setting": ["state_feedback", "output_feedback"], "rho": [0.5, 1.0]},
    ...                  eps_design=[0.0, 0.05], eps_eval=[0.1, 0.2])
    >>> len(grid.plants), len(grid.points()), grid.parameter_names     # 4 plants x 2 designs
    (4, 8, ['setting', 'rho'])
    >>> try:
    ...     make_grid("integrator", {"sigma": [1.0]})
    ... except advrob.InvalidArgumentError as err:
    ...     print(err.details["argument"])
    params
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
            max(counts, key=lambda name: counts[name]),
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


def _parameter_sets(
    params: Union[Mapping[str, Any], Sequence[Mapping[str, Any]], None], check_size: Callable[[int], None]
) -> Iterator[Params]:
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


def _check_signature(name: Factory, factory: Callable[..., Plant], p: Params) -> None:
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

