//! The soft-constrained design at one level with everything the design algorithm measured.
//!
//! [`crate::soft_robust_design`] returns what Algorithm 2 needs (the controller, a warm start,
//! the power); a user looking at one level wants the diagnostics too: the algorithm's own value
//! of the soft cost, the independent closed-loop evaluation `J_gamma(K)`, how the alternation
//! and the continuation converged, and the algorithm's matrices (`Y`, and `L`, `N`, `Sigma`
//! where they exist). Both run the plant kind's algorithm through one dispatch
//! (`synth::design_by_kind`), so that neither they nor a binding repeat it.

use crate::controller::{closed_loop, Controller};
use crate::error::Result;
use crate::eval::soft_cost;
use crate::plant::Plant;
use crate::synth::{design_by_kind, KindDesign};
use crate::Convergence;
use faer::Mat;

/// A soft-constrained design at level `gamma` with the algorithm's diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct SoftDesignReport {
    /// The designed controller.
    pub controller: Controller,
    /// The level.
    pub gamma: f64,
    /// The design algorithm's own value of the soft cost: Lemma 1's `tr(M B0 B0')`, Algorithm
    /// 1's value for prediction and output feedback (not the true cost when `D21 != 0` and the
    /// controller has feedthrough: the proof assumes `u_t` independent of `w_t`).
    pub algorithm_value: f64,
    /// The independent closed-loop evaluation `J_gamma(K)`.
    pub soft_cost: f64,
    /// Alternations, last change, stationarity and the continuation's levels (closed form for
    /// Lemma 1: no iterations, just `gamma`).
    pub convergence: Convergence,
    /// The algorithm's matrices by name: `Y` for every kind; `L` and `Sigma` for prediction;
    /// `L`, `N` and `Sigma` for output feedback.
    pub matrices: Vec<(&'static str, Mat<f64>)>,
}

/// The soft-constrained design of the plant's kind at `gamma` (Lemma 1, the robust predictor,
/// or Lemma 2 with Algorithm 1), cold-started, with its diagnostics.
pub fn soft_design_report(plant: &Plant, gamma: f64) -> Result<SoftDesignReport> {
    match design_by_kind(plant, gamma, None)? {
        KindDesign::StateFeedback(l) => state_feedback_report(plant, gamma, l),
        KindDesign::StatePrediction(r) => {
            let matrices = vec![("L", r.gain), ("Y", r.y), ("Sigma", r.sigma)];
            Ok(iterative(
                gamma,
                r.controller,
                r.algorithm_value,
                &r.soft_cost,
                r.convergence,
                matrices,
            ))
        }
        KindDesign::OutputFeedback(r) => {
            let matrices = vec![("L", r.l), ("N", r.n), ("Y", r.y), ("Sigma", r.sigma)];
            Ok(iterative(
                gamma,
                r.controller,
                r.algorithm_value,
                &r.soft_cost,
                r.convergence,
                matrices,
            ))
        }
    }
}

/// The report of an Algorithm 1 design (prediction or output feedback), which measured its
/// own closed-loop soft cost.
fn iterative(
    gamma: f64,
    controller: Controller,
    algorithm_value: f64,
    measured: &crate::SoftCost,
    convergence: Convergence,
    matrices: Vec<(&'static str, Mat<f64>)>,
) -> SoftDesignReport {
    SoftDesignReport {
        controller,
        gamma,
        algorithm_value,
        soft_cost: measured.cost,
        convergence,
        matrices,
    }
}

/// Lemma 1 is closed form; its soft cost is still measured on the closed loop, so that
/// `soft_cost` means the same thing for every kind.
fn state_feedback_report(plant: &Plant, gamma: f64, l: crate::game::Lemma1) -> Result<SoftDesignReport> {
    let controller = Controller::static_gain(l.f.as_ref())?;
    let measured = soft_cost(&closed_loop(plant, &controller)?, gamma)?;
    Ok(SoftDesignReport {
        controller,
        gamma,
        algorithm_value: l.cost,
        soft_cost: measured.cost,
        convergence: Convergence::closed_form(gamma),
        matrices: vec![("Y", l.p)],
    })
}

impl SoftDesignReport {
    /// The matrix called `name` (`"Y"`, `"L"`, `"N"`, `"Sigma"`), when the design has it.
    pub fn matrix(&self, name: &str) -> Option<&Mat<f64>> {
        self.matrices.iter().find(|(n, _)| *n == name).map(|(_, m)| m)
    }
}
