//! Map `riccati::Error` to the exception classes of `advrob.errors`.
//!
//! The classes live in Python so that they can inherit from both `AdvrobError` and the
//! built-in they refine (`ValueError`); each is raised with the message and a dict of the
//! measured figures, which the Python side exposes as `.details`.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use riccati::Error;

/// Convert a core error into the matching `advrob.errors` exception.
pub fn to_pyerr(py: Python<'_>, err: Error) -> PyErr {
    match build(py, &err) {
        Ok(e) => e,
        Err(import_failure) => import_failure,
    }
}

fn build(py: Python<'_>, err: &Error) -> PyResult<PyErr> {
    let details = PyDict::new(py);
    let class = match err {
        Error::ShapeMismatch { name, expected, got } => {
            details.set_item("argument", *name)?;
            details.set_item("expected", expected)?;
            details.set_item("got", got)?;
            "ShapeError"
        }
        Error::NotFinite { name, row, col } => {
            details.set_item("argument", *name)?;
            details.set_item("index", (*row, *col))?;
            "NonFiniteError"
        }
        Error::NotSymmetric { name, asymmetry, tol } => {
            details.set_item("argument", *name)?;
            details.set_item("asymmetry", *asymmetry)?;
            details.set_item("tol", *tol)?;
            "NotSymmetricError"
        }
        Error::InvalidArgument { name, reason } => {
            details.set_item("argument", *name)?;
            details.set_item("reason", reason)?;
            "InvalidArgumentError"
        }
        Error::NotStable {
            name,
            spectral_radius,
            detail,
        } => {
            details.set_item("argument", *name)?;
            details.set_item("spectral_radius", *spectral_radius)?;
            details.set_item("detail", detail)?;
            "NotStableError"
        }
        Error::NoStabilizingSolution {
            reason,
            residual,
            spectral_radius,
        } => {
            details.set_item("reason", reason)?;
            details.set_item("residual", *residual)?;
            details.set_item("spectral_radius", *spectral_radius)?;
            "NoSolutionError"
        }
        Error::NotAdmissible {
            failed,
            min_eig_x,
            max_eig_maximizer,
            residual,
            spectral_radius,
        } => {
            details.set_item("failed", failed)?;
            details.set_item("min_eig_x", *min_eig_x)?;
            details.set_item("max_eig_maximizer", *max_eig_maximizer)?;
            details.set_item("residual", *residual)?;
            details.set_item("spectral_radius", *spectral_radius)?;
            "NotAdmissibleError"
        }
        Error::NotConverged {
            what,
            iterations,
            last_change,
        } => {
            details.set_item("what", *what)?;
            details.set_item("iterations", *iterations)?;
            details.set_item("last_change", *last_change)?;
            // Not a level search: no levels to show, but the key is always present.
            details.set_item("history", Vec::<f64>::new())?;
            "NotConvergedError"
        }
        Error::SearchNotConverged {
            what,
            iterations,
            last_change,
            history,
        } => {
            details.set_item("what", *what)?;
            details.set_item("iterations", *iterations)?;
            details.set_item("last_change", *last_change)?;
            details.set_item("history", history.clone())?;
            "NotConvergedError"
        }
        Error::NoAdmissibleGain {
            gamma,
            lowest_gamma_reached,
            attempts,
            reason,
        } => {
            details.set_item("gamma", *gamma)?;
            details.set_item("lowest_gamma_reached", *lowest_gamma_reached)?;
            details.set_item("attempts", *attempts)?;
            details.set_item("reason", reason)?;
            "NoSolutionError"
        }
        Error::Overflow { what, value } => {
            details.set_item("what", *what)?;
            details.set_item("value", *value)?;
            "NoSolutionError"
        }
        Error::NotDifferentiable { what, reason, gamma } => {
            details.set_item("what", *what)?;
            details.set_item("reason", reason)?;
            details.set_item("gamma", *gamma)?;
            "NotDifferentiableError"
        }
        // The core's error enum is non-exhaustive; a future variant still reaches Python typed.
        #[allow(unreachable_patterns)]
        _ => "AdvrobError",
    };
    let module = py.import("advrob.errors")?;
    let cls = module.getattr(class)?;
    let instance = cls.call1((err.to_string(), details))?;
    Ok(PyErr::from_value(instance))
}

/// An invalid option detected in the binding itself (e.g. an unknown method name).
pub fn to_pyerr_invalid(name: &'static str, reason: String) -> PyErr {
    Python::attach(|py| to_pyerr(py, Error::InvalidArgument { name, reason }))
}
