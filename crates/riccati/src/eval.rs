//! Evaluation of any LTI closed loop: nominal cost, soft cost and adversary power at a level
//! gamma (the paper's Algorithm 3 and Theorem 2, corrected as on the theory page, docs/theory.rst), the hard
//! adversarial cost for a budget, and the H-infinity norm from the adversary to the output.
//!
//! At level gamma, with the closed loop `(Acl, B0cl, B1cl, Ccl, D0cl, D1cl)`:
//!
//! ```text
//! P     = dare(Acl, B1cl, Ccl'Ccl, D1cl'D1cl - gamma^2 I, Ccl'D1cl)
//! Phi   = gamma^2 I - D1cl'D1cl - B1cl'P B1cl      (the paper's Algorithm 3 omits D1cl'D1cl)
//! Gx    = D1cl'Ccl + B1cl'P Acl,   Gw = D1cl'D0cl + B1cl'P B0cl
//! d_t   = Phi^-1 (Gx x_t + Gw w_t)                  (the worst-case causal adversary)
//! Sigma = dlyap(Acl + B1cl Phi^-1 Gx, (B0cl + B1cl Phi^-1 Gw)(...)')
//! J     = tr(D0cl'D0cl + B0cl'P B0cl + Gw'Phi^-1 Gw)
//! power = tr(Gw'Phi^-2 Gw) + tr(Gx'Phi^-2 Gx Sigma)
//! ```
//!
//! valid where `P >= 0`, `Phi > 0` and the adversarial loop is stable, i.e. above the closed
//! loop's H-infinity norm. `J` is convex in `gamma^2` with `dJ/d(gamma^2) = -power`, so
//! `AC_eps = min_gamma J(gamma) + gamma^2 eps` sits where `power(gamma) = eps`.

use crate::bisection::{self, Bracket, BracketStep};
use crate::check;
use crate::controller::ClosedLoop;
use crate::dare::{dare, DareOptions};
use crate::error::{Error, Result};
use crate::lyap;
use crate::stability;
use faer::prelude::*;
use faer::Mat;

/// `NC = tr(Ccl Sigma Ccl' + D0cl D0cl')`, `Sigma = dlyap(Acl, B0cl B0cl')`: the average cost
/// with no adversary. Fails with [`Error::NotStable`] when the closed loop is unstable.
pub fn nominal_cost(cl: &ClosedLoop) -> Result<f64> {
    let sigma = stationary_covariance(cl)?;
    let nc = (&cl.c * &sigma * cl.c.transpose()).diagonal().column_vector().sum() + cl.d0.squared_norm_l2();
    finite_figure("nominal cost", nc)
}

/// `value`, or [`Error::Overflow`] when finite data produced a non-finite figure.
pub(crate) fn finite_figure(what: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::Overflow { what, value })
    }
}

/// Stationary state covariance `Sigma = Acl Sigma Acl' + B0cl B0cl'` of the nominal loop.
pub fn stationary_covariance(cl: &ClosedLoop) -> Result<Mat<f64>> {
    stability::certify_stable("closed loop", cl.a.as_ref())?;
    let w = &cl.b0 * cl.b0.transpose();
    Ok(lyap::stein(cl.a.as_ref(), w.as_ref())?.x)
}

/// The soft cost at a level gamma, the worst-case adversary and its diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct SoftCost {
    /// `J_gamma = lim 1/T E max_d sum |z|^2 - gamma^2 |d|^2`.
    pub cost: f64,
    /// `lim E |d_t|^2` of the maximizing adversary.
    pub power: f64,
    /// The level.
    pub gamma: f64,
    /// The game Riccati solution `P`.
    pub p: Mat<f64>,
    /// Adversary's state gain `Phi^-1 Gx` (`d_t = Kx x_t + Kw w_t`).
    pub adversary_state_gain: Mat<f64>,
    /// Adversary's noise gain `Phi^-1 Gw`.
    pub adversary_noise_gain: Mat<f64>,
    /// Smallest eigenvalue of `Phi` (positive).
    pub phi_min_eig: f64,
    /// Spectral radius of the loop under the adversary, `rho(Acl + B1cl Phi^-1 Gx)`.
    pub spectral_radius: f64,
    /// Relative residual of the Riccati solve.
    pub residual: f64,
    /// Stationary covariance of the loop under the adversary,
    /// `Sigma = Aadv Sigma Aadv' + Badv Badv'` (`Aadv = Acl + B1cl Kx`, `Badv = B0cl + B1cl Kw`).
    pub sigma: Mat<f64>,
}

