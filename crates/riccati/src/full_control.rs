//! The full-control problem behind Lemma 2 and the robust state predictor: the convex
//! `(L, N)` step of Algorithm 1, the `Y` and `Sigma` equations it alternates with, and the
//! continuation in gamma that supplies a feasible starting gain.
//!
//! Both problems share one compact form (MATH.md, "Lemma 2"). Rows `0..nx` of the stacked
//! matrices are the state rows, the remaining rows are performance-output rows with unit
//! weight; the gain `K` (`p x ny`) acts on all of them:
//!
//! ```text
//! Acal  = Abase + K C2,     B0cal = B0base + K D20,     B1cal = B1base + K D21
//! Ycal  = blkdiag(Y, I),    Phi   = gamma^2 I - B1cal' Ycal B1cal
//! M     = Ycal + Ycal B1cal Phi^-1 B1cal' Ycal
//! f(K)  = tr(M (Acal Sigma Acal' + B0cal B0cal'))
//! ```
//!
//! Lemma 2 uses `Abase = [Ahat; C1hat]`, `B0base = [B0hat; 0]`, `B1base = [B1hat; D11hat]`,
//! `K = [L; N]`, `gamma = 1` (normalized units) and no constant state weight. The state
//! predictor (Section 4) uses `Abase = A`, `B0base = B0`, `B1base = B1`, `K = L` (no `N` rows),
//! its own gamma, and the constant state weight `Q0 = C1'C1 = I` of `z = e`, which enters the
//! `Y` equation but not the minimization (it contributes `tr(Sigma Q0)`, independent of `K`).
//!
//! With `Acal = [At; C1t]` and `B1cal = [B1t; D11t]` split into state and output rows,
//!
//! ```text
//! Y     = dare(At, B1t, Q0 + C1t'C1t, D11t'D11t - gamma^2 I, C1t'D11t)   (maximizing, admissible)
//! Sigma = dlyap(At + B1t Rx, (B0t + B1t Rw)(...)'),  Rx = Phi^-1 B1cal'Ycal Acal,
//!                                                     Rw = Phi^-1 B1cal'Ycal B0cal
//! value = tr(B0cal' M B0cal)      (the algorithm's own cost, without the Sigma term)
//! ```
//!
//! `f` is convex on the domain `Phi > 0`: it is the supremum over the adversary's reply
//! `(Rx, Rw)` of quadratics convex in `K`. A fixed point of the alternation
//! `K -> Y(K) -> Sigma(K, Y) -> argmin f` is a stationary point of the cost `value(K, Y(K))`
//! itself: by the envelope theorem the derivative of the `Y` term through `Y(K)` equals the
//! `Sigma` term of `df/dK`. So [`Alternation::gradient_norm`] measures true stationarity.

use crate::check;
use crate::dare::{dare, DareOptions};
use crate::error::{Error, Result};
use crate::lyap;
use faer::linalg::solvers::{Llt, Solve};
use faer::prelude::*;
use faer::{Mat, MatRef, Side};

/// A full-control problem in the compact form of the module docs.
#[derive(Debug, Clone)]
pub struct FullControl {
    a: Mat<f64>,
    b0: Mat<f64>,
    b1: Mat<f64>,
    c2: Mat<f64>,
    d20: Mat<f64>,
    d21: Mat<f64>,
    q0: Mat<f64>,
    nx: usize,
    gamma2: f64,
}

/// The data of a [`FullControl`] problem, named as in the module docs.
#[derive(Debug, Clone, Copy)]
pub struct FullControlData<'a> {
    /// `Abase`, `p x nx`: state rows first, then performance-output rows.
    pub a: MatRef<'a, f64>,
    /// `B0base`, `p x nw`.
    pub b0: MatRef<'a, f64>,
    /// `B1base`, `p x nd`.
    pub b1: MatRef<'a, f64>,
    /// `C2`, `ny x nx`.
    pub c2: MatRef<'a, f64>,
    /// `D20`, `ny x nw`; `C2 Sigma C2' + D20 D20'` must be positive definite.
    pub d20: MatRef<'a, f64>,
    /// `D21`, `ny x nd`.
    pub d21: MatRef<'a, f64>,
    /// `Q0`, `nx x nx` symmetric: constant state weight of the `Y` equation.
    pub q0: MatRef<'a, f64>,
    /// The level gamma (`1` in Lemma 2's normalized units).
    pub gamma: f64,
}

/// `f`, its gradient and the adversary's reply at one gain.
#[derive(Debug, Clone)]
pub struct Objective {
    /// `f(K) = tr(M (Acal Sigma Acal' + B0cal B0cal'))`.
    pub value: f64,
    /// `df/dK = 2 Ycal (Abar Sigma Cbar' + Bbar Dbar')`.
    pub gradient: Mat<f64>,
    /// `Rx = Phi^-1 B1cal' Ycal Acal`.
    pub rx: Mat<f64>,
    /// `Rw = Phi^-1 B1cal' Ycal B0cal`.
    pub rw: Mat<f64>,
}

