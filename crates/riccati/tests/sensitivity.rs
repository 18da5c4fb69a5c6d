//! Derivatives of the DARE and the Stein equation (`riccati::sensitivity`) against central
//! finite differences of the forward solves (a method that shares nothing with the adjoint
//! formulas), and reverse mode against forward mode through the Frobenius pairing.

use crate::common;

use common::{randn, rng, spd, with_radius};
use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, MatRef};
use rand_chacha::ChaCha8Rng;
use riccati::sensitivity::{dare_jvp, dare_vjp, dlyap_jvp, dlyap_vjp, DareData, DareTangent};
use riccati::{dare, dlyap, DareOptions, DareSolution, Error};

/// `<U, V> = tr(U'V)`.
fn dot(u: MatRef<'_, f64>, v: MatRef<'_, f64>) -> f64 {
    (0..u.ncols())
        .flat_map(|j| (0..u.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| u[(i, j)] * v[(i, j)])
        .sum()
}

fn sym(m: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

struct Problem {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    s: Mat<f64>,
    opts: DareOptions,
}

impl Problem {
    fn data(&self) -> DareData<'_> {
        DareData {
            a: self.a.as_ref(),
            b: self.b.as_ref(),
            q: self.q.as_ref(),
            r: self.r.as_ref(),
            s: Some(self.s.as_ref()),
        }
    }

    fn solve(&self) -> riccati::Result<DareSolution> {
        dare(
            self.a.as_ref(),
            self.b.as_ref(),
            self.q.as_ref(),
            self.r.as_ref(),
            Some(self.s.as_ref()),
            &self.opts,
        )
    }

    /// The problem moved by `h` along the tangent `t`.
    fn moved(&self, t: &Problem, h: f64) -> Problem {
        Problem {
            a: &self.a + h * &t.a,
            b: &self.b + h * &t.b,
            q: &self.q + h * &t.q,
            r: &self.r + h * &t.r,
            s: &self.s + h * &t.s,
            opts: self.opts,
        }
    }
}

/// A control problem: `Q = M'M + small S` so that `[Q S; S' R]` stays positive definite.
fn lq_problem(rng: &mut ChaCha8Rng, n: usize, m: usize) -> Problem {
    let r = spd(rng, m);
    let s = 0.1 * randn(rng, n, m);
    let q = spd(rng, n) + &s * &r.as_ref().partial_piv_lu().inverse() * s.transpose();
    Problem {
        a: with_radius(rng, n, 1.3),
        b: randn(rng, n, m),
        q,
        r,
        s,
        opts: DareOptions::default(),
    }
}

/// A soft-constrained game `R = diag(-gamma^2, 1)` (the maximizer's inputs come first) with the
/// maximizer entering through `0.3 * randn`, at the first level `gamma^2 = 25 * 4^j` with an admissible saddle point.
fn game_problem(rng: &mut ChaCha8Rng, n: usize) -> Problem {
    let b = common::hcat(&(0.3 * randn(rng, n, 1)), &randn(rng, n, 1));
    let mut p = Problem {
        a: with_radius(rng, n, 0.9),
        b,
        q: spd(rng, n),
        r: Mat::<f64>::identity(2, 2),
        s: Mat::zeros(n, 2),
        opts: DareOptions::game(1),
    };
    let mut level = 25.0;
    loop {
        p.r[(0, 0)] = -level;
        match p.solve() {
            // Below the H-infinity level the saddle point is inadmissible or does not exist.
            Err(_) if level < 1e12 => level *= 4.0,
            _ => return p,
        }
    }
}

/// A tangent of the problem's shapes, symmetric in `Q` and `R`.
fn tangent(rng: &mut ChaCha8Rng, p: &Problem) -> Problem {
    let (n, m) = (p.a.nrows(), p.b.ncols());
    Problem {
        a: randn(rng, n, n),
        b: randn(rng, n, m),
        q: sym(&randn(rng, n, n)),
        r: sym(&randn(rng, m, m)),
        s: randn(rng, n, m),
        opts: p.opts,
    }
}

fn as_tangent(t: &Problem) -> DareTangent<'_> {
    DareTangent {
        a: t.a.as_ref(),
        b: t.b.as_ref(),
        q: t.q.as_ref(),
        r: t.r.as_ref(),
        s: Some(t.s.as_ref()),
    }
}

