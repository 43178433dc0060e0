//! Real-time timing of the dynamic calls: `cargo bench -p hexa-core --bench dynamics`.

use criterion::{criterion_group, criterion_main, Criterion};
use hexa_core::dynamics::{
    bias_forces, forward_dynamics, inverse_dynamics, joint_space_dynamics, mass_matrix,
    mass_matrix_unit_accel,
};
use hexa_core::{friction, JointCode, Machine, Vector6};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let q = Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1); // eq. 30
    let qd = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
    let qdd = Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, -0.2);
    for joints in [JointCode::SS, JointCode::US, JointCode::SU] {
        let m = Machine::ingersoll(joints);
        let f = inverse_dynamics(&m, &q, &qd, &qdd).unwrap();
        let mut g = c.benchmark_group(format!("dynamics_{}", joints.as_str()));
        g.bench_function("inverse_dynamics", |b| {
            b.iter(|| {
                inverse_dynamics(
                    black_box(&m),
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                )
            })
        });
        // Joint friction (section 10): the fixed point on the reactions; its iteration
        // count at this state is printed once.
        let d = friction::inverse_dynamics_details(&m, &q, &qd, &qdd).unwrap();
        let ff = d.f;
        let its = d.friction.unwrap().iterations;
        let fd_its = friction::forward_dynamics(&m, &q, &qd, &ff)
            .unwrap()
            .1
            .iterations;
        println!(
            "{}: friction fixed point {its} iterations (ID), {fd_its} (FD)",
            joints.as_str()
        );
        g.bench_function("inverse_dynamics_friction", |b| {
            b.iter(|| {
                friction::inverse_dynamics(
                    black_box(&m),
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                )
            })
        });
        g.bench_function("forward_dynamics_friction", |b| {
            b.iter(|| {
                friction::forward_dynamics(
                    black_box(&m),
                    black_box(&q),
                    black_box(&qd),
                    black_box(&ff),
                )
            })
        });
        g.bench_function("mass_matrix_direct", |b| {
            b.iter(|| mass_matrix(black_box(&m), black_box(&q)))
        });
        g.bench_function("mass_matrix_unit_accel", |b| {
            b.iter(|| mass_matrix_unit_accel(black_box(&m), black_box(&q)))
        });
        g.bench_function("bias_forces", |b| {
            b.iter(|| bias_forces(black_box(&m), black_box(&q), black_box(&qd)))
        });
        g.bench_function("forward_dynamics", |b| {
            b.iter(|| forward_dynamics(black_box(&m), black_box(&q), black_box(&qd), black_box(&f)))
        });
        g.bench_function("joint_space_dynamics", |b| {
            b.iter(|| joint_space_dynamics(black_box(&m), black_box(&q), black_box(&qd)))
        });
        g.finish();
    }
}

criterion_group!(dynamics, benches);
criterion_main!(dynamics);
