//! `cargo bench -p riccati-fixed --bench fixed_vs_peers`: fully verified fixed-size solves
//! (`riccati_fixed::dare`, f64 and f32) against multicalc 0.10's const-generic doubling (residual
//! check, no stability check) and the dynamic `riccati::dare`, in one criterion run, on the same
//! problems: A uniform in +-1.2/sqrt(n), B (n x n/2, at least one column) uniform in +-1, seeded;
//! Q = I, R = I. `riccati_dare` is `riccati::dare` as users call it (the fixed-size path first
//! at these sizes), `riccati_dare_general` its general path alone (`fast_path = false`).
//!
//! Before timing, every code solves the same 1,000 problems per size and a set of problems
//! without a stabilizing solution; the residual (the dynamic crate's normalization, evaluated in
//! f64 on the f64 data) and the closed-loop spectral radius of each returned X are printed.
//! Then `riccati_fixed` (f64) and multicalc are timed alternately in rounds on 64 of those
//! problems, and the median of the per-round ratios is printed: on a shared machine it moves
//! less than the ratio of two separate criterion measurements.

use criterion::{BenchmarkId, Criterion};
use faer::prelude::Solve;
use faer::Mat;
use multicalc::Matrix as McMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use riccati_fixed::{DareOptions, SMatrix};
use std::hint::black_box;

const REPORT_PROBLEMS: u64 = 1000;

/// One problem in every code's format.
struct Problem<const N: usize, const M: usize> {
    a: SMatrix<f64, N, N>,
    b: SMatrix<f64, N, M>,
}

impl<const N: usize, const M: usize> Problem<N, M> {
    fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let w = 1.2 / (N as f64).sqrt();
        Self {
            a: SMatrix::from_fn(|_, _| rng.gen_range(-w..w)),
            b: SMatrix::from_fn(|_, _| rng.gen_range(-1.0..1.0)),
        }
    }
    fn faer(&self) -> (Mat<f64>, Mat<f64>) {
        (
            Mat::from_fn(N, N, |i, j| self.a[(i, j)]),
            Mat::from_fn(N, M, |i, j| self.b[(i, j)]),
        )
    }
    fn mc<T: multicalc::Numeric>(&self, cast: fn(f64) -> T) -> (McMatrix<N, N, T>, McMatrix<N, M, T>) {
        (
            McMatrix::from_fn(|i, j| cast(self.a[(i, j)])),
            McMatrix::from_fn(|i, j| cast(self.b[(i, j)])),
        )
    }
}

