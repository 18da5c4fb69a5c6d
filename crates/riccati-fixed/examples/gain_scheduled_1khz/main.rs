//! A gain-scheduled loop at 1 kHz: two masses coupled by a spring whose stiffness varies with
//! an operating point; every cycle re-solves the 4-state LQR game of Lemma 1 (verified, no
//! allocation) for the current stiffness and applies `u = F x`. Prints the worst-case and the
//! median solve time over 10,000 cycles (10 s of simulated time; the loop is not paced to the
//! wall clock, it measures how much of each 1 ms period the solve would take).
//!
//! `cargo run --release -p riccati-fixed --example gain_scheduled_1khz [f64|f32] [rate in Hz]`
//! (default `f64 1000`): the precision the game is solved in and the sampling rate. At 1 kHz
//! `f32` refuses every cycle (the closed loop is too near the unit circle for `f32` to verify);
//! at 100 Hz it solves them all. The same loop (`two_mass.rs`) without `std` for a Cortex-M is
//! `embedded/gain-scheduled`.

mod two_mass;

use std::time::Instant;
use two_mass::{Loop, CYCLES};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let precision = args.first().map_or("f64", String::as_str);
    let rate_hz: f64 = match args.get(1) {
        Some(v) => v
            .parse()
            .expect("the second argument is the sampling rate in Hz, a number"),
        None => 1000.0,
    };
    assert!(
        rate_hz.is_finite() && rate_hz > 0.0,
        "the sampling rate must be positive, not {rate_hz}"
    );
    match precision {
        "f64" => run::<f64>(rate_hz),
        "f32" => run::<f32>(rate_hz),
        other => panic!("the first argument is the precision, f64 or f32, not {other:?}"),
    }
}

fn run<T: riccati_fixed::Real>(rate_hz: f64) {
    let mut control = Loop::new(rate_hz);
    let mut times = Vec::with_capacity(CYCLES);
    for cycle in 0..CYCLES {
        let plant = control.scheduled_plant(cycle);
        let start = Instant::now();
        let solved = control.solve::<T>(&plant);
        times.push(start.elapsed().as_secs_f64());
        control.apply(cycle, &plant, solved);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{CYCLES} cycles ({}, {rate_hz} Hz): worst-case solve {:.2} us, median {:.2} us, 99.9th percentile {:.2} us \
         ({:.0} us budget); {} refused; final |x| = {:.3e}",
        core::any::type_name::<T>(),
        times[CYCLES - 1] * 1e6,
        times[CYCLES / 2] * 1e6,
        times[CYCLES * 999 / 1000] * 1e6,
        1e6 / rate_hz,
        control.refused,
        control.x.norm()
    );
    assert_eq!(control.refused, 0, "every cycle's game must be solvable at this level");
}
