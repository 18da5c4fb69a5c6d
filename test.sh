#!/usr/bin/env bash
# Every test: the Rust crates' format, lints and docs; the core's unit, integration and doc tests
# and examples with debug assertions on; pytest on the built package (suite, tutorial notebook,
# doctests); and the documentation build. Arguments go to pytest (e.g. ./test.sh -q -x).
# Each step prints its name and, when done, its wall time; the timeline closes the run.
#
# Builds, and what they share (the rest of the time is running tests):
#   ci            the extension pytest loads (scripts/bootstrap.sh with ADVROB_PROFILE=ci,
#                 maturin; skipped when nothing changed), cargo test and the examples: one build
#                 of the dependencies and of riccati (Cargo.toml's [profile.ci]: optimized, debug
#                 assertions and overflow checks in our crates, so pytest runs them too)
#   dev, check    clippy and rustdoc: one feature set for both (every feature of the workspace),
#                 so the dependencies are checked once
# ./run.sh's release build is kept beside the ci one in .venv, so neither is rebuilt when the
# other runs.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$root"

timeline=()
step_start=0
step_name=""
step() {
    finish_step
    step_name="$1"
    step_start=$SECONDS
    printf 'test.sh: %s\n' "$step_name" >&2
}
finish_step() {
    if [ -n "$step_name" ]; then
        timeline+=("$(printf '%5ds  %s' $((SECONDS - step_start)) "$step_name")")
    fi
    step_name=""
}
trap 'finish_step; [ ${#timeline[@]} -gt 0 ] && printf "test.sh: timeline (wall time per step)\n" >&2 && printf "  %s\n" "${timeline[@]}" >&2 && printf "  %5ds  total\n" "$SECONDS" >&2' EXIT

step "bootstrap (.venv and the extension, profile ci)"
ADVROB_PROFILE=ci "$root/scripts/bootstrap.sh"

# The Rust core as a product: formatted, lint-free, documented, footprint without rayon/pyo3.
features=(--features riccati/nalgebra,riccati/parallel)
step "cargo fmt --check"
cargo fmt --all --check
step "cargo clippy (workspace, all targets, all features)"
cargo clippy --workspace --all-targets "${features[@]}" -- -D warnings
step "cargo doc (riccati, all features, -D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps "${features[@]}"
step "riccati's dependency footprint"
if cargo tree -p riccati -e normal | grep -qE "rayon|pyo3"; then
    echo "riccati must not depend on rayon or pyo3" >&2
    exit 1
fi
# The tests and examples of both crates in one invocation with the extension's package selected
# (its library is not tested: test = false): cargo then resolves every dependency's features as
# for the extension, and reuses the extension's build of the dependencies and of riccati.
ci_build=(--profile ci -p riccati -p riccati-fixed -p advrob-py --features riccati/nalgebra,riccati/parallel)
step "cargo test --profile ci (riccati, riccati-fixed)"
cargo test "${ci_build[@]}"
step "riccati's examples (profile ci)"
cargo build "${ci_build[@]}" --examples --quiet
examples_dir="$(cargo metadata --format-version 1 --no-deps | "$root/.venv/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')/ci/examples"
for ex in lqr_cartpole robust_design robust_predictor; do
    "$examples_dir/$ex" > /dev/null
done
# The fixed-size, allocation-free path without std, for a bare-metal Cortex-M4F: the crate, and
# the 1 kHz example's loop as firmware (embedded/gain-scheduled), run on QEMU's Cortex-M4F and
# Cortex-M7 (f64 at 1 kHz) and on the M4F in f32 at 100 Hz when qemu-system-arm is installed,
# each held to the host example's figures for the same loop. rustup adds the target's
# `core` (about 20 MB) if it is missing; without rustup or its network, the host build with
# nalgebra's std off is all that is checked.
step "riccati-fixed without std (thumbv7em-none-eabihf, firmware, QEMU)"
thumb=thumbv7em-none-eabihf
if ! rustup target list --installed 2>/dev/null | grep -qx "$thumb"; then
    rustup target add "$thumb" || echo "test.sh: could not add $thumb; checking the host no_std build only" >&2
fi
if rustup target list --installed 2>/dev/null | grep -qx "$thumb"; then
    cargo build -p riccati-fixed --target "$thumb"
    # In its directory: cargo reads the firmware's target and linker script from the
    # .cargo/config.toml there, not beside a --manifest-path.
    (
        cd embedded/gain-scheduled
        cargo fmt --check
        cargo clippy --locked --release -- -D warnings
        cargo clippy --locked --release --features qemu -- -D warnings
        cargo clippy --locked --release --features qemu,f32 -- -D warnings
        cargo build --locked --release
    )
    if command -v qemu-system-arm > /dev/null; then
        # "N refused; final |x| = ...", the outcome both print.
        outcome() { sed -n 's/.*; \([0-9]* refused; final .*\)/\1/p'; }
        # core, precision, the host example's arguments for the same loop
        for run in "m4f f64 f64 1000" "m7 f64 f64 1000" "m4f f32 f32 100"; do
            read -r core precision host_precision host_rate <<< "$run"
            host="$("$examples_dir/gain_scheduled_1khz" "$host_precision" "$host_rate" | outcome)"
            qemu_out="$(embedded/gain-scheduled/run-qemu.sh "$core" "$precision")"
            printf 'test.sh: host example (%s, %s Hz): %s\ntest.sh: firmware on QEMU (%s): %s\n' \
                "$host_precision" "$host_rate" "$host" "$core" "$qemu_out" >&2
            if [ -z "$host" ] || [ "$host" != "$(printf '%s\n' "$qemu_out" | outcome)" ]; then
                echo "test.sh: the firmware's loop on QEMU ($core, $precision) does not end as the host example's" >&2
                exit 1
            fi
        done
    else
        echo "test.sh: qemu-system-arm not installed; the firmware is built, not run" >&2
    fi
else
    cargo build -p riccati-fixed --no-default-features
fi

# Lint the Python (rules in pyproject.toml; no formatter is run).
"$root/.venv/bin/ruff" check python tests benches examples
"$root/.venv/bin/mypy"  # the package, strictly ([tool.mypy] in pyproject.toml)
# pytest exits 5 when it collects nothing; set -e turns that into a failure too.
# tests/: the suite; examples/test_tutorial.py executes the tutorial notebook; the doctests are
# the docstrings' Examples sections.
step "pytest (suite, tutorial notebook, doctests)"
"$root/.venv/bin/python" -m pytest tests examples/test_tutorial.py --doctest-modules python/advrob "$@"
# The documentation must build with no warnings (-W).
step "sphinx (-W)"
"$root/.venv/bin/python" -m sphinx -W -q -b html docs docs/_build/html
finish_step
