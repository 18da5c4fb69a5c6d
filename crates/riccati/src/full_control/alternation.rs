//! Algorithm 1's alternation `K -> Y(K) -> Sigma(K, Y) -> argmin f`, safeguarded by Anderson
//! extrapolation and an Armijo line search on the cost.

use super::{dot, unresolvable, FullControl, NewtonOptions, UNRESOLVABLE};
use crate::check;
use crate::error::{Error, Result};
use faer::linalg::solvers::Solve;
use faer::prelude::*;
use faer::{Mat, MatRef, Side};

/// Settings of [`FullControl::alternate`] (Algorithm 1's loop `K -> Y(K) -> Sigma(K, Y) -> argmin f`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct AlternationOptions {
    /// Stop when both `||K+ - K||_F / max(1, ||K+||_F)` and `|v+ - v| / max(1, |v+|)` are below
    /// this. Default `1e-10`.
    pub tol: f64,
    /// Bound on alternations. Default `500`.
    pub max_iter: usize,
    /// Settings of each `(L, N)` step.
    pub newton: NewtonOptions,
    /// Pairs kept for Anderson extrapolation (capped at the number of unknowns); `0` runs the
    /// plain, line-searched iteration. Default `10`.
    pub anderson_depth: usize,
}

impl Default for AlternationOptions {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 500,
            newton: NewtonOptions::default(),
            anderson_depth: 10,
        }
    }
}

/// The converged alternation: a gain `K` with `K = argmin f( . ; Y(K), Sigma(K, Y(K)))` to the
/// tolerance, its `Y`, `Sigma`, value `tr(B0cal' M B0cal)` and diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Alternation {
    /// The gain `K`.
    pub k: Mat<f64>,
    /// `Y(K)`, the admissible maximizing Riccati solution.
    pub y: Mat<f64>,
    /// `Sigma(K, Y)`.
    pub sigma: Mat<f64>,
    /// `value = tr(B0cal' M B0cal)` at `(K, Y)`.
    pub value: f64,
    /// Alternations performed.
    pub iterations: usize,
    /// The larger of the last relative changes of `K` and of the value.
    pub last_change: f64,
    /// `||df/dK||_F` at `(K, Y(K), Sigma(K, Y))`: the gradient of the cost itself.
    pub gradient_norm: f64,
    /// Newton steps summed over all `(L, N)` steps.
    pub newton_iterations: usize,
}

impl FullControl {
    /// One `(L, N)` step: the closed form when `D21 = 0`, Newton otherwise.
    fn gain_step(
        &self,
        k: &Mat<f64>,
        y: &Mat<f64>,
        sigma: &Mat<f64>,
        opts: &NewtonOptions,
    ) -> Result<(Mat<f64>, usize)> {
        if self.adversary_unmeasured() {
            return Ok((self.kalman_type_gain(sigma.as_ref())?, 0));
        }
        let min = self.minimize(y.as_ref(), sigma.as_ref(), k.as_ref(), opts)?;
        Ok((min.k, min.iterations))
    }

    /// Step from `k` along the alternation's direction `dir = argmin f - k`, halving until
    /// `Y` is admissible and the cost `J = value(K, Y(K))` decreases (Armijo, with the exact
    /// slope `<dJ/dK, dir>`). `dir` is a descent direction of `J`: `f` is convex and its
    /// gradient at `k` is that of `J`, so `<dJ/dK, dir> <= f(argmin) - f(k) <= 0`. The full
    /// step is plain Algorithm 1; halving only tames it where it would oscillate or leave the
    /// admissible set (near the smallest feasible level). Once the slope is below what `J`
    /// resolves, the first admissible point is taken.
    fn descend(&self, k: &Mat<f64>, dir: &Mat<f64>, value: f64, slope: f64) -> Result<(Mat<f64>, Mat<f64>, f64)> {
        let exact = unresolvable(slope, value);
        let mut t = 1.0;
        let mut last = None;
        for _ in 0..40 {
            let trial = k + dir * Scale(t);
            match self
                .riccati(trial.as_ref())
                .and_then(|y| Ok((self.value(trial.as_ref(), y.as_ref())?, y)))
            {
                Ok((v, y)) if exact || v <= value + 1e-4 * t * slope => return Ok((trial, y, v)),
                Ok(_) => {}
                Err(e) => last = Some(e),
            }
            t *= 0.5;
        }
        Err(last.unwrap_or(Error::NotConverged {
            what: "line search of the (L, N) update",
            iterations: 40,
            last_change: dir.norm_l2(),
        }))
    }

    /// Accept an extrapolated gain only if it is admissible and does not raise the cost.
    fn try_candidate(&self, cand: Mat<f64>, value: f64) -> Option<(Mat<f64>, Mat<f64>, f64)> {
        let y = self.riccati(cand.as_ref()).ok()?;
        let v = self.value(cand.as_ref(), y.as_ref()).ok()?;
        (v <= value + UNRESOLVABLE * value.abs().max(1.0)).then_some((cand, y, v))
    }

