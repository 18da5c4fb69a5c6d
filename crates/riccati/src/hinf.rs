//! Discrete-time H-infinity output-feedback synthesis: the central controller at a level gamma
//! and the gamma-iteration to the near-optimal level.
//!
//! The plant is in standard form,
//!
//! ```text
//! x+ = A x  + B1 w  + B2 u
//! z  = C1 x + D11 w + D12 u          D12 full column rank, D21 full row rank
//! y  = C2 x + D21 w + D22 u
//! ```
//!
//! and a controller `K` is admissible at `gamma` when the closed loop is stable and
//! `||T_zw||_inf < gamma`.
//!
//! # The central controller (Green & Limebeer's two-step construction, as in SLICOT SB10DD)
//!
//! **Step 1, full information (X-Riccati).** With `B = [B1 B2]`, `D1 = [D11 D12]`,
//! `X` is the stabilizing solution of
//!
//! ```text
//! X = C1'C1 + A'XA - (A'XB + C1'D1) H^-1 (B'XA + D1'C1),   H = D1'D1 - blkdiag(gamma^2 I, 0) + B'XB
//! ```
//!
//! with `F = [F1; F2] = -H^-1 (B'XA + D1'C1)`. Completing the square along any trajectory gives
//!
//! ```text
//! |z|^2 - gamma^2 |w|^2 + x+'X x+ - x'X x = |U (u - F2 x) + U'^-1 H21 Delta^-1 r|^2 - |r|^2,
//! r = Delta (w - F1 x),   U'U = R3 = H22,   Delta'Delta = -nabla,   nabla = H11 - H12 R3^-1 H21
//! ```
//!
//! so the admissibility conditions of step 1 are `X >= 0`, `R3 > 0` and `nabla < 0`, and `K` is
//! admissible for the plant iff it is admissible at level 1 for the *transformed* problem from
//! `r` to `e = U (u - F2 x) + U'^-1 H21 Delta^-1 r`:
//!
//! ```text
//! At = A + B1 F1,  Bt = B1 Delta^-1,  C1t = -U F2,  D11t = U'^-1 H21 Delta^-1,  D12t = U,
//! C2t = C2 + D21 F1,  D21t = D21 Delta^-1
//! ```
//!
//! **Step 2, output estimation (Z-Riccati).** `D12t = U` is invertible, so an observer
//! `xh+ = At xh + B2 u + L (y - C2t xh)` with the a-posteriori output `u = F2 xh + U^-1 N (y - C2t xh)`
//! leaves the error `eps = x - xh` with dynamics independent of `u`:
//!
//! ```text
//! eps+ = (At - L C2t) eps + (Bt - L D21t) r,    e = (C1t + N C2t) eps + (D11t + N D21t) r
//! ```
//!
//! Its transpose is a full-information problem in the gains `(L', N')`, solved like step 1 at
//! level 1: `Z` is the stabilizing solution of
//!
//! ```text
//! Z = Bt Bt' + At Z At' - (At Z Ct' + Bt Dt') Hd^-1 (Ct Z At' + Dt Bt'),
//! Ct = [C1t; C2t],  Dt = [D11t; D21t],  Hd = Dt Dt' - blkdiag(I, 0) + Ct Z Ct'
//! ```
//!
//! with `Fd = [Fd1; Fd2] = -Hd^-1 (Ct Z At' + Dt Bt')`; the conditions are `Z >= 0`, `Rd3 = Hd22 > 0`
//! and `nabla_d = Hd11 - Hd12 Rd3^-1 Hd21 < 0`. These replace the continuous-time coupling
//! condition `rho(XY) < gamma^2`: the second equation is solved for the transformed plant, so
//! the coupling is built in. The central gains are `L = -(Fd2 + Rd3^-1 Hd21 Fd1)'`,
//! `N = -(Rd3^-1 Hd21)'`, and with `M = U^-1 N` the controller (for `D22 = 0`) is
//!
//! ```text
//! Dk = M,   Ck = F2 - M C2t,   Ak = At + B2 Ck - L C2t,   Bk = L + B2 M
//! ```
//!
//! **D22 (loop shifting).** The controller above reads `y - D22 u`; absorbing that, with
//! `W = (I + Dk D22)^-1`: `Ak - Bk D22 W Ck`, `Bk (I - D22 W Dk)`, `W Ck`, `W Dk`.
//!
//! Every controller returned has been verified: the closed loop is Schur stable and the bounded
//! real lemma holds at `gamma` (the game Riccati equation of [`crate::soft_cost`] has an
//! admissible stabilizing solution), and its H-infinity norm is measured by [`crate::hinf_norm`].

