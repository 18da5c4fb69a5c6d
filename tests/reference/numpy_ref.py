"""Pure numpy/scipy reference implementation of adversarially robust LQ control.

This module is an independent, deliberately simple ("slow is fine") implementation of the
algorithms of *Performance-Robustness Tradeoffs in Adversarially Robust Control and
Estimation* (Lemma 1, Lemma 2 with Algorithm 1, Algorithm 2, Algorithm 3 / Theorem 2 and
the state prediction equations of Section 4).  It is written from the paper and from the
project's statement of its conventions and corrections, the theory page (``docs/theory.rst``);
where the two disagree, the theory page's corrected formulas are used and the spot is marked
with a ``theory page:`` comment.

Conventions (the theory page)
-----------------------------
Plant, discrete time, ``w ~ N(0, I)``, causal adversary ``d``::

    x+ = A x + B0 w + B1 d + B2 u
    z  = C1 x + D12 u          (Q = C1'C1, R = D12'D12)
    y  = C2 x + D20 w + D21 d

* ``dare(A, B, Q, R, S)`` is the stabilizing solution of
  ``X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')`` (R may be indefinite).
* ``dlyap(A, W)`` is the covariance form ``X = A X A' + W``.
* A controller ``u = Ck xk + Dk y``, ``xk+ = Ak xk + Bk y``; a static gain has no state.
* For state prediction the "plant" has ``B2 = I``, ``C1 = I``, ``D12 = 0``, the "state" is the
  prediction error ``e`` and the "controller" is the static gain ``u = L e_y``.

Every Riccati / Lyapunov solve verifies its answer (residual, stability, and for games
admissibility) and raises ``ValueError`` instead of returning an unverified matrix.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Callable, NamedTuple, Optional

import numpy as np
import scipy.linalg as sla
import scipy.optimize as sopt

__all__ = [
    "dare", "dlyap", "spectral_radius",
    "Plant", "Controller", "ClosedLoop",
    "integrator_state_feedback", "integrator_state_prediction", "integrator_output_feedback",
    "closed_loop", "nominal_cost", "soft_cost_and_power", "adversarial_cost",
    "Lemma1Result", "lemma1", "lqr", "kalman_predictor_gain", "lqg",
    "PredictorResult", "robust_state_predictor",
    "OutputFeedbackResult", "output_feedback_controller",
    "AdvControlResult", "adv_control", "nominal_controller", "GameSolution", "ACResult",
    "hinf_norm",
]


# --------------------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------------------

def _m(X) -> np.ndarray:
    """Return X as a 2-D float array (scalars become 1x1)."""
    X = np.asarray(X, dtype=float)
    if X.ndim == 0:
        X = X.reshape(1, 1)
    elif X.ndim == 1:
        X = X.reshape(-1, 1)
    return X


def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + X.T)


def spectral_radius(A) -> float:
    """Spectral radius ``rho(A) = max |eig(A)|`` (0 for an empty matrix)."""
    A = _m(A)
    if A.size == 0:
        return 0.0
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def _min_eig(X: np.ndarray) -> float:
    if X.size == 0:
        return np.inf
    return float(np.min(np.linalg.eigvalsh(_sym(X))))


def _is_psd(X: np.ndarray, rtol: float = 1e-9) -> bool:
    scale = max(1.0, float(np.linalg.norm(X, 2))) if X.size else 1.0
    return _min_eig(X) >= -rtol * scale


def _is_pd(X: np.ndarray, rtol: float = 1e-12) -> bool:
    scale = max(1.0, float(np.linalg.norm(X, 2))) if X.size else 1.0
    return _min_eig(X) > rtol * scale


# --------------------------------------------------------------------------------------
# Riccati and Lyapunov equations
# --------------------------------------------------------------------------------------

def _dare_gain(X, A, B, R, S):
    return np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A + S.T)


def _dare_residual(X, A, B, Q, R, S):
    G = A.T @ X @ B + S
    return Q + A.T @ X @ A - G @ np.linalg.solve(B.T @ X @ B + R, G.T) - X


def _dare_check(X, A, B, Q, R, S, rtol):
    """Return (ok, relative residual, rho(A - B K)) for a candidate X."""
    if X is None or not np.all(np.isfinite(X)):
        return False, np.inf, np.inf
    H = B.T @ X @ B + R
    if H.size and np.linalg.cond(H) > 1e13:
        return False, np.inf, np.inf
    res = _dare_residual(X, A, B, Q, R, S)
    scale = max(1.0, np.linalg.norm(X), np.linalg.norm(Q), np.linalg.norm(A.T @ X @ A))
    rel = float(np.linalg.norm(res) / scale)
    rho = spectral_radius(A - B @ _dare_gain(X, A, B, R, S))
    return (rel <= rtol and rho < 1.0), rel, rho


def _dare_newton(X0, A, B, Q, R, S, maxit=60):
    """Newton (Hewer/Kleinman) iteration on the generalized DARE from X0.

    With ``K = (B'XB + R)^-1 (B'XA + S')`` and ``Ak = A - B K`` the Newton step solves
    ``X+ = Ak' X+ Ak + Q - S K - K'S' + K'R K``.  Returns the best iterate or None.
    """
    X = _sym(X0)
    best, best_res = None, np.inf
    for _ in range(maxit):
        try:
            K = _dare_gain(X, A, B, R, S)
        except np.linalg.LinAlgError:
            break
        Ak = A - B @ K
        if spectral_radius(Ak) >= 1.0:
            break
        Qk = Q - S @ K - K.T @ S.T + K.T @ R @ K
        Xn = _sym(sla.solve_discrete_lyapunov(Ak.T, Qk))
        if not np.all(np.isfinite(Xn)):
            break
        try:
            r = np.linalg.norm(_dare_residual(Xn, A, B, Q, R, S))
        except np.linalg.LinAlgError:
            break
        if r < best_res:
            best, best_res = Xn, r
        step = np.linalg.norm(Xn - X)
        X = Xn
        if step <= 1e-15 * max(1.0, np.linalg.norm(Xn)):
            break
    return best


def _dare_sda(A, B, Q, R, S, maxit=200):
    """Structure-preserving doubling for the DARE (needs R invertible).

    Removing the cross term, ``A0 = A - B R^-1 S'``, ``H0 = Q - S R^-1 S'``, ``G0 = B R^-1 B'``,
    the iteration ``W = I + Gk Hk``, ``A+ = Ak W^-1 Ak``, ``G+ = Gk + Ak W^-1 Gk Ak'``,
    ``H+ = Hk + Ak' Hk W^-1 Ak`` converges to the stabilizing X when it exists.
    """
    n = A.shape[0]
    try:
        RiS = np.linalg.solve(R, S.T)
        RiB = np.linalg.solve(R, B.T)
    except np.linalg.LinAlgError:
        return None
    Ak = A - B @ RiS
    H = _sym(Q - S @ RiS)
    G = _sym(B @ RiB)
    I = np.eye(n)
    for _ in range(maxit):
        W = I + G @ H
        try:
            WiA = np.linalg.solve(W, Ak)
            WiG = np.linalg.solve(W, G)
        except np.linalg.LinAlgError:
            return None
        Hn = _sym(H + Ak.T @ H @ WiA)
        G = _sym(G + Ak @ WiG @ Ak.T)
        Ak = Ak @ WiA
        if not np.all(np.isfinite(Hn)):
            return None
        done = np.linalg.norm(Hn - H) <= 1e-14 * max(1.0, np.linalg.norm(Hn))
        H = Hn
        if done:
            break
    return H


def dare(A, B, Q, R, S=None, rtol: float = 1e-9) -> np.ndarray:
    r"""Stabilizing solution of the generalized discrete algebraic Riccati equation.

    Solves

    .. math::  X = Q + A^\top X A - (A^\top X B + S)(B^\top X B + R)^{-1}(B^\top X A + S^\top)

    for the *stabilizing* solution, i.e. :math:`\rho(A - BK) < 1` with
    :math:`K = (B^\top X B + R)^{-1}(B^\top X A + S^\top)`.  ``R`` is symmetric and may be
    indefinite (game equations, e.g. ``R = blkdiag(-gamma^2 I, R)``).

    scipy's ``solve_discrete_are`` is tried first; its answer is accepted only if its
    relative residual is at most ``rtol`` and ``A - B K`` is Schur.  Otherwise it is refined
    by Newton (Hewer) iteration, and if that fails a structure-preserving doubling iteration
    (plus Newton polish) is tried.  The stabilizing solution is unique, so any candidate
    that passes both checks is *the* answer.  Game admissibility (inertia of
    ``B'XB + R``, ``X >= 0``) is not checked here; callers check it.

    Parameters
    ----------
    A, B, Q, R : array_like
        ``n x n``, ``n x m``, ``n x n`` symmetric, ``m x m`` symmetric.
    S : array_like, optional
        ``n x m`` cross term (default 0).
    rtol : float
        Accepted relative residual ``||res||_F / max(1, ||X||, ||Q||, ||A'XA||)``.

    Returns
    -------
    X : ndarray
        Symmetric stabilizing solution.

    Raises
    ------
    ValueError
        If no verified stabilizing solution is found.
    """
    A, B, Q, R = _m(A), _m(B), _sym(_m(Q)), _sym(_m(R))
    n, m = B.shape
    S = np.zeros((n, m)) if S is None else _m(S)
    candidates = []
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            X = _sym(sla.solve_discrete_are(A, B, Q, R, s=S))
        candidates.append(X)
    except (np.linalg.LinAlgError, ValueError):
        X = None
    if X is not None:
        ok, rel, _ = _dare_check(X, A, B, Q, R, S, rtol)
        if ok and rel <= 1e-12:
            return X
        Xn = _dare_newton(X, A, B, Q, R, S)
        if Xn is not None:
            candidates.append(Xn)
    try:
        Xd = _dare_sda(A, B, Q, R, S)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        Xd = None
    if Xd is not None:
        candidates.append(Xd)
        Xn = _dare_newton(Xd, A, B, Q, R, S)
        if Xn is not None:
            candidates.append(Xn)
    best, best_rel = None, np.inf
    for C in candidates:
        ok, rel, _ = _dare_check(C, A, B, Q, R, S, rtol)
        if ok and rel < best_rel:
            best, best_rel = C, rel
    if best is None:
        raise ValueError("dare: no verified stabilizing solution (residual or stability check failed)")
    return best


def dlyap(A, W) -> np.ndarray:
    r"""Covariance-form discrete Lyapunov equation :math:`X = A X A^\top + W`.

    Uses ``scipy.linalg.solve_discrete_lyapunov(A, W)``.  There is no stationary covariance
    when :math:`\rho(A) \ge 1` (scipy would silently return nonsense, e.g. ``-0.8 I`` for
    ``A = 1.5 I, W = I``), so that case raises.

    Raises
    ------
    ValueError
        If :math:`\rho(A) \ge 1` or the solution is not finite.
    """
    A, W = _m(A), _m(W)
    if A.size == 0:
        return np.zeros((0, 0))
    rho = spectral_radius(A)
    if not rho < 1.0:
        raise ValueError(f"dlyap: spectral radius {rho:.6g} >= 1, no stationary solution")
    X = _sym(sla.solve_discrete_lyapunov(A, W))
    if not np.all(np.isfinite(X)):
        raise ValueError("dlyap: non-finite solution")
    return X


# --------------------------------------------------------------------------------------
# plants, controllers, closed loops
# --------------------------------------------------------------------------------------

@dataclass
class Plant:
    r"""Generalized plant.

    .. math::
        x_{t+1} = A x_t + B_0 w_t + B_1 d_t + B_2 u_t,\quad
        z_t = C_1 x_t + D_{12} u_t,\quad
        y_t = C_2 x_t + D_{20} w_t + D_{21} d_t.
    """
    A: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D12: np.ndarray
    C2: np.ndarray
    D20: np.ndarray
    D21: np.ndarray

    def __post_init__(self):
        for k in ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21"):
            setattr(self, k, _m(getattr(self, k)))

    @property
    def Q(self):
        """``Q = C1'C1``."""
        return self.C1.T @ self.C1

    @property
    def R(self):
        """``R = D12'D12``."""
        return self.D12.T @ self.D12

    @property
    def n(self):
        return self.A.shape[0]

    @property
    def nu(self):
        return self.B2.shape[1]

    @property
    def ny(self):
        return self.C2.shape[0]

    @property
    def nd(self):
        return self.B1.shape[1]

    def replace(self, **kw) -> Plant:
        d = {k: getattr(self, k) for k in ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21")}
        d.update(kw)
        return Plant(**d)


def integrator_state_feedback(rho: float) -> Plant:
    r"""Integrator of the numerical experiments, state feedback.

    ``A = [[1, rho], [0, 1]]``, ``B0 = B1 = I2``, ``B2 = [0; 1]``, ``C1 = [I2; 0]``,
    ``D12 = [0; 0; 1]`` (``Q = I2``, ``R = 1``), ``C2 = I2``, ``D20 = D21 = 0``.
    """
    A = np.array([[1.0, rho], [0.0, 1.0]])
    return Plant(A=A, B0=np.eye(2), B1=np.eye(2), B2=np.array([[0.0], [1.0]]),
                 C1=np.vstack([np.eye(2), np.zeros((1, 2))]), D12=np.array([[0.0], [0.0], [1.0]]),
                 C2=np.eye(2), D20=np.zeros((2, 2)), D21=np.zeros((2, 2)))


def integrator_state_prediction(rho: float) -> Plant:
    r"""Integrator, state prediction (error system, the theory page's state prediction conventions).

    ``A = [[1, rho], [0, 1]]``, ``w, d`` 3-dimensional: ``B0 = B1 = [I2, 0]`` (2x3),
    ``C2 = [1, 0]``, ``D20 = D21 = [0, 0, 1]``; the prediction "plant" has ``B2 = I2``,
    ``C1 = I2``, ``D12 = 0`` (2x2) so ``z = e``.
    """
    A = np.array([[1.0, rho], [0.0, 1.0]])
    Bw = np.hstack([np.eye(2), np.zeros((2, 1))])
    Dw = np.array([[0.0, 0.0, 1.0]])
    return Plant(A=A, B0=Bw, B1=Bw.copy(), B2=np.eye(2), C1=np.eye(2), D12=np.zeros((2, 2)),
                 C2=np.array([[1.0, 0.0]]), D20=Dw, D21=Dw.copy())


def integrator_output_feedback(rho: float) -> Plant:
    r"""Integrator, output feedback.

    ``A = [[1, rho], [0, 1]]``, ``B0 = B1 = [I2, 0]``, ``B2 = [0; 1]``, ``C1 = [I2; 0]``,
    ``D12 = [0; 0; 1]``, ``C2 = [1, 0]``, ``D20 = D21 = [0, 0, 1]``.
    """
    A = np.array([[1.0, rho], [0.0, 1.0]])
    Bw = np.hstack([np.eye(2), np.zeros((2, 1))])
    Dw = np.array([[0.0, 0.0, 1.0]])
    return Plant(A=A, B0=Bw, B1=Bw.copy(), B2=np.array([[0.0], [1.0]]),
                 C1=np.vstack([np.eye(2), np.zeros((1, 2))]), D12=np.array([[0.0], [0.0], [1.0]]),
                 C2=np.array([[1.0, 0.0]]), D20=Dw, D21=Dw.copy())


@dataclass
class Controller:
    r"""LTI controller :math:`x^k_{t+1} = A_k x^k_t + B_k y_t`, :math:`u_t = C_k x^k_t + D_k y_t`.

    A static gain has ``Ak`` of shape (0, 0); build it with :meth:`static`.
    """
    Ak: np.ndarray
    Bk: np.ndarray
    Ck: np.ndarray
    Dk: np.ndarray

    @classmethod
    def static(cls, K) -> Controller:
        """Static gain ``u = K y`` (no controller state)."""
        K = _m(K)
        nu, ny = K.shape
        return cls(np.zeros((0, 0)), np.zeros((0, ny)), np.zeros((nu, 0)), K)

    @property
    def order(self):
        return self.Ak.shape[0]


class ClosedLoop(NamedTuple):
    r"""Closed loop from ``(w, d)`` to ``z``: ``x+ = Acl x + B0cl w + B1cl d``,
    ``z = Ccl x + D0cl w + D1cl d``."""
    Acl: np.ndarray
    B0cl: np.ndarray
    B1cl: np.ndarray
    Ccl: np.ndarray
    D0cl: np.ndarray
    D1cl: np.ndarray


def closed_loop(plant: Plant, ctrl) -> ClosedLoop:
    r"""Lower LFT of the plant with an LTI controller (or a static gain matrix).

    With ``u = Ck xk + Dk y`` and ``xk+ = Ak xk + Bk y``, on the state ``(x, xk)``:

    .. math::
        A_{cl} = \begin{bmatrix} A + B_2 D_k C_2 & B_2 C_k \\ B_k C_2 & A_k \end{bmatrix},\;
        B_{i,cl} = \begin{bmatrix} B_i + B_2 D_k D_{2i} \\ B_k D_{2i} \end{bmatrix},\;
        C_{cl} = [C_1 + D_{12} D_k C_2,\; D_{12} C_k],\;
        D_{i,cl} = D_{12} D_k D_{2i},

    for ``i = 0`` (noise) and ``i = 1`` (adversary; ``D_{21}``).  For a state-prediction plant
    (``B2 = I``, ``C1 = I``, ``D12 = 0``) and a static gain ``L`` this is exactly the theory page's
    error system ``e+ = (A + L C2) e + (B0 + L D20) w + (B1 + L D21) d``, ``z = e``.
    """
    if not isinstance(ctrl, Controller):
        ctrl = Controller.static(ctrl)
    P = plant
    Ak, Bk, Ck, Dk = ctrl.Ak, ctrl.Bk, ctrl.Ck, ctrl.Dk
    Acl = np.block([[P.A + P.B2 @ Dk @ P.C2, P.B2 @ Ck], [Bk @ P.C2, Ak]])
    B0cl = np.vstack([P.B0 + P.B2 @ Dk @ P.D20, Bk @ P.D20])
    B1cl = np.vstack([P.B1 + P.B2 @ Dk @ P.D21, Bk @ P.D21])
    Ccl = np.hstack([P.C1 + P.D12 @ Dk @ P.C2, P.D12 @ Ck])
    D0cl = P.D12 @ Dk @ P.D20
    D1cl = P.D12 @ Dk @ P.D21
    return ClosedLoop(Acl, B0cl, B1cl, Ccl, D0cl, D1cl)


# --------------------------------------------------------------------------------------
# evaluation of a closed loop: nominal, soft and hard adversarial costs
# --------------------------------------------------------------------------------------

def nominal_cost(cl) -> float:
    r"""Nominal cost (``d = 0``) of a closed loop.

    .. math::  NC = \mathrm{tr}(C_{cl}\Sigma C_{cl}^\top + D_{0,cl} D_{0,cl}^\top),\quad
               \Sigma = A_{cl}\Sigma A_{cl}^\top + B_{0,cl}B_{0,cl}^\top.

    Raises ``ValueError`` if the closed loop is not Schur stable.
    """
    Acl, B0, _, C, D0, _ = cl
    Sigma = dlyap(Acl, B0 @ B0.T)
    return float(np.trace(C @ Sigma @ C.T + D0 @ D0.T))


@dataclass
class GameSolution:
    """Everything computed by the soft-constrained evaluation at one gamma."""
    P: np.ndarray
    Phi: np.ndarray
    Gx: np.ndarray
    Gw: np.ndarray
    Sigma: np.ndarray
    J: float
    power: float


def _game(cl, gamma: float) -> GameSolution:
    """Soft-constrained evaluation (see :func:`soft_cost_and_power`)."""
    Acl, B0, B1, C, D0, D1 = (_m(X) for X in cl)
    g2 = float(gamma) ** 2
    nd = B1.shape[1]
    if spectral_radius(Acl) >= 1.0:
        raise ValueError("not admissible: closed loop unstable")
    try:
        P = dare(Acl, B1, C.T @ C, D1.T @ D1 - g2 * np.eye(nd), C.T @ D1)
    except ValueError as exc:
        raise ValueError(f"not admissible at gamma={gamma}: {exc}") from None
    if not _is_psd(P):
        raise ValueError(f"not admissible at gamma={gamma}: P not >= 0")
    # theory page: Phi includes D1cl'D1cl (the paper's Algorithm 3 omits it).
    Phi = _sym(g2 * np.eye(nd) - D1.T @ D1 - B1.T @ P @ B1)
    if not _is_pd(Phi):
        raise ValueError(f"not admissible at gamma={gamma}: Phi not > 0")
    Gx = D1.T @ C + B1.T @ P @ Acl
    Gw = D1.T @ D0 + B1.T @ P @ B0
    PhiGx = np.linalg.solve(Phi, Gx)
    PhiGw = np.linalg.solve(Phi, Gw)
    Aadv = Acl + B1 @ PhiGx
    if spectral_radius(Aadv) >= 1.0:
        raise ValueError(f"not admissible at gamma={gamma}: closed loop under the adversary unstable")
    Badv = B0 + B1 @ PhiGw
    Sigma = dlyap(Aadv, Badv @ Badv.T)
    J = float(np.trace(D0.T @ D0 + B0.T @ P @ B0 + Gw.T @ PhiGw))
    power = float(np.trace(PhiGw.T @ PhiGw) + np.trace(PhiGx.T @ PhiGx @ Sigma))
    return GameSolution(P, Phi, Gx, Gw, Sigma, J, power)


def soft_cost_and_power(cl, gamma: float, return_details: bool = False):
    r"""Soft-constrained cost and worst-case adversary power (Algorithm 3, corrected).

    .. math::
        P &= \mathrm{dare}(A_{cl}, B_{1,cl}, C_{cl}^\top C_{cl},
              D_{1,cl}^\top D_{1,cl} - \gamma^2 I, C_{cl}^\top D_{1,cl}) \\
        \Phi &= \gamma^2 I - D_{1,cl}^\top D_{1,cl} - B_{1,cl}^\top P B_{1,cl} \\
        \Gamma_x &= D_{1,cl}^\top C_{cl} + B_{1,cl}^\top P A_{cl},\quad
        \Gamma_w = D_{1,cl}^\top D_{0,cl} + B_{1,cl}^\top P B_{0,cl} \\
        d_t &= \Phi^{-1}(\Gamma_x x_t + \Gamma_w w_t) \\
        \Sigma &= \mathrm{dlyap}(A_{cl} + B_{1,cl}\Phi^{-1}\Gamma_x,
                  (B_{0,cl} + B_{1,cl}\Phi^{-1}\Gamma_w)(\cdot)^\top) \\
        J &= \mathrm{tr}(D_{0,cl}^\top D_{0,cl} + B_{0,cl}^\top P B_{0,cl}
              + \Gamma_w^\top \Phi^{-1}\Gamma_w) \\
        \mathrm{power} &= \mathrm{tr}(\Gamma_w^\top\Phi^{-2}\Gamma_w)
              + \mathrm{tr}(\Gamma_x^\top\Phi^{-2}\Gamma_x\Sigma)

    (theory page: ``Phi`` includes ``D1cl'D1cl``, which the paper's Algorithm 3 omits.)

    Parameters
    ----------
    cl : ClosedLoop or 6-tuple ``(Acl, B0cl, B1cl, Ccl, D0cl, D1cl)``
    gamma : float
    return_details : bool
        Also return the :class:`GameSolution`.

    Returns
    -------
    J, power : float
        (and the GameSolution if requested)

    Raises
    ------
    ValueError
        If not admissible: closed loop unstable, no stabilizing ``P``, ``P`` not ``>= 0``,
        ``Phi`` not ``> 0``, or the closed loop under the adversary unstable.
    """
    g = _game(cl, gamma)
    if return_details:
        return g.J, g.power, g
    return g.J, g.power


def _gamma_search(ev, eps, g_start, rtol):
    r"""Find gamma with ``power(gamma) = eps`` (power decreasing in gamma).

    ``ev(g)`` returns None (inadmissible / infeasible) or a tuple whose first entry is the
    power.  Bracket: double from ``g_start`` until admissible with ``power < eps``, then
    halve until inadmissible or ``power >= eps``.  Then bisection (infeasible or
    ``power >= eps`` moves the lower end up, else the upper end down), switching to Brent's
    method (bisection-safeguarded; same root, fewer evaluations) as soon as both ends are
    admissible.  Returns ``(gamma, ev(gamma), boundary)``, where ``boundary`` means the lower
    end stayed inadmissible: power < eps down to the smallest admissible gamma.
    """
    memo = {}

    def E(g):
        if g not in memo:
            memo[g] = ev(g)
        return memo[g]

    g_hi = float(g_start)
    k = 0
    while E(g_hi) is None or E(g_hi)[0] >= eps:
        g_hi *= 2.0
        k += 1
        if k > 80:
            raise ValueError("no admissible gamma with power < eps found")
    g_lo = g_hi / 2.0
    while E(g_lo) is not None and E(g_lo)[0] < eps:
        g_hi, g_lo = g_lo, g_lo / 2.0
        if g_lo < 1e-12:
            return g_hi, E(g_hi), True  # power < eps for every gamma: the adversary is inert
    lo_inadm = E(g_lo) is None
    while lo_inadm and g_hi - g_lo > rtol * g_hi:
        g = 0.5 * (g_lo + g_hi)
        r = E(g)
        if r is None:
            g_lo = g
        elif r[0] >= eps:
            g_lo, lo_inadm = g, False
        else:
            g_hi = g
    if not lo_inadm and g_hi - g_lo > rtol * g_hi:
        def h(g):
            return 1.0 if E(g) is None else E(g)[0] - eps

        g_root = sopt.brentq(h, g_lo, g_hi, xtol=rtol * g_lo, rtol=4 * np.finfo(float).eps)
        if E(g_root) is not None:
            g_hi = g_root
    return g_hi, E(g_hi), bool(lo_inadm)


@dataclass
class ACResult:
    """Result of :func:`adversarial_cost` with ``return_info=True``."""
    value: float
    gamma: float
    power: float
    J: float
    boundary: bool  # minimum at the smallest admissible gamma with power < eps there


def adversarial_cost(cl, eps: float, return_info: bool = False, rtol: float = 1e-12):
    r"""Hard-constrained adversarial cost of a closed loop.

    .. math::  AC_\varepsilon = \min_\gamma\; J(\gamma) + \gamma^2\varepsilon,

    attained where :math:`\mathrm{power}(\gamma) = \varepsilon` (``dJ/d(gamma^2) = -power``
    and power decreases in gamma), found by bisection on gamma.  If the power stays below
    ``eps`` all the way down to the smallest admissible gamma, the minimum sits at that
    boundary (theory page, Algorithm 3); it is then returned with ``boundary=True``.  ``eps = 0`` gives
    ``NC``.  Inadmissible gammas count as "too small".

    Returns
    -------
    float, or :class:`ACResult` if ``return_info``.
    """
    eps = float(eps)
    if eps < 0:
        raise ValueError("eps must be >= 0")
    if eps == 0.0:
        nc = nominal_cost(cl)
        return ACResult(nc, np.inf, 0.0, nc, False) if return_info else nc
    nominal_cost(cl)  # raises when the closed loop is unstable

    def ev(g):
        try:
            J, p = soft_cost_and_power(cl, g)
            return p, J
        except ValueError:
            return None

    g, (p, J), boundary = _gamma_search(ev, eps, 1.0, rtol)
    value = J + g ** 2 * eps
    res = ACResult(value, g, p, J, boundary)
    return res if return_info else value


def hinf_norm(cl, npts: int = 2000) -> float:
    r"""H-infinity norm of the adversary channel ``d -> z`` of a closed loop.

    .. math::  \|G_{dz}\|_\infty = \max_{\omega\in[0,\pi]}
               \sigma_{\max}\big(C_{cl}(e^{j\omega}I - A_{cl})^{-1}B_{1,cl} + D_{1,cl}\big)

    by a frequency grid of ``npts`` points refined with a bounded scalar search around the
    best grid point.  Returns ``inf`` if ``Acl`` is not Schur.  (For a stable closed loop the
    soft-constrained evaluation is admissible exactly when ``gamma`` exceeds this norm.)
    """
    Acl, _, B1, C, _, D1 = (_m(X) for X in cl)
    n = Acl.shape[0]
    if n == 0:
        return float(np.linalg.norm(D1, 2)) if D1.size else 0.0
    if spectral_radius(Acl) >= 1.0:
        return np.inf

    def sv(om):
        om = np.atleast_1d(om)
        Z = np.exp(1j * om)[:, None, None] * np.eye(n)[None] - Acl[None]
        G = C[None] @ np.linalg.solve(Z, np.broadcast_to(B1, (om.size,) + B1.shape)) + D1[None]
        return np.linalg.svd(G, compute_uv=False)[:, 0]

    om = np.linspace(0.0, np.pi, npts)
    s = sv(om)
    i = int(np.argmax(s))
    best = float(s[i])
    lo, hi = om[max(i - 1, 0)], om[min(i + 1, npts - 1)]
    r = sopt.minimize_scalar(lambda w: -float(sv(w)[0]), bounds=(lo, hi), method="bounded",
                             options={"xatol": 1e-12})
    return max(best, -float(r.fun))


# --------------------------------------------------------------------------------------
# nominal designs
# --------------------------------------------------------------------------------------

def lqr(A, B, Q, R):
    r"""LQR gain for ``u = F x``.

    .. math:: P_\star = \mathrm{dare}(A, B, Q, R),\quad
              F_\star = -(R + B^\top P_\star B)^{-1} B^\top P_\star A.

    Returns
    -------
    F, P : ndarray
    """
    A, B, Q, R = _m(A), _m(B), _m(Q), _m(R)
    P = dare(A, B, Q, R)
    F = -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return F, P


def kalman_predictor_gain(A, C2, B0, D20):
    r"""Kalman one-step predictor gain (the theory page's state prediction paragraph).

    .. math::
        \Sigma_\star = \mathrm{dare}(A^\top, C_2^\top, B_0B_0^\top, D_{20}D_{20}^\top, B_0D_{20}^\top),\quad
        L_\star = -(A\Sigma_\star C_2^\top + B_0D_{20}^\top)(C_2\Sigma_\star C_2^\top + D_{20}D_{20}^\top)^{-1},

    for the error system ``e+ = (A + L C2) e + (B0 + L D20) w``.

    Returns
    -------
    L, Sigma : ndarray
    """
    A, C2, B0, D20 = _m(A), _m(C2), _m(B0), _m(D20)
    V = D20 @ D20.T
    S = B0 @ D20.T
    Sigma = dare(A.T, C2.T, B0 @ B0.T, V, S)
    L = -np.linalg.solve((C2 @ Sigma @ C2.T + V).T, (A @ Sigma @ C2.T + S).T).T
    return L, Sigma


def lqg(plant: Plant) -> Controller:
    r"""LQG controller in the paper's current-estimate form (Section 2).

    .. math::
        \hat x_{t+1} &= (A + B_2F_\star)(I - L_\star C_2)\hat x_t + (A + B_2F_\star)L_\star y_t \\
        u_t &= F_\star(I - L_\star C_2)\hat x_t + F_\star L_\star y_t

    with :math:`F_\star` from :func:`lqr` and the *current-estimate* gain
    :math:`L_\star = \Sigma_\star C_2^\top(C_2\Sigma_\star C_2^\top + D_{20}D_{20}^\top)^{-1}`,
    :math:`\Sigma_\star = \mathrm{dare}(A^\top, C_2^\top, B_0B_0^\top, D_{20}D_{20}^\top)`
    (note: positive sign, unlike the predictor gain of :func:`kalman_predictor_gain`; the
    form assumes ``B0 D20' = 0``).  Its nominal cost is
    ``tr(B0'P B0) + tr(F'(R + B2'P B2)F Sigma_f)``, ``Sigma_f = (I - L C2) Sigma``.
    """
    P_ = plant
    F, _ = lqr(P_.A, P_.B2, P_.Q, P_.R)
    V = P_.D20 @ P_.D20.T
    Sigma = dare(P_.A.T, P_.C2.T, P_.B0 @ P_.B0.T, V, P_.B0 @ P_.D20.T)
    Lc = np.linalg.solve((P_.C2 @ Sigma @ P_.C2.T + V).T, (Sigma @ P_.C2.T).T).T
    I = np.eye(P_.n)
    AF = P_.A + P_.B2 @ F
    return Controller(Ak=AF @ (I - Lc @ P_.C2), Bk=AF @ Lc, Ck=F @ (I - Lc @ P_.C2), Dk=F @ Lc)


# --------------------------------------------------------------------------------------
# Lemma 1: state feedback
# --------------------------------------------------------------------------------------

@dataclass
class Lemma1Result:
    """Output of :func:`lemma1`."""
    P: np.ndarray
    E: np.ndarray
    F: np.ndarray
    Delta: np.ndarray
    M: np.ndarray
    Psi: np.ndarray
    cost: float


def lemma1(A, B0, B1, B2, Q, R, gamma: float) -> Lemma1Result:
    r"""Soft-constrained adversarially robust state feedback (Lemma 1).

    .. math::
        P &= \mathrm{dare}(A, [B_1\; B_2], Q, \mathrm{blkdiag}(-\gamma^2 I, R)) \\
        \Psi &= [B_1\; B_2]^\top P [B_1\; B_2] + \mathrm{blkdiag}(-\gamma^2 I, R) \\
        \begin{bmatrix}E\\F\end{bmatrix} &= -\Psi^{-1}[B_1\; B_2]^\top P A \\
        \Delta &= (\gamma^2 I - B_1^\top P B_1)^{-1} B_1^\top P B_0 \\
        M &= P + P B_1(\gamma^2 I - B_1^\top P B_1)^{-1} B_1^\top P,\qquad
        J = \mathrm{tr}(M B_0 B_0^\top)

    Controller ``u = F x``; worst adversary ``d = E x + Delta w``.  (theory page: the minus sign
    in ``[E; F]``, which the paper's appendix drops.)

    Raises
    ------
    ValueError
        If not admissible: no stabilizing ``P``, ``P`` not ``>= 0``,
        ``gamma^2 I - B1'PB1`` not ``> 0``, or ``A + B2 F`` not Schur.
    """
    A, B0, B1, B2, Q, R = (_m(X) for X in (A, B0, B1, B2, Q, R))
    nd = B1.shape[1]
    g2 = float(gamma) ** 2
    Bc = np.hstack([B1, B2])
    Rc = sla.block_diag(-g2 * np.eye(nd), R)
    try:
        P = dare(A, Bc, Q, Rc)
    except ValueError as exc:
        raise ValueError(f"lemma1 not admissible at gamma={gamma}: {exc}") from None
    if not _is_psd(P):
        raise ValueError(f"lemma1 not admissible at gamma={gamma}: P not >= 0")
    Phi = _sym(g2 * np.eye(nd) - B1.T @ P @ B1)
    if not _is_pd(Phi):
        raise ValueError(f"lemma1 not admissible at gamma={gamma}: gamma^2 I - B1'PB1 not > 0")
    Psi = _sym(Bc.T @ P @ Bc + Rc)
    EF = -np.linalg.solve(Psi, Bc.T @ P @ A)
    E, F = EF[:nd], EF[nd:]
    if spectral_radius(A + B2 @ F) >= 1.0:
        raise ValueError(f"lemma1 not admissible at gamma={gamma}: A + B2 F not Schur")
    Delta = np.linalg.solve(Phi, B1.T @ P @ B0)
    M = _sym(P + P @ B1 @ np.linalg.solve(Phi, B1.T @ P))
    return Lemma1Result(P, E, F, Delta, M, Psi, float(np.trace(M @ B0 @ B0.T)))


# --------------------------------------------------------------------------------------
# full-control problem (shared by the state predictor and Lemma 2), Algorithm 1
# --------------------------------------------------------------------------------------

@dataclass
class _FC:
    """Full-control problem ``x+ = A x + B0 w + B1 r + L y``, ``v = C1 x + D11 r + N y``,
    ``y = C2 x + D20 w + D21 r`` with gains ``K = [L; N]`` (``N = 0`` if not free_N)."""
    A: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    C1: np.ndarray
    D11: np.ndarray
    C2: np.ndarray
    D20: np.ndarray
    D21: np.ndarray
    free_N: bool

    @property
    def n(self):
        return self.A.shape[0]

    @property
    def nz(self):
        return self.C1.shape[0]

    @property
    def ny(self):
        return self.C2.shape[0]

    @property
    def nK(self):
        return self.n + (self.nz if self.free_N else 0)

    def full_K(self, K):
        """Stack ``[L; N]`` with ``N = 0`` when N is not free."""
        if self.free_N:
            return K
        return np.vstack([K, np.zeros((self.nz, self.ny))])

    def closed_loop(self, K) -> ClosedLoop:
        r"""Tilde system: ``At = A + L C2``, ``B0t = B0 + L D20``, ``B1t = B1 + L D21``,
        ``C1t = C1 + N C2``, ``D10t = N D20``, ``D11t = D11 + N D21``."""
        Kf = self.full_K(K)
        L, N = Kf[:self.n], Kf[self.n:]
        return ClosedLoop(self.A + L @ self.C2, self.B0 + L @ self.D20, self.B1 + L @ self.D21,
                          self.C1 + N @ self.C2, N @ self.D20, self.D11 + N @ self.D21)

    def kalman(self):
        r"""Kalman gains (with cross term ``S = B0 D20'``):
        ``Sk = dare(A', C2', B0B0', D20D20', B0D20')``,
        ``[L; N] = -([A; C1] Sk C2' + [B0; 0] D20')(C2 Sk C2' + D20D20')^-1``."""
        V = self.D20 @ self.D20.T
        Sk = dare(self.A.T, self.C2.T, self.B0 @ self.B0.T, V, self.B0 @ self.D20.T)
        Acal = np.vstack([self.A, self.C1])
        B0cal = np.vstack([self.B0, np.zeros((self.nz, self.B0.shape[1]))])
        rhs = Acal @ Sk @ self.C2.T + B0cal @ self.D20.T
        K = -np.linalg.solve((self.C2 @ Sk @ self.C2.T + V).T, rhs.T).T
        return K if self.free_N else K[:self.n]


def _fc_objective(fc: _FC, Kvec, Y, Sigma, g2):
    r"""The compact form (theory page, Lemma 2 and Algorithm 1) of the (L, N)-step objective and its gradient.

    ``Acal = [A; C1] + K C2``, ``B0cal = [B0; 0] + K D20``, ``B1cal = [B1; D11] + K D21``,
    ``Ycal = blkdiag(Y, I)``, ``Phi = g2 I - B1cal'Ycal B1cal``,
    ``M = Ycal + Ycal B1cal Phi^-1 B1cal'Ycal``, ``f = tr(M (Acal Sigma Acal' + B0cal B0cal'))``,
    ``df/dK = 2 Ycal (Abar Sigma Cbar' + Bbar Dbar')`` (envelope theorem).  Returns
    ``(inf, 0)`` outside the domain ``Phi > 0``.
    """
    K = fc.full_K(Kvec.reshape(fc.nK, fc.ny))
    nz = fc.nz
    Acal = np.vstack([fc.A, fc.C1]) + K @ fc.C2
    B0cal = np.vstack([fc.B0, np.zeros((nz, fc.B0.shape[1]))]) + K @ fc.D20
    B1cal = np.vstack([fc.B1, fc.D11]) + K @ fc.D21
    Ycal = sla.block_diag(Y, np.eye(nz))
    nd = B1cal.shape[1]
    Phi = _sym(g2 * np.eye(nd) - B1cal.T @ Ycal @ B1cal)
    if not _is_pd(Phi, 1e-13):
        return np.inf, np.zeros(Kvec.shape)
    Rx = np.linalg.solve(Phi, B1cal.T @ Ycal @ Acal)
    Rw = np.linalg.solve(Phi, B1cal.T @ Ycal @ B0cal)
    Abar = Acal + B1cal @ Rx
    Bbar = B0cal + B1cal @ Rw
    # f = sup over the adversary's reply = value at (Rx, Rw)
    f = (np.trace(Ycal @ (Abar @ Sigma @ Abar.T + Bbar @ Bbar.T))
         - g2 * np.trace(Rx @ Sigma @ Rx.T + Rw @ Rw.T))
    Cbar = fc.C2 + fc.D21 @ Rx
    Dbar = fc.D20 + fc.D21 @ Rw
    G = 2.0 * Ycal @ (Abar @ Sigma @ Cbar.T + Bbar @ Dbar.T)
    if not fc.free_N:
        G = G[:fc.n]
    return float(f), G.ravel()


def _fc_admissible(fc: _FC, K, g2) -> Optional[GameSolution]:
    try:
        return _game(fc.closed_loop(K), np.sqrt(g2))
    except ValueError:
        return None


@dataclass
class FCSolution:
    K: np.ndarray
    game: GameSolution
    iterations: int
    converged: bool


def _fc_alternate(fc: _FC, K0, g2, maxit=200, tol=1e-10, polish=True, newton=None) -> FCSolution:
    r"""Algorithm 1 on the full-control problem from an admissible start ``K0``.

    Repeat: ``Y = dare(At, B1t, C1t'C1t, D11t'D11t - g2 I, C1t'D11t)`` (fixed K);
    ``Sigma = dlyap(At + B1t Phi^-1 Gx, (B0t + B1t Phi^-1 Gw)(...)')`` (theory page: the paper
    prints ``B1t'`` in the second factor); ``K* = argmin f(K; Y, Sigma)`` by BFGS.

    Safeguard (not in the paper): the plain alternation ``K <- K*`` can fall into a 2-cycle
    (seen on the integrator predictor at gamma = 4: J alternates 16.93 / 17.80 while the
    minimum is 16.21).  ``f(.; Y(K), Sigma(K))`` is a convex model of the true soft cost
    ``J`` with the same gradient at ``K`` (envelope theorem), so ``K* - K`` is a descent
    direction of ``J``; the full step is taken when it does not increase ``J``, else it is
    halved until it does.  Fixed points are unchanged (``K* = K``).  Stops when
    ``||K* - K|| <= tol max(1, ||K||)``.  Near the feasibility boundary the (damped)
    alternation can converge slowly; if it has not converged after ``maxit`` rounds and
    ``polish`` is set, BFGS on the true ``J(K)`` (analytic gradient, same envelope formula)
    finishes the job and the fixed-point test ``K* = K`` is re-checked. A converged answer
    solved to full accuracy (``newton``, default: ``tol <= 1e-10``; continuation's loose
    intermediate solves skip it) gets :func:`_newton_polish`.
    """
    if newton is None:
        newton = tol <= 1e-10
    K = np.array(K0, dtype=float)
    game = _fc_admissible(fc, K, g2)
    if game is None:
        raise ValueError("full-control start not admissible")
    converged = False
    it = 0
    for it in range(1, maxit + 1):  # noqa: B007 -- `it` is reported after the loop
        Y, Sigma = game.P, game.Sigma

        def fun(k, Y=Y, Sigma=Sigma):
            return _fc_objective(fc, k, Y, Sigma, g2)

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = sopt.minimize(fun, K.ravel(), jac=True, method="BFGS",
                                options={"gtol": 1e-10, "maxiter": 2000})
        Kstar = res.x.reshape(K.shape)
        if not np.isfinite(res.fun) or res.fun > fun(K.ravel())[0]:
            Kstar = K
        d = Kstar - K
        if np.linalg.norm(d) <= tol * max(1.0, np.linalg.norm(K)):
            converged = True
            break
        t, accepted = 1.0, False
        Jtol = 1e-13 * max(1.0, abs(game.J))
        while t >= 2.0 ** -30:
            gt = _fc_admissible(fc, K + t * d, g2)
            if gt is not None and gt.J <= game.J + Jtol:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            break
        K, game = K + t * d, gt
    if not converged and polish:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = sopt.minimize(lambda k: _fc_true(fc, k, g2), K.ravel(), jac=True,
                                method="BFGS", options={"gtol": 1e-10, "maxiter": 5000})
        Kp = res.x.reshape(K.shape)
        gp = _fc_admissible(fc, Kp, g2)
        if gp is not None and gp.J <= game.J:
            K, game = Kp, gp
        Y, Sigma = game.P, game.Sigma
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = sopt.minimize(lambda k: _fc_objective(fc, k, Y, Sigma, g2), K.ravel(),
                                jac=True, method="BFGS", options={"gtol": 1e-10, "maxiter": 2000})
        converged = bool(np.linalg.norm(res.x - K.ravel()) <= 1e-7 * max(1.0, np.linalg.norm(K)))
    if converged and newton:
        K, game = _newton_polish(fc, K, game, g2)
    return FCSolution(K, game, it, converged)


def _newton_polish(fc: _FC, K, game, g2, steps: int = 4):
    """Newton steps on the true soft cost ``J(K)`` from a converged alternation.

    The alternation stops at ``||K* - K|| <= tol`` and its BFGS at a gradient tolerance that
    the line search does not always reach: on the integrator predictor at gamma = 6.54 the
    returned gain had ``||grad J|| = 1.1e-7``, which moves a cost that is not stationary in ``K``
    (the nominal cost) by 7.5e-10 relative. The Hessian is the central difference of the
    analytic gradient; a step is kept only while it shrinks the gradient and stays admissible.
    """
    k = np.asarray(K, dtype=float).ravel()
    grad = _fc_true(fc, k, g2)[1]
    for _ in range(steps):
        h = 1e-6 * max(1.0, np.linalg.norm(k))
        cols = [(_fc_true(fc, k + h * e, g2)[1] - _fc_true(fc, k - h * e, g2)[1]) / (2 * h)
                for e in np.eye(k.size)]
        H = np.column_stack(cols)
        try:
            k_new = k - np.linalg.solve(0.5 * (H + H.T), grad)
        except np.linalg.LinAlgError:
            break
        J_new, grad_new = _fc_true(fc, k_new, g2)
        if not np.isfinite(J_new) or np.linalg.norm(grad_new) >= np.linalg.norm(grad):
            break
        k, grad = k_new, grad_new
    K_new = k.reshape(np.shape(K))
    game_new = _fc_admissible(fc, K_new, g2)
    return (K_new, game_new) if game_new is not None else (K, game)


def _fc_true(fc: _FC, kvec, g2):
    """True full-control soft cost ``J(K)`` and its gradient (``= grad f`` at ``Y(K), Sigma(K)``)."""
    K = kvec.reshape(fc.nK, fc.ny)
    game = _fc_admissible(fc, K, g2)
    if game is None:
        return np.inf, np.zeros(kvec.shape)
    return game.J, _fc_objective(fc, kvec, game.P, game.Sigma, g2)[1]


class _Found(Exception):
    pass


def _phase1(fc: _FC, g2, K_start, maxiter=4000) -> Optional[np.ndarray]:
    r"""Feasibility phase: look for an admissible gain by minimizing the H-infinity norm of
    the full-control closed loop ``r -> v`` (Nelder-Mead, stopping at the first gain that
    is admissible at ``sqrt(g2)``).  Returns the gain or None."""
    shape = np.shape(K_start)

    def obj(k):
        K = k.reshape(shape)
        h = hinf_norm(fc.closed_loop(K), npts=400)
        if h < np.sqrt(g2) and _fc_admissible(fc, K, g2) is not None:
            raise _Found(K)
        return h

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sopt.minimize(obj, np.ravel(K_start), method="Nelder-Mead",
                          options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": maxiter,
                                   "adaptive": True})
    except _Found as f:
        return f.args[0]
    return None


def _continuation(make_fc: Callable[[float], _FC], g2_from_gamma: Callable[[float], float],
                  gamma: float, warm_start=None, max_up: int = 40,
                  min_rel_step: float = 1e-3) -> FCSolution:
    r"""Feasible initialization for Algorithm 1 (theory page: where Algorithm 1 starts matters).

    1. A warm start ``(gamma0 >= gamma, K0)`` if given and admissible at ``gamma`` (used by
       :func:`adv_control` for speed; the fixed point reached is the same);
    2. else the paper's start (Kalman gains of the full-control problem at ``gamma``) if it
       is admissible;
    3. else continuation: from ``gamma0`` (warm start) or from a large gamma where the
       Kalman gain is admissible, step gamma down to the target, warm-starting each
       Algorithm 1 run from the previous solution and shrinking the step whenever the
       previous gain is not admissible at the next gamma (intermediate solves are loose;
       only the target gamma is solved to full accuracy).  Infeasibility is reported only
       after the relative gamma step has shrunk below ``min_rel_step`` *and* a feasibility
       phase (minimizing the closed-loop H-infinity norm over the gain, :func:`_phase1`)
       has found no admissible gain at the requested gamma.
    """
    fc = make_fc(gamma)
    g2 = g2_from_gamma(gamma)
    if warm_start is not None:
        g0, Kw = warm_start
        if _fc_admissible(fc, Kw, g2) is not None:
            return _fc_alternate(fc, Kw, g2)
    try:
        K0 = fc.kalman()
    except ValueError:
        K0 = None
    if K0 is not None and _fc_admissible(fc, K0, g2) is not None:
        return _fc_alternate(fc, K0, g2)
    # continuation
    if warm_start is not None and warm_start[0] > gamma:
        g_cur, K_cur = warm_start
        sol = None
    else:
        g_cur = gamma
        sol = None
        for _ in range(max_up):
            g_cur *= 2.0
            try:
                fcc = make_fc(g_cur)
                Kk = fcc.kalman()
            except ValueError:
                continue
            if _fc_admissible(fcc, Kk, g2_from_gamma(g_cur)) is not None:
                sol = _fc_alternate(fcc, Kk, g2_from_gamma(g_cur), maxit=30, tol=1e-6,
                                    polish=False)
                break
        if sol is None:
            raise ValueError("continuation: no gamma found where the Kalman gain is admissible")
        K_cur = sol.K
    ratio = 2.0  # current step factor g_cur / g_next
    while g_cur > gamma:
        g_next = max(gamma, g_cur / ratio)
        try:
            fcn = make_fc(g_next)
        except ValueError:
            fcn = None
        if fcn is not None and _fc_admissible(fcn, K_cur, g2_from_gamma(g_next)) is not None:
            if g_next > gamma:  # intermediate step: a loose solve is enough
                sol = _fc_alternate(fcn, K_cur, g2_from_gamma(g_next), maxit=30, tol=1e-6,
                                    polish=False)
            else:
                sol = _fc_alternate(fcn, K_cur, g2_from_gamma(g_next))
            g_cur, K_cur = g_next, sol.K
            ratio = min(2.0, ratio ** 2)  # grow the step again
        else:
            ratio = np.sqrt(ratio)
            if ratio - 1.0 < min_rel_step:
                # The soft-optimal path hugs the admissibility boundary near the smallest
                # feasible gamma; a gain with more margin may still exist: phase 1.
                Kf = _phase1(fc, g2, K_cur)
                if Kf is None:
                    raise ValueError(f"no admissible gain found for gamma={gamma} (continuation "
                                     f"stalled at gamma={g_cur:.10g}; H-inf minimization failed)")
                return _fc_alternate(fc, Kf, g2)
    return sol


# --------------------------------------------------------------------------------------
# state prediction (Section 4)
# --------------------------------------------------------------------------------------

@dataclass
class PredictorResult:
    """Output of :func:`robust_state_predictor`."""
    L: np.ndarray
    Y: np.ndarray
    Sigma: np.ndarray
    value: float       # soft cost J of the error system at gamma (= tr(B0t'YB0t + Gw'Phi^-1Gw))
    gamma: float
    iterations: int
    converged: bool

    @property
    def controller(self) -> Controller:
        return Controller.static(self.L)


def _predictor_fc(plant: Plant) -> _FC:
    P = plant
    nz = P.C1.shape[0]
    return _FC(A=P.A, B0=P.B0, B1=P.B1, C1=P.C1, D11=np.zeros((nz, P.nd)), C2=P.C2,
               D20=P.D20, D21=P.D21, free_N=False)


def robust_state_predictor(plant: Plant, gamma: float, warm_start=None) -> PredictorResult:
    r"""Soft-constrained robust state predictor ``u = L e_y`` at level gamma (Section 4).

    The theory page's dedicated equations (full-control problem with ``N = 0``, gamma *not*
    normalized), for the error system with ``C1 = I``:

    .. math::
        \tilde A &= A + L C_2,\ \tilde B_0 = B_0 + L D_{20},\ \tilde B_1 = B_1 + L D_{21} \\
        \Phi &= \gamma^2 I - \tilde B_1^\top Y\tilde B_1 \succ 0,\quad
        Y = I + \tilde A^\top(Y + Y\tilde B_1\Phi^{-1}\tilde B_1^\top Y)\tilde A \\
        \Sigma &= (I + \tilde B_1\Phi^{-1}\tilde B_1^\top Y)\tilde A\,\Sigma\,(\cdot)^\top
                 + (I + \tilde B_1\Phi^{-1}\tilde B_1^\top Y)\tilde B_0\tilde B_0^\top(\cdot)^\top \\
        L &\in \arg\min_L\ \mathrm{tr}(\tilde B_0^\top M\tilde B_0) + \mathrm{tr}(\Sigma\tilde A^\top M\tilde A),
           \quad M = Y + Y\tilde B_1\Phi^{-1}\tilde B_1^\top Y

    with ``Y`` and ``Sigma`` fixed in the last step (a convex problem on ``Phi > 0``, solved by
    BFGS with the analytic gradient).  The three steps alternate (Algorithm 1, with the
    descent safeguard of ``_fc_alternate``: the plain alternation 2-cycles on the integrator
    at gamma = 4) from a feasible start: the Kalman predictor gain if admissible, else
    continuation in gamma (``_continuation``).

    Parameters
    ----------
    plant : Plant
        State-prediction plant (``C1 = I``, ``D12 = 0``; ``B2`` is unused).
    gamma : float
    warm_start : (gamma0, L0), optional
        An admissible gain at ``gamma0 >= gamma`` to start continuation from.

    Raises
    ------
    ValueError
        If no admissible gain is found.
    """
    fc = _predictor_fc(plant)
    sol = _continuation(lambda g: fc, lambda g: g * g, float(gamma), warm_start)
    return PredictorResult(L=sol.K, Y=sol.game.P, Sigma=sol.game.Sigma, value=sol.game.J,
                           gamma=float(gamma), iterations=sol.iterations, converged=sol.converged)


# --------------------------------------------------------------------------------------
# Lemma 2: output feedback
# --------------------------------------------------------------------------------------

@dataclass
class OutputFeedbackResult:
    """Output of :func:`output_feedback_controller`."""
    controller: Controller
    value: float          # the algorithm's own value tr(J_sf) + full-control soft cost
    L: np.ndarray
    N: np.ndarray
    Y: np.ndarray
    Sigma: np.ndarray
    lemma1: Lemma1Result
    T11: np.ndarray
    T21: np.ndarray
    T22: np.ndarray
    gamma: float
    iterations: int
    converged: bool


def _hat_system(plant: Plant, gamma: float):
    r"""Lemma 1 plus the theory page's change of variables; returns (fc, lemma1, T11, T21, T22).

    ``T22 = chol(Psi22)``, ``T21 = T22'^-1 Psi21``, ``T11 = chol(T21'T21 - Psi11)`` (upper), and
    ``Ahat = A + B1 E``, ``B0hat = B0 + B1 Delta``, ``B1hat = B1 T11^-1``, ``B2hat = B2 T22^-1``,
    ``C1hat = -T22 F``, ``D11hat = T21 T11^-1``, ``C2hat = C2 + D21 E``,
    ``D20hat = D20 + D21 Delta``, ``D21hat = D21 T11^-1``.
    """
    P_ = plant
    lem = lemma1(P_.A, P_.B0, P_.B1, P_.B2, P_.Q, P_.R, gamma)
    nd = P_.nd
    Psi = lem.Psi
    Psi11, Psi21, Psi22 = Psi[:nd, :nd], Psi[nd:, :nd], Psi[nd:, nd:]
    try:
        T22 = sla.cholesky(Psi22, lower=False)
        T21 = sla.solve_triangular(T22, Psi21, trans="T", lower=False)
        T11 = sla.cholesky(_sym(T21.T @ T21 - Psi11), lower=False)
    except (np.linalg.LinAlgError, ValueError):
        raise ValueError("Psi cannot be factored as T' diag(-I, I) T") from None
    T11i = np.linalg.inv(T11)
    T22i = np.linalg.inv(T22)
    fc = _FC(A=P_.A + P_.B1 @ lem.E, B0=P_.B0 + P_.B1 @ lem.Delta, B1=P_.B1 @ T11i,
             C1=-T22 @ lem.F, D11=T21 @ T11i, C2=P_.C2 + P_.D21 @ lem.E,
             D20=P_.D20 + P_.D21 @ lem.Delta, D21=P_.D21 @ T11i, free_N=True)
    B2hat = P_.B2 @ T22i
    return fc, lem, T11, T21, T22, B2hat


def output_feedback_controller(plant: Plant, gamma: float, warm_start=None) -> OutputFeedbackResult:
    r"""Soft-constrained output-feedback controller (Lemma 2 with Algorithm 1).

    After Lemma 1 and the ``T`` factorization :math:`\Psi = T^\top\mathrm{diag}(-I, I)T`,
    the hat system (see ``_hat_system``) is a full-control problem in normalized units
    (gamma -> 1).  With gains ``L``, ``N``:

    .. math::
        \tilde A &= \hat A + L\hat C_2,\ \tilde B_0 = \hat B_0 + L\hat D_{20},\
        \tilde B_1 = \hat B_1 + L\hat D_{21},\ \tilde C_1 = \hat C_1 + N\hat C_2,\
        \tilde D_{11} = \hat D_{11} + N\hat D_{21},\ \tilde D_{10} = N\hat D_{20} \\
        Y &= \mathrm{dare}(\tilde A, \tilde B_1, \tilde C_1^\top\tilde C_1,
             \tilde D_{11}^\top\tilde D_{11} - I, \tilde C_1^\top\tilde D_{11}),\quad
        \Phi = I - \tilde D_{11}^\top\tilde D_{11} - \tilde B_1^\top Y\tilde B_1 \\
        \Sigma &= \mathrm{dlyap}(\tilde A + \tilde B_1\Phi^{-1}G_x,
                  (\tilde B_0 + \tilde B_1\Phi^{-1}G_w)(\cdot)^\top) \\
        (L, N) &\in \arg\min\ \mathrm{tr}(\tilde D_{10}^\top\tilde D_{10} + \tilde B_0^\top Y\tilde B_0
            + G_w^\top\Phi^{-1}G_w) + \mathrm{tr}(\Sigma(\tilde C_1^\top\tilde C_1
            + \tilde A^\top Y\tilde A + G_x^\top\Phi^{-1}G_x))

    alternated (Algorithm 1 with the descent safeguard of ``_fc_alternate``) from the
    Kalman gains of the hat system (cross term ``B0hat D20hat'``) or, if those are not
    admissible, by continuation in gamma (``_continuation``).  Controller:

    .. math::
        A_k = \hat A - \hat B_2(\hat C_1 + N\hat C_2) + L\hat C_2,\ B_k = L - \hat B_2 N,\
        C_k = \hat T_{22}^{-1}(\hat C_1 + N\hat C_2),\ D_k = \hat T_{22}^{-1}N.

    The algorithm's own value is
    ``tr(B0'M B0) + tr(D10t'D10t + B0t'Y B0t + Gw'Phi^-1 Gw)``; it equals the closed-loop soft
    cost when ``D21 = 0`` but not in general (theory page, "What Algorithm 1 reports when D21 != 0"), so it is a diagnostic.

    Raises
    ------
    ValueError
        If Lemma 1, the factorization, or the full-control problem is not admissible.
    """
    gamma = float(gamma)
    cache = {}

    def make_fc(g):
        if g not in cache:
            cache[g] = _hat_system(plant, g)
        return cache[g][0]

    sol = _continuation(make_fc, lambda g: 1.0, gamma, warm_start)
    fc, lem, T11, T21, T22, B2hat = _hat_system(plant, gamma)
    n = plant.n
    L, N = sol.K[:n], sol.K[n:]
    T22i = np.linalg.inv(T22)
    C1N = fc.C1 + N @ fc.C2
    ctrl = Controller(Ak=fc.A - B2hat @ C1N + L @ fc.C2, Bk=L - B2hat @ N,
                      Ck=T22i @ C1N, Dk=T22i @ N)
    value = lem.cost + sol.game.J
    return OutputFeedbackResult(ctrl, float(value), L, N, sol.game.P, sol.game.Sigma, lem,
                                T11, T21, T22, gamma, sol.iterations, sol.converged)


# --------------------------------------------------------------------------------------
# Algorithm 2: AdvControl
# --------------------------------------------------------------------------------------

@dataclass
class AdvControlResult:
    """Output of :func:`adv_control`."""
    controller: Controller
    closed_loop: ClosedLoop
    gamma: float          # inf for the nominal controller (eps = 0)
    power: float          # worst-case adversary power of the closed loop at gamma
    boundary: bool        # power < eps down to the smallest feasible gamma
    detail: object = field(default=None, repr=False)


_KINDS = ("state_feedback", "state_prediction", "output_feedback")


def _synthesize(plant: Plant, gamma: float, kind: str, warm_start=None):
    """Design at level gamma; returns (controller, detail, warm-start gain or None)."""
    if kind == "state_feedback":
        lem = lemma1(plant.A, plant.B0, plant.B1, plant.B2, plant.Q, plant.R, gamma)
        return Controller.static(lem.F), lem, None
    if kind == "state_prediction":
        r = robust_state_predictor(plant, gamma, warm_start)
        return r.controller, r, r.L
    if kind == "output_feedback":
        r = output_feedback_controller(plant, gamma, warm_start)
        return r.controller, r, np.vstack([r.L, r.N])
    raise ValueError(f"kind must be one of {_KINDS}")


def nominal_controller(plant: Plant, kind: str) -> Controller:
    """LQR (``u = F x``), Kalman predictor (``u = L* e_y``) or LQG, by kind."""
    if kind == "state_feedback":
        F, _ = lqr(plant.A, plant.B2, plant.Q, plant.R)
        return Controller.static(F)
    if kind == "state_prediction":
        L, _ = kalman_predictor_gain(plant.A, plant.C2, plant.B0, plant.D20)
        return Controller.static(L)
    if kind == "output_feedback":
        return lqg(plant)
    raise ValueError(f"kind must be one of {_KINDS}")


def adv_control(plant: Plant, eps: float, kind: str, rtol: float = 1e-9,
                gamma_start: Optional[float] = None) -> AdvControlResult:
    r"""Algorithm 2 (AdvControl): bisection on gamma until the designed controller's
    worst-case adversary power equals eps.

    At each gamma: synthesize ``K_gamma`` (Lemma 1 for ``kind="state_feedback"``, the robust
    predictor for ``"state_prediction"``, Lemma 2 for ``"output_feedback"``), evaluate
    ``power(F_l(G, K_gamma), gamma)`` on the *true* closed loop (Algorithm 3, corrected), and
    move the upper end down if ``power < eps``, the lower end up otherwise or if gamma is
    infeasible.  ``eps = 0`` returns the nominal controller (LQR / Kalman predictor / LQG).
    If the power stays below eps down to the smallest feasible gamma the result sits at
    that boundary (``boundary=True``).

    The bracket search starts at ``gamma_start`` (default: twice the smallest power of two
    at which the nominal controller's closed loop is admissible), doubles until feasible
    with ``power < eps``, then halves until infeasible or ``power >= eps``, then bisects,
    switching to Brent's method once both bracket ends are feasible (``_gamma_search``;
    same root, fewer syntheses).  Every synthesis is warm-started from the nearest solved
    gamma above it.

    Returns
    -------
    AdvControlResult
        The controller at the final gamma (power = eps to the tolerance; at the upper end
        of the bracket, power < eps, in the boundary case).
    """
    if kind not in _KINDS:
        raise ValueError(f"kind must be one of {_KINDS}")
    eps = float(eps)
    if eps == 0.0:
        ctrl = nominal_controller(plant, kind)
        return AdvControlResult(ctrl, closed_loop(plant, ctrl), np.inf, 0.0, False)
    solved = {}  # gamma -> gain, for warm starts

    def ev(g):
        above = [gg for gg in solved if gg >= g and solved[gg] is not None]
        ws = (min(above), solved[min(above)]) if above else None
        try:
            ctrl, detail, Kws = _synthesize(plant, g, kind, ws)
            cl = closed_loop(plant, ctrl)
            _, p = soft_cost_and_power(cl, g)
        except ValueError:
            return None  # infeasible gamma: moves the lower end up
        solved[g] = Kws
        return p, (ctrl, cl, detail)

    if gamma_start is None:
        cl0 = closed_loop(plant, nominal_controller(plant, kind))
        gamma_start = 1.0
        for _ in range(60):
            try:
                soft_cost_and_power(cl0, gamma_start)
                break
            except ValueError:
                gamma_start *= 2.0
        gamma_start *= 2.0
    g, (p, (ctrl, cl, detail)), boundary = _gamma_search(ev, eps, gamma_start, rtol)
    return AdvControlResult(ctrl, cl, g, p, boundary, detail)
