//! The timing loop of `benches/rust_two_builds.py`: `riccati::dare` on 64 seeded problems,
//! repeated. The driver copies this file into each build's `crates/riccati/examples/`, so it
//! uses only the API every version of the crate has (`riccati::dare`, `DareOptions::default`,
//! `DareSolution::x`).
//!
//! `rust_dare_loop N M REPS`: `A` uniform in `+-1.2/sqrt(N)`, `B` (`N x M`) uniform in `+-1`
//! (a 64-bit LCG seeded with 11), `Q = I`, `R = I`. Prints one line,
//! `solved S of P, checksum C, T us/solve`: `C` is the sum of `|X_ij|` over the solved
//! problems, which two builds that solve the same problems must agree on.

use faer::Mat;
use std::time::Instant;

/// Uniform in `[-1, 1)` from a 64-bit LCG (Knuth's MMIX constants).
fn uniform(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

fn arg(k: usize, name: &str) -> usize {
    let usage = "usage: rust_dare_loop N M REPS";
    let text = std::env::args().nth(k).unwrap_or_else(|| panic!("{usage}: {name} missing"));
    text.parse().unwrap_or_else(|_| panic!("{usage}: {name} = {text:?} is not a count"))
}

fn main() {
    let (n, m, reps) = (arg(1, "N"), arg(2, "M"), arg(3, "REPS"));
    let mut seed = 11u64;
    let w = 1.2 / (n as f64).sqrt();
    let problems: Vec<(Mat<f64>, Mat<f64>)> = (0..64)
        .map(|_| {
            let a = Mat::from_fn(n, n, |_, _| w * uniform(&mut seed));
            (a, Mat::from_fn(n, m, |_, _| uniform(&mut seed)))
        })
        .collect();
    let (q, r) = (Mat::<f64>::identity(n, n), Mat::<f64>::identity(m, m));
    let opts = riccati::DareOptions::default();
    let solve = |(a, b): &(Mat<f64>, Mat<f64>)| {
        riccati::dare(std::hint::black_box(a.as_ref()), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts)
    };
    let answers: Vec<_> = problems.iter().map(solve).collect();
    let solved = answers.iter().filter(|s| s.is_ok()).count();
    let abs_sum = |x: &Mat<f64>| (0..n).map(|j| (0..n).map(|i| x[(i, j)].abs()).sum::<f64>()).sum::<f64>();
    let checksum: f64 = answers.iter().flatten().map(|s| abs_sum(&s.x)).sum();
    let start = Instant::now();
    for _ in 0..reps {
        for p in &problems {
            let _ = std::hint::black_box(solve(p));
        }
    }
    let us = start.elapsed().as_secs_f64() * 1e6 / (reps * problems.len()) as f64;
    println!("solved {solved} of {}, checksum {checksum:.15e}, {us:.4} us/solve", problems.len());
}