/// `(X(p + h t) - X(p - h t)) / 2h` and the same for the gain.
fn central_difference(p: &Problem, t: &Problem, h: f64) -> (Mat<f64>, Mat<f64>) {
    let plus = p.moved(t, h).solve().expect("forward solve at p + h t");
    let minus = p.moved(t, -h).solve().expect("forward solve at p - h t");
    ((&plus.x - &minus.x) / (2.0 * h), (&plus.gain - &minus.gain) / (2.0 * h))
}

fn rel_err(got: &Mat<f64>, want: &Mat<f64>) -> f64 {
    (got - want).norm_l2() / want.norm_l2().max(1e-300)
}

/// Forward mode matches central differences to 1e-6 relative; the step is chosen for the
/// difference's own accuracy (truncation ~h^2, rounding ~eps/h) on the problem's scale.
fn check_jvp(p: &Problem, t: &Problem, label: &str) {
    let sol = p.solve().unwrap_or_else(|e| panic!("{label}: forward solve: {e}"));
    let jvp = dare_jvp(p.data(), &sol, &as_tangent(t)).unwrap_or_else(|e| panic!("{label}: jvp: {e}"));
    let (dx, dk) = central_difference(p, t, 1e-5);
    let (ex, ek) = (rel_err(&jvp.x, &dx), rel_err(&jvp.gain, &dk));
    assert!(
        ex < 1e-6 && ek < 1e-6,
        "{label}: dX rel err {ex:.2e}, dK rel err {ek:.2e}"
    );
}

/// `<Xb, dX> + <Kb, dK> = <Ab, dA> + <Bb, dB> + <Qb, dQ> + <Rb, dR> + <Sb, dS>` for the JVP
/// computed independently of the VJP.
fn check_duality(rng: &mut ChaCha8Rng, p: &Problem, t: &Problem, label: &str) {
    let sol = p.solve().expect("forward solve");
    let jvp = dare_jvp(p.data(), &sol, &as_tangent(t)).expect("jvp");
    let (n, m) = (p.a.nrows(), p.b.ncols());
    let (xb, kb) = (randn(rng, n, n), randn(rng, m, n));
    let vjp = dare_vjp(p.data(), &sol, xb.as_ref(), Some(kb.as_ref())).expect("vjp");
    let lhs = dot(xb.as_ref(), jvp.x.as_ref()) + dot(kb.as_ref(), jvp.gain.as_ref());
    let rhs = dot(vjp.a.as_ref(), t.a.as_ref())
        + dot(vjp.b.as_ref(), t.b.as_ref())
        + dot(vjp.q.as_ref(), t.q.as_ref())
        + dot(vjp.r.as_ref(), t.r.as_ref())
        + dot(vjp.s.as_ref(), t.s.as_ref());
    let scale = lhs.abs().max(rhs.abs()).max(1e-300);
    assert!(
        (lhs - rhs).abs() / scale < 1e-9,
        "{label}: <Xb,dX>+<Kb,dK> = {lhs} but <data_bar, t> = {rhs}"
    );
}

#[test]
fn dare_jvp_matches_central_differences_on_random_lq_problems() {
    let mut rng = rng(11);
    for trial in 0..100 {
        let (n, m) = (1 + trial % 6, 1 + trial % 3);
        let p = lq_problem(&mut rng, n, m);
        let t = tangent(&mut rng, &p);
        check_jvp(&p, &t, &format!("lq trial {trial} (n={n}, m={m})"));
    }
}

