//! Allocation-free kernels on statically sized matrices: LU with partial pivoting, a Cholesky
//! definiteness test, symmetric eigenvalue range (Jacobi), power-of-two balancing, norms.
//!
//! nalgebra's own decompositions need `DimMin`/`DimSub` bounds that generic `const N` code
//! cannot state on stable Rust; these loops are short, and at `n <= 8` faster than general code.

use crate::{Error, Real, SMatrix};

/// `P A = L U` with unit lower `L` and upper `U` stored in one matrix, `perm[i]` the row of `A`
/// that became row `i`.
pub(crate) struct Lu<T, const N: usize> {
    lu: SMatrix<T, N, N>,
    perm: [usize; N],
}

impl<T: Real, const N: usize> Lu<T, N> {
    /// Factor `a`; `None` when a pivot is zero or not finite (singular or broken-down data).
    // Inlined: at n = 2 the calls of `new` and `solve_pair` were half of the doubling's time
    // (arguments and results passed through memory), 2.5x -> 1.65x multicalc's solve.
    #[inline(always)]
    pub(crate) fn new(mut a: SMatrix<T, N, N>) -> Option<Self> {
        let mut perm: [usize; N] = core::array::from_fn(|i| i);
        // Column-major storage: the elimination runs down columns (contiguous, no index
        // checks), the right-looking update column by column; row-wise indexing made this
        // factorization cost as much as four 8 x 8 products.
        let d = a.as_mut_slice();
        for k in 0..N {
            let col = &d[k * N..(k + 1) * N];
            let mut p = k;
            for i in k + 1..N {
                if col[i].abs() > col[p].abs() {
                    p = i;
                }
            }
            let pivot = col[p];
            if !(pivot.abs() > T::zero() && pivot.is_finite()) {
                return None;
            }
            if p != k {
                for j in 0..N {
                    d.swap(j * N + k, j * N + p);
                }
                perm.swap(k, p);
            }
            let inv = T::one() / pivot;
            for v in &mut d[k * N + k + 1..(k + 1) * N] {
                *v *= inv;
            }
            let (left, right) = d.split_at_mut((k + 1) * N);
            let l = &left[k * N + k + 1..(k + 1) * N];
            for col in right.chunks_exact_mut(N) {
                let u = col[k];
                for (x, &li) in col[k + 1..].iter_mut().zip(l) {
                    *x -= li * u;
                }
            }
        }
        Some(Self { lu: a, perm })
    }

    /// `min |u_kk| / max |u_kk|`: a cheap rank indicator (the dynamic crate uses a pivoted QR).
    pub(crate) fn pivot_ratio(&self) -> T {
        let (mut lo, mut hi) = (T::max_value().unwrap_or(T::one()), T::zero());
        for k in 0..N {
            let d = self.lu[(k, k)].abs();
            lo = lo.min(d);
            hi = hi.max(d);
        }
        if hi > T::zero() {
            lo / hi
        } else {
            T::zero()
        }
    }

    /// `A^-1 B` by forward and back substitution, each row of the back substitution scaled by
    /// the reciprocal of its pivot: one division per row instead of one per entry (their
    /// latency was 8% of the doubling's time at `n = 2`, paired timing); the pivot is finite
    /// and nonzero, and [`Lu::new`] already scales by its reciprocal.
    ///
    /// The right-hand side is held as rows and updated a whole row at a time: every entry
    /// undergoes exactly the scalar operations of a column-by-column substitution, in the same
    /// order (the same bits), but the `C` columns' chains of dependent subtractions run side by
    /// side instead of one after the other (a third of the doubling's time at n = 8 was this
    /// function with one column at a time).
    pub(crate) fn solve<const C: usize>(&self, b: &SMatrix<T, N, C>) -> SMatrix<T, N, C> {
        let mut rows: [[T; C]; N] = core::array::from_fn(|i| core::array::from_fn(|c| b[(self.perm[i], c)]));
        for i in 0..N {
            let (done, rest) = rows.split_at_mut(i);
            let row = &mut rest[0];
            for (k, prev) in done.iter().enumerate() {
                let l = self.lu[(i, k)];
                for (x, p) in row.iter_mut().zip(prev) {
                    *x -= l * *p;
                }
            }
        }
        for i in (0..N).rev() {
            let (head, done) = rows.split_at_mut(i + 1);
            let row = &mut head[i];
            for (k, next) in done.iter().enumerate() {
                let u = self.lu[(i, i + 1 + k)];
                for (x, p) in row.iter_mut().zip(next) {
                    *x -= u * *p;
                }
            }
            let d = T::one() / self.lu[(i, i)];
            for x in row.iter_mut() {
                *x *= d;
            }
        }
        SMatrix::from_fn(|i, c| rows[i][c])
    }
}

