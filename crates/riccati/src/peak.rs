//! Frequency-domain lower bounds on the H-infinity norm of a discrete closed loop
//! `G(z) = Ccl (zI - Acl)^-1 B1cl + D1cl`, from the adversary to the output.
//!
//! Every value returned here is an evaluation `sigma_max(G(e^{j theta}))` at a frequency, i.e.
//! a gain the loop attains, hence a lower bound on `||G||_inf` (to the rounding of the
//! evaluation, `~ n eps cond(e^{j theta} I - Acl)` relative). The frequencies come from the
//! level-set method of Boyd, Balakrishnan, Bruinsma and Steinbuch, in its discrete form: `gamma`
//! is a singular value of `G(z)` at `z = e^{j theta}` iff `z` is a finite eigenvalue on the unit
//! circle of the pencil `L - z M` acting on `(x, p, u, v)`,
//!
//! ```text
//! L = [[A, 0, B, 0], [0, -I, 0, 0], [C, 0, D, -gamma I], [0, B', -gamma I, D']]
//! M = [[I, 0, 0, 0], [0, -A', 0, -C'], [0, 0, 0, 0], [0, 0, 0, 0]]
//! ```
//!
//! (rows: `z x = A x + B u`, `p = z (A'p + C'v)`, `G u = gamma v`, `G^~ v = gamma u` with
//! `G^~(z) = G(1/z)'`). Between consecutive crossings `sigma_max(G) - gamma` keeps its sign, so
//! the midpoints of the crossing intervals contain a point above `gamma` whenever the peak
//! is; iterating the level to the best midpoint converges quadratically to the peak.

use crate::controller::ClosedLoop;
use faer::complex::Complex;
use faer::prelude::Solve;
use faer::Mat;
use std::f64::consts::PI;

/// A pencil eigenvalue counts as on the unit circle within this distance. Only candidate
/// frequencies depend on it (every bound is an evaluation), so it is generous: a nearly double
/// crossing pair, as at a lightly damped peak, is split off the circle by `~ sqrt(eps)`.
const ON_CIRCLE_TOL: f64 = 1e-5;

/// A frequency and the largest singular value of the loop's response there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// `sigma_max(G(e^{j theta}))`.
    pub value: f64,
    /// `theta` in `[0, pi]`.
    pub theta: f64,
}

/// `sigma_max(G(e^{j theta}))` with `G(z) = Ccl (zI - Acl)^-1 B1cl + D1cl`; `0` for a loop with
/// no adversary input or no output, `NaN` when `e^{j theta}` is numerically a pole.
pub fn gain_at(cl: &ClosedLoop, theta: f64) -> f64 {
    let (n, m, p) = (cl.a.nrows(), cl.b1.ncols(), cl.c.nrows());
    if m == 0 || p == 0 {
        return 0.0;
    }
    let z = Complex::new(theta.cos(), theta.sin());
    let shifted = Mat::<Complex<f64>>::from_fn(n, n, |i, j| {
        let a = Complex::new(-cl.a[(i, j)], 0.0);
        if i == j {
            z + a
        } else {
            a
        }
    });
    let b = Mat::<Complex<f64>>::from_fn(n, m, |i, j| Complex::new(cl.b1[(i, j)], 0.0));
    let c = Mat::<Complex<f64>>::from_fn(p, n, |i, j| Complex::new(cl.c[(i, j)], 0.0));
    let d = Mat::<Complex<f64>>::from_fn(p, m, |i, j| Complex::new(cl.d1[(i, j)], 0.0));
    let g = if n == 0 {
        d
    } else {
        &c * shifted.partial_piv_lu().solve(&b) + &d
    };
    match g.singular_values() {
        Ok(s) => s.into_iter().fold(0.0, f64::max),
        Err(_) => f64::NAN,
    }
}

/// The best of `gain_at` over `thetas`, ignoring non-finite evaluations.
fn best_of(cl: &ClosedLoop, thetas: impl IntoIterator<Item = f64>) -> Option<Peak> {
    thetas
        .into_iter()
        .map(|theta| Peak {
            value: gain_at(cl, theta),
            theta,
        })
        .filter(|pk| pk.value.is_finite())
        .fold(None, |best: Option<Peak>, pk| match best {
            Some(b) if b.value >= pk.value => Some(b),
            _ => Some(pk),
        })
}

