"""Optional dependencies, imported when first used.

``import advrob`` needs numpy only. pandas, tqdm, pyarrow, dask, tomli (the sweeps),
matplotlib, scipy and tqdm (the paper's figures) and cvxpy with Clarabel (the mixed
H2/H-infinity baseline) are each installed by an extra of the package; :func:`require` imports
one where it is needed and, when it is missing, raises an :class:`ImportError` of one line that
names the extra installing it.
"""

from __future__ import annotations

import importlib
from types import ModuleType


def require(module: str, extra: str, user: str = "advrob") -> ModuleType:
    """Import an optional dependency, or fail naming the extra that installs it.

    Parameters
    ----------
    module : str
        The module to import, e.g. ``"pandas"`` or ``"matplotlib.pyplot"``.
    extra : str
        The package extra that installs it (``[project.optional-dependencies]`` in
        ``pyproject.toml``), e.g. ``"sweep"``.
    user : str, default "advrob"
        Who needs it, for the message (``"advrob sweeps"``, ``"advrob's figures"``).

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    ImportError
        ``module`` is not installed; the message ends in the install command, e.g.
        ``pip install 'advrob[sweep]'``.

    Examples
    --------
    >>> require("math", "sweep").sqrt(4.0)
    2.0
    >>> require("not_a_module_anywhere", "sweep", "advrob sweeps")
    Traceback (most recent call last):
    ...
    ImportError: advrob sweeps need not_a_module_anywhere, which is not installed: pip install 'advrob[sweep]'
    """
    try:
        return importlib.import_module(module)
    except ImportError as err:
        verb = "need" if user.endswith("s") else "needs"
        raise ImportError(f"{user} {verb} {module}, which is not installed: pip install 'advrob[{extra}]'") from err
