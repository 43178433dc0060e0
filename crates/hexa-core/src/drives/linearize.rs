//! The coupled system (section 9) linearised at a state: `δẋ = A δx + B δv`, exact to
//! rounding, from the dual pass of `dynamics::derivatives`.
//!
//! With `G(q, q̇, q̈) = F(q, q̇, q̈) + (M_a l̈ + V_a l̇)/K_a`, the drives' balance of eq. 82 is
//! `G = (K_t/K_a) i`, so (implicit differentiation, `J⁻ᵀ ∂G/∂q̈ = M + (M_a/K_a) J⁻ᵀ J⁻¹ = M_c`,
//! the coupled mass matrix of eq. 90):
//!
//! ```text
//! ∂q̈/∂(q, q̇) = −M_c⁻¹ J⁻ᵀ ∂G/∂(q, q̇),   ∂q̈/∂i = M_c⁻¹ J⁻ᵀ K_t/K_a,
//! ∂(di/dt)/∂x = (∂v_a/∂l̇ − K_b n') ∂l̇/∂x / L − (R/L) ∂i/∂x,   ∂(di/dt)/∂v = (∂v_a/∂v) / L,
//! ```
//!
//! `v_a` the voltage the amplifier applies: the command where no limit cuts it; at the current
//! limit `e ± R i_max`, which moves with the back-emf `e` and not with the command; at the
//! voltage limit a constant. At either limit the strut's column of `B` is zero. At a state
//! exactly on a limit's edge the side the amplifier took is the one linearised.
//!
//! With joint friction the same formulas hold with `F` the friction model's: its fixed point
//! is differentiated by iterating it on duals from its `f64` solution (the derivatives
//! converge at the fixed point's own rate). That is exact where the friction torques are
//! differentiable, so outside every ball's slip band: inside it the torque is the band's
//! regularisation (faded to zero at zero slip, where the screw axis is undefined), whose slope
//! `∝ 1/slip_band` describes the regularisation, not the joint, and the call refuses the state
//! with [`crate::HexaError::InvalidArgument`] naming the strut and the slip.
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

use nalgebra::SMatrix;

use crate::drives::actuator::Drive;
use crate::drives::amplifier::{Amplifier, CURRENT_LIMIT, VOLTAGE_LIMIT};
use crate::drives::coupled::{coupled_at, split, State};
use crate::dynamics::derivatives::{block, friction_tangent, tangent_at};
use crate::dynamics::joints::JointModel;
use crate::error::{check_result_matrix, Result};
use crate::math::linalg::Factored6;
use crate::math::types::{Matrix6, Vector6};
use crate::model::machine::Machine;

/// `A = ∂ẋ/∂x` (18 × 18) and `B = ∂ẋ/∂v` (18 × 6) of the coupled system at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    /// `∂ẋ/∂x`, `x = (q, q̇, i)`.
    pub a: SMatrix<f64, 18, 18>,
    /// `∂ẋ/∂v`, `v` the six motor voltages commanded.
    pub b: SMatrix<f64, 18, 6>,
    /// `ẋ` at the state, the value the derivatives are of.
    pub xdot: State,
}

/// The coupled system of [`crate::drives::coupled::state_derivative`] linearised at
/// `(x, v)`: see the module doc. Needs mass properties and `[actuator]` (and `[friction]`
/// with [`JointModel::Coulomb`]); the errors are those of `state_derivative`, and
/// [`crate::HexaError::Singular`] where `J1⁻ᵀ` is (eq. 68, which the derivatives solve).
pub fn linearize(m: &Machine, x: &State, v: &Vector6, joints: JointModel) -> Result<Linearization> {
    linearize_for(m, x, v, joints, "linearize")
}

