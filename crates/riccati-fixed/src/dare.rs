//! The generalized DARE `X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')` by
//! structure-preserving doubling, verified as `riccati::dare` verifies.

use crate::linalg::{
    add_symmetric_gram, add_symmetric_outer, cholesky_ok, finite, frobenius_norm, identity_plus_product, max_abs, mul,
    power_of_two_near, relative_change_squared, sym_eig_range, symmetric, symmetrize, Lu,
};
use crate::stein::{certify, certify_with, Certificate};
use crate::{Error, Real, SMatrix};

/// Steps without a new smallest change after which doubling is declared stagnant.
const STAGNATION_LIMIT: usize = 8;

/// Settings of [`dare`]; `DareOptions::default()` documents the defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DareOptions<T> {
    /// Largest accepted relative residual (see [`DareSolution::residual`]). Default
    /// [`Real::RESIDUAL_TOL`].
    pub residual_tol: T,
    /// Relative tolerance on `||M - M'||_F / ||M||_F` for `Q` and `R`. Default
    /// `max(1e-8, 100 eps)`.
    pub symmetry_tol: T,
    /// Iteration bound of the doubling. Default `100`.
    pub max_iter: usize,
    /// For games: the number of leading columns of `B` that belong to the maximizing player;
    /// then `X >= 0` and the maximizer's block of `R + B'XB` negative definite are required.
    /// Default `None`.
    pub maximizer_inputs: Option<usize>,
    /// For games, require the closed loop [`Real::GAME_MARGIN`] inside the unit circle.
    /// Default `true`.
    pub residual_robustness: bool,
}

impl<T: Real> Default for DareOptions<T> {
    fn default() -> Self {
        Self {
            residual_tol: T::RESIDUAL_TOL,
            symmetry_tol: T::lit(1e-8).max(T::lit(100.0) * T::EPS),
            max_iter: 100,
            maximizer_inputs: None,
            residual_robustness: true,
        }
    }
}

impl<T: Real> DareOptions<T> {
    /// Defaults, with the game split set: the first `n_max` inputs maximize.
    pub fn game(n_max: usize) -> Self {
        Self {
            maximizer_inputs: Some(n_max),
            ..Self::default()
        }
    }
}

/// A verified stabilizing solution of the DARE.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct DareSolution<T, const N: usize, const M: usize> {
    /// The stabilizing solution `X` (symmetric).
    pub x: SMatrix<T, N, N>,
    /// The gain `K = (B'XB + R)^-1 (B'XA + S')`; the closed loop is `A - B K`.
    pub gain: SMatrix<T, M, N>,
    /// Relative residual `||Res(X)||_F / (||X||_F + ||Q||_F + ||A'XA||_F + ||(A'XB + S) K||_F)`
    /// of the scaled data, as `riccati::DareSolution::residual`.
    pub residual: T,
    /// A certified upper bound of `rho(A - B K)`, below one ([`crate::Certificate`]); use
    /// [`crate::spectral_radius`] for the radius itself.
    pub spectral_radius: T,
    /// `||P||_F` of the closed loop's Lyapunov certificate `P = M'PM + I`; `None` when `X`
    /// itself proved the loop stable ([`crate::certify_with`]).
    pub lyapunov_norm: Option<T>,
    /// Doubling steps.
    pub iterations: usize,
}

/// Solve `X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')` for the stabilizing `X`,
/// without allocating.
///
/// `q` and `r` must be symmetric, `r` invertible (any inertia: games use
/// `R = blkdiag(-gamma^2 I, R_u)`); `s = None` means `S = 0`. The data `Q, R, S` are divided by
/// the power of two nearest their largest entry and `X` multiplied back. Doubling needs `R^-1`
/// (for `Abar = A - B R^-1 S'`, `G = B R^-1 B'`, `Qbar = Q - S R^-1 S'`); singular `R` is refused
/// with [`Error::NoStabilizingSolution`]. The answer is returned only after the residual, the
/// closed-loop certificate and, for games, the margin and saddle-point tests (crate docs).
///
/// ```
/// use riccati_fixed::{dare, DareOptions, SMatrix};
/// let one = SMatrix::<f64, 1, 1>::new(1.0);
/// let sol = dare(&one, &one, &one, &one, None, &DareOptions::default()).unwrap();
/// assert!((sol.x[(0, 0)] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-14);
/// ```
pub fn dare<T: Real, const N: usize, const M: usize>(
    a: &SMatrix<T, N, N>,
    b: &SMatrix<T, N, M>,
    q: &SMatrix<T, N, N>,
    r: &SMatrix<T, M, M>,
    s: Option<&SMatrix<T, N, M>>,
    opts: &DareOptions<T>,
) -> Result<DareSolution<T, N, M>, Error> {
    let p = Problem::validate(a, b, q, r, s, opts)?;
    let (x, iterations) = p.doubling(opts.max_iter)?;
    let c = p.measure(&x)?;
    let cert = p.verdict(&c, opts)?;
    p.admissible(&c, &cert, opts)?;
    Ok(DareSolution {
        x: p.in_data_units(c.x)?,
        gain: c.gain,
        residual: c.residual,
        spectral_radius: cert.spectral_radius,
        lyapunov_norm: cert.lyapunov_norm,
        iterations,
    })
}

