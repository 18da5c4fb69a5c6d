//! Batch entry points over `riccati::batch`: many problems per call, rayon across problems, the
//! GIL released while they run.
//!
//! Work is cut into chunks; between chunks the GIL is taken back to check for signals, so a
//! Ctrl-C interrupts a long batch within one chunk's time instead of after the whole batch.
//! Failures do not abort the batch: each problem's error comes back as an exception object in
//! the `errors` list (`None` where the solve succeeded) and the Python layer decides whether to
//! raise.

use crate::control::{fill_robust_design, kind_name, plant_from, PlantArgs};
use crate::errors::{to_pyerr, to_pyerr_invalid};
use faer::Mat;
use numpy::ndarray::{Array1, Array3, ArrayView3, Axis};
use numpy::{IntoPyArray, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use riccati::batch::{self, DareProblem, DesignJob};
use riccati::DareOptions;

/// Problems per GIL release: small enough that Ctrl-C is honoured promptly, large enough that
/// both workers stay busy between checks.
const DARE_CHUNK: usize = 512;
const DESIGN_CHUNK: usize = 32;

fn mats(view: ArrayView3<'_, f64>) -> Vec<Mat<f64>> {
    view.axis_iter(Axis(0))
        .map(|m| Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[[i, j]]))
        .collect()
}

/// Run `solve` over `0..len` in chunks with the GIL released, checking signals in between.
fn chunked<R: Send>(
    py: Python<'_>,
    len: usize,
    chunk: usize,
    solve: impl Fn(std::ops::Range<usize>) -> riccati::Result<Vec<R>> + Sync,
) -> PyResult<Vec<R>> {
    let mut out = Vec::with_capacity(len);
    let mut start = 0;
    while start < len {
        let range = start..(start + chunk).min(len);
        start = range.end;
        out.extend(py.detach(|| solve(range)).map_err(|e| to_pyerr(py, e))?);
        py.check_signals()?;
    }
    Ok(out)
}

/// Solve `k` DAREs given as stacks `A (k, n, n)`, `B (k, n, m)`, `Q (k, n, n)`, `R (k, m, m)`,
/// `S (k, n, m)`; returns `{x, gain, residual, spectral_radius, ok, errors}`.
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
) -> PyResult<Bound<'py, PyDict>> {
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
    let results = chunked(py, k, DARE_CHUNK, |range| {
        batch::dare_batch(&problems[range], &opts, threads)
    })?;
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
    let d = PyDict::new(py);
    d.set_item("x", x.into_pyarray(py))?;
    d.set_item("gain", gain.into_pyarray(py))?;
    d.set_item("residual", residual.into_pyarray(py))?;
    d.set_item("spectral_radius", radius.into_pyarray(py))?;
    d.set_item("ok", ok.into_pyarray(py))?;
    d.set_item("errors", errors)?;
    Ok(d)
}

/// Algorithm 2 designs with their evaluation for a list of `(plant, kind, eps, eps_eval)`;
/// returns one dict or exception object per job, in order.
#[pyfunction]
#[pyo3(signature = (plants, kinds, eps, eps_eval, rel_tol, threads))]
pub fn design_batch<'py>(
    py: Python<'py>,
    plants: Vec<PlantArgs<'py>>,
    kinds: Vec<String>,
    eps: Vec<f64>,
    eps_eval: Vec<Option<f64>>,
    rel_tol: f64,
    threads: Option<usize>,
) -> PyResult<Vec<Py<PyAny>>> {
    let k = plants.len();
    for (name, len) in [("kinds", kinds.len()), ("eps", eps.len()), ("eps_eval", eps_eval.len())] {
        if len != k {
            return Err(to_pyerr_invalid(name, format!("has {len} entries but plants has {k}")));
        }
    }
    // Plants that fail validation become that job's error; the rest run.
    let built: Vec<PyResult<riccati::Plant>> = plants.iter().zip(&kinds).map(|(p, kd)| plant_from(py, p, kd)).collect();
    let runnable: Vec<(usize, DesignJob<'_>)> = built
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            p.as_ref().ok().map(|plant| {
                (
                    i,
                    DesignJob {
                        plant,
                        eps: eps[i],
                        eps_eval: eps_eval[i],
                        rel_tol,
                    },
                )
            })
        })
        .collect();
    let jobs: Vec<DesignJob<'_>> = runnable.iter().map(|(_, j)| *j).collect();
    let mut results = chunked(py, jobs.len(), DESIGN_CHUNK, |range| {
        batch::design_batch(&jobs[range], threads)
    })?
    .into_iter();
    let mut out: Vec<Py<PyAny>> = Vec::with_capacity(k);
    for (i, plant) in built.into_iter().enumerate() {
        let obj = match plant {
            Err(e) => e.into_value(py).into_any(),
            Ok(p) => match results.next() {
                Some(Ok(point)) => point_dict(py, &point, kind_name(p.kind), eps[i])?.into_any().unbind(),
                Some(Err(e)) => to_pyerr(py, e).into_value(py).into_any(),
                None => unreachable_result(py)?,
            },
        };
        out.push(obj);
    }
    Ok(out)
}

/// The results are one per runnable job by construction; should that ever break, say so as
/// an exception rather than panicking across the boundary.
fn unreachable_result(py: Python<'_>) -> PyResult<Py<PyAny>> {
    Err(to_pyerr(
        py,
        riccati::Error::InvalidArgument {
            name: "plants",
            reason: "internal: batch returned fewer results than jobs".into(),
        },
    ))
}

fn point_dict<'py>(py: Python<'py>, p: &batch::DesignPoint, kind: &str, eps: f64) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    fill_robust_design(py, &out, &p.design)?;
    out.set_item("kind", kind)?;
    out.set_item("eps", eps)?;
    out.set_item("nominal_cost", p.nominal_cost)?;
    match &p.adversarial_cost {
        Some(ac) => {
            out.set_item("adversarial_cost", ac.cost)?;
            out.set_item("adversarial_gamma", ac.gamma)?;
            out.set_item("adversarial_at_boundary", ac.at_boundary)?;
        }
        None => out.set_item("adversarial_cost", py.None())?,
    }
    Ok(out)
}
