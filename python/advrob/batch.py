r"""Many independent problems in one call, in parallel on every core.

Tradeoff studies solve thousands of unrelated problems. The functions here hand a whole list to
the Rust core, which solves the problems on a rayon pool with the GIL released, and return the
results in input order. Each problem is solved sequentially and independently, so every result
is bit-for-bit the one the one-at-a-time function (:func:`advrob.dare`,
:func:`advrob.robust_controller`) gives, whatever the thread count. A long batch can be
interrupted with Ctrl-C: the calling thread watches for signals while the workers run and stops
every problem in flight at its next iteration (about 50 ms), then raises ``KeyboardInterrupt``.

Failures do not abort a batch. With ``errors="raise"`` (the default) the first failed problem's
typed exception is raised after the batch ran, with ``details["batch_index"]`` naming the problem;
with ``errors="return"`` the results carry the exceptions (:class:`DareBatch.errors`, or the
exception object in place of a :class:`DesignPoint`), and nothing that failed is returned as a
number: the failed entries of a :class:`DareBatch` are NaN and flagged ``ok = False``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._arrays import budget, choice, integer, real_scalar
from ._batching import _broadcast, _entries, _jobs, _raise_first, _stack, _tag
from ._boundary import from_core
from .errors import AdvrobError, InvalidArgumentError
from .evaluation import AdversarialCost
from .plant import Plant, core_plant
from .riccati import _METHODS, _maximizer_count
from .synthesis import DEFAULT_REL_TOL, RobustDesign, _robust_design

_ERRORS = ("raise", "return")
#: The most workers a pool may have: rayon (rayon-core 1.13, sleep/counters.rs THREADS_MAX)
#: silently caps larger counts at this, and the binding's usize cannot hold more than 2**64 - 1.
MAX_THREADS = 0xFFFF if sys.maxsize > 2**32 else 0xFF


@dataclass(frozen=True)
class DareBatch:
    r"""Verified stabilizing solutions of ``k`` DAREs.

    Attributes
    ----------
    x : ndarray, shape (k, n, n)
        ``x[i]`` solves problem ``i`` (NaN where ``ok[i]`` is False).
    gain : ndarray, shape (k, m, n)
        :math:`K_i = (B_i^\top X_i B_i + R_i)^{-1}(B_i^\top X_i A_i + S_i^\top)`.
    residual : ndarray, shape (k,)
        Relative residuals, as :attr:`advrob.DareSolution.residual`.
    spectral_radius : ndarray, shape (k,)
        :math:`\rho(A_i - B_i K_i) < 1`.
    ok : ndarray of bool, shape (k,)
        Problem ``i`` has a verified solution.
    errors : list of (AdvrobError or None)
        The typed exception of each failed problem, ``None`` where ``ok``.
    """

    x: np.ndarray
    gain: np.ndarray
    residual: np.ndarray
    spectral_radius: np.ndarray
    ok: np.ndarray
    errors: List[Optional[AdvrobError]]


@dataclass(frozen=True)
class DesignPoint:
    r"""Algorithm 2's design for one ``(plant, eps)`` with its evaluation.

    Attributes
    ----------
    design : RobustDesign
        The design :math:`K_\varepsilon`, its level and search history.
    kind : str
        The plant's kind.
    nominal_cost : float
        :math:`NC(K_\varepsilon)`.
    adversarial_cost : float or None
        :math:`AC_{\varepsilon_{eval}}(K_\varepsilon)` when an evaluation budget was given.
    """

    design: RobustDesign
    kind: str
    nominal_cost: float
    adversarial_cost: Optional[float]


def _threads(threads: Optional[int]) -> Optional[int]:
    return None if threads is None else integer("threads", threads, 1, MAX_THREADS)


def dare_batch(
    A: Any,
    B: Any,
    Q: Any,
    R: Any,
    S: Optional[Any] = None,
    *,
    residual_tol: float = 1e-8,
    method: str = "auto",
    maximizer_inputs: Optional[int] = None,
    errors: str = "raise",
    threads: Optional[int] = None,
) -> DareBatch:
    r"""Solve ``k`` generalized DAREs in parallel, each verified as :func:`advrob.dare` does.

    .. math::

        X_i = Q_i + A_i^\top X_i A_i - (A_i^\top X_i B_i + S_i)(B_i^\top X_i B_i + R_i)^{-1}
        (B_i^\top X_i A_i + S_i^\top), \qquad \rho(A_i - B_i K_i) < 1.

    Parameters
    ----------
    A : array_like, shape (k, n, n)
    B : array_like, shape (k, n, m)
    Q : array_like, shape (k, n, n)
    R : array_like, shape (k, m, m)
    S : array_like, shape (k, n, m), optional
        Sequences of matrices are stacked; all problems share ``n`` and ``m``.
    residual_tol, method, maximizer_inputs
        As in :func:`advrob.dare`, for every problem.
    errors : {"raise", "return"}, default "raise"
        ``"raise"``: raise the first failure (``details["batch_index"]`` names the problem) after
        the batch ran. ``"return"``: return the failures in :attr:`DareBatch.errors`.
    threads : int, optional
        Worker threads, ``1 <= threads <=`` :data:`MAX_THREADS`; default one per core.

    Returns
    -------
    DareBatch

    Raises
    ------
    ArgumentTypeError
        ``residual_tol`` is not a real number, ``maximizer_inputs`` or ``threads`` not an int
        (bools and floats are refused, not truncated), ``method`` or ``errors`` not a string, or
        a stack is masked or not real numeric.
    InvalidArgumentError
        ``maximizer_inputs`` is outside ``[0, m]``, ``threads`` outside
        ``[1, MAX_THREADS]``, or ``method`` or ``errors`` is not one of its options.
    ShapeError
        A stack is not 3-D or the stacks do not fit together.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> A = np.stack([np.array([[a]]) for a in (0.5, 1.0, 2.0)])
    >>> one = np.ones((3, 1, 1))
    >>> out = advrob.dare_batch(A, one, one, one)
    >>> bool(out.ok.all()), round(float(out.x[1, 0, 0]), 12)
    (True, 1.61803398875)
    """
    mode = choice("errors", errors, _ERRORS)
    b = _stack("B", B)
    a = _stack("A", A)
    out = _core.dare_batch(
        a,
        b,
        _stack("Q", Q),
        _stack("R", R),
        None if S is None else _stack("S", S),
        real_scalar("residual_tol", residual_tol),
        choice("method", method, _METHODS),
        _maximizer_count(maximizer_inputs, b.shape[2]),
        _threads(threads),
    )
    k, n, m = a.shape[0], a.shape[1], b.shape[2]
    # The core's arrays of an empty batch are (0, 0, 0); the shapes of a non-empty one keep n
    # and m (the core's n is A's rows, m B's columns). Stacks that do not fit are failures of
    # their problems, of which an empty batch has none.
    empty = {"x": np.zeros((0, n, n)), "gain": np.zeros((0, m, n))} if k == 0 else {}
    result = from_core(DareBatch, out, **empty)
    # The core sets `errors[i]` exactly where `ok[i]` is False: only those are visited (a loop
    # over every entry cost a 200,000-problem batch a sixth of its time).
    failed = np.flatnonzero(~result.ok)
    for i in failed:
        _tag([result.errors[i]], int(i))
    if mode == "raise" and failed.size:
        raise result.errors[failed[0]]
    return result


def _eval_budget(value: Any) -> Tuple[float, Optional[InvalidArgumentError]]:
    """An evaluation budget of one job and the error naming it when its value is invalid.

    The core checks an evaluation budget only after the design, and reports it as ``eps`` (it
    calls the same adversarial-cost routine as :func:`advrob.adversarial_cost`). An invalid
    value is therefore kept from the core and its error, naming ``eps_eval``, takes the place
    of that budget's evaluation (:func:`_study_jobs`): the outcome the core would give, named
    correctly, and per job as ``errors="return"`` promises. A value of the wrong type is
    refused at once, as for ``eps``.
    """
    x = real_scalar("eps_eval", value)
    try:
        return budget("eps_eval", x), None
    except InvalidArgumentError as err:
        return x, err


def robust_design_batch(
    plants: Union[Plant, Sequence[Plant]],
    eps: Union[float, Sequence[float]],
    eps_eval: Union[None, float, Sequence[Optional[float]]] = None,
    *,
    rel_tol: float = DEFAULT_REL_TOL,
    errors: str = "raise",
    threads: Optional[int] = None,
) -> List[Union[DesignPoint, AdvrobError]]:
    r"""Algorithm 2 for many ``(plant, eps)`` pairs in parallel, each design evaluated.

    Job ``i`` designs :math:`K_{\varepsilon_i}` = ``robust_controller(plants[i], eps[i])`` and
    evaluates :math:`NC(K_{\varepsilon_i})` and, when ``eps_eval[i]`` is given,
    :math:`AC_{\varepsilon_{eval,i}}(K_{\varepsilon_i})`, with the numbers the one-at-a-time
    functions give (same tolerances, same bits). A single plant or budget is broadcast against
    the others' length.

    Parameters
    ----------
    plants : Plant or sequence of Plant
    eps : float or sequence of float
        Design budgets :math:`\varepsilon \ge 0`.
    eps_eval : float or sequence of (float or None), optional
        Evaluation budgets of the adversarial cost; ``None`` skips it.
    rel_tol : float, default 1e-9
        Relative tolerance of the gamma searches (design and evaluation).
    errors : {"raise", "return"}, default "raise"
        ``"return"`` puts each failed job's typed exception in its place in the list.
    threads : int, optional
        Worker threads, ``1 <= threads <=`` :data:`MAX_THREADS`; default one per core.

    Returns
    -------
    list of DesignPoint (or AdvrobError with ``errors="return"``)

    Raises
    ------
    ArgumentTypeError
        Raised before any job runs: an entry of ``plants`` is not a :class:`~advrob.Plant`,
        an entry of ``eps``, ``eps_eval`` or ``rel_tol`` is not a real number (bools,
        strings, arrays), ``threads`` is not an int, ``errors`` not a string, or an argument
        is a masked array.
    InvalidArgumentError
        ``threads`` outside ``[1, MAX_THREADS]`` or ``errors`` not one of the two (at once);
        a job's ``eps`` or ``eps_eval`` that is negative or not finite, or an invalid
        ``rel_tol`` (as that job's failure: raised after the batch with
        ``errors="raise"``, ``details["batch_index"]`` naming the job).
    ShapeError
        The per-job arguments have different lengths.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> pts = advrob.robust_design_batch(plant, [0.0, 0.05], eps_eval=0.1)
    >>> [round(p.nominal_cost, 6) for p in pts]
    [7.0, 7.08338]
    """
    mode = choice("errors", errors, _ERRORS)
    plant_list, budgets = _jobs(plants, eps)
    # Types checked before the broadcast, as in _jobs; the values per job (_eval_budget's errors are per job).
    given = [None if e is None else real_scalar("eps_eval", e) for e in _entries("eps_eval", eps_eval)]
    evals = [() if e is None else (e,) for e in _broadcast("eps_eval", given, len(plant_list))]
    points = _run_jobs(plant_list, budgets, [[_eval_budget(e) for e in job] for job in evals], rel_tol, threads)
    results = [_design_point(point, p.kind, 0 if job else None) for point, p, job in zip(points, plant_list, evals)]
    if mode == "raise":
        _raise_first([r if isinstance(r, BaseException) else None for r in results])
    return results


def _failure(o: Any) -> Optional[AdvrobError]:
    """``o`` when it is a job's typed failure, ``None`` when it is a result; any other exception
    object (the binding could not even build the typed one) is raised, not returned."""
    if isinstance(o, AdvrobError):
        return o
    if isinstance(o, BaseException):
        raise o
    return None


@dataclass(frozen=True)
class StudyPoint:
    r"""One job of a tradeoff study: the design for :math:`\varepsilon` and its evaluation.

    Attributes
    ----------
    design : RobustDesign
        Algorithm 2's design :math:`K_\varepsilon`.
    eps_eval : tuple of float
        The evaluation budgets, in the order of ``adversarial``.
    nominal_cost : float or None
        :math:`NC(K_\varepsilon) = \mathrm{tr}(C_{cl} \Sigma C_{cl}^\top + D_{0,cl} D_{0,cl}^\top)`;
        ``None`` when the evaluation failed (``evaluation_error``).
    adversarial : list of (AdversarialCost or AdvrobError)
        :math:`AC_{e}(K_\varepsilon) = \min_\gamma J_\gamma(K_\varepsilon) + \gamma^2 e` for each
        :math:`e` in ``eps_eval``, or the typed exception of that evaluation alone (empty when
        the evaluation failed as a whole).
    evaluation_error : AdvrobError or None
        Why the closed loop or its nominal cost could not be evaluated.
    """

    design: RobustDesign
    eps_eval: Tuple[float, ...]
    nominal_cost: Optional[float]
    adversarial: List[Union[AdversarialCost, AdvrobError]]
    evaluation_error: Optional[AdvrobError]


def _study_point(o: Any, job: Sequence[Tuple[float, Optional[InvalidArgumentError]]]) -> Union[StudyPoint, AdvrobError]:
    """The public result of one core job; the budgets kept from the core (:func:`_eval_budget`)
    get their error in their place among the evaluations."""
    failed = _failure(o)
    if failed is not None:
        return failed
    evaluations = iter(o.adversarial)
    adversarial: List[Union[AdversarialCost, AdvrobError]] = []
    if o.evaluation_error is None:
        adversarial = [err or _cost(next(evaluations)) for _, err in job]
    eps_eval = tuple(e for e, _ in job)
    return StudyPoint(_robust_design(o.design), eps_eval, o.nominal_cost, adversarial, _failure(o.evaluation_error))


def _cost(o: Any) -> Union[AdversarialCost, AdvrobError]:
    return _failure(o) or from_core(AdversarialCost, o)


def _run_jobs(
    plant_list: Sequence[Plant],
    budgets: Sequence[float],
    evals: Sequence[Sequence[Tuple[float, Optional[InvalidArgumentError]]]],
    rel_tol: float,
    threads: Optional[int],
) -> List[Union[StudyPoint, AdvrobError]]:
    """Checked jobs on the core's study engine, each with its own evaluation budgets (as
    :func:`_eval_budget` gives them: the invalid ones are not handed to the core)."""
    out = _core.study_batch(
        [p._core for p in plant_list], list(budgets), [[e for e, err in job if err is None] for job in evals],
        real_scalar("rel_tol", rel_tol), _threads(threads),
    )
    points = [_study_point(o, job) for o, job in zip(out, evals)]
    for i, point in enumerate(points):
        _tag([point] if isinstance(point, AdvrobError) else [point.evaluation_error, *point.adversarial], i)
    return points


def _study_jobs(
    plants: Union[Plant, Sequence[Plant]],
    eps: Union[float, Sequence[float]],
    eps_eval: Sequence[Sequence[float]],
    *,
    rel_tol: float = DEFAULT_REL_TOL,
    threads: Optional[int] = None,
) -> List[Union[StudyPoint, AdvrobError]]:
    r""":func:`study_batch` with evaluation budgets of each job's own, failures returned.

    The core's study engine takes a list of evaluation budgets per job; :func:`study_batch`
    gives every job the same one. Tradeoff curves for several evaluation budgets share their
    designs (:class:`advrob.paper.experiments.DesignCache`) but evaluate each only at the
    budgets of the curves it lies on.

    Parameters
    ----------
    plants : Plant or sequence of Plant
    eps : float or sequence of float
        Design budgets; a single plant or budget is broadcast against the other's length.
    eps_eval : sequence of (sequence of float)
        ``eps_eval[i]``: the evaluation budgets of job ``i``, in the order wanted (a single
        entry is every job's).
    rel_tol : float, default 1e-9
    threads : int, optional
        Worker threads, ``1 <= threads <=`` :data:`MAX_THREADS`; default one per core.

    Returns
    -------
    list of (StudyPoint or AdvrobError)
        A failed design's exception in its place. An evaluation budget that is negative or not
        finite fails only its own entry of :attr:`StudyPoint.adversarial`, with an
        :class:`~advrob.errors.InvalidArgumentError` naming ``eps_eval``.

    Raises
    ------
    ArgumentTypeError, InvalidArgumentError, ShapeError
        As :func:`study_batch` for the arguments' types, ``rel_tol``, ``threads`` and lengths
        (``eps_eval`` has one entry per job, or one for all).

    Examples
    --------
    >>> import advrob
    >>> from advrob.batch import _study_jobs
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> a, b = _study_jobs(plant, [0.0, 0.05], [[0.1], [0.0, 0.1]])
    >>> [round(x.cost, 6) for x in a.adversarial], [round(x.cost, 6) for x in b.adversarial]
    ([13.194689], [7.08338, 12.863535])
    """
    plant_list, budgets = _jobs(plants, eps)
    jobs = _broadcast("eps_eval", list(eps_eval), len(plant_list))
    evals = [[_eval_budget(e) for e in _entries("eps_eval", job)] for job in jobs]
    return _run_jobs(plant_list, budgets, evals, rel_tol, threads)


def _design_point(point: Union[StudyPoint, AdvrobError], kind: str, index: Optional[int]) -> Union[DesignPoint, AdvrobError]:
    r"""A study point as the :class:`DesignPoint` of one evaluation budget, or its first failure
    (the design, then the closed loop's evaluation, then that budget's adversarial cost).

    Parameters
    ----------
    point : StudyPoint or AdvrobError
        As :func:`study_batch` returns it with ``errors="return"``.
    kind : str
        The plant's kind.
    index : int or None
        The evaluation budget's position in ``point.eps_eval``; ``None`` for no adversarial
        cost (:attr:`DesignPoint.adversarial_cost` is then ``None``).

    Returns
    -------
    DesignPoint or AdvrobError

    Raises
    ------
    IndexError
        ``index`` is beyond the point's evaluation budgets.

    Examples
    --------
    >>> import advrob
    >>> from advrob.batch import _design_point
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> pt = advrob.study(plant, 0.05, [0.0, 0.1])
    >>> round(_design_point(pt, plant.kind, 1).adversarial_cost, 6)
    12.863535
    """
    if isinstance(point, AdvrobError):
        return point
    if point.evaluation_error is not None:
        return point.evaluation_error
    assert point.nominal_cost is not None, "a study point has its nominal cost unless its evaluation failed"
    ac = None if index is None else point.adversarial[index]
    if isinstance(ac, AdvrobError):
        return ac
    return DesignPoint(point.design, kind, point.nominal_cost, None if ac is None else ac.cost)


def _budgets(value: Any) -> Tuple[float, ...]:
    """The evaluation budgets of a study: real, finite and nonnegative, named ``eps_eval``."""
    return tuple(budget("eps_eval", real_scalar("eps_eval", e)) for e in _entries("eps_eval", value))


def study(plant: Plant, eps: float, eps_eval: Union[float, Sequence[float]] = (), *, rel_tol: float = DEFAULT_REL_TOL) -> StudyPoint:
    r"""The study engine's unit of work: Algorithm 2's design for the budget :math:`\varepsilon`,
    evaluated by :math:`NC` and by :math:`AC_e` at each evaluation budget :math:`e`.

    .. math::

        K_\varepsilon = \mathrm{robust\_controller}(G, \varepsilon), \qquad
        NC(K_\varepsilon), \qquad AC_e(K_\varepsilon) = \min_\gamma J_\gamma(K_\varepsilon) + \gamma^2 e

    on one closed loop, with the numbers (same bits) of :func:`advrob.robust_controller`,
    :func:`advrob.nominal_cost` and :func:`advrob.adversarial_cost_details`
    (``riccati::study_point``). A failed evaluation is kept in the result, not raised.

    Parameters
    ----------
    plant : Plant
    eps : float
        Design budget, :math:`\ge 0`.
    eps_eval : float or sequence of float, default ()
        Evaluation budgets, each :math:`\ge 0`.
    rel_tol : float, default 1e-9
        Relative tolerance of every gamma search.

    Returns
    -------
    StudyPoint

    Raises
    ------
    ArgumentTypeError
        ``eps``, an evaluation budget or ``rel_tol`` is not a real number.
    InvalidArgumentError
        ``plant`` is not a :class:`~advrob.Plant`, ``eps`` or an evaluation budget is negative
        or not finite, or ``rel_tol`` is not positive and finite.
    NoSolutionError, NotConvergedError
        The design failed (as :func:`advrob.robust_controller`).

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> pt = advrob.study(plant, 0.05, [0.0, 0.1])
    >>> round(pt.nominal_cost, 6), [round(a.cost, 6) for a in pt.adversarial]
    (7.08338, [7.08338, 12.863535])
    """
    p, e, evals = core_plant(plant), real_scalar("eps", eps), _budgets(eps_eval)
    out = _core.study(p, e, list(evals), real_scalar("rel_tol", rel_tol))
    point = _study_point(out, [(v, None) for v in evals])
    assert isinstance(point, StudyPoint)  # the core raised if the design failed
    return point


def study_batch(
    plants: Union[Plant, Sequence[Plant]],
    eps: Union[float, Sequence[float]],
    eps_eval: Union[float, Sequence[float]] = (),
    *,
    rel_tol: float = DEFAULT_REL_TOL,
    errors: str = "raise",
    threads: Optional[int] = None,
) -> List[Union[StudyPoint, AdvrobError]]:
    r""":func:`study` for many ``(plant, eps)`` jobs in parallel, every job evaluated at the same
    budgets ``eps_eval`` (``riccati::study::study_batch``, GIL released, Ctrl-C stops the jobs in flight).

    Parameters
    ----------
    plants : Plant or sequence of Plant
    eps : float or sequence of float
        Design budgets; a single plant or budget is broadcast against the other's length.
    eps_eval : float or sequence of float, default ()
        Evaluation budgets shared by every job.
    rel_tol : float, default 1e-9
    errors : {"raise", "return"}, default "raise"
        ``"raise"``: raise the first failed design after the batch ran (``details["batch_index"]``
        names the job). ``"return"``: the failed job's exception takes its place. Evaluation
        failures stay inside each :class:`StudyPoint` either way.
    threads : int, optional
        Worker threads, ``1 <= threads <=`` :data:`MAX_THREADS`; default one per core.

    Returns
    -------
    list of StudyPoint (or AdvrobError with ``errors="return"``)

    Raises
    ------
    ArgumentTypeError, InvalidArgumentError, ShapeError
        As :func:`robust_design_batch`; an invalid evaluation budget is refused at once.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
    >>> pts = advrob.study_batch(plant, [0.0, 0.05], eps_eval=[0.1])
    >>> [round(p.adversarial[0].cost, 6) for p in pts]
    [13.194689, 12.863535]
    """
    mode = choice("errors", errors, _ERRORS)
    plant_list, budgets = _jobs(plants, eps)
    evals = [(v, None) for v in _budgets(eps_eval)]
    results = _run_jobs(plant_list, budgets, [evals] * len(plant_list), rel_tol, threads)
    if mode == "raise":
        _raise_first([r if isinstance(r, BaseException) else None for r in results])
    return results
