//! Checks of the coupled system that do not trust the paper's eqs. 86–93 as printed: the
//! three forms against each other, power balance of the whole electromechanical system,
//! RK4's order, equilibrium, breakpoints and divergence.

use super::*;
use crate::drives::actuator::Drive;
use crate::drives::coupled::*;
use crate::dynamics::{energy, joint_space_dynamics};
use crate::io::machine_file::MachineFile;
use crate::kinematics::inverse::Pose;
use crate::math::linalg::Factored6;
use crate::math::types::Matrix6;
use crate::model::machine::{JointCode, INGERSOLL_HOME};
use crate::sim::stability::step_limit;
use proptest::prelude::*;

fn machine(j: JointCode, kb_equals_kt: bool) -> Machine {
    let mut f = MachineFile::from_machine(&Machine::ingersoll(j));
    let a = f.actuator.as_mut().unwrap();
    // Unequal constants and a gear, so that no term hides behind n = 1 or K_b = K_t.
    a.gear_ratio = 2.5;
    a.back_emf_constant = if kb_equals_kt {
        a.torque_constant
    } else {
        0.37
    };
    f.to_machine().unwrap()
}

fn state() -> impl Strategy<Value = (State, Vector6)> {
    let u = || prop::array::uniform6(-1.0..1.0f64).prop_map(Vector6::from);
    (u(), u(), u(), u()).prop_map(|(a, b, c, d)| {
        let s = Vector6::new(0.2, 0.2, 0.2, 0.3, 0.3, 0.3);
        let q = INGERSOLL_HOME + a.component_mul(&s);
        (join(&q, &(b * 0.3), &(c * 5.0)), d * 20.0)
    })
}

/// The strut-space force of `x ↦ J x` by solving with `J⁻ᵀ`: `Jᵀ y`.
fn jt(jinv: &Matrix6, y: &Vector6) -> Vector6 {
    Factored6::new(&jinv.transpose(), "J^-T").unwrap().solve(y)
}

proptest! {
    /// The symmetric form used for simulation satisfies eq. 86 (joint space) and eq. 90
    /// (Cartesian) as printed.
    #[test]
    fn symmetric_form_satisfies_eqs_86_and_90((x, v) in state()) {
        for j in [JointCode::SS, JointCode::US, JointCode::SU] {
            let m = machine(j, false);
            let d = Drive::of(&m, "test").unwrap();
            let c = coupled(&m, &x, &v, JointModel::Frictionless, "test").unwrap();
            let (q, qd, _) = split(&x);
            let qdd = c.xdot.fixed_rows::<6>(6).into_owned();
            let pose = Pose::new(&m, &q).unwrap();
            let jinv = *pose.jacobian_inv();
            let mm = crate::dynamics::mass_matrix(&m, &q).unwrap();
            let h = crate::dynamics::bias_forces(&m, &q, &qd).unwrap();
            let scale = c.motor_torque.amax() + (mm * qdd).amax() * d.k_a + h.amax() * d.k_a;
            // Eq. 90: K_a Jᵀ (M q̈ + h) + M_a (J⁻¹ q̈ + (dJ⁻¹/dt) q̇) + V_a J⁻¹ q̇ = τ_m.
            let eq90 = jt(&jinv, &(mm * qdd + h)) * d.k_a + c.lddot * d.m_a + c.ldot * d.v_a;
            prop_assert!((eq90 - c.motor_torque).amax() < 1e-12 * scale, "{j:?} eq. 90");
            // Eq. 86: K_a (M_j l̈ + N_j + G_j) + M_a l̈ + V_a l̇ = τ_m (eqs. 87–89).
            let js = joint_space_dynamics(&m, &q, &qd).unwrap();
            let eq86 = (js.mj * c.lddot + js.nj + js.gj) * d.k_a + c.lddot * d.m_a + c.ldot * d.v_a;
            prop_assert!((eq86 - c.motor_torque).amax() < 1e-12 * scale, "{j:?} eq. 86");
            // The strut forces are the rigid body's inverse dynamics of the same motion.
            let f = crate::dynamics::inverse_dynamics(&m, &q, &qd, &qdd, JointModel::Frictionless).unwrap();
            prop_assert!((f - c.force).amax() < 1e-9 * (1.0 + f.amax()), "{j:?} F");
        }
    }

    /// Power balance of the whole system: Σ v i = d/dt(T + V + ½ (M_a/K_a) Σ l̇² + ½ L Σ i²)
    /// + R Σ i² + (V_a/K_a) Σ l̇², for K_b = K_t; otherwise off by (K_b − K_t)(2πn/p) i·l̇.
    #[test]
    fn electromechanical_power_balance((x, v) in state()) {
        for kb_equals_kt in [true, false] {
            let m = machine(JointCode::SU, kb_equals_kt);
            let d = Drive::of(&m, "test").unwrap();
            let c = coupled(&m, &x, &v, JointModel::Frictionless, "test").unwrap();
            let (q, qd, i) = split(&x);
            let di = c.xdot.fixed_rows::<6>(12).into_owned();
            // d/dt (T + V) along ẋ by a central difference of the bodies' energy.
            let e = |s: f64| {
                let y = x + c.xdot * s;
                let (yq, yqd, _) = split(&y);
                let en = energy(&m, &yq, &yqd).unwrap();
                en.kinetic + en.potential
            };
            let h = 1e-5;
            let de_body = (e(h) - e(-h)) / (2.0 * h);
            let ratio = d.m_a / d.k_a;
            let de_drive = ratio * c.ldot.dot(&c.lddot) + d.inductance * i.dot(&di);
            let losses = d.resistance * i.norm_squared() + d.v_a / d.k_a * c.ldot.norm_squared();
            let power_in = v.dot(&i);
            let rhs = de_body + de_drive + losses;
            let offset = (d.k_b - d.k_t) * d.motor_per_length * i.dot(&c.ldot);
            let scale = power_in.abs() + rhs.abs() + losses + 1.0;
            prop_assert!((power_in - rhs - offset).abs() < 1e-6 * scale,
                "K_b = K_t: {kb_equals_kt}: in {power_in}, out {rhs}, offset {offset}");
            let _ = (q, qd);
        }
    }
}

