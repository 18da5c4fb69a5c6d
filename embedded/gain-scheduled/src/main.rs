//! The host example `gain_scheduled_1khz`'s loop as Cortex-M firmware: 10,000 cycles of
//! Lemma 1's verified 4-state game re-solved for the scheduled stiffness, without `std`,
//! `alloc` or a heap (`riccati_fixed` on the stack, `libm` for the elementary functions); in
//! `f64` at 1 kHz, or with `--features f32` in `f32` at 100 Hz.
//!
//! A bare board has no console: by default the loop's outcome is kept alive with `black_box`
//! (so that nothing is optimized away) and the core then idles; this build's size is what
//! `../size.sh` reports. With `--features qemu` the outcome (cycles refused, the final `|x|`,
//! which the host example prints too), the stack's high-water mark and the instructions per
//! solve go out through semihosting, and the program exits with a failure status if any cycle
//! was refused: `../run-qemu.sh`.
#![no_std]
#![no_main]

// The panic handler: halt (a controller's watchdog would reset the core).
use panic_halt as _;

#[path = "../../../crates/riccati-fixed/examples/gain_scheduled_1khz/two_mass.rs"]
mod two_mass;

use core::hint::black_box;
use two_mass::{Loop, CYCLES};

/// The precision the game is solved in, and the loop's rate: `f64` at 1 kHz by default; with
/// `--features f32`, `f32` at 100 Hz (at 1 kHz the loop is too near the unit circle for `f32`
/// to verify, and every cycle would be refused).
#[cfg(not(feature = "f32"))]
type Precision = f64;
#[cfg(not(feature = "f32"))]
const RATE_HZ: f64 = 1000.0;
#[cfg(feature = "f32")]
type Precision = f32;
#[cfg(feature = "f32")]
const RATE_HZ: f64 = 100.0;

#[cortex_m_rt::entry]
fn main() -> ! {
    #[cfg(feature = "qemu")]
    let (painted, mut clock) = (stack::paint(), count::Instructions::start());
    let mut control = Loop::new(RATE_HZ);
    for cycle in 0..CYCLES {
        let plant = control.scheduled_plant(black_box(cycle));
        #[cfg(feature = "qemu")]
        let solved = clock.time(|| control.solve::<Precision>(&plant));
        #[cfg(not(feature = "qemu"))]
        let solved = control.solve::<Precision>(&plant);
        control.apply(cycle, &plant, solved);
    }
    #[cfg(feature = "qemu")]
    report(&control, stack::high_water(painted), &clock);
    #[cfg(not(feature = "qemu"))]
    black_box((control.x, control.refused));
    loop {
        core::hint::spin_loop();
    }
}

/// The outcome on the semihosting console, and the exit status: failure if a cycle was refused.
#[cfg(feature = "qemu")]
fn report(control: &Loop, stack_bytes: usize, clock: &count::Instructions) {
    use cortex_m_semihosting::{debug, hprintln};
    hprintln!(
        "{} cycles ({}, {} Hz); {} refused; final |x| = {:.3e}",
        CYCLES,
        core::any::type_name::<Precision>(),
        RATE_HZ,
        control.refused,
        control.x.norm()
    );
    hprintln!("stack high-water mark: {} bytes", stack_bytes);
    let (least, mean, most) = clock.summary();
    hprintln!(
        "instructions per solve: least {:.0}, mean {:.0}, most {:.0} ({:.4} SysTick ticks per \
         instruction)",
        least,
        mean,
        most,
        clock.ticks_per_instruction()
    );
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

/// Instructions executed per solve, read off SysTick under QEMU's `-icount` (virtual time
/// advances by a fixed step per instruction, and SysTick counts that time). The ticks per
/// instruction are calibrated on `cortex_m::asm::delay(n)`, whose loop is `n + 2`
/// instructions, so the figure does not depend on the clock QEMU gives the board.
#[cfg(feature = "qemu")]
mod count {
    use cortex_m::peripheral::{syst::SystClkSource, SYST};

    /// SysTick's reload value: its 24-bit maximum (a solve must take fewer ticks).
    const RELOAD: u32 = 0x00FF_FFFF;
    /// Instructions in the calibration: `delay(CALIBRATION - 2)`.
    const CALIBRATION: u32 = 2_000_000;

    /// SysTick running, its ticks per instruction, and the solves timed so far.
    pub struct Instructions {
        ticks_per_instruction: f64,
        least: f64,
        most: f64,
        sum: f64,
        count: u32,
    }

    /// Ticks between two readings of the down-counter (at most one wrap).
    fn elapsed(start: u32, end: u32) -> u32 {
        start.wrapping_sub(end) & RELOAD
    }

    impl Instructions {
        /// Start SysTick on the core clock and calibrate it.
        pub fn start() -> Self {
            let mut syst = cortex_m::Peripherals::take().expect("taken once, at start").SYST;
            syst.set_clock_source(SystClkSource::Core);
            syst.set_reload(RELOAD);
            syst.clear_current();
            syst.enable_counter();
            let start = SYST::get_current();
            cortex_m::asm::delay(CALIBRATION - 2);
            let ticks = elapsed(start, SYST::get_current());
            Self {
                ticks_per_instruction: f64::from(ticks) / f64::from(CALIBRATION),
                least: f64::INFINITY,
                most: 0.0,
                sum: 0.0,
                count: 0,
            }
        }

        /// Run `f`, recording the instructions it took.
        pub fn time<R>(&mut self, f: impl FnOnce() -> R) -> R {
            let start = SYST::get_current();
            let out = f();
            let n = f64::from(elapsed(start, SYST::get_current())) / self.ticks_per_instruction;
            self.least = self.least.min(n);
            self.most = self.most.max(n);
            self.sum += n;
            self.count += 1;
            out
        }

        /// The calibration: SysTick ticks per instruction.
        pub fn ticks_per_instruction(&self) -> f64 {
            self.ticks_per_instruction
        }

        /// `(least, mean, most)` instructions per timed call.
        pub fn summary(&self) -> (f64, f64, f64) {
            (self.least, self.sum / f64::from(self.count.max(1)), self.most)
        }
    }
}
