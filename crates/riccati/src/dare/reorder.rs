//! Reordering a complex generalized Schur form: the selected eigenvalues moved to the leading
//! block by adjacent swaps (LAPACK's `ztgsen` with `ztgexc` unrolled, each swap `ztgex2`'s
//! unitary 2 x 2 rotations with its stability test). faer 0.24 has complex QZ but no reordering.

use super::qz::{GeneralizedSchur, QzFailure};
use faer::{c64, Mat};

/// Moves the selected diagonal entries to the top, preserving their relative
/// order, by adjacent swaps (the `ztgsen` bubble with `ztgexc` unrolled).
///
/// Entries between the insertion point `ks` and `k` are all unselected, so
/// moving entry `k` up does not disturb the positions still to be examined
/// and `select` can be read in its original order.
pub(super) fn reorder(g: &mut GeneralizedSchur, select: &[bool]) -> Result<(), QzFailure> {
    let mut ks = 0;
    for (k, &chosen) in select.iter().enumerate() {
        if chosen {
            // O(dim^2) swaps of O(dim) work each: seconds for large pencils.
            crate::interrupt::check().map_err(|_| QzFailure::Interrupted)?;
            for pos in (ks..k).rev() {
                swap_adjacent(g, pos)?;
            }
            ks += 1;
        }
    }
    Ok(())
}

/// A 2x2 complex matrix, row-major.
type M2 = [[c64; 2]; 2];

fn mul2(x: &M2, y: &M2) -> M2 {
    let mut out = [[c64::ZERO; 2]; 2];
    for i in 0..2 {
        for k in 0..2 {
            out[i][k] = x[i][0] * y[0][k] + x[i][1] * y[1][k];
        }
    }
    out
}

fn adjoint2(x: &M2) -> M2 {
    [[x[0][0].conj(), x[1][0].conj()], [x[0][1].conj(), x[1][1].conj()]]
}

fn frob2(x: &M2) -> f64 {
    x.iter().flatten().map(|v| v.norm_sqr()).sum::<f64>().sqrt()
}