/// The state that holds still at `q`: the current whose torque carries the static strut
/// forces, and the voltage `R i` that keeps it.
fn at_rest(m: &Machine, q: &Vector6) -> (State, Vector6) {
    let d = Drive::of(m, "test").unwrap();
    let f = crate::dynamics::inverse_dynamics(
        m,
        q,
        &Vector6::zeros(),
        &Vector6::zeros(),
        JointModel::Frictionless,
    )
    .unwrap();
    let i = f * (d.k_a / d.k_t);
    (join(q, &Vector6::zeros(), &i), i * d.resistance)
}

#[test]
fn the_holding_voltage_holds_the_platform_still() {
    let m = machine(JointCode::SS, true);
    let (x0, v) = at_rest(&m, &INGERSOLL_HOME);
    let xdot = state_derivative(&m, &x0, &v, JointModel::Frictionless).unwrap();
    assert!(xdot.amax() < 1e-10, "{xdot}");
    let mut x = x0;
    let mut t = 0.0;
    for _ in 0..1000 {
        rk4_step(
            &m,
            &mut x,
            t,
            1e-3,
            JointModel::Frictionless,
            &mut |_, _| Ok(v),
        )
        .unwrap();
        t += 1e-3;
    }
    assert!((x - x0).amax() < 1e-9, "{}", (x - x0).amax());
}

#[test]
fn rk4_is_fourth_order() {
    let m = machine(JointCode::US, false);
    let (x0, v0) = at_rest(&m, &INGERSOLL_HOME);
    // A smooth input that moves the machine: the holding voltage plus a slow ripple.
    let mut input =
        |t: f64, _: Side| Ok(v0 + Vector6::new(1.0, -2.0, 0.5, 1.5, -1.0, 0.7) * (3.0 * t).sin());
    let run = |dt: f64, input: &mut dyn FnMut(f64, Side) -> Result<Vector6>| {
        let mut x = x0;
        let n = (0.2 / dt).round() as usize;
        for k in 0..n {
            rk4_step(
                &m,
                &mut x,
                k as f64 * dt,
                dt,
                JointModel::Frictionless,
                &mut |t, s| input(t, s),
            )
            .unwrap();
        }
        x
    };
    let (a, b, c) = (
        run(4e-3, &mut input),
        run(2e-3, &mut input),
        run(1e-3, &mut input),
    );
    assert!(
        (a - x0).fixed_rows::<3>(0).amax() > 1e-4,
        "the platform moved"
    );
    let ratio = (a - b).amax() / (b - c).amax();
    assert!((ratio - 16.0).abs() < 16.0 * 0.2, "error ratio {ratio}");
}

