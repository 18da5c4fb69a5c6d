//! Structure-preserving doubling (SDA) for the generalized DARE.
//!
//! With `R` invertible, the cross term is removed by
//! `Abar = A - B R^-1 S'`, `Qbar = Q - S R^-1 S'`, `G = B R^-1 B'`, which turns the equation
//! into `X = Qbar + Abar' X (I + G X)^-1 Abar`. Doubling then iterates (Chu, Fan, Lin 2005)
//!
//! ```text
//! W_k     = I + G_k H_k
//! A_{k+1} = A_k W_k^-1 A_k
//! G_{k+1} = G_k + A_k W_k^-1 G_k A_k'
//! H_{k+1} = H_k + A_k' H_k W_k^-1 A_k
//! ```
//!
//! from `(A_0, G_0, H_0) = (Abar, G, Qbar)`; `H_k -> X` quadratically, with the error shrinking
//! like `rho(A - B K)^(2^k)`. Nothing here requires `R` or `G` to be definite, so H-infinity
//! games (`R = blkdiag(-gamma^2 I, R_u)`) go through the same loop; what can fail is a
//! singular `W_k` or a pencil with eigenvalues on the unit circle, which shows up as
//! non-finite iterates or no convergence. The caller verifies whatever comes out.

use crate::check;
use faer::prelude::*;
use faer::{Mat, MatRef};

/// Steps without a new smallest change after which doubling is declared stagnant.
const STAGNATION_LIMIT: usize = 8;

/// Why doubling produced no candidate.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum SdaFailure {
    /// `R` is singular or too ill-conditioned to invert for the transformation.
    SingularR,
    /// An iterate became non-finite (singular `I + G_k H_k`).
    Breakdown { iteration: usize },
    /// The iterates stopped changing too slowly.
    NoConvergence { iterations: usize, last_change: f64 },
}

impl std::fmt::Display for SdaFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::SingularR => write!(f, "doubling needs R invertible and R is (nearly) singular"),
            Self::Breakdown { iteration } => {
                write!(f, "doubling broke down at iteration {iteration} (singular I + G H)")
            }
            Self::NoConvergence { iterations, last_change } => write!(
                f,
                "doubling did not converge in {iterations} iterations (last relative change {last_change:.3e})"
            ),
        }
    }
}

/// Solve the DARE by doubling; returns the unverified `X` and the iteration count.
pub(crate) fn dare_sda(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    max_iter: usize,
) -> Result<(Mat<f64>, usize), SdaFailure> {
    let (mut ak, mut gk, mut hk) = initial_triple(a, b, q, r, s)?;
    let n = a.nrows();
    let eye = Mat::<f64>::identity(n, n);
    let mut last_change = f64::INFINITY;
    let (mut best, mut since_best) = (f64::INFINITY, 0);
    for k in 1..=max_iter {
        let w = &eye + &gk * &hk;
        let lu = w.partial_piv_lu();
        // W^-1 [A_k  G_k] in one solve.
        let wa = lu.solve(&ak);
        let wg = lu.solve(&gk);
        let h_next = &hk + ak.transpose() * (&hk * &wa);
        let g_next = &gk + &ak * &wg * ak.transpose();
        let a_next = &ak * &wa;
        if !(check::all_finite(h_next.as_ref()) && check::all_finite(g_next.as_ref())) {
            return Err(SdaFailure::Breakdown { iteration: k });
        }
        let h_next = check::symmetrize(h_next.as_ref());
        last_change = (&h_next - &hk).norm_l2() / h_next.norm_l2().max(f64::MIN_POSITIVE);
        hk = h_next;
        gk = check::symmetrize(g_next.as_ref());
        ak = a_next;
        if last_change <= 4.0 * f64::EPSILON || ak.norm_l2() == 0.0 {
            return Ok((hk, k));
        }
        // Doubling's error shrinks every step while it converges (quadratically, or by half a
        // step near the unit circle); iterates that stop improving mean eigenvalues on the
        // circle, so give up early and leave the verdict to the fallback.
        if last_change < best {
            (best, since_best) = (last_change, 0);
        } else {
            since_best += 1;
            if since_best >= STAGNATION_LIMIT {
                return Err(SdaFailure::NoConvergence { iterations: k, last_change });
            }
        }
    }
    Err(SdaFailure::NoConvergence { iterations: max_iter, last_change })
}

/// `(Abar, G, Qbar)`: the cross term and `R` folded into the doubling's starting triple.
fn initial_triple(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
) -> Result<(Mat<f64>, Mat<f64>, Mat<f64>), SdaFailure> {
    let m = r.nrows();
    // Column-pivoted QR gives a usable rank test where an LU would just divide by tiny pivots.
    let qr = r.col_piv_qr();
    let rdiag = qr.R();
    let big = rdiag[(0, 0)].abs();
    let small = rdiag[(m - 1, m - 1)].abs();
    if !(small > 1e-12 * big) {
        return Err(SdaFailure::SingularR);
    }
    let rinv_bt = qr.solve(b.transpose());
    let rinv_st = qr.solve(s.transpose());
    let abar = a - b * &rinv_st;
    let qbar = check::symmetrize((q - s * &rinv_st).as_ref());
    let g = check::symmetrize((b * &rinv_bt).as_ref());
    Ok((abar, g, qbar))
}