/// Settings of [`FullControl::minimize`].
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

/// The minimizer of `f` returned by [`FullControl::minimize`].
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

/// Settings of [`FullControl::alternate`] (Algorithm 1's loop).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct AlternationOptions {
    /// Stop when both `||K+ - K||_F / max(1, ||K+||_F)` and `|v+ - v| / max(1, |v+|)` are below
    /// this. Default `1e-10`.
    pub tol: f64,
    /// Bound on alternations. Default `500`.
    pub max_iter: usize,
    /// Settings of each `(L, N)` step.
    pub newton: NewtonOptions,
    /// Pairs kept for Anderson extrapolation (capped at the number of unknowns); `0` runs the
    /// plain, line-searched iteration. Default `10`.
    pub anderson_depth: usize,
}

impl Default for AlternationOptions {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 500,
            newton: NewtonOptions::default(),
            anderson_depth: 10,
        }
    }
}

/// The converged alternation: gain, `Y`, `Sigma`, value and diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Alternation {
    /// The gain `K`.
    pub k: Mat<f64>,
    /// `Y(K)`, the admissible maximizing Riccati solution.
    pub y: Mat<f64>,
    /// `Sigma(K, Y)`.
    pub sigma: Mat<f64>,
    /// `value = tr(B0cal' M B0cal)` at `(K, Y)`.
    pub value: f64,
    /// Alternations performed.
    pub iterations: usize,
    /// The larger of the last relative changes of `K` and of the value.
    pub last_change: f64,
    /// `||df/dK||_F` at `(K, Y(K), Sigma(K, Y))`: the gradient of the cost itself.
    pub gradient_norm: f64,
    /// Newton steps summed over all `(L, N)` steps.
    pub newton_iterations: usize,
}

/// Quantities at one gain, shared by the value, gradient and Hessian.
struct Local {
    b1cal: Mat<f64>,
    w: Mat<f64>,
    phi: Llt<f64>,
    rx: Mat<f64>,
    rw: Mat<f64>,
    abar: Mat<f64>,
    bbar: Mat<f64>,
    cbar: Mat<f64>,
    dbar: Mat<f64>,
    value: f64,
}

impl FullControl {
    /// Validate the data of the module docs; `nx` is the number of state rows of `Abase`.
    pub fn new(data: FullControlData<'_>) -> Result<Self> {
        let (p, nx) = (data.a.nrows(), data.a.ncols());
        let (nw, nd, ny) = (data.b0.ncols(), data.b1.ncols(), data.c2.nrows());
        check::positive("gamma", data.gamma)?;
        if p < nx || nx == 0 || ny == 0 {
            return Err(Error::ShapeMismatch {
                name: "Abase",
                expected: "(p, nx) with p >= nx >= 1".into(),
                got: check::shape_str(p, nx),
            });
        }
        for (name, m, r, c) in [
            ("B0base", data.b0, p, nw),
            ("B1base", data.b1, p, nd),
            ("C2", data.c2, ny, nx),
            ("D20", data.d20, ny, nw),
            ("D21", data.d21, ny, nd),
        ] {
            check::shape(name, m, r, c)?;
            check::finite(name, m)?;
        }
        check::finite("Abase", data.a)?;
        check::shape("Q0", data.q0, nx, nx)?;
        let q0 = check::symmetric("Q0", data.q0, check::DEFAULT_SYMMETRY_TOL)?;
        Ok(Self {
            a: data.a.to_owned(),
            b0: data.b0.to_owned(),
            b1: data.b1.to_owned(),
            c2: data.c2.to_owned(),
            d20: data.d20.to_owned(),
            d21: data.d21.to_owned(),
            q0,
            nx,
            gamma2: data.gamma * data.gamma,
        })
    }

    /// Rows `p` of the stacked system (state plus output rows); `K` is `p x ny`.
    pub fn rows(&self) -> usize {
        self.a.nrows()
    }
    /// Measurement dimension `ny`.
    pub fn ny(&self) -> usize {
        self.c2.nrows()
    }
    /// Number of state rows `nx`.
    pub fn nx(&self) -> usize {
        self.nx
    }
    /// `true` when `D21 = 0`: then `Phi` does not depend on `K` and `f` is quadratic.
    pub fn adversary_unmeasured(&self) -> bool {
        self.d21.norm_max() == 0.0
    }

    fn check_gain(&self, k: MatRef<'_, f64>) -> Result<()> {
        check::shape("K", k, self.rows(), self.ny())?;
        check::finite("K", k)
    }

