//! Derivatives of the costs and designs (`riccati::sensitivity::{costs, lemma1, robust_level}`)
//! for the numpy interface. A plant's tangent or cotangent crosses as a list of its nine
//! matrices in the order `A, B0, B1, B2, C1, D12, C2, D20, D21`, a controller's as `A, B, C, D`.

use crate::convert::In;
use crate::convert::{to_mat, to_numpy};
use crate::errors::to_pyerr_invalid;
use crate::plant::{PyController, PyPlant};
use crate::solve::detached;
use faer::{Mat, MatRef};
use numpy::PyArray2;
use pyo3::prelude::*;
use riccati::sensitivity::{self as sens, ControllerDual, PlantDual};

type Array<'py> = Bound<'py, PyArray2<f64>>;
type Arrays<'py> = Vec<Array<'py>>;

fn plant_dual(name: &'static str, m: &[In<'_>]) -> PyResult<PlantDual> {
    let [a, b0, b1, b2, c1, d12, c2, d20, d21] = fields::<9>(name, m)?;
    Ok(PlantDual {
        a,
        b0,
        b1,
        b2,
        c1,
        d12,
        c2,
        d20,
        d21,
    })
}

fn controller_dual(name: &'static str, m: &[In<'_>]) -> PyResult<ControllerDual> {
    let [ak, bk, ck, dk] = fields::<4>(name, m)?;
    Ok(ControllerDual { ak, bk, ck, dk })
}

fn fields<const N: usize>(name: &'static str, m: &[In<'_>]) -> PyResult<[Mat<f64>; N]> {
    if m.len() != N {
        return Err(to_pyerr_invalid(
            name,
            format!("must hold {N} matrices, got {}", m.len()),
        ));
    }
    Ok(std::array::from_fn(|i| to_mat(&m[i])))
}

fn out<'py>(py: Python<'py>, ms: &[MatRef<'_, f64>]) -> Arrays<'py> {
    ms.iter().map(|m| to_numpy(py, *m)).collect()
}

/// `(NC, dNC)` along the tangents `(dplant, dcontroller)`.
#[pyfunction]
pub fn nominal_cost_jvp(
    py: Python<'_>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    dplant: Vec<In<'_>>,
    dcontroller: Vec<In<'_>>,
) -> PyResult<(f64, f64)> {
    let (dp, dk) = (
        plant_dual("dplant", &dplant)?,
        controller_dual("dcontroller", &dcontroller)?,
    );
    let (plant, ctrl) = (&p.0, &k.0);
    let d = detached(py, || sens::nominal_cost_jvp(plant, ctrl, &dp, &dk))?;
    Ok((d.value, d.derivative))
}

/// `(NC, plant_bar, controller_bar)` for the cotangent `cost_bar`.
#[pyfunction]
pub fn nominal_cost_vjp<'py>(
    py: Python<'py>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    cost_bar: f64,
) -> PyResult<(f64, Arrays<'py>, Arrays<'py>)> {
    let (plant, ctrl) = (&p.0, &k.0);
    let v = detached(py, || sens::nominal_cost_vjp(plant, ctrl, cost_bar))?;
    Ok((v.value, out(py, &v.plant.fields()), out(py, &v.controller.fields())))
}

/// `(J, power, dJ, dpower)` along `(dplant, dcontroller, dgamma)`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn soft_cost_jvp(
    py: Python<'_>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    gamma: f64,
    dplant: Vec<In<'_>>,
    dcontroller: Vec<In<'_>>,
    dgamma: f64,
) -> PyResult<(f64, f64, f64, f64)> {
    let (dp, dk) = (
        plant_dual("dplant", &dplant)?,
        controller_dual("dcontroller", &dcontroller)?,
    );
    let (plant, ctrl) = (&p.0, &k.0);
    let d = detached(py, || sens::soft_cost_jvp(plant, ctrl, gamma, &dp, &dk, dgamma))?;
    Ok((d.cost, d.power, d.dcost, d.dpower))
}

/// `(J, power, plant_bar, controller_bar, gamma_bar)` for the cotangents `(cost_bar, power_bar)`.
#[pyfunction]
pub fn soft_cost_vjp<'py>(
    py: Python<'py>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    gamma: f64,
    cost_bar: f64,
    power_bar: f64,
) -> PyResult<(f64, f64, Arrays<'py>, Arrays<'py>, f64)> {
    let (plant, ctrl) = (&p.0, &k.0);
    let v = detached(py, || sens::soft_cost_vjp(plant, ctrl, gamma, cost_bar, power_bar))?;
    Ok((
        v.cost,
        v.power,
        out(py, &v.plant.fields()),
        out(py, &v.controller.fields()),
        v.gamma,
    ))
}

/// `(AC, dAC)` along `(dplant, dcontroller, deps)`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn adversarial_cost_jvp(
    py: Python<'_>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    eps: f64,
    rel_tol: f64,
    dplant: Vec<In<'_>>,
    dcontroller: Vec<In<'_>>,
    deps: f64,
) -> PyResult<(f64, f64)> {
    let (dp, dk) = (
        plant_dual("dplant", &dplant)?,
        controller_dual("dcontroller", &dcontroller)?,
    );
    let (plant, ctrl) = (&p.0, &k.0);
    let d = detached(py, || {
        sens::adversarial_cost_jvp(plant, ctrl, eps, rel_tol, &dp, &dk, deps)
    })?;
    Ok((d.value, d.derivative))
}

