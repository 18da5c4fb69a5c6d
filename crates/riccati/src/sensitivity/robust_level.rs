//! Derivative of Algorithm 2's level `gamma*(theta, eps)` on a state-feedback plant, by the
//! implicit function theorem on `p(gamma*, theta) = eps`.
//!
//! `p(gamma, theta)` is the worst-case adversary power ([`crate::soft_cost`]) against Lemma 1's
//! controller `u = F(gamma, theta) x` at the level `gamma`. Where `p` crosses `eps` with a
//! nonzero slope,
//!
//! ```text
//! dgamma* = (deps - <grad_theta p, dtheta>) / (dp/dgamma)
//! ```
//!
//! with `grad_theta p` and `dp/dgamma` the total derivatives through both `F` and the soft
//! cost. One reverse pass through the soft cost, the closed loop and Lemma 1 gives both at
//! once (two Stein solves and one DARE adjoint, `O(n^3)`), so both modes cost the same.
//!
//! The designed gain `F* = F(gamma*(theta, eps), theta)` follows by the chain rule:
//! `dF* = dF|_(dtheta, dgamma*)` (Lemma 1's forward mode with the level's tangent), and in
//! reverse mode Lemma 1's adjoint for `F*b` hands its level cotangent to `gamma*`'s.

use super::closed_loop::closed_loop_vjp;
use super::costs::{check_finite_scalar, SoftPoint};
use super::duals::{ControllerDual, PlantDual};
use super::lemma1::{lemma1_jvp_at, lemma1_vjp_at};
use crate::controller::{closed_loop, Controller};
use crate::error::{Error, Result};
use crate::eval::finite_figure;
use crate::game::{lemma1, Lemma1};
use crate::plant::{Plant, PlantKind};
use crate::synth::robust_controller;

/// Algorithm 2's level and the gradient of the power that defines it.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct RobustLevelGradient {
    /// `gamma*`.
    pub gamma: f64,
    /// `grad_theta p` at `gamma*`.
    pub power_plant: PlantDual,
    /// `dp/dgamma` at `gamma*` (negative: the power falls as the level rises).
    pub power_gamma: f64,
    /// Lemma 1 at `gamma*`: the design, `u = F* x`.
    pub lemma1: Lemma1,
}

impl RobustLevelGradient {
    /// `dgamma*` along `(dp, deps)`.
    pub fn jvp(&self, dp: &PlantDual, deps: f64) -> Result<f64> {
        check_finite_scalar("deps", deps)?;
        finite_figure(
            "derivative of the robust level",
            (deps - self.power_plant.dot(dp)) / self.power_gamma,
        )
    }

    /// The cotangents `(plant, eps)` of `gamma*` for its cotangent `gamma_bar`.
    pub fn vjp(&self, gamma_bar: f64) -> Result<(PlantDual, f64)> {
        check_finite_scalar("gamma_bar", gamma_bar)?;
        let mut plant = self.power_plant.clone();
        let s = -gamma_bar / self.power_gamma;
        plant.scale(s);
        Ok((plant, finite_figure("cotangent of eps", gamma_bar / self.power_gamma)?))
    }

    /// `(dgamma*, dF*)` along `(dp, deps)` on `plant` (the plant this gradient was taken at).
    pub fn design_jvp(&self, plant: &Plant, dp: &PlantDual, deps: f64) -> Result<(f64, faer::Mat<f64>)> {
        let dgamma = self.jvp(dp, deps)?;
        let d = lemma1_jvp_at(plant, self.lemma1.clone(), dp, dgamma)?;
        Ok((dgamma, d.f))
    }

    /// The cotangents `(plant, eps)` for the cotangents `gamma_bar` of `gamma*` and `f_bar` of
    /// `F*` (`None`: zero) on `plant`.
    pub fn design_vjp(
        &self,
        plant: &Plant,
        gamma_bar: f64,
        f_bar: Option<faer::MatRef<'_, f64>>,
    ) -> Result<(PlantDual, f64)> {
        check_finite_scalar("gamma_bar", gamma_bar)?;
        let Some(fb) = f_bar else {
            return self.vjp(gamma_bar);
        };
        let through_f = lemma1_vjp_at(plant, self.lemma1.clone(), Some(fb), None, 0.0)?;
        let (mut out, eps_bar) = self.vjp(gamma_bar + through_f.gamma)?;
        out.add(&through_f.plant);
        Ok((out, eps_bar))
    }
}

/// Algorithm 2 on the state-feedback `plant` at budget `eps` (`rel_tol` as
/// [`crate::robust_controller`]) and the derivatives of its level (module docs).
///
/// Fails with [`Error::InvalidArgument`] for a plant that is not state feedback and with
/// [`Error::NotDifferentiable`] at `eps = 0` (the level is infinite), at the boundary (the
/// power stays below `eps` down to the smallest admissible level) and where `dp/dgamma = 0`.
pub fn robust_level_gradient(plant: &Plant, eps: f64, rel_tol: f64) -> Result<RobustLevelGradient> {
    if plant.kind != PlantKind::StateFeedback {
        return Err(Error::InvalidArgument {
            name: "plant",
            reason: format!(
                "the robust level's derivative is for state-feedback plants (C2 = I, D20 = D21 = 0), got a {} plant",
                plant.kind.name()
            ),
        });
    }
    let design = robust_controller(plant, eps, rel_tol)?;
    let gamma = design.gamma;
    if !gamma.is_finite() || design.at_boundary {
        return Err(Error::NotDifferentiable {
            what: "robust level",
            reason: if gamma.is_finite() {
                format!(
                    "the design sits at the smallest admissible level gamma = {gamma:.6e} with power {:.3e} < eps = {eps:.3e}",
                    design.power
                )
            } else {
                "at eps = 0 the level is infinite".into()
            },
            gamma,
        });
    }
    let l1 = lemma1(plant, gamma)?;
    let k = Controller::static_gain(l1.f.as_ref())?;
    let cl = closed_loop(plant, &k)?;
    let (cl_bar, gamma_direct) = SoftPoint::new(&cl, gamma)?.vjp(0.0, 1.0)?;
    let (mut power_plant, k_bar): (PlantDual, ControllerDual) = closed_loop_vjp(plant, &k, &cl_bar)?;
    // Lemma 1 at gamma* is solved once; the adjoint through F reuses it and hands it back.
    let through_f = lemma1_vjp_at(plant, l1, Some(k_bar.dk.as_ref()), None, 0.0)?;
    power_plant.add(&through_f.plant);
    let power_gamma = gamma_direct + through_f.gamma;
    // NaN fails this test too.
    if power_gamma.partial_cmp(&0.0) != Some(std::cmp::Ordering::Less) {
        return Err(Error::NotDifferentiable {
            what: "robust level",
            reason: format!("the power's slope in gamma is {power_gamma:.3e}, not negative: the level is not a smooth function there"),
            gamma,
        });
    }
    Ok(RobustLevelGradient {
        gamma,
        power_plant,
        power_gamma,
        lemma1: through_f.lemma1,
    })
}
