//! Tangents and cotangents of a plant and of a controller: one matrix per field, shaped like
//! the field, paired with the Frobenius inner product `<U, V> = sum_ij U_ij V_ij = tr(U'V)`.
//!
//! A tangent `dθ` and a cotangent `θb` of the same object pair to the scalar
//! `<θb, dθ> = sum over fields of <θb.f, dθ.f>`; the adjoint identity of every derivative in
//! [`crate::sensitivity`] is `<yb, J dθ> = <J' yb, dθ>`.

use crate::check;
use crate::controller::{ClosedLoop, Controller};
use crate::error::Result;
use crate::plant::Plant;
use faer::{Mat, MatRef};

/// `M + M'`.
pub(crate) fn sym2(m: &Mat<f64>) -> Mat<f64> {
    m + m.transpose()
}

/// `tr(M)`.
pub(crate) fn trace(m: MatRef<'_, f64>) -> f64 {
    m.diagonal().column_vector().sum()
}

/// `<U, V> = tr(U'V)` for matrices of one shape.
pub fn frobenius(u: MatRef<'_, f64>, v: MatRef<'_, f64>) -> f64 {
    debug_assert_eq!((u.nrows(), u.ncols()), (v.nrows(), v.ncols()));
    let mut s = 0.0;
    for j in 0..u.ncols() {
        for i in 0..u.nrows() {
            s += u[(i, j)] * v[(i, j)];
        }
    }
    s
}

/// A tangent or cotangent of a [`Plant`]: `(A, B0, B1, B2, C1, D12, C2, D20, D21)`, each shaped
/// like the plant's matrix of that name.
#[derive(Debug, Clone)]
pub struct PlantDual {
    /// Of `A`.
    pub a: Mat<f64>,
    /// Of `B0`.
    pub b0: Mat<f64>,
    /// Of `B1`.
    pub b1: Mat<f64>,
    /// Of `B2`.
    pub b2: Mat<f64>,
    /// Of `C1`.
    pub c1: Mat<f64>,
    /// Of `D12`.
    pub d12: Mat<f64>,
    /// Of `C2`.
    pub c2: Mat<f64>,
    /// Of `D20`.
    pub d20: Mat<f64>,
    /// Of `D21`.
    pub d21: Mat<f64>,
}

/// The names of a plant's fields in the order of [`PlantDual::fields`] (as the tangent's
/// argument names in errors).
pub const PLANT_FIELDS: [&str; 9] = ["dA", "dB0", "dB1", "dB2", "dC1", "dD12", "dC2", "dD20", "dD21"];

impl PlantDual {
    /// Zero for every field of `plant`.
    pub fn zeros(plant: &Plant) -> Self {
        let z = |m: &Mat<f64>| Mat::zeros(m.nrows(), m.ncols());
        Self {
            a: z(&plant.a),
            b0: z(&plant.b0),
            b1: z(&plant.b1),
            b2: z(&plant.b2),
            c1: z(&plant.c1),
            d12: z(&plant.d12),
            c2: z(&plant.c2),
            d20: z(&plant.d20),
            d21: z(&plant.d21),
        }
    }

    /// The nine matrices, in the order of [`PLANT_FIELDS`].
    pub fn fields(&self) -> [MatRef<'_, f64>; 9] {
        [
            self.a.as_ref(),
            self.b0.as_ref(),
            self.b1.as_ref(),
            self.b2.as_ref(),
            self.c1.as_ref(),
            self.d12.as_ref(),
            self.c2.as_ref(),
            self.d20.as_ref(),
            self.d21.as_ref(),
        ]
    }

    /// Shapes of `plant` and finite entries; errors name the field as `dA`, `dB0`, ...
    pub fn check_fits(&self, plant: &Plant) -> Result<()> {
        let p = plant;
        let like = [&p.a, &p.b0, &p.b1, &p.b2, &p.c1, &p.d12, &p.c2, &p.d20, &p.d21].map(shape);
        check_all(&PLANT_FIELDS, &self.fields(), &like)
    }

    /// `sum over fields <self.f, other.f>`.
    pub fn dot(&self, other: &PlantDual) -> f64 {
        self.fields()
            .iter()
            .zip(other.fields())
            .map(|(u, v)| frobenius(*u, v))
            .sum()
    }

    /// `self += other`, field by field.
    pub fn add(&mut self, other: &PlantDual) {
        for (u, v) in self.fields_mut().into_iter().zip(other.fields()) {
            *u += v;
        }
    }

    /// `self *= s`, field by field.
    pub fn scale(&mut self, s: f64) {
        for u in self.fields_mut() {
            *u *= faer::Scale(s);
        }
    }

    fn fields_mut(&mut self) -> [&mut Mat<f64>; 9] {
        [
            &mut self.a,
            &mut self.b0,
            &mut self.b1,
            &mut self.b2,
            &mut self.c1,
            &mut self.d12,
            &mut self.c2,
            &mut self.d20,
            &mut self.d21,
        ]
    }
}

