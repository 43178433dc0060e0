//! The derivatives against Richardson-extrapolated central differences of the `f64` paths
//! (which do not share the dual pass's pose, platform or reaction code), on the three joint
//! types, perturbed machines and other angle conventions; `∂q̈/∂F` against `M⁻¹ J⁻ᵀ`.

use super::*;
use crate::dynamics::rigid::mass_matrix;
use crate::dynamics::rigid::tests::{home, machines, odd_machine};
use crate::dynamics::{forward_dynamics, inverse_dynamics, JointModel::Frictionless};
use crate::io::machine_file::MachineFile;
use crate::kinematics::inverse::Pose;
use proptest::prelude::*;

/// Central differences with steps `h` and `h/2`, Richardson-extrapolated (error `O(h⁴)`).
pub(crate) fn richardson(f: impl Fn(&Vector6) -> Vector6, x: &Vector6, h: f64) -> Matrix6 {
    let central = |h: f64| {
        Matrix6::from_columns(&core::array::from_fn::<_, 6, _>(|j| {
            let mut e = Vector6::zeros();
            e[j] = h;
            (f(&(x + e)) - f(&(x - e))) / (2.0 * h)
        }))
    };
    (central(h / 2.0) * 4.0 - central(h)) / 3.0
}

/// Column by column, `max_i |a − b|_ij / max(max_i |b_ij|, floor)`, the worst column: each
/// input's derivative on its own scale (N/m beside N/rad).
pub(crate) fn relative(a: &Matrix6, b: &Matrix6, floor: f64) -> f64 {
    let columns = a.column_iter().zip(b.column_iter());
    columns
        .map(|(x, y)| (x - y).amax() / y.amax().max(floor))
        .fold(0.0, f64::max)
}

fn state() -> impl Strategy<Value = (Pose6, Vector6, Vector6)> {
    let u = || prop::array::uniform6(-1.0..1.0f64).prop_map(Vector6::from);
    (u(), u(), u()).prop_map(|(a, b, c)| {
        let s = Vector6::new(0.1, 0.1, 0.1, 0.2, 0.2, 0.2);
        (home() + a.component_mul(&s), b * 0.5, c * 2.0)
    })
}

/// `m` with every base and platform joint moved by up to 1 mm (a built machine's errors).
fn perturbed(m: &Machine) -> Machine {
    let mut m = m.clone();
    let shift = |k: usize| Vector3::new(0.7, -0.4, 0.9) * (1e-3 * ((k as f64) * 0.37).sin());
    let platform = core::array::from_fn(|i| m.platform_points()[i] + shift(i));
    let base = core::array::from_fn(|i| m.base_points()[i] + shift(i + 6));
    m.set_points(platform, base);
    m
}

/// The default machines of the dynamics tests, the three joint types with perturbed joint
/// positions, and the odd SU machine in two other angle conventions (an intrinsic
/// Tait–Bryan and an extrinsic one), at home in each.
fn all_machines() -> Vec<(Machine, Pose6)> {
    let mut v: Vec<_> = machines().into_iter().map(|m| (m, home())).collect();
    for j in [JointCode::SS, JointCode::US, JointCode::SU] {
        v.push((perturbed(&odd_machine(j)), home()));
    }
    for seq in ["YXZ", "xzy"] {
        let base = odd_machine(JointCode::SU);
        let rot = base.orientation.rotation(&Vector3::new(0.3, -1.2, 0.4));
        let mut f = MachineFile::from_machine(&base);
        f.orientation = seq.to_owned();
        let m = f.to_machine().unwrap();
        let a = m.orientation.angles(&rot, &Vector3::new(0.1, 0.2, 0.3));
        assert!(m.orientation.formulation_margin(&a) > 0.3);
        v.push((m, Pose6::new(0.0, 0.3, 0.0, a.x, a.y, a.z)));
    }
    v
}

