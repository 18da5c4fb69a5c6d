//! Algorithm 2 (AdvControl): the controller that is optimal for a hard adversary budget.
//!
//! For a budget `eps > 0`, search the level gamma: synthesize `K_gamma` (Lemma 1, Lemma 2 or
//! the robust predictor), evaluate the worst-case adversary's power on the closed loop
//! `F_l(G, K_gamma)` at the same gamma, and move the bracket until `power = eps`; a level where
//! no admissible design exists moves the lower end up. `eps = 0` returns the nominal
//! controller (LQR, LQG or the Kalman predictor); as `eps -> inf` the level approaches the
//! smallest feasible one, and if the power stays below `eps` all the way down, the design at
//! that boundary is returned and flagged.
//!
//! The paper bisects; here the bracket is found from above (designs far above the smallest
//! feasible level are cheap and always exist), and refined by Illinois regula falsi on
//! `log power - log eps` against `log gamma` (power is smooth and decreasing there): the new
//! level is where the chord between the bracket's ends crosses zero, and when the same end is
//! replaced twice running the value kept at the other end is halved, so that end moves too.
//! It falls back to bisection whenever the lower end is infeasible or the bracket has not
//! halved in three steps. Each design is warm-started from the nearest feasible design above it.
//!
//! The `gamma_inf` side: whenever the bracket's lower end has no design (or the first level
//! already meets the budget), the search computes [`feasibility_floor`], the smallest level at
//! which the central H-infinity start is admissible, by Riccati equations alone (milliseconds),
//! and designs once just above it. A huge budget is met there, and the search ends at once with
//! the design at the boundary (`at_boundary`), its lower end refused by the floor's test;
//! otherwise that design is a lower end with a power, and regula falsi takes over. Without the
//! floor, a budget of `1e100` bisected towards `gamma_inf` through a failed design per step
//! (each a continuation that ran out of levels), 20 to 100 times the cost of `eps = 1e10`.
//!
//! When `gamma_inf = 0` (a predictor that cancels the adversary, `B1 + L D21 = 0`) the power
//! stays below any budget as gamma goes to `0`: the budget never binds. The search returns the
//! design at the floor's smallest accepted level (at most `rel_tol / 4` times the first level
//! accepted), `at_boundary` with `gamma_lo = 0`; where the floor cannot be computed (the
//! transposed game of such a predictor is singular), the downward walk, whose steps grow
//! (`hi / 2, hi / 4, hi / 16, ...`), stops at `rel_tol / 4` times its first level the same way. That design, not the limit gamma -> 0, because
//! it is one that was computed and verified; the limit (the cancelling H-infinity-optimal
//! predictor) is approached as closely as the tolerance asks.

use crate::bisection::{Bracket, BracketStep};
use crate::check;
use crate::controller::{closed_loop, Controller};
use crate::error::{Error, Result};
use crate::eval::soft_cost;
use crate::plant::{Plant, PlantKind};
use faer::Mat;

/// A converged gain of the iterative designs at its level, to start a nearby design from.
#[derive(Debug, Clone)]
pub struct WarmStart {
    /// The level it was computed at.
    pub gamma: f64,
    /// The gain (`[L; N]` for output feedback, `L` for prediction).
    pub gain: Mat<f64>,
}

/// A soft-constrained design at one level.
#[derive(Debug, Clone)]
pub struct SoftDesign {
    /// The controller.
    pub controller: Controller,
    /// What a nearby design can start from (`None` for the closed-form Lemma 1).
    pub warm: Option<WarmStart>,
    /// The worst-case adversary's power on the design's own closed loop at its level, when the
    /// design already evaluated it (the iterative designs do); `None` lets [`algorithm2`]
    /// evaluate it.
    pub power: Option<f64>,
}

