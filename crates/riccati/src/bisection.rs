//! Bisection on the level gamma, shared by every loop that searches it.
//!
//! Two searches recur: the smallest *feasible* gamma (H-infinity norm, smallest admissible
//! level of Lemma 1), where feasibility is monotone in gamma; and the gamma where a
//! *decreasing* function (the adversary's power) crosses a target (hard adversarial cost,
//! Algorithm 2). Both bisect in `log(gamma)`, which suits levels spanning decades, and both
//! keep the bracket history so that a caller can show how the answer was reached.

use crate::error::{Error, Result};

/// Default relative width of the final bracket.
pub const DEFAULT_REL_TOL: f64 = 1e-9;
/// Default bound on bisection steps (each halves `log` width; 200 is far beyond any need).
pub const DEFAULT_MAX_ITER: usize = 200;
/// Smallest level a search visits, `2^-511 ~ 1.5e-154`: the bottom of the level range the
/// Python API documents (`gamma^2` stays a normal `f64`).
pub const LEVEL_MIN: f64 = 1.4916681462400413e-154;
/// Largest level a search visits: the top of that range, [`crate::check::LEVEL_MAX`]
/// (`sqrt(f64::MAX / 2) ~ 9.48e153`), so a level the API accepts can also be searched for.
pub const LEVEL_MAX: f64 = crate::check::LEVEL_MAX;
/// Bound on the expansions of a bracket. Step `k` multiplies (or divides) the level by
/// `2^(2^k)`, so 10 steps (a factor `2^1023`) cross the whole range `[LEVEL_MIN, LEVEL_MAX]`
/// (a factor `2^1022.5`) from any start.
const MAX_EXPANSIONS: usize = 10;

/// The level after `k` expansion steps from `level`, `level * 2^(sign 2^k)`, clamped to
/// `[LEVEL_MIN, LEVEL_MAX]`.
fn expand(level: f64, k: usize, up: bool) -> f64 {
    let factor = 2f64.powi(1 << k.min(9));
    let next = if up { level * factor } else { level / factor };
    next.clamp(LEVEL_MIN, LEVEL_MAX)
}

/// One bisection step: the bracket after evaluating at `gamma`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BracketStep {
    /// Lower end after the step.
    pub lo: f64,
    /// Upper end after the step.
    pub hi: f64,
    /// The level evaluated.
    pub gamma: f64,
}

/// Result of a bisection: the bracket `[lo, hi]` and its history.
#[derive(Debug, Clone)]
pub struct Bracket {
    /// Lower end (infeasible, or target not reached).
    pub lo: f64,
    /// Upper end (feasible, or value below target): the returned level.
    pub hi: f64,
    /// Every step taken, in order.
    pub history: Vec<BracketStep>,
}

/// Smallest gamma in `(lo, inf)` with `feasible(gamma)`, assuming feasibility is monotone.
///
/// `lo` must be infeasible (or a known lower bound, e.g. `0`). The bracket is grown
/// geometrically from `start`, by factors `2, 4, 16, 256, ...` (`2^(2^k)`): upward until a
/// level is feasible, and, when `lo = 0` and `start` is already feasible, downward until one
/// is not, so a level anywhere in `[LEVEL_MIN, LEVEL_MAX]` is bracketed within 10 steps. The
/// bracket is then bisected in `log(gamma)` to relative width `rel_tol`; its `hi` is feasible.
/// When every level down to [`LEVEL_MIN`] is feasible (no path from the disturbance), the
/// result is `[0, LEVEL_MIN]`. Fails with [`Error::SearchNotConverged`] (carrying the levels
/// tried) after `max_iter` bisection steps, or when no level up to [`LEVEL_MAX`] is feasible.
pub fn smallest_feasible(
    lo: f64,
    start: f64,
    mut feasible: impl FnMut(f64) -> bool,
    rel_tol: f64,
    max_iter: usize,
) -> Result<Bracket> {
    smallest_feasible_try(lo, start, |g| Ok(feasible(g)), rel_tol, max_iter)
}

