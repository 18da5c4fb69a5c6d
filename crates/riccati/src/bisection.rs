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
/// Bound on the doublings used to find a first feasible (or low-enough) upper end.
const MAX_EXPANSIONS: usize = 80;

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
/// `lo` must be infeasible (or a known lower bound, e.g. `0`); the upper end is found by
/// doubling from `start`. Returns the bracket whose `hi` is feasible, of relative width
/// `rel_tol`; when `lo = 0` and every level is feasible, `[0, hi]` with `hi <= rel_tol` times
/// the first feasible level. Fails with [`Error::SearchNotConverged`] (carrying the levels
/// tried) after `max_iter` bisection steps or 80 doublings.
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
    let mut hi = start.max(lo * 2.0).max(f64::MIN_POSITIVE);
    let mut expansions = 0;
    while !feasible(hi)? {
        crate::interrupt::check()?;
        history.push(BracketStep {
            lo: hi,
            hi: f64::INFINITY,
            gamma: hi,
        });
        lo = hi;
        hi *= 2.0;
        expansions += 1;
        if expansions > MAX_EXPANSIONS {
            return Err(Error::SearchNotConverged {
                what: "search for a feasible gamma",
                iterations: expansions,
                last_change: hi,
                history: levels(&history),
            });
        }
    }
    history.push(BracketStep { lo, hi, gamma: hi });
    bisect(lo, hi, &mut feasible, rel_tol, max_iter, history)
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

/// Find an upper end `hi >= start` with `below_target(hi)`, doubling.
pub fn expand_until(start: f64, mut below_target: impl FnMut(f64) -> bool) -> Result<f64> {
    let mut hi = start.max(f64::MIN_POSITIVE);
    let mut tried = Vec::with_capacity(MAX_EXPANSIONS);
    for _ in 0..MAX_EXPANSIONS {
        crate::interrupt::check()?;
        if below_target(hi) {
            return Ok(hi);
        }
        tried.push(hi);
        hi *= 2.0;
    }
    Err(Error::SearchNotConverged {
        what: "search for an upper gamma",
        iterations: MAX_EXPANSIONS,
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
        // Two doublings (1, 2 infeasible), the first feasible level 4, then 50 bisection steps.
        assert_eq!(history.len(), 2 + 1 + 50);
        assert_eq!(&history[..3], &[1.0, 2.0, 4.0]);
    }

    #[test]
    fn never_feasible_stops_after_the_doublings() {
        let err = smallest_feasible(0.0, 1.0, |_| false, 1e-9, DEFAULT_MAX_ITER).unwrap_err();
        assert!(matches!(err, Error::SearchNotConverged { ref history, .. } if history.len() == MAX_EXPANSIONS + 1));
    }
}