/// The result of Algorithm 2.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct RobustDesign {
    /// The designed controller.
    pub controller: Controller,
    /// Its level gamma (`inf` for the nominal design at `eps = 0`).
    pub gamma: f64,
    /// The worst-case adversary's power on the designed closed loop at `gamma` (`<= eps`).
    pub power: f64,
    /// The budget asked for.
    pub eps: f64,
    /// The power stayed below `eps` down to the smallest feasible level: the design sits there
    /// (within `rel_tol`; with `gamma_lo = 0` every level is feasible and the budget never
    /// binds, module docs).
    pub at_boundary: bool,
    /// Lower end of the final bracket (infeasible, or power above `eps`).
    pub gamma_lo: f64,
    /// Every level evaluated, with the bracket after it.
    pub history: Vec<BracketStep>,
    /// Designs computed (feasible or not).
    pub evaluations: usize,
}

/// The designer Algorithm 2 drives: `gamma`, an optional warm start -> design.
pub type Designer<'a> = dyn Fn(f64, Option<&WarmStart>) -> Result<SoftDesign> + 'a;

/// Bound on level evaluations of one Algorithm 2 run.
const MAX_EVALUATIONS: usize = 200;

/// A feasible design at a level, with its adversary power.
#[derive(Clone)]
struct Point {
    gamma: f64,
    power: f64,
    design: SoftDesign,
}

/// Design at `gamma` and measure its worst-case power; `None` when no admissible design exists.
fn evaluate(plant: &Plant, gamma: f64, design: &Designer<'_>, warm: Option<&WarmStart>) -> Option<Point> {
    let d = design(gamma, warm).ok()?;
    let power = match d.power {
        Some(p) => p,
        None => soft_cost(&closed_loop(plant, &d.controller).ok()?, gamma).ok()?.power,
    };
    Some(Point {
        gamma,
        power,
        design: d,
    })
}

/// Algorithm 2 with a given designer and nominal design (module docs: the search).
///
/// `rel_tol` is the relative width of the final gamma bracket; the returned level is its
/// upper end, so the design's power is at most `eps`.
pub fn algorithm2(
    plant: &Plant,
    eps: f64,
    rel_tol: f64,
    design: &Designer<'_>,
    nominal: &dyn Fn() -> Result<Controller>,
) -> Result<RobustDesign> {
    if !(eps.is_finite() && eps >= 0.0) {
        return Err(Error::InvalidArgument {
            name: "eps",
            reason: format!("must be finite and >= 0, got {eps}"),
        });
    }
    check::positive("rel_tol", rel_tol)?;
    if eps == 0.0 {
        let controller = nominal()?;
        return Ok(RobustDesign {
            controller,
            gamma: f64::INFINITY,
            power: 0.0,
            eps,
            at_boundary: false,
            gamma_lo: f64::INFINITY,
            history: Vec::new(),
            evaluations: 0,
        });
    }
    let mut search = Search {
        plant,
        eps,
        rel_tol,
        design,
        history: Vec::new(),
        evaluations: 0,
        floor: None,
        zero_floor: None,
        lo_warm: None,
    };
    // A bracket that never closes upwards usually means no level is feasible because the
    // plant cannot be stabilized at all; the nominal design says so in plain terms.
    let (lo, hi) = match search.bracket() {
        Err(e @ Error::SearchNotConverged { .. }) => return Err(nominal().err().unwrap_or(e)),
        other => other?,
    };
    let (lo, hi) = search.refine(lo, hi, rel_tol)?;
    let at_boundary = lo.1.is_none() && hi.power < eps;
    Ok(RobustDesign {
        controller: hi.design.controller,
        gamma: hi.gamma,
        power: hi.power,
        eps,
        at_boundary,
        gamma_lo: lo.0,
        history: search.history,
        evaluations: search.evaluations,
    })
}

/// The lower end of a bracket: its level and, if a design exists there, its power (`> eps`).
type Low = (f64, Option<f64>);

struct Search<'a, 'b> {
    plant: &'a Plant,
    eps: f64,
    rel_tol: f64,
    design: &'a Designer<'b>,
    history: Vec<BracketStep>,
    evaluations: usize,
    /// [`feasibility_floor`], computed the first time a bracket's lower end has no design;
    /// `Some(None)` when it could not be computed.
    floor: Option<Option<Bracket>>,
    /// Set when the downward walk met the budget down to this level (`rel_tol / 4` of the
    /// first): `[0, hi]` with `hi` at or below it is final.
    zero_floor: Option<f64>,
    /// The warm start of the bracket's lower end, when it has a design.
    lo_warm: Option<WarmStart>,
}

