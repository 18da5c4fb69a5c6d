"""advrob: adversarially robust control and estimation on verified Riccati solvers.

The solvers (:func:`dare`, :func:`dlyap`) verify every answer before returning it; failures
are typed exceptions from :mod:`advrob.errors` carrying the measured figures.
"""

from __future__ import annotations

from . import cartpole_sim, errors, examples, mixed, sweep
from ._core import __version__
from .errors import (
    AdvrobError,
    ArgumentTypeError,
    InvalidArgumentError,
    NoSolutionError,
    NonFiniteError,
    NotAdmissibleError,
    NotConvergedError,
    NotDifferentiableError,
    NotStableError,
    NotSymmetricError,
    ShapeError,
)
from .batch import DareBatch, DesignPoint, dare_batch, robust_design_batch
from .controller import Controller
from .evaluation import (
    AdversarialCost,
    ClosedLoop,
    SoftCost,
    adversarial_cost,
    adversarial_cost_details,
    closed_loop,
    hinf_norm,
    nominal_cost,
    soft_cost,
)
from .hinf import GeneralizedPlant, HinfDesign, hinf_controller, hinf_synthesis
from .lyapunov import dlyap
from .plant import Plant
from .riccati import DareSolution, dare
from . import sensitivity
from .tuning import TuneResult, tune
from .synthesis import (
    Lemma1,
    RobustDesign,
    SoftRobustDesign,
    gamma_min,
    kalman_predictor,
    lemma1,
    lqg,
    lqr,
    robust_controller,
    soft_robust_controller,
    soft_robust_design,
)

__all__ = [
    "__version__",
    "errors",
    "dare",
    "DareSolution",
    "dare_batch",
    "DareBatch",
    "robust_design_batch",
    "DesignPoint",
    "dlyap",
    "sensitivity",
    "examples",
    "mixed",
    "cartpole_sim",
    "sweep",
    "Plant",
    "Controller",
    "ClosedLoop",
    "closed_loop",
    "nominal_cost",
    "soft_cost",
    "SoftCost",
    "adversarial_cost",
    "adversarial_cost_details",
    "AdversarialCost",
    "hinf_norm",
    "GeneralizedPlant",
    "HinfDesign",
    "hinf_controller",
    "hinf_synthesis",
    "lqr",
    "lqg",
    "kalman_predictor",
    "lemma1",
    "Lemma1",
    "gamma_min",
    "soft_robust_controller",
    "robust_controller",
    "RobustDesign",
    "soft_robust_design",
    "SoftRobustDesign",
    "AdvrobError",
    "ShapeError",
    "NonFiniteError",
    "NotSymmetricError",
    "ArgumentTypeError",
    "InvalidArgumentError",
    "NoSolutionError",
    "NotStableError",
    "NotAdmissibleError",
    "NotConvergedError",
    "NotDifferentiableError",
    "tune",
    "TuneResult",
]
