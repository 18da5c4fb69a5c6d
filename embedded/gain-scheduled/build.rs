//! Give the linker the memory layout as `OUT_DIR/memory.x`, which cortex-m-rt's `link.x`
//! includes: `memory-stm32f4.x` (an STM32F4-class Cortex-M4F), or the file named by
//! `FIRMWARE_MEMORY` (`run-qemu.sh m7`: `memory-mps2-an500.x`). No file in this directory is
//! called `memory.x`: the linker would find it there first, whatever is chosen.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let layout = env::var("FIRMWARE_MEMORY").unwrap_or_else(|_| "memory-stm32f4.x".into());
    fs::copy(&layout, out.join("memory.x")).unwrap_or_else(|e| panic!("{layout} beside build.rs: {e}"));
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed={layout}");
    println!("cargo:rerun-if-env-changed=FIRMWARE_MEMORY");
}
