//! Eigenvalues of a small general matrix without allocation: Householder reduction to upper
//! Hessenberg form, then the Francis double-shift QR iteration (EISPACK's `hqr`, as in JAMA and
//! LAPACK's `dlahqr` with `wantt = false`), for the spectral radius the solvers report.
//!
//! Both steps are orthogonal similarities, so the computed eigenvalues are those of a matrix
//! within a modest multiple of `n eps ||M||` of the balanced `M`: the accuracy of LAPACK's
//! `dgeev` and of faer's eigenvalue solver. The same code runs on `SMatrix` (compile-time order,
//! [`eigenvalue_radius`]) and on a column-major slice of any order
//! ([`eigenvalue_radius_in_place`], which the dynamic crate's spectral radius uses up to order
//! 96), through the [`Square`] view of the two.

use crate::linalg::{balance, max_abs, power_of_two_near};
use crate::{Real, SMatrix};

/// QR sweeps allowed per eigenvalue before giving up: past EISPACK's exceptional shifts at
/// sweeps 10 and 30 (two or three sweeps per eigenvalue are typical).
const SWEEPS_PER_EIGENVALUE: usize = 40;

/// `rho(M) = max |lambda_i(M)|` from the eigenvalues of the power-of-two balanced `M`
/// (power-of-two diagonal scaling, exact, so the spectrum is `M`'s), computed by Hessenberg
/// reduction and the Francis double-shift QR iteration, in units of the power of two nearest its
/// largest entry (exact). `None` when `M` is not finite, the radius overflows, or the iteration
/// does not converge within 40 sweeps per eigenvalue (it does on every matrix but contrived ones).
///
/// Unlike [`crate::spectral_radius`] (Gelfand's formula, an upper estimate whose transient
/// factor depends on the eigenvector basis), this is the largest modulus of backward-stable
/// eigenvalues, as `numpy.linalg.eigvals` or faer compute them.
///
/// ```
/// use riccati_fixed::{eigenvalue_radius, SMatrix};
/// // A rotation by 0.3 scaled by 0.9, and a real eigenvalue 0.5: rho = 0.9.
/// let (c, s) = (0.9 * 0.3f64.cos(), 0.9 * 0.3f64.sin());
/// let m = SMatrix::<f64, 3, 3>::new(c, -s, 1.0, s, c, 2.0, 0.0, 0.0, 0.5);
/// assert!((eigenvalue_radius(&m).unwrap() - 0.9).abs() < 1e-15);
/// ```
pub fn eigenvalue_radius<T: Real, const N: usize>(m: &SMatrix<T, N, N>) -> Option<T> {
    if !crate::linalg::all_finite(m) {
        return None;
    }
    // In units of the power of two nearest its largest entry (exact; entries that underflow
    // there are below `eps` of it): the shifts and bulges form products of two entries, which
    // overflow or underflow for entries near `2^+-500`, and the iteration then failed on any
    // matrix scaled by `2^1000` or `2^-1000`. LAPACK's `dgeev` scales for the same reason.
    let unit = power_of_two_near(max_abs(m));
    let mut h = balance(m / unit);
    let rho = radius_in_units(&mut h)? * unit;
    rho.is_finite().then_some(rho)
}

