//! Discrete H-infinity synthesis: agreement with the documented SLICOT SB10DD example, closed-loop
//! norms checked on a frequency grid computed here, refusal below the optimal level, and the
//! gamma-iteration's bracket.

use crate::common;

use common::{randn, rng, with_radius};
use faer::prelude::Solve;
use faer::{c64, Mat, MatRef};
use riccati::{
    closed_loop, hinf_closed_loop, hinf_controller, hinf_norm, hinf_synthesis, ClosedLoop, Controller, Disturbance,
    Error, GeneralizedPlant, Plant,
};

fn from_rows(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn block(m: &Mat<f64>, r0: usize, c0: usize, nr: usize, nc: usize) -> Mat<f64> {
    m.as_ref().submatrix(r0, c0, nr, nc).to_owned()
}

/// The data of SLICOT's SB10DD example (`examples/data/SB10DD.dat`): n = 6, m = 5, np = 5,
/// ncon = 2, nmeas = 2, gamma = 111.294.
fn sb10dd_plant() -> GeneralizedPlant {
    let a = from_rows(&[
        &[-0.7, 0.0, 0.3, 0.0, -0.5, -0.1],
        &[-0.6, 0.2, -0.4, -0.3, 0.0, 0.0],
        &[-0.5, 0.7, -0.1, 0.0, 0.0, -0.8],
        &[-0.7, 0.0, 0.0, -0.5, -1.0, 0.0],
        &[0.0, 0.3, 0.6, -0.9, 0.1, -0.4],
        &[0.5, -0.8, 0.0, 0.0, 0.2, -0.9],
    ]);
    let b = from_rows(&[
        &[-1.0, -2.0, -2.0, 1.0, 0.0],
        &[1.0, 0.0, 1.0, -2.0, 1.0],
        &[-3.0, -4.0, 0.0, 2.0, -2.0],
        &[1.0, -2.0, 1.0, 0.0, -1.0],
        &[0.0, 1.0, -2.0, 0.0, 3.0],
        &[1.0, 0.0, 3.0, -1.0, -2.0],
    ]);
    let c = from_rows(&[
        &[1.0, -1.0, 2.0, -2.0, 0.0, -3.0],
        &[-3.0, 0.0, 1.0, -1.0, 1.0, 0.0],
        &[0.0, 2.0, 0.0, -4.0, 0.0, -2.0],
        &[1.0, -3.0, 0.0, 0.0, 3.0, 1.0],
        &[0.0, 1.0, -2.0, 1.0, 0.0, -2.0],
    ]);
    let d = from_rows(&[
        &[1.0, -1.0, -2.0, 0.0, 0.0],
        &[0.0, 1.0, 0.0, 1.0, 0.0],
        &[2.0, -1.0, -3.0, 0.0, 1.0],
        &[0.0, 1.0, 0.0, 1.0, -1.0],
        &[0.0, 0.0, 1.0, 2.0, 1.0],
    ]);
    GeneralizedPlant::new(
        a.as_ref(),
        block(&b, 0, 0, 6, 3).as_ref(),
        block(&b, 0, 3, 6, 2).as_ref(),
        block(&c, 0, 0, 3, 6).as_ref(),
        block(&c, 3, 0, 2, 6).as_ref(),
        block(&d, 0, 0, 3, 3).as_ref(),
        block(&d, 0, 3, 3, 2).as_ref(),
        block(&d, 3, 0, 2, 3).as_ref(),
        block(&d, 3, 3, 2, 2).as_ref(),
    )
    .unwrap()
}

/// The controller SB10DD prints (`examples/results/SB10DD.res`), four decimals.
fn sb10dd_documented_controller() -> Controller {
    let ak = from_rows(&[
        &[-18.0030, 52.0376, 26.0831, -0.4271, -40.9022, 18.0857],
        &[18.8203, -57.6244, -29.0938, 0.5870, 45.3309, -19.8644],
        &[-26.5994, 77.9693, 39.0368, -1.4020, -60.1129, 26.6910],
        &[-21.4163, 62.1719, 30.7507, -0.9201, -48.6221, 21.8351],
        &[-0.8911, 4.2787, 2.3286, -0.2424, -3.0376, 1.2169],
        &[-5.3286, 16.1955, 8.4824, -0.2489, -12.2348, 5.1590],
    ]);
    let bk = from_rows(&[
        &[16.9788, 14.1648],
        &[-18.9215, -15.6726],
        &[25.2046, 21.2848],
        &[20.1122, 16.8322],
        &[1.4104, 1.2040],
        &[5.3181, 4.5149],
    ]);
    let ck = from_rows(&[
        &[-9.1941, 27.5165, 13.7364, -0.3639, -21.5983, 9.6025],
        &[3.6490, -10.6194, -5.2772, 0.2432, 8.1108, -3.6293],
    ]);
    let dk = from_rows(&[&[9.0317, 7.5348], &[-3.4006, -2.8219]]);
    Controller::new(ak.as_ref(), bk.as_ref(), ck.as_ref(), dk.as_ref()).unwrap()
}

const SB10DD_GAMMA: f64 = 111.294;

fn round4(m: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| (m[(i, j)] * 1e4).round() / 1e4)
}

