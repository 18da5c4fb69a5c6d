//! Property tests over hard random problems: every call returns an answer that passes an
//! independent check (residual recomputed here, closed-loop eigenvalues, `X >= 0`, the
//! maximizer's block negative definite), or a typed numerical error. Never a panic, never an
//! input error on valid input, never an unverified matrix.
//!
//! Case kinds: well-conditioned, ill-conditioned, nearly unstabilizable, marginally stable
//! (eigenvalues on or within 1e-12..1e-3 of the unit circle), badly scaled (entries spanning
//! 1e-8..1e8), and gamma within 1e-9 of the smallest admissible level. Each test prints its
//! tally (`cargo test --release --test properties -- --nocapture`) and asserts that enough cases
//! were verified answers for the property to mean something.

mod common;

use common::*;
use faer::linalg::solvers::DenseSolveCore;
use faer::prelude::*;
use faer::{Mat, Scale};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use rand_chacha::ChaCha8Rng;
use riccati::{dare, dlyap, gamma_min_state_feedback, lemma1, DareOptions, Error, Plant};
use std::cell::RefCell;
use std::collections::BTreeMap;

/// Cases per kind; all kinds together stay well under the time budget in release.
const CASES: u32 = 500;

/// Verified answers and typed errors of one kind, by outcome name.
#[derive(Default)]
struct Tally(BTreeMap<String, usize>);

impl Tally {
    fn add(&mut self, outcome: impl Into<String>) {
        *self.0.entry(outcome.into()).or_default() += 1;
    }
    fn count(&self, outcome: &str) -> usize {
        self.0.get(outcome).copied().unwrap_or(0)
    }
    fn verified(&self) -> usize {
        self.count("verified")
    }
    fn report(&self, kind: &str) {
        let total: usize = self.0.values().sum();
        println!("properties: kind={kind} cases={total} {:?}", self.0);
    }
}

/// A deterministic runner: same cases on every run, no failure files.
fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
}

/// The name of a typed numerical outcome; input-contract errors on valid input fail the case.
fn typed_failure(e: &Error) -> Result<&'static str, TestCaseError> {
    match e {
        Error::NoStabilizingSolution { .. } => Ok("no_stabilizing_solution"),
        Error::NotAdmissible { .. } => Ok("not_admissible"),
        Error::NotStable { .. } => Ok("not_stable"),
        Error::NotConverged { .. } | Error::SearchNotConverged { .. } => Ok("not_converged"),
        Error::Overflow { .. } => Ok("overflow"),
        other => Err(TestCaseError::fail(format!("valid input refused: {other}"))),
    }
}

/// `10^u` for `u` uniform in `[lo, hi]`.
fn pow10(g: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    use rand::Rng;
    10f64.powf(g.gen_range(lo..=hi))
}

fn diag(d: &[f64]) -> Mat<f64> {
    Mat::from_fn(d.len(), d.len(), |i, j| if i == j { d[i] } else { 0.0 })
}

/// A random orthogonal matrix (Q factor of a Gaussian matrix).
fn orthogonal(g: &mut ChaCha8Rng, n: usize) -> Mat<f64> {
    randn(g, n, n).qr().compute_Q()
}

/// `U diag(10^u) U'` with `u` spread over `[lo, 0]`: symmetric positive definite, condition
/// number up to `10^-lo`.
fn spd_with_condition(g: &mut ChaCha8Rng, n: usize, lo: f64) -> Mat<f64> {
    let u = orthogonal(g, n);
    let d: Vec<f64> = (0..n).map(|i| if i == 0 { 1.0 } else { pow10(g, lo, 0.0) }).collect();
    &u * diag(&d) * u.transpose()
}

/// A DARE instance `(A, B, Q, R, S)`.
struct Dare {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    s: Mat<f64>,
}

/// The kinds of hard DARE instance, each built from a seed and the dimensions.
#[derive(Debug, Clone, Copy)]
enum DareKind {
    WellConditioned,
    IllConditioned,
    NearlyUnstabilizable,
    MarginallyStable,
    BadlyScaled,
}

