//! One study engine: a design for a budget, evaluated at several budgets.
//!
//! Every tradeoff table of the paper is built from the same unit of work: design `K_eps` for
//! the budget `eps` (Algorithm 2, [`robust_controller`]), then evaluate it by its nominal cost
//! `NC(K_eps)` and its adversarial cost `AC_e(K_eps)` at each evaluation budget `e`. A
//! [`StudyJob`] is that unit; [`study_point`] computes it with the one-at-a-time functions
//! (same tolerances, same bits), building the closed loop once for all evaluations, and
//! [`study_batch`] (feature `parallel`) maps it over many jobs on rayon's pool.
//!
//! Failures are kept where they happen, so a table can say which cell failed: a design that
//! fails fails the job; a closed loop whose nominal cost cannot be evaluated fails the
//! [`StudyPoint::evaluation`]; an adversarial cost that fails fails only its own entry.

use crate::controller::closed_loop;
use crate::error::Result;
use crate::eval::{adversarial_cost, nominal_cost, AdversarialCost};
use crate::plant::Plant;
use crate::synth::{robust_controller, RobustDesign};

/// One point of a tradeoff study.
#[derive(Debug, Clone, Copy)]
pub struct StudyJob<'a> {
    /// The plant.
    pub plant: &'a Plant,
    /// Design budget `eps >= 0` (`0` gives the nominal design of the plant's kind).
    pub eps: f64,
    /// Evaluation budgets `e >= 0` of the adversarial cost `AC_e`, in the order wanted.
    pub eval_budgets: &'a [f64],
    /// Relative tolerance of every gamma search (the design's and each evaluation's).
    pub rel_tol: f64,
}

/// The evaluation of a design: `NC` and `AC_e` at each evaluation budget.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct StudyEvaluation {
    /// `NC(K_eps) = tr(Ccl Sigma Ccl' + D0cl D0cl')`.
    pub nominal_cost: f64,
    /// `AC_e(K_eps)` for each of [`StudyJob::eval_budgets`], in order; each may fail alone.
    pub adversarial: Vec<Result<AdversarialCost>>,
}

/// The outcome of a [`StudyJob`] whose design succeeded.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct StudyPoint {
    /// Algorithm 2's design for `eps`, its level and search history.
    pub design: RobustDesign,
    /// Its evaluation, or the error that stopped it (the closed loop or its nominal cost).
    pub evaluation: Result<StudyEvaluation>,
}

/// Design for `job.eps`, then evaluate the design at every budget of the job.
///
/// The design's failure is the job's; evaluation failures are kept in the point (module docs).
pub fn study_point(job: &StudyJob<'_>) -> Result<StudyPoint> {
    let design = robust_controller(job.plant, job.eps, job.rel_tol)?;
    let evaluation = evaluate(job, &design);
    Ok(StudyPoint { design, evaluation })
}

/// `NC` of the design and `AC_e` at each budget, on one closed loop.
fn evaluate(job: &StudyJob<'_>, design: &RobustDesign) -> Result<StudyEvaluation> {
    let cl = closed_loop(job.plant, &design.controller)?;
    let nominal_cost = nominal_cost(&cl)?;
    let adversarial = job
        .eval_budgets
        .iter()
        .map(|&e| adversarial_cost(&cl, e, job.rel_tol))
        .collect();
    Ok(StudyEvaluation {
        nominal_cost,
        adversarial,
    })
}

/// [`study_point`] on every job, in parallel on `threads` workers (`None`: one per core),
/// results in input order and bit-identical to one-at-a-time calls.
#[cfg(feature = "parallel")]
pub fn study_batch(jobs: &[StudyJob<'_>], threads: Option<usize>) -> Result<Vec<Result<StudyPoint>>> {
    crate::batch::par_map_init(jobs, threads, || (), |(), job| study_point(job))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;
    use crate::plant::PlantKind;
    use faer::{mat, Mat};

    fn integrator() -> Plant {
        let a = mat![[1.0, 0.5], [0.0, 1.0]];
        let b2 = mat![[0.0], [1.0]];
        let eye = Mat::<f64>::identity(2, 2);
        let r = mat![[1.0]];
        Plant::state_feedback(
            a.as_ref(),
            eye.as_ref(),
            eye.as_ref(),
            b2.as_ref(),
            eye.as_ref(),
            r.as_ref(),
        )
        .unwrap_or_else(|e| panic!("the integrator is a valid plant: {e}"))
    }

    #[test]
    fn a_study_point_is_the_one_at_a_time_functions() -> Result<()> {
        let plant = integrator();
        let budgets = [0.0, 0.1, 0.5];
        let job = StudyJob {
            plant: &plant,
            eps: 0.05,
            eval_budgets: &budgets,
            rel_tol: 1e-9,
        };
        let point = study_point(&job)?;
        let design = robust_controller(&plant, 0.05, 1e-9)?;
        assert_eq!(point.design.gamma.to_bits(), design.gamma.to_bits());
        let cl = closed_loop(&plant, &design.controller)?;
        let eval = point.evaluation?;
        assert_eq!(eval.nominal_cost.to_bits(), nominal_cost(&cl)?.to_bits());
        assert_eq!(eval.adversarial.len(), budgets.len());
        for (got, &e) in eval.adversarial.iter().zip(&budgets) {
            let want = adversarial_cost(&cl, e, 1e-9)?.cost;
            assert_eq!(
                got.as_ref().map(|a| a.cost.to_bits()),
                Ok(want.to_bits()),
                "eps_eval {e}"
            );
        }
        Ok(())
    }

    #[test]
    fn an_invalid_evaluation_budget_fails_only_its_entry() -> Result<()> {
        let plant = integrator();
        let budgets = [0.1, -1.0, f64::NAN];
        let job = StudyJob {
            plant: &plant,
            eps: 0.0,
            eval_budgets: &budgets,
            rel_tol: 1e-9,
        };
        let eval = study_point(&job)?.evaluation?;
        assert!(eval.adversarial[0].is_ok());
        for bad in &eval.adversarial[1..] {
            assert!(
                matches!(bad, Err(Error::InvalidArgument { name: "eps", .. })),
                "{bad:?}"
            );
        }
        Ok(())
    }

    #[test]
    fn a_failed_design_fails_the_job() {
        let plant = integrator();
        let job = StudyJob {
            plant: &plant,
            eps: -1.0,
            eval_budgets: &[],
            rel_tol: 1e-9,
        };
        assert!(matches!(
            study_point(&job),
            Err(Error::InvalidArgument { name: "eps", .. })
        ));
    }

    #[test]
    fn kind_names_round_trip() {
        for kind in PlantKind::ALL {
            assert_eq!(kind.name().parse::<PlantKind>(), Ok(kind));
            assert_eq!(kind.to_string(), kind.name());
        }
        assert!(matches!(
            "lqr".parse::<PlantKind>(),
            Err(Error::InvalidArgument { name: "kind", .. })
        ));
    }
}