use crate::bisection::{self, Bracket};
use crate::check;
use crate::controller::{blkdiag, block2x2, hstack, vstack, ClosedLoop, Controller};
use crate::dare::{dare, DareOptions};
use crate::error::{Error, Result};
use crate::eval;
use crate::plant::Plant;
use crate::stability;
use faer::prelude::*;
use faer::{Mat, MatRef, Side};

/// Largest relative residual accepted for the X- and Z-Riccati equations.
///
/// Near the optimal level the Z-equation's `Hd` becomes nearly singular (condition number
/// `~1e11` on the SB10DD example at its documented gamma, where any solver's residual, scipy's
/// included, is `~2e-8`), so the default `1e-8` of [`dare`] would refuse admissible levels. The
/// Riccati solutions are intermediate: the returned controller is certified on its own by the
/// closed-loop bounded real lemma, whose equation keeps the default tolerance.
const INNER_RESIDUAL_TOL: f64 = 1e-6;

/// Relative singular-value threshold of the rank conditions on `D12` and `D21` (SB10DD's default).
const RANK_TOL: f64 = 1e3 * f64::EPSILON;

/// Which inputs of a [`Plant`] form the H-infinity disturbance `w` of the standard form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Disturbance {
    /// `w = d`, the adversary (`B1 <- B1`, `D21 <- D21`): the norm minimized is the one
    /// [`crate::hinf_norm`] measures on [`crate::closed_loop`].
    Adversary,
    /// `w = [w; d]`, noise and adversary stacked (`B1 <- [B0 B1]`, `D21 <- [D20 D21]`): for
    /// plants whose `D21` alone is not of full row rank.
    NoiseAndAdversary,
}

/// A standard-form generalized plant `(A, B1, B2, C1, C2, D11, D12, D21, D22)` (module docs give
/// the equations), validated: shapes, finiteness, `D12` full column rank, `D21` full row rank.
#[derive(Debug, Clone)]
pub struct GeneralizedPlant {
    /// State matrix, `nx x nx`.
    pub a: Mat<f64>,
    /// Disturbance input, `nx x nw`.
    pub b1: Mat<f64>,
    /// Control input, `nx x nu`.
    pub b2: Mat<f64>,
    /// Performance output, `nz x nx`.
    pub c1: Mat<f64>,
    /// Measurement, `ny x nx`.
    pub c2: Mat<f64>,
    /// Disturbance to performance, `nz x nw`.
    pub d11: Mat<f64>,
    /// Control to performance, `nz x nu`, full column rank.
    pub d12: Mat<f64>,
    /// Disturbance to measurement, `ny x nw`, full row rank.
    pub d21: Mat<f64>,
    /// Control to measurement, `ny x nu`.
    pub d22: Mat<f64>,
}