/// [`eigenvalue_radius`] of the `n x n` matrix stored column-major in `m` (entry `(i, j)` at
/// `m[i + j n]`), any `n`, overwriting `m`; without the power-of-two balancing, for a caller
/// that has balanced the matrix its own way (the `riccati` crate's general path balances as
/// LAPACK's `dgebal`, isolating eigenvalues by permutations first). `None` as
/// [`eigenvalue_radius`], and when `m.len() != n * n`.
///
/// Work is `O(n^3)` (Householder reduction, about two double-shift sweeps per eigenvalue) and
/// unblocked: meant for the orders where LAPACK's `dhseqr` also runs this iteration (`dlahqr`,
/// below order 75), not for large matrices.
///
/// ```
/// use riccati_fixed::eigenvalue_radius_in_place;
/// // Column-major [[0, -0.5], [0.5, 0]]: eigenvalues +-0.5i.
/// let mut m = [0.0f64, 0.5, -0.5, 0.0];
/// assert!((eigenvalue_radius_in_place(&mut m, 2).unwrap() - 0.5).abs() < 1e-16);
/// ```
pub fn eigenvalue_radius_in_place<T: Real>(m: &mut [T], n: usize) -> Option<T> {
    if m.len() != n * n || !m.iter().fold(true, |ok, v| ok & v.is_finite()) {
        return None;
    }
    // The units of `eigenvalue_radius`, for the same reason.
    let unit = power_of_two_near(m.iter().fold(T::zero(), |acc, v| acc.max(v.abs())));
    for v in m.iter_mut() {
        *v /= unit;
    }
    let rho = radius_in_units(&mut Columns { d: m, n })? * unit;
    rho.is_finite().then_some(rho)
}

/// A square matrix stored column-major, as the routines below work on it: an `SMatrix` for
/// [`eigenvalue_radius`] (its order and strides compile-time constants, its indexing nalgebra's),
/// or [`Columns`] on a slice for [`eigenvalue_radius_in_place`].
trait Square<T>: core::ops::IndexMut<(usize, usize), Output = T> {
    /// The order `n`.
    fn order(&self) -> usize;
    /// The `n^2` entries, column by column.
    fn column_major(&mut self) -> &mut [T];
}

impl<T: Real, const N: usize> Square<T> for SMatrix<T, N, N> {
    #[inline(always)]
    fn order(&self) -> usize {
        N
    }
    #[inline(always)]
    fn column_major(&mut self) -> &mut [T] {
        self.as_mut_slice()
    }
}

/// The column-major `n x n` matrix on the slice `d` (`d.len() == n * n`), indexed `(i, j)` as
/// an `SMatrix` is.
struct Columns<'a, T> {
    d: &'a mut [T],
    n: usize,
}

impl<T> core::ops::Index<(usize, usize)> for Columns<'_, T> {
    type Output = T;
    #[inline(always)]
    fn index(&self, (i, j): (usize, usize)) -> &T {
        &self.d[i + j * self.n]
    }
}

impl<T> core::ops::IndexMut<(usize, usize)> for Columns<'_, T> {
    #[inline(always)]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut T {
        &mut self.d[i + j * self.n]
    }
}

impl<T> Square<T> for Columns<'_, T> {
    #[inline(always)]
    fn order(&self) -> usize {
        self.n
    }
    #[inline(always)]
    fn column_major(&mut self) -> &mut [T] {
        self.d
    }
}

/// `max |lambda_i|` of `h` (entries of order one), by
/// Hessenberg reduction and the Francis iteration, overwriting `h`; `None` when the iteration
/// does not converge or a modulus is not finite.
fn radius_in_units<T: Real, S: Square<T>>(h: &mut S) -> Option<T> {
    hessenberg(h);
    let (mut rho, mut finite) = (T::zero(), true);
    francis(h, |re, im| {
        let modulus = re.hypot(im);
        // `max` would pass over a NaN: it must fail the radius instead.
        finite &= modulus.is_finite();
        rho = rho.max(modulus);
    })?;
    finite.then_some(rho)
}

