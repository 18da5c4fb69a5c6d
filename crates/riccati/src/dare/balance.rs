//! Diagonal state and input scalings of the DARE data, by exact powers of two, chosen by
//! balancing; the algorithms solve the scaled problem and the solution is mapped back.
//!
//! With `x = T z` and `u = E v` (`T`, `E` diagonal, entries powers of two) the data become
//!
//! ```text
//! A_z = T^-1 A T,   B_z = T^-1 B E,   Q_z = T Q T,   R_z = E R E,   S_z = T S E,
//! ```
//!
//! and the stabilizing solutions correspond by `X = T^-1 X_z T^-1` (closed loops
//! `A - B K = T (A_z - B_z K_z) T^-1`, similar). Multiplying by powers of two is exact, so the
//! scaled problem is the same problem in other units. Why it matters: the algorithms' rounding
//! errors are relative to the norms of the data they see. A state whose row of `A` is `1e9` and
//! whose column is zero (an unstable mode that the cost does not see, with a gain of `1e9` from
//! the other states) has a stabilizing solution whose entries for that state are `1e-22` of
//! `||X||`: in those units every algorithm loses it below rounding, and doubling returns the
//! non-stabilizing solution. In balanced units the same entries are of order one.
//!
//! The choice, in the notation of the extended pencil of `docs/theory.rst`:
//!
//! 1. `E` makes the diagonal of `R_z` of order one (`e_k` the power of two nearest
//!    `|R_kk|^-1/2`; `1` where `R_kk = 0`), so that `B_z` carries the input weights and
//!    `G = |B_z| |B_z|'` stands for `B R^-1 B'`.
//! 2. `T` balances the nonnegative Hamiltonian-shaped matrix `[[|A|, G], [|Q|, |A|']]` under
//!    the symplectic constraint (state `i` and costate `i` get reciprocal scalings), by the
//!    sweeps of LAPACK's `gebal`: state `i`'s "in" norm `c_i = ||(A_ki)_{k != i}, (Q_ki)_k,
//!    (S_ik e_k)_k||` grows with `t_i` and its "out" norm `r_i = ||(A_ik)_{k != i}, (G_ik)_k||`
//!    shrinks, and `t_i` is set so that `c_i = r_i`. One change to `gebal`: when the two
//!    cannot meet above `max(1, |A_ii|)`, the pencil's own diagonal, the larger one is brought
//!    to that floor instead. Without it a state whose column is zero (the case above,
//!    `c_i = 0`) is either left alone (`gebal` skips it) or scaled without bound; with it,
//!    that state's row is brought to the size of its diagonal, which is also what the same
//!    problem gets in any other power-of-two units: the choice is (up to the sweeps'
//!    factor-of-two granularity) equivariant under `D^-1 A D, D^-1 B, D Q D`, which is what
//!    makes the solver's decision independent of the units of the states.

use faer::{Mat, MatRef};

/// Largest `|log2|` of a scaling factor: `Q_z` and `X_z` stay within `2^(2 MAX_EXP)` of the data.
const MAX_EXP: i32 = 128;

/// Bound on the balancing sweeps. They end when no state is a factor two from its target; the
/// bound only guards against cycling.
const MAX_SWEEPS: usize = 100;

/// The scalings `T = diag(t)`, `E = diag(e)` (powers of two) of one problem.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Balancing {
    t: Vec<f64>,
    e: Vec<f64>,
}

impl Balancing {
    /// Choose `T` (and `E` when `scale_inputs`) for the data `(A, B, Q, R, S)` by the rule of
    /// the module docs. Without `scale_inputs`, `E = I` and the input weights `|R_kk|^-1/2`
    /// enter only `G`, the balancing's stand-in for `B R^-1 B'`.
    pub(crate) fn new(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: MatRef<'_, f64>,
        scale_inputs: bool,
    ) -> Self {
        let weights: Vec<f64> = (0..r.nrows()).map(|k| input_scale(r[(k, k)])).collect();
        let exps = state_exponents(a, b, q, s, &weights);
        Self {
            t: exps.iter().map(|&k| pow2(k)).collect(),
            e: if scale_inputs { weights } else { vec![1.0; r.nrows()] },
        }
    }

    /// The identity scalings of `n` states and `m` inputs.
    pub(crate) fn identity(n: usize, m: usize) -> Self {
        Self {
            t: vec![1.0; n],
            e: vec![1.0; m],
        }
    }

