//! Derivatives of the verified solves: forward (Jacobian-vector products, JVP) and reverse
//! (vector-Jacobian products, VJP) mode, each one Stein equation on the closed loop.
//!
//! Differentiating the DARE `X = Q + A'XA - (A'XB + S) G^-1 (B'XA + S')`, `G = B'XB + R`,
//! `K = G^-1 (B'XA + S')`, at its stabilizing solution gives a Stein equation on the closed
//! loop `Ac = A - BK` (the terms in `dG` cancel because `K` is the minimizer):
//!
//! ```text
//! dX = Ac' dX Ac + E,    E = dQ + K' dR K + N + N',    N = Ac' X (dA - dB K) - K' dS'
//! dK = G^-1 [ B'X (dA - dB K) + dB' X Ac + B' dX Ac + dS' - dR K ]
//! ```
//!
//! Reverse mode transposes this with the Frobenius pairing `<U, V> = tr(U'V)`: for cotangents
//! `Xb` (of `X`) and `Kb` (of `K`), let `H = G^-1 Kb` and solve the adjoint Stein equation
//! `Y = Ac Y Ac' + sym(Xb) + sym(B H Ac')` on the same loop; then
//!
//! ```text
//! Ab = 2 X Ac Y + X B H           Qb = Y
//! Bb = -2 X Ac Y K' - X B H K' + X Ac H'
//! Rb = K Y K' - sym(H K')         Sb = -2 Y K' + H'
//! ```
//!
//! with `sym(M) = (M + M')/2`. The solver symmetrizes `Q` and `R` before use, so their
//! cotangents are symmetric: the gradient of the map restricted to symmetric data. Everything
//! costs `O(n^3)`: one Stein solve (certified like [`crate::dlyap`]: residual and the loop's
//! stability certificate) and a few products; nothing of size `n^2 x n^2` is formed. The
//! equations hold for indefinite `R` (games) as long as `G` is invertible and `Ac` is stable,
//! which the forward solve verified. See `docs/theory.rst` for the conventions.
//!
//! For the Stein equation `X = A X A' + W` ([`crate::dlyap`]):
//! `dX = A dX A' + dA X A' + A X dA' + dW`, and with `Y = A' Y A + sym(Xb)`:
//! `Ab = 2 Y A X`, `Wb = Y` (for symmetric `X`; `W` is taken as given, not symmetrized).

use crate::check;
use crate::dare::DareSolution;
use crate::error::{Error, Result};
use crate::lyap::{dlyap, dlyap_obs, LyapSolution};
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

/// A direction in the DARE's data: `dA (n x n)`, `dB (n x m)`, `dQ (n x n)`, `dR (m x m)`,
/// `dS (n x m)` or `None` for zero.
#[derive(Debug, Clone, Copy)]
pub struct DareTangent<'a> {
    /// Tangent of `A`.
    pub a: MatRef<'a, f64>,
    /// Tangent of `B`.
    pub b: MatRef<'a, f64>,
    /// Tangent of `Q` (its symmetric part is used, as the solver uses `Q`'s).
    pub q: MatRef<'a, f64>,
    /// Tangent of `R` (its symmetric part is used).
    pub r: MatRef<'a, f64>,
    /// Tangent of `S`, `None` for zero.
    pub s: Option<MatRef<'a, f64>>,
}

/// The DARE's data at which a derivative is taken: the same matrices given to [`crate::dare()`].
#[derive(Debug, Clone, Copy)]
pub struct DareData<'a> {
    /// `n x n`.
    pub a: MatRef<'a, f64>,
    /// `n x m`.
    pub b: MatRef<'a, f64>,
    /// `n x n` symmetric.
    pub q: MatRef<'a, f64>,
    /// `m x m` symmetric.
    pub r: MatRef<'a, f64>,
    /// `n x m`, `None` for zero.
    pub s: Option<MatRef<'a, f64>>,
}

/// Forward-mode result: `dX` and `dK` along a [`DareTangent`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct DareJvp {
    /// `dX`, symmetric.
    pub x: Mat<f64>,
    /// `dK`, `m x n`.
    pub gain: Mat<f64>,
    /// Relative residual of the Stein solve for `dX` (verified below the Stein tolerance).
    pub residual: f64,
}

/// Reverse-mode result: the cotangents of the DARE's data.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct DareVjp {
    /// `Ab`, `n x n`.
    pub a: Mat<f64>,
    /// `Bb`, `n x m`.
    pub b: Mat<f64>,
    /// `Qb`, symmetric `n x n`.
    pub q: Mat<f64>,
    /// `Rb`, symmetric `m x m`.
    pub r: Mat<f64>,
    /// `Sb`, `n x m`.
    pub s: Mat<f64>,
    /// Relative residual of the adjoint Stein solve.
    pub residual: f64,
}

