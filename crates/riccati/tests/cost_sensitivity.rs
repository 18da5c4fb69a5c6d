//! Derivatives of the closed loop, the costs and Lemma 1 (`riccati::sensitivity`): forward mode
//! against central differences of the forward evaluations, reverse mode against forward mode
//! through the Frobenius pairing, and the typed refusals. (The Python suite checks every
//! function on 100 seeded problems; these are the core's own, on fewer.)

use crate::common;

use common::{randn, rng, spectral_radius, with_radius};
use faer::{mat, Mat, Scale};
use rand_chacha::ChaCha8Rng;
use riccati::sensitivity::{
    adversarial_cost_vjp, closed_loop_jvp, closed_loop_vjp, lemma1_jvp, lemma1_vjp, nominal_cost_jvp, nominal_cost_vjp,
    soft_cost_jvp, soft_cost_vjp, ControllerDual, PlantDual,
};
use riccati::{closed_loop, eval, hinf_norm, lemma1, nominal_cost, soft_cost, Controller, Error, Plant};

fn plant_of(m: &[Mat<f64>; 9]) -> Plant {
    Plant::new(
        m[0].as_ref(),
        m[1].as_ref(),
        m[2].as_ref(),
        m[3].as_ref(),
        m[4].as_ref(),
        m[5].as_ref(),
        m[6].as_ref(),
        m[7].as_ref(),
        m[8].as_ref(),
    )
    .unwrap()
}

fn matrices(p: &Plant) -> [Mat<f64>; 9] {
    [&p.a, &p.b0, &p.b1, &p.b2, &p.c1, &p.d12, &p.c2, &p.d20, &p.d21].map(|m| m.clone())
}

/// An output-feedback plant and a dynamic controller whose loop has radius below 0.9.
fn random_loop(seed: u64) -> (Plant, Controller) {
    let mut r = rng(seed);
    let (nx, nu, ny, nw, nd, nz, nk) = (3, 1, 2, 2, 1, 2, 2);
    loop {
        let p = plant_of(&[
            with_radius(&mut r, nx, 0.8),
            randn(&mut r, nx, nw),
            randn(&mut r, nx, nd),
            randn(&mut r, nx, nu),
            randn(&mut r, nz, nx),
            randn(&mut r, nz, nu),
            randn(&mut r, ny, nx),
            randn(&mut r, ny, nw) * Scale(0.5),
            randn(&mut r, ny, nd) * Scale(0.5),
        ]);
        let k = Controller::new(
            with_radius(&mut r, nk, 0.5).as_ref(),
            (randn(&mut r, nk, ny) * Scale(0.3)).as_ref(),
            (randn(&mut r, nu, nk) * Scale(0.3)).as_ref(),
            (randn(&mut r, nu, ny) * Scale(0.3)).as_ref(),
        )
        .unwrap();
        if spectral_radius(&closed_loop(&p, &k).unwrap().a) < 0.9 {
            return (p, k);
        }
    }
}

fn random_dual(r: &mut ChaCha8Rng, p: &Plant) -> PlantDual {
    let m = matrices(p).map(|m| randn(r, m.nrows(), m.ncols()));
    let [a, b0, b1, b2, c1, d12, c2, d20, d21] = m;
    PlantDual {
        a,
        b0,
        b1,
        b2,
        c1,
        d12,
        c2,
        d20,
        d21,
    }
}

fn random_controller_dual(r: &mut ChaCha8Rng, k: &Controller) -> ControllerDual {
    ControllerDual {
        ak: randn(r, k.ak.nrows(), k.ak.ncols()),
        bk: randn(r, k.bk.nrows(), k.bk.ncols()),
        ck: randn(r, k.ck.nrows(), k.ck.ncols()),
        dk: randn(r, k.dk.nrows(), k.dk.ncols()),
    }
}

fn moved_plant(p: &Plant, dp: &PlantDual, h: f64) -> Plant {
    let mut m = matrices(p);
    for (mi, di) in m.iter_mut().zip(dp.fields()) {
        *mi += Scale(h) * di;
    }
    plant_of(&m)
}

fn moved(p: &Plant, k: &Controller, dp: &PlantDual, dk: &ControllerDual, h: f64) -> (Plant, Controller) {
    let c = |x: &Mat<f64>, d: &Mat<f64>| x + Scale(h) * d;
    let k = Controller::new(
        c(&k.ak, &dk.ak).as_ref(),
        c(&k.bk, &dk.bk).as_ref(),
        c(&k.ck, &dk.ck).as_ref(),
        c(&k.dk, &dk.dk).as_ref(),
    )
    .unwrap();
    (moved_plant(p, dp, h), k)
}

/// `|fd - d| <= 1e-6 * scale`.
fn assert_close(fd: f64, d: f64, scale: f64, what: &str) {
    assert!(
        (fd - d).abs() <= 1e-6 * scale,
        "{what}: fd {fd} vs {d} (scale {scale:.3e})"
    );
}

