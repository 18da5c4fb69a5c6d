"""The paper's example systems, :mod:`advrob.paper.examples`, under their short public name.

Not deprecated: ``advrob.examples.integrator("state_feedback", rho=0.5)`` is how the README,
the tutorial and most tests get their first plant, and the sweeps name these factories
(``advrob.sweep.EXAMPLES``). The functions are the same objects as in
:mod:`advrob.paper.examples`, where they are documented.
"""

from .paper.examples import *  # noqa: F403 -- the alias is exactly that module's public names
from .paper.examples import __all__  # noqa: F401
