//! Schur stability, decided by a certificate that does not depend on the data's scaling.
//!
//! A general eigenvalue solve is backward stable for the matrix it is given, so its error is
//! relative to `||A||`: on a badly scaled closed loop (entries from `1e-7` to `1e9`) or a
//! non-normal one it can misplace eigenvalues by far more than their distance to the unit
//! circle. Two steps make the decision sound:
//!
//! 1. **Balancing** (LAPACK's `gebal`): a permutation isolates eigenvalues that sit on the
//!    diagonal of a triangular part, and a diagonal similarity `D^-1 A D` with `D` a power of two
//!    per state equalizes row and column norms. Both are exact in floating point, so the
//!    balanced matrix `M` has exactly the spectrum of `A`, and balancing `D0^-1 A D0` gives
//!    essentially the same `M` as balancing `A`: the decision no longer depends on the units of
//!    the states.
//! 2. **A Lyapunov certificate** for the active block of `M` (the eigenvalues isolated by the
//!    permutation are diagonal entries, exact, and need none): the solution `P` of the Stein equation
//!    `P = M' P M + I`, accepted only when its residual, plus a rounding-error bound of the
//!    residual's own evaluation, is at most `1/2` in norm and `P` is positive definite beyond
//!    the symmetric eigensolver's error. Then `P - M'PM >= I/2` holds exactly, which proves
//!    `rho(A) < 1` (Lyapunov's theorem). Near the unit circle `||P||` grows like `1/(1 - rho)`
//!    (faster for defective eigenvalues), the rounding bound grows with it, and the certificate
//!    fails before it could be wrong: a loop within rounding of the circle is refused, never
//!    accepted.
//!
//! 3. **Eigenvalue error bounds**, when the Lyapunov certificate is out of reach of `f64`
//!    (a strongly non-normal loop, `||P|| ||M||^2 > 1 / eps`, though its eigenvalues are well
//!    away from the circle): with the eigenvalues' condition numbers
//!    `kappa_i = ||x_i|| ||y_i|| / |y_i' x_i|` from the eigenvectors, every eigenvalue of `M`
//!    lies within `kappa_i delta` of the computed one to first order, `delta` the eigensolver's
//!    backward error `10 n eps ||M||_F`. The loop is accepted when every
//!    `|lambda_i| + kappa_i delta < 1`. A defective or nearly defective eigenvalue has
//!    `kappa_i ~ 1 / sqrt(eps)` or worse and is never accepted this way near the circle.
//!
//! A caller that already holds a Lyapunov matrix for its loop tries it first
//! ([`certify_with`]; [`certify_stable_with`] where no radius is wanted, as for `dare`'s
//! second gain, whose loop differs from the first by rounding): the stabilizing solution `X`
//! of a control DARE satisfies
//! `X - Ac'XAc = [I; -K]'[Q S; S' R][I; -K]`, positive definite for positive definite weights,
//! so `X` proves the loop stable without a Stein solve once `X > 0` and `X - Ac'XAc > 0` are
//! shown despite rounding. Both are shown by Cholesky factorizations of the Jacobi-scaled
//! matrices (`D H D`, `D = diag(H)^-1/2`), shifted by a bound on the scaled rounding error of
//! forming them: a diagonal congruence changes neither the question nor, after Jacobi scaling,
//! the test (van der Sluis), so this decision too is independent of the states' units. Where
//! the candidate does not prove it (games, whose weights are indefinite; loops within rounding
//! of the circle), the steps above decide.
//!
//! The reported spectral radius is the largest eigenvalue modulus of the balanced matrix (for
//! the isolated eigenvalues, exactly a diagonal entry), capped by the certificate's bound
//! `rho <= sqrt(1 - 1 / (2 ||P||))`. The active block's eigenvalues come from Householder
//! reduction and the Francis double-shift iteration (`riccati_fixed`'s, eigenvalues only) up
//! to order 96 and from faer's eigenvalue solver beyond or where that iteration does not
//! converge; both are backward stable.

use crate::check;
use crate::error::{Error, Result};
use crate::lyap;
use faer::complex::Complex;
use faer::prelude::*;
use faer::{Mat, MatRef};

