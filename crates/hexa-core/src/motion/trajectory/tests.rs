//! The profiles and paths against their defining properties: rest to rest over the path's
//! length, the limits respected, continuity where it must hold, and every derivative against
//! a central difference of the one below it.

use super::*;
use crate::motion::circle::{tilted_circle, DOUBLE_S_9_1, TRAPEZOID_9_1};
use proptest::prelude::*;

const TAU: f64 = 2.0 * core::f64::consts::PI;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn section_9_1_timings() {
    let s = TAU * 0.4;
    let tr = Timing::new(&TRAPEZOID_9_1, s).unwrap();
    assert!(
        close(tr.duration(), s / 0.2 + 0.2, 1e-14),
        "{}",
        tr.duration()
    );
    let sw: Vec<f64> = tr.switch_times().collect();
    assert_eq!(sw.len(), 2);
    assert!(
        close(sw[0], 0.2, 1e-14) && close(sw[1], tr.duration() - 0.2, 1e-14),
        "{sw:?}"
    );
    let ds = Timing::new(&DOUBLE_S_9_1, s).unwrap();
    assert!(
        close(ds.duration(), s / 0.2 + 0.25, 1e-14),
        "{}",
        ds.duration()
    );
    let sw: Vec<f64> = ds.switch_times().collect();
    let t = ds.duration();
    let expected = [0.05, 0.2, 0.25, t - 0.25, t - 0.2, t - 0.05];
    assert_eq!(sw.len(), 6, "{sw:?}");
    for (a, b) in sw.iter().zip(expected) {
        assert!(close(*a, b, 1e-13), "{sw:?}");
    }
    let circle = tilted_circle(DOUBLE_S_9_1);
    assert_eq!(circle.switch_times().len(), 6);
    assert!(close(circle.duration(), t, 0.0));
}

fn check_profile(p: &Profile, length: f64) -> std::result::Result<(), TestCaseError> {
    let tm = Timing::new(p, length).unwrap();
    let (vmax, amax, jmax) = match *p {
        Profile::Trapezoid { speed, accel } => (speed, accel, f64::INFINITY),
        Profile::DoubleS { speed, accel, jerk } => (speed, accel, jerk),
    };
    let end = tm.duration();
    let [s_end, v_end, a_end, _] = tm.eval(end, Side::Before);
    prop_assert!(close(s_end, length, 1e-12), "ends at {s_end}, not {length}");
    prop_assert!(v_end.abs() < 1e-12 * (1.0 + vmax) && a_end.abs() <= amax * (1.0 + 1e-12));
    prop_assert_eq!(tm.eval(end + 1.0, Side::After), [s_end, 0.0, 0.0, 0.0]);
    prop_assert_eq!(tm.eval(-1.0, Side::Before), [0.0; 4]);
    let n = 400;
    let h = end * 1e-6;
    for k in 1..n {
        let t = end * k as f64 / n as f64;
        let [s, v, a, j] = tm.eval(t, Side::After);
        prop_assert!(v <= vmax * (1.0 + 1e-12) && v >= -1e-12 && a.abs() <= amax * (1.0 + 1e-12));
        prop_assert!(
            j.abs() <= jmax * (1.0 + 1e-12) && (0.0..=length * (1.0 + 1e-12)).contains(&s)
        );
        // Central differences away from the switch times.
        if tm.switch_times().all(|sw| (sw - t).abs() > 2.0 * h) {
            let [sp, vp, ap, _] = tm.eval(t + h, Side::After);
            let [sm, vm, am, _] = tm.eval(t - h, Side::After);
            prop_assert!(close((sp - sm) / (2.0 * h), v, 1e-7));
            prop_assert!(close((vp - vm) / (2.0 * h), a, 1e-7));
            prop_assert!(close((ap - am) / (2.0 * h), j, 1e-6));
        }
    }
    // Position and speed are continuous at every switch; the acceleration too for double-S.
    for sw in tm.switch_times() {
        let (b, a) = (tm.eval(sw, Side::Before), tm.eval(sw, Side::After));
        prop_assert!(close(b[0], a[0], 1e-13) && close(b[1], a[1], 1e-12));
        if matches!(p, Profile::DoubleS { .. }) {
            prop_assert!(
                close(b[2], a[2], 1e-11),
                "acceleration jumps at {sw}: {b:?} {a:?}"
            );
        }
    }
    Ok(())
}

proptest! {
    #[test]
    fn trapezoids_are_rest_to_rest_within_limits(
        speed in 0.01..2.0f64, accel in 0.1..5.0f64, length in 1e-4..5.0f64,
    ) {
        check_profile(&Profile::Trapezoid { speed, accel }, length)?;
    }

    #[test]
    fn double_s_profiles_are_rest_to_rest_within_limits(
        speed in 0.01..2.0f64, accel in 0.1..5.0f64, jerk in 1.0..100.0f64, length in 1e-4..5.0f64,
    ) {
        check_profile(&Profile::DoubleS { speed, accel, jerk }, length)?;
    }
}

