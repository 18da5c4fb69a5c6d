#!/usr/bin/env bash
# Every test: the Rust crate's lint, docs, unit, integration, doc tests and examples; pytest on
# the built package (suite, tutorial notebook, doctests); and the documentation build.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$root"
"$root/scripts/bootstrap.sh"

# The Rust core as a product: formatted, lint-free, documented, footprint without rayon/pyo3.
cargo fmt --all --check
cargo clippy --workspace --all-targets -- -D warnings
cargo clippy -p riccati --all-targets --features nalgebra,parallel -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc -p riccati --no-deps --features nalgebra,parallel
if cargo tree -p riccati -e normal | grep -qE "rayon|pyo3"; then
    echo "riccati must not depend on rayon or pyo3" >&2
    exit 1
fi
cargo test --release -p riccati --features nalgebra,parallel
cargo test --release -p riccati-fixed && if rustup target list --installed 2>/dev/null | grep -qx thumbv7em-none-eabihf; then cargo build -p riccati-fixed --target thumbv7em-none-eabihf; else cargo build -p riccati-fixed --no-default-features; fi
for ex in lqr_cartpole robust_design robust_predictor; do
    cargo run --release --quiet -p riccati --example "$ex" > /dev/null
done

# pytest exits 5 when it collects nothing; set -e turns that into a failure too.
# tests/: the suite; examples/test_tutorial.py executes the tutorial notebook; the doctests are
# the docstrings' Examples sections.
"$root/.venv/bin/python" -m pytest tests examples/test_tutorial.py --doctest-modules python/advrob "$@"
# The documentation must build with no warnings (-W).
"$root/.venv/bin/python" -m sphinx -W -q -b html docs docs/_build/html
