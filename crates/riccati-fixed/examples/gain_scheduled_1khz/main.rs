//! A gain-scheduled loop at 1 kHz: two masses coupled by a spring whose stiffness varies with
//! an operating point; every cycle re-solves the 4-state LQR game of Lemma 1 (verified, no
//! allocation) for the current stiffness and applies `u = F x`. Prints the worst-case and the
//! median solve time over 10,000 cycles (10 s of simulated time; the loop is not paced to the
//! wall clock, it measures how much of each 1 ms period the solve would take).
//!
//! `cargo run --release -p riccati-fixed --example gain_scheduled_1khz`; the same loop
//! (`two_mass.rs`) without `std` for a Cortex-M4F is `embedded/gain-scheduled`.

mod two_mass;

use std::time::Instant;
use two_mass::{Loop, CYCLES};

fn main() {
    let mut control = Loop::new();
    let mut times = Vec::with_capacity(CYCLES);
    for cycle in 0..CYCLES {
        let plant = Loop::scheduled_plant(cycle);
        let start = Instant::now();
        let solved = control.solve(&plant);
        times.push(start.elapsed().as_secs_f64());
        control.apply(cycle, &plant, solved);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{CYCLES} cycles: worst-case solve {:.2} us, median {:.2} us, 99.9th percentile {:.2} us (1 ms budget); \
         {} refused; final |x| = {:.3e}",
        times[CYCLES - 1] * 1e6,
        times[CYCLES / 2] * 1e6,
        times[CYCLES * 999 / 1000] * 1e6,
        control.refused,
        control.x.norm()
    );
    assert_eq!(control.refused, 0, "every cycle's game must be solvable at this level");
}
