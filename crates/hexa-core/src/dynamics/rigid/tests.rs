//! Checks of the dynamics that do not trust the paper: power balance, Lagrange's equations,
//! the two mass-matrix methods against each other, round trips, statics by virtual work.

use super::*;
use crate::dynamics::{
    cartesian_forces, forward_dynamics, forward_dynamics_cartesian, inverse_dynamics,
    inverse_dynamics_details,
};
use crate::io::machine_file::MachineFile;
use proptest::prelude::*;

use crate::dynamics::JointModel::Frictionless;

pub(crate) fn home() -> Pose6 {
    Pose6::new(0.0, 0.3, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0)
}

/// A machine whose every mass property differs from the default, with gravity off-axis and
/// (for U joints) U axes tilted away from the default tangents, so that no term hides behind
/// a symmetry of the default machine.
pub(crate) fn odd_machine(j: JointCode) -> Machine {
    let mut f = MachineFile::from_machine(&Machine::ingersoll(j));
    f.gravity = [0.4, -9.7, -0.3];
    f.platform.mass = Some(217.0);
    f.platform.com = Some([0.013, -0.021, -0.087]);
    f.platform.inertia = Some([[17.0, 0.8, -0.5], [0.8, 23.0, 0.6], [-0.5, 0.6, 12.0]]);
    f.struts.part1 = Some(crate::io::machine_file::Part1File {
        mass: 11.0,
        com_from_platform_joint: 0.63,
        inertia_axial: 0.07,
        inertia_normal: 1.1,
    });
    f.struts.part2 = Some(crate::io::machine_file::Part2File {
        mass: 33.0,
        com_from_base_joint: 0.81,
        inertia_axial: 0.2,
        inertia_normal: 4.3,
    });
    if let Some(axes) = f.struts.u_axes.as_mut() {
        for (i, a) in axes.iter_mut().enumerate() {
            let t = 0.3 + 0.1 * i as f64;
            *a = [a[0] + t * 0.5, a[1] + t, a[2] - t * 0.3];
        }
    }
    f.to_machine().unwrap()
}

pub(crate) fn zero_gravity(m: &Machine) -> Machine {
    let mut f = MachineFile::from_machine(m);
    f.gravity = [0.0; 3];
    f.to_machine().unwrap()
}

