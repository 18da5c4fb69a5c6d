#!/usr/bin/env bash
# Run the firmware (built with `--features qemu`) on QEMU, with semihosting for its output and
# exit status: the loop's outcome (the figures the host example prints too), the stack's
# high-water mark and the instructions per solve (`-icount shift=0`: virtual time advances one
# step per instruction, which SysTick counts). The exit status is non-zero if any cycle's game
# was refused or the program did not finish within five minutes. Needs qemu-system-arm
# (Debian: qemu-system-arm).
#
#   ./run-qemu.sh       Cortex-M4F: `netduinoplus2` (STM32F405, 1 MiB flash at 0x08000000, RAM
#                       at 0x20000000, as memory-stm32f4.x); f64 in software (about 60 s here)
#   ./run-qemu.sh m7    Cortex-M7 with a double-precision FPU: `mps2-an500`, built with
#                       `target-cpu=cortex-m7` and memory-mps2-an500.x into target/m7
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
case "${1:-m4f}" in
    m4f)
        machine=netduinoplus2
        target_dir="$here/target"
        build=(cargo build --release --locked --quiet --features qemu)
        ;;
    m7)
        machine=mps2-an500
        target_dir="$here/target/m7"
        # Appended to .cargo/config.toml's flags (its linker script stays).
        build=(env FIRMWARE_MEMORY=memory-mps2-an500.x cargo build --release --locked --quiet
            --features qemu --config 'target.thumbv7em-none-eabihf.rustflags=["-C","target-cpu=cortex-m7"]')
        ;;
    *)
        echo "run-qemu.sh: the core is m4f (default) or m7, not '$1'" >&2
        exit 2
        ;;
esac
CARGO_TARGET_DIR="$target_dir" "${build[@]}"
timeout 300 qemu-system-arm -machine "$machine" -nographic -monitor none -serial none \
    -icount shift=0 -semihosting-config enable=on,target=native \
    -kernel "$target_dir/thumbv7em-none-eabihf/release/gain-scheduled"
