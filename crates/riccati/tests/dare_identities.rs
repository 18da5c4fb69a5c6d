//! The DARE's defining identities on seeded random systems: residual, stability, symmetry,
//! and the game's saddle-point conditions on both sides of the optimal level.

use crate::common;

use common::*;
use faer::{mat, Mat};
use riccati::{dare, DareOptions, Error, Method};

const SIZES: [usize; 10] = [1, 2, 3, 5, 8, 13, 21, 34, 55, 100];

fn check_solution(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, s: &Mat<f64>, sol: &riccati::DareSolution) {
    let res = dare_residual(a, b, q, r, s, &sol.x);
    assert!(
        res < 1e-10,
        "independent residual {res:e} (reported {:e})",
        sol.residual
    );
    let acl = a - b * &sol.gain;
    let rho = spectral_radius(&acl);
    assert!(rho < 1.0, "closed loop spectral radius {rho}");
    assert!((rho - sol.spectral_radius).abs() < 1e-8);
    assert!(asymmetry(&sol.x) < 1e-14);
}

#[test]
fn scalar_closed_form() {
    let one = mat![[1.0]];
    let sol = dare(
        one.as_ref(),
        one.as_ref(),
        one.as_ref(),
        one.as_ref(),
        None,
        &DareOptions::default(),
    )
    .unwrap();
    assert!((sol.x[(0, 0)] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-14);
}

#[test]
fn lqr_random_systems_all_sizes() {
    for (k, &n) in SIZES.iter().enumerate() {
        let mut g = rng(100 + k as u64);
        let m = (n / 4).max(1);
        let a = with_radius(&mut g, n, 1.3);
        let b = randn(&mut g, n, m);
        let q = spd(&mut g, n);
        let r = spd(&mut g, m);
        let s = Mat::zeros(n, m);
        let sol = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &DareOptions::default(),
        )
        .unwrap_or_else(|e| panic!("n = {n}: {e}"));
        check_solution(&a, &b, &q, &r, &s, &sol);
        assert!(min_eig(&sol.x) > 0.0, "LQR X must be positive definite when Q is");
    }
}

#[test]
fn cross_term_random_systems() {
    for (k, &n) in SIZES.iter().take(8).enumerate() {
        let mut g = rng(200 + k as u64);
        let m = (n / 3).max(1);
        let a = with_radius(&mut g, n, 1.1);
        let b = randn(&mut g, n, m);
        // Q = C'C with C = [C1; D'] and S = C1'D keeps [[Q, S], [S', R]] >= 0.
        let c1 = randn(&mut g, n, n);
        let d = randn(&mut g, n, m) * faer::Scale(0.3);
        let q = c1.transpose() * &c1 + Mat::<f64>::identity(n, n);
        let s = c1.transpose() * &d;
        let r = d.transpose() * &d + Mat::<f64>::identity(m, m);
        let sol = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            Some(s.as_ref()),
            &DareOptions::default(),
        )
        .unwrap_or_else(|e| panic!("n = {n}: {e}"));
        check_solution(&a, &b, &q, &r, &s, &sol);
    }
}

#[test]
fn both_methods_agree() {
    for (k, &n) in SIZES.iter().take(7).enumerate() {
        let mut g = rng(300 + k as u64);
        let m = (n / 4).max(1);
        let a = with_radius(&mut g, n, 1.2);
        let b = randn(&mut g, n, m);
        let q = spd(&mut g, n);
        let r = spd(&mut g, m);
        let mut opts = DareOptions::default();
        opts.method = Method::Doubling;
        let x1 = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts)
            .unwrap()
            .x;
        opts.method = Method::OrderedQz;
        let x2 = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts)
            .unwrap()
            .x;
        let diff = (&x1 - &x2).norm_l2() / x1.norm_l2();
        assert!(diff < 1e-9, "n = {n}: doubling and QZ differ by {diff:e}");
    }
}

