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
    let (n, m) = (eq.b.nrows(), eq.b.ncols());
    let data = [eq.a.norm_l2(), eq.b.norm_l2(), eq.r.norm_l2(), eq.s.norm_l2()];
    naive_rounding_of_norms(
        (n, m),
        data,
        [x.norm_l2(), gain.norm_l2(), h.norm_l2(), l.norm_l2()],
        terms,
    )
}

/// [`naive_rounding`] from the Frobenius norms alone: `dims = (n, m)`, `data` the norms of
/// `(A, B, R, S)`, `cand` those of `(X, K, H, L)` with `H = B'XB + R`, `L = A'XB + S`, and
/// `terms = |Q| + |A'XA| + |LK| + |X|`. The fixed-size fast path shares it.
pub(super) fn naive_rounding_of_norms(dims: (usize, usize), data: [f64; 4], cand: [f64; 4], terms: f64) -> f64 {
    let (n, m) = (dims.0 as f64, dims.1 as f64);
    let [na, nb, nr, ns] = data;
    let [nx, nk, nh, nl] = cand;
    let dl = 2.0 * n * na * nx * nb + ns;
    let dh = 2.0 * n * nb * nb * nx + nr + 3.0 * m * nh;
    let err = 2.0 * n * na * na * nx + 2.0 * dl * nk + nk * nk * dh + m * nl * nk + 3.0 * terms;
    2.0 * (f64::EPSILON / 2.0) * err
}

