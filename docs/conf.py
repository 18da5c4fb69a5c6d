"""Sphinx configuration for the advrob documentation.

Build (warnings are errors)::

    .venv/bin/python -m sphinx -W -b html docs docs/_build/html
"""

import advrob

project = "advrob"
author = "the advrob developers"
copyright = "2026, the advrob developers"
release = advrob.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
]

exclude_patterns = ["_build"]
root_doc = "index"

autodoc_member_order = "bysource"
autodoc_typehints = "none"

numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_static_path = []

# The tutorial page is rendered from the executed notebook, so the site and the notebook
# cannot drift apart (see _tutorial_to_rst.py).
import sys
from pathlib import Path

_here = Path(__file__).resolve().parent
sys.path.insert(0, str(_here))
from _tutorial_to_rst import render  # noqa: E402

render(_here.parent / "examples" / "tutorial.ipynb", _here / "_generated")
exclude_patterns += ["_tutorial_to_rst.py"]
