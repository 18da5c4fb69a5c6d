//! Ordered-QZ fallback solver for the generalized discrete algebraic Riccati
//! equation.
//!
//! This is the robust path (LAPACK/SLICOT SG02AD, `scipy.linalg.solve_discrete_are`):
//! it needs neither `R` nor `B'XB + R` to be definite or even invertible, at the
//! cost of a dense QZ of a `2n x 2n` pencil. Faster structure-preserving
//! iterations live elsewhere; this one is used when they cannot be trusted.
//!
//! The steps are: build the extended `(2n+m)` pencil, balance it with a
//! symplectic-structure-preserving diagonal scaling, compress away the `m`
//! input columns, run faer's complex QZ, reorder the generalized Schur form so
//! that the stable eigenvalues come first (faer has no reordering, so the
//! swaps are implemented here after LAPACK's `ztgex2`/`ztgsen`), and read `X`
//! off the leading `n` columns of the right Schur vectors.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::gevd::gen_hessenberg::{self, GeneralizedHessenbergParams};
use faer::linalg::gevd::{qz_cplx, ComputeEigenvectors, GeneralizedSchurParams};
use faer::linalg::solvers::Solve;
use faer::{c64, Auto, Col, Mat, MatRef, Par};

/// Why the ordered-QZ path produced no candidate solution.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum QzFailure {
    /// faer's QZ iteration left the pencil non-triangular (or failed internally).
    NoConvergence,
    /// the pencil does not split into n stable and n unstable eigenvalues
    ///
    /// `stable` counts eigenvalues strictly inside the unit circle (outside the
    /// tolerance band around it). `closest_modulus` is the modulus of the
    /// eigenvalue closest to the unit circle (`NaN` if the pencil is singular,
    /// i.e. some `alpha` and `beta` both vanish). `stable == n` means the count
    /// was right but the selected subspace was not the real Lagrangian one a
    /// stabilizing solution requires, which happens when eigenvalues sit on or
    /// next to the circle and are split wrongly by rounding.
    NotSeparated {
        stable: usize,
        n: usize,
        closest_modulus: f64,
    },
    /// an exchange of adjacent eigenvalues failed `ztgex2`'s stability test.
    SwapFailed,
    /// the leading block `U1` of the stable basis is (numerically) singular;
    /// `rcond` is its reciprocal 2-norm condition number.
    SingularBasis { rcond: f64 },
    /// the computed solution (or the pencil built from the data) is not finite.
    NotFinite,
    /// a stop request ([`crate::interrupt`]) ended the computation.
    Interrupted,
}

impl std::fmt::Display for QzFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            QzFailure::NoConvergence => write!(f, "the QZ iteration on the extended Riccati pencil did not converge"),
            QzFailure::NotSeparated {
                stable,
                n,
                closest_modulus,
            } if stable == n => write!(
                f,
                "the {n} selected stable eigenvalues do not span a real Lagrangian subspace, \
                 so eigenvalues are too close to the unit circle for a stabilizing solution \
                 (the eigenvalue closest to the circle has modulus {closest_modulus})"
            ),
            QzFailure::NotSeparated {
                stable,
                n,
                closest_modulus,
            } => write!(
                f,
                "{stable} eigenvalues of the extended Riccati pencil lie strictly inside the \
                 unit circle but a stabilizing solution needs exactly {n}, so none exists \
                 (the eigenvalue closest to the circle has modulus {closest_modulus})"
            ),
            QzFailure::SwapFailed => write!(
                f,
                "reordering the generalized Schur form failed: an eigenvalue exchange \
                 did not pass the backward-stability test"
            ),
            QzFailure::SingularBasis { rcond } => write!(
                f,
                "the stable deflating subspace has a singular leading block U1 \
                 (reciprocal condition number {rcond:.3e}), so X = U2 U1^-1 is not defined"
            ),
            QzFailure::NotFinite => {
                write!(f, "the ordered-QZ computation produced non-finite values")
            }
            QzFailure::Interrupted => write!(f, "the ordered-QZ computation was interrupted"),
        }
    }
}

/// Relative half-width of the band `| |alpha| - |beta| | <= tol * |beta|` in
/// which an eigenvalue is treated as lying on the unit circle.
///
/// Eigenvalues on the circle come in defective pairs `(lambda, 1/conj(lambda))`
/// which rounding splits by about `sqrt(eps)`, so anything narrower would let
/// such a pair masquerade as one stable and one unstable eigenvalue; anything
/// much wider would reject fast-sampled plants whose closed-loop poles are
/// legitimately within `1e-6` of the circle.
pub(crate) const UNIT_CIRCLE_TOL: f64 = 1e-7;

/// `U1` with a reciprocal condition below this is treated as singular (scipy
/// uses `eps`; we allow for the `n` in the error growth of the solve).
fn min_rcond(n: usize) -> f64 {
    f64::EPSILON * n as f64
}

/// Upper bound on balancing sweeps; LAPACK's loop terminates on its own, this
/// only guarantees it.
const MAX_BALANCE_SWEEPS: usize = 100;

