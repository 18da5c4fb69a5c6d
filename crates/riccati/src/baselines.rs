//! Nominal baselines: LQR, the Kalman predictor, and LQG in current-estimate form.
//!
//! ```text
//! LQR:     P* = dare(A, B2, Q, R),            F* = -(R + B2'P*B2)^-1 B2'P*A,  u = F* x
//! Kalman:  Sigma* = dare(A', C2', B0B0', D20D20', B0D20')
//!          predictor  L* = -(A Sigma* C2' + B0D20')(C2 Sigma* C2' + D20D20')^-1
//!          (error loop e+ = (A + L* C2) e + ...)
//! LQG:     filter gain Lf = Sigma* C2'(C2 Sigma* C2' + D20D20')^-1 and
//!          xhat+ = (A + B2F*)(I - Lf C2) xhat + (A + B2F*) Lf y,
//!          u     = F*(I - Lf C2) xhat + F* Lf y          (the paper's Section 2)
//! ```

use crate::controller::Controller;
use crate::dare::{dare, DareOptions};
use crate::error::{Error, Result};
use crate::game::require_no_cross_weight;
use crate::plant::Plant;
use faer::prelude::*;
use faer::Mat;

/// The LQR gain `F*` for the plant's `(A, B2, Q = C1'C1, R = D12'D12)` (`u = F* x`).
pub fn lqr_gain(plant: &Plant) -> Result<Mat<f64>> {
    require_no_cross_weight(plant)?;
    let sol = dare(
        plant.a.as_ref(),
        plant.b2.as_ref(),
        plant.q().as_ref(),
        plant.r().as_ref(),
        None,
        &DareOptions::default(),
    )?;
    Ok(-sol.gain)
}

/// LQR as a static state-feedback controller (requires `C2 = I`, i.e. a state-feedback plant).
pub fn lqr(plant: &Plant) -> Result<Controller> {
    require_state_measured(plant)?;
    Controller::static_gain(lqr_gain(plant)?.as_ref())
}

/// `(Sigma*, L*)`: the Kalman filter Riccati solution and the predictor gain.
pub fn kalman_predictor_gain(plant: &Plant) -> Result<(Mat<f64>, Mat<f64>)> {
    let (a, c2, b0, d20) = (&plant.a, &plant.c2, &plant.b0, &plant.d20);
    let w = b0 * b0.transpose();
    let v = d20 * d20.transpose();
    let s = b0 * d20.transpose();
    let sol = dare(
        a.transpose(),
        c2.transpose(),
        w.as_ref(),
        v.as_ref(),
        Some(s.as_ref()),
        &DareOptions::default(),
    )
    .map_err(|e| relabel(e, "Kalman filter Riccati equation"))?;
    // dare's gain is (C2 Sigma C2' + V)^-1 (C2 Sigma A' + S'), the transpose of -L*.
    Ok((sol.x, -sol.gain.transpose().to_owned()))
}

/// The Kalman predictor as the static gain `u = L* y` of a state-prediction plant.
pub fn kalman_predictor(plant: &Plant) -> Result<Controller> {
    let (_, l) = kalman_predictor_gain(plant)?;
    if plant.nu() != plant.nx() {
        return Err(Error::InvalidArgument {
            name: "plant",
            reason: "the Kalman predictor needs a state-prediction plant (B2 = I)".into(),
        });
    }
    Controller::static_gain(l.as_ref())
}

/// LQG in the paper's current-estimate form (requires `B0 D20' = 0`, the paper's assumption).
pub fn lqg(plant: &Plant) -> Result<Controller> {
    let cross = (&plant.b0 * plant.d20.transpose()).norm_l2();
    if cross > 1e-12 * (plant.b0.norm_l2() * plant.d20.norm_l2()).max(f64::MIN_POSITIVE) {
        return Err(Error::InvalidArgument {
            name: "D20",
            reason: format!("LQG in current-estimate form needs B0 D20' = 0; ||B0 D20'||_F = {cross:.3e}"),
        });
    }
    let f = lqr_gain(plant)?;
    let (sigma, _) = kalman_predictor_gain(plant)?;
    let (c2, nx) = (&plant.c2, plant.nx());
    let v = &plant.d20 * plant.d20.transpose();
    let innov = c2 * &sigma * c2.transpose() + v;
    // Lf = Sigma C2' innov^-1, computed as (innov^-1 C2 Sigma)' since innov and Sigma are symmetric.
    let lf = innov.partial_piv_lu().solve(&(c2 * &sigma)).transpose().to_owned();
    let abf = &plant.a + &plant.b2 * &f;
    let i_lc = Mat::<f64>::identity(nx, nx) - &lf * c2;
    Controller::new(
        (&abf * &i_lc).as_ref(),
        (&abf * &lf).as_ref(),
        (&f * &i_lc).as_ref(),
        (&f * &lf).as_ref(),
    )
}

fn require_state_measured(plant: &Plant) -> Result<()> {
    let nx = plant.nx();
    let is_eye = plant.ny() == nx && (&plant.c2 - Mat::<f64>::identity(nx, nx)).norm_max() == 0.0;
    if !is_eye || plant.d20.norm_max() != 0.0 || plant.d21.norm_max() != 0.0 {
        return Err(Error::InvalidArgument {
            name: "plant",
            reason: "static state feedback needs C2 = I, D20 = 0, D21 = 0".into(),
        });
    }
    Ok(())
}

fn relabel(e: Error, what: &str) -> Error {
    match e {
        Error::NoStabilizingSolution {
            reason,
            residual,
            spectral_radius,
        } => Error::NoStabilizingSolution {
            reason: format!("{what}: {reason}"),
            residual,
            spectral_radius,
        },
        other => other,
    }
}
