//! [`nalgebra`] interop (cargo feature `nalgebra`): `DMatrix<f64>` in and out of the main
//! entry points.
//!
//! The solvers work on faer matrices; these functions copy a `DMatrix<f64>` into a faer
//! [`Mat<f64>`] (element `(i, j)` to element `(i, j)`), call the faer entry point, and copy
//! the answer back. The copies are `O(n^2)` against the solvers' `O(n^3)`.
//!
//! ```
//! use nalgebra::DMatrix;
//! use riccati::nalgebra_interop::dare;
//! use riccati::DareOptions;
//!
//! // Scalar X = 1 + X - X^2 / (X + 1): the golden ratio.
//! let one = DMatrix::from_element(1, 1, 1.0);
//! let sol = dare(&one, &one, &one, &one, None, &DareOptions::default()).unwrap();
//! assert!((sol.x[(0, 0)] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-12);
//! ```

use crate::dare::{DareOptions, SolvedBy};
use crate::error::Result;
use faer::{Mat, MatRef};
use nalgebra::DMatrix;

/// Copy a `DMatrix<f64>` into a faer [`Mat<f64>`]: `out[(i, j)] = m[(i, j)]`.
pub fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Copy a faer matrix view into a `DMatrix<f64>`: `out[(i, j)] = m[(i, j)]`.
pub fn to_nalgebra(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// [`crate::DareSolution`] with `DMatrix` fields: the verified stabilizing solution of
/// `X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')` and its diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct DareSolution {
    /// The stabilizing solution `X` (symmetric).
    pub x: DMatrix<f64>,
    /// The gain `K = (B'XB + R)^-1 (B'XA + S')`; the closed loop is `A - B K`.
    pub gain: DMatrix<f64>,
    /// `rho(A - B K)`, below one.
    pub spectral_radius: f64,
    /// Relative residual (see [`crate::DareSolution::residual`]).
    pub residual: f64,
    /// The algorithm whose candidate was accepted.
    pub method: SolvedBy,
    /// Iterations of that algorithm (doubling steps; 0 for QZ).
    pub iterations: usize,
    /// Newton refinement steps applied to the candidate.
    pub refinement_steps: usize,
}

impl From<crate::DareSolution> for DareSolution {
    fn from(s: crate::DareSolution) -> Self {
        Self {
            x: to_nalgebra(s.x.as_ref()),
            gain: to_nalgebra(s.gain.as_ref()),
            spectral_radius: s.spectral_radius,
            residual: s.residual,
            method: s.method,
            iterations: s.iterations,
            refinement_steps: s.refinement_steps,
        }
    }
}

/// [`crate::dare()`] on `DMatrix` input: the stabilizing `X` of
/// `X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')` and `K = (B'XB + R)^-1 (B'XA + S')`.
///
/// Same shapes, checks and errors as the faer entry point; `s = None` means `S = 0`.
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    opts: &DareOptions,
) -> Result<DareSolution> {
    let s = s.map(to_faer);
    let sol = crate::dare(
        to_faer(a).as_ref(),
        to_faer(b).as_ref(),
        to_faer(q).as_ref(),
        to_faer(r).as_ref(),
        s.as_ref().map(|s| s.as_ref()),
        opts,
    )?;
    Ok(sol.into())
}

/// The LQR gain for `x+ = A x + B u`, cost `x'Qx + u'Ru`: `K = (B'XB + R)^-1 B'XA` with `X`
/// the stabilizing DARE solution, so `u = -K x` and `rho(A - B K) < 1`.
pub fn lqr_gain(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    Ok(dare(a, b, q, r, None, &DareOptions::default())?.gain)
}

/// [`crate::dlyap`] on `DMatrix` input: `X = A X A' + W` (controllability form; `rho(A) < 1`).
pub fn dlyap(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let sol = crate::dlyap(to_faer(a).as_ref(), to_faer(w).as_ref())?;
    Ok(to_nalgebra(sol.x.as_ref()))
}

/// [`crate::dlyap_obs`] on `DMatrix` input: `X = A' X A + W` (observability form; `rho(A) < 1`).
pub fn dlyap_obs(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let sol = crate::dlyap_obs(to_faer(a).as_ref(), to_faer(w).as_ref())?;
    Ok(to_nalgebra(sol.x.as_ref()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_round_trip_element_by_element() {
        let m = DMatrix::from_fn(3, 2, |i, j| (10 * i + j) as f64);
        let f = to_faer(&m);
        assert_eq!((f.nrows(), f.ncols()), (3, 2));
        assert_eq!(f[(2, 1)], 21.0);
        assert_eq!(to_nalgebra(f.as_ref()), m);
    }

    #[test]
    fn dare_and_dlyap_match_the_faer_entry_points() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        let sol = dare(&a, &b, &q, &r, None, &DareOptions::default()).unwrap();
        let reference = crate::dare(
            to_faer(&a).as_ref(),
            to_faer(&b).as_ref(),
            to_faer(&q).as_ref(),
            to_faer(&r).as_ref(),
            None,
            &DareOptions::default(),
        )
        .unwrap();
        assert_eq!(sol.x, to_nalgebra(reference.x.as_ref()));
        assert_eq!(lqr_gain(&a, &b, &q, &r).unwrap(), sol.gain);
        // X = Q + A'XA - A'XB (B'XB + R)^-1 B'XA, checked in nalgebra arithmetic.
        let x = &sol.x;
        let at = a.transpose();
        let bxb = (b.transpose() * x * &b + &r).try_inverse().unwrap();
        let res = &q + &at * x * &a - &at * x * &b * bxb * b.transpose() * x * &a - x;
        assert!(res.norm() < 1e-10 * x.norm());

        let stable = &a * 0.5;
        let p = dlyap(&stable, &q).unwrap();
        assert!((&stable * &p * stable.transpose() + &q - &p).norm() < 1e-12 * p.norm());
        let o = dlyap_obs(&stable, &q).unwrap();
        assert!((stable.transpose() * &o * &stable + &q - &o).norm() < 1e-12 * o.norm());
    }

    #[test]
    fn errors_pass_through() {
        let a = DMatrix::identity(2, 2);
        let b = DMatrix::zeros(3, 1);
        let err = dare(&a, &b, &a, &DMatrix::identity(1, 1), None, &DareOptions::default());
        assert!(err.is_err());
    }
}
