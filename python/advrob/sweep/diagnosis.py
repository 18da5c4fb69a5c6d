"""Why a sweep failed, in plain words: :func:`failure_reason` over a table and
:func:`diagnose_plant`'s stabilizability and detectability tests."""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Dict, List, Optional

import numpy as np

from ..plant import Plant
from .grid import Grid, Params, _factory

if TYPE_CHECKING:
    import pandas


def failure_reason(table: pandas.DataFrame, grid: Grid) -> Optional[str]:
    """Why every row of a sweep table failed, in plain words; ``None`` if a row succeeded.

    Parameter sets are grouped by reason. For a failed design the plant is rebuilt and
    :func:`diagnose_plant` names an unstabilizable or undetectable plant where it is one;
    otherwise the row's message is the reason.

    Parameters
    ----------
    table : pandas.DataFrame
        As :func:`sweep` returned it for ``grid`` (grid order).
    grid : Grid

    Returns
    -------
    str or None

    Raises
    ------
    KeyError
        ``table`` has no ``status`` column (it is not a sweep table).

    Examples
    --------
    >>> import advrob.sweep as sw
    >>> from advrob.sweep.diagnosis import failure_reason
    >>> from advrob.sweep.grid import make_grid
    >>> args = ("integrator", {"rho": [0.0]}, [0.0])          # rho = 0: the input cannot reach x1
    >>> table = sw.sweep(*args, progress=False)
    >>> print(failure_reason(table, make_grid(*args)).replace(": ", ":\\n"))
    all 1 rows failed; rho = 0.0:
    (A, B2) is not stabilizable:
    the mode of A at eigenvalue 1 (on or outside the unit circle) cannot be moved by the input u
    >>> ok = ("integrator", {"rho": [0.5]}, [0.0])
    >>> failure_reason(sw.sweep(*ok, progress=False), make_grid(*ok)) is None
    True
    """
    if (table["status"] == "ok").any():
        return None
    per_plant = len(grid.eps_design) * len(grid.eps_eval)
    groups: Dict[str, List[Params]] = {}
    for k, params in enumerate(grid.plants):
        rows = table.iloc[k * per_plant : (k + 1) * per_plant]
        groups.setdefault(_plain_reason(grid, params, rows), []).append(params)
    parts = [f"{_params_text(sets)}: {reason}" for reason, sets in itertools.islice(groups.items(), 3)]
    more = f"; and {len(groups) - 3} other reasons" if len(groups) > 3 else ""
    return f"all {len(table)} rows failed; " + "; ".join(parts) + more


def _plain_reason(grid: Grid, params: Params, rows: pandas.DataFrame) -> str:
    first = rows.iloc[0]
    if first["status"] == "design_failed":
        try:
            plant = _factory(grid.factory)(**params)
        except Exception:  # noqa: BLE001 -- it built in the sweep; if not now, say what the row says
            plant = None
        diagnosis = diagnose_plant(plant) if isinstance(plant, Plant) else None
        if diagnosis is not None:
            return diagnosis
    return f"{first['status'].replace('_', ' ')}: {first['message']}"


def _params_text(sets: List[Params]) -> str:
    shown = ", ".join(f"{k} = {v!r}" for k, v in sets[0].items()) or "the plant"
    return shown + (f" and {len(sets) - 1} other parameter sets" if len(sets) > 1 else "")


#: Relative tolerance of :func:`diagnose_plant`'s tests: an eigenvalue within this of the unit
#: circle counts as on it, a PBH matrix whose smallest singular value is within this of its
#: largest as rank deficient (the square root of the rounding unit: eigenvalues of a
#: Jordan block are only that accurate).
DIAGNOSIS_TOL = math.sqrt(np.finfo(float).eps)


def diagnose_plant(plant: Plant) -> Optional[str]:
    r"""Why no stabilizing design can exist for ``plant``, in plain words, or ``None``.

    The Popov-Belevitch-Hautus tests: :math:`(A, B_2)` is stabilizable iff
    :math:`[A - \lambda I,\ B_2]` has full row rank for every eigenvalue :math:`\lambda` of
    :math:`A` with :math:`|\lambda| \ge 1`; :math:`(A, C_2)` is detectable iff
    :math:`[A - \lambda I;\ C_2]` has full column rank for those. Both are necessary for the
    LQR / Kalman / LQG design and for Algorithm 2 (within :data:`DIAGNOSIS_TOL`).

    Parameters
    ----------
    plant : Plant

    Returns
    -------
    str or None
        The failed tests in words, or ``None`` when the plant is stabilizable and detectable.

    Raises
    ------
    numpy.linalg.LinAlgError
        An eigenvalue or singular value computation did not converge (rare: the plant's
        validation refuses NaN and infinite entries).

    Examples
    --------
    >>> from advrob.paper.examples import integrator
    >>> print(diagnose_plant(integrator("state_feedback", 0.0)).replace(" (", "\n("))
    (A, B2) is not stabilizable: the mode of A at eigenvalue 1
    (on or outside the unit circle) cannot be moved by the input u
    >>> diagnose_plant(integrator("state_feedback", 0.5)) is None
    True
    """
    problems = []
    mode = _pbh_mode(plant.A, plant.B2)
    if mode is not None:
        problems.append(f"(A, B2) is not stabilizable: the mode of A at eigenvalue {_eig_text(mode)} "
                        "(on or outside the unit circle) cannot be moved by the input u")
    mode = _pbh_mode(plant.A.T, plant.C2.T)
    if mode is not None:
        problems.append(f"(A, C2) is not detectable: the mode of A at eigenvalue {_eig_text(mode)} "
                        "(on or outside the unit circle) does not show in the measurement y")
    return "; ".join(problems) or None


def _pbh_mode(A: np.ndarray, B: np.ndarray) -> Optional[complex]:
    """An eigenvalue of ``A`` on or outside the unit circle that ``B`` cannot reach, or ``None``."""
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(A, 2)), float(np.linalg.norm(B, 2)) if B.size else 0.0)
    for lam in np.linalg.eigvals(A):
        if abs(lam) < 1 - DIAGNOSIS_TOL:
            continue
        sigma = np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)
        if sigma[n - 1] <= DIAGNOSIS_TOL * scale:
            return complex(lam)
    return None


def _eig_text(lam: complex) -> str:
    return f"{lam.real:.6g}" if abs(lam.imag) <= DIAGNOSIS_TOL * max(1.0, abs(lam)) else f"{lam:.6g}"
