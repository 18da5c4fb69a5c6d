//! The generalized discrete algebraic Riccati equation.
//!
//! ```text
//! X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S'),   K = (B'XB + R)^-1 (B'XA + S')
//! ```
//!
//! with `R` symmetric and possibly indefinite (H-infinity games use
//! `R = blkdiag(-gamma^2 I, R_u)`). [`dare`] returns the stabilizing solution,
//! `rho(A - B K) < 1`, and only after measuring it: the relative residual must be below the
//! tolerance, the closed loop must be certified stable ([`crate::stability::certify`]: balanced,
//! with a verified Lyapunov certificate), the certificate must be robust enough that the
//! residual cannot have moved the loop across the unit circle (for a game, its loop must lie
//! [`GAME_MARGIN`] inside the circle), and, when a game split is given, the saddle-point
//! conditions must hold. The equation is homogeneous in `(Q, R, S, X)`: the data are divided by the power of
//! two nearest their largest entry before the solve and `X` multiplied back after it, so
//! data near the top of the `f64` range are solved and checked as data of order one. The
//! algorithms run first in the data's units; unless a candidate verifies there with a
//! residual within 1/8 of the tolerance, they run (and decide) in balanced units (`balance`:
//! `x = T z`, `u = E v` with `T`, `E` diagonal powers of two, `X = T^-1 X_z T^-1`), so that
//! such a problem is solved as any power-of-two rescaling of its states would be; every
//! check above is made on the data, after mapping the candidate back. Doubling
//! (structure-preserving, `sda`) is tried first for speed; the ordered generalized Schur form
//! of the extended pencil (`qz`) is the fallback; either candidate is polished (in balanced
//! units) by a Newton step when its residual is not
//! already at rounding level.
//!
//! Before all of this, problems with `n <= 8` states and `m <= 4` inputs are handed to the
//! fixed-size, allocation-free solver of `riccati-fixed` (`fast`, [`DareOptions::fast_path`]):
//! its candidate is measured again here by the definitions above and returned only when it
//! passes each test at least as strictly; anything else runs the general path.

mod balance;
mod compensated;
mod fast;
mod measure;
mod qz;
mod reorder;
mod sda;
mod units;

#[cfg(feature = "parallel")]
pub(crate) use fast::dare_fixed_into;
pub use fast::{dare_fixed_attempt, fast_path_serves};

use crate::check;
use crate::error::{Error, Result};
use crate::stability::{self, Certificate};
use balance::Balancing;
use faer::prelude::*;
use faer::{Mat, MatRef};
use measure::DATA_STEP_GAIN;
use units::InputScale;

/// Which algorithm to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Method {
    /// Doubling first, ordered QZ if doubling fails or its answer fails verification.
    Auto,
    /// Structure-preserving doubling only.
    Doubling,
    /// Ordered generalized Schur form of the extended pencil only.
    OrderedQz,
}

/// Settings of [`dare`]; `DareOptions::default()` documents the defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DareOptions {
    /// Largest accepted relative residual (see [`DareSolution::residual`]). Default `1e-8`.
    pub residual_tol: f64,
    /// Relative tolerance on the asymmetry of `Q` and `R`. Default
    /// [`check::DEFAULT_SYMMETRY_TOL`].
    pub symmetry_tol: f64,
    /// Iteration bound of the doubling. Default `100` (it converges quadratically; typical
    /// counts are 5 to 15).
    pub max_iter: usize,
    /// Algorithm. Default [`Method::Auto`].
    pub method: Method,
    /// For games: the number of leading columns of `B` that belong to the maximizing player.
    /// When set, the solution must also satisfy `X >= 0` and have the maximizer's block of
    /// `R + B'XB` negative definite. Default `None`.
    pub maximizer_inputs: Option<usize>,
    /// For games, require the closed loop to lie [`GAME_MARGIN`] inside the unit circle, so
    /// that a level at (or within rounding of) the H-infinity norm is refused. Default
    /// `true`; a caller that certifies its final answer by other means (the H-infinity
    /// central controller, verified on its closed loop) may turn it off for intermediate
    /// equations.
    pub residual_robustness: bool,
    /// Try the fixed-size, allocation-free solver of `riccati-fixed` first where it is compiled
    /// for the sizes (`n <= 8`, `m <= 4`, [`fast_path_serves`]): its candidate is returned only
    /// after every test of this module's acceptance, made again on the same data (module
    /// `fast`), and any refusal runs the general path. Default `true`; `false` runs the general
    /// path only (the tests compare the two).
    pub fast_path: bool,
}