/// Soft cost `J_gamma` and adversary power of a closed loop (module docs give the equations):
/// `P = dare(Acl, B1cl, C'C, D1'D1 - gamma^2 I, C'D1)` (the maximizer's game), the adversary
/// `d = Kx x + Kw w`, `J_gamma = tr(D0'D0 + B0'P B0 + Gw'Kw)` and power `= |Kw|_F^2 + tr(Kx Sigma Kx')`.
///
/// Fails with [`Error::NotStable`] if the nominal loop is unstable and with
/// [`Error::NotAdmissible`] / [`Error::NoStabilizingSolution`] when gamma is at or below the
/// closed loop's H-infinity norm (no maximizing adversary with finite power exists).
pub fn soft_cost(cl: &ClosedLoop, gamma: f64) -> Result<SoftCost> {
    check::positive("gamma", gamma)?;
    stability::certify_stable("closed loop", cl.a.as_ref())?;
    let nd = cl.b1.ncols();
    let g2 = gamma * gamma;
    let q = cl.c.transpose() * &cl.c;
    let r = cl.d1.transpose() * &cl.d1 - Mat::<f64>::identity(nd, nd) * Scale(g2);
    let s = cl.c.transpose() * &cl.d1;
    let sol = dare(
        cl.a.as_ref(),
        cl.b1.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Some(s.as_ref()),
        &DareOptions::game(nd),
    )?;
    let p = sol.x;
    // dare's gain is K = (B'PB + R)^-1 (B'PA + S') = -Phi^-1 Gx.
    let kx = -sol.gain;
    let phi = -(cl.b1.transpose() * &p * &cl.b1 + &r);
    let gw = cl.d1.transpose() * &cl.d0 + cl.b1.transpose() * &p * &cl.b0;
    let kw = phi.partial_piv_lu().solve(&gw);
    let a_adv = &cl.a + &cl.b1 * &kx;
    let b_adv = &cl.b0 + &cl.b1 * &kw;
    let sigma = lyap::stein(a_adv.as_ref(), (&b_adv * b_adv.transpose()).as_ref())?.x;
    let cost = (cl.d0.transpose() * &cl.d0 + cl.b0.transpose() * &p * &cl.b0 + gw.transpose() * &kw)
        .diagonal()
        .column_vector()
        .sum();
    let power = kw.squared_norm_l2() + (&kx * &sigma * kx.transpose()).diagonal().column_vector().sum();
    let (cost, power) = (
        finite_figure("soft cost", cost)?,
        finite_figure("adversary power", power)?,
    );
    let (phi_min_eig, _) = check::eig_range(phi.as_ref())?;
    Ok(SoftCost {
        cost,
        power,
        gamma,
        p,
        adversary_state_gain: kx,
        adversary_noise_gain: kw,
        phi_min_eig,
        spectral_radius: sol.spectral_radius,
        residual: sol.residual,
        sigma,
    })
}

