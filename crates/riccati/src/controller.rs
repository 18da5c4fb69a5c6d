//! LTI controllers `(Ak, Bk, Ck, Dk)` and their closed loop with a [`Plant`].
//!
//! ```text
//! xk+ = Ak xk + Bk y,    u = Ck xk + Dk y
//! ```
//!
//! A static gain `u = Dk y` is a controller with no state (`nk = 0`). The closed loop
//! `F_l(G, K)` from `(w, d)` to `z`, with state `(x, xk)`, is
//!
//! ```text
//! Acl  = [[A + B2 Dk C2, B2 Ck], [Bk C2, Ak]]
//! B0cl = [B0 + B2 Dk D20; Bk D20]     B1cl = [B1 + B2 Dk D21; Bk D21]
//! Ccl  = [C1 + D12 Dk C2, D12 Ck]     D0cl = D12 Dk D20     D1cl = D12 Dk D21
//! ```

use crate::check;
use crate::error::{Error, Result};
use crate::plant::Plant;
use faer::{Mat, MatRef};

/// A discrete-time LTI controller `(Ak, Bk, Ck, Dk)` from `y` to `u`.
#[derive(Debug, Clone)]
pub struct Controller {
    /// Controller state matrix, `nk x nk` (`0 x 0` for a static gain).
    pub ak: Mat<f64>,
    /// Input matrix, `nk x ny`.
    pub bk: Mat<f64>,
    /// Output matrix, `nu x nk`.
    pub ck: Mat<f64>,
    /// Feedthrough, `nu x ny`.
    pub dk: Mat<f64>,
}

impl Controller {
    /// The dynamic controller `xk+ = Ak xk + Bk y`, `u = Ck xk + Dk y`; shapes and finiteness
    /// are checked.
    pub fn new(ak: MatRef<'_, f64>, bk: MatRef<'_, f64>, ck: MatRef<'_, f64>, dk: MatRef<'_, f64>) -> Result<Self> {
        let nk = ak.nrows();
        if ak.ncols() != nk {
            return Err(Error::ShapeMismatch {
                name: "Ak",
                expected: "square".into(),
                got: check::shape_str(ak.nrows(), ak.ncols()),
            });
        }
        let (nu, ny) = (dk.nrows(), dk.ncols());
        check::shape("Bk", bk, nk, ny)?;
        check::shape("Ck", ck, nu, nk)?;
        for (name, m) in [("Ak", ak), ("Bk", bk), ("Ck", ck), ("Dk", dk)] {
            check::finite(name, m)?;
        }
        Ok(Self {
            ak: ak.to_owned(),
            bk: bk.to_owned(),
            ck: ck.to_owned(),
            dk: dk.to_owned(),
        })
    }

    /// The static gain `u = D y`.
    pub fn static_gain(d: MatRef<'_, f64>) -> Result<Self> {
        check::finite("D", d)?;
        let (nu, ny) = (d.nrows(), d.ncols());
        Ok(Self {
            ak: Mat::zeros(0, 0),
            bk: Mat::zeros(0, ny),
            ck: Mat::zeros(nu, 0),
            dk: d.to_owned(),
        })
    }

    /// Controller order `nk`.
    pub fn order(&self) -> usize {
        self.ak.nrows()
    }

    /// Check that the controller fits the plant (`Dk` is `nu x ny`).
    pub fn check_fits(&self, plant: &Plant) -> Result<()> {
        if self.dk.nrows() != plant.nu() || self.dk.ncols() != plant.ny() {
            return Err(Error::ShapeMismatch {
                name: "controller",
                expected: format!(
                    "a map from y ({}) to u ({}): Dk of shape {}",
                    plant.ny(),
                    plant.nu(),
                    check::shape_str(plant.nu(), plant.ny())
                ),
                got: format!("Dk of shape {}", check::shape_str(self.dk.nrows(), self.dk.ncols())),
            });
        }
        Ok(())
    }
}

/// A closed loop `(Acl, B0cl, B1cl, Ccl, D0cl, D1cl)` from `(w, d)` to `z`.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// State matrix.
    pub a: Mat<f64>,
    /// Noise input.
    pub b0: Mat<f64>,
    /// Adversary input.
    pub b1: Mat<f64>,
    /// Output.
    pub c: Mat<f64>,
    /// Noise feedthrough.
    pub d0: Mat<f64>,
    /// Adversary feedthrough.
    pub d1: Mat<f64>,
}

/// The closed loop `F_l(G, K)`: `(x, xk)+ = Acl (x, xk) + B0cl w + B1cl d`,
/// `z = Ccl (x, xk) + D0cl w + D1cl d` (module docs give the blocks).
pub fn closed_loop(plant: &Plant, k: &Controller) -> Result<ClosedLoop> {
    k.check_fits(plant)?;
    let (nx, nk) = (plant.nx(), k.order());
    let b2dk = &plant.b2 * &k.dk;
    let d12dk = &plant.d12 * &k.dk;
    let a11 = &plant.a + &b2dk * &plant.c2;
    let a12 = &plant.b2 * &k.ck;
    let a21 = &k.bk * &plant.c2;
    let a = block2x2(a11.as_ref(), a12.as_ref(), a21.as_ref(), k.ak.as_ref());
    let b0 = vstack((&plant.b0 + &b2dk * &plant.d20).as_ref(), (&k.bk * &plant.d20).as_ref());
    let b1 = vstack((&plant.b1 + &b2dk * &plant.d21).as_ref(), (&k.bk * &plant.d21).as_ref());
    let c = hstack((&plant.c1 + &d12dk * &plant.c2).as_ref(), (&plant.d12 * &k.ck).as_ref());
    debug_assert_eq!(a.nrows(), nx + nk);
    Ok(ClosedLoop {
        a,
        b0,
        b1,
        c,
        d0: &d12dk * &plant.d20,
        d1: &d12dk * &plant.d21,
    })
}

/// `[[a, b], [c, d]]`.
pub(crate) fn block2x2(a: MatRef<'_, f64>, b: MatRef<'_, f64>, c: MatRef<'_, f64>, d: MatRef<'_, f64>) -> Mat<f64> {
    vstack(hstack(a, b).as_ref(), hstack(c, d).as_ref())
}

/// `[a; b]`.
pub(crate) fn vstack(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let r = a.nrows();
    Mat::from_fn(
        r + b.nrows(),
        a.ncols(),
        |i, j| if i < r { a[(i, j)] } else { b[(i - r, j)] },
    )
}

/// `[a, b]`.
pub(crate) fn hstack(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let c = a.ncols();
    Mat::from_fn(
        a.nrows(),
        c + b.ncols(),
        |i, j| if j < c { a[(i, j)] } else { b[(i, j - c)] },
    )
}

/// `blkdiag(a, b)`.
pub(crate) fn blkdiag(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let (r, c) = (a.nrows(), a.ncols());
    Mat::from_fn(r + b.nrows(), c + b.ncols(), |i, j| match (i < r, j < c) {
        (true, true) => a[(i, j)],
        (false, false) => b[(i - r, j - c)],
        _ => 0.0,
    })
}