#[test]
fn steps_end_on_breakpoints_and_see_the_input_from_the_right_side() {
    let m = machine(JointCode::SS, true);
    let (x0, v) = at_rest(&m, &INGERSOLL_HOME);
    let mut seen: Vec<(f64, Side)> = Vec::new();
    let mut recorded = 0;
    let opts = SimOptions {
        breakpoints: &[0.0035, 0.5],
        record_every: 2,
        ..SimOptions::new(0.01, 1e-3)
    };
    simulate(
        &m,
        &x0,
        &opts,
        &mut |t, s| {
            seen.push((t, s));
            Ok(v)
        },
        &mut |_, _| recorded += 1,
    )
    .unwrap();
    // Ten grid steps, one split in two: 11 steps of 4 evaluations.
    assert_eq!(seen.len(), 44);
    let at = |t: f64, s: Side| {
        seen.iter()
            .filter(|(u, w)| (u - t).abs() < 1e-15 && *w == s)
            .count()
    };
    assert_eq!(at(0.0035, Side::Before), 1);
    assert_eq!(at(0.0035, Side::After), 1);
    assert_eq!(at(0.004, Side::Before), 1);
    // The start, every second grid step, and the end (which is the tenth).
    assert_eq!(recorded, 1 + 5);
}

#[test]
fn a_run_that_leaves_the_stroke_stops_with_the_last_good_state() {
    let m = machine(JointCode::SS, true);
    let (x0, v) = at_rest(&m, &INGERSOLL_HOME);
    // 200 V more on every strut: at the back-emf limit (0.25 m/s) they reach the end of the
    // stroke within four seconds.
    let push = v + Vector6::from_element(200.0);
    let opts = SimOptions::new(5.0, 1e-3);
    let mut last = 0.0;
    let stop = simulate(&m, &x0, &opts, &mut |_, _| Ok(push), &mut |t, _| last = t).unwrap_err();
    assert!(
        stop.t > 0.0 && stop.t < 5.0 && (stop.t - last).abs() < 1e-12,
        "{stop:?}"
    );
    assert!(
        matches!(stop.error, HexaError::StrutOutOfRange { .. }),
        "{stop:?}"
    );
    let (q, _, _) = split(&stop.state);
    assert!(m
        .check_stroke(&crate::kinematics::inverse::lengths(&m, &q).unwrap())
        .is_ok());
}

#[test]
fn bad_options_and_inputs_are_errors() {
    let m = machine(JointCode::SS, true);
    let (x0, v) = at_rest(&m, &INGERSOLL_HOME);
    let ok = SimOptions::new(0.01, 1e-3);
    let run = |o: SimOptions<'_>| {
        simulate(&m, &x0, &o, &mut |_, _| Ok(v), &mut |_, _| {})
            .unwrap_err()
            .error
    };
    assert!(matches!(
        run(SimOptions { dt: 0.0, ..ok }),
        HexaError::InvalidArgument { argument: "dt", .. }
    ));
    assert!(matches!(
        run(SimOptions { dt: f64::NAN, ..ok }),
        HexaError::InvalidArgument { argument: "dt", .. }
    ));
    assert!(matches!(
        run(SimOptions { t_end: -1.0, ..ok }),
        HexaError::InvalidArgument {
            argument: "t_end",
            ..
        }
    ));
    assert!(matches!(
        run(SimOptions {
            dt: 1e-12,
            t_end: 1e3,
            ..ok
        }),
        HexaError::InvalidArgument { argument: "dt", .. }
    ));
    assert!(matches!(
        run(SimOptions {
            record_every: 0,
            ..ok
        }),
        HexaError::InvalidArgument {
            argument: "record_every",
            ..
        }
    ));
    assert!(matches!(
        run(SimOptions {
            breakpoints: &[f64::INFINITY],
            ..ok
        }),
        HexaError::InvalidArgument {
            argument: "breakpoints",
            ..
        }
    ));
    let bad_v = simulate(
        &m,
        &x0,
        &ok,
        &mut |_, _| Ok(Vector6::from_element(f64::NAN)),
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(
        matches!(bad_v.error, HexaError::NonFinite { argument: "v", .. }),
        "{bad_v:?}"
    );
    // A kinematics-only machine says what it lacks.
    let mut f = MachineFile::from_machine(&m);
    f.actuator = None;
    let k = f.to_machine().unwrap();
    assert!(matches!(
        state_derivative(&k, &x0, &v, JointModel::Frictionless),
        Err(HexaError::MissingTable {
            table: "[actuator]",
            method: "state_derivative"
        })
    ));
}

