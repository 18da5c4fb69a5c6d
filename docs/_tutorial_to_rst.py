"""Render ``examples/tutorial.ipynb`` (stored with its outputs) as ``_generated/tutorial.rst``.

The notebook is the single source of the tutorial: this page shows its markdown, its code and
the outputs and figures of its last execution, without pandoc. Only the markdown subset the
notebook uses is converted: ``#`` headings, paragraphs, lists, ``**bold**``, ``*italic*``,
```code```, ``$math$`` and ``$$display math$$``.
"""

from __future__ import annotations

import base64
import re
from pathlib import Path

import nbformat

HEADINGS = {1: "=", 2: "-", 3: "~"}


def _inline(text: str) -> str:
    parts = re.split(r"(`[^`]+`|\$[^$]+\$)", text)
    out = []
    for k, p in enumerate(parts):
        role = None
        if p.startswith("`") and p.endswith("`") and len(p) > 1:
            role = "``" + p[1:-1] + "``"
        elif p.startswith("$") and p.endswith("$") and len(p) > 1:
            role = ":math:`" + p[1:-1].strip() + "`"
        if role is None:
            out.append(p)
            continue
        # reST needs inline markup separated from adjacent word characters
        if out and re.search(r"\w$", out[-1]):
            role = "\\ " + role
        nxt = parts[k + 1] if k + 1 < len(parts) else ""
        if re.match(r"\w", nxt):
            role = role + "\\ "
        out.append(role)
    return "".join(out)


def _markdown(src: str) -> str:
    blocks = []
    for block in re.split(r"\n\s*\n", src.strip()):
        if block.startswith("$$") and block.rstrip().endswith("$$"):
            math = block.strip()[2:-2].strip()
            blocks.append(".. math::\n\n" + "\n".join("   " + ln for ln in math.splitlines()))
            continue
        m = re.match(r"^(#+) (.*)$", block)
        if m and "\n" not in block:
            title = _inline(m.group(2))
            blocks.append(title + "\n" + HEADINGS[len(m.group(1))] * len(title))
            continue
        # a paragraph may contain a display equation in the middle
        pieces = re.split(r"(\$\$.*?\$\$)", block, flags=re.S)
        for piece in pieces:
            if not piece.strip():
                continue
            if piece.startswith("$$"):
                blocks.append(".. math::\n\n" + "\n".join("   " + ln for ln in piece[2:-2].strip().splitlines()))
            else:
                blocks.append(_inline(piece.strip()))
    return "\n\n".join(blocks)


def _indent(text: str) -> str:
    return "\n".join(("   " + ln) if ln.strip() else "" for ln in text.rstrip().splitlines())


def render(notebook: Path, outdir: Path) -> Path:
    nb = nbformat.read(notebook, as_version=4)
    outdir.mkdir(parents=True, exist_ok=True)
    parts = [
        ".. This file is generated from examples/tutorial.ipynb by docs/_tutorial_to_rst.py; do not edit.",
        "",
    ]
    fig = 0
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "markdown":
            parts.append(_markdown(cell.source))
            if i == 0:
                parts.append(
                    "This page is the notebook ``examples/tutorial.ipynb`` with the outputs of its last "
                    "run; open the notebook to run it yourself (it is executed in the test suite by "
                    "``examples/test_tutorial.py``)."
                )
        elif cell.cell_type == "code":
            parts.append(".. code-block:: python\n\n" + _indent(cell.source))
            for out in cell.get("outputs", []):
                if out.output_type == "stream":
                    parts.append(".. code-block:: text\n\n" + _indent(out.text))
                elif out.output_type in ("execute_result", "display_data"):
                    data = out.get("data", {})
                    if "image/png" in data:
                        name = f"tutorial_fig{fig}.png"
                        (outdir / name).write_bytes(base64.b64decode(data["image/png"]))
                        parts.append(f".. image:: {name}\n   :alt: figure {fig + 1} of the tutorial")
                        fig += 1
                    elif "text/plain" in data:
                        parts.append(".. code-block:: text\n\n" + _indent(data["text/plain"]))
    target = outdir / "tutorial.rst"
    text = "\n\n".join(parts) + "\n"
    if not target.exists() or target.read_text() != text:
        target.write_text(text)
    return target
