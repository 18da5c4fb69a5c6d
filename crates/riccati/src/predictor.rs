//! The robust state predictor of Section 4 at level gamma.
//!
//! For a state-prediction plant (`B2 = I`, `C1 = I`, `D12 = 0`, so Lemma 2's `R > 0` fails)
//! the dedicated equations are the full-control problem with no `N` rows and gamma not
//! normalized ([`FullControl`] with `Abase = A`, `B0base = B0`, `B1base = B1`, `Q0 = C1'C1 = I`):
//!
//! ```text
//! At  = A + L C2,   B0t = B0 + L D20,   B1t = B1 + L D21,   Phi = gamma^2 I - B1t'Y B1t
//! Y   = I + At'(Y + Y B1t Phi^-1 B1t'Y) At
//! Sigma = dlyap(At + B1t Phi^-1 B1t'Y At, (B0t + B1t Phi^-1 B1t'Y B0t)(...)')
//! L   = argmin tr(B0t'Y B0t + B0t'Y B1t Phi^-1 B1t'Y B0t) + tr(Sigma (At'Y At + At'Y B1t Phi^-1 B1t'Y At))
//! ```
//!
//! The error loop `e+ = At e + B0t w + B1t d`, `z = e` has no feedthrough, so its soft cost is
//! exactly the algorithm's value `tr(B0t'Y B0t + B0t'Y B1t Phi^-1 B1t'Y B0t)`, and the
//! alternation's fixed points are stationary points of that true cost over static gains.

use crate::baselines::kalman_predictor_gain;
use crate::check;
use crate::controller::{closed_loop, Controller};
use crate::error::{Error, Result};
use crate::eval::{hinf_norm, soft_cost, SoftCost};
use crate::full_control::{continuation_from, ContinuationOptions, Convergence, FullControl, FullControlData};
use crate::plant::{Plant, PlantKind};
use faer::{Mat, MatRef};

/// Settings of [`robust_predictor`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct PredictorOptions {
    /// The continuation in gamma and, inside it, the alternation.
    pub continuation: ContinuationOptions,
}

/// The robust predictor at one level, with the algorithm's quantities and diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct RobustPredictor {
    /// The level gamma.
    pub gamma: f64,
    /// The predictor gain `L_gamma` (`nx x ny`; error loop `A + L C2`).
    pub gain: Mat<f64>,
    /// `L_gamma` as the static output feedback `u = L y` of the state-prediction plant.
    pub controller: Controller,
    /// `Y_gamma`.
    pub y: Mat<f64>,
    /// `Sigma_gamma`.
    pub sigma: Mat<f64>,
    /// The algorithm's value `tr(B0t'Y B0t + B0t'Y B1t Phi^-1 B1t'Y B0t)`.
    pub algorithm_value: f64,
    /// The independent closed-loop soft cost at gamma.
    pub soft_cost: SoftCost,
    /// How the alternation and the continuation converged.
    pub convergence: Convergence,
}

/// The predictor's full-control problem at level `gamma`.
pub fn predictor_problem(plant: &Plant, gamma: f64) -> Result<FullControl> {
    require_prediction(plant)?;
    let q0 = plant.q();
    FullControl::new(FullControlData {
        a: plant.a.as_ref(),
        b0: plant.b0.as_ref(),
        b1: plant.b1.as_ref(),
        c2: plant.c2.as_ref(),
        d20: plant.d20.as_ref(),
        d21: plant.d21.as_ref(),
        q0: q0.as_ref(),
        gamma,
    })
}

/// The robust state predictor at `gamma`: the gain `L` of `xhat+ = A xhat + L (y - C2 xhat)`
/// minimizing the soft cost `max_d lim E |x - xhat|^2 - gamma^2 |d|^2` (Section 4), started from the
/// Kalman predictor gain (at gamma if it is feasible there, else at a larger level, then by
/// continuation down to gamma).
///
/// Fails with [`Error::NoAdmissibleGain`] when no admissible gain is found at gamma.
pub fn robust_predictor(plant: &Plant, gamma: f64, opts: &PredictorOptions) -> Result<RobustPredictor> {
    robust_predictor_from(plant, gamma, None, opts)
}

/// [`robust_predictor`] started from a converged gain `(gamma_k, L_k)` of another level.
pub fn robust_predictor_from(
    plant: &Plant,
    gamma: f64,
    known: Option<(f64, MatRef<'_, f64>)>,
    opts: &PredictorOptions,
) -> Result<RobustPredictor> {
    check::positive("gamma", gamma)?;
    require_prediction(plant)?;
    let (_, kalman) = kalman_predictor_gain(plant)?;
    // From a cold start the continuation begins at a level where the Kalman gain is known to
    // be admissible, just above its own error loop's H-infinity norm from d to e (bounded real
    // lemma: Y(L) exists exactly when that norm is below gamma): the design is solved there and
    // continued down to gamma. Doubling up from gamma instead gives up at `max_ratio * gamma`,
    // which refused every small level of a plant whose adversary a predictor can cancel
    // (B1 + L D21 = 0 for some L, so gamma_inf = 0) while its Kalman gain, blind to d, has a
    // norm of order one.
    let problem = |g| predictor_problem(plant, g);
    let kalman_start = |_: &FullControl| Ok(kalman.clone());
    let solved_above = match known {
        Some(_) => None,
        None => match kalman_admissible_level(plant, kalman.as_ref()).filter(|&g| g > gamma) {
            Some(g) => {
                let sol = continuation_from(g, problem, kalman_start, None, &opts.continuation)?.solution;
                Some((g, sol.k))
            }
            None => None,
        },
    };
    let known = known.or(solved_above.as_ref().map(|(g, k)| (*g, k.as_ref())));
    let run = continuation_from(gamma, problem, kalman_start, known, &opts.continuation)?;
    let mut convergence = run.convergence();
    if let Some((g, _)) = solved_above {
        // The design was continued from the level solved first; the record shows it.
        if convergence.levels.first() != Some(&g) {
            convergence.levels.insert(0, g);
        }
    }
    let sol = run.solution;
    let controller = Controller::static_gain(sol.k.as_ref())?;
    let soft_cost = soft_cost(&closed_loop(plant, &controller)?, gamma)?;
    Ok(RobustPredictor {
        gamma,
        gain: sol.k,
        controller,
        y: sol.y,
        sigma: sol.sigma,
        algorithm_value: sol.value,
        soft_cost,
        convergence,
    })
}

/// A level at which the gain `L` is admissible: `(1 + 1e-3) ||T_de(L)||_inf`, the verified upper
/// bound of [`hinf_norm`] on the error loop `e+ = (A + L C2) e + (B1 + L D21) d`, `z = e`, with a
/// margin; `None` when that loop is not certified stable or the norm cannot be computed (the
/// continuation then searches upward from gamma).
fn kalman_admissible_level(plant: &Plant, l: MatRef<'_, f64>) -> Option<f64> {
    let controller = Controller::static_gain(l).ok()?;
    let norm = hinf_norm(&closed_loop(plant, &controller).ok()?, 1e-6).ok()?.norm;
    let level = norm * (1.0 + 1e-3);
    (level.is_finite() && level > 0.0).then_some(level)
}

fn require_prediction(plant: &Plant) -> Result<()> {
    if plant.kind != PlantKind::StatePrediction {
        return Err(Error::InvalidArgument {
            name: "plant",
            reason: "the robust predictor needs a state-prediction plant (B2 = I, C1 = I, D12 = 0)".into(),
        });
    }
    Ok(())
}
