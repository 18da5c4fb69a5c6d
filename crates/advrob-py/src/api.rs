//! `#[pyfunction]`s of the synthesis and evaluation layer.

use crate::control::*;
use crate::convert::to_numpy;
use crate::errors::to_pyerr;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use riccati::{closed_loop, Controller, Convergence, Plant};

fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> riccati::Result<T> + Send) -> PyResult<T> {
    crate::solve::detached(py, f)
}

/// Validate a state-feedback plant from `(A, B0, B1, B2, Q, R)`; returns its matrices.
#[pyfunction]
pub fn plant_state_feedback<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b0: PyReadonlyArray2<'py, f64>,
    b1: PyReadonlyArray2<'py, f64>,
    b2: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    use crate::convert::to_mat;
    let m = [
        to_mat(&a),
        to_mat(&b0),
        to_mat(&b1),
        to_mat(&b2),
        to_mat(&q),
        to_mat(&r),
    ];
    let p = run(py, || {
        Plant::state_feedback(
            m[0].as_ref(),
            m[1].as_ref(),
            m[2].as_ref(),
            m[3].as_ref(),
            m[4].as_ref(),
            m[5].as_ref(),
        )
    })?;
    plant_dict(py, &p)
}

/// Validate a plant (any kind); returns its matrices and inferred kind.
#[pyfunction]
pub fn plant_validate<'py>(py: Python<'py>, p: PlantArgs<'py>) -> PyResult<Bound<'py, PyDict>> {
    plant_dict(py, &plant_from(py, &p, "infer")?)
}

/// Closed-loop realization `(Acl, B0cl, B1cl, Ccl, D0cl, D1cl)`.
#[pyfunction]
pub fn closed_loop_matrices<'py>(
    py: Python<'py>,
    p: PlantArgs<'py>,
    kind: &str,
    k: ControllerArgs<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let (plant, ctrl) = (plant_from(py, &p, kind)?, controller_from(py, &k)?);
    let cl = run(py, || closed_loop(&plant, &ctrl))?;
    let d = PyDict::new(py);
    for (name, m) in [
        ("A", &cl.a),
        ("B0", &cl.b0),
        ("B1", &cl.b1),
        ("C", &cl.c),
        ("D0", &cl.d0),
        ("D1", &cl.d1),
    ] {
        d.set_item(name, to_numpy(py, m.as_ref()))?;
    }
    Ok(d)
}

/// Nominal cost of a controller on a plant.
#[pyfunction]
pub fn nominal_cost(py: Python<'_>, p: PlantArgs<'_>, kind: &str, k: ControllerArgs<'_>) -> PyResult<f64> {
    let (plant, ctrl) = (plant_from(py, &p, kind)?, controller_from(py, &k)?);
    run(py, || riccati::nominal_cost(&closed_loop(&plant, &ctrl)?))
}

/// Soft cost, power and worst-case adversary at a level gamma.
#[pyfunction]
pub fn soft_cost<'py>(
    py: Python<'py>,
    p: PlantArgs<'py>,
    kind: &str,
    k: ControllerArgs<'py>,
    gamma: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (plant, ctrl) = (plant_from(py, &p, kind)?, controller_from(py, &k)?);
    let s = run(py, || riccati::soft_cost(&closed_loop(&plant, &ctrl)?, gamma))?;
    let d = PyDict::new(py);
    d.set_item("cost", s.cost)?;
    d.set_item("power", s.power)?;
    d.set_item("gamma", s.gamma)?;
    d.set_item("P", to_numpy(py, s.p.as_ref()))?;
    d.set_item("adversary_state_gain", to_numpy(py, s.adversary_state_gain.as_ref()))?;
    d.set_item("adversary_noise_gain", to_numpy(py, s.adversary_noise_gain.as_ref()))?;
    d.set_item("phi_min_eig", s.phi_min_eig)?;
    d.set_item("spectral_radius", s.spectral_radius)?;
    d.set_item("residual", s.residual)?;
    Ok(d)
}