/// What both modes need from the forward solve: the loop `Ac = A - BK` and `G = B'XB + R`.
struct Linearization<'a> {
    data: DareData<'a>,
    x: MatRef<'a, f64>,
    k: MatRef<'a, f64>,
    ac: Mat<f64>,
    g: faer::linalg::solvers::FullPivLu<f64>,
}

impl<'a> Linearization<'a> {
    /// At the verified solution `x` with gain `k` of the DARE on `data`.
    fn new(data: DareData<'a>, x: MatRef<'a, f64>, k: MatRef<'a, f64>) -> Result<Self> {
        let n = check::square("A", data.a)?;
        let m = data.b.ncols();
        check::shape("B", data.b, n, m)?;
        check::shape("X", x, n, n)?;
        check::shape("gain", k, m, n)?;
        let r = check::symmetrize(data.r);
        let g = data.b.transpose() * x * data.b + &r;
        Ok(Self {
            data,
            x,
            k,
            ac: data.a - data.b * k,
            g: g.full_piv_lu(),
        })
    }

    fn n(&self) -> usize {
        self.data.a.nrows()
    }

    fn m(&self) -> usize {
        self.data.b.ncols()
    }
}

/// Forward mode: `dX` and `dK` of the stabilizing DARE solution `sol` (from [`crate::dare()`]
/// on `data`) along `t`, by one Stein solve `dX = Ac' dX Ac + E` (module docs for `E`, `dK`).
///
/// Fails with [`Error::ShapeMismatch`]/[`Error::NotFinite`] on a bad tangent, and with the
/// Stein solver's errors ([`Error::NotStable`] if the loop cannot be certified,
/// [`Error::NotConverged`]) — never with a silently wrong derivative.
pub fn dare_jvp(data: DareData<'_>, sol: &DareSolution, t: &DareTangent<'_>) -> Result<DareJvp> {
    dare_jvp_at(data, sol.x.as_ref(), sol.gain.as_ref(), t)
}

/// [`dare_jvp`] at a solution `(x, k)` verified by a caller that solved the DARE itself (the
/// costs and designs of this module's siblings keep only the matrices of their solve).
pub(crate) fn dare_jvp_at(
    data: DareData<'_>,
    x: MatRef<'_, f64>,
    k: MatRef<'_, f64>,
    t: &DareTangent<'_>,
) -> Result<DareJvp> {
    let lin = Linearization::new(data, x, k)?;
    let (n, m) = (lin.n(), lin.m());
    let ds = check_tangent(t, n, m)?;
    let (dq, dr) = (check::symmetrize(t.q), check::symmetrize(t.r));
    let dcl = t.a - t.b * lin.k; // dA - dB K
    let nn = lin.ac.transpose() * lin.x * &dcl - lin.k.transpose() * ds.transpose();
    let e = &dq + lin.k.transpose() * &dr * lin.k + &nn + nn.transpose();
    let dx = verified_stein(
        "right-hand side E of the dX equation",
        dlyap_obs(lin.ac.as_ref(), e.as_ref()),
    )?;
    let x_sym = check::symmetrize(dx.x.as_ref());
    let rhs = lin.data.b.transpose() * lin.x * &dcl
        + t.b.transpose() * lin.x * &lin.ac
        + lin.data.b.transpose() * &x_sym * &lin.ac
        + ds.transpose()
        - &dr * lin.k;
    let gain = lin.g.solve(&rhs);
    finite_out("dK", gain.as_ref())?;
    Ok(DareJvp {
        x: x_sym,
        gain,
        residual: dx.residual,
    })
}

/// Reverse mode: the cotangents of `data` given the cotangent `x_bar` of `X` and optionally
/// `gain_bar` of `K`, by one adjoint Stein solve `Y = Ac Y Ac' + sym(Xb) + sym(B H Ac')`,
/// `H = G^-1 Kb` (module docs for the formulas).
///
/// Errors as [`dare_jvp`].
pub fn dare_vjp(
    data: DareData<'_>,
    sol: &DareSolution,
    x_bar: MatRef<'_, f64>,
    gain_bar: Option<MatRef<'_, f64>>,
) -> Result<DareVjp> {
    dare_vjp_at(data, sol.x.as_ref(), sol.gain.as_ref(), x_bar, gain_bar)
}

