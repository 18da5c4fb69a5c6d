//! Lemma 2 with Algorithm 1: soft-constrained output feedback at level gamma.
//!
//! Lemma 1 gives `P, E, F, Delta, Psi`. Factor `Psi = T' diag(-I, I) T`,
//! `T = [[T11, 0], [T21, T22]]`, with `T22 = chol(Psi22)` (upper, `T22'T22 = Psi22`),
//! `T21 = T22'^-1 Psi21`, `T11 = chol(T21'T21 - Psi11)`; the hat system is
//!
//! ```text
//! Ahat  = A + B1 E,       B0hat  = B0 + B1 Delta,    B1hat  = B1 T11^-1,   B2hat = B2 T22^-1
//! C1hat = -T22 F,         D11hat = T21 T11^-1
//! C2hat = C2 + D21 E,     D20hat = D20 + D21 Delta,  D21hat = D21 T11^-1
//! ```
//!
//! a full-control problem in normalized units ([`FullControl`] with `Abase = [Ahat; C1hat]`,
//! `B0base = [B0hat; 0]`, `B1base = [B1hat; D11hat]`, `K = [L; N]`, gamma `1`). Algorithm 1
//! alternates `Y`, `Sigma` and the convex `(L, N)` step; the controller is
//!
//! ```text
//! Ak = Ahat - B2hat (C1hat + N C2hat) + L C2hat,   Bk = L - B2hat N
//! Ck = T22^-1 (C1hat + N C2hat),                   Dk = T22^-1 N
//! ```
//!
//! The algorithm's own value `tr(J_sf) + tr(D10t'D10t + B0t'Y B0t + Gw'Phi^-1 Gw)` equals the
//! closed loop's soft cost when `D21 = 0`; with `D21 != 0` and feedthrough it does not (docs/theory.rst:
//! the proof assumes `u_t` independent of `w_t`), so the result reports both and the
//! independent closed-loop evaluation is the truth.

use crate::check;
use crate::controller::{closed_loop, vstack, Controller};
use crate::error::{Error, Result};
use crate::eval::{soft_cost, SoftCost};
use crate::full_control::{continuation_from, ContinuationOptions, Convergence, FullControl, FullControlData};
use crate::game::{lemma1, Lemma1};
use crate::plant::Plant;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Side};

/// Lemma 2's change of variables at one level (module docs give the formulas).
#[derive(Debug, Clone)]
pub struct HatSystem {
    /// Lemma 1 at this level.
    pub lemma1: Lemma1,
    /// `T11`, upper triangular, `nd x nd`.
    pub t11: Mat<f64>,
    /// `T21`, `nu x nd`.
    pub t21: Mat<f64>,
    /// `T22`, upper triangular, `nu x nu`.
    pub t22: Mat<f64>,
    /// `Ahat = A + B1 E`.
    pub a: Mat<f64>,
    /// `B0hat = B0 + B1 Delta`.
    pub b0: Mat<f64>,
    /// `B1hat = B1 T11^-1`.
    pub b1: Mat<f64>,
    /// `B2hat = B2 T22^-1`.
    pub b2: Mat<f64>,
    /// `C1hat = -T22 F`.
    pub c1: Mat<f64>,
    /// `D11hat = T21 T11^-1`.
    pub d11: Mat<f64>,
    /// `C2hat = C2 + D21 E`.
    pub c2: Mat<f64>,
    /// `D20hat = D20 + D21 Delta`.
    pub d20: Mat<f64>,
    /// `D21hat = D21 T11^-1`.
    pub d21: Mat<f64>,
}

/// Lemma 1 at `gamma` and the change of variables of Lemma 2.
///
/// Fails as [`lemma1`] does below its smallest admissible level, and with
/// [`Error::InvalidArgument`] when `Psi22 = B2'PB2 + R` is not positive definite (`R > 0` is
/// one of Lemma 2's hypotheses).
pub fn hat_system(plant: &Plant, gamma: f64) -> Result<HatSystem> {
    let l1 = lemma1(plant, gamma)?;
    let (nd, nu) = (plant.nd(), plant.nu());
    let psi = check::symmetrize(l1.psi.as_ref());
    let psi11 = psi.as_ref().submatrix(0, 0, nd, nd);
    let psi21 = psi.as_ref().submatrix(nd, 0, nu, nd);
    let l22 = lower_cholesky("Psi22 = B2'PB2 + R", psi.as_ref().submatrix(nd, nd, nu, nu))?;
    let mut t21 = psi21.to_owned();
    l22.solve_lower_triangular_in_place(t21.as_mut());
    let l11 = lower_cholesky("T21'T21 - Psi11", (t21.transpose() * &t21 - psi11).as_ref())?;
    let t11_inv = check::upper_inverse(l11.as_ref());
    let t22_inv = check::upper_inverse(l22.as_ref());
    let e = &l1.e;
    Ok(HatSystem {
        a: &plant.a + &plant.b1 * e,
        b0: &plant.b0 + &plant.b1 * &l1.delta,
        b1: &plant.b1 * &t11_inv,
        b2: &plant.b2 * &t22_inv,
        c1: -(l22.transpose() * &l1.f),
        d11: &t21 * &t11_inv,
        c2: &plant.c2 + &plant.d21 * e,
        d20: &plant.d20 + &plant.d21 * &l1.delta,
        d21: &plant.d21 * &t11_inv,
        t11: l11.transpose().to_owned(),
        t21,
        t22: l22.transpose().to_owned(),
        lemma1: l1,
    })
}

/// The lower Cholesky factor `L` of `m = L L'` (so the upper factor is `L'`).
fn lower_cholesky(name: &'static str, m: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let llt = check::symmetrize(m)
        .llt(Side::Lower)
        .map_err(|_| Error::InvalidArgument {
            name,
            reason: "must be positive definite for the factorization Psi = T' diag(-I, I) T".into(),
        })?;
    Ok(llt.L().to_owned())
}

