//! Real-time timing of the dynamic calls: `cargo bench -p hexa-core --bench dynamics`.

use criterion::{criterion_group, criterion_main, Criterion};
use hexa_core::dynamics::{
    bias_forces, forward_dynamics, forward_dynamics_derivatives, forward_dynamics_details,
    inverse_dynamics, inverse_dynamics_derivatives, inverse_dynamics_details, joint_space_dynamics,
    mass_matrix, mass_matrix_unit_accel,
};
use hexa_core::{JointCode, JointModel, Machine, Vector6};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let q = Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1); // eq. 30
    let qd = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
    let qdd = Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, -0.2);
    let (free, coulomb) = (JointModel::Frictionless, JointModel::Coulomb);
    eprintln!(
        "derivative passes on {}",
        hexa_core::math::dispatch::instruction_set()
    );
    for joints in [JointCode::SS, JointCode::US, JointCode::SU] {
        let m = Machine::ingersoll(joints);
        let f = inverse_dynamics(&m, &q, &qd, &qdd, free).unwrap();
        let mut g = c.benchmark_group(format!("dynamics_{}", joints.as_str()));
        // Joint friction (section 10): the fixed point on the reactions; its iteration
        // count at this state is printed once.
        let d = inverse_dynamics_details(&m, &q, &qd, &qdd, coulomb).unwrap();
        let ff = d.f;
        let its = d.friction.unwrap().iterations;
        let fd_its = forward_dynamics_details(&m, &q, &qd, &ff, coulomb)
            .unwrap()
            .1
            .unwrap()
            .iterations;
        println!(
            "{}: friction fixed point {its} iterations (ID), {fd_its} (FD)",
            joints.as_str()
        );
        // Forward dynamics from the forces of the same motion, by each joint model.
        let (mr, qr, qdr, qddr) = (&m, &q, &qd, &qdd);
        for (suffix, model, force) in [("", free, f), ("_friction", coulomb, ff)] {
            g.bench_function(format!("inverse_dynamics{suffix}"), move |b| {
                b.iter(|| {
                    inverse_dynamics(
                        black_box(mr),
                        black_box(qr),
                        black_box(qdr),
                        black_box(qddr),
                        model,
                    )
                })
            });
            g.bench_function(format!("forward_dynamics{suffix}"), move |b| {
                b.iter(|| {
                    forward_dynamics(
                        black_box(mr),
                        black_box(qr),
                        black_box(qdr),
                        black_box(&force),
                        model,
                    )
                })
            });
        }
        // Exact derivatives (the dual pass): the goal is ∂F within 10 inverse dynamics.
        g.bench_function("inverse_dynamics_derivatives", |b| {
            b.iter(|| {
                inverse_dynamics_derivatives(
                    black_box(&m),
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                )
            })
        });
        g.bench_function("forward_dynamics_derivatives", |b| {
            b.iter(|| {
                forward_dynamics_derivatives(black_box(&m), black_box(&q), black_box(&qd), &f)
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
        g.bench_function("joint_space_dynamics", |b| {
            b.iter(|| joint_space_dynamics(black_box(&m), black_box(&q), black_box(&qd)))
        });
        g.finish();
    }
}

criterion_group!(dynamics, benches);
criterion_main!(dynamics);
