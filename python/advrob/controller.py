r"""LTI controllers :math:`x^k_{t+1} = A_k x^k_t + B_k y_t`, :math:`u_t = C_k x^k_t + D_k y_t`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._arrays import as_matrix
from .errors import ArgumentTypeError, InvalidArgumentError, NonFiniteError, ShapeError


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
        mats = {}
        for name in "ABCD":
            m = np.array(as_matrix(name, getattr(self, name)), copy=True)
            m.flags.writeable = False
            mats[name] = m
        nk = mats["A"].shape[0]
        nu, ny = mats["D"].shape
        expect = {"A": (nk, nk), "B": (nk, ny), "C": (nu, nk)}
        for name, shape in expect.items():
            if mats[name].shape != shape:
                raise ShapeError(f"argument `{name}` has shape {mats[name].shape}, expected {shape}", {"argument": name})
        for name, m in mats.items():
            bad = np.argwhere(~np.isfinite(m))
            if bad.size:
                i, j = (int(v) for v in bad[0])
                raise NonFiniteError(
                    f"argument `{name}` has a non-finite entry (NaN or infinity) at ({i}, {j})",
                    {"argument": name, "index": (i, j)},
                )
        for name, m in mats.items():
            object.__setattr__(self, name, m)

    @classmethod
    def static(cls, D: Any) -> Controller:
        """The static gain :math:`u = D y` (no controller state)."""
        D = as_matrix("D", D)
        nu, ny = D.shape
        return cls(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)), D)

    @property
    def order(self) -> int:
        """Number of controller states (0 for a static gain)."""
        return self.A.shape[0]

    def _args(self):
        return (self.A, self.B, self.C, self.D)

    def to_statespace(self, dt: float = True):
        """Convert to ``control.StateSpace`` (requires python-control, the ``control`` extra)."""
        try:
            import control
        except ImportError as err:  # pragma: no cover - depends on the environment
            raise InvalidArgumentError("to_statespace needs python-control: pip install advrob[control]") from err
        return control.StateSpace(self.A, self.B, self.C, self.D, dt)

    @classmethod
    def from_statespace(cls, sys) -> Controller:
        """Build from a discrete-time ``control.StateSpace``; refuses continuous-time systems."""
        dt = getattr(sys, "dt", None)
        if dt is None or dt == 0:
            raise InvalidArgumentError("argument `sys` must be discrete time (dt > 0 or True)", {"argument": "sys"})
        return cls(sys.A, sys.B, sys.C, sys.D)

    def __repr__(self) -> str:
        return f"Controller(order={self.order}, nu={self.D.shape[0]}, ny={self.D.shape[1]})"


def controller_args(controller: Any) -> tuple:
    """The four matrices of ``controller`` for the core; an error naming it when it is not one.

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
    return controller._args()