/// Doubling's candidate for [`dare`], **unverified**: what [`dare_candidate`] returns.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct DareCandidate<T, const N: usize> {
    /// The last doubling iterate, in the data's units (symmetric, finite).
    pub x: SMatrix<T, N, N>,
    /// Doubling steps.
    pub iterations: usize,
}

/// The doubling of [`dare`] on validated data, without its acceptance tests: for a caller
/// that measures and certifies the candidate by its own definitions (the `riccati` crate's fast
/// path re-measures it in full by its dynamic solver's rules, so running [`dare`]'s tests as
/// well would only repeat them). Nothing about the returned matrix is checked beyond
/// finiteness: it is not a solution until such a caller has verified it.
///
/// The same data checks, scaling and errors as [`dare`] up to and including the doubling.
///
/// ```
/// use riccati_fixed::{dare_candidate, DareOptions, SMatrix};
/// let one = SMatrix::<f64, 1, 1>::new(1.0);
/// let c = dare_candidate(&one, &one, &one, &one, None, &DareOptions::default()).unwrap();
/// assert!((c.x[(0, 0)] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-14);
/// ```
pub fn dare_candidate<T: Real, const N: usize, const M: usize>(
    a: &SMatrix<T, N, N>,
    b: &SMatrix<T, N, M>,
    q: &SMatrix<T, N, N>,
    r: &SMatrix<T, M, M>,
    s: Option<&SMatrix<T, N, M>>,
    opts: &DareOptions<T>,
) -> Result<DareCandidate<T, N>, Error> {
    let p = Problem::validate(a, b, q, r, s, opts)?;
    let (x, iterations) = p.doubling(opts.max_iter)?;
    Ok(DareCandidate {
        x: p.in_data_units(x)?,
        iterations,
    })
}

/// `(Abar, G, Qbar)`, doubling's starting triple.
type Triple<T, const N: usize> = (SMatrix<T, N, N>, SMatrix<T, N, N>, SMatrix<T, N, N>);

/// Validated, symmetrized data with `Q, R, S` divided by `unit`.
struct Problem<T, const N: usize, const M: usize> {
    a: SMatrix<T, N, N>,
    b: SMatrix<T, N, M>,
    q: SMatrix<T, N, N>,
    r: SMatrix<T, M, M>,
    s: SMatrix<T, N, M>,
    unit: T,
}

/// A measured candidate.
struct Candidate<T, const N: usize, const M: usize> {
    x: SMatrix<T, N, N>,
    gain: SMatrix<T, M, N>,
    acl: SMatrix<T, N, N>,
    /// `R + B'XB`.
    h: SMatrix<T, M, M>,
    residual: T,
}

/// `Err(NoStabilizingSolution)` with no candidate to report.
fn no_candidate(reason: &'static str) -> Error {
    Error::NoStabilizingSolution {
        reason,
        residual: f64::INFINITY,
        spectral_radius: f64::INFINITY,
    }
}

