//! The fixed-size fast path of [`dare`] for small DAREs: `riccati_fixed`'s allocation-free
//! doubling, tried first for the sizes it is compiled for ([`fast_path_serves`]) unless
//! [`DareOptions::fast_path`] is off.
//!
//! The fixed solver runs on the data exactly as [`dare`] prepares them (`Q, R, S`
//! symmetrized and divided by the power of two nearest their largest entry); data that
//! [`dare`] would refuse, or whose input weights it would rescale first (`InputScale`), are
//! left to [`dare`]. Its candidate is measured again by [`dare`]'s definitions on those data and
//! returned only when it passes every test [`dare`]'s acceptance makes, each at least as
//! strictly:
//!
//! * no overflow in `A'XA`, `A'XB + S`, `B'XB + R`, and the relative residual
//!   `||Res(X)||_F / (||X||_F + ||Q||_F + ||A'XA||_F + ||(A'XB + S) K||_F)` at most
//!   `residual_tol / DATA_MARGIN`, the margin [`dare`] asks of an answer found in the data's
//!   own units;
//! * a Lyapunov certificate of `A - BK`, as [`crate::stability::certify_with`] gives one: for
//!   control DAREs `X` itself (`riccati_fixed::certify_with`: `X > 0` and `X - A_c'XA_c >= cX`
//!   proved by Jacobi-scaled Cholesky factorizations with rounding bounds), otherwise, and
//!   for games, `riccati_fixed::certify` (`P - M'PM >= I/2` with rounding bounds, `M` the
//!   power-of-two balanced loop; it has no eigenvalue-bound fallback, so it refuses more than
//!   [`crate::stability::certify`], never less); and `rho(A - BK) < 1` as computed for the
//!   report (allocation-free: `riccati_fixed::eigenvalue_radius`);
//! * the gain determined by `X`: recomputed with complete pivoting, its loop certified too (it
//!   is the first loop, already certified, when the two gains are equal bit for bit);
//! * for games, the loop [`super::GAME_MARGIN`] inside the circle and the saddle-point
//!   conditions by [`dare`]'s own test ([`super::saddle_point`]).
//!
//! Anything else (a size not compiled, `Method::OrderedQz`, a refusal or an error of the fixed
//! solver, a failed test) runs [`dare`]'s general path, so a refusal of the fast path is never
//! the answer and every error is the general path's. Before the tests, a candidate above
//! rounding level gets the Newton steps [`dare`] gives one in the data's units
//! (`Fixed::refine`).

use super::compensated::naive_rounding_of_norms;
#[cfg(doc)]
use super::dare;
use super::measure::{naive_is_trusted, relative, MAX_NEWTON};
use super::units::plain_scaled_weights_fixed;
use super::{saddle_point, DareOptions, DareSolution, Method, SolvedBy, DATA_MARGIN, GAME_MARGIN};
use faer::{Mat, MatRef};
use riccati_fixed::SMatrix;

/// Whether [`dare`] has a fixed-size solver for `n` states and `m` inputs: `1 <= n <= 8`,
/// `1 <= m <= 4`.
pub fn fast_path_serves(n: usize, m: usize) -> bool {
    (1..=MAX_N).contains(&n) && (1..=MAX_M).contains(&m)
}

const MAX_N: usize = 8;
const MAX_M: usize = 4;

/// The fast path alone: `Some` verified solution of the fixed-size solver (module docs), or
/// `None` when it does not serve these sizes or options (or [`DareOptions::fast_path`] is off)
/// or its candidate was refused. For tests and diagnostics; [`dare`] is the entry point.
pub fn dare_fixed_attempt(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    opts: &DareOptions,
) -> Option<DareSolution> {
    served(a, b, q, r, s, opts, ToSolution)
}

/// [`dare_fixed_attempt`] with `X` and `K` written row-major into `x` (`n^2` entries) and
/// `gain` (`m n`) instead of returned as matrices; `Some((residual, spectral_radius))` when it
/// answered, and then only. For [`crate::batch::dare_batch_into`], whose outputs are such
/// slices: a [`DareSolution`]'s two matrices would be allocated, filled, copied out and freed
/// per problem.
#[cfg(feature = "parallel")]
pub(crate) fn dare_fixed_into(
    p: &crate::batch::DareProblem<'_>,
    opts: &DareOptions,
    x: &mut [f64],
    gain: &mut [f64],
) -> Option<(f64, f64)> {
    served(p.a, p.b, p.q, p.r, p.s, opts, RowMajor { x, gain })
}

