r"""What :func:`advrob.tune` minimizes, with exact gradients through :mod:`advrob.jax`.

* ``"adversarial"``: :math:`AC_\varepsilon(K_\theta)` (the envelope-theorem gradient of
  :func:`advrob.jax.adversarial_cost`).
* ``"nominal"`` without a bound: :math:`NC(K_\theta)` (the nominally tuned structure).
* ``"nominal"`` with ``ac_bound = c``: :math:`\min NC` s.t. :math:`AC_\varepsilon \le c`, by the
  log barrier :math:`NC - \mu \log(c - AC_\varepsilon)` for decreasing :math:`\mu`. A barrier
  (rather than an augmented Lagrangian) keeps every accepted iterate strictly feasible, so the
  returned controller satisfies the bound as verified, not up to a multiplier's tolerance.
* ``"nominal"`` with ``hinf_bound = gamma``: the fixed-structure mixed H2/H-infinity problem
  :math:`\min NC` s.t. :math:`\|T_{z\delta}\|_\infty < \gamma`, by
  :math:`NC + \mu J_\gamma` (:func:`advrob.jax.soft_cost` at the bound). :math:`J_\gamma` is
  defined exactly when the norm is below :math:`\gamma` (bounded real lemma: the game DARE has
  an admissible stabilizing solution), is :math:`\ge NC`, and grows without bound as the norm
  approaches :math:`\gamma` when the game solution does; where it stays bounded, the line
  search's rejection of steps at which it does not exist keeps the iterates feasible. As
  :math:`\mu \to 0` the minimizers tend to the constrained minimum from inside.

Every evaluation raises (:class:`~advrob.errors.NoSolutionError`,
:class:`~advrob.errors.NotDifferentiableError`, :class:`Infeasible`) where the objective does
not exist; the optimizer treats that as a rejected step.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Dict, Optional, Tuple

import numpy as np

from .._arrays import real_scalar
from ..controller import Controller
from ..errors import InvalidArgumentError, NoSolutionError, NotDifferentiableError, NotStableError
from ..evaluation import adversarial_cost, adversarial_cost_details, closed_loop, hinf_norm, nominal_cost, soft_cost
from ..plant import Plant
from .structures import FIELDS, Array, Structure, fixed_order

if TYPE_CHECKING:
    import jax

#: ``(value, gradient)`` of a smooth piece at ``theta``, in numpy.
ValueGrad = Tuple[float, np.ndarray]
#: ``theta -> (value, gradient)`` of AC, NC and (with a level) J_gamma (see :func:`_pieces`).
Pieces = Tuple[Callable[[Array], ValueGrad], Callable[[Array], ValueGrad], Callable[[Array, float], ValueGrad]]
#: A compiled ``(value, gradient in theta)`` of one smooth piece (see :func:`_kernels`).
Kernel = Callable[..., Tuple["jax.Array", "jax.Array"]]

#: Barrier weights, largest first; each stage starts where the previous one ended.
BARRIER_WEIGHTS = (1.0, 1e-1, 1e-2, 1e-3, 1e-4)


class Infeasible(NoSolutionError):
    """A trial point violates the objective's constraint (only ever a rejected step)."""


@dataclass(frozen=True)
class Objective:
    """An objective of :func:`advrob.tune`.

    Attributes
    ----------
    name : str
    weights : tuple of float
        The barrier/penalty weights of the stages (``(0.0,)`` when unconstrained).
    smooth : callable
        ``(theta, weight) -> (value, gradient)`` of the smooth surrogate, in numpy.
    score : callable
        ``Controller -> (value, feasible)`` by the independent evaluation of :mod:`advrob`.
    """

    name: str
    weights: Tuple[float, ...]
    smooth: Callable[[np.ndarray, float], ValueGrad]
    score: Callable[[Controller], Tuple[float, bool]]


@functools.cache
def _kernels() -> Dict[str, Kernel]:
    """The compiled ``(value, gradient in theta)`` of the three smooth pieces, built once.

    Eager JAX spends about 0.5 s per evaluation dispatching the costs' few hundred operations;
    compiled, an evaluation costs the core's solves (about 20 ms on the integrator). The plant
    is a traced argument and the structure a static one (structures are cached, hence
    hashable), so a second :func:`advrob.tune` on plants of the same sizes reuses the
    compilation. Under ``jit`` a failed solve surfaces as JAX's runtime error, which
    ``reraise_typed`` turns back into the typed advrob error.
    """
    import jax

    import advrob.jax as aj

    from ..jax import _callbacks

    def soft_plus(theta: jax.Array, gamma: float, eps: float, plant: Dict[str, jax.Array], structure: Structure) -> jax.Array:
        return aj.soft_cost(plant, structure.matrices(theta), gamma)[0] + gamma**2 * eps

    def soft(theta: jax.Array, gamma: float, plant: Dict[str, jax.Array], structure: Structure) -> jax.Array:
        return aj.soft_cost(plant, structure.matrices(theta), gamma)[0]

    def nominal(theta: jax.Array, plant: Dict[str, jax.Array], structure: Structure) -> jax.Array:
        return aj.nominal_cost(plant, structure.matrices(theta))

    def compile_(fn: Callable[..., jax.Array]) -> Kernel:
        return _callbacks.reraise_typed(jax.jit(jax.value_and_grad(fn), static_argnames=("structure",)))

    return {"soft_plus": compile_(soft_plus), "soft": compile_(soft), "nominal": compile_(nominal)}


