r"""The tradeoff table of a user's plant (``advrob tradeoff``): the curves of
:mod:`~advrob.paper.curves` for a plant read from a file (:func:`load_plant`), and their
summary."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import InvalidArgumentError
from ..plant import MATRIX_NAMES, Plant
from .curves import _curve_jobs, _curve_rows, curves_monotone, tradeoff_widths
from .designs import DesignCache, Table, _k
from .grids import Claim, _yes

_SHORTHANDS = {
    "state_feedback": ("A", "B0", "B1", "B2", "Q", "R"),
    "state_prediction": ("A", "B0", "B1", "C2", "D20", "D21"),
}


def load_plant(path: str) -> Plant:
    r"""A plant from an ``.npz`` file of matrices.

    Accepted key sets: the nine matrices ``A, B0, B1, B2, C1, D12, C2, D20, D21``
    (:class:`advrob.Plant`); ``A, B0, B1, B2, Q, R`` (:meth:`advrob.Plant.state_feedback`);
    ``A, B0, B1, C2, D20, D21`` (:meth:`advrob.Plant.state_prediction`).

    Parameters
    ----------
    path : str
        The ``.npz`` file (``numpy.savez`` writes one).

    Returns
    -------
    Plant

    Raises
    ------
    InvalidArgumentError
        The file's keys match none of these sets.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import advrob
    >>> p = advrob.examples.integrator("state_feedback", 0.5)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = str(Path(tmp.name) / "plant.npz")
    >>> np.savez(path, A=p.A, B0=p.B0, B1=p.B1, B2=p.B2, Q=np.eye(2), R=np.eye(1))
    >>> plant = load_plant(path)
    >>> plant.kind, plant.nx, plant.nu, bool(np.array_equal(plant.A, p.A))
    ('state_feedback', 2, 1, True)
    >>> np.savez(path, A=p.A)
    >>> load_plant(path)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    advrob.errors.InvalidArgumentError: ...plant.npz: keys ['A'] match no plant form; need [...] or one of [...], [...]
    >>> tmp.cleanup()
    """
    with np.load(path) as data:
        mats = {k: np.asarray(data[k]) for k in data.files}
    if set(MATRIX_NAMES) <= set(mats):
        return Plant(**{k: mats[k] for k in MATRIX_NAMES})
    for kind, names in _SHORTHANDS.items():
        if set(names) <= set(mats):
            plant: Plant = getattr(Plant, kind)(*(mats[k] for k in names))
            return plant
    raise InvalidArgumentError(
        f"{path}: keys {sorted(mats)} match no plant form; need {list(MATRIX_NAMES)} or one of "
        + ", ".join(str(list(v)) for v in _SHORTHANDS.values()),
        {"argument": "path"},
    )


def tradeoff_data(
    plant: Plant, eps_evals: Sequence[float] = (0.1,), designs: int = 11, progress: bool = True
) -> Table:
    r"""Tradeoff curves of any plant: for each evaluation budget :math:`\varepsilon_{eval}`,
    designs for ``designs`` budgets in :math:`[0, \varepsilon_{eval}]`, evaluated by
    :math:`NC` and :math:`AC_{\varepsilon_{eval}}`.

    Parameters
    ----------
    plant : Plant
    eps_evals : sequence of float, default (0.1,)
        Evaluation budgets, one curve each (0.1 is Figure 2's).
    designs : int, default 11
        Designs per curve.
    progress : bool, default True
        A tqdm progress bar, drawn only when stderr is a terminal (:func:`advrob._progress.wanted`).

    Returns
    -------
    Table
        Columns ``eps_eval, eps_design, gamma, nominal_cost, adversarial_cost, status``.

    Raises
    ------
    InvalidArgumentError
        ``designs < 2`` (:func:`~advrob.paper.curves.design_budgets`).
    ImportError
        ``progress`` on a terminal without tqdm (the ``figures`` extra).

    Examples
    --------
    >>> import advrob
    >>> plant = advrob.examples.integrator("state_feedback", 0.5)
    >>> rows = tradeoff_data(plant, (0.1,), designs=3, progress=False)
    >>> [(r["eps_design"], round(r["nominal_cost"], 4), round(r["adversarial_cost"], 4), r["status"]) for r in rows]
    [(0.0, 7.0, 13.1947, 'ok'), (0.05, 7.0834, 12.8635, 'ok'), (0.1, 7.147, 12.8428, 'ok')]
    """
    cache = DesignCache[str](lambda _key: plant)
    evals = [_k(e) for e in eps_evals]
    cache.run([job for e in evals for job in _curve_jobs(["plant"], e, designs)], "tradeoff", progress)
    return [row for e in evals for row in _curve_rows(cache, "plant", e, designs)]


def tradeoff_claim(rows: Table) -> Claim:
    """Summary of a user's tradeoff curves: the width of each and whether each trades off.

    Parameters
    ----------
    rows : Table
        As :func:`tradeoff_data` returns it.

    Returns
    -------
    Claim
        Holds when every curve is monotone (:func:`~advrob.paper.curves.curves_monotone`).

    Raises
    ------
    KeyError
        ``rows`` lacks a column of :func:`tradeoff_data`'s.

    Examples
    --------
    >>> import advrob
    >>> rows = tradeoff_data(advrob.examples.integrator("state_feedback", 0.5), designs=3, progress=False)
    >>> claim = tradeoff_claim(rows)
    >>> claim.holds
    True
    >>> print(claim.text)
    tradeoff: eps_eval = 0.1: width 0.147; curves monotone in the design budget: yes
    """
    parts = [f"eps_eval = {e:.3g}: width {w:.4g}" for e, w in tradeoff_widths(rows, "eps_eval")]
    monotone = curves_monotone(rows, "eps_eval")
    return Claim(monotone, "tradeoff: " + "; ".join(parts) + f"; curves monotone in the design budget: {_yes(monotone)}")


__all__ = ["load_plant", "tradeoff_data", "tradeoff_claim"]
