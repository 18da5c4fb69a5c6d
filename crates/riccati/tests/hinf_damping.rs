//! `hinf_norm` and the boundary adversarial cost on lightly damped loops (damping margin
//! `1 - rho` from `1e-3` to `1e-8`) and on loops with tiny or huge norms, against closed forms:
//! `x+ = a x + b d, z = x` has `||G||_inf = b / (1 - a)` (peak at `theta = 0`), and the rotation
//! `x+ = [[p, -q], [q, p]] x + d, z = x` (normal, eigenvalues `r e^{+-j w}`) has `1 / (1 - r)`.

use faer::Mat;
use riccati::{adversarial_cost, hinf_norm, ClosedLoop, Error};

const MARGINS: [f64; 6] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8];

fn lp(a: Mat<f64>, b1: Mat<f64>) -> ClosedLoop {
    let n = a.nrows();
    ClosedLoop {
        b0: Mat::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 }),
        d0: Mat::zeros(n, 1),
        d1: Mat::zeros(n, b1.ncols()),
        c: Mat::identity(n, n),
        a,
        b1,
    }
}

fn scalar(a: f64, b: f64) -> ClosedLoop {
    lp(Mat::from_fn(1, 1, |_, _| a), Mat::from_fn(1, 1, |_, _| b))
}

/// `1 / (1 - r)` for `r = hypot(p, q)` of the stored entries, with `1 - r^2` from exact
/// products (`fma`): rounding `r` itself would err by `eps / (1 - r)` relative.
fn rotation_norm(p: f64, q: f64) -> f64 {
    let (pp, qq) = (p * p, q * q);
    let one_minus_r2 = ((1.0 - pp) - qq) - p.mul_add(p, -pp) - q.mul_add(q, -qq);
    (1.0 + (pp + qq).sqrt()) / one_minus_r2
}

/// Checks the contract of `hinf_norm` against the exact norm: within `rel_tol` (plus the
/// rounding `slack` of one frequency-response evaluation), `upper` above it, and a certified
/// result an upper bound.
fn assert_norm(cl: &ClosedLoop, exact: f64, rel_tol: f64, slack: f64, what: &str) {
    let h = hinf_norm(cl, rel_tol).unwrap_or_else(|e| panic!("{what}: {e}"));
    let err = h.norm / exact - 1.0;
    assert!(err.abs() <= rel_tol + slack, "{what} tol {rel_tol:e}: rel err {err:e}");
    assert!(
        h.lower <= exact * (1.0 + slack),
        "{what}: lower {} exact {exact}",
        h.lower
    );
    assert!(h.upper >= exact, "{what}: upper {} exact {exact}", h.upper);
    assert_eq!((h.bracket.lo, h.bracket.hi), (h.lower, h.upper));
    if h.certified {
        assert!(h.norm == h.upper && h.upper - h.lower <= rel_tol * h.upper, "{what}");
    } else {
        assert_eq!(h.norm, h.lower, "{what}");
    }
}

#[test]
fn scalar_lightly_damped_norm_is_the_closed_form() {
    for m in MARGINS {
        let a = 1.0 - m;
        // 1 - a is exact (Sterbenz), so is the norm up to one rounding.
        let exact = 1.0 / (1.0 - a);
        for tol in [1e-9, 1e-6] {
            assert_norm(
                &scalar(a, 1.0),
                exact,
                tol,
                4.0 * f64::EPSILON,
                &format!("a = 1 - {m:e}"),
            );
        }
    }
}

#[test]
fn resonant_rotation_norm_is_the_closed_form() {
    for m in MARGINS {
        let r = 1.0 - m;
        let (p, q) = (r * 0.7f64.cos(), r * 0.7f64.sin());
        let a = Mat::from_fn(2, 2, |i, j| [[p, -q], [q, p]][i][j]);
        // The response's evaluation at e^{j w} cancels to (1 - r): rounding of n eps / (1 - r).
        let slack = 2.0 * 2.0 * f64::EPSILON / m;
        for tol in [1e-9, 1e-6] {
            assert_norm(
                &lp(a.clone(), Mat::identity(2, 2)),
                rotation_norm(p, q),
                tol,
                slack,
                &format!("r = 1 - {m:e}"),
            );
        }
    }
}

#[test]
fn tiny_and_huge_norms_are_found() {
    // ||G|| = b / (1 - a) = 2 b: far below the old 2^-30 floor and above the old 2^80 cap.
    for b in [1e-120, 1e-60, 1e-12, 1e12, 1e60, 1e120] {
        assert_norm(
            &scalar(0.5, b),
            2.0 * b,
            1e-9,
            4.0 * f64::EPSILON,
            &format!("b = {b:e}"),
        );
    }
}

#[test]
fn a_loop_within_the_game_margin_has_an_attained_norm_and_no_certificate() {
    let a = 1.0 - 1e-8;
    let h = hinf_norm(&scalar(a, 1.0), 1e-9).unwrap();
    assert!(!h.certified && h.upper == f64::INFINITY);
    assert!((h.norm * (1.0 - a) - 1.0).abs() <= 1e-9, "{}", h.norm * (1.0 - a) - 1.0);
    // No soft cost can be certified at any level: a typed error, not a wrong number.
    let err = adversarial_cost(&scalar(a, 1.0), 1e-3, 1e-9).unwrap_err();
    assert!(matches!(err, Error::SearchNotConverged { .. }), "{err:?}");
}

#[test]
fn boundary_adversarial_cost_uses_a_certified_level_above_the_norm() {
    // A budget far above any power the loop admits near its norm: the minimum sits at the
    // smallest certified level, which is above the exact norm.
    let a = 1.0 - 1e-3;
    let exact = 1.0 / (1.0 - a);
    let ac = adversarial_cost(&scalar(a, 1.0), 1e30, 1e-9).unwrap();
    if ac.at_boundary {
        assert!(
            ac.gamma >= exact && ac.gamma <= exact * (1.0 + 1e-7),
            "{}",
            ac.gamma / exact - 1.0
        );
    }
}
