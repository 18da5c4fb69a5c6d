//! The Stein equation `X = A X A' + W` by Smith doubling, and the stability certificate built on
//! it (a Lyapunov matrix `P = M'PM + I` of the balanced matrix, checked with a rounding bound).

use crate::linalg::{all_finite, balance, cholesky_ok, finite, frobenius_norm, power_of_two_near, symmetrize};
use crate::{Error, Real, SMatrix};

/// Bound on the squarings: `2^64` terms of the series.
const MAX_DOUBLINGS: usize = 64;

/// `tau`, the relative perturbation of the matrix every certificate must also cover: `32 n eps`.
/// A DARE's loop `A - BK` is known only to the rounding of its gain; a loop whose stability
/// that rounding could reverse (a candidate of a DARE without a stabilizing solution, its
/// loop within `1e-13` of the circle, certified with `||P|| = 1e13`) is refused.
fn perturbation<T: Real, const N: usize>() -> T {
    T::lit((32 * N) as f64) * T::EPS
}

/// A verified solution of `X = A X A' + W`.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct SteinSolution<T, const N: usize> {
    /// The solution `X = sum_k A^k W A'^k` (symmetric when `W` is).
    pub x: SMatrix<T, N, N>,
    /// Relative residual `||A X A' + W - X||_F / (||A X A'||_F + ||W||_F + ||X||_F)`.
    pub residual: T,
    /// Squarings of the doubling, including the refinement's.
    pub iterations: usize,
}

/// What one doubling run produced.
struct Series<T, const N: usize> {
    x: SMatrix<T, N, N>,
    iterations: usize,
    /// `||A^(2^k)||_F^(1/2^k)` at the last squaring: an upper estimate of `rho(A)` (Gelfand).
    radius: T,
}

/// When doubling may stop.
#[derive(Clone, Copy, PartialEq)]
enum Stop {
    /// The series has converged to rounding level (a Stein solve).
    Converged,
    /// `||A^(2^k)||_F^2 <= 1/8`: the truncated series `X_k` has residual
    /// `A X_k A' + W - X_k = A^(2^k) W A'^(2^k)`, at most `||W|| / 8`, which is all a
    /// certificate with `W = I` needs (its residual must stay below `1/2`, and is measured).
    Certificate,
}

/// Squared Smith doubling `X_{k+1} = X_k + A_k X_k A_k'`, `A_{k+1} = A_k^2` from `(W, A)`:
/// after `k` squarings `X_k = sum_{j < 2^k} A^j W A'^j`. `Err(radius estimate)` when the series
/// does not settle (`rho(A) >= 1`, or within rounding).
fn smith<T: Real, const N: usize>(a: &SMatrix<T, N, N>, w: &SMatrix<T, N, N>, stop: Stop) -> Result<Series<T, N>, T> {
    let (mut x, mut ak) = (*w, *a);
    let mut weight = T::one();
    let half = T::lit(0.5);
    // The radius estimate of the last squaring, formed only where a step returns: a logarithm
    // and an exponential on every step were 7 % of the samples of `perf` on a batch of 200,000
    // 2 x 2 DAREs (each solve certifies three loops).
    let radius = |a_norm: T, weight: T| {
        if a_norm > T::zero() {
            (a_norm.ln() * weight).exp()
        } else {
            T::zero()
        }
    };
    for k in 1..=MAX_DOUBLINGS {
        let inc = ak * x * ak.transpose();
        x += inc;
        ak = ak * ak;
        weight *= half;
        let a_norm = frobenius_norm(&ak);
        if !(a_norm.is_finite() && all_finite(&x)) {
            return Err(radius(a_norm, weight));
        }
        if stop == Stop::Certificate && a_norm * a_norm <= T::lit(0.125) {
            return Ok(Series {
                x,
                iterations: k,
                radius: radius(a_norm, weight),
            });
        }
        let x_norm = frobenius_norm(&x);
        let settled = frobenius_norm(&inc) <= T::EPS * x_norm || x_norm == T::zero();
        if a_norm < half && (settled || a_norm * a_norm < T::EPS) {
            return Ok(Series {
                x,
                iterations: k,
                radius: radius(a_norm, weight),
            });
        }
    }
    Err(T::one())
}

/// `A X A' + W - X` and the relative residual of `X`.
fn residual<T: Real, const N: usize>(
    a: &SMatrix<T, N, N>,
    w: &SMatrix<T, N, N>,
    x: &SMatrix<T, N, N>,
) -> (SMatrix<T, N, N>, T) {
    let axa = a * x * a.transpose();
    let r = axa + w - x;
    let scale = frobenius_norm(&axa) + frobenius_norm(w) + frobenius_norm(x);
    let rel = if scale > T::zero() {
        frobenius_norm(&r) / scale
    } else {
        T::zero()
    };
    (r, rel)
}

