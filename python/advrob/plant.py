r"""The plant of the paper, with validated shapes.

.. math::

    x_{t+1} &= A x_t + B_0 w_t + B_1 \delta_t + B_2 u_t, \qquad w_t \sim \mathcal N(0, I) \\
    z_t &= C_1 x_t + D_{12} u_t \\
    y_t &= C_2 x_t + D_{20} w_t + D_{21} \delta_t

where :math:`\delta` is a causal adversary. The cost is :math:`\lim \frac1T E \sum |z_t|^2`.
"""

from __future__ import annotations

import enum
from typing import Any, Dict, List, Sequence, Tuple

import numpy as np

from . import _core, _statespace
from ._arrays import as_matrix, choice, nonempty
from .errors import InvalidArgumentError

MATRIX_NAMES = ("A", "B0", "B1", "B2", "C1", "D12", "C2", "D20", "D21")


class _KindBase(str, enum.Enum):
    """A kind is its name: it compares, hashes, formats and prints as the string."""

    def __str__(self) -> str:
        return str(self.value)

    def __repr__(self) -> str:
        return repr(self.value)

    def __format__(self, spec: str) -> str:
        return format(str(self.value), spec)


# Built by Enum's functional API from the core's names, which mypy cannot follow.
PlantKind = _KindBase("PlantKind", [(name.upper(), name) for name in _core.PLANT_KINDS], module=__name__)  # type: ignore[call-overload]
PlantKind.__doc__ = """The problem a plant poses, as the core names it (``riccati::PlantKind``).

Members: ``STATE_FEEDBACK`` (Lemma 1), ``STATE_PREDICTION`` (the robust predictor of
Section 4) and ``OUTPUT_FEEDBACK`` (Lemma 2 with Algorithm 1). The members are built from the
core's list ``_core.PLANT_KINDS``, the one definition of the names; each is a ``str`` equal
to its name, so ``plant.kind == "state_feedback"`` holds and a kind prints as its name.

Examples
--------
>>> import advrob
>>> advrob.PlantKind("state_prediction") is advrob.PlantKind.STATE_PREDICTION
True
>>> [str(k) for k in advrob.PlantKind]
['state_feedback', 'state_prediction', 'output_feedback']
"""
KINDS = tuple(k.value for k in PlantKind)


# What each kind asks of a partitioned StateSpace (the core's rule, riccati::Plant::with_kind).
_STRUCTURE = {
    "state_feedback": "it needs y = x: C[y] = I and no feedthrough from w or d to y",
    "state_prediction": "it needs B[:, u] = I and z = x: C[z] = I and no feedthrough from u to z",
}

_CorePlant = _core.Plant  # the class attribute `_core` below shadows the module inside the class


#: The axis of each matrix that counts a signal's channels, of which there must be at least one.
SIGNAL_AXES = {"B0": 1, "B1": 1, "B2": 1, "C1": 0, "C2": 0}


def plant_matrices(names: Sequence[str], values: Sequence[Any]) -> List[np.ndarray]:
    """The matrices ``values`` as float64 (:func:`~advrob._arrays.as_matrix`), each named by
    ``names``, with every signal's matrix checked to have a channel (:data:`SIGNAL_AXES`).

    Raises
    ------
    ArgumentTypeError, ShapeError
        As :func:`~advrob._arrays.as_matrix`; or a signal without a channel, with its shape.
    """
    mats = [as_matrix(n, v) for n, v in zip(names, values)]
    return [nonempty(n, m, SIGNAL_AXES[n]) if n in SIGNAL_AXES else m for n, m in zip(names, mats)]


