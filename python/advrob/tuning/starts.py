r"""Starting points of :func:`advrob.tune`: reduced full-order designs, seeded random ones, user ones.

* Designs: Algorithm 2 (:func:`advrob.robust_controller`) and the nominal design (LQR on a
  state-feedback plant, LQG otherwise), reduced to the order by :func:`balanced_truncation`
  (static structure: the gain :math:`D` and the DC gain :math:`D + C(I - A)^{-1}B`).
* LQR/LQG projections (output feedback, :math:`n_y < n_x`): the observer-based compensator of
  order :math:`n_x - n_y` (:func:`advrob.tuning.observer.reduced_observer`, LQR gain on a
  reduced-order observer, for each weight of :data:`OBSERVER_WEIGHTS`), stabilizing whenever
  :math:`(A, B_2)` is stabilizable and :math:`(C_2, A)` detectable; padded with decoupled
  zero states up to order :math:`n_x`, balanced-truncated below :math:`n_x - n_y`.
* Random: seeded perturbations :math:`\theta(1 + \sigma\xi)` of the design starts and seeded
  draws :math:`\sigma\xi`, :math:`\xi \sim N(0, I)`, for :math:`\sigma \in \{0.1, 0.5\}`.
* User: a :class:`~advrob.Controller`, a design result with ``.controller``, or a parameter
  vector. A user start that is not stabilizing raises instead of being replaced.

A design or random start that does not stabilize is moved into the stabilizing set by
:func:`stabilized` (:mod:`advrob.tuning.stabilize`: a smooth bound on the spectral radius by
BFGS, then Nelder-Mead) before it is given up.

Only the starts that evaluate (stabilizing, feasible) are kept; the others are listed in the
failure's diagnostics, with the smallest spectral radius the search reached.
"""

from __future__ import annotations

import functools
from typing import Any, Callable, List, Optional, Tuple

import numpy as np

from ..controller import Controller
from ..errors import ArgumentTypeError, InvalidArgumentError
from ..plant import Plant
from .observer import reduced_observer
from .stabilize import Search, stabilize
from .structures import Structure

RANDOM_SCALES = (0.1, 0.5)
#: ``measurement_weight`` of the reduced-order observer starts (:func:`reduced_observer`).
OBSERVER_WEIGHTS = (1.0, 0.1)


