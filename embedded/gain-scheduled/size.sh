#!/usr/bin/env bash
# The gain-scheduled loop's release binary with and without std: the host example
# `gain_scheduled_1khz` (x86_64 Linux, std: timing, printing, panics that unwind) in the
# workspace's release profile and in this firmware's (fat LTO, one codegen unit, abort on
# panic), and this firmware (thumbv7em-none-eabihf, no std, no alloc), for a Cortex-M4F and
# with target-cpu=cortex-m7 (hardware f64; the layout run-qemu.sh m7 uses). Prints binutils' `size`
# columns (text = code and read-only data, what goes to flash; data + bss = static RAM) and the
# stripped file size of each.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$here/../.."
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# llvm-strip reads both the x86_64 and the ARM binary; GNU strip only its host's.
strip_tool="$(command -v llvm-strip || command -v strip)"
report() {  # label, binary
    "$strip_tool" -o "$tmp/stripped" "$2"
    printf '%-50s %s; stripped file %7d bytes\n' "$1" \
        "$(size "$2" | awk 'NR == 2 {printf "text %7d  data %6d  bss %6d", $1, $2, $3}')" \
        "$(stat -c %s "$tmp/stripped")"
}

host_target="${CARGO_TARGET_DIR:-$root/target}"
(cd "$root" && cargo build --release --quiet -p riccati-fixed --example gain_scheduled_1khz)
report "host example, std (workspace release profile)" "$host_target/release/examples/gain_scheduled_1khz"
(cd "$root" && CARGO_PROFILE_RELEASE_LTO=fat CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 \
    CARGO_PROFILE_RELEASE_PANIC=abort CARGO_TARGET_DIR="$tmp/host" \
    cargo build --release --quiet -p riccati-fixed --example gain_scheduled_1khz)
report "host example, std (the firmware's profile)" "$tmp/host/release/examples/gain_scheduled_1khz"
# Its own target directory (run-qemu.sh builds there too, with the `qemu` feature).
(cd "$here" && env -u CARGO_TARGET_DIR cargo build --release --quiet)
report "firmware, no std (thumbv7em-none-eabihf)" "$here/target/thumbv7em-none-eabihf/release/gain-scheduled"
(cd "$here" && env -u CARGO_TARGET_DIR FIRMWARE_MEMORY=memory-mps2-an500.x cargo build --release --quiet \
    --target-dir "$here/target/m7" \
    --config 'target.thumbv7em-none-eabihf.rustflags=["-C","target-cpu=cortex-m7"]')
report "firmware, no std, target-cpu=cortex-m7" "$here/target/m7/thumbv7em-none-eabihf/release/gain-scheduled"
