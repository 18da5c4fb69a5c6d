//! # riccati
//!
//! Verified solvers for discrete-time control: the generalized discrete algebraic Riccati
//! equation with cross term and indefinite weight ([`dare`]), the discrete Lyapunov/Stein
//! equation ([`dlyap`], [`dlyap_obs`]), on [faer](https://docs.rs/faer).
//!
//! Every public solve validates its input (shapes, finiteness, symmetry) and measures its
//! answer (relative residual, closed-loop spectral radius, and for games the saddle-point
//! conditions) before returning it; anything that fails is an [`Error`] carrying the measured
//! figures, never a matrix.
#![warn(missing_docs)]

pub mod baselines;
pub mod bisection;
pub mod check;
pub mod controller;
pub mod dare;
pub mod error;
pub mod eval;
pub mod full_control;
pub mod game;
pub mod lyap;
pub mod output_feedback;
pub mod plant;
pub mod predictor;
pub mod synth;

pub use dare::{dare, DareOptions, DareSolution, Method, SolvedBy};
pub use error::{Error, Result};
pub use baselines::{kalman_predictor, kalman_predictor_gain, lqg, lqr, lqr_gain};
pub use controller::{closed_loop, ClosedLoop, Controller};
pub use eval::{adversarial_cost, hinf_norm, nominal_cost, soft_cost, AdversarialCost, HinfNorm, SoftCost};
pub use game::{gamma_min_state_feedback, lemma1, GammaMin, Lemma1};
pub use lyap::{dlyap, dlyap_obs, LyapSolution};
pub use plant::{Plant, PlantKind};
pub use full_control::{
    continuation, continuation_from, Alternation, AlternationOptions, ContinuationOptions, Continued, FullControl, FullControlData, Minimum,
    NewtonOptions, Objective,
};
pub use output_feedback::{hat_system, output_feedback, output_feedback_from, HatSystem, OutputFeedback, OutputFeedbackOptions};
pub use predictor::{predictor_problem, robust_predictor, robust_predictor_from, PredictorOptions, RobustPredictor};
pub use synth::{
    algorithm2, nominal_controller, robust_controller, soft_robust_controller, soft_robust_design, Designer, RobustDesign,
    SoftDesign, WarmStart,
};