/// Replays the feed-forward voltages of `traj` open loop from its exact initial state, the
/// voltages evaluated at the RK4 stage times; returns the largest platform position error.
fn replay(
    m: &Machine,
    traj: &crate::motion::trajectory::Trajectory,
    t_end: f64,
    dt: f64,
    breakpoints: bool,
) -> f64 {
    replay_with(
        m,
        traj,
        t_end,
        dt,
        breakpoints,
        [JointModel::Frictionless; 2],
    )
}

/// [`replay`] with the joint models of the plant and of the feed-forward.
fn replay_with(
    m: &Machine,
    traj: &crate::motion::trajectory::Trajectory,
    t_end: f64,
    dt: f64,
    breakpoints: bool,
    [plant, ff]: [JointModel; 2],
) -> f64 {
    use crate::drives::feedforward::feedforward;
    let s0 = traj.sample(0.0, Side::After);
    let i0 = feedforward(m, traj, 0.0, Side::After, ff).unwrap().current;
    let x0 = join(&s0.q, &s0.qd, &i0);
    // The switch times and the end, where the input (at rest after it) jumps too.
    let mut with_end = traj.switch_times().to_vec();
    with_end.push(traj.duration());
    let bps: &[f64] = if breakpoints { &with_end } else { &[] };
    let opts = SimOptions {
        t0: 0.0,
        t_end,
        dt,
        breakpoints: bps,
        record_every: 1,
        joints: plant,
    };
    let mut worst: f64 = 0.0;
    simulate(
        m,
        &x0,
        &opts,
        &mut |t, side| Ok(feedforward(m, traj, t, side, ff)?.voltage),
        &mut |t, x| {
            let want = traj.sample(t, Side::After).q;
            worst = worst.max((x.fixed_rows::<3>(0) - want.fixed_rows::<3>(0)).amax());
        },
    )
    .unwrap();
    worst
}

#[test]
fn open_loop_replay_of_the_jerk_limited_circle_is_fourth_order() {
    let m = Machine::ingersoll(JointCode::SS);
    let traj = crate::motion::circle::tilted_circle(crate::motion::circle::DOUBLE_S_9_1);
    let e1 = replay(&m, &traj, 1.0, 1e-3, true);
    assert!(
        e1 <= 1e-9,
        "error over the first second at dt = 1 ms: {e1:e}"
    );
    // (8, 4, 2, 1 ms: 9.9e-8, 4.1e-9, 1.9e-10, 1.0e-11; the ratio tends to 16 from above.)
    let (a, b) = (
        replay(&m, &traj, 0.5, 2e-3, true),
        replay(&m, &traj, 0.5, 1e-3, true),
    );
    let ratio = a / b;
    assert!(
        (ratio - 16.0).abs() <= 16.0 * 0.2,
        "halving dt divides the error by {ratio} ({a:e} -> {b:e})"
    );
}

/// The energy of the whole system: the bodies' `T + V`, the drives' `½ (M_a/K_a) Σ l̇²` and
/// the inductances' `½ L Σ i²`.
fn stored_energy(m: &Machine, d: &Drive, x: &State) -> f64 {
    let (q, qd, i) = split(x);
    let e = energy(m, &q, &qd).unwrap();
    let ldot = crate::kinematics::inverse::strut_velocities(m, &q, &qd).unwrap();
    e.kinetic
        + e.potential
        + 0.5 * d.m_a / d.k_a * ldot.norm_squared()
        + 0.5 * d.inductance * i.norm_squared()
}

