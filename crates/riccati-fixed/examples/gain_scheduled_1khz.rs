//! A gain-scheduled loop at 1 kHz: two masses coupled by a spring whose stiffness varies with
//! an operating point; every cycle re-solves the 4-state LQR game of Lemma 1 (verified, no
//! allocation) for the current stiffness and applies `u = F x`. Prints the worst-case and the
//! median solve time over 10,000 cycles (10 s of simulated time; the loop is not paced to the
//! wall clock, it measures how much of each 1 ms period the solve would take).
//!
//! `cargo run --release -p riccati-fixed --example gain_scheduled_1khz`

use riccati_fixed::{lemma1, SMatrix};
use std::time::Instant;

const DT: f64 = 1e-3;
const CYCLES: usize = 10_000;
const GAMMA: f64 = 5.0;

/// Forward-Euler discretization of `x = [p1, v1, p2, v2]` with spring `k` between the masses,
/// light damping, control force on mass 1 and a disturbance force on mass 2.
fn plant(k: f64) -> (SMatrix<f64, 4, 4>, SMatrix<f64, 4, 1>, SMatrix<f64, 4, 1>) {
    let c = 0.2;
    #[rustfmt::skip]
    let ac = SMatrix::<f64, 4, 4>::new(
        0.0, 1.0, 0.0, 0.0,
        -k, -c, k, c,
        0.0, 0.0, 0.0, 1.0,
        k, c, -k, -c,
    );
    let a = SMatrix::<f64, 4, 4>::identity() + ac * DT;
    let b2 = SMatrix::<f64, 4, 1>::new(0.0, DT, 0.0, 0.0);
    let b1 = SMatrix::<f64, 4, 1>::new(0.0, 0.0, 0.0, DT);
    (a, b1, b2)
}

fn main() {
    let q = SMatrix::<f64, 4, 4>::from_diagonal(&nalgebra::Vector4::new(10.0, 1.0, 10.0, 1.0)) * DT;
    let r = SMatrix::<f64, 1, 1>::new(1e-2 * DT);
    let b0 = SMatrix::<f64, 4, 4>::identity() * DT.sqrt();
    let mut x = SMatrix::<f64, 4, 1>::new(0.1, 0.0, -0.1, 0.0);
    let mut times = Vec::with_capacity(CYCLES);
    let mut refused = 0;
    let mut f = SMatrix::<f64, 1, 4>::zeros();
    for cycle in 0..CYCLES {
        let t = cycle as f64 * DT;
        // The operating point moves the stiffness between 2 and 8 N/m.
        let k = 5.0 + 3.0 * (2.0 * std::f64::consts::PI * 0.2 * t).sin();
        let (a, b1, b2) = plant(k);
        let start = Instant::now();
        let sol = lemma1::<f64, 4, 1, 1, 2, 4>(&a, &b0, &b1, &b2, &q, &r, GAMMA * DT.sqrt());
        times.push(start.elapsed().as_secs_f64());
        match sol {
            Ok(sol) => f = sol.f,
            // Keep the last verified gain; a real controller would also raise a fault.
            Err(_) => refused += 1,
        }
        let d = 0.05 * (2.0 * std::f64::consts::PI * 1.3 * t).sin();
        x = a * x + b2 * (f * x) + b1 * d;
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{CYCLES} cycles: worst-case solve {:.2} us, median {:.2} us, 99.9th percentile {:.2} us (1 ms budget); \
         {refused} refused; final |x| = {:.3e}",
        times[CYCLES - 1] * 1e6,
        times[CYCLES / 2] * 1e6,
        times[CYCLES * 999 / 1000] * 1e6,
        x.norm()
    );
    assert_eq!(refused, 0, "every cycle's game must be solvable at this level");
}