    /// `(Acal, B0cal, B1cal) = (Abase + K C2, B0base + K D20, B1base + K D21)`.
    fn stacked(&self, k: MatRef<'_, f64>) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        (
            &self.a + k * &self.c2,
            &self.b0 + k * &self.d20,
            &self.b1 + k * &self.d21,
        )
    }

    /// `Ycal = blkdiag(Y, I)`.
    fn weight(&self, y: MatRef<'_, f64>) -> Mat<f64> {
        let (nx, p) = (self.nx, self.rows());
        Mat::from_fn(p, p, |i, j| match (i < nx, j < nx) {
            (true, true) => y[(i, j)],
            (false, false) if i == j => 1.0,
            _ => 0.0,
        })
    }

    /// `Phi = gamma^2 I - B1cal' W B1cal`, factored; `None` outside the domain `Phi > 0`.
    fn phi(&self, b1cal: &Mat<f64>, w: &Mat<f64>) -> Option<Llt<f64>> {
        let nd = b1cal.ncols();
        let phi = Mat::<f64>::identity(nd, nd) * Scale(self.gamma2) - b1cal.transpose() * w * b1cal;
        if !check::all_finite(phi.as_ref()) {
            return None;
        }
        check::symmetrize(phi.as_ref()).llt(Side::Lower).ok()
    }

    /// Everything `f` and its derivatives need at `K`; `None` outside `Phi > 0`.
    fn local(&self, k: MatRef<'_, f64>, w: &Mat<f64>, sigma: MatRef<'_, f64>) -> Option<Local> {
        let (acal, b0cal, b1cal) = self.stacked(k);
        let phi = self.phi(&b1cal, w)?;
        let gx = b1cal.transpose() * w * &acal;
        let gw = b1cal.transpose() * w * &b0cal;
        let rx = phi.solve(&gx);
        let rw = phi.solve(&gw);
        let value = trace((acal.transpose() * w * &acal + gx.transpose() * &rx) * sigma)
            + trace(b0cal.transpose() * w * &b0cal + gw.transpose() * &rw);
        let abar = &acal + &b1cal * &rx;
        let bbar = &b0cal + &b1cal * &rw;
        let cbar = &self.c2 + &self.d21 * &rx;
        let dbar = &self.d20 + &self.d21 * &rw;
        Some(Local {
            b1cal,
            w: w.clone(),
            phi,
            rx,
            rw,
            abar,
            bbar,
            cbar,
            dbar,
            value,
        })
    }

    /// `df/dK = 2 Ycal (Abar Sigma Cbar' + Bbar Dbar')` (envelope theorem: the adversary's
    /// reply is optimal, so its own variation drops out).
    fn gradient(loc: &Local, sigma: MatRef<'_, f64>) -> Mat<f64> {
        (&loc.w * (&loc.abar * sigma * loc.cbar.transpose() + &loc.bbar * loc.dbar.transpose())) * Scale(2.0)
    }

    /// The Hessian applied to a direction `dK`: the exact derivative of the gradient, with the
    /// reply's variation from differentiating its stationarity `Phi R = B1cal' W (.)`:
    /// `dRx = Phi^-1 (D21' dK' W Abar + B1cal' W dK Cbar)`, likewise `dRw` with `(Bbar, Dbar)`.
    fn hessian_times(&self, loc: &Local, sigma: MatRef<'_, f64>, dk: MatRef<'_, f64>) -> Mat<f64> {
        let w = &loc.w;
        let dkw = dk.transpose() * w;
        let b1w = loc.b1cal.transpose() * w;
        let drx = loc
            .phi
            .solve(self.d21.transpose() * &dkw * &loc.abar + &b1w * dk * &loc.cbar);
        let drw = loc
            .phi
            .solve(self.d21.transpose() * &dkw * &loc.bbar + &b1w * dk * &loc.dbar);
        let da = dk * &loc.cbar + &loc.b1cal * &drx;
        let db = dk * &loc.dbar + &loc.b1cal * &drw;
        let inner = &da * sigma * loc.cbar.transpose()
            + &loc.abar * sigma * drx.transpose() * self.d21.transpose()
            + &db * loc.dbar.transpose()
            + &loc.bbar * drw.transpose() * self.d21.transpose();
        (w * inner) * Scale(2.0)
    }

    /// `f(K)` and its gradient for fixed `Y` (`nx x nx`) and `Sigma` (`nx x nx`); fails with
    /// [`Error::InvalidArgument`] when `K` is outside the domain `Phi > 0`.
    pub fn objective(&self, k: MatRef<'_, f64>, y: MatRef<'_, f64>, sigma: MatRef<'_, f64>) -> Result<Objective> {
        self.check_gain(k)?;
        self.check_state_matrix("Y", y)?;
        self.check_state_matrix("Sigma", sigma)?;
        let w = self.weight(y);
        let loc = self.local(k, &w, sigma).ok_or_else(outside_domain)?;
        let gradient = Self::gradient(&loc, sigma);
        Ok(Objective {
            value: loc.value,
            gradient,
            rx: loc.rx,
            rw: loc.rw,
        })
    }

    fn check_state_matrix(&self, name: &'static str, m: MatRef<'_, f64>) -> Result<()> {
        check::shape(name, m, self.nx, self.nx)?;
        check::finite(name, m)
    }

    /// The Hessian of `f` as a `(p ny) x (p ny)` matrix on `vec(K)` (column-major), built
    /// from exact Hessian-vector products (the derivative of the gradient, the adversary's
    /// reply differentiated through its stationarity condition) on the unit directions.
    pub fn hessian(&self, k: MatRef<'_, f64>, y: MatRef<'_, f64>, sigma: MatRef<'_, f64>) -> Result<Mat<f64>> {
        self.check_gain(k)?;
        self.check_state_matrix("Y", y)?;
        self.check_state_matrix("Sigma", sigma)?;
        let w = self.weight(y);
        let loc = self.local(k, &w, sigma).ok_or_else(outside_domain)?;
        Ok(self.hessian_at(&loc, sigma))
    }

    fn hessian_at(&self, loc: &Local, sigma: MatRef<'_, f64>) -> Mat<f64> {
        let (p, ny) = (self.rows(), self.ny());
        let nv = p * ny;
        let mut h = Mat::<f64>::zeros(nv, nv);
        for col in 0..nv {
            let dk = Mat::from_fn(p, ny, |i, j| if i + j * p == col { 1.0 } else { 0.0 });
            let hv = self.hessian_times(loc, sigma, dk.as_ref());
            for j in 0..ny {
                for i in 0..p {
                    h[(i + j * p, col)] = hv[(i, j)];
                }
            }
        }
        check::symmetrize(h.as_ref())
    }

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

    /// The closed-form minimizer when `D21 = 0` (then `Phi` and `M` do not depend on `K`, and
    /// `M`-weighted least squares gives the same `K` for every `M > 0`):
    /// `K = -(Abase Sigma C2' + B0base D20')(C2 Sigma C2' + D20 D20')^-1`, a Kalman-type gain.
    pub fn closed_form(&self, sigma: MatRef<'_, f64>) -> Result<Mat<f64>> {
        if !self.adversary_unmeasured() {
            return Err(Error::InvalidArgument {
                name: "D21",
                reason: "the closed-form (L, N) step needs D21 = 0".into(),
            });
        }
        self.check_state_matrix("Sigma", sigma)?;
        self.kalman_type_gain(sigma)
    }

    /// `-(Abase Sigma C2' + B0base D20')(C2 Sigma C2' + D20 D20')^-1` on validated input.
    fn kalman_type_gain(&self, sigma: MatRef<'_, f64>) -> Result<Mat<f64>> {
        let v = &self.c2 * sigma * self.c2.transpose() + &self.d20 * self.d20.transpose();
        let rhs = &self.a * sigma * self.c2.transpose() + &self.b0 * self.d20.transpose();
        let v = check::symmetrize(v.as_ref())
            .llt(Side::Lower)
            .map_err(|_| Error::InvalidArgument {
                name: "D20",
                reason: "the innovation covariance C2 Sigma C2' + D20 D20' must be positive definite".into(),
            })?;
        // K V = -rhs with V symmetric: K = -(V^-1 rhs')'.
        Ok(-v.solve(rhs.transpose()).transpose().to_owned())
    }

    /// The Kalman gains of the state rows: `Sigma* = dare(At', C2', B0 B0', D20 D20', B0 D20')`
    /// (state rows of `Abase`, `B0base`; the cross term is kept), then the closed form at
    /// `Sigma*`. For Lemma 2 this is `[L; N]` of the Kalman filter of `Ghat`.
    pub fn kalman_gain(&self) -> Result<Mat<f64>> {
        let nx = self.nx;
        let a = self.a.as_ref().subrows(0, nx);
        let b0 = self.b0.as_ref().subrows(0, nx);
        let w = b0 * b0.transpose();
        let v = &self.d20 * self.d20.transpose();
        let s = b0 * self.d20.transpose();
        let sol = dare(
            a.transpose(),
            self.c2.transpose(),
            w.as_ref(),
            v.as_ref(),
            Some(s.as_ref()),
            &DareOptions::default(),
        )?;
        self.kalman_type_gain(sol.x.as_ref())
    }

    /// `Y(K) = dare(At, B1t, Q0 + C1t'C1t, D11t'D11t - gamma^2 I, C1t'D11t)` with the game
    /// checks: `Y >= 0` and `Phi > 0`. Fails when the gain admits no maximizing adversary.
    pub fn riccati(&self, k: MatRef<'_, f64>) -> Result<Mat<f64>> {
        self.check_gain(k)?;
        let (acal, _, b1cal) = self.stacked(k);
        let (nx, p, nd) = (self.nx, self.rows(), b1cal.ncols());
        let at = acal.as_ref().subrows(0, nx);
        let b1t = b1cal.as_ref().subrows(0, nx);
        let c1t = acal.as_ref().subrows(nx, p - nx);
        let d11t = b1cal.as_ref().subrows(nx, p - nx);
        let q = &self.q0 + c1t.transpose() * c1t;
        let r = d11t.transpose() * d11t - Mat::<f64>::identity(nd, nd) * Scale(self.gamma2);
        let s = c1t.transpose() * d11t;
        let sol = dare(
            at,
            b1t,
            q.as_ref(),
            r.as_ref(),
            Some(s.as_ref()),
            &DareOptions::game(nd),
        )?;
        Ok(sol.x)
    }

    /// `Sigma = dlyap(At + B1t Rx, (B0t + B1t Rw)(...)')`: the state rows of `Abar`, `Bbar`.
    pub fn covariance(&self, k: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Result<Mat<f64>> {
        self.check_gain(k)?;
        self.check_state_matrix("Y", y)?;
        let nx = self.nx;
        let w = self.weight(y);
        let zero = Mat::<f64>::zeros(nx, nx);
        let loc = self.local(k, &w, zero.as_ref()).ok_or_else(outside_domain)?;
        let a = loc.abar.as_ref().subrows(0, nx);
        let b = loc.bbar.as_ref().subrows(0, nx);
        let sol = lyap::dlyap(a, (b * b.transpose()).as_ref()).map_err(|e| match e {
            Error::NotStable {
                spectral_radius,
                detail,
                ..
            } => Error::NotStable {
                name: "At + B1t Rx (adversarial error loop)",
                spectral_radius,
                detail,
            },
            other => other,
        })?;
        Ok(check::symmetrize(sol.x.as_ref()))
    }

    /// The algorithm's value `tr(B0cal' M B0cal)` at `(K, Y)`, i.e.
    /// `tr(D10t'D10t + B0t'Y B0t + Gw'Phi^-1 Gw)`.
    pub fn value(&self, k: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Result<f64> {
        self.check_gain(k)?;
        self.check_state_matrix("Y", y)?;
        let zero = Mat::<f64>::zeros(self.nx, self.nx);
        let loc = self
            .local(k, &self.weight(y), zero.as_ref())
            .ok_or_else(outside_domain)?;
        Ok(loc.value)
    }

    /// One `(L, N)` step: the closed form when `D21 = 0`, Newton otherwise.
    fn gain_step(
        &self,
        k: &Mat<f64>,
        y: &Mat<f64>,
        sigma: &Mat<f64>,
        opts: &NewtonOptions,
    ) -> Result<(Mat<f64>, usize)> {
        if self.adversary_unmeasured() {
            return Ok((self.kalman_type_gain(sigma.as_ref())?, 0));
        }
        let min = self.minimize(y.as_ref(), sigma.as_ref(), k.as_ref(), opts)?;
        Ok((min.k, min.iterations))
    }

    /// Step from `k` along the alternation's direction `dir = argmin f - k`, halving until
    /// `Y` is admissible and the cost `J = value(K, Y(K))` decreases (Armijo, with the exact
    /// slope `<dJ/dK, dir>`). `dir` is a descent direction of `J`: `f` is convex and its
    /// gradient at `k` is that of `J`, so `<dJ/dK, dir> <= f(argmin) - f(k) <= 0`. The full
    /// step is plain Algorithm 1; halving only tames it where it would oscillate or leave the
    /// admissible set (near the smallest feasible level). Once the slope is below what `J`
    /// resolves, the first admissible point is taken.
    fn descend(&self, k: &Mat<f64>, dir: &Mat<f64>, value: f64, slope: f64) -> Result<(Mat<f64>, Mat<f64>, f64)> {
        let exact = unresolvable(slope, value);
        let mut t = 1.0;
        let mut last = None;
        for _ in 0..40 {
            let trial = k + dir * Scale(t);
            match self
                .riccati(trial.as_ref())
                .and_then(|y| Ok((self.value(trial.as_ref(), y.as_ref())?, y)))
            {
                Ok((v, y)) if exact || v <= value + 1e-4 * t * slope => return Ok((trial, y, v)),
                Ok(_) => {}
                Err(e) => last = Some(e),
            }
            t *= 0.5;
        }
        Err(last.unwrap_or(Error::NotConverged {
            what: "line search of the (L, N) update",
            iterations: 40,
            last_change: dir.norm_l2(),
        }))
    }

    /// Accept an extrapolated gain only if it is admissible and does not raise the cost.
    fn try_candidate(&self, cand: Mat<f64>, value: f64) -> Option<(Mat<f64>, Mat<f64>, f64)> {
        let y = self.riccati(cand.as_ref()).ok()?;
        let v = self.value(cand.as_ref(), y.as_ref()).ok()?;
        (v <= value + UNRESOLVABLE * value.abs().max(1.0)).then_some((cand, y, v))
    }

    /// Algorithm 1's loop from `k0`: `Y(K)`, then `Sigma(K, Y)`, then `G(K) = argmin f`, until
    /// the relative size of `G(K) - K` (the fixed-point residual) and the relative change of
    /// the value are below `opts.tol`.
    ///
    /// Two safeguards keep its structure (every iterate is evaluated through Y, Sigma and the
    /// `(L, N)` step) but make it reliable near the smallest feasible level, where the plain
    /// iteration `K+ = G(K)` converges ever more slowly and can oscillate: Anderson
    /// extrapolation over the last `opts.anderson_depth` pairs `(K, G(K))`, accepted only when
    /// admissible and not raising the cost; otherwise an Armijo line search on the cost
    /// `J(K) = value(K, Y(K))` along `G(K) - K`, a descent direction of `J`. With
    /// `anderson_depth = 0` and full steps accepted this is exactly Algorithm 1.
    ///
    /// Fails with the Riccati error when `k0` itself admits no admissible `Y` (an infeasible
    /// start), and with [`Error::NotConverged`] (carrying the last change) at the bound.
    pub fn alternate(&self, k0: MatRef<'_, f64>, opts: &AlternationOptions) -> Result<Alternation> {
        check::positive("tol", opts.tol)?;
        let mut k = k0.to_owned();
        let mut y = self.riccati(k.as_ref())?;
        let mut value = self.value(k.as_ref(), y.as_ref())?;
        let (mut last_change, mut newton_iterations) = (f64::INFINITY, 0);
        let mut memory = Anderson::new(opts.anderson_depth.min(self.rows() * self.ny()));
        for it in 1..=opts.max_iter {
            crate::interrupt::check()?;
            let sigma = self.covariance(k.as_ref(), y.as_ref())?;
            let grad = self.objective(k.as_ref(), y.as_ref(), sigma.as_ref())?.gradient;
            let (target, steps) = self.gain_step(&k, &y, &sigma, &opts.newton)?;
            newton_iterations += steps;
            let dir = &target - &k;
            let residual = dir.norm_l2() / k.norm_l2().max(1.0);
            if it > 1 && residual <= opts.tol && last_change <= opts.tol {
                let gradient_norm = grad.norm_l2();
                return Ok(Alternation {
                    k,
                    y,
                    sigma,
                    value,
                    iterations: it - 1,
                    last_change,
                    gradient_norm,
                    newton_iterations,
                });
            }
            memory.push(dir.clone(), target);
            let accelerated = memory.extrapolate().and_then(|cand| self.try_candidate(cand, value));
            let (k_next, y_next, v_next) = match accelerated {
                Some(next) => next,
                None => {
                    memory.keep_last();
                    self.descend(&k, &dir, value, dot(&grad, &dir))?
                }
            };
            let dv = (v_next - value).abs() / v_next.abs().max(1.0);
            last_change = residual.max(dv);
            (k, y, value) = (k_next, y_next, v_next);
        }
        Err(Error::NotConverged {
            what: "Algorithm 1 alternation",
            iterations: opts.max_iter,
            last_change,
        })
    }
}

/// Anderson extrapolation (type II) for the fixed-point map `K -> G(K)`: with residuals
/// `F_i = G(K_i) - K_i`, `K+ = G(K_last) - sum_j c_j (G_{j+1} - G_j)` where `c` minimizes
/// `|F_last - sum_j c_j (F_{j+1} - F_j)|`. For a nearly linear map with `m` unknowns it
/// converges in about `m` steps where the plain iteration needs `log(tol) / log(rate)`.
struct Anderson {
    depth: usize,
    residuals: Vec<Mat<f64>>,
    values: Vec<Mat<f64>>,
}

impl Anderson {
    fn new(depth: usize) -> Self {
        Self {
            depth,
            residuals: Vec::new(),
            values: Vec::new(),
        }
    }

    fn push(&mut self, residual: Mat<f64>, value: Mat<f64>) {
        self.residuals.push(residual);
        self.values.push(value);
        if self.residuals.len() > self.depth + 1 {
            self.residuals.remove(0);
            self.values.remove(0);
        }
    }

    /// Forget all but the newest pair (after a rejected extrapolation).
    fn keep_last(&mut self) {
        let n = self.residuals.len();
        if n > 1 {
            self.residuals.drain(0..n - 1);
            self.values.drain(0..n - 1);
        }
    }

    /// The extrapolated gain, or `None` with fewer than two pairs or a degenerate fit.
    fn extrapolate(&self) -> Option<Mat<f64>> {
        let n = self.residuals.len();
        if n < 2 || self.depth == 0 {
            return None;
        }
        let m = n - 1;
        let df: Vec<Mat<f64>> = (0..m).map(|j| &self.residuals[j + 1] - &self.residuals[j]).collect();
        let last = &self.residuals[m];
        let gram = Mat::from_fn(m, m, |i, j| dot(&df[i], &df[j]));
        let rhs = Mat::from_fn(m, 1, |i, _| dot(&df[i], last));
        // A relative ridge keeps the least-squares fit defined when differences align.
        let ridge = 1e-12 * (0..m).map(|i| gram[(i, i)]).fold(0.0, f64::max);
        let reg = &gram + Mat::<f64>::identity(m, m) * Scale(ridge.max(f64::MIN_POSITIVE));
        let c = reg.llt(Side::Lower).ok()?.solve(&rhs);
        let mut next = self.values[m].clone();
        for j in 0..m {
            next -= (&self.values[j + 1] - &self.values[j]) * Scale(c[(j, 0)]);
        }
        check::all_finite(next.as_ref()).then_some(next)
    }
}

/// Settings of [`continuation`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ContinuationOptions {
    /// The alternation at each level.
    pub alternation: AlternationOptions,
    /// Give up when a step down in `log(gamma)` shrinks below this fraction of the remaining
    /// distance. Default `1e-3`.
    pub min_step: f64,
    /// Bound on attempted levels, failures included. Default `60`.
    pub max_attempts: usize,
    /// Largest level tried when looking for a feasible start, as a multiple of gamma.
    /// Default `1e6`.
    pub max_ratio: f64,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        Self {
            alternation: AlternationOptions::default(),
            min_step: 1e-3,
            max_attempts: 60,
            max_ratio: 1e6,
        }
    }
}

