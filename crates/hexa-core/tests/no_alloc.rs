//! The per-call paths allocate nothing: a counting global allocator around
//! `state_derivative`, `rk4_step`, `stability::step_limit`, `simulate`, inverse and forward
//! dynamics, forward kinematics, and the sampling of trajectories and the feed-forward along
//! them, the spline through samples included (the machine and the trajectories are built,
//! with their strings and knots, before counting starts).
//!
//! A program of its own (`harness = false` in Cargo.toml), run on the process's only
//! thread: the counter is the process's, and under libtest another thread (its main one,
//! waiting for the result) allocates at moments the scheduler picks, which on a loaded
//! machine fell inside a count and failed calls that cannot allocate. Here nothing else
//! runs, so a count of one is a real allocation.

use std::alloc::System;

use hexa_core::drives::coupled::{join, state_derivative};
use hexa_core::drives::feedforward::feedforward;
use hexa_core::dynamics::{forward_dynamics_details, inverse_dynamics, inverse_dynamics_details};
use hexa_core::kinematics::fk::{fk, FkOptions};
use hexa_core::kinematics::inverse::ik;
use hexa_core::motion::circle::{tilted_circle, DOUBLE_S_9_1};
use hexa_core::motion::side::Side;
use hexa_core::motion::trajectory::Trajectory;
use hexa_core::sim::simulate::{rk4_step, simulate, SimOptions};
use hexa_core::{JointCode, JointModel, Machine, Pose6, Vector6};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// The allocations (and reallocations) made while `f` runs.
fn allocations_in(f: impl FnOnce()) -> usize {
    let region = Region::new(GLOBAL);
    f();
    let change = region.change();
    change.allocations + change.reallocations
}

fn per_call_paths() -> usize {
    let m = Machine::ingersoll(JointCode::SU);
    let q = *m.home() + Vector6::new(0.02, -0.01, 0.03, 0.05, -0.04, 0.03);
    let qd = Vector6::new(0.1, -0.05, 0.08, 0.05, -0.02, 0.1);
    let x = join(&q, &qd, &Vector6::from_element(2.0));
    let v = Vector6::from_element(3.0);
    let opts = SimOptions {
        breakpoints: &[0.0125, 0.03],
        record_every: 5,
        ..SimOptions::new(0.05, 1e-3)
    };
    let l = ik(&m, &q).unwrap();
    // Warm up anything lazily initialised (none is known, but the count must be of the calls).
    let _ = state_derivative(&m, &x, &v, JointModel::Frictionless);
    allocations_in(|| {
        let xd = state_derivative(&m, &x, &v, JointModel::Frictionless).unwrap();
        let mut y = x;
        rk4_step(
            &m,
            &mut y,
            0.0,
            1e-3,
            JointModel::Frictionless,
            &mut |_, _| Ok(v),
        )
        .unwrap();
        // simulate takes it before its first step; called here too, to be sure.
        let limit = hexa_core::sim::stability::step_limit(&m, &x, &v).unwrap();
        assert!(limit.dt_max > opts.dt);
        let mut sum = 0.0;
        simulate(&m, &x, &opts, &mut |t, _| Ok(v * (1.0 + t)), &mut |t, s| {
            sum += t + s[0]
        })
        .unwrap();
        let free = JointModel::Frictionless;
        let f = inverse_dynamics(&m, &q, &qd, &Vector6::zeros(), free).unwrap();
        let a = forward_dynamics_details(&m, &q, &qd, &f, free).unwrap();
        let r = fk(&m, &l, m.home(), &FkOptions::default()).unwrap();
        std::hint::black_box((xd, y, sum, a, r));
        // With joint friction (section 10).
        let c = JointModel::Coulomb;
        let xd = state_derivative(&m, &x, &v, c).unwrap();
        let mut y = x;
        rk4_step(&m, &mut y, 0.0, 1e-3, c, &mut |_, _| Ok(v)).unwrap();
        let opts = SimOptions { joints: c, ..opts };
        simulate(&m, &x, &opts, &mut |t, _| Ok(v * (1.0 + t)), &mut |t, s| {
            sum += t + s[0]
        })
        .unwrap();
        let d = inverse_dynamics_details(&m, &q, &qd, &Vector6::zeros(), c).unwrap();
        let a = forward_dynamics_details(&m, &q, &qd, &d.f, c).unwrap();
        std::hint::black_box((xd, y, sum, a, d));
    })
}

