r"""The paper's example systems.

* :func:`integrator`: :math:`x_{t+1} = [[1, \rho], [0, 1]] x_t + \delta^x_t + w^x_t + [0; 1] u_t`,
  :math:`y_t = [1, 0] x_t + \delta^y_t + w^y_t`, in three settings (the paper's equation
  "integrator"); small :math:`\rho` means poor controllability and observability.
* :func:`scalar`: the scalar state-prediction problem of Section 4.2,
  :math:`x_{t+1} = a x_t + w^x_t + \delta^x_t`, :math:`y_t = c x_t + w^y_t + \delta^y_t`.
* :func:`cartpole`: the linearized, Euler-discretized cart-pole of Section 6 observed at the
  fixation point :math:`\ell_0` of the pole (the paper's Figures 3 and 4).
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

from .._arrays import choice, finite
from ..errors import InvalidArgumentError
from ..plant import Plant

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
        A real number (int, float or numpy scalar; not a string or a bool), finite.

    Returns
    -------
    Plant
        Of the kind ``setting``.

    Raises
    ------
    ArgumentTypeError
        ``setting`` is not a string or ``rho`` not a real number.
    InvalidArgumentError
        An unknown ``setting``, or ``rho`` is NaN or infinite.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> plant.kind, plant.A.tolist(), plant.C2.tolist()
    ('output_feedback', [[1.0, 0.5], [0.0, 1.0]], [[1.0, 0.0]])
    """
    choice("setting", setting, SETTINGS)
    A = np.array([[1.0, finite("rho", rho)], [0.0, 1.0]])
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


def scalar(a: float, c: float) -> Plant:
    r"""The scalar state-prediction problem of the paper's Section 4.2.

    .. math::

        e_{t+1} = a e_t + [1\ 0] w_t + [1\ 0] \delta_t + u_t, \qquad
        e^y_t = c e_t + [0\ 1] w_t + [0\ 1] \delta_t,

    i.e. :math:`A = a`, :math:`B_0 = B_1 = [1\ 0]`, :math:`C_2 = c`, :math:`D_{20} = D_{21} = [0\ 1]`:
    unit noise and adversary on both the state and the measurement. Small :math:`|c|` means
    poor observability.

    Parameters
    ----------
    a, c : float
        Real numbers (not strings or bools), finite.

    Returns
    -------
    Plant
        Kind ``"state_prediction"``.

    Raises
    ------
    ArgumentTypeError
        ``a`` or ``c`` is not a real number.
    InvalidArgumentError
        ``a`` or ``c`` is NaN or infinite.

    Examples
    --------
    >>> import advrob
    >>> p = advrob.examples.scalar(0.9, 0.5)
    >>> round(float(advrob.kalman_predictor(p).D[0, 0]), 4)
    -0.6242
    """
    state, meas = [[1.0, 0.0]], [[0.0, 1.0]]
    return Plant.state_prediction([[finite("a", a)]], state, state, [[finite("c", c)]], meas, meas)


CARTPOLE_ADVERSARIES = ("input", "all")


def cartpole_matrices(
    *, dt: float = 0.04, M: float = 1.0, m: float = 0.1, l: float = 1.0, g: float = 10.0, d_h: float = 0.2, d_theta: float = 0.2
) -> Tuple[np.ndarray, np.ndarray]:
    r"""The cart-pole linearized about the upright equilibrium and Euler-discretized.

    The paper's model, with :math:`p = \ddot h + d_h\dot h`, :math:`q = \ddot\theta + d_\theta\dot\theta`:
    :math:`F = (M+m)p + m\ell(q\cos\theta - \dot\theta^2\sin\theta)`,
    :math:`0 = p\cos\theta + \ell q - g\sin\theta`. Linearized at :math:`\theta = 0`:
    :math:`p = (F - mg\theta)/M`, :math:`q = ((M+m)g\theta - F)/(M\ell)`, so with state
    :math:`x = (h, \dot h, \theta, \dot\theta)`

    .. math::

        A = I + \Delta t \begin{bmatrix} 0 & 1 & 0 & 0 \\ 0 & -d_h & -mg/M & 0 \\
            0 & 0 & 0 & 1 \\ 0 & 0 & (M+m)g/(M\ell) & -d_\theta \end{bmatrix}, \qquad
        B = \Delta t \begin{bmatrix} 0 \\ 1/M \\ 0 \\ -1/(M\ell) \end{bmatrix}.

    ``g`` is the gravity magnitude with :math:`\theta = 0` upright and unstable (the theory page,
    "The cart-pole": the paper's printed :math:`g = -10` would make :math:`\theta = 0` the stable hanging
    equilibrium, contradicting the pole balancing of its text).

    Parameters
    ----------
    dt : float, default 0.04
        Euler step. Every parameter is a finite real number (not a string or a bool).
    M, m : float, default 1, 0.1
        Cart and pole masses.
    l : float, default 1
        Pole length.
    g : float, default 10
        Gravity magnitude (:math:`g > 0`).
    d_h, d_theta : float, default 0.2
        Damping of the cart and of the pole.

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 1)

    Raises
    ------
    ArgumentTypeError
        A parameter is not a real number.
    InvalidArgumentError
        A parameter is NaN or infinite, or ``M = 0`` or ``l = 0`` (the model divides by them).

    Examples
    --------
    >>> import numpy as np
    >>> from advrob.paper.examples import cartpole_matrices
    >>> A, B = cartpole_matrices()
    >>> A.shape, B.ravel().tolist()
    ((4, 4), [0.0, 0.04, 0.0, -0.04])
    >>> bool(max(abs(np.linalg.eigvals(A))) > 1)      # the upright pole is unstable
    True
    """
    dt, m, g, d_h, d_theta = (finite(n, v) for n, v in zip(("dt", "m", "g", "d_h", "d_theta"), (dt, m, g, d_h, d_theta)))
    M, l = _nonzero("M", M), _nonzero("l", l)
    Ac = np.array(
        [[0.0, 1.0, 0.0, 0.0], [0.0, -d_h, -m * g / M, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, (M + m) * g / (M * l), -d_theta]]
    )
    Bc = np.array([[0.0], [1.0 / M], [0.0], [-1.0 / (M * l)]])
    return np.eye(4) + dt * Ac, dt * Bc


