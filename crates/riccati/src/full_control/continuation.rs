//! Continuation in gamma: a feasible start for Algorithm 1 at a level where the cold start
//! admits no `Y`, by solving at other levels and walking to the requested one.

use super::{Alternation, AlternationOptions, FullControl};
use crate::check;
use crate::error::{Error, Result};
use faer::{Mat, MatRef};

/// Settings of [`continuation`]: levels `gamma_next = gamma_cur (gamma / gamma_cur)^s` with the
/// step `s` in `[min_step, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ContinuationOptions {
    /// The alternation at each level.
    pub alternation: AlternationOptions,
    /// Give up when a step down in `log(gamma)` shrinks below this fraction of the remaining
    /// distance. Default `1e-3`.
    pub min_step: f64,
    /// Bound on attempted levels, failures included. Default `60`.
    pub max_attempts: usize,
    /// Largest level tried when looking for a feasible start, as a multiple of gamma.
    /// Default `1e6`.
    pub max_ratio: f64,
    /// Try the central H-infinity gain ([`FullControl::central_gain`]) at the requested level
    /// when the first start fails, before any walk in gamma. Default `true`; `false` leaves
    /// only the walk (a test of the walk itself uses it).
    pub central_start: bool,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        Self {
            alternation: AlternationOptions::default(),
            min_step: 1e-3,
            max_attempts: 60,
            max_ratio: 1e6,
            central_start: true,
        }
    }
}

/// The result of [`continuation`]: the problem at the requested level and its solution.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Continued {
    /// The full-control problem at the requested level.
    pub problem: FullControl,
    /// Algorithm 1's converged alternation there.
    pub solution: Alternation,
    /// The levels solved on the way, ending with the requested one.
    pub levels: Vec<f64>,
    /// Levels attempted, failures included.
    pub attempts: usize,
}

/// How Algorithm 1 converged at the requested level (shared by every design built on
/// [`continuation`]).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Convergence {
    /// Alternations at the requested level.
    pub iterations: usize,
    /// The last relative change of the gain or of the value.
    pub final_change: f64,
    /// `||d value / dK||_F` at the solution.
    pub gradient_norm: f64,
    /// Levels solved by the continuation, ending with the requested one (just that level when
    /// the nominal start was feasible there).
    pub levels: Vec<f64>,
}

impl Convergence {
    /// The diagnostics of a closed-form design at `gamma` (Lemma 1): no iterations, exact.
    pub fn closed_form(gamma: f64) -> Self {
        Self {
            iterations: 0,
            final_change: 0.0,
            gradient_norm: 0.0,
            levels: vec![gamma],
        }
    }
}

impl Continued {
    /// The convergence diagnostics of this run.
    pub fn convergence(&self) -> Convergence {
        Convergence {
            iterations: self.solution.iterations,
            final_change: self.solution.last_change,
            gradient_norm: self.solution.gradient_norm,
            levels: self.levels.clone(),
        }
    }
}

/// One attempted level of the continuation: the problem there and its solution.
type Attempt = Result<(FullControl, Alternation)>;

/// Solve the full-control problem `build(gamma)` from a feasible start.
///
/// First from `init(problem)` at `gamma` itself; if that start admits no `Y`, from `init` at
/// levels `2 gamma, 4 gamma, ...` until one converges, then down to `gamma` in steps of
/// `log(gamma)` that double after a success and halve after a failure, each level warm-started
/// from the previous gain. Fails with [`Error::NoAdmissibleGain`] (with the lowest level
/// reached) only when no admissible gain is found at `gamma`.
pub fn continuation(
    gamma: f64,
    build: impl Fn(f64) -> Result<FullControl>,
    init: impl Fn(&FullControl) -> Result<Mat<f64>>,
    opts: &ContinuationOptions,
) -> Result<Continued> {
    continuation_from(gamma, build, init, None, opts)
}