/// Reduce `h` in place to upper Hessenberg form `Q' h Q` by Householder
/// reflections on columns `0..n-2` (zeros below the subdiagonal set exactly). Each reflector's
/// vector is kept in the part of its column that the reduction zeroes, so no workspace is needed.
fn hessenberg<T: Real, S: Square<T>>(h: &mut S) {
    let n = h.order();
    let h = h.column_major();
    for k in 0..n.saturating_sub(2) {
        let (left, right) = h.split_at_mut((k + 1) * n);
        let col = &mut left[k * n..];
        // The reflector's vector, scaled by its largest entry so that its norm cannot overflow.
        let scale = col[k + 1..].iter().fold(T::zero(), |s, v| s.max(v.abs()));
        if scale == T::zero() {
            continue;
        }
        let mut norm2 = T::zero();
        for v in &mut col[k + 1..] {
            *v /= scale;
            norm2 += *v * *v;
        }
        let alpha = if col[k + 1] > T::zero() {
            -norm2.sqrt()
        } else {
            norm2.sqrt()
        };
        // `v' v` after `v_(k+1) -= alpha`: `norm2 - 2 alpha v_(k+1) + alpha^2`, formed without
        // cancellation (`alpha` has the opposite sign of `v_(k+1)`).
        let vtv = norm2 - alpha * col[k + 1] * T::lit(2.0) + alpha * alpha;
        col[k + 1] -= alpha;
        let tau = T::lit(2.0) / vtv;
        let v = &col[k + 1..];
        // h <- (I - tau v v') h on rows k+1.. (column k itself is set below), then
        // h <- h (I - tau v v') on columns k+1...
        for c in right.chunks_exact_mut(n) {
            let seg = &mut c[k + 1..];
            let dot = seg.iter().zip(v).fold(T::zero(), |s, (x, vi)| s + *vi * *x) * tau;
            for (x, vi) in seg.iter_mut().zip(v) {
                *x -= dot * *vi;
            }
        }
        for i in 0..n {
            let dot = right[i..]
                .iter()
                .step_by(n)
                .zip(v)
                .fold(T::zero(), |s, (x, vj)| s + *x * *vj)
                * tau;
            for (x, vj) in right[i..].iter_mut().step_by(n).zip(v) {
                *x -= dot * *vj;
            }
        }
        col[k + 1] = alpha * scale;
        for x in &mut col[k + 2..] {
            *x = T::zero();
        }
    }
}

/// The Francis double-shift QR iteration on the upper Hessenberg `h`, handing each eigenvalue
/// `(re, im)` to `found`; `None` if an eigenvalue takes more than [`SWEEPS_PER_EIGENVALUE`]
/// sweeps. Only the active window `l..=n` is updated (eigenvalues only, no Schur vectors).
fn francis<T: Real, S: Square<T>>(h: &mut S, mut found: impl FnMut(T, T)) -> Option<()> {
    let (eps, dim) = (T::EPS, h.order());
    let norm = (0..dim).fold(T::zero(), |s, i| {
        s + (i.saturating_sub(1)..dim).fold(T::zero(), |t, j| t + h[(i, j)].abs())
    });
    let mut exshift = T::zero();
    let mut iter = 0;
    let mut n = dim as isize - 1;
    while n >= 0 {
        let nu = n as usize;
        let l = small_subdiagonal(h, nu, norm, eps);
        if l == nu {
            // One real eigenvalue has converged.
            found(h[(nu, nu)] + exshift, T::zero());
            n -= 1;
            iter = 0;
        } else if l + 1 == nu {
            // A 2 x 2 block has converged: two real or a complex pair.
            two_by_two(h, nu, exshift, &mut found);
            n -= 2;
            iter = 0;
        } else {
            if iter == SWEEPS_PER_EIGENVALUE {
                return None;
            }
            let shifts = shifts(h, l, nu, iter, &mut exshift);
            sweep(h, l, nu, shifts, eps);
            iter += 1;
        }
    }
    Some(())
}

/// The largest `l <= n` whose subdiagonal entry `h[l, l-1]` is negligible against its
/// diagonal neighbours (`0` if none): the active window is `l..=n`.
fn small_subdiagonal<T: Real, S: Square<T>>(h: &S, n: usize, norm: T, eps: T) -> usize {
    let mut l = n;
    while l > 0 {
        let mut s = h[(l - 1, l - 1)].abs() + h[(l, l)].abs();
        if s == T::zero() {
            s = norm;
        }
        // An exact zero splits even where `s` is zero (the zero matrix).
        let sub = h[(l, l - 1)].abs();
        if sub == T::zero() || sub < eps * s {
            break;
        }
        l -= 1;
    }
    l
}

