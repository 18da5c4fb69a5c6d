//! Derivatives of the paper's costs of a closed loop ([`crate::eval`]) in every plant matrix,
//! every controller matrix and the level `gamma` or the budget `eps`.
//!
//! Nominal cost, `NC = tr(C Sigma C') + |D0|_F^2`, `Sigma = A Sigma A' + B0 B0'` on the closed
//! loop: forward mode solves `dSigma = A dSigma A' + dA Sigma A' + A Sigma dA' + dB0 B0' + B0 dB0'`;
//! reverse mode the adjoint `Y = A' Y A + C'C`, whence
//!
//! ```text
//! Ab = 2 Y A Sigma    B0b = 2 Y B0    Cb = 2 C Sigma    D0b = 2 D0        (times NCb)
//! ```
//!
//! Soft cost at `gamma` (module docs of [`crate::eval`]): `P, K = dare(A, B1, C'C, R, C'D1)`,
//! `R = D1'D1 - gamma^2 I`, `Phi = -(B1'P B1 + R)`, `Gw = D1'D0 + B1'P B0`, `Kw = Phi^-1 Gw`,
//! `Sigma = Aadv Sigma Aadv' + Badv Badv'` with `Aadv = A - B1 K`, `Badv = B0 + B1 Kw`, and
//!
//! ```text
//! J     = tr(D0'D0 + B0'P B0 + Gw'Kw)        power = |Kw|_F^2 + tr(K Sigma K')
//! ```
//!
//! Both modes chain the DARE's derivative ([`super::dare_jvp`], one Stein solve on `Aadv`),
//! the solve with `Phi` and one Stein solve for `Sigma`'s derivative: two Stein solves,
//! `O(n^3)`, each verified (residual, the loop's stability certificate).
//!
//! Adversarial cost `AC_eps = min_gamma J_gamma + gamma^2 eps`: by the envelope theorem at the
//! minimizing level `gamma*` (where `power = eps`), `dAC = dJ_gamma*` at fixed `gamma*` and
//! `dAC/deps = gamma*^2`. Where the minimum sits at the smallest admissible level
//! (`at_boundary`) or `eps = 0` (`gamma* = inf`), AC is not differentiable and
//! [`Error::NotDifferentiable`] says so.

use super::closed_loop::{closed_loop_jvp, closed_loop_vjp};
use super::duals::{
    check_closed_loop, closed_loop_fields, closed_loop_zeros, frobenius, sym2, trace, ControllerDual, PlantDual,
};
use super::solves::{dare_jvp_at, dare_vjp_at, finite_out, verified_stein, DareData, DareTangent};
use crate::controller::{closed_loop, ClosedLoop, Controller};
use crate::error::{Error, Result};
use crate::eval::{self, finite_figure, SoftCost};
use crate::lyap::{dlyap, dlyap_obs};
use crate::plant::Plant;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Mat, Scale};

/// A scalar figure and its directional derivative (forward mode of a cost).
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct CostJvp {
    /// The figure (`NC`, or `AC_eps`).
    pub value: f64,
    /// Its derivative along the tangent.
    pub derivative: f64,
}

/// A scalar figure and the cotangents of its data (reverse mode of a cost).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct CostVjp {
    /// The figure.
    pub value: f64,
    /// The plant's cotangent.
    pub plant: PlantDual,
    /// The controller's cotangent.
    pub controller: ControllerDual,
    /// The cotangent of the scalar parameter (`eps` for `AC_eps`; 0 for `NC`).
    pub parameter: f64,
    /// The level the figure was evaluated at (`gamma*` for `AC_eps`, `inf` for `NC`).
    pub gamma: f64,
}

/// Forward mode of the soft cost: `(J, power)` and their derivatives.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct SoftCostJvp {
    /// `J_gamma`.
    pub cost: f64,
    /// The maximizing adversary's power.
    pub power: f64,
    /// `dJ_gamma`.
    pub dcost: f64,
    /// `dpower`.
    pub dpower: f64,
}

/// Reverse mode of the soft cost for the cotangents `(Jb, powerb)`.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct SoftCostVjp {
    /// `J_gamma`.
    pub cost: f64,
    /// The maximizing adversary's power.
    pub power: f64,
    /// The plant's cotangent.
    pub plant: PlantDual,
    /// The controller's cotangent.
    pub controller: ControllerDual,
    /// The cotangent of `gamma`.
    pub gamma: f64,
}

