#!/usr/bin/env bash
# Run the firmware (built with `--features qemu`) on QEMU's `netduinoplus2` machine, an
# STM32F405 (Cortex-M4F, 1 MiB flash at 0x08000000, RAM at 0x20000000, as memory.x), with
# semihosting for its output and exit status: the loop's outcome (the figures the host example
# prints too), the stack's high-water mark and the instructions per solve (`-icount shift=0`:
# virtual time advances one step per instruction, which SysTick counts); the exit status is
# non-zero if any cycle's game was refused or the program did not finish within five minutes
# (the 10,000 cycles' f64 arithmetic in software, emulated, take about 60 s here). Needs
# qemu-system-arm (Debian: qemu-system-arm).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
cargo build --release --locked --quiet --features qemu
timeout 300 qemu-system-arm -machine netduinoplus2 -nographic -monitor none -serial none \
    -icount shift=0 -semihosting-config enable=on,target=native \
    -kernel target/thumbv7em-none-eabihf/release/gain-scheduled