impl Search<'_, '_> {
    fn eval(&mut self, gamma: f64, warm: Option<&WarmStart>) -> Result<Option<Point>> {
        // A design interrupted inside looks infeasible to `evaluate`; the sticky check after
        // it turns that into the stop it was.
        crate::interrupt::check()?;
        let point = self.eval_unchecked(gamma, warm)?;
        crate::interrupt::check()?;
        Ok(point)
    }

    fn eval_unchecked(&mut self, gamma: f64, warm: Option<&WarmStart>) -> Result<Option<Point>> {
        self.evaluations += 1;
        if self.evaluations > MAX_EVALUATIONS {
            return Err(Error::SearchNotConverged {
                what: "Algorithm 2 level search",
                iterations: MAX_EVALUATIONS,
                last_change: gamma,
                history: crate::bisection::levels(&self.history),
            });
        }
        Ok(evaluate(self.plant, gamma, self.design, warm))
    }

    fn record(&mut self, gamma: f64, lo: f64, hi: f64) {
        self.history.push(BracketStep { lo, hi, gamma });
    }

    /// A level `hi` whose design has power `<= eps` and a level below it that has none.
    fn bracket(&mut self) -> Result<(Low, Point)> {
        let mut g = 1.0;
        let mut low: Low = (0.0, None);
        let mut hi = loop {
            match self.eval(g, None)? {
                Some(p) if p.power <= self.eps => break p,
                other => low = (g, other.map(|p| p.power)),
            }
            self.record(g, g, f64::INFINITY);
            g *= 2.0;
        };
        self.record(hi.gamma, low.0, hi.gamma);
        if low.0 > 0.0 {
            return Ok((low, hi));
        }
        // The first level already met the budget. A huge budget is met all the way down to the
        // smallest feasible level, so try that end first: one design just above the floor
        // either meets the budget too (the design sits at the boundary) or is the lower end.
        if let Some(pair) = self.above_floor(&hi)? {
            return Ok(pair);
        }
        // No floor (or the design there failed): walk down until the budget is not met, in
        // steps `hi / 2, hi / 4, hi / 16, ...` (the divisor squares after each success), so that
        // a budget that never binds (gamma_inf = 0) reaches the zero floor in a few designs.
        let zero_floor = 0.25 * self.rel_tol * hi.gamma;
        let mut divisor = 2.0_f64;
        loop {
            if hi.gamma <= zero_floor {
                // Every level down to `rel_tol / 4` of the first met the budget: `[0, hi]`
                // brackets the boundary to that absolute accuracy (as in `bisection`).
                self.zero_floor = Some(zero_floor);
                return Ok(((0.0, None), hi));
            }
            let g = (hi.gamma / divisor).max(zero_floor);
            divisor = (divisor * divisor).min(1e100);
            match self.eval(g, hi.design.warm.as_ref())? {
                Some(p) if p.power <= self.eps => hi = p,
                other => {
                    let low = (g, other.map(|p| p.power));
                    self.record(g, g, hi.gamma);
                    return Ok((low, hi));
                }
            }
            self.record(g, 0.0, hi.gamma);
        }
    }

    /// Whether `[lo, hi]` is final: relative width `rel_tol`, or, from a floor at `0` (every
    /// level feasible), `hi` at the floor's own upper end, where `[0, hi]` brackets the answer
    /// to the floor's absolute accuracy.
    fn closed(&self, lo: f64, hi: f64) -> bool {
        let at_zero_floor = matches!(&self.floor, Some(Some(f)) if f.lo == 0.0 && lo == 0.0 && hi <= f.hi)
            || matches!(self.zero_floor, Some(z) if lo == 0.0 && hi <= z);
        hi - lo <= self.rel_tol * hi || at_zero_floor
    }

