//! `dlyap_batch`: many Stein equations per call over `riccati::batch::dlyap_batch` (rayon, GIL
//! released, Ctrl-C honoured), for the vectorized paths of `advrob.jax`.

use crate::batch::{Stack, Stacked};
use crate::errors::{to_pyerr, to_pyerr_invalid};
use crate::solve::detached_parallel;
use numpy::{IntoPyArray, PyArray3, PyReadonlyArray3};
use pyo3::prelude::*;

/// Solve `X_i = A_i X_i A_i' + W_i` (`observability=False`) or `X_i = A_i' X_i A_i + W_i` for
/// stacks `A, W (k, n, n)`; returns `(X (k, n, n), errors)`, `errors[i]` the exception object of
/// a failed problem (its `X` is NaN) or `None`.
#[pyfunction]
#[pyo3(signature = (a, w, observability, threads))]
#[allow(clippy::type_complexity)]
pub fn dlyap_batch<'py>(
    py: Python<'py>,
    a: PyReadonlyArray3<'py, f64>,
    w: PyReadonlyArray3<'py, f64>,
    observability: bool,
    threads: Option<usize>,
) -> PyResult<(Bound<'py, PyArray3<f64>>, Vec<Option<Py<PyAny>>>)> {
    let (a, w) = (Stack::new(&a), Stack::new(&w));
    if a.len() != w.len() {
        return Err(to_pyerr_invalid(
            "W",
            format!("holds {} problems but A holds {}", w.len(), a.len()),
        ));
    }
    let problems: Vec<_> = (0..a.len()).map(|i| (a.get(i), w.get(i))).collect();
    let results = detached_parallel(py, || riccati::batch::dlyap_batch(&problems, observability, threads))?;
    let n = if a.len() == 0 { 0 } else { a.rows() };
    let mut x = Stacked::nan(a.len(), n, n);
    let mut errors = Vec::with_capacity(a.len());
    for (i, res) in results.into_iter().enumerate() {
        match res {
            Ok(sol) => {
                x.set(i, sol.x.as_ref());
                errors.push(None);
            }
            Err(e) => errors.push(Some(to_pyerr(py, e).into_value(py).into_any())),
        }
    }
    Ok((x.into_array().into_pyarray(py), errors))
}