/// A 0.1 s run from rest at home under sinusoidal voltages about the holding ones, in
/// steps of `dt / 2`: the states at every half step (for Simpson's rule over steps of `dt`)
/// and the voltages.
fn sinusoid_run(m: &Machine, dt: f64, joints: JointModel) -> (Vec<State>, impl Fn(f64) -> Vector6) {
    let (x0, v0) = at_rest(m, &INGERSOLL_HOME);
    let volts =
        move |t: f64| v0 + Vector6::new(3.0, -2.0, 1.5, 2.5, -1.0, 2.0) * (5.0 * (20.0 * t).sin());
    let opts = SimOptions {
        t0: 0.0,
        t_end: 0.1,
        dt: dt / 2.0,
        breakpoints: &[],
        record_every: 1,
        joints,
    };
    let mut xs: Vec<State> = Vec::new();
    simulate(m, &x0, &opts, &mut |t, _| Ok(volts(t)), &mut |_, x| {
        xs.push(*x)
    })
    .unwrap();
    (xs, volts)
}

#[test]
fn energy_balance_along_a_simulation() {
    // Over a simulated motion: E(T) − E(0) = ∫ (v·i − R Σ i² − (V_a/K_a) Σ l̇² − offset) dt,
    // offset = (K_b − K_t)(2πn/p) i·l̇, by Simpson's rule on every step.
    for kb_equals_kt in [true, false] {
        let m = machine(JointCode::SU, kb_equals_kt);
        let d = Drive::of(&m, "test").unwrap();
        let dt = 4e-4;
        let (xs, volts) = sinusoid_run(&m, dt, JointModel::Frictionless);
        let net = |k: usize| {
            let (q, qd, i) = split(&xs[k]);
            let ldot = crate::kinematics::inverse::strut_velocities(&m, &q, &qd).unwrap();
            let t = k as f64 * dt / 2.0;
            volts(t).dot(&i)
                - d.resistance * i.norm_squared()
                - d.v_a / d.k_a * ldot.norm_squared()
                - (d.k_b - d.k_t) * d.motor_per_length * i.dot(&ldot)
        };
        let (mut work, mut scale) = (0.0, 0.0);
        for k in (0..xs.len() - 2).step_by(2) {
            work += dt / 6.0 * (net(k) + 4.0 * net(k + 1) + net(k + 2));
            scale += dt * net(k).abs();
        }
        let de = stored_energy(&m, &d, xs.last().unwrap()) - stored_energy(&m, &d, &xs[0]);
        assert!(scale > 1.0, "the run does work: {scale}");
        // (Measured: |ΔE − work| / scale = 7e-9 and 5e-9; Simpson's and RK4's own error.)
        assert!(
            (de - work).abs() < 1e-6 * scale,
            "K_b = K_t: {kb_equals_kt}: ΔE {de}, work {work}"
        );
    }
}

#[test]
fn replay_stays_fourth_order_when_switch_times_miss_the_grid_and_across_chains() {
    use crate::motion::trajectory::{Profile, Trajectory};
    let m = Machine::ingersoll(JointCode::SS);
    let home = INGERSOLL_HOME;
    let profile = Profile::DoubleS {
        speed: 0.1,
        accel: 1.0,
        jerk: 20.0,
    };
    let to = home + Vector6::new(0.05, 0.0, 0.02, 0.0, 0.0, 0.0);
    // Switch times a hair off the 1 ms grid (0.10000000000000002 …), and a chain whose second
    // piece's switch times are sums of the first's duration and its own.
    let line = Trajectory::line(home, to, profile).unwrap();
    let chain = Trajectory::dwell(home, 0.3).unwrap().then(&line).unwrap();
    for (traj, dts) in [(&line, [2e-3, 1e-3]), (&chain, [1.4e-3, 7e-4])] {
        let end = traj.duration() + 0.05;
        let (a, b) = (
            replay(&m, traj, end, dts[0], true),
            replay(&m, traj, end, dts[1], true),
        );
        assert!(a < 1e-9, "{a:e}");
        assert!(a / b > 10.0, "not fourth order: {a:e} -> {b:e}");
    }
}