fn build_dare(kind: DareKind, n: usize, m: usize, seed: u64) -> Dare {
    let mut g = rng(seed);
    let zeros = Mat::zeros(n, m);
    match kind {
        DareKind::WellConditioned => Dare {
            a: with_radius(&mut g, n, 1.3),
            b: randn(&mut g, n, m),
            q: spd(&mut g, n),
            r: spd(&mut g, m),
            s: zeros,
        },
        DareKind::IllConditioned => {
            // A = V J V^-1 with cond(V) up to 1e6, Q and R with condition numbers up to 1e12.
            let v = orthogonal(&mut g, n) * diag(&(0..n).map(|_| pow10(&mut g, -3.0, 3.0)).collect::<Vec<_>>());
            let j = with_radius(&mut g, n, 1.1);
            let a = &v * &j * v.partial_piv_lu().inverse();
            Dare {
                a,
                b: randn(&mut g, n, m),
                q: spd_with_condition(&mut g, n, -12.0),
                r: spd_with_condition(&mut g, m, -10.0),
                s: zeros,
            }
        }
        DareKind::NearlyUnstabilizable => {
            // An unstable mode the input reaches only through a coupling of size delta.
            let delta = pow10(&mut g, -12.0, -2.0);
            let lambda = 1.0 + pow10(&mut g, -6.0, 0.0);
            let mut a = with_radius(&mut g, n, 0.7);
            for j in 0..n {
                a[(0, j)] = 0.0;
            }
            a[(0, 0)] = lambda;
            let mut b = randn(&mut g, n, m);
            for j in 0..m {
                b[(0, j)] *= delta;
            }
            let t = orthogonal(&mut g, n);
            Dare {
                a: t.transpose() * &a * &t,
                b: t.transpose() * &b,
                q: Mat::identity(n, n),
                r: spd(&mut g, m),
                s: zeros,
            }
        }
        DareKind::MarginallyStable => {
            // Rotation blocks of radius 1 + offset, offset 0 or +-(1e-12..1e-3); Q rank one,
            // so some of these modes may be unobservable (then no stabilizing solution).
            let mut a = Mat::<f64>::zeros(n, n);
            use rand::Rng;
            let mut i = 0;
            while i < n {
                let off = match g.gen_range(0..3) {
                    0 => 0.0,
                    1 => pow10(&mut g, -12.0, -3.0),
                    _ => -pow10(&mut g, -12.0, -3.0),
                };
                let rho = 1.0 + off;
                if i + 1 < n {
                    let th: f64 = g.gen_range(0.0..std::f64::consts::PI);
                    a[(i, i)] = rho * th.cos();
                    a[(i, i + 1)] = -rho * th.sin();
                    a[(i + 1, i)] = rho * th.sin();
                    a[(i + 1, i + 1)] = rho * th.cos();
                    i += 2;
                } else {
                    a[(i, i)] = if g.gen_bool(0.5) { rho } else { -rho };
                    i += 1;
                }
            }
            let t = orthogonal(&mut g, n);
            let mut c = randn(&mut g, 1, n);
            if g.gen_bool(0.3) {
                // Hide the first block from the cost: unobservable, and on the circle when its
                // offset is 0 (then no stabilizing solution exists).
                for j in 0..n.min(2) {
                    c[(0, j)] = 0.0;
                }
            }
            let c = &c * &t;
            Dare {
                a: t.transpose() * &a * &t,
                b: randn(&mut g, n, m),
                q: c.transpose() * &c,
                r: spd(&mut g, m),
                s: zeros,
            }
        }
        DareKind::BadlyScaled => {
            // A diagonal similarity and input/weight scalings spread entries over 1e-8..1e8.
            let d: Vec<f64> = (0..n).map(|_| pow10(&mut g, -4.0, 4.0)).collect();
            let dinv: Vec<f64> = d.iter().map(|x| 1.0 / x).collect();
            let a = diag(&dinv) * with_radius(&mut g, n, 1.2) * diag(&d);
            let e: Vec<f64> = (0..m).map(|_| pow10(&mut g, -3.0, 3.0)).collect();
            let b = diag(&dinv) * randn(&mut g, n, m) * diag(&e);
            let qs = diag(&(0..n).map(|_| pow10(&mut g, -4.0, 4.0)).collect::<Vec<_>>());
            let q = &qs * spd(&mut g, n) * &qs;
            let r = spd(&mut g, m) * Scale(pow10(&mut g, -8.0, 8.0));
            Dare { a, b, q, r, s: zeros }
        }
    }
}

