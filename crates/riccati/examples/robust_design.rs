//! Algorithm 2: the controller that is optimal against an adversary with a power budget.
//!
//! The paper's integrator `x+ = [1 0.5; 0 1] x + B0 w + B1 d + [0; 1] u`, first with state
//! feedback (Lemma 1 at each level) and then with the measurement `y = x_1 + w_3 (+ d_3)`
//! (Lemma 2 with Algorithm 1). For each budget `eps` the search finds the level gamma where the
//! worst-case adversary's power equals `eps`; the design is compared to the nominal one (LQR,
//! LQG) by its nominal cost `NC` and its adversarial cost `AC_eps`.
//!
//! `cargo run --release -p riccati --example robust_design`

use faer::{mat, Mat};
use riccati::{adversarial_cost, closed_loop, nominal_controller, nominal_cost, robust_controller, Plant};

fn report(name: &str, plant: &Plant, budgets: &[f64]) -> Result<(), riccati::Error> {
    let nominal = closed_loop(plant, &nominal_controller(plant)?)?;
    println!("{name}: nominal design NC {:.4}", nominal_cost(&nominal)?);
    println!(
        "  {:>6} {:>10} {:>10} {:>10} {:>12}",
        "eps", "gamma", "NC", "AC_eps", "AC nominal"
    );
    for &eps in budgets {
        let design = robust_controller(plant, eps, 1e-6)?;
        let cl = closed_loop(plant, &design.controller)?;
        let nc = nominal_cost(&cl)?;
        let ac = adversarial_cost(&cl, eps, 1e-8)?.cost;
        let ac_nominal = adversarial_cost(&nominal, eps, 1e-8)?.cost;
        println!(
            "  {eps:6.2} {:10.4} {nc:10.4} {ac:10.4} {ac_nominal:12.4}{}",
            design.gamma,
            if design.at_boundary {
                "  (at the smallest feasible level)"
            } else {
                ""
            }
        );
        assert!(
            ac <= ac_nominal * (1.0 + 1e-6),
            "the robust design must not lose to the nominal one"
        );
    }
    Ok(())
}

fn main() -> Result<(), riccati::Error> {
    let a = mat![[1.0, 0.5], [0.0, 1.0]];
    let b2 = mat![[0.0], [1.0]];
    let eye = Mat::<f64>::identity(2, 2);
    let sf = Plant::state_feedback(
        a.as_ref(),
        eye.as_ref(),
        eye.as_ref(),
        b2.as_ref(),
        eye.as_ref(),
        mat![[1.0]].as_ref(),
    )?;
    report("state feedback", &sf, &[0.1, 0.5, 2.0])?;

    // Noise and adversary (w, d in R^3): the first two components drive the state, the third
    // corrupts the measurement of x_1. Cost z = (x_1, x_2, u).
    let b0 = mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let c1 = mat![[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
    let d12 = mat![[0.0], [0.0], [1.0]];
    let c2 = mat![[1.0, 0.0]];
    let d20 = mat![[0.0, 0.0, 1.0]];
    let of = Plant::new(
        a.as_ref(),
        b0.as_ref(),
        b0.as_ref(),
        b2.as_ref(),
        c1.as_ref(),
        d12.as_ref(),
        c2.as_ref(),
        d20.as_ref(),
        d20.as_ref(),
    )?;
    report("output feedback", &of, &[0.1])?;
    Ok(())
}