def _matrix(name: str, doc: str) -> property:
    return property(lambda self: getattr(self._core, name), doc=doc)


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
    kind : PlantKind
        One of ``"state_feedback"``, ``"state_prediction"``, ``"output_feedback"`` (a
        :class:`PlantKind`, equal to its name); read-only: :meth:`with_kind` poses the plant
        as another problem.
    A, B0, B1, B2, C1, D12, C2, D20, D21 : ndarray
        Read-only float64 copies.

    Raises
    ------
    ShapeError, NonFiniteError
        Naming the offending matrix.

    Notes
    -----
    The plant is the core's validated ``riccati::Plant`` (``advrob._core.Plant``): it is
    checked once, here, and handed to the core as it is by every call.

    Examples
    --------
    >>> import numpy as np, advrob
    >>> A = np.array([[1.0, 0.5], [0.0, 1.0]])
    >>> p = advrob.Plant.state_feedback(A, np.eye(2), np.eye(2), [[0.0], [1.0]], np.eye(2), 1.0)
    >>> p.kind, p.nx, p.nu
    ('state_feedback', 2, 1)
    """

    __slots__ = ("_core",)
    _core: _CorePlant

    def __init__(self, *, A: Any, B0: Any, B1: Any, B2: Any, C1: Any, D12: Any, C2: Any, D20: Any, D21: Any) -> None:
        given = dict(A=A, B0=B0, B1=B1, B2=B2, C1=C1, D12=D12, C2=C2, D20=D20, D21=D21)
        self._core = _core.Plant(*plant_matrices(MATRIX_NAMES, [given[n] for n in MATRIX_NAMES]))  # type: ignore[arg-type]

    @classmethod
    def _wrap(cls, core: _CorePlant) -> "Plant":
        plant = cls.__new__(cls)
        plant._core = core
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
        mats = plant_matrices(names, (A, B0, B1, B2, Q, R))
        return cls._wrap(_core.Plant.state_feedback(*mats))

    @classmethod
    def state_prediction(cls, A: Any, B0: Any, B1: Any, C2: Any, D20: Any, D21: Any) -> "Plant":
        r"""State prediction: :math:`B_2 = I`, :math:`C_1 = I`, :math:`D_{12} = 0`.

        A predictor gain :math:`L` is the static feedback :math:`u = L y`; its closed loop is
        the prediction error :math:`e_{t+1} = (A + L C_2) e_t + (B_0 + L D_{20}) w_t +
        (B_1 + L D_{21}) \delta_t`, :math:`z_t = e_t`. The kind is ``"state_prediction"`` even
        when the matrices also have the state-feedback structure (:math:`C_2 = I`, no
        measurement noise): the constructor names the problem.
        """
        names = ("A", "B0", "B1", "C2", "D20", "D21")
        mats = plant_matrices(names, (A, B0, B1, C2, D20, D21))
        return cls._wrap(_core.Plant.state_prediction(*mats))

    @classmethod
    def from_statespace(cls, sys: Any, *, w: Any, d: Any, u: Any, z: Any, y: Any, kind: Any = None) -> "Plant":
        r"""The plant of a discrete-time python-control ``StateSpace`` whose signals are partitioned.

        ``sys`` has state :math:`x`, inputs that are the noise :math:`w`, the adversary
        :math:`\delta` (``d``) and the control :math:`u`, and outputs that are the performance
        :math:`z` and the measurement :math:`y`, in any order:

        .. math::

            A = A_{sys},\ [B_0\ B_1\ B_2] = [B_{sys}^w\ B_{sys}^d\ B_{sys}^u],\
            [C_1; C_2] = [C_{sys}^z; C_{sys}^y],\
            D_{12} = D_{sys}^{zu},\ D_{20} = D_{sys}^{yw},\ D_{21} = D_{sys}^{yd},

        where a superscript selects the columns (inputs) and rows (outputs) of that group, in the
        order given. The plant has no feedthrough from :math:`w` or :math:`\delta` to :math:`z`
        nor from :math:`u` to :math:`y`: those blocks of :math:`D_{sys}` must be zero.

        Parameters
        ----------
        sys : control.StateSpace
            Discrete time: ``sys.dt`` is ``True`` or a positive sampling period (the period is
            not kept: the plant is a difference equation).
        w, d, u : int, slice, str or list of int and str
            The inputs of each group, by index or by name: a label of ``sys.input_labels``, a
            vector's base name (``"w"`` for ``w[0]``, ``w[1]``, ... in the order of the index) or
            python-control's slice form ``"w[0:2]"``. Every input is in exactly one group, and
            each group has one at least. The order given is the order of the plant's signals.
        z, y : int, slice, str or list of int and str
            The outputs of each group, likewise (``sys.output_labels``).
        kind : PlantKind or str, optional
            The problem to pose (:meth:`with_kind`); by default it is inferred, as by
            :class:`Plant`. ``"state_feedback"`` needs :math:`y = x` (:math:`C_{sys}^y = I`,
            no feedthrough from :math:`w` or :math:`\delta` to :math:`y`),
            ``"state_prediction"`` needs :math:`B_{sys}^u = I` and :math:`z = x`
            (:math:`C_{sys}^z = I`, :math:`D_{sys}^{zu} = 0`).

        Returns
        -------
        Plant

        Raises
        ------
        ImportError
            python-control is not installed (``pip install 'advrob[control]'``).
        ArgumentTypeError
            ``sys`` is not a ``control.StateSpace``, or a group or ``kind`` is of the wrong type.
        InvalidArgumentError
            ``sys`` is continuous-time (``dt = 0``) or of unspecified timebase (``dt = None``);
            a group names an unknown signal, an index out of range, or nothing; a signal is
            selected twice or by no group (``details['duplicated']``, ``details['missing']``);
            ``sys`` has a feedthrough the plant cannot represent (``details`` names its input
            and output); ``kind`` is not a kind, or the partitioned system lacks its structure.
        ShapeError, NonFiniteError
            As :class:`Plant`, naming the plant's matrix.

        See Also
        --------
        to_statespace : the inverse, with the labels ``w[i]``, ``d[i]``, ``u[i]``, ``z[i]``, ``y[i]``.

        Examples
        --------
        A double integrator with noise and an adversary on the velocity, measured in position:

        >>> import control, numpy as np, advrob
        >>> A = [[1.0, 0.1], [0.0, 1.0]]
        >>> B = [[0.0, 0.0, 0.0], [1.0, 1.0, 0.1]]            # inputs: noise, adversary, force
        >>> C = [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]]          # outputs: cost on x, cost on u, sensor
        >>> D = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.1, 0.0, 0.0]]
        >>> sys = control.ss(A, B, C, D, True, inputs=["noise", "attack", "force"],
        ...                  outputs=["cost_x", "cost_u", "position"])
        >>> p = advrob.Plant.from_statespace(sys, w="noise", d="attack", u="force",
        ...                                  z=["cost_x", "cost_u"], y="position")
        >>> p.kind, p.nw, p.nd, p.nu, p.nz, p.ny
        ('output_feedback', 1, 1, 1, 2, 1)
        >>> p.D20.tolist(), p.D12.tolist()
        ([[0.1]], [[0.0], [1.0]])

        The same by index, and the round trip through :meth:`to_statespace`:

        >>> q = advrob.Plant.from_statespace(sys, w=0, d=1, u=2, z=slice(0, 2), y=[2])
        >>> r = advrob.Plant.from_statespace(p.to_statespace(), w="w", d="d", u="u", z="z", y="y")
        >>> all(np.array_equal(m, q.matrices()[n]) and np.array_equal(m, r.matrices()[n])
        ...     for n, m in p.matrices().items())
        True
        """
        A, B, C, D = _statespace.discrete_matrices(sys)
        ins = _statespace.partition(sys, "input", {"w": w, "d": d, "u": u})
        outs = _statespace.partition(sys, "output", {"z": z, "y": y})
        _statespace.require_zero(sys, D, outs["z"], ins["w"] + ins["d"], "z_t = C1 x_t + D12 u_t has no term in w or d")
        _statespace.require_zero(
            sys, D, outs["y"], ins["u"],
            "y_t = C2 x_t + D20 w_t + D21 d_t has no term in u (measure y - D[y, u] u instead, a loop shift)",
        )

        def block(rows: str, cols: str) -> np.ndarray:
            return D[np.ix_(outs[rows], ins[cols])]

        plant = cls(
            A=A, B0=B[:, ins["w"]], B1=B[:, ins["d"]], B2=B[:, ins["u"]],
            C1=C[outs["z"]], D12=block("z", "u"), C2=C[outs["y"]], D20=block("y", "w"), D21=block("y", "d"),
        )
        return plant if kind is None else plant._posed_from_statespace(kind)

    def _posed_from_statespace(self, kind: Any) -> "Plant":
        """:meth:`with_kind`, its structure error told in the terms of the StateSpace's signals."""
        name = choice("kind", str(kind) if isinstance(kind, PlantKind) else kind, KINDS)
        try:
            return self.with_kind(name)
        except InvalidArgumentError as err:
            raise InvalidArgumentError(
                f"argument `kind`: the partitioned `sys` is not a {name} plant: {_STRUCTURE.get(name, '')} "
                f"({err.details.get('reason', err)})",
                {"argument": "kind", "kind": name},
            ) from err

    def to_statespace(self, dt: Any = True) -> Any:
        r"""The plant as a python-control ``StateSpace`` with labelled signals.

        .. math::

            \begin{bmatrix} x_{t+1} \\ z_t \\ y_t \end{bmatrix} =
            \begin{bmatrix} A & B_0 & B_1 & B_2 \\ C_1 & 0 & 0 & D_{12} \\ C_2 & D_{20} & D_{21} & 0 \end{bmatrix}
            \begin{bmatrix} x_t \\ w_t \\ \delta_t \\ u_t \end{bmatrix}

        Inputs ``w[0]``, ..., ``d[0]``, ..., ``u[0]``, ...; outputs ``z[0]``, ..., ``y[0]``, ...;
        states ``x[0]``, .... The kind is not recorded: pass ``kind=p.kind`` to
        :meth:`from_statespace` where the matrices have more than one kind's structure.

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
            ``dt`` is not ``True`` or a positive finite number (``0`` is continuous time).

        Examples
        --------
        >>> import advrob
        >>> sys = advrob.examples.integrator("output_feedback", rho=0.5).to_statespace(dt=0.1)
        >>> sys.input_labels, sys.output_labels, sys.dt
        (['w[0]', 'w[1]', 'w[2]', 'd[0]', 'd[1]', 'd[2]', 'u[0]'], ['z[0]', 'z[1]', 'z[2]', 'y[0]'], 0.1)
        """
        m = self.matrices()
        B = np.hstack([m["B0"], m["B1"], m["B2"]])
        C = np.vstack([m["C1"], m["C2"]])
        D = np.block([[np.zeros((self.nz, self.nw + self.nd)), m["D12"]], [m["D20"], m["D21"], np.zeros((self.ny, self.nu))]])
        inputs = _statespace.labels("w", self.nw) + _statespace.labels("d", self.nd) + _statespace.labels("u", self.nu)
        outputs = _statespace.labels("z", self.nz) + _statespace.labels("y", self.ny)
        return _statespace.statespace(m["A"], B, C, D, dt, inputs, outputs, _statespace.labels("x", self.nx))

    def with_kind(self, kind: str) -> "Plant":
        r"""The same matrices posed as the problem ``kind``.

        Any plant may be posed as ``"output_feedback"``; ``"state_feedback"`` needs
        :math:`C_2 = I`, :math:`D_{20} = D_{21} = 0`, and ``"state_prediction"`` needs
        :math:`B_2 = I`, :math:`C_1 = I`, :math:`D_{12} = 0` (the core's one rule,
        ``riccati::Plant::with_kind``).

        Parameters
        ----------
        kind : PlantKind or str

        Returns
        -------
        Plant

        Raises
        ------
        ArgumentTypeError
            ``kind`` is not a string.
        InvalidArgumentError
            ``kind`` is not a kind, or the matrices lack its structure.

        Examples
        --------
        >>> import advrob
        >>> advrob.examples.integrator("state_feedback").with_kind("output_feedback").kind
        'output_feedback'
        """
        return Plant._wrap(self._core.with_kind(choice("kind", str(kind) if isinstance(kind, PlantKind) else kind, KINDS)))

    @property
    def kind(self) -> _KindBase:
        """The problem the plant poses (:class:`PlantKind`)."""
        kind: _KindBase = PlantKind(self._core.kind)
        return kind

    A = _matrix("A", "State matrix, (nx, nx).")
    B0 = _matrix("B0", "Noise input, (nx, nw).")
    B1 = _matrix("B1", "Adversary input, (nx, nd).")
    B2 = _matrix("B2", "Control input, (nx, nu).")
    C1 = _matrix("C1", "Performance output from the state, (nz, nx).")
    D12 = _matrix("D12", "Performance output from the control, (nz, nu).")
    C2 = _matrix("C2", "Measurement from the state, (ny, nx).")
    D20 = _matrix("D20", "Measurement noise, (ny, nw).")
    D21 = _matrix("D21", "Adversary on the measurement, (ny, nd).")

    @property
    def nx(self) -> int:
        """State dimension."""
        return self._core.dims[0]

    @property
    def nu(self) -> int:
        """Control dimension."""
        return self._core.dims[1]

    @property
    def ny(self) -> int:
        """Measurement dimension."""
        return self._core.dims[2]

    @property
    def nw(self) -> int:
        """Noise dimension."""
        return self._core.dims[3]

    @property
    def nd(self) -> int:
        """Adversary dimension."""
        return self._core.dims[4]

    @property
    def nz(self) -> int:
        """Performance-output dimension."""
        return self._core.dims[5]

    def matrices(self) -> Dict[str, np.ndarray]:
        """The nine matrices by name."""
        return {n: getattr(self._core, n) for n in MATRIX_NAMES}

    def __reduce__(self) -> Tuple[Any, Tuple[_CorePlant]]:
        # The core plant pickles itself (matrices and kind); Dask ships plants this way.
        return (Plant._wrap, (self._core,))

    def __repr__(self) -> str:
        nx, nu, ny, nw, nd, nz = self._core.dims
        return f"Plant(kind={self.kind!r}, nx={nx}, nu={nu}, ny={ny}, nw={nw}, nd={nd}, nz={nz})"


def core_plant(plant: Any) -> _core.Plant:
    """The core plant inside ``plant``; a clear error when it is not a :class:`Plant`.

    Raises
    ------
    InvalidArgumentError
        ``plant`` is not a :class:`Plant`.
    """
    if not isinstance(plant, Plant):
        raise InvalidArgumentError(
            f"argument `plant` must be an advrob.Plant, got {type(plant).__name__}", {"argument": "plant"}
        )
    return plant._core


def plant_args(plant: Any) -> Tuple[Tuple[np.ndarray, ...], str]:
    """The nine matrices and the kind's name of ``plant`` (for code that hashes or stores a
    plant's data, e.g. the sweep's cache keys); a clear error when it is not a Plant."""
    core = core_plant(plant)
    return tuple(getattr(core, n) for n in MATRIX_NAMES), core.kind
