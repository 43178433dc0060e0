//! The rigid body coupled to its six drives (section 9, Fig. 7): a third-order system, its
//! state and its state derivative (integrated by `sim`).
//!
//! # The state derivative
//!
//! The state is `x = (q, q̇, i)`, 18 numbers (pose in the machine's angle convention, its
//! rates, the six motor currents); the input is the six motor voltages `v`. Eq. 90 in
//! Cartesian space, `K_a Jᵀ (M q̈ + h) + M_a (J⁻¹ q̈ + (dJ⁻¹/dt) q̇) + V_a l̇ = τ_m`, with
//! `h = N + G`, `τ_m = K_t i` (eq. 94), multiplied by `J⁻ᵀ / K_a` becomes symmetric positive
//! definite:
//!
//! ```text
//! (M + (M_a/K_a) J⁻ᵀ J⁻¹) q̈ = J⁻ᵀ (τ_m/K_a − (M_a/K_a) (dJ⁻¹/dt) q̇ − (V_a/K_a) l̇) − h
//! ```
//!
//! solved by Cholesky; never a general LU, and no `J = (J⁻¹)⁻¹`. The currents follow eq. 95,
//! `L di/dt = v − R i − K_b θ̇_m` with `θ̇_m = (2π n/p) l̇` (eq. 96), `v` the voltage the
//! amplifier applies for the command (its limits, `[actuator]`'s optional `voltage_max` and
//! `current_max`: [`crate::drives::amplifier`]). Tests check the result against eq. 86
//! (joint space) and eq. 90 as printed.
//!

use crate::drives::actuator::Drive;
use crate::drives::amplifier::Amplifier;
use crate::dynamics::friction::accelerations_with_friction;
use crate::dynamics::joints::{FrictionSolution, JointModel};
use crate::dynamics::rigid::{factor_mass, mass_and_bias_at};
use crate::error::{check_finite, check_result, Result};
use crate::kinematics::inverse::{Accels, Pose, Rates};
use crate::math::types::Vector6;
use crate::model::machine::Machine;
use nalgebra::{Cholesky, SVector, U6};

/// The simulation state `x = (q, q̇, i)`: m and rad, m/s and rad/s, A.
pub type State = SVector<f64, 18>;

/// `q`, `q̇` and `i` of a state.
#[inline]
pub fn split(x: &State) -> (Vector6, Vector6, Vector6) {
    (
        x.fixed_rows::<6>(0).into_owned(),
        x.fixed_rows::<6>(6).into_owned(),
        x.fixed_rows::<6>(12).into_owned(),
    )
}

/// The state of `q`, `q̇` and `i`.
#[inline]
pub fn join(q: &Vector6, qd: &Vector6, i: &Vector6) -> State {
    let mut x = State::zeros();
    x.fixed_rows_mut::<6>(0).copy_from(q);
    x.fixed_rows_mut::<6>(6).copy_from(qd);
    x.fixed_rows_mut::<6>(12).copy_from(i);
    x
}

/// Everything [`state_derivative`] computes at one state, for the tests and for callers
/// that want more than `ẋ`.
#[derive(Debug, Clone, PartialEq)]
pub struct CoupledState {
    /// `ẋ = (q̇, q̈, di/dt)`.
    pub xdot: State,
    /// Strut rates `l̇ = J⁻¹ q̇`, m/s.
    pub ldot: Vector6,
    /// Strut accelerations `l̈ = J⁻¹ q̈ + (dJ⁻¹/dt) q̇`, m/s².
    pub lddot: Vector6,
    /// Motor torques `τ_m = K_t i`, N·m.
    pub motor_torque: Vector6,
    /// Strut forces `F = (τ_m − M_a l̈ − V_a l̇) / K_a` the drives exert (eq. 82), N.
    pub force: Vector6,
    /// The joint friction, with [`JointModel::Coulomb`].
    pub friction: Option<FrictionSolution>,
    /// The voltages applied, V: the command, cut by the amplifier's limits.
    pub voltage: Vector6,
    /// Per strut, which limits cut the command (`drives::amplifier`'s flags; 0: none).
    pub limited: [u8; 6],
}

