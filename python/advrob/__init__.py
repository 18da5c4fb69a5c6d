"""advrob: adversarially robust control and estimation on verified Riccati solvers.

The solvers (:func:`dare`, :func:`dlyap`) verify every answer before returning it; failures
are typed exceptions from :mod:`advrob.errors` carrying the measured figures.

The package is the library: plants, controllers, solvers, synthesis, evaluation, errors. Three
subpackages sit beside it and are imported on first use (``advrob.sweep`` works after
``import advrob``; of them ``import advrob`` loads only the H-infinity synthesis it exports):

* :mod:`advrob.paper`: the paper reproduced (examples, bounds, one module per figure, the
  cart-pole simulation, the demo); its example plants are also ``advrob.examples``;
* :mod:`advrob.sweep`: studies over grids of plants and budgets, as tidy tables;
* :mod:`advrob.baselines`: H-infinity and mixed H2/H-infinity synthesis.
"""

from __future__ import annotations

from . import errors, sensitivity
from ._core import __version__
from ._modules import lazy_submodules
from .baselines.hinf import GeneralizedPlant, HinfDesign, hinf_controller, hinf_synthesis
from .batch import DareBatch, DesignPoint, StudyPoint, dare_batch, robust_design_batch, study, study_batch
from .controller import Controller
from .errors import (
    AdvrobError,
    ArgumentTypeError,
    InvalidArgumentError,
    NonFiniteError,
    NoSolutionError,
    NotAdmissibleError,
    NotConvergedError,
    NotDifferentiableError,
    NotStableError,
    NotSymmetricError,
    ShapeError,
)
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
from .lyapunov import dlyap
from .plant import Plant, PlantKind
from .riccati import DareSolution, dare
from .synthesis import (
    Lemma1,
    RobustDesign,
    SoftDesign,
    SoftRobustDesign,
    gamma_inf,
    gamma_min,
    kalman_predictor,
    lemma1,
    lqg,
    lqr,
    nominal_controller,
    robust_controller,
    soft_robust_controller,
    soft_robust_design,
)
from .tuning import TuneResult, tune

__all__ = [
    "__version__",
    "errors",
    "dare",
    "DareSolution",
    "dare_batch",
    "DareBatch",
    "robust_design_batch",
    "DesignPoint",
    "study",
    "study_batch",
    "StudyPoint",
    "dlyap",
    "sensitivity",
    "examples",
    "paper",
    "sweep",
    "baselines",
    "Plant",
    "PlantKind",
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
    "gamma_inf",
    "nominal_controller",
    "soft_robust_controller",
    "robust_controller",
    "RobustDesign",
    "soft_robust_design",
    "SoftDesign",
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

# The subpackages, and the flat module names of release 0.1, are imported when first named:
# ``advrob.sweep.sweep(...)`` and ``advrob.examples.integrator(...)`` work after ``import advrob``
# without ``import advrob`` paying for them. The 0.1 names (advrob.bounds, ...) warn (see
# advrob._modules); ``advrob.examples`` is the public alias of advrob.paper.examples.
__getattr__ = lazy_submodules(
    __name__,
    ("paper", "sweep", "baselines", "examples", "bounds", "experiments", "figures", "cartpole_sim", "demo", "hinf", "mixed"),
)
