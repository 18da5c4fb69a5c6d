"""docs/paper_index.rst: every entry resolves to a Rust item and a Python function that exist
and document an equation (a failure names the stale entry)."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
INDEX = ROOT / "docs" / "paper_index.rst"
CRATE = ROOT / "crates" / "riccati" / "src"


def rows():
    """``(paper, rust, python)`` for each row of the list-table after the header."""
    cells = re.findall(r"^   (?:\*|\s) - (.*)$", INDEX.read_text(), flags=re.M)
    table = [cells[i : i + 3] for i in range(0, len(cells), 3)]
    assert table and table[0] == ["Paper", "Rust (``riccati``)", "Python (``advrob``)"], table[:1]
    return table[1:]


ROWS = rows()


def literal(cell: str) -> str | None:
    m = re.fullmatch(r"``([^`]+)``", cell.strip())
    return m.group(1) if m else None


def rust_source(path: str) -> str:
    """The doc comment and signature of ``riccati::module::item`` in the crate's sources."""
    parts = path.split("::")
    assert parts[0] == "riccati" and len(parts) == 3, path
    module, item = parts[1], parts[2]
    candidates = [CRATE / f"{module}.rs", CRATE / module / "mod.rs"]
    files = [f for f in candidates if f.exists()]
    assert files, f"{path}: no source file for module {module}"
    text = files[0].read_text()
    m = re.search(rf"((?:^\s*///.*\n)+)(?:^\s*#\[.*\n)*^pub fn {item}\b", text, flags=re.M)
    assert m, f"{path}: no documented `pub fn {item}` in {files[0].relative_to(ROOT)}"
    return m.group(1)


@pytest.mark.parametrize("paper,rust,python", ROWS, ids=[r[0][:40] for r in ROWS])
def test_entry_resolves_and_documents_its_equation(paper, rust, python):
    target = literal(python)
    assert target, f"{paper}: the Python cell must be a literal path"
    module, _, name = target.rpartition(".")
    obj = getattr(importlib.import_module(module), name)
    doc = obj.__doc__ or ""
    assert ":math:" in doc or ".. math::" in doc, f"{target}: its docstring states no equation"
    path = literal(rust)
    if path is None:
        assert "Python only" in rust, f"{paper}: a Rust cell is a path or says Python only"
        return
    comment = rust_source(path)
    assert re.search(r"[=<>]|\b(tr|rho|min|max)\b", comment), f"{path}: its doc comment states no equation"
