//! `#[pyfunction]`s of the synthesis and evaluation layer: each takes the core's objects
//! (`Plant`, `Controller`), runs one core function with the GIL released, and wraps its result.

use crate::plant::{controller_obj, PyController, PyPlant};
use crate::results::*;
use pyo3::prelude::*;
use riccati::{closed_loop, Controller, Plant};

fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> riccati::Result<T> + Send) -> PyResult<T> {
    crate::solve::detached(py, f)
}

/// Closed-loop realization `(Acl, B0cl, B1cl, Ccl, D0cl, D1cl)`.
#[pyfunction]
pub fn closed_loop_matrices(
    py: Python<'_>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
) -> PyResult<PyClosedLoop> {
    let (plant, ctrl) = (&p.0, &k.0);
    run(py, || closed_loop(plant, ctrl)).map(PyClosedLoop)
}

/// Nominal cost of a controller on a plant.
#[pyfunction]
pub fn nominal_cost(py: Python<'_>, p: PyRef<'_, PyPlant>, k: PyRef<'_, PyController>) -> PyResult<f64> {
    let (plant, ctrl) = (&p.0, &k.0);
    run(py, || riccati::nominal_cost(&closed_loop(plant, ctrl)?))
}

/// Soft cost, power and worst-case adversary at a level gamma.
#[pyfunction]
pub fn soft_cost(
    py: Python<'_>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    gamma: f64,
) -> PyResult<PySoftCost> {
    let (plant, ctrl) = (&p.0, &k.0);
    run(py, || riccati::soft_cost(&closed_loop(plant, ctrl)?, gamma)).map(PySoftCost)
}

/// Hard adversarial cost for a budget eps.
#[pyfunction]
pub fn adversarial_cost(
    py: Python<'_>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    eps: f64,
    rel_tol: f64,
) -> PyResult<PyAdversarialCost> {
    let (plant, ctrl) = (&p.0, &k.0);
    run(py, || {
        riccati::adversarial_cost(&closed_loop(plant, ctrl)?, eps, rel_tol)
    })
    .map(PyAdversarialCost)
}

/// H-infinity norm from d to z of the closed loop; returns `(norm, lo)`.
#[pyfunction]
pub fn hinf_norm(
    py: Python<'_>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    rel_tol: f64,
) -> PyResult<(f64, f64)> {
    let (plant, ctrl) = (&p.0, &k.0);
    let h = run(py, || riccati::hinf_norm(&closed_loop(plant, ctrl)?, rel_tol))?;
    Ok((h.norm, h.bracket.lo))
}

/// A controller computed from the plant alone by `design`.
fn designed(
    py: Python<'_>,
    p: &PyPlant,
    design: fn(&Plant) -> riccati::Result<Controller>,
) -> PyResult<Py<PyController>> {
    let plant = &p.0;
    controller_obj(py, run(py, || design(plant))?)
}

/// LQR state feedback `u = F x`.
#[pyfunction]
pub fn lqr(py: Python<'_>, p: PyRef<'_, PyPlant>) -> PyResult<Py<PyController>> {
    designed(py, &p, riccati::lqr)
}

/// LQG in the paper's current-estimate form.
#[pyfunction]
pub fn lqg(py: Python<'_>, p: PyRef<'_, PyPlant>) -> PyResult<Py<PyController>> {
    designed(py, &p, riccati::lqg)
}

/// The Kalman predictor gain as the static feedback of a state-prediction plant.
#[pyfunction]
pub fn kalman_predictor(py: Python<'_>, p: PyRef<'_, PyPlant>) -> PyResult<Py<PyController>> {
    designed(py, &p, riccati::kalman_predictor)
}

/// The nominal design of the plant's kind: LQR, the Kalman predictor or LQG.
#[pyfunction]
pub fn nominal_controller(py: Python<'_>, p: PyRef<'_, PyPlant>) -> PyResult<Py<PyController>> {
    designed(py, &p, riccati::nominal_controller)
}

/// Lemma 1 at level gamma: gains and cost.
#[pyfunction]
pub fn lemma1(py: Python<'_>, p: PyRef<'_, PyPlant>, gamma: f64) -> PyResult<PyLemma1> {
    let plant = &p.0;
    run(py, || riccati::lemma1(plant, gamma)).map(PyLemma1)
}

/// Smallest admissible level of Lemma 1 (state feedback).
#[pyfunction]
pub fn gamma_min_state_feedback(py: Python<'_>, p: PyRef<'_, PyPlant>, rel_tol: f64) -> PyResult<PyLevelSearch> {
    let plant = &p.0;
    let g = run(py, || riccati::gamma_min_state_feedback(plant, rel_tol))?;
    Ok(PyLevelSearch {
        gamma: g.gamma,
        bracket: g.bracket,
        unconverged: Vec::new(),
    })
}

/// Smallest level of the plant's soft design, any kind (`riccati::gamma_inf`).
#[pyfunction]
pub fn gamma_inf(py: Python<'_>, p: PyRef<'_, PyPlant>, rel_tol: f64) -> PyResult<PyLevelSearch> {
    let plant = &p.0;
    let g = run(py, || riccati::gamma_inf(plant, rel_tol))?;
    Ok(PyLevelSearch {
        gamma: g.gamma,
        bracket: g.bracket,
        unconverged: g.unconverged,
    })
}

/// Soft-constrained robust controller at level gamma for the plant's kind.
#[pyfunction]
pub fn soft_robust_controller(py: Python<'_>, p: PyRef<'_, PyPlant>, gamma: f64) -> PyResult<Py<PyController>> {
    let plant = &p.0;
    controller_obj(py, run(py, || riccati::soft_robust_controller(plant, gamma))?)
}

/// The soft-constrained design at gamma with the algorithm's diagnostics
/// (`riccati::soft_design_report`).
#[pyfunction]
pub fn soft_robust_design(py: Python<'_>, p: PyRef<'_, PyPlant>, gamma: f64) -> PyResult<PySoftDesign> {
    let plant = &p.0;
    run(py, || riccati::soft_design_report(plant, gamma)).map(PySoftDesign)
}

/// Algorithm 2: the design for budget eps, with its level and bracket history.
#[pyfunction]
pub fn robust_controller(py: Python<'_>, p: PyRef<'_, PyPlant>, eps: f64, rel_tol: f64) -> PyResult<PyRobustDesign> {
    let plant = &p.0;
    run(py, || riccati::robust_controller(plant, eps, rel_tol)).map(PyRobustDesign)
}

/// One study job: the design for `eps` with `NC` and `AC` at each of `eval_budgets`.
#[pyfunction]
pub fn study(
    py: Python<'_>,
    p: PyRef<'_, PyPlant>,
    eps: f64,
    eval_budgets: Vec<f64>,
    rel_tol: f64,
) -> PyResult<PyStudyPoint> {
    let job = riccati::StudyJob {
        plant: &p.0,
        eps,
        eval_budgets: &eval_budgets,
        rel_tol,
    };
    run(py, || riccati::study_point(&job)).map(PyStudyPoint)
}