/// The eigenvalues of the converged block `h[n-1..=n, n-1..=n]` (plus `exshift`).
fn two_by_two<T: Real, S: Square<T>>(h: &S, n: usize, exshift: T, found: &mut impl FnMut(T, T)) {
    let w = h[(n, n - 1)] * h[(n - 1, n)];
    let p = (h[(n - 1, n - 1)] - h[(n, n)]) * T::lit(0.5);
    let q = p * p + w;
    let z = q.abs().sqrt();
    let x = h[(n, n)] + exshift;
    if q >= T::zero() {
        let z = if p >= T::zero() { p + z } else { p - z };
        found(x + z, T::zero());
        found(if z != T::zero() { x - w / z } else { x + z }, T::zero());
    } else {
        found(x + p, z);
        found(x + p, -z);
    }
}

/// The double shift `(x, y, w)` of one sweep on the window `l..=n` (`x`, `y` the trailing
/// diagonal entries, `w` the product of the trailing off-diagonal pair), with EISPACK's
/// exceptional shifts after 10 and 30 sweeps on an eigenvalue (`iter` sweeps done); both also
/// shift the window's diagonal, recorded in `exshift`.
fn shifts<T: Real, S: Square<T>>(h: &mut S, l: usize, n: usize, iter: usize, exshift: &mut T) -> [T; 3] {
    let mut x = h[(n, n)];
    let (mut y, mut w) = (T::zero(), T::zero());
    if l < n {
        y = h[(n - 1, n - 1)];
        w = h[(n, n - 1)] * h[(n - 1, n)];
    }
    if iter == 10 {
        *exshift += x;
        for i in l..=n {
            h[(i, i)] -= x;
        }
        let s = h[(n, n - 1)].abs() + h[(n - 1, n - 2)].abs();
        x = T::lit(0.75) * s;
        y = x;
        w = T::lit(-0.4375) * s * s;
    }
    if iter == 30 {
        let half = (y - x) * T::lit(0.5);
        let s = half * half + w;
        if s > T::zero() {
            let s = if y < x { -s.sqrt() } else { s.sqrt() };
            let s = x - w / (half + s);
            for i in l..=n {
                h[(i, i)] -= s;
            }
            *exshift += s;
            x = T::lit(0.964);
            y = x;
            w = x;
        }
    }
    [x, y, w]
}