/// H-infinity game `R = blkdiag(-gamma^2 I, I)`: every returned solution is admissible and
/// verified, feasibility is monotone in gamma, small gamma is refused and large gamma solves.
#[test]
fn game_below_and_above_optimal_level() {
    for (k, &n) in [2usize, 4, 8, 16, 32].iter().enumerate() {
        let mut g = rng(400 + k as u64);
        let (nd, nu) = (n.div_ceil(2), (n / 4).max(1));
        let a = with_radius(&mut g, n, 1.05);
        let b1 = randn(&mut g, n, nd);
        let b2 = randn(&mut g, n, nu);
        let b = hcat(&b1, &b2);
        let q = Mat::<f64>::identity(n, n);
        let s = Mat::zeros(n, nd + nu);
        let mut feasible = Vec::new();
        for i in 0..40 {
            let gamma = 10f64.powf(-1.0 + 4.0 * f64::from(i) / 39.0);
            let r = blkdiag(
                &(Mat::<f64>::identity(nd, nd) * faer::Scale(-gamma * gamma)),
                &Mat::identity(nu, nu),
            );
            match dare(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &DareOptions::game(nd),
            ) {
                Ok(sol) => {
                    check_solution(&a, &b, &q, &r, &s, &sol);
                    assert!(min_eig(&sol.x) > -1e-10 * max_eig(&sol.x));
                    let h = b1.transpose() * &sol.x * &b1 - Mat::<f64>::identity(nd, nd) * faer::Scale(gamma * gamma);
                    assert!(max_eig(&h) < 0.0);
                    feasible.push(true);
                }
                Err(Error::NotAdmissible { .. } | Error::NoStabilizingSolution { .. }) => feasible.push(false),
                Err(e) => panic!("unexpected error kind: {e}"),
            }
        }
        let first = feasible.iter().position(|&f| f).expect("large gamma must be feasible");
        assert!(first > 0, "gamma = 0.1 should be infeasible for n = {n}");
        assert!(
            feasible[first..].iter().all(|&f| f),
            "feasibility not monotone in gamma for n = {n}: {feasible:?}"
        );
    }
}

#[test]
fn no_stabilizing_solution_is_an_error() {
    // The second mode is on the unit circle and not driven by B: no stabilizing X exists.
    let a = mat![[0.5, 0.0], [0.0, 1.0]];
    let b = mat![[1.0], [0.0]];
    let q = Mat::<f64>::identity(2, 2);
    let r = mat![[1.0]];
    let err = dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &DareOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::NoStabilizingSolution { .. }), "{err}");
    // An unstable undriven mode: the Riccati equation may have solutions, none stabilizing.
    let a = mat![[0.5, 0.0], [0.0, 2.0]];
    let err = dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &DareOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::NoStabilizingSolution { .. }), "{err}");
}

#[test]
fn bad_input_is_named() {
    let a = Mat::<f64>::identity(2, 2);
    let b = mat![[1.0], [0.0]];
    let q = Mat::<f64>::identity(2, 2);
    let r = mat![[1.0]];
    let o = DareOptions::default();
    let e = dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        Mat::<f64>::identity(2, 2).as_ref(),
        None,
        &o,
    )
    .unwrap_err();
    assert!(matches!(e, Error::ShapeMismatch { name: "R", .. }), "{e}");
    let e = dare(b.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &o).unwrap_err();
    assert!(matches!(e, Error::ShapeMismatch { name: "A", .. }), "{e}");
    let mut qn = q.clone();
    qn[(1, 1)] = f64::NAN;
    let e = dare(a.as_ref(), b.as_ref(), qn.as_ref(), r.as_ref(), None, &o).unwrap_err();
    assert!(
        matches!(
            e,
            Error::NotFinite {
                name: "Q",
                row: 1,
                col: 1
            }
        ),
        "{e}"
    );
    let qa = mat![[1.0, 0.5], [0.0, 1.0]];
    let e = dare(a.as_ref(), b.as_ref(), qa.as_ref(), r.as_ref(), None, &o).unwrap_err();
    assert!(matches!(e, Error::NotSymmetric { name: "Q", .. }), "{e}");
    let s = Mat::<f64>::zeros(3, 1);
    let e = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), Some(s.as_ref()), &o).unwrap_err();
    assert!(matches!(e, Error::ShapeMismatch { name: "S", .. }), "{e}");
}