fn norm(p: &PlantDual) -> f64 {
    p.dot(p).sqrt()
}

fn cnorm(k: &ControllerDual) -> f64 {
    k.dot(k).sqrt()
}

#[test]
fn closed_loop_reverse_mode_is_the_transpose_of_forward_mode() {
    for seed in 0..20 {
        let (p, k) = random_loop(seed);
        let mut r = rng(100 + seed);
        let (dp, dk) = (random_dual(&mut r, &p), random_controller_dual(&mut r, &k));
        let dcl = closed_loop_jvp(&p, &k, &dp, &dk).unwrap();
        // A cotangent of the loop: the tangent of another random direction.
        let bar = closed_loop_jvp(&p, &k, &random_dual(&mut r, &p), &random_controller_dual(&mut r, &k)).unwrap();
        let (pb, kb) = closed_loop_vjp(&p, &k, &bar).unwrap();
        let lhs = riccati::sensitivity::duals::closed_loop_dot(&bar, &dcl);
        let rhs = pb.dot(&dp) + kb.dot(&dk);
        assert!(
            (lhs - rhs).abs() <= 1e-12 * (lhs.abs() + 1.0),
            "seed {seed}: {lhs} vs {rhs}"
        );
    }
}

#[test]
fn nominal_and_soft_costs_match_central_differences() {
    for seed in 0..20 {
        let (p, k) = random_loop(seed);
        let mut r = rng(200 + seed);
        let (dp, dk) = (random_dual(&mut r, &p), random_controller_dual(&mut r, &k));
        let t = (norm(&dp).powi(2) + cnorm(&dk).powi(2)).sqrt();
        let h = 1e-6;
        let (pp, kp) = moved(&p, &k, &dp, &dk, h);
        let (pm, km) = moved(&p, &k, &dp, &dk, -h);
        let nc = |p: &Plant, k: &Controller| nominal_cost(&closed_loop(p, k).unwrap()).unwrap();
        let d = nominal_cost_jvp(&p, &k, &dp, &dk).unwrap().derivative;
        let g = nominal_cost_vjp(&p, &k, 1.0).unwrap();
        let scale = (norm(&g.plant).powi(2) + cnorm(&g.controller).powi(2)).sqrt() * t;
        assert_close((nc(&pp, &kp) - nc(&pm, &km)) / (2.0 * h), d, scale, "NC");
        assert_close(g.plant.dot(&dp) + g.controller.dot(&dk), d, 1e-4 * scale, "NC pairing");

        let gamma = 1.3 * hinf_norm(&closed_loop(&p, &k).unwrap(), 1e-10).unwrap().norm;
        let soft = |p: &Plant, k: &Controller| soft_cost(&closed_loop(p, k).unwrap(), gamma).unwrap();
        let j = soft_cost_jvp(&p, &k, gamma, &dp, &dk, 0.0).unwrap();
        let (sp, sm) = (soft(&pp, &kp), soft(&pm, &km));
        for (bar, fd, d) in [
            ((1.0, 0.0), (sp.cost - sm.cost) / (2.0 * h), j.dcost),
            ((0.0, 1.0), (sp.power - sm.power) / (2.0 * h), j.dpower),
        ] {
            let g = soft_cost_vjp(&p, &k, gamma, bar.0, bar.1).unwrap();
            let scale = (norm(&g.plant).powi(2) + cnorm(&g.controller).powi(2)).sqrt() * t;
            assert_close(fd, d, scale, "soft");
            assert_close(
                g.plant.dot(&dp) + g.controller.dot(&dk),
                d,
                1e-4 * scale,
                "soft pairing",
            );
        }
    }
}

#[test]
fn soft_cost_slope_in_gamma_is_minus_two_gamma_power() {
    // J is convex in gamma^2 with dJ/d(gamma^2) = -power: a closed form for the level's cotangent.
    for seed in 0..10 {
        let (p, k) = random_loop(seed);
        let gamma = 1.5 * hinf_norm(&closed_loop(&p, &k).unwrap(), 1e-10).unwrap().norm;
        let g = soft_cost_vjp(&p, &k, gamma, 1.0, 0.0).unwrap();
        assert!((g.gamma + 2.0 * gamma * g.power).abs() <= 1e-9 * g.power, "seed {seed}");
    }
}

