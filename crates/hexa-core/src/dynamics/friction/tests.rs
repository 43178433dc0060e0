//! Checks of the friction model that do not trust the paper: the torque against eqs. 102–106
//! built literally (for several reference axes), the contact-point geometry that fixes eq.
//! 102's sign, dissipation, the power the actuators supply, eq. 108 against the change of
//! Newton–Euler's τ and against virtual work, and FD∘ID.

use super::*;
use crate::drives::coupled::{coupled, join};
use crate::dynamics::joints::JointModel;
use crate::dynamics::rigid::tests::{home, machines, odd_machine, traj_strategy, zero_gravity};
use crate::dynamics::{inverse_dynamics, inverse_dynamics_details};
use crate::io::machine_file::MachineFile;
use crate::kinematics::struts::{angular_velocity_map, u_frames};
use proptest::prelude::*;

// Forward dynamics with joint friction, with its solution.
fn forward_dynamics(
    m: &Machine,
    q: &Pose6,
    qd: &Vector6,
    f: &Vector6,
) -> Result<(Vector6, FrictionSolution)> {
    let (qdd, sol) = crate::dynamics::forward_dynamics_details(m, q, qd, f, JointModel::Coulomb)?;
    Ok((qdd, sol.expect("friction was asked for")))
}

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

/// `n` cases in `cargo test`, scaled as `PROPTEST_CASES` scales proptest's default of 256
/// (`make fuzz` sets it to 1024).
fn cases(n: u32) -> ProptestConfig {
    ProptestConfig::with_cases((n * ProptestConfig::default().cases / 256).max(1))
}

fn v3() -> impl Strategy<Value = Vector3> {
    prop::array::uniform3(-1.0..1.0f64).prop_map(Vector3::from)
}

proptest! {
    #![proptest_config(cases(500))]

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
    let mut j2inv = crate::math::types::Matrix6::identity();
    j2inv
        .fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&pose.omega_map);
    let mut plat = nalgebra::Matrix3x6::<f64>::zeros();
    plat.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&crate::math::types::Matrix3::identity());
    (
        core::array::from_fn(|i| (g[i] - plat) * j2inv),
        core::array::from_fn(|i| g[i] * j2inv),
    )
}