    /// The bracket's lower part from the [`feasibility_floor`] `[f_lo, f_hi]`: one design at
    /// `g = max(f_hi, f_lo (1 + rel_tol / 2))`, warm-started from `hi`. Its power meets the
    /// budget: `([f_lo, no design], design at g)`, closed (the design sits at the boundary);
    /// it does not: `([g, power], hi)`. `None` without a floor, when `g` is not below `hi`, or
    /// when the design at `g` fails (not shown infeasible: the caller searches as before).
    fn above_floor(&mut self, hi: &Point) -> Result<Option<(Low, Point)>> {
        let Some(floor) = self.floor()? else { return Ok(None) };
        let g = floor.hi.max(floor.lo * (1.0 + 0.5 * self.rel_tol));
        if g >= hi.gamma || g.is_nan() {
            return Ok(None);
        }
        match self.eval(g, hi.design.warm.as_ref())? {
            Some(p) if p.power <= self.eps => {
                self.record(g, floor.lo, g);
                Ok(Some(((floor.lo, None), p)))
            }
            Some(p) => {
                self.record(g, g, hi.gamma);
                let low = (g, Some(p.power));
                self.lo_warm = p.design.warm;
                Ok(Some((low, hi.clone())))
            }
            None => Ok(None),
        }
    }

    /// [`feasibility_floor`] at a quarter of the search's tolerance, computed once.
    fn floor(&mut self) -> Result<Option<Bracket>> {
        if self.floor.is_none() {
            let f = match feasibility_floor(self.plant, 0.25 * self.rel_tol) {
                Ok(b) => Some(b),
                Err(Error::Interrupted) => return Err(Error::Interrupted),
                Err(_) => None,
            };
            self.floor = Some(f);
        }
        Ok(self.floor.clone().flatten())
    }

    /// Shrink `[lo, hi]` to relative width `rel_tol` around `power = eps`.
    ///
    /// Regula falsi on `log power - log eps` against `log gamma`, with the Illinois rule: when
    /// the same end is replaced twice running, the value kept at the other end is halved, so
    /// that end moves too (plain regula falsi keeps one end fixed on a curved function and
    /// converges only linearly). Bisection wherever the lower end has no design, or when the
    /// bracket has not halved in three steps.
    fn refine(&mut self, mut lo: Low, mut hi: Point, rel_tol: f64) -> Result<(Low, Point)> {
        if lo.1.is_none() && !self.closed(lo.0, hi.gamma) {
            // Bisecting towards an end without a design costs a failed design per step; the
            // floor replaces that end by one shown infeasible and one design just above it.
            if let Some((l, h)) = self.above_floor(&hi)? {
                (lo, hi) = (l, h);
            }
        }
        let mut widths = vec![hi.gamma - lo.0];
        let mut fold = Illinois::default();
        while !self.closed(lo.0, hi.gamma) {
            let stalled = widths.len() >= 4 && widths[widths.len() - 1] > 0.5 * widths[widths.len() - 4];
            let g = match lo.1 {
                Some(p_lo) if !stalled => close_in(fold.point(lo.0, p_lo, &hi, self.eps), lo.0, hi.gamma, rel_tol),
                _ => midpoint(lo.0, hi.gamma),
            };
            // A design solved below is admissible at every higher level (its loop's norm is
            // below the lower level), so it is the start of choice; one from above is not
            // admissible near the boundary, where its failure costs a continuation.
            let lo_warm = self.lo_warm.take();
            let warm = lo_warm.as_ref().or(hi.design.warm.as_ref());
            match self.eval(g, warm)? {
                Some(p) if p.power <= self.eps => {
                    self.lo_warm = lo_warm;
                    hi = p;
                    fold.replaced(End::Hi);
                }
                other => {
                    self.lo_warm = other.as_ref().and_then(|p| p.design.warm.clone()).or(lo_warm);
                    lo = (g, other.map(|p| p.power));
                    fold.replaced(End::Lo);
                }
            }
            self.record(g, lo.0, hi.gamma);
            widths.push(hi.gamma - lo.0);
        }
        Ok((lo, hi))
    }
}

/// Which end of the bracket a step replaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum End {
    Lo,
    Hi,
}

/// The Illinois weights of regula falsi: the factors on the kept ends' values.
#[derive(Debug)]
struct Illinois {
    last: Option<End>,
    lo_weight: f64,
    hi_weight: f64,
}