/// [`smallest_feasible`] with a probe that may also fail: `Ok(feasible)` steers the bracket,
/// `Err(e)` (a level neither shown feasible nor infeasible) ends the search with `e`.
pub fn smallest_feasible_try(
    lo: f64,
    start: f64,
    mut feasible: impl FnMut(f64) -> Result<bool>,
    rel_tol: f64,
    max_iter: usize,
) -> Result<Bracket> {
    let mut history = Vec::new();
    let mut lo = lo.max(0.0);
    let mut hi = start.max(lo * 2.0).clamp(LEVEL_MIN, LEVEL_MAX);
    let mut k = 0;
    while !feasible(hi)? {
        crate::interrupt::check()?;
        history.push(BracketStep {
            lo: hi,
            hi: f64::INFINITY,
            gamma: hi,
        });
        if hi >= LEVEL_MAX || k >= MAX_EXPANSIONS {
            return Err(Error::SearchNotConverged {
                what: "search for a feasible gamma",
                iterations: k + 1,
                last_change: hi,
                history: levels(&history),
            });
        }
        lo = hi;
        hi = expand(hi, k, true);
        k += 1;
    }
    history.push(BracketStep { lo, hi, gamma: hi });
    if lo == 0.0 {
        lo = infeasible_below(&mut hi, &mut feasible, &mut history)?;
        if lo == 0.0 {
            return Ok(Bracket { lo, hi, history });
        }
    }
    bisect(lo, hi, &mut feasible, rel_tol, max_iter, history)
}

/// From a feasible `hi`, step down by `2^(2^k)` until a level is infeasible; returns it (and
/// leaves `hi` at the last feasible level), or `0` when [`LEVEL_MIN`] is feasible.
fn infeasible_below(
    hi: &mut f64,
    feasible: &mut dyn FnMut(f64) -> Result<bool>,
    history: &mut Vec<BracketStep>,
) -> Result<f64> {
    for k in 0..=MAX_EXPANSIONS {
        crate::interrupt::check()?;
        if *hi <= LEVEL_MIN {
            return Ok(0.0);
        }
        let next = expand(*hi, k, false);
        if feasible(next)? {
            *hi = next;
            history.push(BracketStep {
                lo: 0.0,
                hi: next,
                gamma: next,
            });
        } else {
            history.push(BracketStep {
                lo: next,
                hi: *hi,
                gamma: next,
            });
            return Ok(next);
        }
    }
    Ok(0.0)
}

/// The gamma in `[lo, hi]` where a decreasing `f` crosses `target`; `hi` has `f <= target`.
pub fn crossing(
    lo: f64,
    hi: f64,
    mut below_target: impl FnMut(f64) -> bool,
    rel_tol: f64,
    max_iter: usize,
) -> Result<Bracket> {
    bisect(lo, hi, &mut |g| Ok(below_target(g)), rel_tol, max_iter, Vec::new())
}

/// Find an upper end `hi >= start` with `below_target(hi)`, growing the level by `2^(2^k)`
/// at step `k` up to [`LEVEL_MAX`]; returns `(lo, hi)` with `lo` the last level tried that
/// failed (`start` itself when it already succeeds).
pub fn expand_until(start: f64, mut below_target: impl FnMut(f64) -> bool) -> Result<(f64, f64)> {
    let mut hi = start.clamp(LEVEL_MIN, LEVEL_MAX);
    let mut lo = hi;
    let mut tried = Vec::with_capacity(MAX_EXPANSIONS + 1);
    for k in 0..=MAX_EXPANSIONS {
        crate::interrupt::check()?;
        if below_target(hi) {
            return Ok((lo, hi));
        }
        tried.push(hi);
        if hi >= LEVEL_MAX {
            break;
        }
        lo = hi;
        hi = expand(hi, k, true);
    }
    Err(Error::SearchNotConverged {
        what: "search for an upper gamma",
        iterations: tried.len(),
        last_change: hi,
        history: tried,
    })
}

