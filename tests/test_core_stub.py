"""``python/advrob/_core.pyi`` describes the built extension: ``mypy.stubtest advrob._core``.

The stub is the typed contract of the boundary (every class, getter and function of
``advrob._core``); stubtest imports the extension and fails on anything missing from either
side or typed differently at runtime.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

pytest.importorskip("mypy", reason="mypy is pinned in requirements-dev.txt")


def test_stub_matches_the_extension():
    run = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "advrob._core"], capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, run.stdout + run.stderr