/// The state derivative `ẋ = f(x, v)` of the coupled system (see the module doc).
///
/// Errors: the machine lacks mass properties or `[actuator]`
/// ([`crate::HexaError::MissingTable`]); non-finite `x` or `v`; the kinematic errors of
/// [`Pose::new`]; [`crate::HexaError::Singular`] when the coupled mass matrix is not numerically
/// positive definite (on the angle convention's singular set). Without friction nothing is
/// solved with `J1⁻ᵀ`, so a configuration singularity is no error; with friction the joint
/// reactions are (eq. 68), and there it is one.
///
/// With [`JointModel::Coulomb`] the spherical joints have friction (section 10): `T_f` joins
/// `h` on the right, found by the fixed point of [`crate::dynamics::friction`]; the machine then needs
/// `[friction]`, and a fixed point that does not converge is [`crate::HexaError::NotConverged`].
pub fn state_derivative(m: &Machine, x: &State, v: &Vector6, joints: JointModel) -> Result<State> {
    Ok(coupled(m, x, v, joints, "state_derivative")?.xdot)
}

/// [`state_derivative`] with the strut motion and forces it passes through.
pub fn coupled(
    m: &Machine,
    x: &State,
    v: &Vector6,
    joints: JointModel,
    method: &'static str,
) -> Result<CoupledState> {
    Ok(coupled_at(m, x, v, joints, method)?.0)
}

/// [`coupled`] with the pose and the Cholesky factor of the coupled mass matrix it built, for
/// the linearisation, which needs both again.
pub(crate) fn coupled_at(
    m: &Machine,
    x: &State,
    v: &Vector6,
    joints: JointModel,
    method: &'static str,
) -> Result<(CoupledState, Pose, Cholesky<f64, U6>)> {
    let mp = m.require_mass(method)?;
    let friction = match joints {
        JointModel::Frictionless => None,
        JointModel::Coulomb => Some(m.require_friction(method)?),
    };
    let actuator = m.require_actuator(method)?;
    let drive = Drive::new(actuator);
    check_finite("x", x)?;
    check_finite("v", v)?;
    let (q, qd, i) = split(x);
    let pose = Pose::new(m, &q)?;
    let rates = Rates::new(&pose, &qd)?;
    // (dJ⁻¹/dt) q̇: the strut accelerations at q̈ = 0 (eq. 23); the same state gives h.
    let at_rest = Accels::new(&pose, &rates, &Vector6::zeros())?;
    let c = at_rest.lddot;
    let jinv = pose.jacobian_inv();
    let ldot = rates.ldot;
    let ratio = drive.m_a / drive.k_a;
    // M + (M_a/K_a) J⁻ᵀ J⁻¹, exactly symmetric, and h.
    let (mass, h) = mass_and_bias_at(m, mp, &pose, &rates, &at_rest, ratio)?;
    let tau_m = i * drive.k_t;
    let rhs = jinv.tr_mul(&((tau_m - c * drive.m_a - ldot * drive.v_a) / drive.k_a)) - h;
    let chol = factor_mass(
        &pose,
        "coupled mass matrix M + (M_a/K_a) J^-T J^-1 (eq. 90)",
        &mass,
    )?;
    let (qdd, friction) = match friction {
        None => (check_result("accelerations qdd", chol.solve(&rhs))?, None),
        Some(fr) => {
            let (qdd, sol) = accelerations_with_friction(m, mp, fr, &pose, &rates, &chol, &rhs)?;
            (qdd, Some(sol))
        }
    };
    let lddot = jinv * qdd + c;
    let amplifier = Amplifier::of(actuator);
    let (v, limited) = if amplifier.is_ideal() {
        (*v, [0; 6])
    } else {
        amplifier.apply(&drive, v, &ldot)
    };
    let di = drive.current_rate(&i, &ldot, &v);
    let xdot = join(&qd, &qdd, &di);
    let xdot = crate::error::check_result("state derivative", xdot)?;
    let state = CoupledState {
        xdot,
        ldot,
        lddot,
        motor_torque: tau_m,
        force: (tau_m - lddot * drive.m_a - ldot * drive.v_a) / drive.k_a,
        friction,
        voltage: v,
        limited,
    };
    Ok((state, pose, chol))
}
