r"""LTI controllers :math:`x^k_{t+1} = A_k x^k_t + B_k y_t`, :math:`u_t = C_k x^k_t + D_k y_t`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core, _statespace
from ._arrays import as_matrix
from .errors import ArgumentTypeError


@dataclass(frozen=True)
class Controller:
    r"""A discrete-time LTI controller from the measurement :math:`y` to the input :math:`u`.

    .. math:: x^k_{t+1} = A x^k_t + B y_t, \qquad u_t = C x^k_t + D y_t

    A static gain (state feedback :math:`u = F x`, predictor gain :math:`u = L y`) has no
    state: ``A`` is 0 x 0. Arrays are stored as read-only float64 copies.

    The sign is as written, positive feedback: the controller is the map from :math:`y` to
    :math:`u` itself. python-control's ``dlqr`` gain and ``control.feedback`` use negative
    feedback (:math:`u = -K x`, :math:`u = -K(y)`): see :meth:`from_negative_feedback` and
    :meth:`from_statespace`.

    Parameters
    ----------
    A : array_like, shape (nk, nk)
    B : array_like, shape (nk, ny)
    C : array_like, shape (nu, nk)
    D : array_like, shape (nu, ny)

    Raises
    ------
    ShapeError, NonFiniteError
        Naming the offending matrix (the core's ``riccati::Controller::new`` checks).

    Notes
    -----
    The fields are the core controller's (``advrob._core.Controller``) matrices; the core
    object itself travels with the controller, so calls hand it to the core without copying or
    checking it again.

    Examples
    --------
    >>> import advrob
    >>> K = advrob.Controller.static([[-0.5, -1.0]])
    >>> K.order, K.D.shape
    (0, (1, 2))
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def __post_init__(self) -> None:
        core = _core.Controller(*(as_matrix(name, getattr(self, name)) for name in "ABCD"))
        self._adopt(core)

    def _adopt(self, core: _core.Controller) -> None:
        # Frozen dataclass: the fields are set once, to the validated core's read-only copies.
        for name in "ABCD":
            object.__setattr__(self, name, getattr(core, name))
        object.__setattr__(self, "_core", core)

    @classmethod
    def _wrap(cls, core: _core.Controller) -> Controller:
        """A controller around a core controller (the designs' results)."""
        k = cls.__new__(cls)
        k._adopt(core)
        return k

    @classmethod
    def static(cls, D: Any) -> Controller:
        r"""The static gain :math:`u = D y` (no controller state), with the sign as written.

        advrob's convention is positive feedback: a state feedback :math:`F` is
        :math:`u = F x` (``D = F``), as :func:`advrob.lqr` and Lemma 1 return it. python-control's
        ``dlqr``, MATLAB's ``dlqr`` and :func:`advrob.dare`'s ``gain`` are :math:`K` in
        :math:`u = -K x`: build those with :meth:`from_negative_feedback`, or pass ``-K`` here.

        Parameters
        ----------
        D : array_like, shape (nu, ny)
            The gain; on a state-feedback plant ``ny = nx``.

        Returns
        -------
        Controller
            Of order 0.

        Raises
        ------
        ShapeError, NonFiniteError
            ``D`` is not a matrix of finite numbers.
        ArgumentTypeError
            ``D`` is not real numeric.

        Examples
        --------
        >>> import advrob
        >>> K = advrob.Controller.static([[-0.5, -1.0]])    # u = -0.5 x1 - x2
        >>> K.order, K.D.tolist()
        (0, [[-0.5, -1.0]])
        """
        return cls._wrap(_core.Controller.static(as_matrix("D", D)))

    @classmethod
    def from_negative_feedback(cls, K: Any) -> Controller:
        r"""The static gain of the negative-feedback convention :math:`u = -K y`: ``D = -K``.

        The convention of python-control's and MATLAB's ``dlqr`` (and ``lqr``), of
        :func:`advrob.dare`'s ``gain`` and of textbooks writing :math:`A - BK`. A constructor
        of its own, named for its sign, keeps the sign visible where the gain is handed over:
        ``Controller.static(K)`` with such a :math:`K` is a valid controller with the opposite
        closed loop, so a mistake there would go unnoticed until the costs come out wrong.

        Parameters
        ----------
        K : array_like, shape (nu, ny)
            The gain in :math:`u = -K y` (:math:`u = -K x` on a state-feedback plant).

        Returns
        -------
        Controller
            ``Controller.static(-K)``, of order 0.

        Raises
        ------
        ShapeError, NonFiniteError
            ``K`` is not a matrix of finite numbers.
        ArgumentTypeError
            ``K`` is not real numeric.

        Examples
        --------
        python-control's LQR gain gives advrob's LQR controller:

        >>> import control, numpy as np, advrob
        >>> plant = advrob.examples.integrator("state_feedback", rho=0.5)
        >>> Q, R = plant.C1.T @ plant.C1, plant.D12.T @ plant.D12
        >>> K, _, _ = control.dlqr(plant.A, plant.B2, Q, R)
        >>> bool(np.allclose(advrob.Controller.from_negative_feedback(K).D, advrob.lqr(plant).D))
        True
        """
        return cls._wrap(_core.Controller.static(-as_matrix("K", K)))

    @property
    def order(self) -> int:
        """Number of controller states (0 for a static gain)."""
        return int(self.A.shape[0])

    def to_statespace(self, dt: Any = True) -> Any:
        r"""The controller as a python-control ``StateSpace`` from :math:`y` to :math:`u`.

        The system is the controller's map :math:`u = K(y)` with advrob's sign (positive
        feedback), inputs labelled ``y[0]``, ..., outputs ``u[0]``, ..., states ``xk[0]``, ....
        With a plant's :meth:`advrob.Plant.to_statespace`, ``control.interconnect`` connects the
        two by these labels; ``control.feedback(P, K)`` assumes negative feedback, so use
        ``control.feedback(P, K, sign=1)`` there.

        Parameters
        ----------
        dt : True or float, default True
            The discrete timebase: ``True`` (period unspecified) or the sampling period.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            python-control is not installed (``pip install 'advrob[control]'``).
        ArgumentTypeError
            ``dt`` is not ``True`` or a real number.
        InvalidArgumentError
            ``dt`` is not ``True`` or a positive finite number (``0`` is continuous time).

        Examples
        --------
        >>> import advrob
        >>> K = advrob.lqg(advrob.examples.integrator("output_feedback", rho=0.5)).to_statespace()
        >>> K.input_labels, K.output_labels, K.nstates, K.dt
        (['y[0]'], ['u[0]'], 2, True)
        """
        nu, ny = self.D.shape
        return _statespace.statespace(
            self.A, self.B, self.C, self.D, dt, _statespace.labels("y", ny), _statespace.labels("u", nu),
            _statespace.labels("xk", self.order),
        )

    @classmethod
    def from_statespace(cls, sys: Any) -> Controller:
        r"""The controller of a discrete-time python-control ``StateSpace`` from :math:`y` to :math:`u`.

        ``sys`` is read as the map :math:`u = K(y)` itself, with its sign (advrob's positive
        convention): :math:`x^k_{t+1} = A x^k_t + B y_t`, :math:`u_t = C x^k_t + D y_t`. A
        controller meant for python-control's negative feedback, ``control.feedback(P, K)``
        (:math:`u = -K(y)`), is ``Controller.from_statespace(-K)``. Its inputs are the plant's
        measurements in the plant's order of :math:`y`, its outputs the controls in the order of
        :math:`u`; labels are not read.

        Parameters
        ----------
        sys : control.StateSpace
            Discrete time: ``sys.dt`` is ``True`` or a positive sampling period (not kept).

        Returns
        -------
        Controller
            Of order ``sys.nstates``.

        Raises
        ------
        ImportError
            python-control is not installed (``pip install 'advrob[control]'``).
        ArgumentTypeError
            ``sys`` is not a ``control.StateSpace`` (convert a transfer function with
            ``control.ss``).
        InvalidArgumentError
            ``sys`` is continuous-time (``dt = 0``) or of unspecified timebase (``dt = None``).
        ShapeError, NonFiniteError
            As :class:`Controller`.

        Examples
        --------
        >>> import control, advrob
        >>> K = advrob.Controller.from_statespace(control.ss([[0.5]], [[1.0]], [[-0.2]], [[-1.0]], True))
        >>> K.order, K.D.tolist()
        (1, [[-1.0]])
        """
        return cls(*_statespace.discrete_matrices(sys))

    def __repr__(self) -> str:
        return f"Controller(order={self.order}, nu={self.D.shape[0]}, ny={self.D.shape[1]})"


def core_controller(controller: Any) -> _core.Controller:
    """The core controller inside ``controller``; an error naming it when it is not one.

    Raises
    ------
    ArgumentTypeError
        ``controller`` is not a :class:`Controller` (a bare gain matrix is not accepted:
        whether it maps states or measurements, and with which sign, is for
        :meth:`Controller.static` to make explicit).
    """
    if not isinstance(controller, Controller):
        raise ArgumentTypeError(
            f"argument `controller` must be an advrob.Controller, got {type(controller).__name__}"
            " (wrap a static gain with advrob.Controller.static(D))",
            {"argument": "controller"},
        )
    core: _core.Controller = controller._core  # type: ignore[attr-defined]
    return core
