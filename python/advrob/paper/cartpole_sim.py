r"""The nonlinear continuous-time cart-pole under discrete-time controllers (the paper's Figure 4).

The paper's equations, with :math:`p = \ddot h + d_h\dot h`, :math:`q = \ddot\theta + d_\theta\dot\theta`
and the force :math:`F = u + w` (control plus actuation noise):

.. math::

    F = (M+m)\,p + m\ell\,(q\cos\theta - \dot\theta^2\sin\theta), \qquad
    0 = p\cos\theta + \ell q - g\sin\theta, \qquad y = h + \ell_0\sin\theta,

solved for :math:`(p, q)`:

.. math::

    p = \frac{F + m\ell\dot\theta^2\sin\theta - m g\sin\theta\cos\theta}{M + m\sin^2\theta}, \qquad
    q = \frac{(M+m)g\sin\theta - \cos\theta\,(F + m\ell\dot\theta^2\sin\theta)}{\ell\,(M + m\sin^2\theta)}.

``g`` is the gravity magnitude with :math:`\theta = 0` upright and unstable, as in
:func:`advrob.paper.examples.cartpole_matrices` (whose matrices are this model linearized at the upright
equilibrium and Euler-discretized; the theory page, "The cart-pole", explains the sign of :math:`g`).

Sampling: at :math:`t_k = k\,\Delta t` the controller reads :math:`y_k` (plus optional measurement
noise), outputs :math:`u_k` and the force :math:`u_k + w_k` is held constant (zero-order hold) over
:math:`[t_k, t_{k+1})`, where :func:`scipy.integrate.solve_ivp` integrates the ODE with tight
tolerances. The stage cost is the design's :math:`|z_k|^2 = |x(t_k)|^2 + u_k^2` (:math:`Q = I`,
:math:`R = 1`), and the running average is :math:`\frac{1}{k+1}\sum_{j \le k} |z_j|^2`.

scipy is needed here (the ``figures`` extra and ``test`` extra provide it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Optional, Sequence, Tuple

import numpy as np

from .. import _optional, _progress
from ..controller import Controller
from ..errors import InvalidArgumentError

#: A pole past this angle from upright has fallen: the run stops there (cost NaN after).
FALLEN_ANGLE = math.pi / 2


@dataclass(frozen=True)
class CartPoleParams:
    """Physical parameters, the paper's :math:`(M, m, \\ell, g, d_h, d_\\theta) = (1, 0.1, 1, 10, 0.2, 0.2)`
    (``g`` the gravity magnitude, :math:`\\theta = 0` upright)."""

    M: float = 1.0
    m: float = 0.1
    l: float = 1.0
    g: float = 10.0
    d_h: float = 0.2
    d_theta: float = 0.2


def derivative(state: np.ndarray, force: np.ndarray, params: CartPoleParams = CartPoleParams()) -> np.ndarray:
    r"""Time derivative of :math:`(h, \dot h, \theta, \dot\theta)` (module docstring), vectorized:
    ``state`` has shape (4, ...) and ``force`` broadcasts against ``state[0]``.

    Parameters
    ----------
    state : ndarray, shape (4, ...)
        :math:`(h, \dot h, \theta, \dot\theta)`.
    force : array_like
        The force :math:`F`, broadcasting against ``state[0]``.
    params : CartPoleParams, optional

    Returns
    -------
    ndarray, shape (4, ...)

    Raises
    ------
    ValueError
        ``state`` does not have 4 rows.

    Examples
    --------
    >>> import numpy as np
    >>> from advrob.paper.cartpole_sim import derivative
    >>> derivative(np.zeros(4), 0.0)              # upright at rest: an equilibrium
    array([0., 0., 0., 0.])
    >>> np.round(derivative(np.array([0.0, 0.0, 0.1, 0.0]), 0.0), 4)   # tilted: it falls
    array([ 0.    , -0.0992,  0.    ,  1.0971])
    """
    P = params
    _, hd, th, thd = state
    s, c = np.sin(th), np.cos(th)
    drive = force + P.m * P.l * thd**2 * s
    den = P.M + P.m * s**2
    p = (drive - P.m * P.g * s * c) / den
    q = ((P.M + P.m) * P.g * s - c * drive) / (P.l * den)
    return np.stack([hd, p - P.d_h * hd, thd, q - P.d_theta * thd])


def energy(state: np.ndarray, params: CartPoleParams = CartPoleParams()) -> np.ndarray:
    r"""Mechanical energy :math:`\tfrac12(M+m)\dot h^2 + m\ell\dot h\dot\theta\cos\theta + \tfrac12 m\ell^2\dot\theta^2
    + m g\ell\cos\theta` (conserved when :math:`F = d_h = d_\theta = 0`; the model is a point mass
    :math:`m` at distance :math:`\ell` from the pivot).

    Parameters
    ----------
    state : ndarray, shape (4, ...)
    params : CartPoleParams, optional

    Returns
    -------
    ndarray, shape state.shape[1:]

    Raises
    ------
    ValueError
        ``state`` does not have 4 rows.

    Examples
    --------
    >>> import numpy as np
    >>> from advrob.paper.cartpole_sim import energy
    >>> round(float(energy(np.zeros(4))), 6)          # m g l at the top, at rest
    1.0
    >>> energy(np.zeros((4, 3))).shape
    (3,)
    """
    P = params
    _, hd, th, thd = state
    e: np.ndarray = 0.5 * (P.M + P.m) * hd**2 + P.m * P.l * hd * thd * np.cos(th) + 0.5 * P.m * P.l**2 * thd**2 + P.m * P.g * P.l * np.cos(th)
    return e


def integrate_held(
    state: np.ndarray, force: np.ndarray, dt: float, params: CartPoleParams = CartPoleParams(),
    method: str = "DOP853", rtol: float = 1e-9, atol: float = 1e-11,
) -> np.ndarray:
    """Integrate many independent cart-poles over one interval of length ``dt`` with each force held.

    ``state`` has shape (4, S), ``force`` shape (S,); all S systems go into one ODE (they do not
    interact; the step size follows the hardest one).

    Parameters
    ----------
    state : ndarray, shape (4, S)
    force : ndarray, shape (S,)
        Held constant over the interval.
    dt : float
        Length of the interval.
    params : CartPoleParams, optional
    method, rtol, atol
        Passed to :func:`scipy.integrate.solve_ivp`.

    Returns
    -------
    ndarray, shape (4, S)
        The states at the end of the interval.

    Raises
    ------
    InvalidArgumentError
        The integrator failed (its message is given).
    ImportError
        scipy is not installed (the ``figures`` extra).

    Examples
    --------
    >>> import numpy as np
    >>> from advrob.paper.cartpole_sim import CartPoleParams, energy, integrate_held
    >>> frictionless = CartPoleParams(d_h=0.0, d_theta=0.0)
    >>> x = np.array([[0.0], [0.5], [0.3], [0.0]])    # one system, shape (4, 1)
    >>> x1 = integrate_held(x, np.zeros(1), 0.5, frictionless)
    >>> x1.shape, bool(abs(energy(x1, frictionless) - energy(x, frictionless))[0] < 1e-8)   # energy kept
    ((4, 1), True)
    """
    solve_ivp = _optional.require("scipy.integrate", "figures", "the cart-pole simulation").solve_ivp

    shape = state.shape

    def rhs(_t: float, flat: np.ndarray) -> np.ndarray:
        return derivative(flat.reshape(shape), force, params).ravel()

    sol = solve_ivp(rhs, (0.0, dt), state.ravel(), method=method, rtol=rtol, atol=atol)
    if not sol.success:
        raise InvalidArgumentError(f"ODE integration failed: {sol.message}", {"argument": "state"})
    end: np.ndarray = sol.y[:, -1].reshape(shape)
    return end


@dataclass(frozen=True)
class Simulation:
    r"""Closed-loop runs of several (controller, :math:`\ell_0`) loops over several seeds.

    Attributes
    ----------
    time : ndarray, shape (steps,)
        :math:`t_k = k\,\Delta t`.
    cost : ndarray, shape (loops, seeds, steps)
        Stage cost :math:`|x(t_k)|^2 + u_k^2`; NaN after a fall.
    running_average : ndarray, shape (loops, seeds, steps)
    fallen_step : ndarray of int, shape (loops, seeds)
        First step with :math:`|\theta| > \pi/2` (or a non-finite state), ``-1`` if none.
    final_state : ndarray, shape (loops, seeds, 4)
    seeds : tuple of int
    """

    time: np.ndarray
    cost: np.ndarray
    running_average: np.ndarray
    fallen_step: np.ndarray
    final_state: np.ndarray
    seeds: Tuple[int, ...]


def simulate(
    loops: Sequence[Tuple[Controller, float]],
    seeds: Sequence[int],
    steps: int,
    *,
    dt: float = 0.04,
    act_noise_std: float = 0.002,
    meas_noise_std: float = 0.0,
    x0: Optional[Sequence[float]] = None,
    params: CartPoleParams = CartPoleParams(),
    method: str = "DOP853",
    rtol: float = 1e-9,
    atol: float = 1e-11,
    progress: bool = False,
) -> Simulation:
    r"""Simulate the nonlinear cart-pole under each discrete controller with zero-order hold.

    Parameters
    ----------
    loops : sequence of (Controller, float)
        Each a controller (from :math:`y` to :math:`u`, one input, one output) and the fixation
        point :math:`\ell_0` of its measurement :math:`y = h + \ell_0\sin\theta`.
    seeds : sequence of int
        One :class:`numpy.random.Generator` per seed draws the actuation (and measurement)
        noise; every loop sees the same noise for a seed (common random numbers).
    steps : int
        Sampling intervals simulated.
    dt : float, default 0.04
        Sampling period (the design's Euler step).
    act_noise_std : float, default 0.002
        Standard deviation of the actuation noise :math:`w_k` (the paper's value).
    meas_noise_std : float, default 0
        Measurement noise in the simulation (the paper's simulations have none).
    x0 : sequence of 4 floats, optional
        Initial plant state (default upright at rest); controllers start at zero.
    params : CartPoleParams
    method, rtol, atol
        Passed to :func:`scipy.integrate.solve_ivp`.
    progress : bool, default False
        A tqdm progress bar over the steps, drawn only when stderr is a terminal (needs tqdm, the
        ``figures`` extra).

    Returns
    -------
    Simulation

    Raises
    ------
    InvalidArgumentError
        ``steps < 1``, no seeds, a negative or non-finite ``dt`` or noise level, a controller
        that is not single-input single-output, or a failed integration.
    ImportError
        scipy is not installed, or tqdm is not and a progress bar is drawn (the ``figures`` extra).

    Examples
    --------
    >>> import advrob
    >>> from advrob.paper.cartpole_sim import simulate
    >>> K = advrob.lqg(advrob.examples.cartpole(0.5))
    >>> sim = simulate([(K, 0.5)], seeds=[0, 1], steps=25, x0=[0.0, 0.0, 0.1, 0.0])
    >>> sim.cost.shape, sim.fallen_step.tolist()        # 1 loop, 2 seeds, 25 steps; none fell
    ((1, 2, 25), [[-1, -1]])
    """
    if steps < 1:
        raise InvalidArgumentError(f"argument `steps` must be >= 1, got {steps}", {"argument": "steps"})
    if not seeds:
        raise InvalidArgumentError("argument `seeds` must not be empty", {"argument": "seeds"})
    for name, value in (("act_noise_std", act_noise_std), ("meas_noise_std", meas_noise_std), ("dt", dt)):
        if not (math.isfinite(value) and value >= 0) or (name == "dt" and value == 0):
            raise InvalidArgumentError(f"argument `{name}` must be finite and >= 0 (dt > 0), got {value!r}", {"argument": name})
    for K, _ in loops:
        if K.D.shape != (1, 1):
            raise InvalidArgumentError(f"each controller must map one output to one input, got D of shape {K.D.shape}",
                                       {"argument": "loops"})
    nl, ns = len(loops), len(seeds)
    rngs = [np.random.default_rng(s) for s in seeds]
    # Drawn up front, per seed, so a seed's noise does not depend on the number of loops.
    w = np.stack([r.standard_normal(steps) for r in rngs]) * act_noise_std
    v = np.stack([r.standard_normal(steps) for r in rngs]) * meas_noise_std
    start = np.zeros(4) if x0 is None else np.asarray(x0, dtype=float).reshape(4)
    x = np.repeat(start[:, None], nl * ns, axis=1)  # (4, loops * seeds), loop-major
    xk = [np.zeros((K.order, ns)) for K, _ in loops]
    l0s = np.repeat([float(l0) for _, l0 in loops], ns)
    cost = np.full((nl, ns, steps), np.nan)
    fallen = np.full(nl * ns, -1)
    for k in _steps(steps, progress):
        alive = fallen < 0
        y = x[0] + l0s * np.sin(x[2]) + np.tile(v[:, k], nl)
        u = np.empty(nl * ns)
        for i, (K, _) in enumerate(loops):
            sl = slice(i * ns, (i + 1) * ns)
            u[sl] = (K.C @ xk[i] + K.D @ y[None, sl])[0]
            xk[i] = K.A @ xk[i] + K.B @ y[None, sl]
        stage = np.sum(x**2, axis=0) + u**2
        cost.reshape(nl * ns, steps)[alive, k] = stage[alive]
        force = np.where(alive, u + np.tile(w[:, k], nl), 0.0)
        if not alive.any():
            break
        x[:, alive] = integrate_held(x[:, alive], force[alive], dt, params, method, rtol, atol)
        down = alive & (~np.all(np.isfinite(x), axis=0) | (np.abs(x[2]) > FALLEN_ANGLE))
        fallen[down] = k + 1
    with np.errstate(invalid="ignore"):
        running = np.cumsum(cost, axis=2) / np.arange(1, steps + 1)
    return Simulation(
        time=dt * np.arange(steps), cost=cost, running_average=running, fallen_step=fallen.reshape(nl, ns),
        final_state=x.T.reshape(nl, ns, 4), seeds=tuple(int(s) for s in seeds),
    )


def _steps(steps: int, progress: bool) -> Iterable[int]:
    shown = _progress.bar(progress, "figures", "the cart-pole simulation", iterable=range(steps), desc="Figure 4 simulation",
                          unit="step")
    return range(steps) if shown is None else shown


__all__ = ["CartPoleParams", "derivative", "energy", "integrate_held", "Simulation", "simulate", "FALLEN_ANGLE"]
