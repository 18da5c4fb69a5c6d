//! `advrob._core`: the thin pyo3 layer over the `riccati` crate.
//!
//! Each function converts its arguments, releases the GIL for the solve, and converts the
//! result or error back. Argument checking with user-facing names happens in the core; the
//! Python wrappers in `advrob` coerce dtypes and shapes before calling here.

mod api;
mod batch;
mod convert;
mod errors;
mod hinf;
mod plant;
mod results;
mod sensitivity;
mod sensitivity_costs;
mod solve;
mod stein_batch;

use convert::{to_mat, to_numpy, In};
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use riccati::{DareOptions, Method, PlantKind};

// faer allocates every intermediate matrix; at the sizes control problems have (n <= 10) the
// system allocator's cost dominates the arithmetic, and mimalloc cuts it several-fold.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

pub(crate) fn parse_method(method: &str) -> PyResult<Method> {
    match method {
        "auto" => Ok(Method::Auto),
        "doubling" => Ok(Method::Doubling),
        "ordered-qz" => Ok(Method::OrderedQz),
        other => Err(errors::to_pyerr_invalid(
            "method",
            format!("must be 'auto', 'doubling' or 'ordered-qz', got {other:?}"),
        )),
    }
}

/// Solve the generalized DARE; returns the solution with its diagnostics.
#[pyfunction]
#[pyo3(signature = (a, b, q, r, s, residual_tol, method, maximizer_inputs))]
#[allow(clippy::too_many_arguments)]
fn dare<'py>(
    py: Python<'py>,
    a: In<'py>,
    b: In<'py>,
    q: In<'py>,
    r: In<'py>,
    s: Option<In<'py>>,
    residual_tol: f64,
    method: &str,
    maximizer_inputs: Option<usize>,
) -> PyResult<results::PyDareSolution> {
    let (a, b, q, r) = (to_mat(&a), to_mat(&b), to_mat(&q), to_mat(&r));
    let s = s.map(|s| to_mat(&s));
    let mut opts = DareOptions::default();
    opts.residual_tol = residual_tol;
    opts.method = parse_method(method)?;
    opts.maximizer_inputs = maximizer_inputs;
    // Small sizes try the fixed-size solver first (DareOptions::fast_path).
    let sol = solve::detached(py, || {
        riccati::dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            s.as_ref().map(|s| s.as_ref()),
            &opts,
        )
    })?;
    Ok(results::PyDareSolution(sol))
}

/// Solve `X = A X A' + W` (`form="covariance"`) or `X = A' X A + W` (`form="observability"`);
/// returns `(X, residual, iterations)`.
#[pyfunction]
fn dlyap<'py>(
    py: Python<'py>,
    a: In<'py>,
    w: In<'py>,
    form: &str,
) -> PyResult<(Bound<'py, PyArray2<f64>>, f64, usize)> {
    let solve = match form {
        "covariance" => riccati::dlyap,
        "observability" => riccati::dlyap_obs,
        other => {
            return Err(errors::to_pyerr_invalid(
                "form",
                format!("must be 'covariance' or 'observability', got {other:?}"),
            ))
        }
    };
    let (a, w) = (to_mat(&a), to_mat(&w));
    let sol = solve::detached(py, || solve(a.as_ref(), w.as_ref()))?;
    Ok((to_numpy(py, sol.x.as_ref()), sol.residual, sol.iterations))
}

/// The compiled core of advrob.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<plant::PyPlant>()?;
    m.add_class::<plant::PyController>()?;
    for class in [
        m.py().get_type::<results::PyDareSolution>(),
        m.py().get_type::<results::PyClosedLoop>(),
        m.py().get_type::<results::PySoftCost>(),
        m.py().get_type::<results::PyAdversarialCost>(),
        m.py().get_type::<results::PyLemma1>(),
        m.py().get_type::<results::PyRobustDesign>(),
        m.py().get_type::<results::PySoftDesign>(),
        m.py().get_type::<results::PyLevelSearch>(),
        m.py().get_type::<results::PyStudyPoint>(),
        m.py().get_type::<batch::PyDareBatch>(),
        m.py().get_type::<hinf::PyGeneralizedPlant>(),
        m.py().get_type::<hinf::PyHinfDesign>(),
    ] {
        m.add(class.name()?, class)?;
    }
    // The one list of kind names; `advrob.PlantKind` is built from it.
    m.add(
        "PLANT_KINDS",
        PyTuple::new(m.py(), PlantKind::ALL.map(PlantKind::name))?,
    )?;
    m.add_function(wrap_pyfunction!(dare, m)?)?;
    m.add_function(wrap_pyfunction!(dlyap, m)?)?;
    sensitivity::register(m)?;
    sensitivity_costs::register(m)?;
    m.add_function(wrap_pyfunction!(stein_batch::dlyap_batch, m)?)?;
    m.add_function(wrap_pyfunction!(api::closed_loop_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(api::nominal_cost, m)?)?;
    m.add_function(wrap_pyfunction!(api::soft_cost, m)?)?;
    m.add_function(wrap_pyfunction!(api::adversarial_cost, m)?)?;
    m.add_function(wrap_pyfunction!(api::hinf_norm, m)?)?;
    m.add_function(wrap_pyfunction!(api::lqr, m)?)?;
    m.add_function(wrap_pyfunction!(api::lqg, m)?)?;
    m.add_function(wrap_pyfunction!(api::kalman_predictor, m)?)?;
    m.add_function(wrap_pyfunction!(api::nominal_controller, m)?)?;
    m.add_function(wrap_pyfunction!(api::lemma1, m)?)?;
    m.add_function(wrap_pyfunction!(api::gamma_min_state_feedback, m)?)?;
    m.add_function(wrap_pyfunction!(api::gamma_inf, m)?)?;
    m.add_function(wrap_pyfunction!(api::soft_robust_controller, m)?)?;
    m.add_function(wrap_pyfunction!(api::soft_robust_design, m)?)?;
    m.add_function(wrap_pyfunction!(api::robust_controller, m)?)?;
    m.add_function(wrap_pyfunction!(api::study, m)?)?;
    m.add_function(wrap_pyfunction!(batch::dare_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::study_batch, m)?)?;
    m.add_function(wrap_pyfunction!(hinf::hinf_controller, m)?)?;
    m.add_function(wrap_pyfunction!(hinf::hinf_synthesis, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