/// `sigma_max(C (zI - A)^-1 B + D)` at `z = e^{j theta}`, in complex arithmetic.
fn gain_at(cl: &ClosedLoop, theta: f64) -> f64 {
    let n = cl.a.nrows();
    let z = c64::new(theta.cos(), theta.sin());
    let cplx = |m: MatRef<'_, f64>| Mat::<c64>::from_fn(m.nrows(), m.ncols(), |i, j| c64::new(m[(i, j)], 0.0));
    let resolvent = Mat::<c64>::from_fn(n, n, |i, j| if i == j { z } else { c64::new(0.0, 0.0) }) - cplx(cl.a.as_ref());
    let x = resolvent.partial_piv_lu().solve(cplx(cl.b1.as_ref()));
    let g = cplx(cl.c.as_ref()) * x + cplx(cl.d1.as_ref());
    g.singular_values().unwrap().into_iter().fold(0.0, f64::max)
}

/// A lower bound on `||G||_inf` from a uniform grid on `[0, pi]` refined by golden-section search
/// around the best point.
fn grid_norm(cl: &ClosedLoop) -> f64 {
    let n = 2000;
    let h = std::f64::consts::PI / f64::from(n);
    let (mut best_t, mut best) = (0.0, 0.0);
    for k in 0..=n {
        let t = f64::from(k) * h;
        let g = gain_at(cl, t);
        if g > best {
            (best_t, best) = (t, g);
        }
    }
    let (mut lo, mut hi) = ((best_t - h).max(0.0), (best_t + h).min(std::f64::consts::PI));
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (t1, t2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
        if gain_at(cl, t1) > gain_at(cl, t2) {
            hi = t2;
        } else {
            lo = t1;
        }
    }
    best.max(gain_at(cl, 0.5 * (lo + hi)))
}

fn max_abs_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).norm_max()
}

#[test]
fn sb10dd_example_reproduces_the_documented_controller() {
    let plant = sb10dd_plant();
    let ours = hinf_controller(&plant, SB10DD_GAMMA).unwrap();
    let doc = sb10dd_documented_controller();
    // Same realization as SB10DD: every entry agrees within half a unit of the printed fourth
    // decimal.
    let k = &ours.controller;
    for (name, a, b) in [
        ("Ak", &k.ak, &doc.ak),
        ("Bk", &k.bk, &doc.bk),
        ("Ck", &k.ck, &doc.ck),
        ("Dk", &k.dk, &doc.dk),
    ] {
        let diff = max_abs_diff(a, b);
        assert!(diff <= 5e-5, "{name}: max |ours - documented| = {diff:.3e}");
    }
    // The documented gamma is within 1e-4 of the optimum: our central controller's closed-loop
    // norm sits just below it.
    let rel = (SB10DD_GAMMA - ours.closed_loop_norm) / SB10DD_GAMMA;
    assert!(
        (0.0..1e-4).contains(&rel),
        "norm {} vs gamma {SB10DD_GAMMA}",
        ours.closed_loop_norm
    );
    let grid = grid_norm(&hinf_closed_loop(&plant, k).unwrap());
    assert!(grid <= ours.closed_loop_norm * (1.0 + 1e-9) && grid >= ours.closed_loop_norm * (1.0 - 1e-6));
}