/// Hard adversarial cost for a budget eps.
#[pyfunction]
pub fn adversarial_cost<'py>(
    py: Python<'py>,
    p: PlantArgs<'py>,
    kind: &str,
    k: ControllerArgs<'py>,
    eps: f64,
    rel_tol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (plant, ctrl) = (plant_from(py, &p, kind)?, controller_from(py, &k)?);
    let a = run(py, || {
        riccati::adversarial_cost(&closed_loop(&plant, &ctrl)?, eps, rel_tol)
    })?;
    let d = PyDict::new(py);
    d.set_item("cost", a.cost)?;
    d.set_item("gamma", a.gamma)?;
    d.set_item("power", a.power)?;
    d.set_item("at_boundary", a.at_boundary)?;
    d.set_item("history", bracket_list(&a.bracket))?;
    Ok(d)
}

/// H-infinity norm from d to z of the closed loop; returns `(norm, lo)`.
#[pyfunction]
pub fn hinf_norm(
    py: Python<'_>,
    p: PlantArgs<'_>,
    kind: &str,
    k: ControllerArgs<'_>,
    rel_tol: f64,
) -> PyResult<(f64, f64)> {
    let (plant, ctrl) = (plant_from(py, &p, kind)?, controller_from(py, &k)?);
    let h = run(py, || riccati::hinf_norm(&closed_loop(&plant, &ctrl)?, rel_tol))?;
    Ok((h.norm, h.bracket.lo))
}

/// A nominal baseline: `which` is "lqr", "lqg" or "kalman_predictor".
#[pyfunction]
pub fn baseline<'py>(py: Python<'py>, p: PlantArgs<'py>, kind: &str, which: &str) -> PyResult<Bound<'py, PyDict>> {
    let plant = plant_from(py, &p, kind)?;
    let f: fn(&Plant) -> riccati::Result<Controller> = match which {
        "lqr" => riccati::lqr,
        "lqg" => riccati::lqg,
        "kalman_predictor" => riccati::kalman_predictor,
        other => {
            return Err(crate::errors::to_pyerr_invalid(
                "which",
                format!("unknown baseline {other:?}"),
            ))
        }
    };
    let k = run(py, || f(&plant))?;
    controller_dict(py, &k)
}

/// Lemma 1 at level gamma: gains and cost.
#[pyfunction]
pub fn lemma1<'py>(py: Python<'py>, p: PlantArgs<'py>, kind: &str, gamma: f64) -> PyResult<Bound<'py, PyDict>> {
    let plant = plant_from(py, &p, kind)?;
    let l = run(py, || riccati::lemma1(&plant, gamma))?;
    let d = PyDict::new(py);
    for (name, m) in [
        ("P", &l.p),
        ("F", &l.f),
        ("E", &l.e),
        ("Delta", &l.delta),
        ("M", &l.m),
        ("Psi", &l.psi),
    ] {
        d.set_item(name, to_numpy(py, m.as_ref()))?;
    }
    d.set_item("gamma", l.gamma)?;
    d.set_item("cost", l.cost)?;
    d.set_item("residual", l.dare.residual)?;
    d.set_item("spectral_radius", l.dare.spectral_radius)?;
    Ok(d)
}

/// Smallest admissible level of Lemma 1; returns `(gamma, lo)`.
#[pyfunction]
pub fn gamma_min_state_feedback(py: Python<'_>, p: PlantArgs<'_>, kind: &str, rel_tol: f64) -> PyResult<(f64, f64)> {
    let plant = plant_from(py, &p, kind)?;
    let g = run(py, || riccati::gamma_min_state_feedback(&plant, rel_tol))?;
    Ok((g.gamma, g.bracket.lo))
}

/// Smallest level of the plant's soft design (`riccati::gamma_inf`); returns `(gamma, lo, levels)`.
#[pyfunction]
pub fn gamma_inf(py: Python<'_>, p: PlantArgs<'_>, kind: &str, rel_tol: f64) -> PyResult<(f64, f64, Vec<f64>)> {
    let plant = plant_from(py, &p, kind)?;
    let g = run(py, || riccati::gamma_inf(&plant, rel_tol))?;
    Ok((g.gamma, g.bracket.lo, riccati::bisection::levels(&g.bracket.history)))
}

