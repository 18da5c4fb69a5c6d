//! Property tests over hard random problems: every call returns an answer that passes an
//! independent check (residual recomputed here, closed-loop eigenvalues, `X >= 0`, the
//! maximizer's block negative definite), or a typed numerical error. Never a panic, never an
//! input error on valid input, never an unverified matrix.
//!
//! Case kinds: well-conditioned, ill-conditioned, nearly unstabilizable, marginally stable
//! (eigenvalues on or within 1e-12..1e-3 of the unit circle), badly scaled (entries spanning
//! 1e-8..1e8), and gamma within 1e-9 of the smallest admissible level. Each test prints its
//! tally (`cargo test --release -p riccati --features nalgebra --test integration properties::
//! -- --nocapture`) and asserts that enough cases
//! were verified answers for the property to mean something.

use crate::common;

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
    /// Cases counted, leaving out `info/` entries (observations about a case, not outcomes).
    fn total(&self) -> usize {
        self.0
            .iter()
            .filter(|(k, _)| !k.starts_with("info/"))
            .map(|(_, v)| v)
            .sum()
    }
    /// The fraction of cases whose outcome name satisfies `refused`.
    fn rate(&self, refused: impl Fn(&str) -> bool) -> f64 {
        let n: usize = self.0.iter().filter(|(k, _)| refused(k)).map(|(_, v)| v).sum();
        n as f64 / self.total().max(1) as f64
    }
    fn report(&self, kind: &str) {
        let total = self.total();
        println!("properties: kind={kind} cases={total} {:?}", self.0);
    }
}

/// Fails when more than `cap` of the cases were refused: on kinds where a stabilizing solution
/// exists, a refusal is a verified "no" to a question whose answer is "yes", so the cap is what
/// a correct solver achieves (a little above the measured rate), not a floor on verified answers.
fn assert_refusal_rate(tally: &Tally, kind: &str, refused: impl Fn(&str) -> bool, cap: f64) {
    let rate = tally.rate(refused);
    assert!(
        rate <= cap,
        "{kind}: refusal rate {rate:.3} above its cap {cap:.3}: {:?}",
        tally.0
    );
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

/// [`dare_residual_dd`] (in double-double: the `f64` residual's own rounding reaches the
/// tolerance on ill-conditioned data), taking `0 / 0` (e.g. `Q = 0`, `X = 0`) as a zero residual.
fn residual(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>, x: &Mat<f64>) -> f64 {
    if x.norm_l2() == 0.0 && q.norm_l2() == 0.0 {
        // X = 0 solves the equation exactly when Q = 0 (the gain is then -R^-1 S').
        return (b.transpose() * x * a + s.transpose()).norm_l2() * s.norm_l2();
    }
    dare_residual_dd(a, b, q, r, s, x)
}

/// Independent check of a returned DARE solution, with the solver's own tolerance.
fn verify_dare(p: &Dare, sol: &riccati::DareSolution, opts: &DareOptions) -> Result<(), TestCaseError> {
    let x = &sol.x;
    prop_assert!(x.nrows() == p.a.nrows() && x.ncols() == p.a.nrows());
    prop_assert!(x.col_iter().all(|c| c.iter().all(|v| v.is_finite())), "non-finite X");
    prop_assert!(asymmetry(x) <= 1e-14, "X not symmetric");
    // The residual is recomputed from X alone, in double-double (f64 rounding reaches 1e-8).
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

fn dare_property(kind: DareKind, max_refusal_rate: f64) {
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
            Ok(sol) => verify_dare(&p, &sol, &opts).map(|()| "verified")?,
            Err(e) => typed_failure(&e)?,
        };
        tally.borrow_mut().add(outcome);
        Ok(())
    });
    let tally = tally.into_inner();
    let name = format!("dare/{kind:?}");
    tally.report(&name);
    println!(
        "properties: kind={name} refusal_rate={:.3}",
        tally.rate(|k| k != "verified")
    );
    result.unwrap();
    assert_refusal_rate(&tally, &name, |k| k != "verified", max_refusal_rate);
}

// Refusal caps: measured with
// `CARGO_TARGET_DIR=target cargo test --release -p riccati --features nalgebra,parallel
//  --test integration properties:: -- --nocapture` (500 cases per kind, fixed seed), rates in the comments.

/// A stabilizing solution exists (random `B`, `Q, R > 0`) and is well conditioned: no refusal.
/// Measured: 0/500 refused (0.000).
#[test]
fn dare_well_conditioned() {
    dare_property(DareKind::WellConditioned, 0.0);
}