impl Default for DareOptions {
    fn default() -> Self {
        Self {
            residual_tol: 1e-8,
            symmetry_tol: check::DEFAULT_SYMMETRY_TOL,
            max_iter: 100,
            method: Method::Auto,
            maximizer_inputs: None,
            residual_robustness: true,
            fast_path: true,
        }
    }
}

impl DareOptions {
    /// Defaults, with the game split set: the first `n_max` inputs maximize.
    pub fn game(n_max: usize) -> Self {
        Self {
            maximizer_inputs: Some(n_max),
            ..Self::default()
        }
    }
}

/// How a returned solution was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SolvedBy {
    /// Structure-preserving doubling.
    Doubling,
    /// Ordered generalized Schur form of the extended pencil.
    OrderedQz,
}

impl SolvedBy {
    /// Short lower-case name: `"doubling"` or `"ordered-qz"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Doubling => "doubling",
            Self::OrderedQz => "ordered-qz",
        }
    }
}

/// A verified stabilizing solution of the DARE with its diagnostics.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct DareSolution {
    /// The stabilizing solution `X` (symmetric).
    pub x: Mat<f64>,
    /// The gain `K = (B'XB + R)^-1 (B'XA + S')`; the closed loop is `A - B K`.
    pub gain: Mat<f64>,
    /// `rho(A - B K)`, below one.
    pub spectral_radius: f64,
    /// Relative residual `||Res(X)||_F / (||X||_F + ||Q||_F + ||A'XA||_F + ||(A'XB + S) K||_F)`.
    ///
    /// Computed in double-double where a first-order bound on the `f64` figure's rounding error
    /// could reach 1/16 of the tolerance or of the residual, so that it can decide against the
    /// tolerance; elsewhere the `f64` figure, whose error is below that bound (far under the
    /// tolerance, not always under the residual: an ill-conditioned case reports 7.3e-14 for a
    /// 50-digit residual of 7.6e-15).
    pub residual: f64,
    /// The algorithm whose candidate was accepted.
    pub method: SolvedBy,
    /// Iterations of that algorithm (doubling steps; 0 for QZ).
    pub iterations: usize,
    /// Newton refinement steps applied to the candidate.
    pub refinement_steps: usize,
}

/// Solve `X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')` for the stabilizing `X`.
///
/// `a` is `n x n`, `b` is `n x m`, `q` is `n x n` symmetric, `r` is `m x m` symmetric (any
/// inertia, singular allowed on the QZ path), `s` is `n x m` or `None` for zero. Returns only a
/// solution that passed verification; otherwise a typed [`Error`] carrying the figures.
///
/// For `n <= 8`, `m <= 4` the fixed-size solver of `riccati-fixed` is tried first
/// ([`DareOptions::fast_path`]); its answer is held to the same acceptance, and the general
/// path below (doubling, then ordered QZ) runs whenever it does not answer.
///
/// ```
/// use faer::mat;
/// let a = mat![[1.0]];
/// let sol = riccati::dare(a.as_ref(), a.as_ref(), a.as_ref(), a.as_ref(), None,
///                         &riccati::DareOptions::default()).unwrap();
/// assert!((sol.x[(0, 0)] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-12);
/// ```
pub fn dare(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    opts: &DareOptions,
) -> Result<DareSolution> {
    // Before the workspace: at n = 2 its allocation alone cost more than the fixed solve.
    if let Some(sol) = dare_fixed_attempt(a, b, q, r, s, opts) {
        return Ok(sol);
    }
    let data = Problem::validate(a, b, q, r, s, opts)?;
    data.solve(opts, &mut sda::Workspace::new(a.nrows()))
}

