//! The core's [`Plant`] and [`Controller`] as Python objects (`advrob._core.Plant`,
//! `advrob._core.Controller`).
//!
//! Each wraps the validated Rust value: validation happens once, in the core's constructor,
//! and every later call hands the core the value itself (no matrices cross back). The getters
//! return read-only numpy copies. The kind is the core's [`PlantKind`]; its names are
//! [`PlantKind::name`] and the module constant `PLANT_KINDS`, from which `advrob.PlantKind`
//! is built.

use crate::convert::{to_mat, to_numpy_ro};
use crate::errors::to_pyerr;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use riccati::{Controller, Error, Plant, PlantKind};

type Arr<'py> = crate::convert::In<'py>;
type Out<'py> = Bound<'py, PyArray2<f64>>;

/// The kind named `kind` (`InvalidArgumentError` naming `kind` otherwise).
pub fn parse_kind(py: Python<'_>, kind: &str) -> PyResult<PlantKind> {
    kind.parse::<PlantKind>().map_err(|e| to_pyerr(py, e))
}

/// A validated discrete-time plant `(A, B0, B1, B2, C1, D12, C2, D20, D21)` and its kind.
#[pyclass(frozen, name = "Plant", module = "advrob._core")]
pub struct PyPlant(pub Plant);

#[pymethods]
impl PyPlant {
    /// Validate the nine matrices; the kind is inferred, or `kind` when the matrices have its
    /// structure (`riccati::Plant::with_kind`).
    #[new]
    #[pyo3(signature = (a, b0, b1, b2, c1, d12, c2, d20, d21, kind=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        a: Arr<'_>,
        b0: Arr<'_>,
        b1: Arr<'_>,
        b2: Arr<'_>,
        c1: Arr<'_>,
        d12: Arr<'_>,
        c2: Arr<'_>,
        d20: Arr<'_>,
        d21: Arr<'_>,
        kind: Option<&str>,
    ) -> PyResult<Self> {
        let m = [&a, &b0, &b1, &b2, &c1, &d12, &c2, &d20, &d21].map(to_mat);
        let [a, b0, b1, b2, c1, d12, c2, d20, d21] = m.each_ref().map(|m| m.as_ref());
        let plant = Plant::new(a, b0, b1, b2, c1, d12, c2, d20, d21).map_err(|e| to_pyerr(py, e))?;
        match kind {
            None => Ok(Self(plant)),
            Some(k) => Ok(Self(plant.with_kind(parse_kind(py, k)?).map_err(|e| to_pyerr(py, e))?)),
        }
    }

    /// State feedback with cost `x'Qx + u'Ru` (`riccati::Plant::state_feedback`).
    #[staticmethod]
    fn state_feedback(
        py: Python<'_>,
        a: Arr<'_>,
        b0: Arr<'_>,
        b1: Arr<'_>,
        b2: Arr<'_>,
        q: Arr<'_>,
        r: Arr<'_>,
    ) -> PyResult<Self> {
        let m = [&a, &b0, &b1, &b2, &q, &r].map(to_mat);
        let [a, b0, b1, b2, q, r] = m.each_ref().map(|m| m.as_ref());
        Plant::state_feedback(a, b0, b1, b2, q, r)
            .map(Self)
            .map_err(|e| to_pyerr(py, e))
    }

    /// State prediction, `B2 = I`, `C1 = I`, `D12 = 0` (`riccati::Plant::state_prediction`).
    #[staticmethod]
    fn state_prediction(
        py: Python<'_>,
        a: Arr<'_>,
        b0: Arr<'_>,
        b1: Arr<'_>,
        c2: Arr<'_>,
        d20: Arr<'_>,
        d21: Arr<'_>,
    ) -> PyResult<Self> {
        let m = [&a, &b0, &b1, &c2, &d20, &d21].map(to_mat);
        let [a, b0, b1, c2, d20, d21] = m.each_ref().map(|m| m.as_ref());
        Plant::state_prediction(a, b0, b1, c2, d20, d21)
            .map(Self)
            .map_err(|e| to_pyerr(py, e))
    }

    /// The same plant posed as `kind` (the core's one rule, `riccati::Plant::with_kind`).
    fn with_kind(&self, py: Python<'_>, kind: &str) -> PyResult<Self> {
        let kind = parse_kind(py, kind)?;
        self.0.clone().with_kind(kind).map(Self).map_err(|e| to_pyerr(py, e))
    }

    /// The kind's name: `"state_feedback"`, `"state_prediction"` or `"output_feedback"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.0.kind.name()
    }

    /// `A`, `nx x nx`.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.a.as_ref())
    }
    /// `B0`, `nx x nw`.
    #[getter(B0)]
    fn b0<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.b0.as_ref())
    }
    /// `B1`, `nx x nd`.
    #[getter(B1)]
    fn b1<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.b1.as_ref())
    }
    /// `B2`, `nx x nu`.
    #[getter(B2)]
    fn b2<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.b2.as_ref())
    }
    /// `C1`, `nz x nx`.
    #[getter(C1)]
    fn c1<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.c1.as_ref())
    }
    /// `D12`, `nz x nu`.
    #[getter(D12)]
    fn d12<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.d12.as_ref())
    }
    /// `C2`, `ny x nx`.
    #[getter(C2)]
    fn c2<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.c2.as_ref())
    }
    /// `D20`, `ny x nw`.
    #[getter(D20)]
    fn d20<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.d20.as_ref())
    }
    /// `D21`, `ny x nd`.
    #[getter(D21)]
    fn d21<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.d21.as_ref())
    }

    /// The dimensions `(nx, nu, ny, nw, nd, nz)`.
    #[getter]
    fn dims(&self) -> (usize, usize, usize, usize, usize, usize) {
        let p = &self.0;
        (p.nx(), p.nu(), p.ny(), p.nw(), p.nd(), p.nz())
    }

    /// Pickling: the matrices and the kind, rebuilt (and revalidated) by the constructor.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let p = &slf.get().0;
        let mats = [&p.a, &p.b0, &p.b1, &p.b2, &p.c1, &p.d12, &p.c2, &p.d20, &p.d21];
        let mut args: Vec<Bound<'py, PyAny>> = mats.iter().map(|m| to_numpy_ro(py, m.as_ref()).into_any()).collect();
        args.push(p.kind.name().into_pyobject(py)?.into_any());
        Ok((slf.get_type().into_any(), PyTuple::new(py, args)?))
    }
}

