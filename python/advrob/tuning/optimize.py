r"""BFGS with a backtracking line search that rejects steps leaving the stabilizing set.

scipy's quasi-Newton line searches assume the objective is finite everywhere; ours is defined
only on the (open, possibly disconnected) set of stabilizing, feasible parameters, and an
evaluation outside it raises a typed :class:`~advrob.errors.NoSolutionError` (not stable, no
admissible game solution, constraint violated) or
:class:`~advrob.errors.NotDifferentiableError` (the adversarial cost's minimum at the
H-infinity boundary). A trial step that raises is halved, like one failing Armijo's condition

.. math:: f(\theta + t d) \le f(\theta) + c_1 t \nabla f(\theta)^\top d,

so every accepted iterate is stabilizing. A direction longer than :math:`\max(1, \|\theta\|)` is
shortened to that length first. The inverse-Hessian estimate :math:`H` gets the BFGS
update when the curvature :math:`s^\top y > 0` and is reset to the identity when a direction
is not a descent direction.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, List, Optional, Tuple

import numpy as np

from ..errors import NoSolutionError, NotDifferentiableError

ARMIJO = 1e-4
MAX_HALVINGS = 40
#: Consecutive accepted steps with a decrease below ``ftol`` that end a run.
STALL_STEPS = 3
#: What a trial evaluation may raise where the objective does not exist.
REJECTED = (NoSolutionError, NotDifferentiableError)

#: ``theta -> (value, gradient)`` of the objective, in numpy.
ValueAndGrad = Callable[[np.ndarray], Tuple[float, np.ndarray]]


@dataclass
class Trace:
    """What one BFGS run did."""

    theta: np.ndarray
    value: float
    grad: np.ndarray
    iterations: int = 0
    rejected_steps: int = 0
    stop: str = ""
    history: List[float] = field(default_factory=list)


def _line_search(
    fg: ValueAndGrad, theta: np.ndarray, value: float, grad: np.ndarray, direction: np.ndarray, trace: Trace
) -> Optional[Tuple[np.ndarray, float, np.ndarray]]:
    """The first step ``t = 1, 1/2, ...`` that evaluates and satisfies Armijo, or ``None``."""
    slope = float(grad @ direction)
    t = 1.0
    for _ in range(MAX_HALVINGS):
        trial = theta + t * direction
        try:
            v, g = fg(trial)
        except REJECTED:
            trace.rejected_steps += 1
            t *= 0.5
            continue
        if np.isfinite(v) and v <= value + ARMIJO * t * slope:
            return trial, v, g
        t *= 0.5
    return None


def _capped(direction: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``direction`` shortened to at most ``max(1, |theta|)``.

    A steepest-descent step of a badly scaled start (the cart-pole's reduced-order observer has
    a gradient of norm 3e7 at a cost of 1.5e3) would otherwise need more than ``MAX_HALVINGS``
    halvings to get back into the stabilizing set.
    """
    length, cap = float(np.linalg.norm(direction)), max(1.0, float(np.linalg.norm(theta)))
    return direction * (cap / length) if length > cap else direction


def bfgs(fg: ValueAndGrad, theta0: np.ndarray, *, maxiter: int = 200, gtol: float = 1e-9, ftol: float = 1e-13,
         callback: Optional[Callable[[int, float, float], None]] = None) -> Trace:
    r"""Minimize ``fg``'s value from the admissible ``theta0``.

    Parameters
    ----------
    fg : callable
        ``theta -> (value, gradient)``; raises one of ``REJECTED`` outside the domain.
    theta0 : ndarray
        Where ``fg`` evaluates (the caller has checked).
    maxiter : int
    gtol : float
        Stop when :math:`\|\nabla f\|_\infty \le \mathrm{gtol} \max(1, |f|)`.
    ftol : float
        Stop when ``STALL_STEPS`` accepted steps in a row lower :math:`f` by less than
        :math:`\mathrm{ftol}\max(1,|f|)` each.
    callback : callable, optional
        ``callback(iteration, value, grad_norm)`` after each accepted step.

    Returns
    -------
    Trace
    """
    value, grad = fg(theta0)
    trace = Trace(np.array(theta0, dtype=np.float64), value, grad, history=[value])
    h, stalled = np.eye(theta0.size), 0
    while trace.iterations < maxiter:
        if np.max(np.abs(trace.grad), initial=0.0) <= gtol * max(1.0, abs(trace.value)):
            trace.stop = "gradient"
            return trace
        direction = -h @ trace.grad
        if trace.grad @ direction >= 0:
            h, direction = np.eye(theta0.size), -trace.grad
        direction = _capped(direction, trace.theta)
        step = _line_search(fg, trace.theta, trace.value, trace.grad, direction, trace)
        if step is None:
            trace.stop = "line search"
            return trace
        theta, value, grad = step
        s, y = theta - trace.theta, grad - trace.grad
        if s @ y > 1e-300:
            if trace.iterations == 0:
                h = (s @ y) / (y @ y) * np.eye(theta0.size)  # scale the identity to the curvature seen
            rho = 1.0 / (s @ y)
            v = np.eye(theta0.size) - rho * np.outer(s, y)
            h = v @ h @ v.T + rho * np.outer(s, s)
        decrease = trace.value - value
        trace.theta, trace.value, trace.grad = theta, value, grad
        trace.iterations += 1
        trace.history.append(value)
        if callback is not None:
            callback(trace.iterations, value, float(np.linalg.norm(grad)))
        # One tiny decrease is common while H is still the scaled identity; stop on a few in a row.
        stalled = stalled + 1 if decrease <= ftol * max(1.0, abs(value)) else 0
        if stalled >= STALL_STEPS:
            trace.stop = "function"
            return trace
    trace.stop = "maxiter"
    return trace