impl GeneralizedPlant {
    /// The plant `x+ = A x + B1 w + B2 u`, `z = C1 x + D11 w + D12 u`, `y = C2 x + D21 w + D22 u`.
    ///
    /// Fails with [`Error::ShapeMismatch`], [`Error::NotFinite`], or [`Error::InvalidArgument`]
    /// naming `D12` / `D21` when a rank condition fails.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        a: MatRef<'_, f64>,
        b1: MatRef<'_, f64>,
        b2: MatRef<'_, f64>,
        c1: MatRef<'_, f64>,
        c2: MatRef<'_, f64>,
        d11: MatRef<'_, f64>,
        d12: MatRef<'_, f64>,
        d21: MatRef<'_, f64>,
        d22: MatRef<'_, f64>,
    ) -> Result<Self> {
        let nx = check::square("A", a)?;
        let (nw, nu, nz, ny) = (b1.ncols(), b2.ncols(), c1.nrows(), c2.nrows());
        for (name, k) in [("B1", nw), ("B2", nu), ("C1", nz), ("C2", ny)] {
            if k == 0 {
                return Err(Error::ShapeMismatch {
                    name,
                    expected: "at least one column/row".into(),
                    got: "0".into(),
                });
            }
        }
        let expected = [
            ("B1", b1, nx, nw),
            ("B2", b2, nx, nu),
            ("C1", c1, nz, nx),
            ("C2", c2, ny, nx),
            ("D11", d11, nz, nw),
            ("D12", d12, nz, nu),
            ("D21", d21, ny, nw),
            ("D22", d22, ny, nu),
        ];
        check::finite("A", a)?;
        for (name, m, r, c) in expected {
            check::shape(name, m, r, c)?;
            check::finite(name, m)?;
        }
        full_rank("D12", d12, "column")?;
        full_rank("D21", d21.transpose(), "row")?;
        Ok(Self {
            a: a.to_owned(),
            b1: b1.to_owned(),
            b2: b2.to_owned(),
            c1: c1.to_owned(),
            c2: c2.to_owned(),
            d11: d11.to_owned(),
            d12: d12.to_owned(),
            d21: d21.to_owned(),
            d22: d22.to_owned(),
        })
    }

    /// The standard form of a [`Plant`] (`D11 = 0`, `D22 = 0`) with the disturbance chosen by
    /// `disturbance`; the rank conditions are checked as in [`GeneralizedPlant::new`].
    pub fn from_plant(plant: &Plant, disturbance: Disturbance) -> Result<Self> {
        let (b1, d21) = match disturbance {
            Disturbance::Adversary => (plant.b1.clone(), plant.d21.clone()),
            Disturbance::NoiseAndAdversary => (
                hstack(plant.b0.as_ref(), plant.b1.as_ref()),
                hstack(plant.d20.as_ref(), plant.d21.as_ref()),
            ),
        };
        let (nz, ny, nw, nu) = (plant.nz(), plant.ny(), b1.ncols(), plant.nu());
        Self::new(
            plant.a.as_ref(),
            b1.as_ref(),
            plant.b2.as_ref(),
            plant.c1.as_ref(),
            plant.c2.as_ref(),
            Mat::<f64>::zeros(nz, nw).as_ref(),
            plant.d12.as_ref(),
            d21.as_ref(),
            Mat::<f64>::zeros(ny, nu).as_ref(),
        )
    }

    /// State dimension.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }
    /// Disturbance dimension.
    pub fn nw(&self) -> usize {
        self.b1.ncols()
    }
    /// Control dimension.
    pub fn nu(&self) -> usize {
        self.b2.ncols()
    }
    /// Performance-output dimension.
    pub fn nz(&self) -> usize {
        self.c1.nrows()
    }
    /// Measurement dimension.
    pub fn ny(&self) -> usize {
        self.c2.nrows()
    }
}

/// `m` (`r x c`, `r >= c`) has full column rank: smallest singular value above
/// [`RANK_TOL`] times the largest.
fn full_rank(name: &'static str, m: MatRef<'_, f64>, what: &str) -> Result<()> {
    let (r, c) = (m.nrows(), m.ncols());
    let fail = |detail: String| Error::InvalidArgument {
        name,
        reason: format!("must have full {what} rank: {detail}"),
    };
    if r < c {
        return Err(fail(format!(
            "it has more {what}s ({c}) than the other dimension ({r})"
        )));
    }
    let sv = m.singular_values().map_err(|_| Error::NotConverged {
        what: "singular value decomposition (rank check)",
        iterations: 0,
        last_change: f64::NAN,
    })?;
    let hi = sv.iter().copied().fold(0.0, f64::max);
    let lo = sv.iter().copied().fold(f64::INFINITY, f64::min);
    if !(hi > 0.0 && lo > RANK_TOL * hi) {
        return Err(fail(format!("singular values range from {lo:.3e} to {hi:.3e}")));
    }
    Ok(())
}

