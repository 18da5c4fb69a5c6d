r"""Robust designs (Algorithm 2) and their costs, computed once per (plant, budget).

:class:`DesignCache` hands the distinct design jobs of a figure to the core's study engine
(:func:`advrob.study_batch`) on every core, so each figure computes exactly the designs it
plots. Its rows, and the tables the figures build from them, are :data:`Row` and :data:`Table`:
a list of rows, each a dict of column -> value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Generic, Hashable, List, Sequence, Tuple, TypeVar, Union

from ..batch import DesignPoint, _design_point, _study_jobs
from ..errors import AdvrobError
from ..plant import Plant
from .extras import _progress_bar

Row = Dict[str, Any]
Table = List[Row]
K = TypeVar("K", bound=Hashable)  # a plant's key in a DesignCache


@dataclass
class DesignCache(Generic[K]):
    r"""Robust designs (Algorithm 2) and their costs, each computed once.

    Named for what it is, a cache: release 0.1 called it ``Designer``, the name the Rust core
    gives the function type ``riccati::synth::Designer`` (one soft-constrained design at a
    level, which Algorithm 2 calls).

    Parameters
    ----------
    make_plant : callable
        ``key -> Plant`` for the hashable plant keys the sweeps use.
    """

    make_plant: Callable[[K], Plant]
    _plants: Dict[K, Plant] = field(default_factory=dict)
    _points: Dict[Tuple[K, float, float], Row] = field(default_factory=dict)

    def plant(self, key: K) -> Plant:
        """The plant for ``key`` (built once)."""
        if key not in self._plants:
            self._plants[key] = self.make_plant(key)
        return self._plants[key]

    def point(self, key: K, eps: float, eps_eval: float) -> Row:
        """``{eps_design, gamma, nominal_cost, adversarial_cost, status}`` for one design."""
        job = (key, _k(eps), _k(eps_eval))
        if job not in self._points:
            self.run([job], "", progress=False)
        return dict(self._points[job])

    def run(self, jobs: Sequence[Tuple[K, float, float]], desc: str, progress: bool) -> None:
        r"""Compute the distinct ``(key, eps, eps_eval)`` jobs on every core: each
        :math:`K_\varepsilon` = ``robust_controller(plant, eps)`` designed once by the core's study
        engine (:func:`advrob.study_batch`), evaluated by :math:`NC` and :math:`AC_{\varepsilon_{eval}}`
        at every ``eps_eval`` asked of it, in chunks of designs (the progress bar advances per chunk).

        Parameters
        ----------
        jobs : sequence of (key, float, float)
            Plant key, design and evaluation budget; repeats and computed jobs are skipped.
        desc, progress : str, bool
            The progress bar's label, and whether to show one.

        Returns
        -------
        None
            The rows are kept for :meth:`point`, in the bits the one-at-a-time functions give;
            a failure (no admissible design, say) is a row's ``status``, with NaN costs.

        Raises
        ------
        ArgumentTypeError, ImportError
            A budget is not a real number or ``make_plant`` gave no :class:`~advrob.Plant`;
            ``progress`` without tqdm (the ``figures`` extra).

        Examples
        --------
        >>> import advrob
        >>> cache = DesignCache(lambda rho: advrob.examples.integrator("state_feedback", rho))
        >>> cache.run([(0.5, 0.05, 0.0), (0.5, 0.05, 0.1)], "", progress=False)
        >>> round(cache.point(0.5, 0.05, 0.1)["adversarial_cost"], 6)
        12.863535
        """
        designs: Dict[Tuple[K, float], List[float]] = {}
        for key, eps, eps_eval in dict.fromkeys((k, _k(e), _k(v)) for k, e, v in jobs):
            if (key, eps, eps_eval) not in self._points:
                designs.setdefault((key, eps), []).append(eps_eval)
        todo = list(designs.items())
        bar = _progress_bar(len(todo), desc, progress)
        try:
            for chunk in (todo[i : i + _CHUNK] for i in range(0, len(todo), _CHUNK)):
                plants = [self.plant(key) for (key, _), _ in chunk]
                points = _study_jobs(plants, [eps for (_, eps), _ in chunk], [evals for _, evals in chunk])
                for ((key, eps), evals), plant, point in zip(chunk, plants, points):
                    for j, eps_eval in enumerate(evals):
                        self._points[(key, eps, eps_eval)] = _row(eps, _design_point(point, plant.kind, j))
                if bar is not None:
                    bar.update(len(chunk))
        finally:
            if bar is not None:
                bar.close()


#: Designs per batch call: enough to keep both cores busy, small enough for a live progress bar.
_CHUNK = 32


def _row(eps: float, point: Union[DesignPoint, AdvrobError]) -> Row:
    """A table row for one design: costs, or NaN costs and the error as ``status``."""
    if isinstance(point, AdvrobError):
        nan = dict.fromkeys(("gamma", "nominal_cost", "adversarial_cost"), math.nan)
        return {"eps_design": eps, **nan, "status": f"{type(point).__name__}: {point}"}
    status = "at_boundary" if point.design.at_boundary else "ok"
    return {"eps_design": eps, "gamma": point.design.gamma, "nominal_cost": point.nominal_cost,
            "adversarial_cost": point.adversarial_cost, "status": status}


def _k(x: float) -> float:
    # Grid values from linspace differ from their literals in the last bits (0.30000000000000004);
    # rounding makes them the same cache key.
    return round(float(x), 12)


__all__ = ["Row", "Table", "DesignCache"]