#[test]
fn dare_vjp_is_the_transpose_of_the_jvp_on_random_lq_problems() {
    let mut rng = rng(12);
    for trial in 0..100 {
        let (n, m) = (1 + trial % 6, 1 + trial % 3);
        let p = lq_problem(&mut rng, n, m);
        let t = tangent(&mut rng, &p);
        check_duality(&mut rng, &p, &t, &format!("lq trial {trial} (n={n}, m={m})"));
    }
}

#[test]
fn dare_derivatives_hold_for_indefinite_r_games() {
    let mut rng = rng(13);
    for trial in 0..40 {
        let n = 2 + trial % 4;
        let p = game_problem(&mut rng, n);
        let mut t = tangent(&mut rng, &p);
        t.s = Mat::zeros(n, 2);
        check_jvp(&p, &t, &format!("game trial {trial} (n={n})"));
        check_duality(&mut rng, &p, &t, &format!("game trial {trial} (n={n})"));
    }
}

#[test]
fn dlyap_derivatives_match_central_differences() {
    let mut rng = rng(14);
    for trial in 0..100 {
        let n = 1 + trial % 7;
        let a = with_radius(&mut rng, n, 0.95);
        let w = spd(&mut rng, n);
        let (da, dw) = (randn(&mut rng, n, n), sym(&randn(&mut rng, n, n)));
        let sol = dlyap(a.as_ref(), w.as_ref()).expect("dlyap");
        let jvp = dlyap_jvp(a.as_ref(), &sol, da.as_ref(), dw.as_ref()).expect("jvp");
        let h = 1e-6;
        let plus = dlyap((&a + h * &da).as_ref(), (&w + h * &dw).as_ref()).expect("dlyap +h");
        let minus = dlyap((&a - h * &da).as_ref(), (&w - h * &dw).as_ref()).expect("dlyap -h");
        let fd = (&plus.x - &minus.x) / (2.0 * h);
        let e = rel_err(&jvp.x, &fd);
        assert!(e < 1e-6, "trial {trial}: dX rel err {e:.2e}");
        let xb = randn(&mut rng, n, n);
        let (ab, wb) = dlyap_vjp(a.as_ref(), &sol, xb.as_ref()).expect("vjp");
        let lhs = dot(xb.as_ref(), jvp.x.as_ref());
        let rhs = dot(ab.as_ref(), da.as_ref()) + dot(wb.as_ref(), dw.as_ref());
        assert!(
            (lhs - rhs).abs() <= 1e-9 * lhs.abs().max(rhs.abs()),
            "trial {trial}: {lhs} vs {rhs}"
        );
    }
}

#[test]
fn bad_tangents_and_cotangents_are_typed_errors_naming_the_argument() {
    let mut rng = rng(15);
    let p = lq_problem(&mut rng, 3, 2);
    let sol = p.solve().expect("forward solve");
    let mut t = tangent(&mut rng, &p);
    t.b = Mat::zeros(3, 1);
    let err = dare_jvp(p.data(), &sol, &as_tangent(&t)).unwrap_err();
    assert!(matches!(err, Error::ShapeMismatch { name: "dB", .. }), "{err}");
    let mut t = tangent(&mut rng, &p);
    t.q[(0, 1)] = f64::NAN;
    let err = dare_jvp(p.data(), &sol, &as_tangent(&t)).unwrap_err();
    assert!(matches!(err, Error::NotFinite { name: "dQ", .. }), "{err}");
    let err = dare_vjp(p.data(), &sol, Mat::<f64>::zeros(2, 2).as_ref(), None).unwrap_err();
    assert!(matches!(err, Error::ShapeMismatch { name: "x_bar", .. }), "{err}");
    let err = dare_vjp(
        p.data(),
        &sol,
        Mat::<f64>::zeros(3, 3).as_ref(),
        Some(Mat::<f64>::zeros(3, 3).as_ref()),
    )
    .unwrap_err();
    assert!(matches!(err, Error::ShapeMismatch { name: "gain_bar", .. }), "{err}");
}
