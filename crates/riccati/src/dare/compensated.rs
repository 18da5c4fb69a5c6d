//! The DARE residual in compensated (double-double) arithmetic.
//!
//! On ill-conditioned data the residual `Res(X) = Q + A'XA - (A'XB + S) K - X` is a small
//! difference of large terms, and forming it in `f64` carries a rounding error that can reach
//! the residual tolerance itself: measured on the ill-conditioned property cases, the naive
//! relative residual of one `X` was `1.36e-7` where its exact value (mpmath, 50 digits) is
//! `3.5e-9`, and of another `8.3e-9` where the exact value is `1.8e-8`. Deciding on such a
//! figure refuses good candidates, accepts bad ones, and gives Newton's method a right-hand
//! side of rounding noise. Here every product is carried as an unevaluated sum `hi + lo` of
//! two `f64` (error-free `TwoSum`/`TwoProd` transformations, Dekker's splitting, so no FMA is
//! needed), and the residual is formed as
//!
//! ```text
//! Res = Q + A'XA - X - L K - K'L' + K'H K,   L = A'XB + S,  H = B'XB + R,
//! ```
//!
//! which equals `Res(X)` at `K = H^-1 L'` and is stationary in `K`: an error `E` of the gain
//! changes it by `E'HE` only, second order. The gain is first refined by one step of iterative
//! refinement with the compensated residual `L' - H K`.
//!
//! [`naive_rounding`] bounds the rounding error of the plain `f64` residual by norms alone, so
//! the compensated one is computed only where that error can matter.

use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Mat, MatRef};

/// A matrix held as the unevaluated sum `hi + lo`, `|lo| <= ulp(hi) / 2` entrywise.
pub(super) struct Dd {
    pub(super) hi: Mat<f64>,
    lo: Mat<f64>,
}

impl Dd {
    /// An `f64` matrix, exactly.
    fn exact(m: MatRef<'_, f64>) -> Self {
        Self {
            hi: m.to_owned(),
            lo: Mat::zeros(m.nrows(), m.ncols()),
        }
    }

    /// The nearest `f64` matrix.
    fn rounded(&self) -> Mat<f64> {
        Mat::from_fn(self.hi.nrows(), self.hi.ncols(), |i, j| {
            self.hi[(i, j)] + self.lo[(i, j)]
        })
    }

    fn transpose(&self) -> Self {
        Self {
            hi: self.hi.transpose().to_owned(),
            lo: self.lo.transpose().to_owned(),
        }
    }

    /// `self + sign * other` (same shape).
    fn add(&self, other: &Self, sign: f64) -> Self {
        let (r, c) = (self.hi.nrows(), self.hi.ncols());
        let mut out = Self {
            hi: Mat::zeros(r, c),
            lo: Mat::zeros(r, c),
        };
        for j in 0..c {
            for i in 0..r {
                let (s, e) = two_sum(self.hi[(i, j)], sign * other.hi[(i, j)]);
                let (h, l) = fast_two_sum(s, e + self.lo[(i, j)] + sign * other.lo[(i, j)]);
                out.hi[(i, j)] = h;
                out.lo[(i, j)] = l;
            }
        }
        out
    }

    /// `self * other`, each entry a compensated dot product (Ogita, Rump and Oishi's `Dot2`
    /// extended to double-double factors): as accurate as if formed in twice the working
    /// precision.
    fn mul(&self, other: &Self) -> Self {
        let (r, c, inner) = (self.hi.nrows(), other.hi.ncols(), self.hi.ncols());
        let mut out = Self {
            hi: Mat::zeros(r, c),
            lo: Mat::zeros(r, c),
        };
        for j in 0..c {
            for i in 0..r {
                let (mut s, mut t) = (0.0, 0.0);
                for k in 0..inner {
                    let (ah, al) = (self.hi[(i, k)], self.lo[(i, k)]);
                    let (bh, bl) = (other.hi[(k, j)], other.lo[(k, j)]);
                    let (p, pe) = two_prod(ah, bh);
                    let (s1, se) = two_sum(s, p);
                    s = s1;
                    t += se + pe + (ah * bl + al * bh);
                }
                let (h, l) = fast_two_sum(s, t);
                out.hi[(i, j)] = h;
                out.lo[(i, j)] = l;
            }
        }
        out
    }
}

/// `s + e = a + b` exactly, `s = fl(a + b)` (Knuth).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `two_sum` for `|a| >= |b|` (Dekker).
fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// `a = hi + lo` with both halves of 26 significant bits (Dekker's splitting).
fn split(a: f64) -> (f64, f64) {
    const FACTOR: f64 = 134_217_729.0; // 2^27 + 1
    let c = FACTOR * a;
    let hi = c - (c - a);
    (hi, a - hi)
}

/// `p + e = a b` exactly, `p = fl(a b)` (Dekker), barring overflow and underflow.
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let ((ah, al), (bh, bl)) = (split(a), split(b));
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// The data of one DARE, borrowed.
pub(super) struct Equation<'a> {
    pub(super) a: MatRef<'a, f64>,
    pub(super) b: MatRef<'a, f64>,
    pub(super) q: MatRef<'a, f64>,
    pub(super) r: MatRef<'a, f64>,
    pub(super) s: MatRef<'a, f64>,
}