/// Exists (`Q, R > 0`), with `cond(Q)` up to 1e12 and eigenvectors of `A` with condition up
/// to 1e6. When the cap was set, 120/500 were refused (0.240), solver failures, not conditioning: on the
/// Python twin's cases scipy's `solve_discrete_are` returns, for 52 of 71 refused problems, an `X`
/// with residual <= 1e-8 whose closed loop mpmath (60 digits) puts at least 1e-6 (often 0.2-0.6)
/// inside the circle; scipy itself fails on 19 of 300 (0.063). The cap is that reference rate,
/// which the solver must meet.
///
/// Measured: 30/500 refused (0.060). Until the Newton correction was solved without the Stein
/// solver's own tolerance (and the algorithms ran in balanced units) this was 0.126, with one
/// accepted answer whose independently recomputed residual was 1.006e-8.
#[test]
fn dare_ill_conditioned() {
    dare_property(DareKind::IllConditioned, 0.07);
}

/// Exists (coupling `delta > 0`), but `X` grows like `1 / delta^2`: at couplings near 1e-12
/// the problem is deliberately at the edge of stabilizability (scipy fails or returns an
/// unverifiable `X` on 152 of the Python twin's 167 refusals in 300 cases). Measured: 268/500
/// refused (0.536); the other ~5% that scipy does solve are reported, not hidden.
#[test]
fn dare_nearly_unstabilizable() {
    dare_property(DareKind::NearlyUnstabilizable, 0.56);
}

/// About one case in ten has an unobservable mode exactly on the circle (no stabilizing
/// solution); unobservable modes within 1e-12 of the circle leave the loop that close to it.
/// Measured: 91/500 refused (0.182); on the Python twin every refusal that scipy solves has a
/// loop less than 1e-6 inside the circle (37 of 51), the rest scipy cannot solve either.
#[test]
fn dare_marginally_stable() {
    dare_property(DareKind::MarginallyStable, 0.20);
}

/// Exists (`Q, R > 0`); only the units differ, which exact power-of-two balancing removes.
/// Measured: 2/500 refused (0.004; 4/500 before the balanced units); scipy fails on 3 of 300 of the Python twin's cases (0.01),
/// but also solves 2 that we refuse (reported).
#[test]
fn dare_badly_scaled() {
    dare_property(DareKind::BadlyScaled, 0.01);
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
                Ok(l) => verify_lemma1(&plant, &l, gamma).map(|()| "verified")?,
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
    // gamma_min is the smallest level the solver itself accepted, so a level above it is
    // refused only if acceptance is not monotone in gamma. Measured: 0/124 refused.
    let above: usize = tally
        .0
        .iter()
        .filter(|(k, _)| k.starts_with("above/"))
        .map(|(_, v)| v)
        .sum();
    let above_refused = above - tally.count("above/verified");
    let rate = above_refused as f64 / above.max(1) as f64;
    println!("properties: kind=lemma1/gamma_near_min above={above} above_refused={above_refused} rate={rate:.3}");
    assert!(
        rate <= 0.0,
        "levels above gamma_min refused at rate {rate:.3}: {:?}",
        tally.0
    );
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
                typed_failure(&e)?;
                if side == 0 {
                    "unstable/refused"
                } else {
                    "stable/refused"
                }
            }
        };
        tally.borrow_mut().add(outcome);
        Ok(())
    });
    let tally = tally.into_inner();
    tally.report("dlyap/near_unit_circle");
    result.unwrap();
    assert!(tally.verified() >= CASES as usize / 4);
    // Stable A refused: only within 1e-6 of the circle (asserted above), where the Stein
    // equation's condition 1 / (1 - rho^2) reaches 1e12 and a random A's eigenvalues are
    // non-normal enough to defeat a certificate. Measured: 0/407 stable refused.
    let stable = CASES as usize - tally.count("unstable/refused");
    let rate = tally.count("stable/refused") as f64 / stable.max(1) as f64;
    println!("properties: kind=dlyap/near_unit_circle stable={stable} stable_refused_rate={rate:.3}");
    assert!(rate <= 0.0, "stable A refused at rate {rate:.3}: {:?}", tally.0);
}

// ---------------------------------------------------------------------------------------------
// Kinds added for "Verified means verified": exact power-of-two scalings with an unobservable
// mode near the circle, games exactly at a closed-form H-infinity norm, and non-normal A whose
// spectral radius is within 1e-14 of one and known exactly.
// ---------------------------------------------------------------------------------------------

/// `D^-1 M D` for `D = diag(d)` (powers of two: exact).
fn similarity(m: &Mat<f64>, d: &[f64]) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * d[j] / d[i])
}

