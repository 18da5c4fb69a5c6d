//! The central H-infinity gain of the full-control problem: a start that is admissible at every
//! level where any gain is, from one game Riccati equation of the transposed loop.
//!
//! The loop a gain `K = [L; N]` closes (module docs) maps `d` to `z = [Q0^1/2 x; output rows]`:
//!
//! ```text
//! x+ = (As + L C2) x + (B1s + L D21) d,     z1 = (Ao + N C2) x + (B1o + N D21) d
//! ```
//!
//! (`s`: state rows of `Abase`, `B1base`; `o`: output rows). `Y(K)` is admissible exactly when
//! this loop is stable with H-infinity norm below gamma (bounded real lemma), and a transfer
//! matrix and its transpose have the same norm. The transpose, with `u = L' xi + N' v1`, is
//!
//! ```text
//! xi+ = As' xi + [Q0^1/2  Ao'] v + C2' u,     eta = B1s' xi + [0  B1o'] v + D21' u
//! ```
//!
//! a full-information problem (the control sees the state and the part `v1` of the adversary
//! dual to the output rows) when `Q0 = 0`, and a state-feedback problem when there are no
//! output rows. Its game Riccati equation, maximizer `v` first,
//!
//! ```text
//! X = B1s B1s' + As X As' - (As X Bd + S)(Bd' X Bd + R)^-1 (Bd' X As' + S'),
//! Bd = [Q0^1/2  Ao'  C2'],   S = B1s [0  B1o  D21'],   R = Dd'Dd - blkdiag(gamma^2 I, 0),
//! Dd = [0  B1o'  D21'],      Psi = Bd' X Bd + R = [[Psi_vv, Psi_vu], [Psi_uv, Psi_uu]]
//! ```
//!
//! gives the central gains: `L' = -Psi_uu^-1 (Bd' X As' + S')_u`, `N' = -Psi_uu^-1 Psi_uv1` (full
//! information), or `L'` the control rows of the joint saddle gain `-Psi^-1 (Bd' X As' + S')`
//! (state feedback, as in Lemma 1). Nothing here is taken on trust: the gain is a start, and
//! the alternation accepts it only if `Y(K)` is admissible.

use super::FullControl;
use crate::check;
use crate::dare::{dare, DareOptions};
use crate::error::{Error, Result};
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Side};