/// [`dare_residual`], taking `0 / 0` (e.g. `Q = 0`, `X = 0`) as a zero residual.
fn residual(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>, x: &Mat<f64>) -> f64 {
    if x.norm_l2() == 0.0 && q.norm_l2() == 0.0 {
        // X = 0 solves the equation exactly when Q = 0 (the gain is then -R^-1 S').
        return (b.transpose() * x * a + s.transpose()).norm_l2() * s.norm_l2();
    }
    dare_residual(a, b, q, r, s, x)
}

/// Independent check of a returned DARE solution, with the solver's own tolerance.
fn verify_dare(p: &Dare, sol: &riccati::DareSolution, opts: &DareOptions) -> Result<(), TestCaseError> {
    let x = &sol.x;
    prop_assert!(x.nrows() == p.a.nrows() && x.ncols() == p.a.nrows());
    prop_assert!(x.col_iter().all(|c| c.iter().all(|v| v.is_finite())), "non-finite X");
    prop_assert!(asymmetry(x) <= 1e-14, "X not symmetric");
    // The residual is recomputed from X alone; rounding of the measurement is ~1e-15.
    let res = residual(&p.a, &p.b, &p.q, &p.r, &p.s, x);
    prop_assert!(
        res <= opts.residual_tol + 1e-13,
        "independent residual {res:e} above {:e}",
        opts.residual_tol
    );
    // The gain is also recomputed from X, and the closed loop's eigenvalues measured.
    let h = p.b.transpose() * x * &p.b + &p.r;
    let k = h.partial_piv_lu().solve(p.b.transpose() * x * &p.a + p.s.transpose());
    let rho = spectral_radius(&(&p.a - &p.b * &k));
    prop_assert!(
        rho < 1.0,
        "closed loop spectral radius {rho} (solver reported {}, residual {:e}, by {:?}); A = {:?}, B = {:?}, Q = {:?}, R = {:?}",
        sol.spectral_radius,
        sol.residual,
        sol.method,
        p.a,
        p.b,
        p.q,
        p.r
    );
    Ok(())
}

fn dare_property(kind: DareKind, min_verified: usize) {
    let tally = RefCell::new(Tally::default());
    let opts = DareOptions::default();
    let strategy = (1usize..=5, 1usize..=3, any::<u64>());
    let result = runner(CASES).run(&strategy, |(n, m, seed)| {
        let p = build_dare(kind, n, m, seed);
        let out = dare(
            p.a.as_ref(),
            p.b.as_ref(),
            p.q.as_ref(),
            p.r.as_ref(),
            Some(p.s.as_ref()),
            &opts,
        );
        let outcome = match out {
            Ok(sol) => verify_dare(&p, &sol, &opts).map(|_| "verified")?,
            Err(e) => typed_failure(&e)?,
        };
        tally.borrow_mut().add(outcome);
        Ok(())
    });
    let tally = tally.into_inner();
    tally.report(&format!("dare/{kind:?}"));
    result.unwrap();
    assert!(
        tally.verified() >= min_verified,
        "only {} verified answers",
        tally.verified()
    );
}

#[test]
fn dare_well_conditioned() {
    dare_property(DareKind::WellConditioned, CASES as usize);
}