def _pieces(plant: Plant, eps: float, structure: Structure, max_radius: float) -> Pieces:
    r"""``theta -> (value, gradient)`` of :math:`AC_\varepsilon`, :math:`NC` and :math:`J_\gamma`.

    Each first runs the core's evaluation of the controller (:func:`advrob.nominal_cost`,
    :func:`advrob.adversarial_cost_details`, :func:`advrob.soft_cost`), which raises the typed
    error where the piece does not exist, so that the compiled callbacks only run where they
    succeed (JAX logs a traceback for every failing callback). A closed loop with spectral
    radius above ``max_radius`` counts as not stabilizing.

    :math:`AC_\varepsilon` is differentiated by the envelope theorem as in
    :func:`advrob.jax.adversarial_cost`: the level :math:`\gamma^\star` of
    :math:`\min_\gamma J_\gamma + \gamma^2\varepsilon` comes from the core and is held fixed,
    and the value and gradient are those of :math:`J_{\gamma^\star}(\theta) +
    \gamma^{\star 2}\varepsilon` (compiled; ``advrob.jax.adversarial_cost`` runs eagerly only).
    """
    import jax.numpy as jnp

    from ..jax._costs import AC_REL_TOL, PLANT_FIELDS

    if structure.jacobian is not None:
        return _chained(plant, eps, structure, max_radius)
    kernels = _kernels()
    fields = {f: jnp.asarray(getattr(plant, f)) for f in PLANT_FIELDS}

    def out(value_grad: Tuple[Any, Any]) -> ValueGrad:
        value, grad = value_grad
        return float(value), np.asarray(grad, dtype=np.float64)

    def guarded(theta: Array) -> Controller:
        # Loops at the stability boundary are rejected with a margin: there the core's
        # evaluations lose accuracy (a PID whose integral gain tends to 0 leaves a mode at 1).
        k = structure.controller(theta)
        radius = float(np.max(np.abs(np.linalg.eigvals(closed_loop(plant, k).A)), initial=0.0))
        if not radius <= max_radius:
            raise NotStableError(f"closed-loop spectral radius {radius:.10f} exceeds max_radius = {max_radius}",
                                 {"spectral_radius": radius, "max_radius": max_radius})
        return k

    def ac(theta: Array) -> ValueGrad:
        level = adversarial_cost_details(plant, guarded(theta), eps, rel_tol=AC_REL_TOL)
        if level.at_boundary:
            raise NotDifferentiableError(f"AC_{eps:g} is attained at the H-infinity boundary (gamma = {level.gamma:.6g})",
                                         {"gamma": level.gamma, "power": level.power})
        return out(kernels["soft_plus"](jnp.asarray(theta), level.gamma, eps, fields, structure=structure))

    def nc(theta: Array) -> ValueGrad:
        nominal_cost(plant, guarded(theta))
        return out(kernels["nominal"](jnp.asarray(theta), fields, structure=structure))

    def soft(theta: Array, gamma: float) -> ValueGrad:
        soft_cost(plant, guarded(theta), gamma)
        return out(kernels["soft"](jnp.asarray(theta), gamma, fields, structure=structure))

    return ac, nc, soft


def _checked(plant: Plant, structure: Structure, theta: np.ndarray) -> Tuple[Structure, np.ndarray, np.ndarray]:
    """The fixed-order structure of the user's matrices at ``theta``, their vec and the Jacobian.

    Raises
    ------
    InvalidArgumentError
        The matrices do not fit the plant, or the Jacobian's shape is not ``(p, size)``
        (argument ``structure``).
    NoSolutionError
        An entry of the matrices or of the Jacobian is not finite (a rejected trial point).
    """
    m = structure.build(theta)
    shapes = {f: np.shape(m[f]) if f in m else None for f in FIELDS}
    k = shapes["A"][0] if shapes["A"] and len(shapes["A"]) == 2 else -1
    want = {"A": (k, k), "B": (k, plant.ny), "C": (plant.nu, k), "D": (plant.nu, plant.ny)}
    if k < 0 or shapes != want:
        raise InvalidArgumentError(f"argument `structure`: the parametrization's matrices have shapes {shapes}, "
                                   f"the plant (nu = {plant.nu}, ny = {plant.ny}) needs {want}", {"argument": "structure"})
    inner = fixed_order(k, plant.nu, plant.ny)
    jac = np.asarray(structure.jacobian(theta) if structure.jacobian is not None else None, dtype=np.float64)
    if jac.shape != (inner.size, structure.size):
        raise InvalidArgumentError(
            f"argument `structure`: jacobian(theta) must have shape (len(vec(A, B, C, D)), size) = "
            f"{(inner.size, structure.size)}, got {jac.shape}", {"argument": "structure", "shape": jac.shape})
    entries = np.concatenate([np.asarray(m[f], dtype=np.float64).ravel() for f in FIELDS])
    if not (np.all(np.isfinite(entries)) and np.all(np.isfinite(jac))):
        # Far out (an exp() overflowing on a long trial step): a point where the objective does not exist.
        raise NoSolutionError("the parametrization's matrices or Jacobian are not finite at this theta",
                              {"argument": "structure"})
    return inner, entries, jac


