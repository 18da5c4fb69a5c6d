//! Lemma 1: soft-constrained robust state feedback at level gamma.
//!
//! ```text
//! P     = dare(A, [B1 B2], Q, blkdiag(-gamma^2 I, R))   admissible iff P >= 0,
//!         gamma^2 I - B1'PB1 > 0 and the pair is stabilizing
//! Psi   = [B1 B2]'P[B1 B2] + blkdiag(-gamma^2 I, R)
//! [E; F] = -Psi^-1 [B1 B2]'P A          (minus sign; the paper's appendix drops it)
//! Delta = (gamma^2 I - B1'PB1)^-1 B1'P B0
//! M     = P + P B1 (gamma^2 I - B1'PB1)^-1 B1'P,     soft cost tr(M B0 B0')
//! ```
//!
//! The controller is `u = F x`; the worst-case adversary is `d = E x + Delta w`.

use crate::bisection::{self, Bracket};
use crate::check;
use crate::controller::{blkdiag, hstack};
use crate::dare::{dare, DareOptions, DareSolution};
use crate::error::{Error, Result};
use crate::plant::Plant;
use faer::prelude::*;
use faer::{Mat, MatRef};

/// Lemma 1's solution at one level.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Lemma1 {
    /// The level gamma.
    pub gamma: f64,
    /// `P`, the game Riccati solution.
    pub p: Mat<f64>,
    /// Control gain `F` (`u = F x`).
    pub f: Mat<f64>,
    /// Adversary state gain `E` (`d = E x + Delta w`).
    pub e: Mat<f64>,
    /// Adversary noise gain `Delta`.
    pub delta: Mat<f64>,
    /// `M = P + P B1 (gamma^2 I - B1'PB1)^-1 B1'P`.
    pub m: Mat<f64>,
    /// `Psi = [B1 B2]'P[B1 B2] + blkdiag(-gamma^2 I, R)`.
    pub psi: Mat<f64>,
    /// Soft cost `tr(M B0 B0')`.
    pub cost: f64,
    /// Diagnostics of the Riccati solve.
    pub dare: DareSolution,
}

/// The paper assumes `C1'D12 = 0` (no cross weight); synthesis refuses plants without it.
pub(crate) fn require_no_cross_weight(plant: &Plant) -> Result<()> {
    let s = plant.s();
    let scale = plant.c1.norm_l2() * plant.d12.norm_l2();
    if s.norm_l2() > 1e-12 * scale.max(f64::MIN_POSITIVE) {
        return Err(Error::InvalidArgument {
            name: "D12",
            reason: format!(
                "synthesis needs C1'D12 = 0 (no cross weight); ||C1'D12||_F = {:.3e}",
                s.norm_l2()
            ),
        });
    }
    Ok(())
}

/// Lemma 1 on the plant's `(A, B0, B1, B2, Q = C1'C1, R = D12'D12)` at level `gamma`.
///
/// Fails with [`Error::NotAdmissible`] or [`Error::NoStabilizingSolution`] when gamma is
/// below the smallest admissible level (see [`gamma_min_state_feedback`]).
pub fn lemma1(plant: &Plant, gamma: f64) -> Result<Lemma1> {
    check::positive("gamma", gamma)?;
    require_no_cross_weight(plant)?;
    let (nd, g2) = (plant.nd(), gamma * gamma);
    let b = hstack(plant.b1.as_ref(), plant.b2.as_ref());
    let r = blkdiag((Mat::<f64>::identity(nd, nd) * Scale(-g2)).as_ref(), plant.r().as_ref());
    let sol = dare(
        plant.a.as_ref(),
        b.as_ref(),
        plant.q().as_ref(),
        r.as_ref(),
        None,
        &DareOptions::game(nd),
    )?;
    let p = sol.x.clone();
    let psi = b.transpose() * &p * &b + &r;
    // dare's gain K = Psi^-1 [B1 B2]'PA, so [E; F] = -K.
    let e = -sol.gain.as_ref().subrows(0, nd);
    let f = -sol.gain.as_ref().subrows(nd, plant.nu());
    let (delta, m) = adversary_terms(p.as_ref(), plant.b1.as_ref(), plant.b0.as_ref(), g2);
    let cost = (plant.b0.transpose() * &m * &plant.b0).diagonal().column_vector().sum();
    Ok(Lemma1 {
        gamma,
        p,
        f,
        e,
        delta,
        m,
        psi,
        cost,
        dare: sol,
    })
}

/// `Delta = (g2 I - B1'PB1)^-1 B1'P B0` and `M = P + P B1 (g2 I - B1'PB1)^-1 B1'P`.
fn adversary_terms(p: MatRef<'_, f64>, b1: MatRef<'_, f64>, b0: MatRef<'_, f64>, g2: f64) -> (Mat<f64>, Mat<f64>) {
    let nd = b1.ncols();
    let phi = Mat::<f64>::identity(nd, nd) * Scale(g2) - b1.transpose() * p * b1;
    let lu = phi.partial_piv_lu();
    let b1p = b1.transpose() * p;
    let delta = lu.solve(&(&b1p * b0));
    let m = p + b1p.transpose() * lu.solve(&b1p);
    (delta, m)
}

/// The smallest admissible level of Lemma 1, by bisection (feasibility is monotone in gamma).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct GammaMin {
    /// Smallest admissible level found (the bracket's upper end, admissible).
    pub gamma: f64,
    /// The bracket and its history.
    pub bracket: Bracket,
}

/// Smallest gamma at which [`lemma1`] is admissible, to relative tolerance `rel_tol`.
pub fn gamma_min_state_feedback(plant: &Plant, rel_tol: f64) -> Result<GammaMin> {
    check::positive("rel_tol", rel_tol)?;
    require_no_cross_weight(plant)?;
    let bracket = bisection::smallest_feasible(
        0.0,
        1.0,
        |g| lemma1(plant, g).is_ok(),
        rel_tol,
        bisection::DEFAULT_MAX_ITER,
    )?;
    Ok(GammaMin {
        gamma: bracket.hi,
        bracket,
    })
}