impl<T: Real, const N: usize, const M: usize> Problem<T, N, M> {
    fn validate(
        a: &SMatrix<T, N, N>,
        b: &SMatrix<T, N, M>,
        q: &SMatrix<T, N, N>,
        r: &SMatrix<T, M, M>,
        s: Option<&SMatrix<T, N, M>>,
        opts: &DareOptions<T>,
    ) -> Result<Self, Error> {
        const { assert!(N >= 1 && M >= 1, "the DARE needs at least one state and one input") };
        check_options(opts)?;
        finite("A", a)?;
        finite("B", b)?;
        let q = symmetric("Q", q, opts.symmetry_tol)?;
        let r = symmetric("R", r, opts.symmetry_tol)?;
        let s = match s {
            Some(s) => {
                finite("S", s)?;
                *s
            }
            None => SMatrix::zeros(),
        };
        if opts.maximizer_inputs.is_some_and(|k| k > M) {
            return Err(Error::InvalidArgument {
                name: "maximizer_inputs",
                reason: "exceeds the number of columns of B",
            });
        }
        let unit = power_of_two_near(max_abs(&q).max(max_abs(&r)).max(max_abs(&s)));
        weights_survive("Q", &q, unit)?;
        weights_survive("R", &r, unit)?;
        weights_survive("S", &s, unit)?;
        Ok(Self {
            a: *a,
            b: *b,
            q: q / unit,
            r: r / unit,
            s: s / unit,
            unit,
        })
    }

    /// `x * unit`, refused as an overflow when not finite.
    fn in_data_units(&self, x: SMatrix<T, N, N>) -> Result<SMatrix<T, N, N>, Error> {
        let x = x * self.unit;
        if !crate::linalg::all_finite(&x) {
            return Err(Error::Overflow {
                what: "Riccati solution X",
                value: max_abs(&x).to_f64(),
            });
        }
        Ok(x)
    }

    /// `(Abar, G, Qbar)`: the cross term and `R` folded into doubling's starting triple.
    ///
    /// `R^-1` is formed from `R` as given when its LU pivot ratio exceeds `1e4 eps`, else from
    /// the inputs rescaled by powers of two, `(B, R, S) -> (B E, E R E, S E)`
    /// ([`input_scaling`]): the triple is the same in exact arithmetic (`B E (E R E)^-1 E B' =
    /// B R^-1 B'`), and a pivot ratio of `R` as given depends on the inputs' units: `R = I` with
    /// one input in other units, `u_2 = c v_2`, is `diag(1, c^2)`, refused for `c^2 <= 1e4 eps`
    /// before this scaling. A truly singular `R` (a zero pivot after scaling) is still refused;
    /// a `G = B R^-1 B'` that is large in every unit is left to the residual test.
    fn triple(&self) -> Result<Triple<T, N>, Error> {
        let singular = || no_candidate("doubling needs R invertible and R is (nearly) singular");
        // 1e4 eps is the dynamic crate's 1e-12 pivot ratio in f64.
        let invertible = |lu: &Lu<T, M>| lu.pivot_ratio() > T::lit(1e4) * T::EPS;
        let (lu, b, s) = match Lu::new(self.r).filter(invertible) {
            Some(lu) => (lu, self.b, self.s),
            None => {
                let e = input_scaling(&self.r);
                let scale_cols = |m: &SMatrix<T, N, M>| SMatrix::<T, N, M>::from_fn(|i, j| m[(i, j)] * e[j]);
                let r = SMatrix::<T, M, M>::from_fn(|i, j| e[i] * self.r[(i, j)] * e[j]);
                let lu = Lu::new(r).filter(invertible).ok_or_else(singular)?;
                (lu, scale_cols(&self.b), scale_cols(&self.s))
            }
        };
        let rinv_bt = lu.solve(&b.transpose());
        let rinv_st = lu.solve(&s.transpose());
        let abar = self.a - b * rinv_st;
        let qbar = symmetrize(&(self.q - s * rinv_st));
        let g = symmetrize(&(b * rinv_bt));
        Ok((abar, g, qbar))
    }