/// Largest balancing exponent (scale factor `2^256`), keeping the scaled
/// pencil far from overflow.
const MAX_BALANCE_EXP: i32 = 256;

/// A complex generalized Schur form `M = Q S Z^H`, `N = Q T Z^H` with `S`, `T`
/// upper triangular and `Q`, `Z` unitary.
struct GeneralizedSchur {
    s: Mat<c64>,
    t: Mat<c64>,
    q: Mat<c64>,
    z: Mat<c64>,
}

/// Solves `X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')` for the
/// stabilizing `X` via the ordered generalized Schur form of the extended pencil
///
/// ```text
///       [  A  0  B ]        [ I   0   0 ]
///   H = [ -Q  I -S ],   J = [ 0   A'  0 ],    H v = lambda J v.
///       [  S' 0  R ]        [ 0  -B'  0 ]
/// ```
///
/// After compressing the last `m` columns away the pencil is `2n x 2n`; its
/// eigenvalues come in pairs `(lambda, 1/conj(lambda))`, and if the `n`
/// eigenvalues inside the unit circle span the columns `[U1; U2]` of the right
/// Schur vectors, then `X = U2 U1^-1`, and `A - B K`, `K = (B'XB + R)^-1 (B'XA + S')`,
/// has exactly those eigenvalues.
///
/// `R` may be indefinite or singular. The returned `X` is symmetrized but not
/// verified: the caller checks the residual and closed-loop stability.
pub(crate) fn dare_qz(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
) -> Result<Mat<f64>, QzFailure> {
    let n = a.nrows();
    let (mut h, mut j) = extended_pencil(a, b, q, r, s);
    let log_scale = symplectic_scaling(h.as_ref(), j.as_ref(), n);
    apply_scaling(&mut h, &mut j, &log_scale);
    let (m_pencil, n_pencil) = compress(h.as_ref(), j.as_ref(), n);
    let mut schur = stoppable_qz(m_pencil, n_pencil)?;
    let split = split_spectrum(&schur, n)?;
    reorder(&mut schur, &split.select)?;
    if !leading_block_is_stable(&schur, n) {
        return Err(QzFailure::SwapFailed);
    }
    let scaled_x = basis_to_x(schur.z.as_ref(), n, split.closest_modulus)?;
    // Undo the balancing: the basis of the scaled pencil is D [U1; U2] with
    // D = diag(D1, D1^-1, D3), hence X = D1 X_scaled D1.
    let x = Mat::from_fn(n, n, |i, k| scaled_x[(i, k)] * pow2(log_scale[i]) * pow2(log_scale[k]));
    if !x.is_all_finite() {
        return Err(QzFailure::NotFinite);
    }
    Ok(x)
}

/// Builds the `(2n+m) x (2n+m)` extended pencil `(H, J)` of the generalized DARE.
fn extended_pencil(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let dim = 2 * n + m;
    let mut h = Mat::<f64>::zeros(dim, dim);
    let mut j = Mat::<f64>::zeros(dim, dim);
    for i in 0..n {
        for k in 0..n {
            h[(i, k)] = a[(i, k)];
            h[(n + i, k)] = -q[(i, k)];
            j[(n + i, n + k)] = a[(k, i)];
        }
        h[(n + i, n + i)] = 1.0;
        j[(i, i)] = 1.0;
        for k in 0..m {
            h[(i, 2 * n + k)] = b[(i, k)];
            h[(n + i, 2 * n + k)] = -s[(i, k)];
            h[(2 * n + k, i)] = s[(i, k)];
            j[(2 * n + k, n + i)] = -b[(i, k)];
        }
    }
    for k in 0..m {
        for l in 0..m {
            h[(2 * n + k, 2 * n + l)] = r[(k, l)];
        }
    }
    (h, j)
}

/// `2^e`, exact for the exponents used here.
fn pow2(e: i32) -> f64 {
    2f64.powi(e)
}

