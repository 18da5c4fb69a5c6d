//! Measuring a candidate `X` of a DARE: its gain, closed loop and relative residual
//! ([`Data::measure`], in double-double where `f64` cannot decide), and Newton's refinement
//! ([`Data::refine`]).

use super::{check, compensated, Balancing, Candidate, Data};
use crate::lyap;
use faer::prelude::*;
use faer::{Mat, MatRef};

impl Data {
    /// These data, borrowed, for [`compensated`].
    pub(super) fn equation(&self) -> compensated::Equation<'_> {
        compensated::Equation {
            a: self.a.as_ref(),
            b: self.b.as_ref(),
            q: self.q.as_ref(),
            r: self.r.as_ref(),
            s: self.s.as_ref(),
        }
    }

    /// The balancing of these data ([`Balancing::new`]).
    pub(super) fn balancing(&self, scale_inputs: bool) -> Balancing {
        let (a, b, q, r, s) = (
            self.a.as_ref(),
            self.b.as_ref(),
            self.q.as_ref(),
            self.r.as_ref(),
            self.s.as_ref(),
        );
        Balancing::new(a, b, q, r, s, scale_inputs)
    }

    /// The same problem in the units of `bal`.
    pub(super) fn scaled(&self, bal: &Balancing) -> Self {
        let (a, b, q, r, s) = (
            self.a.as_ref(),
            self.b.as_ref(),
            self.q.as_ref(),
            self.r.as_ref(),
            self.s.as_ref(),
        );
        let [a, b, q, r, s] = bal.scale(a, b, q, r, s);
        Self { a, b, q, r, s }
    }

    /// Up to [`MAX_NEWTON`] Newton steps `X <- X + dX`, `dX = (A - BK)' dX (A - BK) + Res(X)`, kept only
    /// while they divide the residual by more than `gain` (`>= 1`); Newton converges
    /// quadratically from a close candidate.
    pub(super) fn refine(&self, mut cand: Candidate, gain: f64, tol: f64) -> (Candidate, usize) {
        let mut steps = 0;
        // Refinement is wanted only above rounding level. Only a stable loop has a Newton step:
        // on any other the correction's Stein solve fails (its doubling diverges) and the loop
        // below stops, which costs less than the eigenvalue solve that would say so first.
        while steps < MAX_NEWTON && cand.residual > 16.0 * f64::EPSILON {
            let Some(dx) = newton_correction(cand.acl.as_ref(), cand.res.as_ref()) else {
                break;
            };
            let next = self.measure(check::symmetrize((&cand.x + &dx).as_ref()), tol);
            if next.residual.is_nan() || next.residual * gain >= cand.residual {
                break;
            }
            cand = next;
            steps += 1;
        }
        (cand, steps)
    }

    /// Gain, residual and closed loop of a candidate `X`, measured against the tolerance
    /// `tol`.
    ///
    /// Every product is formed once: `XA`, `XB`, `A'XA`, `A'XB + S`, `B'XB + R`, then
    /// `K = (B'XB + R)^-1 (A'XB + S)'` and `Res = Q + A'XA - (A'XB + S) K - X`. When the
    /// rounding error of that `f64` residual ([`compensated::naive_rounding`]) may exceed
    /// 1/[`NAIVE_MARGIN`] of both the tolerance and the residual itself, the residual (and
    /// with it the gain, refined once, and the closed loop) is recomputed in double-double
    /// ([`compensated::residual`]), so that neither the acceptance test nor the Newton
    /// correction works on rounding noise.
    pub(super) fn measure(&self, x: Mat<f64>, tol: f64) -> Candidate {
        let xa = &x * &self.a;
        let xb = &x * &self.b;
        let mut axa = self.a.transpose() * &xa;
        let axb_s = self.a.transpose() * &xb + &self.s;
        let h = self.b.transpose() * &xb + &self.r;
        // A product that overflowed makes the residual meaningless rather than large: with
        // B'XB + R = inf the gain rounds to 0 and the residual of the open loop's Lyapunov
        // solution comes out exactly 0 (B near 1e199, X = 1).
        let overflowed = [("A'XA", &axa), ("A'XB + S", &axb_s), ("B'XB + R", &h)]
            .into_iter()
            .find(|(_, m)| !check::all_finite(m.as_ref()))
            .map(|(what, _)| what);
        let lu = h.partial_piv_lu();
        let mut gain = lu.solve(axb_s.transpose());
        let mut corr = &axb_s * &gain;
        let mut res = check::symmetrize((&self.q + &axa - &corr - &x).as_ref());
        let mut scale = check::sum_of_norms(&[x.as_ref(), self.q.as_ref(), axa.as_ref(), corr.as_ref()]);
        let mut residual = relative(res.norm_l2(), scale);
        let eq = self.equation();
        let rounding = compensated::naive_rounding(&eq, &x, &gain, &h, &axb_s, scale);
        if overflowed.is_none() && !naive_is_trusted(relative(rounding, scale), residual, tol) {
            let c = compensated::residual(&eq, x.as_ref(), gain.as_ref(), &lu);
            if check::all_finite(c.res.as_ref()) && check::all_finite(c.gain.as_ref()) {
                (res, gain, axa, corr) = (c.res, c.gain, c.axa, c.corr);
                scale = check::sum_of_norms(&[x.as_ref(), self.q.as_ref(), axa.as_ref(), corr.as_ref()]);
                residual = relative(res.norm_l2(), scale);
            }
        }
        let residual = if overflowed.is_some() { f64::INFINITY } else { residual };
        let acl = &self.a - &self.b * &gain;
        Candidate {
            x,
            gain,
            acl,
            res,
            h,
            axb_s,
            residual,
            overflowed,
        }
    }
}