impl<T: Real, const N: usize> Lu<T, N> {
    /// `(A^-1 B, A^-1 C)` in one substitution: [`Lu::solve`] on both right-hand sides with the
    /// same operations in the same order (the same bits), each multiplier loaded once for both.
    // Inlined for the reason given at `Lu::new`.
    #[inline(always)]
    pub(crate) fn solve_pair<const C: usize, const D: usize>(
        &self,
        b: &SMatrix<T, N, C>,
        c: &SMatrix<T, N, D>,
    ) -> (SMatrix<T, N, C>, SMatrix<T, N, D>) {
        let mut rb: [[T; C]; N] = core::array::from_fn(|i| core::array::from_fn(|j| b[(self.perm[i], j)]));
        let mut rc: [[T; D]; N] = core::array::from_fn(|i| core::array::from_fn(|j| c[(self.perm[i], j)]));
        for i in 0..N {
            for k in 0..i {
                let l = self.lu[(i, k)];
                let (pb, pc) = (rb[k], rc[k]);
                for (x, p) in rb[i].iter_mut().zip(&pb) {
                    *x -= l * *p;
                }
                for (x, p) in rc[i].iter_mut().zip(&pc) {
                    *x -= l * *p;
                }
            }
        }
        for i in (0..N).rev() {
            for k in i + 1..N {
                let u = self.lu[(i, k)];
                let (pb, pc) = (rb[k], rc[k]);
                for (x, p) in rb[i].iter_mut().zip(&pb) {
                    *x -= u * *p;
                }
                for (x, p) in rc[i].iter_mut().zip(&pc) {
                    *x -= u * *p;
                }
            }
            let d = T::one() / self.lu[(i, i)];
            for x in rb[i].iter_mut() {
                *x *= d;
            }
            for x in rc[i].iter_mut() {
                *x *= d;
            }
        }
        (SMatrix::from_fn(|i, j| rb[i][j]), SMatrix::from_fn(|i, j| rc[i][j]))
    }
}

