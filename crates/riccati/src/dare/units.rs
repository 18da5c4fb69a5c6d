//! The units a DARE is solved in: powers of two that bring the weights to order one without
//! losing any of them, `(B, R, S) -> (B E, E R E, S E)` on the inputs ([`InputScale`]) and one
//! `unit` dividing `Q, R, S` ([`weights_survive_unit`] refuses data that no such unit keeps).

use crate::check;
use crate::error::{Error, Result};
use faer::{Mat, MatRef};
use riccati_fixed::SMatrix;

/// Powers of two `E = diag(e_k)` on the inputs, `(B, R, S) -> (B E, E R E, S E)`, which leave
/// `X` unchanged and scale the gain to `E^-1 K`.
///
/// Used only when the input weights `|R_kk|` span more than `2^52`, or when one unit for all
/// weights would lose a weight matrix to underflow ([`weights_survive_unit`]), as a game's
/// `R = blkdiag(-gamma^2 I, R_u)` does at a large level: divided by one `unit` near the largest,
/// the small weights and `Q` then fall below the precision of the large ones and the solvers
/// see a singular `R` (`gamma = 1e47` on the integrator was refused as having no stabilizing
/// solution). `e_k` is the power of two nearest `|R_kk|^-1/2`, so every scaled weight is
/// within a factor two of one; data that this scaling would push out of the normal range of
/// `f64` are left as they are.
#[derive(Debug, Clone)]
pub(super) struct InputScale(Option<Vec<f64>>);

/// Spread of the input weights beyond which [`InputScale`] applies: `f64`'s precision.
const INPUT_SPREAD: f64 = 4503599627370496.0; // 2^52

impl InputScale {
    pub(super) fn for_weights(b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>, s: MatRef<'_, f64>) -> Self {
        let diag: Vec<f64> = (0..r.nrows()).map(|k| r[(k, k)].abs()).filter(|&v| v > 0.0).collect();
        let (lo, hi) = diag
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let unit = check::power_of_two_near(q.norm_max().max(r.norm_max()).max(s.norm_max()));
        let weights_lost = weights_survive_unit([("Q", q), ("R", r), ("S", s)], unit).is_err();
        if diag.is_empty() || (hi <= INPUT_SPREAD * lo && !weights_lost) {
            return Self(None);
        }
        let e: Vec<f64> = (0..r.nrows()).map(|k| input_factor(r[(k, k)])).collect();
        let scaled = Self(Some(e));
        let (bz, rz, sz) = scaled.apply(b, r, s);
        let keeps = |orig: MatRef<'_, f64>, z: MatRef<'_, f64>| {
            (0..orig.ncols()).all(|j| {
                (0..orig.nrows())
                    .all(|i| orig[(i, j)] == 0.0 || (z[(i, j)].is_finite() && z[(i, j)].abs() >= f64::MIN_POSITIVE))
            })
        };
        if keeps(b, bz.as_ref()) && keeps(r, rz.as_ref()) && keeps(s, sz.as_ref()) {
            scaled
        } else {
            Self(None)
        }
    }

    /// `(B E, E R E, S E)` (copies of the data when `E = I`).
    pub(super) fn apply(
        &self,
        b: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: MatRef<'_, f64>,
    ) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        let Some(e) = &self.0 else {
            return (b.to_owned(), r.to_owned(), s.to_owned());
        };
        (
            Mat::from_fn(b.nrows(), b.ncols(), |i, k| b[(i, k)] * e[k]),
            Mat::from_fn(r.nrows(), r.ncols(), |k, l| r[(k, l)] * e[k] * e[l]),
            Mat::from_fn(s.nrows(), s.ncols(), |i, k| s[(i, k)] * e[k]),
        )
    }

    /// The data's gain `K = E K_z` from the scaled problem's `K_z`.
    pub(super) fn unscale_gain(&self, gain: &mut Mat<f64>) {
        if let Some(e) = &self.0 {
            for (k, &ek) in e.iter().enumerate() {
                for j in 0..gain.ncols() {
                    gain[(k, j)] *= ek;
                }
            }
        }
    }
}