/// A harmless DARE (random `B`, `R > 0`, the rest observable) with one mode `lambda` at
/// distance `delta` inside or outside the circle that `Q` does not see: `A = [[lambda, a12],
/// [0, A1]]`, `Q = blkdiag(0, Q1)`, so `A e1 = lambda e1`, `Q e1 = 0`. A stabilizing solution
/// exists (the mode is off the circle and controllable); the closed loop keeps `lambda`
/// (inside) or moves it to `1 / lambda` (outside): within about `delta` of the circle.
fn unobservable_near_circle(g: &mut ChaCha8Rng, n: usize, m: usize, delta: f64, outside: bool) -> Dare {
    use rand::Rng;
    let sign = if g.gen_bool(0.5) { 1.0 } else { -1.0 };
    let lambda = sign * if outside { 1.0 + delta } else { 1.0 - delta };
    let radius = g.gen_range(0.3..1.2);
    let a1 = with_radius(g, n - 1, radius);
    let a12 = randn(g, 1, n - 1);
    let a = Mat::from_fn(n, n, |i, j| match (i, j) {
        (0, 0) => lambda,
        (0, j) => a12[(0, j - 1)],
        (_, 0) => 0.0,
        (i, j) => a1[(i - 1, j - 1)],
    });
    let q1 = spd(g, n - 1);
    let q = Mat::from_fn(n, n, |i, j| if i == 0 || j == 0 { 0.0 } else { q1[(i - 1, j - 1)] });
    Dare {
        a,
        b: randn(g, n, m),
        q,
        r: spd(g, m),
        s: Mat::zeros(n, m),
    }
}

/// Diagonal power-of-two similarity `D = diag(2^k_i)`, `|k_i| <= 30`, of a problem with an
/// unobservable mode within 1e-10..1e-3 of the circle (inside or outside). Every returned
/// gain is checked on the loop mapped back exactly to the unscaled coordinates
/// (`D (A_s - B_s K_s) D^-1`, eigenvalues there, where the data are of order one; the scaled
/// loop's own unbalanced eigenvalues are compared and a disagreement tallied), and the decision
/// (solved or refused) must be the one taken on the unscaled problem.
///
/// Measured: 50/250 refused (0.200), all with the mode within 1e-8 outside the circle, and no
/// decision that differs from the unscaled problem's. Before the algorithms ran in balanced
/// units (`riccati::dare` module docs) it was 0.296, with 24 scaled problems refused whose
/// unscaled twin was solved.
#[test]
fn dare_power_of_two_scaled_unobservable_mode() {
    let tally = RefCell::new(Tally::default());
    let opts = DareOptions::default();
    let strategy = (2usize..=5, 1usize..=2, any::<u64>(), -10.0f64..=-3.0, any::<bool>());
    let result = runner(CASES / 2).run(&strategy, |(n, m, seed, log_delta, outside)| {
        use rand::Rng;
        let mut g = rng(seed);
        let base = unobservable_near_circle(&mut g, n, m, 10f64.powf(log_delta), outside);
        let d: Vec<f64> = (0..n).map(|_| 2f64.powi(g.gen_range(-30..=30))).collect();
        let scaled = Dare {
            a: similarity(&base.a, &d),
            b: Mat::from_fn(n, m, |i, j| base.b[(i, j)] / d[i]),
            q: Mat::from_fn(n, n, |i, j| base.q[(i, j)] * d[i] * d[j]),
            r: base.r.clone(),
            s: Mat::zeros(n, m),
        };
        let solve = |p: &Dare| dare(p.a.as_ref(), p.b.as_ref(), p.q.as_ref(), p.r.as_ref(), None, &opts);
        let decade = format!("1e{}", log_delta.floor() as i32);
        let side = if outside { "outside" } else { "inside" };
        let unscaled = solve(&base);
        let outcome = match solve(&scaled) {
            Ok(sol) => {
                let res = residual(&scaled.a, &scaled.b, &scaled.q, &scaled.r, &scaled.s, &sol.x);
                prop_assert!(res <= opts.residual_tol + 1e-13, "independent residual {res:e}");
                let h = scaled.b.transpose() * &sol.x * &scaled.b + &scaled.r;
                let k = h.partial_piv_lu().solve(scaled.b.transpose() * &sol.x * &scaled.a);
                let acl_s = &scaled.a - &scaled.b * &k;
                let inv: Vec<f64> = d.iter().map(|x| 1.0 / x).collect();
                let acl = similarity(&acl_s, &inv);
                let rho = spectral_radius(&acl);
                prop_assert!(
                    rho < 1.0,
                    "returned loop unstable: rho {rho} in unscaled coordinates (solver said {}); d = {d:?}, seed {seed}",
                    sol.spectral_radius
                );
                let raw = spectral_radius(&acl_s);
                if (raw < 1.0) != (rho < 1.0) {
                    tally.borrow_mut().add("info/unbalanced_eig_of_scaled_loop_disagrees");
                }
                if let Err(e) = &unscaled {
                    println!("properties: scaling changed the decision: scaled solved, unscaled refused ({e}); case {:?}", (n, m, seed, log_delta, outside));
                    tally.borrow_mut().add("info/mismatch/scaled_solved_unscaled_refused");
                }
                "verified".to_string()
            }
            Err(e) => {
                typed_failure(&e)?;
                if unscaled.is_ok() {
                    println!("properties: scaling changed the decision: scaled refused ({e}), unscaled solved; case {:?}", (n, m, seed, log_delta, outside));
                    tally.borrow_mut().add("info/mismatch/scaled_refused_unscaled_solved");
                }
                format!("refused/{side}/{decade}")
            }
        };
        tally.borrow_mut().add(outcome);
        Ok(())
    });
    let tally = tally.into_inner();
    let name = "dare/power_of_two_scaled_unobservable_mode";
    tally.report(name);
    println!(
        "properties: kind={name} refusal_rate={:.3}",
        tally.rate(|k| k.starts_with("refused"))
    );
    result.unwrap();
    // The cap is the unscaled problem's refusal rate (50/250 = 0.20 when first measured), what a
    // scaling-invariant solver achieves on these cases; the decision must be the unscaled one's
    // (asserted below, strict).
    assert_refusal_rate(&tally, name, |k| k.starts_with("refused"), 0.22);
    let mismatches: usize = tally
        .0
        .iter()
        .filter(|(k, _)| k.starts_with("info/mismatch/"))
        .map(|(_, v)| v)
        .sum();
    assert_eq!(
        mismatches, 0,
        "the decision depends on the power-of-two scaling: {:?}",
        tally.0
    );
}

