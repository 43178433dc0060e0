//! Checks of the friction model that do not trust the paper: the torque against eqs. 102–106
//! built literally (for several reference axes), the contact-point geometry that fixes eq.
//! 102's sign, dissipation, the power the actuators supply, eq. 108 against the change of
//! Newton–Euler's τ and against virtual work, and FD∘ID.

use super::*;
use crate::dynamics::tests::{home, machines, traj_strategy};
use crate::machine_file::MachineFile;
use crate::simulate::{coupled, join};
use crate::struts::{angular_velocity_map, u_frames};
use proptest::prelude::*;

fn table(mu: f64, r: f64) -> Friction {
    Friction::new(mu, r)
}

/// Eqs. 100–106 as printed, in eq. 103's frame built on the reference axis `k`; returns the
/// torque of eq. 102 (before the slip band) and the friction force.
fn paper(fr: &Friction, reaction: &Vector3, slip: &Vector3, k: &Vector3) -> (Vector3, Vector3) {
    let s = slip.normalize();
    let u = k.cross(&s).normalize();
    let v = s.cross(&u);
    let (ru, rv) = (reaction.dot(&u), reaction.dot(&v));
    if (ru == 0.0 && rv == 0.0) || fr.coefficient == 0.0 {
        return (Vector3::zeros(), Vector3::zeros()); // R along s: eq. 106 is 0/0, F = 0
    }
    let mu = fr.coefficient;
    let mut f = mu / (1.0 + mu * mu).sqrt() * reaction.norm(); // eq. 100
    let mut disc = (ru * ru + rv * rv - f * f).max(0.0).sqrt();
    if ru * ru + rv * rv < f * f {
        f = (ru * ru + rv * rv).sqrt(); // the clamp: one double root
        disc = 0.0;
    }
    let n = (reaction.norm_squared() - f * f).sqrt();
    let mut best: Option<(Vector3, Vector3)> = None;
    for sign in [1.0, -1.0] {
        let th = if (ru + f).abs() >= 0.1 * f {
            2.0 * ((rv + sign * disc) / (ru + f)).atan() // eq. 106
        } else {
            // The same roots of eq. 105, φ ± acos(F/ρ): eq. 106's half-angle form loses its
            // digits near θ = π, where it is 0/0.
            rv.atan2(ru) - sign * (f / (ru * ru + rv * rv).sqrt()).min(1.0).acos()
        };
        let force = (u * th.cos() + v * th.sin()) * f; // eq. 104 through eq. 103
        let tau = -reaction.cross(&force) * (fr.ball_radius / n); // eq. 102
        if best.is_none_or(|(b, _)| tau.dot(&s) < b.dot(&s)) {
            best = Some((tau, force));
        }
    }
    best.unwrap()
}

fn v3() -> impl Strategy<Value = Vector3> {
    prop::array::uniform3(-1.0..1.0f64).prop_map(Vector3::from)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn the_torque_is_eqs_102_to_106_for_any_reference_axis_with_its_physical_sign(
        r in v3(), w in v3(), k in v3(), mu in 0.0..1.5f64, scale in 1.0..3000.0f64,
    ) {
        prop_assume!(w.norm() > 1e-2 && k.normalize().cross(&w.normalize()).norm() > 1e-3);
        let fr = table(mu, 0.03);
        let reaction = r * scale;
        let slip = w * 2.0; // outside the slip band
        let ours = ball_torque(&fr, &reaction, &slip);
        let tol = 1e-12 * fr.ball_radius * reaction.norm();
        for axis in [Vector3::z(), Vector3::x(), k] {
            if axis.normalize().cross(&slip.normalize()).norm() < 1e-3 {
                continue; // eq. 103's frame is undefined there
            }
            let (tau, force) = paper(&fr, &reaction, &slip, &axis);
            prop_assert!((ours - tau).norm() <= tol, "{ours} {tau} axis {axis}");
            // Eq. 102's sign: the torque is that of F at the contact point ρ = −r N/|N|,
            // where the socket pushes the ball towards its centre; F ⊥ s and F ⊥ N.
            let normal = reaction - force;
            let rho = -normal.normalize() * fr.ball_radius;
            prop_assert!((rho.cross(&force) - tau).norm() <= tol);
            prop_assert!(force.dot(&slip.normalize()).abs() <= 1e-12 * scale);
            prop_assert!(force.dot(&normal).abs() <= 1e-9 * scale * scale);
            // Coulomb: |F| = μ|N| outside the clamp, less within it.
            prop_assert!(force.norm() <= mu * normal.norm() * (1.0 + 1e-12) + 1e-12 * scale);
        }
        // Opposes the slip (friction power ≤ 0), band or not.
        // (Zero to rounding within the clamp.)
        let eps = 1e-13 * ours.norm();
        prop_assert!(ours.dot(&slip.normalize()) <= eps);
        let slow = w.normalize() * 1e-3 * (w.norm() / 1.8).min(1.0);
        prop_assert!(ball_torque(&fr, &reaction, &slow).dot(&slow.normalize()) <= eps);
    }
}