impl Default for Illinois {
    fn default() -> Self {
        Self {
            last: None,
            lo_weight: 1.0,
            hi_weight: 1.0,
        }
    }
}

impl Illinois {
    fn replaced(&mut self, end: End) {
        // A fresh value at the replaced end; the kept end's value is halved if it was kept
        // last time too.
        match end {
            End::Hi => {
                self.hi_weight = 1.0;
                self.lo_weight = if self.last == Some(End::Hi) {
                    0.5 * self.lo_weight
                } else {
                    1.0
                };
            }
            End::Lo => {
                self.lo_weight = 1.0;
                self.hi_weight = if self.last == Some(End::Lo) {
                    0.5 * self.hi_weight
                } else {
                    1.0
                };
            }
        }
        self.last = Some(end);
    }

    /// Where the line through `(log lo, w_lo (log p_lo - log eps))` and
    /// `(log hi, w_hi (log p_hi - log eps))` meets zero, kept strictly inside the bracket.
    fn point(&self, lo: f64, p_lo: f64, hi: &Point, eps: f64) -> f64 {
        let (x0, x1) = (lo.ln(), hi.gamma.ln());
        let y0 = self.lo_weight * (p_lo.ln() - eps.ln());
        let y1 = self.hi_weight * (hi.power.max(f64::MIN_POSITIVE).ln() - eps.ln());
        let t = if (y0 - y1).abs() > 0.0 { y0 / (y0 - y1) } else { 0.5 };
        let t = if t.is_finite() { t.clamp(0.01, 0.99) } else { 0.5 };
        (x0 + t * (x1 - x0)).exp()
    }
}

/// Keep a regula falsi point at least `rel_tol / 4` (relative) inside the bracket: once the
/// estimate has converged to one end, the next level lands just past the root and closes the
/// bracket instead of creeping up on it.
fn close_in(g: f64, lo: f64, hi: f64, rel_tol: f64) -> f64 {
    let margin = 0.25 * rel_tol * hi;
    if hi - lo <= 4.0 * margin {
        return midpoint(lo, hi);
    }
    g.clamp(lo + margin, hi - margin)
}

/// Geometric midpoint of `[lo, hi]` (arithmetic from `0`).
fn midpoint(lo: f64, hi: f64) -> f64 {
    if lo > 0.0 {
        (lo * hi).sqrt()
    } else {
        0.5 * hi
    }
}

/// Whether the plant's soft design at `gamma` has an admissible start, decided by Riccati
/// equations alone (no design): Lemma 1 admissible, and for the iterative kinds the central
/// H-infinity gain of the full-control problem ([`crate::full_control::FullControl::central_gain`]) with an
/// admissible `Y` there. `true` is shown (an admissible gain was computed and checked);
/// `false` means the transposed game has no admissible stabilizing solution, which by the
/// full-information (state-feedback for the predictor) H-infinity theorem means no gain is
/// admissible, up to the Riccati solver's verification near the boundary.
pub fn central_feasible(plant: &Plant, gamma: f64) -> Result<bool> {
    let problem = match plant.kind {
        PlantKind::StateFeedback => return numerical(crate::game::lemma1(plant, gamma).map(|_| ())),
        PlantKind::StatePrediction => crate::predictor::predictor_problem(plant, gamma),
        _ => crate::output_feedback::hat_system(plant, gamma).and_then(|h| h.full_control()),
    };
    numerical(problem.and_then(|fc| fc.riccati(fc.central_gain()?.as_ref()).map(|_| ())))
}

/// `Ok(true)` for success, `Ok(false)` for a numerical refusal, `Err` for an interrupt or a
/// contract violation (which no level cures).
fn numerical(r: Result<()>) -> Result<bool> {
    match r {
        Ok(()) => Ok(true),
        Err(
            e @ (Error::Interrupted
            | Error::ShapeMismatch { .. }
            | Error::NotFinite { .. }
            | Error::NotSymmetric { .. }),
        ) => Err(e),
        // The plant itself refused (wrong kind, cross weight): the same at every level.
        Err(
            e @ Error::InvalidArgument {
                name: "plant" | "D12", ..
            },
        ) => Err(e),
        Err(_) => Ok(false),
    }
}