    /// Algorithm 1's loop from `k0`: `Y(K)`, then `Sigma(K, Y)`, then `G(K) = argmin f`, until
    /// the relative size of `G(K) - K` (the fixed-point residual) and the relative change of
    /// the value are below `opts.tol`.
    ///
    /// Two safeguards keep its structure (every iterate is evaluated through Y, Sigma and the
    /// `(L, N)` step) but make it reliable near the smallest feasible level, where the plain
    /// iteration `K+ = G(K)` converges ever more slowly and can oscillate: Anderson
    /// extrapolation over the last `opts.anderson_depth` pairs `(K, G(K))`, accepted only when
    /// admissible and not raising the cost; otherwise an Armijo line search on the cost
    /// `J(K) = value(K, Y(K))` along `G(K) - K`, a descent direction of `J`. With
    /// `anderson_depth = 0` and full steps accepted this is exactly Algorithm 1.
    ///
    /// Fails with the Riccati error when `k0` itself admits no admissible `Y` (an infeasible
    /// start), and with [`Error::NotConverged`] (carrying the last change) at the bound.
    pub fn alternate(&self, k0: MatRef<'_, f64>, opts: &AlternationOptions) -> Result<Alternation> {
        check::positive("tol", opts.tol)?;
        let mut k = k0.to_owned();
        let mut y = self.riccati(k.as_ref())?;
        let mut value = self.value(k.as_ref(), y.as_ref())?;
        let (mut last_change, mut newton_iterations) = (f64::INFINITY, 0);
        let mut memory = Anderson::new(opts.anderson_depth.min(self.rows() * self.ny()));
        let (mut floor, mut stuck) = (RoundingFloor::default(), 0);
        for it in 1..=opts.max_iter {
            crate::interrupt::check()?;
            let sigma = self.covariance(k.as_ref(), y.as_ref())?;
            let grad = self.objective(k.as_ref(), y.as_ref(), sigma.as_ref())?.gradient;
            let (target, steps) = self.gain_step(&k, &y, &sigma, &opts.newton)?;
            newton_iterations += steps;
            let dir = &target - &k;
            let residual = dir.norm_l2() / k.norm_l2().max(1.0);
            floor.push(residual, value);
            let stalled_at = floor.stalled(opts.tol);
            let at_floor = stalled_at.is_some_and(|max| max <= FLOOR_MAX);
            stuck = if stalled_at.is_some_and(|max| max > FLOOR_MAX) {
                stuck + 1
            } else {
                0
            };
            if stuck >= 2 * FLOOR_WINDOW {
                // Stalled above the floor for two more windows: the remaining alternations of
                // the bound would repeat the jitter (measured: every one of the 500 near
                // gamma_inf), so the failure is reported now.
                return Err(Error::NotConverged {
                    what: "Algorithm 1 alternation (stalled above its rounding floor)",
                    iterations: it,
                    last_change: last_change.max(residual),
                });
            }
            if it > 1 && ((residual <= opts.tol && last_change <= opts.tol) || at_floor) {
                // At the floor the map's own rounding is the residual: report it as the change.
                let last_change = if at_floor {
                    last_change.max(residual)
                } else {
                    last_change
                };
                let gradient_norm = grad.norm_l2();
                return Ok(Alternation {
                    k,
                    y,
                    sigma,
                    value,
                    iterations: it - 1,
                    last_change,
                    gradient_norm,
                    newton_iterations,
                });
            }
            memory.push(dir.clone(), target);
            let accelerated = memory.extrapolate().and_then(|cand| self.try_candidate(cand, value));
            let (k_next, y_next, v_next) = match accelerated {
                Some(next) => next,
                // The memory is kept: a candidate refused once (inadmissible, or raising the
                // cost) says little about the next fit, and forgetting the pairs after each
                // refusal left the plain, line-searched iteration, whose rate tends to 1 near the
                // smallest feasible level (500 iterations not enough at 1.00001 gamma_inf on
                // random 3-state plants, where the kept memory converges in about 10).
                None => self.descend(&k, &dir, value, dot(&grad, &dir))?,
            };
            let dv = (v_next - value).abs() / v_next.abs().max(1.0);
            last_change = residual.max(dv);
            (k, y, value) = (k_next, y_next, v_next);
        }
        Err(Error::NotConverged {
            what: "Algorithm 1 alternation",
            iterations: opts.max_iter,
            last_change,
        })
    }
}

/// Alternations over which a rounding floor is judged ([`RoundingFloor`]).
const FLOOR_WINDOW: usize = 12;
/// Largest relative gain residual taken as a rounding floor: above it a stalled iteration is
/// a failure to converge, whatever its pattern. The floor grows as the level approaches
/// `gamma_inf` (measured on the 2-state predictor of the tests: `5e-9`, `3e-7`, `3e-6` and
/// `3e-5` at `2e-3`, `3e-4`, `1e-4` and `3e-5` above it, with Algorithm 1's value there within
/// `1e-12` of its closed form): where the value is stationary to `tol`, a gain that moves by
/// less than this only along directions the cost does not see is as good a design.
const FLOOR_MAX: f64 = 1e-4;