#[test]
fn short_paths_lower_the_peaks() {
    // Too short to reach the speed: a triangle, and for double-S also a lower acceleration.
    let tr = Timing::new(&TRAPEZOID_9_1, 0.01).unwrap();
    assert!(close(
        tr.eval(tr.duration() / 2.0, Side::After)[1],
        0.1,
        1e-12
    ));
    let ds = Timing::new(&DOUBLE_S_9_1, 1e-4).unwrap();
    let peak = (0..=1000)
        .map(|k| ds.eval(ds.duration() * k as f64 / 1000.0, Side::After)[2].abs())
        .fold(0.0, f64::max);
    assert!(peak < 1.0 && peak > 0.1, "{peak}");
    assert!(close(ds.eval(ds.duration(), Side::Before)[0], 1e-4, 1e-12));
    // Zero length: no motion at all.
    let zero = Timing::new(&DOUBLE_S_9_1, 0.0).unwrap();
    assert_eq!(zero.duration(), 0.0);
}

/// q̇, q̈, q⃛ of a trajectory against central differences of q, q̇, q̈.
fn check_derivatives(tr: &Trajectory) {
    let end = tr.duration();
    let h = 1e-6;
    for k in 1..200 {
        let t = end * k as f64 / 200.0;
        if tr.switch_times().iter().any(|sw| (sw - t).abs() < 3.0 * h) {
            continue;
        }
        let (p, z, m) = (
            tr.sample(t + h, Side::After),
            tr.sample(t, Side::After),
            tr.sample(t - h, Side::After),
        );
        let fd = |a: &Vector6, b: &Vector6| (a - b) / (2.0 * h);
        assert!((fd(&p.q, &m.q) - z.qd).amax() < 1e-8, "qd at {t}");
        assert!((fd(&p.qd, &m.qd) - z.qdd).amax() < 1e-7, "qdd at {t}");
        assert!((fd(&p.qdd, &m.qdd) - z.qddd).amax() < 1e-6, "qddd at {t}");
    }
}

#[test]
fn the_tilted_circle_is_the_section_9_1_path() {
    for profile in [TRAPEZOID_9_1, DOUBLE_S_9_1] {
        let tr = tilted_circle(profile);
        let c = Vector3::new(0.0, 0.3, 0.0);
        let e1 = Vector3::new(1.0, 0.0, 0.0);
        let start = tr.sample(0.0, Side::After);
        assert!((start.q.fixed_rows::<3>(0) - (c + e1 * 0.4)).amax() < 1e-15);
        assert!(start.qd.amax() == 0.0);
        let end = tr.sample(tr.duration(), Side::After);
        assert!(
            (end.q - start.q).amax() < 1e-12,
            "a full turn: {}",
            end.q - start.q
        );
        let normal = Vector3::new(0.0, -(3f64.sqrt()) / 2.0, 0.5);
        for k in 0..100 {
            let s = tr.sample(tr.duration() * k as f64 / 100.0, Side::After);
            let x = s.q.fixed_rows::<3>(0) - c;
            assert!((x.norm() - 0.4).abs() < 1e-14 && x.dot(&normal).abs() < 1e-14);
            assert_eq!(
                s.q.fixed_rows::<3>(3),
                Vector3::new(0.0, -core::f64::consts::FRAC_PI_2, 0.0)
            );
            assert!(s.qd.fixed_rows::<3>(0).norm() <= 0.2 * (1.0 + 1e-12));
        }
        check_derivatives(&tr);
    }
}

#[test]
fn lines_dwells_and_chains() {
    let a = Pose6::new(0.0, 0.3, 0.0, 0.0, -1.5, 0.0);
    let b = Pose6::new(0.1, 0.25, -0.05, 0.05, -1.4, 0.1);
    let go = Trajectory::line(a, b, DOUBLE_S_9_1).unwrap();
    let back = Trajectory::line(b, a, TRAPEZOID_9_1).unwrap();
    let turn = Trajectory::line(
        b,
        b + Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.3),
        TRAPEZOID_9_1,
    )
    .unwrap();
    assert!(close(
        go.sample(go.duration(), Side::After).q[0],
        0.1,
        1e-12
    ));
    check_derivatives(&go);
    check_derivatives(&turn);
    // Pure rotation: the path parameter is the angle, so speed 0.2 rad/s.
    assert!(close(turn.duration(), 0.3 / 0.2 + 0.2, 1e-12));
    let chain = go
        .clone()
        .then(&Trajectory::dwell(b, 0.5).unwrap())
        .unwrap()
        .then(&back)
        .unwrap();
    let t1 = go.duration();
    assert!(close(chain.duration(), t1 + 0.5 + back.duration(), 1e-14));
    let sw = chain.switch_times();
    assert!(sw.windows(2).all(|w| w[0] < w[1]), "{sw:?}");
    assert!(sw.contains(&t1) && sw.contains(&(t1 + 0.5)), "{sw:?}");
    assert_eq!(chain.sample(t1 + 0.25, Side::After).q, b);
    assert!((chain.sample(chain.duration(), Side::After).q - a).amax() < 1e-12);
    // The back line's trapezoid starts at t1 + 0.5 with its full acceleration: seen from after.
    let after = chain.sample(t1 + 0.5, Side::After).qdd;
    let before = chain.sample(t1 + 0.5, Side::Before).qdd;
    assert!(
        before.amax() == 0.0 && after.amax() > 0.1,
        "{before} {after}"
    );
    // A chain must join up.
    assert!(matches!(
        go.clone().then(&go),
        Err(HexaError::InvalidArgument {
            argument: "other",
            ..
        })
    ));
}

