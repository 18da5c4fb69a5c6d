//! Batch entry points over `riccati::batch`: many problems per call, rayon across problems, the
//! GIL released while they run.
//!
//! The batch runs under a stop token while the calling thread polls for signals
//! ([`crate::solve::detached_parallel`]), so a Ctrl-C stops every worker within about one poll
//! interval plus the problem iteration in flight, however long each problem is.
//! Failures do not abort the batch: each problem's error comes back as an exception object in
//! the `errors` list (`None` where the solve succeeded) and the Python layer decides whether to
//! raise.

use crate::errors::{to_pyerr, to_pyerr_invalid};
use crate::plant::PyPlant;
use crate::results::{exception, PyStudyPoint};
use crate::solve::detached_parallel;
use faer::Mat;
use numpy::ndarray::{Array1, Array3, ArrayView3, Axis};
use numpy::{IntoPyArray, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use riccati::batch::{self, DareProblem};
use riccati::DareOptions;
use riccati::StudyJob;

pub(crate) fn mats(view: ArrayView3<'_, f64>) -> Vec<Mat<f64>> {
    view.axis_iter(Axis(0))
        .map(|m| Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[[i, j]]))
        .collect()
}

/// Solve `k` DAREs given as stacks `A (k, n, n)`, `B (k, n, m)`, `Q (k, n, n)`, `R (k, m, m)`,
/// `S (k, n, m)`; returns the stacked solutions, `NaN` where a problem failed.
#[pyfunction]
#[pyo3(signature = (a, b, q, r, s, residual_tol, method, maximizer_inputs, threads))]
#[allow(clippy::too_many_arguments)]
pub fn dare_batch<'py>(
    py: Python<'py>,
    a: PyReadonlyArray3<'py, f64>,
    b: PyReadonlyArray3<'py, f64>,
    q: PyReadonlyArray3<'py, f64>,
    r: PyReadonlyArray3<'py, f64>,
    s: Option<PyReadonlyArray3<'py, f64>>,
    residual_tol: f64,
    method: &str,
    maximizer_inputs: Option<usize>,
    threads: Option<usize>,
) -> PyResult<PyDareBatch> {
    let (a, b, q, r) = (
        mats(a.as_array()),
        mats(b.as_array()),
        mats(q.as_array()),
        mats(r.as_array()),
    );
    let s = s.map(|s| mats(s.as_array()));
    let k = a.len();
    for (name, len) in [("B", b.len()), ("Q", q.len()), ("R", r.len())] {
        if len != k {
            return Err(to_pyerr_invalid(name, format!("holds {len} problems but A holds {k}")));
        }
    }
    let mut opts = DareOptions::default();
    opts.residual_tol = residual_tol;
    opts.method = crate::parse_method(method)?;
    opts.maximizer_inputs = maximizer_inputs;
    let problems: Vec<DareProblem<'_>> = (0..k)
        .map(|i| DareProblem {
            a: a[i].as_ref(),
            b: b[i].as_ref(),
            q: q[i].as_ref(),
            r: r[i].as_ref(),
            s: s.as_ref().map(|s| s[i].as_ref()),
        })
        .collect();
    let results = detached_parallel(py, || batch::dare_batch_fast(&problems, &opts, threads))?;
    let (n, m) = (a.first().map_or(0, |m| m.nrows()), b.first().map_or(0, |m| m.ncols()));
    let mut x = Array3::from_elem((k, n, n), f64::NAN);
    let mut gain = Array3::from_elem((k, m, n), f64::NAN);
    let mut residual = Array1::from_elem(k, f64::NAN);
    let mut radius = Array1::from_elem(k, f64::NAN);
    let mut ok = Array1::from_elem(k, false);
    let mut errors: Vec<Option<Py<PyAny>>> = Vec::with_capacity(k);
    for (i, res) in results.into_iter().enumerate() {
        match res {
            Ok(sol) => {
                x.index_axis_mut(Axis(0), i)
                    .indexed_iter_mut()
                    .for_each(|((r, c), v)| *v = sol.x[(r, c)]);
                gain.index_axis_mut(Axis(0), i)
                    .indexed_iter_mut()
                    .for_each(|((r, c), v)| *v = sol.gain[(r, c)]);
                residual[i] = sol.residual;
                radius[i] = sol.spectral_radius;
                ok[i] = true;
                errors.push(None);
            }
            Err(e) => errors.push(Some(to_pyerr(py, e).into_value(py).into_any())),
        }
    }
    Ok(PyDareBatch {
        x: x.into_pyarray(py).into_any().unbind(),
        gain: gain.into_pyarray(py).into_any().unbind(),
        residual: residual.into_pyarray(py).into_any().unbind(),
        spectral_radius: radius.into_pyarray(py).into_any().unbind(),
        ok: ok.into_pyarray(py).into_any().unbind(),
        errors,
    })
}