/// Whether the leading `k x k` block of `a - shift I` (symmetric) has a Cholesky factor with
/// positive pivots, i.e. is positive definite up to the factorization's rounding.
pub(crate) fn cholesky_ok<T: Real, const N: usize>(a: &SMatrix<T, N, N>, k: usize, shift: T) -> bool {
    let mut l = SMatrix::<T, N, N>::zeros();
    for j in 0..k {
        let mut d = a[(j, j)] - shift;
        for p in 0..j {
            d -= l[(j, p)] * l[(j, p)];
        }
        // `!(d > 0)` also refuses NaN.
        if !(d > T::zero()) {
            return false;
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        for i in j + 1..k {
            let mut s = a[(i, j)];
            for p in 0..j {
                s -= l[(i, p)] * l[(j, p)];
            }
            l[(i, j)] = s / d;
        }
    }
    true
}

/// Smallest and largest eigenvalue of the leading `k x k` block of a symmetric matrix, by
/// cyclic Jacobi rotations (used for error reports, not decisions).
pub(crate) fn sym_eig_range<T: Real, const N: usize>(mut a: SMatrix<T, N, N>, k: usize) -> (T, T) {
    let two = T::lit(2.0);
    for _ in 0..50 {
        let (mut off, mut all) = (T::zero(), T::zero());
        for p in 0..k {
            for q in 0..k {
                let v = a[(p, q)] * a[(p, q)];
                all += v;
                if p != q {
                    off += v;
                }
            }
        }
        if !(off > T::EPS * T::EPS * all) {
            break;
        }
        for p in 0..k {
            for q in p + 1..k {
                let apq = a[(p, q)];
                if apq == T::zero() {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (two * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + T::one()).sqrt());
                let t = if t.is_finite() { t } else { T::one() / (two * theta) };
                let c = T::one() / (t * t + T::one()).sqrt();
                let s = t * c;
                for r in 0..k {
                    let (x, y) = (a[(r, p)], a[(r, q)]);
                    a[(r, p)] = c * x - s * y;
                    a[(r, q)] = s * x + c * y;
                }
                for r in 0..k {
                    let (x, y) = (a[(p, r)], a[(q, r)]);
                    a[(p, r)] = c * x - s * y;
                    a[(q, r)] = s * x + c * y;
                }
            }
        }
    }
    let (mut lo, mut hi) = (a[(0, 0)], a[(0, 0)]);
    for i in 1..k {
        lo = lo.min(a[(i, i)]);
        hi = hi.max(a[(i, i)]);
    }
    (lo, hi)
}

/// Power-of-two diagonal similarity `D^-1 M D` equalizing row and column 2-norms (LAPACK
/// `dgebal`'s scaling, without the permutation): exact in floating point, so the spectrum is
/// exactly that of `m`, and the certificate no longer depends on the units of the states.
pub(crate) fn balance<T: Real, const N: usize>(mut m: SMatrix<T, N, N>) -> SMatrix<T, N, N> {
    let (two, half) = (T::lit(2.0), T::lit(0.5));
    // Each factor stays within 2^+-60 of one, so scaled entries cannot overflow from O(1) data.
    let limit = T::lit(1.152_921_504_606_847e18);
    for _ in 0..(16 * N.max(1)) {
        let mut changed = false;
        for i in 0..N {
            let (mut c, mut r) = (T::zero(), T::zero());
            for k in 0..N {
                c += m[(k, i)] * m[(k, i)];
                r += m[(i, k)] * m[(i, k)];
            }
            let (c, r) = (c.sqrt(), r.sqrt());
            if !(c > T::zero() && r > T::zero() && c.is_finite() && r.is_finite()) {
                continue;
            }
            let (mut f, mut c1, mut r1) = (T::one(), c, r);
            while c1 < r1 * half && f < limit {
                f *= two;
                c1 *= two;
                r1 *= half;
            }
            while c1 * half >= r1 && f > T::one() / limit {
                f *= half;
                c1 *= half;
                r1 *= two;
            }
            if f == T::one() || c1 + r1 >= T::lit(0.95) * (c + r) {
                continue;
            }
            for k in 0..N {
                m[(i, k)] /= f;
                m[(k, i)] *= f;
            }
            changed = true;
        }
        if !changed {
            break;
        }
    }
    m
}

/// `rho(M)` by Gelfand's formula `lim ||M^k||^(1/k)`, 40 normalized squarings (`k = 2^40`):
/// for reports and tests, not in the solvers' path.
pub fn spectral_radius<T: Real, const N: usize>(m: &SMatrix<T, N, N>) -> T {
    let mut p = *m;
    let mut log_norm = T::zero();
    let mut weight = T::one();
    for _ in 0..40 {
        let norm = frobenius_norm(&p);
        if !(norm > T::zero() && norm.is_finite()) {
            return if norm == T::zero() {
                T::zero()
            } else {
                T::max_value().unwrap_or(norm)
            };
        }
        p /= norm;
        log_norm += norm.ln() * weight;
        weight *= T::lit(0.5);
        p = p * p;
    }
    (log_norm
        + frobenius_norm(&p)
            .max(T::min_value().unwrap_or(T::EPS).abs().min(T::EPS))
            .ln()
            * weight)
        .exp()
}

/// `||M||_F` without underflow or overflow of the squares, for any `T: Real`: nalgebra's
/// `norm()` squares the entries as they are, so a matrix of entries below `1e-154` in `f64`
/// has norm zero there (a DARE with `Q = 1e-100` beside `R = 1e200`, solved in units of `R`,
/// had residual exactly zero for an `X` 6 % off). The squares are summed as they are when
/// their sum is safely in range (then the entries whose squares underflow are below `eps`
/// of it); otherwise they are summed scaled by the largest entry. NaN propagates.
///
/// ```
/// use riccati_fixed::{frobenius_norm, SMatrix};
/// let m = SMatrix::<f64, 2, 2>::new(3e-200, 0.0, 0.0, 4e-200);
/// assert!((frobenius_norm(&m) / 5e-200 - 1.0).abs() < 1e-15);
/// assert_eq!(frobenius_norm(&SMatrix::<f64, 1, 1>::new(-1e-320)), 1e-320);
/// assert_eq!(frobenius_norm(&SMatrix::<f64, 1, 2>::new(1e300, 1e300)), 2f64.sqrt() * 1e300);
/// ```
#[inline]
pub fn frobenius_norm<T: Real, const R: usize, const C: usize>(m: &SMatrix<T, R, C>) -> T {
    // Over the storage slice: nalgebra's strided iterator cost as much as the arithmetic.
    let sum = m.as_slice().iter().fold(T::zero(), |s, v| s + *v * *v);
    // A NaN entry makes the sum NaN: returned as it is.
    #[allow(clippy::eq_op)]
    let nan = sum != sum;
    if nan || (sum.is_finite() && sum > T::MIN_POSITIVE.sqrt()) {
        return sum.sqrt();
    }
    let top = max_abs(m);
    if !(top > T::zero() && top.is_finite()) {
        // The zero matrix, or an infinite entry.
        return top;
    }
    // Division, not a reciprocal: `1 / top` overflows for a subnormal `top`.
    top * m
        .as_slice()
        .iter()
        .fold(T::zero(), |s, v| s + (*v / top) * (*v / top))
        .sqrt()
}

/// `(M + M') / 2`.
pub(crate) fn symmetrize<T: Real, const N: usize>(m: &SMatrix<T, N, N>) -> SMatrix<T, N, N> {
    let half = T::lit(0.5);
    SMatrix::from_fn(|i, j| half * (m[(i, j)] + m[(j, i)]))
}

/// Largest `|m_ij|` (NaN-propagating through `max` is not needed: data are checked finite).
pub(crate) fn max_abs<T: Real, const R: usize, const C: usize>(m: &SMatrix<T, R, C>) -> T {
    m.as_slice().iter().fold(T::zero(), |acc, v| acc.max(v.abs()))
}

/// Whether every entry is finite, as one reduction without an early exit: it vectorizes (the
/// short-circuiting `all(is_finite)` did not, and runs twice per doubling step), and stays a
/// bit test per entry where `f64` arithmetic is emulated in software (Cortex-M4F).
#[inline]
pub(crate) fn all_finite<T: Real, const R: usize, const C: usize>(m: &SMatrix<T, R, C>) -> bool {
    m.as_slice().iter().fold(true, |ok, v| ok & v.is_finite())
}

/// Fail with [`Error::NotFinite`] at the first NaN or infinity of `m` (column-major order).
pub(crate) fn finite<T: Real, const R: usize, const C: usize>(
    name: &'static str,
    m: &SMatrix<T, R, C>,
) -> Result<(), Error> {
    if all_finite(m) {
        return Ok(());
    }
    // Locate the first offending entry for the error.
    for j in 0..C {
        for i in 0..R {
            if !m[(i, j)].is_finite() {
                return Err(Error::NotFinite { name, row: i, col: j });
            }
        }
    }
    Ok(())
}

/// Require `m` finite and symmetric within `tol` (relative, Frobenius); return `(M + M') / 2`.
pub(crate) fn symmetric<T: Real, const N: usize>(
    name: &'static str,
    m: &SMatrix<T, N, N>,
    tol: T,
) -> Result<SMatrix<T, N, N>, Error> {
    finite(name, m)?;
    // Exactly symmetric (the common case: `Q = I`, `R = r I`): nothing to measure or average.
    if m.as_slice().iter().zip(m.transpose().as_slice()).all(|(x, y)| x == y) {
        return Ok(*m);
    }
    let scale = frobenius_norm(m);
    let asym = frobenius_norm(&(m - m.transpose()));
    let asymmetry = if scale > T::zero() { asym / scale } else { T::zero() };
    if asymmetry > tol {
        return Err(Error::NotSymmetric {
            name,
            asymmetry: asymmetry.to_f64(),
            tol: tol.to_f64(),
        });
    }
    Ok(symmetrize(m))
}

/// The power of two nearest `x` in ratio (`1` for zero or non-finite `x`): dividing by it is
/// exact and brings data of any magnitude to order one.
pub(crate) fn power_of_two_near<T: Real>(x: T) -> T {
    if !(x.is_finite() && x > T::zero()) {
        return T::one();
    }
    let (two, half, root2) = (T::lit(2.0), T::lit(0.5), T::lit(core::f64::consts::SQRT_2));
    let mut p = T::one();
    // At most ~1100 halvings or doublings for f64's range; O(1) data take none.
    while x / p >= root2 && (p * two).is_finite() {
        p *= two;
    }
    while x / p < half * root2 && p * half > T::zero() {
        p *= half;
    }
    p
}

/// `A B` by a column-axpy loop on the column-major storage, every size a constant. In the
/// doubling loop it measured 1.0x multicalc at n = 8 and 1.8x at n = 4 against 1.4x and 2.2x with
/// nalgebra's `*` (two bench runs under different load; see the commit message).
#[inline(always)]
pub(crate) fn mul<T: Real, const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<T, R, K>,
    b: &SMatrix<T, K, C>,
) -> SMatrix<T, R, C> {
    let mut out = SMatrix::<T, R, C>::zeros();
    let (a, bs) = (a.as_slice(), b.as_slice());
    let o = out.as_mut_slice();
    for j in 0..C {
        for k in 0..K {
            let bkj = bs[j * K + k];
            for i in 0..R {
                o[j * R + i] += a[k * R + i] * bkj;
            }
        }
    }
    out
}

