"""Every public function of the package documents its Parameters, Returns and Raises (numpydoc).

Public: listed in the ``__all__`` of a module of the package (private modules and release
0.1's deprecated aliases excluded, as they only re-export). A function without parameters
needs no Parameters section; a generator has Yields instead of Returns. A function that
raises nothing of its own says so in its Raises section.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest
from numpydoc.docscrape import FunctionDoc

import advrob

# Release 0.1's flat modules: aliases that re-export other modules' functions.
DEPRECATED = {"bounds", "experiments", "figures", "cartpole_sim", "demo", "hinf", "mixed"}


def _public_modules():
    yield advrob
    for info in pkgutil.walk_packages(advrob.__path__, "advrob."):
        parts = info.name.split(".")
        if any(p.startswith("_") for p in parts) or (len(parts) == 2 and parts[1] in DEPRECATED):
            continue
        yield importlib.import_module(info.name)


def _public_functions():
    found = {}
    for module in _public_modules():
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if inspect.isfunction(obj):
                found.setdefault(f"{obj.__module__}.{obj.__qualname__}", obj)
    return found


FUNCTIONS = _public_functions()


def _missing(fn) -> list:
    doc = FunctionDoc(fn)
    missing = []
    if inspect.signature(fn).parameters and not doc["Parameters"]:
        missing.append("Parameters")
    if not (doc["Returns"] or doc["Yields"]):
        missing.append("Returns")
    if not doc["Raises"]:
        missing.append("Raises")
    return missing


def test_the_scan_finds_the_public_functions():
    assert len(FUNCTIONS) > 80
    assert {"advrob.sweep.engine.sweep", "advrob.paper.figure2.figure2_data", "advrob.riccati.dare"} <= set(FUNCTIONS)


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_public_function_documents_parameters_returns_and_raises(name):
    assert _missing(FUNCTIONS[name]) == []
