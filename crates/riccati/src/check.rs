//! Input validation and answer verification shared by every public solve.
//!
//! Validation turns user data into the crate's contract (finite, right shapes, symmetric);
//! verification measures an answer (residual, spectral radius, inertia) before it is returned.

use crate::error::{Error, Result};
use faer::{Mat, MatRef, Side};

/// Default relative tolerance on `||M - M'||_F / ||M||_F` for matrices that must be symmetric.
///
/// Matrices built in floating point as `C'C` are symmetric to a few ulps; `1e-8` accepts those
/// and rejects genuine input mistakes.
pub const DEFAULT_SYMMETRY_TOL: f64 = 1e-8;

/// Format a shape as `(rows, cols)` for error messages.
pub(crate) fn shape_str(rows: usize, cols: usize) -> String {
    format!("({rows}, {cols})")
}

/// Fail with [`Error::NotFinite`] at the first NaN or infinity of `m`.
pub fn finite(name: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(Error::NotFinite { name, row: i, col: j });
            }
        }
    }
    Ok(())
}

/// Require `m` to have exactly `rows x cols`.
pub fn shape(name: &'static str, m: MatRef<'_, f64>, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(Error::ShapeMismatch {
            name,
            expected: shape_str(rows, cols),
            got: shape_str(m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

/// Require `m` to be square and non-empty; return its order.
pub fn square(name: &'static str, m: MatRef<'_, f64>) -> Result<usize> {
    if m.nrows() != m.ncols() || m.nrows() == 0 {
        return Err(Error::ShapeMismatch {
            name,
            expected: "square and non-empty".into(),
            got: shape_str(m.nrows(), m.ncols()),
        });
    }
    Ok(m.nrows())
}

/// Require `m` to be finite and symmetric within `tol` (relative, Frobenius); return
/// `(M + M') / 2`, so that later steps work on an exactly symmetric matrix.
pub fn symmetric(name: &'static str, m: MatRef<'_, f64>, tol: f64) -> Result<Mat<f64>> {
    finite(name, m)?;
    let asym = (m - m.transpose()).norm_l2();
    let scale = m.norm_l2();
    let asymmetry = if scale > 0.0 { asym / scale } else { 0.0 };
    if asymmetry > tol {
        return Err(Error::NotSymmetric { name, asymmetry, tol });
    }
    Ok(symmetrize(m))
}

/// `(M + M') / 2`.
pub fn symmetrize(m: MatRef<'_, f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

/// The largest level `gamma` the equations can carry, `sqrt(f64::MAX / 2) ~ 9.48e153`: they
/// form `gamma^2` and sums of two such terms (`R + R'`), which stay finite up to here. The
/// Python API refuses larger levels by name.
pub const LEVEL_MAX: f64 = 9.480751908109176e153;

/// Spectral radius `max |lambda_i(A)|` of the balanced matrix ([`crate::stability`]): an
/// estimate for reporting. Decisions use [`crate::stability::certify`].
pub fn spectral_radius(a: MatRef<'_, f64>) -> Result<f64> {
    crate::stability::spectral_radius(a)
}

/// The power of two nearest `x` in ratio, `2^round(log2 x)` clamped to the normal range
/// `[2^-1022, 2^1023]` (`1` for zero or non-finite `x`): dividing by it is exact and brings data
/// of any magnitude to order one.
///
/// Read off the bits: `x = m 2^k` with `m` in `[1, 2)` rounds up to `2^(k+1)` exactly when `m >=
/// sqrt(2)` (`log2 m >= 1/2`); a subnormal `x` is below `2^-1022` and clamps to it. The same
/// power as the logarithm's except for mantissas within rounding of `sqrt(2)`, where both are
/// equally near; a logarithm, a rounding and `powi` cost tens of nanoseconds per call, which the
/// small problems' fast path paid on every solve.
pub fn power_of_two_near(x: f64) -> f64 {
    const MANTISSA: u64 = (1 << 52) - 1;
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let bits = x.to_bits();
    let biased = (bits >> 52) as i64;
    if biased == 0 {
        return f64::MIN_POSITIVE;
    }
    let m = f64::from_bits((bits & MANTISSA) | (1023 << 52));
    let k = biased - 1023 + i64::from(m >= std::f64::consts::SQRT_2);
    f64::from_bits(((k.clamp(-1022, 1023) + 1023) as u64) << 52)
}

/// `sum_i ||M_i||_F` without overflow of the partial sums: infinite only when the figure itself
/// exceeds the range of `f64` by more than the number of terms.
pub fn sum_of_norms(ms: &[MatRef<'_, f64>]) -> f64 {
    let norms: Vec<f64> = ms.iter().map(|m| m.norm_l2()).collect();
    let top = norms.iter().copied().fold(0.0, f64::max);
    if !(top.is_finite() && top > 0.0) {
        return top;
    }
    top * norms.iter().map(|x| x / top).sum::<f64>()
}

/// Smallest and largest eigenvalue of a symmetric matrix.
pub fn eig_range(m: MatRef<'_, f64>) -> Result<(f64, f64)> {
    if m.nrows() == 0 {
        return Ok((0.0, 0.0));
    }
    // faer's eigensolver has no checkpoints: abandonable, so that a stop takes effect.
    let owned = m.to_owned();
    let eig = crate::interrupt::abandonable_for(m.nrows(), move || owned.self_adjoint_eigenvalues(Side::Lower))?
        .map_err(|_| Error::NotConverged {
            what: "symmetric eigenvalue iteration",
            iterations: 0,
            last_change: f64::NAN,
        })?;
    let lo = eig.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = eig.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok((lo, hi))
}

/// `true` when every entry is finite.
pub(crate) fn all_finite(m: MatRef<'_, f64>) -> bool {
    finite("", m).is_ok()
}

/// Require a scalar to be finite and positive.
pub fn positive(name: &'static str, value: f64) -> Result<()> {
    if !(value.is_finite() && value > 0.0) {
        return Err(Error::InvalidArgument {
            name,
            reason: format!("must be finite and positive, got {value}"),
        });
    }
    Ok(())
}

/// `(L')^-1` for lower triangular `L`, i.e. the inverse of the upper factor of `L L'`, by one
/// triangular solve: `(L')^-1 = (L^-1)'`.
pub(crate) fn upper_inverse(l: MatRef<'_, f64>) -> Mat<f64> {
    let n = l.nrows();
    let mut inv = Mat::<f64>::identity(n, n);
    l.solve_lower_triangular_in_place(inv.as_mut());
    inv.transpose().to_owned()
}

#[cfg(test)]
mod tests {
    use super::power_of_two_near;

    /// The bit-level power against `2^round(log2 x)` over the whole range of `f64`, subnormals
    /// and the extremes included; they may differ only where `x`'s mantissa is within rounding
    /// of `sqrt(2)` (both powers equally near).
    #[test]
    fn power_of_two_near_is_the_rounded_logarithm() {
        let by_log = |x: f64| 2f64.powi((x.log2().round() as i32).clamp(-1022, 1023));
        let mut seed = 7u64;
        let mut uniform = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut xs: Vec<f64> = (0..200_000).map(|_| 2f64.powf(-1074.0 + 2098.0 * uniform())).collect();
        xs.extend([
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 3.0,
            5e-324,
            f64::MAX,
            1.0,
            0.75,
            1.5,
            3.0,
        ]);
        xs.extend([
            std::f64::consts::SQRT_2 * 0.999,
            std::f64::consts::SQRT_2 * 1.001,
            1e-310,
            1e308,
        ]);
        for x in xs.into_iter().filter(|x| *x > 0.0 && x.is_finite()) {
            let (got, want) = (power_of_two_near(x), by_log(x));
            let m = x / 2f64.powi(x.log2().floor() as i32);
            let near_tie = (m / std::f64::consts::SQRT_2 - 1.0).abs() < 1e-14;
            assert!(got == want || near_tie, "x = {x:e}: {got:e} vs {want:e}");
            assert_eq!(got.to_bits() & ((1 << 52) - 1), 0, "{got:e} is not a power of two");
        }
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, -f64::INFINITY] {
            assert_eq!(power_of_two_near(bad), 1.0);
        }
    }
}
