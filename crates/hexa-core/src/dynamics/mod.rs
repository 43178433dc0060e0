//! Dynamics (sections 7–8 and 10): Newton–Euler inverse dynamics (eqs. 53–75), the Cartesian
//! form `τ = M(q) q̈ + N(q, q̇) + G(q)` (eq. 76), forward dynamics (eq. 77), the joint-space
//! form (eqs. 78–81), the mechanical energy used to check them all by power balance, and
//! Coulomb friction in the spherical joints (section 10) as a stage of the same calls.
//!
//! One API: every call whose answer depends on the joints takes a [`JointModel`]:
//! [`JointModel::Frictionless`] (sections 7–9) or [`JointModel::Coulomb`] (section 10, from
//! the machine's `[friction]` table). `M`, `h = N + G`, `G`, the joint-space form and the
//! energy are the rigid body's and have no joint model: friction is not a function of the
//! state alone (it depends on the reactions, so on `q̈`) and is never part of them.
//!
//! Sign conventions: `F_i` is the actuator force on part 1 along `n_i` (positive pushes the
//! platform away from the base); `τ = J⁻ᵀ F` (eq. 74) is the generalized force conjugate to
//! `q` (Euler angles, not ω).
// On the per-call paths (what a servo loop calls every cycle) nothing may panic.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

pub mod derivatives;
pub mod friction;
pub mod joints;
pub(crate) mod rigid;

pub use derivatives::{
    forward_dynamics_derivatives, inverse_dynamics_derivatives, ForwardDynamicsDerivatives,
    InverseDynamicsDerivatives,
};
pub use joints::{FrictionSolution, JointModel};
pub use rigid::{
    bias_forces, energy, gravity_forces, joint_space_dynamics, mass_matrix, mass_matrix_unit_accel,
    Energy, InverseDynamicsDetails, JointSpaceDynamics, MASS_RCOND_MIN,
};

use crate::error::{check_finite, Result};
use crate::kinematics::inverse::Pose;
use crate::math::types::{Pose6, Vector6};
use crate::model::machine::Machine;

/// Newton–Euler with the joint model's joints; `method` names what needs the tables.
fn solve(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
    joints: JointModel,
    method: &'static str,
) -> Result<InverseDynamicsDetails> {
    match joints {
        JointModel::Frictionless => rigid::details(m, q, qd, qdd, method),
        JointModel::Coulomb => friction::details(m, q, qd, qdd, method),
    }
}

/// Newton–Euler inverse dynamics with all intermediate quantities (eqs. 53–72, 111); with
/// [`JointModel::Coulomb`] the reactions and the friction torques of the fixed point (eqs.
/// 107–111), `friction` then `Some`. Needs mass properties (and `[friction]` for Coulomb).
pub fn inverse_dynamics_details(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
    joints: JointModel,
) -> Result<InverseDynamicsDetails> {
    solve(m, q, qd, qdd, joints, "inverse_dynamics_details")
}

/// Actuator forces `F` (eq. 72, with friction eq. 107 through eq. 74), N, for the motion
/// `(q, q̇, q̈)`.
///
/// # Example
/// ```
/// use hexa_core::{dynamics::inverse_dynamics, JointCode, JointModel, Machine, Vector6};
/// let m = Machine::ingersoll(JointCode::SS);
/// let home = Vector6::new(0.0, 0.3, 0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0);
/// let (rest, zero) = (Vector6::zeros(), Vector6::zeros());
/// let f = inverse_dynamics(&m, &home, &rest, &zero, JointModel::Frictionless).unwrap();
/// assert!(f.iter().all(|&fi| fi < 0.0)); // the struts hold the hanging platform up: they pull
/// ```
pub fn inverse_dynamics(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
    joints: JointModel,
) -> Result<Vector6> {
    match joints {
        // The servo-loop path: the reactions alone, without copying out their details.
        JointModel::Frictionless => rigid::forces(m, q, qd, qdd, "inverse_dynamics"),
        JointModel::Coulomb => Ok(friction::details(m, q, qd, qdd, "inverse_dynamics")?.f),
    }
}

/// Generalized (Cartesian) forces `τ = J⁻ᵀ F = M q̈ + N + G (+ T_f)` (eqs. 74–76, 107).
pub fn cartesian_forces(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    qdd: &Vector6,
    joints: JointModel,
) -> Result<Vector6> {
    Ok(solve(m, q, qd, qdd, joints, "cartesian_forces")?.tau)
}

/// `q̈` of `M q̈ = rhs(pose) − h (− T_f)` with the joint model's joints.
fn accelerate(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    rhs: impl FnOnce(&Pose) -> Vector6,
    joints: JointModel,
    method: &'static str,
) -> Result<(Vector6, Option<FrictionSolution>)> {
    match joints {
        JointModel::Frictionless => Ok((rigid::forward(m, q, qd, rhs, method)?, None)),
        JointModel::Coulomb => {
            let (qdd, sol) = friction::forward(m, q, qd, rhs, method)?;
            Ok((qdd, Some(sol)))
        }
    }
}

/// `q̈` from actuator forces `F` (eqs. 74, 77): `M q̈ = J⁻ᵀ F − h (− T_f)`, by Cholesky.
///
/// Errors with [`crate::HexaError::Singular`] when `M` is not numerically positive definite
/// (only on the angle convention's singular set, e.g. `sin θ = 0` for z-x-z, where `M` loses
/// rank); with friction, [`crate::HexaError::NotConverged`] when its fixed point fails.
pub fn forward_dynamics(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    f: &Vector6,
    joints: JointModel,
) -> Result<Vector6> {
    Ok(forward_dynamics_details(m, q, qd, f, joints)?.0)
}

/// [`forward_dynamics`] and the joint friction at its solution (`None` when frictionless).
pub fn forward_dynamics_details(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    f: &Vector6,
    joints: JointModel,
) -> Result<(Vector6, Option<FrictionSolution>)> {
    check_finite("F", f)?;
    let rhs = |pose: &Pose| pose.jacobian_inv().tr_mul(f);
    accelerate(m, q, qd, rhs, joints, "forward_dynamics")
}

/// `q̈` from generalized forces `τ`: `M q̈ = τ − h (− T_f)` (eqs. 77, 107).
pub fn forward_dynamics_cartesian(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    tau: &Vector6,
    joints: JointModel,
) -> Result<Vector6> {
    check_finite("tau", tau)?;
    Ok(accelerate(m, q, qd, |_| *tau, joints, "forward_dynamics_cartesian")?.0)
}
