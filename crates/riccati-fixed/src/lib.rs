//! Verified discrete Riccati and Stein solvers for compile-time sizes: `#![no_std]`, no heap
//! allocation, on nalgebra's statically sized matrices (`SMatrix<T, N, M>`), generic over `f32`
//! and `f64`.
//!
//! # Why a separate crate
//!
//! The dynamic solver `riccati` is built on faer, which needs `std` (threads, allocation,
//! `Vec`-backed matrices); a `#![no_std]` crate cannot depend on it, and a cargo feature of
//! `riccati` could not drop that dependency without splitting every module in two. This crate
//! therefore depends on nothing but nalgebra (without its `std` and `alloc` features, with
//! `libm` for the elementary functions) and re-implements the few kernels it needs (LU with
//! partial pivoting, Cholesky, power-of-two balancing, doubling) on stack arrays.
//!
//! # What it solves
//!
//! * [`dare`]: the generalized DARE
//!   `X = Q + A'XA - (A'XB + S)(B'XB + R)^-1 (B'XA + S')` with cross term `S` and symmetric,
//!   possibly indefinite but **invertible** `R`, by structure-preserving doubling (SDA); the
//!   dynamic crate's QZ fallback, which handles singular `R`, has no fixed-size counterpart here.
//! * [`stein`]: `X = A X A' + W` by Smith doubling.
//! * [`lemma1`]: the soft-constrained state-feedback game.
//! * [`eigenvalue_radius`]: `max |lambda_i(M)|` by Hessenberg reduction and Francis QR, for
//!   the spectral radius a caller reports; [`eigenvalue_radius_in_place`] the same on a
//!   column-major slice of an order known only at run time.
//!
//! # Verification (as in `riccati::dare`)
//!
//! A candidate is returned only when (1) its relative residual
//! `||Res||_F / (||X||_F + ||Q||_F + ||A'XA||_F + ||(A'XB + S) K||_F)` is at most the tolerance,
//! on data divided by the power of two nearest their largest entry; (2) the closed loop
//! `A - BK`, balanced by an exact power-of-two similarity, has a Stein certificate
//! `P = M'PM + I` whose residual plus a rounding bound is at most `1/2` and whose Cholesky
//! factorization (shifted by its own rounding bound) succeeds, which proves `rho(A - BK) < 1`
//! whatever the scaling of the data; (3) for games, the loop is [`Real::GAME_MARGIN`] inside the
//! circle, `X >= 0` and the maximizer's block of `R + B'XB` is negative definite. Failures are
//! the typed [`Error`], which needs no allocation.
//!
//! # no_std
//!
//! Built and tested for `x86_64-unknown-linux-gnu` (with the test harness's `std`), and built
//! for the bare-metal `thumbv7em-none-eabihf` (Cortex-M4F/M7, no `std`, no `alloc`) by
//! `./test.sh`, which adds that target with rustup when it is missing. There it also links the
//! example `gain_scheduled_1khz`'s loop as firmware (the repository's
//! `embedded/gain-scheduled`: cortex-m-rt, no heap) and, where `qemu-system-arm` is installed,
//! runs it on QEMU's Cortex-M4F and Cortex-M7 machines and holds its outcome to the host
//! example's. On a Cortex-M4F, whose FPU is single precision, `f64` runs in software (about
//! 2.2 million instructions per solve of that example's 4-state game: over 13 ms at 168 MHz, so
//! not within a 1 kHz period), and `f32` is the precision the core computes in hardware (at most
//! 40,863 instructions), but not every loop can be verified in it: the example's game sampled
//! at 1 kHz has its closed loop at `rho = 0.99931`, inside `f32`'s [`Real::GAME_MARGIN`]
//! (`2.4e-3`) of the circle and beyond what `f32`'s Stein certificate can prove, so `f32`
//! refuses every cycle there; at 100 Hz it solves them all. A Cortex-M7 with a
//! double-precision FPU (`target-cpu=cortex-m7`) solves the 1 kHz game in `f64` in at most
//! 62,600 instructions.
#![no_std]
#![deny(missing_docs)]
// `!(x <= tol)` is deliberate throughout: a NaN figure must fail every acceptance test.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod dare;
mod eig;
mod error;
mod game;
mod linalg;
mod stein;

pub use dare::{dare, dare_candidate, DareCandidate, DareOptions, DareSolution};
pub use eig::{eigenvalue_radius, eigenvalue_radius_in_place};
pub use error::Error;
pub use game::{lemma1, Lemma1};
pub use linalg::{frobenius_norm, spectral_radius};
pub use nalgebra::SMatrix;
pub use stein::{certify, certify_with, stein, Certificate, SteinSolution};

/// The floating-point types the solvers run in: `f32` and `f64`, with the constants the
/// verification needs at each precision.
pub trait Real: nalgebra::RealField + Copy {
    /// Machine epsilon.
    const EPS: Self;
    /// The smallest positive normal number.
    const MIN_POSITIVE: Self;
    /// Default largest accepted relative residual of [`dare`] and [`stein`]: `1e-8` in `f64`
    /// (the dynamic crate's default), `1e-4` in `f32` (about `1000 eps`).
    const RESIDUAL_TOL: Self;
    /// Smallest accepted `1 - rho` of a game's closed loop: about `7 sqrt(eps)` (`1e-7` in
    /// `f64`, as the dynamic crate's `GAME_MARGIN`), the rounding split of a double eigenvalue on
    /// the unit circle at the H-infinity level.
    const GAME_MARGIN: Self;
    /// Widen to `f64` for error reports.
    fn to_f64(self) -> f64;
    /// Round an `f64` constant to this type.
    fn lit(x: f64) -> Self;
}

impl Real for f64 {
    const EPS: Self = f64::EPSILON;
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;
    const RESIDUAL_TOL: Self = 1e-8;
    const GAME_MARGIN: Self = 1e-7;
    fn to_f64(self) -> f64 {
        self
    }
    fn lit(x: f64) -> Self {
        x
    }
}

impl Real for f32 {
    const EPS: Self = f32::EPSILON;
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;
    const RESIDUAL_TOL: Self = 1e-4;
    const GAME_MARGIN: Self = 2.4e-3;
    fn to_f64(self) -> f64 {
        self as f64
    }
    fn lit(x: f64) -> Self {
        x as f32
    }
}