/// The H-infinity norm of the closed loop from `d` to `z`: an attained lower bound, a
/// certified upper bound, and which of them is returned.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct HinfNorm {
    /// The norm: `upper` when `certified`, else the attained `lower` (see [`hinf_norm`]).
    pub norm: f64,
    /// `max(sigma_max(D1cl), sigma_max(G(e^{j frequency})))`: a gain the loop attains, so
    /// `lower <= ||G_dz||_inf` (to the rounding of one frequency-response evaluation).
    pub lower: f64,
    /// The smallest level found at which the game Riccati equation of [`soft_cost`] has a
    /// verified admissible stabilizing solution (bounded real lemma): `||G_dz||_inf < upper`;
    /// `inf` when no level up to [`bisection::LEVEL_MAX`] verifies.
    pub upper: f64,
    /// `upper - lower <= rel_tol upper`: the returned `norm` is a certified upper bound within
    /// `rel_tol` of the norm. `false` when no level that close to the peak can be certified
    /// (the game loop there is within [`crate::dare::GAME_MARGIN`] of the unit circle):
    /// `norm` is then the attained `lower` of the converged level-set iteration.
    pub certified: bool,
    /// The frequency `theta` in `[0, pi]` of the attained peak.
    pub frequency: f64,
    /// `lo = lower`, `hi = upper`, and every level tried (level-set steps, then certificates).
    pub bracket: Bracket,
}

/// Bound on the level-set steps of [`hinf_norm`] (each converges quadratically on the peak).
const MAX_LEVEL_SET_STEPS: usize = 60;

/// Where in `(lower, lower / (1 - rel_tol))` the first certificate is tried: as high as the
/// tolerance allows, since the game loop's margin grows like the square root of the excess.
const CERTIFICATE_FRACTION: f64 = 0.9;

/// `||G_dz||_inf = sup_theta sigma_max(G(e^{j theta}))`, `G(z) = Ccl (zI - Acl)^-1 B1cl + D1cl`,
/// bracketed from both sides.
///
/// The lower bound is attained: the response at `0`, `pi` and the poles' angles, then the
/// discrete Boyd-Balakrishnan-Bruinsma-Steinbuch level-set iteration ([`crate::peak`]): at the
/// level `lower (1 + rel_tol / 2)` the unit-circle eigenvalues of the level-set pencil give the
/// crossing frequencies, the best response at them and at the midpoints of the intervals they
/// bound becomes the new `lower` (quadratic convergence), until no frequency above the level is
/// found. The upper bound is certified by the bounded real lemma: the game DARE of
/// [`soft_cost`] has a verified admissible stabilizing solution at `gamma = upper`, tried first
/// at `lower (1 + 0.9 rel_tol)`, else the smallest such level by bisection
/// ([`bisection::smallest_feasible`]).
///
/// When `upper - lower <= rel_tol upper` the result is `certified` and `norm = upper`.
/// Otherwise the norm is the converged attained `lower` (within `rel_tol` of the peak unless
/// the level-set pencil misses a crossing, which the iteration cannot exclude): on a loop with
/// damping `1 - rho`, the game loop at `(1 + delta) ||G||` lies about `(1 - rho) sqrt(2 delta)`
/// inside the circle, below the game margin `1e-7` ([`crate::dare::GAME_MARGIN`]) for
/// `delta < (1e-7 / (1 - rho))^2 / 2`; and for `1 - rho < 1e-7` no level at all is certified
/// (`upper = inf`). A loop whose response is zero at every frequency tried falls back to
/// bisection from `0` on the certificate alone.
pub fn hinf_norm(cl: &ClosedLoop, rel_tol: f64) -> Result<HinfNorm> {
    check::positive("rel_tol", rel_tol)?;
    stability::certify_stable("closed loop", cl.a.as_ref())?;
    let feed = sigma_max(&cl.d1);
    let initial = crate::peak::initial(cl);
    if initial.value.max(feed) == 0.0 {
        return zero_response_norm(cl, rel_tol);
    }
    let (peak, mut history) = converged_peak(cl, initial, feed, rel_tol)?;
    let lower = peak.value.max(feed);
    let first = lower * (1.0 + CERTIFICATE_FRACTION * rel_tol);
    if admissible(cl, first) {
        history.push(BracketStep {
            lo: lower,
            hi: first,
            gamma: first,
        });
        return Ok(norm_result(lower, first, peak.theta, history, rel_tol));
    }
    history.push(BracketStep {
        lo: lower,
        hi: f64::INFINITY,
        gamma: first,
    });
    let upper = match bisection::smallest_feasible(
        first,
        first * 2.0,
        |g| admissible(cl, g),
        rel_tol,
        bisection::DEFAULT_MAX_ITER,
    ) {
        Ok(cert) => {
            history.extend(cert.history);
            cert.hi
        }
        // No level up to LEVEL_MAX verifies (a loop within the game margin of the circle).
        Err(Error::SearchNotConverged {
            what: "search for a feasible gamma",
            history: tried,
            ..
        }) => {
            history.extend(tried.into_iter().map(|g| BracketStep {
                lo: lower,
                hi: f64::INFINITY,
                gamma: g,
            }));
            f64::INFINITY
        }
        Err(e) => return Err(e),
    };
    Ok(norm_result(lower, upper, peak.theta, history, rel_tol))
}