/// Buffers of the doubling iteration for DAREs with `n` states, reused across solves.
///
/// A control loop that recomputes its gain every cycle (gain scheduling, adaptive LQR, a
/// moving-horizon model) allocates the workspace once and calls [`DareWorkspace::solve`];
/// [`dare`] is the same solve with a fresh workspace. The doubling's iterates and scratch are
/// reused; the start-up transformation, the verification (products, LU, eigenvalues) and the
/// returned matrices still allocate, `O(10)` small matrices per solve against `O(10)` per
/// doubling step without reuse.
///
/// ```
/// use faer::mat;
/// let mut ws = riccati::DareWorkspace::new(1);
/// let opts = riccati::DareOptions::default();
/// for a in [0.5, 1.0, 2.0] {
///     let a = mat![[a]];
///     let one = mat![[1.0]];
///     let sol = ws.solve(a.as_ref(), one.as_ref(), one.as_ref(), one.as_ref(), None, &opts).unwrap();
///     assert!(sol.spectral_radius < 1.0);
/// }
/// ```
#[derive(Debug)]
pub struct DareWorkspace {
    sda: sda::Workspace,
}

impl DareWorkspace {
    /// A workspace for problems with `n` states (any number of inputs).
    pub fn new(n: usize) -> Self {
        Self {
            sda: sda::Workspace::new(n),
        }
    }

    /// The state dimension this workspace serves.
    pub fn dim(&self) -> usize {
        self.sda.dim()
    }

    /// [`dare`] in this workspace: same arguments, same verification, same result. `a` must
    /// have [`DareWorkspace::dim`] rows, otherwise [`Error::ShapeMismatch`] names `A`.
    pub fn solve(
        &mut self,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: Option<MatRef<'_, f64>>,
        opts: &DareOptions,
    ) -> Result<DareSolution> {
        let n = self.dim();
        if a.nrows() == n {
            if let Some(sol) = dare_fixed_attempt(a, b, q, r, s, opts) {
                return Ok(sol);
            }
        }
        let data = Problem::validate(a, b, q, r, s, opts)?;
        if a.nrows() != n {
            return Err(Error::ShapeMismatch {
                name: "A",
                expected: format!("({n}, {n}), the workspace's size"),
                got: check::shape_str(a.nrows(), a.ncols()),
            });
        }
        data.solve(opts, &mut self.sda)
    }
}

/// The data `(A, B, Q, R, S)` of one DARE, in one system of units.
struct Data {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    s: Mat<f64>,
}

/// The problem in balanced units ([`balance`]), where the algorithms run.
struct Units {
    /// `T`, `E` with `z = (T^-1 A T, T^-1 B E, T Q T, E R E, T S E)`.
    bal: Balancing,
    /// The balanced problem; `None` when the balancing is the identity (then it is the data).
    z: Option<Data>,
}

/// Validated, symmetrized data of one DARE, with `Q, R, S` divided by `unit`, and the units
/// the algorithms try in turn.
struct Problem {
    /// The data (`Q, R, S` divided by `unit`): every verification is done on these.
    data: Data,
    /// The balanced units, the first with the inputs left as they are, the second (when it
    /// differs) with the input weights normalized too ([`Balancing::new`]).
    units: Vec<Units>,
    /// The power of two that `Q, R, S` were divided by; the solution of the data is `unit X`.
    unit: f64,
    /// The inputs' scaling `E`, applied before `unit` (`B E, E R E, S E`): the data's gain is
    /// `E K`.
    inputs: InputScale,
}

/// A measured candidate.
struct Candidate {
    x: Mat<f64>,
    gain: Mat<f64>,
    /// `A - B K`.
    acl: Mat<f64>,
    /// The residual matrix `Q + A'XA - (A'XB + S) K - X`.
    res: Mat<f64>,
    /// `B'XB + R` and `A'XB + S`, the gain's two factors.
    h: Mat<f64>,
    axb_s: Mat<f64>,
    residual: f64,
    /// The product that overflowed, if one did; the residual is then infinite.
    overflowed: Option<&'static str>,
}