/// One workspace through problems of one size with different inputs (and a game): the same
/// bits as fresh solves, and a wrong-sized problem refused by name.
#[test]
fn workspace_reuse_matches_fresh_solves() {
    let n = 6;
    let mut ws = riccati::DareWorkspace::new(n);
    for seed in 0..5u64 {
        let mut g = rng(900 + seed);
        let m = 1 + (seed as usize % 3);
        let a = with_radius(&mut g, n, 1.2);
        let b = randn(&mut g, n, m);
        let q = spd(&mut g, n);
        let r = spd(&mut g, m);
        let s = randn(&mut g, n, m) * faer::Scale(0.1);
        let opts = DareOptions::default();
        let fresh = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), Some(s.as_ref()), &opts).unwrap();
        let reused = ws
            .solve(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), Some(s.as_ref()), &opts)
            .unwrap();
        assert!(fresh.x == reused.x && fresh.gain == reused.gain, "seed {seed}");
        check_solution(&a, &b, &q, &r, &s, &reused);
    }
    let small = Mat::<f64>::identity(3, 3);
    let err = ws
        .solve(
            small.as_ref(),
            small.as_ref(),
            small.as_ref(),
            small.as_ref(),
            None,
            &DareOptions::default(),
        )
        .unwrap_err();
    assert!(matches!(err, Error::ShapeMismatch { name: "A", .. }), "{err}");
}

/// The issue-14 plant: an unstable mode (1.0001) that `Q` does not see and the other states
/// drive with gains of 6.6e9 and 2.1e8 (`(A, B, Q)`, `R = 1`).
fn issue_14_plant() -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    (
        mat![[-0.6, 0.0, 0.0], [0.0, 0.04, 0.0], [-6.6e9, -2.1e8, 1.0001]],
        mat![[-3.2e-7], [1.7e-5], [-930.0]],
        mat![[1.1e12, 0.0, 0.0], [0.0, 1.7e10, 0.0], [0.0, 0.0, 0.0]],
    )
}

/// `rho(A - B K)` with `K = (B'XB + R)^-1 B'XA` recomputed from `X` (full pivoting) and the
/// radius by Gelfand's formula: neither is the solver's own path.
fn loop_radius(a: &Mat<f64>, b: &Mat<f64>, r: &Mat<f64>, x: &Mat<f64>) -> f64 {
    use faer::prelude::*;
    let k = (b.transpose() * x * b + r).full_piv_lu().solve(b.transpose() * x * a);
    spectral_radius(&(a - b * &k))
}

/// Issue 14, item 1: refused before (doubling kept the mode at 1.0001, ordered QZ met a 0/0
/// eigenvalue), solved by scipy. The stabilizing loop moves the unobservable mode to its
/// mirror image `1 / 1.0001`, which is then the spectral radius.
#[test]
fn issue_14_badly_scaled_unobservable_mode_is_solved() {
    let (a, b, q) = issue_14_plant();
    let r = mat![[1.0]];
    let sol = match dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &DareOptions::default(),
    ) {
        Ok(sol) => sol,
        Err(e) => panic!("refused: {e}"),
    };
    let rho = loop_radius(&a, &b, &r, &sol.x);
    assert!((rho - 1.0 / 1.0001).abs() < 1e-9, "closed loop radius {rho}");
    assert!((sol.spectral_radius - 1.0 / 1.0001).abs() < 1e-9);
    let res = dare_residual(&a, &b, &q, &r, &Mat::zeros(3, 1), &sol.x);
    assert!(res <= 1e-8, "independent residual {res:e}");
    // The entry for the hidden mode is 22 orders of magnitude below ||X|| and must be there.
    assert!(sol.x[(2, 2)] > 0.0 && sol.x[(2, 2)] < 1e-9, "X = {:?}", sol.x);
}

