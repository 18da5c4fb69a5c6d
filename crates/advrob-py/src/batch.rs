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
use faer::MatRef;
use numpy::ndarray::{Array1, Array3};
use numpy::{IntoPyArray, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use riccati::batch::{self, DareProblem};
use riccati::DareOptions;
use riccati::StudyJob;
use std::borrow::Cow;

/// A stack of `len` matrices `(len, rows, cols)` read in place: the numpy buffer itself when it
/// is C-contiguous (as the stacks of `advrob.batch` are), one C-ordered copy otherwise. Matrix
/// `i` is a row-major view of its slice of the buffer, so a batch copies no matrix per problem
/// (a profile of a 200,000-problem batch put 11 % of its time in the page faults of the
/// per-problem `Mat`s this replaces).
pub(crate) struct Stack<'a> {
    data: Cow<'a, [f64]>,
    len: usize,
    rows: usize,
    cols: usize,
}

impl<'a> Stack<'a> {
    pub(crate) fn new(arr: &'a PyReadonlyArray3<'_, f64>) -> Self {
        let view = arr.as_array();
        let (len, rows, cols) = view.dim();
        let data = match arr.as_slice() {
            Ok(slice) if arr.is_c_contiguous() => Cow::Borrowed(slice),
            // Iteration of an ndarray view is in logical (C) order, whatever the strides.
            _ => Cow::Owned(view.iter().copied().collect()),
        };
        Self { data, len, rows, cols }
    }

    /// The number of matrices.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// The rows of each matrix.
    pub(crate) fn rows(&self) -> usize {
        self.rows
    }

    /// The columns of each matrix.
    pub(crate) fn cols(&self) -> usize {
        self.cols
    }

    /// Matrix `i`, `0 <= i < len`.
    pub(crate) fn get(&self, i: usize) -> MatRef<'_, f64> {
        let size = self.rows * self.cols;
        MatRef::from_row_major_slice(&self.data[i * size..(i + 1) * size], self.rows, self.cols)
    }
}

/// `k` matrices of `rows x cols`, written in place into one C-ordered buffer, NaN where none
/// was written: the stacked outputs of a batch.
pub(crate) struct Stacked {
    data: Vec<f64>,
    len: usize,
    rows: usize,
    cols: usize,
}

impl Stacked {
    pub(crate) fn nan(k: usize, rows: usize, cols: usize) -> Self {
        Self {
            data: vec![f64::NAN; k * rows * cols],
            len: k,
            rows,
            cols,
        }
    }

    /// Matrix `i` := `m` (`rows x cols`).
    pub(crate) fn set(&mut self, i: usize, m: MatRef<'_, f64>) {
        let (rows, cols) = (self.rows, self.cols);
        let out = &mut self.data[i * rows * cols..(i + 1) * rows * cols];
        for r in 0..rows {
            for c in 0..cols {
                out[r * cols + c] = m[(r, c)];
            }
        }
    }

    /// The `(k, rows, cols)` array.
    pub(crate) fn into_array(self) -> Array3<f64> {
        let shape = (self.len, self.rows, self.cols);
        // The buffer holds exactly `len * rows * cols` entries by construction.
        Array3::from_shape_vec(shape, self.data).unwrap_or_else(|_| Array3::from_elem(shape, f64::NAN))
    }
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
    let (a, b, q, r) = (Stack::new(&a), Stack::new(&b), Stack::new(&q), Stack::new(&r));
    let s = s.as_ref().map(Stack::new);
    let k = a.len();
    // `S` too: a shorter stack was an index out of bounds (a `PanicException`), a longer one
    // silently cut.
    let s_len = s.as_ref().map_or(k, Stack::len);
    for (name, len) in [("B", b.len()), ("Q", q.len()), ("R", r.len()), ("S", s_len)] {
        if len != k {
            return Err(to_pyerr_invalid(name, format!("holds {len} problems but A holds {k}")));
        }
    }
    let mut opts = DareOptions::default();
    opts.residual_tol = residual_tol;
    opts.method = crate::parse_method(method)?;
    opts.maximizer_inputs = maximizer_inputs;
    let problem = |i: usize| DareProblem {
        a: a.get(i),
        b: b.get(i),
        q: q.get(i),
        r: r.get(i),
        s: s.as_ref().map(|s| s.get(i)),
    };
    let (n, m) = if k == 0 { (0, 0) } else { (a.rows(), b.cols()) };
    let mut x = Stacked::nan(k, n, n);
    let mut gain = Stacked::nan(k, m, n);
    let mut residual = vec![f64::NAN; k];
    let mut radius = vec![f64::NAN; k];
    let mut ok = vec![false; k];
    let failed = if n >= 1 && m >= 1 {
        // Each solution written into its place as it is found (batch::dare_batch_into).
        let out = batch::DareOutputs {
            x: &mut x.data,
            gain: &mut gain.data,
            residual: &mut residual,
            spectral_radius: &mut radius,
            ok: &mut ok,
        };
        detached_parallel(py, || batch::dare_batch_into((n, m), problem, &opts, threads, out))?
    } else {
        // No state or no input: every problem is refused by `dare`'s validation, by name.
        let problems: Vec<DareProblem<'_>> = (0..k).map(problem).collect();
        let results = detached_parallel(py, || batch::dare_batch(&problems, &opts, threads))?;
        let mut failed = Vec::new();
        for (i, res) in results.into_iter().enumerate() {
            match res {
                Ok(sol) => (residual[i], radius[i], ok[i]) = (sol.residual, sol.spectral_radius, true),
                Err(e) => failed.push((i, e)),
            }
        }
        failed
    };
    let mut errors: Vec<Option<Py<PyAny>>> = (0..k).map(|_| None).collect();
    for (i, e) in failed {
        errors[i] = Some(to_pyerr(py, e).into_value(py).into_any());
    }
    let vector = |v: Vec<f64>| Array1::from_vec(v).into_pyarray(py).into_any().unbind();
    Ok(PyDareBatch {
        x: x.into_array().into_pyarray(py).into_any().unbind(),
        gain: gain.into_array().into_pyarray(py).into_any().unbind(),
        residual: vector(residual),
        spectral_radius: vector(radius),
        ok: Array1::from_vec(ok).into_pyarray(py).into_any().unbind(),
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