/// [`continuation`] with a known gain `(gamma_k, K_k)` from another level (a sweep's previous
/// design, or a start known to be admissible at `gamma_k`): `K_k` is tried first at `gamma`, and,
/// if that fails, the walk in `log(gamma)` starts at `gamma_k`, from above (`gamma_k > gamma`:
/// down) or from below (`gamma_k < gamma`: up) instead of searching upward for a feasible start.
///
/// Why a solved lower level is continued upwards rather than abandoned: the soft cost
/// `J_gamma(K) = tr(B0cal' M B0cal) + ...` exists for a fixed controller exactly when its loop's
/// H-infinity norm is below gamma, so a controller admissible at `gamma_k` is admissible at every
/// `gamma > gamma_k`, and the solutions move continuously with gamma. Steps small enough keep
/// each alternation's start near its fixed point, where it converges; a failure above a solved
/// level is therefore a failure to converge, never evidence of infeasibility.
///
/// Errors: when the last failure was an alternation that hit its bound
/// ([`Error::NotConverged`]), the run fails with [`Error::SearchNotConverged`] carrying every
/// level attempted, in order; [`Error::NoAdmissibleGain`] is kept for runs in which no
/// admissible gain was found at all (a start that admits no `Y`).
pub fn continuation_from(
    gamma: f64,
    build: impl Fn(f64) -> Result<FullControl>,
    init: impl Fn(&FullControl) -> Result<Mat<f64>>,
    known: Option<(f64, MatRef<'_, f64>)>,
    opts: &ContinuationOptions,
) -> Result<Continued> {
    check::positive("gamma", gamma)?;
    check::positive("min_step", opts.min_step)?;
    let solve_from = |g: f64, k0: Option<&Mat<f64>>| -> Attempt {
        let problem = build(g)?;
        let start = match k0 {
            Some(k) => k.clone(),
            None => init(&problem)?,
        };
        let sol = problem.alternate(start.as_ref(), &opts.alternation)?;
        Ok((problem, sol))
    };
    let mut attempts = 1;
    let mut tried = vec![gamma];
    let known = known.map(|(g, k)| (g, k.to_owned()));
    let first_error = match solve_from(gamma, known.as_ref().map(|(_, k)| k)) {
        Ok((problem, solution)) => {
            return Ok(Continued {
                problem,
                solution,
                levels: vec![gamma],
                attempts,
            })
        }
        Err(e) => retryable(e)?,
    };
    // Second start at gamma itself: the central H-infinity gain, admissible wherever any gain
    // is (`FullControl::central_gain`), so levels just above the smallest feasible one, where
    // no start from another level survives the step, are reached without a walk.
    if opts.central_start {
        attempts += 1;
        tried.push(gamma);
    }
    let central = if opts.central_start {
        solve_from_central(gamma, &build, opts)
    } else {
        Err((first_error.clone(), false))
    };
    let (central_error, central_admissible) = match central {
        Ok((problem, solution)) => {
            return Ok(Continued {
                problem,
                solution,
                levels: vec![gamma],
                attempts,
            })
        }
        Err((Error::Interrupted, _)) => return Err(Error::Interrupted),
        Err(failure) => failure,
    };
    let (mut g_cur, mut k_cur, mut step) = match known {
        // The full step from the known level was the first attempt: start the walk at half.
        Some((g, k)) if g != gamma && g.is_finite() && g > 0.0 => (g, k, 0.5),
        _ => {
            let (g, k) = feasible_start(gamma, &solve_from, opts, &mut attempts, &mut tried, &first_error)?;
            (g, k, 1.0)
        }
    };
    let mut levels = vec![g_cur];
    let mut last_error = first_error;
    while attempts < opts.max_attempts && step >= opts.min_step {
        crate::interrupt::check()?;
        let g_try = if step >= 1.0 {
            gamma
        } else {
            g_cur * (gamma / g_cur).powf(step)
        };
        attempts += 1;
        tried.push(g_try);
        match solve_from(g_try, Some(&k_cur)) {
            Ok((problem, solution)) if g_try == gamma => {
                levels.push(gamma);
                return Ok(Continued {
                    problem,
                    solution,
                    levels,
                    attempts,
                });
            }
            Ok((_, solution)) => {
                (g_cur, k_cur) = (g_try, solution.k);
                levels.push(g_cur);
                step = (2.0 * step).min(1.0);
            }
            Err(e) => {
                last_error = retryable(e)?;
                step *= 0.5;
            }
        }
    }
    if central_admissible {
        // An admissible gain exists at gamma (the central one): whatever the walk met, the
        // level was not shown infeasible, only not solved.
        last_error = match central_error {
            e @ Error::NotConverged { .. } => e,
            // A step that found no admissible point along a descent direction from an
            // admissible gain is a failure of the iteration, not evidence of infeasibility.
            _ => Error::NotConverged {
                what: "Algorithm 1 alternation from the admissible central gain",
                iterations: opts.alternation.max_iter,
                last_change: f64::INFINITY,
            },
        };
    }
    let reason = last_error.to_string();
    Err(give_up(gamma, g_cur, attempts, &last_error, reason, tried))
}

/// Algorithm 1 at `gamma` from the central gain of `build(gamma)`; a failure carries whether
/// that gain was admissible (then gamma is feasible: a failure there is one to converge).
fn solve_from_central(
    gamma: f64,
    build: &impl Fn(f64) -> Result<FullControl>,
    opts: &ContinuationOptions,
) -> std::result::Result<(FullControl, Alternation), (Error, bool)> {
    let problem = build(gamma).map_err(|e| (e, false))?;
    let start = problem.central_gain().map_err(|e| (e, false))?;
    match problem.alternate(start.as_ref(), &opts.alternation) {
        Ok(sol) => Ok((problem, sol)),
        Err(e) => {
            let admissible = !matches!(e, Error::Interrupted) && problem.riccati(start.as_ref()).is_ok();
            Err((e, admissible))
        }
    }
}

/// The error of a continuation that did not reach `gamma`: [`Error::SearchNotConverged`] with
/// the levels `tried` when the last failure was an alternation at its bound (an admissible start
/// existed, so nothing was shown infeasible), else [`Error::NoAdmissibleGain`].
fn give_up(gamma: f64, reached: f64, attempts: usize, last: &Error, reason: String, tried: Vec<f64>) -> Error {
    match *last {
        Error::NotConverged { last_change, .. } | Error::SearchNotConverged { last_change, .. } => {
            Error::SearchNotConverged {
                what: "continuation in gamma (Algorithm 1 alternation at its iteration bound)",
                iterations: attempts,
                last_change,
                history: tried,
            }
        }
        _ => Error::NoAdmissibleGain {
            gamma,
            lowest_gamma_reached: reached,
            attempts,
            reason,
        },
    }
}

/// Double the level from `2 gamma` until `init` gives a start that converges.
fn feasible_start(
    gamma: f64,
    solve_from: &dyn Fn(f64, Option<&Mat<f64>>) -> Attempt,
    opts: &ContinuationOptions,
    attempts: &mut usize,
    tried: &mut Vec<f64>,
    first_error: &Error,
) -> Result<(f64, Mat<f64>)> {
    let mut g = 2.0 * gamma;
    let mut last = first_error.clone();
    // Capped at the top of the level range: beyond it gamma^2 overflows, and the equations
    // would report a non-finite R the caller never passed.
    let top = (opts.max_ratio * gamma).min(check::LEVEL_MAX);
    while g <= top && *attempts < opts.max_attempts {
        *attempts += 1;
        tried.push(g);
        match solve_from(g, None) {
            Ok((_, sol)) => return Ok((g, sol.k)),
            Err(e) => last = retryable(e)?,
        }
        g *= 2.0;
    }
    let reason = format!("no feasible start up to gamma = {:.6e}: {last}", g / 2.0);
    Err(give_up(gamma, f64::INFINITY, *attempts, &last, reason, tried.clone()))
}

/// A failed attempt that a different level or start may cure (a numerical outcome), as
/// `Ok`; a contract violation (shapes, non-finite or non-symmetric data, invalid arguments)
/// that no other level can, as `Err`.
fn retryable(e: Error) -> Result<Error> {
    match e {
        Error::ShapeMismatch { .. } | Error::NotFinite { .. } | Error::NotSymmetric { .. } | Error::Interrupted => {
            Err(e)
        }
        Error::InvalidArgument { name, .. } if name != "K" => Err(e),
        other => Ok(other),
    }
}
