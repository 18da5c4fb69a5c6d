//! Derivative of Lemma 1 ([`crate::lemma1`]) in the plant and the level `gamma`.
//!
//! Lemma 1 solves the game DARE with `B = [B1 B2]`, `Q = C1'C1`,
//! `R = blkdiag(-gamma^2 I, D12'D12)` and no cross term (synthesis requires `C1'D12 = 0`;
//! the derivative is that of these formulas, the cross weight held at zero), returns
//! `[E; F] = -K` and the soft cost `tr(B0'M B0)` with
//!
//! ```text
//! M = P + L Phi^-1 L',    L = P B1,    Phi = gamma^2 I - B1'P B1.
//! ```
//!
//! Forward mode: `(dP, dK)` from the DARE's derivative ([`super::dare_jvp`]), then
//! `dPhi = 2 gamma dgamma I - dB1'P B1 - B1'dP B1 - B1'P dB1`, `dL = dP B1 + P dB1`,
//! `dM = dP + dL Phi^-1 L' + L Phi^-1 dL' - L Phi^-1 dPhi Phi^-1 L'`,
//! `dcost = 2 <M B0, dB0> + <B0 B0', dM>`. Reverse mode transposes each step and ends in the
//! DARE's adjoint ([`super::dare_vjp`]): one Stein solve on the game's closed loop, `O(n^3)`.

use super::costs::check_finite_scalar;
use super::duals::{frobenius, sym2, trace, PlantDual};
use super::solves::{dare_jvp_at, dare_vjp_at, DareData, DareTangent};
use crate::controller::{blkdiag, hstack, vstack};
use crate::error::Result;
use crate::eval::finite_figure;
use crate::game::{lemma1, Lemma1};
use crate::plant::Plant;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Mat, Scale};

/// Forward mode of Lemma 1: the gains, the cost and their derivatives.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Lemma1Jvp {
    /// Lemma 1 at the point.
    pub lemma1: Lemma1,
    /// `dF` (`u = F x`).
    pub f: Mat<f64>,
    /// `dE` (`d = E x`).
    pub e: Mat<f64>,
    /// `d tr(B0'M B0)`.
    pub cost: f64,
}

/// Reverse mode of Lemma 1: the cotangents of the plant and of `gamma`.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Lemma1Vjp {
    /// Lemma 1 at the point.
    pub lemma1: Lemma1,
    /// The plant's cotangent (zero in `C2`, `D20`, `D21`, which Lemma 1 does not read).
    pub plant: PlantDual,
    /// `gamma`'s cotangent.
    pub gamma: f64,
}

/// Forward mode of Lemma 1 along `(dp, dgamma)` (module docs).
pub fn lemma1_jvp(plant: &Plant, gamma: f64, dp: &PlantDual, dgamma: f64) -> Result<Lemma1Jvp> {
    lemma1_jvp_at(plant, lemma1(plant, gamma)?, dp, dgamma)
}

/// [`lemma1_jvp`] at Lemma 1 already solved on `plant` (Algorithm 2's level keeps its design).
pub(crate) fn lemma1_jvp_at(plant: &Plant, l1: Lemma1, dp: &PlantDual, dgamma: f64) -> Result<Lemma1Jvp> {
    dp.check_fits(plant)?;
    check_finite_scalar("dgamma", dgamma)?;
    let gamma = l1.gamma;
    let point = Point::at(plant, l1);
    let (p, b1, nd) = (&point.l1.p, &plant.b1, plant.nd());
    let dq = sym2(&(dp.c1.transpose() * &plant.c1));
    let dr = blkdiag(
        (Scale(-2.0 * gamma * dgamma) * Mat::<f64>::identity(nd, nd)).as_ref(),
        sym2(&(dp.d12.transpose() * &plant.d12)).as_ref(),
    );
    let db = hstack(dp.b1.as_ref(), dp.b2.as_ref());
    let tangent = DareTangent {
        a: dp.a.as_ref(),
        b: db.as_ref(),
        q: dq.as_ref(),
        r: dr.as_ref(),
        s: None,
    };
    let d = dare_jvp_at(point.data(), p.as_ref(), point.l1.dare.gain.as_ref(), &tangent)?;
    let dphi = Scale(2.0 * gamma * dgamma) * Mat::<f64>::identity(nd, nd)
        - sym2(&(dp.b1.transpose() * p * b1))
        - b1.transpose() * &d.x * b1;
    let dl = &d.x * b1 + p * &dp.b1;
    let phi_inv_lt = point.phi.solve(point.l.transpose());
    let dm = &d.x + sym2(&(&dl * &phi_inv_lt)) - phi_inv_lt.transpose() * &dphi * &phi_inv_lt;
    let dcost = 2.0 * frobenius((&point.l1.m * &plant.b0).as_ref(), dp.b0.as_ref())
        + frobenius((&plant.b0 * plant.b0.transpose()).as_ref(), dm.as_ref());
    let dk = d.gain;
    Ok(Lemma1Jvp {
        f: -dk.as_ref().subrows(nd, plant.nu()),
        e: -dk.as_ref().subrows(0, nd),
        cost: finite_figure("derivative of Lemma 1's cost", dcost)?,
        lemma1: point.l1,
    })
}