/// `S + A' Y` for a product `A' Y` that is symmetric in exact arithmetic (`A'(H W^-1 A)` in
/// doubling), from the columns of `A` and `Y` as they are stored: entry `(i, j)`, `i <= j`, is
/// the dot product of columns `i` of `A` and `j` of `Y` (contiguous, no transpose of `A` formed),
/// and the lower triangle is the upper one mirrored, so the result is exactly symmetric.
#[inline]
pub(crate) fn add_symmetric_gram<T: Real, const N: usize>(
    s: &SMatrix<T, N, N>,
    a: &SMatrix<T, N, N>,
    y: &SMatrix<T, N, N>,
) -> SMatrix<T, N, N> {
    let mut out = *s;
    let (ac, yc) = (a.as_slice(), y.as_slice());
    let o = out.as_mut_slice();
    for j in 0..N {
        let yj = &yc[j * N..(j + 1) * N];
        for i in 0..=j {
            let ai = &ac[i * N..(i + 1) * N];
            let dot = ai.iter().zip(yj).fold(T::zero(), |d, (x, y)| d + *x * *y);
            o[j * N + i] += dot;
        }
    }
    mirror_upper::<T, N>(o);
    out
}

/// `S + U A'` for a product `U A'` that is symmetric in exact arithmetic (`(A W^-1 G) A'` in
/// doubling), column by column (`out_j += sum_k U_k A_jk`, a full-length inner loop that
/// vectorizes; accumulating only the upper triangle took three times as long at n = 8), reading
/// `A_jk` where `A` is stored (no transpose formed); the upper triangle is mirrored, so the
/// result is exactly symmetric without an averaging pass.
#[inline]
pub(crate) fn add_symmetric_outer<T: Real, const N: usize>(
    s: &SMatrix<T, N, N>,
    u: &SMatrix<T, N, N>,
    a: &SMatrix<T, N, N>,
) -> SMatrix<T, N, N> {
    let mut out = *s;
    let (us, acs) = (u.as_slice(), a.as_slice());
    let o = out.as_mut_slice();
    for j in 0..N {
        for k in 0..N {
            let ajk = acs[k * N + j];
            for i in 0..N {
                o[j * N + i] += us[k * N + i] * ajk;
            }
        }
    }
    mirror_upper::<T, N>(o);
    out
}

