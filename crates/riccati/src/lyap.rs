//! Discrete Lyapunov (Stein) equations.
//!
//! Covariance form `X = A X A' + W` (scipy's `solve_discrete_lyapunov(A, W)`), and the
//! observability form `X = A' X A + W`, i.e. `A' X A - X + W = 0` (the paper's `dlyap`).
//!
//! The solver is squared Smith doubling, `X_{k+1} = X_k + A_k X_k A_k'`, `A_{k+1} = A_k^2`,
//! which sums the series `X = sum_j A^j W A'^j` in `O(log(1 / (1 - rho)))` steps of matrix
//! products, so it stays fast for a spectral radius close to one; one step of iterative
//! refinement on the residual then recovers the accuracy the doubling loses to rounding.
//! The public entry points first certify `rho(A) < 1` by [`crate::stability::certify`]
//! (balancing and a verified Lyapunov certificate): convergence of the doubling alone is no
//! proof near the unit circle, where rounding can make a sum of an unstable series look settled.
//! `W` is scaled by a power of two before the solve (the equation is linear in `W`), so
//! data near the top of the `f64` range neither overflows the residual check nor escapes it.

use crate::check;
use crate::error::{Error, Result};
use crate::stability;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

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
/// series exists, or when stability cannot be certified (a loop within rounding of the unit
/// circle); with [`Error::NotConverged`] if the residual cannot be brought below
/// [`DEFAULT_LYAP_TOL`]; with [`Error::Overflow`] if `X` exceeds the range of `f64`.
pub fn dlyap(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
    LyapWorkspace::new(a.nrows()).dlyap(a, w)
}

/// Solve the observability form `X = A' X A + W` (i.e. `A' X A - X + W = 0`).
pub fn dlyap_obs(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
    LyapWorkspace::new(a.nrows()).dlyap_obs(a, w)
}

/// Buffers of the Smith doubling for Stein equations of order `n`, reused across solves.
///
/// [`dlyap`] and [`dlyap_obs`] are these solves with a fresh workspace; a loop that solves
/// many equations of one size (covariances along a trajectory, a gradient method on a gain)
/// keeps one. Each squaring then runs in the workspace's buffers; only the returned `X` and
/// the residual check allocate.
///
/// ```
/// use faer::mat;
/// let mut ws = riccati::LyapWorkspace::new(1);
/// let sol = ws.dlyap(mat![[0.5]].as_ref(), mat![[1.0]].as_ref()).unwrap();
/// assert!((sol.x[(0, 0)] - 4.0 / 3.0).abs() < 1e-14);
/// ```
#[derive(Debug, Clone)]
pub struct LyapWorkspace {
    /// `A^(2^k)`, and its square being formed.
    ak: Mat<f64>,
    next: Mat<f64>,
    /// The partial sum `X_k` and the increment `A_k X_k A_k'` (via `tmp = A_k X_k`).
    x: Mat<f64>,
    inc: Mat<f64>,
    tmp: Mat<f64>,
}

impl LyapWorkspace {
    /// A workspace for equations of order `n`.
    pub fn new(n: usize) -> Self {
        let z = || Mat::zeros(n, n);
        Self {
            ak: z(),
            next: z(),
            x: z(),
            inc: z(),
            tmp: z(),
        }
    }

    /// The order this workspace serves.
    pub fn dim(&self) -> usize {
        self.ak.nrows()
    }

    /// [`dlyap`] in this workspace: `X = A X A' + W`.
    pub fn dlyap(&mut self, a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
        self.validate(a, w)?;
        stability::certify_stable("A", a)?;
        stein_in(self, a, w)
    }

    /// [`dlyap_obs`] in this workspace: `X = A' X A + W`.
    pub fn dlyap_obs(&mut self, a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
        self.validate(a, w)?;
        stability::certify_stable("A", a)?;
        stein_in(self, a.transpose(), w)
    }

