#!/usr/bin/env bash
# The main job: build advrob into .venv (first run only) and run `advrob` (default:
# `advrob reproduce`, which regenerates the paper's figures 1-3 into figures/).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$root/scripts/bootstrap.sh"
exec "$root/.venv/bin/advrob" "$@"