impl Problem {
    fn validate(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: Option<MatRef<'_, f64>>,
        opts: &DareOptions,
    ) -> Result<Self> {
        check_options(opts)?;
        let n = check::square("A", a)?;
        check::finite("A", a)?;
        if b.nrows() != n || b.ncols() == 0 {
            return Err(Error::ShapeMismatch {
                name: "B",
                expected: format!("({n}, m) with m >= 1"),
                got: check::shape_str(b.nrows(), b.ncols()),
            });
        }
        let m = b.ncols();
        check::finite("B", b)?;
        check::shape("Q", q, n, n)?;
        check::shape("R", r, m, m)?;
        let q = check::symmetric("Q", q, opts.symmetry_tol)?;
        let r = check::symmetric("R", r, opts.symmetry_tol)?;
        let s = match s {
            Some(s) => {
                check::shape("S", s, n, m)?;
                check::finite("S", s)?;
                s.to_owned()
            }
            None => Mat::zeros(n, m),
        };
        if let Some(k) = opts.maximizer_inputs {
            if k > m {
                return Err(Error::InvalidArgument {
                    name: "maximizer_inputs",
                    reason: format!("is {k} but b has only {m} columns"),
                });
            }
        }
        let units::InUnits {
            inputs,
            b,
            weights: [q, r, s],
            unit,
        } = units::in_units(b, q, r, s)?;
        let data = Data {
            a: a.to_owned(),
            b,
            q,
            r,
            s,
        };
        let mut units: Vec<Units> = Vec::with_capacity(2);
        for scale_inputs in [false, true] {
            let bal = data.balancing(scale_inputs);
            if units.iter().any(|u| u.bal == bal) {
                continue;
            }
            let z = (!bal.is_identity()).then(|| data.scaled(&bal));
            units.push(Units { bal, z });
        }
        Ok(Self {
            data,
            units,
            unit,
            inputs,
        })
    }

    fn solve(&self, opts: &DareOptions, ws: &mut sda::Workspace) -> Result<DareSolution> {
        let methods: &[SolvedBy] = match opts.method {
            Method::Doubling => &[SolvedBy::Doubling],
            Method::OrderedQz => &[SolvedBy::OrderedQz],
            _ => &[SolvedBy::Doubling, SolvedBy::OrderedQz],
        };
        let mut failures: Vec<String> = Vec::new();
        let mut best: Option<Candidate> = None;
        let mut not_admissible: Option<Error> = None;
        // The data's own units first, when no balancing is the identity: a candidate that
        // verifies there within [`DATA_MARGIN`] of the tolerance is returned, as it was before
        // balancing existed, so balancing changes no answer the data's units give with room to
        // spare. (The H-infinity Z of the SB10DD example: doubling in balanced units verified
        // at a residual of 1.8e-7 against the tolerance 1e-6 and moved Z 1.5e-8 from SB10DD's;
        // the data's ordered QZ verifies at 5e-8, 4.5e-9 from it.) Any other outcome there is
        // discarded, failures and error reports included: the balanced units decide, so the
        // data's units never rescue a problem, nor accept one near the tolerance (with no
        // margin, an ill-conditioned property case accepted there under 1e-8 was put at
        // 1.32e-8 by the test's independent evaluation).
        if self.units.iter().all(|u| u.z.is_some()) {
            let data_units = Units {
                bal: Balancing::identity(self.data.b.nrows(), self.data.b.ncols()),
                z: None,
            };
            for &method in methods {
                crate::interrupt::check()?;
                let (mut scratch_best, mut scratch_inadmissible) = (None, None);
                let attempt = self.candidate(&data_units, method, opts, ws).and_then(|(x, iters)| {
                    self.accept(
                        &data_units,
                        x,
                        method,
                        iters,
                        opts,
                        &mut scratch_best,
                        &mut scratch_inadmissible,
                    )
                });
                if let Ok(sol) = attempt {
                    if sol.residual * DATA_MARGIN <= opts.residual_tol {
                        return self.unscaled(sol);
                    }
                }
            }
        }
        for (which, units) in self.units.iter().enumerate() {
            for &method in methods {
                // A stop request ends the solve; the sticky check also catches one that arrived
                // inside the previous method and was reported there as a mere failure.
                crate::interrupt::check()?;
                let attempt = self
                    .candidate(units, method, opts, ws)
                    .and_then(|(x, iters)| self.accept(units, x, method, iters, opts, &mut best, &mut not_admissible));
                match attempt {
                    Ok(sol) => return self.unscaled(sol),
                    Err(why) if which == 0 => failures.push(format!("{}: {why}", method.name())),
                    Err(why) => failures.push(format!("{} with input weights normalized: {why}", method.name())),
                }
            }
        }
        crate::interrupt::check()?;
        // A verified stabilizing solution that fails the saddle-point test is the answer to
        // report: the equation was solved, the game has no value at this level.
        if let Some(e) = not_admissible {
            return Err(e);
        }
        // Even the best candidate could not be measured: the data's scale, not the equation,
        // is what failed.
        if let Some(what) = best.as_ref().and_then(|c| c.overflowed) {
            return Err(Error::Overflow {
                what,
                value: f64::INFINITY,
            });
        }
        let (residual, spectral_radius) = best.map_or((f64::INFINITY, f64::INFINITY), |c| {
            (
                c.residual,
                check::spectral_radius(c.acl.as_ref()).unwrap_or(f64::INFINITY),
            )
        });
        Err(Error::NoStabilizingSolution {
            reason: failures.join("; "),
            residual,
            spectral_radius,
        })
    }