/// Exchanges the adjacent 1x1 diagonal blocks `k` and `k+1` of the triangular
/// pair `(S, T)` by unitary `Q2`, `Z2` (`S <- Q2^H S Z2`), updating `Q` and `Z`,
/// as LAPACK's `ztgex2` does.
///
/// `Z2`'s first column is the right eigenvector of the 2x2 pencil for the
/// second eigenvalue, so after the transformation that eigenvalue sits first;
/// `Q2` then restores triangularity. The swap is rejected unless both the
/// weak test (the new subdiagonals are `O(eps)`) and the strong test (the
/// transformation reproduces the original block to `O(eps)`) pass.
fn swap_adjacent(g: &mut GeneralizedSchur, k: usize) -> Result<(), QzFailure> {
    let s_blk: M2 = [[g.s[(k, k)], g.s[(k, k + 1)]], [c64::ZERO, g.s[(k + 1, k + 1)]]];
    let t_blk: M2 = [[g.t[(k, k)], g.t[(k, k + 1)]], [c64::ZERO, g.t[(k + 1, k + 1)]]];
    let eps = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE / eps;
    let thresh_a = (20.0 * eps * frob2(&s_blk)).max(smlnum);
    let thresh_b = (20.0 * eps * frob2(&t_blk)).max(smlnum);

    // (t22 S - s22 T) has a zero second row; its first row [f, g] is
    // annihilated by the eigenvector (g, -f) of the second eigenvalue.
    let f = t_blk[1][1] * s_blk[0][0] - s_blk[1][1] * t_blk[0][0];
    let gg = t_blk[1][1] * s_blk[0][1] - s_blk[1][1] * t_blk[0][1];
    let rho = f.norm().hypot(gg.norm());
    if rho == 0.0 {
        // both 1x1 pencils are the same eigenvalue: nothing to exchange
        return Ok(());
    }
    if !rho.is_finite() {
        return Err(QzFailure::SwapFailed);
    }
    let z2: M2 = [[gg / rho, f.conj() / rho], [-f / rho, gg.conj() / rho]];
    let sz = mul2(&s_blk, &z2);
    let tz = mul2(&t_blk, &z2);
    // S z and T z are parallel; take the better-determined one relative to its
    // matrix (like ztgex2's choice between S and T).
    let ns = sz[0][0].norm().hypot(sz[1][0].norm());
    let nt = tz[0][0].norm().hypot(tz[1][0].norm());
    let use_s = ns * frob2(&t_blk) >= nt * frob2(&s_blk);
    let (w0, w1, wn) = if use_s {
        (sz[0][0], sz[1][0], ns)
    } else {
        (tz[0][0], tz[1][0], nt)
    };
    if !(wn > 0.0 && wn.is_finite()) {
        return Err(QzFailure::SwapFailed);
    }
    let q2: M2 = [[w0 / wn, -w1.conj() / wn], [w1 / wn, w0.conj() / wn]];
    let q2h = adjoint2(&q2);
    let mut s_new = mul2(&q2h, &sz);
    let mut t_new = mul2(&q2h, &tz);

    let weak = s_new[1][0].norm() <= thresh_a && t_new[1][0].norm() <= thresh_b;
    if !weak {
        return Err(QzFailure::SwapFailed);
    }
    s_new[1][0] = c64::ZERO;
    t_new[1][0] = c64::ZERO;
    let z2h = adjoint2(&z2);
    let back_s = mul2(&mul2(&q2, &s_new), &z2h);
    let back_t = mul2(&mul2(&q2, &t_new), &z2h);
    let diff = |x: &M2, y: &M2| {
        let mut d = [[c64::ZERO; 2]; 2];
        for i in 0..2 {
            for l in 0..2 {
                d[i][l] = x[i][l] - y[i][l];
            }
        }
        frob2(&d)
    };
    let strong = diff(&back_s, &s_blk) <= thresh_a && diff(&back_t, &t_blk) <= thresh_b;
    if !strong {
        return Err(QzFailure::SwapFailed);
    }

    let dim = g.s.nrows();
    // columns k, k+1 (nonzero only in rows 0..=k+1) times Z2
    rotate_cols(&mut g.s, k, &z2, k + 2);
    rotate_cols(&mut g.t, k, &z2, k + 2);
    rotate_cols(&mut g.z, k, &z2, dim);
    rotate_cols(&mut g.q, k, &q2, dim);
    // rows k, k+1 (nonzero only in columns k..) times Q2^H
    rotate_rows(&mut g.s, k, &q2h);
    rotate_rows(&mut g.t, k, &q2h);
    g.s[(k + 1, k)] = c64::ZERO;
    g.t[(k + 1, k)] = c64::ZERO;
    Ok(())
}

/// `mat[0..rows, k..k+2] <- mat[0..rows, k..k+2] * u`.
fn rotate_cols(mat: &mut Mat<c64>, k: usize, u: &M2, rows: usize) {
    for i in 0..rows {
        let (x, y) = (mat[(i, k)], mat[(i, k + 1)]);
        mat[(i, k)] = x * u[0][0] + y * u[1][0];
        mat[(i, k + 1)] = x * u[0][1] + y * u[1][1];
    }
}

/// `mat[k..k+2, k..] <- u * mat[k..k+2, k..]` (columns left of `k` are zero in
/// these rows of a triangular matrix).
fn rotate_rows(mat: &mut Mat<c64>, k: usize, u: &M2) {
    for l in k..mat.ncols() {
        let (x, y) = (mat[(k, l)], mat[(k + 1, l)]);
        mat[(k, l)] = u[0][0] * x + u[0][1] * y;
        mat[(k + 1, l)] = u[1][0] * x + u[1][1] * y;
    }
}
