r"""The paper's example systems.

* :func:`integrator`: :math:`x_{t+1} = [[1, \rho], [0, 1]] x_t + \delta^x_t + w^x_t + [0; 1] u_t`,
  :math:`y_t = [1, 0] x_t + \delta^y_t + w^y_t`, in three settings (the paper's equation
  "integrator"); small :math:`\rho` means poor controllability and observability.
"""

from __future__ import annotations

import numpy as np

from .errors import InvalidArgumentError
from .plant import Plant

SETTINGS = ("state_feedback", "state_prediction", "output_feedback")


def integrator(setting: str = "state_feedback", rho: float = 0.5) -> Plant:
    r"""The paper's integrator :math:`A = [[1, \rho], [0, 1]]` in one of its three settings.

    Parameters
    ----------
    setting : {"state_feedback", "state_prediction", "output_feedback"}
        State feedback: :math:`B_0 = B_1 = I_2`, :math:`B_2 = [0; 1]`, :math:`Q = I`, :math:`R = 1`.
        State prediction: :math:`B_0 = B_1 = [I_2\ 0]`, :math:`C_2 = [1\ 0]`,
        :math:`D_{20} = D_{21} = [0\ 0\ 1]` (noise and adversary on both state and measurement).
        Output feedback: the prediction setting's noise and measurement with the state
        feedback setting's input and cost.
    rho : float, default 0.5
    """
    if setting not in SETTINGS:
        raise InvalidArgumentError(f"argument `setting` must be one of {SETTINGS}, got {setting!r}", {"argument": "setting"})
    A = np.array([[1.0, float(rho)], [0.0, 1.0]])
    B2 = np.array([[0.0], [1.0]])
    if setting == "state_feedback":
        return Plant.state_feedback(A, np.eye(2), np.eye(2), B2, np.eye(2), np.eye(1))
    Bw = np.hstack([np.eye(2), np.zeros((2, 1))])
    C2 = np.array([[1.0, 0.0]])
    Dy = np.array([[0.0, 0.0, 1.0]])
    if setting == "state_prediction":
        return Plant.state_prediction(A, Bw, Bw, C2, Dy, Dy)
    C1 = np.vstack([np.eye(2), np.zeros((1, 2))])
    D12 = np.array([[0.0], [0.0], [1.0]])
    return Plant(A=A, B0=Bw, B1=Bw, B2=B2, C1=C1, D12=D12, C2=C2, D20=Dy, D21=Dy)