#[test]
fn dare_ill_conditioned() {
    dare_property(DareKind::IllConditioned, CASES as usize / 4);
}

#[test]
fn dare_nearly_unstabilizable() {
    dare_property(DareKind::NearlyUnstabilizable, CASES as usize / 4);
}

#[test]
fn dare_marginally_stable() {
    dare_property(DareKind::MarginallyStable, CASES as usize / 4);
}

#[test]
fn dare_badly_scaled() {
    dare_property(DareKind::BadlyScaled, CASES as usize / 4);
}

/// A state-feedback plant `(A, B0 = I, B1, B2, Q, R)` with `rho(A)` in `[0.5, 1.5]`.
fn random_state_feedback(n: usize, nd: usize, nu: usize, seed: u64) -> Plant {
    use rand::Rng;
    let mut g = rng(seed);
    let rho = g.gen_range(0.5..1.5);
    let a = with_radius(&mut g, n, rho);
    let b1 = randn(&mut g, n, nd) * Scale(pow10(&mut g, -1.0, 1.0));
    let b2 = randn(&mut g, n, nu);
    let (q, r) = (spd(&mut g, n), spd(&mut g, nu));
    let eye = Mat::<f64>::identity(n, n);
    Plant::state_feedback(
        a.as_ref(),
        eye.as_ref(),
        b1.as_ref(),
        b2.as_ref(),
        q.as_ref(),
        r.as_ref(),
    )
    .unwrap()
}

/// Independent check of Lemma 1's saddle point at `gamma`: residual of the game DARE, `P >= 0`,
/// `gamma^2 I - B1'PB1 > 0`, and the game's closed loop `A + B1 E + B2 F` stable.
fn verify_lemma1(plant: &Plant, l: &riccati::Lemma1, gamma: f64) -> Result<(), TestCaseError> {
    let (nd, nu) = (plant.nd(), plant.nu());
    let b = hcat(&plant.b1, &plant.b2);
    let r = blkdiag(&(Mat::<f64>::identity(nd, nd) * Scale(-gamma * gamma)), &plant.r());
    let s = Mat::zeros(plant.nx(), nd + nu);
    let res = residual(&plant.a, &b, &plant.q(), &r, &s, &l.p);
    let tol = DareOptions::default().residual_tol;
    prop_assert!(res <= tol + 1e-13, "independent residual {res:e}");
    let p_max = max_eig(&l.p).abs().max(1.0);
    let p_min = min_eig(&l.p);
    prop_assert!(p_min >= -1e3 * f64::EPSILON * p_max, "P not >= 0: min eig {p_min:e}");
    let phi = Mat::<f64>::identity(nd, nd) * Scale(gamma * gamma) - plant.b1.transpose() * &l.p * &plant.b1;
    let phi_min = min_eig(&phi);
    prop_assert!(phi_min > 0.0, "gamma^2 I - B1'PB1 not > 0: min eig {phi_min:e}");
    let acl = &plant.a + &plant.b1 * &l.e + &plant.b2 * &l.f;
    let rho = spectral_radius(&acl);
    prop_assert!(rho < 1.0, "game closed loop spectral radius {rho}");
    Ok(())
}

