r"""Controller structures: maps from a parameter vector :math:`\theta` to controller matrices.

A structure is differentiable in JAX: :meth:`Structure.matrices` builds the dict ``A, B, C, D``
(the :class:`~advrob.Controller` convention :math:`x^k_+ = A x^k + B y`, :math:`u = C x^k + D y`)
from ``theta`` with ``jax.numpy``, so the gradient of a cost through :mod:`advrob.jax` reaches
``theta``. :meth:`Structure.project` goes the other way, for starts (the least-squares fit of a
given controller of the same order, or :class:`~advrob.errors.InvalidArgumentError` when the
structure cannot represent it).

* :func:`fixed_order`: every entry of ``A, B, C, D`` free, order ``k`` (``k = 0``: static gain).
  The map is redundant: :math:`(TAT^{-1}, TB, CT^{-1}, D)` has the same cost for every
  invertible :math:`T`, so the minimizers form :math:`k^2`-dimensional manifolds. That is kept
  on purpose: canonical forms (observable or controllable companion forms) exist only for
  observable/controllable controllers and are notoriously ill-conditioned in their
  coefficients, whereas the redundant map is polynomial, well conditioned, and contains every
  order-``k`` controller. Quasi-Newton steps are unaffected by flat directions (the gradient
  has no component along them).
* :func:`pid`: the discrete PID of a SISO loop (backward-Euler integral, backward difference).
* :func:`custom`: a user function ``theta -> dict`` or ``theta -> (A, B, C, D)`` in JAX.
* :class:`Parametrization`: a user function in numpy with its own Jacobian (no JAX tracing of
  the user's code), :func:`with_jacobian`.

The layout :math:`\mathrm{vec}(A, B, C, D)` is the concatenation of ``A.ravel()``,
``B.ravel()``, ``C.ravel()`` and ``D.ravel()`` (row-major), the parameter vector of
:func:`fixed_order`; :func:`vec` forms it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional

import numpy as np

from ..controller import Controller
from ..errors import ArgumentTypeError, InvalidArgumentError

FIELDS = ("A", "B", "C", "D")

#: A parameter vector or controller matrix: a numpy array where the controller is evaluated by
#: the core, a JAX array (possibly a tracer) where it is differentiated; one code path serves both.
Array = Any
Matrices = Dict[str, Array]


@dataclass(frozen=True)
class Structure:
    """A parametrized controller family.

    Attributes
    ----------
    name : str
        What the report prints (``"order 1"``, ``"pid"``, ...).
    size : int
        Number of parameters.
    build : callable
        ``theta -> dict`` of ``A, B, C, D`` as JAX arrays.
    fit : callable or None
        ``Controller -> theta`` (least squares in the structure), ``None`` if not available.
    jacobian : callable or None
        For a user parametrization with its own Jacobian (:class:`Parametrization`):
        ``theta -> d vec(A, B, C, D) / d theta`` in numpy, and ``build`` is numpy too (the
        objective then differentiates in the controller matrices and applies the chain rule);
        ``None`` when ``build`` is differentiable in JAX.
    """

    name: str
    size: int
    build: Callable[[Array], Matrices]
    fit: Optional[Callable[[Controller], np.ndarray]] = None
    jacobian: Optional[Callable[[np.ndarray], np.ndarray]] = None

    def matrices(self, theta: Array) -> Matrices:
        """The controller matrices at ``theta`` (JAX arrays, differentiable)."""
        return self.build(theta)

    def controller(self, theta: Array) -> Controller:
        """The :class:`~advrob.Controller` at ``theta`` (numpy, for the independent evaluation)."""
        m = self.build(np.asarray(theta, dtype=np.float64))
        return Controller(*(np.asarray(m[f], dtype=np.float64) for f in FIELDS))

    def project(self, controller: Controller) -> np.ndarray:
        """The parameters of ``controller`` in this structure.

        Raises
        ------
        InvalidArgumentError
            The structure cannot represent ``controller`` (order or shape differs, or no fit).
        """
        if self.fit is None:
            raise InvalidArgumentError(
                f"argument `start`: the {self.name} structure has no map from a Controller; pass a parameter vector",
                {"argument": "start", "structure": self.name},
            )
        return np.asarray(self.fit(controller), dtype=np.float64)


@functools.lru_cache(maxsize=64)  # one object per shape: a static argument of the compiled costs
def fixed_order(order: int, nu: int, ny: int) -> Structure:
    r"""Order-``k`` controllers with every entry free: :math:`\theta = \mathrm{vec}(A, B, C, D)`.

    Parameters
    ----------
    order : int
        :math:`k \ge 0`; ``0`` is the static gain :math:`u = D y` (on a state-feedback plant,
        :math:`y = x`: static state feedback).
    nu, ny : int
        Input and measurement sizes.

    Returns
    -------
    Structure
        ``size = k^2 + k(nu + ny) + nu ny``.

    Examples
    --------
    >>> s = fixed_order(1, 1, 1)
    >>> s.size, s.controller([0.5, 1.0, 2.0, 3.0]).A.tolist()
    (4, [[0.5]])
    """
    shapes = {"A": (order, order), "B": (order, ny), "C": (nu, order), "D": (nu, ny)}
    sizes = [int(np.prod(shapes[f])) for f in FIELDS]
    offsets = np.concatenate([[0], np.cumsum(sizes)])

    def build(theta: Array) -> Matrices:
        return {f: theta[offsets[i]:offsets[i + 1]].reshape(shapes[f]) for i, f in enumerate(FIELDS)}

    def fit(controller: Controller) -> np.ndarray:
        got = {f: getattr(controller, f).shape for f in FIELDS}
        if got != shapes:
            raise InvalidArgumentError(
                f"argument `start` has shapes {got}, the order-{order} structure needs {shapes}"
                " (reduce it first, e.g. advrob.tuning.balanced_truncation)",
                {"argument": "start", "order": controller.order},
            )
        return np.concatenate([getattr(controller, f).ravel() for f in FIELDS])

    name = "static" if order == 0 else f"order {order}"
    return Structure(name, int(offsets[-1]), build, fit)


def pid_matrices(kp: Array, ki: Array, kd: Array, xp: Any = np) -> Matrices:
    r"""State-space matrices of the discrete PID :math:`u_t = k_p y_t + k_i I_t + k_d (y_t - y_{t-1})`.

    The integral is backward Euler, :math:`I_t = I_{t-1} + y_t`, and the derivative the backward
    difference, both in units of the plant's sample time. With the state
    :math:`x^k_t = (I_{t-1}, y_{t-1})`:

    .. math::

        A = \begin{bmatrix}1 & 0\\ 0 & 0\end{bmatrix},\quad
        B = \begin{bmatrix}1\\ 1\end{bmatrix},\quad
        C = \begin{bmatrix}k_i & -k_d\end{bmatrix},\quad
        D = k_p + k_i + k_d.

    The sign is the ``Controller`` one (:math:`u = \dots y`, no error inversion): a negative
    feedback PID has negative gains.

    Parameters
    ----------
    kp, ki, kd : float or array
        Proportional, integral and derivative gains (scalars; JAX arrays when ``xp`` is
        ``jax.numpy``, so that the matrices are differentiable in them).
    xp : module, default numpy
        The array module building the matrices (``numpy`` or ``jax.numpy``).

    Returns
    -------
    dict of array
        ``A`` (2 x 2), ``B`` (2 x 1), ``C`` (1 x 2), ``D`` (1 x 1), the ``Controller`` fields.

    Raises
    ------
    TypeError
        A gain is not a real number (from ``xp.asarray``).

    Examples
    --------
    >>> m = pid_matrices(1.0, 0.1, 0.5)
    >>> m["C"].tolist(), m["D"].tolist()
    ([[0.1, -0.5]], [[1.6]])
    """
    kp, ki, kd = (xp.asarray(g, dtype=xp.float64) for g in (kp, ki, kd))
    return {
        "A": xp.asarray([[1.0, 0.0], [0.0, 0.0]]),
        "B": xp.asarray([[1.0], [1.0]]),
        "C": xp.stack([ki, -kd]).reshape(1, 2),
        "D": (kp + ki + kd).reshape(1, 1),
    }


@functools.lru_cache(maxsize=8)
def pid(nu: int, ny: int) -> Structure:
    r"""The discrete PID of :func:`pid_matrices` as a structure, :math:`\theta = (k_p, k_i, k_d)`.

    Raises
    ------
    InvalidArgumentError
        The loop is not SISO (``nu = ny = 1``).

    Examples
    --------
    >>> pid(1, 1).controller([1.0, 0.1, 0.5]).D.tolist()
    [[1.6]]
    """
    if (nu, ny) != (1, 1):
        raise InvalidArgumentError(
            f"argument `structure`: 'pid' needs a SISO loop, the plant has nu = {nu}, ny = {ny}",
            {"argument": "structure", "nu": nu, "ny": ny},
        )

    def build(theta: Array) -> Matrices:
        xp = np if isinstance(theta, np.ndarray) else _jnp()
        return pid_matrices(theta[0], theta[1], theta[2], xp)

    def fit(controller: Controller) -> np.ndarray:
        structural = np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[1.0], [1.0]])
        if controller.order != 2 or not (np.array_equal(controller.A, structural[0]) and np.array_equal(controller.B, structural[1])):
            raise InvalidArgumentError("argument `start` is not a PID of this form (see advrob.tuning.pid_matrices)",
                                       {"argument": "start"})
        ki, kd = controller.C[0, 0], -controller.C[0, 1]
        return np.array([controller.D[0, 0] - ki - kd, ki, kd])

    return Structure("pid", 3, build, fit)


@functools.lru_cache(maxsize=16)  # the same function gives the same (hashable) structure: no recompilation
def custom(fn: Callable[[Array], Any], size: int) -> Structure:
    """A user parametrization: ``fn(theta)`` returns a dict ``A, B, C, D`` or a 4-tuple, in JAX.

    Raises
    ------
    ArgumentTypeError
        ``fn`` is not callable or ``size`` not a positive int.
    """
    if not callable(fn):
        raise ArgumentTypeError(f"argument `structure` must be 'pid' or a callable, got {type(fn).__name__}",
                                {"argument": "structure"})
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size <= 0:
        raise ArgumentTypeError(f"argument `size` must be a positive int with a callable structure, got {size!r}",
                                {"argument": "size"})

    def build(theta: Array) -> Matrices:
        out = fn(theta)
        return dict(out) if isinstance(out, dict) else dict(zip(FIELDS, out))

    return Structure(getattr(fn, "__name__", "custom"), int(size), build)


def _jnp() -> Any:  # the jax.numpy module, imported on first use
    import jax.numpy as jnp

    return jnp


def vec(controller: Controller) -> np.ndarray:
    r""":math:`\mathrm{vec}(A, B, C, D)`: the row-major entries of ``A``, ``B``, ``C``, ``D`` in turn.

    Parameters
    ----------
    controller : Controller

    Returns
    -------
    ndarray, shape (k^2 + k(nu + ny) + nu ny,)

    Examples
    --------
    >>> import advrob
    >>> vec(advrob.Controller([[0.5]], [[1.0]], [[2.0]], [[3.0]])).tolist()
    [0.5, 1.0, 2.0, 3.0]
    """
    return np.concatenate([np.asarray(getattr(controller, f), dtype=np.float64).ravel() for f in FIELDS])


@dataclass(frozen=True)
class Parametrization:
    r"""A user controller family with its own Jacobian, for ``advrob.tune(structure=...)``.

    Attributes
    ----------
    fn : callable
        ``theta -> dict`` of ``A, B, C, D`` or a 4-tuple, in numpy (the :class:`~advrob.Controller`
        convention :math:`x^k_+ = A x^k + B y`, :math:`u = C x^k + D y`).
    jacobian : callable
        ``theta -> J``, :math:`J_{ij} = \partial\, \mathrm{vec}(A, B, C, D)_i / \partial\theta_j`,
        shape ``(k^2 + k(nu + ny) + nu ny, size)``, rows in the layout of :func:`vec`.
    size : int
        Length of ``theta``.

    The objective's gradient in ``theta`` is :math:`J^\top g`, with :math:`g` the gradient in
    :math:`\mathrm{vec}(A, B, C, D)` (:mod:`advrob.jax`, through :func:`fixed_order`).

    Examples
    --------
    >>> import numpy as np
    >>> gain = Parametrization(lambda t: (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[t[0]]]),
    ...                        lambda t: np.ones((1, 1)), 1)
    >>> with_jacobian(gain).controller(np.array([2.0])).D.tolist()
    [[2.0]]
    """

    fn: Callable[[np.ndarray], Any]
    jacobian: Callable[[np.ndarray], Any]
    size: int


def _matrices(out: Any) -> Matrices:
    if isinstance(out, dict):
        return dict(out)
    if isinstance(out, (tuple, list)) and len(out) == 4:
        return dict(zip(FIELDS, out))
    raise InvalidArgumentError(f"argument `structure`: the parametrization must return a dict of A, B, C, D or a "
                               f"4-tuple, got {type(out).__name__}", {"argument": "structure"})


@functools.lru_cache(maxsize=16)
def with_jacobian(param: Parametrization) -> Structure:
    """The :class:`Structure` of a :class:`Parametrization` (numpy ``build``, its ``jacobian``).

    Parameters
    ----------
    param : Parametrization

    Returns
    -------
    Structure

    Raises
    ------
    ArgumentTypeError
        ``fn`` or ``jacobian`` is not callable, or ``size`` not a positive int (argument
        ``structure``).

    Examples
    --------
    >>> import numpy as np
    >>> p = Parametrization(lambda t: {"A": np.zeros((0, 0)), "B": np.zeros((0, 1)), "C": np.zeros((1, 0)),
    ...                                "D": [[2 * t[0]]]}, lambda t: np.array([[2.0]]), 1)
    >>> with_jacobian(p).size
    1
    """
    fn, jac, size = param.fn, param.jacobian, param.size
    if not (callable(fn) and callable(jac)):
        raise ArgumentTypeError("argument `structure`: a Parametrization needs callable `fn` and `jacobian`",
                                {"argument": "structure"})
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size <= 0:
        raise ArgumentTypeError(f"argument `structure`: a Parametrization needs a positive int `size`, got {size!r}",
                                {"argument": "structure"})

    def build(theta: Array) -> Matrices:
        return _matrices(fn(np.asarray(theta, dtype=np.float64)))

    return Structure(getattr(fn, "__name__", "parametrization"), int(size), build, jacobian=jac)
