//! Seeded random systems and independent measurements shared by the integration tests.
#![allow(dead_code)]

use faer::prelude::*;
use faer::{mat, Mat};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use riccati::Plant;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize) -> Mat<f64> {
    // Box-Muller keeps the test free of extra distribution crates.
    Mat::from_fn(r, c, |_, _| {
        let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
        let u2: f64 = rng.gen::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    })
}

/// Spectral radius `max |lambda_i(A)|`.
///
/// Independent of the crate's eigenvalue path (balancing plus QR, which the solver uses):
/// Gelfand's formula `rho = lim ||A^k||^(1/k)`, by 40 normalized squarings (`k = 2^40`).
/// An unbalanced QR eigenvalue solve misplaces eigenvalues of badly scaled, non-normal loops
/// by up to 0.2; this does not, because the transient factor `cond(V)^(1/k)` is 1 to within
/// `1e-10` and each squaring's rounding is relative to the normalized matrix.
pub fn spectral_radius(a: &Mat<f64>) -> f64 {
    let mut m = a.clone();
    let mut log_norm = 0.0;
    for j in 0..40 {
        let norm = m.norm_l2();
        if norm == 0.0 {
            return 0.0;
        }
        m = &m * Scale(1.0 / norm);
        // log ||A^(2^j)|| accumulates as sum_i 2^(j-i) log(norm_i); keep it per unit power.
        log_norm += norm.ln() / 2f64.powi(j);
        m = &m * &m;
    }
    (log_norm + m.norm_l2().max(f64::MIN_POSITIVE).ln() / 2f64.powi(40)).exp()
}

/// A random `n x n` matrix scaled to spectral radius `rho`.
pub fn with_radius(rng: &mut ChaCha8Rng, n: usize, rho: f64) -> Mat<f64> {
    let a = randn(rng, n, n);
    let r = spectral_radius(&a);
    a * Scale(rho / r)
}

/// `C'C + 1e-2 I`, a positive definite weight.
pub fn spd(rng: &mut ChaCha8Rng, n: usize) -> Mat<f64> {
    let c = randn(rng, n, n);
    c.transpose() * &c + Mat::<f64>::identity(n, n) * Scale(1e-2)
}

pub fn blkdiag(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    let (n, m) = (a.nrows(), b.nrows());
    Mat::from_fn(n + m, n + m, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (false, false) => b[(i - n, j - n)],
        _ => 0.0,
    })
}

pub fn hcat(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    let k = a.ncols();
    Mat::from_fn(
        a.nrows(),
        k + b.ncols(),
        |i, j| if j < k { a[(i, j)] } else { b[(i, j - k)] },
    )
}

/// Relative DARE residual, computed here independently of the crate.
pub fn dare_residual(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>, x: &Mat<f64>) -> f64 {
    let h = b.transpose() * x * b + r;
    let g = b.transpose() * x * a + s.transpose();
    let k = h.partial_piv_lu().solve(&g);
    let axa = a.transpose() * x * a;
    let corr = (a.transpose() * x * b + s) * &k;
    let res = q + &axa - &corr - x;
    res.norm_l2() / (x.norm_l2() + q.norm_l2() + axa.norm_l2() + corr.norm_l2())
}

/// A matrix of unevaluated sums `hi + lo` (double-double), for [`dare_residual_dd`].
type Dd = Vec<Vec<(f64, f64)>>;

/// `x + y` in double-double (Knuth's TwoSum of the high parts, then renormalized).
fn dd_add(x: (f64, f64), y: (f64, f64)) -> (f64, f64) {
    let s = x.0 + y.0;
    let v = s - x.0;
    let e = (x.0 - (s - v)) + (y.0 - v) + x.1 + y.1;
    let h = s + e;
    (h, e - (h - s))
}

/// `x y` in double-double, the exact product of the high parts by fused multiply-add.
fn dd_mul(x: (f64, f64), y: (f64, f64)) -> (f64, f64) {
    let p = x.0 * y.0;
    let e = x.0.mul_add(y.0, -p) + (x.0 * y.1 + x.1 * y.0);
    let h = p + e;
    (h, e - (h - p))
}

fn dd_of(m: &Mat<f64>) -> Dd {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| (m[(i, j)], 0.0)).collect())
        .collect()
}