/// A verified central H-infinity controller at a level gamma.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct HinfController {
    /// The central controller `(Ak, Bk, Ck, Dk)` from `y` to `u`, of order `nx`.
    pub controller: Controller,
    /// The level it was designed for.
    pub gamma: f64,
    /// The closed loop's H-infinity norm from `w` to `z` (upper end of a bisection bracket of
    /// relative width [`bisection::DEFAULT_REL_TOL`]); below `gamma`.
    pub closed_loop_norm: f64,
    /// Spectral radius of the closed loop, below one.
    pub spectral_radius: f64,
    /// The X-Riccati solution (control), `>= 0`.
    pub x: Mat<f64>,
    /// The Z-Riccati solution (estimation, for the transformed plant at level 1), `>= 0`;
    /// SB10DD's `Z` poses the same problem at level gamma and equals `gamma^2 z`.
    pub z: Mat<f64>,
}

/// The result of the gamma-iteration: a controller at a level within the tolerance of the
/// smallest admissible one.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct HinfSynthesis {
    /// The controller at `bracket.hi`.
    pub design: HinfController,
    /// The returned level, `bracket.hi`; `bracket.lo` was found infeasible (or is `0`).
    pub gamma: f64,
    /// The bisection bracket and every level tried.
    pub bracket: Bracket,
}

/// The closed loop `F_l(P, K)` from `w` to `z` of a generalized plant and a controller, returned
/// with the disturbance in the adversary slot (`b1`, `d1`) and no noise channel (`b0`, `d0`
/// have zero columns). With `V = (I - Dk D22)^-1` (well-posedness needs it to exist),
/// `u = V (Ck xk + Dk C2 x + Dk D21 w)`:
///
/// ```text
/// Acl = [[A + B2 V Dk C2, B2 V Ck], [Bk (C2 + D22 V Dk C2), Ak + Bk D22 V Ck]]
/// Bcl = [B1 + B2 V Dk D21; Bk (D21 + D22 V Dk D21)]
/// Ccl = [C1 + D12 V Dk C2, D12 V Ck],   Dcl = D11 + D12 V Dk D21
/// ```
pub fn hinf_closed_loop(plant: &GeneralizedPlant, k: &Controller) -> Result<ClosedLoop> {
    let (nu, ny, nx, nk) = (plant.nu(), plant.ny(), plant.nx(), k.order());
    if k.dk.nrows() != nu || k.dk.ncols() != ny {
        return Err(Error::ShapeMismatch {
            name: "controller",
            expected: format!("Dk of shape {}", check::shape_str(nu, ny)),
            got: check::shape_str(k.dk.nrows(), k.dk.ncols()),
        });
    }
    let v = invert(
        "I - Dk D22",
        (Mat::<f64>::identity(nu, nu) - &k.dk * &plant.d22).as_ref(),
    )?;
    let (vdk, vck) = (&v * &k.dk, &v * &k.ck);
    let (u_x, u_w) = (&vdk * &plant.c2, &vdk * &plant.d21);
    let a11 = &plant.a + &plant.b2 * &u_x;
    let a12 = &plant.b2 * &vck;
    let a21 = &k.bk * (&plant.c2 + &plant.d22 * &u_x);
    let a22 = &k.ak + &k.bk * &plant.d22 * &vck;
    let a = block2x2(a11.as_ref(), a12.as_ref(), a21.as_ref(), a22.as_ref());
    let b1 = vstack(
        (&plant.b1 + &plant.b2 * &u_w).as_ref(),
        (&k.bk * (&plant.d21 + &plant.d22 * &u_w)).as_ref(),
    );
    let c = hstack((&plant.c1 + &plant.d12 * &u_x).as_ref(), (&plant.d12 * &vck).as_ref());
    let d1 = &plant.d11 + &plant.d12 * &u_w;
    debug_assert_eq!(a.nrows(), nx + nk);
    Ok(ClosedLoop {
        b0: Mat::zeros(nx + nk, 0),
        d0: Mat::zeros(plant.nz(), 0),
        a,
        b1,
        c,
        d1,
    })
}