/// Copy the upper triangle of the column-major `N x N` matrix `o` onto its lower one.
#[inline(always)]
fn mirror_upper<T: Real, const N: usize>(o: &mut [T]) {
    for j in 0..N {
        for i in j + 1..N {
            o[j * N + i] = o[i * N + j];
        }
    }
}

/// `I + G H` (the doubling's `W`): the product with one added to its diagonal in place.
#[inline]
pub(crate) fn identity_plus_product<T: Real, const N: usize>(
    g: &SMatrix<T, N, N>,
    h: &SMatrix<T, N, N>,
) -> SMatrix<T, N, N> {
    let mut w = mul(g, h);
    for i in 0..N {
        w[(i, i)] += T::one();
    }
    w
}

/// `((||next - prev||_F / ||next||_F)^2, whether next is finite)` in one pass over both:
/// doubling's change per step, squared (its tests compare it with thresholds, so they square
/// those instead and no square root is taken). The sums of squares are used as they are where
/// [`frobenius_norm`] would use them (both finite and above `sqrt(MIN_POSITIVE)`, where the
/// squares that underflow are negligible), else the norms are taken by [`frobenius_norm`]: the
/// iterates of a problem posed near `1e-160` or `1e+160` get their true change, not one of
/// underflowed or overflowed squares.
#[inline(always)]
pub(crate) fn relative_change_squared<T: Real, const N: usize>(
    next: &SMatrix<T, N, N>,
    prev: &SMatrix<T, N, N>,
) -> (T, bool) {
    let (mut d2, mut n2) = (T::zero(), T::zero());
    for (x, y) in next.as_slice().iter().zip(prev.as_slice()) {
        let d = *x - *y;
        d2 += d * d;
        n2 += *x * *x;
    }
    let in_range = |v: T| v.is_finite() && v > T::MIN_POSITIVE.sqrt();
    if in_range(n2) && in_range(d2) {
        return (d2 / n2, true);
    }
    if !all_finite(next) {
        return (T::one() / T::zero(), false);
    }
    let diff = SMatrix::<T, N, N>::from_fn(|i, j| next[(i, j)] - prev[(i, j)]);
    let change = frobenius_norm(&diff) / frobenius_norm(next).max(T::MIN_POSITIVE);
    (change * change, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded generator of uniform numbers in `[-0.5, 0.5)` (a 64-bit LCG), for the tests.
    fn seeded(seed: u64) -> impl FnMut() -> f64 {
        let mut seed = seed;
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The substitution one column at a time, as [`Lu::solve`] did before it went row-wise.
    fn by_columns<const N: usize, const C: usize>(lu: &Lu<f64, N>, b: &SMatrix<f64, N, C>) -> SMatrix<f64, N, C> {
        let mut x = SMatrix::<f64, N, C>::zeros();
        for c in 0..C {
            for i in 0..N {
                let mut s = b[(lu.perm[i], c)];
                for k in 0..i {
                    s -= lu.lu[(i, k)] * x[(k, c)];
                }
                x[(i, c)] = s;
            }
            for i in (0..N).rev() {
                let mut s = x[(i, c)];
                for k in i + 1..N {
                    s -= lu.lu[(i, k)] * x[(k, c)];
                }
                x[(i, c)] = s * (1.0 / lu.lu[(i, i)]);
            }
        }
        x
    }

    #[test]
    fn row_wise_solve_has_the_bits_of_the_column_wise_one() {
        let mut next = seeded(3);
        for _ in 0..500 {
            let a = SMatrix::<f64, 7, 7>::from_fn(|_, _| next());
            let b = SMatrix::<f64, 7, 5>::from_fn(|_, _| next() * 1e3);
            let lu = Lu::new(a).unwrap();
            assert_eq!(lu.solve(&b), by_columns(&lu, &b));
            let c = SMatrix::<f64, 7, 3>::from_fn(|_, _| next());
            assert_eq!(lu.solve_pair(&b, &c), (by_columns(&lu, &b), by_columns(&lu, &c)));
        }
    }

    /// The doubling's symmetric updates against nalgebra's products: equal to rounding, and
    /// exactly symmetric.
    #[test]
    fn symmetric_updates_are_the_products_and_exactly_symmetric() {
        let mut next = seeded(11);
        for _ in 0..200 {
            let s = SMatrix::<f64, 6, 6>::from_fn(|_, _| next());
            let s = s + s.transpose();
            let a = SMatrix::<f64, 6, 6>::from_fn(|_, _| next());
            let m = SMatrix::<f64, 6, 6>::from_fn(|_, _| next());
            // Symmetric in exact arithmetic: A' (M M') A and (A M) (A M)'.
            let y = m * m.transpose() * a;
            let gram = add_symmetric_gram(&s, &a, &y);
            let u = a * m * m.transpose();
            let outer = add_symmetric_outer(&s, &u, &a);
            for (got, want) in [(gram, s + a.transpose() * y), (outer, s + u * a.transpose())] {
                assert_eq!(got, got.transpose());
                assert!((got - want).norm() <= 1e-14 * want.norm(), "{got} vs {want}");
            }
            let w = identity_plus_product(&a, &m);
            assert!((w - (SMatrix::<f64, 6, 6>::identity() + a * m)).norm() <= 1e-15 * w.norm());
        }
    }

    /// The squared relative change is the square of the ratio of the two Frobenius norms at
    /// every scale, including those whose squares underflow or overflow, and a non-finite
    /// iterate is reported.
    #[test]
    fn relative_change_holds_at_every_scale() {
        let mut next = seeded(13);
        for scale in [1.0, 1e-100, 1e-150, 1e-160, 1e-300, 1e100, 1e150, 1e300] {
            for step in [1e-3, 1e-8, 1e-15] {
                let h = SMatrix::<f64, 4, 4>::from_fn(|_, _| next() * scale);
                let d = SMatrix::<f64, 4, 4>::from_fn(|_, _| next() * scale * step);
                let new = h + d;
                let (change2, finite) = relative_change_squared(&new, &h);
                let want = frobenius_norm(&(new - h)) / frobenius_norm(&new);
                assert!(finite);
                assert!(want > 0.0, "the test's own difference vanished at {scale:e}, {step:e}");
                assert!(
                    (change2 / (want * want) - 1.0).abs() < 1e-12,
                    "{change2:e} vs {want:e}^2 at {scale:e}, {step:e}"
                );
            }
        }
        let h = SMatrix::<f64, 2, 2>::identity();
        assert_eq!(relative_change_squared(&h, &h), (0.0, true));
        for bad in [f64::INFINITY, f64::NAN] {
            let mut new = h;
            new[(1, 0)] = bad;
            assert!(!relative_change_squared(&new, &h).1);
        }
    }

    #[test]
    fn all_finite_rejects_only_nan_and_infinity() {
        let mut m = SMatrix::<f64, 3, 2>::from_element(f64::MAX);
        m[(2, 1)] = -f64::MAX;
        m[(0, 0)] = f64::MIN_POSITIVE / 4.0;
        assert!(all_finite(&m));
        for bad in [f64::INFINITY, -f64::INFINITY, f64::NAN] {
            let mut b = m;
            b[(1, 1)] = bad;
            assert!(!all_finite(&b));
        }
    }

    /// The factorization down columns has the bits of the row-wise elimination it replaced.
    #[test]
    fn column_oriented_lu_has_the_bits_of_the_row_wise_one() {
        let mut next = seeded(5);
        for _ in 0..500 {
            let a = SMatrix::<f64, 6, 6>::from_fn(|_, _| next());
            let (mut m, mut perm) = (a, [0usize, 1, 2, 3, 4, 5]);
            for k in 0..6 {
                let p = (k..6).fold(k, |p, i| if m[(i, k)].abs() > m[(p, k)].abs() { i } else { p });
                m.swap_rows(k, p);
                perm.swap(k, p);
                let inv = 1.0 / m[(k, k)];
                for i in k + 1..6 {
                    let l = m[(i, k)] * inv;
                    m[(i, k)] = l;
                    for j in k + 1..6 {
                        let u = m[(k, j)];
                        m[(i, j)] -= l * u;
                    }
                }
            }
            let lu = Lu::new(a).unwrap();
            assert_eq!((lu.lu, lu.perm), (m, perm));
        }
    }
}