/// The balancing similarity `M = T^-1 A T`, `T = Pi D` (a permutation, then powers of two).
#[derive(Debug, Clone)]
pub struct Balanced {
    /// The balanced matrix `M`, exactly similar to `A`.
    pub m: Mat<f64>,
    /// The diagonal scaling `d` (powers of two).
    scale: Vec<f64>,
    /// `M[lo..hi, lo..hi]` is the block that was not isolated by the permutation.
    lo: usize,
    hi: usize,
}

/// Largest and smallest powers of two that balancing may reach without over- or underflow
/// (LAPACK's `sfmin2` / `sfmax2`).
const SAFE_MIN: f64 = f64::MIN_POSITIVE / f64::EPSILON * 2.0;
const SAFE_MAX: f64 = 1.0 / SAFE_MIN;

impl Balanced {
    /// Balance `a` (square) by permutation and power-of-two scaling, as LAPACK's `dgebal` with
    /// `job = 'B'` (2-norms, radix 2, stop once a sweep lowers no row-plus-column norm by 5%).
    pub fn new(a: MatRef<'_, f64>) -> Self {
        let n = a.nrows();
        let mut b = Self {
            m: a.to_owned(),
            scale: vec![1.0; n],
            lo: 0,
            hi: n,
        };
        b.isolate();
        b.equalize();
        b
    }

    /// Swap states `i` and `j` (a permutation similarity).
    fn swap(&mut self, i: usize, j: usize) {
        if i == j {
            return;
        }
        let n = self.m.nrows();
        for k in 0..n {
            let t = self.m[(i, k)];
            self.m[(i, k)] = self.m[(j, k)];
            self.m[(j, k)] = t;
        }
        for k in 0..n {
            let t = self.m[(k, i)];
            self.m[(k, i)] = self.m[(k, j)];
            self.m[(k, j)] = t;
        }
    }

    /// Push rows that are zero off the diagonal (within the active block) to the bottom and
    /// columns that are zero off the diagonal to the top: their diagonal entry is an
    /// eigenvalue, known exactly.
    fn isolate(&mut self) {
        'rows: loop {
            for i in (self.lo..self.hi).rev() {
                if (self.lo..self.hi).all(|j| j == i || self.m[(i, j)] == 0.0) {
                    self.swap(i, self.hi - 1);
                    self.hi -= 1;
                    continue 'rows;
                }
            }
            break;
        }
        'cols: loop {
            for j in self.lo..self.hi {
                if (self.lo..self.hi).all(|i| i == j || self.m[(i, j)] == 0.0) {
                    self.swap(j, self.lo);
                    self.lo += 1;
                    continue 'cols;
                }
            }
            break;
        }
    }

    /// Power-of-two diagonal scaling of the active block until row and column norms balance.
    fn equalize(&mut self) {
        let n = self.m.nrows();
        let (lo, hi) = (self.lo, self.hi);
        // Each productive sweep lowers a norm sum by 5%; the bound only guards against cycling.
        for _ in 0..(64 * n.max(1)) {
            let mut changed = false;
            for i in lo..hi {
                let c = (lo..hi).map(|k| self.m[(k, i)].powi(2)).sum::<f64>().sqrt();
                let r = (lo..hi).map(|k| self.m[(i, k)].powi(2)).sum::<f64>().sqrt();
                if c == 0.0 || r == 0.0 || !(c.is_finite() && r.is_finite()) {
                    continue;
                }
                let ca = (0..hi).map(|k| self.m[(k, i)].abs()).fold(0.0, f64::max);
                let ra = (lo..n).map(|k| self.m[(i, k)].abs()).fold(0.0, f64::max);
                let f = power_of_two_factor(c, r, ca, ra);
                if f == 1.0 {
                    continue;
                }
                let s = self.scale[i];
                if (f < 1.0 && s < 1.0 && f * s <= SAFE_MIN * 2.0) || (f > 1.0 && s > 1.0 && s >= SAFE_MAX / f) {
                    continue;
                }
                self.scale[i] = s * f;
                for k in lo..n {
                    self.m[(i, k)] /= f;
                }
                for k in 0..hi {
                    self.m[(k, i)] *= f;
                }
                changed = true;
            }
            if !changed {
                break;
            }
        }
    }

    /// The largest modulus of the eigenvalues the permutation isolated (the diagonal entries
    /// outside the active block, exact); `0` when there are none, NaN when one is NaN.
    fn isolated_radius(&self) -> f64 {
        let n = self.m.nrows();
        (0..self.lo)
            .chain(self.hi..n)
            .map(|i| self.m[(i, i)].abs())
            .fold(0.0, |r, x| if x > r || x.is_nan() { x } else { r })
    }

    /// The active block `M[lo..hi, lo..hi]`, whose eigenvalues the permutation did not isolate.
    pub fn active_block(&self) -> MatRef<'_, f64> {
        let k = self.hi.saturating_sub(self.lo);
        self.m.as_ref().submatrix(self.lo, self.lo, k, k)
    }

    /// `max |lambda_i|`: isolated eigenvalues are diagonal entries, the rest come from the
    /// balanced active block.
    pub fn spectral_radius(&self) -> Result<f64> {
        let isolated = self.isolated_radius();
        let block = self.active_block();
        if block.nrows() == 0 {
            return Ok(isolated);
        }
        if let Some(rho) = small_block_radius(block) {
            return Ok(isolated.max(rho));
        }
        // faer's QR iteration has no checkpoints: abandonable, so that a stop takes effect.
        let owned = block.to_owned();
        let eig = crate::interrupt::abandonable_for(owned.nrows(), move || owned.eigenvalues())?;
        let eig = eig.map_err(|_| Error::NotConverged {
            what: "eigenvalue iteration (spectral radius)",
            iterations: 0,
            last_change: f64::NAN,
        })?;
        Ok(eig.iter().map(|z| z.norm()).fold(isolated, f64::max))
    }
}

