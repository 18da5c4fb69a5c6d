r"""The demo: a soft-constrained robust LQ game on the paper's integrator.

Plant :math:`x_{t+1} = A x_t + w_t + \delta_t + B_2 u_t` with :math:`A = [[1, \rho], [0, 1]]`,
:math:`B_2 = [0; 1]`, cost :math:`|x|^2 + u^2`, adversary :math:`\delta` penalized by
:math:`\gamma^2 |\delta|^2`. The game's Riccati equation (the paper's Lemma 1) is

.. math:: P = \mathrm{dare}(A, [I\ B_2], I, \mathrm{blkdiag}(-\gamma^2 I, 1)),

admissible when :math:`P \succeq 0` and :math:`\gamma^2 I - P \succ 0`.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

from ..errors import NoSolutionError
from ..riccati import dare


def integrator_game(rho: float, gamma: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The integrator game's ``(A, B, Q, R)`` with ``B = [B1 B2]``, ``R = blkdiag(-gamma^2 I, 1)``.

    Parameters
    ----------
    rho : float
        The integrator's coupling.
    gamma : float
        The adversary's penalty level.

    Returns
    -------
    A, B, Q, R : ndarray
        Shapes (2, 2), (2, 3), (2, 2), (3, 3).

    Raises
    ------
    None
        It only builds the matrices (:func:`advrob.dare` checks them).

    Examples
    --------
    >>> import advrob
    >>> from advrob.paper.demo import integrator_game
    >>> A, B, Q, R = integrator_game(0.5, 5.0)
    >>> B.shape, R.diagonal().tolist()
    ((2, 3), [-25.0, -25.0, 1.0])
    >>> sol = advrob.dare(A, B, Q, R, maximizer_inputs=2)   # Lemma 1's game, verified
    >>> bool(sol.spectral_radius < 1)
    True
    """
    A = np.array([[1.0, rho], [0.0, 1.0]])
    B = np.hstack([np.eye(2), np.array([[0.0], [1.0]])])
    R = np.diag([-(gamma**2), -(gamma**2), 1.0])
    return A, B, np.eye(2), R


def _solve_and_report(rho: float, gamma: float) -> bool:
    A, B, Q, R = integrator_game(rho, gamma)
    try:
        sol = dare(A, B, Q, R, maximizer_inputs=2)
    except NoSolutionError as err:
        print(f"gamma = {gamma:g}: refused, {type(err).__name__}: {err}")
        return False
    # Scoped print options: the demo must not change the caller's numpy settings.
    with np.printoptions(precision=6, suppress=True):
        print(f"gamma = {gamma:g}: verified solution")
        print("P =")
        print(sol.x)
        print(f"adversary gain E = -K[:2] =\n{-sol.gain[:2]}")
        print(f"control gain   F = -K[2:] =\n{-sol.gain[2:]}")
        print(
            f"closed-loop spectral radius {sol.spectral_radius:.6f}, relative residual "
            f"{sol.residual:.2e}, method {sol.method} ({sol.iterations} iterations, "
            f"{sol.refinement_steps} Newton steps)"
        )
        print(f"soft cost tr(M) with M = P + P (gamma^2 I - P)^-1 P: {_soft_cost(sol.x, gamma):.6f}")
    return True


def _soft_cost(P: np.ndarray, gamma: float) -> float:
    # Lemma 1 with B0 = B1 = I: tr(M B0 B0') = tr(P + P (gamma^2 I - P)^-1 P).
    M = P + P @ np.linalg.solve(gamma**2 * np.eye(len(P)) - P, P)
    return float(np.trace(M))


def run_demo(rho: float = 0.5, gamma: float = 5.0) -> int:
    r"""Solve the integrator game at ``gamma`` and at a level too low to be admissible.

    Parameters
    ----------
    rho : float, default 0.5
        The integrator's coupling.
    gamma : float, default 5
        The level solved first; the demo then shows the refusal at :math:`\gamma = 1`.

    Returns
    -------
    int
        The exit status: 0 when the game at ``gamma`` was solved, 1 when it was refused.

    Raises
    ------
    None
        A refused level is printed, not raised; the solver's argument errors (a non-finite
        ``rho``, say) propagate.

    Examples
    --------
    >>> from advrob.paper.demo import run_demo
    >>> status = run_demo()  # doctest: +ELLIPSIS
    advrob demo: robust LQ game on the integrator, rho = 0.5
    gamma = 5: verified solution
    ...
    gamma = 1: refused, NoSolutionError: ...
    >>> status
    0
    """
    print(f"advrob demo: robust LQ game on the integrator, rho = {rho:g}")
    ok = _solve_and_report(rho, gamma)
    print()
    _solve_and_report(rho, 1.0)
    return 0 if ok else 1


__all__ = ["integrator_game", "run_demo"]