/// One implicit double-shift QR sweep on the window `l..=n` of `h`: the bulge is started at the
/// lowest row `m` where two consecutive small subdiagonal entries allow it, and chased down by
/// 3 x 3 Householder reflections.
fn sweep<T: Real, S: Square<T>>(h: &mut S, l: usize, n: usize, [x, y, w]: [T; 3], eps: T) {
    // The first column of (H - s1 I)(H - s2 I), scaled, at the starting row m.
    let mut m = n - 2;
    let (mut p, mut q, mut r);
    loop {
        let z = h[(m, m)];
        let (rr, ss) = (x - z, y - z);
        p = (rr * ss - w) / h[(m + 1, m)] + h[(m, m + 1)];
        q = h[(m + 1, m + 1)] - z - rr - ss;
        r = h[(m + 2, m + 1)];
        let s = p.abs() + q.abs() + r.abs();
        p /= s;
        q /= s;
        r /= s;
        if m == l {
            break;
        }
        let coupling = h[(m, m - 1)].abs() * (q.abs() + r.abs());
        let size = p.abs() * (h[(m - 1, m - 1)].abs() + z.abs() + h[(m + 1, m + 1)].abs());
        if coupling < eps * size {
            break;
        }
        m -= 1;
    }
    for i in m + 2..=n {
        h[(i, i - 2)] = T::zero();
        if i > m + 2 {
            h[(i, i - 3)] = T::zero();
        }
    }
    // `lo^2 / 9 > 2^16 MIN_POSITIVE` and `3 / lo^2 < MAX / 2^16`, in both precisions.
    let lo = T::MIN_POSITIVE.sqrt() * T::lit(256.0);
    let hi = T::one() / lo;
    for k in m..n {
        let notlast = k != n - 1;
        let mut scale = T::one();
        if k != m {
            p = h[(k, k - 1)];
            q = h[(k + 1, k - 1)];
            r = if notlast { h[(k + 2, k - 1)] } else { T::zero() };
            scale = p.abs() + q.abs() + r.abs();
            if scale == T::zero() {
                continue;
            }
            // Only a vector outside `(lo, 1 / lo)` is scaled to unit size: inside, the squares
            // below neither overflow nor lose the largest entry to underflow, and the scaling
            // (a reciprocal and three products) would sit on the chase's chain of dependent
            // operations. A reciprocal, not three divisions; a subnormal `scale` has none.
            if scale > lo && scale < hi {
                scale = T::one();
            } else if scale >= T::MIN_POSITIVE {
                let inv = T::one() / scale;
                p *= inv;
                q *= inv;
                r *= inv;
            } else {
                p /= scale;
                q /= scale;
                r /= scale;
            }
        }
        let s = (p * p + q * q + r * r).sqrt();
        let s = if p < T::zero() { -s } else { s };
        if s == T::zero() {
            continue;
        }
        if k != m {
            h[(k, k - 1)] = -s * scale;
        } else if l != m {
            h[(k, k - 1)] = -h[(k, k - 1)];
        }
        let p1 = p + s;
        // `|s|` is within `(lo / 3, 3 / lo)` or near one after the scaling, and `|p1| >= |s|`
        // (`p` has the sign of `s`): both reciprocals are finite.
        let (inv_s, inv_p1) = (T::one() / s, T::one() / p1);
        let (vx, vy, vz) = (p1 * inv_s, q * inv_s, r * inv_s);
        let (q1, r1) = (q * inv_p1, r * inv_p1);
        reflect(h, k, n, l, notlast, [vx, vy, vz], [q1, r1]);
    }
}

/// Apply the bulge-chasing reflector at rows/columns `k..k+3` (`k..k+2` at the last step) to
/// the window: rows `k` over columns `k..=n`, columns `k` over rows `l..=min(n, k+3)`.
fn reflect<T: Real, S: Square<T>>(
    h: &mut S,
    k: usize,
    n: usize,
    l: usize,
    notlast: bool,
    [x, y, z]: [T; 3],
    [q, r]: [T; 2],
) {
    // On the column-major storage, one bounds check per column and per window instead of one
    // per entry: this function was a sixth of `riccati::dare`'s instructions at n = 8.
    let ld = h.order();
    let d = h.column_major();
    // Rows k..k+3, columns k..=n: three adjacent entries of each column.
    for col in d.chunks_exact_mut(ld).take(n + 1).skip(k) {
        let w = &mut col[k..];
        let mut p = w[0] + q * w[1];
        if notlast {
            p += r * w[2];
            w[2] -= p * z;
        }
        w[0] -= p * x;
        w[1] -= p * y;
    }
    // Columns k..k+3, rows l..=min(n, k+3): three column segments side by side.
    let rows = l..n.min(k + 3) + 1;
    let (head, tail) = d.split_at_mut((k + 1) * ld);
    let c0 = &mut head[k * ld..][rows.clone()];
    let (c1, rest) = tail.split_at_mut(ld);
    let c1 = &mut c1[rows.clone()];
    if notlast {
        let c2 = &mut rest[..ld][rows];
        for ((a, b), c) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
            let p = x * *a + y * *b + z * *c;
            *c -= p * r;
            *a -= p;
            *b -= p * q;
        }
    } else {
        for (a, b) in c0.iter_mut().zip(c1.iter_mut()) {
            let p = x * *a + y * *b;
            *a -= p;
            *b -= p * q;
        }
    }
}
