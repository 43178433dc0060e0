//! The derivatives of the strut lengths with respect to the machine's kinematic parameters:
//! the base joints `b_i` (in W), the platform joints `p_i` (in P) and the struts' length
//! offsets `δ_i`, 42 in all. A calibration fits these to measured poses and lengths.
//!
//! The length a strut reports is its geometric length less its offset (the strut is `δ_i`
//! longer than it reports): `l_i = ‖x + R p_i − b_i‖ − δ_i` (eqs. 6–8 with the offset), so
//! with `n_i` the strut's unit vector (eq. 9)
//!
//! ```text
//! ∂l_i/∂b_i = −n_iᵀ,   ∂l_i/∂p_i = n_iᵀ R,   ∂l_i/∂δ_i = −1,
//! ```
//!
//! and every other entry of row `i` is zero: exact, not a difference quotient.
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

use crate::error::Result;
use crate::kinematics::inverse::Pose;
use crate::math::types::{Pose6, N_STRUTS};
use crate::model::machine::Machine;
use nalgebra::SMatrix;

/// The number of kinematic parameters: 18 base-joint coordinates, 18 platform-joint
/// coordinates, 6 length offsets.
pub const N_PARAMETERS: usize = 42;

/// `∂l/∂p`, one row per strut, one column per parameter.
pub type ParameterJacobian = SMatrix<f64, N_STRUTS, N_PARAMETERS>;

/// The column of base joint `i`'s coordinate `axis` (0 = x, 1 = y, 2 = z).
pub const fn base_column(i: usize, axis: usize) -> usize {
    3 * i + axis
}

/// The column of platform joint `i`'s coordinate `axis` (in P).
pub const fn platform_column(i: usize, axis: usize) -> usize {
    18 + 3 * i + axis
}

/// The column of strut `i`'s length offset.
pub const fn offset_column(i: usize) -> usize {
    36 + i
}

/// `∂l/∂(b, p, δ)` at `q` (see the module doc), for the machine's geometry with zero
/// offsets (the derivatives do not depend on the offsets' values). Errors as
/// [`Pose::new`]; the stroke is not checked (a calibration's poses may lie anywhere the
/// geometry is defined).
pub fn ik_parameter_jacobian(m: &Machine, q: &Pose6) -> Result<ParameterJacobian> {
    let pose = Pose::new(m, q)?;
    let mut jac = ParameterJacobian::zeros();
    for (i, n) in pose.n.iter().enumerate() {
        let turned = pose.rot.tr_mul(n); // Rᵀ n_i: n_iᵀ R as a column
        for axis in 0..3 {
            if let (Some(&ni), Some(&ti)) = (n.get(axis), turned.get(axis)) {
                if let Some(e) = jac.get_mut((i, base_column(i, axis))) {
                    *e = -ni;
                }
                if let Some(e) = jac.get_mut((i, platform_column(i, axis))) {
                    *e = ti;
                }
            }
        }
        if let Some(e) = jac.get_mut((i, offset_column(i))) {
            *e = -1.0;
        }
    }
    Ok(jac)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::inverse::{ik, rotation_at};
    use crate::math::types::Vector3;
    use crate::model::machine::JointCode;
    use proptest::prelude::*;

    /// The reported lengths of the machine with parameters `par` (b, p, δ), written apart
    /// from the Jacobian: `‖x + R p_i − b_i‖ − δ_i`.
    fn lengths_of(m: &Machine, q: &Pose6, par: &[f64; N_PARAMETERS]) -> [f64; N_STRUTS] {
        let rot = rotation_at(m, q).unwrap();
        let x = Vector3::new(q[0], q[1], q[2]);
        core::array::from_fn(|i| {
            let b = Vector3::new(par[3 * i], par[3 * i + 1], par[3 * i + 2]);
            let p = Vector3::new(par[18 + 3 * i], par[19 + 3 * i], par[20 + 3 * i]);
            (x + rot * p - b).norm() - par[36 + i]
        })
    }

    fn parameters_of(m: &Machine) -> [f64; N_PARAMETERS] {
        let mut par = [0.0; N_PARAMETERS];
        for i in 0..N_STRUTS {
            for a in 0..3 {
                par[base_column(i, a)] = m.base_points()[i][a];
                par[platform_column(i, a)] = m.platform_points()[i][a];
            }
        }
        par
    }

    /// Richardson-extrapolated central differences: D(h) = (f(x+h) − f(x−h)) / 2h, then
    /// (4 D(h/2) − D(h)) / 3, error O(h⁴).
    fn richardson(m: &Machine, q: &Pose6, k: usize, h: f64) -> [f64; N_STRUTS] {
        let base = parameters_of(m);
        let d = |h: f64| -> [f64; N_STRUTS] {
            let (mut up, mut down) = (base, base);
            up[k] += h;
            down[k] -= h;
            let (a, b) = (lengths_of(m, q, &up), lengths_of(m, q, &down));
            core::array::from_fn(|i| (a[i] - b[i]) / (2.0 * h))
        };
        let (d1, d2) = (d(h), d(h / 2.0));
        core::array::from_fn(|i| (4.0 * d2[i] - d1[i]) / 3.0)
    }

    #[test]
    fn the_length_formula_is_ik() {
        let m = Machine::ingersoll(JointCode::SU);
        let q = Pose6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1);
        let l = ik(&m, &q).unwrap();
        let mine = lengths_of(&m, &q, &parameters_of(&m));
        for i in 0..N_STRUTS {
            assert!((l[i] - mine[i]).abs() < 1e-14, "{} {}", l[i], mine[i]);
        }
    }

    proptest! {
        #[test]
        fn the_jacobian_is_the_derivative(
            dq in prop::array::uniform6(-1.0..1.0f64),
            joints in prop::sample::select(vec![JointCode::SS, JointCode::US, JointCode::SU]),
        ) {
            let m = Machine::ingersoll(joints);
            let s = [0.2, 0.2, 0.2, 0.3, 0.3, 0.3];
            let q = Pose6::from_fn(|i, _| m.home()[i] + dq[i] * s[i]);
            let jac = ik_parameter_jacobian(&m, &q).unwrap();
            for k in 0..N_PARAMETERS {
                let fd = richardson(&m, &q, k, 1e-3);
                for i in 0..N_STRUTS {
                    let e = jac[(i, k)];
                    prop_assert!((e - fd[i]).abs() <= 1e-9 * (1.0 + e.abs()),
                        "row {i} column {k}: {e} against {}", fd[i]);
                }
            }
        }
    }

    #[test]
    fn a_non_finite_pose_is_an_error() {
        let m = Machine::ingersoll(JointCode::SS);
        let q = Pose6::new(0.0, f64::NAN, 0.0, 0.0, -1.5, 0.0);
        assert!(ik_parameter_jacobian(&m, &q).is_err());
    }
}