/// Orders up to which [`small_block_radius`] runs: Francis's double-shift iteration, unblocked,
/// was faster than faer's eigenvalue solver at every order up to 96 (2.1x at 16, 1.4x at 64,
/// 1.15x at 96) and slower from 128 on (0.65x), where faer's blocked reduction and multishift
/// iteration pay off; LAPACK's `dhseqr` switches at 75 for the same reason.
const FRANCIS_MAX_ORDER: usize = 96;

/// `rho` of the balanced active block by `riccati_fixed::eigenvalue_radius_in_place`
/// (Householder reduction to Hessenberg form and the Francis double-shift iteration on a
/// column-major copy, eigenvalues only): backward stable, as faer's eigenvalues are. `None`
/// beyond [`FRANCIS_MAX_ORDER`], or when it did not converge within its sweep limit (then faer's
/// solver runs, as it does for every order before).
fn small_block_radius(block: MatRef<'_, f64>) -> Option<f64> {
    let n = block.nrows();
    if n > FRANCIS_MAX_ORDER {
        return None;
    }
    let mut h: Vec<f64> = (0..n).flat_map(|j| (0..n).map(move |i| block[(i, j)])).collect();
    riccati_fixed::eigenvalue_radius_in_place(&mut h, n)
}

/// The power of two `f` by which `dgebal` scales column `i` (and divides row `i`), from the
/// column and row 2-norms `c`, `r` and max-norms `ca`, `ra`; `1` when balancing gains under 5%.
fn power_of_two_factor(c: f64, r: f64, ca: f64, ra: f64) -> f64 {
    let (mut c1, mut r1, mut ca1, mut ra1) = (c, r, ca, ra);
    let mut f: f64 = 1.0;
    let mut g = r1 / 2.0;
    while c1 < g && f.max(c1).max(ca1) < SAFE_MAX && r1.min(g).min(ra1) > SAFE_MIN {
        f *= 2.0;
        c1 *= 2.0;
        ca1 *= 2.0;
        r1 /= 2.0;
        g /= 2.0;
        ra1 /= 2.0;
    }
    g = c1 / 2.0;
    while g >= r1 && r1.max(ra1) < SAFE_MAX && f.min(c1).min(g).min(ca1) > SAFE_MIN {
        f /= 2.0;
        c1 /= 2.0;
        g /= 2.0;
        ca1 /= 2.0;
        r1 *= 2.0;
        ra1 *= 2.0;
    }
    if c1 + r1 >= 0.95 * (c + r) {
        1.0
    } else {
        f
    }
}

