//! The convex `(L, N)` step of Algorithm 1: Newton's method on `f` for fixed `Y`, `Sigma`.

use super::{dot, outside_domain, unresolvable, FullControl, Local};
use crate::check;
use crate::error::{Error, Result};
use faer::linalg::solvers::Solve;
use faer::prelude::*;
use faer::{Mat, MatRef, Side};

/// Settings of [`FullControl::minimize`], Newton's method `vec(K+) = vec(K) - t H^-1 vec(df/dK)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct NewtonOptions {
    /// Stop when `||df/dK||_F max(1, ||K||_F) <= grad_tol max(1, f)` (a scale-free
    /// stationarity measure). Default `1e-10`.
    pub grad_tol: f64,
    /// Bound on Newton steps. Default `50` (Newton converges quadratically; 3 to 8 is typical).
    pub max_iter: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            grad_tol: 1e-10,
            max_iter: 50,
        }
    }
}

/// The minimizer `K = argmin { f(K) : Phi(K) > 0 }` returned by [`FullControl::minimize`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Minimum {
    /// The minimizing gain `K`.
    pub k: Mat<f64>,
    /// `f(K)`.
    pub value: f64,
    /// `||df/dK||_F` at `K`.
    pub gradient_norm: f64,
    /// Newton steps taken.
    pub iterations: usize,
}

impl FullControl {
    /// Minimize `f` over `Phi > 0` for fixed `Y`, `Sigma`, from a gain `k0` inside the domain.
    ///
    /// Newton's method with the analytic Hessian and an Armijo backtracking line search that
    /// rejects any trial point outside `Phi > 0`. Newton rather than quasi-Newton: the
    /// unknowns number `p ny` (a handful), so forming the exact Hessian costs `p ny` products
    /// of small matrices, far less than the Riccati solve of each alternation, and it buys
    /// quadratic convergence to a gradient at rounding level in a few steps, which the
    /// alternation's own tolerance needs. `f` is convex, so the Hessian is positive
    /// semidefinite; a singular one is regularized by a growing shift.
    pub fn minimize(
        &self,
        y: MatRef<'_, f64>,
        sigma: MatRef<'_, f64>,
        k0: MatRef<'_, f64>,
        opts: &NewtonOptions,
    ) -> Result<Minimum> {
        self.check_gain(k0)?;
        self.check_state_matrix("Y", y)?;
        self.check_state_matrix("Sigma", sigma)?;
        check::positive("grad_tol", opts.grad_tol)?;
        let w = self.weight(y);
        let mut k = k0.to_owned();
        let mut loc = self.local(k.as_ref(), &w, sigma).ok_or_else(outside_domain)?;
        for it in 0..=opts.max_iter {
            crate::interrupt::check()?;
            let g = Self::gradient(&loc, sigma);
            let gnorm = g.norm_l2();
            if stationary(gnorm, k.norm_l2(), loc.value, opts.grad_tol) {
                return Ok(Minimum {
                    k,
                    value: loc.value,
                    gradient_norm: gnorm,
                    iterations: it,
                });
            }
            if it == opts.max_iter {
                break;
            }
            let step = newton_step(&self.hessian_at(&loc, sigma), &g);
            let next = if unresolvable(dot(&g, &step), loc.value) {
                self.rounding_step(&k, &step, gnorm, &w, sigma)
            } else {
                self.line_search(&k, &step, &g, &loc, &w, sigma)
            };
            match next {
                Some((k_next, loc_next)) => {
                    k = k_next;
                    loc = loc_next;
                }
                // No progress is measurable any more: f and its gradient are flat to rounding.
                None if unresolvable(dot(&g, &step), loc.value) => {
                    return Ok(Minimum {
                        k,
                        value: loc.value,
                        gradient_norm: gnorm,
                        iterations: it,
                    });
                }
                None => break,
            }
        }
        let gnorm = Self::gradient(&loc, sigma).norm_l2();
        Err(Error::NotConverged {
            what: "Newton (L, N) step",
            iterations: opts.max_iter,
            last_change: gnorm,
        })
    }

    /// The full Newton step once the predicted decrease is below what `f` can resolve: Newton
    /// is then in its quadratic regime, so the step is kept only if it lowers the gradient.
    fn rounding_step(
        &self,
        k: &Mat<f64>,
        step: &Mat<f64>,
        gnorm: f64,
        w: &Mat<f64>,
        sigma: MatRef<'_, f64>,
    ) -> Option<(Mat<f64>, Local)> {
        let trial = k + step;
        let loc = self.local(trial.as_ref(), w, sigma)?;
        (Self::gradient(&loc, sigma).norm_l2() < gnorm).then_some((trial, loc))
    }

    /// Armijo backtracking from `k` along `step`; trial points outside `Phi > 0` are rejected.
    fn line_search(
        &self,
        k: &Mat<f64>,
        step: &Mat<f64>,
        g: &Mat<f64>,
        loc: &Local,
        w: &Mat<f64>,
        sigma: MatRef<'_, f64>,
    ) -> Option<(Mat<f64>, Local)> {
        let slope = dot(g, step);
        if slope.is_nan() || slope >= 0.0 {
            return None;
        }
        let mut t = 1.0;
        for _ in 0..60 {
            let trial = k + step * Scale(t);
            if let Some(l) = self.local(trial.as_ref(), w, sigma) {
                if l.value <= loc.value + 1e-4 * t * slope {
                    return Some((trial, l));
                }
            }
            t *= 0.5;
        }
        None
    }
}

/// Stationarity test `||G|| max(1, ||K||) <= tol max(1, |f|)`.
fn stationary(gnorm: f64, knorm: f64, value: f64, tol: f64) -> bool {
    gnorm * knorm.max(1.0) <= tol * value.abs().max(1.0)
}

/// The Newton direction `-H^-1 g` on `vec(K)`, shifting `H` by a growing multiple of its
/// largest diagonal entry while its Cholesky factorization fails (singular `H`).
fn newton_step(h: &Mat<f64>, g: &Mat<f64>) -> Mat<f64> {
    let (p, ny) = (g.nrows(), g.ncols());
    let nv = p * ny;
    let rhs = Mat::from_fn(nv, 1, |r, _| -g[(r % p, r / p)]);
    let scale = (0..nv)
        .map(|i| h[(i, i)].abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut shift = 0.0;
    for _ in 0..30 {
        let shifted = h + Mat::<f64>::identity(nv, nv) * Scale(shift);
        if let Ok(llt) = shifted.llt(Side::Lower) {
            let x = llt.solve(&rhs);
            if check::all_finite(x.as_ref()) {
                return Mat::from_fn(p, ny, |i, j| x[(i + j * p, 0)]);
            }
        }
        shift = if shift == 0.0 { 1e-12 * scale } else { shift * 10.0 };
    }
    // Gradient descent as a last resort; the line search scales it.
    g * Scale(-1.0 / scale)
}