    /// An unverified candidate `X_z` of the balanced problem from one algorithm, with its
    /// iteration count.
    fn candidate(
        &self,
        units: &Units,
        method: SolvedBy,
        opts: &DareOptions,
        ws: &mut sda::Workspace,
    ) -> std::result::Result<(Mat<f64>, usize), String> {
        let z = units.z.as_ref().unwrap_or(&self.data);
        let (a, b, q, r, s) = (z.a.as_ref(), z.b.as_ref(), z.q.as_ref(), z.r.as_ref(), z.s.as_ref());
        match method {
            SolvedBy::Doubling => sda::dare_sda(ws, a, b, q, r, s, opts.max_iter)
                .map(|iters| (ws.x().to_owned(), iters))
                .map_err(|f| f.to_string()),
            SolvedBy::OrderedQz => qz::dare_qz(a, b, q, r, s).map(|x| (x, 0)).map_err(|f| f.to_string()),
        }
    }

    /// Polish a candidate `X_z` of the balanced problem there, and measure its image
    /// `X = T^-1 X_z T^-1` on the data: the figures every verification uses.
    ///
    /// A candidate that already meets the tolerance but is above rounding level on the data
    /// gets Newton steps on the data too, kept only if each divides the residual by
    /// [`DATA_STEP_GAIN`]: the tested residual is the data's, whose rounding differs from the
    /// balanced problem's (one power-of-two scaling of the issue-14 plant came back at 5e-9,
    /// its loop 9e-6 from the stabilizing one). They polish an accepted answer and never
    /// rescue a refused one: used as a rescue, they brought an ill-conditioned candidate to a
    /// measured 9.99e-9 that an independent evaluation in another order put at 1.17e-8.
    fn polished(&self, units: &Units, xz: Mat<f64>, opts: &DareOptions) -> (Candidate, usize) {
        let tol = opts.residual_tol;
        let Some(z) = &units.z else {
            return self.data.refine(self.data.measure(xz, tol), 1.0, tol);
        };
        let (cz, steps) = z.refine(z.measure(xz, tol), 1.0, tol);
        let cand = self.data.measure(units.bal.unscale_x(cz.x.as_ref()), tol);
        if cand.residual > tol {
            return (cand, steps);
        }
        let (cand, more) = self.data.refine(cand, DATA_STEP_GAIN, tol);
        (cand, steps + more)
    }

    /// `sol` of the scaled problem as the solution of the data: `X` times [`Problem::unit`].
    fn unscaled(&self, mut sol: DareSolution) -> Result<DareSolution> {
        sol.x *= Scale(self.unit);
        self.inputs.unscale_gain(&mut sol.gain);
        if !check::all_finite(sol.x.as_ref()) {
            return Err(Error::Overflow {
                what: "Riccati solution X",
                value: sol.x.norm_max(),
            });
        }
        Ok(sol)
    }

