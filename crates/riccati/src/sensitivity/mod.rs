//! Derivatives of the verified solves, costs and designs: forward mode (Jacobian-vector
//! products, JVP) and reverse mode (vector-Jacobian products, VJP), each `O(n^3)`.
//!
//! Every derivative is the linearization of a verified forward solve, and every linear
//! equation it solves is a Stein equation on a loop the forward solve certified stable,
//! solved and verified like [`crate::dlyap`] (residual, the stability certificate). Nothing of
//! size `n^2 x n^2` is formed. Where the derivative does not exist the error says so
//! ([`crate::Error::NotDifferentiable`]); a result that is not finite is an
//! [`crate::Error::Overflow`]; no NaN is returned.
//!
//! Conventions: a tangent `dθ` and a cotangent `θb` pair with the Frobenius inner product
//! `<U, V> = tr(U'V)`, so that `<yb, dy> = <θb, dθ>` for `dy = J dθ`, `θb = J' yb`
//! ([`duals`]). The solvers symmetrize `Q` and `R`, so their cotangents are symmetric.
//!
//! | map | forward | reverse | module |
//! |---|---|---|---|
//! | `dare` in `A, B, Q, R, S` (also indefinite `R`), `X` and `K` | [`dare_jvp`] | [`dare_vjp`] | [`solves`] |
//! | `dlyap` in `A, W` | [`dlyap_jvp`] | [`dlyap_vjp`] | [`solves`] |
//! | the closed loop `F_l(G, K)` | [`closed_loop_jvp`] | [`closed_loop_vjp`] | [`closed_loop`] |
//! | `NC`, `(J_gamma, power)`, `AC_eps` in plant, controller, `gamma` / `eps` | [`nominal_cost_jvp`], [`soft_cost_jvp`], [`adversarial_cost_jvp`] | [`nominal_cost_vjp`], [`soft_cost_vjp`], [`adversarial_cost_vjp`] | [`costs`] |
//! | Lemma 1's `F`, `E`, cost in plant, `gamma` | [`lemma1_jvp`] | [`lemma1_vjp`] | [`lemma1`] |
//! | Algorithm 2's `gamma*` in plant, `eps` | [`RobustLevelGradient::jvp`] | [`RobustLevelGradient::vjp`] | [`robust_level`] |
//!
//! The equations are in each module's documentation and on the theory page (`docs/theory.rst`).

pub mod closed_loop;
pub mod costs;
pub mod duals;
pub mod lemma1;
pub mod robust_level;
pub mod solves;

pub use closed_loop::{closed_loop_jvp, closed_loop_vjp};
pub use costs::{
    adversarial_cost_jvp, adversarial_cost_vjp, nominal_cost_jvp, nominal_cost_vjp, soft_cost_jvp, soft_cost_vjp,
    CostJvp, CostVjp, SoftCostJvp, SoftCostVjp,
};
pub use duals::{ControllerDual, PlantDual};
pub use lemma1::{lemma1_jvp, lemma1_vjp, Lemma1Jvp, Lemma1Vjp};
pub use robust_level::{robust_level_gradient, RobustLevelGradient};
pub use solves::{dare_jvp, dare_vjp, dlyap_jvp, dlyap_vjp, DareData, DareJvp, DareTangent, DareVjp};
