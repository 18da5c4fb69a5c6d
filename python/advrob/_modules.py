"""Module plumbing: subpackages imported on first use, and the deprecated old import paths.

``import advrob`` loads the library only; :mod:`advrob.paper`, :mod:`advrob.sweep` and
:mod:`advrob.baselines` (and the modules under them) are imported when first named, so what
they import (pandas, the cart-pole simulation, the LMI baseline) costs nothing until then.
The flat layout of release 0.1 (``advrob.bounds``, ``advrob.experiments``, ...) is kept for
one release by small modules that warn and re-export the new module's names.
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any, Callable, Dict, Iterable, List, Mapping


def lazy_submodules(package: str, names: Iterable[str], aliases: Mapping[str, str] = {}) -> Callable[[str], Any]:
    """A module ``__getattr__`` importing the named submodules of ``package`` on first access.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    names : iterable of str
        Submodules of ``package`` (``"sweep"`` imports ``package + ".sweep"``).
    aliases : mapping of str to str, optional
        Further attribute names and the full module path each stands for.

    Returns
    -------
    callable
        ``__getattr__(name)`` for the package (PEP 562).

    Raises
    ------
    AttributeError
        From the returned function, for a name that is neither a submodule nor an alias.
    """
    modules = {name: f"{package}.{name}" for name in names}
    modules.update(aliases)

    def __getattr__(name: str) -> Any:
        if name in modules:
            return importlib.import_module(modules[name])
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__


def deprecated_alias(namespace: Dict[str, Any], *modules: str) -> List[str]:
    """Make the module whose ``globals()`` is ``namespace`` a deprecated alias of ``modules``.

    Warns once, naming the new path, and copies each new module's public names (its
    ``__all__``) into ``namespace``.

    Parameters
    ----------
    namespace : dict
        The deprecated module's ``globals()``.
    *modules : str
        Where its contents live now; the first is the one the warning names.

    Returns
    -------
    list of str
        The names copied, for the deprecated module's ``__all__``.

    Raises
    ------
    ImportError
        A new module cannot be imported.

    Warns
    -----
    DeprecationWarning
        Naming the old and the new path; the old one goes in the next release.
    """
    old = namespace["__name__"]
    warnings.warn(
        f"{old} is deprecated and will be removed in the next release: import {modules[0]} instead",
        DeprecationWarning,
        stacklevel=3,
    )
    names: List[str] = []
    for name in modules:
        module = importlib.import_module(name)
        namespace.update({k: getattr(module, k) for k in module.__all__})
        names += [k for k in module.__all__ if k not in names]
    return names