fn bisect(
    mut lo: f64,
    mut hi: f64,
    upper: &mut dyn FnMut(f64) -> Result<bool>,
    rel_tol: f64,
    max_iter: usize,
    mut history: Vec<BracketStep>,
) -> Result<Bracket> {
    // From lo = 0 the relative width never closes when every level is feasible (a loop with
    // no transfer from d to z): stop once hi is below rel_tol times the starting level, where
    // [0, hi] brackets the answer to the same absolute accuracy.
    let floor = rel_tol * hi;
    let closed = |lo: f64, hi: f64| hi - lo <= rel_tol * hi || (lo == 0.0 && hi <= floor);
    for _ in 0..max_iter {
        crate::interrupt::check()?;
        if closed(lo, hi) {
            return Ok(Bracket { lo, hi, history });
        }
        // Geometric midpoint; arithmetic when lo is 0.
        let mid = if lo > 0.0 { (lo * hi).sqrt() } else { 0.5 * hi };
        if upper(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
        history.push(BracketStep { lo, hi, gamma: mid });
    }
    if closed(lo, hi) {
        return Ok(Bracket { lo, hi, history });
    }
    Err(Error::SearchNotConverged {
        what: "gamma bisection",
        iterations: max_iter,
        last_change: (hi - lo) / hi,
        history: levels(&history),
    })
}

/// The levels evaluated by a run, in order.
pub fn levels(history: &[BracketStep]) -> Vec<f64> {
    history.iter().map(|s| s.gamma).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_feasible_from_zero_closes_at_the_floor() {
        let b = smallest_feasible(0.0, 1.0, |_| true, 1e-9, DEFAULT_MAX_ITER).unwrap();
        assert_eq!(b.lo, 0.0);
        assert!(b.hi > 0.0 && b.hi <= 1e-9, "hi = {}", b.hi);
    }

    #[test]
    fn monotone_threshold_is_bracketed() {
        let b = smallest_feasible(0.0, 1.0, |g| g >= 3.7, 1e-12, DEFAULT_MAX_ITER).unwrap();
        assert!(b.lo < 3.7 && b.hi >= 3.7 && b.hi - b.lo <= 1e-12 * b.hi);
    }

    #[test]
    fn bound_reached_carries_every_level() {
        // A width below the spacing of doubles cannot close: the bound must stop it.
        let err = smallest_feasible(0.0, 1.0, |g| g >= 3.7, 1e-300, 50).unwrap_err();
        let Error::SearchNotConverged {
            iterations, history, ..
        } = err
        else {
            panic!("unexpected {err:?}")
        };
        assert_eq!(iterations, 50);
        // Two expansions (1, 2 infeasible; factors 2 then 4), the first feasible level 8, then
        // 50 bisection steps.
        assert_eq!(history.len(), 2 + 1 + 50);
        assert_eq!(&history[..3], &[1.0, 2.0, 8.0]);
    }

    #[test]
    fn never_feasible_stops_at_the_top_of_the_range() {
        // From 1 the expansions reach 2^511 after 9 steps and LEVEL_MAX (2^511.5) after 10:
        // 11 levels tried.
        let err = smallest_feasible(0.0, 1.0, |_| false, 1e-9, DEFAULT_MAX_ITER).unwrap_err();
        let Error::SearchNotConverged { history, .. } = err else {
            panic!("unexpected {err:?}")
        };
        assert_eq!(history.len(), 11);
        assert_eq!(history[9], 2f64.powi(511));
        assert_eq!(*history.last().unwrap(), LEVEL_MAX);
        assert!(history.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn thresholds_across_the_whole_level_range_are_bracketed() {
        // The floors 2^-30 and the cap 2^80 of the old expansions could not reach these; 9e153
        // lies above 2^511 but below check::LEVEL_MAX, the top of the API's level range.
        for t in [1e-150, 1e-100, 1e-40, 1e40, 1e100, 1e150, 9e153] {
            let b = smallest_feasible(0.0, 1.0, |g| g >= t, 1e-12, DEFAULT_MAX_ITER).unwrap();
            assert!(b.lo < t && b.hi >= t && b.hi - b.lo <= 1e-12 * b.hi, "{t}: {b:?}");
            let (lo, hi) = expand_until(1.0, |g| g >= t).unwrap();
            assert!(hi >= t && (lo < t || lo == 1.0), "{t}: {lo} {hi}");
        }
    }

    #[test]
    fn every_level_feasible_ends_at_the_bottom_of_the_range() {
        let b = smallest_feasible(0.0, 1.0, |_| true, 1e-9, DEFAULT_MAX_ITER).unwrap();
        assert_eq!((b.lo, b.hi), (0.0, LEVEL_MIN));
    }
}