/// Solve `X = A X A' + W` for Schur-stable `A`, verified: the relative residual
/// `||A X A' + W - X||_F / (||A X A'||_F + ||W||_F + ||X||_F)` must be at most
/// [`Real::RESIDUAL_TOL`]` / 10` (`1e-9` in `f64`, the dynamic crate's `dlyap` tolerance).
///
/// `W` is divided by the power of two nearest its largest entry and `X` multiplied back, as in
/// `riccati::dlyap`; one refinement step `X + dX`, `dX = A dX A' + Res`, is taken when the
/// residual is above rounding level.
///
/// ```
/// use riccati_fixed::{stein, SMatrix};
/// // x = a^2 x + 1 with a = 1/2: x = 4/3.
/// let sol = stein(&SMatrix::<f64, 1, 1>::new(0.5), &SMatrix::<f64, 1, 1>::new(1.0)).unwrap();
/// assert!((sol.x[(0, 0)] - 4.0 / 3.0).abs() < 1e-15);
/// assert!(stein(&SMatrix::<f64, 1, 1>::new(1.0), &SMatrix::<f64, 1, 1>::new(1.0)).is_err());
/// ```
pub fn stein<T: Real, const N: usize>(
    a: &SMatrix<T, N, N>,
    w: &SMatrix<T, N, N>,
) -> Result<SteinSolution<T, N>, Error> {
    finite("A", a)?;
    finite("W", w)?;
    let unit = power_of_two_near(crate::linalg::max_abs(w));
    let wu = w / unit;
    let not_stable = |radius: T| Error::NotStable {
        name: "A",
        spectral_radius: radius.to_f64(),
        detail: "the doubling series does not converge",
    };
    let s = smith(a, &wu, Stop::Converged).map_err(not_stable)?;
    let (mut x, mut iterations) = (s.x, s.iterations);
    let (mut r, mut rel) = residual(a, &wu, &x);
    if rel > T::lit(64.0) * T::EPS {
        // dX = A dX A' + R solves the equation for X + dX exactly; dX is small, so its rounding
        // error is small relative to X.
        let d = smith(a, &r, Stop::Converged).map_err(not_stable)?;
        x += d.x;
        iterations += d.iterations;
        (r, rel) = residual(a, &wu, &x);
    }
    let _ = r;
    let tol = T::RESIDUAL_TOL * T::lit(0.1);
    if !(rel <= tol) {
        return Err(Error::NotConverged {
            what: "Stein solver (stein)",
            iterations,
            last_change: rel.to_f64(),
        });
    }
    let x = x * unit;
    if !all_finite(&x) {
        return Err(Error::Overflow {
            what: "Stein solution",
            value: crate::linalg::max_abs(&x).to_f64(),
        });
    }
    Ok(SteinSolution {
        x,
        residual: rel,
        iterations,
    })
}

/// Proof that a matrix is Schur stable.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct Certificate<T> {
    /// An upper bound of `rho(A)`: from [`certify`], the smaller of the doubling's Gelfand
    /// estimate `||M^(2^k)||_F^(1/2^k)` and the Lyapunov bound `sqrt(1 - 1 / (2 ||P||_F))`; from
    /// a candidate ([`certify_with`]), `sqrt(1 - c)` with `P - A'PA >= c P` proved.
    pub spectral_radius: T,
    /// `||P||_F` of the certificate `P = M'PM + I` of the balanced matrix `M`; `None` when a
    /// candidate Lyapunov matrix gave the proof ([`certify_with`]).
    pub lyapunov_norm: Option<T>,
}