/// The answers of the five codes (`None`: refused).
fn solve_all<const N: usize, const M: usize>(p: &Problem<N, M>) -> [(&'static str, Option<Mat<f64>>); 5] {
    let (q, r) = (SMatrix::<f64, N, N>::identity(), SMatrix::<f64, M, M>::identity());
    let fixed64 = riccati_fixed::dare(&p.a, &p.b, &q, &r, None, &DareOptions::default()).ok();
    let fixed32 = riccati_fixed::dare(
        &p.a.cast::<f32>(),
        &p.b.cast(),
        &q.cast(),
        &r.cast(),
        None,
        &DareOptions::default(),
    )
    .ok();
    let (a, b) = p.faer();
    let dynamic = riccati::dare(
        a.as_ref(),
        b.as_ref(),
        Mat::<f64>::identity(N, N).as_ref(),
        Mat::<f64>::identity(M, M).as_ref(),
        None,
        &riccati::DareOptions::default(),
    )
    .ok()
    .map(|s| s.x);
    let (ma, mb) = p.mc::<f64>(|x| x);
    let mc64 = multicalc::solve_discrete_riccati(ma, mb, McMatrix::identity(), McMatrix::identity()).ok();
    let (ma, mb) = p.mc::<f32>(|x| x as f32);
    let mc32 = multicalc::solve_discrete_riccati(ma, mb, McMatrix::identity(), McMatrix::identity()).ok();
    [
        (
            "riccati_fixed f64",
            fixed64.map(|s| Mat::from_fn(N, N, |i, j| s.x[(i, j)])),
        ),
        (
            "riccati_fixed f32",
            fixed32.map(|s| Mat::from_fn(N, N, |i, j| s.x[(i, j)] as f64)),
        ),
        ("multicalc f64", mc64.map(|x| Mat::from_fn(N, N, |i, j| x[(i, j)]))),
        (
            "multicalc f32",
            mc32.map(|x| Mat::from_fn(N, N, |i, j| x[(i, j)] as f64)),
        ),
        ("riccati::dare", dynamic),
    ]
}

/// `(relative residual, rho(A - BK))` of `x` on the f64 data (Q = I, R = I, S = 0), with the
/// dynamic crate's normalization and its balanced eigenvalue radius.
fn measure(a: &Mat<f64>, b: &Mat<f64>, x: &Mat<f64>) -> (f64, f64) {
    let (n, m) = (a.nrows(), b.ncols());
    let axa = a.transpose() * x * a;
    let axb = a.transpose() * x * b;
    let h = b.transpose() * x * b + Mat::<f64>::identity(m, m);
    let k = h.partial_piv_lu().solve(axb.transpose());
    let corr = &axb * &k;
    let res = Mat::<f64>::identity(n, n) + &axa - &corr - x;
    let scale = x.norm_l2() + (n as f64).sqrt() + axa.norm_l2() + corr.norm_l2();
    let rho = riccati::stability::spectral_radius((a - b * &k).as_ref()).unwrap_or(f64::NAN);
    (res.norm_l2() / scale, rho)
}

fn report_random<const N: usize, const M: usize>() {
    let mut rows: Vec<(&str, Vec<f64>, Vec<f64>, usize)> = Vec::new();
    for seed in 0..REPORT_PROBLEMS {
        let p = Problem::<N, M>::new(seed);
        let (a, b) = p.faer();
        for (i, (name, x)) in solve_all(&p).into_iter().enumerate() {
            if rows.len() <= i {
                rows.push((name, Vec::new(), Vec::new(), 0));
            }
            match x {
                Some(x) => {
                    let (res, rho) = measure(&a, &b, &x);
                    rows[i].1.push(res);
                    rows[i].2.push(rho);
                }
                None => rows[i].3 += 1,
            }
        }
    }
    println!("n = {N}, m = {M}, {REPORT_PROBLEMS} problems:");
    for (name, mut res, rho, refused) in rows {
        res.sort_by(f64::total_cmp);
        let med = res.get(res.len() / 2).copied().unwrap_or(f64::NAN);
        let worst = res.last().copied().unwrap_or(f64::NAN);
        let max_rho = rho.iter().copied().fold(0.0, f64::max);
        let unstable = rho.iter().filter(|&&r| r.is_nan() || r >= 1.0).count();
        println!(
            "  {name:18} residual median {med:.2e} max {worst:.2e}; max closed-loop rho {max_rho:.6}; \
             non-stabilizing answers {unstable}; refused {refused}"
        );
    }
}

/// Problems with no stabilizing solution: what each code returns.
fn report_refusals() {
    println!("problems without a stabilizing solution (B = [0; 1], R = 1):");
    let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    let cases = [
        (
            "unreachable mode at 1, unseen by Q",
            SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, 0.5),
            0.0,
        ),
        (
            "unreachable mode at -1, unseen by Q",
            SMatrix::<f64, 2, 2>::new(-1.0, 0.0, 0.0, 0.5),
            0.0,
        ),
        (
            "unreachable mode at 1.5, unseen by Q",
            SMatrix::<f64, 2, 2>::new(1.5, 0.0, 0.0, 0.5),
            0.0,
        ),
        (
            "unreachable mode at 1.5, seen by Q",
            SMatrix::<f64, 2, 2>::new(1.5, 0.0, 0.0, 0.5),
            1.0,
        ),
        (
            "unreachable stable-coupled mode at 1",
            SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.3, 0.5),
            0.0,
        ),
    ];
    for (what, a, q11) in cases {
        let q = SMatrix::<f64, 2, 2>::new(q11, 0.0, 0.0, 1.0);
        let p = Problem::<2, 1> { a, b };
        let (fa, fb) = p.faer();
        let fixed = riccati_fixed::dare(&a, &b, &q, &SMatrix::identity(), None, &DareOptions::default());
        let (ma, mb) = p.mc::<f64>(|x| x);
        let mq = McMatrix::from_fn(|i, j| q[(i, j)]);
        let mc = multicalc::solve_discrete_riccati(ma, mb, mq, McMatrix::identity());
        let fixed = match fixed {
            Ok(s) => format!("accepted, rho bound {:.6}", s.spectral_radius),
            Err(e) => format!("refused ({e})"),
        };
        let mc = match mc {
            Ok(x) => {
                let x = Mat::from_fn(2, 2, |i, j| x[(i, j)]);
                // The residual here is on Q = diag(q11, 1); measure() assumes Q = I, so only rho.
                let (_, rho) = measure(&fa, &fb, &x);
                format!("returned X (closed-loop rho {rho:.6})")
            }
            Err(e) => format!("refused ({e:?})"),
        };
        println!("  {what}:\n    riccati_fixed: {fixed}\n    multicalc:     {mc}");
    }
}

/// Problems per code and round of [`report_paired`], and its rounds.
const PAIRED_PROBLEMS: u64 = 64;
const PAIRED_ROUNDS: usize = 41;

