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
# Docstrings still without Parameters, Returns and Raises sections: the typed boundary (issue 17,
# item 1) rewrote these functions and their numpydoc sections are still to be written. Strict, so
# each entry must be removed as soon as its docstring is complete.
# Strict: once one is complete, its entry here must go.
PENDING = {
    "advrob.evaluation.closed_loop",
    "advrob.evaluation.nominal_cost",
    "advrob.evaluation.soft_cost",
    "advrob.evaluation.adversarial_cost",
    "advrob.evaluation.adversarial_cost_details",
    "advrob.evaluation.hinf_norm",
    "advrob.synthesis.lqr",
    "advrob.synthesis.lqg",
    "advrob.synthesis.kalman_predictor",
    "advrob.synthesis.lemma1",
    "advrob.synthesis.gamma_min",
    "advrob.synthesis.soft_robust_controller",
    "advrob.synthesis.robust_controller",
    "advrob.synthesis.soft_robust_design",
}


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
    assert PENDING <= set(FUNCTIONS)


@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason="numpydoc sections not yet written (issue 17)")) if n in PENDING else n
     for n in sorted(FUNCTIONS)],
)
def test_public_function_documents_parameters_returns_and_raises(name):
    assert _missing(FUNCTIONS[name]) == []