/// What the fast path hands its verified answer to: [`ToSolution`] or [`RowMajor`].
trait Receive {
    type Out;
    fn receive<const N: usize, const M: usize>(self, answer: Answer<N, M>) -> Self::Out;
}

/// The answer as the [`DareSolution`] [`dare`] returns.
struct ToSolution;

impl Receive for ToSolution {
    type Out = DareSolution;
    fn receive<const N: usize, const M: usize>(self, a: Answer<N, M>) -> DareSolution {
        DareSolution {
            x: dynamic(&a.x),
            gain: dynamic(&a.gain),
            spectral_radius: a.spectral_radius,
            residual: a.residual,
            method: SolvedBy::Doubling,
            iterations: a.iterations,
            refinement_steps: a.refinement_steps,
        }
    }
}

/// The answer's `X` and `K` written row-major into the two slices; `(residual, radius)`.
#[cfg(feature = "parallel")]
struct RowMajor<'o> {
    x: &'o mut [f64],
    gain: &'o mut [f64],
}

#[cfg(feature = "parallel")]
impl Receive for RowMajor<'_> {
    type Out = (f64, f64);
    fn receive<const N: usize, const M: usize>(self, a: Answer<N, M>) -> (f64, f64) {
        for (k, v) in self.x.iter_mut().enumerate().take(N * N) {
            *v = a.x[(k / N, k % N)];
        }
        for (k, v) in self.gain.iter_mut().enumerate().take(M * N) {
            *v = a.gain[(k / N, k % N)];
        }
        (a.residual, a.spectral_radius)
    }
}

/// The fast path's checks of shapes, sizes and options, then [`attempt`] at the compiled size,
/// its answer handed to `into`.
fn served<R: Receive>(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    opts: &DareOptions,
    into: R,
) -> Option<R::Out> {
    let (n, m) = (a.nrows(), b.ncols());
    let shapes_fit = a.ncols() == n
        && b.nrows() == n
        && (q.nrows(), q.ncols()) == (n, n)
        && (r.nrows(), r.ncols()) == (m, m)
        && s.is_none_or(|s| (s.nrows(), s.ncols()) == (n, m));
    if !(opts.fast_path && shapes_fit && fast_path_serves(n, m) && opts.method != Method::OrderedQz) {
        return None;
    }
    macro_rules! dispatch {
        ($($n:literal => [$($m:literal)*])*) => {
            match (n, m) {
                $($(($n, $m) => attempt::<$n, $m>(a, b, q, r, s, opts).map(|ans| into.receive(ans)),)*)*
                _ => None,
            }
        };
    }
    dispatch! {
        1 => [1 2 3 4] 2 => [1 2 3 4] 3 => [1 2 3 4] 4 => [1 2 3 4]
        5 => [1 2 3 4] 6 => [1 2 3 4] 7 => [1 2 3 4] 8 => [1 2 3 4]
    }
}

fn fixed<const R: usize, const C: usize>(m: MatRef<'_, f64>) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| m[(i, j)])
}

fn dynamic<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat<f64> {
    Mat::from_fn(R, C, |i, j| m[(i, j)])
}

/// A verified answer of the fast path, in the data's units.
struct Answer<const N: usize, const M: usize> {
    x: SMatrix<f64, N, N>,
    gain: SMatrix<f64, M, N>,
    spectral_radius: f64,
    residual: f64,
    iterations: usize,
    refinement_steps: usize,
}

