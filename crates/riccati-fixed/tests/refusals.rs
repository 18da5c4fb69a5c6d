//! Data the fixed-size solver once accepted wrongly, found when `riccati::dare` began to answer
//! small sizes with it and the dynamic crate's property tests ran on it: each must now be
//! solved to its closed form or refused with a typed error.

use riccati_fixed::{certify, dare, frobenius_norm, DareOptions, Error, SMatrix};

type M1 = SMatrix<f64, 1, 1>;

/// `Q = 1e-100` beside `R = 1e200`: in units of `R` the weight `Q` is `1e-300`, whose squares
/// underflow; nalgebra's unscaled norm made the relative change of doubling and the residual
/// vanish, and an `X` 6 % off (`1.25e-100`, one doubling step) was returned with residual 0.
/// The equation is `X = q + a^2 X - a^2 X^2 / (X + r)`, so `X = q / (1 - a^2)` to `1e-300`.
#[test]
fn tiny_weights_beside_huge_ones_are_solved_to_the_closed_form() {
    let (a, b, q) = (M1::new(0.5), M1::new(1.0), M1::new(1e-100));
    let sol = dare(&a, &b, &q, &M1::new(1e200), None, &DareOptions::default()).unwrap();
    let closed_form = 1e-100 / 0.75;
    assert!((sol.x[(0, 0)] / closed_form - 1.0).abs() < 1e-12, "{:e}", sol.x[(0, 0)]);
}

/// `Q = 1e-100` beside `R = 1e300`: divided by one unit near `R`, `Q` is below the range of
/// `f64` (it became 0 and `X = 0` was returned with residual 0): refused, naming `Q`.
#[test]
fn weights_lost_to_the_common_unit_are_refused_by_name() {
    let (a, b, q) = (M1::new(0.5), M1::new(1.0), M1::new(1e-100));
    for r in [1e220, 1e300] {
        let err = dare(&a, &b, &q, &M1::new(r), None, &DareOptions::default()).unwrap_err();
        assert!(
            matches!(err, Error::InvalidArgument { name: "Q", .. }),
            "R = {r:e}: {err:?}"
        );
    }
}

#[test]
fn frobenius_norm_survives_underflow_and_overflow() {
    let m = SMatrix::<f64, 2, 2>::new(3e-170, 0.0, 0.0, 4e-170);
    assert!((frobenius_norm(&m) / 5e-170 - 1.0).abs() < 1e-15);
    assert_eq!(
        m.norm(),
        0.0,
        "nalgebra's own norm underflows here (the reason for ours)"
    );
    let m = SMatrix::<f64, 1, 2>::new(3e300, 4e300);
    assert!((frobenius_norm(&m) / 5e300 - 1.0).abs() < 1e-15);
    assert!(frobenius_norm(&SMatrix::<f64, 1, 2>::new(f64::NAN, 1.0)).is_nan());
    assert_eq!(
        frobenius_norm(&SMatrix::<f64, 1, 2>::new(f64::INFINITY, 1.0)),
        f64::INFINITY
    );
    assert_eq!(frobenius_norm(&SMatrix::<f32, 1, 2>::new(3e-30, 4e-30)), 5e-30);
}

/// `A` orthogonal (every eigenvalue on the unit circle) and `Q` of rank about one: two modes
/// unobservable on the circle, so no stabilizing solution exists. Doubling reaches an `X` with
/// residual 1e-16 whose loop `A - BK` has radius `1 - 6e-14` and a Stein certificate with
/// `||P|| = 1.2e13`, a loop that the rounding of its gain moves across the circle (recomputed
/// by LU with partial pivoting in another order: radius `1 + 6e-13`). The certificate's
/// perturbation allowance (`tau = 32 n eps`) refuses it.
#[test]
fn a_loop_within_rounding_of_the_circle_is_refused() {
    let a = SMatrix::<f64, 3, 3>::from_row_slice(&[
        0.8358566756207084,
        0.5149381733079929,
        -0.19021644379633712,
        0.4967220133181499,
        -0.561965592974625,
        0.6614090366768821,
        0.2336896645242599,
        -0.647327853550969,
        -0.7255038185369072,
    ]);
    let b = SMatrix::<f64, 3, 2>::from_row_slice(&[
        -0.8256579436735512,
        1.2604661722546002,
        2.4920750424487115,
        -1.1371016380174779,
        0.8128952828179233,
        -0.38819542512236505,
    ]);
    let q = SMatrix::<f64, 3, 3>::from_row_slice(&[
        0.27212002769431526,
        0.0881409722590667,
        0.003787607729202997,
        0.0881409722590667,
        0.028549280464944846,
        0.001226824172467487,
        0.003787607729202997,
        0.001226824172467487,
        5.271928138429327e-5,
    ]);
    let r = SMatrix::<f64, 2, 2>::new(
        0.18329978298599625,
        0.2436299066660184,
        0.2436299066660184,
        1.7262432149199871,
    );
    let err = dare(&a, &b, &q, &r, None, &DareOptions::default()).unwrap_err();
    assert!(matches!(err, Error::NoStabilizingSolution { .. }), "{err:?}");
    // A normal loop 1e-9 inside the circle keeps its certificate: the allowance is rounding's.
    let (c, s) = ((1.0 - 1e-9) * 0.3f64.cos(), (1.0 - 1e-9) * 0.3f64.sin());
    assert!(certify("M", &SMatrix::<f64, 2, 2>::new(c, -s, s, c)).is_ok());
}
