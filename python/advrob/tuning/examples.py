r"""A SISO plant where a PID's integral action pays: a first-order lag with a slow input disturbance.

.. math::

    x_{t+1} = 0.9\,x_t + u_t + d_t, \qquad d_{t+1} = 0.995\,d_t + 0.1\,(w^1_t + \delta^1_t), \qquad
    y_t = x_t + 0.1\,(w^2_t + \delta^2_t), \qquad z_t = (x_t,\ 0.3\,u_t).

Under white noise alone (the paper's integrator) the PID's best integral gain is 0, at the
boundary of the stabilizing set (its integrator mode then sits at 1); the slowly drifting
disturbance :math:`d` gives the integral term something to reject, and an interior optimum.
"""

from __future__ import annotations

from ..plant import Plant


def slow_disturbance() -> Plant:
    """The plant above (output feedback, ``nx = 2``, SISO).

    Examples
    --------
    >>> p = slow_disturbance()
    >>> p.nx, p.nu, p.ny
    (2, 1, 1)
    """
    noise = [[0.0, 0.0], [0.1, 0.0]]
    meas = [[0.0, 0.1]]
    return Plant(A=[[0.9, 1.0], [0.0, 0.995]], B0=noise, B1=noise, B2=[[1.0], [0.0]], C1=[[1.0, 0.0], [0.0, 0.0]],
                 D12=[[0.0], [0.3]], C2=[[1.0, 0.0]], D20=meas, D21=meas)
