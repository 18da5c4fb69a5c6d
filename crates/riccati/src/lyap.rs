//! Discrete Lyapunov (Stein) equations.
//!
//! Covariance form `X = A X A' + W` (scipy's `solve_discrete_lyapunov(A, W)`), and the
//! observability form `X = A' X A + W`, i.e. `A' X A - X + W = 0` (the paper's `dlyap`).
//!
//! The solver is squared Smith doubling, `X_{k+1} = X_k + A_k X_k A_k'`, `A_{k+1} = A_k^2`,
//! which sums the series `X = sum_j A^j W A'^j` in `O(log(1 / (1 - rho)))` steps of matrix
//! products, so it stays fast for a spectral radius close to one; one step of iterative
//! refinement on the residual then recovers the accuracy the doubling loses to rounding.
//! Convergence of the doubling is itself a certificate of stability: it stops only once
//! `||A^(2^k)||_F < 1/2`, which forces `rho(A) < 1`.

use crate::check;
use crate::error::{Error, Result};
use faer::{Mat, MatRef};

/// Squarings after which the doubling gives up (`rho(A)^(2^64)` underflows for any
/// `rho < 1 - 1e-19`, so more steps cannot help).
const MAX_DOUBLINGS: usize = 64;

/// Relative residual above which one refinement step is taken.
const REFINE_ABOVE: f64 = 1e-14;

/// Default tolerance on the relative residual of a returned solution.
pub const DEFAULT_LYAP_TOL: f64 = 1e-9;

/// A verified solution of a Stein equation, with its diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct LyapSolution {
    /// The solution `X` (symmetric when `W` is).
    pub x: Mat<f64>,
    /// Relative residual `||A X A' + W - X||_F / (||A X A'||_F + ||W||_F + ||X||_F)`.
    pub residual: f64,
    /// Doubling steps taken (summed over the refinement solve).
    pub iterations: usize,
}

/// Solve the covariance form `X = A X A' + W` for Schur-stable `A`.
///
/// `W` must be square of the order of `A`; it need not be symmetric (then neither is `X`).
/// Fails with [`Error::NotStable`] when `rho(A) >= 1`, where no stationary solution of the
/// series exists, and with [`Error::NotConverged`] if the residual cannot be brought below
/// [`DEFAULT_LYAP_TOL`].
pub fn dlyap(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
    validate(a, w)?;
    stein(a, w)
}

/// Solve the observability form `X = A' X A + W` (i.e. `A' X A - X + W = 0`).
pub fn dlyap_obs(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
    validate(a, w)?;
    stein(a.transpose(), w)
}

fn validate(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<()> {
    let n = check::square("A", a)?;
    check::shape("W", w, n, n)?;
    check::finite("A", a)?;
    check::finite("W", w)
}

/// `X = A X A' + W` on validated input; the workhorse behind both public forms.
pub(crate) fn stein(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
    let (mut x, mut iterations) = smith(a, w)?;
    let mut r = residual_matrix(a, w, x.as_ref());
    let mut rel = relative(a, w, x.as_ref(), r.as_ref());
    if rel > REFINE_ABOVE {
        // X + dX with dX = A dX A' + R solves the equation exactly; the correction is small,
        // so its own rounding error is small relative to X.
        let (dx, k) = smith(a, r.as_ref())?;
        x += dx;
        iterations += k;
        r = residual_matrix(a, w, x.as_ref());
        rel = relative(a, w, x.as_ref(), r.as_ref());
    }
    if rel.is_nan() || rel > DEFAULT_LYAP_TOL {
        return Err(Error::NotConverged {
            what: "Stein solver (dlyap)",
            iterations,
            last_change: rel,
        });
    }
    Ok(LyapSolution {
        x,
        residual: rel,
        iterations,
    })
}

/// Squared Smith doubling; returns the sum and the number of squarings.
fn smith(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<(Mat<f64>, usize)> {
    let mut x = w.to_owned();
    let mut ak = a.to_owned();
    for k in 1..=MAX_DOUBLINGS {
        let inc = &ak * &x * ak.transpose();
        x += &inc;
        ak = &ak * &ak;
        let a_norm = ak.norm_l2();
        if !(a_norm.is_finite() && check::all_finite(x.as_ref())) {
            break;
        }
        let x_norm = x.norm_l2();
        let settled = inc.norm_l2() <= f64::EPSILON * x_norm || x_norm == 0.0;
        if a_norm < 0.5 && (settled || a_norm * a_norm < f64::EPSILON) {
            return Ok((x, k));
        }
    }
    Err(Error::NotStable {
        name: "A",
        spectral_radius: check::spectral_radius(a)?,
    })
}

/// `A X A' + W - X`.
fn residual_matrix(a: MatRef<'_, f64>, w: MatRef<'_, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    a * x * a.transpose() + w - x
}

fn relative(a: MatRef<'_, f64>, w: MatRef<'_, f64>, x: MatRef<'_, f64>, r: MatRef<'_, f64>) -> f64 {
    let scale = (a * x * a.transpose()).norm_l2() + w.norm_l2() + x.norm_l2();
    if scale == 0.0 {
        0.0
    } else {
        r.norm_l2() / scale
    }
}