/// Certify that `a` is Schur stable, or fail with [`Error::NotStable`] naming `name`.
///
/// `a` is balanced by a power-of-two diagonal similarity `M = D^-1 A D` (exact); `P = M'PM + I`
/// is summed by doubling until the truncation leaves a residual of at most `1/8`, and accepted
/// when `||P - M'PM - I||_F` plus the rounding bound of its evaluation,
/// `(2n + 4) eps (||M||_F^2 ||P||_F + ||P||_F + sqrt(n))` (which bounds
/// `(2n + 4) eps ||(|M|'|P||M| + |P| + I)||_F`), is at most `1/2`, and the Cholesky
/// factorization of `P - 2n(n + 1) eps ||P||_F I` (shifted by a bound of Cholesky's
/// backward error) succeeds. Then `P - M'PM >= I/2` exactly, which proves `rho(A) < 1`
/// (Lyapunov); near the unit circle `||P||` and the rounding bound grow and the certificate
/// fails before it could be wrong. The defect also carries `(2 tau + tau^2) ||M||_F^2 ||P||_F`,
/// `tau = 32 n eps`, so that every `M + D` with `||D||_2 <= tau ||M||_F` is proved stable too:
/// a matrix known only to rounding (a loop `A - BK`) whose stability that rounding could
/// reverse is refused. Unlike `riccati::stability::certify`, there is no
/// eigenvalue-bound fallback: a loop too non-normal for a certificate in the working precision
/// is refused.
///
/// ```
/// use riccati_fixed::{certify, SMatrix};
/// let m = SMatrix::<f64, 2, 2>::new(0.5, 1e6, 0.0, 0.25);
/// assert!(certify("A", &m).unwrap().spectral_radius < 1.0);
/// assert!(certify("A", &SMatrix::<f64, 1, 1>::new(1.0)).is_err());
/// ```
pub fn certify<T: Real, const N: usize>(name: &'static str, a: &SMatrix<T, N, N>) -> Result<Certificate<T>, Error> {
    let refuse = |radius: T, detail: &'static str| Error::NotStable {
        name,
        spectral_radius: radius.to_f64(),
        detail,
    };
    if !all_finite(a) {
        return Err(refuse(T::one() / T::zero(), "not finite"));
    }
    let m = balance(*a);
    let eye = SMatrix::<T, N, N>::identity();
    let mt = m.transpose();
    let s = smith(&mt, &eye, Stop::Certificate).map_err(|r| {
        refuse(r, "the doubling series of P = M'PM + I does not converge: an eigenvalue on, outside or within rounding of the unit circle")
    })?;
    let p = symmetrize(&s.x);
    let r = p - mt * p * m - eye;
    // || |M|'|P||M| ||_F <= ||M||_F^2 ||P||_F (|| |X| ||_F = ||X||_F, submultiplicative): a
    // looser but rigorous bound without two more products.
    let (mn, pn) = (frobenius_norm(&m), frobenius_norm(&p));
    let gamma = T::lit((2 * N + 4) as f64) * T::EPS;
    let rounding = (mn * mn * pn + pn + T::lit(N as f64).sqrt()) * gamma;
    // `||(M + D)'P(M + D) - M'PM||_2 <= (2 tau + tau^2) ||M||^2 ||P||` for `||D||_2 <= tau ||M||_F`.
    let tau = perturbation::<T, N>();
    let perturbed = (T::lit(2.0) * tau + tau * tau) * mn * mn * pn;
    let defect = frobenius_norm(&r) + rounding + perturbed;
    if !(defect <= T::lit(0.5)) {
        return Err(refuse(
            s.radius,
            "the Lyapunov certificate's residual plus rounding bound exceeds 1/2",
        ));
    }
    let shift = T::lit((2 * N * (N + 1)) as f64) * T::EPS * pn;
    if !(pn.is_finite() && cholesky_ok(&p, N, shift)) {
        return Err(refuse(
            s.radius,
            "the Lyapunov matrix is not positive definite beyond rounding",
        ));
    }
    let bound = (T::one() - T::lit(0.5) / pn).max(T::zero()).sqrt();
    Ok(Certificate {
        spectral_radius: s.radius.min(bound),
        lyapunov_norm: Some(pn),
    })
}

