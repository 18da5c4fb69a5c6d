//! `dlyap_batch`: many Stein equations per call over `riccati::batch::dlyap_batch` (rayon, GIL
//! released, Ctrl-C honoured), for the vectorized paths of `advrob.jax`.

use crate::batch::mats;
use crate::errors::{to_pyerr, to_pyerr_invalid};
use crate::solve::detached_parallel;
use numpy::ndarray::{Array3, Axis};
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
    let (a, w) = (mats(a.as_array()), mats(w.as_array()));
    if a.len() != w.len() {
        return Err(to_pyerr_invalid(
            "W",
            format!("holds {} problems but A holds {}", w.len(), a.len()),
        ));
    }
    let problems: Vec<_> = a.iter().zip(&w).map(|(a, w)| (a.as_ref(), w.as_ref())).collect();
    let results = detached_parallel(py, || riccati::batch::dlyap_batch(&problems, observability, threads))?;
    let n = a.first().map_or(0, |m| m.nrows());
    let mut x = Array3::from_elem((a.len(), n, n), f64::NAN);
    let mut errors = Vec::with_capacity(a.len());
    for (i, res) in results.into_iter().enumerate() {
        match res {
            Ok(sol) => {
                x.index_axis_mut(Axis(0), i)
                    .indexed_iter_mut()
                    .for_each(|((r, c), v)| *v = sol.x[(r, c)]);
                errors.push(None);
            }
            Err(e) => errors.push(Some(to_pyerr(py, e).into_value(py).into_any())),
        }
    }
    Ok((x.into_pyarray(py), errors))
}
