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
use crate::interrupt::TokenGuard;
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
    // Installed once per worker's share (`TokenGuard`), dropped with it.
    let token = crate::interrupt::current_token();
    let init = || (init(), token.clone().map(TokenGuard::install));
    in_pool(threads, || {
        items
            .par_iter()
            .map_init(init, |(s, _installed), item| f(s, item))
            .collect()
    })
}

/// `run()` on rayon's global pool (`threads = None`) or on a pool of `threads` workers.
fn in_pool<R: Send>(threads: Option<usize>, run: impl FnOnce() -> R + Send) -> Result<R> {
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

/// Where [`dare_batch_into`] writes the solutions of `k` problems with `n` states and
/// `m` inputs: `x` (`k n^2`, each `X` row-major), `gain` (`k m n`, each `K` row-major),
/// `residual`, `spectral_radius` and `ok` (`k` each). Entries of a failed problem are left as
/// they were and its `ok` set to `false`.
#[derive(Debug)]
pub struct DareOutputs<'a> {
    /// The solutions `X`, row-major, one after the other.
    pub x: &'a mut [f64],
    /// The gains `K`, row-major, one after the other.
    pub gain: &'a mut [f64],
    /// The relative residuals.
    pub residual: &'a mut [f64],
    /// The closed loops' spectral radii.
    pub spectral_radius: &'a mut [f64],
    /// Which problems were solved.
    pub ok: &'a mut [bool],
}

/// [`dare_batch`] on the `k = out.ok.len()` problems `problem(0..k)`, all with `n` states
/// and `m >= 1` inputs (`n >= 1`), each solution written into its place in `out` as it is found:
/// no vector of problems or of solutions is built (for a batch of 200,000 2 x 2 problems those
/// were tens of megabytes of fresh memory per call). Returns the failed problems' errors with
/// their indices, in input order. The same solutions, bit for bit, as [`dare_batch`].
pub fn dare_batch_into<'p>(
    (n, m): (usize, usize),
    problem: impl Fn(usize) -> DareProblem<'p> + Sync,
    opts: &DareOptions,
    threads: Option<usize>,
    out: DareOutputs<'_>,
) -> Result<Vec<(usize, Error)>> {
    let k = out.ok.len();
    let fits = n >= 1 && m >= 1 && out.x.len() == k * n * n && out.gain.len() == k * m * n;
    if !(fits && out.residual.len() == k && out.spectral_radius.len() == k) {
        return Err(Error::InvalidArgument {
            name: "out",
            reason: format!("buffers do not hold {k} solutions of {n} states and {m} inputs"),
        });
    }
    let token = crate::interrupt::current_token();
    // A problem the fast path refused goes straight to the general path, not through the fast
    // path again (`dare` would try it first): the same answer, bit for bit.
    let general = DareOptions {
        fast_path: false,
        ..*opts
    };
    let places = out
        .x
        .par_chunks_mut(n * n)
        .zip(out.gain.par_chunks_mut(m * n))
        .zip(out.residual.par_iter_mut())
        .zip(out.spectral_radius.par_iter_mut())
        .zip(out.ok.par_iter_mut())
        .enumerate();
    let run = || {
        places
            .map_init(
                || (None::<DareWorkspace>, token.clone().map(TokenGuard::install)),
                |(ws, _installed), (i, ((((x, gain), residual), radius), ok))| {
                    let p = problem(i);
                    // The fast path writes its answer in place; `dare`'s general path otherwise.
                    if let Some(done) = crate::dare::dare_fixed_into(&p, opts, x, gain) {
                        (*residual, *radius, *ok) = (done.0, done.1, true);
                        return None;
                    }
                    match solve_in(ws, &p, &general) {
                        Ok(sol) => {
                            write_row_major(sol.x.as_ref(), x);
                            write_row_major(sol.gain.as_ref(), gain);
                            (*residual, *radius, *ok) = (sol.residual, sol.spectral_radius, true);
                            None
                        }
                        Err(e) => {
                            *ok = false;
                            Some((i, e))
                        }
                    }
                },
            )
            .flatten()
            .collect()
    };
    in_pool(threads, run)
}

