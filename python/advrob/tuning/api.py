r""":func:`tune`: fixed-structure controllers tuned against the paper's adversarial cost."""

from __future__ import annotations

import contextlib
import logging
import sys
from typing import Any, Callable, Dict, Iterator, List, Optional, Tuple

import numpy as np

from .._arrays import real_scalar
from ..errors import ArgumentTypeError, InvalidArgumentError, NoSolutionError
from ..plant import Plant
from . import objectives, stabilize, starts, structures
from .optimize import REJECTED, Trace, bfgs
from .result import Run, TuneResult

#: ``report(start label, iteration, value, gradient norm)``, called after each accepted step.
Reporter = Callable[[str, int, float, float], None]
#: A start: its label and its parameter vector.
Candidate = Tuple[str, np.ndarray]


def _enable_x64() -> None:
    """advrob.jax refuses float32 (it could not carry the core's verified accuracy)."""
    try:
        import jax
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise InvalidArgumentError("advrob.tune needs JAX: pip install 'advrob[jax]'") from err
    jax.config.update("jax_enable_x64", True)


def _structure(
    plant: Plant, order: Optional[int], structure: Any, size: Optional[int]
) -> Tuple[structures.Structure, Optional[int]]:
    """The structure named by ``order``/``structure`` and the order the design starts reduce to."""
    if structure is not None:
        if order is not None:
            raise InvalidArgumentError("give `order` or `structure`, not both", {"argument": "structure"})
        if isinstance(structure, str):
            if structure != "pid":
                raise InvalidArgumentError(f"argument `structure` must be 'pid' or a callable, got {structure!r}",
                                           {"argument": "structure"})
            return structures.pid(plant.nu, plant.ny), None
        if isinstance(structure, tuple) and len(structure) == 2:  # (fn, jacobian): a Parametrization
            structure = structures.Parametrization(structure[0], structure[1], size)  # type: ignore[arg-type]
        if isinstance(structure, structures.Parametrization):
            if size is not None and size != structure.size:
                raise InvalidArgumentError(f"argument `size` = {size} disagrees with the Parametrization's size "
                                           f"{structure.size}", {"argument": "size"})
            return structures.with_jacobian(structure), None
        return structures.custom(structure, size), None
    if order is None:
        # Algorithm 2's design is static on a state-feedback plant, dynamic of order nx otherwise.
        order = 0 if plant.kind == "state_feedback" else plant.nx
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
        raise ArgumentTypeError(f"argument `order` must be an int, got {type(order).__name__}", {"argument": "order"})
    if not 0 <= order <= plant.nx:
        raise InvalidArgumentError(f"argument `order` must be in 0..{plant.nx} (the plant's order), got {order}",
                                   {"argument": "order"})
    return structures.fixed_order(int(order), plant.nu, plant.ny), int(order)


def _reporter(progress: Any) -> Optional[Reporter]:
    if progress is None or progress is False:
        return None
    if progress is True:
        return lambda start, it, value, gnorm: print(f"[tune] {start}: step {it} value {value:.10g} |grad| {gnorm:.2e}",
                                                     file=sys.stderr)
    if callable(progress):
        report: Reporter = progress
        return report
    raise ArgumentTypeError("argument `progress` must be True, a callable or None", {"argument": "progress"})


def _run(
    objective: objectives.Objective, structure: structures.Structure, label: str, theta0: np.ndarray, maxiter: int,
    gtol: float, report: Optional[Reporter],
) -> Tuple[np.ndarray, List[float], int, int, Trace]:
    """BFGS through every barrier stage from ``theta0``; the final point and its record."""
    theta, iterations, rejected = theta0, 0, 0
    history: List[float] = []
    trace: Optional[Trace] = None
    for weight in objective.weights:
        def fg(th: np.ndarray, w: float = weight) -> Tuple[float, np.ndarray]:
            return objective.smooth(th, w)

        callback = None if report is None else (lambda it, v, g, base=iterations: report(label, base + it, v, g))
        trace = bfgs(fg, theta, maxiter=maxiter, gtol=gtol, callback=callback)
        theta, iterations, rejected = trace.theta, iterations + trace.iterations, rejected + trace.rejected_steps
        history.extend(trace.history)
    assert trace is not None, "an objective has at least one barrier stage"
    return theta, history, iterations, rejected, trace


