//! Derivatives of the DARE and Stein solves (`riccati::sensitivity`) for the numpy interface:
//! each call runs the verified forward solve and then one verified Stein solve on its loop.

use crate::convert::In;
use crate::convert::{to_mat, to_numpy};
use crate::parse_method;
use crate::solve::detached;
use faer::Mat;
use numpy::PyArray2;
use pyo3::prelude::*;
use riccati::sensitivity::{dare_jvp, dare_vjp, dlyap_jvp, dlyap_vjp, DareData, DareTangent};
use riccati::DareOptions;

type Array<'py> = Bound<'py, PyArray2<f64>>;

/// The DARE's data and options, converted once.
struct Dare {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    s: Option<Mat<f64>>,
    opts: DareOptions,
}

impl Dare {
    fn new(data: [&In<'_>; 4], s: Option<&In<'_>>, tol: f64, method: &str, maximizer: Option<usize>) -> PyResult<Self> {
        let mut opts = DareOptions::default();
        opts.residual_tol = tol;
        opts.method = parse_method(method)?;
        opts.maximizer_inputs = maximizer;
        Ok(Self {
            a: to_mat(data[0]),
            b: to_mat(data[1]),
            q: to_mat(data[2]),
            r: to_mat(data[3]),
            s: s.map(to_mat),
            opts,
        })
    }

    fn data(&self) -> DareData<'_> {
        DareData {
            a: self.a.as_ref(),
            b: self.b.as_ref(),
            q: self.q.as_ref(),
            r: self.r.as_ref(),
            s: self.s.as_ref().map(|s| s.as_ref()),
        }
    }

    fn solve(&self) -> riccati::Result<riccati::DareSolution> {
        let d = self.data();
        riccati::dare(d.a, d.b, d.q, d.r, d.s, &self.opts)
    }
}

/// `(X, K, dX, dK)`: the DARE's solution and its derivative along `(dA, dB, dQ, dR, dS)`.
#[pyfunction]
#[pyo3(name = "dare_jvp", signature = (a, b, q, r, s, da, db, dq, dr, ds, residual_tol, method, maximizer_inputs))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn dare_jvp_py<'py>(
    py: Python<'py>,
    a: In<'py>,
    b: In<'py>,
    q: In<'py>,
    r: In<'py>,
    s: Option<In<'py>>,
    da: In<'py>,
    db: In<'py>,
    dq: In<'py>,
    dr: In<'py>,
    ds: Option<In<'py>>,
    residual_tol: f64,
    method: &str,
    maximizer_inputs: Option<usize>,
) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
    let p = Dare::new([&a, &b, &q, &r], s.as_ref(), residual_tol, method, maximizer_inputs)?;
    let t = [to_mat(&da), to_mat(&db), to_mat(&dq), to_mat(&dr)];
    let ts = ds.as_ref().map(to_mat);
    let (sol, d) = detached(py, || {
        let sol = p.solve()?;
        let tangent = DareTangent {
            a: t[0].as_ref(),
            b: t[1].as_ref(),
            q: t[2].as_ref(),
            r: t[3].as_ref(),
            s: ts.as_ref().map(|s| s.as_ref()),
        };
        let d = dare_jvp(p.data(), &sol, &tangent)?;
        Ok((sol, d))
    })?;
    Ok((
        to_numpy(py, sol.x.as_ref()),
        to_numpy(py, sol.gain.as_ref()),
        to_numpy(py, d.x.as_ref()),
        to_numpy(py, d.gain.as_ref()),
    ))
}

/// `(X, K, A_bar, B_bar, Q_bar, R_bar, S_bar)`: the DARE's solution and the cotangents of its
/// data for the cotangents `X_bar` (and `gain_bar`) of `X` (and `K`).
#[pyfunction]
#[pyo3(name = "dare_vjp", signature = (a, b, q, r, s, x_bar, gain_bar, residual_tol, method, maximizer_inputs))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn dare_vjp_py<'py>(
    py: Python<'py>,
    a: In<'py>,
    b: In<'py>,
    q: In<'py>,
    r: In<'py>,
    s: Option<In<'py>>,
    x_bar: In<'py>,
    gain_bar: Option<In<'py>>,
    residual_tol: f64,
    method: &str,
    maximizer_inputs: Option<usize>,
) -> PyResult<Vec<Array<'py>>> {
    let p = Dare::new([&a, &b, &q, &r], s.as_ref(), residual_tol, method, maximizer_inputs)?;
    let (xb, kb) = (to_mat(&x_bar), gain_bar.as_ref().map(to_mat));
    let (sol, c) = detached(py, || {
        let sol = p.solve()?;
        let c = dare_vjp(p.data(), &sol, xb.as_ref(), kb.as_ref().map(|k| k.as_ref()))?;
        Ok((sol, c))
    })?;
    Ok([&sol.x, &sol.gain, &c.a, &c.b, &c.q, &c.r, &c.s]
        .iter()
        .map(|m| to_numpy(py, m.as_ref()))
        .collect())
}

/// `(X, dX)` for `X = A X A' + W` along `(dA, dW)`.
#[pyfunction]
#[pyo3(name = "dlyap_jvp")]
pub fn dlyap_jvp_py<'py>(
    py: Python<'py>,
    a: In<'py>,
    w: In<'py>,
    da: In<'py>,
    dw: In<'py>,
) -> PyResult<(Array<'py>, Array<'py>)> {
    let (a, w, da, dw) = (to_mat(&a), to_mat(&w), to_mat(&da), to_mat(&dw));
    let (sol, d) = detached(py, || {
        let sol = riccati::dlyap(a.as_ref(), w.as_ref())?;
        let d = dlyap_jvp(a.as_ref(), &sol, da.as_ref(), dw.as_ref())?;
        Ok((sol, d))
    })?;
    Ok((to_numpy(py, sol.x.as_ref()), to_numpy(py, d.x.as_ref())))
}

/// `(X, A_bar, W_bar)` for `X = A X A' + W` and the cotangent `X_bar`.
#[pyfunction]
#[pyo3(name = "dlyap_vjp")]
pub fn dlyap_vjp_py<'py>(
    py: Python<'py>,
    a: In<'py>,
    w: In<'py>,
    x_bar: In<'py>,
) -> PyResult<(Array<'py>, Array<'py>, Array<'py>)> {
    let (a, w, xb) = (to_mat(&a), to_mat(&w), to_mat(&x_bar));
    let (sol, (ab, wb)) = detached(py, || {
        let sol = riccati::dlyap(a.as_ref(), w.as_ref())?;
        let c = dlyap_vjp(a.as_ref(), &sol, xb.as_ref())?;
        Ok((sol, c))
    })?;
    Ok((
        to_numpy(py, sol.x.as_ref()),
        to_numpy(py, ab.as_ref()),
        to_numpy(py, wb.as_ref()),
    ))
}

/// Add this module's functions to `advrob._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dare_jvp_py, m)?)?;
    m.add_function(wrap_pyfunction!(dare_vjp_py, m)?)?;
    m.add_function(wrap_pyfunction!(dlyap_jvp_py, m)?)?;
    m.add_function(wrap_pyfunction!(dlyap_vjp_py, m)?)?;
    Ok(())
}