/// How stability was proved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum CertifiedBy {
    /// A Lyapunov matrix `P` with verified residual (rigorous under the standard rounding model).
    Lyapunov,
    /// First-order eigenvalue error bounds from the eigenvalues' condition numbers.
    EigenvalueBounds,
    /// A permutation makes the matrix triangular: its eigenvalues are diagonal entries, exact.
    Triangular,
    /// The caller's Lyapunov matrix (a DARE's solution), verified by scaled Cholesky tests
    /// ([`certify_with`]).
    Candidate,
}

/// Proof that a matrix is Schur stable, with the figures that measure how robustly.
#[derive(Debug, Clone)]
pub struct Certificate {
    /// `rho(A)`, from the balanced matrix (capped by `sqrt(1 - 1 / (2 ||P||_2))` when a
    /// Lyapunov matrix certified it).
    pub spectral_radius: f64,
    /// Which certificate holds.
    pub method: CertifiedBy,
    /// `||P||_2` of the Lyapunov certificate `P = M'PM + I` of the balanced active block, whose
    /// double bounds the inverse Stein operator `Delta -> Delta - M' Delta M`; `None` when
    /// another method certified stability.
    pub lyapunov_norm: Option<f64>,
}

/// Spectral radius `max |lambda_i(A)|` of the balanced matrix (no certificate).
pub fn spectral_radius(a: MatRef<'_, f64>) -> Result<f64> {
    if a.nrows() == 0 {
        return Ok(0.0);
    }
    check::finite("matrix", a)?;
    Balanced::new(a).spectral_radius()
}

/// Certify that `a` is Schur stable (module docs give the method), or fail with
/// [`Error::NotStable`] naming `name`, its spectral radius and why no certificate exists.
///
/// ```
/// use faer::mat;
/// let c = riccati::stability::certify("A", mat![[0.5, 1e6], [0.0, 0.25]].as_ref()).unwrap();
/// assert!((c.spectral_radius - 0.5).abs() < 1e-15);
/// assert!(riccati::stability::certify("A", mat![[1.0]].as_ref()).is_err());
/// ```
pub fn certify(name: &'static str, a: MatRef<'_, f64>) -> Result<Certificate> {
    certify_balanced(name, &Balanced::new(a), None)
}

/// [`certify`] on a balanced matrix; `lyapunov` is the Lyapunov certificate of its active block
/// when a caller already tried it (`Some(None)`: tried, and it does not hold).
fn certify_balanced(name: &'static str, balanced: &Balanced, lyapunov: Option<Option<f64>>) -> Result<Certificate> {
    let rho = balanced.spectral_radius()?;
    let refuse = |detail: &str| Error::NotStable {
        name,
        spectral_radius: rho,
        detail: detail.to_string(),
    };
    if rho.is_nan() || rho >= 1.0 {
        return Err(refuse("an eigenvalue lies on or outside the unit circle"));
    }
    // Permuted block upper triangular: the spectrum is the isolated diagonal entries (exact)
    // and that of the active block, so only the active block needs a certificate.
    let block = balanced.active_block();
    if block.nrows() == 0 {
        return Ok(Certificate {
            spectral_radius: rho,
            method: CertifiedBy::Triangular,
            lyapunov_norm: None,
        });
    }
    if let Some(p) = lyapunov.unwrap_or_else(|| lyapunov_certificate(block)) {
        let bound = (1.0 - 0.5 / p).max(0.0).sqrt();
        return Ok(Certificate {
            spectral_radius: rho.min(bound),
            method: CertifiedBy::Lyapunov,
            lyapunov_norm: Some(p),
        });
    }
    let certified = eigenvalue_certificate(block)?;
    // A stop during the Lyapunov certificate reads as "no certificate": say what it was.
    crate::interrupt::check()?;
    if certified {
        Ok(Certificate {
            spectral_radius: rho,
            method: CertifiedBy::EigenvalueBounds,
            lyapunov_norm: None,
        })
    } else {
        Err(refuse(
            "neither a Lyapunov certificate nor eigenvalue error bounds separate it from the \
             unit circle: it is within rounding error of instability",
        ))
    }
}