def _try_start(
    objective: objectives.Objective, structure: structures.Structure, label: str, theta: np.ndarray, user: bool
) -> Tuple[Optional[float], Optional[str]]:
    """The start's independent score, or ``None`` (or a raise, for a user start) if it does not evaluate."""
    try:
        objective.smooth(theta, objective.weights[0])
        value, feasible = objective.score(structure.controller(theta))
    except REJECTED as err:
        if user:
            raise type(err)(f"argument `start` ({label}) is not a stabilizing, feasible start of the "
                            f"{structure.name} structure: {err}", {**err.details, "argument": "start"}) from err
        return None, f"{label}: {type(err).__name__}: {err}"
    if not feasible:
        if user:
            raise objectives.Infeasible(f"argument `start` ({label}) violates the constraint of {objective.name}",
                                        {"argument": "start"})
        return None, f"{label}: violates the constraint"
    return value, None


def tune(plant: Plant, eps: float, *, order: Optional[int] = None, structure: Any = None, size: Optional[int] = None,
         objective: str = "adversarial", ac_bound: Optional[float] = None, hinf_bound: Optional[float] = None,
         start: Any = None, n_random: int = 1, seed: int = 0, maxiter: int = 300, gtol: float = 1e-10,
         max_radius: float = 0.999, progress: Any = None) -> TuneResult:
    r"""Tune a fixed-structure controller against the adversarial cost :math:`AC_\varepsilon`.

    Minimizes over the structure's parameters :math:`\theta` (controller :math:`K_\theta`,
    :math:`x^k_+ = A x^k + B y`, :math:`u = C x^k + D y`) one of

    * ``objective="adversarial"``: :math:`AC_\varepsilon(K_\theta) = \min_\gamma
      J_\gamma(K_\theta) + \gamma^2\varepsilon` (the paper's hard adversarial cost);
    * ``objective="nominal"``: :math:`NC(K_\theta)` (nominal tuning, e.g. of a PID);
    * ``objective="nominal", ac_bound=c``: :math:`NC(K_\theta)` s.t. :math:`AC_\varepsilon \le c`;
    * ``objective="nominal", hinf_bound=g``: :math:`NC(K_\theta)` s.t. :math:`\|T_{z\delta}\|_\infty < g`
      (fixed-structure mixed H2/H-infinity),

    by BFGS with the exact gradients of :mod:`advrob.jax` (:mod:`advrob.tuning.objectives` for
    the barriers, :mod:`advrob.tuning.optimize` for the line search that rejects destabilizing
    steps) from every stabilizing start, and returns the best end point as verified by the
    independent evaluation (:func:`advrob.adversarial_cost`, :func:`advrob.nominal_cost`,
    :func:`advrob.hinf_norm`). A run whose verified end is not below its start (a start that
    is already stationary, up to rounding) contributes its start instead (``Run.stop`` then
    ends in ``"start kept"``), so the result is never worse than a start that evaluates.

    ``tune`` switches on ``jax_enable_x64`` (process-wide): :mod:`advrob.jax` refuses float32.

    Parameters
    ----------
    plant : Plant
    eps : float
        Adversary budget :math:`\varepsilon > 0`.
    order : int, optional
        Controller order :math:`0 \le k \le n_x` with every matrix entry free
        (:func:`advrob.tuning.fixed_order`); ``0`` is a static gain (state feedback on a
        state-feedback plant). Default: the full structure of Algorithm 2's design (0 on
        state feedback, :math:`n_x` otherwise).
    structure : "pid", callable, Parametrization or (callable, callable), optional
        ``"pid"``: the discrete PID of :func:`advrob.tuning.pid_matrices` (SISO). A callable
        ``theta -> {"A", "B", "C", "D"}`` (or a 4-tuple) in ``jax.numpy``, with ``size``.
        A :class:`advrob.tuning.Parametrization` ``(fn, jacobian, size)``, or the pair
        ``(fn, jacobian)`` with ``size``: ``fn`` in numpy and ``jacobian(theta)`` its
        derivative :math:`\partial\,\mathrm{vec}(A, B, C, D) / \partial\theta`, shape
        ``(k^2 + k(n_u + n_y) + n_u n_y, size)``, rows in the row-major order of ``A``, ``B``,
        ``C``, ``D`` in turn (:func:`advrob.tuning.structures.vec`); the gradient is
        :math:`J^\top` times the gradient in the controller matrices. A wrong shape of the
        matrices or of the Jacobian raises InvalidArgumentError naming ``structure``.
    size : int, optional
        Length of ``theta`` for a callable ``structure`` or an ``(fn, jacobian)`` pair.
    objective : {"adversarial", "nominal"}
    ac_bound, hinf_bound : float, optional
        The constraint of ``objective="nominal"`` (at most one).
    start : Controller, design result or array, optional
        The only start (must stabilize and be feasible). Default: the reduced designs of
        :func:`advrob.tuning.design_starts` and ``n_random`` seeded random starts per scale
        (PID and custom structures: random starts only).
    n_random : int, default 1
    seed : int, default 0
    maxiter : int, default 300
        BFGS steps per barrier stage.
    gtol : float, default 1e-10
        Relative gradient tolerance (:func:`advrob.tuning.optimize.bfgs`).
    max_radius : float, default 0.999
        Closed loops with a larger spectral radius count as not stabilizing (a margin: where the
        infimum lies on the stability boundary, e.g. a PID whose integral gain tends to 0, the
        result stops at this radius instead of at a loop the core cannot evaluate accurately).
    progress : True or callable, optional
        ``True`` prints each step to stderr; a callable gets ``(start, step, value, grad_norm)``.

    Returns
    -------
    TuneResult

    Raises
    ------
    ArgumentTypeError, InvalidArgumentError
        An argument has the wrong type or value (named in the message).
    NotStableError, NoSolutionError
        The user ``start`` is not stabilizing or not feasible (the error names it); or no start
        of the structure stabilizes, or no run ended at a point the independent evaluation
        verifies (``details["tried"]`` lists every start and what happened).

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> res = advrob.tune(plant, 0.1, order=0, start=advrob.lqr(plant))
    >>> alg2 = advrob.robust_controller(plant, 0.1).controller
    >>> abs(res.adversarial_cost - advrob.adversarial_cost(plant, alg2, 0.1)) < 1e-6
    True
    """
    if not isinstance(plant, Plant):
        raise ArgumentTypeError(f"argument `plant` must be an advrob.Plant, got {type(plant).__name__}",
                                {"argument": "plant"})
    eps = real_scalar("eps", eps)
    if not (np.isfinite(eps) and eps > 0):
        raise InvalidArgumentError(f"argument `eps` must be positive and finite, got {eps}", {"argument": "eps"})
    _enable_x64()
    struct, reduce_to = _structure(plant, order, structure, size)
    max_radius = real_scalar("max_radius", max_radius)
    if not 0 < max_radius < 1:
        raise InvalidArgumentError(f"argument `max_radius` must be in (0, 1), got {max_radius}", {"argument": "max_radius"})
    obj = objectives.make(plant, eps, struct, objective, ac_bound, hinf_bound, max_radius)
    report = _reporter(progress)
    if start is not None:
        candidates = [starts.user_start(struct, start)]
    else:
        designs = starts.design_starts(plant, eps, struct, reduce_to)
        candidates = designs + starts.random_starts(struct, designs, n_random, seed)
    with _quiet_callbacks():
        return _best(plant, eps, obj, struct, candidates, start is not None, maxiter, gtol, report)


