"""The ``advrob`` command on user mistakes and on runs that produce nothing, as a user sees it:
a real process, its exit status, its stderr and the files it leaves.

A mistake is one line on stderr naming it and exit status 2, never a traceback, and nothing
written; a run in which every design failed is exit status 1 with the reason in plain words.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import advrob
import advrob.sweep as sw

TINY = """
example = "integrator"
output = "out.csv"

[params]
setting = ["SETTING"]
rho = RHO

[budgets]
design = [0.0, 0.05]
eval = [0.1]
"""


def advrob_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "advrob.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=60)


def save_plant(path: Path, rho: float = 0.5, **extra) -> None:
    p = advrob.examples.integrator("state_feedback", rho)
    np.savez(path, A=p.A, B0=p.B0, B1=p.B1, B2=p.B2, Q=np.eye(2), R=np.eye(1), **extra)


@pytest.fixture
def workdir(tmp_path):
    """A directory with a good plant, a good config and the files mistakes are made of."""
    save_plant(tmp_path / "good.npz")
    np.savez(tmp_path / "keys.npz", A=np.eye(2), B=np.ones((2, 1)))
    np.save(tmp_path / "array.npy", np.eye(2))
    (tmp_path / "text.npz").write_text("not an archive\n")
    (tmp_path / "afile").write_text("")
    (tmp_path / "taken.csv").mkdir()
    good = TINY.replace("SETTING", "state_feedback")
    (tmp_path / "good.toml").write_text(good.replace("RHO", "[0.5]"))
    (tmp_path / "output5.toml").write_text(good.replace("RHO", "[0.5]").replace('output = "out.csv"', "output = 5"))
    (tmp_path / "huge.toml").write_text(good.replace("RHO", "{ linspace = [0.1, 1.0, 1_000_000_000_000] }"))
    (tmp_path / "nofile.toml").write_text('plant_file = "missing.npz"\n[budgets]\ndesign = [0.0]\n')
    (tmp_path / "textfile.toml").write_text('plant_file = "text.npz"\n[budgets]\ndesign = [0.0]\n')
    return tmp_path


MISTAKES = [
    (["tradeoff", "missing.npz"], "plant file missing.npz does not exist"),
    (["tradeoff", "text.npz"], "plant file text.npz is not an .npz archive of numeric matrices"),
    (["tradeoff", "array.npy"], "plant file array.npy is not an .npz archive"),
    (["tradeoff", "keys.npz"], "keys ['A', 'B'] match no plant form"),
    (["tradeoff", "good.npz", "--eps-eval", "nan"], "argument --eps-eval: a budget must be a finite number >= 0, got nan"),
    (["tradeoff", "good.npz", "--eps-eval", "-1"], "argument --eps-eval"),
    (["tradeoff", "good.npz", "--designs", "1"], "argument --designs: a curve needs from 2"),
    (["tradeoff", "good.npz", "--designs", "1000000000000"], "argument --designs"),
    (["tradeoff", "good.npz", "--out", "afile/sub"], "--out afile/sub cannot be used as a directory: afile is not a directory"),
    (["tradeoff", "good.npz", "--out", "afile"], "afile is not a directory"),
    (["sweep", "missing.toml"], "config missing.toml: No such file or directory"),
    (["sweep", "output5.toml"], "`output` must be a file name ending in .csv or .parquet, got 5"),
    (["sweep", "huge.toml"], "n = 1,000,000,000,000 values, more than a grid may have"),
    (["sweep", "nofile.toml"], "does not exist"),
    (["sweep", "textfile.toml"], "is not an .npz archive"),
    (["sweep", "good.toml", "--out", "out.xlsx"], "output out.xlsx must end in .csv or .parquet"),
    (["sweep", "good.toml", "--out", "taken.csv"], "output taken.csv is a directory"),
    (["sweep", "good.toml", "--out", "afile/out.csv"], "output afile/out.csv cannot be written: afile is not a directory"),
    (["sweep", "good.toml", "--workers", "0"], "argument `workers` must be an integer >= 1"),
    (["sweep", "good.toml", "--workers", "many"], "argument --workers: invalid int value"),
    (["reproduce", "--figure", "9", "--out", "figs"], "no figure [9]"),
    (["reproduce", "--out", "afile/figs"], "afile is not a directory"),
]


@pytest.mark.parametrize("args, problem", MISTAKES, ids=[" ".join(a) for a, _ in MISTAKES])
def test_a_mistake_is_one_line_and_status_2(workdir, args, problem):
    before = sorted(p.name for p in workdir.iterdir())
    done = advrob_cli(*args, "--no-progress", cwd=workdir)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.startswith(f"advrob {args[0]}: error: ") and problem in done.stderr, done.stderr
    assert done.stdout == ""
    assert sorted(p.name for p in workdir.iterdir()) == before  # nothing written, no directory made


def test_tradeoff_of_an_unstabilizable_plant_says_so_and_writes_nothing(workdir):
    save_plant(workdir / "rho0.npz", rho=0.0)  # x_1 is an integrator the input does not reach
    done = advrob_cli("tradeoff", "rho0.npz", "--designs", "3", "--out", "new/curves", "--no-progress", cwd=workdir)
    assert done.returncode == 1 and done.stderr.count("\n") == 1, done.stderr
    assert done.stderr.startswith("advrob tradeoff: error: all 3 designs failed: (A, B2) is not stabilizable: ")
    assert "Riccati" not in done.stderr and "eigenvalues of the extended" not in done.stderr  # the core's words
    assert not (workdir / "new").exists()


@pytest.mark.parametrize(
    "setting, reason",
    [("state_feedback", "(A, B2) is not stabilizable"), ("state_prediction", "(A, C2) is not detectable")],
)
def test_a_sweep_in_which_every_row_failed_says_why_and_writes_nothing(workdir, setting, reason):
    (workdir / "fails.toml").write_text(TINY.replace("SETTING", setting).replace("RHO", "[0.0]"))
    done = advrob_cli("sweep", "fails.toml", "--out", "new/deeper/fails.csv", "--no-progress", cwd=workdir)
    assert done.returncode == 1 and done.stderr.count("\n") == 1, done.stderr
    assert done.stderr.startswith(f"advrob sweep: error: all 2 rows failed; setting = '{setting}', rho = 0.0: {reason}: ")
    assert "Riccati" not in done.stderr
    assert not (workdir / "new").exists()  # neither the table nor the checkpoint nor the directories


def test_a_sweep_in_which_some_rows_failed_writes_them(workdir):
    (workdir / "some.toml").write_text(TINY.replace("SETTING", "state_feedback").replace("RHO", "[0.0, 0.5]"))
    done = advrob_cli("sweep", "some.toml", "--no-progress", cwd=workdir)
    assert done.returncode == 0, done.stderr
    table = sw.read_table(workdir / "out.csv")
    assert list(table.status) == ["design_failed"] * 2 + ["ok"] * 2


def test_a_repaired_checkpoint_is_one_warning_line(workdir):
    study = sw.load_study(workdir / "good.toml", workdir / "out.csv")
    g = study.grid
    sw.sweep("integrator", list(g.plants), g.eps_design, g.eps_eval, checkpoint=study.checkpoint, workers=1, progress=False)
    with study.checkpoint.open("a") as fh:
        fh.write('{"point": 1, "rows": []}\n')  # not a point's rows
    lines = study.checkpoint.read_text().splitlines()
    study.checkpoint.write_text("\n".join([lines[0], lines[1], lines[3]]) + "\n")  # point 1 (one thread: in order) replaced
    done = advrob_cli("sweep", "good.toml", "--no-progress", cwd=workdir)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("advrob sweep: warning: checkpoint "), done.stderr
    assert "dropped its last line 3 (point 1 has 0 rows, the grid has 1 evaluation budgets)" in done.stderr
    assert len(sw.read_table(workdir / "out.csv")) == 2