/// The power of two nearest `|r|^-1/2` (`1` for `r = 0`), within the normal range.
fn input_factor(r: f64) -> f64 {
    if r == 0.0 {
        return 1.0;
    }
    2f64.powi(((-0.5 * r.abs().log2()).round() as i32).clamp(-1000, 1000))
}

/// The weights are divided by `unit`, a power of two near their largest entry, so that no
/// product overflows. A weight matrix whose largest entry this division pushes below the
/// normal range (`f64::MIN_POSITIVE`) is lost as a whole, and the equation solved and verified
/// would be another one (`Q = 1e-100`, `R = 1e220` came back as `X = 0` with residual 0). Such
/// data are refused as [`Error::Overflow`] of the weights' ratio, naming the matrix: a
/// numerical limit, not an input error, since games build their `R` from a level the caller
/// gave. (Single entries far below their matrix's largest are below its rounding anyway, as
/// they are in any normwise residual, and are not refused.)
pub(super) fn weights_survive_unit(weights: [(&'static str, MatRef<'_, f64>); 3], unit: f64) -> Result<()> {
    for (name, w) in weights {
        let largest = w.norm_max();
        if lost_to_unit(largest, unit) {
            return Err(Error::Overflow {
                what: ratio_name(name),
                value: unit / largest,
            });
        }
    }
    Ok(())
}

/// Whether a weight matrix whose largest entry is `largest` vanishes when divided by `unit`
/// ([`weights_survive_unit`]).
fn lost_to_unit(largest: f64, unit: f64) -> bool {
    largest > 0.0 && largest / unit < f64::MIN_POSITIVE
}