#[test]
fn the_torque_is_continuous_across_the_clamp_and_the_slip_band_and_zero_at_rest() {
    let fr = table(0.1, 0.025);
    let s = Vector3::new(0.3, -0.5, 0.8).normalize();
    let e = s.cross(&Vector3::x()).normalize();
    // R at an angle a from s; the clamp starts at a = atan μ.
    let at = |a: f64| ball_torque(&fr, &((s * a.cos() + e * a.sin()) * 1000.0), &(s * 0.5));
    let edge = fr.coefficient.atan();
    for d in [1e-6, 1e-8, 1e-10] {
        let (inside, outside) = (at(edge - d), at(edge + d));
        // Continuous, not Lipschitz: F turns out of R's plane by w = √(2 F Δρ) ≈ 450 √d N,
        // and the torque with it, by about r w ≈ 11 √d N·m.
        assert!(
            (inside - outside).norm() < 15.0 * d.sqrt(),
            "{d} {inside} {outside}"
        );
    }
    // Inside the clamp no work is done about s; outside it is −r μ √(ρ² − F²).
    assert!(at(edge * 0.5).dot(&s).abs() < 1e-12);
    let a: f64 = 0.7;
    let (rho, f) = (
        1000.0 * a.sin(),
        1000.0 * fr.coefficient / fr.coefficient.hypot(1.0),
    );
    let expect = -fr.ball_radius * fr.coefficient * (rho * rho - f * f).sqrt();
    assert!((at(a).dot(&s) - expect).abs() < 1e-10 * expect.abs());
    // The band: exactly Coulomb at and beyond its edge, x (2 − x) of it inside, 0 at rest.
    let r = Vector3::new(100.0, -300.0, 50.0);
    let full = ball_torque(&fr, &r, &(s * fr.slip_band));
    assert_eq!(full, ball_torque(&fr, &r, &(s * 10.0)));
    let half = ball_torque(&fr, &r, &(s * fr.slip_band * 0.5));
    assert!((half - full * 0.75).norm() < 1e-14 * full.norm());
    assert!(ball_torque(&fr, &r, &(s * 1e-300)).norm() < 1e-290);
    assert_eq!(ball_torque(&fr, &r, &Vector3::zeros()), Vector3::zeros());
    assert_eq!(ball_torque(&fr, &Vector3::zeros(), &s), Vector3::zeros());
    assert_eq!(ball_torque(&fr, &(s * 5.0), &s), Vector3::zeros());
    // μ → ∞ stays finite.
    let sticky = table(1e300, 0.025);
    assert!(ball_torque(&sticky, &r, &s).iter().all(|x| x.is_finite()));
}

fn with_friction(m: &Machine, mu: f64, r: f64, tolerance: f64) -> Machine {
    let mut f = MachineFile::from_machine(m);
    // Harsh tables (13 times the default μ r) may need more than the default cap of 50
    // near the clamp's edge; the cap is not what these tests test.
    let max_iterations = if mu * r > 0.01 { 1000 } else { 50 };
    f.friction = Some(Friction {
        tolerance,
        max_iterations,
        ..Friction::new(mu, r)
    });
    f.to_machine().unwrap()
}