/// The central discrete H-infinity controller at `gamma` (module docs give the construction),
/// returned only after the closed loop is verified stable with H-infinity norm below `gamma`.
///
/// Errors: [`Error::InvalidArgument`] for a non-positive `gamma`; when `gamma` is too small,
/// [`Error::NoStabilizingSolution`] (a Riccati equation has no stabilizing solution; the reason
/// names it) or [`Error::NotAdmissible`] (a sign condition fails: `min_eig_x` is the smallest
/// eigenvalue of X or Z, `max_eig_maximizer` the largest of `nabla` or `nabla_d`); and
/// [`Error::NoAdmissibleGain`] if the assembled controller fails the final verification.
pub fn hinf_controller(plant: &GeneralizedPlant, gamma: f64) -> Result<HinfController> {
    let (design, spectral_radius, cl) = verified(plant, gamma)?;
    let norm = eval::hinf_norm(&cl, bisection::DEFAULT_REL_TOL)?;
    Ok(HinfController {
        controller: design.controller,
        gamma,
        closed_loop_norm: norm.norm,
        spectral_radius,
        x: design.x,
        z: design.z,
    })
}

/// The gamma-iteration: bisection on the admissibility of [`hinf_controller`] to relative
/// width `rel_tol`, returning the controller at the smallest admissible level found.
///
/// The bracket is grown from `1` by factors `2^(2^k)` ([`bisection::smallest_feasible`]), up
/// until a level is admissible, or down until one is not.
pub fn hinf_synthesis(plant: &GeneralizedPlant, rel_tol: f64) -> Result<HinfSynthesis> {
    check::positive("rel_tol", rel_tol)?;
    let bracket = bisection::smallest_feasible(
        0.0,
        1.0,
        |g| verified(plant, g).is_ok(),
        rel_tol,
        bisection::DEFAULT_MAX_ITER,
    )?;
    let design = hinf_controller(plant, bracket.hi)?;
    Ok(HinfSynthesis {
        gamma: bracket.hi,
        design,
        bracket,
    })
}

/// The central controller with its Riccati solutions, not yet verified.
struct Central {
    controller: Controller,
    x: Mat<f64>,
    z: Mat<f64>,
}

/// Build the central controller at `gamma` and verify it: stable closed loop, bounded real
/// lemma at `gamma`. Returns the design, the closed loop's spectral radius and the closed loop.
fn verified(plant: &GeneralizedPlant, gamma: f64) -> Result<(Central, f64, ClosedLoop)> {
    check::positive("gamma", gamma)?;
    let design = central(plant, gamma)?;
    let cl = hinf_closed_loop(plant, &design.controller)?;
    let refuse = |reason: String| Error::NoAdmissibleGain {
        gamma,
        lowest_gamma_reached: f64::INFINITY,
        attempts: 1,
        reason,
    };
    let rho = match stability::certify("closed loop", cl.a.as_ref()) {
        Ok(cert) => cert.spectral_radius,
        Err(e) => return Err(refuse(e.to_string())),
    };
    if let Err(e) = eval::soft_cost(&cl, gamma) {
        return Err(refuse(format!("closed-loop norm not verified below gamma: {e}")));
    }
    Ok((design, rho, cl))
}