    /// Doubling (Chu, Fan, Lin 2005): `W = I + G H`, `A+ = A W^-1 A`, `G+ = G + A W^-1 G A'`,
    /// `H+ = H + A' H W^-1 A`; `H -> X` quadratically. Returns the unverified `X` and the step
    /// count.
    fn doubling(&self, max_iter: usize) -> Result<(SMatrix<T, N, N>, usize), Error> {
        let (mut ak, mut g, mut h) = self.triple()?;
        let breakdown = || no_candidate("doubling broke down (singular I + G H or non-finite iterates)");
        // The changes are squared (`relative_change_squared`), and so is every threshold below.
        let (eps, inf) = (T::EPS, T::one() / T::zero());
        let (mut best, mut since_best, mut previous) = (inf, 0, inf);
        let floor = T::lit(100.0 * N as f64) * eps;
        let floor = floor * floor;
        for k in 1..=max_iter {
            let lu = Lu::new(identity_plus_product(&g, &h)).ok_or_else(breakdown)?;
            let (wa, wg) = lu.solve_pair(&ak, &g);
            let next = add_symmetric_gram(&h, &ak, &mul(&h, &wa));
            let (change, next_finite) = relative_change_squared(&next, &h);
            if !next_finite {
                return Err(breakdown());
            }
            h = next;
            // The stop tests read only the change, so they come before `G` and `A` are updated:
            // the step that stops would only discard them (three of its seven `n^3` products).
            // The change is below `4 eps`.
            if change <= T::lit(16.0) * eps * eps {
                return Ok((h, k));
            }
            // Converging quadratically, the change at least halves per step until it reaches the
            // rounding floor; a change near the floor that no longer halves is that floor (the
            // residual test then judges the candidate). Without this, f32 (whose changes rarely
            // reach 4 eps) spent STAGNATION_LIMIT idle steps on every solve.
            if change <= floor && change > T::lit(0.25) * previous {
                return Ok((h, k));
            }
            // Quadratic convergence, `d_{k+1} ~ d_k^2 / d_{k-1}`: the change the next step
            // would make, predicted from the last two, is below `eps` (`d_k^3 / d_(k-1)^2 <=
            // eps`, here squared), so `H` is already at rounding level and that step (a sixth
            // of a typical solve) would only confirm it. Under linear convergence (a loop near
            // the circle) the prediction is `d_k / 4` and stops no earlier than the `4 eps`
            // test. Whether `H` is a solution is not decided here: every caller's residual test
            // and certificate judge it.
            if change <= eps && previous.is_finite() && {
                let ratio = change / previous;
                ratio * ratio * change <= eps * eps
            } {
                return Ok((h, k));
            }
            g = add_symmetric_outer(&g, &mul(&ak, &wg), &ak);
            ak = mul(&ak, &wa);
            if !crate::linalg::all_finite(&g) {
                return Err(breakdown());
            }
            // `A_k = 0`: `H` no longer changes.
            if ak.as_slice().iter().all(|v| *v == T::zero()) {
                return Ok((h, k));
            }
            previous = change;
            if change < best {
                (best, since_best) = (change, 0);
            } else {
                since_best += 1;
                // Stuck at rounding level (a change of at most `sqrt(eps)`): hand the candidate
                // to verification. Stuck far from it: eigenvalues on the unit circle, no
                // stabilizing solution.
                if since_best >= STAGNATION_LIMIT {
                    return if best <= eps {
                        Ok((h, k))
                    } else {
                        Err(no_candidate(
                            "doubling stagnated: eigenvalues on or near the unit circle",
                        ))
                    };
                }
            }
        }
        Err(no_candidate("doubling did not converge within max_iter steps"))
    }

    /// Gain, closed loop and relative residual of `x`, every product formed once.
    fn measure(&self, x: &SMatrix<T, N, N>) -> Result<Candidate<T, N, M>, Error> {
        let (a, b) = (&self.a, &self.b);
        let xa = x * a;
        let xb = x * b;
        let axa = a.transpose() * xa;
        let axb_s = a.transpose() * xb + self.s;
        let h = b.transpose() * xb + self.r;
        let lu = Lu::new(h).ok_or_else(|| no_candidate("R + B'XB is singular: the gain is not determined"))?;
        let gain = lu.solve(&axb_s.transpose());
        let corr = axb_s * gain;
        let res = symmetrize(&(self.q + axa - corr - x));
        let scale = frobenius_norm(x) + frobenius_norm(&self.q) + frobenius_norm(&axa) + frobenius_norm(&corr);
        let residual = if scale > T::zero() {
            frobenius_norm(&res) / scale
        } else {
            frobenius_norm(&res)
        };
        let residual = if residual.is_finite() {
            residual
        } else {
            T::one() / T::zero()
        };
        Ok(Candidate {
            x: *x,
            gain,
            acl: a - b * gain,
            h,
            residual,
        })
    }