/// What overflowed in [`weights_survive_unit`], per matrix.
fn ratio_name(name: &'static str) -> &'static str {
    match name {
        "Q" => "ratio of the largest weight entry to Q's largest entry",
        "R" => "ratio of the largest weight entry to R's largest entry",
        _ => "ratio of the largest weight entry to S's largest entry",
    }
}

/// The data in the solvers' units ([`in_units`]).
pub(super) struct InUnits {
    /// The inputs' scaling `E`.
    pub(super) inputs: InputScale,
    /// `B E`.
    pub(super) b: Mat<f64>,
    /// `[Q, E R E, S E] / unit`.
    pub(super) weights: [Mat<f64>; 3],
    /// The power of two the weights were divided by.
    pub(super) unit: f64,
}

/// The data in the solvers' units: the inputs scaled by [`InputScale`], then `Q, R, S` divided
/// by `unit`, the power of two nearest their largest entry (refused by [`weights_survive_unit`]
/// when that loses a weight matrix). `Q, R` come symmetrized and checked.
pub(super) fn in_units(b: MatRef<'_, f64>, q: Mat<f64>, r: Mat<f64>, s: Mat<f64>) -> Result<InUnits> {
    let inputs = InputScale::for_weights(b, q.as_ref(), r.as_ref(), s.as_ref());
    let (b, r, s) = inputs.apply(b, r.as_ref(), s.as_ref());
    let unit = check::power_of_two_near(q.norm_max().max(r.norm_max()).max(s.norm_max()));
    weights_survive_unit([("Q", q.as_ref()), ("R", r.as_ref()), ("S", s.as_ref())], unit)?;
    let down = faer::Scale(1.0 / unit);
    Ok(InUnits {
        inputs,
        b,
        weights: [&q * down, &r * down, &s * down],
        unit,
    })
}

/// `Q, R, S` (`S = 0` when absent) as `Problem::validate` hands them to the solvers ([`in_units`]),
/// with their unit: `Some` only when validation passes and changes nothing else (no
/// [`InputScale`]), so that a candidate verified on them is verified on the very data
/// [`super::dare`] verifies. The fast path (`fast`) solves and measures on these and leaves
/// every other case to [`super::dare`].
pub(in crate::dare) fn plain_scaled_weights(
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    opts: &super::DareOptions,
) -> Option<([Mat<f64>; 3], f64)> {
    super::check_options(opts).ok()?;
    let q = check::symmetric("Q", q, opts.symmetry_tol).ok()?;
    let r = check::symmetric("R", r, opts.symmetry_tol).ok()?;
    let s = match s {
        Some(s) => check::all_finite(s).then(|| s.to_owned())?,
        None => Mat::zeros(b.nrows(), b.ncols()),
    };
    let scaled = in_units(b, q, r, s).ok()?;
    scaled.inputs.0.is_none().then_some((scaled.weights, scaled.unit))
}

/// `Q, R, S` in the solvers' units, as [`plain_scaled_weights`] gives them, on fixed-size
/// matrices: `(Q/unit, R/unit, S/unit, unit)`.
pub(in crate::dare) type FixedWeights<const N: usize, const M: usize> =
    (SMatrix<f64, N, N>, SMatrix<f64, M, M>, SMatrix<f64, N, M>, f64);

/// [`plain_scaled_weights`] on `N x M` data, without allocating in the common case: the same
/// matrices (bit for bit) and the same refusals.
///
/// The common case is `Q`, `R` exactly symmetric, input weights within [`INPUT_SPREAD`] and
/// no weight lost to the unit. There [`check::symmetric`] measures an asymmetry of exactly
/// zero (the difference `M - M'` is the zero matrix), which no positive tolerance refuses, and
/// returns `(M + M') / 2`, formed here by the same expression; [`InputScale::for_weights`]
/// returns no scaling (its first test); the unit is [`check::power_of_two_near`] of the same
/// largest entry (`norm_max` is exact in any order); and `weights * (1 / unit)` is the same
/// correctly rounded product as faer's `Scale`. Every other case (an asymmetry within the
/// tolerance, whose norms faer rounds in its own order; a possible input scaling) is handed to
/// [`plain_scaled_weights`] itself and copied.
pub(in crate::dare) fn plain_scaled_weights_fixed<const N: usize, const M: usize>(
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    opts: &super::DareOptions,
) -> Option<FixedWeights<N, M>> {
    super::check_options(opts).ok()?;
    if !(check::all_finite(q) && check::all_finite(r) && s.is_none_or(check::all_finite)) {
        return None;
    }
    let (Some(qs), Some(rs)) = (symmetrized_exactly::<N>(q), symmetrized_exactly::<M>(r)) else {
        return dynamic_weights(b, q, r, s, opts);
    };
    let ss: SMatrix<f64, N, M> = s.map_or_else(SMatrix::zeros, |s| SMatrix::from_fn(|i, j| s[(i, j)]));
    let [qmax, rmax, smax] = [qs.amax(), rs.amax(), ss.amax()];
    let unit = check::power_of_two_near(qmax.max(rmax).max(smax));
    let lost = [qmax, rmax, smax].iter().any(|&w| lost_to_unit(w, unit));
    let (lo, hi) = (0..M)
        .map(|k| rs[(k, k)].abs())
        .filter(|&v| v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let no_diagonal = hi == 0.0;
    if lost || !(no_diagonal || hi <= INPUT_SPREAD * lo) {
        return dynamic_weights(b, q, r, s, opts);
    }
    let down = 1.0 / unit;
    Some((qs * down, rs * down, ss * down, unit))
}

/// `(M + M') / 2` of a finite `K x K` matrix that is exactly symmetric, `None` otherwise.
fn symmetrized_exactly<const K: usize>(m: MatRef<'_, f64>) -> Option<SMatrix<f64, K, K>> {
    let exact = (0..K).all(|j| (0..j).all(|i| m[(i, j)] == m[(j, i)]));
    exact.then(|| SMatrix::from_fn(|i, j| 0.5 * (m[(i, j)] + m[(j, i)])))
}

/// [`plain_scaled_weights`] copied into fixed-size matrices.
fn dynamic_weights<const N: usize, const M: usize>(
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    opts: &super::DareOptions,
) -> Option<FixedWeights<N, M>> {
    let ([q, r, s], unit) = plain_scaled_weights(b, q, r, s, opts)?;
    Some((
        SMatrix::from_fn(|i, j| q[(i, j)]),
        SMatrix::from_fn(|i, j| r[(i, j)]),
        SMatrix::from_fn(|i, j| s[(i, j)]),
        unit,
    ))
}

#[cfg(all(test, feature = "nalgebra"))]
mod tests {
    use super::*;
    use faer::mat;

    /// [`plain_scaled_weights_fixed`] against [`plain_scaled_weights`]: the same matrices bit
    /// for bit (`true`), or both refusing (`false`).
    fn same<const N: usize, const M: usize>(b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, s: Option<&Mat<f64>>) -> bool {
        let opts = super::super::DareOptions::default();
        let s = s.map(|s| s.as_ref());
        let want = plain_scaled_weights(b.as_ref(), q.as_ref(), r.as_ref(), s, &opts);
        let got = plain_scaled_weights_fixed::<N, M>(b.as_ref(), q.as_ref(), r.as_ref(), s, &opts);
        match (want, got) {
            (None, None) => false,
            (Some(([wq, wr, ws], wu)), Some((gq, gr, gs, gu))) => {
                assert_eq!(wu, gu);
                let bits = |m: &Mat<f64>| {
                    (0..m.ncols())
                        .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)].to_bits()))
                        .collect::<Vec<_>>()
                };
                let fixed = |m: &[f64]| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&wq), fixed(gq.as_slice()));
                assert_eq!(bits(&wr), fixed(gr.as_slice()));
                assert_eq!(bits(&ws), fixed(gs.as_slice()));
                true
            }
            (want, got) => panic!("dynamic {want:?}, fixed {:?}", got.map(|g| g.3)),
        }
    }

    #[test]
    fn fixed_weights_are_the_dynamic_ones_bit_for_bit() {
        let b = mat![[1.0, 0.5], [0.25, 2.0]];
        let q = mat![[3.0, 1e-3], [1e-3, 7.0]];
        let r = mat![[2.0, 0.1], [0.1, 5.0]];
        let s = mat![[0.1, 0.2], [0.3, 0.4]];
        // The common case, with and without S, and weights of large and tiny magnitude.
        assert!(same::<2, 2>(&b, &q, &r, None));
        assert!(same::<2, 2>(&b, &q, &r, Some(&s)));
        assert!(same::<2, 2>(
            &b,
            &(&q * faer::Scale(1e300)),
            &(&r * faer::Scale(1e300)),
            None
        ));
        let (tiny_q, tiny_r) = (&q * faer::Scale(1e-300), &r * faer::Scale(1e-300));
        assert!(same::<2, 2>(&b, &tiny_q, &tiny_r, Some(&(&s * faer::Scale(1e-300)))));
        // Entries whose symmetrization overflows: (x + x) / 2 is infinite in both.
        same::<2, 2>(&b, &mat![[1.7e308, 1.0], [1.0, 1.0]], &r, None);
        // Asymmetric within the tolerance, and beyond it (refused by both).
        assert!(same::<2, 2>(&b, &mat![[3.0, 1e-3], [1e-3 + 1e-15, 7.0]], &r, None));
        assert!(!same::<2, 2>(&b, &mat![[3.0, 1.0], [0.0, 7.0]], &r, None));
        // Input weights spanning more than 2^52 (dare scales the inputs: refused by both), and
        // a weight lost to the unit (refused by both).
        assert!(!same::<2, 2>(&b, &q, &mat![[1e-10, 0.0], [0.0, 1e10]], None));
        assert!(!same::<2, 2>(
            &b,
            &mat![[1e-100, 0.0], [0.0, 1e-100]],
            &mat![[1e220, 0.0], [0.0, 1e220]],
            None
        ));
        // R without a nonzero diagonal; non-finite data.
        same::<2, 2>(&b, &q, &mat![[0.0, 1.0], [1.0, 0.0]], None);
        same::<2, 2>(&b, &mat![[f64::NAN, 0.0], [0.0, 1.0]], &r, None);
        same::<2, 2>(&b, &q, &r, Some(&mat![[f64::INFINITY, 0.0], [0.0, 1.0]]));
    }
}