/// `k` DARE solutions stacked (`x (k, n, n)`, `gain (k, m, n)`, `residual (k,)`,
/// `spectral_radius (k,)`, `ok (k,)`), with each failed problem's exception in `errors`.
#[pyclass(frozen, name = "DareBatch", module = "advrob._core")]
pub struct PyDareBatch {
    /// Solutions, `NaN` where `ok` is false.
    #[pyo3(get)]
    x: Py<PyAny>,
    /// Gains, `NaN` where `ok` is false.
    #[pyo3(get)]
    gain: Py<PyAny>,
    /// Relative residuals.
    #[pyo3(get)]
    residual: Py<PyAny>,
    /// Closed-loop spectral radii.
    #[pyo3(get)]
    spectral_radius: Py<PyAny>,
    /// Which problems were solved.
    #[pyo3(get)]
    ok: Py<PyAny>,
    /// Each problem's exception, `None` where solved.
    #[pyo3(get)]
    errors: Vec<Option<Py<PyAny>>>,
}

#[pymethods]
impl PyDareBatch {
    /// Every field by name, in one call (as the other results' `_fields`).
    fn _fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("x", &self.x)?;
        d.set_item("gain", &self.gain)?;
        d.set_item("residual", &self.residual)?;
        d.set_item("spectral_radius", &self.spectral_radius)?;
        d.set_item("ok", &self.ok)?;
        d.set_item("errors", &self.errors)?;
        Ok(d)
    }
}

/// The study engine over many jobs (`riccati::study::study_batch`): job `i` designs for
/// `eps[i]` on `plants[i]` and evaluates at `eval_budgets[i]`; returns one `StudyPoint` or
/// exception object per job, in order.
#[pyfunction]
#[pyo3(signature = (plants, eps, eval_budgets, rel_tol, threads))]
pub fn study_batch(
    py: Python<'_>,
    plants: Vec<PyRef<'_, PyPlant>>,
    eps: Vec<f64>,
    eval_budgets: Vec<Vec<f64>>,
    rel_tol: f64,
    threads: Option<usize>,
) -> PyResult<Vec<Py<PyAny>>> {
    let k = plants.len();
    for (name, len) in [("eps", eps.len()), ("eval_budgets", eval_budgets.len())] {
        if len != k {
            return Err(to_pyerr_invalid(name, format!("has {len} entries but plants has {k}")));
        }
    }
    let jobs: Vec<StudyJob<'_>> = (0..k)
        .map(|i| StudyJob {
            plant: &plants[i].0,
            eps: eps[i],
            eval_budgets: &eval_budgets[i],
            rel_tol,
        })
        .collect();
    let results = detached_parallel(py, || riccati::study::study_batch(&jobs, threads))?;
    results
        .into_iter()
        .map(|r| match r {
            Ok(point) => Ok(Py::new(py, PyStudyPoint(point))?.into_any()),
            Err(e) => Ok(exception(py, &e)),
        })
        .collect()
}