/// The result of [`continuation`]: the problem at the requested level and its solution.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Continued {
    /// The full-control problem at the requested level.
    pub problem: FullControl,
    /// Algorithm 1's converged alternation there.
    pub solution: Alternation,
    /// The levels solved on the way, ending with the requested one.
    pub levels: Vec<f64>,
    /// Levels attempted, failures included.
    pub attempts: usize,
}

/// How Algorithm 1 converged at the requested level (shared by every design built on
/// [`continuation`]).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Convergence {
    /// Alternations at the requested level.
    pub iterations: usize,
    /// The last relative change of the gain or of the value.
    pub final_change: f64,
    /// `||d value / dK||_F` at the solution.
    pub gradient_norm: f64,
    /// Levels solved by the continuation, ending with the requested one (just that level when
    /// the nominal start was feasible there).
    pub levels: Vec<f64>,
}

impl Convergence {
    /// The diagnostics of a closed-form design at `gamma` (Lemma 1): no iterations, exact.
    pub fn closed_form(gamma: f64) -> Self {
        Self {
            iterations: 0,
            final_change: 0.0,
            gradient_norm: 0.0,
            levels: vec![gamma],
        }
    }
}

impl Continued {
    /// The convergence diagnostics of this run.
    pub fn convergence(&self) -> Convergence {
        Convergence {
            iterations: self.solution.iterations,
            final_change: self.solution.last_change,
            gradient_norm: self.solution.gradient_norm,
            levels: self.levels.clone(),
        }
    }
}

