//! Many independent problems in one call, solved in parallel with rayon (feature `parallel`).
//!
//! Studies of the price of robustness are sweeps: thousands of DAREs, Stein equations or
//! Algorithm 2 designs that share nothing. Each entry point here maps one solve over a slice of
//! problems on rayon's pool and returns one `Result` per problem, in input order. Every problem
//! is solved sequentially inside (faer with `Par::Seq`) and independently of the others, so the
//! results are bit-for-bit those of the one-at-a-time functions, whatever the thread count.

use crate::dare::{DareOptions, DareSolution, DareWorkspace};
use crate::error::{Error, Result};
use crate::eval::AdversarialCost;
use crate::lyap::{LyapSolution, LyapWorkspace};
use crate::plant::Plant;
use crate::study::{study_point, StudyJob};
use crate::synth::RobustDesign;
use faer::MatRef;
use rayon::prelude::*;

/// `f` over `items` in parallel, results in input order, on `threads` workers (`None`: rayon's
/// global pool, one worker per core).
///
/// `init` builds per-worker state (a workspace) once per rayon job split rather than per item.
pub fn par_map_init<T, S, R>(
    items: &[T],
    threads: Option<usize>,
    init: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut S, &T) -> R + Sync + Send,
) -> Result<Vec<R>>
where
    T: Sync,
    R: Send,
{
    // Workers run on rayon's threads, which do not see the caller's thread-locals: hand them
    // the caller's stop token so that a stop reaches every problem in flight.
    let token = crate::interrupt::current_token();
    let solve = |s: &mut S, item: &T| match &token {
        Some(t) => crate::interrupt::with_token(t.clone(), || f(s, item)),
        None => f(s, item),
    };
    let run = || items.par_iter().map_init(&init, solve).collect();
    match threads {
        None => Ok(run()),
        Some(0) => Err(Error::InvalidArgument {
            name: "threads",
            reason: "must be at least 1".into(),
        }),
        Some(t) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| Error::InvalidArgument {
                    name: "threads",
                    reason: format!("could not start a pool of {t} threads: {e}"),
                })?;
            Ok(pool.install(run))
        }
    }
}

/// One generalized DARE `X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')` of a batch.
#[derive(Debug, Clone, Copy)]
pub struct DareProblem<'a> {
    /// `n x n`.
    pub a: MatRef<'a, f64>,
    /// `n x m`.
    pub b: MatRef<'a, f64>,
    /// `n x n` symmetric.
    pub q: MatRef<'a, f64>,
    /// `m x m` symmetric.
    pub r: MatRef<'a, f64>,
    /// `n x m` cross term, `None` for zero.
    pub s: Option<MatRef<'a, f64>>,
}