#[cfg(test)]
// Index loops over the exact `i128` matrices read like the formulas they check.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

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

    #[test]
    fn compensated_sum_keeps_the_low_parts() {
        // (2^60 + 1) - 2^60 = 1: the 1 lives in the low part of the first operand.
        let big = 2f64.powi(60);
        let a = Dd::exact(faer::mat![[big]].as_ref()).add(&Dd::exact(faer::mat![[1.0]].as_ref()), 1.0);
        let c = a.add(&Dd::exact(faer::mat![[big]].as_ref()), -1.0);
        assert_eq!(c.rounded()[(0, 0)], 1.0);
    }

    /// An exact integer matrix, by rows.
    type IMat = Vec<Vec<i128>>;

    /// Integer data whose DARE residual at `X` is `O(1)` while its terms are near `2^35`: `Q`
    /// is chosen as `X - A'XA + round(L adj(H) L' / det H) + E`, `E` small.
    struct IntCase {
        a: Vec<Vec<i128>>,
        b: Vec<Vec<i128>>,
        q: Vec<Vec<i128>>,
        r: Vec<Vec<i128>>,
        x: Vec<Vec<i128>>,
    }

    fn imul(p: &[Vec<i128>], q: &[Vec<i128>]) -> Vec<Vec<i128>> {
        let inner = q.len();
        (0..p.len())
            .map(|i| {
                (0..q[0].len())
                    .map(|j| (0..inner).map(|k| p[i][k] * q[k][j]).sum())
                    .collect()
            })
            .collect()
    }

    fn itr(p: &[Vec<i128>]) -> Vec<Vec<i128>> {
        (0..p[0].len())
            .map(|j| (0..p.len()).map(|i| p[i][j]).collect())
            .collect()
    }

    fn to_mat(p: &[Vec<i128>]) -> Mat<f64> {
        // Every entry is below 2^53, so the conversion is exact.
        Mat::from_fn(p.len(), p[0].len(), |i, j| {
            assert!(p[i][j].unsigned_abs() < 1u128 << 53);
            p[i][j] as f64
        })
    }

    /// `(det H, adj H)` for `m <= 2`.
    fn det_adj(h: &[Vec<i128>]) -> (i128, Vec<Vec<i128>>) {
        match h.len() {
            1 => (h[0][0], vec![vec![1]]),
            2 => (
                h[0][0] * h[1][1] - h[0][1] * h[1][0],
                vec![vec![h[1][1], -h[0][1]], vec![-h[1][0], h[0][0]]],
            ),
            _ => unreachable!("m <= 2"),
        }
    }

    /// `L = A'XB`, `H = B'XB + R`, and `det(H) (Q + A'XA - X) - L adj(H) L'`, all exact.
    fn exact_parts(c: &IntCase) -> (IMat, IMat, i128, IMat) {
        let xb = imul(&c.x, &c.b);
        let l = imul(&itr(&c.a), &xb);
        let btxb = imul(&itr(&c.b), &xb);
        let h: Vec<Vec<i128>> = (0..c.r.len())
            .map(|i| (0..c.r.len()).map(|j| btxb[i][j] + c.r[i][j]).collect())
            .collect();
        let (det, adj) = det_adj(&h);
        let axa = imul(&itr(&c.a), &imul(&c.x, &c.a));
        let lal = imul(&imul(&l, &adj), &itr(&l));
        let n = c.a.len();
        let num = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| det * (c.q[i][j] + axa[i][j] - c.x[i][j]) - lal[i][j])
                    .collect()
            })
            .collect();
        (l, h, det, num)
    }

    fn int_case(seed: u64, n: usize, m: usize) -> IntCase {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut int = |lim: i128| rng.gen_range(-lim..=lim);
        let a: Vec<Vec<i128>> = (0..n).map(|_| (0..n).map(|_| int(255)).collect()).collect();
        let b: Vec<Vec<i128>> = (0..n).map(|_| (0..m).map(|_| int(255)).collect()).collect();
        // X and R diagonally dominant, so H = B'XB + R is positive definite.
        let mut x: Vec<Vec<i128>> = vec![vec![0; n]; n];
        for i in 0..n {
            for j in 0..i {
                x[i][j] = int(1 << 12);
                x[j][i] = x[i][j];
            }
            x[i][i] = (1 << 16) + int(1 << 12);
        }
        let r: Vec<Vec<i128>> = (0..m)
            .map(|i| (0..m).map(|j| if i == j { 3 } else { 0 }).collect())
            .collect();
        let mut c = IntCase {
            a,
            b,
            q: vec![vec![0; n]; n],
            r,
            x,
        };
        // With Q = 0 the numerator is det (A'XA - X) - L adj(H) L'.
        let (_, _, det, num) = exact_parts(&c);
        for i in 0..n {
            for j in 0..=i {
                // Q_ij = round(-num_ij / det) + e_ij leaves a residual within e_ij +- 1/2.
                let e = int(3);
                let qij = (-num[i][j] * 2 + det).div_euclid(2 * det) + e;
                c.q[i][j] = qij;
                c.q[j][i] = qij;
            }
        }
        c
    }

    fn equation<'a>(
        a: &'a Mat<f64>,
        b: &'a Mat<f64>,
        q: &'a Mat<f64>,
        r: &'a Mat<f64>,
        s: &'a Mat<f64>,
    ) -> Equation<'a> {
        Equation {
            a: a.as_ref(),
            b: b.as_ref(),
            q: q.as_ref(),
            r: r.as_ref(),
            s: s.as_ref(),
        }
    }

    /// The compensated residual and gain on integer data against the exact rational values
    /// (`i128`), and the plain `f64` residual's error against [`naive_rounding`]: the terms are
    /// near `2^35`, the residual `O(1)`, so `f64` loses about a third of its 53 bits.
    #[test]
    fn residual_matches_exact_rational_arithmetic() {
        let mut naive_errors = Vec::new();
        for seed in 0..20 {
            let (n, m) = (2 + (seed as usize) % 3, 1 + (seed as usize / 3) % 2);
            let c = int_case(seed, n, m);
            let (l, h, det, num) = exact_parts(&c);
            let (a, b, q, r, x) = (to_mat(&c.a), to_mat(&c.b), to_mat(&c.q), to_mat(&c.r), to_mat(&c.x));
            let s = Mat::<f64>::zeros(n, m);
            let (lf, hf) = (to_mat(&l), to_mat(&h));
            let exact_res = Mat::from_fn(n, n, |i, j| num[i][j] as f64 / det as f64);
            assert!(exact_res.norm_max() < 64.0, "the case should have an O(1) residual");
            let lu = hf.partial_piv_lu();
            let gain = lu.solve(lf.transpose());
            let eq = equation(&a, &b, &q, &r, &s);
            let out = residual(&eq, x.as_ref(), gain.as_ref(), &lu);
            for i in 0..n {
                for j in 0..n {
                    let err = (out.res[(i, j)] - exact_res[(i, j)]).abs();
                    // Rounded once, averaged once: a few units in the last place.
                    assert!(
                        err <= 4.0 * f64::EPSILON * exact_res[(i, j)].abs().max(1.0),
                        "seed {seed}: res[{i},{j}] {:e} vs exact {:e}",
                        out.res[(i, j)],
                        exact_res[(i, j)]
                    );
                }
            }
            // The refined gain against K = adj(H) L' / det H.
            let (_, adj) = det_adj(&h);
            let kt = imul(&adj, &itr(&l));
            for i in 0..m {
                for j in 0..n {
                    let exact = kt[i][j] as f64 / det as f64;
                    assert!(
                        (out.gain[(i, j)] - exact).abs() <= 4.0 * f64::EPSILON * exact.abs(),
                        "seed {seed}: gain[{i},{j}]"
                    );
                }
            }
            // The plain f64 residual, formed as `Data::measure` forms it, within the bound.
            let axa = a.transpose() * (&x * &a);
            let corr = &lf * &gain;
            let naive = super::super::check::symmetrize((&q + &axa - &corr - &x).as_ref());
            let err = (&naive - &exact_res).norm_l2();
            let terms = super::super::check::sum_of_norms(&[x.as_ref(), q.as_ref(), axa.as_ref(), corr.as_ref()]);
            let bound = naive_rounding(&eq, &x, &gain, &hf, &lf, terms);
            assert!(err <= bound, "seed {seed}: f64 error {err:e} above the bound {bound:e}");
            naive_errors.push(err / exact_res.norm_l2());
        }
        // The test can fail: f64 alone is far from the exact residual on these data.
        let worst = naive_errors.iter().cloned().fold(0.0, f64::max);
        assert!(
            worst > 1e-9,
            "f64 residual error only {worst:e}: the cases do not cancel"
        );
    }

    /// On well-conditioned data the plain `f64` residual is trusted at the default tolerance
    /// at the solution, so [`residual`] never runs there ([`super::super::naive_is_trusted`]).
    #[test]
    fn well_conditioned_solutions_do_not_need_compensation() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for &(n, m) in &[(4usize, 2usize), (50, 10)] {
            let mut gauss = |r: usize, c: usize| Mat::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0));
            let a = gauss(n, n) * faer::Scale(1.2 / (n as f64).sqrt());
            let b = gauss(n, m);
            let (cq, cr) = (gauss(n, n), gauss(m, m));
            let q = cq.transpose() * &cq + Mat::<f64>::identity(n, n) * faer::Scale(1e-2);
            let r = cr.transpose() * &cr + Mat::<f64>::identity(m, m) * faer::Scale(1e-2);
            let s = Mat::<f64>::zeros(n, m);
            let opts = crate::DareOptions::default();
            let sol = crate::dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts).unwrap();
            let xb = &sol.x * &b;
            let axa = a.transpose() * (&sol.x * &a);
            let l = a.transpose() * &xb;
            let h = b.transpose() * &xb + &r;
            let corr = &l * &sol.gain;
            let terms = super::super::check::sum_of_norms(&[sol.x.as_ref(), q.as_ref(), axa.as_ref(), corr.as_ref()]);
            let bound = naive_rounding(&equation(&a, &b, &q, &r, &s), &sol.x, &sol.gain, &h, &l, terms) / terms;
            assert!(
                super::super::measure::naive_is_trusted(bound, sol.residual, opts.residual_tol),
                "n = {n}: bound {bound:e}"
            );
            assert!(
                bound * 1e3 < opts.residual_tol,
                "n = {n}: bound {bound:e} not far from the tolerance"
            );
        }
    }
}