/// [`certify`], trying first the caller's Lyapunov candidate `p` for `a` (module docs): the
/// loop is certified by `p` when `p > 0` and `p - a'pa > 0` are proved despite rounding, and
/// by [`certify`]'s steps otherwise. The spectral radius is reported as [`certify`] reports it.
///
/// ```
/// use faer::mat;
/// // X = 4/3 solves x = a'xa + 1 for a = 0.5: a Lyapunov matrix for it.
/// let c = riccati::stability::certify_with("A", mat![[0.5]].as_ref(), mat![[4.0 / 3.0]].as_ref()).unwrap();
/// assert_eq!(c.method, riccati::stability::CertifiedBy::Candidate);
/// // A candidate that proves nothing (p - a'pa < 0 for p = -1) leaves the decision to certify.
/// let c = riccati::stability::certify_with("A", mat![[0.5]].as_ref(), mat![[-1.0]].as_ref()).unwrap();
/// assert_ne!(c.method, riccati::stability::CertifiedBy::Candidate);
/// assert!(riccati::stability::certify_with("A", mat![[1.5]].as_ref(), mat![[1.0]].as_ref()).is_err());
/// ```
pub fn certify_with(name: &'static str, a: MatRef<'_, f64>, p: MatRef<'_, f64>) -> Result<Certificate> {
    let balanced = Balanced::new(a);
    let proved = candidate_proves_stability(a, p);
    if proved {
        // Reported as certify reports it; an eigensolver placing it on or outside the circle
        // despite the proof leaves the verdict to certify's steps, as it always has.
        let rho = balanced.spectral_radius()?;
        if rho < 1.0 {
            return Ok(Certificate {
                spectral_radius: rho,
                method: CertifiedBy::Candidate,
                lyapunov_norm: None,
            });
        }
    }
    // Without a proof, certify_balanced's own eigenvalue solve is the only one.
    certify_balanced(name, &balanced, None)
}

/// [`certify_stable`], trying first the caller's Lyapunov candidate `p` for `a`, as
/// [`certify_with`] does for [`certify`]: `p > 0` and `p - a'pa > 0` proved despite rounding
/// certify the loop without a Stein solve; otherwise [`certify_stable`] decides.
///
/// ```
/// use faer::mat;
/// let a = mat![[0.5, 1e6], [0.0, 0.25]];
/// // P = I proves nothing for this non-normal loop (p - a'pa is indefinite): certify_stable decides.
/// assert!(riccati::stability::certify_stable_with("A", a.as_ref(), mat![[1.0, 0.0], [0.0, 1.0]].as_ref()).is_ok());
/// assert!(riccati::stability::certify_stable_with("A", mat![[1.0]].as_ref(), mat![[1.0]].as_ref()).is_err());
/// ```
pub fn certify_stable_with(name: &'static str, a: MatRef<'_, f64>, p: MatRef<'_, f64>) -> Result<()> {
    if candidate_proves_stability(a, p) {
        return Ok(());
    }
    certify_stable(name, a)
}

/// Whether `P = sym(p) > 0` and `P - a'Pa > 0` hold exactly, by [`definite`] on both: the
/// second with the standard-model bound `(2n + 4) eps (|a|'|P||a| + |P|)` on the rounding of
/// forming it (plus `eps |Z|` for its symmetrization). `false` for a `p` of another shape than
/// `a` and for non-finite data.
fn candidate_proves_stability(a: MatRef<'_, f64>, p: MatRef<'_, f64>) -> bool {
    let n = a.nrows();
    let fits = (p.nrows(), p.ncols()) == (n, a.ncols());
    if n == 0 || !fits || !check::all_finite(a) || !check::all_finite(p) {
        return false;
    }
    let p = check::symmetrize(p);
    let zero = Mat::<f64>::zeros(n, n);
    if !definite(p.as_ref(), zero.as_ref()) {
        return false;
    }
    let z = check::symmetrize((&p - a.transpose() * &p * a).as_ref());
    let (aa, ap) = (abs(a), abs(p.as_ref()));
    let gamma = (2 * n + 4) as f64 * f64::EPSILON;
    let err =
        Mat::from_fn(n, n, |i, j| f64::EPSILON * z[(i, j)].abs()) + (aa.transpose() * &ap * &aa + &ap) * Scale(gamma);
    definite(z.as_ref(), err.as_ref())
}

