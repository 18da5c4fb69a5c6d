r"""The observer-based compensator of order :math:`n_x - n_y`: LQR on a reduced-order observer.

The measurement :math:`y = C_2 x` gives :math:`n_y` coordinates of the state directly, so an
observer needs only the other :math:`m = n_x - n_y` (Luenberger's reduced-order observer). In
the coordinates :math:`q = S x = (y, \zeta)`, :math:`S = [C_2;\ T]` with the rows of :math:`T`
an orthonormal basis of :math:`\ker C_2` (so :math:`S` is as well conditioned as :math:`C_2`),

.. math::

    \begin{bmatrix} y_+ \\ \zeta_+ \end{bmatrix} =
    \begin{bmatrix} A_{11} & A_{12} \\ A_{21} & A_{22} \end{bmatrix}
    \begin{bmatrix} y \\ \zeta \end{bmatrix} + \begin{bmatrix} B_y \\ B_\zeta \end{bmatrix} u,
    \qquad S^{-1} = [M_1\ M_2].

The estimate :math:`\hat\zeta = w + L y` with
:math:`w_+ = G \hat\zeta + (A_{21} - L A_{11}) y + (B_\zeta - L B_y) u`, :math:`G = A_{22} - L A_{12}`,
has the error dynamics :math:`e_+ = G e`, and :math:`u = F \hat x`,
:math:`\hat x = M_1 y + M_2 \hat\zeta`, gives the compensator (state :math:`w`, order :math:`m`)

.. math::

    A_k = G + (B_\zeta - L B_y) F M_2, \quad
    B_k = G L + A_{21} - L A_{11} + (B_\zeta - L B_y) F (M_1 + M_2 L), \quad
    C_k = F M_2, \quad D_k = F (M_1 + M_2 L).

By the separation principle the closed loop's eigenvalues are those of :math:`A + B_2 F` and of
:math:`G`, so it is stable whenever :math:`(A, B_2)` is stabilizable and :math:`(C_2, A)`
detectable (then :math:`(A_{12}, A_{22})` is detectable). :math:`F` is the LQR gain of the
plant's cost (:math:`Q = C_1^\top C_1`, :math:`R = D_{12}^\top D_{12}`,
:math:`S = C_1^\top D_{12}`). :math:`L` is the stationary Kalman gain of the pair
:math:`(A_{22}, A_{12})` (the dual LQR): the process noise of :math:`\zeta` is the
:math:`\zeta` block of :math:`W = S B_0 B_0^\top S^\top`, and the observer's measurement
:math:`y_+ - A_{11} y - B_y u = A_{12}\zeta + \dots` carries the :math:`y` block of :math:`W`
and the measurement noise :math:`V = D_{20} D_{20}^\top` twice (at :math:`t` and
:math:`t + 1`), weighted by ``measurement_weight`` (1: as modelled; below 1: a faster observer
that trusts the measurement more). It is a start for :func:`advrob.tune`, not an optimal
reduced-order estimator (the noise correlations between the two equations are left out).
"""

from __future__ import annotations

import numpy as np

from ..controller import Controller
from ..errors import InvalidArgumentError
from ..plant import Plant

#: Relative regularization of the observer's weights: the Kalman DARE then has a stabilizing
#: solution whenever :math:`(A_{12}, A_{22})` is detectable, even if the noise misses a mode.
REGULARIZATION = 1e-9


def _lqr_gain(plant: Plant) -> np.ndarray:
    """:math:`F = -K` of the DARE with the plant's cost (positive feedback :math:`u = F x`)."""
    from ..riccati import dare

    c1, d12 = plant.C1, plant.D12
    return -dare(plant.A, plant.B2, c1.T @ c1, d12.T @ d12, c1.T @ d12).gain


def _coordinates(c2: np.ndarray) -> np.ndarray:
    """``S = [C2; T]`` with ``T`` an orthonormal basis of the null space of ``C2`` (as rows)."""
    _, sv, vt = np.linalg.svd(c2)
    ny, nx = c2.shape
    if ny > nx or sv.min(initial=np.inf) <= nx * np.finfo(float).eps * sv.max(initial=0.0):
        raise InvalidArgumentError(f"argument `plant`: the reduced-order observer needs C2 of full row rank, "
                                   f"C2 has shape {c2.shape} and singular values {sv.tolist()}",
                                   {"argument": "plant"})
    return np.vstack([c2, vt[ny:]])


def reduced_observer(plant: Plant, measurement_weight: float = 1.0) -> Controller:
    r"""The compensator of order :math:`n_x - n_y`: LQR gain on a reduced-order observer.

    The equations are in the module's documentation (:mod:`advrob.tuning.observer`); the closed
    loop's eigenvalues are those of :math:`A + B_2 F` and of the observer's :math:`G`.

    Parameters
    ----------
    plant : Plant
        :math:`C_2` of full row rank; :math:`(A, B_2)` stabilizable, :math:`(C_2, A)` detectable.
    measurement_weight : float, default 1.0
        Factor on the measurement noise in the observer's Kalman weights (positive).

    Returns
    -------
    Controller
        Of order ``nx - ny`` (static when the state is measured).

    Raises
    ------
    InvalidArgumentError
        ``C2`` does not have full row rank (argument ``plant``), or ``measurement_weight`` is
        not positive and finite.
    NoSolutionError
        The LQR or the observer's Riccati equation has no verified stabilizing solution
        (not stabilizable or not detectable).

    Examples
    --------
    >>> import numpy as np
    >>> import advrob
    >>> plant = advrob.examples.integrator("output_feedback", rho=0.5)
    >>> k = reduced_observer(plant)
    >>> k.order, bool(max(abs(np.linalg.eigvals(advrob.closed_loop(plant, k).A))) < 1)
    (1, True)
    """
    from ..riccati import dare

    if not (np.isfinite(measurement_weight) and measurement_weight > 0):
        raise InvalidArgumentError(f"argument `measurement_weight` must be positive and finite, got {measurement_weight}",
                                   {"argument": "measurement_weight"})
    f = _lqr_gain(plant)
    s = _coordinates(plant.C2)
    ny, nx = plant.C2.shape
    s_inv = np.linalg.inv(s)
    m1, m2 = s_inv[:, :ny], s_inv[:, ny:]
    if nx == ny:  # the state is measured: x = C2^{-1} y
        return Controller.static(f @ m1)
    a, b = s @ plant.A @ s_inv, s @ plant.B2
    a11, a12, a21, a22 = a[:ny, :ny], a[:ny, ny:], a[ny:, :ny], a[ny:, ny:]
    b_y, b_z = b[:ny], b[ny:]
    w = s @ plant.B0 @ plant.B0.T @ s.T
    v = plant.D20 @ plant.D20.T
    reg = REGULARIZATION * max(1.0, float(np.abs(w).max(initial=0.0)), float(np.abs(v).max(initial=0.0)))
    r = w[:ny, :ny] + measurement_weight * (v + a11 @ v @ a11.T) + reg * np.eye(ny)
    l_gain = dare(a22.T, a12.T, w[ny:, ny:] + reg * np.eye(nx - ny), r, w[ny:, :ny]).gain.T
    g = a22 - l_gain @ a12
    coupling = (b_z - l_gain @ b_y) @ f
    return Controller(g + coupling @ m2, g @ l_gain + a21 - l_gain @ a11 + coupling @ (m1 + m2 @ l_gain),
                      f @ m2, f @ (m1 + m2 @ l_gain))


__all__ = ["reduced_observer"]