/// The smallest level with an admissible start by [`central_feasible`], bisected from `0`
/// ([`crate::bisection::smallest_feasible_try`]) to relative `rel_tol`: `lo` refused, `hi`
/// accepted. A few Riccati equations per level and no design, so it costs milliseconds where
/// a bisection on designs costs a failed design per step below the boundary. When every level is
/// accepted (an adversary the predictor cancels: `gamma_inf = 0`) it is `[0, hi]` with `hi` at
/// most `rel_tol` times the first accepted level.
pub fn feasibility_floor(plant: &Plant, rel_tol: f64) -> Result<Bracket> {
    check::positive("rel_tol", rel_tol)?;
    crate::bisection::smallest_feasible_try(
        0.0,
        1.0,
        |g| central_feasible(plant, g),
        rel_tol,
        crate::bisection::DEFAULT_MAX_ITER,
    )
}

/// The nominal design `K_star` of the plant's kind (the `eps = 0` design, minimizing
/// `NC = lim E |z|^2`): LQR, the Kalman predictor, or LQG.
pub fn nominal_controller(plant: &Plant) -> Result<Controller> {
    match plant.kind {
        PlantKind::StateFeedback => crate::baselines::lqr(plant),
        PlantKind::StatePrediction => crate::baselines::kalman_predictor(plant),
        _ => crate::baselines::lqg(plant),
    }
}

/// The design algorithm of each plant kind, run at one level `gamma`: the one dispatch on
/// [`PlantKind`] that [`soft_robust_design`] and [`crate::soft_design_report`] share.
// One value per design, consumed at once by a match: boxing the large variant would only add
// an allocation.
#[allow(clippy::large_enum_variant)]
pub(crate) enum KindDesign {
    /// Lemma 1, closed form: `u = F x`.
    StateFeedback(crate::game::Lemma1),
    /// The robust predictor (Algorithm 1 on the full-control problem with `N = 0`).
    StatePrediction(crate::predictor::RobustPredictor),
    /// Lemma 2 with Algorithm 1.
    OutputFeedback(crate::output_feedback::OutputFeedback),
}

/// Run the plant kind's soft-constrained design at `gamma`, started from the converged gain
/// `known = (gamma_k, K_k)` of another level when given (ignored by the closed-form Lemma 1).
pub(crate) fn design_by_kind(
    plant: &Plant,
    gamma: f64,
    known: Option<(f64, faer::MatRef<'_, f64>)>,
) -> Result<KindDesign> {
    Ok(match plant.kind {
        PlantKind::StateFeedback => KindDesign::StateFeedback(crate::game::lemma1(plant, gamma)?),
        PlantKind::StatePrediction => KindDesign::StatePrediction(crate::predictor::robust_predictor_from(
            plant,
            gamma,
            known,
            &Default::default(),
        )?),
        _ => KindDesign::OutputFeedback(crate::output_feedback::output_feedback_from(
            plant,
            gamma,
            known,
            &Default::default(),
        )?),
    })
}

/// The soft-constrained robust design at level gamma for the plant's kind: Lemma 1 (state
/// feedback), the robust predictor (state prediction) or Lemma 2 with Algorithm 1, started
/// from `warm` when given; what Algorithm 2 needs of it (controller, warm start, power).
pub fn soft_robust_design(plant: &Plant, gamma: f64, warm: Option<&WarmStart>) -> Result<SoftDesign> {
    let known = warm.map(|w| (w.gamma, w.gain.as_ref()));
    Ok(match design_by_kind(plant, gamma, known)? {
        KindDesign::StateFeedback(l) => SoftDesign {
            controller: Controller::static_gain(l.f.as_ref())?,
            warm: None,
            power: None,
        },
        KindDesign::StatePrediction(p) => SoftDesign {
            controller: p.controller,
            warm: Some(WarmStart { gamma, gain: p.gain }),
            power: Some(p.soft_cost.power),
        },
        KindDesign::OutputFeedback(o) => SoftDesign {
            warm: Some(WarmStart {
                gamma,
                gain: crate::controller::vstack(o.l.as_ref(), o.n.as_ref()),
            }),
            controller: o.controller,
            power: Some(o.soft_cost.power),
        },
    })
}

/// [`soft_robust_design`] from a cold start, returning only the controller.
pub fn soft_robust_controller(plant: &Plant, gamma: f64) -> Result<Controller> {
    Ok(soft_robust_design(plant, gamma, None)?.controller)
}

/// Algorithm 2 for the plant's kind (see [`algorithm2`]): the level `gamma*` with
/// `power(K_gamma*) = eps` (bisection on gamma), whose soft-constrained design `K_gamma*`
/// minimizes the hard adversarial cost `AC_eps = min_gamma J_gamma + gamma^2 eps`.
pub fn robust_controller(plant: &Plant, eps: f64, rel_tol: f64) -> Result<RobustDesign> {
    algorithm2(plant, eps, rel_tol, &|g, w| soft_robust_design(plant, g, w), &|| {
        nominal_controller(plant)
    })
}

/// The smallest level `gamma_inf` at which the plant's soft-constrained design exists.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct GammaInf {
    /// The feasible upper end of the final bracket (the reported `gamma_inf`): a design was
    /// computed and verified there.
    pub gamma: f64,
    /// The bracket and every level probed.
    pub bracket: Bracket,
    /// The design's gain at `gamma`, to continue from (`None` for state feedback, whose Lemma 1
    /// is closed form).
    pub warm: Option<WarmStart>,
    /// Probed levels whose design did not converge ([`Error::NotConverged`] or
    /// [`Error::SearchNotConverged`]): not shown infeasible, only not solved. The bisection
    /// treats them as its lower end, so when this is non-empty `gamma` is a verified upper bound
    /// and the true smallest level may lie below `bracket.lo`.
    pub unconverged: Vec<f64>,
}

