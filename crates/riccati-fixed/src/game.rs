//! Lemma 1: the soft-constrained state-feedback game at level gamma, for fixed sizes.
//!
//! ```text
//! P      = dare(A, [B1 B2], Q, blkdiag(-gamma^2 I, R))   admissible iff P >= 0,
//!          gamma^2 I - B1'PB1 > 0 and the pair is stabilizing
//! [E; F] = -K = -Psi^-1 [B1 B2]'P A,   Psi = [B1 B2]'P[B1 B2] + blkdiag(-gamma^2 I, R)
//! Delta  = (gamma^2 I - B1'PB1)^-1 B1'P B0
//! M      = P + P B1 (gamma^2 I - B1'PB1)^-1 B1'P,     soft cost tr(B0' M B0)
//! ```

use crate::dare::{dare, DareOptions, DareSolution};
use crate::linalg::Lu;
use crate::{Error, Real, SMatrix};

/// Lemma 1's solution at one level: `D` adversary inputs (`B1`), `U` control inputs (`B2`),
/// `M = D + U`, `W` noise inputs (`B0`).
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct Lemma1<T, const N: usize, const D: usize, const U: usize, const M: usize, const W: usize> {
    /// The level gamma.
    pub gamma: T,
    /// `P`, the game Riccati solution.
    pub p: SMatrix<T, N, N>,
    /// Control gain `F` (`u = F x`), the last `U` rows of `-K`.
    pub f: SMatrix<T, U, N>,
    /// Adversary state gain `E` (`d = E x + Delta w`), the first `D` rows of `-K`.
    pub e: SMatrix<T, D, N>,
    /// Adversary noise gain `Delta = (gamma^2 I - B1'PB1)^-1 B1'P B0`.
    pub delta: SMatrix<T, D, W>,
    /// `M = P + P B1 (gamma^2 I - B1'PB1)^-1 B1'P`.
    pub m: SMatrix<T, N, N>,
    /// Soft cost `tr(B0' M B0)`.
    pub cost: T,
    /// The verified Riccati solve (residual, certificate, admissibility).
    pub dare: DareSolution<T, N, M>,
}

/// Lemma 1 on `(A, B0, B1, B2, Q, R)` at level `gamma`: the verified game DARE
/// `dare(A, [B1 B2], Q, blkdiag(-gamma^2 I, R))` with the first `D` inputs maximizing, then
/// `E`, `F`, `Delta`, `M` and the soft cost `tr(B0' M B0)`. `M` must equal `D + U` (checked at
/// compile time). Fails with [`Error::NotAdmissible`] or [`Error::NoStabilizingSolution`]
/// below the smallest admissible level.
///
/// ```
/// use riccati_fixed::{lemma1, SMatrix};
/// let one = SMatrix::<f64, 1, 1>::new(1.0);
/// // Large gamma: close to LQR (P -> golden ratio).
/// let l = lemma1::<f64, 1, 1, 1, 2, 1>(&one, &one, &one, &one, &one, &one, 1e4).unwrap();
/// assert!((l.p[(0, 0)] - 1.618).abs() < 1e-3);
/// assert!(lemma1::<f64, 1, 1, 1, 2, 1>(&one, &one, &one, &one, &one, &one, 0.5).is_err());
/// ```
#[allow(clippy::too_many_arguments)]
pub fn lemma1<T: Real, const N: usize, const D: usize, const U: usize, const M: usize, const W: usize>(
    a: &SMatrix<T, N, N>,
    b0: &SMatrix<T, N, W>,
    b1: &SMatrix<T, N, D>,
    b2: &SMatrix<T, N, U>,
    q: &SMatrix<T, N, N>,
    r: &SMatrix<T, U, U>,
    gamma: T,
) -> Result<Lemma1<T, N, D, U, M, W>, Error> {
    const { assert!(M == D + U, "M must be D + U") };
    if !(gamma.is_finite() && gamma > T::zero()) {
        return Err(Error::InvalidArgument {
            name: "gamma",
            reason: "must be finite and positive",
        });
    }
    crate::linalg::finite("B0", b0)?;
    let g2 = gamma * gamma;
    let b = SMatrix::<T, N, M>::from_fn(|i, j| if j < D { b1[(i, j)] } else { b2[(i, j - D)] });
    let rr = SMatrix::<T, M, M>::from_fn(|i, j| match (i < D, j < D) {
        (true, true) if i == j => -g2,
        (false, false) => r[(i - D, j - D)],
        _ => T::zero(),
    });
    let sol = dare(a, &b, q, &rr, None, &DareOptions::game(D))?;
    let p = sol.x;
    let e = SMatrix::<T, D, N>::from_fn(|i, j| -sol.gain[(i, j)]);
    let f = SMatrix::<T, U, N>::from_fn(|i, j| -sol.gain[(i + D, j)]);
    let pb1 = p * b1;
    let phi = SMatrix::<T, D, D>::identity() * g2 - b1.transpose() * pb1;
    // Admissibility made phi positive definite; a failure here means it is singular in rounding.
    let lu = Lu::new(phi).ok_or(Error::NoStabilizingSolution {
        reason: "gamma^2 I - B1'PB1 is singular",
        residual: sol.residual.to_f64(),
        spectral_radius: sol.spectral_radius.to_f64(),
    })?;
    let delta = lu.solve(&(pb1.transpose() * b0));
    let m = p + pb1 * lu.solve(&pb1.transpose());
    let cost = (b0.transpose() * m * b0).trace();
    Ok(Lemma1 {
        gamma,
        p,
        f,
        e,
        delta,
        m,
        cost,
        dare: sol,
    })
}
