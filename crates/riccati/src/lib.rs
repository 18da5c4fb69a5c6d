//! # riccati
//!
//! Verified solvers for discrete-time control, on [faer](https://docs.rs/faer): the generalized
//! discrete algebraic Riccati equation with cross term and indefinite weight ([`dare()`]),
//!
//! ```text
//! X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S'),   K = (B'XB + R)^-1 (B'XA + S'),   rho(A - BK) < 1
//! ```
//!
//! the discrete Lyapunov/Stein equations `X = A X A' + W` ([`dlyap`]) and `X = A' X A + W`
//! ([`dlyap_obs`]), and on top of them adversarially robust LQ synthesis: LQR/LQG/Kalman
//! baselines ([`baselines`]), the soft-constrained designs at a level gamma (Lemma 1 for state
//! feedback, Lemma 2 with Algorithm 1 for output feedback, the robust predictor of Section 4),
//! their evaluation (nominal cost `NC`, soft cost, adversarial cost `AC_eps`, H-infinity norm:
//! [`eval`]), and Algorithm 2 ([`robust_controller`]), the controller that is optimal for a
//! hard adversary budget `eps = lim E |d_t|^2`.
//! Discrete-time H-infinity output-feedback synthesis for standard-form plants (the central
//! controller at a level and the gamma-iteration, verified like SLICOT's SB10DD example) is in
//! [`hinf`].
//!
//! Every public solve validates its input (shapes, finiteness, symmetry) and measures its
//! answer (relative residual, closed-loop spectral radius, and for games the saddle-point
//! conditions) before returning it; anything that fails is an [`Error`] carrying the measured
//! figures, never a matrix.
//!
//! ## Worked example: LQR, then a robust design for a budget
//!
//! The paper's double integrator `x+ = [1 0.5; 0 1] x + B0 w + B1 d + [0; 1] u` with noise and
//! adversary entering every state (`B0 = B1 = I`) and cost `x'x + u'u`:
//!
//! ```
//! use faer::{mat, Mat};
//! use riccati::{closed_loop, dare, nominal_cost, adversarial_cost, robust_controller, DareOptions, Plant};
//!
//! let a = mat![[1.0, 0.5], [0.0, 1.0]];
//! let b = mat![[0.0], [1.0]];
//! let eye = Mat::<f64>::identity(2, 2);
//! let r = mat![[1.0]];
//!
//! // LQR: u = -K x with K from the stabilizing DARE solution (S = 0).
//! let lqr = dare(a.as_ref(), b.as_ref(), eye.as_ref(), r.as_ref(), None, &DareOptions::default())?;
//! assert!(lqr.spectral_radius < 1.0 && lqr.residual < 1e-12);
//! println!("K = {:?}", lqr.gain);
//!
//! // Algorithm 2: the design whose worst-case adversary of power eps = 0.5 is best answered.
//! let plant = Plant::state_feedback(a.as_ref(), eye.as_ref(), eye.as_ref(), b.as_ref(), eye.as_ref(), r.as_ref())?;
//! let eps = 0.5;
//! let design = robust_controller(&plant, eps, 1e-6)?;
//! assert!(design.gamma.is_finite() && design.power <= eps * (1.0 + 1e-6));
//!
//! // Robustness costs a little nominal performance and buys adversarial performance.
//! let robust = closed_loop(&plant, &design.controller)?;
//! let nominal = closed_loop(&plant, &riccati::lqr(&plant)?)?;
//! let (nc_rob, nc_lqr) = (nominal_cost(&robust)?, nominal_cost(&nominal)?);
//! let ac_rob = adversarial_cost(&robust, eps, 1e-8)?.cost;
//! let ac_lqr = adversarial_cost(&nominal, eps, 1e-8)?.cost;
//! assert!(nc_lqr <= nc_rob * (1.0 + 1e-9) && ac_rob <= ac_lqr * (1.0 + 1e-6));
//! println!("gamma {:.4}: NC {nc_rob:.4} (LQR {nc_lqr:.4}), AC {ac_rob:.4} (LQR {ac_lqr:.4})", design.gamma);
//! # Ok::<(), riccati::Error>(())
//! ```
//!
//! More in `examples/`: `lqr_cartpole`, `robust_design`, `robust_predictor`
//! (`cargo run --release -p riccati --example lqr_cartpole`).
//!
//! ## Features
//!
//! - `nalgebra` (off by default): the module `riccati::nalgebra_interop`, with `DMatrix<f64>` conversions and
//!   `dare`/`dlyap` entry points on `DMatrix`. Needs Rust 1.89 (nalgebra 0.35's MSRV).
//! - `parallel` (off by default): the module `riccati::batch`, many independent DAREs, Stein
//!   equations or Algorithm 2 designs in one call on rayon's pool, results in input order and
//!   bit-identical to one-at-a-time solves.
//!
//! Control loops that recompute a gain every cycle keep a [`DareWorkspace`] (or
//! [`LyapWorkspace`]) and reuse the doubling's buffers across solves.
//!
//! The core depends on faer (default features off: `std` and `linalg` only, no rayon) and
//! thiserror; rayon only with `parallel`.
#![warn(missing_docs)]

pub mod baselines;
#[cfg(feature = "parallel")]
pub mod batch;
pub mod bisection;
pub mod check;
pub mod controller;
pub mod dare;
pub mod error;
pub mod eval;
pub mod full_control;
pub mod game;
pub mod hinf;
pub mod interrupt;
pub mod lyap;
#[cfg(feature = "nalgebra")]
pub mod nalgebra_interop;
pub mod output_feedback;
pub mod peak;
pub mod plant;
pub mod predictor;
pub mod sensitivity;
pub mod soft_report;
pub mod stability;
pub mod study;
pub mod synth;

pub use baselines::{kalman_predictor, kalman_predictor_gain, lqg, lqr, lqr_gain};
pub use controller::{closed_loop, ClosedLoop, Controller};
pub use dare::{dare, DareOptions, DareSolution, DareWorkspace, Method, SolvedBy};
pub use error::{Error, Result};
pub use eval::{adversarial_cost, hinf_norm, nominal_cost, soft_cost, AdversarialCost, HinfNorm, SoftCost};
pub use full_control::{
    continuation, continuation_from, Alternation, AlternationOptions, ContinuationOptions, Continued, Convergence,
    FullControl, FullControlData, Minimum, NewtonOptions, Objective,
};
pub use game::{gamma_min_state_feedback, lemma1, GammaMin, Lemma1};
pub use hinf::{
    hinf_closed_loop, hinf_controller, hinf_synthesis, Disturbance, GeneralizedPlant, HinfController, HinfSynthesis,
};
pub use lyap::{dlyap, dlyap_obs, LyapSolution, LyapWorkspace};
pub use output_feedback::{
    hat_system, output_feedback, output_feedback_from, HatSystem, OutputFeedback, OutputFeedbackOptions,
};
pub use plant::{Plant, PlantKind};
pub use predictor::{predictor_problem, robust_predictor, robust_predictor_from, PredictorOptions, RobustPredictor};
pub use soft_report::{soft_design_report, SoftDesignReport};
pub use study::{study_point, StudyEvaluation, StudyJob, StudyPoint};
pub use synth::{
    algorithm2, gamma_inf, nominal_controller, robust_controller, soft_robust_controller, soft_robust_design, Designer,
    GammaInf, RobustDesign, SoftDesign, WarmStart,
};