/// Computes `log2` of a diagonal scaling `D = diag(D1, D1^-1, D3)` that
/// balances `|H| + |J|` (as scipy does before its QZ).
///
/// First an unconstrained power-of-two balancing `T^-1 W T` is computed with
/// LAPACK `dgebal`'s scaling loop on `W = |H| + |J|` with its diagonal removed
/// (the diagonal is unaffected by scaling and would only mask imbalance).
/// Then `log2 D` is fitted to `-log2 T + c` in least squares under the
/// constraint that the `x` and costate blocks get reciprocal scalings, which
/// keeps `X = D1 X_scaled D1` a congruence (Benner's symplectic balancing).
/// Powers of two make the scaling exact.
fn symplectic_scaling(h: MatRef<'_, f64>, j: MatRef<'_, f64>, n: usize) -> Vec<i32> {
    let dim = h.nrows();
    let mut w = Mat::from_fn(
        dim,
        dim,
        |i, k| {
            if i == k {
                0.0
            } else {
                h[(i, k)].abs() + j[(i, k)].abs()
            }
        },
    );
    let mut e = vec![0i32; dim];
    for _ in 0..MAX_BALANCE_SWEEPS {
        let mut changed = false;
        for i in 0..dim {
            let c = w.col(i).norm_l2();
            let r = w.row(i).norm_l2();
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            let (mut cs, mut rs, mut k) = (c, r, 0i32);
            while cs < rs / 2.0 && e[i] + k < MAX_BALANCE_EXP {
                cs *= 2.0;
                rs /= 2.0;
                k += 1;
            }
            while cs / 2.0 >= rs && e[i] + k > -MAX_BALANCE_EXP {
                cs /= 2.0;
                rs *= 2.0;
                k -= 1;
            }
            // dgebal's 0.95 rule: only rescale when it clearly helps, which is
            // also what makes the sweeps terminate.
            if k == 0 || cs + rs >= 0.95 * (c + r) {
                continue;
            }
            let f = pow2(k);
            for l in 0..dim {
                w[(l, i)] *= f;
                w[(i, l)] /= f;
            }
            e[i] += k;
            changed = true;
        }
        if !changed {
            break;
        }
    }
    let mut log_d = vec![0i32; dim];
    let mut c_sum = 0.0;
    for i in 0..n {
        let half = (f64::from(e[n + i]) - f64::from(e[i])) / 2.0;
        let si = half.round() as i32;
        log_d[i] = si;
        log_d[n + i] = -si;
        c_sum += (f64::from(e[i]) + f64::from(e[n + i])) / 2.0;
    }
    let c = c_sum / n as f64;
    for k in 2 * n..dim {
        log_d[k] = (c - f64::from(e[k])).round() as i32;
    }
    log_d
}

/// Applies the similarity `H <- D H D^-1`, `J <- D J D^-1`, `D = diag(2^log_d)`.
fn apply_scaling(h: &mut Mat<f64>, j: &mut Mat<f64>, log_d: &[i32]) {
    let dim = h.nrows();
    for k in 0..dim {
        for i in 0..dim {
            let f = pow2(log_d[i] - log_d[k]);
            h[(i, k)] *= f;
            j[(i, k)] *= f;
        }
    }
}

/// Removes the input variables: with `[B; -S; R]` (the last `m` columns of the
/// scaled `H`) `= Q_c R_c`, the rows of `Q_c^T` beyond the first `m` annihilate
/// those columns (the last `m` columns of `J` are zero), leaving the `2n x 2n`
/// pencil `(Q_2^T H[:, :2n], Q_2^T J[:, :2n])` with the same finite deflating
/// subspaces in the `(x, costate)` coordinates.
fn compress(h: MatRef<'_, f64>, j: MatRef<'_, f64>, n: usize) -> (Mat<f64>, Mat<f64>) {
    let dim = h.nrows();
    let m = dim - 2 * n;
    let q_full = h.subcols(2 * n, m).qr().compute_Q();
    let q2 = q_full.as_ref().subcols(m, 2 * n);
    let mp = q2.transpose() * h.subcols(0, 2 * n);
    let np = q2.transpose() * j.subcols(0, 2 * n);
    (mp, np)
}

/// [`qz`], returning [`QzFailure::Interrupted`] within one poll interval of a stop request
/// even while faer's QZ runs, which has no checkpoints (large pencils only; see
/// [`crate::interrupt::abandonable_for`]).
fn stoppable_qz(m: Mat<f64>, nmat: Mat<f64>) -> Result<GeneralizedSchur, QzFailure> {
    crate::interrupt::abandonable_for(m.nrows(), move || qz(m.as_ref(), nmat.as_ref()))
        .unwrap_or(Err(QzFailure::Interrupted))
}

