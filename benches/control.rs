//! Real-time timing of control in the loop (issue 16): one controller update as a servo loop
//! runs it, and a closed-loop second (plant RK4 at 10 kHz, controller at 1 kHz):
//! `cargo bench -p hexa-core --bench control`.

use core::ops::ControlFlow;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use hexa_core::control::computed_torque::ComputedTorque;
use hexa_core::control::controller::{Controller, Measurement};
use hexa_core::control::design::design_pid;
use hexa_core::control::pid::{Pid, PidFeedForward};
use hexa_core::drives::feedforward::feedforward;
use hexa_core::kinematics::inverse::{Pose, Rates};
use hexa_core::motion::circle::{tilted_circle, DOUBLE_S_9_1};
use hexa_core::motion::side::Side;
use hexa_core::sim::closed_loop::{run_closed_loop, LoopOptions};
use hexa_core::{JointCode, JointModel, Machine, Vector6};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let traj = tilted_circle(DOUBLE_S_9_1);
    let m = Machine::ingersoll(JointCode::SS);
    // A measurement a sample after the reference at t = 1 s (the platform on the circle at
    // speed), 1 µm and 1 mm/s off it: forward kinematics starts from the last sample's pose.
    let (t, period) = (1.0, 1e-3);
    let s = traj.sample(t, Side::After);
    let before = traj.sample(t - period, Side::After);
    let pose = Pose::new(&m, &s.q).unwrap();
    let rates = Rates::new(&pose, &s.qd).unwrap();
    let ff = feedforward(&m, &traj, t, Side::After, JointModel::Frictionless).unwrap();
    let meas = Measurement {
        lengths: pose.l + Vector6::from_element(1e-6),
        length_rates: rates.ldot + Vector6::from_element(1e-3),
        currents: ff.current,
    };
    let (w, z) = (Vector6::from_element(60.0), Vector6::from_element(1.0));
    let mut g = c.benchmark_group("control_SS");
    for (name, joints) in [
        ("computed_torque_update", JointModel::Frictionless),
        ("computed_torque_update_friction", JointModel::Coulomb),
    ] {
        let mut ct = ComputedTorque::new(&m, period, &w, &z, joints).unwrap();
        ct.reset(t - period, &before, &meas).unwrap();
        // Each update from the same last pose, as at every sample of a run; the copy of the
        // controller (its model holds strings) is made outside the timing.
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || ct.clone(),
                |c| {
                    let mut v = Vector6::zeros();
                    c.update(black_box(t), black_box(&s), black_box(&meas), &mut v)
                        .map(|_| v)
                },
                BatchSize::SmallInput,
            )
        });
    }
    let design = design_pid(&m, 60.0, 0.7).unwrap();
    for (name, ff) in [
        ("pid_update", PidFeedForward::None),
        (
            "pid_update_model_feedforward",
            PidFeedForward::Model(JointModel::Frictionless),
        ),
    ] {
        let mut pid = Pid::new(&m, period, design.gains(), ff).unwrap();
        let mut v = Vector6::zeros();
        g.bench_function(name, |b| {
            b.iter(|| {
                pid.update(black_box(t), black_box(&s), black_box(&meas), &mut v)
                    .map(|_| v)
            })
        });
    }
    g.sample_size(10);
    g.bench_function("closed_loop_1s_10kHz_plant_1kHz_computed_torque", |b| {
        b.iter(|| {
            let mut ct = ComputedTorque::new(&m, period, &w, &z, JointModel::Frictionless).unwrap();
            run_closed_loop(
                &m,
                &LoopOptions::new(1.0, 1e-4),
                &traj,
                &mut ct,
                &mut |_| ControlFlow::Continue(()),
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(control, benches);
criterion_main!(control);