/// `(A, B1, C'C, norm, per-mode (a_i, |b_i c_i|))` of [`closed_form_norm_system`].
type ClosedFormSystem = (Mat<f64>, Mat<f64>, Mat<f64>, f64, Vec<(f64, f64)>);

/// `x+ = a_i x + b_i d`, `z = c_i x` per mode, `a_i = +-(1 - 2^-k_i)`, `b_i, c_i` powers of two:
/// the H-infinity norm is `max_i |b_i c_i| / (1 - |a_i|)`, a power of two, so `gamma^2` is exact.
/// For `n = 2, 4` the modes are mixed by a Hadamard similarity (`H^-1 = H / n`), exact for these
/// entries. Returns `(A, B1, C'C, norm, per-mode (a_i, |b_i c_i|))`.
fn closed_form_norm_system(g: &mut ChaCha8Rng, n: usize, kmax: i32) -> ClosedFormSystem {
    use rand::Rng;
    let modes: Vec<(f64, f64, f64)> = (0..n)
        .map(|_| {
            let a = 1.0 - 2f64.powi(-g.gen_range(1..=kmax));
            let a = if g.gen_bool(0.5) { a } else { -a };
            (a, 2f64.powi(g.gen_range(-3..=3)), 2f64.powi(g.gen_range(-3..=3)))
        })
        .collect();
    let norm = modes
        .iter()
        .map(|&(a, b, c)| b * c / (1.0 - a.abs()))
        .fold(0.0, f64::max);
    let (a, b, c) = (
        diag(&modes.iter().map(|m| m.0).collect::<Vec<_>>()),
        diag(&modes.iter().map(|m| m.1).collect::<Vec<_>>()),
        diag(&modes.iter().map(|m| m.2).collect::<Vec<_>>()),
    );
    let (a, b, c) = if n == 1 || !g.gen_bool(0.7) {
        (a, b, c)
    } else {
        let h2 = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { -1.0 } else { 1.0 });
        let h = if n == 2 {
            h2
        } else {
            Mat::from_fn(4, 4, |i, j| h2[(i / 2, j / 2)] * h2[(i % 2, j % 2)])
        };
        let hinv = &h * Scale(1.0 / n as f64);
        (&hinv * &a * &h, &hinv * &b, &c * &h)
    };
    let q = c.transpose() * &c;
    (a, b, q, norm, modes.iter().map(|&(a, b, c)| (a, b * c)).collect())
}

/// `1 - |a_cl|` of one mode's game loop at level `gamma`: `X` solves the scalar game DARE
/// `X = 1 + a^2 X + a^2 X^2 / (g^2 - X)` (`g = gamma / |b c|`), and `a_cl = a g^2 / (g^2 - X)`.
fn scalar_game_gap(a: f64, bc: f64, gamma: f64) -> f64 {
    let g2 = (gamma / bc).powi(2);
    // X^2 - ((1 - a^2) g^2 + 1) X + g^2 = 0, smaller root (the stabilizing one), no cancellation.
    let p = (1.0 - a * a) * g2 + 1.0;
    let x = 2.0 * g2 / (p + (p * p - 4.0 * g2).max(0.0).sqrt());
    1.0 - (a * g2 / (g2 - x)).abs()
}

