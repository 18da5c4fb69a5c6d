r"""The plant of the paper, with validated shapes.

.. math::

    x_{t+1} &= A x_t + B_0 w_t + B_1 \delta_t + B_2 u_t, \qquad w_t \sim \mathcal N(0, I) \\
    z_t &= C_1 x_t + D_{12} u_t \\
    y_t &= C_2 x_t + D_{20} w_t + D_{21} \delta_t

where :math:`\delta` is a causal adversary. The cost is :math:`\lim \frac1T E \sum |z_t|^2`.
"""

from __future__ import annotations

from typing import Any, Dict, Tuple

import numpy as np

from . import _core
from ._arrays import as_matrix
from .errors import InvalidArgumentError

MATRIX_NAMES = ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21")
KINDS = ("state_feedback", "state_prediction", "output_feedback")


def _frozen(m: np.ndarray) -> np.ndarray:
    m = np.array(m, dtype=np.float64, copy=True)
    m.flags.writeable = False
    return m


class Plant:
    r"""A discrete-time plant :math:`(A, B_0, B_1, B_2, C_1, D_{12}, C_2, D_{20}, D_{21})`.

    Parameters
    ----------
    A, B0, B1, B2, C1, D12, C2, D20, D21 : array_like
        The matrices of the model above (keyword arguments). Shapes are checked and the
        problem kind is inferred: ``"state_feedback"`` when :math:`C_2 = I`,
        :math:`D_{20} = D_{21} = 0`; ``"state_prediction"`` when :math:`B_2 = I`,
        :math:`C_1 = I`, :math:`D_{12} = 0`; otherwise ``"output_feedback"``.

    Attributes
    ----------
    kind : str
        One of ``"state_feedback"``, ``"state_prediction"``, ``"output_feedback"``.
    A, B0, B1, B2, C1, D12, C2, D20, D21 : ndarray
        Read-only float64 copies.

    Raises
    ------
    ShapeError, NonFiniteError
        Naming the offending matrix.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> A = np.array([[1.0, 0.5], [0.0, 1.0]])
    >>> p = advrob.Plant.state_feedback(A, np.eye(2), np.eye(2), [[0.0], [1.0]], np.eye(2), 1.0)
    >>> p.kind, p.nx, p.nu
    ('state_feedback', 2, 1)
    """

    def __init__(self, *, A: Any, B0: Any, B1: Any, B2: Any, C1: Any, D12: Any, C2: Any, D20: Any, D21: Any) -> None:
        given = dict(A=A, B0=B0, B1=B1, B2=B2, C1=C1, D12=D12, C2=C2, D20=D20, D21=D21)
        out = _core.plant_validate(tuple(as_matrix(n, given[n]) for n in MATRIX_NAMES))
        self._set(out)

    def _set(self, out: Dict[str, Any]) -> None:
        for name in MATRIX_NAMES:
            setattr(self, name, _frozen(out[name]))
        self.kind: str = out["kind"]

    @classmethod
    def _from_core(cls, out: Dict[str, Any], kind: str | None = None) -> "Plant":
        plant = cls.__new__(cls)
        plant._set(out)
        if kind is not None:
            plant.kind = kind
        return plant

    @classmethod
    def state_feedback(cls, A: Any, B0: Any, B1: Any, B2: Any, Q: Any, R: Any) -> "Plant":
        r"""State feedback: :math:`C_2 = I`, :math:`D_{20} = D_{21} = 0`, cost :math:`x^\top Q x + u^\top R u`.

        :math:`C_1 = [Q^{1/2}; 0]` and :math:`D_{12} = [0; R^{1/2}]` with symmetric square roots.

        Parameters
        ----------
        A : array_like, shape (nx, nx)
        B0 : array_like, shape (nx, nw)
        B1 : array_like, shape (nx, nd)
        B2 : array_like, shape (nx, nu)
        Q : array_like, shape (nx, nx)
            Symmetric positive semidefinite.
        R : array_like, shape (nu, nu)
            Symmetric positive definite.
        """
        names = ("A", "B0", "B1", "B2", "Q", "R")
        mats = [as_matrix(n, v) for n, v in zip(names, (A, B0, B1, B2, Q, R))]
        return cls._from_core(_core.plant_state_feedback(*mats), "state_feedback")

    @classmethod
    def state_prediction(cls, A: Any, B0: Any, B1: Any, C2: Any, D20: Any, D21: Any) -> "Plant":
        r"""State prediction: :math:`B_2 = I`, :math:`C_1 = I`, :math:`D_{12} = 0`.

        A predictor gain :math:`L` is the static feedback :math:`u = L y`; its closed loop is
        the prediction error :math:`e_{t+1} = (A + L C_2) e_t + (B_0 + L D_{20}) w_t +
        (B_1 + L D_{21}) \delta_t`, :math:`z_t = e_t`.
        """
        A = as_matrix("A", A)
        n = A.shape[0]
        mats = dict(A=A, B0=B0, B1=B1, B2=np.eye(n), C1=np.eye(n), D12=np.zeros((n, n)), C2=C2, D20=D20, D21=D21)
        out = _core.plant_validate(tuple(as_matrix(k, mats[k]) for k in MATRIX_NAMES))
        # With C2 = I and no measurement noise the inferred kind would be state feedback; the
        # constructor names the problem, so it wins.
        return cls._from_core(out, "state_prediction")

    @property
    def nx(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def nu(self) -> int:
        """Control dimension."""
        return self.B2.shape[1]

    @property
    def ny(self) -> int:
        """Measurement dimension."""
        return self.C2.shape[0]

    @property
    def nw(self) -> int:
        """Noise dimension."""
        return self.B0.shape[1]

    @property
    def nd(self) -> int:
        """Adversary dimension."""
        return self.B1.shape[1]

    @property
    def nz(self) -> int:
        """Performance-output dimension."""
        return self.C1.shape[0]

    def matrices(self) -> Dict[str, np.ndarray]:
        """The nine matrices by name."""
        return {n: getattr(self, n) for n in MATRIX_NAMES}

    def _args(self) -> Tuple[Tuple[np.ndarray, ...], str]:
        return tuple(getattr(self, n) for n in MATRIX_NAMES), self.kind

    def __repr__(self) -> str:
        return f"Plant(kind={self.kind!r}, nx={self.nx}, nu={self.nu}, ny={self.ny}, nw={self.nw}, nd={self.nd}, nz={self.nz})"


def plant_args(plant: Any) -> Tuple[Tuple[np.ndarray, ...], str]:
    """The matrices and kind of ``plant`` for the core; a clear error when it is not a Plant."""
    if not isinstance(plant, Plant):
        raise InvalidArgumentError(
            f"argument `plant` must be an advrob.Plant, got {type(plant).__name__}", {"argument": "plant"}
        )
    return plant._args()
