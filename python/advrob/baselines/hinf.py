r"""Discrete-time H-infinity output-feedback synthesis.

The plant is in standard form,

.. math::

    x_{t+1} &= A x_t + B_1 w_t + B_2 u_t \\
    z_t &= C_1 x_t + D_{11} w_t + D_{12} u_t \\
    y_t &= C_2 x_t + D_{21} w_t + D_{22} u_t

with :math:`D_{12}` of full column rank and :math:`D_{21}` of full row rank. A controller
:math:`x^k_{t+1} = A_k x^k_t + B_k y_t`, :math:`u_t = C_k x^k_t + D_k y_t` is admissible at
:math:`\gamma` when the closed loop is stable and :math:`\|T_{zw}\|_\infty < \gamma`.

The central controller is built as SLICOT's SB10DD builds it (Green & Limebeer): the
full-information Riccati equation

.. math::

    X = C_1^\top C_1 + A^\top X A - (A^\top X B + C_1^\top D_1) H^{-1} (B^\top X A + D_1^\top C_1),
    \qquad H = D_1^\top D_1 - \mathrm{diag}(\gamma^2 I, 0) + B^\top X B,

with :math:`B = [B_1\ B_2]`, :math:`D_1 = [D_{11}\ D_{12}]`, must have a stabilizing solution
with :math:`X \succeq 0`, :math:`H_{22} \succ 0` and
:math:`\nabla = H_{11} - H_{12} H_{22}^{-1} H_{21} \prec 0`; the same conditions are then
required of the Riccati equation :math:`Z` of the transposed problem for the plant transformed by
:math:`X` (an output-estimation problem at level 1), which takes the place of the
continuous-time coupling condition :math:`\rho(XY) < \gamma^2`. A nonzero :math:`D_{22}` is
absorbed by loop shifting. The Rust core (``riccati::hinf``) documents the full derivation.

Every controller returned has been verified in the core: the closed loop is Schur stable and
the bounded real lemma holds at :math:`\gamma`; its norm is measured by bisection on verified
Riccati equations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from .. import _core, _statespace
from .._arrays import choice, level, real_scalar
from .._boundary import from_core
from ..controller import Controller
from ..errors import ArgumentTypeError, InvalidArgumentError
from ..plant import Plant, core_plant, plant_matrices

GENERALIZED_NAMES = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")
DISTURBANCES = ("adversary", "noise_and_adversary")
# The rank conditions of the standard form, in the terms of a StateSpace's signals.
_RANK = {"D12": "from u to z", "D21": "from w to y"}

#: Default relative width of the gamma-iteration's final bracket.
DEFAULT_REL_TOL = 1e-6


@dataclass(frozen=True)
class GeneralizedPlant:
    r"""A standard-form plant :math:`(A, B_1, B_2, C_1, C_2, D_{11}, D_{12}, D_{21}, D_{22})`.

    .. math::

        x^+ = A x + B_1 w + B_2 u, \quad z = C_1 x + D_{11} w + D_{12} u, \quad
        y = C_2 x + D_{21} w + D_{22} u

    Parameters
    ----------
    A, B1, B2, C1, C2, D11, D12, D21, D22 : array_like
        The matrices above. Shapes and finiteness are checked, and the rank conditions:
        :math:`D_{12}` full column rank, :math:`D_{21}` full row rank.

    Raises
    ------
    ShapeError, NonFiniteError
        Naming the offending matrix.
    InvalidArgumentError
        Naming ``D12`` or ``D21`` when a rank condition fails.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> g = advrob.GeneralizedPlant(A=[[1.2]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...                             C2=[[1.0]], D11=np.zeros((2, 2)), D12=[[0.0], [1.0]],
    ...                             D21=[[0.0, 1.0]], D22=[[0.0]])
    >>> g.nx, g.nw, g.nu, g.nz, g.ny
    (1, 2, 1, 2, 1)
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray

    def __post_init__(self) -> None:
        core = _core.GeneralizedPlant(*plant_matrices(GENERALIZED_NAMES, [getattr(self, n) for n in GENERALIZED_NAMES]))
        self._adopt(core)

    def _adopt(self, core: _core.GeneralizedPlant) -> None:
        # The fields are the validated core plant's read-only copies; the core plant travels along.
        for name in GENERALIZED_NAMES:
            object.__setattr__(self, name, getattr(core, name))
        object.__setattr__(self, "_core", core)

    @classmethod
    def from_plant(cls, plant: Plant, disturbance: str = "adversary") -> GeneralizedPlant:
        r"""The standard form of a :class:`~advrob.Plant` (:math:`D_{11} = 0`, :math:`D_{22} = 0`).

        Parameters
        ----------
        plant : Plant
        disturbance : {"adversary", "noise_and_adversary"}
            ``"adversary"``: :math:`w = \delta` (:math:`B_1`, :math:`D_{21}` of the plant), the
            channel :func:`advrob.hinf_norm` measures. ``"noise_and_adversary"``:
            :math:`w = [w;\ \delta]` (:math:`[B_0\ B_1]`, :math:`[D_{20}\ D_{21}]`), for plants whose
            :math:`D_{21}` alone is not of full row rank.

        Raises
        ------
        ArgumentTypeError
            ``disturbance`` is not a string.
        InvalidArgumentError
            ``plant`` is not a :class:`~advrob.Plant`, or ``disturbance`` not one of the two.
        """
        g = cls.__new__(cls)
        g._adopt(_core.GeneralizedPlant.from_plant(core_plant(plant), choice("disturbance", disturbance, DISTURBANCES)))
        return g

    @classmethod
    def from_statespace(cls, sys: Any, *, w: Any, u: Any, z: Any, y: Any) -> GeneralizedPlant:
        r"""The standard form of a discrete-time python-control ``StateSpace`` whose signals are partitioned.

        ``sys``'s inputs are the disturbance :math:`w` and the control :math:`u`, its outputs
        the performance :math:`z` and the measurement :math:`y`, in any order; every block of
        the standard form exists, so any feedthrough is kept:

        .. math::

            [B_1\ B_2] = [B_{sys}^w\ B_{sys}^u],\ [C_1; C_2] = [C_{sys}^z; C_{sys}^y],\
            \begin{bmatrix} D_{11} & D_{12} \\ D_{21} & D_{22} \end{bmatrix} =
            \begin{bmatrix} D_{sys}^{zw} & D_{sys}^{zu} \\ D_{sys}^{yw} & D_{sys}^{yu} \end{bmatrix}.

        Parameters
        ----------
        sys : control.StateSpace
            Discrete time: ``sys.dt`` is ``True`` or a positive sampling period (not kept).
        w, u : int, slice, str or list of int and str
            The inputs of each group, by index or by name (a label, a vector's base name such as
            ``"w"`` for ``w[0]``, ``w[1]``, ... in the order of the index, or python-control's
            slice form ``"w[0:2]"``); every input is in exactly one group, and each group has one
            at least. The order given is the order of the plant's signals.
        z, y : int, slice, str or list of int and str
            The outputs of each group, likewise.

        Returns
        -------
        GeneralizedPlant

        Raises
        ------
        ImportError
            python-control is not installed (``pip install 'advrob[control]'``).
        ArgumentTypeError
            ``sys`` is not a ``control.StateSpace``, or a group is of the wrong type.
        InvalidArgumentError
            ``sys`` is continuous-time or of unspecified timebase; a group names an unknown
            signal, an index out of range, or nothing; a signal is selected twice or by no
            group; or a rank condition fails: the feedthrough from ``u`` to ``z`` (:math:`D_{12}`)
            must have full column rank, the one from ``w`` to ``y`` (:math:`D_{21}`) full row
            rank (``details['matrix']`` names it).
        ShapeError, NonFiniteError
            As :class:`GeneralizedPlant`.

        Examples
        --------
        >>> import control, numpy as np, advrob
        >>> sys = control.ss([[1.2]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
        ...                  [[0, 0, 0], [0, 0, 1], [0, 1, 0]], True,
        ...                  inputs=["w[0]", "w[1]", "u"], outputs=["z[0]", "z[1]", "y"])
        >>> g = advrob.GeneralizedPlant.from_statespace(sys, w="w", u="u", z="z", y="y")
        >>> g.nw, g.nu, g.D12.ravel().tolist(), g.D21.ravel().tolist()
        (2, 1, [0.0, 1.0], [0.0, 1.0])
        >>> h = advrob.GeneralizedPlant.from_statespace(g.to_statespace(), w="w", u="u", z="z", y="y")
        >>> all(np.array_equal(m, h.matrices()[n]) for n, m in g.matrices().items())
        True
        """
        A, B, C, D = _statespace.discrete_matrices(sys)
        ins = _statespace.partition(sys, "input", {"w": w, "u": u})
        outs = _statespace.partition(sys, "output", {"z": z, "y": y})

        def block(rows: str, cols: str) -> np.ndarray:
            return D[np.ix_(outs[rows], ins[cols])]

        given = dict(A=A, B1=B[:, ins["w"]], B2=B[:, ins["u"]], C1=C[outs["z"]], C2=C[outs["y"]],
                     D11=block("z", "w"), D12=block("z", "u"), D21=block("y", "w"), D22=block("y", "u"))
        try:
            return cls(**given)
        except InvalidArgumentError as err:
            name = err.details.get("argument")
            if name not in _RANK:
                raise
            raise InvalidArgumentError(
                f"argument `sys`: the feedthrough {_RANK[name]} ({name}) {err.details.get('reason', err)}",
                {"argument": "sys", "matrix": name},
            ) from err

    def to_statespace(self, dt: Any = True) -> Any:
        r"""The standard form as a python-control ``StateSpace`` with labelled signals.

        .. math::

            \begin{bmatrix} x_{t+1} \\ z_t \\ y_t \end{bmatrix} =
            \begin{bmatrix} A & B_1 & B_2 \\ C_1 & D_{11} & D_{12} \\ C_2 & D_{21} & D_{22} \end{bmatrix}
            \begin{bmatrix} x_t \\ w_t \\ u_t \end{bmatrix}

        Inputs ``w[0]``, ..., ``u[0]``, ...; outputs ``z[0]``, ..., ``y[0]``, ...; states
        ``x[0]``, ....

        Parameters
        ----------
        dt : True or float, default True
            The discrete timebase: ``True`` (period unspecified) or the sampling period.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        ImportError
            python-control is not installed (``pip install 'advrob[control]'``).
        ArgumentTypeError
            ``dt`` is not ``True`` or a real number.
        InvalidArgumentError
            ``dt`` is not ``True`` or a positive finite number.

        Examples
        --------
        >>> import advrob
        >>> g = advrob.GeneralizedPlant.from_plant(advrob.examples.integrator("output_feedback"))
        >>> sys = g.to_statespace()
        >>> sys.input_labels, sys.output_labels, sys.dt
        (['w[0]', 'w[1]', 'w[2]', 'u[0]'], ['z[0]', 'z[1]', 'z[2]', 'y[0]'], True)
        """
        B = np.hstack([self.B1, self.B2])
        C = np.vstack([self.C1, self.C2])
        D = np.block([[self.D11, self.D12], [self.D21, self.D22]])
        inputs = _statespace.labels("w", self.nw) + _statespace.labels("u", self.nu)
        outputs = _statespace.labels("z", self.nz) + _statespace.labels("y", self.ny)
        return _statespace.statespace(self.A, B, C, D, dt, inputs, outputs, _statespace.labels("x", self.nx))

    @property
    def nx(self) -> int:
        """State dimension."""
        return int(self.A.shape[0])

    @property
    def nw(self) -> int:
        """Disturbance dimension."""
        return int(self.B1.shape[1])

    @property
    def nu(self) -> int:
        """Control dimension."""
        return int(self.B2.shape[1])

    @property
    def nz(self) -> int:
        """Performance-output dimension."""
        return int(self.C1.shape[0])

    @property
    def ny(self) -> int:
        """Measurement dimension."""
        return int(self.C2.shape[0])

    def matrices(self) -> Dict[str, np.ndarray]:
        """The nine matrices by name."""
        return {name: getattr(self, name) for name in GENERALIZED_NAMES}

    def __repr__(self) -> str:
        return f"GeneralizedPlant(nx={self.nx}, nw={self.nw}, nu={self.nu}, nz={self.nz}, ny={self.ny})"


@dataclass(frozen=True)
class HinfDesign:
    r"""A verified central H-infinity controller.

    Attributes
    ----------
    controller : Controller
        The central controller :math:`(A_k, B_k, C_k, D_k)`, of order :math:`n_x`.
        From :math:`y` to :math:`u`, positive feedback (:class:`~advrob.Controller`).
    gamma : float
        The level it was designed for; :math:`\|T_{zw}\|_\infty < \gamma`.
    closed_loop_norm : float
        :math:`\|T_{zw}\|_\infty` of the closed loop (an upper bound within relative ``3e-9``:
        the bisection's ``1e-9`` plus the levels refused within rounding of the norm, where the
        game's loop lies within ``1e-7`` of the unit circle).
    spectral_radius : float
        Of the closed loop, below one.
    X, Z : ndarray
        The control and estimation Riccati solutions (both positive semidefinite); SLICOT
        SB10DD's ``Z`` equals :math:`\gamma^2` times this one (it poses the transformed
        problem at level :math:`\gamma`, this package at level 1).
    gamma_lo : float or None
        For :func:`hinf_synthesis`: the largest level found infeasible (or 0); ``None`` for
        :func:`hinf_controller`.
    history : tuple of (gamma, lo, hi)
        For :func:`hinf_synthesis`: every level tried and the bracket after it.
    """

    controller: Controller
    gamma: float
    closed_loop_norm: float
    spectral_radius: float
    X: np.ndarray
    Z: np.ndarray
    gamma_lo: Optional[float] = None
    history: Tuple[Tuple[float, float, float], ...] = ()


GeneralizedLike = Union[GeneralizedPlant, Plant]


def _core_of(g: GeneralizedPlant) -> _core.GeneralizedPlant:
    """The validated core plant that travels with ``g`` (set by ``_adopt``; not a field)."""
    core: _core.GeneralizedPlant = vars(g)["_core"]
    return core


def _generalized(plant: GeneralizedLike) -> GeneralizedPlant:
    if isinstance(plant, GeneralizedPlant):
        return plant
    if isinstance(plant, Plant):
        return GeneralizedPlant.from_plant(plant, "adversary")
    raise ArgumentTypeError(
        f"argument `plant` must be an advrob.GeneralizedPlant or advrob.Plant, got {type(plant).__name__}",
        {"argument": "plant"},
    )


def _design(out: _core.HinfDesign) -> HinfDesign:
    return from_core(HinfDesign, out, controller=Controller._wrap(out.controller))


def hinf_controller(plant: GeneralizedLike, gamma: float) -> HinfDesign:
    r"""The central discrete H-infinity controller at level ``gamma``.

    Parameters
    ----------
    plant : GeneralizedPlant or Plant
        A :class:`~advrob.Plant` is taken with the adversary as the disturbance,
        :math:`w = \delta` (see :meth:`GeneralizedPlant.from_plant`).
    gamma : float
        The level, :math:`\gamma > 0`.

    Returns
    -------
    HinfDesign
        With :math:`\|T_{zw}\|_\infty <` ``gamma``, verified.

    Raises
    ------
    NoSolutionError
        When ``gamma`` is below the optimal level: a Riccati equation has no stabilizing
        solution (``NoSolutionError``), a sign condition fails (``NotAdmissibleError``), or
        the assembled controller fails the closed-loop check.
    ArgumentTypeError
        ``gamma`` is not a real number (a bool, a string, an array), or ``plant`` is of the
        wrong type.
    InvalidArgumentError
        ``gamma`` is not finite and positive, or outside about ``[1.5e-154, 9.5e153]``, where
        :math:`\gamma^2` (which the equations hold) under- or overflows float64.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> g = advrob.GeneralizedPlant(A=[[1.2]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...                             C2=[[1.0]], D11=np.zeros((2, 2)), D12=[[0.0], [1.0]],
    ...                             D21=[[0.0, 1.0]], D22=[[0.0]])
    >>> d = advrob.hinf_controller(g, 5.0)
    >>> d.closed_loop_norm < 5.0, d.spectral_radius < 1.0
    (True, True)
    """
    g = _generalized(plant)
    return _design(_core.hinf_controller(_core_of(g), level("gamma", gamma)))


def hinf_synthesis(plant: GeneralizedLike, rel_tol: float = DEFAULT_REL_TOL) -> HinfDesign:
    r"""The gamma-iteration: the central controller at the near-optimal level.

    Bisection (in :math:`\log\gamma`) on the admissibility of :func:`hinf_controller`, from the
    bracket :math:`(0, 1]` whose upper end is doubled until admissible, to
    :math:`\gamma_{hi} - \gamma_{lo} \le` ``rel_tol`` :math:`\gamma_{hi}`. The optimal level
    :math:`\gamma_{opt} = \inf_K \|T_{zw}\|_\infty` lies in :math:`[\gamma_{lo}, \gamma_{hi}]`.

    Parameters
    ----------
    plant : GeneralizedPlant or Plant
        As in :func:`hinf_controller`.
    rel_tol : float, optional
        Relative width of the final bracket. Default ``1e-6``.

    Returns
    -------
    HinfDesign
        At ``gamma`` :math:`= \gamma_{hi}`, with ``gamma_lo`` and the ``history``.

    Raises
    ------
    ArgumentTypeError
        ``rel_tol`` is not a real number, or ``plant`` is of the wrong type.
    InvalidArgumentError
        ``rel_tol`` is not positive and finite.
    NoSolutionError
        No admissible level was found (``NotConvergedError`` when the search hit its bound).

    Examples
    --------
    >>> import numpy as np, advrob
    >>> g = advrob.GeneralizedPlant(A=[[1.2]], B1=[[1.0, 0.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...                             C2=[[1.0]], D11=np.zeros((2, 2)), D12=[[0.0], [1.0]],
    ...                             D21=[[0.0, 1.0]], D22=[[0.0]])
    >>> d = advrob.hinf_synthesis(g, rel_tol=1e-6)
    >>> d.gamma_lo <= d.closed_loop_norm <= d.gamma
    True
    >>> (d.gamma - d.gamma_lo) <= 1e-6 * d.gamma
    True
    """
    g = _generalized(plant)
    return _design(_core.hinf_synthesis(_core_of(g), real_scalar("rel_tol", rel_tol)))


__all__ = [
    "GENERALIZED_NAMES",
    "DISTURBANCES",
    "DEFAULT_REL_TOL",
    "GeneralizedPlant",
    "HinfDesign",
    "hinf_controller",
    "hinf_synthesis",
]