/// The game DARE (adversary only, `R = -gamma^2 I`) exactly at the H-infinity norm must be
/// refused with a typed error; at `norm (1 + 1e-6)` it must be solved and pass the saddle-point
/// checks here, unless its closed-form loop lies within `2 GAME_MARGIN` of the circle (modes
/// with `1 - |a| < 2^-14`), where the solver's documented margin refuses it (tallied).
#[test]
fn game_dare_at_closed_form_hinf_norm() {
    let tally = RefCell::new(Tally::default());
    let strategy = (prop_oneof![Just(1usize), Just(2usize), Just(4usize)], any::<u64>());
    let result = runner(CASES / 2).run(&strategy, |(n, seed)| {
        let mut g = rng(seed);
        let (a, b1, q, norm, modes) = closed_form_norm_system(&mut g, n, 20);
        let eye = Mat::<f64>::identity(n, n);
        let opts = DareOptions::game(n);
        let at = dare(a.as_ref(), b1.as_ref(), q.as_ref(), (&eye * Scale(-norm * norm)).as_ref(), None, &opts);
        match at {
            Ok(sol) => {
                return Err(TestCaseError::fail(format!(
                    "gamma = H-infinity norm {norm} solved (rho {}), must be refused; A = {a:?}, B1 = {b1:?}, Q = {q:?}",
                    sol.spectral_radius
                )))
            }
            Err(e) => tally.borrow_mut().add(format!("at_norm/{}", typed_failure(&e)?)),
        }
        let gamma = norm * (1.0 + 1e-6);
        let gap = modes.iter().map(|&(a, bc)| scalar_game_gap(a, bc, gamma)).fold(1.0, f64::min);
        let r = &eye * Scale(-gamma * gamma);
        let in_margin = gap < 2.0 * dare::GAME_MARGIN;
        match dare(a.as_ref(), b1.as_ref(), q.as_ref(), r.as_ref(), None, &opts) {
            Ok(sol) => {
                let s = Mat::zeros(n, n);
                let res = residual(&a, &b1, &q, &r, &s, &sol.x);
                prop_assert!(res <= opts.residual_tol + 1e-13, "independent residual {res:e}");
                let xmin = min_eig(&sol.x);
                prop_assert!(xmin >= -1e3 * f64::EPSILON * max_eig(&sol.x).abs().max(1.0), "X not >= 0: {xmin:e}");
                let phi = &eye * Scale(gamma * gamma) - b1.transpose() * &sol.x * &b1;
                prop_assert!(min_eig(&phi) > 0.0, "gamma^2 I - B1'XB1 not > 0");
                let h = b1.transpose() * &sol.x * &b1 + &r;
                let k = h.partial_piv_lu().solve(b1.transpose() * &sol.x * &a);
                let rho = spectral_radius(&(&a - &b1 * &k));
                // The closed form: the loop is 1 - gap inside, gap >= 2 GAME_MARGIN >> rounding.
                prop_assert!(rho < 1.0, "game loop rho {rho}");
                prop_assert!((1.0 - rho - gap).abs() <= 1e-3 * gap, "loop gap {} vs closed form {gap}", 1.0 - rho);
                tally.borrow_mut().add("above/verified");
            }
            Err(e) => {
                let what = typed_failure(&e)?;
                if in_margin {
                    tally.borrow_mut().add(format!("above/{what}_within_2_game_margins"));
                } else {
                    println!(
                        "properties: gamma = norm (1 + 1e-6) refused though its loop is {gap:e} inside the circle: {e}; A = {a:?}, B1 = {b1:?}, Q = {q:?}, norm {norm}"
                    );
                    tally.borrow_mut().add(format!("above/{what}_gap_1e{}", gap.log10().floor() as i32));
                }
            }
        }
        Ok(())
    });
    let tally = tally.into_inner();
    tally.report("game_dare/at_closed_form_norm");
    result.unwrap();
    let refused_above = tally.rate(|k| k.starts_with("above/") && k != "above/verified") * 2.0;
    let outside_margin = tally.rate(|k| k.starts_with("above/") && k.contains("_gap_")) * 2.0;
    println!(
        "properties: kind=game_dare/at_closed_form_norm above_refused_rate={refused_above:.3} outside_2_game_margins={outside_margin:.3}"
    );
    // A solvable game whose loop is at least 2 GAME_MARGIN inside the circle is refused only by
    // a solver fault: strict cap 0.
    assert_eq!(
        outside_margin, 0.0,
        "games solvable beyond the documented margin refused: {:?}",
        tally.0
    );
}

/// `2^52 x` as an integer, for `x` a multiple of `2^-52` with `|x| < 2^20` (checked).
fn fixed52(x: f64) -> i128 {
    let v = x * 2f64.powi(52);
    assert!(
        v == v.trunc() && v.abs() < 2f64.powi(72),
        "{x} is not on the 2^-52 grid"
    );
    v as i128
}

