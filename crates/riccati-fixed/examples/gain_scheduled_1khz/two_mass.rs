//! The gain-scheduled two-mass loop, shared by the host example (`main.rs`, timed with `std`)
//! and the bare-metal firmware (`embedded/gain-scheduled`, `#![no_std]`): the plant, the
//! weights, the schedule and one control cycle. `core` and `libm` only (through nalgebra's
//! `ComplexField`), so the two binaries run the same computation.

use nalgebra::{ComplexField, Vector4};
use riccati_fixed::{lemma1, Error, SMatrix};

/// Sampling period: 1 kHz.
pub const DT: f64 = 1e-3;
/// Cycles simulated: 10 s.
pub const CYCLES: usize = 10_000;
/// The game's attenuation level, before the `sqrt(DT)` of the discretized disturbance.
const GAMMA: f64 = 5.0;

/// A discretized plant `(A, B1, B2)`: dynamics, disturbance input, control input.
pub type Plant = (SMatrix<f64, 4, 4>, SMatrix<f64, 4, 1>, SMatrix<f64, 4, 1>);

/// Forward-Euler discretization of `x = [p1, v1, p2, v2]` with spring `k` between the masses,
/// light damping, control force on mass 1 and a disturbance force on mass 2: `(A, B1, B2)`.
pub fn plant(k: f64) -> Plant {
    let c = 0.2;
    #[rustfmt::skip]
    let ac = SMatrix::<f64, 4, 4>::new(
        0.0, 1.0, 0.0, 0.0,
        -k, -c, k, c,
        0.0, 0.0, 0.0, 1.0,
        k, c, -k, -c,
    );
    let a = SMatrix::<f64, 4, 4>::identity() + ac * DT;
    let b2 = SMatrix::<f64, 4, 1>::new(0.0, DT, 0.0, 0.0);
    let b1 = SMatrix::<f64, 4, 1>::new(0.0, 0.0, 0.0, DT);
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
    q: SMatrix<f64, 4, 4>,
    r: SMatrix<f64, 1, 1>,
    b0: SMatrix<f64, 4, 4>,
}

impl Loop {
    /// At rest but for the masses displaced by `+-0.1`, with no gain yet.
    pub fn new() -> Self {
        Self {
            x: SMatrix::<f64, 4, 1>::new(0.1, 0.0, -0.1, 0.0),
            f: SMatrix::zeros(),
            refused: 0,
            q: SMatrix::from_diagonal(&Vector4::new(10.0, 1.0, 10.0, 1.0)) * DT,
            r: SMatrix::<f64, 1, 1>::new(1e-2 * DT),
            b0: SMatrix::<f64, 4, 4>::identity() * ComplexField::sqrt(DT),
        }
    }

    /// The plant at cycle `cycle`: the operating point moves the stiffness between 2 and 8 N/m.
    pub fn scheduled_plant(cycle: usize) -> Plant {
        let t = cycle as f64 * DT;
        plant(5.0 + 3.0 * ComplexField::sin(2.0 * core::f64::consts::PI * 0.2 * t))
    }

    /// Lemma 1's soft-constrained game for the plant `(A, B1, B2)`, verified, without allocation:
    /// the part of a cycle the host example times.
    pub fn solve(&self, (a, b1, b2): &Plant) -> Result<SMatrix<f64, 1, 4>, Error> {
        let gamma = GAMMA * ComplexField::sqrt(DT);
        lemma1::<f64, 4, 1, 1, 2, 4>(a, &self.b0, b1, b2, &self.q, &self.r, gamma).map(|sol| sol.f)
    }

    /// Apply a cycle's solve (keeping the last verified gain on a refusal; a real controller
    /// would also raise a fault), then step the plant under `u = F x` and the disturbance.
    pub fn apply(&mut self, cycle: usize, plant: &Plant, solved: Result<SMatrix<f64, 1, 4>, Error>) {
        match solved {
            Ok(f) => self.f = f,
            Err(_) => self.refused += 1,
        }
        let (a, b1, b2) = plant;
        let t = cycle as f64 * DT;
        let d = 0.05 * ComplexField::sin(2.0 * core::f64::consts::PI * 1.3 * t);
        self.x = a * self.x + b2 * (self.f * self.x) + b1 * d;
    }
}
