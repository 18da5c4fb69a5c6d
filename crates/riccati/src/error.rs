//! The one error type of the crate.
//!
//! Contract violations (shapes, non-finite or non-symmetric data) and numerical outcomes that
//! leave no verified answer (no stabilizing solution, not admissible, no convergence) are all
//! variants of [`Error`]; each carries the figures that show what went wrong, so a caller can
//! report them without re-running anything.

use thiserror::Error as ThisError;

/// Everything that can stop a solve from returning a verified answer.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum Error {
    /// An argument has the wrong shape.
    #[error("argument `{name}` has shape {got}, expected {expected}")]
    ShapeMismatch {
        /// Name of the offending argument, as the user passed it.
        name: &'static str,
        /// The shape that was required, e.g. `"(3, 3)"` or `"square"`.
        expected: String,
        /// The shape that was given, e.g. `"(3, 2)"`.
        got: String,
    },
    /// An argument holds NaN or an infinity.
    #[error("argument `{name}` has a non-finite entry (NaN or infinity) at ({row}, {col})")]
    NotFinite {
        /// Name of the offending argument.
        name: &'static str,
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of the first non-finite entry.
        col: usize,
    },
    /// A matrix that must be symmetric is not, beyond the relative tolerance.
    #[error("argument `{name}` must be symmetric: ||M - M'||_F / ||M||_F = {asymmetry:.3e} exceeds {tol:.1e}")]
    NotSymmetric {
        /// Name of the offending argument.
        name: &'static str,
        /// Measured relative asymmetry `||M - M'||_F / ||M||_F`.
        asymmetry: f64,
        /// The tolerance it was checked against.
        tol: f64,
    },
    /// A scalar or option argument is out of its domain.
    #[error("argument `{name}` is invalid: {reason}")]
    InvalidArgument {
        /// Name of the offending argument.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A matrix that must be Schur stable is not, or its stability could not be certified
    /// (see [`crate::stability`]): no stationary solution is returned.
    #[error("`{name}` must be Schur stable, but its spectral radius is {spectral_radius:.10} ({detail})")]
    NotStable {
        /// Name of the matrix.
        name: &'static str,
        /// Measured spectral radius (of the balanced matrix).
        spectral_radius: f64,
        /// Why stability was refused: an eigenvalue on or outside the circle, or no certificate.
        detail: String,
    },
    /// No candidate passed verification: the equation has no stabilizing solution, or it is
    /// too ill-conditioned to be solved to the requested accuracy.
    #[error(
        "no stabilizing solution: {reason} (best candidate: relative residual {residual:.3e}, \
         closed-loop spectral radius {spectral_radius:.6})"
    )]
    NoStabilizingSolution {
        /// What the solvers reported, in words.
        reason: String,
        /// Relative residual of the best candidate (infinity if there was none).
        residual: f64,
        /// Closed-loop spectral radius of the best candidate (infinity if there was none).
        spectral_radius: f64,
    },
    /// The stabilizing solution exists but violates the game's saddle-point conditions.
    #[error(
        "solution is not admissible: {failed} (min eig(X) = {min_eig_x:.3e}, needs >= 0; \
         max eig of the maximizer block of R + B'XB = {max_eig_maximizer:.3e}, needs < 0; \
         the stabilizing solution itself was verified: relative residual {residual:.3e}, \
         closed-loop spectral radius {spectral_radius:.6})"
    )]
    NotAdmissible {
        /// Which inertia condition failed, in words.
        failed: String,
        /// Smallest eigenvalue of X.
        min_eig_x: f64,
        /// Largest eigenvalue of the maximizing player's block of `R + B'XB`.
        max_eig_maximizer: f64,
        /// Relative residual of the (verified, stabilizing) solution that failed the test.
        residual: f64,
        /// Closed-loop spectral radius of that solution.
        spectral_radius: f64,
    },
    /// Synthesis found no admissible gain at the requested level: neither the nominal
    /// (Kalman) start nor a continuation down from a feasible larger level reached it.
    #[error(
        "no admissible gain found at gamma = {gamma:.6e} (lowest level reached {lowest_gamma_reached:.6e} \
         after {attempts} attempts): {reason}"
    )]
    NoAdmissibleGain {
        /// The requested level.
        gamma: f64,
        /// The lowest level at which a gain was found (infinity if none was).
        lowest_gamma_reached: f64,
        /// Levels attempted.
        attempts: usize,
        /// The last failure, in words.
        reason: String,
    },
    /// An iteration hit its bound before meeting its tolerance.
    #[error("{what} did not converge in {iterations} iterations (last change {last_change:.3e})")]
    NotConverged {
        /// Which iteration.
        what: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Size of the last update, relative.
        last_change: f64,
    },
    /// A search over the level gamma hit its bound before its bracket closed.
    ///
    /// Same meaning as [`Error::NotConverged`], with the levels evaluated, in order, so a
    /// caller can see where the search went (e.g. levels shrinking towards 0 when every level
    /// is feasible, or growing without bound when none is).
    #[error(
        "{what} did not converge in {iterations} iterations (last change {last_change:.3e}; {} levels tried, last {:.6e})",
        history.len(),
        history.last().copied().unwrap_or(f64::NAN)
    )]
    SearchNotConverged {
        /// Which search.
        what: &'static str,
        /// Iterations (levels evaluated) performed.
        iterations: usize,
        /// Relative width of the last bracket, or the last level when no bracket was found.
        last_change: f64,
        /// Every level gamma evaluated, in order.
        history: Vec<f64>,
    },
    /// A figure computed from finite data is not finite: the data's scale exceeds the range
    /// of `f64` (e.g. entries near 1e300 whose products overflow).
    #[error("the {what} overflowed to {value} (the data's scale exceeds the range of f64)")]
    Overflow {
        /// Which figure.
        what: &'static str,
        /// The non-finite value obtained.
        value: f64,
    },
    /// A derivative was asked for where the map has none: a minimum over the level attained
    /// at the smallest admissible level (a kink), an infinite level, a zero slope.
    #[error("the {what} is not differentiable here: {reason}")]
    NotDifferentiable {
        /// Which map.
        what: &'static str,
        /// Why, with the figures.
        reason: String,
        /// The level at the point.
        gamma: f64,
    },
    /// The host asked to stop (see [`crate::interrupt`]): the solve was abandoned unfinished.
    #[error("interrupted")]
    Interrupted,
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, Error>;