/// Complex QZ of the real pencil `(M, N)`, mirroring faer's `gevd_cplx`
/// preparation: triangularize `N` by QR, reduce to Hessenberg-triangular form,
/// then run the QZ iteration, accumulating `Q` and `Z`.
fn qz(m: MatRef<'_, f64>, nmat: MatRef<'_, f64>) -> Result<GeneralizedSchur, QzFailure> {
    let dim = m.nrows();
    if !(m.is_all_finite() && nmat.is_all_finite()) {
        return Err(QzFailure::NotFinite);
    }
    // Real QR first: it is cheaper than a complex one and the pencil is real.
    let qr = nmat.qr();
    let qn = qr.compute_Q();
    let rn = qr.R();
    let m1 = qn.transpose() * m;
    let mut s = Mat::from_fn(dim, dim, |i, k| c64::new(m1[(i, k)], 0.0));
    let mut t = Mat::from_fn(
        dim,
        dim,
        |i, k| {
            if i <= k {
                c64::new(rn[(i, k)], 0.0)
            } else {
                c64::ZERO
            }
        },
    );
    let mut q = Mat::from_fn(dim, dim, |i, k| c64::new(qn[(i, k)], 0.0));
    let mut z = Mat::<c64>::identity(dim, dim);
    let mut alpha = Col::<c64>::zeros(dim);
    let mut beta = Col::<c64>::zeros(dim);

    let hess_params = <GeneralizedHessenbergParams as Auto<c64>>::auto();
    let mut schur_params = <GeneralizedSchurParams as Auto<c64>>::auto();
    // Always take faer's unblocked QZ (the zhgeqz algorithm behind LAPACK's
    // zgges, which scipy uses). faer's blocked multishift/AED path, taken
    // from dimension 75 up, took ~400 s on a random 76x76 pencil in a test
    // build against ~5 s unblocked, and was less accurate (residual 2e-11 vs
    // 3e-13 on the n = 40 test below).
    schur_params.blocking_threshold = usize::MAX;
    let req = StackReq::any_of(&[
        gen_hessenberg::generalized_hessenberg_scratch::<c64>(dim, hess_params),
        qz_cplx::hessenberg_to_qz_scratch::<c64>(dim, Par::Seq, schur_params),
    ]);
    let mut buf = MemBuffer::new(req);
    // faer signals nothing on non-convergence and asserts internally; a panic
    // must not reach Python, so any internal panic is reported as a failure
    // to converge, and convergence is judged from the output below.
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let stack = MemStack::new(&mut buf);
        gen_hessenberg::generalized_hessenberg(
            s.as_mut(),
            t.as_mut(),
            Some(q.as_mut()),
            Some(z.as_mut()),
            Par::Seq,
            stack,
            hess_params,
        );
        qz_cplx::hessenberg_to_qz(
            s.as_mut(),
            t.as_mut(),
            Some(q.as_mut()),
            Some(z.as_mut()),
            alpha.as_mut(),
            beta.as_mut(),
            ComputeEigenvectors::Yes,
            Par::Seq,
            schur_params,
            stack,
        );
    }));
    if run.is_err() {
        return Err(QzFailure::NoConvergence);
    }
    if !(s.is_all_finite() && t.is_all_finite() && q.is_all_finite() && z.is_all_finite()) {
        return Err(QzFailure::NotFinite);
    }
    make_triangular(&mut s)?;
    make_triangular(&mut t)?;
    Ok(GeneralizedSchur { s, t, q, z })
}

/// Checks that the strictly lower part of a QZ output is negligible and
/// zeroes it; faer's QZ deflates by writing exact zeros, so anything left is
/// an unconverged subdiagonal.
fn make_triangular(mat: &mut Mat<c64>) -> Result<(), QzFailure> {
    let dim = mat.nrows();
    let tol = f64::EPSILON * mat.norm_l2();
    for k in 0..dim {
        for i in k + 1..dim {
            if mat[(i, k)].norm() > tol {
                return Err(QzFailure::NoConvergence);
            }
            mat[(i, k)] = c64::ZERO;
        }
    }
    Ok(())
}

/// Where a generalized eigenvalue `alpha / beta` lies relative to the unit circle.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Side {
    Inside,
    Outside,
    /// within [`UNIT_CIRCLE_TOL`] of the circle, or `0/0` (singular pencil).
    Undecided,
}

/// Classifies `alpha / beta` without dividing, so infinite eigenvalues
/// (`beta = 0`, from singular `R`) are simply outside. `tiny_*` are the
/// magnitudes below which `alpha`/`beta` are indistinguishable from zero.
fn classify(alpha: c64, beta: c64, tiny_a: f64, tiny_b: f64) -> Side {
    let (a, b) = (alpha.norm(), beta.norm());
    if a <= tiny_a && b <= tiny_b {
        Side::Undecided
    } else if a < b * (1.0 - UNIT_CIRCLE_TOL) {
        Side::Inside
    } else if a > b * (1.0 + UNIT_CIRCLE_TOL) {
        Side::Outside
    } else {
        Side::Undecided
    }
}

/// The stable/unstable split of a triangular pencil's diagonal.
struct Split {
    /// `select[k]`: diagonal entry `k` is inside the unit circle.
    select: Vec<bool>,
    /// modulus of the eigenvalue closest to the unit circle (`NaN` for `0/0`).
    closest_modulus: f64,
}

/// Selects the eigenvalues inside the unit circle and checks that there are
/// exactly `n` of them and none on (or indistinguishably near) the circle.
fn split_spectrum(g: &GeneralizedSchur, n: usize) -> Result<Split, QzFailure> {
    let dim = g.s.nrows();
    let tiny_a = 100.0 * dim as f64 * f64::EPSILON * g.s.norm_l2();
    let tiny_b = 100.0 * dim as f64 * f64::EPSILON * g.t.norm_l2();
    let mut select = Vec::with_capacity(dim);
    let mut undecided = false;
    let mut closest_modulus = f64::INFINITY;
    let mut closest_distance = f64::INFINITY;
    for k in 0..dim {
        let (alpha, beta) = (g.s[(k, k)], g.t[(k, k)]);
        let side = classify(alpha, beta, tiny_a, tiny_b);
        undecided |= side == Side::Undecided;
        select.push(side == Side::Inside);
        let (a, b) = (alpha.norm(), beta.norm());
        let modulus = if a <= tiny_a && b <= tiny_b { f64::NAN } else { a / b };
        // distance from the circle on a log scale, so lambda and 1/lambda tie
        let distance = if modulus.is_nan() { -1.0 } else { modulus.ln().abs() };
        if distance < closest_distance {
            closest_distance = distance;
            closest_modulus = modulus;
        }
    }
    let stable = select.iter().filter(|&&x| x).count();
    if undecided || stable != n {
        return Err(QzFailure::NotSeparated {
            stable,
            n,
            closest_modulus,
        });
    }
    Ok(Split {
        select,
        closest_modulus,
    })
}