/// The compensated residual of `X`.
pub(super) struct Residual {
    /// `Res(X)`, rounded once to `f64` (symmetric).
    pub(super) res: Mat<f64>,
    /// The gain after one refinement step.
    pub(super) gain: Mat<f64>,
    /// `A'XA` and `(A'XB + S) K`, rounded: the terms of the relative residual's scale.
    pub(super) axa: Mat<f64>,
    pub(super) corr: Mat<f64>,
}

/// `Res(X)` in double-double from the gain `gain` (any approximation of `H^-1 L'`) and the
/// factorization `lu` of `H` rounded to `f64`, used for the gain's refinement step.
pub(super) fn residual(
    eq: &Equation<'_>,
    x: MatRef<'_, f64>,
    gain: MatRef<'_, f64>,
    lu: &PartialPivLu<f64>,
) -> Residual {
    let (a, b, xd) = (Dd::exact(eq.a), Dd::exact(eq.b), Dd::exact(x));
    let (at, bt) = (a.transpose(), b.transpose());
    let xb = xd.mul(&b);
    let axa = at.mul(&xd.mul(&a));
    let l = at.mul(&xb).add(&Dd::exact(eq.s), 1.0);
    let h = bt.mul(&xb).add(&Dd::exact(eq.r), 1.0);
    let lt = l.transpose();
    let k0 = Dd::exact(gain);
    let gain = gain + lu.solve(lt.add(&h.mul(&k0), -1.0).rounded());
    let k = Dd::exact(gain.as_ref());
    let lk = l.mul(&k);
    let khk = k.transpose().mul(&h.mul(&k));
    let sum = Dd::exact(eq.q)
        .add(&axa, 1.0)
        .add(&xd, -1.0)
        .add(&lk, -1.0)
        .add(&lk.transpose(), -1.0)
        .add(&khk, 1.0);
    Residual {
        res: super::check::symmetrize(sum.rounded().as_ref()),
        gain,
        axa: axa.rounded(),
        corr: lk.rounded(),
    }
}

/// A first-order bound, by norms alone (`O(n^2)`), on the rounding error of the plain `f64`
/// residual `fl(Res(X))` of [`super::Data::measure`]: with `u` the unit roundoff,
///
/// ```text
/// u (2n |A|^2 |X| + 2 |dL| |K| + |K|^2 |dH| + m |L| |K| + 3 (|Q| + |A'XA| + |LK| + |X|)),
/// |dL| = 2n |A| |X| |B| + |S|,   |dH| = 2n |B|^2 |X| + |R| + 3m |H|,
/// ```
///
/// Frobenius norms throughout: the error of the two products in `A'XA`, the error of
/// `L K` with the gain's first-order error `H^-1 (dL' - dH K)` (so `dcorr = dL K + K' dL' -
/// K' dH K`, free of `cond(H)`), the LU solve's backward error taken with growth factor one,
/// and the final sums, all doubled for safety.
pub(super) fn naive_rounding(
    eq: &Equation<'_>,
    x: &Mat<f64>,
    gain: &Mat<f64>,
    h: &Mat<f64>,
    l: &Mat<f64>,
    terms: f64,
) -> f64 {
    let (n, m) = (eq.b.nrows() as f64, eq.b.ncols() as f64);
    let (na, nb, nx, nk) = (eq.a.norm_l2(), eq.b.norm_l2(), x.norm_l2(), gain.norm_l2());
    let dl = 2.0 * n * na * nx * nb + eq.s.norm_l2();
    let dh = 2.0 * n * nb * nb * nx + eq.r.norm_l2() + 3.0 * m * h.norm_l2();
    let err = 2.0 * n * na * na * nx + 2.0 * dl * nk + nk * nk * dh + m * l.norm_l2() * nk + 3.0 * terms;
    2.0 * (f64::EPSILON / 2.0) * err
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_free_transformations_are_exact() {
        let (a, b) = (1.0 + f64::EPSILON, 1.0 - f64::EPSILON / 2.0);
        let (p, e) = two_prod(a, b);
        // (1 + e)(1 - e/2) = 1 + e/2 - e^2/2 rounds down to 1; e keeps the rest exactly.
        assert_eq!(p, 1.0);
        assert_eq!(e, f64::EPSILON / 2.0 - f64::EPSILON * f64::EPSILON / 2.0);
        let (s, e) = two_sum(1.0, 1e-17);
        assert_eq!((s, e), (1.0, 1e-17));
    }

    #[test]
    fn compensated_product_recovers_cancellation() {
        // [1e8, 1, -1e8] . [1e8, 1, 1e8] = 1 exactly; in f64 the 1 is lost to the 1e16 terms.
        let a = Dd::exact(faer::mat![[1e8, 1.0, -1e8]].as_ref());
        let b = Dd::exact(faer::mat![[1e8], [1.0], [1e8]].as_ref());
        let c = a.mul(&b);
        assert_eq!(c.rounded()[(0, 0)], 1.0);
    }
}
