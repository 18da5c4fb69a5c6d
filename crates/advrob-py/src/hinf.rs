//! Discrete H-infinity synthesis (`riccati::hinf`): the core's [`GeneralizedPlant`] as
//! `advrob._core.GeneralizedPlant` (validated once; read-only getters) and the design as
//! `advrob._core.HinfDesign`.

use crate::convert::{to_mat, to_numpy_ro};
use crate::errors::{to_pyerr, to_pyerr_invalid};
use crate::plant::{controller_obj, PyController, PyPlant};
use crate::results::steps;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use riccati::bisection::Bracket;
use riccati::{Disturbance, GeneralizedPlant, HinfController};

type Arr<'py> = crate::convert::In<'py>;
type Out<'py> = Bound<'py, PyArray2<f64>>;

/// A validated standard-form plant `(A, B1, B2, C1, C2, D11, D12, D21, D22)`.
#[pyclass(frozen, name = "GeneralizedPlant", module = "advrob._core")]
pub struct PyGeneralizedPlant(pub GeneralizedPlant);

fn disturbance(name: &str) -> PyResult<Disturbance> {
    match name {
        "adversary" => Ok(Disturbance::Adversary),
        "noise_and_adversary" => Ok(Disturbance::NoiseAndAdversary),
        other => Err(to_pyerr_invalid(
            "disturbance",
            format!("must be 'adversary' or 'noise_and_adversary', got {other:?}"),
        )),
    }
}

#[pymethods]
impl PyGeneralizedPlant {
    /// Validate shapes, finiteness and the rank conditions on `D12` and `D21`.
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        a: Arr<'_>,
        b1: Arr<'_>,
        b2: Arr<'_>,
        c1: Arr<'_>,
        c2: Arr<'_>,
        d11: Arr<'_>,
        d12: Arr<'_>,
        d21: Arr<'_>,
        d22: Arr<'_>,
    ) -> PyResult<Self> {
        let m = [&a, &b1, &b2, &c1, &c2, &d11, &d12, &d21, &d22].map(to_mat);
        let [a, b1, b2, c1, c2, d11, d12, d21, d22] = m.each_ref().map(|m| m.as_ref());
        GeneralizedPlant::new(a, b1, b2, c1, c2, d11, d12, d21, d22)
            .map(Self)
            .map_err(|e| to_pyerr(py, e))
    }

    /// The standard form of a plant; `disturbance` is "adversary" or "noise_and_adversary".
    #[staticmethod]
    fn from_plant(py: Python<'_>, p: PyRef<'_, PyPlant>, disturbance: &str) -> PyResult<Self> {
        let (plant, which) = (&p.0, self::disturbance(disturbance)?);
        crate::solve::detached(py, || GeneralizedPlant::from_plant(plant, which)).map(Self)
    }

    /// `A`.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.a.as_ref())
    }
    /// `B1`.
    #[getter(B1)]
    fn b1<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.b1.as_ref())
    }
    /// `B2`.
    #[getter(B2)]
    fn b2<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.b2.as_ref())
    }
    /// `C1`.
    #[getter(C1)]
    fn c1<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.c1.as_ref())
    }
    /// `C2`.
    #[getter(C2)]
    fn c2<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.c2.as_ref())
    }
    /// `D11`.
    #[getter(D11)]
    fn d11<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.d11.as_ref())
    }
    /// `D12`.
    #[getter(D12)]
    fn d12<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.d12.as_ref())
    }
    /// `D21`.
    #[getter(D21)]
    fn d21<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.d21.as_ref())
    }
    /// `D22`.
    #[getter(D22)]
    fn d22<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.0.d22.as_ref())
    }

    /// Pickling: the nine matrices, rebuilt (and revalidated) by the constructor.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let g = &slf.get().0;
        let mats = [&g.a, &g.b1, &g.b2, &g.c1, &g.c2, &g.d11, &g.d12, &g.d21, &g.d22];
        let args = mats.map(|m| to_numpy_ro(py, m.as_ref()));
        Ok((slf.get_type().into_any(), PyTuple::new(py, args)?))
    }
}

/// A verified central H-infinity controller, with the gamma-iteration's bracket when it came
/// from `hinf_synthesis`.
#[pyclass(frozen, name = "HinfDesign", module = "advrob._core")]
pub struct PyHinfDesign {
    design: HinfController,
    /// The gamma-iteration's bracket (`None` for a design at a given level).
    search: Option<Bracket>,
}

#[allow(non_snake_case)]
#[pymethods]
impl PyHinfDesign {
    /// The central controller.
    #[getter]
    fn controller(&self, py: Python<'_>) -> PyResult<Py<PyController>> {
        controller_obj(py, self.design.controller.clone())
    }
    /// The level it was designed for.
    #[getter]
    fn gamma(&self) -> f64 {
        self.design.gamma
    }
    /// The closed loop's H-infinity norm (an upper bound).
    #[getter]
    fn closed_loop_norm(&self) -> f64 {
        self.design.closed_loop_norm
    }
    /// Of the closed loop.
    #[getter]
    fn spectral_radius(&self) -> f64 {
        self.design.spectral_radius
    }
    /// The control Riccati solution.
    #[getter]
    fn X<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.design.x.as_ref())
    }
    /// The estimation Riccati solution.
    #[getter]
    fn Z<'py>(&self, py: Python<'py>) -> Out<'py> {
        to_numpy_ro(py, self.design.z.as_ref())
    }
    /// The largest level found infeasible (`None` for a design at a given level).
    #[getter]
    fn gamma_lo(&self) -> Option<f64> {
        self.search.as_ref().map(|b| b.lo)
    }
    /// Every level tried with the bracket after it (empty for a design at a given level).
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.search.as_ref().map(|b| steps(&b.history)).unwrap_or_default())
    }
    /// Every field by name, in one call (as the other results' `_fields`).
    fn _fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("controller", self.controller(py)?)?;
        d.set_item("gamma", self.gamma())?;
        d.set_item("closed_loop_norm", self.closed_loop_norm())?;
        d.set_item("spectral_radius", self.spectral_radius())?;
        d.set_item("X", self.X(py))?;
        d.set_item("Z", self.Z(py))?;
        d.set_item("gamma_lo", self.gamma_lo())?;
        d.set_item("history", self.history(py)?)?;
        Ok(d)
    }
}

/// The verified central H-infinity controller at gamma.
#[pyfunction]
pub fn hinf_controller(py: Python<'_>, g: PyRef<'_, PyGeneralizedPlant>, gamma: f64) -> PyResult<PyHinfDesign> {
    let plant = &g.0;
    let design = crate::solve::detached(py, || riccati::hinf_controller(plant, gamma))?;
    Ok(PyHinfDesign { design, search: None })
}

/// The gamma-iteration: the design at the near-optimal level, its bracket and history.
#[pyfunction]
pub fn hinf_synthesis(py: Python<'_>, g: PyRef<'_, PyGeneralizedPlant>, rel_tol: f64) -> PyResult<PyHinfDesign> {
    let plant = &g.0;
    let s = crate::solve::detached(py, || riccati::hinf_synthesis(plant, rel_tol))?;
    Ok(PyHinfDesign {
        design: s.design,
        search: Some(s.bracket),
    })
}