/// Moves the selected diagonal entries to the top, preserving their relative
/// order, by adjacent swaps (the `ztgsen` bubble with `ztgexc` unrolled).
///
/// Entries between the insertion point `ks` and `k` are all unselected, so
/// moving entry `k` up does not disturb the positions still to be examined
/// and `select` can be read in its original order.
fn reorder(g: &mut GeneralizedSchur, select: &[bool]) -> Result<(), QzFailure> {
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

/// After reordering, checks that the leading `n` diagonal entries really are
/// the stable ones (a swap perturbs eigenvalues by `O(eps)`, which must not
/// move one across the circle).
fn leading_block_is_stable(g: &GeneralizedSchur, n: usize) -> bool {
    let dim = g.s.nrows();
    let tiny_a = 100.0 * dim as f64 * f64::EPSILON * g.s.norm_l2();
    let tiny_b = 100.0 * dim as f64 * f64::EPSILON * g.t.norm_l2();
    (0..dim).all(|k| {
        let side = classify(g.s[(k, k)], g.t[(k, k)], tiny_a, tiny_b);
        (side == Side::Inside) == (k < n)
    })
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

/// Recovers `X = U2 U1^-1` from the leading `n` right Schur vectors
/// `[U1; U2]` of the reordered pencil.
///
/// Besides `U1`'s conditioning, two structural properties of a genuine
/// stabilizing subspace are checked, because a mis-split spectrum (pairs on
/// or near the unit circle) passes the eigenvalue count but fails them:
/// `U1^H U2` must be Hermitian (the subspace is Lagrangian, scipy's test) and
/// `X` must be real (the subspace is closed under conjugation).
fn basis_to_x(z: MatRef<'_, c64>, n: usize, closest_modulus: f64) -> Result<Mat<f64>, QzFailure> {
    let u1 = z.submatrix(0, 0, n, n);
    let u2 = z.submatrix(n, 0, n, n);
    let not_separated = QzFailure::NotSeparated {
        stable: n,
        n,
        closest_modulus,
    };

    let sv = u1.singular_values().map_err(|_| QzFailure::NoConvergence)?;
    let (Some(&smax), Some(&smin)) = (sv.first(), sv.last()) else {
        return Err(QzFailure::SingularBasis { rcond: 0.0 });
    };
    let rcond = if smax > 0.0 { smin / smax } else { 0.0 };
    if rcond.is_nan() || rcond < min_rcond(n) {
        return Err(QzFailure::SingularBasis { rcond });
    }

    let w = u1.adjoint() * u2;
    let asym = (&w - w.adjoint()).norm_l2();
    if asym > (1e3 * f64::EPSILON).max(0.1 * w.norm_l2()) {
        return Err(not_separated);
    }

    // X U1 = U2
    let xc = u1.full_piv_lu().rsolve(u2);
    if !xc.is_all_finite() {
        return Err(QzFailure::NotFinite);
    }
    let re = Mat::from_fn(n, n, |i, k| xc[(i, k)].re);
    let im = Mat::from_fn(n, n, |i, k| xc[(i, k)].im);
    // rounding leaves an imaginary part of order eps / rcond; anything far
    // beyond that means the subspace is not conjugation-closed
    let im_tol = 1e-8f64.max(100.0 * f64::EPSILON / rcond);
    if im.norm_l2() > im_tol * re.norm_l2().max(f64::MIN_POSITIVE) {
        return Err(not_separated);
    }
    Ok(Mat::from_fn(n, n, |i, k| 0.5 * (re[(i, k)] + re[(k, i)])))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rand_mat(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> Mat<f64> {
        Mat::from_fn(rows, cols, |_, _| rng.gen_range(-1.0..1.0))
    }

    /// `K = (B'XB + R)^-1 (B'XA + S')`, computed independently of the solver.
    fn gain(a: &Mat<f64>, b: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>, x: &Mat<f64>) -> Mat<f64> {
        let g = b.transpose() * x * b + r;
        let rhs = b.transpose() * x * a + s.transpose();
        g.full_piv_lu().solve(&rhs)
    }

    /// `||X - (Q + A'XA - (A'XB+S) K)||_F / (||X|| + ||Q|| + ||A'XA||)`.
    fn rel_residual(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>, x: &Mat<f64>) -> f64 {
        let k = gain(a, b, r, s, x);
        let axa = a.transpose() * x * a;
        let rhs = q + &axa - (a.transpose() * x * b + s) * &k;
        (x - &rhs).norm_l2() / (x.norm_l2() + q.norm_l2() + axa.norm_l2())
    }

    fn spectral_radius(m: &Mat<f64>) -> f64 {
        match m.eigenvalues() {
            Ok(ev) => ev.iter().map(|z| z.norm()).fold(0.0, f64::max),
            Err(e) => panic!("eigenvalues failed: {e:?}"),
        }
    }

    fn closed_loop_radius(a: &Mat<f64>, b: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>, x: &Mat<f64>) -> f64 {
        spectral_radius(&(a - b * gain(a, b, r, s, x)))
    }

    fn solve(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>) -> Mat<f64> {
        match dare_qz(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref()) {
            Ok(x) => x,
            Err(e) => panic!("dare_qz failed: {e}"),
        }
    }

    /// `(A, B, Q, R, S)`.
    type System = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

    /// A random system with `[Q S; S' R] > 0` and generic (hence
    /// controllable) `B`, and `A` scaled so that it is typically unstable.
    fn random_system(rng: &mut ChaCha8Rng, n: usize, m: usize) -> System {
        let a = rand_mat(rng, n, n) * faer::Scale(1.4 / (n as f64 / 3.0).sqrt());
        let b = rand_mat(rng, n, m);
        let g = rand_mat(rng, n + m, n + m);
        let w = &g * g.transpose() + Mat::<f64>::identity(n + m, n + m) * faer::Scale(0.1);
        let q = w.submatrix(0, 0, n, n).to_owned();
        let s = w.submatrix(0, n, n, m).to_owned();
        let r = w.submatrix(n, n, m, m).to_owned();
        (a, b, q, r, s)
    }

    #[test]
    fn scalar_closed_form_golden_ratio() {
        let one = Mat::<f64>::identity(1, 1);
        let x = solve(&one, &one, &one, &one, &Mat::zeros(1, 1));
        let golden = (1.0 + 5f64.sqrt()) / 2.0;
        assert!((x[(0, 0)] - golden).abs() < 1e-13, "x = {}", x[(0, 0)]);
    }

    #[test]
    fn random_stabilizable_systems() {
        // Every m for small n; for larger n one m each (cycling through 1..=4),
        // because faer's QZ is monomorphized into this crate and runs
        // unoptimized in test builds.
        let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_2024);
        let mut worst = 0.0f64;
        let mut worst_rho = 0.0f64;
        let mut cases = 0;
        let mut unstable_plants = 0;
        for n in 1..=30usize {
            let ms: Vec<usize> = if n <= 12 { (1..=4).collect() } else { vec![1 + n % 4] };
            for m in ms {
                let (a, b, q, r, s) = random_system(&mut rng, n, m);
                if spectral_radius(&a) >= 1.0 {
                    unstable_plants += 1;
                }
                let x = solve(&a, &b, &q, &r, &s);
                let res = rel_residual(&a, &b, &q, &r, &s, &x);
                let rho = closed_loop_radius(&a, &b, &r, &s, &x);
                assert!(res < 1e-9, "n={n} m={m}: residual {res:e}");
                assert!(rho < 1.0, "n={n} m={m}: closed-loop radius {rho}");
                assert!((&x - x.transpose()).norm_l2() == 0.0);
                worst = worst.max(res);
                worst_rho = worst_rho.max(rho);
                cases += 1;
            }
        }
        println!(
            "{cases} cases: max relative residual {worst:.3e}, max closed-loop radius \
             {worst_rho:.4}, {unstable_plants} open-loop unstable"
        );
        assert!(2 * unstable_plants > cases, "test should exercise unstable plants");
    }

    #[test]
    fn larger_system_above_blocking_threshold() {
        // 2n = 80 is above faer's default QZ blocking threshold (75), so this
        // exercises the unblocked override and the blocked Hessenberg reduction.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (a, b, q, r, s) = random_system(&mut rng, 40, 3);
        let x = solve(&a, &b, &q, &r, &s);
        let res = rel_residual(&a, &b, &q, &r, &s, &x);
        println!("n=40 relative residual {res:.3e}");
        assert!(res < 1e-9, "residual {res:e}");
        assert!(closed_loop_radius(&a, &b, &r, &s, &x) < 1.0);
    }

    #[test]
    fn badly_scaled_system() {
        // state coordinates differing by 1e4 in scale exercise the balancing
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (a, b, q, r, s) = random_system(&mut rng, 6, 2);
        let d = Mat::from_fn(6, 6, |i, k| if i == k { 10f64.powi(i as i32 - 2) } else { 0.0 });
        let dinv = Mat::from_fn(6, 6, |i, k| if i == k { 10f64.powi(2 - i as i32) } else { 0.0 });
        // x_new = D x: A -> D A D^-1, B -> D B, Q -> D^-1 Q D^-1, S -> D^-1 S
        let a2 = &d * &a * &dinv;
        let b2 = &d * &b;
        let q2 = &dinv * &q * &dinv;
        let s2 = &dinv * &s;
        let x2 = solve(&a2, &b2, &q2, &r, &s2);
        let res = rel_residual(&a2, &b2, &q2, &r, &s2, &x2);
        assert!(res < 1e-9, "residual {res:e}");
        assert!(closed_loop_radius(&a2, &b2, &r, &s2, &x2) < 1.0);
        // and it is the congruent image of the unscaled solution
        let x = solve(&a, &b, &q, &r, &s);
        let back = &d * &x2 * &d;
        assert!((&back - &x).norm_l2() < 1e-8 * x.norm_l2());
    }

    #[test]
    fn h_infinity_game_indefinite_r() {
        // B = [Bw Bu], R = blkdiag(-gamma^2, 1): the DARE of the full-information
        // H-infinity game; gamma well above the optimal attenuation level.
        let a = Mat::from_fn(3, 3, |i, k| match (i, k) {
            (0, 0) => 1.1,
            (0, 1) => 0.3,
            (1, 1) => 0.9,
            (1, 2) => 0.5,
            (2, 0) => -0.2,
            (2, 2) => 1.05,
            _ => 0.0,
        });
        let b = Mat::from_fn(3, 2, |i, k| match (i, k) {
            (0, 0) => 0.3,
            (1, 0) => 0.1,
            (2, 0) => 0.2,
            (1, 1) => 1.0,
            (2, 1) => 0.4,
            _ => 0.0,
        });
        let q = Mat::<f64>::identity(3, 3);
        let s = Mat::<f64>::zeros(3, 2);
        for gamma in [3.0, 5.0, 20.0] {
            let r = Mat::from_fn(2, 2, |i, k| match (i, k) {
                (0, 0) => -gamma * gamma,
                (1, 1) => 1.0,
                _ => 0.0,
            });
            let x = solve(&a, &b, &q, &r, &s);
            let res = rel_residual(&a, &b, &q, &r, &s, &x);
            let rho = closed_loop_radius(&a, &b, &r, &s, &x);
            println!("gamma={gamma}: residual {res:.3e}, closed-loop radius {rho:.4}");
            assert!(res < 1e-9, "gamma={gamma}: residual {res:e}");
            assert!(rho < 1.0, "gamma={gamma}: radius {rho}");
            // saddle-point solution: X >= 0, and the maximizing player's block
            // of B'XB + R stays negative definite
            let bxb = b.transpose() * &x * &b + &r;
            assert!(bxb[(0, 0)] < 0.0 && bxb[(1, 1)] > 0.0);
            match x.self_adjoint_eigenvalues(faer::Side::Lower) {
                Ok(ev) => assert!(ev.iter().all(|&e| e > 0.0)),
                Err(e) => panic!("{e:?}"),
            }
        }
    }

    #[test]
    fn singular_r_deadbeat() {
        // R = 0, B = I: X = Q + A'XA - A'XA = Q and K = A (deadbeat).
        let a = Mat::from_fn(2, 2, |i, k| [[0.5, 1.0], [0.0, 0.8]][i][k]);
        let b = Mat::<f64>::identity(2, 2);
        let q = Mat::<f64>::identity(2, 2);
        let r = Mat::<f64>::zeros(2, 2);
        let s = Mat::<f64>::zeros(2, 2);
        let x = solve(&a, &b, &q, &r, &s);
        assert!((&x - &q).norm_l2() < 1e-12, "x = {x:?}");
        assert!(closed_loop_radius(&a, &b, &r, &s, &x) < 1e-6);
    }

    #[test]
    fn singular_r_single_input() {
        // R = 0 with one input: needs B'XB > 0, which Q > 0 provides.
        let a = Mat::from_fn(2, 2, |i, k| [[1.2, 1.0], [0.0, 0.8]][i][k]);
        let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
        let q = Mat::<f64>::identity(2, 2);
        let r = Mat::<f64>::zeros(1, 1);
        let s = Mat::<f64>::zeros(2, 1);
        let x = solve(&a, &b, &q, &r, &s);
        let res = rel_residual(&a, &b, &q, &r, &s, &x);
        assert!(res < 1e-12, "residual {res:e}");
        assert!(closed_loop_radius(&a, &b, &r, &s, &x) < 1.0);
    }

    fn expect_not_separated(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>) -> f64 {
        let s = Mat::<f64>::zeros(b.nrows(), b.ncols());
        match dare_qz(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref()) {
            Err(QzFailure::NotSeparated {
                stable,
                n,
                closest_modulus,
            }) => {
                assert_eq!(n, a.nrows());
                assert!(stable < n);
                closest_modulus
            }
            other => panic!("expected NotSeparated, got {other:?}"),
        }
    }

    #[test]
    fn undriven_mode_on_unit_circle_is_rejected() {
        // x2 is neither driven nor penalized and sits at eigenvalue 1.
        let a = Mat::<f64>::identity(2, 2);
        let b = Mat::from_fn(2, 1, |i, _| [1.0, 0.0][i]);
        let q = Mat::<f64>::zeros(2, 2);
        let r = Mat::<f64>::identity(1, 1);
        let modulus = expect_not_separated(&a, &b, &q, &r);
        assert!((modulus - 1.0).abs() < 1e-12, "{modulus}");
    }

    #[test]
    fn hidden_jordan_block_on_unit_circle_is_rejected() {
        // An undriven double integrator in rotated coordinates: rounding splits
        // its defective eigenvalue 1 by ~1e-8, which the tolerance band must
        // still recognize as the unit circle.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let a0 = Mat::from_fn(3, 3, |i, k| [[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]][i][k]);
        let b0 = Mat::from_fn(3, 1, |i, _| [0.0, 0.0, 1.0][i]);
        for _ in 0..3 {
            let o = rand_mat(&mut rng, 3, 3).qr().compute_Q();
            let a = &o * &a0 * o.transpose();
            let b = &o * &b0;
            let modulus = expect_not_separated(&a, &b, &Mat::zeros(3, 3), &Mat::identity(1, 1));
            assert!((modulus - 1.0).abs() < UNIT_CIRCLE_TOL, "{modulus}");
        }
    }

    #[test]
    fn unreachable_unstable_mode_is_rejected() {
        // Not stabilizable: the stable half pairs 1/2 (from the mode at 2) with
        // a costate direction only, so U1 is singular.
        let a = Mat::from_fn(2, 2, |i, k| [[0.5, 0.0], [0.0, 2.0]][i][k]);
        let b = Mat::from_fn(2, 1, |i, _| [1.0, 0.0][i]);
        let q = Mat::<f64>::zeros(2, 2);
        let r = Mat::<f64>::identity(1, 1);
        let s = Mat::<f64>::zeros(2, 1);
        match dare_qz(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref()) {
            Err(QzFailure::SingularBasis { rcond }) => assert!(rcond < 1e-12),
            other => panic!("expected SingularBasis, got {other:?}"),
        }
    }

    #[test]
    fn pole_near_unit_circle_is_still_solved() {
        // scalar, A = 1 - 1e-6 with weak input: closed-loop pole 1 - 1.4e-6,
        // outside the tolerance band, so this must succeed
        let a = Mat::from_fn(1, 1, |_, _| 1.0 - 1e-6);
        let b = Mat::from_fn(1, 1, |_, _| 1e-3);
        let q = Mat::from_fn(1, 1, |_, _| 1e-6);
        let r = Mat::<f64>::identity(1, 1);
        let s = Mat::<f64>::zeros(1, 1);
        let x = solve(&a, &b, &q, &r, &s);
        assert!(rel_residual(&a, &b, &q, &r, &s, &x) < 1e-12);
        assert!(closed_loop_radius(&a, &b, &r, &s, &x) < 1.0);
    }

    #[test]
    fn reorder_preserves_pencil_and_orders_spectrum() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for dim in [2usize, 5, 12, 40] {
            let m = rand_mat(&mut rng, dim, dim);
            let nm = rand_mat(&mut rng, dim, dim);
            let mut g = match qz(m.as_ref(), nm.as_ref()) {
                Ok(g) => g,
                Err(e) => panic!("{e}"),
            };
            let before: Vec<c64> = (0..dim).map(|k| g.s[(k, k)] / g.t[(k, k)]).collect();
            let select: Vec<bool> = before.iter().map(|l| l.norm() < 1.0).collect();
            let count = select.iter().filter(|&&x| x).count();
            if let Err(e) = reorder(&mut g, &select) {
                panic!("{e}");
            }
            let mc = Mat::from_fn(dim, dim, |i, k| c64::new(m[(i, k)], 0.0));
            let nc = Mat::from_fn(dim, dim, |i, k| c64::new(nm[(i, k)], 0.0));
            let err_m = (&g.q * &g.s * g.z.adjoint() - &mc).norm_l2() / mc.norm_l2();
            let err_n = (&g.q * &g.t * g.z.adjoint() - &nc).norm_l2() / nc.norm_l2();
            assert!(err_m < 1e-13 && err_n < 1e-13, "{err_m:e} {err_n:e}");
            let eye = Mat::<c64>::identity(dim, dim);
            assert!((g.q.adjoint() * &g.q - &eye).norm_l2() < 1e-13);
            assert!((g.z.adjoint() * &g.z - &eye).norm_l2() < 1e-13);
            for k in 0..dim {
                for i in k + 1..dim {
                    assert!(g.s[(i, k)] == c64::ZERO && g.t[(i, k)] == c64::ZERO);
                }
                let lambda = g.s[(k, k)] / g.t[(k, k)];
                assert_eq!(lambda.norm() < 1.0, k < count, "dim={dim} k={k}");
            }
            // same multiset of eigenvalues
            for l in &before {
                let found = (0..dim).any(|k| (g.s[(k, k)] / g.t[(k, k)] - l).norm() < 1e-9 * (1.0 + l.norm()));
                assert!(found, "eigenvalue {l} lost");
            }
        }
    }

    #[test]
    fn display_messages_carry_figures() {
        let msg = QzFailure::NotSeparated {
            stable: 1,
            n: 2,
            closest_modulus: 1.0,
        }
        .to_string();
        assert!(msg.contains('1') && msg.contains('2'));
        let msg = QzFailure::SingularBasis { rcond: 1e-17 }.to_string();
        assert!(msg.contains("1.000e-17"), "{msg}");
    }
}