impl FullControl {
    /// The central H-infinity full-control gain `K = [L; N]` at the problem's level (module
    /// docs of `central`): admissible wherever the transposed game has a stabilizing solution
    /// with `Psi_uu > 0`, which holds at every level above the smallest feasible one.
    ///
    /// Fails with the Riccati error when that equation has no stabilizing solution (the level
    /// is then infeasible, or too close to the smallest feasible one to resolve), and with
    /// [`Error::InvalidArgument`] for a problem with both a constant weight `Q0 != 0` and
    /// output rows (the transposed problem is then neither of the two solved here).
    pub fn central_gain(&self) -> Result<Mat<f64>> {
        let (nx, p, ny) = (self.nx, self.rows(), self.ny());
        let (no, nd) = (p - nx, self.b1.ncols());
        let q0_half = psd_factor(self.q0.as_ref())?;
        let r0 = q0_half.ncols();
        if r0 > 0 && no > 0 {
            return Err(Error::InvalidArgument {
                name: "Q0",
                reason: "the central gain needs Q0 = 0 or no output rows".into(),
            });
        }
        let a = self.a.as_ref();
        let b1 = self.b1.as_ref();
        let (a_s, a_o) = (a.subrows(0, nx), a.subrows(nx, no));
        let (b1_s, b1_o) = (b1.subrows(0, nx), b1.subrows(nx, no));
        let nv = r0 + no;
        let m = nv + ny;
        // Bd = [Q0^1/2, Ao', C2'] and Dd = [0, B1o', D21'], column blocks v0, v1, u.
        let bd = Mat::from_fn(nx, m, |i, j| {
            if j < r0 {
                q0_half[(i, j)]
            } else if j < nv {
                a_o[(j - r0, i)]
            } else {
                self.c2[(j - nv, i)]
            }
        });
        let dd = Mat::from_fn(nd, m, |i, j| {
            if j < r0 {
                0.0
            } else if j < nv {
                b1_o[(j - r0, i)]
            } else {
                self.d21[(j - nv, i)]
            }
        });
        let gamma2 = self.gamma2;
        let r = Mat::from_fn(m, m, |i, j| {
            let dtd: f64 = (0..nd).map(|k| dd[(k, i)] * dd[(k, j)]).sum();
            dtd - if i == j && i < nv { gamma2 } else { 0.0 }
        });
        let q = b1_s * b1_s.transpose();
        let s = b1_s * &dd;
        let sol = dare(
            a_s.transpose(),
            bd.as_ref(),
            q.as_ref(),
            r.as_ref(),
            Some(s.as_ref()),
            &central_dare_options(),
        )?;
        let x = &sol.x;
        let psi = check::symmetrize((bd.transpose() * x * &bd + &r).as_ref());
        let rhs = bd.transpose() * x * a_s.transpose() + s.transpose();
        let lt = if no == 0 {
            // State feedback: the control rows of the joint saddle gain `-Psi^-1 rhs`.
            let joint = psi.partial_piv_lu().solve(&rhs);
            -joint.as_ref().subrows(nv, ny).to_owned()
        } else {
            // Full information: the control's best reply to `(xi, v1)`.
            let psi_uu = psi.as_ref().submatrix(nv, nv, ny, ny);
            let llt = psi_uu
                .llt(Side::Lower)
                .map_err(|_| no_central("the control block Psi_uu of the transposed game is not positive definite"))?;
            let rhs_u = rhs.as_ref().subrows(nv, ny);
            let psi_uv = psi.as_ref().submatrix(nv, r0, ny, no);
            let l_t = -llt.solve(rhs_u);
            let n_t = -llt.solve(psi_uv);
            let mut k = Mat::<f64>::zeros(p, ny);
            k.as_mut().subrows_mut(0, nx).copy_from(l_t.transpose());
            k.as_mut().subrows_mut(nx, no).copy_from(n_t.transpose());
            return finite_gain(k);
        };
        finite_gain(lt.transpose().to_owned())
    }
}

/// The transposed game's Riccati settings: residual `1e-4` instead of `1e-8`. Its solution is
/// never returned, only the gain built from it, and that gain is accepted by the alternation
/// only after `Y(K)` passed the full check at the default tolerance; near the smallest feasible
/// level `X` grows ill-conditioned (residual `4e-8` at `1.6e-5` above the integrator's
/// `gamma_inf`), and the default tolerance refused starts that pass that check.
fn central_dare_options() -> DareOptions {
    DareOptions {
        residual_tol: 1e-4,
        ..DareOptions::default()
    }
}

/// A factor `F` (`n x r`) with `F F' = Q0`, from the eigendecomposition, dropping the null space
/// (`r = 0` for `Q0 = 0`).
fn psd_factor(q0: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let n = q0.nrows();
    let scale = q0.norm_max();
    if scale == 0.0 {
        return Ok(Mat::zeros(n, 0));
    }
    let evd = q0.self_adjoint_eigen(Side::Lower).map_err(|_| Error::NotConverged {
        what: "symmetric eigendecomposition of Q0",
        iterations: 0,
        last_change: f64::NAN,
    })?;
    let (u, s) = (evd.U(), evd.S());
    let keep: Vec<usize> = (0..n).filter(|&i| s[i] > 1e3 * f64::EPSILON * scale).collect();
    Ok(Mat::from_fn(n, keep.len(), |i, j| u[(i, keep[j])] * s[keep[j]].sqrt()))
}

fn finite_gain(k: Mat<f64>) -> Result<Mat<f64>> {
    if check::all_finite(k.as_ref()) {
        Ok(k)
    } else {
        Err(no_central("the central gain is not finite"))
    }
}

/// A numerical failure of the central construction (retryable at another level).
fn no_central(reason: &str) -> Error {
    Error::NoStabilizingSolution {
        reason: reason.into(),
        residual: f64::INFINITY,
        spectral_radius: f64::INFINITY,
    }
}