    /// `true` when both scalings are the identity (the scaled problem is the data).
    pub(crate) fn is_identity(&self) -> bool {
        self.t.iter().chain(&self.e).all(|&f| f == 1.0)
    }

    /// `(A_z, B_z, Q_z, R_z, S_z) = (T^-1 A T, T^-1 B E, T Q T, E R E, T S E)`.
    pub(crate) fn scale(
        &self,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: MatRef<'_, f64>,
    ) -> [Mat<f64>; 5] {
        let (t, e) = (&self.t, &self.e);
        [
            Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * t[j] / t[i]),
            Mat::from_fn(b.nrows(), b.ncols(), |i, k| b[(i, k)] * e[k] / t[i]),
            Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)] * t[i] * t[j]),
            Mat::from_fn(r.nrows(), r.ncols(), |k, l| r[(k, l)] * e[k] * e[l]),
            Mat::from_fn(s.nrows(), s.ncols(), |i, k| s[(i, k)] * t[i] * e[k]),
        ]
    }

    /// The data's solution `X = T^-1 X_z T^-1` from the scaled problem's `X_z`.
    pub(crate) fn unscale_x(&self, xz: MatRef<'_, f64>) -> Mat<f64> {
        let t = &self.t;
        Mat::from_fn(xz.nrows(), xz.ncols(), |i, j| xz[(i, j)] / t[i] / t[j])
    }
}

/// `2^k`, exact for `|k| <= 1023`.
fn pow2(k: i32) -> f64 {
    2f64.powi(k)
}

/// The power of two nearest `|r|^-1/2`, so that `e^2 |r|` is within a factor two of one; `1`
/// for `r = 0` (a singular input weight: nothing to normalize by).
fn input_scale(r: f64) -> f64 {
    if !(r.is_finite() && r != 0.0) {
        return 1.0;
    }
    pow2(((-0.5 * r.abs().log2()).round() as i32).clamp(-MAX_EXP, MAX_EXP))
}

/// The working copies `|A|`, `G = |B E| |B E|'`, `|Q|`, `|S E|` that the sweeps rescale.
struct Weights {
    a: Mat<f64>,
    g: Mat<f64>,
    q: Mat<f64>,
    s: Mat<f64>,
}

impl Weights {
    fn new(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, s: MatRef<'_, f64>, e: &[f64]) -> Self {
        let be = Mat::from_fn(b.nrows(), b.ncols(), |i, k| (b[(i, k)] * e[k]).abs());
        Self {
            a: Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)].abs()),
            g: &be * be.transpose(),
            q: Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)].abs()),
            s: Mat::from_fn(s.nrows(), s.ncols(), |i, k| (s[(i, k)] * e[k]).abs()),
        }
    }

    /// State `i`'s "in" and "out" norms `(c_i, r_i)` (module docs).
    fn norms(&self, i: usize) -> (f64, f64) {
        let n = self.a.nrows();
        let off = |k: usize, v: f64| if k == i { 0.0 } else { v * v };
        let c = (0..n)
            .map(|k| off(k, self.a[(k, i)]) + self.q[(k, i)].powi(2))
            .sum::<f64>()
            + (0..self.s.ncols()).map(|k| self.s[(i, k)].powi(2)).sum::<f64>();
        let r = (0..n)
            .map(|k| off(k, self.a[(i, k)]) + self.g[(i, k)].powi(2))
            .sum::<f64>();
        (c.sqrt(), r.sqrt())
    }

    /// `t_i <- f t_i`: state `i`'s column of `A`, row and column of `Q`, row of `S` times `f`;
    /// its row of `A`, row and column of `G` divided by `f`.
    fn rescale(&mut self, i: usize, f: f64) {
        let n = self.a.nrows();
        for k in 0..n {
            self.a[(k, i)] *= f;
            self.a[(i, k)] /= f;
            self.q[(k, i)] *= f;
            self.q[(i, k)] *= f;
            self.g[(k, i)] /= f;
            self.g[(i, k)] /= f;
        }
        for k in 0..self.s.ncols() {
            self.s[(i, k)] *= f;
        }
    }
}

