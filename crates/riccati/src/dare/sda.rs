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
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting as lu;
use faer::linalg::matmul::matmul;
use faer::prelude::*;
use faer::{Accum, Mat, MatMut, MatRef};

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
    /// The host asked to stop ([`crate::interrupt`]).
    Interrupted,
}

impl std::fmt::Display for SdaFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::SingularR => write!(f, "needs R invertible and R is (nearly) singular"),
            Self::Interrupted => write!(f, "interrupted"),
            Self::Breakdown { iteration } => {
                write!(f, "broke down at iteration {iteration} (singular I + G H)")
            }
            Self::NoConvergence {
                iterations,
                last_change,
            } => write!(
                f,
                "did not converge in {iterations} iterations (last relative change {last_change:.3e})"
            ),
        }
    }
}

/// Solve the DARE by doubling into `ws`; the unverified `X` is left in [`Workspace::x`] and the
/// iteration count is returned.
pub(crate) fn dare_sda(
    ws: &mut Workspace,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    max_iter: usize,
) -> Result<usize, SdaFailure> {
    ws.load(a, b, q, r, s)?;
    let mut last_change = f64::INFINITY;
    let (mut best, mut since_best) = (f64::INFINITY, 0);
    for k in 1..=max_iter {
        if crate::interrupt::check().is_err() {
            return Err(SdaFailure::Interrupted);
        }
        let previous = last_change;
        last_change = ws.step_h().ok_or(SdaFailure::Breakdown { iteration: k })?;
        // Before `G` and `A` are updated: the stopping step would only discard them.
        if at_rounding_level(last_change, previous) {
            return Ok(k);
        }
        if !ws.step_g_a() {
            return Err(SdaFailure::Breakdown { iteration: k });
        }
        if ws.ak.norm_max() == 0.0 {
            return Ok(k);
        }
        // Doubling's error shrinks every step while it converges (quadratically, or by half a
        // step near the unit circle); iterates that stop improving mean eigenvalues on the
        // circle, so give up early and leave the verdict to the fallback.
        if last_change < best {
            (best, since_best) = (last_change, 0);
        } else {
            since_best += 1;
            if since_best >= STAGNATION_LIMIT {
                return Err(SdaFailure::NoConvergence {
                    iterations: k,
                    last_change,
                });
            }
        }
    }
    Err(SdaFailure::NoConvergence {
        iterations: max_iter,
        last_change,
    })
}

/// Whether `H` is at rounding level after a step of relative change `change`, the step before
/// having changed it by `previous`: a change of at most `4 eps`; or, converging quadratically
/// (`d_(k+1) ~ d_k^2 / d_(k-1)`), a change of at most `sqrt(eps)` whose successor, predicted
/// from the last two, is at most `eps` (`d_k^3 / d_(k-1)^2 <= eps`): that step (a sixth of a
/// typical solve) would only confirm the candidate. Under linear convergence (a loop near the
/// circle) the prediction is `d_k / 4`, and the `4 eps` test comes first. Whether `H` is a
/// solution is not decided here: the caller's residual test and certificate judge it, as for
/// `riccati_fixed`'s doubling, which stops by the same rule.
fn at_rounding_level(change: f64, previous: f64) -> bool {
    let eps = f64::EPSILON;
    change <= 4.0 * eps
        || (change <= eps.sqrt() && previous.is_finite() && {
            let ratio = change / previous;
            ratio * ratio * change <= eps
        })
}

/// The doubling iterates and every buffer one step needs, allocated once per state dimension
/// and reused across steps and across solves: at the sizes of control problems the allocator,
/// not the arithmetic, dominates a step that allocates.
pub(crate) struct Workspace {
    ak: Mat<f64>,
    gk: Mat<f64>,
    hk: Mat<f64>,
    /// `I + G H`, then its LU factors in place.
    lu: Mat<f64>,
    /// `W^-1 [A_k  G_k]`, solved in place.
    sol: Mat<f64>,
    /// Scratch `n x n` products.
    tmp: Mat<f64>,
    next: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    stack: MemBuffer,
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("n", &self.dim())
            .finish_non_exhaustive()
    }
}

