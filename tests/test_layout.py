"""The package layout: the library at the top, the paper, sweeps and baselines beside it,
imported on first use; release 0.1's flat module names kept for one release with a warning."""

from __future__ import annotations

import importlib
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import advrob

PACKAGE = Path(advrob.__file__).resolve().parent

# Release 0.1's module -> the modules its names live in now.
MOVED = {
    "advrob.bounds": ["advrob.paper.bounds"],
    "advrob.experiments": ["advrob.paper.experiments"] + [f"advrob.paper.figure{n}" for n in range(1, 5)],
    "advrob.figures": ["advrob.paper.figures", "advrob.paper.plotting"] + [f"advrob.paper.figure{n}" for n in range(1, 5)],
    "advrob.cartpole_sim": ["advrob.paper.cartpole_sim"],
    "advrob.demo": ["advrob.paper.demo"],
    "advrob.hinf": ["advrob.baselines.hinf"],
    "advrob.mixed": ["advrob.baselines.mixed"],
}


def _fresh_import(name: str):
    sys.modules.pop(name, None)
    if "." in name:
        parent, _, child = name.rpartition(".")
        vars(sys.modules[parent]).pop(child, None)
    return importlib.import_module(name)


@pytest.mark.parametrize("old", sorted(MOVED))
def test_old_paths_warn_and_give_the_new_objects(old):
    with pytest.warns(DeprecationWarning, match=rf"{old} is deprecated.*import {MOVED[old][0]} instead"):
        shim = _fresh_import(old)
    for new in MOVED[old]:
        module = importlib.import_module(new)
        for name in module.__all__:
            assert getattr(shim, name) is getattr(module, name), (old, new, name)


def test_old_design_cache_name_warns():
    from advrob.paper import experiments

    with pytest.warns(DeprecationWarning, match="DesignCache"):
        assert experiments.Designer is experiments.DesignCache


def test_examples_is_a_public_alias_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        examples = _fresh_import("advrob.examples")
        assert advrob.examples.integrator is advrob.paper.examples.integrator
    assert examples.__all__ == advrob.paper.examples.__all__
    assert all(getattr(examples, n) is getattr(advrob.paper.examples, n) for n in examples.__all__)


def test_subpackages_are_reached_by_attribute_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert callable(advrob.sweep.sweep)
        assert advrob.paper.figure2.figure2_data is importlib.import_module("advrob.paper.figure2").figure2_data
        assert advrob.baselines.mixed.mixed_h2_hinf is importlib.import_module("advrob.baselines.mixed").mixed_h2_hinf
        assert advrob.paper.bounds.gamma_inf is importlib.import_module("advrob.paper.bounds.ingredients").gamma_inf
    with pytest.raises(AttributeError, match="no attribute 'not_a_module'"):
        advrob.paper.not_a_module  # noqa: B018 -- the attribute access is the test


def test_import_advrob_loads_only_the_library():
    code = "import sys, advrob; print(sorted(m for m in sys.modules if m.startswith('advrob')))"
    out = subprocess.run([sys.executable, "-W", "error", "-c", code], capture_output=True, text=True, check=True).stdout
    loaded = set(eval(out))
    for lazy in ("advrob.sweep", "advrob.paper", "advrob.baselines.mixed", "advrob.examples", "advrob.paper.cartpole_sim"):
        assert lazy not in loaded, loaded
    assert "advrob.baselines.hinf" in loaded  # advrob.hinf_synthesis and friends are top-level names


def test_no_source_module_is_over_600_lines():
    sizes = {str(p.relative_to(PACKAGE)): len(p.read_text().splitlines()) for p in PACKAGE.rglob("*.py")}
    assert {p: n for p, n in sizes.items() if n > 600} == {}