/// Forward mode of `NC` along `(dp, dk)`.
pub fn nominal_cost_jvp(plant: &Plant, k: &Controller, dp: &PlantDual, dk: &ControllerDual) -> Result<CostJvp> {
    let cl = closed_loop(plant, k)?;
    let dcl = closed_loop_jvp(plant, k, dp, dk)?;
    let (value, sigma) = nominal_point(&cl)?;
    let e = sym2(&(&dcl.a * &sigma * cl.a.transpose())) + sym2(&(&dcl.b0 * cl.b0.transpose()));
    let dsigma = verified_stein(
        "right-hand side of the dSigma equation",
        dlyap(cl.a.as_ref(), e.as_ref()),
    )?
    .x;
    let derivative = 2.0 * frobenius(dcl.c.as_ref(), (&cl.c * &sigma).as_ref())
        + frobenius((cl.c.transpose() * &cl.c).as_ref(), dsigma.as_ref())
        + 2.0 * frobenius(cl.d0.as_ref(), dcl.d0.as_ref());
    Ok(CostJvp {
        value,
        derivative: finite_figure("derivative of the nominal cost", derivative)?,
    })
}

/// Reverse mode of `NC` for the cotangent `cost_bar` (module docs for the adjoint).
pub fn nominal_cost_vjp(plant: &Plant, k: &Controller, cost_bar: f64) -> Result<CostVjp> {
    let cl = closed_loop(plant, k)?;
    let (value, bar) = nominal_vjp_closed_loop(&cl, cost_bar)?;
    let (plant_bar, controller_bar) = closed_loop_vjp(plant, k, &bar)?;
    Ok(CostVjp {
        value,
        plant: plant_bar,
        controller: controller_bar,
        parameter: 0.0,
        gamma: f64::INFINITY,
    })
}

/// Forward mode of `(J_gamma, power)` along `(dp, dk, dgamma)`.
pub fn soft_cost_jvp(
    plant: &Plant,
    k: &Controller,
    gamma: f64,
    dp: &PlantDual,
    dk: &ControllerDual,
    dgamma: f64,
) -> Result<SoftCostJvp> {
    check_finite_scalar("dgamma", dgamma)?;
    let cl = closed_loop(plant, k)?;
    let dcl = closed_loop_jvp(plant, k, dp, dk)?;
    SoftPoint::new(&cl, gamma)?.jvp(&dcl, dgamma)
}

/// Reverse mode of `(J_gamma, power)` for the cotangents `(cost_bar, power_bar)`.
pub fn soft_cost_vjp(plant: &Plant, k: &Controller, gamma: f64, cost_bar: f64, power_bar: f64) -> Result<SoftCostVjp> {
    let cl = closed_loop(plant, k)?;
    let point = SoftPoint::new(&cl, gamma)?;
    let (bar, gamma_bar) = point.vjp(cost_bar, power_bar)?;
    let (plant_bar, controller_bar) = closed_loop_vjp(plant, k, &bar)?;
    Ok(SoftCostVjp {
        cost: point.soft.cost,
        power: point.soft.power,
        plant: plant_bar,
        controller: controller_bar,
        gamma: gamma_bar,
    })
}

/// Forward mode of `AC_eps` along `(dp, dk, deps)`, by the envelope theorem (module docs).
///
/// `rel_tol` is the level search's relative tolerance ([`crate::adversarial_cost`]); the
/// derivative is exact at the exact minimizer and off by about `rel_tol` relative at the one
/// found. Fails with [`Error::NotDifferentiable`] at `eps = 0` and at the boundary.
pub fn adversarial_cost_jvp(
    plant: &Plant,
    k: &Controller,
    eps: f64,
    rel_tol: f64,
    dp: &PlantDual,
    dk: &ControllerDual,
    deps: f64,
) -> Result<CostJvp> {
    check_finite_scalar("deps", deps)?;
    let cl = closed_loop(plant, k)?;
    let gamma = differentiable_level(&cl, eps, rel_tol)?;
    let dcl = closed_loop_jvp(plant, k, dp, dk)?;
    let point = SoftPoint::new(&cl, gamma)?;
    let d = point.jvp(&dcl, 0.0)?;
    Ok(CostJvp {
        value: finite_figure("adversarial cost", d.cost + gamma * gamma * eps)?,
        derivative: finite_figure("derivative of the adversarial cost", d.dcost + gamma * gamma * deps)?,
    })
}