/// [`crate::dare()`] on every problem; a per-worker [`DareWorkspace`] is reused while the
/// state dimension stays the same.
pub fn dare_batch(
    problems: &[DareProblem<'_>],
    opts: &DareOptions,
    threads: Option<usize>,
) -> Result<Vec<Result<DareSolution>>> {
    par_map_init(
        problems,
        threads,
        || None::<DareWorkspace>,
        |ws, p| solve_in(ws, p, opts),
    )
}

/// `p` solved in the worker's workspace, made anew when the state dimension changes.
fn solve_in(ws: &mut Option<DareWorkspace>, p: &DareProblem<'_>, opts: &DareOptions) -> Result<DareSolution> {
    let n = p.a.nrows();
    let ws = match ws {
        Some(w) if w.dim() == n => w,
        _ => ws.insert(DareWorkspace::new(n)),
    };
    ws.solve(p.a, p.b, p.q, p.r, p.s, opts)
}

/// [`crate::dare::dare_fast`] on every problem: the fixed-size fast path where it serves and
/// its answer passes, otherwise [`crate::dare()`] in a per-worker [`DareWorkspace`] as in
/// [`dare_batch`].
#[cfg(feature = "nalgebra")]
pub fn dare_batch_fast(
    problems: &[DareProblem<'_>],
    opts: &DareOptions,
    threads: Option<usize>,
) -> Result<Vec<Result<DareSolution>>> {
    par_map_init(
        problems,
        threads,
        || None::<DareWorkspace>,
        |ws, p| {
            if let Some(sol) = crate::dare::dare_fixed_attempt(p.a, p.b, p.q, p.r, p.s, opts) {
                return Ok(sol);
            }
            solve_in(ws, p, opts)
        },
    )
}

/// [`crate::dlyap`] (`X = A X A' + W`), or [`crate::dlyap_obs`] (`X = A' X A + W`) when
/// `observability`, on every pair `(A, W)`.
pub fn dlyap_batch(
    problems: &[(MatRef<'_, f64>, MatRef<'_, f64>)],
    observability: bool,
    threads: Option<usize>,
) -> Result<Vec<Result<LyapSolution>>> {
    par_map_init(
        problems,
        threads,
        || None::<LyapWorkspace>,
        |ws, (a, w)| {
            let n = a.nrows();
            let ws = match ws {
                Some(s) if s.dim() == n => s,
                _ => ws.insert(LyapWorkspace::new(n)),
            };
            if observability {
                ws.dlyap_obs(*a, *w)
            } else {
                ws.dlyap(*a, *w)
            }
        },
    )
}

/// One point of a tradeoff study: design for the budget `eps` (Algorithm 2), evaluate the
/// design's nominal cost and, when `eps_eval` is given, its adversarial cost `AC_eps_eval`.
#[derive(Debug, Clone, Copy)]
pub struct DesignJob<'a> {
    /// The plant.
    pub plant: &'a Plant,
    /// Design budget (`0` gives the nominal LQR / Kalman / LQG design).
    pub eps: f64,
    /// Evaluation budget of the adversarial cost, if wanted.
    pub eps_eval: Option<f64>,
    /// Relative tolerance of both gamma searches.
    pub rel_tol: f64,
}

/// The outcome of a [`DesignJob`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct DesignPoint {
    /// Algorithm 2's design, level and history.
    pub design: RobustDesign,
    /// `NC(K_eps)`.
    pub nominal_cost: f64,
    /// `AC_eps_eval(K_eps)`, when asked for.
    pub adversarial_cost: Option<AdversarialCost>,
}

/// Design and evaluate one job, exactly as the one-at-a-time functions would: the
/// [`crate::study`] engine with at most one evaluation budget, the first failure the job's.
pub fn design_point(job: &DesignJob<'_>) -> Result<DesignPoint> {
    let budgets: Vec<f64> = job.eps_eval.into_iter().collect();
    let point = study_point(&StudyJob {
        plant: job.plant,
        eps: job.eps,
        eval_budgets: &budgets,
        rel_tol: job.rel_tol,
    })?;
    let evaluation = point.evaluation?;
    Ok(DesignPoint {
        design: point.design,
        nominal_cost: evaluation.nominal_cost,
        adversarial_cost: evaluation.adversarial.into_iter().next().transpose()?,
    })
}

/// [`design_point`] on every job.
pub fn design_batch(jobs: &[DesignJob<'_>], threads: Option<usize>) -> Result<Vec<Result<DesignPoint>>> {
    par_map_init(jobs, threads, || (), |(), job| design_point(job))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    #[test]
    fn results_in_input_order_for_any_thread_count() {
        let mats: Vec<Mat<f64>> = (1..40).map(|k| Mat::from_fn(1, 1, |_, _| 0.1 * f64::from(k))).collect();
        let one = Mat::<f64>::identity(1, 1);
        let problems: Vec<DareProblem<'_>> = mats
            .iter()
            .map(|a| DareProblem {
                a: a.as_ref(),
                b: one.as_ref(),
                q: one.as_ref(),
                r: one.as_ref(),
                s: None,
            })
            .collect();
        let opts = DareOptions::default();
        let serial: Vec<f64> = mats
            .iter()
            .map(|a| {
                crate::dare(a.as_ref(), one.as_ref(), one.as_ref(), one.as_ref(), None, &opts).map(|s| s.x[(0, 0)])
            })
            .collect::<Result<_>>()
            .unwrap_or_default();
        assert_eq!(serial.len(), mats.len());
        for threads in [Some(1), Some(2), Some(3), None] {
            let got: Vec<f64> = dare_batch(&problems, &opts, threads)
                .into_iter()
                .flatten()
                .map(|r| r.map(|s| s.x[(0, 0)]))
                .collect::<Result<_>>()
                .unwrap_or_default();
            assert_eq!(got, serial, "threads {threads:?}");
        }
        assert!(matches!(
            dare_batch(&problems, &opts, Some(0)),
            Err(Error::InvalidArgument { name: "threads", .. })
        ));
    }
}
