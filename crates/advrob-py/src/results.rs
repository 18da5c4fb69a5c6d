//! The core's result types as Python objects: each wraps the Rust value and has one getter per
//! field (numpy arrays read-only, copied on access). The Python layer builds its documented
//! dataclasses from these getters by field name, so each field is named in Rust and in the
//! dataclass only, and `mypy.stubtest` holds `_core.pyi` to the getters.

use crate::convert::to_numpy_ro;
use crate::errors::to_pyerr;
use crate::plant::controller_obj;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::IntoPyObjectExt;
use riccati::bisection::{Bracket, BracketStep};

/// `#[pymethods]` getters `name: |value, py| expr` on a newtype pyclass over a core value.
/// Each getter converts `expr` (anything `IntoPyObject`) into a Python object.
macro_rules! getters {
    ($ty:ident; |$s:ident, $py:ident| $( $(#[doc = $doc:literal])* $name:ident => $body:expr ;)*) => {
        // Python names the matrices as the paper does (`A`, `P`, `Delta`).
        #[allow(non_snake_case)]
        #[pymethods]
        impl $ty {
            $(
                $(#[doc = $doc])*
                #[getter]
                fn $name(&self, $py: Python<'_>) -> PyResult<Py<PyAny>> {
                    let $s = &self.0;
                    ($body).into_py_any($py)
                }
            )*

            /// Every getter's value by its name, in one call (the Python dataclass is filled
            /// from this: one boundary crossing per result instead of one per field).
            fn _fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                // Interned keys, not a new Python string per key and call (`_fields` of a 2 x 2
                // `DareSolution`: 1.6 -> 1.3 us, /tmp timeit, 20,000 calls, best of 5).
                $( d.set_item(pyo3::intern!(py, stringify!($name)), self.$name(py)?)?; )*
                Ok(d)
            }
        }
    };
}

/// A bracket's history as `(gamma, lo, hi)` per step.
pub fn steps(history: &[BracketStep]) -> Vec<(f64, f64, f64)> {
    history.iter().map(|s| (s.gamma, s.lo, s.hi)).collect()
}

/// A verified stabilizing DARE solution with its diagnostics (`riccati::DareSolution`).
#[pyclass(frozen, name = "DareSolution", module = "advrob._core")]
pub struct PyDareSolution(pub riccati::DareSolution);
getters!(PyDareSolution; |s, py|
    /// The stabilizing solution `X`.
    x => to_numpy_ro(py, s.x.as_ref());
    /// `K = (B'XB + R)^-1 (B'XA + S')`.
    gain => to_numpy_ro(py, s.gain.as_ref());
    /// `rho(A - BK)`.
    spectral_radius => s.spectral_radius;
    /// The relative residual.
    residual => s.residual;
    /// The algorithm whose answer was accepted.
    method => s.method.name();
    /// Doubling steps.
    iterations => s.iterations;
    /// Newton steps of the polish.
    refinement_steps => s.refinement_steps;
);

/// A closed loop `(A, B0, B1, C, D0, D1)` from `(w, d)` to `z` (`riccati::ClosedLoop`).
#[pyclass(frozen, name = "ClosedLoop", module = "advrob._core")]
pub struct PyClosedLoop(pub riccati::ClosedLoop);
getters!(PyClosedLoop; |s, py|
    /// `Acl`.
    A => to_numpy_ro(py, s.a.as_ref());
    /// `B0cl`.
    B0 => to_numpy_ro(py, s.b0.as_ref());
    /// `B1cl`.
    B1 => to_numpy_ro(py, s.b1.as_ref());
    /// `Ccl`.
    C => to_numpy_ro(py, s.c.as_ref());
    /// `D0cl`.
    D0 => to_numpy_ro(py, s.d0.as_ref());
    /// `D1cl`.
    D1 => to_numpy_ro(py, s.d1.as_ref());
);

/// The soft cost at a level with the worst-case adversary (`riccati::SoftCost`).
#[pyclass(frozen, name = "SoftCost", module = "advrob._core")]
pub struct PySoftCost(pub riccati::SoftCost);
getters!(PySoftCost; |s, py|
    /// `J_gamma`.
    cost => s.cost;
    /// The adversary's power.
    power => s.power;
    /// The level.
    gamma => s.gamma;
    /// The game Riccati solution.
    P => to_numpy_ro(py, s.p.as_ref());
    /// `K_x` of `d = K_x x + K_w w`.
    adversary_state_gain => to_numpy_ro(py, s.adversary_state_gain.as_ref());
    /// `K_w` of `d = K_x x + K_w w`.
    adversary_noise_gain => to_numpy_ro(py, s.adversary_noise_gain.as_ref());
    /// Smallest eigenvalue of `Phi`.
    phi_min_eig => s.phi_min_eig;
    /// Of the loop under the adversary.
    spectral_radius => s.spectral_radius;
    /// Of the Riccati solve.
    residual => s.residual;
);

/// The hard adversarial cost `AC_eps` and where it is attained (`riccati::AdversarialCost`).
#[pyclass(frozen, name = "AdversarialCost", module = "advrob._core")]
pub struct PyAdversarialCost(pub riccati::AdversarialCost);
getters!(PyAdversarialCost; |s, _py|
    /// `AC_eps`.
    cost => s.cost;
    /// The minimizing level.
    gamma => s.gamma;
    /// The adversary's power there.
    power => s.power;
    /// The minimum sits at the H-infinity boundary.
    at_boundary => s.at_boundary;
    /// The search's `(gamma, lo, hi)` steps.
    history => s.bracket.as_ref().map(|b| steps(&b.history)).unwrap_or_default();
);

/// Lemma 1 at a level (`riccati::Lemma1`).
#[pyclass(frozen, name = "Lemma1", module = "advrob._core")]
pub struct PyLemma1(pub riccati::Lemma1);
getters!(PyLemma1; |s, py|
    /// The game Riccati solution.
    P => to_numpy_ro(py, s.p.as_ref());
    /// The control gain, `u = F x`.
    F => to_numpy_ro(py, s.f.as_ref());
    /// The adversary's state gain.
    E => to_numpy_ro(py, s.e.as_ref());
    /// The adversary's noise gain.
    Delta => to_numpy_ro(py, s.delta.as_ref());
    /// `P + P B1 (gamma^2 I - B1'PB1)^-1 B1'P`.
    M => to_numpy_ro(py, s.m.as_ref());
    /// `[B1 B2]'P[B1 B2] + blkdiag(-gamma^2 I, R)`.
    Psi => to_numpy_ro(py, s.psi.as_ref());
    /// The level.
    gamma => s.gamma;
    /// `tr(M B0 B0')`.
    cost => s.cost;
    /// Of the Riccati solve.
    residual => s.dare.residual;
    /// Of the Riccati solve's closed loop.
    spectral_radius => s.dare.spectral_radius;
);

/// Algorithm 2's design for a budget (`riccati::RobustDesign`).
#[pyclass(frozen, name = "RobustDesign", module = "advrob._core")]
pub struct PyRobustDesign(pub riccati::RobustDesign);
getters!(PyRobustDesign; |s, py|
    /// The designed controller.
    controller => controller_obj(py, s.controller.clone())?;
    /// The design level.
    gamma => s.gamma;
    /// The worst-case adversary's power at `gamma`.
    power => s.power;
    /// The budget.
    eps => s.eps;
    /// The power stayed below `eps` down to the smallest feasible level.
    at_boundary => s.at_boundary;
    /// Lower end of the final bracket.
    gamma_lo => s.gamma_lo;
    /// Designs computed.
    evaluations => s.evaluations;
    /// Every level evaluated, with the bracket after it.
    history => steps(&s.history);
);

/// A soft-constrained design with the algorithm's diagnostics (`riccati::SoftDesignReport`).
#[pyclass(frozen, name = "SoftDesign", module = "advrob._core")]
pub struct PySoftDesign(pub riccati::SoftDesignReport);
getters!(PySoftDesign; |s, py|
    /// The designed controller.
    controller => controller_obj(py, s.controller.clone())?;
    /// The level.
    gamma => s.gamma;
    /// The design algorithm's own value of the soft cost.
    algorithm_value => s.algorithm_value;
    /// The closed-loop soft cost `J_gamma(K)`.
    soft_cost => s.soft_cost;
    /// Alternations at `gamma`.
    iterations => s.convergence.iterations;
    /// The last relative change.
    final_change => s.convergence.final_change;
    /// Stationarity, `||d value / dK||_F`.
    gradient_norm => s.convergence.gradient_norm;
    /// Levels solved by the continuation.
    levels => s.convergence.levels.clone();
    /// `Y` and, where they exist, `L`, `N`, `Sigma`, by name.
    matrices => {
        let d = PyDict::new(py);
        for (name, m) in &s.matrices {
            d.set_item(*name, to_numpy_ro(py, m.as_ref()))?;
        }
        d
    };
);

/// A smallest feasible level found by bisection: `gamma_min` (Lemma 1) or `gamma_inf`.
#[pyclass(frozen, name = "LevelSearch", module = "advrob._core")]
pub struct PyLevelSearch {
    /// The feasible upper end of the bracket.
    pub gamma: f64,
    /// The bracket and its history.
    pub bracket: Bracket,
    /// Probed levels whose design did not converge.
    pub unconverged: Vec<f64>,
}

#[pymethods]
impl PyLevelSearch {
    /// The feasible upper end of the final bracket.
    #[getter]
    fn gamma(&self) -> f64 {
        self.gamma
    }
    /// The lower end of the final bracket (infeasible, or the search's start).
    #[getter]
    fn lo(&self) -> f64 {
        self.bracket.lo
    }
    /// Every level probed, in order.
    #[getter]
    fn levels(&self) -> Vec<f64> {
        riccati::bisection::levels(&self.bracket.history)
    }
    /// Probed levels whose design did not converge (not shown infeasible).
    #[getter]
    fn unconverged(&self) -> Vec<f64> {
        self.unconverged.clone()
    }
}

/// One study job's outcome (`riccati::StudyPoint`): the design, `NC`, and `AC` per budget.
#[pyclass(frozen, name = "StudyPoint", module = "advrob._core")]
pub struct PyStudyPoint(pub riccati::StudyPoint);

#[pymethods]
impl PyStudyPoint {
    /// Algorithm 2's design.
    #[getter]
    fn design(&self, py: Python<'_>) -> PyResult<Py<PyRobustDesign>> {
        Py::new(py, PyRobustDesign(self.0.design.clone()))
    }
    /// `NC(K_eps)`, or `None` when the evaluation failed (`evaluation_error`).
    #[getter]
    fn nominal_cost(&self) -> Option<f64> {
        self.0.evaluation.as_ref().ok().map(|e| e.nominal_cost)
    }
    /// The exception that stopped the evaluation (closed loop or `NC`), else `None`.
    #[getter]
    fn evaluation_error(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.0.evaluation.as_ref().err().map(|e| exception(py, e))
    }
    /// `AC` at each evaluation budget, in order: an `AdversarialCost` or the exception of
    /// that evaluation (empty when the evaluation failed as a whole).
    #[getter]
    fn adversarial(&self, py: Python<'_>) -> PyResult<Vec<Py<PyAny>>> {
        let Ok(eval) = &self.0.evaluation else {
            return Ok(Vec::new());
        };
        eval.adversarial
            .iter()
            .map(|r| match r {
                Ok(ac) => Ok(Py::new(py, PyAdversarialCost(ac.clone()))?.into_any()),
                Err(e) => Ok(exception(py, e)),
            })
            .collect()
    }
}

/// A core error as the `advrob.errors` exception object (not raised).
pub fn exception(py: Python<'_>, e: &riccati::Error) -> Py<PyAny> {
    to_pyerr(py, e.clone()).into_value(py).into_any()
}
