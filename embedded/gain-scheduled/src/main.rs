//! The host example `gain_scheduled_1khz`'s loop as Cortex-M4F firmware: 10,000 cycles of
//! Lemma 1's verified 4-state game re-solved for the scheduled stiffness, without `std`,
//! `alloc` or a heap (`riccati_fixed` on the stack, `libm` for the elementary functions).
//!
//! A bare board has no console: by default the loop's outcome is kept alive with `black_box`
//! (so that nothing is optimized away) and the core then idles; this build's size is what
//! `../size.sh` reports. With `--features qemu` the outcome (cycles refused, the final `|x|`,
//! which the host example prints too) goes out through semihosting and the program exits with
//! a failure status if any cycle was refused: `../run-qemu.sh`.
#![no_std]
#![no_main]

// The panic handler: halt (a controller's watchdog would reset the core).
use panic_halt as _;

#[path = "../../../crates/riccati-fixed/examples/gain_scheduled_1khz/two_mass.rs"]
mod two_mass;

use core::hint::black_box;
use two_mass::{Loop, CYCLES};

#[cortex_m_rt::entry]
fn main() -> ! {
    #[cfg(feature = "qemu")]
    let painted = stack::paint();
    let mut control = Loop::new();
    for cycle in 0..CYCLES {
        let plant = Loop::scheduled_plant(black_box(cycle));
        let solved = control.solve(&plant);
        control.apply(cycle, &plant, solved);
    }
    #[cfg(feature = "qemu")]
    report(&control, stack::high_water(painted));
    #[cfg(not(feature = "qemu"))]
    black_box((control.x, control.refused));
    loop {
        core::hint::spin_loop();
    }
}

/// The outcome on the semihosting console, and the exit status: failure if a cycle was refused.
#[cfg(feature = "qemu")]
fn report(control: &Loop, stack_bytes: usize) {
    use cortex_m_semihosting::{debug, hprintln};
    hprintln!(
        "{} cycles: {} refused; final |x| = {:.3e}",
        CYCLES,
        control.refused,
        control.x.norm()
    );
    hprintln!("stack high-water mark: {} bytes", stack_bytes);
    debug::exit(if control.refused == 0 {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
}

/// The stack the loop needs, measured by painting: every word between the end of the static
/// data (`__sheap`, cortex-m-rt's heap start; there is no heap) and a little below the current
/// stack pointer is set to a pattern before the loop, and the deepest word no longer holding
/// it afterwards is as far as the stack grew.
#[cfg(feature = "qemu")]
mod stack {
    const PATTERN: u32 = 0xDEAD_BEEF;
    /// Left unpainted below the stack pointer: the painting's own frame.
    const MARGIN: usize = 256;

    extern "C" {
        static __sheap: u32;
        static _stack_start: u32;
    }

    fn bottom() -> usize {
        // Only the symbols' addresses are taken, never their (nonexistent) values.
        core::ptr::addr_of!(__sheap) as usize
    }

    fn top() -> usize {
        core::ptr::addr_of!(_stack_start) as usize
    }

    /// Paint the free stack; returns where the painting stopped.
    #[inline(never)]
    pub fn paint() -> usize {
        let local = 0u32;
        let sp = core::hint::black_box(&local) as *const u32 as usize;
        let end = (sp - MARGIN) & !3;
        let mut p = bottom();
        while p < end {
            // Unused RAM below the live stack: nothing else reads or writes it.
            unsafe { core::ptr::write_volatile(p as *mut u32, PATTERN) };
            p += 4;
        }
        end
    }

    /// Bytes of stack used since [`paint`]: from the top of RAM down to the deepest
    /// overwritten word.
    pub fn high_water(painted: usize) -> usize {
        let mut p = bottom();
        while p < painted && unsafe { core::ptr::read_volatile(p as *const u32) } == PATTERN {
            p += 4;
        }
        top() - p
    }
}
