//! The Stein equation's defining identity, near-marginal stability, and refusal at rho >= 1.

use crate::common;

use common::*;
use faer::{mat, Mat};
use riccati::{dlyap, dlyap_obs, Error};

fn stein_residual(a: &Mat<f64>, w: &Mat<f64>, x: &Mat<f64>) -> f64 {
    let axa = a * x * a.transpose();
    (&axa + w - x).norm_l2() / (axa.norm_l2() + w.norm_l2() + x.norm_l2())
}

#[test]
fn random_stable_systems() {
    for (k, &n) in [1usize, 2, 3, 5, 8, 13, 21, 34, 55, 100].iter().enumerate() {
        let mut g = rng(500 + k as u64);
        let a = with_radius(&mut g, n, 0.95);
        let w = spd(&mut g, n);
        let sol = dlyap(a.as_ref(), w.as_ref()).unwrap();
        assert!(stein_residual(&a, &w, &sol.x) < 1e-13, "n = {n}");
        assert!(min_eig(&check_sym(&sol.x)) > 0.0);
        let obs = dlyap_obs(a.as_ref(), w.as_ref()).unwrap();
        let at = a.transpose().to_owned();
        assert!(stein_residual(&at, &w, &obs.x) < 1e-13, "n = {n} (observability form)");
    }
}

fn check_sym(x: &Mat<f64>) -> Mat<f64> {
    assert!(asymmetry(x) < 1e-12);
    x.clone()
}

#[test]
fn spectral_radius_close_to_one() {
    // A non-normal Jordan-like block with rho = 1 - 1e-6: X is ~1e12 and still accurate.
    let rho = 1.0 - 1e-6;
    let a = mat![[rho, 1.0], [0.0, rho]];
    let w = Mat::<f64>::identity(2, 2);
    let sol = dlyap(a.as_ref(), w.as_ref()).unwrap();
    assert!(stein_residual(&a, &w, &sol.x) < 1e-12);
    // Scalar closed form 1 / (1 - rho^2) at rho = 1 - 1e-9.
    let r = 1.0 - 1e-9;
    let sol = dlyap(mat![[r]].as_ref(), mat![[1.0]].as_ref()).unwrap();
    // (1 - r) is exact in floating point (Sterbenz); 1 - r*r would lose 8 digits.
    let exact = 1.0 / ((1.0 - r) * (1.0 + r));
    // The problem's condition number is 1 / (1 - r^2) = 5e8: no backward-stable method can
    // promise more than cond * eps in forward error, so that (times 10) is the bound.
    let rel = (sol.x[(0, 0)] - exact).abs() / exact;
    let bound = 10.0 * f64::EPSILON * exact;
    assert!(rel < bound, "relative error {rel:e} above cond * eps bound {bound:e}");
}

#[test]
fn unstable_or_marginal_is_refused() {
    let w = Mat::<f64>::identity(2, 2);
    for a in [
        Mat::<f64>::identity(2, 2) * faer::Scale(1.5),
        Mat::<f64>::identity(2, 2),
        mat![[0.0, 1.0], [-1.0, 0.0]],
    ] {
        match dlyap(a.as_ref(), w.as_ref()) {
            Err(Error::NotStable {
                name: "A",
                spectral_radius,
                ..
            }) => assert!(spectral_radius >= 1.0 - 1e-12),
            other => panic!("expected NotStable, got {other:?}"),
        }
    }
    // W = 0 has the solution X = 0, but rho(A) >= 1 is still refused.
    let e = dlyap(
        (Mat::<f64>::identity(2, 2) * faer::Scale(2.0)).as_ref(),
        Mat::<f64>::zeros(2, 2).as_ref(),
    );
    assert!(matches!(e, Err(Error::NotStable { .. })));
}

#[test]
fn bad_input_is_named() {
    let a = Mat::<f64>::identity(2, 2);
    let e = dlyap(a.as_ref(), Mat::<f64>::identity(3, 3).as_ref()).unwrap_err();
    assert!(matches!(e, Error::ShapeMismatch { name: "W", .. }));
    let e = dlyap(Mat::<f64>::zeros(2, 3).as_ref(), a.as_ref()).unwrap_err();
    assert!(matches!(e, Error::ShapeMismatch { name: "A", .. }));
    let mut an = a.clone();
    an[(0, 1)] = f64::INFINITY;
    let e = dlyap(an.as_ref(), a.as_ref()).unwrap_err();
    assert!(matches!(
        e,
        Error::NotFinite {
            name: "A",
            row: 0,
            col: 1
        }
    ));
}

/// One workspace through many equations of one size, both forms: the same bits as fresh solves.
#[test]
fn workspace_reuse_matches_fresh_solves() {
    let n = 7;
    let mut ws = riccati::LyapWorkspace::new(n);
    for seed in 0..5u64 {
        let mut g = rng(950 + seed);
        let a = with_radius(&mut g, n, 0.9);
        let w = spd(&mut g, n);
        assert!(ws.dlyap(a.as_ref(), w.as_ref()).unwrap().x == dlyap(a.as_ref(), w.as_ref()).unwrap().x);
        assert!(ws.dlyap_obs(a.as_ref(), w.as_ref()).unwrap().x == dlyap_obs(a.as_ref(), w.as_ref()).unwrap().x);
    }
    let unstable = Mat::<f64>::identity(n, n) * faer::Scale(1.5);
    let w = Mat::<f64>::identity(n, n);
    assert!(matches!(
        ws.dlyap(unstable.as_ref(), w.as_ref()),
        Err(Error::NotStable { .. })
    ));
    let small = Mat::<f64>::identity(2, 2);
    assert!(matches!(
        ws.dlyap(small.as_ref(), small.as_ref()),
        Err(Error::ShapeMismatch { name: "A", .. })
    ));
}
