//! The error type: the dynamic crate's variants that can occur for fixed sizes, with `&'static
//! str` in place of `String` so that no variant allocates. Shapes are checked by the type system,
//! so there is no `ShapeMismatch`.

use core::fmt;

/// Everything that can stop a fixed-size solve from returning a verified answer. Figures are
/// widened to `f64` whatever the working precision.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// An argument holds NaN or an infinity.
    NotFinite {
        /// Name of the argument.
        name: &'static str,
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of the first non-finite entry.
        col: usize,
    },
    /// A matrix that must be symmetric is not: `||M - M'||_F / ||M||_F > tol`.
    NotSymmetric {
        /// Name of the argument.
        name: &'static str,
        /// Measured relative asymmetry.
        asymmetry: f64,
        /// Tolerance it was checked against.
        tol: f64,
    },
    /// A scalar or option argument is out of its domain.
    InvalidArgument {
        /// Name of the argument.
        name: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A matrix that must be Schur stable has no stability certificate.
    NotStable {
        /// Name of the matrix.
        name: &'static str,
        /// Upper estimate of its spectral radius, `||M^(2^k)||_F^(1/2^k)` from the doubling.
        spectral_radius: f64,
        /// Why stability was refused.
        detail: &'static str,
    },
    /// No candidate passed verification.
    NoStabilizingSolution {
        /// What failed, in words.
        reason: &'static str,
        /// Relative residual of the candidate (infinity if there was none).
        residual: f64,
        /// Upper estimate of its closed-loop spectral radius (infinity if none).
        spectral_radius: f64,
    },
    /// The stabilizing solution violates the game's saddle-point conditions.
    NotAdmissible {
        /// Which condition failed.
        failed: &'static str,
        /// Smallest eigenvalue of `X` (data units).
        min_eig_x: f64,
        /// Largest eigenvalue of the maximizer's block of `R + B'XB` (data units).
        max_eig_maximizer: f64,
        /// Relative residual of the verified solution.
        residual: f64,
        /// Its certified spectral radius bound.
        spectral_radius: f64,
    },
    /// An iteration hit its bound before meeting its tolerance.
    NotConverged {
        /// Which iteration.
        what: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Size of the last update, relative.
        last_change: f64,
    },
    /// A figure computed from finite data overflowed.
    Overflow {
        /// Which figure.
        what: &'static str,
        /// The value obtained.
        value: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotFinite { name, row, col } => {
                write!(f, "argument `{name}` has a non-finite entry (NaN or infinity) at ({row}, {col})")
            }
            Self::NotSymmetric { name, asymmetry, tol } => write!(
                f,
                "argument `{name}` must be symmetric: ||M - M'||_F / ||M||_F = {asymmetry:.3e} exceeds {tol:.1e}"
            ),
            Self::InvalidArgument { name, reason } => write!(f, "argument `{name}` is invalid: {reason}"),
            Self::NotStable {
                name,
                spectral_radius,
                detail,
            } => write!(
                f,
                "`{name}` must be Schur stable, but has no certificate (spectral radius estimate {spectral_radius:.10}; {detail})"
            ),
            Self::NoStabilizingSolution {
                reason,
                residual,
                spectral_radius,
            } => write!(
                f,
                "no stabilizing solution: {reason} (candidate: relative residual {residual:.3e}, \
                 closed-loop spectral radius estimate {spectral_radius:.6})"
            ),
            Self::NotAdmissible {
                failed,
                min_eig_x,
                max_eig_maximizer,
                residual,
                spectral_radius,
            } => write!(
                f,
                "solution is not admissible: {failed} (min eig(X) = {min_eig_x:.3e}, needs >= 0; max eig of the \
                 maximizer block of R + B'XB = {max_eig_maximizer:.3e}, needs < 0; relative residual \
                 {residual:.3e}, closed-loop spectral radius <= {spectral_radius:.6})"
            ),
            Self::NotConverged {
                what,
                iterations,
                last_change,
            } => write!(
                f,
                "{what} did not converge in {iterations} iterations (last change {last_change:.3e})"
            ),
            Self::Overflow { what, value } => {
                write!(f, "the {what} overflowed to {value} (the data's scale exceeds the working precision)")
            }
        }
    }
}

impl core::error::Error for Error {}