/// `riccati_fixed::dare` (f64) and multicalc timed alternately, round after round, on the same
/// problems in one process: the median of the per-round ratios, which the machine's drifts
/// between criterion's separate measurements of the two codes do not reach.
fn report_paired<const N: usize, const M: usize>() {
    let problems: Vec<Problem<N, M>> = (0..PAIRED_PROBLEMS).map(Problem::new).collect();
    let mc: Vec<_> = problems.iter().map(|p| p.mc::<f64>(|x| x)).collect();
    let (q, r) = (SMatrix::<f64, N, N>::identity(), SMatrix::<f64, M, M>::identity());
    let (mq, mr) = (McMatrix::<N, N>::identity(), McMatrix::<M, M>::identity());
    let opts = DareOptions::default();
    let fixed = || {
        for p in &problems {
            let _ = black_box(riccati_fixed::dare(black_box(&p.a), &p.b, &q, &r, None, &opts));
        }
    };
    let peer = || {
        for (a, b) in &mc {
            let _ = black_box(multicalc::solve_discrete_riccati(black_box(*a), *b, mq, mr));
        }
    };
    // Loops of at least a millisecond per timing.
    let start = std::time::Instant::now();
    fixed();
    let loops = (1e-3 / start.elapsed().as_secs_f64().max(1e-9)).ceil() as usize;
    let time = |f: &dyn Fn()| {
        let start = std::time::Instant::now();
        for _ in 0..loops {
            f();
        }
        start.elapsed().as_secs_f64() / (loops as f64 * PAIRED_PROBLEMS as f64)
    };
    let (mut ours, mut theirs, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..PAIRED_ROUNDS {
        let (f, m) = (time(&fixed), time(&peer));
        ours.push(f);
        theirs.push(m);
        ratios.push(f / m);
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "  n = {N}, m = {M}: riccati_fixed f64 {:.3} us, multicalc f64 {:.3} us per solve; \
         median of {PAIRED_ROUNDS} paired ratios {:.2}",
        median(ours) * 1e6,
        median(theirs) * 1e6,
        median(ratios)
    );
}

fn bench_size<const N: usize, const M: usize>(c: &mut Criterion) {
    let p = Problem::<N, M>::new(N as u64);
    let mut group = c.benchmark_group(format!("dare_n{N}"));
    let (q, r) = (SMatrix::<f64, N, N>::identity(), SMatrix::<f64, M, M>::identity());
    let opts = DareOptions::default();
    assert!(riccati_fixed::dare(&p.a, &p.b, &q, &r, None, &opts).is_ok());
    group.bench_function(BenchmarkId::new("riccati_fixed_f64", N), |bch| {
        bch.iter(|| riccati_fixed::dare(black_box(&p.a), &p.b, &q, &r, None, &opts))
    });
    let (a32, b32, q32, r32) = (p.a.cast::<f32>(), p.b.cast::<f32>(), q.cast::<f32>(), r.cast::<f32>());
    let opts32 = DareOptions::default();
    assert!(riccati_fixed::dare(&a32, &b32, &q32, &r32, None, &opts32).is_ok());
    group.bench_function(BenchmarkId::new("riccati_fixed_f32", N), |bch| {
        bch.iter(|| riccati_fixed::dare(black_box(&a32), &b32, &q32, &r32, None, &opts32))
    });
    let (ma, mb) = p.mc::<f64>(|x| x);
    let (mq, mr) = (McMatrix::<N, N>::identity(), McMatrix::<M, M>::identity());
    assert!(multicalc::solve_discrete_riccati(ma, mb, mq, mr).is_ok());
    group.bench_function(BenchmarkId::new("multicalc_f64", N), |bch| {
        bch.iter(|| multicalc::solve_discrete_riccati(black_box(ma), mb, mq, mr))
    });
    let (ma32, mb32) = p.mc::<f32>(|x| x as f32);
    let (mq32, mr32) = (McMatrix::<N, N, f32>::identity(), McMatrix::<M, M, f32>::identity());
    let mc32_ok = multicalc::solve_discrete_riccati(ma32, mb32, mq32, mr32).is_ok();
    if mc32_ok {
        group.bench_function(BenchmarkId::new("multicalc_f32", N), |bch| {
            bch.iter(|| multicalc::solve_discrete_riccati(black_box(ma32), mb32, mq32, mr32))
        });
    } else {
        println!("multicalc f32 refuses the n = {N} timing problem; not timed");
    }
    let (fa, fb) = p.faer();
    let (fq, fr) = (Mat::<f64>::identity(N, N), Mat::<f64>::identity(M, M));
    let mut general = riccati::DareOptions::default();
    general.fast_path = false;
    for (name, opts) in [
        ("riccati_dare", riccati::DareOptions::default()),
        ("riccati_dare_general", general),
    ] {
        group.bench_function(BenchmarkId::new(name, N), |bch| {
            bch.iter(|| {
                riccati::dare(
                    black_box(fa.as_ref()),
                    fb.as_ref(),
                    fq.as_ref(),
                    fr.as_ref(),
                    None,
                    &opts,
                )
            })
        });
    }
    group.finish();
}

fn main() {
    report_random::<2, 1>();
    report_random::<4, 2>();
    report_random::<8, 4>();
    report_refusals();
    println!(
        "paired timing ({PAIRED_PROBLEMS} problems of the report per size, the two codes alternating \
         in rounds; ratio > 1: riccati_fixed slower):"
    );
    report_paired::<2, 1>();
    report_paired::<4, 2>();
    report_paired::<8, 4>();
    let mut c = Criterion::default().configure_from_args();
    bench_size::<2, 1>(&mut c);
    bench_size::<4, 2>(&mut c);
    bench_size::<8, 4>(&mut c);
    c.final_summary();
}