#[test]
fn sb10dd_documented_controller_norm_is_that_of_the_rounded_central_controller() {
    // Near the optimal level the closed loop is sensitive to the controller's last digits: the
    // documented four-decimal matrices give a larger norm than the exact central controller.
    // Rounding ours to the same four decimals must give the documented controller's norm.
    let plant = sb10dd_plant();
    let doc = sb10dd_documented_controller();
    let cl_doc = hinf_closed_loop(&plant, &doc).unwrap();
    let norm_doc = hinf_norm(&cl_doc, 1e-10).unwrap().norm;
    let grid_doc = grid_norm(&cl_doc);
    assert!(
        (grid_doc - norm_doc).abs() <= 1e-6 * norm_doc,
        "grid {grid_doc} vs BRL {norm_doc}"
    );
    let k = hinf_controller(&plant, SB10DD_GAMMA).unwrap().controller;
    let rounded = Controller::new(
        round4(&k.ak).as_ref(),
        round4(&k.bk).as_ref(),
        round4(&k.ck).as_ref(),
        round4(&k.dk).as_ref(),
    )
    .unwrap();
    let norm_rounded = hinf_norm(&hinf_closed_loop(&plant, &rounded).unwrap(), 1e-10)
        .unwrap()
        .norm;
    assert!(
        (norm_rounded - norm_doc).abs() <= 1e-4 * norm_doc,
        "rounded central {norm_rounded} vs documented {norm_doc}"
    );
}

#[test]
fn sb10dd_example_optimum_and_refusal_below_it() {
    let plant = sb10dd_plant();
    let rel_tol = 1e-6;
    let syn = hinf_synthesis(&plant, rel_tol).unwrap();
    let (lo, hi) = (syn.bracket.lo, syn.bracket.hi);
    assert!(hi - lo <= rel_tol * hi && syn.gamma == hi);
    // The documented level is admissible and within 1e-4 of the optimum.
    assert!(
        hi <= SB10DD_GAMMA && (SB10DD_GAMMA - hi) / hi < 1e-4,
        "gamma_opt ~ {hi}"
    );
    // Below the bracket no central controller exists; the error is typed.
    match hinf_controller(&plant, lo) {
        Err(Error::NoStabilizingSolution { .. } | Error::NotAdmissible { .. } | Error::NoAdmissibleGain { .. }) => {}
        other => panic!("gamma = {lo} below the optimum accepted: {other:?}"),
    }
    // No controller does better than an infeasible level; the returned one is below gamma.
    let norm = syn.design.closed_loop_norm;
    assert!(
        norm >= lo * (1.0 - 1e-9) && norm <= hi,
        "norm {norm} outside [{lo}, {hi}]"
    );
}

/// A random standard-form plant with general D11 and D22 and an unstable A.
fn random_plant(seed: u64) -> GeneralizedPlant {
    let mut r = rng(seed);
    let (nx, nw, nu, nz, ny) = (4, 3, 2, 3, 2);
    let a = with_radius(&mut r, nx, 1.15);
    let m = |r: &mut _, i, j| randn(r, i, j);
    GeneralizedPlant::new(
        a.as_ref(),
        m(&mut r, nx, nw).as_ref(),
        m(&mut r, nx, nu).as_ref(),
        m(&mut r, nz, nx).as_ref(),
        m(&mut r, ny, nx).as_ref(),
        (m(&mut r, nz, nw) * faer::Scale(0.3)).as_ref(),
        m(&mut r, nz, nu).as_ref(),
        m(&mut r, ny, nw).as_ref(),
        (m(&mut r, ny, nu) * faer::Scale(0.3)).as_ref(),
    )
    .unwrap()
}

#[test]
fn random_plants_closed_loop_norm_below_gamma_on_an_independent_grid() {
    for seed in 0..6 {
        let plant = random_plant(seed);
        let syn = hinf_synthesis(&plant, 1e-4).unwrap();
        for factor in [1.0, 1.05, 2.0] {
            let gamma = syn.gamma * factor;
            let d = hinf_controller(&plant, gamma).unwrap();
            let cl = hinf_closed_loop(&plant, &d.controller).unwrap();
            let grid = grid_norm(&cl);
            assert!(common::spectral_radius(&cl.a) < 1.0);
            assert!(grid < gamma, "seed {seed}: grid norm {grid} >= gamma {gamma}");
            assert!(
                grid <= d.closed_loop_norm * (1.0 + 1e-9) && grid >= d.closed_loop_norm * (1.0 - 1e-4),
                "seed {seed}: grid {grid} vs BRL {}",
                d.closed_loop_norm
            );
        }
        assert!(hinf_controller(&plant, syn.bracket.lo).is_err(), "seed {seed}");
    }
}

