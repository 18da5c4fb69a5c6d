r"""LTI controllers :math:`x^k_{t+1} = A_k x^k_t + B_k y_t`, :math:`u_t = C_k x^k_t + D_k y_t`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from . import _core
from ._arrays import as_matrix
from .errors import ArgumentTypeError, InvalidArgumentError

if TYPE_CHECKING:
    import control


@dataclass(frozen=True)
class Controller:
    r"""A discrete-time LTI controller from the measurement :math:`y` to the input :math:`u`.

    .. math:: x^k_{t+1} = A x^k_t + B y_t, \qquad u_t = C x^k_t + D y_t

    A static gain (state feedback :math:`u = F x`, predictor gain :math:`u = L y`) has no
    state: ``A`` is 0 x 0. Arrays are stored as read-only float64 copies.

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
        """The static gain :math:`u = D y` (no controller state)."""
        return cls._wrap(_core.Controller.static(as_matrix("D", D)))

    @property
    def order(self) -> int:
        """Number of controller states (0 for a static gain)."""
        return int(self.A.shape[0])

    def to_statespace(self, dt: Union[float, bool] = True) -> control.StateSpace:
        """Convert to ``control.StateSpace`` (requires python-control, the ``control`` extra)."""
        try:
            import control
        except ImportError as err:  # pragma: no cover - depends on the environment
            raise InvalidArgumentError("to_statespace needs python-control: pip install advrob[control]") from err
        return control.StateSpace(self.A, self.B, self.C, self.D, dt)

    @classmethod
    def from_statespace(cls, sys: control.StateSpace) -> Controller:
        """Build from a discrete-time ``control.StateSpace``; refuses continuous-time systems."""
        dt = getattr(sys, "dt", None)
        if dt is None or dt == 0:
            raise InvalidArgumentError("argument `sys` must be discrete time (dt > 0 or True)", {"argument": "sys"})
        return cls(sys.A, sys.B, sys.C, sys.D)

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
