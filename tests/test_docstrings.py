"""Every public function of the package documents its Parameters, Returns, Raises and Examples
(numpydoc), and its Examples are doctests that ``pytest --doctest-modules python/advrob`` runs.

Public: listed in the ``__all__`` of a module of the package (private modules and release
0.1's deprecated aliases excluded, as they only re-export). A function without parameters
needs no Parameters section; a generator has Yields instead of Returns. A function that
raises nothing of its own says so in its Raises section. An example too slow for the doctest
run (well over a second) is marked ``# doctest: +SKIP``, its docstring says why, and its
function is listed in ``SKIPPED`` below, so that skipping stays the exception.
"""

from __future__ import annotations

import doctest
import functools
import importlib
import inspect
import pkgutil

import pytest
from numpydoc.docscrape import FunctionDoc

import advrob

# Release 0.1's flat modules: aliases that re-export other modules' functions.
DEPRECATED = {"bounds", "experiments", "figures", "cartpole_sim", "demo", "hinf", "mixed"}
# Functions with an example marked ``# doctest: +SKIP``, each for the time it takes (its
# docstring says how long). Exact: a skip not listed here, or a listed function that skips
# nothing, fails.
SKIPPED = {
    "advrob.paper.figure1.plot_figure1",  # rendering, about 1.5 s
    "advrob.paper.figure2.plot_figure2",  # rendering nine panels, about 2 s
    "advrob.paper.figure3.figure3_data",  # Algorithm 2 on the cart-pole, about 2 s per design
    "advrob.paper.figure4.figure4_data",  # the mixed H2/H-infinity design and a simulation, about 10 s
    "advrob.paper.figure4.plot_figure4",  # needs figure4_data's rows
    "advrob.paper.figures.reproduce",  # a whole figure on the quick grid, several seconds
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
    if not any(line.lstrip().startswith(">>>") for line in doc["Examples"]):
        missing.append("Examples")
    return missing


@functools.cache
def _module_doctests(module: str) -> dict:
    """The doctests ``--doctest-modules`` collects from ``module``, by name."""
    return {t.name: t for t in doctest.DocTestFinder().find(importlib.import_module(module))}


def _doctest(fn) -> doctest.DocTest | None:
    """The doctest of ``fn`` as collected from the module that defines it."""
    return _module_doctests(fn.__module__).get(f"{fn.__module__}.{fn.__qualname__}")


def test_the_scan_finds_the_public_functions():
    assert len(FUNCTIONS) > 80
    assert {"advrob.sweep.engine.sweep", "advrob.paper.figure2.figure2_data", "advrob.riccati.dare"} <= set(FUNCTIONS)
    assert {"advrob.paper.grids.on_grid", "advrob.paper.tradeoff.tradeoff_data"} <= set(FUNCTIONS)  # the engine split
    assert SKIPPED <= set(FUNCTIONS)


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_public_function_documents_parameters_returns_raises_and_examples(name):
    assert _missing(FUNCTIONS[name]) == []


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_public_function_examples_run_as_doctests(name):
    test = _doctest(FUNCTIONS[name])
    assert test is not None and test.examples, f"{name}: no doctest collected from its module"
    skips = [e.source for e in test.examples if e.options.get(doctest.SKIP)]
    assert bool(skips) == (name in SKIPPED), f"{name}: skipped examples {skips}; SKIPPED must list exactly those"
