//! numpy <-> faer conversion. Arrays arrive as float64 2-D arrays of any memory order (the
//! Python layer has already coerced dtypes and named the arguments); they are copied into
//! owned faer matrices so the solve can run with the GIL released.

use faer::{Mat, MatRef};
use numpy::ndarray::Array2;
use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods, ToPyArray};
use pyo3::prelude::*;

/// Copy a 2-D float64 numpy array (any strides) into an owned faer matrix.
pub fn to_mat(a: &PyReadonlyArray2<'_, f64>) -> Mat<f64> {
    let view = a.as_array();
    let (r, c) = (a.shape()[0], a.shape()[1]);
    Mat::from_fn(r, c, |i, j| view[[i, j]])
}

/// Copy a faer matrix into a new C-ordered numpy array.
///
/// Copied again into memory numpy allocates (`to_pyarray`) rather than handed over
/// (`into_pyarray`, which wraps the Rust buffer in a second Python object as the array's base):
/// one Python object per array instead of two.
pub fn to_numpy<'py>(py: Python<'py>, m: MatRef<'_, f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).to_pyarray(py)
}

/// [`to_numpy`], read-only: the getters of the boundary's objects hand out copies of immutable
/// values, and a writable copy would let `obj.x[0, 0] = 1` look as if it changed `obj`.
pub fn to_numpy_ro<'py>(py: Python<'py>, m: MatRef<'_, f64>) -> Bound<'py, PyArray2<f64>> {
    let arr = to_numpy(py, m);
    // A fresh array has no other borrows, so taking the write borrow cannot fail.
    match arr.try_readwrite() {
        Ok(rw) => (*rw.make_nonwriteable()).clone(),
        Err(_) => arr,
    }
}
