//! Bindings of the plant/controller layer: synthesis and evaluation entry points.
//!
//! A plant crosses the boundary as the tuple `(A, B0, B1, B2, C1, D12, C2, D20, D21)` plus its
//! kind, a controller as `(Ak, Bk, Ck, Dk)`; results come back as dicts of arrays and floats
//! that the Python layer wraps in its own types.

use crate::convert::{to_mat, to_numpy};
use crate::errors::{to_pyerr, to_pyerr_invalid};
use faer::Mat;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use riccati::{Controller, Plant, PlantKind};

type Arr<'py> = PyReadonlyArray2<'py, f64>;

/// The plant tuple as Python passes it.
pub type PlantArgs<'py> = (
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
/// The controller tuple as Python passes it.
pub type ControllerArgs<'py> = (Arr<'py>, Arr<'py>, Arr<'py>, Arr<'py>);

pub fn kind_name(kind: PlantKind) -> &'static str {
    match kind {
        PlantKind::StateFeedback => "state_feedback",
        PlantKind::StatePrediction => "state_prediction",
        _ => "output_feedback",
    }
}

fn parse_kind(kind: &str) -> PyResult<PlantKind> {
    match kind {
        "state_feedback" => Ok(PlantKind::StateFeedback),
        "state_prediction" => Ok(PlantKind::StatePrediction),
        "output_feedback" => Ok(PlantKind::OutputFeedback),
        other => Err(to_pyerr_invalid(
            "kind",
            format!("must be 'state_feedback', 'state_prediction' or 'output_feedback', got {other:?}"),
        )),
    }
}

/// Copy a tuple of nine matrices (a plant, or a generalized plant) into faer matrices.
pub fn nine_mats(t: &PlantArgs<'_>) -> [Mat<f64>; 9] {
    [
        to_mat(&t.0),
        to_mat(&t.1),
        to_mat(&t.2),
        to_mat(&t.3),
        to_mat(&t.4),
        to_mat(&t.5),
        to_mat(&t.6),
        to_mat(&t.7),
        to_mat(&t.8),
    ]
}

/// Build and validate a core plant. `kind = "infer"` keeps the inferred kind; a named kind is
/// honoured when the matrices have its structure ([`Plant::with_kind`], the one rule: any plant
/// may be posed as output feedback, and a plant with both the state-feedback and the
/// state-prediction structure, e.g. a predictor measuring the state exactly, as either).
pub fn plant_from(py: Python<'_>, p: &PlantArgs<'_>, kind: &str) -> PyResult<Plant> {
    let m = nine_mats(p);
    let plant = Plant::new(
        m[0].as_ref(),
        m[1].as_ref(),
        m[2].as_ref(),
        m[3].as_ref(),
        m[4].as_ref(),
        m[5].as_ref(),
        m[6].as_ref(),
        m[7].as_ref(),
        m[8].as_ref(),
    )
    .map_err(|e| to_pyerr(py, e))?;
    if kind == "infer" {
        return Ok(plant);
    }
    let wanted = parse_kind(kind)?;
    plant.with_kind(wanted).map_err(|e| to_pyerr(py, e))
}

pub fn controller_from(py: Python<'_>, k: &ControllerArgs<'_>) -> PyResult<Controller> {
    let (a, b, c, d) = (to_mat(&k.0), to_mat(&k.1), to_mat(&k.2), to_mat(&k.3));
    Controller::new(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref()).map_err(|e| to_pyerr(py, e))
}

pub fn plant_dict<'py>(py: Python<'py>, p: &Plant) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, m) in [
        ("A", &p.a),
        ("B0", &p.b0),
        ("B1", &p.b1),
        ("B2", &p.b2),
        ("C1", &p.c1),
        ("D12", &p.d12),
        ("C2", &p.c2),
        ("D20", &p.d20),
        ("D21", &p.d21),
    ] {
        d.set_item(name, to_numpy(py, m.as_ref()))?;
    }
    d.set_item("kind", kind_name(p.kind))?;
    Ok(d)
}

pub fn controller_dict<'py>(py: Python<'py>, k: &Controller) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("A", to_numpy(py, k.ak.as_ref()))?;
    d.set_item("B", to_numpy(py, k.bk.as_ref()))?;
    d.set_item("C", to_numpy(py, k.ck.as_ref()))?;
    d.set_item("D", to_numpy(py, k.dk.as_ref()))?;
    Ok(d)
}

/// Algorithm 2's result fields: controller, level, power, bracket and history.
pub fn fill_robust_design(py: Python<'_>, out: &Bound<'_, PyDict>, d: &riccati::RobustDesign) -> PyResult<()> {
    out.set_item("controller", controller_dict(py, &d.controller)?)?;
    out.set_item("gamma", d.gamma)?;
    out.set_item("power", d.power)?;
    out.set_item("at_boundary", d.at_boundary)?;
    out.set_item("gamma_lo", d.gamma_lo)?;
    out.set_item("evaluations", d.evaluations)?;
    out.set_item(
        "history",
        d.history.iter().map(|s| (s.gamma, s.lo, s.hi)).collect::<Vec<_>>(),
    )?;
    Ok(())
}

pub fn bracket_list(b: &Option<riccati::bisection::Bracket>) -> Vec<(f64, f64, f64)> {
    b.as_ref()
        .map(|b| b.history.iter().map(|s| (s.gamma, s.lo, s.hi)).collect())
        .unwrap_or_default()
}