/// The fixed solve at `N x M` on `dare`'s own scaled data, then `dare`'s tests on them.
fn attempt<const N: usize, const M: usize>(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    opts: &DareOptions,
) -> Option<Answer<N, M>> {
    // Data that `dare` would refuse, or give an input scaling, are `dare`'s to handle.
    let (q, r, s, unit) = plain_scaled_weights_fixed::<N, M>(b, q, r, s, opts)?;
    let (a, b) = (fixed::<N, N>(a), fixed::<N, M>(b));
    // Only the settings the doubling reads: its residual and margin tests are not run.
    let mut fo = riccati_fixed::DareOptions::<f64>::default();
    fo.symmetry_tol = opts.symmetry_tol;
    fo.max_iter = opts.max_iter;
    fo.maximizer_inputs = opts.maximizer_inputs;
    // Doubling's candidate only: every test of acceptance is made below, by `dare`'s
    // definitions (`riccati_fixed::dare`'s own tests, the same kinds of test on the same
    // candidate, would only repeat them). Its power-of-two unit is undone exactly.
    let sol = riccati_fixed::dare_candidate(&a, &b, &q, &r, Some(&s), &fo).ok()?;
    let data = Fixed::new(a, b, q, r, s);
    let tol = opts.residual_tol;
    let (c, refinement_steps) = data.refine(data.measure(sol.x, tol)?, tol)?;
    // The margin `dare` asks of an answer found in the data's own units.
    if c.residual.is_nan() || c.residual * DATA_MARGIN > opts.residual_tol {
        return None;
    }
    let spectral_radius = data.certified_radius(&c, opts.maximizer_inputs.is_some())?;
    if let Some(k) = opts.maximizer_inputs {
        if opts.residual_robustness && (spectral_radius.is_nan() || 1.0 - spectral_radius < GAME_MARGIN) {
            return None;
        }
        let [bz, rz, xz, hz] = [dynamic(&b), dynamic(&r), dynamic(&c.x), dynamic(&c.h)];
        let figures = (c.residual, spectral_radius);
        saddle_point((bz.as_ref(), rz.as_ref(), unit), xz.as_ref(), hz.as_ref(), figures, k).ok()?;
    }
    let x = c.x * unit;
    x.iter().all(|v| v.is_finite()).then_some(Answer {
        x,
        gain: c.gain,
        spectral_radius,
        residual: c.residual,
        iterations: sol.iterations,
        refinement_steps,
    })
}

/// The data `(A, B, Q, R, S)` with `Q, R, S` divided by `dare`'s unit.
struct Fixed<const N: usize, const M: usize> {
    a: SMatrix<f64, N, N>,
    b: SMatrix<f64, N, M>,
    q: SMatrix<f64, N, N>,
    r: SMatrix<f64, M, M>,
    s: SMatrix<f64, N, M>,
    /// `||Q||_F` and `[||A||_F, ||B||_F, ||R||_F, ||S||_F]`, which every measurement reads.
    q_norm: f64,
    data_norms: [f64; 4],
}

/// A candidate measured as `dare` measures one (`Data::measure`).
struct Measured<const N: usize, const M: usize> {
    x: SMatrix<f64, N, N>,
    gain: SMatrix<f64, M, N>,
    acl: SMatrix<f64, N, N>,
    /// `B'XB + R` and `A'XB + S`, the gain's two factors.
    h: SMatrix<f64, M, M>,
    axb_s: SMatrix<f64, N, M>,
    /// `Res(X)`, symmetrized.
    res: SMatrix<f64, N, N>,
    residual: f64,
}

impl<const N: usize, const M: usize> Fixed<N, M> {
    fn new(
        a: SMatrix<f64, N, N>,
        b: SMatrix<f64, N, M>,
        q: SMatrix<f64, N, N>,
        r: SMatrix<f64, M, M>,
        s: SMatrix<f64, N, M>,
    ) -> Self {
        use riccati_fixed::frobenius_norm as norm;
        Self {
            q_norm: norm(&q),
            data_norms: [norm(&a), norm(&b), norm(&r), norm(&s)],
            a,
            b,
            q,
            r,
            s,
        }
    }