#[test]
fn bad_arguments_are_named() {
    let bad = |r: Result<Trajectory>, name: &str| match r {
        Err(HexaError::InvalidArgument { argument, .. }) => assert_eq!(argument, name),
        Err(HexaError::NonFinite { argument, .. }) => assert_eq!(argument, name),
        other => panic!("{name}: {other:?}"),
    };
    let c = Vector3::new(0.0, 0.3, 0.0);
    let (e1, e2) = (Vector3::x(), Vector3::y());
    let o = Vector3::zeros();
    bad(
        Trajectory::circle(c, -1.0, e1, e2, o, TRAPEZOID_9_1),
        "radius",
    );
    bad(Trajectory::circle(c, 0.4, e1, e1, o, TRAPEZOID_9_1), "e1");
    bad(
        Trajectory::circle(
            c,
            0.4,
            e1,
            e2,
            o,
            Profile::Trapezoid {
                speed: 0.0,
                accel: 1.0,
            },
        ),
        "speed",
    );
    bad(
        Trajectory::circle(
            c,
            0.4,
            e1,
            e2,
            o,
            Profile::DoubleS {
                speed: 1.0,
                accel: 1.0,
                jerk: f64::NAN,
            },
        ),
        "jerk",
    );
    bad(
        Trajectory::circle(
            Vector3::new(f64::NAN, 0.0, 0.0),
            0.4,
            e1,
            e2,
            o,
            TRAPEZOID_9_1,
        ),
        "center",
    );
    bad(Trajectory::dwell(Pose6::zeros(), -1.0), "duration");
}

/// The switch times of `tm`: strictly increasing, each more than rounding (4 ulps of the
/// duration) past the one before, inside `(0, T)`.
fn assert_distinct_switches(sw: &[f64], duration: f64) {
    let gap = 8.0 * f64::EPSILON * duration;
    assert!(sw.iter().all(|&t| t > 0.0 && t < duration), "{sw:?}");
    assert!(
        sw.windows(2).all(|w| w[1] - w[0] > gap),
        "switch times closer than rounding: {sw:?}"
    );
}

#[test]
fn phases_of_rounding_length_are_merged() {
    // Issue 14, item 18: the triangular trapezoid has one switch time, in the middle.
    let tri = Timing::new(
        &Profile::Trapezoid {
            speed: 1.0,
            accel: 1.0,
        },
        0.5,
    )
    .unwrap();
    let sw: Vec<f64> = tri.switch_times().collect();
    assert_eq!(sw.len(), 1, "{sw:?}");
    assert!(close(sw[0], 0.5f64.sqrt(), 1e-15), "{sw:?}");
    // A line over 0.05 m at 1 m/s, 1 m/s²: a triangle too (its cruise is 4e-17 s of rounding).
    let a = Pose6::new(0.0, 0.3, 0.0, 0.0, -1.5, 0.0);
    let line = Trajectory::line(
        a,
        a + Vector6::new(0.05, 0.0, 0.0, 0.0, 0.0, 0.0),
        Profile::Trapezoid {
            speed: 1.0,
            accel: 1.0,
        },
    )
    .unwrap();
    assert_eq!(line.switch_times().len(), 1, "{:?}", line.switch_times());
    assert!(close(line.switch_times()[0], 0.05f64.sqrt(), 1e-15));
    assert!(close(line.duration(), 2.0 * 0.05f64.sqrt(), 1e-15));
    assert!((line.sample(line.duration(), Side::Before).q[0] - 0.05).abs() < 1e-15);
    // Double-S: 7 phases, less the cruise when the speed is not reached, less the two
    // constant-acceleration holds when the acceleration is not.
    let ds = |speed: f64, length: f64| {
        Timing::new(
            &Profile::DoubleS {
                speed,
                accel: 1.0,
                jerk: 20.0,
            },
            length,
        )
        .unwrap()
    };
    // (speed, length, switch times): accel peak 1 needs a speed of at least a²/j = 0.05;
    // the speed `speed` needs a length of speed (speed/a + a/j).
    for (speed, length, expected) in [
        (0.2, 1.0, 6),    // full
        (0.2, 0.03, 5),   // no cruise: 0.03 < 0.2 (0.2 + 0.05) = 0.05
        (0.2, 0.0125, 5), // no cruise, the lowered speed 0.0559 still reaches a = 1
        (0.04, 1.0, 4),   // no holds: 0.04 < 0.05, with cruise
        (0.2, 1e-3, 3),   // neither
        (0.05, 0.005, 3), // exactly at both limits: S = 2 v sqrt(v/j)
    ] {
        let tm = ds(speed, length);
        let sw: Vec<f64> = tm.switch_times().collect();
        assert_eq!(sw.len(), expected, "speed {speed}, length {length}: {sw:?}");
        assert_distinct_switches(&sw, tm.duration());
        let [s, v, _, _] = tm.eval(tm.duration(), Side::Before);
        assert!(close(s, length, 1e-13) && v.abs() < 1e-13, "{s} {v}");
    }
}