/// Reverse mode of `AC_eps` for the cotangent `cost_bar` (as [`adversarial_cost_jvp`]).
pub fn adversarial_cost_vjp(plant: &Plant, k: &Controller, eps: f64, rel_tol: f64, cost_bar: f64) -> Result<CostVjp> {
    let cl = closed_loop(plant, k)?;
    let gamma = differentiable_level(&cl, eps, rel_tol)?;
    let point = SoftPoint::new(&cl, gamma)?;
    // Envelope theorem: gamma* is held fixed, its own cotangent is not propagated.
    let (bar, _) = point.vjp(cost_bar, 0.0)?;
    let (plant_bar, controller_bar) = closed_loop_vjp(plant, k, &bar)?;
    Ok(CostVjp {
        value: finite_figure("adversarial cost", point.soft.cost + gamma * gamma * eps)?,
        plant: plant_bar,
        controller: controller_bar,
        parameter: cost_bar * gamma * gamma,
        gamma,
    })
}

/// `(NC, Sigma)` of a closed loop (stability certified by the covariance's solve).
fn nominal_point(cl: &ClosedLoop) -> Result<(f64, Mat<f64>)> {
    let sigma = eval::stationary_covariance(cl)?;
    let nc = trace((&cl.c * &sigma * cl.c.transpose()).as_ref()) + cl.d0.squared_norm_l2();
    Ok((finite_figure("nominal cost", nc)?, sigma))
}

/// `(NC, cotangent of the closed loop)` for the cotangent `cost_bar` of `NC`.
pub(crate) fn nominal_vjp_closed_loop(cl: &ClosedLoop, cost_bar: f64) -> Result<(f64, ClosedLoop)> {
    check_finite_scalar("cost_bar", cost_bar)?;
    let (value, sigma) = nominal_point(cl)?;
    let y = verified_stein(
        "right-hand side of the adjoint equation",
        dlyap_obs(cl.a.as_ref(), (cl.c.transpose() * &cl.c).as_ref()),
    )?
    .x;
    let s = Scale(2.0 * cost_bar);
    let bar = ClosedLoop {
        a: s * (&y * &cl.a * &sigma),
        b0: s * (&y * &cl.b0),
        b1: Mat::zeros(cl.b1.nrows(), cl.b1.ncols()),
        c: s * (&cl.c * &sigma),
        d0: s * &cl.d0,
        d1: Mat::zeros(cl.d1.nrows(), cl.d1.ncols()),
    };
    finite_loop("cotangent of the closed loop", &bar)?;
    Ok((value, bar))
}

/// The minimizing level of `AC_eps`, or [`Error::NotDifferentiable`] where AC has a kink.
fn differentiable_level(cl: &ClosedLoop, eps: f64, rel_tol: f64) -> Result<f64> {
    let ac = eval::adversarial_cost(cl, eps, rel_tol)?;
    if eps == 0.0 {
        return Err(Error::NotDifferentiable {
            what: "adversarial cost",
            reason: "at eps = 0 the minimizing level is infinite and dAC/deps = gamma*^2 is unbounded".into(),
            gamma: ac.gamma,
        });
    }
    if ac.at_boundary {
        return Err(Error::NotDifferentiable {
            what: "adversarial cost",
            reason: format!(
                "the minimum over gamma sits at the smallest admissible level gamma = {:.6e} (adversary power {:.3e} < eps = {eps:.3e}): AC has a kink there",
                ac.gamma, ac.power
            ),
            gamma: ac.gamma,
        });
    }
    Ok(ac.gamma)
}

/// The verified soft cost of a closed loop at `gamma` and the intermediate matrices both
/// modes reuse (module docs for the names).
pub(crate) struct SoftPoint<'a> {
    cl: &'a ClosedLoop,
    gamma: f64,
    soft: SoftCost,
    /// The DARE's gain `K = -Kx`.
    k: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    s: Mat<f64>,
    phi: PartialPivLu<f64>,
    gw: Mat<f64>,
    a_adv: Mat<f64>,
    b_adv: Mat<f64>,
}

