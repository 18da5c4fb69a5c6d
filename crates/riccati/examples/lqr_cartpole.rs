//! LQR for a cart-pole balanced upright.
//!
//! State `(h, hdot, theta, thetadot)`: cart position and velocity, pole angle from upright and
//! its rate; input the force on the cart. Linearized about `theta = 0` (upright, unstable under
//! gravity) with cart mass `M`, pole mass `m` at length `l`, gravity `g` and viscous damping
//! `d_h` (cart) and `d_theta` (pivot):
//!
//! ```text
//! (M + m) hddot + m l thetaddot = u - d_h hdot
//! m l hddot + m l^2 thetaddot   = m g l theta - d_theta thetadot
//! ```
//!
//! Euler-discretized with step `dt`: `A = I + dt Ac`, `B = dt Bc`. The LQR gain for `Q = I`,
//! `R = 1` comes from the stabilizing DARE solution; `u = -K x`.
//!
//! `cargo run --release -p riccati --example lqr_cartpole`

use faer::{mat, Mat};
use riccati::{check::spectral_radius, dare, DareOptions};

fn main() -> Result<(), riccati::Error> {
    let (big_m, m, l, g, d_h, d_th) = (1.0, 0.1, 1.0, 10.0, 0.2, 0.2);
    let dt = 0.04;

    // Solve the mass matrix [[M + m, m l], [m l, m l^2]] (determinant M m l^2) for the accelerations.
    let ac = mat![
        [0.0, 1.0, 0.0, 0.0],
        [0.0, -d_h / big_m, -m * g / big_m, d_th / (big_m * l)],
        [0.0, 0.0, 0.0, 1.0],
        [
            0.0,
            d_h / (big_m * l),
            (big_m + m) * g / (big_m * l),
            -(big_m + m) * d_th / (big_m * m * l * l)
        ],
    ];
    let bc = mat![[0.0], [1.0 / big_m], [0.0], [-1.0 / (big_m * l)]];
    let a = Mat::<f64>::identity(4, 4) + &ac * faer::Scale(dt);
    let b = &bc * faer::Scale(dt);
    let q = Mat::<f64>::identity(4, 4);
    let r = mat![[1.0]];

    let open = spectral_radius(a.as_ref())?;
    println!("open loop: spectral radius {open:.6} (unstable: the pole falls)");
    assert!(open > 1.0);

    let sol = dare(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &DareOptions::default(),
    )?;
    println!(
        "LQR gain K (u = -K x), solved by {} in {} steps, relative residual {:.2e}:",
        sol.method.name(),
        sol.iterations,
        sol.residual
    );
    let k: Vec<String> = (0..4).map(|j| format!("{:9.4}", sol.gain[(0, j)])).collect();
    println!("  K = [{}]", k.join(", "));

    // Verify independently: the eigenvalues of A - B K, and a simulation from a tilted pole.
    let acl = &a - &b * &sol.gain;
    let rho = spectral_radius(acl.as_ref())?;
    println!("closed loop: spectral radius {rho:.6}");
    assert!(rho < 1.0, "closed loop unstable");
    let mut x = mat![[0.0], [0.0], [0.2], [0.0]];
    for step in 0..=250 {
        if step % 50 == 0 {
            println!(
                "  t = {:5.2} s: h {:8.4}, theta {:8.4}, u {:8.4}",
                f64::from(step) * dt,
                x[(0, 0)],
                x[(2, 0)],
                -(&sol.gain * &x)[(0, 0)]
            );
        }
        x = &acl * &x;
    }
    assert!(x.norm_l2() < 1e-2, "state did not settle");
    println!("closed loop is stable; the tilted pole is caught and the cart returns to h = 0");
    Ok(())
}