    /// `K = (B'XB + R)^-1 (A'XB + S)'` (partial pivoting), the closed loop `A - BK` and the
    /// relative residual `||Res||_F / (||X||_F + ||Q||_F + ||A'XA||_F + ||(A'XB + S) K||_F)`,
    /// `Res = sym(Q + A'XA - (A'XB + S) K - X)`, as `dare` defines them; `None` where `dare`
    /// refuses: a product that overflowed (with `B'XB + R = inf` the gain rounds to zero and
    /// the residual can come out exactly zero) or a singular `B'XB + R`; and `None` where `dare`
    /// would measure it in double-double instead, the `f64` residual's rounding bound not
    /// below 1/16 of `tol` or of the residual (`measure::naive_is_trusted`).
    fn measure(&self, x: SMatrix<f64, N, N>, tol: f64) -> Option<Measured<N, M>> {
        let (a, b) = (&self.a, &self.b);
        let xb = x * b;
        let axa = a.transpose() * (x * a);
        let axb_s = a.transpose() * xb + self.s;
        let h = b.transpose() * xb + self.r;
        if !(all_finite(&axa) && all_finite(&axb_s) && all_finite(&h)) {
            return None;
        }
        let gain = pivoted_solve(&h, &axb_s.transpose(), false)?;
        let corr = axb_s * gain;
        let res = self.q + axa - corr - x;
        let res = SMatrix::<f64, N, N>::from_fn(|i, j| 0.5 * (res[(i, j)] + res[(j, i)]));
        let x_norm = riccati_fixed::frobenius_norm(&x);
        let norms = [
            x_norm,
            self.q_norm,
            riccati_fixed::frobenius_norm(&axa),
            riccati_fixed::frobenius_norm(&corr),
        ];
        // `check::sum_of_norms`: the sum scaled by its largest term, so it overflows last.
        let top = norms.iter().copied().fold(0.0, f64::max);
        let scale = if top.is_finite() && top > 0.0 {
            top * norms.iter().map(|v| v / top).sum::<f64>()
        } else {
            top
        };
        let residual = relative(riccati_fixed::frobenius_norm(&res), scale);
        let rounding = naive_rounding_of_norms(
            (N, M),
            self.data_norms,
            [
                x_norm,
                riccati_fixed::frobenius_norm(&gain),
                riccati_fixed::frobenius_norm(&h),
                riccati_fixed::frobenius_norm(&axb_s),
            ],
            scale,
        );
        if !naive_is_trusted(relative(rounding, scale), residual, tol) {
            return None;
        }
        Some(Measured {
            x,
            gain,
            acl: a - b * gain,
            h,
            axb_s,
            res,
            residual,
        })
    }

    /// `Data::refine` as `dare` applies it in the data's units, before its tests: above
    /// rounding level (`16 eps`), up to `MAX_NEWTON` Newton steps `X + dX`,
    /// `dX = (A - BK)' dX (A - BK) + Res(X)` (`riccati_fixed::stein`), each kept only if it
    /// lowers the residual. Returns the candidate and the steps kept; `None` when a step would
    /// be measured in double-double by `dare` ([`Fixed::measure`]).
    ///
    /// Only a stable loop has a Newton step, and no eigenvalue solve is needed to say so (as in
    /// `dare` since it dropped that solve): `riccati_fixed::stein` succeeds only once its
    /// doubling reaches `||M^(2^k)||_F < 1/2`, which bounds `rho(M)^(2^k) < 1/2`; on a loop
    /// with `rho >= 1` it fails and the loop below stops before its first step.
    fn refine(&self, mut c: Measured<N, M>, tol: f64) -> Option<(Measured<N, M>, usize)> {
        let above_rounding = |c: &Measured<N, M>| c.residual > 16.0 * f64::EPSILON;
        let mut steps = 0;
        while steps < MAX_NEWTON && above_rounding(&c) {
            let Ok(dx) = riccati_fixed::stein(&c.acl.transpose(), &c.res) else {
                break;
            };
            let x = c.x + dx.x;
            let next = self.measure(SMatrix::from_fn(|i, j| 0.5 * (x[(i, j)] + x[(j, i)])), tol)?;
            if next.residual.is_nan() || next.residual >= c.residual {
                break;
            }
            c = next;
            steps += 1;
        }
        Some((c, steps))
    }