/// Certify that `a` is Schur stable with the candidate Lyapunov matrix `p` first, and by
/// [`certify`] where the candidate proves nothing.
///
/// The stabilizing solution of a control DARE is such a candidate for its own closed loop
/// `A_c = A - BK`: `X - A_c'XA_c = [I; -K]' [Q S; S' R] [I; -K]` plus the residual, positive
/// definite for definite weights. The proof needs two Cholesky factorizations instead of
/// [`certify`]'s doubling series: `P > 0` and `Z - cP > 0`, `Z = P - A'PA`, for a trial
/// `c > 0` (half the smallest `Z_ii / P_ii`, then an eighth of it), each of the Jacobi-scaled
/// matrix `D H D - tau I` (`D = diag(H)^-1/2`), `tau` twice the scaled rounding bound of `H`
/// (`(2n + 4) eps (|A|'|P||A| + |P|) + 2 eps (|Z| + c|P|)`, entrywise) plus Cholesky's own,
/// and `(2 tau + tau^2) |A|'|P||A|` for every `A + D` with `|D| <= tau |A|`, `tau = 32 n eps`
/// (as [`certify`]). Then `A'PA <= (1 - c) P` exactly, so `rho(A)^2 <= 1 - c`, whatever the
/// scaling of `P` (the Jacobi scaling makes the test unit-independent).
///
/// ```
/// use riccati_fixed::{certify_with, SMatrix};
/// let (a, p) = (SMatrix::<f64, 1, 1>::new(0.5), SMatrix::<f64, 1, 1>::new(4.0 / 3.0));
/// let c = certify_with("A", &a, &p).unwrap();
/// assert!(c.lyapunov_norm.is_none() && c.spectral_radius < 1.0 && c.spectral_radius >= 0.5);
/// // A useless candidate leaves the proof to `certify`.
/// let c = certify_with("A", &a, &SMatrix::<f64, 1, 1>::new(-1.0)).unwrap();
/// assert!(c.lyapunov_norm.is_some());
/// assert!(certify_with("A", &SMatrix::<f64, 1, 1>::new(1.5), &p).is_err());
/// ```
pub fn certify_with<T: Real, const N: usize>(
    name: &'static str,
    a: &SMatrix<T, N, N>,
    p: &SMatrix<T, N, N>,
) -> Result<Certificate<T>, Error> {
    match candidate_contraction(a, p) {
        Some(c) => Ok(Certificate {
            // `sqrt` is correctly rounded: two ulps above it bound the exact root.
            spectral_radius: ((T::one() - c).sqrt() * (T::one() + T::lit(2.0) * T::EPS)).min(T::one()),
            lyapunov_norm: None,
        }),
        None => certify(name, a),
    }
}

/// The `c > 0` with `P - A'PA >= c P` and `P > 0` proved ([`certify_with`]), or `None`.
fn candidate_contraction<T: Real, const N: usize>(a: &SMatrix<T, N, N>, p: &SMatrix<T, N, N>) -> Option<T> {
    if !(all_finite(a) && all_finite(p)) {
        return None;
    }
    let p = symmetrize(p);
    let (pa, ap) = (p.abs(), a.abs());
    if !definite(&p, &(pa * T::EPS)) {
        return None;
    }
    let z = symmetrize(&(p - a.transpose() * p * a));
    let gamma = T::lit((2 * N + 4) as f64) * T::EPS;
    // Rounding, and every `A + D` with `|D| <= tau |A|` (entrywise): `2 tau + tau^2` more of
    // `|A|'|P||A|`.
    let tau = perturbation::<T, N>();
    let err = ap.transpose() * pa * ap * (gamma + T::lit(2.0) * tau + tau * tau) + pa * gamma;
    let ratio = (0..N).fold(T::one() / T::zero(), |r, i| r.min(z[(i, i)] / p[(i, i)]));
    if !(ratio > T::zero() && ratio.is_finite()) {
        return None;
    }
    let mut c = T::lit(0.5) * ratio.min(T::one());
    for _ in 0..2 {
        let h = z - p * c;
        let h_err = err + (z.abs() + pa * c) * (T::lit(2.0) * T::EPS);
        if definite(&h, &h_err) {
            return Some(c);
        }
        c *= T::lit(0.125);
    }
    None
}

/// Whether the symmetric `h + E` is positive definite for every `|E| <= err` (entrywise):
/// Cholesky of `D h D - tau I`, `D = diag(h)^-1/2`, `tau = 2 (||D err D||_F + n (n + 2) eps)`
/// (the scaled error and Cholesky's backward error on a unit-diagonal matrix); `false` when
/// `tau >= 1/2`, where nothing is concluded.
fn definite<T: Real, const N: usize>(h: &SMatrix<T, N, N>, err: &SMatrix<T, N, N>) -> bool {
    let mut d = [T::zero(); N];
    for (i, di) in d.iter_mut().enumerate() {
        let hii = h[(i, i)];
        if !(hii > T::zero() && hii.is_finite()) {
            return false;
        }
        *di = T::one() / hii.sqrt();
    }
    let scaled_err = frobenius_norm(&SMatrix::<T, N, N>::from_fn(|i, j| d[i] * err[(i, j)] * d[j]));
    let tau = T::lit(2.0) * (scaled_err + T::lit((N * (N + 2)) as f64) * T::EPS);
    if !(tau < T::lit(0.5)) {
        return false;
    }
    let scaled = SMatrix::<T, N, N>::from_fn(|i, j| d[i] * h[(i, j)] * d[j]);
    cholesky_ok(&scaled, N, tau)
}