/// A machine with strong joint friction (μ = 0.3, 0.05 m balls), so that its terms are not
/// lost in the others.
fn sticky(j: JointCode) -> Machine {
    let mut f = MachineFile::from_machine(&machine(j, false));
    f.friction = Some(crate::model::machine::Friction::new(0.3, 0.05));
    f.to_machine().unwrap()
}

#[test]
fn the_friction_feed_forward_tracks_the_friction_plant_and_the_frictionless_one_does_not() {
    let m = Machine::ingersoll(JointCode::SS);
    let traj = crate::motion::circle::tilted_circle(crate::motion::circle::DOUBLE_S_9_1);
    let (c, f) = (JointModel::Coulomb, JointModel::Frictionless);
    let exact = replay_with(&m, &traj, 1.0, 1e-3, true, [c, c]);
    // (Measured 3.3e-10 m: the two models invert each other; 1.0e-11 without friction, the
    // difference being the slip band's steep torque at the start, where the motion starts
    // from rest.)
    assert!(
        exact <= 1e-9,
        "friction plant, friction feed-forward: {exact:e}"
    );
    let open = replay_with(&m, &traj, 1.0, 1e-3, true, [c, f]);
    // (Measured: 1.7 mm after one second, 7.5 mm over the whole circle; uncompensated
    // friction, open loop.)
    assert!(
        open > 1e-3,
        "friction plant, frictionless feed-forward: {open:e}"
    );
}

#[test]
fn energy_balance_along_a_simulation_with_friction() {
    // E(T) − E(0) = ∫ (v·i − R Σ i² − (V_a/K_a) Σ l̇² − offset + P_friction) dt, P ≤ 0.
    for j in [JointCode::SS, JointCode::US, JointCode::SU] {
        let m = sticky(j);
        let d = Drive::of(&m, "test").unwrap();
        let dt = 1e-4;
        let (xs, volts) = sinusoid_run(&m, dt, JointModel::Coulomb);
        let terms = |k: usize| {
            let t = k as f64 * dt / 2.0;
            let c = coupled(&m, &xs[k], &volts(t), JointModel::Coulomb, "test").unwrap();
            let (_, _, i) = split(&xs[k]);
            let net = volts(t).dot(&i)
                - d.resistance * i.norm_squared()
                - d.v_a / d.k_a * c.ldot.norm_squared()
                - (d.k_b - d.k_t) * d.motor_per_length * i.dot(&c.ldot);
            (net, c.friction.unwrap().power())
        };
        let (mut work, mut lost, mut scale) = (0.0, 0.0, 0.0);
        for k in (0..xs.len() - 2).step_by(2) {
            let (a, b, c) = (terms(k), terms(k + 1), terms(k + 2));
            work += dt / 6.0 * (a.0 + 4.0 * b.0 + c.0);
            lost += dt / 6.0 * (a.1 + 4.0 * b.1 + c.1);
            scale += dt * a.0.abs();
        }
        let de = stored_energy(&m, &d, xs.last().unwrap()) - stored_energy(&m, &d, &xs[0]);
        assert!(
            lost < -1e-4 * scale,
            "{j:?}: friction dissipates: {lost} of {scale}"
        );
        // (Measured: |ΔE − work − friction| / scale = 2.5e-8 (SS), 1.7e-8 (US) and 1.4e-8
        // (SU), friction taking 29 %, 24 % and 2.2 % of the work; at dt = 0.4 ms the kinks of the slip band
        // raise the first to 2e-6.)
        assert!(
            (de - work - lost).abs() < 1e-6 * scale,
            "{j:?}: ΔE {de}, work {work}, friction {lost}"
        );
        assert!((de - work).abs() > 10.0 * (de - work - lost).abs());
    }
}

/// The Ingersoll machine with its drive changed by `edit`.
fn with_drive(edit: impl Fn(&mut crate::model::machine::Actuator)) -> Machine {
    let mut f = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
    edit(f.actuator.as_mut().unwrap());
    f.to_machine().unwrap()
}