impl HatSystem {
    /// The full-control problem of the hat system (normalized units, gamma `1`).
    pub fn full_control(&self) -> Result<FullControl> {
        let (nx, nw, nu) = (self.a.nrows(), self.b0.ncols(), self.c1.nrows());
        let a = vstack(self.a.as_ref(), self.c1.as_ref());
        let b0 = vstack(self.b0.as_ref(), Mat::<f64>::zeros(nu, nw).as_ref());
        let b1 = vstack(self.b1.as_ref(), self.d11.as_ref());
        let q0 = Mat::<f64>::zeros(nx, nx);
        FullControl::new(FullControlData {
            a: a.as_ref(),
            b0: b0.as_ref(),
            b1: b1.as_ref(),
            c2: self.c2.as_ref(),
            d20: self.d20.as_ref(),
            d21: self.d21.as_ref(),
            q0: q0.as_ref(),
            gamma: 1.0,
        })
    }

    /// Lemma 2's controller from the gains `L` (`nx x ny`) and `N` (`nu x ny`).
    pub fn controller(&self, l: MatRef<'_, f64>, n: MatRef<'_, f64>) -> Result<Controller> {
        check::shape("L", l, self.a.nrows(), self.c2.nrows())?;
        check::shape("N", n, self.c1.nrows(), self.c2.nrows())?;
        let c1t = &self.c1 + n * &self.c2;
        let ak = &self.a - &self.b2 * &c1t + l * &self.c2;
        let bk = l - &self.b2 * n;
        let t22 = self.t22.partial_piv_lu();
        let ck = t22.solve(&c1t);
        let dk = t22.solve(n);
        Controller::new(ak.as_ref(), bk.as_ref(), ck.as_ref(), dk.as_ref())
    }

    /// `tr(J_sf) = tr(B0'(P + P B1 (gamma^2 I - B1'PB1)^-1 B1'P) B0)`, Lemma 1's soft cost.
    pub fn state_feedback_cost(&self) -> f64 {
        self.lemma1.cost
    }
}

/// Settings of [`output_feedback`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct OutputFeedbackOptions {
    /// The continuation in gamma and, inside it, Algorithm 1's alternation.
    pub continuation: ContinuationOptions,
}

/// Lemma 2's controller at one level, with the algorithm's quantities and diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct OutputFeedback {
    /// The level gamma.
    pub gamma: f64,
    /// The controller `(Ak, Bk, Ck, Dk)`.
    pub controller: Controller,
    /// `L_gamma`, `nx x ny`.
    pub l: Mat<f64>,
    /// `N_gamma`, `nu x ny`.
    pub n: Mat<f64>,
    /// `Y_gamma`.
    pub y: Mat<f64>,
    /// `Sigma_gamma`.
    pub sigma: Mat<f64>,
    /// The algorithm's value `tr(J_sf) + tr(D10t'D10t + B0t'Y B0t + Gw'Phi^-1 Gw)` (a
    /// diagnostic; equals `soft_cost.cost` when `D21 = 0`).
    pub algorithm_value: f64,
    /// The independent closed-loop soft cost of the controller at gamma (the truth).
    pub soft_cost: SoftCost,
    /// How the alternation and the continuation converged.
    pub convergence: Convergence,
    /// The hat system at gamma.
    pub hat: HatSystem,
}

/// Lemma 2 with Algorithm 1 at level `gamma`: the controller `u = F xhat` (Lemma 1's `F` at
/// gamma) with the estimator gains `(L, N)` of the hat system minimizing the soft cost
/// `J_gamma = max_d lim E |z|^2 - gamma^2 |d|^2`, by alternation; initialized from a feasible
/// point (Kalman gains of the hat system, or a continuation down from a larger level where they
/// are feasible).
///
/// Fails below Lemma 1's smallest level with its error, with [`Error::NoAdmissibleGain`] when
/// no admissible `(L, N)` is found at gamma, and with the evaluation's error if the closed loop
/// does not reach level gamma.
pub fn output_feedback(plant: &Plant, gamma: f64, opts: &OutputFeedbackOptions) -> Result<OutputFeedback> {
    output_feedback_from(plant, gamma, None, opts)
}

/// [`output_feedback`] started from a converged stacked gain `K = [L; N]` of another level
/// `(gamma_k, K)` (see [`crate::full_control::continuation_from`]); sweeps over gamma use it.
pub fn output_feedback_from(
    plant: &Plant,
    gamma: f64,
    known: Option<(f64, MatRef<'_, f64>)>,
    opts: &OutputFeedbackOptions,
) -> Result<OutputFeedback> {
    check::positive("gamma", gamma)?;
    let hat = hat_system(plant, gamma)?;
    let build = |g: f64| {
        if g == gamma {
            hat.full_control()
        } else {
            hat_system(plant, g)?.full_control()
        }
    };
    let run = continuation_from(gamma, build, FullControl::kalman_gain, known, &opts.continuation)?;
    let convergence = run.convergence();
    let sol = run.solution;
    let nx = plant.nx();
    let l = sol.k.as_ref().subrows(0, nx).to_owned();
    let n = sol.k.as_ref().subrows(nx, plant.nu()).to_owned();
    let controller = hat.controller(l.as_ref(), n.as_ref())?;
    let soft_cost = soft_cost(&closed_loop(plant, &controller)?, gamma)?;
    Ok(OutputFeedback {
        gamma,
        controller,
        l,
        n,
        y: sol.y,
        sigma: sol.sigma,
        algorithm_value: hat.state_feedback_cost() + sol.value,
        soft_cost,
        convergence,
        hat,
    })
}
