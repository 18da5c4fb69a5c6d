//! Derivative of the closed loop `F_l(G, K)` ([`crate::closed_loop`]) in the plant and the
//! controller. The map is affine in each of them:
//!
//! ```text
//! Acl  = [[A + B2 Dk C2, B2 Ck], [Bk C2, Ak]]
//! B0cl = [B0 + B2 Dk D20; Bk D20]     B1cl = [B1 + B2 Dk D21; Bk D21]
//! Ccl  = [C1 + D12 Dk C2, D12 Ck]     D0cl = D12 Dk D20     D1cl = D12 Dk D21
//! ```
//!
//! so forward mode is the product rule `d(XYZ) = dX Y Z + X dY Z + X Y dZ` on each block and
//! reverse mode its transpose, `Xb += Tb (YZ)'`, `Yb += X' Tb Z'`, `Zb += (XY)' Tb` for every
//! product `T = XYZ`. Both cost a few products, `O(n^3)`, and no solve.

use super::duals::{check_closed_loop_dims, ControllerDual, PlantDual};
use crate::controller::{block2x2, hstack, vstack, ClosedLoop, Controller};
use crate::error::Result;
use crate::plant::Plant;
use faer::{Mat, MatRef};

/// Forward mode: the closed loop's tangent along the plant's tangent `dp` and the
/// controller's `dk` (a [`ClosedLoop`] of the closed loop's shapes).
pub fn closed_loop_jvp(plant: &Plant, k: &Controller, dp: &PlantDual, dk: &ControllerDual) -> Result<ClosedLoop> {
    k.check_fits(plant)?;
    dp.check_fits(plant)?;
    dk.check_fits(k)?;
    let p = plant;
    let d3 =
        |x: &Mat<f64>, dx: &Mat<f64>, z: &Mat<f64>, dz: &Mat<f64>| dx * &k.dk * z + x * &dk.dk * z + x * &k.dk * dz;
    let d2 = |x: &Mat<f64>, dx: &Mat<f64>, y: &Mat<f64>, dy: &Mat<f64>| dx * y + x * dy;
    let a11 = &dp.a + d3(&p.b2, &dp.b2, &p.c2, &dp.c2);
    let a12 = d2(&p.b2, &dp.b2, &k.ck, &dk.ck);
    let a21 = d2(&k.bk, &dk.bk, &p.c2, &dp.c2);
    Ok(ClosedLoop {
        a: block2x2(a11.as_ref(), a12.as_ref(), a21.as_ref(), dk.ak.as_ref()),
        b0: vstack(
            (&dp.b0 + d3(&p.b2, &dp.b2, &p.d20, &dp.d20)).as_ref(),
            d2(&k.bk, &dk.bk, &p.d20, &dp.d20).as_ref(),
        ),
        b1: vstack(
            (&dp.b1 + d3(&p.b2, &dp.b2, &p.d21, &dp.d21)).as_ref(),
            d2(&k.bk, &dk.bk, &p.d21, &dp.d21).as_ref(),
        ),
        c: hstack(
            (&dp.c1 + d3(&p.d12, &dp.d12, &p.c2, &dp.c2)).as_ref(),
            d2(&p.d12, &dp.d12, &k.ck, &dk.ck).as_ref(),
        ),
        d0: d3(&p.d12, &dp.d12, &p.d20, &dp.d20),
        d1: d3(&p.d12, &dp.d12, &p.d21, &dp.d21),
    })
}

/// Reverse mode: the cotangents of the plant and the controller for a cotangent `cl_bar` of
/// the closed loop (shaped like it).
pub fn closed_loop_vjp(plant: &Plant, k: &Controller, cl_bar: &ClosedLoop) -> Result<(PlantDual, ControllerDual)> {
    k.check_fits(plant)?;
    let n = plant.nx() + k.order();
    check_closed_loop_dims(cl_bar, n, plant.nw(), plant.nd(), plant.nz())?;
    let (nx, p) = (plant.nx(), plant);
    let mut pb = PlantDual::zeros(plant);
    let mut kb = ControllerDual::zeros(k);
    let (a_top, a_bot) = top_bottom(cl_bar.a.as_ref(), nx);
    let ((a11, a12), (a21, a22)) = (left_right(a_top, nx), left_right(a_bot, nx));
    let (b0t, b0b) = top_bottom(cl_bar.b0.as_ref(), nx);
    let (b1t, b1b) = top_bottom(cl_bar.b1.as_ref(), nx);
    let (cl_l, cl_r) = left_right(cl_bar.c.as_ref(), nx);
    // The affine terms.
    pb.a += a11;
    pb.b0 += b0t;
    pb.b1 += b1t;
    pb.c1 += cl_l;
    kb.ak += a22;
    // The products, each with its cotangent block.
    for (x, xb, z, zb, t) in [
        (&p.b2, 0, &p.c2, 0, a11),
        (&p.b2, 0, &p.d20, 1, b0t),
        (&p.b2, 0, &p.d21, 2, b1t),
        (&p.d12, 1, &p.c2, 0, cl_l),
        (&p.d12, 1, &p.d20, 1, cl_bar.d0.as_ref()),
        (&p.d12, 1, &p.d21, 2, cl_bar.d1.as_ref()),
    ] {
        let (xbar, ybar, zbar) = back3(x.as_ref(), k.dk.as_ref(), z.as_ref(), t);
        *left_factor(&mut pb, xb) += xbar;
        kb.dk += ybar;
        *right_factor(&mut pb, zb) += zbar;
    }
    // B2 Ck, D12 Ck, Bk C2, Bk D20, Bk D21.
    pb.b2 += a12 * k.ck.transpose();
    kb.ck += p.b2.transpose() * a12;
    pb.d12 += cl_r * k.ck.transpose();
    kb.ck += p.d12.transpose() * cl_r;
    for (z, zi, t) in [(&p.c2, 0, a21), (&p.d20, 1, b0b), (&p.d21, 2, b1b)] {
        kb.bk += t * z.transpose();
        *right_factor(&mut pb, zi) += k.bk.transpose() * t;
    }
    Ok((pb, kb))
}

/// `(top, bottom)` row blocks at row `nx`.
fn top_bottom(m: MatRef<'_, f64>, nx: usize) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
    (m.subrows(0, nx), m.subrows(nx, m.nrows() - nx))
}

/// `(left, right)` column blocks of a row block at column `nx`.
fn left_right(m: MatRef<'_, f64>, nx: usize) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
    (m.subcols(0, nx), m.subcols(nx, m.ncols() - nx))
}

/// `(Xb, Yb, Zb)` of `T = X Y Z` for the cotangent `Tb`.
fn back3(
    x: MatRef<'_, f64>,
    y: MatRef<'_, f64>,
    z: MatRef<'_, f64>,
    tb: MatRef<'_, f64>,
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let yz = y * z;
    let xy = x * y;
    (
        tb * yz.transpose(),
        x.transpose() * tb * z.transpose(),
        xy.transpose() * tb,
    )
}

/// The plant's left factor of a product with `Dk`: `B2` (0) or `D12` (1).
fn left_factor(pb: &mut PlantDual, which: usize) -> &mut Mat<f64> {
    if which == 0 {
        &mut pb.b2
    } else {
        &mut pb.d12
    }
}

/// The plant's right factor of a product with `Dk` or `Bk`: `C2` (0), `D20` (1) or `D21` (2).
fn right_factor(pb: &mut PlantDual, which: usize) -> &mut Mat<f64> {
    match which {
        0 => &mut pb.c2,
        1 => &mut pb.d20,
        _ => &mut pb.d21,
    }
}