#[test]
fn plant_conversion_uses_the_adversary_channel() {
    let mut r = rng(11);
    let (nx, nw, nd, nu, ny) = (3, 2, 2, 1, 2);
    let a = with_radius(&mut r, nx, 1.05);
    let c1 = Mat::from_fn(nx + nu, nx, |i, j| if i == j { 1.0 } else { 0.0 });
    let d12 = Mat::from_fn(nx + nu, nu, |i, j| if i == nx + j { 1.0 } else { 0.0 });
    let plant = Plant::new(
        a.as_ref(),
        randn(&mut r, nx, nw).as_ref(),
        randn(&mut r, nx, nd).as_ref(),
        randn(&mut r, nx, nu).as_ref(),
        c1.as_ref(),
        d12.as_ref(),
        randn(&mut r, ny, nx).as_ref(),
        randn(&mut r, ny, nw).as_ref(),
        randn(&mut r, ny, nd).as_ref(),
    )
    .unwrap();
    let g = GeneralizedPlant::from_plant(&plant, Disturbance::Adversary).unwrap();
    let syn = hinf_synthesis(&g, 1e-6).unwrap();
    // The crate's own closed loop of the Plant measures the same norm from d to z.
    let via_plant = hinf_norm(&closed_loop(&plant, &syn.design.controller).unwrap(), 1e-9).unwrap();
    let rel = (via_plant.norm - syn.design.closed_loop_norm).abs() / via_plant.norm;
    assert!(rel < 1e-8, "{} vs {}", via_plant.norm, syn.design.closed_loop_norm);
    // Stacking [w d] can only make the problem harder.
    let both = GeneralizedPlant::from_plant(&plant, Disturbance::NoiseAndAdversary).unwrap();
    assert_eq!(both.nw(), nw + nd);
    let syn_both = hinf_synthesis(&both, 1e-6).unwrap();
    assert!(syn_both.gamma >= syn.gamma * (1.0 - 1e-5));
}

#[test]
fn rank_and_shape_conditions_are_typed_errors() {
    let p = random_plant(3);
    let d12 = Mat::<f64>::zeros(3, 2);
    let err = GeneralizedPlant::new(
        p.a.as_ref(),
        p.b1.as_ref(),
        p.b2.as_ref(),
        p.c1.as_ref(),
        p.c2.as_ref(),
        p.d11.as_ref(),
        d12.as_ref(),
        p.d21.as_ref(),
        p.d22.as_ref(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::InvalidArgument { name: "D12", .. }), "{err}");
    // D21 of rank one (two equal rows).
    let d21 = Mat::from_fn(2, 3, |_, j| p.d21[(0, j)]);
    let err = GeneralizedPlant::new(
        p.a.as_ref(),
        p.b1.as_ref(),
        p.b2.as_ref(),
        p.c1.as_ref(),
        p.c2.as_ref(),
        p.d11.as_ref(),
        p.d12.as_ref(),
        d21.as_ref(),
        p.d22.as_ref(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::InvalidArgument { name: "D21", .. }), "{err}");
    let err = GeneralizedPlant::new(
        p.a.as_ref(),
        p.b1.as_ref(),
        p.b2.as_ref(),
        p.c1.as_ref(),
        p.c2.as_ref(),
        p.d11.as_ref(),
        p.d12.as_ref(),
        p.d21.as_ref(),
        Mat::<f64>::zeros(2, 3).as_ref(),
    )
    .unwrap_err();
    assert!(matches!(err, Error::ShapeMismatch { name: "D22", .. }), "{err}");
    assert!(matches!(
        hinf_controller(&p, -1.0),
        Err(Error::InvalidArgument { name: "gamma", .. })
    ));
    assert!(matches!(
        hinf_synthesis(&p, 0.0),
        Err(Error::InvalidArgument { name: "rel_tol", .. })
    ));
}