def _chained(plant: Plant, eps: float, structure: Structure, max_radius: float) -> Pieces:
    r"""The pieces of a :class:`~advrob.tuning.structures.Parametrization`: chain rule
    :math:`\nabla_\theta = J^\top \nabla_{\mathrm{vec}(A,B,C,D)}`, the inner gradient that of
    :func:`advrob.tuning.fixed_order`'s pieces at :math:`\mathrm{vec}(A, B, C, D)`."""
    inner_pieces: Dict[Structure, Pieces] = {}

    def at(theta: Array) -> Tuple[Pieces, np.ndarray, np.ndarray]:
        inner, v, jac = _checked(plant, structure, np.asarray(theta, dtype=np.float64))
        if inner not in inner_pieces:
            inner_pieces[inner] = _pieces(plant, eps, inner, max_radius)
        return inner_pieces[inner], v, jac

    def piece(index: int) -> Callable[..., ValueGrad]:
        def chained(theta: Array, *args: float) -> ValueGrad:
            pieces, v, jac = at(theta)
            value, grad = pieces[index](v, *args)
            return value, jac.T @ grad
        return chained

    return piece(0), piece(1), piece(2)


def make(plant: Plant, eps: float, structure: Structure, objective: str, ac_bound: Optional[float],
         hinf_bound: Optional[float], max_radius: float = 0.999) -> Objective:
    """The :class:`Objective` named by :func:`advrob.tune`'s arguments.

    Raises
    ------
    InvalidArgumentError
        ``objective`` is unknown, or ``"nominal"`` with both bounds.
    """
    ac, nc, soft = _pieces(plant, eps, structure, max_radius)
    if objective == "adversarial":
        if ac_bound is not None or hinf_bound is not None:
            raise InvalidArgumentError("arguments `ac_bound`/`hinf_bound` go with objective='nominal'",
                                       {"argument": "objective"})
        return Objective("AC", (0.0,), lambda th, _w: ac(th), lambda k: (adversarial_cost(plant, k, eps), True))
    if objective != "nominal":
        raise InvalidArgumentError(f"argument `objective` must be 'adversarial' or 'nominal', got {objective!r}",
                                   {"argument": "objective"})
    if ac_bound is not None and hinf_bound is not None:
        raise InvalidArgumentError("objective='nominal' takes one of `ac_bound` and `hinf_bound`, not both",
                                   {"argument": "hinf_bound"})
    if ac_bound is None and hinf_bound is None:
        # The nominally tuned structure (the fixed-structure counterpart of LQR/LQG).
        return Objective("NC", (0.0,), lambda th, _w: nc(th), lambda k: (nominal_cost(plant, k), True))
    if ac_bound is not None:
        return _ac_constrained(plant, eps, ac, nc, real_scalar("ac_bound", ac_bound))
    return _hinf_constrained(plant, soft, nc, real_scalar("hinf_bound", hinf_bound))


def _ac_constrained(
    plant: Plant, eps: float, ac: Callable[[Array], ValueGrad], nc: Callable[[Array], ValueGrad], bound: float
) -> Objective:
    def smooth(theta: np.ndarray, weight: float) -> ValueGrad:
        a_val, a_grad = ac(theta)
        if not a_val < bound:
            raise Infeasible(f"AC = {a_val:.6g} >= ac_bound = {bound:.6g}", {"ac": a_val})
        n_val, n_grad = nc(theta)
        slack = bound - a_val
        return n_val - weight * np.log(slack), n_grad + (weight / slack) * a_grad

    def score(k: Controller) -> Tuple[float, bool]:
        return nominal_cost(plant, k), adversarial_cost(plant, k, eps) <= bound

    return Objective(f"NC s.t. AC <= {bound:g}", BARRIER_WEIGHTS, smooth, score)


def _hinf_constrained(
    plant: Plant, soft: Callable[[Array, float], ValueGrad], nc: Callable[[Array], ValueGrad], bound: float
) -> Objective:
    def smooth(theta: np.ndarray, weight: float) -> ValueGrad:
        s_val, s_grad = soft(theta, bound)
        n_val, n_grad = nc(theta)
        return n_val + weight * s_val, n_grad + weight * s_grad

    def score(k: Controller) -> Tuple[float, bool]:
        return nominal_cost(plant, k), hinf_norm(plant, k) < bound

    return Objective(f"NC s.t. hinf < {bound:g}", BARRIER_WEIGHTS, smooth, score)