/// Whether the symmetric matrix `h + E` is positive definite for every `E` with `|E| <= err`
/// entrywise: Cholesky of `D h D - tau I`, `D = diag(h)^-1/2`, with `tau` twice the scaled
/// error `||D err D||_F` plus the bound `n (n + 2) eps` on the backward error of Cholesky (and
/// of the scaling) on a unit-diagonal matrix; `false` when `tau >= 1/2` (nothing to conclude).
fn definite(h: MatRef<'_, f64>, err: MatRef<'_, f64>) -> bool {
    let n = h.nrows();
    if !(0..n).all(|i| h[(i, i)] > 0.0 && h[(i, i)].is_finite()) {
        return false;
    }
    let d: Vec<f64> = (0..n).map(|i| 1.0 / h[(i, i)].sqrt()).collect();
    let scaled_err = Mat::from_fn(n, n, |i, j| d[i] * err[(i, j)] * d[j]).norm_l2();
    let tau = 2.0 * (scaled_err + (n * (n + 2)) as f64 * f64::EPSILON);
    if tau.is_nan() || tau >= 0.5 {
        return false;
    }
    let shifted = Mat::from_fn(n, n, |i, j| d[i] * h[(i, j)] * d[j] - if i == j { tau } else { 0.0 });
    shifted.llt(faer::Side::Lower).is_ok()
}

/// Certify that `a` is Schur stable, as [`certify`] does, where no spectral radius is wanted:
/// the Lyapunov certificate of the balanced active block is tried first, without the
/// eigenvalue solve that [`certify`] starts with (a verified `P = M'PM + I`, `P > 0`, proves
/// stability by itself), and [`certify`] decides only where it does not hold.
///
/// ```
/// use faer::mat;
/// assert!(riccati::stability::certify_stable("A", mat![[0.5, 1e6], [0.0, 0.25]].as_ref()).is_ok());
/// assert!(riccati::stability::certify_stable("A", mat![[1.0]].as_ref()).is_err());
/// ```
pub fn certify_stable(name: &'static str, a: MatRef<'_, f64>) -> Result<()> {
    let balanced = Balanced::new(a);
    let block = balanced.active_block();
    // An isolated eigenvalue on or outside the circle (or NaN): the full test decides.
    let isolated_inside = balanced.isolated_radius() < 1.0;
    if block.nrows() == 0 || !isolated_inside {
        return certify_balanced(name, &balanced, None).map(|_| ());
    }
    match lyapunov_certificate(block) {
        Some(_) => Ok(()),
        None => certify_balanced(name, &balanced, Some(None)).map(|_| ()),
    }
}

/// Whether every `|lambda_i| + kappa_i delta < 1`, `delta = 10 n eps ||M||_F` the
/// eigensolver's backward error and `kappa_i` the eigenvalue's condition number; `false` for a
/// defective eigenvalue (singular eigenvector matrix). Fails only when interrupted.
fn eigenvalue_certificate(m: MatRef<'_, f64>) -> Result<bool> {
    let Some(eig) = conditioned_eigenvalues(m)? else {
        return Ok(false);
    };
    // The bound trusts the eigensolver's backward stability; a second algorithm must agree
    // that the loop is stable, and place its spectral radius within half the distance to the
    // circle (faer's QR iteration was seen to report 0.993 for a small non-normal loop whose
    // spectral radius is 1.015), or no certificate is given.
    let rho = eig.iter().map(|&(lambda, _)| lambda).fold(0.0, f64::max);
    let powers = power_radius(m)?;
    let agree = powers < 1.0 && (powers - rho).abs() < 0.5 * (1.0 - rho);
    if !agree {
        return Ok(false);
    }
    let delta = 10.0 * m.nrows() as f64 * f64::EPSILON * m.norm_l2();
    Ok(eig.iter().all(|&(lambda, kappa)| lambda + kappa * delta < 1.0))
}