impl Workspace {
    /// Buffers for state dimension `n`.
    pub(crate) fn new(n: usize) -> Self {
        let stack = MemBuffer::new(
            lu::factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default())
                .or(lu::solve::solve_in_place_scratch::<usize, f64>(n, 2 * n, Par::Seq)),
        );
        Self {
            ak: Mat::zeros(n, n),
            gk: Mat::zeros(n, n),
            hk: Mat::zeros(n, n),
            lu: Mat::zeros(n, n),
            sol: Mat::zeros(n, 2 * n),
            tmp: Mat::zeros(n, n),
            next: Mat::zeros(n, n),
            perm: vec![0; n],
            perm_inv: vec![0; n],
            stack,
        }
    }

    /// State dimension the buffers are sized for.
    pub(crate) fn dim(&self) -> usize {
        self.ak.nrows()
    }

    /// The current `H_k`, after a successful [`dare_sda`] the candidate `X`.
    pub(crate) fn x(&self) -> MatRef<'_, f64> {
        self.hk.as_ref()
    }

    /// Load the starting triple `(Abar, G, Qbar)` of one problem into the buffers.
    fn load(
        &mut self,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: MatRef<'_, f64>,
    ) -> Result<(), SdaFailure> {
        let (abar, g, qbar) = initial_triple(a, b, q, r, s)?;
        self.ak.copy_from(&abar);
        self.gk.copy_from(&g);
        self.hk.copy_from(&qbar);
        Ok(())
    }

    /// The first half of a doubling step in place: `W = I + G H` factored, `W^-1 [A G]`, and
    /// `H` advanced; returns the relative change of `H`, or `None` on breakdown. Then
    /// [`Workspace::step_g_a`] completes the step, unless the change ends the iteration.
    fn step_h(&mut self) -> Option<f64> {
        let n = self.ak.nrows();
        // lu = I + G H, factored in place.
        self.lu.as_mut().fill(0.0);
        for i in 0..n {
            self.lu[(i, i)] = 1.0;
        }
        matmul(
            self.lu.as_mut(),
            Accum::Add,
            self.gk.as_ref(),
            self.hk.as_ref(),
            1.0,
            Par::Seq,
        );
        let (_, perm) = lu::factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.stack),
            Default::default(),
        );
        // sol = W^-1 [A_k  G_k]
        self.sol.as_mut().subcols_mut(0, n).copy_from(&self.ak);
        self.sol.as_mut().subcols_mut(n, n).copy_from(&self.gk);
        lu::solve::solve_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            self.sol.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.stack),
        );
        let wa = self.sol.as_ref().subcols(0, n);
        // H+ = H + A' (H W^-1 A)
        matmul(self.tmp.as_mut(), Accum::Replace, self.hk.as_ref(), wa, 1.0, Par::Seq);
        self.next.copy_from(&self.hk);
        matmul(
            self.next.as_mut(),
            Accum::Add,
            self.ak.transpose(),
            self.tmp.as_ref(),
            1.0,
            Par::Seq,
        );
        symmetrize_in_place(self.next.as_mut());
        if !check::all_finite(self.next.as_ref()) {
            return None;
        }
        let change = diff_norm(self.next.as_ref(), self.hk.as_ref()) / self.next.norm_l2().max(f64::MIN_POSITIVE);
        std::mem::swap(&mut self.hk, &mut self.next);
        Some(change)
    }

    /// The second half of the step [`Workspace::step_h`] began: `G` and `A` advanced with the
    /// `W^-1 [A G]` it left; `false` when `G` is no longer finite (breakdown).
    fn step_g_a(&mut self) -> bool {
        let n = self.ak.nrows();
        let (wa, wg) = (self.sol.as_ref().subcols(0, n), self.sol.as_ref().subcols(n, n));
        // G+ = G + A (W^-1 G) A'
        matmul(self.tmp.as_mut(), Accum::Replace, self.ak.as_ref(), wg, 1.0, Par::Seq);
        matmul(
            self.gk.as_mut(),
            Accum::Add,
            self.tmp.as_ref(),
            self.ak.transpose(),
            1.0,
            Par::Seq,
        );
        symmetrize_in_place(self.gk.as_mut());
        // A+ = A W^-1 A
        matmul(self.next.as_mut(), Accum::Replace, self.ak.as_ref(), wa, 1.0, Par::Seq);
        std::mem::swap(&mut self.ak, &mut self.next);
        check::all_finite(self.gk.as_ref())
    }
}

/// `M <- (M + M') / 2` without a temporary.
fn symmetrize_in_place(mut m: MatMut<'_, f64>) {
    for j in 0..m.ncols() {
        for i in 0..j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// `||X - Y||_F` without a temporary.
fn diff_norm(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> f64 {
    let mut acc = 0.0;
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            let d = x[(i, j)] - y[(i, j)];
            acc += d * d;
        }
    }
    acc.sqrt()
}

/// `(Abar, G, Qbar)`, the doubling's starting triple.
type Triple = (Mat<f64>, Mat<f64>, Mat<f64>);

/// `(Abar, G, Qbar)`: the cross term and `R` folded into the doubling's starting triple.
fn initial_triple(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
) -> Result<Triple, SdaFailure> {
    let m = r.nrows();
    // Column-pivoted QR gives a usable rank test where an LU would just divide by tiny pivots.
    let qr = r.col_piv_qr();
    let rdiag = qr.R();
    let big = rdiag[(0, 0)].abs();
    let small = rdiag[(m - 1, m - 1)].abs();
    // Also rejects a NaN diagonal: only a finite, clearly positive smallest pivot passes.
    if small.is_nan() || big.is_nan() || small <= 1e-12 * big {
        return Err(SdaFailure::SingularR);
    }
    let rinv_bt = qr.solve(b.transpose());
    let rinv_st = qr.solve(s.transpose());
    let abar = a - b * &rinv_st;
    let qbar = check::symmetrize((q - s * &rinv_st).as_ref());
    let g = check::symmetrize((b * &rinv_bt).as_ref());
    Ok((abar, g, qbar))
}
