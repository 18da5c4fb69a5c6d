"""Progress bars appear only on a terminal: a pipe or a log file gets no tqdm redraws (no
carriage returns), and one helper, :mod:`advrob._progress`, makes that decision for every bar
of the package."""

from __future__ import annotations

import io
import os
import re
import struct
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import advrob
from advrob import _progress
from advrob.paper import cartpole_sim, extras

PACKAGE = Path(advrob.__file__).resolve().parent
tqdm = pytest.importorskip("tqdm")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class _NoIsatty:
    def write(self, text: str) -> int:
        return len(text)


def test_wanted_only_when_requested_and_on_a_terminal():
    assert _progress.wanted(True, _Terminal())
    assert not _progress.wanted(False, _Terminal())
    assert not _progress.wanted(True, io.StringIO())
    assert not _progress.wanted(True, _NoIsatty())
    closed = io.StringIO()
    closed.close()
    assert not _progress.wanted(True, closed)


def test_wanted_reads_stderr_when_called(monkeypatch):
    monkeypatch.setattr(sys, "stderr", _Terminal())
    assert _progress.wanted(True)
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert not _progress.wanted(True)


CALL_SITES = {
    "figure loops": lambda: extras._progress([1, 2, 3], "test", True),
    "design batches": lambda: extras._progress_bar(3, "test", True),
    "cart-pole steps": lambda: cartpole_sim._steps(3, True),
    "sweep": lambda: _progress.bar(True, "sweep", "advrob sweeps", total=3),
}


@pytest.mark.parametrize("site", sorted(CALL_SITES))
def test_each_call_site_draws_a_bar_on_a_terminal_only(monkeypatch, site):
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    shown = CALL_SITES[site]()
    assert isinstance(shown, tqdm.tqdm)
    shown.close()
    assert "\r" in terminal.getvalue()
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert not isinstance(CALL_SITES[site](), tqdm.tqdm)


def test_no_module_but_the_helper_makes_a_tqdm_bar():
    # Anything that builds a bar itself would skip the terminal check.
    makers = re.compile(r"tqdm\(|\.tqdm\b|require\(\s*[\"']tqdm")
    found = {str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if makers.search(p.read_text())}
    assert found == {"_progress.py"}


def _plant(path: Path) -> None:
    p = advrob.examples.integrator("state_feedback", 0.5)
    np.savez(path, A=p.A, B0=p.B0, B1=p.B1, B2=p.B2, Q=np.eye(2), R=np.eye(1))


SWEEP = """
example = "integrator"
output = "out.csv"

[params]
setting = ["state_feedback"]
rho = [0.5, 1.0]

[budgets]
design = [0.0, 0.05]
eval = [0.1]
"""

COMMANDS = {
    "reproduce": ["reproduce", "--quick", "--figure", "1", "--out", "figs"],
    "tradeoff": ["tradeoff", "plant.npz", "--designs", "3", "--out", "curves"],
    "sweep": ["sweep", "study.toml", "--workers", "1"],
}


@pytest.fixture
def workdir(tmp_path):
    _plant(tmp_path / "plant.npz")
    (tmp_path / "study.toml").write_text(SWEEP)
    return tmp_path


def _run(args, cwd: Path, stderr) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "advrob", *args], cwd=cwd, stdout=subprocess.PIPE, stderr=stderr)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_piped_stderr_gets_no_progress_bar(workdir, command):
    done = _run(COMMANDS[command], workdir, subprocess.PIPE)
    out, err = done.communicate(timeout=120)
    assert done.returncode == 0, err
    assert b"\r" not in err and b"\r" not in out
    assert err == b"", err


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_terminal_gets_the_progress_bar(workdir, command):
    pty = pytest.importorskip("pty")
    master, slave = pty.openpty()
    # A terminal 80 columns wide, as a user's: a fresh pty reports 0 columns.
    fcntl, termios = pytest.importorskip("fcntl"), pytest.importorskip("termios")
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    chunks = []

    def drain():  # a pty's buffer is small: read while the command runs
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # the command closed its end
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=drain)
    reader.start()
    try:
        done = _run(COMMANDS[command], workdir, slave)
        os.close(slave)
        done.communicate(timeout=120)
    finally:
        reader.join(timeout=10)
        os.close(master)
    assert done.returncode == 0
    assert b"\r" in b"".join(chunks)