/// `∂ω_r/∂q̇` at the platform and base joints, from the strut kinematics (no Newton–Euler).
fn slip_maps(
    m: &Machine,
    pose: &Pose,
) -> ([nalgebra::Matrix3x6<f64>; 6], [nalgebra::Matrix3x6<f64>; 6]) {
    let frames = u_frames(m, pose).unwrap();
    let g = angular_velocity_map(m, pose, &frames);
    let mut j2inv = crate::types::Matrix6::identity();
    j2inv
        .fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&pose.omega_map);
    let mut plat = nalgebra::Matrix3x6::<f64>::zeros();
    plat.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&crate::types::Matrix3::identity());
    (
        core::array::from_fn(|i| (g[i] - plat) * j2inv),
        core::array::from_fn(|i| g[i] * j2inv),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// On every machine (SS, US, SU, mixed; odd mass properties; gravity on and off):
    /// dissipation, the power the actuators supply, eq. 108, virtual work and FD∘ID.
    #[test]
    fn friction_dissipates_and_eq_108_is_the_change_of_tau(
        traj in traj_strategy(), t in 0.0..2.0f64, big in proptest::bool::ANY,
    ) {
        let (q, qd, qdd) = traj.at(t);
        for m in machines() {
            // The big friction (13 times the default μ r) with a tighter tolerance: near the
            // clamp's edge q̈ is sensitive to the last digits of the reactions.
            let m = if big { with_friction(&m, 0.4, 0.08, 1e-12) } else { m };
            let d0 = crate::dynamics::inverse_dynamics_details(&m, &q, &qd, &qdd).unwrap();
            let d = inverse_dynamics_details(&m, &q, &qd, &qdd).unwrap();
            let sol = d.friction.unwrap();
            let cap = if big { 1000 } else { 8 };
            prop_assert!(sol.iterations >= 1 && sol.iterations <= cap, "{}", sol.iterations);
            prop_assert!(sol.change <= m.friction().unwrap().tolerance);
            for i in 0..6 {
                for (tau, w) in [
                    (sol.torque_platform[i], sol.slip_platform[i]),
                    (sol.torque_base[i], sol.slip_base[i]),
                ] {
                    // Zero to rounding within the clamp, negative outside it.
                    prop_assert!(tau.dot(&w) <= 1e-13 * tau.norm() * w.norm(), "{tau} {w}");
                }
            }
            let pose = Pose::new(&m, &q).unwrap();
            let ldot = pose.jacobian_inv() * qd;
            let p = sol.power();
            let supplied = (d.f - d0.f).dot(&ldot);
            let scale = d.f.abs().dot(&ldot.abs()) + 1e-6;
            prop_assert!((supplied + p).abs() <= 1e-9 * scale, "{supplied} {p}");
            prop_assert!(supplied >= -1e-9 * scale);
            // Eq. 108 and virtual work against Newton–Euler's τ.
            let dtau = d.tau - d0.tau;
            let t_f = friction_forces(&m, &q, &d).unwrap();
            let (ga, gb) = slip_maps(&m, &pose);
            let mut vw = Vector6::zeros();
            for i in 0..6 {
                vw -= ga[i].tr_mul(&sol.torque_platform[i]) + gb[i].tr_mul(&sol.torque_base[i]);
            }
            let tol = 1e-9 * (1.0 + d.tau.amax());
            prop_assert!((t_f - dtau).amax() <= tol, "{t_f} {dtau}");
            prop_assert!((vw - dtau).amax() <= tol, "{vw} {dtau}");
            // FD∘ID.
            let (back, fsol) = forward_dynamics(&m, &q, &qd, &d.f).unwrap();
            prop_assert!((back - qdd).amax() <= 1e-9 * (1.0 + qdd.amax()), "{back} {qdd}");
            prop_assert!(fsol.iterations <= cap + 2, "{}", fsol.iterations);
            // Only S–S struts have an axial residual; a U joint carries it.
            for i in 0..6 {
                if m.joints[i] != JointCode::SS {
                    prop_assert_eq!(sol.axial_residual[i], 0.0);
                }
                if m.joints[i] == JointCode::SU {
                    prop_assert_eq!(sol.torque_platform[i], Vector3::zeros());
                }
                if m.joints[i] == JointCode::US {
                    prop_assert_eq!(sol.torque_base[i], Vector3::zeros());
                }
            }
        }
    }
}