    /// `dare`'s stability tests (`Problem::verdict`, `Problem::gain_is_determined`): a
    /// certificate of the closed loop, and of the loop of the gain recomputed with complete
    /// pivoting (otherwise `R + B'XB` is too ill-conditioned for `X` to determine `K`); the
    /// spectral radius as `dare` reports it, `rho` capped by the Lyapunov bound.
    ///
    /// The second certificate is skipped when the two gains are equal bit for bit: the second
    /// loop `A - B K` is then formed by the same expression from the same operands, so it is
    /// `c.acl` itself and `riccati_fixed::certify` (a pure function) has just given its verdict.
    /// Complete pivoting gives that gain whenever its pivot lies in the current column at every
    /// step (always for `m = 1`): the elimination is then the partial-pivoting one.
    fn certified_radius(&self, c: &Measured<N, M>, game: bool) -> Option<f64> {
        // As `dare`'s verdict: `X` is its own loop's Lyapunov matrix for definite weights
        // (`riccati_fixed::certify_with`, the Stein certificate where it proves nothing), and
        // a candidate for the second gain's loop too; a game's indefinite weights make it none.
        let certify = |acl: &SMatrix<f64, N, N>| match game {
            false => riccati_fixed::certify_with("closed loop", acl, &c.x),
            true => riccati_fixed::certify("closed loop", acl),
        };
        let cert = certify(&c.acl).ok()?;
        let other = pivoted_solve(&c.h, &c.axb_s.transpose(), true)?;
        if other != c.gain {
            certify(&(self.a - self.b * other)).ok()?;
        }
        let rho = radius(&c.acl)?;
        // Capped by the Stein certificate's Lyapunov bound as `stability::certify` reports it;
        // a candidate's proof reports the eigenvalue radius, as `stability::certify_with` does.
        let bound = cert.lyapunov_norm.map_or(1.0, |p| (1.0 - 0.5 / p).max(0.0).sqrt());
        (rho < 1.0).then_some(rho.min(bound))
    }
}

fn all_finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// `rho(M)` as [`dare`] reports it, the largest eigenvalue modulus of the balanced matrix
/// ([`crate::stability::spectral_radius`]: `dgebal`'s balancing and a copy, allocating), here without
/// allocation: for `n >= 3` by `riccati_fixed::eigenvalue_radius` (power-of-two balancing,
/// Hessenberg reduction and Francis QR, backward stable as faer's; the integration tests hold
/// it to faer's and numpy's radius); for `n <= 2` in closed form, which depends only on the
/// diagonal and the product of the off-diagonal entries, both unchanged by the diagonal
/// balancing.
fn radius<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<f64> {
    match N {
        1 => Some(m[(0, 0)].abs()),
        2 => {
            // In units of a power of two within a factor two of the largest entry (exact): the
            // squares and products below overflow or underflow for entries beyond about
            // 1e+-154 (a rotation scaled by 2^-600 came out with the modulus of its real part).
            let unit = power_of_two_below(m.amax());
            let inv = 1.0 / unit;
            let (a, b, c, d) = (m[(0, 0)] * inv, m[(0, 1)] * inv, m[(1, 0)] * inv, m[(1, 1)] * inv);
            let (mid, half) = (0.5 * (a + d), 0.5 * (a - d));
            let disc = half * half + b * c;
            let rho = if disc >= 0.0 {
                mid.abs() + disc.sqrt()
            } else {
                (mid * mid - disc).sqrt()
            };
            let rho = rho * unit;
            rho.is_finite().then_some(rho)
        }
        _ => riccati_fixed::eigenvalue_radius(m),
    }
}

/// The power of two `2^e <= x < 2^(e+1)` of a positive normal `x`, read off its exponent bits
/// (the floor, where `check::power_of_two_near` rounds to the nearer power); `1` for zero,
/// subnormal or non-finite `x`. Its reciprocal is a power of two too, so scaling by it is exact.
fn power_of_two_below(x: f64) -> f64 {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    let bits = x.to_bits() & EXPONENT;
    if x > 0.0 && bits != 0 && bits != EXPONENT {
        f64::from_bits(bits)
    } else {
        1.0
    }
}