/// The two steps of the module docs.
fn central(p: &GeneralizedPlant, gamma: f64) -> Result<Central> {
    let step1 = FullInformation::solve(
        "X-Riccati (control)",
        p.a.as_ref(),
        p.b1.as_ref(),
        p.b2.as_ref(),
        p.c1.as_ref(),
        p.d11.as_ref(),
        p.d12.as_ref(),
        gamma,
    )?;
    let (nw, nu, ny) = (p.nw(), p.nu(), p.ny());
    let f1 = step1.f.as_ref().subrows(0, nw);
    let f2 = step1.f.as_ref().subrows(nw, nu);
    let h21 = step1.h.as_ref().submatrix(nw, 0, nu, nw);
    // U'U = R3 and Delta'Delta = -nabla, from the lower Cholesky factors.
    let u = step1.r3_chol.transpose().to_owned();
    let delta_inv = check::upper_inverse(step1.neg_nabla_chol.as_ref());
    let at = &p.a + &p.b1 * f1;
    let bt = &p.b1 * &delta_inv;
    let c1t = -(&u * f2);
    let d11t = solve(u.transpose(), (h21 * &delta_inv).as_ref());
    let c2t = &p.c2 + &p.d21 * f1;
    let d21t = &p.d21 * &delta_inv;

    // Step 2 is the transpose of a full-information problem at level 1.
    let step2 = FullInformation::solve(
        "Z-Riccati (estimation)",
        at.transpose(),
        c1t.transpose(),
        c2t.transpose(),
        bt.transpose(),
        d11t.transpose(),
        d21t.transpose(),
        1.0,
    )?;
    let fd1 = step2.f.as_ref().subrows(0, nu);
    let fd2 = step2.f.as_ref().subrows(nu, ny);
    let hd21 = step2.h.as_ref().submatrix(nu, 0, ny, nu);
    let rd3_hd21 = solve_spd(step2.r3_chol.as_ref(), hd21);
    let l = -(fd2 + &rd3_hd21 * fd1).transpose().to_owned();
    let n = -rd3_hd21.transpose().to_owned();
    let m = solve(u.as_ref(), n.as_ref());

    let dk = m;
    let ck = f2 - &dk * &c2t;
    let ak = &at + &p.b2 * &ck - &l * &c2t;
    let bk = &l + &p.b2 * &dk;
    let controller = loop_shift(p, ak, bk, ck, dk)?;
    Ok(Central {
        controller,
        x: step1.x,
        z: step2.x,
    })
}

/// Absorb `D22`: the controller designed for `y0 = y - D22 u`, expressed in `y`.
fn loop_shift(p: &GeneralizedPlant, ak: Mat<f64>, bk: Mat<f64>, ck: Mat<f64>, dk: Mat<f64>) -> Result<Controller> {
    let (nu, ny) = (p.nu(), p.ny());
    if p.d22.norm_max() == 0.0 {
        return Controller::new(ak.as_ref(), bk.as_ref(), ck.as_ref(), dk.as_ref());
    }
    let w = invert("I + Dk D22", (Mat::<f64>::identity(nu, nu) + &dk * &p.d22).as_ref())?;
    let (wck, wdk) = (&w * &ck, &w * &dk);
    let ak = &ak - &bk * &p.d22 * &wck;
    let bk = &bk * (Mat::<f64>::identity(ny, ny) - &p.d22 * &wdk);
    Controller::new(ak.as_ref(), bk.as_ref(), wck.as_ref(), wdk.as_ref())
}

/// The full-information game of step 1 (and, transposed, of step 2) at level `gamma`:
/// the verified stabilizing `X`, the gain `F = -K`, `H = R + B'XB`, and the Cholesky factors of
/// `R3 = H22` and of `-nabla`, which certify the sign conditions.
struct FullInformation {
    x: Mat<f64>,
    f: Mat<f64>,
    h: Mat<f64>,
    r3_chol: Mat<f64>,
    neg_nabla_chol: Mat<f64>,
}