#[test]
fn mu_zero_gives_the_frictionless_numbers_to_the_bit() {
    let (q, qd, qdd) = (
        home() + Vector6::new(0.02, -0.01, 0.03, 0.1, 0.05, -0.1),
        Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2),
        Vector6::new(-0.5, 0.3, 0.2, 0.4, 0.7, -0.3),
    );
    for m0 in machines() {
        let m = with_friction(&m0, 0.0, 0.025, 1e-10);
        let d0 = crate::dynamics::inverse_dynamics_details(&m, &q, &qd, &qdd).unwrap();
        let d = inverse_dynamics_details(&m, &q, &qd, &qdd).unwrap();
        assert_eq!((d.f, d.tau), (d0.f, d0.tau));
        assert_eq!(
            (d.reaction_platform, d.reaction_base),
            (d0.reaction_platform, d0.reaction_base)
        );
        let f = d0.f;
        let fd0 = crate::dynamics::forward_dynamics(&m, &q, &qd, &f).unwrap();
        assert_eq!(forward_dynamics(&m, &q, &qd, &f).unwrap().0, fd0);
        let x = join(&q, &qd, &Vector6::repeat(3.0));
        let v = Vector6::repeat(2.0);
        let a = coupled(&m, &x, &v, JointModel::Frictionless, "t").unwrap();
        let b = coupled(&m, &x, &v, JointModel::Coulomb, "t").unwrap();
        assert_eq!(a.xdot, b.xdot);
    }
}

#[test]
fn the_coupled_system_with_friction_is_the_drive_against_friction_inverse_dynamics() {
    for m in machines() {
        let m = with_friction(&m, 0.3, 0.05, 1e-10);
        let q = home() + Vector6::new(0.05, 0.02, -0.03, 0.1, -0.05, 0.1);
        let qd = Vector6::new(0.2, -0.1, 0.15, 0.2, -0.3, 0.1);
        let x = join(&q, &qd, &Vector6::new(20.0, -10.0, 5.0, 30.0, -25.0, 10.0));
        let v = Vector6::new(10.0, -5.0, 3.0, 8.0, 2.0, -7.0);
        let c = coupled(&m, &x, &v, JointModel::Coulomb, "t").unwrap();
        let qdd = c.xdot.fixed_rows::<6>(6).into_owned();
        let f = inverse_dynamics(&m, &q, &qd, &qdd).unwrap();
        assert!((f - c.force).amax() < 1e-9 * f.amax(), "{f} {}", c.force);
        let f0 = crate::dynamics::inverse_dynamics(&m, &q, &qd, &qdd).unwrap();
        assert!((f - f0).amax() > 1e-3, "friction changes the forces");
        assert!(c.friction.unwrap().iterations >= 2);
    }
}

