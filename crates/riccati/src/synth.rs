//! Algorithm 2 (AdvControl): the controller that is optimal for a hard adversary budget.
//!
//! For a budget `eps > 0`, bisect on the level gamma: synthesize `K_gamma` (Lemma 1, Lemma 2
//! or the robust predictor), evaluate the worst-case adversary's power on the closed loop
//! `F_l(G, K_gamma)` at the same gamma, and move the bracket until `power = eps`; a level where
//! no admissible design exists moves the lower end up. `eps = 0` returns the nominal
//! controller (LQR, LQG or the Kalman predictor); as `eps -> inf` the level approaches the
//! smallest feasible one, and if the power stays below `eps` all the way down, the design at
//! that boundary is returned and flagged.

use crate::bisection::{self, Bracket};
use crate::check;
use crate::controller::{closed_loop, Controller};
use crate::error::{Error, Result};
use crate::eval::soft_cost;
use crate::plant::{Plant, PlantKind};

/// The result of Algorithm 2.
#[derive(Debug, Clone)]
pub struct RobustDesign {
    /// The designed controller.
    pub controller: Controller,
    /// Its level gamma (`inf` for the nominal design at `eps = 0`).
    pub gamma: f64,
    /// The worst-case adversary's power on the designed closed loop at `gamma`.
    pub power: f64,
    /// The budget asked for.
    pub eps: f64,
    /// The power stayed below `eps` down to the smallest feasible level: the design sits there.
    pub at_boundary: bool,
    /// Smallest feasible level found (upper end of the feasibility bracket).
    pub gamma_min: f64,
    /// The bisection bracket for `power = eps`, with its history.
    pub bracket: Option<Bracket>,
}

/// Adversary power of the design at `gamma` on its own closed loop, or `None` if infeasible.
fn power_at(plant: &Plant, gamma: f64, design: &dyn Fn(f64) -> Result<Controller>) -> Option<(Controller, f64)> {
    let k = design(gamma).ok()?;
    let cl = closed_loop(plant, &k).ok()?;
    let sc = soft_cost(&cl, gamma).ok()?;
    Some((k, sc.power))
}

/// Algorithm 2 with a given synthesis map `design(gamma)` and nominal design.
///
/// `rel_tol` is the relative width of the final gamma bracket. The returned level is the
/// bracket's upper end, so the design's power is at most `eps` (up to the bracket width).
pub fn algorithm2(
    plant: &Plant,
    eps: f64,
    rel_tol: f64,
    design: &dyn Fn(f64) -> Result<Controller>,
    nominal: &dyn Fn() -> Result<Controller>,
) -> Result<RobustDesign> {
    if !(eps.is_finite() && eps >= 0.0) {
        return Err(Error::InvalidArgument { name: "eps", reason: format!("must be finite and >= 0, got {eps}") });
    }
    check::positive("rel_tol", rel_tol)?;
    if eps == 0.0 {
        let controller = nominal()?;
        return Ok(RobustDesign { controller, gamma: f64::INFINITY, power: 0.0, eps, at_boundary: false, gamma_min: f64::NAN, bracket: None });
    }
    let feas = bisection::smallest_feasible(0.0, 1.0, |g| power_at(plant, g, design).is_some(), rel_tol, bisection::DEFAULT_MAX_ITER)?;
    let gamma_min = feas.hi;
    let (k_min, p_min) = power_at(plant, gamma_min, design).ok_or_else(|| infeasible(gamma_min))?;
    if p_min <= eps {
        return Ok(RobustDesign { controller: k_min, gamma: gamma_min, power: p_min, eps, at_boundary: true, gamma_min, bracket: Some(feas) });
    }
    let below = |g: f64| power_at(plant, g, design).is_some_and(|(_, p)| p <= eps);
    let hi = bisection::expand_until(gamma_min * 2.0, below)?;
    let bracket = bisection::crossing(gamma_min, hi, below, rel_tol, bisection::DEFAULT_MAX_ITER)?;
    let (controller, power) = power_at(plant, bracket.hi, design).ok_or_else(|| infeasible(bracket.hi))?;
    Ok(RobustDesign { controller, gamma: bracket.hi, power, eps, at_boundary: false, gamma_min, bracket: Some(bracket) })
}

fn infeasible(gamma: f64) -> Error {
    Error::NoStabilizingSolution {
        reason: format!("no admissible design at gamma = {gamma:.6e}, although the bisection found it feasible"),
        residual: f64::NAN,
        spectral_radius: f64::NAN,
    }
}

/// The nominal design of the plant's kind: LQR, the Kalman predictor, or LQG.
pub fn nominal_controller(plant: &Plant) -> Result<Controller> {
    match plant.kind {
        PlantKind::StateFeedback => crate::baselines::lqr(plant),
        PlantKind::StatePrediction => crate::baselines::kalman_predictor(plant),
        _ => crate::baselines::lqg(plant),
    }
}

/// The soft-constrained robust design at level gamma for the plant's kind: Lemma 1 (state
/// feedback), the robust predictor (state prediction) or Lemma 2 with Algorithm 1.
pub fn soft_robust_controller(plant: &Plant, gamma: f64) -> Result<Controller> {
    match plant.kind {
        PlantKind::StateFeedback => Controller::static_gain(crate::game::lemma1(plant, gamma)?.f.as_ref()),
        PlantKind::StatePrediction => Ok(crate::predictor::robust_predictor(plant, gamma, &Default::default())?.controller),
        _ => Ok(crate::output_feedback::output_feedback(plant, gamma, &Default::default())?.controller),
    }
}

/// Algorithm 2 for the plant's kind (see [`algorithm2`]).
pub fn robust_controller(plant: &Plant, eps: f64, rel_tol: f64) -> Result<RobustDesign> {
    algorithm2(plant, eps, rel_tol, &|g| soft_robust_controller(plant, g), &|| nominal_controller(plant))
}