/// One attempted level of the continuation: the problem there and its solution.
type Attempt = Result<(FullControl, Alternation)>;

/// Solve the full-control problem `build(gamma)` from a feasible start.
///
/// First from `init(problem)` at `gamma` itself; if that start admits no `Y`, from `init` at
/// levels `2 gamma, 4 gamma, ...` until one converges, then down to `gamma` in steps of
/// `log(gamma)` that double after a success and halve after a failure, each level warm-started
/// from the previous gain. Fails with [`Error::NoAdmissibleGain`] (with the lowest level
/// reached) only when no admissible gain is found at `gamma`.
pub fn continuation(
    gamma: f64,
    build: impl Fn(f64) -> Result<FullControl>,
    init: impl Fn(&FullControl) -> Result<Mat<f64>>,
    opts: &ContinuationOptions,
) -> Result<Continued> {
    continuation_from(gamma, build, init, None, opts)
}

/// [`continuation`] with a known gain `(gamma_k, K_k)` from another level (a sweep's previous
/// design, or a start known to be admissible at `gamma_k`): `K_k` is tried first at `gamma`, and,
/// if that fails, the walk in `log(gamma)` starts at `gamma_k`, from above (`gamma_k > gamma`:
/// down) or from below (`gamma_k < gamma`: up) instead of searching upward for a feasible start.
///
/// Why a solved lower level is continued upwards rather than abandoned: the soft cost
/// `J_gamma(K) = tr(B0cal' M B0cal) + ...` exists for a fixed controller exactly when its loop's
/// H-infinity norm is below gamma, so a controller admissible at `gamma_k` is admissible at every
/// `gamma > gamma_k`, and the solutions move continuously with gamma. Steps small enough keep
/// each alternation's start near its fixed point, where it converges; a failure above a solved
/// level is therefore a failure to converge, never evidence of infeasibility.
///
/// Errors: when the last failure was an alternation that hit its bound
/// ([`Error::NotConverged`]), the run fails with [`Error::SearchNotConverged`] carrying every
/// level attempted, in order; [`Error::NoAdmissibleGain`] is kept for runs in which no
/// admissible gain was found at all (a start that admits no `Y`).
pub fn continuation_from(
    gamma: f64,
    build: impl Fn(f64) -> Result<FullControl>,
    init: impl Fn(&FullControl) -> Result<Mat<f64>>,
    known: Option<(f64, MatRef<'_, f64>)>,
    opts: &ContinuationOptions,
) -> Result<Continued> {
    check::positive("gamma", gamma)?;
    check::positive("min_step", opts.min_step)?;
    let solve_from = |g: f64, k0: Option<&Mat<f64>>| -> Attempt {
        let problem = build(g)?;
        let start = match k0 {
            Some(k) => k.clone(),
            None => init(&problem)?,
        };
        let sol = problem.alternate(start.as_ref(), &opts.alternation)?;
        Ok((problem, sol))
    };
    let mut attempts = 1;
    let mut tried = vec![gamma];
    let known = known.map(|(g, k)| (g, k.to_owned()));
    let first_error = match solve_from(gamma, known.as_ref().map(|(_, k)| k)) {
        Ok((problem, solution)) => {
            return Ok(Continued {
                problem,
                solution,
                levels: vec![gamma],
                attempts,
            })
        }
        Err(e) => retryable(e)?,
    };
    let (mut g_cur, mut k_cur) = match known {
        Some((g, k)) if g != gamma && g.is_finite() && g > 0.0 => (g, k),
        _ => feasible_start(gamma, &solve_from, opts, &mut attempts, &mut tried, &first_error)?,
    };
    let mut levels = vec![g_cur];
    let mut step = 1.0;
    let mut last_error = first_error;
    while attempts < opts.max_attempts && step >= opts.min_step {
        crate::interrupt::check()?;
        let g_try = if step >= 1.0 {
            gamma
        } else {
            g_cur * (gamma / g_cur).powf(step)
        };
        attempts += 1;
        tried.push(g_try);
        match solve_from(g_try, Some(&k_cur)) {
            Ok((problem, solution)) if g_try == gamma => {
                levels.push(gamma);
                return Ok(Continued {
                    problem,
                    solution,
                    levels,
                    attempts,
                });
            }
            Ok((_, solution)) => {
                (g_cur, k_cur) = (g_try, solution.k);
                levels.push(g_cur);
                step = (2.0 * step).min(1.0);
            }
            Err(e) => {
                last_error = retryable(e)?;
                step *= 0.5;
            }
        }
    }
    let reason = last_error.to_string();
    Err(give_up(gamma, g_cur, attempts, &last_error, reason, tried))
}

/// The error of a continuation that did not reach `gamma`: [`Error::SearchNotConverged`] with
/// the levels `tried` when the last failure was an alternation at its bound (an admissible start
/// existed, so nothing was shown infeasible), else [`Error::NoAdmissibleGain`].
fn give_up(gamma: f64, reached: f64, attempts: usize, last: &Error, reason: String, tried: Vec<f64>) -> Error {
    match *last {
        Error::NotConverged { last_change, .. } | Error::SearchNotConverged { last_change, .. } => {
            Error::SearchNotConverged {
                what: "continuation in gamma (Algorithm 1 alternation at its iteration bound)",
                iterations: attempts,
                last_change,
                history: tried,
            }
        }
        _ => Error::NoAdmissibleGain {
            gamma,
            lowest_gamma_reached: reached,
            attempts,
            reason,
        },
    }
}

/// Double the level from `2 gamma` until `init` gives a start that converges.
fn feasible_start(
    gamma: f64,
    solve_from: &dyn Fn(f64, Option<&Mat<f64>>) -> Attempt,
    opts: &ContinuationOptions,
    attempts: &mut usize,
    tried: &mut Vec<f64>,
    first_error: &Error,
) -> Result<(f64, Mat<f64>)> {
    let mut g = 2.0 * gamma;
    let mut last = first_error.clone();
    while g <= opts.max_ratio * gamma && *attempts < opts.max_attempts {
        *attempts += 1;
        tried.push(g);
        match solve_from(g, None) {
            Ok((_, sol)) => return Ok((g, sol.k)),
            Err(e) => last = retryable(e)?,
        }
        g *= 2.0;
    }
    let reason = format!("no feasible start up to gamma = {:.6e}: {last}", g / 2.0);
    Err(give_up(gamma, f64::INFINITY, *attempts, &last, reason, tried.clone()))
}

/// A failed attempt that a different level or start may cure (a numerical outcome), as
/// `Ok`; a contract violation (shapes, non-finite or non-symmetric data, invalid arguments)
/// that no other level can, as `Err`.
fn retryable(e: Error) -> Result<Error> {
    match e {
        Error::ShapeMismatch { .. } | Error::NotFinite { .. } | Error::NotSymmetric { .. } | Error::Interrupted => {
            Err(e)
        }
        Error::InvalidArgument { name, .. } if name != "K" => Err(e),
        other => Ok(other),
    }
}

fn outside_domain() -> Error {
    Error::InvalidArgument {
        name: "K",
        reason: "outside the domain Phi = gamma^2 I - B1cal' Ycal B1cal > 0".into(),
    }
}

/// Relative size of a predicted change of a cost below which rounding in the cost itself
/// (evaluated from Riccati and Lyapunov solutions) hides it.
const UNRESOLVABLE: f64 = 1e-11;

/// Whether a predicted change `slope` (a directional derivative, negative for descent) of a
/// cost of size `value` is too small to be measured by evaluating the cost.
fn unresolvable(slope: f64, value: f64) -> bool {
    let bound = UNRESOLVABLE * value.abs().max(1.0);
    slope.is_nan() || bound.is_nan() || -slope <= bound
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

/// `tr(m)`.
fn trace(m: Mat<f64>) -> f64 {
    m.diagonal().column_vector().sum()
}

/// `<a, b> = tr(a' b)`.
fn dot(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)] * b[(i, j)];
        }
    }
    s
}
