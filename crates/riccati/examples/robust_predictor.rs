//! The robust state predictor against the Kalman predictor on a simulated trajectory.
//!
//! Plant (the paper's integrator, state prediction): `x+ = A x + B0 w + B1 d`,
//! `y = C2 x + D20 w + D21 d` with `A = [1 0.5; 0 1]`, `C2 = [1 0]`, noise `w ~ N(0, I3)` and an
//! adversary `d` entering like the noise. A predictor `xhat+ = A xhat - L (y - C2 xhat)` has the
//! error loop `e+ = (A + L C2) e + (B0 + L D20) w + (B1 + L D21) d`.
//!
//! Each predictor is run twice over the same seeded noise sequence: without adversary, and
//! against the worst-case causal adversary of power `eps` for that predictor,
//! `d_t = Kx e_t + Kw w_t` (the maximizer of the soft cost at the level where its power is
//! `eps`). The printed error energies are `1/T sum |x_t - xhat_t|^2`, estimates of `NC` and
//! `AC_eps`.
//!
//! `cargo run --release -p riccati --example robust_predictor`

use faer::{mat, Mat, MatRef};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use riccati::{
    adversarial_cost, closed_loop, kalman_predictor_gain, nominal_cost, robust_predictor, soft_cost, Plant,
    PredictorOptions,
};

const STEPS: usize = 200_000;

fn randn(rng: &mut ChaCha8Rng, n: usize) -> Mat<f64> {
    Mat::from_fn(n, 1, |_, _| {
        let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
        let u2: f64 = rng.gen::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    })
}

/// Mean squared prediction error and adversary power of predictor gain `l` over the trajectory.
fn simulate(
    plant: &Plant,
    l: MatRef<'_, f64>,
    noise: &[Mat<f64>],
    adversary: Option<(&Mat<f64>, &Mat<f64>)>,
) -> (f64, f64) {
    let nx = plant.nx();
    let (mut x, mut xhat) = (Mat::<f64>::zeros(nx, 1), Mat::<f64>::zeros(nx, 1));
    let (mut err, mut pow) = (0.0, 0.0);
    for w in noise {
        let e = &x - &xhat;
        let d = match adversary {
            Some((kx, kw)) => kx * &e + kw * w,
            None => Mat::zeros(plant.nd(), 1),
        };
        err += e.squared_norm_l2();
        pow += d.squared_norm_l2();
        let y = &plant.c2 * &x + &plant.d20 * w + &plant.d21 * &d;
        x = &plant.a * &x + &plant.b0 * w + &plant.b1 * &d;
        xhat = &plant.a * &xhat - l * (y - &plant.c2 * &xhat);
    }
    (err / noise.len() as f64, pow / noise.len() as f64)
}

fn main() -> Result<(), riccati::Error> {
    let b0 = mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let d20 = mat![[0.0, 0.0, 1.0]];
    let plant = Plant::state_prediction(
        mat![[1.0, 0.5], [0.0, 1.0]].as_ref(),
        b0.as_ref(),
        b0.as_ref(),
        mat![[1.0, 0.0]].as_ref(),
        d20.as_ref(),
        d20.as_ref(),
    )?;
    let eps = 0.1;
    let gamma = 6.5403;

    let (_, l_kalman) = kalman_predictor_gain(&plant)?;
    let robust = robust_predictor(&plant, gamma, &PredictorOptions::default())?;
    println!("Kalman gain L* = {l_kalman:?}");
    println!("robust gain L_gamma (gamma = {gamma}) = {:?}", robust.gain);

    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let noise: Vec<Mat<f64>> = (0..STEPS).map(|_| randn(&mut rng, plant.nw())).collect();

    println!(
        "\n{:>10} {:>10} {:>10} {:>12} {:>12} {:>8}",
        "predictor", "NC", "sim NC", "AC_eps", "sim attacked", "sim |d|^2"
    );
    let mut attacked = Vec::new();
    for (name, l) in [("Kalman", &l_kalman), ("robust", &robust.gain)] {
        let controller = riccati::Controller::static_gain(l.as_ref())?;
        let cl = closed_loop(&plant, &controller)?;
        let nc = nominal_cost(&cl)?;
        let ac = adversarial_cost(&cl, eps, 1e-10)?;
        // The worst-case adversary against this predictor at the level where its power is eps.
        let adv = soft_cost(&cl, ac.gamma)?;
        let (sim_nc, _) = simulate(&plant, l.as_ref(), &noise, None);
        let (sim_ac, sim_pow) = simulate(
            &plant,
            l.as_ref(),
            &noise,
            Some((&adv.adversary_state_gain, &adv.adversary_noise_gain)),
        );
        println!(
            "{name:>10} {nc:10.4} {sim_nc:10.4} {:12.4} {sim_ac:12.4} {sim_pow:8.4}",
            ac.cost
        );
        attacked.push(sim_ac);
    }
    println!("\nbudget eps = {eps}: the robust predictor gives up a little nominal accuracy and");
    println!("loses less of it to its worst-case adversary than the Kalman predictor does.");
    assert!(attacked[1] < attacked[0]);
    Ok(())
}