/// Lemma 1 at `gamma_min * (1 + delta)`, `|delta| <= 1e-9`, where `gamma_min` is bisected to a
/// relative 1e-12: both sides of the boundary are asked, and each answer is verified here.
#[test]
fn lemma1_within_1e_9_of_the_smallest_level() {
    let tally = RefCell::new(Tally::default());
    let strategy = (1usize..=4, 1usize..=2, 1usize..=2, any::<u64>(), -1e-9f64..=1e-9);
    let result = runner(CASES / 2).run(&strategy, |(n, nd, nu, seed, delta)| {
        let plant = random_state_feedback(n, nd, nu, seed);
        let gmin = match gamma_min_state_feedback(&plant, 1e-12) {
            Ok(g) => g,
            Err(e) => {
                tally.borrow_mut().add(typed_failure(&e)?);
                return Ok(());
            }
        };
        // The bracket's upper end was itself checked admissible by lemma1; verify it here too.
        let at_min = lemma1(&plant, gmin.gamma).map_err(|e| TestCaseError::fail(format!("gamma_min refused: {e}")))?;
        verify_lemma1(&plant, &at_min, gmin.gamma)?;
        tally.borrow_mut().add("verified_at_gamma_min");
        // Within the bisection's own 1e-12 the level is "at" gamma_min; "below" is genuinely under it.
        let side = if delta.abs() <= 1e-12 {
            "at"
        } else if delta > 0.0 {
            "above"
        } else {
            "below"
        };
        for (gamma, at) in [(gmin.gamma * (1.0 + delta), side), (gmin.bracket.lo, "bracket_lo")] {
            let outcome = match lemma1(&plant, gamma) {
                Ok(l) => verify_lemma1(&plant, &l, gamma).map(|_| "verified")?,
                Err(e) => typed_failure(&e)?,
            };
            tally.borrow_mut().add(format!("{at}/{outcome}"));
        }
        Ok(())
    });
    let tally = tally.into_inner();
    tally.report("lemma1/gamma_near_min");
    result.unwrap();
    // Above the bisected level the game is admissible in exact arithmetic; most answers there
    // must come back verified for the property to have been exercised.
    assert!(tally.count("above/verified") >= CASES as usize / 8);
}

/// `X = A X A' + W` with `rho(A)` from 0.1 to `1 - 1e-12`, and beyond one (must be refused).
#[test]
fn dlyap_near_and_beyond_the_unit_circle() {
    let tally = RefCell::new(Tally::default());
    let strategy = (1usize..=6, any::<u64>(), -12.0f64..=0.0, 0u8..5);
    let result = runner(CASES).run(&strategy, |(n, seed, log_gap, side)| {
        let mut g = rng(seed);
        // Below the circle, rho = 1 - 0.9 * 10^log_gap; one case in five at or beyond it.
        let rho = match side {
            0 => 1.0 + 10f64.powf(log_gap),
            _ => 1.0 - 0.9 * 10f64.powf(log_gap),
        };
        let a = with_radius(&mut g, n, rho);
        let w = spd(&mut g, n);
        let outcome = match dlyap(a.as_ref(), w.as_ref()) {
            Ok(sol) => {
                let x = &sol.x;
                let axa = &a * x * a.transpose();
                let res = (&axa + &w - x).norm_l2() / (axa.norm_l2() + w.norm_l2() + x.norm_l2());
                prop_assert!(
                    res <= riccati::lyap::DEFAULT_LYAP_TOL + 1e-13,
                    "independent residual {res:e}"
                );
                prop_assert!(side != 0, "solution returned for rho(A) = {rho} >= 1");
                // X >= W > 0 in exact arithmetic; the computed X is within cond * residual of it,
                // and cond grows like 1 / (1 - rho^2): close to the circle only the residual is
                // guaranteed (and definiteness can be lost, which is tallied, not hidden).
                if 1.0 - rho >= 1e-6 {
                    let lo = min_eig(x);
                    prop_assert!(lo > 0.0, "covariance not positive definite: min eig {lo:e}, rho {rho}");
                    "verified"
                } else if min_eig(x) > 0.0 {
                    "verified_residual_only_near_circle"
                } else {
                    "verified_residual_only_near_circle_indefinite"
                }
            }
            Err(e) => {
                if rho < 1.0 - 1e-6 {
                    return Err(TestCaseError::fail(format!("rho = {rho} refused: {e}")));
                }
                typed_failure(&e)?
            }
        };
        tally.borrow_mut().add(outcome);
        Ok(())
    });
    let tally = tally.into_inner();
    tally.report("dlyap/near_unit_circle");
    result.unwrap();
    assert!(tally.verified() >= CASES as usize / 4);
}
