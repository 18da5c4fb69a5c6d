//! `riccati::dare` with its fixed-size fast path (the default) against its general path alone
//! (`DareOptions::fast_path = false`): the same solution where the fixed-size path answers, the
//! same refusals where no stabilizing solution exists, and the general path's answer where the
//! fixed path refuses.

use crate::common;

use common::*;
use faer::{mat, Mat};
use riccati::dare::{dare_fixed_attempt, fast_path_serves};
use riccati::{dare, DareOptions, Error, Method, SolvedBy};

/// `opts` with the fast path off: `riccati::dare`'s general path alone, the reference here.
fn general(opts: &DareOptions) -> DareOptions {
    let mut general = *opts;
    general.fast_path = false;
    general
}

fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).norm_l2() / b.norm_l2().max(f64::MIN_POSITIVE)
}

/// Seeded `(A, B, Q, R, S)` with `rho(A) = 1.2`, `Q, R` positive definite and a small cross
/// term that keeps `[Q S; S' R]` positive definite.
fn system(seed: u64, n: usize, m: usize) -> [Mat<f64>; 5] {
    let mut g = rng(seed);
    let a = with_radius(&mut g, n, 1.2);
    let b = randn(&mut g, n, m);
    let q = spd(&mut g, n) + Mat::<f64>::identity(n, n);
    let r = spd(&mut g, m) + Mat::<f64>::identity(m, m);
    let s = randn(&mut g, n, m) * faer::Scale(0.05);
    [a, b, q, r, s]
}

#[test]
fn agrees_with_dare_on_random_systems_of_every_served_size() {
    let opts = DareOptions::default();
    let mut served = 0;
    for n in 1..=8 {
        for m in 1..=4 {
            assert!(fast_path_serves(n, m));
            for seed in 0..4u64 {
                let [a, b, q, r, s] = system(1000 * n as u64 + 10 * m as u64 + seed, n, m);
                let s = (seed % 2 == 1).then_some(s);
                let s_ref = s.as_ref().map(|s| s.as_ref());
                let want = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s_ref, &general(&opts)).unwrap();
                let got = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s_ref, &opts).unwrap();
                let fixed = dare_fixed_attempt(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s_ref, &opts);
                served += usize::from(fixed.is_some());
                let ctx = format!("n = {n}, m = {m}, seed {seed}");
                assert!(
                    rel_diff(&got.x, &want.x) <= 1e-12,
                    "X: {:e} ({ctx})",
                    rel_diff(&got.x, &want.x)
                );
                assert!(rel_diff(&got.gain, &want.gain) <= 1e-10, "K ({ctx})");
                let drho = (got.spectral_radius - want.spectral_radius).abs() / want.spectral_radius;
                assert!(drho <= 1e-10, "spectral radius {drho:e} ({ctx})");
                assert!(got.residual <= opts.residual_tol, "{ctx}");
                let independent = dare_residual(&a, &b, &q, &r, &s.clone().unwrap_or(Mat::zeros(n, m)), &got.x);
                assert!(independent < 1e-10, "independent residual {independent:e} ({ctx})");
            }
        }
    }
    // The fast path must actually answer these well-conditioned problems, or the agreement
    // above would only test `dare` against itself.
    assert!(served >= 120, "the fixed path answered {served} of 128");
}

#[test]
fn same_refusal_when_no_stabilizing_solution_exists() {
    // The unstable mode 1.5 is not reachable from the input.
    let a = mat![[1.5, 0.0], [0.0, 0.5]];
    let b = mat![[0.0], [1.0]];
    let (q, r) = (Mat::<f64>::identity(2, 2), mat![[1.0]]);
    let opts = DareOptions::default();
    let args = (a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
    assert!(dare_fixed_attempt(args.0, args.1, args.2, args.3, None, &opts).is_none());
    let want = dare(args.0, args.1, args.2, args.3, None, &general(&opts)).unwrap_err();
    let got = dare(args.0, args.1, args.2, args.3, None, &opts).unwrap_err();
    assert!(matches!(got, Error::NoStabilizingSolution { .. }), "{got}");
    assert_eq!(got.to_string(), want.to_string());
}

#[test]
fn a_refusal_of_the_fixed_path_falls_back_to_dare() {
    // R = 0: doubling needs R invertible, so the fixed solver refuses; the ordered QZ solves
    // it (X = Q, K = A, closed loop 0).
    let (a, b, q, r) = (mat![[0.5]], mat![[1.0]], mat![[1.0]], mat![[0.0]]);
    let opts = DareOptions::default();
    assert!(dare_fixed_attempt(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts).is_none());
    let got = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &opts).unwrap();
    let want = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &general(&opts)).unwrap();
    assert_eq!(got.method, want.method);
    assert_eq!(got.x, want.x);
    assert!((got.x[(0, 0)] - 1.0).abs() < 1e-12);
}