/// The level-set iteration of [`hinf_norm`] from `peak`: returns the attained peak once no
/// frequency above `lower (1 + rel_tol / 2)` is found, with the levels tried.
fn converged_peak(
    cl: &ClosedLoop,
    mut peak: crate::peak::Peak,
    feed: f64,
    rel_tol: f64,
) -> Result<(crate::peak::Peak, Vec<BracketStep>)> {
    let mut history = Vec::new();
    for _ in 0..MAX_LEVEL_SET_STEPS {
        crate::interrupt::check()?;
        let lower = peak.value.max(feed);
        let level = lower * (1.0 + 0.5 * rel_tol);
        let next = crate::peak::level_set_step(cl, level);
        history.push(BracketStep {
            lo: next.map_or(lower, |n| n.value.max(lower)),
            hi: f64::INFINITY,
            gamma: level,
        });
        match next {
            // Crossings bound an interval above the level: iterate from its best point.
            Some(n) if n.value > level => peak = n,
            // Nearly double crossings (within the pencil's tolerance) at a flat peak: keep
            // any gain, but no point above the level exists to iterate from.
            Some(n) => {
                if n.value > peak.value {
                    peak = n;
                }
                return Ok((peak, history));
            }
            None => return Ok((peak, history)),
        }
    }
    Err(Error::SearchNotConverged {
        what: "level-set iteration on the H-infinity peak",
        iterations: MAX_LEVEL_SET_STEPS,
        last_change: peak.value,
        history: bisection::levels(&history),
    })
}

/// [`hinf_norm`] of a loop with zero response at every frequency tried: bisection from `0` on
/// the certificate alone.
fn zero_response_norm(cl: &ClosedLoop, rel_tol: f64) -> Result<HinfNorm> {
    let bracket = bisection::smallest_feasible(0.0, 1.0, |g| admissible(cl, g), rel_tol, bisection::DEFAULT_MAX_ITER)?;
    Ok(HinfNorm {
        norm: bracket.hi,
        lower: 0.0,
        upper: bracket.hi,
        certified: true,
        frequency: 0.0,
        bracket,
    })
}

/// The result from the two bounds: `certified` when they are within `rel_tol`.
fn norm_result(lower: f64, upper: f64, frequency: f64, history: Vec<BracketStep>, rel_tol: f64) -> HinfNorm {
    let certified = upper.is_finite() && upper - lower <= rel_tol * upper;
    HinfNorm {
        norm: if certified { upper } else { lower },
        lower,
        upper,
        certified,
        frequency,
        bracket: Bracket {
            lo: lower,
            hi: upper,
            history,
        },
    }
}

/// Whether the soft-cost game at `gamma` has an admissible solution.
pub(crate) fn admissible(cl: &ClosedLoop, gamma: f64) -> bool {
    soft_cost(cl, gamma).is_ok()
}

fn sigma_max(m: &Mat<f64>) -> f64 {
    if m.nrows() == 0 || m.ncols() == 0 {
        return 0.0;
    }
    m.singular_values()
        .map(|s| s.into_iter().fold(0.0, f64::max))
        .unwrap_or(m.norm_l2())
}