    fn validate(&self, a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<()> {
        validate(a, w)?;
        let n = self.dim();
        if a.nrows() != n {
            return Err(Error::ShapeMismatch {
                name: "A",
                expected: format!("({n}, {n}), the workspace's size"),
                got: check::shape_str(a.nrows(), a.ncols()),
            });
        }
        Ok(())
    }
}

fn validate(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<()> {
    let n = check::square("A", a)?;
    check::shape("W", w, n, n)?;
    check::finite("A", a)?;
    check::finite("W", w)
}

/// `X = A X A' + W` on validated input; the workhorse behind both public forms. It does not
/// certify stability: callers that need the proof (every public answer) certify `A` first.
pub(crate) fn stein(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
    stein_in(&mut LyapWorkspace::new(a.nrows()), a, w)
}

/// [`stein`] in the buffers of `ws` (of order `a.nrows()`): solved for `W / s` with `s` the
/// power of two nearest `max |W_ij|`, then scaled back (exact, barring overflow of `X`).
fn stein_in(ws: &mut LyapWorkspace, a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
    let s = check::power_of_two_near(w.norm_max());
    let mut sol = stein_unit(ws, a, (w * faer::Scale(1.0 / s)).as_ref())?;
    sol.x *= faer::Scale(s);
    if !check::all_finite(sol.x.as_ref()) {
        return Err(Error::Overflow {
            what: "Stein solution (dlyap)",
            value: sol.x.norm_max(),
        });
    }
    Ok(sol)
}

/// [`stein_in`] for `W` of order one.
fn stein_unit(ws: &mut LyapWorkspace, a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<LyapSolution> {
    let (x, iterations, rel) = refined(ws, a, w)?;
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

/// The doubling's `X` for `X = A X A' + W` after one refinement step, with no tolerance
/// applied: for callers that verify the residual themselves (the stability certificate).
pub(crate) fn series(a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<Mat<f64>> {
    refined(&mut LyapWorkspace::new(a.nrows()), a, w).map(|(x, _, _)| x)
}

/// Doubling plus, when the residual is above rounding level, one refinement step:
/// `(X, iterations, relative residual)`.
fn refined(ws: &mut LyapWorkspace, a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<(Mat<f64>, usize, f64)> {
    let iters = smith(ws, a, w)?;
    let (mut x, mut iterations) = (ws.x.clone(), iters);
    let mut r = residual_matrix(a, w, x.as_ref());
    let mut rel = relative(a, w, x.as_ref(), r.as_ref());
    if rel > REFINE_ABOVE {
        // X + dX with dX = A dX A' + R solves the equation exactly; the correction is small,
        // so its own rounding error is small relative to X.
        let k = smith(ws, a, r.as_ref())?;
        x += &ws.x;
        iterations += k;
        r = residual_matrix(a, w, x.as_ref());
        rel = relative(a, w, x.as_ref(), r.as_ref());
    }
    Ok((x, iterations, rel))
}

/// Squared Smith doubling into `ws.x`; returns the number of squarings.
fn smith(ws: &mut LyapWorkspace, a: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<usize> {
    ws.x.copy_from(w);
    ws.ak.copy_from(a);
    for k in 1..=MAX_DOUBLINGS {
        crate::interrupt::check()?;
        matmul(
            ws.tmp.as_mut(),
            Accum::Replace,
            ws.ak.as_ref(),
            ws.x.as_ref(),
            1.0,
            Par::Seq,
        );
        matmul(
            ws.inc.as_mut(),
            Accum::Replace,
            ws.tmp.as_ref(),
            ws.ak.transpose(),
            1.0,
            Par::Seq,
        );
        ws.x += &ws.inc;
        matmul(
            ws.next.as_mut(),
            Accum::Replace,
            ws.ak.as_ref(),
            ws.ak.as_ref(),
            1.0,
            Par::Seq,
        );
        std::mem::swap(&mut ws.ak, &mut ws.next);
        let a_norm = ws.ak.norm_l2();
        if !(a_norm.is_finite() && check::all_finite(ws.x.as_ref())) {
            break;
        }
        let x_norm = ws.x.norm_l2();
        let settled = ws.inc.norm_l2() <= f64::EPSILON * x_norm || x_norm == 0.0;
        if a_norm < 0.5 && (settled || a_norm * a_norm < f64::EPSILON) {
            return Ok(k);
        }
    }
    let spectral_radius = check::spectral_radius(a)?;
    if spectral_radius < 1.0 && !check::all_finite(ws.x.as_ref()) {
        // A stable A whose series still overflows: W's scale, not instability, is the cause.
        return Err(Error::Overflow {
            what: "Stein solution (dlyap)",
            value: ws.x.norm_max(),
        });
    }
    Err(Error::NotStable {
        name: "A",
        spectral_radius,
        detail: "the doubling series does not converge".into(),
    })
}

/// `A X A' + W - X`.
fn residual_matrix(a: MatRef<'_, f64>, w: MatRef<'_, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    a * x * a.transpose() + w - x
}

fn relative(a: MatRef<'_, f64>, w: MatRef<'_, f64>, x: MatRef<'_, f64>, r: MatRef<'_, f64>) -> f64 {
    let axa = a * x * a.transpose();
    let scale = check::sum_of_norms(&[axa.as_ref(), w, x]);
    if scale == 0.0 {
        0.0
    } else {
        r.norm_l2() / scale
    }
}