fn dd_matmul(p: &Dd, q: &Dd) -> Dd {
    (0..p.len())
        .map(|i| {
            (0..q[0].len())
                .map(|j| (0..q.len()).fold((0.0, 0.0), |acc, k| dd_add(acc, dd_mul(p[i][k], q[k][j]))))
                .collect()
        })
        .collect()
}

fn dd_lin(p: &Dd, q: &Dd, sign: f64) -> Dd {
    p.iter()
        .zip(q)
        .map(|(rp, rq)| {
            rp.iter()
                .zip(rq)
                .map(|(&u, &v)| dd_add(u, (sign * v.0, sign * v.1)))
                .collect()
        })
        .collect()
}

fn dd_t(p: &Dd) -> Dd {
    (0..p[0].len())
        .map(|j| (0..p.len()).map(|i| p[i][j]).collect())
        .collect()
}

fn dd_hi(p: &Dd) -> Mat<f64> {
    Mat::from_fn(p.len(), p[0].len(), |i, j| p[i][j].0 + p[i][j].1)
}

/// The relative DARE residual of `X` in double-double arithmetic, independently of the solver:
/// `Res = Q + A'XA - X - L K` with `L = A'XB + S`, and `K` the solution of `(B'XB + R) K = L'`
/// refined three times with residuals in double-double (the solver instead uses a form
/// stationary in `K`, Dekker's splitting and one refinement). On ill-conditioned data the plain
/// [`dare_residual`] errs by more than the tolerance (1.3e-8 measured for an `X` at 8e-9).
pub fn dare_residual_dd(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>, x: &Mat<f64>) -> f64 {
    let (da, db, dx) = (dd_of(a), dd_of(b), dd_of(x));
    let xb = dd_matmul(&dx, &db);
    let axa = dd_matmul(&dd_t(&da), &dd_matmul(&dx, &da));
    let l = dd_lin(&dd_matmul(&dd_t(&da), &xb), &dd_of(s), 1.0);
    let h = dd_lin(&dd_matmul(&dd_t(&db), &xb), &dd_of(r), 1.0);
    let (lt, lu) = (dd_t(&l), dd_hi(&h).full_piv_lu());
    let mut k = dd_of(&lu.solve(dd_hi(&lt)));
    for _ in 0..3 {
        let step = lu.solve(dd_hi(&dd_lin(&lt, &dd_matmul(&h, &k), -1.0)));
        k = dd_lin(&k, &dd_of(&step), 1.0);
    }
    let corr = dd_matmul(&l, &k);
    let res = dd_lin(&dd_lin(&dd_lin(&dd_of(q), &axa, 1.0), &dx, -1.0), &corr, -1.0);
    let scale = x.norm_l2() + q.norm_l2() + dd_hi(&axa).norm_l2() + dd_hi(&corr).norm_l2();
    dd_hi(&res).norm_l2() / scale
}

pub fn asymmetry(x: &Mat<f64>) -> f64 {
    (x - x.transpose()).norm_l2() / x.norm_l2().max(f64::MIN_POSITIVE)
}

pub fn min_eig(x: &Mat<f64>) -> f64 {
    x.self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

pub fn max_eig(x: &Mat<f64>) -> f64 {
    x.self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max)
}

/// `max_k sigma_max(C (e^{jw_k} I - A)^-1 B + D)` over a grid of `k` frequencies in `[0, pi]`:
/// a lower bound on the H-infinity norm, computed in complex arithmetic by hand.
pub fn hinf_grid_lower_bound(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>, k: usize) -> f64 {
    use faer::c64;
    let n = a.nrows();
    let mut best = 0.0f64;
    for i in 0..=k {
        let w = std::f64::consts::PI * i as f64 / k as f64;
        let z = c64::new(w.cos(), w.sin());
        let m = Mat::<c64>::from_fn(n, n, |r, s| {
            if r == s {
                z - c64::new(a[(r, s)], 0.0)
            } else {
                c64::new(-a[(r, s)], 0.0)
            }
        });
        let bc = Mat::<c64>::from_fn(n, b.ncols(), |r, s| c64::new(b[(r, s)], 0.0));
        let x = m.partial_piv_lu().solve(&bc);
        let cc = Mat::<c64>::from_fn(c.nrows(), n, |r, s| c64::new(c[(r, s)], 0.0));
        let g = &cc * &x + Mat::<c64>::from_fn(d.nrows(), d.ncols(), |r, s| c64::new(d[(r, s)], 0.0));
        let sv = g.singular_values().unwrap();
        best = best.max(sv.into_iter().fold(0.0, f64::max));
    }
    best
}