def _nonzero(name: str, value: float) -> float:
    x = finite(name, value)
    if x == 0:
        raise InvalidArgumentError(f"argument `{name}` must not be 0: the model divides by it", {"argument": name})
    return x


def cartpole(l0: float, *, meas_noise_std: float = 0.1, adversary: str = "input", **params: float) -> Plant:
    r"""The paper's visual pole balancing: the cart-pole observed at fixation point :math:`\ell_0`.

    Dynamics :math:`(A, B)` of :func:`cartpole_matrices` (defaults
    :math:`(M, m, \ell, g, d_h, d_\theta) = (1, 0.1, 1, 10, 0.2, 0.2)`, step 0.04), input force
    :math:`u`, unit Gaussian force noise and the adversary entering with the input:

    .. math::

        x_{t+1} = A x_t + B(u_t + w^u_t + \delta_t), \qquad
        y_t = h_t + \ell_0\theta_t + \sigma_v w^y_t, \qquad |z_t|^2 = |x_t|^2 + u_t^2,

    the measurement :math:`y = h + \ell_0\sin\theta` linearized, :math:`C_2 = [1, 0, \ell_0, 0]`.
    Smaller :math:`\ell_0` means poorer observability.

    Parameters
    ----------
    l0 : float
        Fixation point on the pole (the paper uses :math:`\ell_0 < \ell`).
    meas_noise_std : float, default 0.1
        :math:`\sigma_v`, the measurement-noise standard deviation. The paper does not state
        it; 0.1 is our choice, a tenth of the pole length.
    adversary : {"input", "all"}, default "input"
        ``"input"``: :math:`B_1 = B`, :math:`D_{21} = 0` (Figure 3). ``"all"``: the adversary
        enters every state and the measurement through identity maps,
        :math:`B_1 = [I_4\ 0]`, :math:`D_{21} = [0\ 1]` (Figure 4).
    **params
        ``dt, M, m, l, g, d_h, d_theta`` for :func:`cartpole_matrices`.

    Returns
    -------
    Plant
        Kind ``"output_feedback"``.

    Raises
    ------
    ArgumentTypeError
        ``adversary`` is not a string, or ``l0``, ``meas_noise_std`` or a parameter in
        ``params`` not a real number.
    InvalidArgumentError
        An unknown ``adversary``, ``meas_noise_std`` not finite and > 0, ``l0`` not finite,
        or a parameter in ``params`` refused by :func:`cartpole_matrices`.
    TypeError
        A keyword in ``params`` that :func:`cartpole_matrices` does not take.

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.cartpole(0.5)
    >>> plant.kind, plant.C2.tolist(), plant.B1.shape
    ('output_feedback', [[1.0, 0.0, 0.5, 0.0]], (4, 1))
    >>> advrob.examples.cartpole(0.5, adversary="all").B1.shape
    (4, 5)
    """
    choice("adversary", adversary, CARTPOLE_ADVERSARIES)
    sigma = finite("meas_noise_std", meas_noise_std)
    if not sigma > 0:
        raise InvalidArgumentError(f"argument `meas_noise_std` must be > 0, got {sigma}", {"argument": "meas_noise_std"})
    A, B = cartpole_matrices(**params)
    B0 = np.hstack([B, np.zeros((4, 1))])
    D20 = np.array([[0.0, sigma]])
    C2 = np.array([[1.0, 0.0, finite("l0", l0), 0.0]])
    if adversary == "input":
        B1, D21 = B, np.zeros((1, 1))
    else:
        B1, D21 = np.hstack([np.eye(4), np.zeros((4, 1))]), np.array([[0.0, 0.0, 0.0, 0.0, 1.0]])
    C1 = np.vstack([np.eye(4), np.zeros((1, 4))])
    D12 = np.vstack([np.zeros((4, 1)), np.ones((1, 1))])
    return Plant(A=A, B0=B0, B1=B1, B2=B, C1=C1, D12=D12, C2=C2, D20=D20, D21=D21)


__all__ = ["SETTINGS", "CARTPOLE_ADVERSARIES", "integrator", "scalar", "cartpole_matrices", "cartpole"]