fn sampling_trajectories() -> usize {
    let m = Machine::ingersoll(JointCode::SS);
    let home: Pose6 = *m.home();
    let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.01).collect();
    let q: Vec<Pose6> = t
        .iter()
        .map(|&x| home + Vector6::from_element(0.01 * (1.0 - (3.0 * x).cos())))
        .collect();
    let samples = Trajectory::from_samples(&t, &q).unwrap();
    let chain = Trajectory::dwell(home, 0.5)
        .unwrap()
        .then(&samples)
        .unwrap()
        .then(&Trajectory::dwell(q[199], 0.5).unwrap())
        .unwrap();
    let circle = tilted_circle(DOUBLE_S_9_1);
    let _ = feedforward(&m, &chain, 1.0, Side::After, JointModel::Frictionless);
    allocations_in(|| {
        let mut sum = Vector6::zeros();
        for k in 0..1000 {
            let tk = -0.1 + chain.duration() * 1.1 * k as f64 / 1000.0;
            for side in [Side::Before, Side::After] {
                for tr in [&chain, &circle] {
                    let s = tr.sample(tk, side);
                    sum += s.q + s.qd + s.qdd + s.qddd;
                }
            }
        }
        let ff = feedforward(&m, &chain, 1.3, Side::After, JointModel::Frictionless).unwrap();
        std::hint::black_box((sum, ff));
    })
}

/// One sample of each controller, as a servo loop runs it (the controllers and the sensors
/// built before counting).
fn controller_updates() -> usize {
    use hexa_core::control::computed_torque::ComputedTorque;
    use hexa_core::control::controller::Controller;
    use hexa_core::control::design::design_pid;
    use hexa_core::control::pid::{Pid, PidFeedForward};
    use hexa_core::control::sensors::{RateSensor, SensorReader, Sensors};
    let m = Machine::ingersoll(JointCode::SS);
    let circle = tilted_circle(DOUBLE_S_9_1);
    let s = circle.sample(1.0, Side::After);
    let l = ik(&m, &s.q).unwrap();
    let sensors = Sensors {
        resolution: 1e-6,
        rates: RateSensor::Difference,
        length_noise: 1e-7,
        current_noise: 1e-3,
        delay: 2,
        ..Sensors::IDEAL
    };
    let mut reader = SensorReader::new(&sensors).unwrap();
    let w = Vector6::from_element(60.0);
    let z = Vector6::from_element(1.0);
    let mut cts = [JointModel::Frictionless, JointModel::Coulomb]
        .map(|j| ComputedTorque::new(&m, 1e-3, &w, &z, j).unwrap());
    let gains = design_pid(&m, 60.0, 0.7).unwrap().gains();
    let mut pids = [
        PidFeedForward::None,
        PidFeedForward::Drive,
        PidFeedForward::Model(JointModel::Coulomb),
    ]
    .map(|f| Pid::new(&m, 1e-3, gains, f).unwrap());
    let meas = reader.read(&l, &Vector6::zeros(), &Vector6::from_element(2.0), 1e-3);
    for c in &mut cts {
        c.reset(1.0, &s, &meas).unwrap();
    }
    allocations_in(|| {
        let mut v = Vector6::zeros();
        let meas = reader.read(&l, &Vector6::zeros(), &Vector6::from_element(2.0), 1e-3);
        for c in &mut cts {
            c.update(1.0, &s, &meas, &mut v).unwrap();
        }
        for p in &mut pids {
            p.update(1.0, &s, &meas, &mut v).unwrap();
        }
        std::hint::black_box(v);
    })
}

fn main() {
    assert_eq!(per_call_paths(), 0, "allocations on the per-call paths");
    assert_eq!(
        controller_updates(),
        0,
        "allocations in a controller's update"
    );
    assert_eq!(sampling_trajectories(), 0, "allocations while sampling");
    // The counter itself works: an allocation in the calls counts.
    assert_eq!(
        allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))),
        1
    );
    println!("no_alloc: the per-call paths and the sampling of trajectories allocate nothing");
}