/// `||Res||_F / scale` (`||Res||_F` when the scale is zero), infinite when not finite.
pub(super) fn relative(res: f64, scale: f64) -> f64 {
    let rel = if scale > 0.0 { res / scale } else { res };
    if rel.is_finite() {
        rel
    } else {
        f64::INFINITY
    }
}

/// Whether the `f64` relative residual `residual`, whose rounding error is at most `rounding`
/// (relative too, [`compensated::naive_rounding`]), can decide against the tolerance `tol` and
/// drive a Newton step: its rounding bound is below 1/[`NAIVE_MARGIN`] of the tolerance or of
/// the residual itself. Otherwise [`Data::measure`] recomputes the residual in double-double.
pub(super) fn naive_is_trusted(rounding: f64, residual: f64, tol: f64) -> bool {
    rounding * NAIVE_MARGIN <= tol.max(residual)
}

/// The margin of [`naive_is_trusted`].
const NAIVE_MARGIN: f64 = 16.0;

/// Most Newton steps per refinement ([`Data::refine`]). On ill-conditioned data the Stein
/// equation of the correction is solved inaccurately and Newton converges linearly: on two
/// ill-conditioned property cases the steps divided the residual by 3.7 to 230 each, one
/// reaching the tolerance only at its third step. With the residual measured accurately
/// ([`Data::measure`]) a kept step is a genuine improvement. Measured with `pytest
/// tests/test_properties.py -s`: at most 2 steps refused 8/150 ill-conditioned and 49/150
/// nearly unstabilizable cases, at most 6 steps 7 and 44.
pub(super) const MAX_NEWTON: usize = 6;

/// Factor by which a Newton step on the data must lower the residual to be kept
/// ([`Problem::polished`]); genuine steps from a close candidate lower it by orders of magnitude.
pub(super) const DATA_STEP_GAIN: f64 = 4.0;

/// The Newton correction `dX = (A - BK)' dX (A - BK) + Res(X)`, or `None` if it is not finite.
///
/// Solved without the Stein solver's own residual tolerance: on ill-conditioned problems that
/// tolerance refused corrections that still lowered the DARE residual (a step is kept only if
/// it does): the ill-conditioned property kind was refused at 0.115 with it, 0.060 without.
/// `Res` is divided by a power of two near its largest entry first, as `dlyap` does.
fn newton_correction(acl: MatRef<'_, f64>, res: MatRef<'_, f64>) -> Option<Mat<f64>> {
    let unit = check::power_of_two_near(res.norm_max());
    let dx = lyap::series(acl.transpose(), (res * Scale(1.0 / unit)).as_ref()).ok()? * Scale(unit);
    check::all_finite(dx.as_ref()).then_some(dx)
}
