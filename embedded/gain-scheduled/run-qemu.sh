#!/usr/bin/env bash
# Run the firmware (built with `--features qemu`) on QEMU, with semihosting for its output and
# exit status: the loop's outcome (the figures the host example prints too), the stack's
# high-water mark and the instructions per solve (`-icount shift=0`: virtual time advances one
# step per instruction, which SysTick counts). The exit status is non-zero if any cycle's game
# was refused or the program did not finish within five minutes. Needs qemu-system-arm
# (Debian: qemu-system-arm).
#
#   ./run-qemu.sh [m4f|m7] [f64|f32]
#
#   m4f (default)  Cortex-M4F: `netduinoplus2` (STM32F405, 1 MiB flash at 0x08000000, RAM at
#                  0x20000000, as memory-stm32f4.x); its FPU is single precision
#   m7             Cortex-M7 with a double-precision FPU: `mps2-an500`, built with
#                  `target-cpu=cortex-m7` and memory-mps2-an500.x
#   f64 (default)  the game in f64 at 1 kHz (on the M4F in software: about 60 s here)
#   f32            the game in f32 at 100 Hz (`--features f32`)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
core="${1:-m4f}"
precision="${2:-f64}"
features=qemu
case "$precision" in
    f64) ;;
    f32) features=qemu,f32 ;;
    *)
        echo "run-qemu.sh: the precision is f64 (default) or f32, not '$precision'" >&2
        exit 2
        ;;
esac
build=(cargo build --release --locked --quiet --features "$features")
case "$core" in
    m4f)
        machine=netduinoplus2
        ;;
    m7)
        machine=mps2-an500
        # Appended to .cargo/config.toml's flags (its linker script stays).
        build=(env FIRMWARE_MEMORY=memory-mps2-an500.x "${build[@]}"
            --config 'target.thumbv7em-none-eabihf.rustflags=["-C","target-cpu=cortex-m7"]')
        ;;
    *)
        echo "run-qemu.sh: the core is m4f (default) or m7, not '$core'" >&2
        exit 2
        ;;
esac
# One target directory per build, so that alternating runs do not rebuild each other's.
target_dir="$here/target/qemu-$core-$precision"
CARGO_TARGET_DIR="$target_dir" "${build[@]}"
timeout 300 qemu-system-arm -machine "$machine" -nographic -monitor none -serial none \
    -icount shift=0 -semihosting-config enable=on,target=native \
    -kernel "$target_dir/thumbv7em-none-eabihf/release/gain-scheduled"