impl FullInformation {
    #[allow(clippy::too_many_arguments)]
    fn solve(
        which: &'static str,
        a: MatRef<'_, f64>,
        b1: MatRef<'_, f64>,
        b2: MatRef<'_, f64>,
        c1: MatRef<'_, f64>,
        d11: MatRef<'_, f64>,
        d12: MatRef<'_, f64>,
        gamma: f64,
    ) -> Result<Self> {
        let (m1, m2) = (b1.ncols(), b2.ncols());
        let b = hstack(b1, b2);
        let d1 = hstack(d11, d12);
        let q = check::symmetrize((c1.transpose() * c1).as_ref());
        let j = blkdiag(
            (Mat::<f64>::identity(m1, m1) * Scale(gamma * gamma)).as_ref(),
            Mat::<f64>::zeros(m2, m2).as_ref(),
        );
        let r = check::symmetrize((d1.transpose() * &d1 - j).as_ref());
        let s = c1.transpose() * &d1;
        // The game conditions are checked below (nabla < 0, not the stronger H11 < 0 of a
        // state-feedback game), so `dare` is asked only for the stabilizing solution. X and Z
        // are intermediate: the controller built from them is certified on its own closed loop
        // (`verified`), so the residual-robustness test of `dare` is not required of them (at
        // SB10DD's level Z's equation has condition ~1e11 and would fail it).
        let opts = DareOptions {
            residual_tol: INNER_RESIDUAL_TOL,
            residual_robustness: false,
            ..DareOptions::default()
        };
        let sol = dare(a, b.as_ref(), q.as_ref(), r.as_ref(), Some(s.as_ref()), &opts).map_err(|e| match e {
            Error::NoStabilizingSolution {
                reason,
                residual,
                spectral_radius,
            } => Error::NoStabilizingSolution {
                reason: format!("{which} at gamma = {gamma:.6e}: {reason}"),
                residual,
                spectral_radius,
            },
            other => other,
        })?;
        let h = check::symmetrize((b.transpose() * &sol.x * &b + &r).as_ref());
        let (min_eig_x, max_x) = check::eig_range(sol.x.as_ref())?;
        let h11 = h.as_ref().submatrix(0, 0, m1, m1);
        let h21 = h.as_ref().submatrix(m1, 0, m2, m1);
        let r3 = h.as_ref().submatrix(m1, m1, m2, m2);
        let r3_chol = check::symmetrize(r3).llt(Side::Lower).ok().map(|c| c.L().to_owned());
        let nabla = r3_chol
            .as_ref()
            .map(|c| check::symmetrize((h11 - h21.transpose() * solve_spd(c.as_ref(), h21)).as_ref()));
        let max_eig_nabla = match &nabla {
            Some(nb) => check::eig_range(nb.as_ref())?.1,
            None => f64::INFINITY,
        };
        let neg_nabla_chol = nabla
            .as_ref()
            .and_then(|nb| (-nb).llt(Side::Lower).ok().map(|c| c.L().to_owned()));
        let psd_slack = 1e3 * f64::EPSILON * max_x.abs().max(1.0);
        match (r3_chol, neg_nabla_chol) {
            (Some(r3_chol), Some(neg_nabla_chol)) if min_eig_x >= -psd_slack && max_eig_nabla < 0.0 => Ok(Self {
                x: sol.x,
                f: -sol.gain,
                h,
                r3_chol,
                neg_nabla_chol,
            }),
            _ => Err(Error::NotAdmissible {
                failed: if min_eig_x < -psd_slack {
                    "X has a negative eigenvalue".into()
                } else {
                    "the maximizer's Schur complement of R + B'XB is not negative definite".into()
                },
                min_eig_x,
                max_eig_maximizer: max_eig_nabla,
                residual: sol.residual,
                spectral_radius: sol.spectral_radius,
            }),
        }
    }
}

/// `m^-1 rhs` for `m = L L'` given its lower Cholesky factor `L`.
fn solve_spd(l: MatRef<'_, f64>, rhs: MatRef<'_, f64>) -> Mat<f64> {
    let mut out = rhs.to_owned();
    l.solve_lower_triangular_in_place(out.as_mut());
    l.transpose().solve_upper_triangular_in_place(out.as_mut());
    out
}

/// `m^-1 rhs` by LU with partial pivoting (`m` is a triangular factor or a small square block).
fn solve(m: MatRef<'_, f64>, rhs: MatRef<'_, f64>) -> Mat<f64> {
    m.partial_piv_lu().solve(rhs)
}

/// The inverse of a small square matrix that must be well conditioned (well-posedness of the
/// loop): fails with [`Error::InvalidArgument`] naming `what` when it is numerically singular.
fn invert(what: &'static str, m: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let sv = m.singular_values().map_err(|_| Error::NotConverged {
        what: "singular value decomposition (well-posedness)",
        iterations: 0,
        last_change: f64::NAN,
    })?;
    let hi = sv.iter().copied().fold(0.0, f64::max);
    let lo = sv.iter().copied().fold(f64::INFINITY, f64::min);
    if lo.is_nan() || lo <= RANK_TOL * hi {
        return Err(Error::InvalidArgument {
            name: what,
            reason: format!("must be invertible for a well-posed loop, singular values {lo:.3e} to {hi:.3e}"),
        });
    }
    let n = m.nrows();
    Ok(m.partial_piv_lu().solve(Mat::<f64>::identity(n, n)))
}