    /// Polish and verify a candidate of the balanced problem; on success return it, otherwise
    /// say why and keep the best-measured candidate (and a verified but inadmissible one) for
    /// the error report.
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &self,
        units: &Units,
        x: Mat<f64>,
        method: SolvedBy,
        iterations: usize,
        opts: &DareOptions,
        best: &mut Option<Candidate>,
        not_admissible: &mut Option<Error>,
    ) -> std::result::Result<DareSolution, String> {
        let (cand, refinement_steps) = self.polished(units, x, opts);
        let cert = match self.verdict(&cand, opts) {
            Ok(cert) => cert,
            Err(why) => {
                if best.as_ref().is_none_or(|b| cand.residual < b.residual) {
                    *best = Some(cand);
                }
                return Err(why);
            }
        };
        if let Err(e) = self.admissible(&cand, cert.spectral_radius, opts) {
            let why = e.to_string();
            *not_admissible = Some(e);
            return Err(why);
        }
        Ok(DareSolution {
            x: cand.x,
            gain: cand.gain,
            spectral_radius: cert.spectral_radius,
            residual: cand.residual,
            method,
            iterations,
            refinement_steps,
        })
    }

    /// The residual test, the closed loop's stability certificate and the Newton-Kantorovich
    /// test ([`kantorovich`]); the certificate on success, the reason otherwise.
    fn verdict(&self, c: &Candidate, opts: &DareOptions) -> std::result::Result<Certificate, String> {
        if let Some(what) = c.overflowed {
            return Err(format!(
                "{what} overflowed in these units, so the residual cannot be formed"
            ));
        }
        if c.residual.is_nan() || c.residual > opts.residual_tol {
            return Err(format!(
                "relative residual {:.3e} exceeds {:.1e}",
                c.residual, opts.residual_tol
            ));
        }
        if !check::all_finite(c.acl.as_ref()) {
            return Err("closed loop not finite".into());
        }
        // X itself is the loop's Lyapunov matrix when the weights are definite (control DAREs):
        // tried before a Stein solve of its own (stability module docs).
        let cert = stability::certify_with("closed loop", c.acl.as_ref(), c.x.as_ref()).map_err(|e| e.to_string())?;
        self.gain_is_determined(c)?;
        // Games only: at a level exactly at the H-infinity norm a double eigenvalue sits on
        // the circle and rounding moves it by sqrt(eps), which the certificate of the computed
        // loop cannot see. (A first-order Newton-Kantorovich test for every DARE was tried
        // and refused a quarter of the well-posed ill-conditioned problems scipy solves.)
        if opts.residual_robustness && opts.maximizer_inputs.is_some() {
            return coalescence_margin(cert);
        }
        Ok(cert)
    }

    /// The loop must stay stable when the gain is computed from `X` by a second solver (LU
    /// with full pivoting instead of partial). When `R + B'XB` is so ill-conditioned that the
    /// two disagree across the unit circle, `X` does not determine a stabilizing gain: the
    /// property tests found such an `X` (residual 2e-13) whose partial-pivoting gain gave a
    /// stable loop while the true stabilizing solution's loop is elsewhere.
    ///
    /// The second loop is the first (already certified) when the two gains are equal bit for
    /// bit: the same expression of the same operands. Otherwise `X` is tried as its Lyapunov
    /// matrix before a Stein solve of its own ([`stability::certify_stable_with`]): the second
    /// gain differs from the first by rounding, so `X` usually proves it too (at n = 16 the
    /// Stein solve was a fifth of `dare`'s instructions).
    fn gain_is_determined(&self, c: &Candidate) -> std::result::Result<(), String> {
        let other = c.h.full_piv_lu().solve(c.axb_s.transpose());
        if other == c.gain {
            return Ok(());
        }
        let acl = &self.data.a - &self.data.b * &other;
        if !check::all_finite(acl.as_ref()) {
            return Err("the gain is not determined by X (R + B'XB is singular)".into());
        }
        // A verdict only: its spectral radius is not reported, so no eigenvalue solve.
        match stability::certify_stable_with("closed loop", acl.as_ref(), c.x.as_ref()) {
            Ok(()) => Ok(()),
            Err(e) => Err(format!(
                "the gain is not determined by X: recomputed with full pivoting, {e} \
                 (R + B'XB is too ill-conditioned)"
            )),
        }
    }

    /// The saddle-point conditions of a game split, when one is given ([`saddle_point`]).
    fn admissible(&self, c: &Candidate, spectral_radius: f64, opts: &DareOptions) -> Result<()> {
        let Some(k) = opts.maximizer_inputs else { return Ok(()) };
        let data = (self.data.b.as_ref(), self.data.r.as_ref(), self.unit);
        saddle_point(data, c.x.as_ref(), c.h.as_ref(), (c.residual, spectral_radius), k)
    }
}

