"""The command line as a new user meets it: ``python -m advrob``, ``--version``, the shipped
example configuration (``advrob sweep --example``) and a missing extra told in one line."""

import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

from advrob import cli

ROOT = Path(__file__).resolve().parents[1]


def run(*args, **kw):
    return subprocess.run([sys.executable, "-m", "advrob", *args], capture_output=True, text=True, timeout=120, **kw)


def test_python_m_advrob_and_version():
    done = run("--version")
    assert done.returncode == 0 and done.stdout.strip() == f"advrob {version('advrob')}"
    assert run("--help").stdout.startswith("usage: advrob")


def test_shipped_example_config_is_the_repository_example():
    from importlib.resources import files

    shipped = files("advrob") / "configs" / cli.EXAMPLE_CONFIGS["integrator"]
    assert shipped.read_text() == (ROOT / "examples" / "sweep_integrator.toml").read_text()


def test_sweep_example_writes_into_its_own_directory(tmp_path, monkeypatch):
    # The study `advrob sweep --example integrator` would run (running it takes a minute).
    import pandas as pd

    import advrob.sweep as sw

    studies = []
    monkeypatch.setattr(sw, "run_study", lambda study, **kw: studies.append(study) or pd.DataFrame({"status": ["ok"]}))
    monkeypatch.chdir(tmp_path)
    assert cli.main(["sweep", "--example", "integrator", "--no-progress"]) == 0
    (study,) = studies
    assert study.output == Path("advrob-out/sweep_integrator.csv") and len(study.grid.points()) == 3 * 18 * 11


def test_sweep_needs_a_config_or_an_example(tmp_path):
    done = run("sweep", cwd=tmp_path)
    assert done.returncode == cli.USAGE and done.stderr.count("\n") == 1
    assert "--example" in done.stderr


@pytest.mark.parametrize(
    "err, extra",
    [
        (ImportError("advrob's figures need matplotlib, which is not installed: pip install 'advrob[figures]'"), "figures"),
        (ModuleNotFoundError("No module named 'pandas'", name="pandas"), "sweep"),
        (ModuleNotFoundError("No module named 'scipy.signal'", name="scipy.signal"), "figures"),
    ],
)
def test_a_missing_extra_is_named(err, extra):
    assert f"pip install 'advrob[{extra}]'" in cli._missing_extra(err)
    assert cli._missing_extra(ModuleNotFoundError("No module named 'foo'", name="foo")) is None
