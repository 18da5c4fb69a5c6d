"""The result of :func:`advrob.tune` and the record of one run from one start."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from ..controller import Controller


@dataclass(frozen=True)
class Run:
    """One optimization from one start.

    Attributes
    ----------
    start : str
        The start's label (``"Algorithm 2 (balanced truncation)"``, ``"random (seed 0, ...)"``).
    start_value, value : float
        The objective at the start and at the end, by the independent evaluation.
    iterations, rejected_steps : int
        Accepted BFGS steps (over all barrier stages) and trial steps rejected because the
        objective did not exist there (destabilizing or infeasible).
    grad_norm : float
        Euclidean norm of the surrogate's gradient at the end.
    stop : str
        Why the last stage stopped (``"gradient"``, ``"function"``, ``"line search"``, ``"maxiter"``),
        followed by ``", start kept"`` when the end was not below the start (``value`` is then
        the start's).
    """

    start: str
    start_value: float
    value: float
    iterations: int
    rejected_steps: int
    grad_norm: float
    stop: str


@dataclass(frozen=True)
class TuneResult:
    """A tuned controller, verified by :func:`advrob.nominal_cost` / :func:`advrob.adversarial_cost`.

    Attributes
    ----------
    controller : Controller
        From :math:`y` to :math:`u`, positive feedback (:class:`~advrob.Controller`).
    theta : ndarray
        Its parameters in the structure.
    structure : str
    objective : str
        What was minimized (``"AC"``, ``"NC s.t. AC <= c"``, ``"NC s.t. hinf < gamma"``).
    value : float
        The objective at ``controller`` by the independent evaluation.
    adversarial_cost, nominal_cost : float
        :math:`AC_\\varepsilon` and :math:`NC` of ``controller`` (independent evaluation).
    hinf_norm : float or None
        The closed loop's H-infinity norm (computed for the H-infinity constrained objective).
    history : list of float
        The smooth objective after each accepted step of the winning run.
    iterations : int
    grad_norm : float
    start : str
        The winning start.
    start_value : float
        The objective at the winning start (``value`` is not higher).
    runs : list of Run
        Every run, the winner among them.
    rejected_starts : list of str
        Starts that did not evaluate (not stabilizing, infeasible), with why.
    """

    controller: Controller
    theta: np.ndarray
    structure: str
    objective: str
    value: float
    adversarial_cost: float
    nominal_cost: float
    hinf_norm: Optional[float]
    history: List[float]
    iterations: int
    grad_norm: float
    start: str
    start_value: float
    runs: List[Run] = field(default_factory=list)
    rejected_starts: List[str] = field(default_factory=list)

    @property
    def improved(self) -> bool:
        """Whether tuning lowered the objective below the winning start's.

        ``False`` when no run ended below its start (every start already stationary, such as
        Algorithm 2 at full order on a plant with ``D21 = 0``): the result is then that start
        itself, verified, not a tuned point.
        """
        return self.value < self.start_value

    def __repr__(self) -> str:
        return (f"TuneResult({self.structure}, {self.objective} = {self.value:.8g} from {self.start_value:.8g}, "
                f"AC = {self.adversarial_cost:.8g}, NC = {self.nominal_cost:.8g}, start {self.start!r}"
                f"{'' if self.improved else ', not improved'})")