/// A tangent or cotangent of a [`Controller`]: `(Ak, Bk, Ck, Dk)`.
#[derive(Debug, Clone)]
pub struct ControllerDual {
    /// Of `Ak`.
    pub ak: Mat<f64>,
    /// Of `Bk`.
    pub bk: Mat<f64>,
    /// Of `Ck`.
    pub ck: Mat<f64>,
    /// Of `Dk`.
    pub dk: Mat<f64>,
}

/// The names of a controller's fields in the order of [`ControllerDual::fields`].
pub const CONTROLLER_FIELDS: [&str; 4] = ["dAk", "dBk", "dCk", "dDk"];

impl ControllerDual {
    /// Zero for every field of `k`.
    pub fn zeros(k: &Controller) -> Self {
        let z = |m: &Mat<f64>| Mat::zeros(m.nrows(), m.ncols());
        Self {
            ak: z(&k.ak),
            bk: z(&k.bk),
            ck: z(&k.ck),
            dk: z(&k.dk),
        }
    }

    /// The four matrices, in the order of [`CONTROLLER_FIELDS`].
    pub fn fields(&self) -> [MatRef<'_, f64>; 4] {
        [self.ak.as_ref(), self.bk.as_ref(), self.ck.as_ref(), self.dk.as_ref()]
    }

    /// Shapes of `k` and finite entries; errors name the field as `dAk`, ...
    pub fn check_fits(&self, k: &Controller) -> Result<()> {
        check_all(
            &CONTROLLER_FIELDS,
            &self.fields(),
            &[&k.ak, &k.bk, &k.ck, &k.dk].map(shape),
        )
    }

    /// `sum over fields <self.f, other.f>`.
    pub fn dot(&self, other: &ControllerDual) -> f64 {
        self.fields()
            .iter()
            .zip(other.fields())
            .map(|(u, v)| frobenius(*u, v))
            .sum()
    }
}

/// A closed loop's tangent or cotangent is a [`ClosedLoop`] of the same shapes.
pub(crate) fn check_closed_loop(dual: &ClosedLoop, cl: &ClosedLoop) -> Result<()> {
    let (n, nw, nd, nz) = (cl.a.nrows(), cl.b0.ncols(), cl.b1.ncols(), cl.c.nrows());
    check_closed_loop_dims(dual, n, nw, nd, nz)
}

/// [`check_closed_loop`] against the dimensions of a loop with `n` states, `nw` noise inputs,
/// `nd` adversary inputs and `nz` outputs (without forming the loop).
pub(crate) fn check_closed_loop_dims(dual: &ClosedLoop, n: usize, nw: usize, nd: usize, nz: usize) -> Result<()> {
    check_all(
        &["dAcl", "dB0cl", "dB1cl", "dCcl", "dD0cl", "dD1cl"],
        &closed_loop_fields(dual),
        &[(n, n), (n, nw), (n, nd), (nz, n), (nz, nw), (nz, nd)],
    )
}

/// `sum over fields <u.f, v.f>` of two closed loops of one shape.
pub fn closed_loop_dot(u: &ClosedLoop, v: &ClosedLoop) -> f64 {
    closed_loop_fields(u)
        .iter()
        .zip(closed_loop_fields(v))
        .map(|(a, b)| frobenius(*a, b))
        .sum()
}

/// A closed loop of zeros shaped like `cl` (a cotangent to accumulate into).
pub(crate) fn closed_loop_zeros(cl: &ClosedLoop) -> ClosedLoop {
    let z = |m: &Mat<f64>| Mat::zeros(m.nrows(), m.ncols());
    ClosedLoop {
        a: z(&cl.a),
        b0: z(&cl.b0),
        b1: z(&cl.b1),
        c: z(&cl.c),
        d0: z(&cl.d0),
        d1: z(&cl.d1),
    }
}

/// The six matrices of a closed loop (or of its tangent).
pub(crate) fn closed_loop_fields(cl: &ClosedLoop) -> [MatRef<'_, f64>; 6] {
    [
        cl.a.as_ref(),
        cl.b0.as_ref(),
        cl.b1.as_ref(),
        cl.c.as_ref(),
        cl.d0.as_ref(),
        cl.d1.as_ref(),
    ]
}

fn shape(m: &Mat<f64>) -> (usize, usize) {
    (m.nrows(), m.ncols())
}

fn check_all(names: &[&'static str], got: &[MatRef<'_, f64>], shapes: &[(usize, usize)]) -> Result<()> {
    for ((name, g), &(rows, cols)) in names.iter().zip(got).zip(shapes) {
        check::shape(name, *g, rows, cols)?;
        check::finite(name, *g)?;
    }
    Ok(())
}