/// A problem and its power-of-two similarity `D^-1 A D, D^-1 B, D Q D` (`|log2 d_i| <= 30`)
/// are one problem in other units: same verdict, and a solved one the same closed loop. The
/// issue-14 plant and random ones with a mode `Q` does not see 1e-10..1e-3 from the circle
/// (inside or outside: some are solvable only within rounding, and refused).
#[test]
fn power_of_two_rescaling_keeps_the_verdict() {
    use rand::Rng;
    let mut g = rng(14);
    let mut problems = vec![issue_14_plant()];
    for _ in 0..16 {
        let n = g.gen_range(2..=5);
        let side = if g.gen_bool(0.5) { 1.0 } else { -1.0 };
        let lambda = 1.0 + side * 10f64.powf(g.gen_range(-10.0..-3.0));
        let radius = g.gen_range(0.3..1.2);
        let a1 = with_radius(&mut g, n - 1, radius);
        let a12 = randn(&mut g, 1, n - 1);
        let a = Mat::from_fn(n, n, |i, j| match (i, j) {
            (0, 0) => lambda,
            (0, j) => a12[(0, j - 1)],
            (_, 0) => 0.0,
            (i, j) => a1[(i - 1, j - 1)],
        });
        let q1 = spd(&mut g, n - 1);
        let q = Mat::from_fn(n, n, |i, j| if i == 0 || j == 0 { 0.0 } else { q1[(i - 1, j - 1)] });
        problems.push((a, randn(&mut g, n, 1), q));
    }
    let r = mat![[1.0]];
    let opts = DareOptions::default();
    let (mut solved, mut refused) = (0, 0);
    for (a, b, q) in &problems {
        let n = a.nrows();
        let base = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts);
        let base_rho = base.as_ref().map(|s| loop_radius(a, b, &r, &s.x)).ok();
        if base.is_ok() {
            solved += 1;
        } else {
            refused += 1;
        }
        for _ in 0..4 {
            let d: Vec<f64> = (0..n).map(|_| 2f64.powi(g.gen_range(-30..=30))).collect();
            let a2 = Mat::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
            let b2 = Mat::from_fn(n, 1, |i, k| b[(i, k)] / d[i]);
            let q2 = Mat::from_fn(n, n, |i, j| q[(i, j)] * d[i] * d[j]);
            let got = dare(a2.as_ref(), b2.as_ref(), q2.as_ref(), r.as_ref(), None, &opts);
            assert_eq!(
                got.is_ok(),
                base.is_ok(),
                "verdict changed by d = {d:?}: {got:?} vs {base:?}"
            );
            if let (Ok(s), Some(rho)) = (&got, base_rho) {
                let rho2 = loop_radius(&a2, &b2, &r, &s.x);
                assert!(rho2 < 1.0 && (rho2 - rho).abs() < 1e-9, "loop {rho2} vs {rho}");
            }
        }
    }
    assert!(
        solved > 0 && refused > 0,
        "both verdicts exercised: {solved} solved, {refused} refused"
    );
}

/// `B'XB` overflows for `|B| ~ 1.5e199`: the solve must say so, not return the open loop's
/// Lyapunov solution with a gain rounded to 0 and a residual of exactly 0 (the true
/// `X = 1 + a^2 r / b^2 ~ 1`, closed form of the scalar equation, against `X = 1/(1 - a^2)`).
#[test]
fn overflowing_products_are_refused_not_verified() {
    let (a, b, q, r) = (mat![[0.5]], mat![[1.5e199]], mat![[1.0]], mat![[1.0]]);
    let e = dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &DareOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::Overflow { .. }), "{e}");
}