/// `gamma_inf = inf { gamma : soft_robust_design(plant, gamma) exists }`, by
/// [`crate::bisection::smallest_feasible_try`] from `0` (feasible levels form a half line),
/// to relative `rel_tol`.
///
/// State feedback: [`crate::game::gamma_min_state_feedback`] (Lemma 1's admissibility is the
/// exact test). Other kinds: each probe is a design warm-started from the lowest level already
/// solved (continuation, [`crate::full_control::continuation_from`]), which lies above every
/// probe of the bisection. A probe whose design fails moves the lower end up; one that failed
/// only to converge is recorded in [`GammaInf::unconverged`]. Contract violations end the
/// search. When every level is feasible (an adversary the design cancels) the bracket closes
/// at `[0, hi]` with `hi <= rel_tol * hi0`, `hi0` the first feasible level, and that tiny
/// upper bound is returned.
pub fn gamma_inf(plant: &Plant, rel_tol: f64) -> Result<GammaInf> {
    check::positive("rel_tol", rel_tol)?;
    if plant.kind == PlantKind::StateFeedback {
        let g = crate::game::gamma_min_state_feedback(plant, rel_tol)?;
        return Ok(GammaInf {
            gamma: g.gamma,
            bracket: g.bracket,
            warm: None,
            unconverged: Vec::new(),
        });
    }
    let mut lowest: Option<WarmStart> = None;
    let mut unconverged = Vec::new();
    let bracket = crate::bisection::smallest_feasible_try(
        0.0,
        1.0,
        |g| match soft_robust_design(plant, g, lowest.as_ref()) {
            Ok(d) => {
                if lowest.as_ref().is_none_or(|w| g < w.gamma) {
                    lowest = d.warm;
                }
                Ok(true)
            }
            Err(Error::NotConverged { .. } | Error::SearchNotConverged { .. }) => {
                unconverged.push(g);
                Ok(false)
            }
            Err(
                e @ (Error::ShapeMismatch { .. }
                | Error::NotFinite { .. }
                | Error::NotSymmetric { .. }
                | Error::InvalidArgument { .. }),
            ) => Err(e),
            Err(_) => Ok(false),
        },
        rel_tol,
        crate::bisection::DEFAULT_MAX_ITER,
    )?;
    Ok(GammaInf {
        gamma: bracket.hi,
        bracket,
        warm: lowest,
        unconverged,
    })
}