/// `(|lambda_i|, kappa_i)` with `kappa_i = ||x_i|| ||y_i|| / |y_i' x_i|` from the right
/// eigenvectors and the rows of their inverse; `None` when the eigenvectors are not
/// independent. Fails only when interrupted.
fn conditioned_eigenvalues(m: MatRef<'_, f64>) -> Result<Option<Vec<(f64, f64)>>> {
    let n = m.nrows();
    // faer's eigendecomposition has no checkpoints: abandonable, so that a stop takes effect.
    let owned = m.to_owned();
    let Ok(eig) = crate::interrupt::abandonable_for(n, move || owned.eigen())? else {
        return Ok(None);
    };
    let x = eig.U();
    let y = x.partial_piv_lu().solve(Mat::<Complex<f64>>::identity(n, n));
    Ok((0..n)
        .map(|i| {
            let kappa = x.col(i).norm_l2() * y.row(i).norm_l2();
            (kappa.is_finite() && kappa >= 1.0 - 1e-8).then(|| (eig.S()[i].norm(), kappa))
        })
        .collect())
}

/// `rho(M)` by Gelfand's formula `lim ||M^k||^(1/k)`: 40 normalized squarings (`k = 2^40`),
/// independent of any eigenvalue iteration. The transient factor `cond(V)^(1/k)` is 1 to
/// within `1e-10` for any `cond(V) < 1e40`. Fails only when interrupted (checked between
/// squarings: 40 products of order n take seconds at n = 1000).
fn power_radius(m: MatRef<'_, f64>) -> Result<f64> {
    let mut p = m.to_owned();
    let mut log_norm = 0.0;
    for j in 0..40 {
        crate::interrupt::check()?;
        let norm = p.norm_l2();
        if !(norm > 0.0 && norm.is_finite()) {
            return Ok(if norm == 0.0 { 0.0 } else { f64::INFINITY });
        }
        p = &p * Scale(1.0 / norm);
        log_norm += norm.ln() / 2f64.powi(j);
        p = &p * &p;
    }
    Ok((log_norm + p.norm_l2().max(f64::MIN_POSITIVE).ln() / 2f64.powi(40)).exp())
}

/// `||P||_2` when `P = M'PM + I` is solved, positive definite and its
/// residual `R = P - M'PM - I` satisfies `||R||_F + (rounding bound) <= 1/2`; `None` otherwise.
///
/// The rounding bound is the standard-model bound of evaluating `R` in floating point,
/// `(2n + 4) eps (|M|'|P||M| + |P| + I)` entrywise.
fn lyapunov_certificate(m: MatRef<'_, f64>) -> Option<f64> {
    let n = m.nrows();
    let eye = Mat::<f64>::identity(n, n);
    let p = check::symmetrize(lyap::series(m.transpose(), eye.as_ref()).ok()?.as_ref());
    let mpm = m.transpose() * &p * m;
    let r = &p - &mpm - &eye;
    let am = abs(m);
    let ap = abs(p.as_ref());
    let gamma = (2 * n + 4) as f64 * f64::EPSILON;
    let rounding = (am.transpose() * &ap * &am + &ap + &eye).norm_l2() * gamma;
    let defect = r.norm_l2() + rounding;
    if defect.is_nan() || defect > 0.5 {
        return None;
    }
    let (lo, hi) = check::eig_range(p.as_ref()).ok()?;
    // The symmetric eigensolver is backward stable: its eigenvalues are within a modest
    // multiple of n eps ||P|| of the exact ones.
    if !(lo > 8.0 * n as f64 * f64::EPSILON * hi && hi.is_finite()) {
        return None;
    }
    Some(hi)
}

/// The entrywise absolute value `|M|`.
fn abs(m: MatRef<'_, f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)].abs())
}