/// The hard adversarial cost `AC_eps` and where it was attained.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct AdversarialCost {
    /// `AC_eps = min_gamma J(gamma) + gamma^2 eps`.
    pub cost: f64,
    /// The minimizing level (`inf` when `eps = 0`, where `AC_0 = NC`).
    pub gamma: f64,
    /// The adversary's power at that level (equals `eps` unless `at_boundary`).
    pub power: f64,
    /// The minimum sits at the smallest admissible level, where the power stays below `eps`.
    pub at_boundary: bool,
    /// The gamma bracket and its history.
    pub bracket: Option<Bracket>,
}

/// `AC_eps = lim 1/T E max_{|d|^2 <= T eps} sum |z|^2`, by bisection on gamma for
/// `power(gamma) = eps` (power decreases in gamma).
pub fn adversarial_cost(cl: &ClosedLoop, eps: f64, rel_tol: f64) -> Result<AdversarialCost> {
    if !(eps.is_finite() && eps >= 0.0) {
        return Err(Error::InvalidArgument {
            name: "eps",
            reason: format!("must be finite and >= 0, got {eps}"),
        });
    }
    check::positive("rel_tol", rel_tol)?;
    if eps == 0.0 {
        let nc = nominal_cost(cl)?;
        return Ok(AdversarialCost {
            cost: nc,
            gamma: f64::INFINITY,
            power: 0.0,
            at_boundary: false,
            bracket: None,
        });
    }
    let hinf = hinf_norm(cl, rel_tol)?;
    // The smallest *certified* level: soft costs are evaluated only where the game DARE verifies.
    let g_min = hinf.upper;
    if !g_min.is_finite() {
        return Err(Error::SearchNotConverged {
            what: "search for a certified gamma (the loop is within the game margin of the unit circle)",
            iterations: hinf.bracket.history.len(),
            last_change: hinf.lower,
            history: bisection::levels(&hinf.bracket.history),
        });
    }
    let at_min = soft_cost(cl, g_min)?;
    if at_min.power <= eps {
        let cost = finite_figure("adversarial cost", at_min.cost + g_min * g_min * eps)?;
        return Ok(AdversarialCost {
            cost,
            gamma: g_min,
            power: at_min.power,
            at_boundary: true,
            bracket: Some(hinf.bracket),
        });
    }
    let below = |g: f64| soft_cost(cl, g).map(|s| s.power <= eps).unwrap_or(false);
    let (lo, hi) = bisection::expand_until(g_min * 2.0, below)?;
    // `lo` failed the target (or is `g_min` when `2 g_min` already met it).
    let lo = if lo < hi { lo } else { g_min };
    let bracket = bisection::crossing(lo, hi, below, rel_tol, bisection::DEFAULT_MAX_ITER)?;
    let at = soft_cost(cl, bracket.hi)?;
    let cost = finite_figure("adversarial cost", at.cost + bracket.hi * bracket.hi * eps)?;
    Ok(AdversarialCost {
        cost,
        gamma: bracket.hi,
        power: at.power,
        at_boundary: false,
        bracket: Some(bracket),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    fn scalar_loop(a: f64, b0: f64, c: f64, d0: f64) -> ClosedLoop {
        ClosedLoop {
            a: mat![[a]],
            b0: mat![[b0]],
            b1: mat![[0.0]],
            c: mat![[c]],
            d0: mat![[d0]],
            d1: mat![[0.0]],
        }
    }

    #[test]
    fn nominal_cost_of_a_scalar_loop() {
        // Sigma = b0^2 / (1 - a^2), NC = c^2 Sigma + d0^2.
        let nc = nominal_cost(&scalar_loop(0.5, 1.0, 2.0, 3.0)).unwrap();
        assert!((nc - (4.0 / 0.75 + 9.0)).abs() < 1e-12);
    }

    #[test]
    fn overflowing_figures_are_typed_errors() {
        let huge = scalar_loop(0.5, 1.0, 1.0, 1e200);
        assert!(matches!(
            nominal_cost(&huge),
            Err(Error::Overflow {
                what: "nominal cost",
                ..
            })
        ));
        assert!(matches!(
            adversarial_cost(&huge, 0.0, 1e-9),
            Err(Error::Overflow { .. })
        ));
    }
}