#[test]
fn options_are_honoured() {
    let [a, b, q, r, _] = system(7, 3, 2);
    let args = (a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
    // No candidate meets a residual tolerance below rounding: both refuse.
    let mut tight = DareOptions::default();
    tight.residual_tol = 1e-30;
    assert!(dare_fixed_attempt(args.0, args.1, args.2, args.3, None, &tight).is_none());
    let err = dare(args.0, args.1, args.2, args.3, None, &tight).unwrap_err();
    assert!(matches!(err, Error::NoStabilizingSolution { .. }), "{err}");
    // The ordered QZ is never the fixed path's.
    let mut qz = DareOptions::default();
    qz.method = Method::OrderedQz;
    assert!(dare_fixed_attempt(args.0, args.1, args.2, args.3, None, &qz).is_none());
    let sol = dare(args.0, args.1, args.2, args.3, None, &qz).unwrap();
    assert_eq!(sol.method, SolvedBy::OrderedQz);
    // A bad option is dare's typed error.
    let mut bad = DareOptions::default();
    bad.residual_tol = -1.0;
    let err = dare(args.0, args.1, args.2, args.3, None, &bad).unwrap_err();
    assert!(
        matches!(
            err,
            Error::InvalidArgument {
                name: "residual_tol",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn games_agree_and_inadmissible_levels_are_refused_alike() {
    // A state-feedback game: inputs (d, u), R = blkdiag(-gamma^2, 1); admissible at a large
    // level, not at a small one.
    let mut g = rng(11);
    let a = with_radius(&mut g, 3, 1.1);
    let b = randn(&mut g, 3, 2);
    let q = Mat::<f64>::identity(3, 3);
    let opts = DareOptions::game(1);
    for (gamma, admissible) in [(20.0, true), (0.05, false)] {
        let r = mat![[-gamma * gamma, 0.0], [0.0, 1.0]];
        let args = (a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
        let want = dare(args.0, args.1, args.2, args.3, None, &general(&opts));
        let got = dare(args.0, args.1, args.2, args.3, None, &opts);
        assert_eq!(want.is_ok(), admissible, "gamma {gamma}: {want:?}");
        match (got, want) {
            (Ok(got), Ok(want)) => {
                assert!(rel_diff(&got.x, &want.x) <= 1e-12, "gamma {gamma}");
                let fixed = dare_fixed_attempt(args.0, args.1, args.2, args.3, None, &opts);
                assert!(fixed.is_some(), "the fixed path should answer gamma {gamma}");
            }
            (Err(got), Err(want)) => assert_eq!(got.to_string(), want.to_string()),
            (got, want) => panic!("gamma {gamma}: fast {got:?}, dare {want:?}"),
        }
    }
}

/// `dare` with and without its fast path on the same data: the same `X` (bitwise: the general
/// path answers both) or the same error, after checking that the fixed path did not answer.
fn left_to_dare(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, opts: &DareOptions, ctx: &str) {
    let args = (a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
    let fixed = dare_fixed_attempt(args.0, args.1, args.2, args.3, None, opts);
    assert!(
        fixed.is_none(),
        "{ctx}: the fixed path answered X = {:?}",
        fixed.map(|s| s.x)
    );
    let want = dare(args.0, args.1, args.2, args.3, None, &general(opts));
    let got = dare(args.0, args.1, args.2, args.3, None, opts);
    match (got, want) {
        (Ok(got), Ok(want)) => assert_eq!(got.x, want.x, "{ctx}"),
        (Err(got), Err(want)) => assert_eq!(got.to_string(), want.to_string(), "{ctx}"),
        (got, want) => panic!("{ctx}: fast {got:?}, dare {want:?}"),
    }
}

#[test]
fn data_that_dare_rescales_or_refuses_are_left_to_dare() {
    let opts = DareOptions::default();
    let one = mat![[1.0]];
    // `B'XB` overflows: `dare` reports Overflow, never the open loop's Lyapunov solution.
    left_to_dare(&mat![[0.5]], &mat![[1.5e199]], &one, &one, &opts, "|B| = 1.5e199");
    // Q = 1e-100 beside R = 1e220: one unit for all weights loses Q (X = 0 with residual 0);
    // `dare` scales the input first and solves it, X = q / (1 - a^2).
    left_to_dare(
        &mat![[0.5]],
        &one,
        &mat![[1e-100]],
        &mat![[1e220]],
        &opts,
        "Q = 1e-100, R = 1e220",
    );
    let x = dare(
        mat![[0.5]].as_ref(),
        one.as_ref(),
        mat![[1e-100]].as_ref(),
        mat![[1e220]].as_ref(),
        None,
        &opts,
    )
    .unwrap()
    .x;
    assert!((x[(0, 0)] / (1e-100 / 0.75) - 1.0).abs() < 1e-12, "{x:?}");
    // ... and where that scaling would underflow B, `dare` refuses naming Q.
    left_to_dare(
        &mat![[0.5]],
        &mat![[1e-200]],
        &mat![[1e-100]],
        &mat![[1e220]],
        &opts,
        "B = 1e-200",
    );
    // A game at the level 1e47: input weights spanning 1e94 are scaled by `dare`.
    let (a, b) = (mat![[1.0, 0.5], [0.0, 1.0]], mat![[1.0, 0.0], [0.0, 1.0]]);
    let r = mat![[-1e94, 0.0], [0.0, 1.0]];
    left_to_dare(&a, &b, &Mat::identity(2, 2), &r, &DareOptions::game(1), "gamma = 1e47");
    // Input errors are `dare`'s, by name.
    left_to_dare(
        &a,
        &b,
        &mat![[1.0, 0.5], [0.0, 1.0]],
        &Mat::identity(2, 2),
        &opts,
        "asymmetric Q",
    );
    left_to_dare(&mat![[f64::NAN]], &one, &one, &one, &opts, "NaN in A");
}
