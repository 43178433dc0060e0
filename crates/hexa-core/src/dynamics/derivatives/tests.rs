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

/// The closed form (`closed_form::tangent_at`) against the paper's route on duals
/// (`tangent`: eqs. 37–72, as the friction pass runs them), values and derivatives, on every
/// joint type, perturbed machine and angle convention: two derivations of the same dynamics.
#[test]
fn closed_form_is_the_papers_route() {
    let cases = [
        (Vector6::zeros(), Vector6::zeros(), Vector6::zeros()),
        (
            Vector6::new(0.05, -0.08, 0.03, 0.1, -0.15, 0.12),
            Vector6::new(0.3, -0.2, 0.4, 0.5, -0.3, 0.2),
            Vector6::new(1.0, -2.0, 0.5, 1.5, -0.7, 2.0),
        ),
        (
            Vector6::new(-0.09, 0.07, -0.05, -0.18, 0.11, -0.2),
            Vector6::new(-0.5, 0.4, -0.1, -0.4, 0.5, -0.45),
            Vector6::new(-1.5, 0.8, -2.0, -0.3, 1.9, -1.1),
        ),
    ];
    for (m, q0) in all_machines() {
        let mp = m.mass_properties().unwrap();
        for (dq, qd, qdd) in &cases {
            let q = q0 + dq;
            let want = tangent(
                &m,
                mp,
                &seeded(&q, 0),
                &seeded(qd, 6),
                &qdd.map(D::constant).into(),
            )
            .unwrap();
            let got = tangent_at(&m, mp, &q, qd, qdd).unwrap();
            // ∂F/∂q̈ in closed form against J⁻ᵀ⁻¹ M (eqs. 74, 76).
            let mass = mass_matrix(&m, &q).unwrap();
            let jinv_t = Pose::new(&m, &q).unwrap().jacobian_inv().transpose();
            let want_qdd = jinv_t.lu().solve(&mass).unwrap();
            let e = relative(&got.d_qdd, &want_qdd, 1e-6);
            assert!(e <= 1e-11, "{} dF/dqdd: {e:e}", m.joints()[0].as_str());
            let pairs = [
                (&got.f, &want.f),
                (&got.ldot, &want.ldot),
                (&got.lddot, &want.lddot),
            ];
            for (k, (a, b)) in pairs.into_iter().enumerate() {
                let scale = values(b).amax().max(1.0);
                assert!(
                    (values(a) - values(b)).amax() <= 1e-12 * scale,
                    "{} value {k}: {} against {}",
                    m.joints()[0].as_str(),
                    values(a),
                    values(b)
                );
                for from in [0, 6] {
                    let e = relative(&block(a, from), &block(b, from), 1e-6);
                    assert!(
                        e <= 1e-11,
                        "{} {k} from {from}: {e:e}",
                        m.joints()[0].as_str()
                    );
                }
            }
        }
    }
}

/// On the angle convention's singular set (`sin θ = 0` for z-x-z) `F` is as smooth as
/// anywhere, and so are its derivatives: `∂F/∂q̈` is `∂F/∂(ẍ, α)` times `T`, with no `T⁻¹`.
#[test]
fn derivatives_are_defined_where_the_angles_are_singular() {
    let (qd, qdd) = (
        Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2),
        Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, -0.2),
    );
    for joints in [JointCode::SS, JointCode::US, JointCode::SU] {
        let m = Machine::ingersoll(joints);
        // θ = 0: φ and ψ turn about the same axis; θ = π: about opposite ones.
        for (theta, sign) in [(0.0, 1.0), (core::f64::consts::PI, -1.0)] {
            let mut q = home();
            q[4] = theta;
            let d = inverse_dynamics_derivatives(&m, &q, &qd, &qdd).unwrap();
            let id = |q: &Vector6, qd: &Vector6, qdd: &Vector6| {
                inverse_dynamics(&m, q, qd, qdd, Frictionless).unwrap()
            };
            let cases = [
                (d.d_q, richardson(|x| id(x, &qd, &qdd), &q, 1e-4), "dF/dq"),
                (d.d_qd, richardson(|x| id(&q, x, &qdd), &qd, 1e-2), "dF/dqd"),
                (
                    d.d_qdd,
                    richardson(|x| id(&q, &qd, x), &qdd, 1e-1),
                    "dF/dqdd",
                ),
            ];
            for (exact, numeric, what) in cases {
                let e = relative(&exact, &numeric, 1e-6);
                assert!(e < 1e-8, "{} θ = {theta}: {what}: {e:e}", joints.as_str());
            }
            let (phi, psi) = (d.d_qdd.column(3), d.d_qdd.column(5));
            assert!((phi - psi * sign).amax() <= 1e-9 * d.d_qdd.amax());
        }
    }
}

/// `math::dispatch` runs the pass on the widest instruction set the CPU has (AVX2 here, where
/// the CPU has it); called directly, the pass is this test's own baseline code. The two give
/// the same bits (no fused multiply-add is contracted), so a result never depends on the CPU.
/// `make test` runs this in a release build too, where the wide copy is the one that ships.
#[test]
fn every_instruction_set_gives_the_same_bits() {
    // Where the CPU has all of x86-64-v3 (pulp's `V3`), the dispatch must take it.
    #[cfg(all(feature = "dispatch", target_arch = "x86_64"))]
    {
        use std::arch::is_x86_feature_detected as has;
        let v3 = has!("sse3") && has!("ssse3") && has!("sse4.1") && has!("sse4.2");
        let v3 = v3 && has!("popcnt") && has!("avx") && has!("avx2") && has!("fma");
        if v3 && has!("bmi1") && has!("bmi2") && has!("lzcnt") && has!("fxsr") {
            assert_eq!(crate::math::dispatch::instruction_set(), "x86-64-v3");
        }
    }
    let isa = crate::math::dispatch::instruction_set();
    let (qd, qdd) = (
        Vector6::new(0.3, -0.2, 0.4, 0.5, -0.3, 0.2),
        Vector6::new(1.0, -2.0, 0.5, 1.5, -0.7, 2.0),
    );
    // Every number of a result, named, as bits.
    let numbers = |t: &Tangent| -> Vec<(String, u64)> {
        let mut v = Vec::new();
        for (what, d) in [("F", &t.f), ("ldot", &t.ldot), ("lddot", &t.lddot)] {
            for (i, x) in d.iter().enumerate() {
                v.push((format!("{what}[{i}]"), x.re.to_bits()));
                for (k, e) in x.eps.iter().enumerate() {
                    v.push((format!("d{what}[{i}]/dx{k}"), e.to_bits()));
                }
            }
        }
        for (k, x) in t.d_qdd.iter().enumerate() {
            v.push((format!("dF/dqdd (column-major {k})"), x.to_bits()));
        }
        v
    };
    for (n, (m, q0)) in all_machines().into_iter().enumerate() {
        let mp = m.mass_properties().unwrap();
        let q = q0 + Vector6::new(0.05, -0.08, 0.03, 0.1, -0.15, 0.12);
        let wide = numbers(&tangent_at(&m, mp, &q, &qd, &qdd).unwrap());
        let base = numbers(&closed_form::tangent_in(&m, mp, &q, &qd, &qdd).unwrap());
        let name = m.joints()[0].as_str();
        for ((what, a), (_, b)) in wide.iter().zip(&base) {
            let (a, b) = (f64::from_bits(*a), f64::from_bits(*b));
            assert!(
                a.to_bits() == b.to_bits(),
                "machine {n} ({name}) on {isa}: {what} is {a:e} wide, {b:e} on the baseline"
            );
        }
        assert_eq!(wide.len(), base.len());
    }
}
