#!/usr/bin/env bash
# Every test: the Rust crate's unit, integration and doc tests, pytest on the built package
# (suite, tutorial notebook, doctests), and the documentation build.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$root"
"$root/scripts/bootstrap.sh"
cargo test --release --workspace --exclude advrob-py
# pytest exits 5 when it collects nothing; set -e turns that into a failure too.
# tests/: the suite; examples/test_tutorial.py executes the tutorial notebook; the doctests are
# the docstrings' Examples sections.
"$root/.venv/bin/python" -m pytest tests examples/test_tutorial.py --doctest-modules python/advrob "$@"
# The documentation must build with no warnings (-W).
"$root/.venv/bin/python" -m sphinx -W -q -b html docs docs/_build/html