#[test]
fn a_fixed_point_that_cannot_converge_is_an_error_with_the_count_and_the_change() {
    let q = home() + Vector6::new(0.05, 0.02, -0.03, 0.1, -0.05, 0.1);
    let qd = Vector6::new(0.2, -0.1, 0.15, 0.2, -0.3, 0.1);
    let m0 = Machine::ingersoll(JointCode::SS);
    let mut f = MachineFile::from_machine(&m0);
    f.friction = Some(Friction {
        max_iterations: 1,
        ..Friction::new(0.1, 0.025)
    });
    let m = f.to_machine().unwrap();
    match inverse_dynamics(&m, &q, &qd, &Vector6::zeros()) {
        Err(HexaError::NotConverged {
            iterations: 1,
            residual,
            ..
        }) => assert!(residual > 1e-10 && residual < 1e-1, "{residual}"),
        other => panic!("{other:?}"),
    }
    // A ball as large as the machine and a sticky joint: the map does not contract.
    let mut f = MachineFile::from_machine(&m0);
    f.friction = Some(Friction::new(5.0, 3.0));
    let m = f.to_machine().unwrap();
    assert!(matches!(
        inverse_dynamics(&m, &q, &qd, &Vector6::zeros()),
        Err(HexaError::NotConverged { iterations: 50, .. })
    ));
    assert!(matches!(
        forward_dynamics(&m, &q, &qd, &Vector6::repeat(-3000.0)),
        Err(HexaError::NotConverged { .. })
    ));
    // No table, no friction.
    let mut f = MachineFile::from_machine(&m0);
    f.friction = None;
    let bare = f.to_machine().unwrap();
    assert!(matches!(
        inverse_dynamics(&bare, &q, &qd, &Vector6::zeros()),
        Err(HexaError::MissingTable {
            table: "[friction]",
            method: "inverse_dynamics"
        })
    ));
}

/// The default cap (50) is enough, with room, for μ up to 3: along the Fig. 10 circle and on
/// random states, including the two states where an earlier version stagnated.
#[test]
fn the_fixed_point_converges_within_the_default_cap_up_to_mu_3() {
    use crate::trajectory::{tilted_circle, TRAPEZOID_9_1};
    let circle = tilted_circle(TRAPEZOID_9_1);
    let mut states: Vec<[Vector6; 3]> = (1..=801)
        .map(|k| {
            let s = circle.sample(
                circle.duration() * k as f64 / 802.0,
                crate::simulate::Side::After,
            );
            [s.q, s.qd, s.qdd]
        })
        .collect();
    // A fixed linear congruential sequence: the same states on every run.
    let mut seed: u64 = 20031;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..300 {
        let mut v = || Vector6::from_fn(|_, _| uniform());
        let q = home() + v().component_mul(&Vector6::new(0.1, 0.1, 0.1, 0.2, 0.2, 0.2));
        states.push([q, v() * 0.3, v() * 2.0]);
    }
    let stalled = [
        (
            1.55,
            [
                -0.26652, 0.15086, -0.25831, 0.14914, -0.06663, -0.11541, 0.06663, 0.03728, 0.06458,
            ],
        ),
        (
            1.73125,
            [
                0.39970627566913,
                0.30766311279299,
                0.01327290070160,
                -0.00670904936238,
                0.08748563430931,
                0.15152956355611,
                -0.11490916958389,
                0.49816440269593,
                0.86284605599156,
            ],
        ),
    ];
    for j in [JointCode::SS, JointCode::US] {
        let mut worst = 0;
        for mu in [0.1, 1.0, 1.55, 1.73125, 2.0, 3.0] {
            let m = with_friction(&Machine::ingersoll(j), mu, 0.025, 1e-10);
            for (at, s) in stalled {
                if at == mu && j == JointCode::SS {
                    let p = |k: usize| Vector6::new(s[k], s[k + 1], s[k + 2], 0.0, 0.0, 0.0);
                    let q =
                        p(0) + Vector6::new(0.0, 0.0, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0);
                    let d = inverse_dynamics_details(&m, &q, &p(3), &p(6)).unwrap();
                    worst = worst.max(d.friction.unwrap().iterations);
                }
            }
            for [q, qd, qdd] in &states {
                let d = inverse_dynamics_details(&m, q, qd, qdd)
                    .unwrap_or_else(|e| panic!("{j:?} mu {mu}: {e}"));
                worst = worst.max(d.friction.unwrap().iterations);
            }
        }
        // (Measured: at most 19 (SS) and 20 (US) iterations; on 1000 other random states
        // at μ = 3, 33 and 23.)
        assert!(worst <= 40, "{j:?}: {worst} iterations");
    }
}