/// How far a 1 A disturbance of strut 1's current has come after `steps` RK4 steps of `dt`
/// under the holding voltage (infinite if the state left the model on the way).
fn disturbance_after(m: &Machine, dt: f64, steps: usize) -> f64 {
    let (x0, v) = at_rest(m, &INGERSOLL_HOME);
    let mut x = x0;
    x[12] += 1.0;
    let mut t = 0.0;
    let mut input = |_: f64, _: Side| Ok(v);
    for _ in 0..steps {
        if rk4_step(m, &mut x, t, dt, JointModel::Frictionless, &mut input).is_err() {
            return f64::INFINITY;
        }
        t += dt;
    }
    (x - x0).fixed_rows::<6>(12).amax()
}

#[test]
fn the_step_limit_is_where_rk4_starts_to_diverge_and_simulate_refuses_past_it() {
    let machines = [
        // The default drive: a complex pair, past 2.785 L/R = 13.9 ms.
        (Machine::ingersoll(JointCode::SS), 0.014, 0.017),
        // A strong motor (K_t = K_b = 2): the pair moves out, a third of 2.785 L/R.
        (
            with_drive(|a| {
                a.torque_constant = 2.0;
                a.back_emf_constant = 2.0;
            }),
            0.004,
            0.0047,
        ),
        // A fast armature (L/R = 1.7e-4 s): the electrical pole, 2.785 L/R = 0.46 ms.
        (
            with_drive(|a| {
                a.inductance = 5e-4;
                a.resistance = 3.0;
            }),
            0.00044,
            0.00047,
        ),
    ];
    for (m, lo, hi) in &machines {
        let (x0, v) = at_rest(m, &INGERSOLL_HOME);
        let limit = step_limit(m, &x0, &v).unwrap();
        assert!(*lo < limit.dt_max && limit.dt_max < *hi, "{limit:?}");
        // The limit is real: stepped anyway just past it, a disturbance grows; just
        // inside, it decays.
        let grown = disturbance_after(m, 1.05 * limit.dt_max, 400);
        let decayed = disturbance_after(m, 0.95 * limit.dt_max, 400);
        assert!(
            grown > 10.0 && decayed < 1e-2,
            "{limit:?}: {grown} {decayed}"
        );
        // simulate refuses a step past it, naming dt, and runs one inside it.
        let opts = |dt: f64| SimOptions {
            t0: 0.0,
            t_end: 40.0 * dt,
            dt,
            breakpoints: &[],
            record_every: 1,
            joints: JointModel::Frictionless,
        };
        let run = |dt: f64| {
            simulate(m, &x0, &opts(dt), &mut |_, _| Ok(v), &mut |_, _| {})
                .err()
                .map(|stop| stop.error)
        };
        let refused = run(1.01 * limit.dt_max);
        assert!(
            matches!(&refused, Some(HexaError::InvalidArgument { argument: "dt", message })
                if message.contains("stability limit")),
            "{refused:?}"
        );
        assert!(run(0.97 * limit.dt_max).is_none());
    }
}

#[test]
fn an_undamped_drive_is_limited_where_rk4_meets_the_imaginary_axis() {
    // No resistance to speak of and no damping: the fastest current–strut pair sits on the
    // imaginary axis, where RK4 is stable only to |λ dt| = 2√2 (not skipped as "neutral").
    let m = with_drive(|a| {
        a.resistance = 1e-6;
        a.screw_damping = 0.0;
        a.motor_damping = 0.0;
    });
    let (x0, v) = at_rest(&m, &INGERSOLL_HOME);
    let limit = step_limit(&m, &x0, &v).unwrap();
    let (re, im) = limit.eigenvalue;
    let size = re.hypot(im);
    assert!(re.abs() < 1e-3 * size, "{limit:?}");
    assert!(
        (limit.dt_max * size - 8f64.sqrt()).abs() < 1e-9,
        "{limit:?}"
    );
    assert!(0.015 < limit.dt_max && limit.dt_max < 0.018, "{limit:?}");
    // Past it a disturbance grows; inside it, it stays (no damping to decay it).
    let grown = disturbance_after(&m, 1.05 * limit.dt_max, 400);
    let kept = disturbance_after(&m, 0.95 * limit.dt_max, 400);
    assert!(grown > 10.0 && kept < 2.0, "{grown} {kept}");
}