/// [`linearize`] for the call `method`, which the errors name (a missing table).
pub(crate) fn linearize_for(
    m: &Machine,
    x: &State,
    v: &Vector6,
    joints: JointModel,
    method: &'static str,
) -> Result<Linearization> {
    let mp = m.require_mass(method)?;
    let drive = Drive::new(m.require_actuator(method)?);
    // The pose and the factor of M_c (eq. 90) the state derivative built serve again here.
    let (c, pose, chol) = coupled_at(m, x, v, joints, method)?;
    let (q, qd, _) = split(x);
    let qdd = c.xdot.fixed_rows::<6>(6).into_owned();
    let jinv = *pose.jacobian_inv();
    let ratio = drive.m_a / drive.k_a;
    let jt = jinv.transpose();
    let g = |df: &Matrix6, dl: &Matrix6, dld: &Matrix6| {
        jt * (df + (dld * drive.m_a + dl * drive.v_a) / drive.k_a)
    };
    // J⁻ᵀ ∂G/∂(q, q̇), ∂l̇/∂q, and how to solve with J⁻ᵀ ∂G/∂q̈ (= M_c without friction).
    let (d_q, d_qd, ldot_q, solve) = match joints {
        JointModel::Frictionless => {
            let t = tangent_at(m, mp, &q, &qd, &qdd)?;
            let (ldot, lddot) = (&t.ldot, &t.lddot);
            let d_q = g(&block(&t.f, 0), &block(ldot, 0), &block(lddot, 0));
            let d_qd = g(&block(&t.f, 6), &block(ldot, 6), &block(lddot, 6));
            (d_q, d_qd, block(ldot, 0), Solver::Cholesky(chol))
        }
        JointModel::Coulomb => {
            let fr = m.require_friction(method)?;
            let d = friction_tangent(m, mp, fr, &q, &qd, &qdd)?;
            let d_q = g(&d.d_q, &d.ldot_q, &d.lddot_q);
            let d_qd = g(&d.d_qd, &d.ldot_qd, &d.lddot_qd);
            // Friction's part of ∂G/∂q̈ is not symmetric: solved by LU.
            let mc = jt * (d.d_qdd + jinv * ratio);
            let what = "coupled mass matrix M + (M_a/K_a) J^-T J^-1 (eq. 90)";
            (d_q, d_qd, d.ldot_q, Solver::Lu(Factored6::new(&mc, what)?))
        }
    };
    // q̈'s rows: M_c⁻¹ J⁻ᵀ (K_t/K_a) for i, −M_c⁻¹ J⁻ᵀ ∂G/∂(q, q̇).
    let rows_q = -solve.matrix(&d_q);
    let rows_qd = -solve.matrix(&d_qd);
    let rows_i = solve.matrix(&(jt * (drive.k_t / drive.k_a)));
    // The currents' rows: l̇ = J⁻¹ q̇, so ∂l̇/∂q = (∂J⁻¹/∂q) q̇ (from the pass) and ∂l̇/∂q̇ = J⁻¹.
    let amplifier = Amplifier::of(m.require_actuator(method)?);
    let emf = drive.k_b * drive.motor_per_length;
    let mut pass = [1.0; 6]; // ∂v_a/∂v per strut
    let mut follows_emf = [0.0; 6]; // ∂v_a/∂l̇ per strut
    if !amplifier.is_ideal() {
        for ((p, e), &flags) in pass.iter_mut().zip(follows_emf.iter_mut()).zip(&c.limited) {
            if flags & VOLTAGE_LIMIT != 0 {
                (*p, *e) = (0.0, 0.0);
            } else if flags & CURRENT_LIMIT != 0 {
                (*p, *e) = (0.0, emf);
            }
        }
    }
    let l = drive.inductance;
    // Row r of ∂(di/dt)/∂l̇ times `a`: (∂v_a/∂l̇ − K_b n') / L.
    let scale_rows = |a: &Matrix6| {
        let mut out = *a;
        for (mut row, e) in out.row_iter_mut().zip(&follows_emf) {
            row *= (e - emf) / l;
        }
        out
    };
    let mut a = SMatrix::<f64, 18, 18>::zeros();
    a.fixed_view_mut::<6, 6>(0, 6)
        .copy_from(&Matrix6::identity());
    a.fixed_view_mut::<6, 6>(6, 0).copy_from(&rows_q);
    a.fixed_view_mut::<6, 6>(6, 6).copy_from(&rows_qd);
    a.fixed_view_mut::<6, 6>(6, 12).copy_from(&rows_i);
    a.fixed_view_mut::<6, 6>(12, 0)
        .copy_from(&scale_rows(&ldot_q));
    a.fixed_view_mut::<6, 6>(12, 6)
        .copy_from(&scale_rows(&jinv));
    a.fixed_view_mut::<6, 6>(12, 12)
        .copy_from(&(Matrix6::identity() * (-drive.resistance / l)));
    let mut b = SMatrix::<f64, 18, 6>::zeros();
    for (k, &p) in pass.iter().enumerate() {
        if let Some(e) = b.get_mut((12 + k, k)) {
            *e = p / l;
        }
    }
    Ok(Linearization {
        a: check_result_matrix("the linearised system A", a)?,
        b,
        xdot: c.xdot,
    })
}

/// `M_c⁻¹ X`: by Cholesky without friction (`M_c` symmetric positive definite), by LU with it.
enum Solver {
    Cholesky(nalgebra::Cholesky<f64, nalgebra::U6>),
    Lu(Factored6),
}

impl Solver {
    fn matrix(&self, x: &Matrix6) -> Matrix6 {
        match self {
            Solver::Cholesky(c) => c.solve(x),
            Solver::Lu(f) => f.solve_matrix(x),
        }
    }
}

#[cfg(test)]
mod tests;