/// The first lower bound: the response at `theta = 0`, `pi` and at the angle of every pole of
/// the loop (a lightly damped pole's peak is near its angle).
pub fn initial(cl: &ClosedLoop) -> Peak {
    let mut thetas = vec![0.0, PI];
    if let Ok(eig) = cl.a.eigenvalues() {
        thetas.extend(eig.iter().map(|l| l.im.atan2(l.re).abs()));
    }
    best_of(cl, thetas).unwrap_or(Peak { value: 0.0, theta: 0.0 })
}

/// One level-set step at `gamma`: the best response at the crossings of `gamma` and at the
/// midpoints of the intervals they cut `[0, pi]` into; `None` when the pencil has no crossing
/// (or its eigenvalues could not be computed).
pub fn level_set_step(cl: &ClosedLoop, gamma: f64) -> Option<Peak> {
    let mut thetas = crossings(cl, gamma);
    if thetas.is_empty() {
        return None;
    }
    thetas.push(0.0);
    thetas.push(PI);
    thetas.sort_by(f64::total_cmp);
    thetas.dedup();
    let mids: Vec<f64> = thetas.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    best_of(cl, thetas.into_iter().chain(mids))
}

/// The frequencies in `[0, pi]` where `gamma` is (within [`ON_CIRCLE_TOL`]) a singular value of
/// `G(e^{j theta})`: arguments of the pencil's finite eigenvalues on the unit circle.
///
/// The pencil is built for `G / gamma` with `B` and `C` scaled to equal norms (a realization of
/// the same transfer function), so its entries are of comparable size at any level.
fn crossings(cl: &ClosedLoop, gamma: f64) -> Vec<f64> {
    let (n, m, p) = (cl.a.nrows(), cl.b1.ncols(), cl.c.nrows());
    let (nb, nc) = (cl.b1.norm_l2(), cl.c.norm_l2());
    if n == 0 || !(nb > 0.0 && nc > 0.0 && gamma > 0.0) {
        return Vec::new();
    }
    // G / gamma = (C / s)(zI - A)^-1 (B s / gamma) + D / gamma, with both factors of norm
    // sqrt(|B| |C| / gamma).
    let s = (nc * gamma / nb).sqrt();
    let (bs, cs, ds) = (s / gamma, 1.0 / s, 1.0 / gamma);
    // Unknowns (x, p, u, v); row blocks: z x = A x + B u; p = z (A'p + C'v); G u = v;
    // G^~ v = u.
    let (xp, pp, up, vp) = (0, n, 2 * n, 2 * n + m);
    let (gr, hr) = (2 * n, 2 * n + p);
    let k = 2 * n + m + p;
    let mut l = Mat::<f64>::zeros(k, k);
    let mut mm = Mat::<f64>::zeros(k, k);
    for i in 0..n {
        l[(pp + i, pp + i)] = -1.0;
        mm[(xp + i, xp + i)] = 1.0;
        for j in 0..n {
            l[(xp + i, xp + j)] = cl.a[(i, j)];
            mm[(pp + i, pp + j)] = -cl.a[(j, i)];
        }
        for j in 0..m {
            l[(xp + i, up + j)] = cl.b1[(i, j)] * bs;
            l[(hr + j, pp + i)] = cl.b1[(i, j)] * bs;
        }
        for r in 0..p {
            mm[(pp + i, vp + r)] = -cl.c[(r, i)] * cs;
            l[(gr + r, xp + i)] = cl.c[(r, i)] * cs;
        }
    }
    for r in 0..p {
        l[(gr + r, vp + r)] = -1.0;
        for j in 0..m {
            l[(gr + r, up + j)] = cl.d1[(r, j)] * ds;
            l[(hr + j, vp + r)] = cl.d1[(r, j)] * ds;
        }
    }
    for j in 0..m {
        l[(hr + j, up + j)] = -1.0;
    }
    let Ok(ev) = l.generalized_eigen(&mm) else {
        return Vec::new();
    };
    let (alpha, beta) = (ev.S_a(), ev.S_b());
    let mut out = Vec::new();
    for i in 0..k {
        let (a, b) = (alpha[i], beta[i]);
        let (na, nb) = (a.norm(), b.norm());
        if !(nb > 0.0 && na.is_finite()) || (na - nb).abs() > ON_CIRCLE_TOL * nb {
            continue;
        }
        let z = a / b;
        out.push(z.im.atan2(z.re).abs());
    }
    out
}