/// [`dare_vjp`] at a solution `(x, k)` verified by the caller (as [`dare_jvp_at`]).
pub(crate) fn dare_vjp_at(
    data: DareData<'_>,
    x: MatRef<'_, f64>,
    k: MatRef<'_, f64>,
    x_bar: MatRef<'_, f64>,
    gain_bar: Option<MatRef<'_, f64>>,
) -> Result<DareVjp> {
    let lin = Linearization::new(data, x, k)?;
    let (n, m) = (lin.n(), lin.m());
    check::shape("x_bar", x_bar, n, n)?;
    check::finite("x_bar", x_bar)?;
    let h = match gain_bar {
        Some(kb) => {
            check::shape("gain_bar", kb, m, n)?;
            check::finite("gain_bar", kb)?;
            lin.g.solve(kb)
        }
        None => Mat::zeros(m, n),
    };
    let b = lin.data.b;
    let w = check::symmetrize(x_bar) + check::symmetrize((b * &h * lin.ac.transpose()).as_ref());
    let y = verified_stein(
        "right-hand side of the adjoint equation",
        dlyap(lin.ac.as_ref(), w.as_ref()),
    )?;
    let y_sym = check::symmetrize(y.x.as_ref());
    let xacy = lin.x * &lin.ac * &y_sym; // X Ac Y
    let xbh = lin.x * b * &h; // X B H
    let out = DareVjp {
        a: 2.0 * &xacy + &xbh,
        b: -2.0 * &xacy * lin.k.transpose() - &xbh * lin.k.transpose() + lin.x * &lin.ac * h.transpose(),
        q: y_sym.clone(),
        r: lin.k * &y_sym * lin.k.transpose() - check::symmetrize((&h * lin.k.transpose()).as_ref()),
        s: -2.0 * &y_sym * lin.k.transpose() + h.transpose(),
        residual: y.residual,
    };
    for (name, mat) in [
        ("A_bar", &out.a),
        ("B_bar", &out.b),
        ("R_bar", &out.r),
        ("S_bar", &out.s),
    ] {
        finite_out(name, mat.as_ref())?;
    }
    Ok(out)
}

/// Forward mode of `X = A X A' + W` at the solution `sol` (from [`crate::dlyap`]):
/// `dX = A dX A' + dA X A' + A X dA' + dW`; returns the verified Stein solution for `dX`.
pub fn dlyap_jvp(
    a: MatRef<'_, f64>,
    sol: &LyapSolution,
    da: MatRef<'_, f64>,
    dw: MatRef<'_, f64>,
) -> Result<LyapSolution> {
    let n = check::square("A", a)?;
    for (name, m) in [("dA", da), ("dW", dw)] {
        check::shape(name, m, n, n)?;
        check::finite(name, m)?;
    }
    let e = da * &sol.x * a.transpose() + a * &sol.x * da.transpose() + dw;
    verified_stein("right-hand side of the dX equation", dlyap(a, e.as_ref()))
}

/// Reverse mode of `X = A X A' + W` for symmetric `W`: `(Ab, Wb) = (2 Y A X, Y)` with
/// `Y = A' Y A + sym(Xb)`.
pub fn dlyap_vjp(a: MatRef<'_, f64>, sol: &LyapSolution, x_bar: MatRef<'_, f64>) -> Result<(Mat<f64>, Mat<f64>)> {
    let n = check::square("A", a)?;
    check::shape("x_bar", x_bar, n, n)?;
    check::finite("x_bar", x_bar)?;
    let y = verified_stein(
        "right-hand side of the adjoint equation",
        dlyap_obs(a, check::symmetrize(x_bar).as_ref()),
    )?;
    let y = check::symmetrize(y.x.as_ref());
    let abar = 2.0 * &y * a * check::symmetrize(sol.x.as_ref());
    finite_out("A_bar", abar.as_ref())?;
    Ok((abar, y))
}

/// Shapes and finiteness of a DARE tangent; returns `dS` (zero when absent).
fn check_tangent(t: &DareTangent<'_>, n: usize, m: usize) -> Result<Mat<f64>> {
    let ds = t.s.map_or_else(|| Mat::zeros(n, m), |s| s.to_owned());
    for (name, mat, rows, cols) in [
        ("dA", t.a, n, n),
        ("dB", t.b, n, m),
        ("dQ", t.q, n, n),
        ("dR", t.r, m, m),
        ("dS", ds.as_ref(), n, m),
    ] {
        check::shape(name, mat, rows, cols)?;
        check::finite(name, mat)?;
    }
    Ok(ds)
}

/// A Stein solve of a derivative: a right-hand side that is not finite (finite data whose
/// products overflowed) is reported as an overflow of that right-hand side.
pub(crate) fn verified_stein(what: &'static str, sol: Result<LyapSolution>) -> Result<LyapSolution> {
    sol.map_err(|e| match e {
        Error::NotFinite { .. } => Error::Overflow {
            what,
            value: f64::INFINITY,
        },
        other => other,
    })
}

/// A derivative that is not finite is an overflow of its inputs' scale, not a number to return.
pub(crate) fn finite_out(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    match check::finite(what, m) {
        Err(Error::NotFinite { row, col, .. }) => Err(Error::Overflow {
            what,
            value: m[(row, col)],
        }),
        other => other,
    }
}