/// Whether the alternation has reached the rounding floor of its own map.
///
/// Near the smallest feasible level `Y(K)` is ill-conditioned and the map `K -> argmin f` is
/// evaluated with a relative error far above `tol` (measured: `3e-9` at `1.0006 gamma_inf` on a
/// 2-state predictor, where the iterates cycle with period 6 and the value agrees to `5e-14`).
/// The residual then stops falling and cycles or jumps up and down (measured: period 2 with a
/// constant residual `1.5e-9` at `1.003 gamma_inf` on the same plant) instead of decreasing at
/// every step as a slow contraction does. Taken as converged, at the residual reached, when
/// over the last [`FLOOR_WINDOW`] alternations the smallest residual is not half that of the
/// window before, the residual failed to fall at least twice (a contraction falls at every
/// step; Anderson's extrapolations jump back up every 4 to 10 steps there), the value moved
/// by at most `tol` (relative) and every residual in it is below [`FLOOR_MAX`].
#[derive(Debug, Default)]
struct RoundingFloor {
    residuals: Vec<f64>,
    values: Vec<f64>,
}

impl RoundingFloor {
    fn push(&mut self, residual: f64, value: f64) {
        self.residuals.push(residual);
        self.values.push(value);
        if self.residuals.len() > 2 * FLOOR_WINDOW {
            self.residuals.remove(0);
            self.values.remove(0);
        }
    }

    /// The largest residual of the last window when the residual has stalled there (the
    /// conditions of the type's docs other than the bound), `None` otherwise: the floor is
    /// reached at or below [`FLOOR_MAX`]; above it the caller counts the stalled steps.
    fn stalled(&self, tol: f64) -> Option<f64> {
        if self.residuals.len() < 2 * FLOOR_WINDOW {
            return None;
        }
        let (before, last) = self.residuals.split_at(FLOOR_WINDOW);
        let min = |r: &[f64]| r.iter().copied().fold(f64::INFINITY, f64::min);
        let rises = last.windows(2).filter(|w| w[1] >= w[0]).count();
        let recent = &self.values[FLOOR_WINDOW..];
        let (lo, hi) = recent
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
        let value_still = (hi - lo) <= tol * hi.abs().max(1.0);
        let max = last.iter().copied().fold(0.0, f64::max);
        (min(last) > 0.5 * min(before) && rises >= 2 && value_still).then_some(max)
    }
}

/// Anderson extrapolation (type II) for the fixed-point map `K -> G(K)`: with residuals
/// `F_i = G(K_i) - K_i`, `K+ = G(K_last) - sum_j c_j (G_{j+1} - G_j)` where `c` minimizes
/// `|F_last - sum_j c_j (F_{j+1} - F_j)|`. For a nearly linear map with `m` unknowns it
/// converges in about `m` steps where the plain iteration needs `log(tol) / log(rate)`.
struct Anderson {
    depth: usize,
    residuals: Vec<Mat<f64>>,
    values: Vec<Mat<f64>>,
}

impl Anderson {
    fn new(depth: usize) -> Self {
        Self {
            depth,
            residuals: Vec::new(),
            values: Vec::new(),
        }
    }

    fn push(&mut self, residual: Mat<f64>, value: Mat<f64>) {
        self.residuals.push(residual);
        self.values.push(value);
        if self.residuals.len() > self.depth + 1 {
            self.residuals.remove(0);
            self.values.remove(0);
        }
    }

    /// The extrapolated gain, or `None` with fewer than two pairs or a degenerate fit.
    fn extrapolate(&self) -> Option<Mat<f64>> {
        let n = self.residuals.len();
        if n < 2 || self.depth == 0 {
            return None;
        }
        let m = n - 1;
        let df: Vec<Mat<f64>> = (0..m).map(|j| &self.residuals[j + 1] - &self.residuals[j]).collect();
        let last = &self.residuals[m];
        let gram = Mat::from_fn(m, m, |i, j| dot(&df[i], &df[j]));
        let rhs = Mat::from_fn(m, 1, |i, _| dot(&df[i], last));
        // A relative ridge keeps the least-squares fit defined when differences align.
        let ridge = 1e-12 * (0..m).map(|i| gram[(i, i)]).fold(0.0, f64::max);
        let reg = &gram + Mat::<f64>::identity(m, m) * Scale(ridge.max(f64::MIN_POSITIVE));
        let c = reg.llt(Side::Lower).ok()?.solve(&rhs);
        let mut next = self.values[m].clone();
        for j in 0..m {
            next -= (&self.values[j + 1] - &self.values[j]) * Scale(c[(j, 0)]);
        }
        check::all_finite(next.as_ref()).then_some(next)
    }
}