/// A validated LTI controller `x+ = A x + B y`, `u = C x + D y`.
#[pyclass(frozen, name = "Controller", module = "advrob._core")]
pub struct PyController(pub Controller);

/// The core names the controller's matrices `Ak`..`Dk`; Python's `Controller(A, B, C, D)`
/// names them `A`..`D`, so the error must too.
fn python_name(err: Error) -> Error {
    let rename = |n: &'static str| match n {
        "Ak" => "A",
        "Bk" => "B",
        "Ck" => "C",
        "Dk" => "D",
        other => other,
    };
    match err {
        Error::ShapeMismatch { name, expected, got } => Error::ShapeMismatch {
            name: rename(name),
            expected,
            got,
        },
        Error::NotFinite { name, row, col } => Error::NotFinite {
            name: rename(name),
            row,
            col,
        },
        other => other,
    }
}

#[pymethods]
impl PyController {
    /// Validate shapes (`A` square, `B` `nk x ny`, `C` `nu x nk`) and finiteness.
    #[new]
    fn new(py: Python<'_>, a: Arr<'_>, b: Arr<'_>, c: Arr<'_>, d: Arr<'_>) -> PyResult<Self> {
        let m = [&a, &b, &c, &d].map(to_mat);
        let [a, b, c, d] = m.each_ref().map(|m| m.as_ref());
        Controller::new(a, b, c, d)
            .map(Self)
            .map_err(|e| to_pyerr(py, python_name(e)))
    }

    /// The static gain `u = D y` (no controller state).
    #[staticmethod]
    #[pyo3(name = "static")]
    fn static_gain(py: Python<'_>, d: Arr<'_>) -> PyResult<Self> {
        Controller::static_gain(to_mat(&d).as_ref())
            .map(Self)
            .map_err(|e| to_pyerr(py, e))
    }

    /// `A`, `nk x nk`.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.ak.as_ref())
    }
    /// `B`, `nk x ny`.
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.bk.as_ref())
    }
    /// `C`, `nu x nk`.
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.ck.as_ref())
    }
    /// `D`, `nu x ny`.
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.dk.as_ref())
    }
    /// Number of controller states.
    #[getter]
    fn order(&self) -> usize {
        self.0.order()
    }

    /// Pickling: the four matrices, rebuilt by the constructor.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let k = &slf.get().0;
        let args = [&k.ak, &k.bk, &k.ck, &k.dk].map(|m| to_numpy_ro(py, m.as_ref()));
        Ok((slf.get_type().into_any(), PyTuple::new(py, args)?))
    }
}

/// A core controller as a new Python object.
pub fn controller_obj(py: Python<'_>, k: Controller) -> PyResult<Py<PyController>> {
    Py::new(py, PyController(k))
}