@contextlib.contextmanager
def _quiet_callbacks() -> Iterator[None]:
    """Silence JAX's traceback log of failing callbacks: here they are rejected trial steps."""
    log = logging.getLogger("jax._src.callback")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        log.setLevel(level)


def _admissible_start(
    plant: Plant, obj: objectives.Objective, struct: structures.Structure, label: str, theta0: np.ndarray, user: bool,
    tried: List[str],
) -> Optional[Tuple[str, np.ndarray, float]]:
    """``(label, theta, value)`` of a start that evaluates (other than a user's, stabilized first), or ``None``."""
    start_value, why = _try_start(obj, struct, label, theta0, user)
    if why is not None and not user:
        search = starts.stabilized(plant, struct, theta0)
        if not search.radius < 1:
            tried.append(f"{why}; stabilization search reached spectral radius {search.radius:.6g}")
            return None
        if np.array_equal(search.theta, theta0):  # stable already: infeasible, or at a boundary
            tried.append(why)
            return None
        tried.append(why)
        label, theta0 = label + " stabilized", search.theta
        start_value, why = _try_start(obj, struct, label, theta0, user)
    if why is not None:
        tried.append(why)
        return None
    assert start_value is not None, "_try_start gives a value exactly when it gives no reason"
    return label, theta0, start_value