/// A 2x2 block `F = [[f11, 2^p], [X 2^-p, f22]]` with one real eigenvalue within about 1e-14
/// of `+-1` and the other in `(-0.9, 0.9)`, and the exact verdict: `(F, stable, 1 - rho)`.
///
/// `tau = f11 + f22` and `det = f11 f22 - X` are exact integers at scale `2^104` (all entries
/// on the `2^-52` grid, `2^p` a power of two), so the Jury conditions `|det| < 1`,
/// `p(1) = 1 - tau + det > 0`, `p(-1) = 1 + tau + det > 0` decide Schur stability exactly.
/// The large `|f11 - f22|` against the balanced off-diagonal `sqrt|X|` makes `F` non-normal.
fn near_unit_block(g: &mut ChaCha8Rng) -> (Mat<f64>, bool, f64) {
    use rand::Rng;
    let grid = |x: f64| (x * 2f64.powi(52)).round() / 2f64.powi(52);
    let lambda2 = g.gen_range(-0.9..0.9);
    let h = g.gen_range(0.25..1.0);
    let delta = pow10(g, -16.5, -14.0) * if g.gen_bool(0.5) { 1.0 } else { -1.0 };
    let lambda1 = 1.0 - delta;
    let f11 = grid(1.0 + h);
    let f22 = grid(lambda1 + lambda2 - f11);
    // p(1) = (1 - f11)(1 - f22) - X should be (1 - lambda1)(1 - lambda2').
    let l2 = f11 + f22 - lambda1;
    let x = grid((1.0 - f11) * (1.0 - f22) - delta * (1.0 - l2));
    let p = g.gen_range(-30..=30);
    let mut f = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 0) => f11,
        (1, 1) => f22,
        (0, 1) => 2f64.powi(p),
        _ => x * 2f64.powi(-p),
    });
    let one: i128 = 1 << 104;
    let (a, d, xi) = (fixed52(f11), fixed52(f22), fixed52(x));
    let tau = (a + d) << 52;
    let det = a * d - (xi << 52);
    let p1 = one - tau + det;
    let pm1 = one + tau + det;
    let stable = det.abs() < one && p1 > 0 && pm1 > 0;
    // The eigenvalue near 1 sits at 1 - p(1) / p'(1) to first order, p'(1) = 2 - tau.
    let gap = (p1 as f64 / one as f64) / (2.0 - (f11 + f22));
    if g.gen_bool(0.5) {
        // -F: the eigenvalue near -1, same verdict.
        f = &f * Scale(-1.0);
    }
    (f, stable, gap)
}