/// `H^-1 Y` by Gaussian elimination with partial (row) pivoting, as `dare`'s gain, or with
/// complete pivoting, as its second gain; `None` when a pivot is zero or the solution not
/// finite.
fn pivoted_solve<const M: usize, const C: usize>(
    h: &SMatrix<f64, M, M>,
    y: &SMatrix<f64, M, C>,
    complete: bool,
) -> Option<SMatrix<f64, M, C>> {
    let (mut h, mut y) = (*h, *y);
    let mut cols: [usize; M] = core::array::from_fn(|i| i);
    for k in 0..M {
        let (mut pi, mut pj, mut best) = (k, k, 0.0);
        for j in k..if complete { M } else { k + 1 } {
            for i in k..M {
                if h[(i, j)].abs() > best {
                    (pi, pj, best) = (i, j, h[(i, j)].abs());
                }
            }
        }
        // `best` only grows from 0 through comparisons that a NaN fails.
        if best == 0.0 {
            return None;
        }
        h.swap_rows(k, pi);
        y.swap_rows(k, pi);
        h.swap_columns(k, pj);
        cols.swap(k, pj);
        for i in k + 1..M {
            let l = h[(i, k)] / h[(k, k)];
            for j in k + 1..M {
                h[(i, j)] -= l * h[(k, j)];
            }
            for j in 0..C {
                y[(i, j)] -= l * y[(k, j)];
            }
        }
    }
    for k in (0..M).rev() {
        for j in 0..C {
            let tail: f64 = (k + 1..M).map(|c| h[(k, c)] * y[(c, j)]).sum();
            y[(k, j)] = (y[(k, j)] - tail) / h[(k, k)];
        }
    }
    let mut out = SMatrix::<f64, M, C>::zeros();
    for (k, &col) in cols.iter().enumerate() {
        for j in 0..C {
            out[(col, j)] = y[(k, j)];
        }
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form radius at `n = 2` in any units: a rotation (complex pair) and a real
    /// spectrum, scaled by powers of two (exact), give the unscaled radius times the factor;
    /// before the unit scaling, `2^-600` gave the rotation the modulus of its real part and
    /// `2^600` no radius at all.
    #[test]
    fn the_two_state_radius_does_not_depend_on_the_units() {
        let (co, si) = (0.9 * 0.7f64.cos(), 0.9 * 0.7f64.sin());
        let rotation = SMatrix::<f64, 2, 2>::new(co, -si, si, co);
        let real = SMatrix::<f64, 2, 2>::new(0.5, 0.3, 0.2, -0.4);
        for m in [rotation, real] {
            let base = radius(&m).unwrap();
            for e in [-1000, -600, 600, 1020] {
                let f = 2f64.powi(e);
                let got = radius(&(m * f)).unwrap();
                assert!(
                    (got / f - base).abs() <= 4.0 * f64::EPSILON * base,
                    "2^{e}: {got:e} vs {base}"
                );
            }
        }
        assert!((radius(&rotation).unwrap() - 0.9).abs() < 1e-15);
        assert_eq!(radius(&SMatrix::<f64, 2, 2>::zeros()), Some(0.0));
    }

    /// The premise of skipping the second certificate in [`Fixed::certified_radius`]: equal
    /// gains give the same loop, bit for bit; with one input the two pivotings always agree.
    #[test]
    fn equal_gains_give_the_same_loop_and_one_input_always_has_them() {
        let mut seed = 7u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..1000 {
            let h = SMatrix::<f64, 1, 1>::new(next() * 1e3);
            let y = SMatrix::<f64, 1, 5>::from_fn(|_, _| next());
            let (a, b) = (
                SMatrix::<f64, 5, 5>::from_fn(|_, _| next()),
                SMatrix::<f64, 5, 1>::from_fn(|_, _| next()),
            );
            let partial = pivoted_solve(&h, &y, false).unwrap();
            let complete = pivoted_solve(&h, &y, true).unwrap();
            assert_eq!(partial, complete);
            assert_eq!(a - b * partial, a - b * complete);
        }
        // Two inputs whose complete pivot leaves the first column: the gains differ, so the
        // second loop is certified on its own.
        let h = SMatrix::<f64, 2, 2>::new(0.3, 0.7, 0.2, 0.1);
        let y = SMatrix::<f64, 2, 2>::new(0.1, 0.3, 0.7, 0.9);
        assert_ne!(pivoted_solve(&h, &y, false), pivoted_solve(&h, &y, true));
    }
}
