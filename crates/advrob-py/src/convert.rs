//! numpy <-> faer conversion. Arrays arrive as float64 2-D arrays of any memory order (the
//! Python layer has already coerced dtypes and named the arguments); they are copied into
//! owned faer matrices so the solve can run with the GIL released.
//!
//! Inputs are taken as plain array references ([`In`]), not numpy's borrow-checked
//! `PyReadonlyArray2`: each is copied at once, with the GIL held, so no Python code can write
//! to it meanwhile, and the copy is what the solve reads; the borrow checker's registration and
//! release (a shared hash map, per argument and call) would guard nothing here.

use faer::{Mat, MatRef};
use numpy::ndarray::Array2;
use numpy::{PyArray2, PyArrayMethods, ToPyArray};
use pyo3::prelude::*;

/// A 2-D float64 numpy array argument, read only through [`to_mat`].
pub type In<'py> = Bound<'py, PyArray2<f64>>;

/// Copy a 2-D float64 numpy array (any strides) into an owned faer matrix.
pub fn to_mat(a: &In<'_>) -> Mat<f64> {
    // numpy's own copy under the GIL (`to_owned_array`: no borrow registration).
    let owned = a.to_owned_array();
    let (r, c) = owned.dim();
    Mat::from_fn(r, c, |i, j| owned[[i, j]])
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
