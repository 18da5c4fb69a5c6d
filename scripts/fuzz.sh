#!/usr/bin/env bash
# Fuzz the riccati core's public entry points for a bounded time (not part of CI).
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
#
# Installs cargo-fuzz 0.13.2 if it is missing (needs the nightly toolchain), then runs each
# target (default: all of dare, dlyap, synthesis, constructors) for SECONDS_PER_TARGET seconds
# (default 60). An input that takes longer than FUZZ_TIMEOUT seconds (default 10) counts as a
# hang and, like a panic or an abort, fails the run; the offending input is kept under
# crates/riccati/fuzz/artifacts/<target>/ and can be replayed with
#   cargo +nightly fuzz run <target> <artifact>   (from crates/riccati/fuzz).
# Environment: FUZZ_TIMEOUT, FUZZ_SANITIZER (address | none, default address),
# FUZZ_JOBS (parallel fuzzing processes per target via -fork, default 1), CARGO_TARGET_DIR,
# FUZZ_DEBUG_ASSERTIONS=1 to build with debug assertions and overflow checks (cargo-fuzz's own
# default; off here because faer 0.24.4 trips them on empty matrices, e.g. `n - 1` in
# self_adjoint_evd_scratch, where the shipped release build wraps harmlessly).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(dare dlyap synthesis constructors)
timeout_s="${FUZZ_TIMEOUT:-10}"
sanitizer="${FUZZ_SANITIZER:-address}"
jobs="${FUZZ_JOBS:-1}"

if ! cargo +nightly --version >/dev/null 2>&1; then
    echo "fuzz.sh: the nightly toolchain is required (rustup toolchain install nightly)" >&2
    exit 2
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    echo "fuzz.sh: installing cargo-fuzz 0.13.2"
    cargo install cargo-fuzz --version 0.13.2 --locked
fi

cd "$root/crates/riccati/fuzz"
target_dir=()
[ -n "${CARGO_TARGET_DIR:-}" ] && target_dir=(--target-dir "$CARGO_TARGET_DIR")
# One build of all targets, in release like the shipped library (see FUZZ_DEBUG_ASSERTIONS).
build=(-O)
[ "${FUZZ_DEBUG_ASSERTIONS:-0}" = 1 ] && build=(-a)
cargo +nightly fuzz build "${build[@]}" -s "$sanitizer" "${target_dir[@]}"
fork=()
[ "$jobs" -gt 1 ] && fork=(-fork="$jobs")

status=0
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    log="artifacts/$t/last-run.log"
    echo "fuzz.sh: $t for ${seconds}s (timeout ${timeout_s}s per input)"
    if cargo +nightly fuzz run "${build[@]}" -s "$sanitizer" "${target_dir[@]}" "$t" "corpus/$t" -- \
        -max_total_time="$seconds" -timeout="$timeout_s" -rss_limit_mb=2048 -max_len=4096 \
        "${fork[@]}" -print_final_stats=1 >"$log" 2>&1; then
        result=ok
    else
        result=FAILED
        status=1
    fi
    execs="$(grep -a 'stat::number_of_executed_units' "$log" | awk '{s += $2} END {print s + 0}')"
    corpus="$(find "corpus/$t" -type f | wc -l)"
    echo "fuzz.sh: $t $result: $execs executions, corpus $corpus inputs (log: crates/riccati/fuzz/$log)"
    if [ "$result" = FAILED ]; then
        grep -a -m5 -E 'panicked|ERROR: libFuzzer|SUMMARY|Test unit written' "$log" || tail -20 "$log"
    fi
done
exit "$status"
