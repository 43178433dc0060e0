use super::*;
use crate::control::computed_torque::ComputedTorque;
use crate::control::design::design_pid;
use crate::control::pid::{Pid, PidFeedForward, PidGains};
use crate::control::sensors::RateSensor;
use crate::drives::coupled::split;
use crate::motion::circle::{tilted_circle, DOUBLE_S_9_1};
use crate::motion::trajectory::{Sample, Trajectory};
use crate::sim::run::at_rest;
use crate::sim::simulate::rk4_step;
use crate::JointCode;
use nalgebra::{Complex, SMatrix};

fn go(_: f64) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

fn peak(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn ct(m: &Machine, period: f64, w: f64, z: f64, joints: JointModel) -> ComputedTorque {
    let (w, z) = (Vector6::from_element(w), Vector6::from_element(z));
    ComputedTorque::new(m, period, &w, &z, joints).unwrap()
}

fn with_amplifier(m: &Machine, v: Option<f64>, i: Option<f64>) -> Machine {
    let a = crate::model::machine::Actuator {
        voltage_max: v,
        current_max: i,
        ..*m.actuator().unwrap()
    };
    m.with_actuator(a).unwrap()
}

#[test]
fn computed_torque_tracks_the_s_curve_circle_to_a_micrometre() {
    let m = Machine::ingersoll(JointCode::SS);
    let traj = tilted_circle(DOUBLE_S_9_1);
    let dt = 1e-4;
    // Sampled every RK4 step, ideal sensors, the exact model: the whole motion, the
    // S-curve's start, the circle at speed and the stop (12.8 s).
    let mut c = ct(&m, dt, 60.0, 1.0, JointModel::Frictionless);
    let t_end = traj.duration();
    let opts = LoopOptions {
        record_every: 10,
        ..LoopOptions::new(t_end, dt)
    };
    let r = run_closed_loop(&m, &opts, &traj, &mut c, &mut go).unwrap();
    assert_eq!(r.run.status, Status::Finished);
    let (p, o) = r.tracking_errors(&m);
    assert!(peak(&p) <= 1e-6, "peak position error {:e}", peak(&p));
    assert!(peak(&o) <= 1e-6, "peak orientation error {:e}", peak(&o));
    assert_eq!(*r.run.t.last().unwrap(), t_end);
    // One row per 10 samples and the end.
    let samples = (t_end / dt * (1.0 - 1e-12)).ceil() as usize;
    assert_eq!(r.run.t.len(), samples.div_ceil(10) + 1);
}

#[test]
fn an_offset_start_decays_at_the_designed_rate() {
    let m = Machine::ingersoll(JointCode::SS);
    let q0 = *m.home();
    let traj = Trajectory::dwell(q0, 1.0).unwrap();
    let off = q0 + Vector6::new(1e-3, 0.0, 0.0, 0.0, 0.0, 0.0);
    let rest = Sample {
        q: off,
        qd: Vector6::zeros(),
        qdd: Vector6::zeros(),
        qddd: Vector6::zeros(),
    };
    let i0 = feedforward_at(&m, &rest, JointModel::Frictionless)
        .unwrap()
        .current;
    let dt = 1e-4;
    let w = 30.0;
    let mut c = ct(&m, dt, w, 1.0, JointModel::Frictionless);
    let opts = LoopOptions {
        x0: Some(join(&off, &Vector6::zeros(), &i0)),
        ..LoopOptions::new(0.5, dt)
    };
    let r = run_closed_loop(&m, &opts, &traj, &mut c, &mut go).unwrap();
    let (p, _) = r.tracking_errors(&m);
    // Critically damped: e(t) = e0 (1 + ωt) exp(−ωt); fit ln(e / (1 + ωt)) = a − σ t
    // by least squares over the decay from 1 mm to about 1 µm.
    let (mut n, mut st, mut sy, mut stt, mut sty) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (t, e) in r.run.t.iter().zip(&p) {
        if (0.02..=0.25).contains(t) {
            let y = (e / (1.0 + w * t)).ln();
            n += 1.0;
            st += t;
            sy += y;
            stt += t * t;
            sty += t * y;
        }
    }
    let sigma = -(n * sty - st * sy) / (n * stt - st * st);
    assert!(
        (sigma - w).abs() <= 0.05 * w,
        "decay rate {sigma} 1/s, designed {w}"
    );
    assert!((p[0] - 1e-3).abs() < 1e-12);
}

/// The sampled closed loop of a PID at home, linearized by central differences of one
/// sample's map `(x, ∫e) → (x', ∫e')`: its eigenvalues `λ` as `ln λ / T`.
fn sampled_loop_poles(m: &Machine, pid: &mut Pid, t: f64) -> Vec<Complex<f64>> {
    let x_eq = at_rest(m).unwrap();
    let d = Drive::of(m, "t").unwrap();
    let (_, _, i_eq) = split(&x_eq);
    let ki = pid.gains().ki;
    let z_eq = (i_eq * d.resistance).component_div(&ki);
    let reference = Sample {
        q: *m.home(),
        qd: Vector6::zeros(),
        qdd: Vector6::zeros(),
        qddd: Vector6::zeros(),
    };
    let mut map = |y: &SMatrix<f64, 24, 1>| -> SMatrix<f64, 24, 1> {
        let mut x: State = y.fixed_rows::<18>(0).into_owned();
        let (l, ld, i) = strut_state(m, &x).unwrap();
        pid.preload(&y.fixed_rows::<6>(18).into_owned());
        let meas = Measurement {
            lengths: l,
            length_rates: ld,
            currents: i,
        };
        let mut v = Vector6::zeros();
        pid.update(0.0, &reference, &meas, &mut v).unwrap();
        rk4_step(m, &mut x, 0.0, t, JointModel::Frictionless, &mut |_, _| {
            Ok(v)
        })
        .unwrap();
        let mut out = SMatrix::<f64, 24, 1>::zeros();
        out.fixed_rows_mut::<18>(0).copy_from(&x);
        out.fixed_rows_mut::<6>(18).copy_from(pid.integral());
        out
    };
    let mut y_eq = SMatrix::<f64, 24, 1>::zeros();
    y_eq.fixed_rows_mut::<18>(0).copy_from(&x_eq);
    y_eq.fixed_rows_mut::<6>(18).copy_from(&z_eq);
    let mut jac = SMatrix::<f64, 24, 24>::zeros();
    for k in 0..24 {
        let h = 1e-7 * y_eq[k].abs().max(1e-3);
        let mut up = y_eq;
        let mut down = y_eq;
        up[k] += h;
        down[k] -= h;
        jac.set_column(k, &((map(&up) - map(&down)) / (2.0 * h)));
    }
    jac.complex_eigenvalues()
        .iter()
        .map(|l| Complex::new(l.norm().ln(), l.im.atan2(l.re)) / t)
        .collect()
}

#[test]
fn designed_poles_match_the_linearized_loop() {
    let m = Machine::ingersoll(JointCode::SS);
    // Not ζ = 1: a double pole splits by the square root of any difference between the
    // model and the loop (gravity's stiffness, sampling), so no tolerance in percent fits it.
    for (w, z) in [(30.0, 0.7), (60.0, 0.7), (40.0, 0.9), (90.0, 0.5)] {
        let design = design_pid(&m, w, z).unwrap();
        // Designed for the heaviest mode: its dominant pair is the one asked for, its other
        // two poles real, at a third and two thirds of the sum the drive fixes.
        assert_eq!(design.inertia, design.modes[5]);
        let heavy = &design.poles[5];
        let want = Complex::new(-z * w, w * (1.0 - z * z).sqrt());
        assert!(
            heavy.iter().any(|p| (p - want).norm() < 1e-6 * w),
            "{heavy:?}"
        );
        let d = Drive::of(&m, "t").unwrap();
        let sum = d.resistance / d.inductance + d.v_a / design.inertia - 2.0 * z * w;
        if design.second_pair_real {
            for third in [1.0, 2.0] {
                let p = Complex::new(-sum * third / 3.0, 0.0);
                assert!(heavy.iter().any(|h| (h - p).norm() < 1e-6 * w), "{heavy:?}");
            }
        }
        let t = 1e-4;
        let mut pid = Pid::new(&m, t, design.gains(), PidFeedForward::None).unwrap();
        let mut got = sampled_loop_poles(&m, &mut pid, t);
        // Each designed pole has its own eigenvalue within 5 % of its size.
        for p in design.poles.iter().flatten() {
            let (k, dist) = got
                .iter()
                .enumerate()
                .map(|(k, g)| (k, (g - p).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(
                dist <= 0.05 * p.norm(),
                "w {w}: pole {p} nearest {} ({dist})",
                got[k]
            );
            got.swap_remove(k);
        }
    }
}

#[test]
fn friction_compensation_lowers_computed_torques_peak_error() {
    let m = Machine::ingersoll(JointCode::SS);
    let traj = tilted_circle(DOUBLE_S_9_1);
    let (dt, period) = (1e-4, 1e-3);
    // Ideal sensors, so that what the compensation removes is not hidden under the encoder's
    // counts (the control study shows both).
    let opts = LoopOptions {
        joints: JointModel::Coulomb,
        ..LoopOptions::new(0.4, dt)
    };
    let mut peaks = [0.0; 2];
    for (k, j) in [JointModel::Frictionless, JointModel::Coulomb]
        .into_iter()
        .enumerate()
    {
        let mut c = ct(&m, period, 60.0, 1.0, j);
        let r = run_closed_loop(&m, &opts, &traj, &mut c, &mut go).unwrap();
        assert_eq!(r.run.status, Status::Finished);
        peaks[k] = peak(&r.tracking_errors(&m).0);
    }
    // Measured: 1.6e-5 m without, 1.6e-6 m with (1 s of the circle).
    assert!(
        peaks[1] < 0.2 * peaks[0],
        "without {:e}, with {:e}",
        peaks[0],
        peaks[1]
    );
}

#[test]
fn no_applied_voltage_passes_the_limit() {
    let m = with_amplifier(&Machine::ingersoll(JointCode::SS), Some(20.0), Some(8.0));
    let traj = tilted_circle(DOUBLE_S_9_1);
    let design = design_pid(&m, 60.0, 0.7).unwrap();
    let mut pid = Pid::new(&m, 1e-3, design.gains(), PidFeedForward::None).unwrap();
    let r = run_closed_loop(&m, &LoopOptions::new(0.5, 1e-4), &traj, &mut pid, &mut go).unwrap();
    assert_eq!(r.run.status, Status::Finished);
    let over = r
        .run
        .voltage
        .iter()
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(over <= 20.0, "{over}");
    let hit: usize = r
        .saturated
        .iter()
        .filter(|s| s.iter().any(|&f| f & 1 != 0))
        .count();
    assert!(hit > 0, "the test must reach the limit");
    // Where the limit cut, the command asked for more.
    let cmd = r
        .command
        .iter()
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(cmd > 20.0);
    let currents = r
        .run
        .x
        .iter()
        .map(|x| split(x).2.amax())
        .fold(0.0, f64::max);
    assert!(currents <= 8.0 + 1e-9, "{currents}");
}

#[test]
fn bad_arguments_are_named() {
    let m = Machine::ingersoll(JointCode::SS);
    let traj = tilted_circle(DOUBLE_S_9_1);
    let arg = |r: Result<LoopRecord>| match r {
        Err(HexaError::InvalidArgument { argument, .. }) => argument,
        other => panic!("{other:?}"),
    };
    let mut c = ct(&m, 2.5e-4, 30.0, 1.0, JointModel::Frictionless);
    let opts = LoopOptions::new(0.1, 1e-4);
    assert_eq!(
        arg(run_closed_loop(&m, &opts, &traj, &mut c, &mut go)),
        "period"
    );
    let mut c = ct(&m, 1e-3, 30.0, 1.0, JointModel::Frictionless);
    let long = LoopOptions::new(20.0, 1e-4);
    assert_eq!(
        arg(run_closed_loop(&m, &long, &traj, &mut c, &mut go)),
        "reference"
    );
    let us = Machine::ingersoll(JointCode::US);
    assert_eq!(
        arg(run_closed_loop(&us, &opts, &traj, &mut c, &mut go)),
        "controller"
    );
    let late = LoopOptions { delay: 65, ..opts };
    assert_eq!(
        arg(run_closed_loop(&m, &late, &traj, &mut c, &mut go)),
        "delay"
    );
    let g = |kp: f64| PidGains {
        kp: Vector6::from_element(kp),
        ki: Vector6::zeros(),
        kd: Vector6::zeros(),
    };
    for kp in [-1.0, f64::NAN] {
        let e = Pid::new(&m, 1e-3, g(kp), PidFeedForward::None).unwrap_err();
        assert!(matches!(
            e,
            HexaError::InvalidArgument { argument: "kp", .. }
        ));
    }
    let e = ComputedTorque::new(
        &m,
        1e-3,
        &Vector6::from_element(-1.0),
        &Vector6::from_element(1.0),
        JointModel::Frictionless,
    )
    .unwrap_err();
    assert!(matches!(
        e,
        HexaError::InvalidArgument {
            argument: "bandwidth",
            ..
        }
    ));
}

#[test]
fn sensors_and_delay_are_deterministic_by_seed() {
    let m = Machine::ingersoll(JointCode::SS);
    let traj = tilted_circle(DOUBLE_S_9_1);
    let noisy = |seed| LoopOptions {
        sensors: Sensors {
            resolution: 1e-6,
            rates: RateSensor::Difference,
            length_noise: 2e-7,
            current_noise: 1e-3,
            seed,
            delay: 1,
            ..Sensors::IDEAL
        },
        delay: 1,
        ..LoopOptions::new(0.05, 1e-4)
    };
    let run = |seed| {
        let mut c = ct(&m, 1e-3, 30.0, 1.0, JointModel::Frictionless);
        run_closed_loop(&m, &noisy(seed), &traj, &mut c, &mut go).unwrap()
    };
    let (a, b, c) = (run(1), run(1), run(2));
    assert_eq!(a, b);
    assert_ne!(a.run.x.last(), c.run.x.last());
    // One row per 1 ms sample and the end.
    assert_eq!(a.run.t.len(), 51);
}

#[test]
fn a_controller_error_keeps_the_record() {
    struct Fails(usize);
    impl Controller for Fails {
        fn period(&self) -> f64 {
            1e-3
        }
        fn reset(&mut self, _: f64, _: &Sample, _: &Measurement) -> Result<()> {
            Ok(())
        }
        fn update(&mut self, _: f64, _: &Sample, _: &Measurement, v: &mut Vector6) -> Result<()> {
            self.0 += 1;
            if self.0 > 3 {
                return Err(HexaError::NonFiniteResult { what: "test" });
            }
            *v = Vector6::zeros();
            Ok(())
        }
    }
    let m = Machine::ingersoll(JointCode::SS);
    let traj = Trajectory::dwell(*m.home(), 1.0).unwrap();
    let mut c = Fails(0);
    let r = run_closed_loop(&m, &LoopOptions::new(0.1, 1e-4), &traj, &mut c, &mut go).unwrap();
    assert_eq!(c.0, 4, "called once per period");
    assert!(matches!(r.run.status, Status::Stopped { t, .. } if (t - 3e-3).abs() < 1e-12));
    assert_eq!(r.run.t.len(), 4);
}

#[test]
fn the_open_loop_record_has_the_applied_voltage() {
    use crate::sim::input::{Grid, Hold};
    use crate::sim::run::{run, RunOptions};
    let m = with_amplifier(&Machine::ingersoll(JointCode::SS), Some(12.0), None);
    let dt = 1e-4;
    // A hold of home's currents, then a step past the limit on struts 1 and 4.
    let x0 = at_rest(&m).unwrap();
    let d = Drive::of(&m, "t").unwrap();
    let hold = split(&x0).2 * d.resistance;
    let rows: Vec<Vector6> = (0..100)
        .map(|k| {
            if k < 50 {
                hold
            } else {
                hold + Vector6::new(30.0, 0.0, 0.0, -30.0, 0.0, 0.0)
            }
        })
        .collect();
    let mut g = Grid::new(&rows, dt, Hold::Zoh).unwrap();
    let opts = RunOptions {
        t_end: 100.0 * dt,
        dt,
        record_every: 1,
        joints: JointModel::Frictionless,
        x0: None,
        breakpoints: None,
    };
    let r = run(&m, &opts, &mut g, &mut go).unwrap();
    assert_eq!(r.status, Status::Finished);
    for (k, v) in r.voltage.iter().enumerate() {
        assert!(v.amax() <= 12.0, "row {k}: {v}");
    }
    assert_eq!(r.voltage[10], hold);
    assert_eq!(r.voltage[60][0], 12.0);
    assert_eq!(r.voltage[60][3], -12.0);
    assert_eq!(r.voltage[60][1], hold[1]);
}

#[test]
fn a_failing_step_keeps_its_periods_flags_and_the_rows_voltage() {
    // Driven into the stroke's end by a voltage past the limit: the stop row comes after the
    // period's row, which keeps its flags; every row's voltage is one the amplifier applies.
    struct Push;
    impl Controller for Push {
        fn period(&self) -> f64 {
            1e-3
        }
        fn reset(&mut self, _: f64, _: &Sample, _: &Measurement) -> Result<()> {
            Ok(())
        }
        fn update(&mut self, _: f64, _: &Sample, _: &Measurement, v: &mut Vector6) -> Result<()> {
            *v = Vector6::from_element(200.0);
            Ok(())
        }
    }
    let m = with_amplifier(&Machine::ingersoll(JointCode::SS), Some(60.0), None);
    let traj = Trajectory::dwell(*m.home(), 10.0).unwrap();
    let r = run_closed_loop(&m, &LoopOptions::new(10.0, 1e-4), &traj, &mut Push, &mut go).unwrap();
    assert!(
        matches!(r.run.status, Status::Stopped { .. }),
        "{:?}",
        r.run.status
    );
    let n = r.run.t.len();
    assert!(n >= 3);
    assert!(
        r.saturated[n - 2].iter().all(|&f| f == 1),
        "{:?}",
        r.saturated[n - 2]
    );
    for v in &r.run.voltage[1..] {
        assert!(v.iter().all(|&e| e == 60.0), "{v}");
    }
}