    /// The residual test, the closed loop's certificate and, for games, the margin.
    fn verdict(&self, c: &Candidate<T, N, M>, opts: &DareOptions<T>) -> Result<Certificate<T>, Error> {
        let fail = |reason, radius: f64| Error::NoStabilizingSolution {
            reason,
            residual: c.residual.to_f64(),
            spectral_radius: radius,
        };
        if !(c.residual <= opts.residual_tol) {
            return Err(fail("relative residual exceeds the tolerance", f64::NAN));
        }
        // A control DARE's X is a Lyapunov matrix of its own loop (`certify_with`); a game's
        // weights are indefinite, so its X proves nothing there and the Stein certificate runs.
        let cert = match opts.maximizer_inputs {
            None => certify_with("closed loop", &c.acl, &c.x),
            Some(_) => certify("closed loop", &c.acl),
        };
        let cert = cert.map_err(|e| match e {
            Error::NotStable {
                spectral_radius,
                detail,
                ..
            } => fail(detail, spectral_radius),
            other => other,
        })?;
        let game = opts.maximizer_inputs.is_some() && opts.residual_robustness;
        if game && !(T::one() - cert.spectral_radius >= T::GAME_MARGIN) {
            return Err(fail(
                "closed loop within GAME_MARGIN of the unit circle: the game is at (or within rounding of) \
                 its H-infinity level",
                cert.spectral_radius.to_f64(),
            ));
        }
        Ok(cert)
    }

    /// `X >= 0` (up to `1e3 eps max(||X||_F, 1)`) and the maximizer's block of `R + B'XB`
    /// negative definite, by Cholesky tests; eigenvalues only for the error report.
    fn admissible(&self, c: &Candidate<T, N, M>, cert: &Certificate<T>, opts: &DareOptions<T>) -> Result<(), Error> {
        let Some(k) = opts.maximizer_inputs else { return Ok(()) };
        let slack = T::lit(1e3) * T::EPS * frobenius_norm(&c.x).max(T::one());
        let psd = cholesky_ok(&c.x, N, -slack);
        let h = symmetrize(&c.h);
        let neg_def = cholesky_ok(&(-h), k, T::zero());
        if psd && neg_def {
            return Ok(());
        }
        let (min_eig_x, _) = sym_eig_range(c.x, N);
        let max_eig_maximizer = if k == 0 {
            T::one() / -T::zero()
        } else {
            sym_eig_range(h, k).1
        };
        Err(Error::NotAdmissible {
            failed: if psd {
                "the maximizer's block of R + B'XB is not negative definite"
            } else {
                "X has a negative eigenvalue"
            },
            min_eig_x: (min_eig_x * self.unit).to_f64(),
            max_eig_maximizer: (max_eig_maximizer * self.unit).to_f64(),
            residual: c.residual.to_f64(),
            spectral_radius: cert.spectral_radius.to_f64(),
        })
    }
}

/// `E = diag(e)`, `e_i` the power of two nearest `1 / sqrt(|R_ii|)` (`1` where `R_ii = 0`):
/// `E R E` has a diagonal of magnitude in `[1/2, 2)` (an exact scaling, powers of two).
fn input_scaling<T: Real, const M: usize>(r: &SMatrix<T, M, M>) -> [T; M] {
    core::array::from_fn(|i| match r[(i, i)].abs() {
        d if d > T::zero() => T::one() / power_of_two_near(d.sqrt()),
        _ => T::one(),
    })
}

/// Refuse weights that division by the common `unit` would push below the normal range: a
/// `Q = 1e-100` beside `R = 1e300` became `Q = 0`, and `X = 0` solved that equation with
/// residual zero. (The dynamic crate scales the inputs separately there; this crate has one
/// unit and says so.)
fn weights_survive<T: Real, const R: usize, const C: usize>(
    name: &'static str,
    m: &SMatrix<T, R, C>,
    unit: T,
) -> Result<(), Error> {
    if m.iter().all(|&v| v == T::zero() || (v / unit).abs() >= T::MIN_POSITIVE) {
        return Ok(());
    }
    Err(Error::InvalidArgument {
        name,
        reason: "has nonzero entries below the floating-point range relative to the largest weight \
                 (Q, R and S are divided by one power of two near their largest entry)",
    })
}

fn check_options<T: Real>(opts: &DareOptions<T>) -> Result<(), Error> {
    let positive = |v: T| v.is_finite() && v > T::zero();
    if !positive(opts.residual_tol) {
        return Err(Error::InvalidArgument {
            name: "residual_tol",
            reason: "must be finite and positive",
        });
    }
    if !positive(opts.symmetry_tol) {
        return Err(Error::InvalidArgument {
            name: "symmetry_tol",
            reason: "must be finite and positive",
        });
    }
    if opts.max_iter == 0 {
        return Err(Error::InvalidArgument {
            name: "max_iter",
            reason: "must be at least 1",
        });
    }
    Ok(())
}