/// The saddle-point conditions of a game whose first `k` inputs maximize: `X >= 0` and the
/// maximizer's block of `R + B'XB` negative definite beyond its rounding error
/// ([`maximizer_rounding`]). `data` is `(B, R, unit)` with `R` (and `X`, `H = R + B'XB`) in the
/// scaled units, `unit` the power of two the data were divided by (the error's figures are
/// in the data's units); `figures` is `(residual, spectral_radius)` for the error report.
pub(super) fn saddle_point(
    data: (MatRef<'_, f64>, MatRef<'_, f64>, f64),
    x: MatRef<'_, f64>,
    h: MatRef<'_, f64>,
    figures: (f64, f64),
    k: usize,
) -> Result<()> {
    let (b, r, unit) = data;
    let (min_eig_x, max_x) = check::eig_range(x)?;
    let h = check::symmetrize(h);
    let (_, max_eig_maximizer) = check::eig_range(h.as_ref().submatrix(0, 0, k, k))?;
    let psd_slack = 1e3 * f64::EPSILON * max_x.abs().max(1.0);
    let max_eig_maximizer = if k == 0 { f64::NEG_INFINITY } else { max_eig_maximizer };
    let failed = if min_eig_x < -psd_slack {
        "X has a negative eigenvalue"
    } else if max_eig_maximizer >= -maximizer_rounding(b, r, x, k) {
        "the maximizer's block of R + B'XB is not negative definite beyond its rounding error"
    } else {
        return Ok(());
    };
    Err(Error::NotAdmissible {
        failed: failed.into(),
        min_eig_x: min_eig_x * unit,
        max_eig_maximizer: max_eig_maximizer * unit,
        residual: figures.0,
        spectral_radius: figures.1,
    })
}

/// A bound on the rounding error of the maximizer's `k x k` block of `R + B'XB` and of
/// its largest eigenvalue: `4 (n + m) eps (|| |B_1|' |X| |B_1| ||_F + ||R_11||_F)`, `B_1`
/// the maximizer's columns. At the smallest admissible level that eigenvalue is zero; a
/// computed value below zero by less than this bound is not a proof of definiteness (an
/// independent evaluation in another order found `+1.7e-13` where this one found a
/// negative value).
fn maximizer_rounding(b: MatRef<'_, f64>, r: MatRef<'_, f64>, x: MatRef<'_, f64>, k: usize) -> f64 {
    let (n, m) = (b.nrows(), b.ncols());
    let b1 = Mat::from_fn(n, k, |i, j| b[(i, j)].abs());
    let x = Mat::from_fn(n, n, |i, j| x[(i, j)].abs());
    let bxb = b1.transpose() * &x * &b1;
    let r11 = r.submatrix(0, 0, k, k);
    4.0 * (n + m) as f64 * f64::EPSILON * (bxb.norm_l2() + r11.norm_l2())
}

/// Factor within which a candidate of the data's own units must meet the residual tolerance
/// to be returned without trying the balanced units ([`Problem::solve`]).
pub(crate) const DATA_MARGIN: f64 = 8.0;

/// Smallest accepted `1 - rho` of a game's closed loop: `1e-7`, the band in which the QZ path
/// treats a pencil eigenvalue as on the circle.
///
/// At a level exactly at the H-infinity norm, a pair of the symplectic pencil's eigenvalues
/// meets on the unit circle; rounding splits such a double eigenvalue by about `sqrt(eps)`,
/// so a computed loop within a few `sqrt(eps)` of the circle cannot be told from that
/// boundary case, where no stabilizing solution exists. One band for both algorithms makes the
/// decision independent of which one produced the candidate. The price: an H-infinity norm
/// found by bisection on this test is an upper bound that may exceed the true norm by a
/// relative few `1e-9` (measured 2.4e-9 on SLICOT's SB10DD example).
pub const GAME_MARGIN: f64 = qz::UNIT_CIRCLE_TOL;

/// The certificate, if the game's loop is at least [`GAME_MARGIN`] inside the circle.
fn coalescence_margin(cert: Certificate) -> std::result::Result<Certificate, String> {
    if 1.0 - cert.spectral_radius >= GAME_MARGIN {
        return Ok(cert);
    }
    Err(format!(
        "closed loop (spectral radius {:.10}) is within {GAME_MARGIN:.1e} of the unit circle: \
         the game is at (or within rounding of) its H-infinity level, where no stabilizing \
         solution exists",
        cert.spectral_radius
    ))
}

fn check_options(opts: &DareOptions) -> Result<()> {
    check::positive("residual_tol", opts.residual_tol)?;
    check::positive("symmetry_tol", opts.symmetry_tol)?;
    if opts.max_iter == 0 {
        return Err(Error::InvalidArgument {
            name: "max_iter",
            reason: "must be at least 1".into(),
        });
    }
    Ok(())
}
