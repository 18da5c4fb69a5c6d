//! `#[pyfunction]`s of discrete H-infinity synthesis (`riccati::hinf`).
//!
//! A generalized plant crosses the boundary as the tuple `(A, B1, B2, C1, C2, D11, D12, D21, D22)`;
//! results come back as dicts that `advrob.hinf` wraps in dataclasses (the controller as the
//! core's `Controller`).

use crate::convert::{to_mat, to_numpy};
use crate::errors::{to_pyerr, to_pyerr_invalid};
use crate::plant::{controller_obj, PyPlant};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use riccati::{Disturbance, GeneralizedPlant, HinfController};

type Arr<'py> = PyReadonlyArray2<'py, f64>;

/// The generalized-plant tuple `(A, B1, B2, C1, C2, D11, D12, D21, D22)` as Python passes it.
pub type GeneralizedArgs<'py> = (
    Arr<'py>,
    Arr<'py>,
    Arr<'py>,
    Arr<'py>,
    Arr<'py>,
    Arr<'py>,
    Arr<'py>,
    Arr<'py>,
    Arr<'py>,
);

fn generalized_from(py: Python<'_>, g: &GeneralizedArgs<'_>) -> PyResult<GeneralizedPlant> {
    let m = [&g.0, &g.1, &g.2, &g.3, &g.4, &g.5, &g.6, &g.7, &g.8].map(to_mat);
    let [a, b1, b2, c1, c2, d11, d12, d21, d22] = m.each_ref().map(|m| m.as_ref());
    GeneralizedPlant::new(a, b1, b2, c1, c2, d11, d12, d21, d22).map_err(|e| to_pyerr(py, e))
}

fn generalized_dict<'py>(py: Python<'py>, g: &GeneralizedPlant) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, m) in [
        ("A", &g.a),
        ("B1", &g.b1),
        ("B2", &g.b2),
        ("C1", &g.c1),
        ("C2", &g.c2),
        ("D11", &g.d11),
        ("D12", &g.d12),
        ("D21", &g.d21),
        ("D22", &g.d22),
    ] {
        d.set_item(name, to_numpy(py, m.as_ref()))?;
    }
    Ok(d)
}

fn design_dict<'py>(py: Python<'py>, h: &HinfController) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("controller", controller_obj(py, h.controller.clone())?)?;
    d.set_item("gamma", h.gamma)?;
    d.set_item("closed_loop_norm", h.closed_loop_norm)?;
    d.set_item("spectral_radius", h.spectral_radius)?;
    d.set_item("X", to_numpy(py, h.x.as_ref()))?;
    d.set_item("Z", to_numpy(py, h.z.as_ref()))?;
    Ok(d)
}

/// Validate a generalized plant (shapes, finiteness, rank of D12 and D21); returns its matrices.
#[pyfunction]
pub fn generalized_plant_validate<'py>(py: Python<'py>, g: GeneralizedArgs<'py>) -> PyResult<Bound<'py, PyDict>> {
    generalized_dict(py, &generalized_from(py, &g)?)
}

/// The standard form of a plant; `disturbance` is "adversary" or "noise_and_adversary".
#[pyfunction]
pub fn generalized_from_plant<'py>(
    py: Python<'py>,
    p: PyRef<'py, PyPlant>,
    disturbance: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let which = match disturbance {
        "adversary" => Disturbance::Adversary,
        "noise_and_adversary" => Disturbance::NoiseAndAdversary,
        other => {
            return Err(to_pyerr_invalid(
                "disturbance",
                format!("must be 'adversary' or 'noise_and_adversary', got {other:?}"),
            ))
        }
    };
    let plant = &p.0;
    let g = crate::solve::detached(py, || GeneralizedPlant::from_plant(plant, which))?;
    generalized_dict(py, &g)
}

/// The verified central H-infinity controller at gamma.
#[pyfunction]
pub fn hinf_controller<'py>(py: Python<'py>, g: GeneralizedArgs<'py>, gamma: f64) -> PyResult<Bound<'py, PyDict>> {
    let plant = generalized_from(py, &g)?;
    let h = crate::solve::detached(py, || riccati::hinf_controller(&plant, gamma))?;
    design_dict(py, &h)
}

/// The gamma-iteration: the design at the near-optimal level, its bracket and history.
#[pyfunction]
pub fn hinf_synthesis<'py>(py: Python<'py>, g: GeneralizedArgs<'py>, rel_tol: f64) -> PyResult<Bound<'py, PyDict>> {
    let plant = generalized_from(py, &g)?;
    let s = crate::solve::detached(py, || riccati::hinf_synthesis(&plant, rel_tol))?;
    let d = design_dict(py, &s.design)?;
    d.set_item("gamma_lo", s.bracket.lo)?;
    d.set_item(
        "history",
        s.bracket
            .history
            .iter()
            .map(|b| (b.gamma, b.lo, b.hi))
            .collect::<Vec<_>>(),
    )?;
    Ok(d)
}
