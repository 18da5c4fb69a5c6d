#!/usr/bin/env bash
# Every test: the Rust crate's unit, integration and doc tests, then pytest on the built package.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$root"
"$root/scripts/bootstrap.sh"
cargo test --release --workspace --exclude advrob-py
# pytest exits 5 when it collects nothing; set -e turns that into a failure too.
"$root/.venv/bin/python" -m pytest tests "$@"