/// Reverse mode of Lemma 1 for the cotangents `f_bar` of `F`, `e_bar` of `E` (`None`: zero)
/// and `cost_bar` of the cost.
pub fn lemma1_vjp(
    plant: &Plant,
    gamma: f64,
    f_bar: Option<faer::MatRef<'_, f64>>,
    e_bar: Option<faer::MatRef<'_, f64>>,
    cost_bar: f64,
) -> Result<Lemma1Vjp> {
    lemma1_vjp_at(plant, lemma1(plant, gamma)?, f_bar, e_bar, cost_bar)
}

/// [`lemma1_vjp`] at Lemma 1 already solved on `plant`.
pub(crate) fn lemma1_vjp_at(
    plant: &Plant,
    l1: Lemma1,
    f_bar: Option<faer::MatRef<'_, f64>>,
    e_bar: Option<faer::MatRef<'_, f64>>,
    cost_bar: f64,
) -> Result<Lemma1Vjp> {
    check_finite_scalar("cost_bar", cost_bar)?;
    let gamma = l1.gamma;
    let point = Point::at(plant, l1);
    let (nx, nd, nu) = (plant.nx(), plant.nd(), plant.nu());
    let fb = cotangent("F_bar", f_bar, nu, nx)?;
    let eb = cotangent("E_bar", e_bar, nd, nx)?;
    let (p, b1) = (&point.l1.p, &plant.b1);
    let mut out = PlantDual::zeros(plant);
    // cost = tr(B0'M B0), M = P + L Phi^-1 L'.
    let m_bar = Scale(cost_bar) * (&plant.b0 * plant.b0.transpose());
    out.b0 += Scale(2.0 * cost_bar) * (&point.l1.m * &plant.b0);
    let phi_inv_lt = point.phi.solve(point.l.transpose()); // Phi^-1 L'
    let l_bar = Scale(2.0) * (&m_bar * phi_inv_lt.transpose());
    let phi_bar = -(&phi_inv_lt * &m_bar * phi_inv_lt.transpose());
    let mut p_bar = &m_bar + &l_bar * b1.transpose();
    out.b1 += p * &l_bar;
    // Phi = gamma^2 I - B1'P B1.
    let mut gamma_bar = 2.0 * gamma * trace(phi_bar.as_ref());
    p_bar -= b1 * &phi_bar * b1.transpose();
    out.b1 -= Scale(2.0) * (p * b1 * &phi_bar);
    // [E; F] = -K, then the DARE's adjoint.
    let k_bar = -vstack(eb.as_ref(), fb.as_ref());
    let d = dare_vjp_at(
        point.data(),
        p.as_ref(),
        point.l1.dare.gain.as_ref(),
        p_bar.as_ref(),
        Some(k_bar.as_ref()),
    )?;
    out.a += &d.a;
    out.b1 += d.b.as_ref().subcols(0, nd);
    out.b2 += d.b.as_ref().subcols(nd, nu);
    out.c1 += Scale(2.0) * (&plant.c1 * &d.q);
    out.d12 += Scale(2.0) * (&plant.d12 * d.r.as_ref().submatrix(nd, nd, nu, nu));
    gamma_bar -= 2.0 * gamma * trace(d.r.as_ref().submatrix(0, 0, nd, nd));
    Ok(Lemma1Vjp {
        lemma1: point.l1,
        plant: out,
        gamma: finite_figure("cotangent of gamma", gamma_bar)?,
    })
}

/// Lemma 1 at a point with the matrices both modes reuse (built from a solved Lemma 1, so that
/// a caller holding one does not solve it again).
struct Point<'a> {
    plant: &'a Plant,
    l1: Lemma1,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    /// `L = P B1`.
    l: Mat<f64>,
    phi: PartialPivLu<f64>,
}

impl<'a> Point<'a> {
    fn at(plant: &'a Plant, l1: Lemma1) -> Self {
        let nd = plant.nd();
        let g2 = Scale(l1.gamma * l1.gamma) * Mat::<f64>::identity(nd, nd);
        let l = &l1.p * &plant.b1;
        let phi = &g2 - plant.b1.transpose() * &l;
        Self {
            b: hstack(plant.b1.as_ref(), plant.b2.as_ref()),
            q: plant.q(),
            r: blkdiag((-g2).as_ref(), plant.r().as_ref()),
            phi: phi.partial_piv_lu(),
            l,
            l1,
            plant,
        }
    }

    fn data(&self) -> DareData<'_> {
        DareData {
            a: self.plant.a.as_ref(),
            b: self.b.as_ref(),
            q: self.q.as_ref(),
            r: self.r.as_ref(),
            s: None,
        }
    }
}

/// A cotangent argument of shape `(rows, cols)`, zero when absent.
fn cotangent(name: &'static str, m: Option<faer::MatRef<'_, f64>>, rows: usize, cols: usize) -> Result<Mat<f64>> {
    match m {
        Some(m) => {
            crate::check::shape(name, m, rows, cols)?;
            crate::check::finite(name, m)?;
            Ok(m.to_owned())
        }
        None => Ok(Mat::zeros(rows, cols)),
    }
}