def _split_unstable(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Block-diagonalize ``(a, b, c)`` into the modes on/outside the unit circle and the stable ones."""
    import scipy.linalg as sla  # scipy comes with the jax extra; `import advrob` must not need it

    t, z, n_unstable = sla.schur(a, output="real", sort="ouc")
    b, c = z.T @ b, c @ z
    if 0 < n_unstable < a.shape[0]:
        # T = [[T11, T12], [0, T22]]: X with T11 X - X T22 = -T12 decouples the two blocks.
        x = sla.solve_sylvester(t[:n_unstable, :n_unstable], -t[n_unstable:, n_unstable:], -t[:n_unstable, n_unstable:])
        b = np.vstack([b[:n_unstable] - x @ b[n_unstable:], b[n_unstable:]])
        c = np.hstack([c[:, :n_unstable], c[:, :n_unstable] @ x + c[:, n_unstable:]])
        t = sla.block_diag(t[:n_unstable, :n_unstable], t[n_unstable:, n_unstable:])
    return t, b, c, n_unstable


def balanced_truncation(controller: Controller, order: int) -> Controller:
    r"""Reduce ``controller`` to ``order`` states by square-root balanced truncation.

    Modes on or outside the unit circle are kept whole (they have no finite Gramians); the
    stable part :math:`(A_s, B_s, C_s)` is balanced with the Gramians
    :math:`P = A_s P A_s^\top + B_s B_s^\top`, :math:`Q = A_s^\top Q A_s + C_s^\top C_s` and
    truncated to the largest Hankel singular values.

    Parameters
    ----------
    controller : Controller
    order : int
        Target order, at least the number of unstable modes.

    Returns
    -------
    Controller

    Raises
    ------
    InvalidArgumentError
        ``order`` is below the number of unstable modes.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> balanced_truncation(advrob.lqg(plant), 1).order
    1
    """
    import scipy.linalg as sla

    if order >= controller.order:
        return controller
    a, b, c, n_u = _split_unstable(controller.A, controller.B, controller.C)
    if order < n_u:
        raise InvalidArgumentError(f"argument `order` = {order} is below the controller's {n_u} unstable modes",
                                   {"argument": "order", "unstable": n_u})
    a_s, b_s, c_s = a[n_u:, n_u:], b[n_u:], c[:, n_u:]
    lp = sla.cholesky(sla.solve_discrete_lyapunov(a_s, b_s @ b_s.T) + 1e-14 * np.eye(len(a_s)), lower=True)
    lq = sla.cholesky(sla.solve_discrete_lyapunov(a_s.T, c_s.T @ c_s) + 1e-14 * np.eye(len(a_s)), lower=True)
    u, hsv, vt = np.linalg.svd(lq.T @ lp)
    keep = order - n_u
    scale = 1.0 / np.sqrt(hsv[:keep])
    left, right = (lq @ u[:, :keep]) * scale, (lp @ vt[:keep].T) * scale  # W' and V: W'V = I
    a_r = sla.block_diag(a[:n_u, :n_u], left.T @ a_s @ right)
    b_r = np.vstack([b[:n_u], left.T @ b_s])
    c_r = np.hstack([c[:, :n_u], c_s @ right])
    return Controller(a_r, b_r, c_r, controller.D)


def _reduced(controller: Controller, order: int) -> List[Tuple[str, Controller]]:
    """``controller`` at ``order``: truncated, or padded with decoupled stable zero states."""
    import scipy.linalg as sla

    if order == 0:
        if controller.order == 0:
            return [("", controller)]
        out = [(" (D)", Controller.static(controller.D))]
        try:
            dc = controller.D + controller.C @ np.linalg.solve(np.eye(controller.order) - controller.A, controller.B)
        except np.linalg.LinAlgError:  # a mode at 1: no DC gain
            return out
        return out + [(" (DC gain)", Controller.static(dc))]
    if controller.order < order:
        pad = order - controller.order
        nu, ny = controller.D.shape
        return [(" (padded)", Controller(sla.block_diag(controller.A, np.zeros((pad, pad))),
                                          np.vstack([controller.B, np.zeros((pad, ny))]),
                                          np.hstack([controller.C, np.zeros((nu, pad))]), controller.D))]
    try:
        return [(" (balanced truncation)" if order < controller.order else "", balanced_truncation(controller, order))]
    except (InvalidArgumentError, np.linalg.LinAlgError, ValueError):
        return []


def design_starts(plant: Plant, eps: float, structure: Structure, order: Optional[int]) -> List[Tuple[str, np.ndarray]]:
    """The full-order designs and the reduced-order observers projected on ``structure``.

    Empty for PID and custom structures (``order`` is ``None``).
    """
    import advrob

    if order is None:
        return []
    nominal = ("LQR", advrob.lqr) if plant.kind == "state_feedback" else ("LQG", advrob.lqg)
    designs: List[Tuple[str, Callable[[Plant], Controller]]] = [
        ("Algorithm 2", lambda p: advrob.robust_controller(p, eps).controller), nominal]
    if plant.ny < plant.nx:
        designs += [(f"reduced-order observer (weight {w:g})", functools.partial(reduced_observer, measurement_weight=w))
                    for w in OBSERVER_WEIGHTS]
    out = []
    for label, design in designs:
        try:
            full = design(plant)
        except advrob.AdvrobError:
            continue
        for suffix, reduced in _reduced(full, order):
            out.append((label + suffix, structure.project(reduced)))
    return out


def random_starts(structure: Structure, around: List[Tuple[str, np.ndarray]], count: int, seed: int) -> List[Tuple[str, np.ndarray]]:
    """``count`` seeded draws per scale: perturbations of ``around`` and draws around zero."""
    rng = np.random.default_rng(seed)
    out = []
    for scale in RANDOM_SCALES:
        for i in range(count):
            for label, theta in around:
                out.append((f"{label} perturbed (seed {seed}, scale {scale}, draw {i})",
                            theta * (1.0 + scale * rng.standard_normal(theta.shape))))
            out.append((f"random (seed {seed}, scale {scale}, draw {i})", scale * rng.standard_normal(structure.size)))
    return out


def stabilized(plant: Plant, structure: Structure, theta: np.ndarray) -> Search:
    """The stabilization search of :mod:`advrob.tuning.stabilize` from ``theta``."""
    return stabilize(plant, structure, theta)


def user_start(structure: Structure, start: Any) -> Tuple[str, np.ndarray]:
    """``start`` as ``(label, theta)``: a Controller, a design result, or a parameter vector.

    Raises
    ------
    ArgumentTypeError
        ``start`` is none of those.
    InvalidArgumentError
        The structure cannot represent it, or a vector has the wrong length.
    """
    controller = getattr(start, "controller", start)
    if isinstance(controller, Controller):
        return f"user start ({type(start).__name__})", structure.project(controller)
    try:
        theta = np.asarray(start, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ArgumentTypeError(f"argument `start` must be a Controller, a design result or a vector, got "
                                f"{type(start).__name__}", {"argument": "start"}) from None
    if theta.size != structure.size:
        raise InvalidArgumentError(f"argument `start` has {theta.size} parameters, the {structure.name} structure "
                                   f"{structure.size}", {"argument": "start"})
    return "user start (vector)", theta