def _verify(plant: Plant, eps: float, obj: objectives.Objective, struct: structures.Structure, theta: np.ndarray) -> Dict[str, Any]:
    """The independent evaluation of the end point: objective, feasibility, AC, NC (raises if any fails)."""
    import advrob

    k = struct.controller(theta)
    value, feasible = obj.score(k)
    return {"controller": k, "value": value, "feasible": feasible, "adversarial_cost": advrob.adversarial_cost(plant, k, eps),
            "nominal_cost": advrob.nominal_cost(plant, k),
            "hinf_norm": advrob.hinf_norm(plant, k) if obj.name.startswith("NC s.t. hinf") else None}


def _best(
    plant: Plant, eps: float, obj: objectives.Objective, struct: structures.Structure, candidates: List[Candidate],
    user: bool, maxiter: int, gtol: float, report: Optional[Reporter],
) -> TuneResult:
    """Run from every evaluating candidate; the best verified end (or kept start), or a typed failure."""
    tried: List[str] = []
    runs: List[Run] = []
    verified: List[Tuple[Run, np.ndarray, List[float], Dict[str, Any]]] = []
    for candidate in candidates:
        admissible = _admissible_start(plant, obj, struct, *candidate, user, tried)
        if admissible is None:
            continue
        label, theta0, start_value = admissible
        theta, history, iterations, rejected, trace = _run(obj, struct, label, theta0, maxiter, gtol, report)
        stop = trace.stop
        try:
            check = _verify(plant, eps, obj, struct, theta)
            if not (check["feasible"] and check["value"] <= start_value):
                # A start that is already stationary (Algorithm 2 at full order when D21 = 0) ends
                # where it began, up to rounding: the start itself is the run's verified result.
                theta, check, stop = theta0, _verify(plant, eps, obj, struct, theta0), stop + ", start kept"
        except REJECTED as err:  # the independent evaluation disagrees: the run is not reported
            tried.append(f"{label}: end point failed verification: {type(err).__name__}: {err}")
            continue
        run = Run(label, start_value, check["value"], iterations, rejected, float(np.linalg.norm(trace.grad)), stop)
        tried.append(f"{label}: {obj.name} {start_value:.10g} -> {run.value:.10g} ({stop}, {iterations} steps)")
        runs.append(run)
        if check["feasible"]:
            verified.append((run, theta, history, check))
    if not verified:
        stabilized = any(" -> " in t for t in tried)
        what = ("no run ended at a verified feasible point" if stabilized else
                f"no stabilizing {struct.name} controller found (closed-loop spectral radius <= max_radius)")
        raise NoSolutionError(f"tune ({struct.name}, {obj.name}): {what}; tried {len(tried)} starts (stabilization "
                              f"search: {stabilize.METHOD}): " + "; ".join(tried),
                              {"tried": tried, "structure": struct.name})
    run, theta, history, check = min(verified, key=lambda r: r[0].value)
    return TuneResult(
        controller=check["controller"], theta=theta, structure=struct.name, objective=obj.name, value=run.value,
        adversarial_cost=check["adversarial_cost"], nominal_cost=check["nominal_cost"], hinf_norm=check["hinf_norm"],
        history=history, iterations=run.iterations, grad_norm=run.grad_norm, start=run.start,
        start_value=run.start_value, runs=runs, rejected_starts=[t for t in tried if " -> " not in t],
    )
