//! Measures `hinf_norm` and the boundary adversarial cost on lightly damped loops against
//! closed forms: `x+ = a x + d, z = x` (norm `1 / (1 - a)`) and the rotation `x+ = r R(w) x + d`,
//! `z = x` (norm `1 / (1 - r)`), for damping margins `1 - rho` from `1e-3` to `1e-8`.
//!
//! Run: `cargo run --release -p riccati --example hinf_damping`.

use faer::Mat;
use riccati::{adversarial_cost, hinf_norm, ClosedLoop};

fn lp(a: Mat<f64>, b1: Mat<f64>, c: Mat<f64>) -> ClosedLoop {
    let (n, m, p) = (a.nrows(), b1.ncols(), c.nrows());
    ClosedLoop {
        b0: Mat::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 }),
        d0: Mat::zeros(p, 1),
        d1: Mat::zeros(p, m),
        a,
        b1,
        c,
    }
}

/// `1 / (1 - r)`, `r = hypot(p, q)` the radius of the stored entries: `1 - r^2` from exact
/// products (`fma`), as rounding `r` itself would err by `eps / (1 - r)` relative.
fn rotation_norm(p: f64, q: f64) -> f64 {
    let (pp, qq) = (p * p, q * q);
    let (ep, eq) = (p.mul_add(p, -pp), q.mul_add(q, -qq));
    let one_minus_r2 = ((1.0 - pp) - qq) - ep - eq;
    let r = (pp + qq).sqrt();
    (1.0 + r) / one_minus_r2
}

fn report(name: &str, cl: &ClosedLoop, exact: f64, rel_tol: f64) {
    let t = std::time::Instant::now();
    match hinf_norm(cl, rel_tol) {
        Ok(h) => println!(
            "{name:>28} tol {rel_tol:.0e}: norm rel err {:+.2e}  bracket [{:+.2e}, {:+.2e}]  {:.1} ms",
            h.norm / exact - 1.0,
            h.bracket.lo / exact - 1.0,
            h.bracket.hi / exact - 1.0,
            t.elapsed().as_secs_f64() * 1e3
        ),
        Err(e) => println!("{name:>28} tol {rel_tol:.0e}: error {e}"),
    }
}

fn main() {
    for m in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
        let a = 1.0 - m;
        // `1 - a` is exact in floating point (Sterbenz), so is the scalar loop's norm.
        let exact = 1.0 / (1.0 - a);
        let scalar = lp(
            Mat::from_fn(1, 1, |_, _| a),
            Mat::from_fn(1, 1, |_, _| 1.0),
            Mat::identity(1, 1),
        );
        for tol in [1e-9, 1e-6] {
            report(&format!("scalar a = 1 - {m:.0e}"), &scalar, exact, tol);
        }
        let (p, q) = (a * 0.7f64.cos(), a * 0.7f64.sin());
        let rot = Mat::from_fn(2, 2, |i, j| [[p, -q], [q, p]][i][j]);
        let rotation = lp(rot, Mat::identity(2, 2), Mat::identity(2, 2));
        for tol in [1e-9, 1e-6] {
            report(
                &format!("rotation r = 1 - {m:.0e}"),
                &rotation,
                rotation_norm(p, q),
                tol,
            );
        }
        // Boundary adversarial cost of the scalar loop with b0 = 1: for a tiny budget the
        // minimum is interior; print it for the record.
        match adversarial_cost(&scalar, 1e-12, 1e-9) {
            Ok(ac) => println!(
                "{:>28} AC(1e-12) = {:.9e} at gamma rel {:+.2e}, at_boundary {}",
                "",
                ac.cost,
                ac.gamma / exact - 1.0,
                ac.at_boundary
            ),
            Err(e) => println!("{:>28} AC(1e-12) error {e}", ""),
        }
    }
}