/// The theory page's (docs/theory.rst) integrator state-feedback plant.
pub fn integrator_sf(rho: f64) -> Plant {
    let a = mat![[1.0, rho], [0.0, 1.0]];
    let eye = Mat::<f64>::identity(2, 2);
    Plant::state_feedback(
        a.as_ref(),
        eye.as_ref(),
        eye.as_ref(),
        mat![[0.0], [1.0]].as_ref(),
        eye.as_ref(),
        mat![[1.0]].as_ref(),
    )
    .unwrap()
}

/// The theory page's (docs/theory.rst) integrator state-prediction plant.
pub fn integrator_sp(rho: f64) -> Plant {
    let a = mat![[1.0, rho], [0.0, 1.0]];
    let b0 = mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let c2 = mat![[1.0, 0.0]];
    let d20 = mat![[0.0, 0.0, 1.0]];
    Plant::state_prediction(
        a.as_ref(),
        b0.as_ref(),
        b0.as_ref(),
        c2.as_ref(),
        d20.as_ref(),
        d20.as_ref(),
    )
    .unwrap()
}

/// The theory page's (docs/theory.rst) integrator output-feedback plant; `with_d21` picks `D21 = [0, 0, 1]` or `0`.
pub fn integrator_of(rho: f64, with_d21: bool) -> Plant {
    let a = mat![[1.0, rho], [0.0, 1.0]];
    let b0 = mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let b2 = mat![[0.0], [1.0]];
    let c1 = mat![[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
    let d12 = mat![[0.0], [0.0], [1.0]];
    let c2 = mat![[1.0, 0.0]];
    let d20 = mat![[0.0, 0.0, 1.0]];
    let d21 = if with_d21 { d20.clone() } else { Mat::zeros(1, 3) };
    Plant::new(
        a.as_ref(),
        b0.as_ref(),
        b0.as_ref(),
        b2.as_ref(),
        c1.as_ref(),
        d12.as_ref(),
        c2.as_ref(),
        d20.as_ref(),
        d21.as_ref(),
    )
    .unwrap()
}

/// Relative difference `|a - b| / |b|`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// `x+ = 0.9 x + w1 + d`, `y = [x + w2; d + 0.1 w3]`: `L = [l, -1]` cancels the adversary
/// (`B1 + L D21 = 0`), so every level is feasible and `gamma_inf = 0`.
pub fn cancelling_sp() -> Plant {
    Plant::state_prediction(
        mat![[0.9]].as_ref(),
        mat![[1.0, 0.0, 0.0]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[1.0], [0.0]].as_ref(),
        mat![[0.0, 1.0, 0.0], [0.0, 0.0, 0.1]].as_ref(),
        mat![[0.0], [1.0]].as_ref(),
    )
    .unwrap()
}

/// A 3-state output-feedback plant with `D21 != 0`, uniform entries from `seed` (the generator of
/// `of3` in `tests/synthesis.rs`, which is seed 3).
pub fn random_of3(seed: u64) -> Plant {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let mut g = |n: usize, m: usize, s: f64| Mat::from_fn(n, m, |_, _| s * (r.gen::<f64>() * 2.0 - 1.0));
    let (a, b0, b1, b2) = (g(3, 3, 0.8), g(3, 2, 1.0), g(3, 2, 1.0), g(3, 1, 1.0));
    let c1 = Mat::from_fn(4, 3, |i, j| if i == j { 1.0 } else { 0.0 });
    let d12 = Mat::from_fn(4, 1, |i, _| if i == 3 { 1.0 } else { 0.0 });
    let c2 = g(1, 3, 1.0);
    let (d20, d21) = (mat![[0.0, 0.5]], mat![[0.0, 0.7]]);
    Plant::new(
        a.as_ref(),
        b0.as_ref(),
        b1.as_ref(),
        b2.as_ref(),
        c1.as_ref(),
        d12.as_ref(),
        c2.as_ref(),
        d20.as_ref(),
        d21.as_ref(),
    )
    .unwrap()
}