/// `m` into `out` (`rows x cols` entries), row after row.
fn write_row_major(m: MatRef<'_, f64>, out: &mut [f64]) {
    for (r, row) in out.chunks_mut(m.ncols()).enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = m[(r, c)];
        }
    }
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

    #[test]
    fn solutions_written_in_place_are_those_of_the_batch() {
        // 2 x 2 problems; every fifth is A = diag(1.5, 0.5), B = [0; 1], whose unstable mode
        // the input cannot reach: no stabilizing solution.
        let mats: Vec<Mat<f64>> = (0..40)
            .map(|k| {
                let a = if k % 5 == 4 {
                    [[1.5, 0.0], [0.0, 0.5]]
                } else {
                    [[0.02 * f64::from(k), 1.0], [0.0, 0.5]]
                };
                Mat::from_fn(2, 2, |i, j| a[i][j])
            })
            .collect();
        let b = Mat::from_fn(2, 1, |i, _| if i == 0 { 0.3 } else { 1.0 });
        let b_lost = Mat::from_fn(2, 1, |i, _| f64::from(u8::from(i == 1)));
        let (q, r) = (Mat::<f64>::identity(2, 2), Mat::<f64>::identity(1, 1));
        let problem = |i: usize| DareProblem {
            a: mats[i].as_ref(),
            b: if i % 5 == 4 { b_lost.as_ref() } else { b.as_ref() },
            q: q.as_ref(),
            r: r.as_ref(),
            s: None,
        };
        let problems: Vec<DareProblem<'_>> = (0..mats.len()).map(problem).collect();
        let opts = DareOptions::default();
        let want = dare_batch(&problems, &opts, Some(2)).unwrap();
        for threads in [Some(1), Some(3), None] {
            let k = mats.len();
            let (mut x, mut gain) = (vec![f64::NAN; 4 * k], vec![f64::NAN; 2 * k]);
            let (mut residual, mut radius, mut ok) = (vec![f64::NAN; k], vec![f64::NAN; k], vec![false; k]);
            let out = DareOutputs {
                x: &mut x,
                gain: &mut gain,
                residual: &mut residual,
                spectral_radius: &mut radius,
                ok: &mut ok,
            };
            let failed = dare_batch_into((2, 1), problem, &opts, threads, out).unwrap();
            let failed_at: Vec<usize> = failed.iter().map(|(i, _)| *i).collect();
            assert_eq!(failed_at, (0..k).filter(|i| i % 5 == 4).collect::<Vec<_>>());
            for (i, sol) in want.iter().enumerate() {
                match sol {
                    Ok(sol) => {
                        assert!(ok[i]);
                        for (r, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                            assert_eq!(x[4 * i + 2 * r + c].to_bits(), sol.x[(r, c)].to_bits());
                        }
                        assert_eq!(gain[2 * i..2 * i + 2], [sol.gain[(0, 0)], sol.gain[(0, 1)]]);
                        assert_eq!((residual[i], radius[i]), (sol.residual, sol.spectral_radius));
                    }
                    Err(e) => {
                        assert!(!ok[i] && x[4 * i].is_nan());
                        let got = &failed.iter().find(|(j, _)| *j == i).unwrap().1;
                        assert_eq!(got.to_string(), e.to_string());
                    }
                }
            }
        }
        let mut none = [0.0; 0];
        let mut no_ok = [false; 1];
        let out = DareOutputs {
            x: &mut none,
            gain: &mut [],
            residual: &mut [0.0],
            spectral_radius: &mut [0.0],
            ok: &mut no_ok,
        };
        assert!(matches!(
            dare_batch_into((2, 1), problem, &opts, None, out),
            Err(Error::InvalidArgument { name: "out", .. })
        ));
    }
}