/// `(AC, plant_bar, controller_bar, eps_bar, gamma*)` for the cotangent `cost_bar`.
#[pyfunction]
pub fn adversarial_cost_vjp<'py>(
    py: Python<'py>,
    p: PyRef<'_, PyPlant>,
    k: PyRef<'_, PyController>,
    eps: f64,
    rel_tol: f64,
    cost_bar: f64,
) -> PyResult<(f64, Arrays<'py>, Arrays<'py>, f64, f64)> {
    let (plant, ctrl) = (&p.0, &k.0);
    let v = detached(py, || sens::adversarial_cost_vjp(plant, ctrl, eps, rel_tol, cost_bar))?;
    Ok((
        v.value,
        out(py, &v.plant.fields()),
        out(py, &v.controller.fields()),
        v.parameter,
        v.gamma,
    ))
}

/// `(F, E, cost, dF, dE, dcost)` along `(dplant, dgamma)`.
#[pyfunction]
pub fn lemma1_jvp<'py>(
    py: Python<'py>,
    p: PyRef<'_, PyPlant>,
    gamma: f64,
    dplant: Vec<In<'_>>,
    dgamma: f64,
) -> PyResult<(Arrays<'py>, f64, f64)> {
    let dp = plant_dual("dplant", &dplant)?;
    let plant = &p.0;
    let d = detached(py, || sens::lemma1_jvp(plant, gamma, &dp, dgamma))?;
    let l = &d.lemma1;
    Ok((
        out(py, &[l.f.as_ref(), l.e.as_ref(), d.f.as_ref(), d.e.as_ref()]),
        l.cost,
        d.cost,
    ))
}

/// `(F, E, cost, plant_bar, gamma_bar)` for the cotangents `(f_bar, e_bar, cost_bar)`.
#[pyfunction]
#[pyo3(signature = (p, gamma, f_bar, e_bar, cost_bar))]
pub fn lemma1_vjp<'py>(
    py: Python<'py>,
    p: PyRef<'_, PyPlant>,
    gamma: f64,
    f_bar: Option<In<'_>>,
    e_bar: Option<In<'_>>,
    cost_bar: f64,
) -> PyResult<(Arrays<'py>, f64, Arrays<'py>, f64)> {
    let (fb, eb) = (f_bar.as_ref().map(to_mat), e_bar.as_ref().map(to_mat));
    let plant = &p.0;
    let v = detached(py, || {
        sens::lemma1_vjp(
            plant,
            gamma,
            fb.as_ref().map(|m| m.as_ref()),
            eb.as_ref().map(|m| m.as_ref()),
            cost_bar,
        )
    })?;
    let l = &v.lemma1;
    Ok((
        out(py, &[l.f.as_ref(), l.e.as_ref()]),
        l.cost,
        out(py, &v.plant.fields()),
        v.gamma,
    ))
}

/// `(gamma*, F*, dgamma*, dF*)`: Algorithm 2's level and gain and their derivatives along
/// `(dplant, deps)`.
#[pyfunction]
pub fn robust_design_jvp<'py>(
    py: Python<'py>,
    p: PyRef<'_, PyPlant>,
    eps: f64,
    rel_tol: f64,
    dplant: Vec<In<'_>>,
    deps: f64,
) -> PyResult<(f64, Array<'py>, f64, Array<'py>)> {
    let dp = plant_dual("dplant", &dplant)?;
    let plant = &p.0;
    let (g, dgamma, df) = detached(py, || {
        let g = sens::robust_level_gradient(plant, eps, rel_tol)?;
        let (dgamma, df) = g.design_jvp(plant, &dp, deps)?;
        Ok((g, dgamma, df))
    })?;
    Ok((
        g.gamma,
        to_numpy(py, g.lemma1.f.as_ref()),
        dgamma,
        to_numpy(py, df.as_ref()),
    ))
}

/// `(gamma*, F*, plant_bar, eps_bar)` for the cotangents `gamma_bar` of `gamma*` and `f_bar`
/// of `F*`.
#[pyfunction]
#[pyo3(signature = (p, eps, rel_tol, gamma_bar, f_bar))]
pub fn robust_design_vjp<'py>(
    py: Python<'py>,
    p: PyRef<'_, PyPlant>,
    eps: f64,
    rel_tol: f64,
    gamma_bar: f64,
    f_bar: Option<In<'_>>,
) -> PyResult<(f64, Array<'py>, Arrays<'py>, f64)> {
    let fb = f_bar.as_ref().map(to_mat);
    let plant = &p.0;
    let (g, pb, eb) = detached(py, || {
        let g = sens::robust_level_gradient(plant, eps, rel_tol)?;
        let (pb, eb) = g.design_vjp(plant, gamma_bar, fb.as_ref().map(|m| m.as_ref()))?;
        Ok((g, pb, eb))
    })?;
    Ok((g.gamma, to_numpy(py, g.lemma1.f.as_ref()), out(py, &pb.fields()), eb))
}

/// Add this module's functions to `advrob._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(nominal_cost_jvp, m)?)?;
    m.add_function(wrap_pyfunction!(nominal_cost_vjp, m)?)?;
    m.add_function(wrap_pyfunction!(soft_cost_jvp, m)?)?;
    m.add_function(wrap_pyfunction!(soft_cost_vjp, m)?)?;
    m.add_function(wrap_pyfunction!(adversarial_cost_jvp, m)?)?;
    m.add_function(wrap_pyfunction!(adversarial_cost_vjp, m)?)?;
    m.add_function(wrap_pyfunction!(lemma1_jvp, m)?)?;
    m.add_function(wrap_pyfunction!(lemma1_vjp, m)?)?;
    m.add_function(wrap_pyfunction!(robust_design_jvp, m)?)?;
    m.add_function(wrap_pyfunction!(robust_design_vjp, m)?)?;
    Ok(())
}
