//! `cargo bench -p riccati`: dare and dlyap on seeded random systems, one size grid, and the
//! reverse-mode derivative of dare against its forward solve (`dare_vjp/vjp` vs `dare_vjp/forward`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const SIZES: [usize; 8] = [2, 4, 8, 16, 32, 64, 128, 256];

fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| {
        let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
        let u2: f64 = rng.gen::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    })
}

fn scaled(rng: &mut ChaCha8Rng, n: usize, rho: f64) -> Mat<f64> {
    let a = randn(rng, n, n);
    let r = riccati::check::spectral_radius(a.as_ref()).expect("eigenvalues");
    a * faer::Scale(rho / r)
}

fn bench_dare(c: &mut Criterion) {
    let mut group = c.benchmark_group("dare");
    for &n in &SIZES {
        let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
        let m = (n / 4).max(1);
        let a = scaled(&mut rng, n, 1.2);
        let b = randn(&mut rng, n, m);
        let q = Mat::<f64>::identity(n, n);
        let r = Mat::<f64>::identity(m, m);
        let opts = riccati::DareOptions::default();
        group.bench_with_input(BenchmarkId::new("fresh", n), &n, |bch, _| {
            bch.iter(|| riccati::dare(black_box(a.as_ref()), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts));
        });
        // The control-loop pattern: one workspace, the gain recomputed every cycle.
        let mut ws = riccati::DareWorkspace::new(n);
        group.bench_with_input(BenchmarkId::new("workspace", n), &n, |bch, _| {
            bch.iter(|| ws.solve(black_box(a.as_ref()), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts));
        });
    }
    group.finish();
}

fn bench_dlyap(c: &mut Criterion) {
    let mut group = c.benchmark_group("dlyap");
    for &n in &SIZES {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + n as u64);
        let a = scaled(&mut rng, n, 0.95);
        let w = Mat::<f64>::identity(n, n);
        group.bench_with_input(BenchmarkId::new("fresh", n), &n, |bch, _| {
            bch.iter(|| riccati::dlyap(black_box(a.as_ref()), w.as_ref()));
        });
        let mut ws = riccati::LyapWorkspace::new(n);
        group.bench_with_input(BenchmarkId::new("workspace", n), &n, |bch, _| {
            bch.iter(|| ws.dlyap(black_box(a.as_ref()), w.as_ref()));
        });
    }
    group.finish();
}

/// The VJP reuses the forward solution: its cost should be about one Stein solve on the loop.
fn bench_dare_vjp(c: &mut Criterion) {
    use riccati::sensitivity::{dare_vjp, DareData};
    let mut group = c.benchmark_group("dare_vjp");
    for &n in &SIZES {
        let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
        let m = (n / 4).max(1);
        let a = scaled(&mut rng, n, 1.2);
        let b = randn(&mut rng, n, m);
        let q = Mat::<f64>::identity(n, n);
        let r = Mat::<f64>::identity(m, m);
        let opts = riccati::DareOptions::default();
        let data = DareData {
            a: a.as_ref(),
            b: b.as_ref(),
            q: q.as_ref(),
            r: r.as_ref(),
            s: None,
        };
        let sol = riccati::dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts).expect("dare");
        let x_bar = Mat::<f64>::identity(n, n);
        group.bench_with_input(BenchmarkId::new("forward", n), &n, |bch, _| {
            bch.iter(|| riccati::dare(black_box(a.as_ref()), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts));
        });
        group.bench_with_input(BenchmarkId::new("vjp", n), &n, |bch, _| {
            bch.iter(|| dare_vjp(black_box(data), &sol, x_bar.as_ref(), None));
        });
    }
    group.finish();
}

criterion_group!(benches, bench_dare, bench_dlyap, bench_dare_vjp);
criterion_main!(benches);