proptest! {
    #![proptest_config(cases(24))]

    /// On every machine (SS, US, SU, mixed; odd mass properties; gravity on and off):
    /// dissipation, the power the actuators supply, eq. 108, virtual work and FD∘ID.
    #[test]
    fn friction_dissipates_and_eq_108_is_the_change_of_tau(
        traj in traj_strategy(), t in 0.0..2.0f64, big in proptest::bool::ANY,
    ) {
        let (q, qd, qdd) = traj.at(t);
        let mut at_the_edge = 0;
        for m in machines() {
            // The big friction (13 times the default μ r) with a tighter tolerance: near the
            // clamp's edge q̈ is sensitive to the last digits of the reactions.
            let m = if big { with_friction(&m, 0.4, 0.08, 1e-12) } else { m };
            let d0 = inverse_dynamics_details(&m, &q, &qd, &qdd, JointModel::Frictionless).unwrap();
            let Some(d) = settled(inverse_dynamics_details(&m, &q, &qd, &qdd, JointModel::Coulomb), big)? else {
                at_the_edge += 1;
                continue;
            };
            let sol = d.friction.unwrap();
            // The default table converges within its default cap (4 to 7 iterations on the
            // default machine; `make fuzz` found 25 on the odd U–S machine).
            let cap = if big { 1000 } else { Friction::MAX_ITERATIONS as usize };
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
            let Some((back, fsol)) = settled(forward_dynamics(&m, &q, &qd, &d.f), big)? else {
                at_the_edge += 1;
                continue;
            };
            // ID∘FD: forward dynamics' answer is a solution. FD∘ID only with the default
            // table: with 13 times its μ r two accelerations can need the same forces (found by
            // `make fuzz`: q̈ 3e-3 apart, their forces 1e-13 apart), and either is an answer.
            let Some(again) = settled(inverse_dynamics(&m, &q, &qd, &back, JointModel::Coulomb), big)? else {
                at_the_edge += 1;
                continue;
            };
            prop_assert!((again - d.f).amax() <= 1e-9 * (1.0 + d.f.amax()), "{again} {}", d.f);
            if !big {
                // As good as the two fixed points' tolerance (1e-10 of the reactions), times
                // q̈'s sensitivity to them: `make fuzz` found 2e-9 on a slow state.
                let tol = 100.0 * m.friction().unwrap().tolerance * (1.0 + qdd.amax());
                prop_assert!((back - qdd).amax() <= tol, "{back} {qdd}");
            }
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
        // (Found by `make fuzz`, at about one machine and state in 3000.)
        prop_assert!(at_the_edge <= 1, "{at_the_edge} machines with a reaction at the edge");
    }
}

/// Whether `e` is the fixed point's NotConverged: with a harsh table, a reaction can sit
/// exactly at the clamp's edge, where the torque grows as the square root of the distance
/// to it and no step length converges on it (see
/// `a_reaction_at_the_clamps_edge_is_not_converged_within_1e_4`). The documented error, not
/// a wrong number.
fn at_the_clamps_edge(e: &HexaError) -> bool {
    matches!(
        e,
        HexaError::NotConverged {
            what: FIXED_POINT,
            ..
        }
    )
}

/// `Some` answer, `None` for the documented failure at the clamp's edge (with the big table
/// only), a failing test case for any other error.
fn settled<T>(r: Result<T>, big: bool) -> core::result::Result<Option<T>, TestCaseError> {
    match r {
        Ok(x) => Ok(Some(x)),
        Err(e) if big && at_the_clamps_edge(&e) => Ok(None),
        Err(e) => Err(TestCaseError::fail(format!("{e}"))),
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
        let d0 = inverse_dynamics_details(&m, &q, &qd, &qdd, JointModel::Frictionless).unwrap();
        let d = inverse_dynamics_details(&m, &q, &qd, &qdd, JointModel::Coulomb).unwrap();
        assert_eq!((d.f, d.tau), (d0.f, d0.tau));
        assert_eq!(
            (d.reaction_platform, d.reaction_base),
            (d0.reaction_platform, d0.reaction_base)
        );
        let f = d0.f;
        let fd0 =
            crate::dynamics::forward_dynamics(&m, &q, &qd, &f, JointModel::Frictionless).unwrap();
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
        let f = inverse_dynamics(&m, &q, &qd, &qdd, JointModel::Coulomb).unwrap();
        assert!((f - c.force).amax() < 1e-9 * f.amax(), "{f} {}", c.force);
        let f0 = inverse_dynamics(&m, &q, &qd, &qdd, JointModel::Frictionless).unwrap();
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
    match inverse_dynamics(&m, &q, &qd, &Vector6::zeros(), JointModel::Coulomb) {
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
        inverse_dynamics(&m, &q, &qd, &Vector6::zeros(), JointModel::Coulomb),
        Err(HexaError::NotConverged { iterations: 50, .. })
    ));
    assert!(matches!(
        forward_dynamics(&m, &q, &qd, &Vector6::repeat(-3000.0)),
        Err(HexaError::NotConverged { iterations: 50, .. })
    ));
    // No table, no friction.
    let mut f = MachineFile::from_machine(&m0);
    f.friction = None;
    let bare = f.to_machine().unwrap();
    assert!(matches!(
        inverse_dynamics(&bare, &q, &qd, &Vector6::zeros(), JointModel::Coulomb),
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
    use crate::motion::circle::{tilted_circle, TRAPEZOID_9_1};
    let circle = tilted_circle(TRAPEZOID_9_1);
    let mut states: Vec<[Vector6; 3]> = (1..=801)
        .map(|k| {
            let s = circle.sample(
                circle.duration() * k as f64 / 802.0,
                crate::motion::side::Side::After,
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
                    let d = inverse_dynamics_details(&m, &q, &p(3), &p(6), JointModel::Coulomb)
                        .unwrap();
                    worst = worst.max(d.friction.unwrap().iterations);
                }
            }
            for [q, qd, qdd] in &states {
                let d = inverse_dynamics_details(&m, q, qd, qdd, JointModel::Coulomb)
                    .unwrap_or_else(|e| panic!("{j:?} mu {mu}: {e}"));
                worst = worst.max(d.friction.unwrap().iterations);
            }
        }
        // (Measured: at most 19 (SS) and 20 (US) iterations; on 1000 other random states
        // at μ = 3, 33 and 23.)
        assert!(worst <= 40, "{j:?}: {worst} iterations");
    }
}

/// The states of the reference values below: every ball slips, by 8e-3 rad/s or more
/// (outside the slip band).
fn reference_states() -> [[Vector6; 3]; 2] {
    [
        [
            home() + Vector6::new(0.02, -0.01, 0.03, 0.1, 0.05, -0.1),
            Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2),
            Vector6::new(-0.5, 0.3, 0.2, 0.4, 0.7, -0.3),
        ],
        [
            home() + Vector6::new(0.05, 0.02, -0.03, 0.1, -0.05, 0.1),
            Vector6::new(0.2, -0.1, 0.15, 0.2, -0.3, 0.1),
            Vector6::new(1.0, -2.0, 0.5, -1.5, 0.8, 2.0),
        ],
    ]
}

/// The actuator forces of the forward-dynamics references, N.
const REFERENCE_FD_FORCES: [f64; 6] = [-1500.0, 2500.0, -800.0, 1200.0, -2000.0, 900.0];

/// At each reference state of the default machines (μ = 0.1, r = 0.025 m): the actuator
/// forces `F` with friction, N; the friction power `Σ τ · ω_r`, W; and `q̈` of forward
/// dynamics with friction under [`REFERENCE_FD_FORCES`].
struct Reference {
    f: [f64; 6],
    power: f64,
    qdd: [f64; 6],
}

/// From the independent numpy oracle, tests/oracle/friction.py: printed by
/// `.venv/bin/python tests/friction_references.py` (which pytest checks against this block),
/// that is `inverse_dynamics_details(..., friction=True, JointModel::Coulomb)`, `friction_power` and
/// `forward_dynamics(..., friction=True)` on `hexapod.Machine.ingersoll(code).to_dict()` with
/// the friction tolerance 1e-15 (cap 1000), at `reference_states`. The oracle iterates the
/// fixed point plainly, without Anderson steps, and builds the torques of eqs. 102–106 in eq.
/// 103's frame; it agrees with this crate to 2e-15 relative here, and the test allows 1e-12.
const REFERENCES: [(JointCode, [Reference; 2]); 3] = [
    (
        JointCode::SS,
        [
            Reference {
                f: [
                    -473.11797475251933,
                    -943.7061213992481,
                    -793.2919907289205,
                    -825.250990270577,
                    -494.65155028924397,
                    -1158.9272952978558,
                ],
                power: -3.3688575639782887,
                qdd: [
                    0.4213624136583737,
                    -11.199176114425788,
                    -0.44759769601213967,
                    -7.897744402127067,
                    -22.051652859237535,
                    45.73154279465472,
                ],
            },
            Reference {
                f: [
                    -464.093183318918,
                    -1098.9425458422904,
                    -381.75384210117386,
                    -466.98975275805446,
                    -1427.4763081073893,
                    140.3162456105648,
                ],
                power: -3.5699925949992855,
                qdd: [
                    -0.28395532383286254,
                    -11.476445995814453,
                    -0.38436124191122717,
                    -2.4144160839319637,
                    -21.675870315395425,
                    44.72642823474591,
                ],
            },
        ],
    ),
    (
        JointCode::US,
        [
            Reference {
                f: [
                    -474.50489395052534,
                    -940.7366249003574,
                    -794.8221746485785,
                    -827.8467260993309,
                    -489.32954887747127,
                    -1162.7125785461062,
                ],
                power: -2.558739199118022,
                qdd: [
                    0.4315428479243262,
                    -11.20434902518508,
                    -0.44250146260278517,
                    -7.890702887422839,
                    -22.061599906017832,
                    45.75850051650247,
                ],
            },
            Reference {
                f: [
                    -467.01326269002595,
                    -1094.2399054889593,
                    -383.76975048794054,
                    -469.5541331807592,
                    -1422.20133947262,
                    137.4189875596681,
                ],
                power: -2.272550641735188,
                qdd: [
                    -0.2728709755079818,
                    -11.47842385267948,
                    -0.3747871674247524,
                    -2.4023029685825286,
                    -21.68779316793674,
                    44.724425211709104,
                ],
            },
        ],
    ),
    (
        JointCode::SU,
        [
            Reference {
                f: [
                    -457.06936410669005,
                    -959.9836295422831,
                    -784.4114167673916,
                    -836.5619857940371,
                    -518.0331827580594,
                    -1132.0117612834915,
                ],
                power: -1.085196713346717,
                qdd: [
                    0.3081561012874539,
                    -11.206067659049102,
                    -0.48005327458005,
                    -7.104301904019203,
                    -22.284969274694166,
                    44.88457175078173,
                ],
            },
            Reference {
                f: [
                    -438.8748229589452,
                    -1126.6274575735083,
                    -394.70593982739797,
                    -452.42883151405283,
                    -1436.929852789505,
                    151.46792895470838,
                ],
                power: -1.5437532221101742,
                qdd: [
                    -0.3327997873971139,
                    -11.48404350753022,
                    -0.4887198158691115,
                    -2.0707806312427253,
                    -22.3902911988805,
                    44.05986663026977,
                ],
            },
        ],
    ),
];

fn relative_error(got: &Vector6, expected: &[f64; 6]) -> f64 {
    let e = Vector6::from(*expected);
    (got - e).amax() / e.amax()
}

/// The model's numbers, not only its identities: forces, friction power and forward
/// dynamics against the oracle's, on the three joint codes. Friction moves `F` by 0.4 to
/// 2 % here, so a torque lost at one ball, a wrong sign or a wrong factor shows some 1e8
/// times above the tolerance.
#[test]
fn the_friction_is_the_oracles_at_fixed_states() {
    for (code, refs) in &REFERENCES {
        // Converged well below the comparison's tolerance.
        let m = with_friction(&Machine::ingersoll(*code), 0.1, 0.025, 1e-13);
        for ([q, qd, qdd], r) in reference_states().iter().zip(refs) {
            let d = inverse_dynamics_details(&m, q, qd, qdd, JointModel::Coulomb).unwrap();
            let sol = d.friction.unwrap();
            let mut slips = sol.slip_platform.iter().chain(&sol.slip_base);
            assert!(slips.all(|w| w.norm() > 8e-3), "{code:?}");
            let e = relative_error(&d.f, &r.f);
            assert!(e < 1e-12, "{code:?} F: {e:e}\n{}", d.f);
            let p = sol.power();
            assert!(
                (p - r.power).abs() < 1e-12 * r.power.abs(),
                "{code:?} P: {p} {}",
                r.power
            );
            let (qdd_f, _) =
                forward_dynamics(&m, q, qd, &Vector6::from(REFERENCE_FD_FORCES)).unwrap();
            let e = relative_error(&qdd_f, &r.qdd);
            assert!(e < 1e-12, "{code:?} qdd: {e:e}\n{qdd_f}");
        }
    }
}

/// The reactions of the twelve joints as one vector, platform joints first.
fn flat(platform: &PerStrut3, base: &PerStrut3) -> Flat {
    Flat::from_fn(|k, _| {
        let (joint, c) = (k / 3, k % 3);
        if joint < N_STRUTS {
            platform[joint][c]
        } else {
            base[joint - N_STRUTS][c]
        }
    })
}

/// The largest change of one joint's reaction from `x` to `g`, over the largest reaction of
/// `g`, over all twelve joints (written here, not taken from the fixed point's `measure`).
fn largest_joint_change(x: &Flat, g: &Flat) -> f64 {
    let joint = |v: &Flat, k: usize| Vector3::new(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
    let delta = (0..12).map(|k| (joint(g, k) - joint(x, k)).norm());
    let scale = (0..12).map(|k| joint(g, k).norm());
    delta.fold(0.0, f64::max) / scale.fold(0.0, f64::max)
}

/// One more step of the fixed point from the reactions that inverse dynamics returned: their
/// friction torques, and the reactions Newton–Euler gives with those; the relative change.
fn one_more_step(m: &Machine, q: &Pose6, qd: &Vector6, qdd: &Vector6) -> (f64, usize) {
    let d = inverse_dynamics_details(m, q, qd, qdd, JointModel::Coulomb).unwrap();
    let (mp, fr) = (
        m.require_mass("t").unwrap(),
        m.require_friction("t").unwrap(),
    );
    let pose = Pose::new(m, q).unwrap();
    let rates = Rates::new(&pose, qd).unwrap();
    let accels = Accels::new(&pose, &rates, qdd).unwrap();
    let mut terms = NeTerms::ZERO;
    terms
        .update(m, mp, &pose, &rates, &accels, &m.gravity)
        .unwrap();
    let j1t = factor_j1t(&pose).unwrap();
    let x = flat(&d.reaction_platform, &d.reaction_base);
    let tau = Slips::new(m, fr, &rates, &terms.motion).torques(&x);
    let r = ne_reactions(m, mp, &pose, &terms, &j1t, &m.gravity, &tau.0, &tau.1).unwrap();
    let sol = d.friction.unwrap();
    (
        largest_joint_change(&x, &flat(&r.platform, &r.base)),
        sol.iterations,
    )
}

/// The returned reactions are a fixed point to the tolerance, at every joint: one more step
/// from them moves none by more than the tolerance times the largest.
#[test]
fn one_more_step_from_the_returned_reactions_moves_them_by_less_than_the_tolerance() {
    let mut states: Vec<[Vector6; 3]> = reference_states().to_vec();
    states.push([
        home() + Vector6::new(-0.04, 0.03, 0.02, -0.1, 0.08, 0.05),
        Vector6::new(-0.3, 0.25, -0.1, -0.2, 0.4, -0.3),
        Vector6::new(2.0, 1.0, -1.5, 0.5, -0.8, 1.2),
    ]);
    for m in machines() {
        for (mu, r, tol) in [(0.1, 0.025, 1e-10), (0.4, 0.08, 1e-12), (0.1, 0.025, 1e-4)] {
            let m = with_friction(&m, mu, r, tol);
            for [q, qd, qdd] in &states {
                let (change, iterations) = one_more_step(&m, q, qd, qdd);
                assert!(
                    change <= tol,
                    "μ {mu}: {change:e} after {iterations} iterations"
                );
            }
        }
    }
}

/// Found by `make fuzz` (seed 203128026): with 13 times the default μ r, ball 0's reaction
/// ends 0.06 % outside the clamp's edge, where the torque grows as the square root of the
/// distance to it, and full steps (plain or accelerated) cycle between two iterates 5e-4
/// apart; halved steps converge.
#[test]
fn a_reaction_at_the_clamps_edge_converges() {
    let q = Vector6::new(
        0.009592804441575276,
        0.2121266644267984,
        0.06032454387160548,
        -0.14382800485467284,
        -1.6500403451731191,
        -0.21210143728292483,
    );
    let qd = Vector6::new(
        0.08473530167904003,
        0.007429179188353387,
        0.06317927280176455,
        0.002172105273421028,
        -0.0008519011501708343,
        0.0025525721474461034,
    );
    let qdd = Vector6::new(
        0.39438767603196745,
        -0.01868876928040744,
        -0.17291996389597772,
        0.001441703638298101,
        0.08663994646014817,
        0.0014905294494435039,
    );
    let m = with_friction(&Machine::ingersoll(JointCode::SS), 0.4, 0.08, 1e-12);
    let (change, iterations) = one_more_step(&m, &q, &qd, &qdd);
    assert!(
        change <= 1e-12 && iterations <= 200,
        "{change:e} {iterations}"
    );
    let d = inverse_dynamics_details(&m, &q, &qd, &qdd, JointModel::Coulomb).unwrap();
    let (back, _) = forward_dynamics(&m, &q, &qd, &d.f).unwrap();
    assert!(
        (back - qdd).amax() <= 1e-9 * (1.0 + qdd.amax()),
        "{back} {qdd}"
    );
}

/// Found by `make fuzz` (seed 770584401): on the odd U–S machine without gravity, with 13
/// times the default μ r, the fixed point has ball 5's reaction (4 N) exactly at the clamp's
/// edge, where no step length converges: the iterates circle it within 1e-5. That is
/// reported as NotConverged with the residual, not as an answer.
#[test]
fn a_reaction_at_the_clamps_edge_is_not_converged_within_1e_4() {
    let q = Vector6::new(
        0.0009005607439837322,
        0.3216261101318624,
        0.0394585133465854,
        0.1026231552703849,
        -1.5707328999222774,
        -0.1590342100201041,
    );
    let qd = Vector6::new(
        0.03880552389390466,
        0.0632589627956011,
        0.04269604073789812,
        0.03276139796437237,
        -0.003979993582737379,
        0.018377731766133297,
    );
    let qdd = Vector6::new(
        0.03024869703991206,
        -0.10563043416786946,
        0.18348162449752783,
        -0.07512721350755461,
        0.08089884871668793,
        -0.013935199857674186,
    );
    let m = zero_gravity(&odd_machine(JointCode::US));
    let harsh = with_friction(&m, 0.4, 0.08, 1e-12);
    match inverse_dynamics_details(&harsh, &q, &qd, &qdd, JointModel::Coulomb) {
        Err(HexaError::NotConverged {
            what: FIXED_POINT,
            iterations: 1000,
            residual,
        }) => assert!(residual > 1e-12 && residual < 1e-4, "{residual}"),
        other => panic!("{other:?}"),
    }
    // The same state with the default table converges.
    assert!(inverse_dynamics_details(
        &with_friction(&m, 0.1, 0.025, 1e-12),
        &q,
        &qd,
        &qdd,
        JointModel::Coulomb
    )
    .is_ok());
}

/// The fixed point on maps where one joint alone is not yet at its fixed point: a
/// convergence test that skipped that joint would stop at once.
#[test]
fn the_fixed_point_judges_every_joint() {
    let fr = Friction {
        tolerance: 1e-10,
        max_iterations: 50,
        ..Friction::new(0.1, 0.025)
    };
    let x0 = Flat::from_element(1000.0);
    for slow in 0..2 * N_STRUTS {
        // Joint `slow` halves its distance to 3000 N per step (a nonlinear map: Anderson
        // cannot solve it in one step); the others are where they start.
        let phi = |x: &Flat| -> Result<(Flat, Flat)> {
            let mut g = *x;
            for c in 3 * slow..3 * slow + 3 {
                let d = 3000.0 - x[c];
                g[c] = 3000.0 - 0.5 * d * (1.0 + 1e-4 * d.abs().sqrt());
            }
            Ok((g, g))
        };
        let (g, iterations, change) = fixed_point(&fr, x0, phi).unwrap();
        let next = phi(&g).unwrap().0;
        let moved = largest_joint_change(&g, &next);
        assert!(
            iterations > 1 && change <= fr.tolerance,
            "joint {slow}: {iterations}"
        );
        assert!(
            moved <= fr.tolerance,
            "joint {slow}: one more step moves it by {moved:e}"
        );
    }
}

/// Every cap is reached and reported: a map that never converges is evaluated exactly
/// `max_iterations` times, then NotConverged gives that count and the last relative change.
#[test]
fn the_fixed_point_stops_at_its_cap() {
    for cap in [1, 2, 7, 50] {
        let fr = Friction {
            max_iterations: cap,
            ..Friction::new(0.1, 0.025)
        };
        let (mut evaluations, mut last) = (0, 0.0);
        let phi = |x: &Flat| -> Result<(Flat, ())> {
            // Every reaction grows by 1 N, for ever: x is the same number at every joint.
            evaluations += 1;
            last = x[0];
            Ok((x.add_scalar(1.0), ()))
        };
        match fixed_point(&fr, Flat::zeros(), phi) {
            Err(HexaError::NotConverged {
                what: FIXED_POINT,
                iterations,
                residual,
            }) => {
                assert_eq!(iterations, cap as usize);
                // The last change, 1 N, over the largest reaction.
                assert!((residual - 1.0 / (last + 1.0)).abs() < 1e-15, "{residual}");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(evaluations, cap);
    }
}