use crate::math::types::Vector3;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// `F` of the dual pass is the `f64` path's, and each derivative its central
    /// differences', to 1e-8 relative.
    #[test]
    fn inverse_dynamics_derivatives_match_richardson((dq, qd, qdd) in state()) {
        for (m, q0) in all_machines() {
            let q = q0 + dq - home();
            let d = inverse_dynamics_derivatives(&m, &q, &qd, &qdd).unwrap();
            let f = inverse_dynamics(&m, &q, &qd, &qdd, Frictionless).unwrap();
            prop_assert!((d.f - f).amax() <= 1e-12 * f.amax(), "{} against {}", d.f, f);
            let id = |q: &Vector6, qd: &Vector6, qdd: &Vector6| {
                inverse_dynamics(&m, q, qd, qdd, Frictionless).unwrap()
            };
            let cases = [
                (d.d_q, richardson(|x| id(x, &qd, &qdd), &q, 1e-4), "dF/dq"),
                (d.d_qd, richardson(|x| id(&q, x, &qdd), &qd, 1e-2), "dF/dqd"),
                (d.d_qdd, richardson(|x| id(&q, &qd, x), &qdd, 1e-1), "dF/dqdd"),
            ];
            for (exact, numeric, what) in cases {
                let e = relative(&exact, &numeric, 1e-6);
                prop_assert!(e < 1e-8, "{what} of {}: {e:e}", m.joints()[0].as_str());
            }
        }
    }

    /// `∂q̈/∂F = M⁻¹ J⁻ᵀ` (eq. 77) and the other two against central differences of forward
    /// dynamics.
    #[test]
    fn forward_dynamics_derivatives_match_richardson((dq, qd, f) in state()) {
        for (m, q0) in all_machines() {
            let q = q0 + dq - home();
            let f = f * 300.0 - Vector6::repeat(1500.0);
            let d = forward_dynamics_derivatives(&m, &q, &qd, &f).unwrap();
            let fd = |q: &Vector6, qd: &Vector6, f: &Vector6| {
                forward_dynamics(&m, q, qd, f, Frictionless).unwrap()
            };
            prop_assert_eq!(d.qdd, fd(&q, &qd, &f));
            let mass = mass_matrix(&m, &q).unwrap();
            let jinv_t = Pose::new(&m, &q).unwrap().jacobian_inv().transpose();
            let want = mass.cholesky().unwrap().solve(&jinv_t);
            prop_assert!(relative(&d.d_f, &want, 0.0) < 1e-11);
            let cases = [
                (d.d_q, richardson(|x| fd(x, &qd, &f), &q, 1e-4), "dqdd/dq"),
                (d.d_qd, richardson(|x| fd(&q, x, &f), &qd, 1e-2), "dqdd/dqd"),
                (d.d_f, richardson(|x| fd(&q, &qd, x), &f, 10.0), "dqdd/dF"),
            ];
            for (exact, numeric, what) in cases {
                let e = relative(&exact, &numeric, 1e-9);
                prop_assert!(e < 1e-8, "{what} of {}: {e:e}", m.joints()[0].as_str());
            }
        }
    }
}

#[test]
fn bad_states_are_errors_not_nan() {
    let m = Machine::ingersoll(JointCode::US);
    let z = Vector6::zeros();
    let mut q = home();
    q[2] = f64::NAN;
    assert!(matches!(
        inverse_dynamics_derivatives(&m, &q, &z, &z),
        Err(HexaError::NonFinite { .. })
    ));
    let mut qd = z;
    qd[4] = f64::INFINITY;
    assert!(matches!(
        inverse_dynamics_derivatives(&m, &home(), &qd, &z),
        Err(HexaError::NonFinite { .. })
    ));
    // The platform placed so that strut 2's joints meet: a strut of zero length.
    let (p, b) = (m.platform_points()[2], m.base_points()[2]);
    let rot = m
        .orientation
        .rotation(&Vector3::new(home()[3], home()[4], home()[5]));
    let x = b - rot * p;
    let q = Pose6::new(x.x, x.y, x.z, home()[3], home()[4], home()[5]);
    assert!(matches!(
        inverse_dynamics_derivatives(&m, &q, &z, &z),
        Err(HexaError::DegenerateStrut { strut: 2, .. })
    ));
    // A U joint's fixed axis along its strut.
    let mut f = MachineFile::from_machine(&m);
    let n = Pose::new(&m, &home()).unwrap().n[4];
    f.struts.u_axes.as_mut().unwrap()[4] = [n.x, n.y, n.z];
    let along = f.to_machine().unwrap();
    assert!(matches!(
        inverse_dynamics_derivatives(&along, &home(), &z, &z),
        Err(HexaError::UJointSingular { strut: 4, .. })
    ));
    let mut f = MachineFile::from_machine(&m);
    (f.platform.mass, f.platform.com, f.platform.inertia) = (None, None, None);
    (f.struts.part1, f.struts.part2) = (None, None);
    let bare = f.to_machine().unwrap();
    assert!(matches!(
        forward_dynamics_derivatives(&bare, &home(), &z, &z),
        Err(HexaError::MissingTable { .. })
    ));
}
