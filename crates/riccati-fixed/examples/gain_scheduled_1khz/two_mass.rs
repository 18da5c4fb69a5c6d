//! The gain-scheduled two-mass loop, shared by the host example (`main.rs`, timed with `std`)
//! and the bare-metal firmware (`embedded/gain-scheduled`, `#![no_std]`): the plant, the
//! weights, the schedule and one control cycle. `core` and `libm` only (through nalgebra's
//! `ComplexField`), so the two binaries run the same computation.
//!
//! The plant is simulated in `f64`; the controller's game is solved in the precision `T` of
//! [`Loop::solve`] (`f64` or `f32`), its gain widened to `f64` to be applied.

use nalgebra::{ComplexField, Vector4};
use riccati_fixed::{lemma1, Error, Real, SMatrix};

/// Cycles simulated: 10 s at 1 kHz, 100 s at 100 Hz.
pub const CYCLES: usize = 10_000;
/// The game's attenuation level, before the `sqrt(dt)` of the discretized disturbance.
const GAMMA: f64 = 5.0;

/// A discretized plant `(A, B1, B2)`: dynamics, disturbance input, control input.
pub type Plant = (SMatrix<f64, 4, 4>, SMatrix<f64, 4, 1>, SMatrix<f64, 4, 1>);

/// Forward-Euler discretization with period `dt` of `x = [p1, v1, p2, v2]` with spring `k`
/// between the masses, light damping, control force on mass 1 and a disturbance force on mass 2.
pub fn plant(k: f64, dt: f64) -> Plant {
    let c = 0.2;
    #[rustfmt::skip]
    let ac = SMatrix::<f64, 4, 4>::new(
        0.0, 1.0, 0.0, 0.0,
        -k, -c, k, c,
        0.0, 0.0, 0.0, 1.0,
        k, c, -k, -c,
    );
    let a = SMatrix::<f64, 4, 4>::identity() + ac * dt;
    let b2 = SMatrix::<f64, 4, 1>::new(0.0, dt, 0.0, 0.0);
    let b1 = SMatrix::<f64, 4, 1>::new(0.0, 0.0, 0.0, dt);
    (a, b1, b2)
}

/// The loop's state: the plant's `x` and the last verified gain `F` (`u = F x`).
pub struct Loop {
    /// The plant state `[p1, v1, p2, v2]`.
    pub x: SMatrix<f64, 4, 1>,
    /// The gain applied, from the last cycle whose game was solved and verified.
    pub f: SMatrix<f64, 1, 4>,
    /// Cycles whose game was refused (the previous gain was kept).
    pub refused: usize,
    /// The sampling period.
    dt: f64,
    q: SMatrix<f64, 4, 4>,
    r: SMatrix<f64, 1, 1>,
    b0: SMatrix<f64, 4, 4>,
}

impl Loop {
    /// Sampled at `rate_hz`, at rest but for the masses displaced by `+-0.1`, with no gain yet;
    /// the weights are the continuous-time ones times the period.
    pub fn new(rate_hz: f64) -> Self {
        let dt = 1.0 / rate_hz;
        Self {
            x: SMatrix::<f64, 4, 1>::new(0.1, 0.0, -0.1, 0.0),
            f: SMatrix::zeros(),
            refused: 0,
            dt,
            q: SMatrix::from_diagonal(&Vector4::new(10.0, 1.0, 10.0, 1.0)) * dt,
            r: SMatrix::<f64, 1, 1>::new(1e-2 * dt),
            b0: SMatrix::<f64, 4, 4>::identity() * ComplexField::sqrt(dt),
        }
    }

    /// The plant at cycle `cycle`: the operating point moves the stiffness between 2 and 8 N/m.
    pub fn scheduled_plant(&self, cycle: usize) -> Plant {
        let t = cycle as f64 * self.dt;
        plant(
            5.0 + 3.0 * ComplexField::sin(2.0 * core::f64::consts::PI * 0.2 * t),
            self.dt,
        )
    }

    /// Lemma 1's soft-constrained game for the plant `(A, B1, B2)`, solved and verified in `T`
    /// without allocation: the part of a cycle the host example times.
    pub fn solve<T: Real>(&self, (a, b1, b2): &Plant) -> Result<SMatrix<f64, 1, 4>, Error> {
        let gamma = T::lit(GAMMA * ComplexField::sqrt(self.dt));
        let [a, b0, q] = [a, &self.b0, &self.q].map(|m| m.map(T::lit));
        let (b1, b2, r) = (b1.map(T::lit), b2.map(T::lit), self.r.map(T::lit));
        lemma1::<T, 4, 1, 1, 2, 4>(&a, &b0, &b1, &b2, &q, &r, gamma).map(|sol| sol.f.map(T::to_f64))
    }

    /// Apply a cycle's solve (keeping the last verified gain on a refusal; a real controller
    /// would also raise a fault), then step the plant under `u = F x` and the disturbance.
    pub fn apply(&mut self, cycle: usize, plant: &Plant, solved: Result<SMatrix<f64, 1, 4>, Error>) {
        match solved {
            Ok(f) => self.f = f,
            Err(_) => self.refused += 1,
        }
        let (a, b1, b2) = plant;
        let t = cycle as f64 * self.dt;
        let d = 0.05 * ComplexField::sin(2.0 * core::f64::consts::PI * 1.3 * t);
        self.x = a * self.x + b2 * (self.f * self.x) + b1 * d;
    }
}
