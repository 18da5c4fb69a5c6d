//! The full-control problem behind Lemma 2 and the robust state predictor: the convex
//! `(L, N)` step of Algorithm 1, the `Y` and `Sigma` equations it alternates with, and the
//! continuation in gamma that supplies a feasible starting gain.
//!
//! Both problems share one compact form (docs/theory.rst, "Lemma 2"). Rows `0..nx` of the stacked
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
//!
//! The module is split by part: this file holds the problem and its calculus (`f`, gradient,
//! Hessian, the `Y` and `Sigma` equations, the Kalman-type closed form); `newton` the convex
//! `(L, N)` step ([`FullControl::minimize`]); `alternation` Algorithm 1's loop with Anderson
//! acceleration ([`FullControl::alternate`]); `continuation` the walk in gamma ([`continuation`]).

mod alternation;
mod central;
mod continuation;
mod newton;

pub use alternation::{Alternation, AlternationOptions};
pub use continuation::{continuation, continuation_from, ContinuationOptions, Continued, Convergence};
pub use newton::{Minimum, NewtonOptions};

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