impl<'a> SoftPoint<'a> {
    pub(crate) fn new(cl: &'a ClosedLoop, gamma: f64) -> Result<Self> {
        let soft = eval::soft_cost(cl, gamma)?;
        let nd = cl.b1.ncols();
        let k = -&soft.adversary_state_gain;
        let r = cl.d1.transpose() * &cl.d1 - Scale(gamma * gamma) * Mat::<f64>::identity(nd, nd);
        let phi = -(cl.b1.transpose() * &soft.p * &cl.b1 + &r);
        let gw = cl.d1.transpose() * &cl.d0 + cl.b1.transpose() * &soft.p * &cl.b0;
        Ok(Self {
            q: cl.c.transpose() * &cl.c,
            s: cl.c.transpose() * &cl.d1,
            a_adv: &cl.a - &cl.b1 * &k,
            b_adv: &cl.b0 + &cl.b1 * &soft.adversary_noise_gain,
            phi: phi.partial_piv_lu(),
            cl,
            gamma,
            soft,
            k,
            r,
            gw,
        })
    }

    fn data(&self) -> DareData<'_> {
        DareData {
            a: self.cl.a.as_ref(),
            b: self.cl.b1.as_ref(),
            q: self.q.as_ref(),
            r: self.r.as_ref(),
            s: Some(self.s.as_ref()),
        }
    }

    /// Forward mode along the closed loop's tangent `dcl` and `dgamma`.
    pub(crate) fn jvp(&self, dcl: &ClosedLoop, dgamma: f64) -> Result<SoftCostJvp> {
        check_closed_loop(dcl, self.cl)?;
        let (cl, p, kw) = (self.cl, &self.soft.p, &self.soft.adversary_noise_gain);
        let nd = cl.b1.ncols();
        let dq = sym2(&(dcl.c.transpose() * &cl.c));
        let dr = sym2(&(dcl.d1.transpose() * &cl.d1)) - Scale(2.0 * self.gamma * dgamma) * Mat::<f64>::identity(nd, nd);
        let ds = dcl.c.transpose() * &cl.d1 + cl.c.transpose() * &dcl.d1;
        let tangent = DareTangent {
            a: dcl.a.as_ref(),
            b: dcl.b1.as_ref(),
            q: dq.as_ref(),
            r: dr.as_ref(),
            s: Some(ds.as_ref()),
        };
        let d = dare_jvp_at(self.data(), p.as_ref(), self.k.as_ref(), &tangent)?;
        let (dp, dk) = (d.x, d.gain);
        let dphi = -(sym2(&(dcl.b1.transpose() * p * &cl.b1)) + cl.b1.transpose() * &dp * &cl.b1 + &dr);
        let dgw = dcl.d1.transpose() * &cl.d0
            + cl.d1.transpose() * &dcl.d0
            + dcl.b1.transpose() * p * &cl.b0
            + cl.b1.transpose() * &dp * &cl.b0
            + cl.b1.transpose() * p * &dcl.b0;
        let dkw = self.phi.solve(&(&dgw - &dphi * kw));
        let da = &dcl.a - &dcl.b1 * &self.k - &cl.b1 * &dk;
        let db = &dcl.b0 + &dcl.b1 * kw + &cl.b1 * &dkw;
        let sigma = &self.soft.sigma;
        let e = sym2(&(&da * sigma * self.a_adv.transpose())) + sym2(&(&db * self.b_adv.transpose()));
        let dsigma = verified_stein(
            "right-hand side of the dSigma equation",
            dlyap(self.a_adv.as_ref(), e.as_ref()),
        )?
        .x;
        let dcost = 2.0 * frobenius(cl.d0.as_ref(), dcl.d0.as_ref())
            + 2.0 * frobenius((p * &cl.b0).as_ref(), dcl.b0.as_ref())
            + frobenius(dp.as_ref(), (&cl.b0 * cl.b0.transpose()).as_ref())
            + frobenius(dgw.as_ref(), kw.as_ref())
            + frobenius(self.gw.as_ref(), dkw.as_ref());
        let dpower = 2.0 * frobenius(kw.as_ref(), dkw.as_ref())
            + 2.0 * frobenius(dk.as_ref(), (&self.k * sigma).as_ref())
            + frobenius((self.k.transpose() * &self.k).as_ref(), dsigma.as_ref());
        Ok(SoftCostJvp {
            cost: self.soft.cost,
            power: self.soft.power,
            dcost: finite_figure("derivative of the soft cost", dcost)?,
            dpower: finite_figure("derivative of the adversary power", dpower)?,
        })
    }

    /// Reverse mode: the closed loop's cotangent and `gamma`'s for `(cost_bar, power_bar)`.
    pub(crate) fn vjp(&self, cost_bar: f64, power_bar: f64) -> Result<(ClosedLoop, f64)> {
        check_finite_scalar("cost_bar", cost_bar)?;
        check_finite_scalar("power_bar", power_bar)?;
        let (cl, p, kw) = (self.cl, &self.soft.p, &self.soft.adversary_noise_gain);
        let sigma = &self.soft.sigma;
        let mut bar = closed_loop_zeros(cl);
        // power = |Kw|^2 + tr(K Sigma K') and J = tr(D0'D0 + B0'P B0 + Gw'Kw).
        let mut kw_bar = Scale(2.0 * power_bar) * kw + Scale(cost_bar) * &self.gw;
        let mut k_bar = Scale(2.0 * power_bar) * (&self.k * sigma);
        let sigma_bar = Scale(power_bar) * (self.k.transpose() * &self.k);
        let mut p_bar = Scale(cost_bar) * (&cl.b0 * cl.b0.transpose());
        let mut gw_bar = Scale(cost_bar) * kw;
        bar.d0 += Scale(2.0 * cost_bar) * &cl.d0;
        bar.b0 += Scale(2.0 * cost_bar) * (p * &cl.b0);
        // Sigma = Aadv Sigma Aadv' + Badv Badv': the adjoint Stein equation on Aadv.
        let y = verified_stein(
            "right-hand side of the adjoint equation",
            dlyap_obs(self.a_adv.as_ref(), sigma_bar.as_ref()),
        )?
        .x;
        let a_adv_bar = Scale(2.0) * (&y * &self.a_adv * sigma);
        let b_adv_bar = Scale(2.0) * (&y * &self.b_adv);
        // Aadv = A - B1 K, Badv = B0 + B1 Kw.
        bar.a += &a_adv_bar;
        bar.b1 -= &a_adv_bar * self.k.transpose();
        k_bar -= cl.b1.transpose() * &a_adv_bar;
        bar.b0 += &b_adv_bar;
        bar.b1 += &b_adv_bar * kw.transpose();
        kw_bar += cl.b1.transpose() * &b_adv_bar;
        // Kw = Phi^-1 Gw with Phi symmetric.
        let u = self.phi.solve(&kw_bar);
        gw_bar += &u;
        let phi_bar = sym2(&(Scale(-0.5) * (&u * kw.transpose())));
        // Phi = -(B1'P B1 + R).
        p_bar -= &cl.b1 * &phi_bar * cl.b1.transpose();
        bar.b1 -= Scale(2.0) * (p * &cl.b1 * &phi_bar);
        let mut r_bar = -&phi_bar;
        // Gw = D1'D0 + B1'P B0.
        bar.d1 += &cl.d0 * gw_bar.transpose();
        bar.d0 += &cl.d1 * &gw_bar;
        bar.b1 += p * &cl.b0 * gw_bar.transpose();
        p_bar += &cl.b1 * &gw_bar * cl.b0.transpose();
        bar.b0 += p * &cl.b1 * &gw_bar;
        // The DARE's data (A, B1, Q = C'C, R = D1'D1 - gamma^2 I, S = C'D1).
        let d = dare_vjp_at(
            self.data(),
            p.as_ref(),
            self.k.as_ref(),
            p_bar.as_ref(),
            Some(k_bar.as_ref()),
        )?;
        bar.a += &d.a;
        bar.b1 += &d.b;
        r_bar += &d.r;
        bar.c += Scale(2.0) * (&cl.c * &d.q) + &cl.d1 * d.s.transpose();
        bar.d1 += &cl.c * &d.s + Scale(2.0) * (&cl.d1 * &r_bar);
        let gamma_bar = -2.0 * self.gamma * trace(r_bar.as_ref());
        finite_loop("cotangent of the closed loop", &bar)?;
        Ok((bar, finite_figure("cotangent of gamma", gamma_bar)?))
    }
}

fn finite_loop(what: &'static str, cl: &ClosedLoop) -> Result<()> {
    closed_loop_fields(cl).into_iter().try_for_each(|m| finite_out(what, m))
}

pub(crate) fn check_finite_scalar(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidArgument {
            name,
            reason: format!("must be finite, got {value}"),
        })
    }
}