/// Soft-constrained robust design at level gamma for the plant's kind.
#[pyfunction]
pub fn soft_robust_controller<'py>(
    py: Python<'py>,
    p: PlantArgs<'py>,
    kind: &str,
    gamma: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let plant = plant_from(py, &p, kind)?;
    let k = run(py, || riccati::soft_robust_controller(&plant, gamma))?;
    controller_dict(py, &k)
}

/// Algorithm 2: the design for budget eps, with its level and bracket history.
#[pyfunction]
pub fn robust_controller<'py>(
    py: Python<'py>,
    p: PlantArgs<'py>,
    kind: &str,
    eps: f64,
    rel_tol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let plant = plant_from(py, &p, kind)?;
    let d = run(py, || riccati::robust_controller(&plant, eps, rel_tol))?;
    let out = PyDict::new(py);
    fill_robust_design(py, &out, &d)?;
    out.set_item("eps", d.eps)?;
    Ok(out)
}

/// The soft-constrained design at gamma with the algorithm's diagnostics.
#[pyfunction]
pub fn soft_design<'py>(py: Python<'py>, p: PlantArgs<'py>, kind: &str, gamma: f64) -> PyResult<Bound<'py, PyDict>> {
    let plant = plant_from(py, &p, kind)?;
    let d = PyDict::new(py);
    match plant.kind {
        riccati::PlantKind::StateFeedback => {
            let l = run(py, || riccati::lemma1(&plant, gamma))?;
            let k = Controller::static_gain(l.f.as_ref()).map_err(|e| to_pyerr(py, e))?;
            let cl = run(py, || riccati::soft_cost(&closed_loop(&plant, &k)?, gamma))?;
            fill_design(py, &d, &k, gamma, l.cost, cl.cost, &Convergence::closed_form(gamma))?;
            d.set_item("Y", to_numpy(py, l.p.as_ref()))?;
        }
        riccati::PlantKind::StatePrediction => {
            let r = run(py, || riccati::robust_predictor(&plant, gamma, &Default::default()))?;
            fill_design(
                py,
                &d,
                &r.controller,
                gamma,
                r.algorithm_value,
                r.soft_cost.cost,
                &r.convergence,
            )?;
            d.set_item("L", to_numpy(py, r.gain.as_ref()))?;
            d.set_item("Y", to_numpy(py, r.y.as_ref()))?;
            d.set_item("Sigma", to_numpy(py, r.sigma.as_ref()))?;
        }
        _ => {
            let r = run(py, || riccati::output_feedback(&plant, gamma, &Default::default()))?;
            fill_design(
                py,
                &d,
                &r.controller,
                gamma,
                r.algorithm_value,
                r.soft_cost.cost,
                &r.convergence,
            )?;
            d.set_item("L", to_numpy(py, r.l.as_ref()))?;
            d.set_item("N", to_numpy(py, r.n.as_ref()))?;
            d.set_item("Y", to_numpy(py, r.y.as_ref()))?;
            d.set_item("Sigma", to_numpy(py, r.sigma.as_ref()))?;
        }
    }
    Ok(d)
}

fn fill_design(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    k: &Controller,
    gamma: f64,
    algorithm_value: f64,
    closed_loop_cost: f64,
    convergence: &Convergence,
) -> PyResult<()> {
    d.set_item("controller", controller_dict(py, k)?)?;
    d.set_item("gamma", gamma)?;
    d.set_item("algorithm_value", algorithm_value)?;
    d.set_item("soft_cost", closed_loop_cost)?;
    d.set_item("iterations", convergence.iterations)?;
    d.set_item("final_change", convergence.final_change)?;
    d.set_item("gradient_norm", convergence.gradient_norm)?;
    d.set_item("levels", convergence.levels.clone())?;
    Ok(())
}