/// The number of switch times a trapezoid (`None`) or double-S profile must have, from the
/// limits alone: `None` near a regime boundary (where rounding decides).
fn expected_switches(p: &Profile, length: f64) -> Option<usize> {
    let away = |x: f64, limit: f64| (x / limit - 1.0).abs() > 1e-6;
    match *p {
        Profile::Trapezoid { speed, accel } => {
            let reach = speed * speed / accel; // length needed to reach `speed`
            away(length, reach).then_some(if length > reach { 2 } else { 1 })
        }
        Profile::DoubleS { speed, accel, jerk } => {
            // Peak speed: `speed` if the path allows it; the peak acceleration `accel` if
            // that peak speed exceeds accel²/jerk.
            let a_peak = |v: f64| accel.min((v * jerk).sqrt());
            let need = |v: f64| v * (v / a_peak(v) + a_peak(v) / jerk);
            let cruise = length > need(speed);
            // The peak speed when it is lowered: bisection on need(v) = length.
            let v = if cruise {
                speed
            } else {
                let (mut lo, mut hi) = (0.0, speed);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if need(mid) < length {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                lo
            };
            let holds = v * jerk > accel * accel;
            if !away(length, need(speed)) || !away(v * jerk, accel * accel) {
                return None;
            }
            Some(3 + 2 * usize::from(holds) + usize::from(cruise))
        }
    }
}

proptest! {
    #[test]
    fn switch_times_are_distinct_and_counted(
        speed in 0.01..2.0f64, accel in 0.1..5.0f64, jerk in 1.0..100.0f64,
        length in 1e-4..5.0f64, smooth in any::<bool>(),
    ) {
        let p = if smooth {
            Profile::DoubleS { speed, accel, jerk }
        } else {
            Profile::Trapezoid { speed, accel }
        };
        let tm = Timing::new(&p, length).unwrap();
        let sw: Vec<f64> = tm.switch_times().collect();
        assert_distinct_switches(&sw, tm.duration());
        if let Some(n) = expected_switches(&p, length) {
            prop_assert_eq!(sw.len(), n, "{:?} over {}: {:?}", p, length, sw);
        }
    }

    #[test]
    fn chains_have_distinct_switch_times(
        speed in 0.01..2.0f64, accel in 0.1..5.0f64, jerk in 1.0..100.0f64,
        dx in -0.2..0.2f64, dz in -0.2..0.2f64, da in -0.5..0.5f64,
        radius in 0.01..0.5f64, hold in 0.0..1.0f64, smooth in any::<bool>(),
    ) {
        let p = if smooth {
            Profile::DoubleS { speed, accel, jerk }
        } else {
            Profile::Trapezoid { speed, accel }
        };
        let a = Pose6::new(0.0, 0.3, 0.0, 0.0, -1.5, 0.0);
        let b = a + Vector6::new(dx, 0.0, dz, 0.0, da, 0.0);
        let circle = Trajectory::circle(
            a.fixed_rows::<3>(0) - Vector3::x() * radius,
            radius,
            Vector3::x(),
            Vector3::z(),
            a.fixed_rows::<3>(3).into(),
            p,
        )
        .unwrap();
        let chain = Trajectory::dwell(a, hold)
            .unwrap()
            .then(&circle)
            .unwrap()
            .then(&Trajectory::line(a, b, p).unwrap())
            .unwrap()
            .then(&Trajectory::dwell(b, hold).unwrap())
            .unwrap();
        assert_distinct_switches(circle.switch_times(), circle.duration());
        assert_distinct_switches(chain.switch_times(), chain.duration());
    }
}