/// Weights whose ratio leaves the range of `f64` (`Q = 1e-100` beside `R = 1e220`): one unit
/// for all weights loses `Q` to underflow (it came back `X = 0` with residual 0). Scaling the
/// input (`B e, e^2 R`) keeps them in range and the equation is solved, `X ~ q / (1 - a^2)`
/// (control that expensive is not used: `X = q + a^2 X - a^2 b^2 X^2 / (b^2 X + r)`). Where
/// that scaling would itself underflow `B` (`B = 1e-200`), the data are refused naming `Q`.
#[test]
fn weights_beyond_the_range_of_f64_are_solved_or_refused_by_name() {
    let opts = DareOptions::default();
    let (a, q) = (mat![[0.5]], mat![[1e-100]]);
    for r in [1e200, 1e220, 1e300] {
        let sol = dare(
            a.as_ref(),
            mat![[1.0]].as_ref(),
            q.as_ref(),
            mat![[r]].as_ref(),
            None,
            &opts,
        )
        .unwrap();
        let closed_form = 1e-100 / (1.0 - 0.25);
        assert!((sol.x[(0, 0)] / closed_form - 1.0).abs() < 1e-12, "{}", sol.x[(0, 0)]);
    }
    let e = dare(
        a.as_ref(),
        mat![[1e-200]].as_ref(),
        q.as_ref(),
        mat![[1e220]].as_ref(),
        None,
        &opts,
    )
    .unwrap_err();
    assert!(matches!(e, Error::Overflow { what, .. } if what.contains("Q's")), "{e}");
}

/// A game at a huge level: `R = blkdiag(-gamma^2 I, 1)` spans `gamma^2 = 1e94` (and up to the
/// top of the level range). The level barely matters there: `X` tends to the LQR solution of
/// the integrator `[[1, .5], [0, 1]]`, `B = I`'s second column, which is `[[4, 2], [2, 3]]` in
/// closed form (the LQR solve of the same data without the adversary, checked here too).
#[test]
fn game_at_a_huge_level_is_solved() {
    let a = mat![[1.0, 0.5], [0.0, 1.0]];
    let b = mat![[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]];
    let lqr = dare(
        a.as_ref(),
        b.as_ref().subcols(2, 1),
        Mat::<f64>::identity(2, 2).as_ref(),
        mat![[1.0]].as_ref(),
        None,
        &DareOptions::default(),
    )
    .unwrap();
    let closed_form = mat![[4.0, 2.0], [2.0, 3.0]];
    assert!((&lqr.x - &closed_form).norm_max() < 1e-12);
    for gamma in [1e47, 1e100, 9e153] {
        let g2 = gamma * gamma;
        let r = mat![[-g2, 0.0, 0.0], [0.0, -g2, 0.0], [0.0, 0.0, 1.0]];
        let sol = dare(
            a.as_ref(),
            b.as_ref(),
            Mat::<f64>::identity(2, 2).as_ref(),
            r.as_ref(),
            None,
            &DareOptions::game(2),
        )
        .unwrap_or_else(|e| panic!("gamma {gamma:e}: {e}"));
        assert!(
            (&sol.x - &closed_form).norm_max() < 1e-12,
            "gamma {gamma:e}: {:?}",
            sol.x
        );
        // The gain is the data's: K = (B'XB + R)^-1 B'XA, its control row the LQR gain's.
        assert!((sol.gain.as_ref().subrows(2, 1) - lqr.gain.as_ref()).norm_max() < 1e-12);
        // Every row, the adversary's ~ 1/gamma^2 included, against the gain formed from X.
        let h = b.transpose() * &sol.x * &b + &r;
        let k = faer::linalg::solvers::Solve::solve(&h.partial_piv_lu(), b.transpose() * &sol.x * &a);
        for i in 0..3 {
            let (got, want) = (sol.gain.as_ref().row(i), k.as_ref().row(i));
            assert!(
                (got - want).norm_l2() <= 1e-12 * want.norm_l2(),
                "gamma {gamma:e} row {i}: {got:?} vs {want:?}"
            );
        }
        let acl = &a - &b * &sol.gain;
        assert!(spectral_radius(&acl) < 1.0);
    }
}