/// `log2 t` by `gebal`-style sweeps with the diagonal floor (module docs).
fn state_exponents(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    e: &[f64],
) -> Vec<i32> {
    let n = a.nrows();
    let mut w = Weights::new(a, b, q, s, e);
    let mut exps = vec![0i32; n];
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        for (i, exp) in exps.iter_mut().enumerate() {
            let (c, r) = w.norms(i);
            if !(c.is_finite() && r.is_finite()) {
                continue;
            }
            let k = step(c, r, 1f64.max(a[(i, i)].abs()), *exp);
            if k != 0 {
                w.rescale(i, pow2(k));
                *exp += k;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    exps
}

/// The exponent `k` by which to scale `t_i` (current exponent `exp`), `0` for no change.
///
/// Scaling by `f` takes `(c, r)` to `(c f, r / f)`. When they can meet at or above `floor`
/// (`sqrt(c r) >= floor`) the target is `gebal`'s balance `c f = r / f`; otherwise the larger
/// side is brought to `floor` (a zero column or row, `c r = 0`, included). Both targets are
/// equivariant under a change of units of state `i`. A change is made only when the target is
/// at least a factor two away, which ends the sweeps.
fn step(c: f64, r: f64, floor: f64, exp: i32) -> i32 {
    let log_f = if (c * r).sqrt() >= floor {
        0.5 * (r / c).log2()
    } else if r >= c {
        (r / floor).log2()
    } else {
        (floor / c).log2()
    };
    if !(log_f.is_finite() && log_f.abs() >= 1.0) {
        return 0;
    }
    let k = log_f.round() as i32;
    (exp + k).clamp(-MAX_EXP, MAX_EXP) - exp
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    #[test]
    fn decoupled_state_row_is_brought_to_its_diagonal() {
        // The issue's reproducer: the third state's column of A is zero off the diagonal and Q
        // does not see it; its row is 6.6e9. Balanced, that row is of order one.
        let a = mat![[-0.6, 0.0, 0.0], [0.0, 0.04, 0.0], [-6.6e9, -2.1e8, 1.0001]];
        let b = mat![[-3.2e-7], [1.7e-5], [-930.0]];
        let q = mat![[1.0, 0.0, 0.0], [0.0, 1.7e10 / 1.1e12, 0.0], [0.0, 0.0, 0.0]];
        let r = mat![[1.0 / 1.1e12]];
        let s = Mat::<f64>::zeros(3, 1);
        let bal = Balancing::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref(), true);
        let [az, ..] = bal.scale(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref());
        let row = az[(2, 0)].hypot(az[(2, 1)]);
        assert!(row < 16.0, "balanced row of the decoupled state: {row:e}; {az:?}");
        // The map back is exact: scale X_z = T X T and recover X bit for bit.
        let x = mat![[1.5, -0.25, 3e-3], [-0.25, 2.0, 7.0], [3e-3, 7.0, 1e-10]];
        let xz = Mat::from_fn(3, 3, |i, j| x[(i, j)] * bal.t[i] * bal.t[j]);
        assert_eq!(bal.unscale_x(xz.as_ref()), x);
    }

    #[test]
    fn power_of_two_units_give_the_same_balanced_problem() {
        // D^-1 A D, D^-1 B, D Q D for D = diag(2^k): the balanced matrices agree to within the
        // sweeps' granularity (a factor two per entry).
        let a = mat![[0.9, 0.3, -0.2], [0.0, 0.5, 1.1], [0.0, -0.7, 0.4]];
        let b = mat![[0.3], [1.0], [-0.5]];
        let q = mat![[0.0, 0.0, 0.0], [0.0, 2.0, 0.5], [0.0, 0.5, 1.0]];
        let r = mat![[1.0]];
        let s = Mat::<f64>::zeros(3, 1);
        let d = [2f64.powi(25), 2f64.powi(-17), 2f64.powi(3)];
        let a2 = Mat::from_fn(3, 3, |i, j| a[(i, j)] * d[j] / d[i]);
        let b2 = Mat::from_fn(3, 1, |i, k| b[(i, k)] / d[i]);
        let q2 = Mat::from_fn(3, 3, |i, j| q[(i, j)] * d[i] * d[j]);
        let balanced = |a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>| {
            let bal = Balancing::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref(), true);
            bal.scale(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref())
        };
        let [az, ..] = balanced(&a, &b, &q);
        let [az2, ..] = balanced(&a2, &b2, &q2);
        for i in 0..3 {
            for j in 0..3 {
                let (x, y) = (az[(i, j)], az2[(i, j)]);
                assert!(
                    (x == 0.0 && y == 0.0) || (x / y).abs().log2().abs() <= 2.0,
                    "entry ({i}, {j}): {x:e} vs {y:e}"
                );
            }
        }
    }
}