pub(crate) fn machines() -> Vec<Machine> {
    let mut v = Vec::new();
    for j in [JointCode::SS, JointCode::US, JointCode::SU] {
        v.push(Machine::ingersoll(j));
        v.push(zero_gravity(&Machine::ingersoll(j)));
        v.push(odd_machine(j));
        v.push(zero_gravity(&odd_machine(j)));
    }
    let mut f = MachineFile::from_machine(&odd_machine(JointCode::US));
    f.struts.joints = crate::io::machine_file::JointsFile::Each(
        ["US", "SS", "SU", "SU", "US", "SS"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
    );
    v.push(f.to_machine().unwrap());
    v
}

/// A smooth trajectory q(t) = q0 + A sin(w t + p), with analytic q̇ and q̈.
#[derive(Debug, Clone)]
pub(crate) struct Traj {
    q0: Pose6,
    amp: Vector6,
    w: Vector6,
    ph: Vector6,
}

impl Traj {
    pub(crate) fn at(&self, t: f64) -> (Pose6, Vector6, Vector6) {
        let mut q = self.q0;
        let mut qd = Vector6::zeros();
        let mut qdd = Vector6::zeros();
        for k in 0..6 {
            let arg = self.w[k] * t + self.ph[k];
            q[k] += self.amp[k] * arg.sin();
            qd[k] = self.amp[k] * self.w[k] * arg.cos();
            qdd[k] = -self.amp[k] * self.w[k] * self.w[k] * arg.sin();
        }
        (q, qd, qdd)
    }
}

pub(crate) fn traj_strategy() -> impl Strategy<Value = Traj> {
    let u = || prop::array::uniform6(-1.0..1.0f64).prop_map(Vector6::from);
    (u(), u(), u(), u()).prop_map(|(a, b, c, d)| Traj {
        q0: home() + a.component_mul(&Vector6::new(0.1, 0.1, 0.1, 0.2, 0.2, 0.2)),
        amp: b.component_mul(&Vector6::new(0.05, 0.05, 0.05, 0.05, 0.05, 0.05)),
        w: c.map(|x| 2.0 + 2.0 * x),
        ph: d * 3.0,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Σ F_i l̇_i = d/dt (T + V), energy from body velocities, derivative by a 5-point stencil.
    #[test]
    fn power_balance(traj in traj_strategy(), t in 0.0..2.0f64) {
        for m in machines() {
            let e = |s: f64| {
                let (q, qd, _) = traj.at(s);
                let e = energy(&m, &q, &qd).unwrap();
                e.kinetic + e.potential
            };
            let h = 1e-3;
            let de = (-e(t + 2.0 * h) + 8.0 * e(t + h) - 8.0 * e(t - h) + e(t - 2.0 * h)) / (12.0 * h);
            let (q, qd, qdd) = traj.at(t);
            let f = inverse_dynamics(&m, &q, &qd, &qdd, Frictionless).unwrap();
            let pose = Pose::new(&m, &q).unwrap();
            let ldot = Rates::new(&pose, &qd).unwrap().ldot;
            let power = f.dot(&ldot);
            // Scale: the largest single power term, so that cancellation cannot hide errors.
            let scale = f.component_mul(&ldot).amax().max(1e-3);
            prop_assert!((power - de).abs() < 1e-6 * scale,
                "{}: power {power} vs dE/dt {de}", m.joints()[0].as_str());
        }
    }

    /// Lagrange: h − G = Ṁ q̇ − ∂T/∂q, which also sees the gyroscopic terms that do no work.
    #[test]
    fn coriolis_terms_satisfy_lagrange(traj in traj_strategy()) {
        for m in machines() {
            let (q, qd, _) = traj.at(0.0);
            let h = 1e-5;
            let mdot = (mass_matrix(&m, &(q + qd * h)).unwrap() - mass_matrix(&m, &(q - qd * h)).unwrap()) / (2.0 * h);
            let kin = |q: &Pose6| energy(&m, q, &qd).unwrap().kinetic;
            let dtdq = Vector6::from_fn(|k, _| {
                let e = Vector6::ith(k, h);
                (kin(&(q + e)) - kin(&(q - e))) / (2.0 * h)
            });
            let expected = mdot * qd - dtdq;
            let coriolis = bias_forces(&m, &q, &qd).unwrap() - gravity_forces(&m, &q).unwrap();
            prop_assert!((coriolis - expected).amax() < 1e-6 * (1.0 + expected.amax()),
                "{}: {coriolis} vs {expected}", m.joints()[0].as_str());
            // Gravity: G = ∂V/∂q.
            let pot = |q: &Pose6| energy(&m, q, &qd).unwrap().potential;
            let dvdq = Vector6::from_fn(|k, _| {
                let e = Vector6::ith(k, h);
                (pot(&(q + e)) - pot(&(q - e))) / (2.0 * h)
            });
            let g = gravity_forces(&m, &q).unwrap();
            prop_assert!((g - dvdq).amax() < 1e-6 * (1.0 + g.amax()));
        }
    }

    #[test]
    fn mass_matrix_methods_agree_and_m_is_spd(traj in traj_strategy()) {
        for m in machines() {
            let (q, qd, qdd) = traj.at(0.3);
            let a = mass_matrix(&m, &q).unwrap();
            let b = mass_matrix_unit_accel(&m, &q).unwrap();
            prop_assert!((a - b).amax() < 1e-10 * a.amax(), "{}", (a - b).amax());
            prop_assert!((a - a.transpose()).amax() < 1e-12 * a.amax());
            prop_assert!(a.symmetric_eigenvalues().min() > 0.0);
            // ½ q̇ᵀ M q̇ is the kinetic energy of the bodies.
            let t = energy(&m, &q, &qd).unwrap().kinetic;
            prop_assert!((0.5 * qd.dot(&(a * qd)) - t).abs() < 1e-12 * (1.0 + t));
            // FD(ID(q̈)) = q̈, through F and through τ.
            let f = inverse_dynamics(&m, &q, &qd, &qdd, Frictionless).unwrap();
            let back = forward_dynamics(&m, &q, &qd, &f, Frictionless).unwrap();
            prop_assert!((back - qdd).amax() < 1e-9 * (1.0 + qdd.amax()));
            let tau = cartesian_forces(&m, &q, &qd, &qdd, Frictionless).unwrap();
            let back = forward_dynamics_cartesian(&m, &q, &qd, &tau, Frictionless).unwrap();
            prop_assert!((back - qdd).amax() < 1e-9 * (1.0 + qdd.amax()));
            // τ = M q̈ + h, and ID is affine in q̈.
            let h = bias_forces(&m, &q, &qd).unwrap();
            prop_assert!((a * qdd + h - tau).amax() < 1e-9 * (1.0 + tau.amax()));
        }
    }

    #[test]
    fn joint_space_form_agrees_with_cartesian(traj in traj_strategy()) {
        for m in machines() {
            let (q, qd, qdd) = traj.at(0.7);
            let js = joint_space_dynamics(&m, &q, &qd).unwrap();
            let pose = Pose::new(&m, &q).unwrap();
            let rates = Rates::new(&pose, &qd).unwrap();
            let lddot = Accels::new(&pose, &rates, &qdd).unwrap().lddot;
            let f = inverse_dynamics(&m, &q, &qd, &qdd, Frictionless).unwrap();
            let lhs = js.mj * lddot + js.nj + js.gj;
            prop_assert!((lhs - f).amax() < 1e-8 * (1.0 + f.amax()), "{lhs} vs {f}");
            prop_assert!((js.gj - inverse_dynamics(&m, &q, &Vector6::zeros(), &Vector6::zeros(), Frictionless).unwrap()).amax() < 1e-8 * (1.0 + f.amax()));
        }
    }
}

#[test]
fn id_with_no_velocity_and_no_gravity_is_m_qdd() {
    let m = zero_gravity(&odd_machine(JointCode::SU));
    let q = home() + Vector6::new(0.05, -0.03, 0.02, 0.1, 0.05, -0.1);
    let qdd = Vector6::new(0.3, -0.2, 0.5, 0.7, -0.4, 0.2);
    let tau = cartesian_forces(&m, &q, &Vector6::zeros(), &qdd, Frictionless).unwrap();
    let mq = mass_matrix(&m, &q).unwrap() * qdd;
    assert!((tau - mq).amax() < 1e-10 * tau.amax());
}

#[test]
fn ss_results_do_not_depend_on_axial_inertias() {
    let m = odd_machine(JointCode::SS);
    let mut f = MachineFile::from_machine(&m);
    f.struts.part1.as_mut().unwrap().inertia_axial = 0.0;
    f.struts.part2.as_mut().unwrap().inertia_axial = 9.0;
    let m2 = f.to_machine().unwrap();
    let q = home() + Vector6::new(0.05, -0.03, 0.02, 0.1, 0.05, -0.1);
    let qd = Vector6::new(0.1, 0.2, -0.1, 0.3, -0.2, 0.4);
    let qdd = Vector6::new(0.3, -0.2, 0.5, 0.7, -0.4, 0.2);
    assert_eq!(
        inverse_dynamics(&m, &q, &qd, &qdd, Frictionless).unwrap(),
        inverse_dynamics(&m2, &q, &qd, &qdd, Frictionless).unwrap()
    );
    let (ma, mb) = (mass_matrix(&m, &q).unwrap(), mass_matrix(&m2, &q).unwrap());
    assert!((ma - mb).amax() < 1e-13 * ma.amax(), "{}", (ma - mb).amax());
    // …whereas a U joint lets the strut spin, so its axial inertia matters.
    let mu = odd_machine(JointCode::US);
    let mut fu = MachineFile::from_machine(&mu);
    fu.struts.part2.as_mut().unwrap().inertia_axial = 9.0;
    let mu2 = fu.to_machine().unwrap();
    assert!((mass_matrix(&mu, &q).unwrap() - mass_matrix(&mu2, &q).unwrap()).amax() > 1e-6);
}

#[test]
fn statics_at_home_match_virtual_work() {
    // Virtual work at rest: Σ F_i δl_i = δV for every virtual displacement δq, i.e.
    // J⁻ᵀ F = ∂V/∂q, with V differentiated numerically.
    for j in [JointCode::SS, JointCode::US, JointCode::SU] {
        let m = Machine::ingersoll(j);
        let q = home();
        let f =
            inverse_dynamics(&m, &q, &Vector6::zeros(), &Vector6::zeros(), Frictionless).unwrap();
        let h = 1e-6;
        let pot = |q: &Pose6| energy(&m, q, &Vector6::zeros()).unwrap().potential;
        let dvdq = Vector6::from_fn(|k, _| {
            let e = Vector6::ith(k, h);
            (pot(&(q + e)) - pot(&(q - e))) / (2.0 * h)
        });
        let jinv_t =
            Factored6::new(&Pose::new(&m, &q).unwrap().jacobian_inv().transpose(), "J").unwrap();
        let f_vw = jinv_t.solve(&dvdq);
        assert!((f - f_vw).amax() < 1e-7 * f.amax(), "{j:?}: {f} vs {f_vw}");
        assert!(f.iter().all(|&x| x < 0.0), "struts pull at home: {f}");
    }
}

#[test]
fn reactions_balance_each_strut_and_the_platform() {
    let m = odd_machine(JointCode::SU);
    let q = home() + Vector6::new(0.05, -0.03, 0.02, 0.1, 0.05, -0.1);
    let qd = Vector6::new(0.1, 0.2, -0.1, 0.3, -0.2, 0.4);
    let qdd = Vector6::new(0.3, -0.2, 0.5, 0.7, -0.4, 0.2);
    let d = inverse_dynamics_details(&m, &q, &qd, &qdd, Frictionless).unwrap();
    let g = *m.gravity();
    // Platform: Σ(−R_a,i) + m_p g = m_p ẍ_g.
    let pose = Pose::new(&m, &q).unwrap();
    let rates = Rates::new(&pose, &qd).unwrap();
    let acc = Accels::new(&pose, &rates, &qdd).unwrap();
    let mp = m.mass_properties().unwrap();
    let rbar = pose.rot * mp.platform_com;
    let xg = Vector3::new(qdd[0], qdd[1], qdd[2])
        + acc.alpha.cross(&rbar)
        + rates.omega.cross(&rates.omega.cross(&rbar));
    let sum: Vector3 = d.reaction_platform.iter().sum();
    assert!((-sum + g * mp.platform_mass - xg * mp.platform_mass).norm() < 1e-9);
    // Each strut: the U moment only has a c component; S-S struts carry no moment.
    for i in 0..6 {
        assert!((d.u_moment[i].cross(&d.motion.frames[i].c)).norm() < 1e-12);
        assert!(d.f_normal[i].dot(&pose.n[i]).abs() < 1e-9);
    }
}

#[test]
fn singular_inputs_are_errors() {
    let m = Machine::ingersoll(JointCode::SS);
    // theta = 0: M in angle rates loses rank because T does, and the error says T.
    let q = Pose6::new(0.0, 0.3, 0.0, 0.2, 0.0, 0.0);
    let r = forward_dynamics(&m, &q, &Vector6::zeros(), &Vector6::zeros(), Frictionless);
    assert!(
        matches!(
            r,
            Err(HexaError::Singular { what, threshold, .. })
                if what.starts_with("Euler-rate map T") && threshold == 1e-6
        ),
        "{r:?}"
    );
    let mut bad = Vector6::zeros();
    bad[4] = f64::INFINITY;
    assert!(matches!(
        forward_dynamics(&m, &home(), &Vector6::zeros(), &bad, Frictionless),
        Err(HexaError::NonFinite {
            argument: "F",
            index: 4,
            ..
        })
    ));
}

/// The same physical motion `(p, R, v, ω, a, α)` written in the angles of `seq`: `(q, q̇, q̈)`
/// with `ω = T q̇` and `α = T q̈ + Ṫ q̇` (eqs. 4–5 of the convention).
fn in_convention(
    m: &Machine,
    motion: &(Vector3, Matrix3, Vector3, Vector3, Vector3, Vector3),
) -> (Pose6, Vector6, Vector6) {
    let (p, rot, v, w, a, alpha) = motion;
    let seq = m.orientation();
    let ang = seq.angles(rot, &crate::kinematics::inverse::angles_of(m.home()));
    let t = seq.rate_map(&ang);
    let lu = t.lu();
    let ad = lu.solve(w).unwrap();
    let add = lu.solve(&(alpha - seq.rate_map_dot(&t, &ad) * ad)).unwrap();
    let six = |x: &Vector3, e: &Vector3| Vector6::new(x.x, x.y, x.z, e.x, e.y, e.z);
    (six(p, &ang), six(v, &ad), six(a, &add))
}

proptest! {
    /// The physics cannot depend on the description: strut rates, accelerations, actuator
    /// forces and the platform acceleration of forward dynamics agree across conventions.
    #[test]
    fn the_same_motion_gives_the_same_physics_in_every_convention(
        u in prop::array::uniform18(-1.0..1.0f64),
    ) {
        let base = odd_machine(JointCode::SU);
        let turn = nalgebra::Rotation3::new(Vector3::new(u[3], u[4], u[5]) * 0.3).into_inner();
        let rot = turn * crate::math::rotation::EulerSequence::ZXZ.rotation(&Vector3::new(0.0, -core::f64::consts::FRAC_PI_2, 0.0));
        let motion = (
            Vector3::new(u[0] * 0.2, 0.3 + u[1] * 0.2, u[2] * 0.2),
            rot,
            Vector3::new(u[6], u[7], u[8]) * 0.2,
            Vector3::new(u[9], u[10], u[11]) * 0.3,
            Vector3::new(u[12], u[13], u[14]),
            Vector3::new(u[15], u[16], u[17]),
        );
        let mut reference: Option<(Vector6, Vector6, Vector6, Vector6)> = None;
        for seq in ["ZXZ", "xyz", "ZYX", "yzy"] {
            let mut f = MachineFile::from_machine(&base);
            f.orientation = seq.to_owned();
            f.home = None;
            let m = f.to_machine().unwrap();
            let (q, qd, qdd) = in_convention(&m, &motion);
            let pose = Pose::new(&m, &q).unwrap();
            prop_assert!((pose.rot - rot).amax() < 1e-14);
            let rates = Rates::new(&pose, &qd).unwrap();
            let acc = Accels::new(&pose, &rates, &qdd).unwrap();
            let force = inverse_dynamics(&m, &q, &qd, &qdd, Frictionless).unwrap();
            let back = forward_dynamics(&m, &q, &qd, &force, Frictionless).unwrap();
            let platform_accel = Vector6::new(back[0], back[1], back[2], 0.0, 0.0, 0.0);
            let alpha = pose.omega_map * Vector3::new(back[3], back[4], back[5])
                + rates.omega_map_dot(&pose) * Vector3::new(qd[3], qd[4], qd[5]);
            let platform_accel = platform_accel + Vector6::new(0.0, 0.0, 0.0, alpha.x, alpha.y, alpha.z);
            let now = (rates.ldot, acc.lddot, force, platform_accel);
            if let Some(r) = &reference {
                prop_assert!((now.0 - r.0).amax() < 1e-12 * (1.0 + r.0.amax()), "{seq} ldot");
                prop_assert!((now.1 - r.1).amax() < 1e-11 * (1.0 + r.1.amax()), "{seq} lddot");
                prop_assert!((now.2 - r.2).amax() < 1e-10 * r.2.amax(), "{seq} F {} vs {}", now.2, r.2);
                prop_assert!((now.3 - r.3).amax() < 1e-9 * (1.0 + r.3.amax()), "{seq} FD {} vs {}", now.3, r.3);
            } else {
                reference = Some(now);
            }
        }
    }
}

proptest! {
    /// The moments `N_i` computed in the strut motion's pass, two struts in SSE2 lanes, have
    /// the bits of eq. 57 strut by strut with nalgebra's vectors, on every test machine
    /// (the mixed one pairs struts of different joints).
    #[test]
    fn moments_in_the_motion_pass_are_the_bits_of_eq_57(
        a in prop::array::uniform6(-1.0..1.0f64),
        b in prop::array::uniform6(-1.0..1.0f64),
        c in prop::array::uniform6(-1.0..1.0f64),
    ) {
        let spread = Vector6::new(0.1, 0.1, 0.1, 0.2, 0.2, 0.2);
        let q = home() + Vector6::from(a).component_mul(&spread);
        let (qd, qdd) = (Vector6::from(b), Vector6::from(c) * 3.0);
        for m in machines() {
            let mp = m.mass_properties().unwrap();
            let pose = Pose::new(&m, &q).unwrap();
            let rates = Rates::new(&pose, &qd).unwrap();
            let accels = Accels::new(&pose, &rates, &qdd).unwrap();
            let mut terms = NeTerms::ZERO;
            terms.update(&m, mp, &pose, &rates, &accels, &m.gravity).unwrap();
            let (p1, p2, g, s) = (&mp.part1, &mp.part2, m.gravity, &terms.motion);
            let i_aa = p1.inertia_axial + p2.inertia_axial;
            let i_nn = p1.inertia_normal + p2.inertia_normal;
            for i in 0..6 {
                let (n, l, wi, ai) = (pose.n[i], pose.l[i], s.omega[i], s.alpha[i]);
                let forces = (s.a1[i] - g) * (p1.mass * (l - p1.com_distance))
                    + (s.a2[i] - g) * (p2.mass * p2.com_distance);
                let mut want = n.cross(&forces) + ai * i_nn;
                if m.joints()[i] != JointCode::SS {
                    let axial = i_aa - i_nn;
                    want += n * (axial * ai.dot(&n)) + wi.cross(&n) * (axial * wi.dot(&n));
                }
                let got = terms.big_n[i];
                prop_assert_eq!(want.map(f64::to_bits), got.map(f64::to_bits), "strut {}", i);
            }
        }
    }
}

/// Eq. 68 is solved by 3×3 blocks (`math::blocks`) on every machine of the tests and on the
/// desk example, over poses spread through the workspace (the LU is only the fallback), and
/// the forces agree with the pivoted LU's solve to rounding.
#[test]
fn eq_68_runs_by_blocks_over_the_workspace() {
    use crate::math::blocks::{Blocks6, Solve6};
    let mut all = machines();
    all.push(crate::io::examples::example("desk").unwrap());
    let (qd, qdd) = (
        Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2),
        Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, -0.2),
    );
    for m in &all {
        let centre = *m.home();
        let mut poses = 0;
        for k in 0..64 {
            // A deterministic spread: every axis at -1, 0 or 1 of its range, in turn.
            let s = |j: u32| f64::from((k / 3u32.pow(j % 4)) % 3) - 1.0;
            let q = centre
                + Vector6::new(
                    0.02 * s(0),
                    0.02 * s(1),
                    0.02 * s(2),
                    0.1 * s(3),
                    0.08 * s(0),
                    0.1 * s(1),
                );
            let Ok(pose) = Pose::new(m, &q) else { continue };
            if m.check_stroke(&pose.l).is_err() {
                continue;
            }
            poses += 1;
            let blocks = Blocks6::of_transpose(&pose.j1inv);
            assert!(
                blocks.is_some(),
                "{}: refused at {q}",
                m.joints()[0].as_str()
            );
            let f = inverse_dynamics(m, &q, &qd, &qdd, Frictionless).unwrap();
            // The same solve by the LU.
            let mp = m.mass_properties().unwrap();
            let rates = Rates::new(&pose, &qd).unwrap();
            let accels = Accels::new(&pose, &rates, &qdd).unwrap();
            let mut terms = NeTerms::ZERO;
            terms
                .update(m, mp, &pose, &rates, &accels, &m.gravity)
                .unwrap();
            let lu = Solve6::Lu(Factored6::of_transpose(&pose.j1inv, "J1").unwrap());
            let r = ne_reactions(
                m,
                mp,
                &pose,
                &terms,
                &lu,
                &m.gravity,
                &NO_TORQUES,
                &NO_TORQUES,
            );
            let want = r.unwrap().f;
            assert!(
                (f - want).amax() <= 1e-12 * want.amax(),
                "{f} against {want}"
            );
        }
        assert!(poses >= 40, "{poses} poses in the stroke");
    }
}