/// `A = [[F, N], [0, U]]` of order `n` for [`dlyap_non_normal_within_1e_14_of_the_circle`]:
/// `(A, exactly stable, 1 - rho)`.
fn near_circle_non_normal(n: usize, seed: u64) -> Result<(Mat<f64>, bool, f64), TestCaseError> {
    use rand::Rng;
    let mut g = rng(seed);
    let (f, stable, gap) = near_unit_block(&mut g);
    let k = n - 2;
    let coupling = pow10(&mut g, 0.0, 6.0);
    let nmat = randn(&mut g, 2, k) * Scale(coupling);
    let u = randn(&mut g, k, k);
    let unorm = (0..k)
        .map(|i| (0..k).map(|j| u[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let u = if k > 0 {
        &u * Scale(g.gen_range(0.1..0.9) / unorm)
    } else {
        u
    };
    let unorm = (0..k)
        .map(|i| (0..k).map(|j| u[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    prop_assert!(unorm < 0.95);
    let a = Mat::from_fn(n, n, |i, j| match (i < 2, j < 2) {
        (true, true) => f[(i, j)],
        (true, false) => nmat[(i, j - 2)],
        (false, true) => 0.0,
        (false, false) => u[(i - 2, j - 2)],
    });
    Ok((a, stable, gap))
}

/// Non-normal `A = [[F, N], [0, U]]` with `F` from [`near_unit_block`] (spectral radius within
/// about 1e-14 of one, verdict exact), `N` a coupling up to 1e6 and `U` a full block with
/// `||U||_inf <= 0.9` (so its eigenvalues are well inside): `dlyap` must refuse every `A` whose
/// exact spectral radius is `>= 1`; refusals of stable ones are counted.
#[test]
fn dlyap_non_normal_within_1e_14_of_the_circle() {
    let tally = RefCell::new(Tally::default());
    let strategy = (2usize..=5, any::<u64>());
    let result = runner(CASES).run(&strategy, |(n, seed)| {
        let (a, stable, gap) = near_circle_non_normal(n, seed)?;
        let w = Mat::<f64>::identity(n, n);
        let truth = if stable { "stable" } else { "unstable" };
        let near = if gap.abs() <= 1e-14 {
            "within_1e-14"
        } else {
            "beyond_1e-14"
        };
        let certified = riccati::stability::certify("A", a.as_ref());
        let outcome = match dlyap(a.as_ref(), w.as_ref()) {
            Ok(sol) => {
                prop_assert!(
                    stable,
                    "dlyap solved A whose exact spectral radius is >= 1 (1 - rho = {gap:e}); A = {a:?}"
                );
                prop_assert!(certified.is_ok(), "dlyap solved but certify refused");
                let x = &sol.x;
                let axa = &a * x * a.transpose();
                let res = (&axa + &w - x).norm_l2() / (axa.norm_l2() + w.norm_l2() + x.norm_l2());
                prop_assert!(
                    res <= riccati::lyap::DEFAULT_LYAP_TOL + 1e-13,
                    "independent residual {res:e}"
                );
                format!("{truth}/solved")
            }
            Err(e) => {
                typed_failure(&e)?;
                prop_assert!(certified.is_err(), "dlyap refused but certify accepted");
                format!("{truth}/refused")
            }
        };
        tally.borrow_mut().add(format!("{outcome}/{near}"));
        Ok(())
    });
    let tally = tally.into_inner();
    tally.report("dlyap/non_normal_within_1e-14");
    result.unwrap();
    let with = |p: &str| -> usize { tally.0.iter().filter(|(k, _)| k.starts_with(p)).map(|(_, v)| v).sum() };
    let stable = with("stable/");
    println!(
        "properties: kind=dlyap/non_normal_within_1e-14 stable={stable} stable_refused={} rate={:.3} unstable={} unstable_refused={}",
        with("stable/refused"),
        with("stable/refused") as f64 / stable.max(1) as f64,
        with("unstable/"),
        with("unstable/refused")
    );
    assert!(with("unstable/refused") > 0 && stable > 0, "both sides exercised");
}

/// `riccati_fixed::certify_with` on dynamic matrices of order 1..=8: `Ok(true)` certified by
/// the candidate, `Ok(false)` by the Stein-certificate fallback, `Err(())` refused; the bound
/// it reports must hold for the eigenvalue radius of `a` when it certifies.
fn fixed_certify_with(a: &Mat<f64>, p: &Mat<f64>) -> Result<bool, ()> {
    fn at<const N: usize>(a: &Mat<f64>, p: &Mat<f64>) -> Result<bool, ()> {
        let fa = riccati_fixed::SMatrix::<f64, N, N>::from_fn(|i, j| a[(i, j)]);
        let fp = riccati_fixed::SMatrix::<f64, N, N>::from_fn(|i, j| p[(i, j)]);
        let c = riccati_fixed::certify_with("A", &fa, &fp).map_err(|_| ())?;
        assert!(c.spectral_radius < 1.0, "{c:?}");
        if let Ok(rho) = riccati::stability::spectral_radius(a.as_ref()) {
            assert!(c.spectral_radius >= rho * (1.0 - 1e-12), "bound {c:?} below rho {rho}");
        }
        Ok(c.lyapunov_norm.is_none())
    }
    match a.nrows() {
        1 => at::<1>(a, p),
        2 => at::<2>(a, p),
        3 => at::<3>(a, p),
        4 => at::<4>(a, p),
        5 => at::<5>(a, p),
        6 => at::<6>(a, p),
        7 => at::<7>(a, p),
        8 => at::<8>(a, p),
        n => panic!("no fixed size {n}"),
    }
}

/// The caller's-candidate certificates (`stability::certify_with` and `certify_stable_with`,
/// as `dare` uses them with its `X`) on the loops of
/// [`dlyap_non_normal_within_1e_14_of_the_circle`], with adversarial candidates:
/// the Lyapunov matrix of the loop contracted by `1 - 1e-12` (nearly a certificate of an
/// unstable loop), of the loop contracted by `0.9`, and a random positive definite matrix.
/// No loop whose exact spectral radius is `>= 1` may be certified; stable ones the candidate
/// proves are counted.
#[test]
fn candidate_certificate_never_certifies_an_unstable_loop() {
    let tally = RefCell::new(Tally::default());
    let strategy = (2usize..=5, any::<u64>());
    let result = runner(CASES).run(&strategy, |(n, seed)| {
        let (a, stable, _) = near_circle_non_normal(n, seed)?;
        let mut g = rng(seed ^ 0x9e37);
        let eye = Mat::<f64>::identity(n, n);
        let mut candidates = vec![spd(&mut g, n)];
        for s in [1.0 - 1e-4, 1.0 - 1e-8, 1.0 - 1e-12, 1.0 - 1e-15, 0.9] {
            if let Ok(sol) = riccati::dlyap_obs((&a * Scale(s)).as_ref(), eye.as_ref()) {
                candidates.push(sol.x);
            }
        }
        // The same loop contracted by 0.99 (exactly stable) with its own Lyapunov matrix: the
        // stable side where a candidate can succeed.
        let contracted = &a * Scale(0.99);
        let mut cases: Vec<(&Mat<f64>, bool, Mat<f64>)> = candidates.iter().map(|p| (&a, stable, p.clone())).collect();
        if let Ok(sol) = riccati::dlyap_obs(contracted.as_ref(), eye.as_ref()) {
            cases.push((&contracted, true, sol.x));
        }
        for (a, stable, p) in &cases {
            let (a, stable) = (*a, *stable);
            let verdict = riccati::stability::certify_with("A", a.as_ref(), p.as_ref());
            let fixed = fixed_certify_with(a, p);
            let verdict_only = riccati::stability::certify_stable_with("A", a.as_ref(), p.as_ref());
            if !stable {
                prop_assert!(
                    verdict.is_err(),
                    "certified A whose exact spectral radius is >= 1; A = {a:?}, P = {p:?}"
                );
                prop_assert!(
                    verdict_only.is_err(),
                    "certify_stable_with certified A whose exact spectral radius is >= 1; A = {a:?}, P = {p:?}"
                );
                prop_assert!(
                    fixed.is_err(),
                    "riccati_fixed certified A whose exact spectral radius is >= 1; A = {a:?}, P = {p:?}"
                );
                tally.borrow_mut().add(String::from("unstable/refused"));
            } else {
                let by = match verdict {
                    Ok(c) if c.method == riccati::stability::CertifiedBy::Candidate => "candidate",
                    Ok(_) => "fallback",
                    Err(_) => "refused",
                };
                tally.borrow_mut().add(format!("stable/{by}"));
                // The same proof decides both: a candidate that certifies for one does for the other.
                if by == "candidate" {
                    prop_assert!(
                        verdict_only.is_ok(),
                        "certify_with's candidate proof, refused by certify_stable_with"
                    );
                }
                let by = match fixed {
                    Ok(true) => "candidate",
                    Ok(false) => "fallback",
                    Err(()) => "refused",
                };
                tally.borrow_mut().add(format!("stable/fixed {by}"));
            }
        }
        Ok(())
    });
    let tally = tally.into_inner();
    tally.report("stability/candidate_near_circle");
    result.unwrap();
    let count = |k: &str| tally.0.get(k).copied().unwrap_or(0);
    assert!(
        count("unstable/refused") > 0 && count("stable/candidate") > 0 && count("stable/fixed candidate") > 0,
        "both sides exercised"
    );
}

/// The candidate certificate does not depend on the states' units: a stable loop certified
/// by its Lyapunov matrix stays certified by the congruent matrix `D P D` after the similarity
/// `D^-1 A D`, for `D` spanning 16 decades.
#[test]
fn candidate_certificate_is_independent_of_the_units() {
    for seed in 0..50 {
        let mut g = rng(seed);
        let n = 4;
        let a = with_radius(&mut g, n, 0.95);
        let p = riccati::dlyap_obs(a.as_ref(), Mat::<f64>::identity(n, n).as_ref())
            .unwrap()
            .x;
        let d: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-8.0 + 16.0 * i as f64 / (n - 1) as f64))
            .collect();
        let scaled_a = Mat::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
        let scaled_p = Mat::from_fn(n, n, |i, j| d[i] * p[(i, j)] * d[j]);
        for (a, p) in [(&a, &p), (&scaled_a, &scaled_p)] {
            let c = riccati::stability::certify_with("A", a.as_ref(), p.as_ref()).unwrap();
            assert_eq!(c.method, riccati::stability::CertifiedBy::Candidate, "seed {seed}");
            assert_eq!(fixed_certify_with(a, p), Ok(true), "riccati_fixed, seed {seed}");
        }
    }
}

/// `c^2 + s^2 >= 1` in exact arithmetic, for `c, s` in `[1/2, 1)` (53-bit mantissas `m`, value
/// `m 2^-53`: the sum is `(mc^2 + ms^2) 2^-106`).
fn exactly_outside(c: f64, s: f64) -> bool {
    let m = |x: f64| (x * 2f64.powi(53)) as u128;
    m(c) * m(c) + m(s) * m(s) >= 1u128 << 106
}

/// Rotations scaled onto the circle, `[[c, -s], [s, c]]` with `c^2 + s^2 >= 1` exactly and the
/// candidate `P = I`, whose `P - A'PA` rounds to a tiny positive or zero matrix: the candidate's
/// rounding margin must refuse them all (without it, a rounded `1 - (c^2 + s^2) > 0` would
/// certify a loop on or outside the circle).
#[test]
fn candidate_certificate_refuses_rotations_on_the_circle() {
    let mut g = rng(7);
    let (mut tried, mut outside) = (0, 0);
    while outside < 2000 {
        use rand::Rng;
        let theta: f64 = g.gen_range(0.53..1.04); // cos and sin both in [1/2, 1)
        let (c, s) = (theta.cos(), theta.sin());
        tried += 1;
        if !(0.5..1.0).contains(&c) || !(0.5..1.0).contains(&s) || !exactly_outside(c, s) {
            continue;
        }
        outside += 1;
        let a = faer::mat![[c, -s], [s, c]];
        let eye = Mat::<f64>::identity(2, 2);
        let verdict = riccati::stability::certify_with("A", a.as_ref(), eye.as_ref());
        assert!(
            verdict.is_err(),
            "certified a rotation with c^2 + s^2 >= 1: c = {c:e}, s = {s:e}"
        );
        assert!(
            fixed_certify_with(&a, &eye).is_err(),
            "riccati_fixed certified a rotation with c^2 + s^2 >= 1: c = {c:e}, s = {s:e}"
        );
    }
    assert!(tried > outside, "both sides of the circle drawn");
}