#[test]
fn lemma1_reverse_mode_is_the_transpose_of_forward_mode() {
    for seed in 0..20 {
        let mut r = rng(300 + seed);
        let (nx, nu) = (3, 1);
        let cq = randn(&mut r, nx, nx);
        let mut c1 = Mat::zeros(nx + nu, nx);
        c1.as_mut().subrows_mut(0, nx).copy_from(&cq);
        let mut d12 = Mat::zeros(nx + nu, nu);
        d12[(nx, 0)] = 1.0;
        let p = plant_of(&[
            with_radius(&mut r, nx, 1.2),
            randn(&mut r, nx, 2),
            randn(&mut r, nx, 1) * Scale(0.5),
            randn(&mut r, nx, nu),
            c1,
            d12,
            Mat::identity(nx, nx),
            Mat::zeros(nx, 2),
            Mat::zeros(nx, 1),
        ]);
        let gamma = 1.5 * riccati::gamma_min_state_feedback(&p, 1e-10).unwrap().gamma;
        let dp = random_dual(&mut r, &p);
        let dg = randn(&mut r, 1, 1)[(0, 0)];
        let j = lemma1_jvp(&p, gamma, &dp, dg).unwrap();
        let (fb, eb) = (randn(&mut r, nu, nx), randn(&mut r, 1, nx));
        let v = lemma1_vjp(&p, gamma, Some(fb.as_ref()), Some(eb.as_ref()), 1.0).unwrap();
        let lhs = riccati::sensitivity::duals::frobenius(fb.as_ref(), j.f.as_ref())
            + riccati::sensitivity::duals::frobenius(eb.as_ref(), j.e.as_ref())
            + j.cost;
        let rhs = v.plant.dot(&dp) + v.gamma * dg;
        assert!(
            (lhs - rhs).abs() <= 1e-9 * (lhs.abs() + rhs.abs() + 1.0),
            "seed {seed}: {lhs} vs {rhs}"
        );
        assert_eq!(j.lemma1.f, lemma1(&p, gamma).unwrap().f);
    }
}

#[test]
fn adversarial_cost_at_the_boundary_or_zero_budget_is_not_differentiable() {
    // z = d through a static feedthrough only: the adversary's power stays 0 down to gamma = 1.
    let one = mat![[1.0]];
    let zero = mat![[0.0]];
    let p = plant_of(&[
        mat![[0.5]],
        one.clone(),
        zero.clone(),
        zero.clone(),
        zero.clone(),
        one.clone(),
        zero.clone(),
        zero,
        one.clone(),
    ]);
    let k = Controller::static_gain(one.as_ref()).unwrap();
    let cl = closed_loop(&p, &k).unwrap();
    assert!(eval::adversarial_cost(&cl, 0.1, 1e-12).unwrap().at_boundary);
    let e = adversarial_cost_vjp(&p, &k, 0.1, 1e-12, 1.0).unwrap_err();
    assert!(matches!(e, Error::NotDifferentiable { .. }), "{e}");
    let (q, kq) = random_loop(1);
    let e = adversarial_cost_vjp(&q, &kq, 0.0, 1e-12, 1.0).unwrap_err();
    assert!(
        matches!(e, Error::NotDifferentiable { ref reason, .. } if reason.contains("eps = 0")),
        "{e}"
    );
}

#[test]
fn an_unstable_loop_is_refused() {
    let (p, _) = random_loop(2);
    let k = Controller::static_gain(Mat::<f64>::zeros(1, 2).as_ref()).unwrap();
    let mut unstable = p.clone();
    unstable.a = &p.a * Scale(1.5 / spectral_radius(&p.a));
    let e = nominal_cost_vjp(&unstable, &k, 1.0).unwrap_err();
    assert!(matches!(e, Error::NotStable { .. }), "{e}");
}

#[test]
fn robust_design_reverse_mode_is_the_transpose_of_forward_mode_and_matches_differences() {
    use riccati::sensitivity::robust_level_gradient;
    let p = common::integrator_sf(0.5);
    let eps = 0.05;
    let g = robust_level_gradient(&p, eps, 1e-13).unwrap();
    let mut r = rng(400);
    let mut dp = random_dual(&mut r, &p);
    // Keep the plant state feedback with C1'D12 = 0: move A, B0, B1, B2 only.
    for m in [&mut dp.c1, &mut dp.d12, &mut dp.c2, &mut dp.d20, &mut dp.d21] {
        *m = Mat::zeros(m.nrows(), m.ncols());
    }
    let (deps, fb) = (0.3 * eps, randn(&mut r, 1, 2));
    let (dgamma, df) = g.design_jvp(&p, &dp, deps).unwrap();
    let (pb, eb) = g.design_vjp(&p, 1.0, Some(fb.as_ref())).unwrap();
    let lhs = dgamma + riccati::sensitivity::duals::frobenius(fb.as_ref(), df.as_ref());
    let rhs = pb.dot(&dp) + eb * deps;
    assert!((lhs - rhs).abs() <= 1e-9 * lhs.abs(), "{lhs} vs {rhs}");
    let level = |h: f64| {
        riccati::robust_controller(&moved_plant(&p, &dp, h), eps + h * deps, 1e-13)
            .unwrap()
            .gamma
    };
    let h = 1e-5;
    let fd = (level(h) - level(-h)) / (2.0 * h);
    let (grad, grad_eps) = g.vjp(1.0).unwrap();
    let scale = (grad.dot(&grad) + grad_eps * grad_eps).sqrt() * (dp.dot(&dp) + deps * deps).sqrt();
    assert_close(fd, dgamma, scale, "gamma*");
}
