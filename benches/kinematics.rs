//! Real-time timing of the kinematic calls: `cargo bench -p hexa-core --bench kinematics`.

use criterion::{criterion_group, criterion_main, Criterion};
use hexa_core::kinematics::fk::{fk, FkMethod, FkOptions};
use hexa_core::kinematics::inverse::{
    ik, jacobian_inv_dot, lengths_and_jacobian_inv, strut_accelerations, Pose, Rates,
};
use hexa_core::kinematics::parameters::ik_parameter_jacobian;
use hexa_core::kinematics::workspace::Workspace;
use hexa_core::math::rotation::EulerSequence;
use hexa_core::{JointCode, Machine, Vector3, Vector6};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let m = Machine::ingersoll(JointCode::SS);
    let q = Vector6::new(0.2, 0.3, -0.4, 0.1, -1.4, 0.1); // eq. 30
    let qd = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
    let qdd = Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, -0.2);
    let l = ik(&m, &q).unwrap();
    let guess = Vector6::new(0.25, 0.25, -0.45, 0.07, -1.7, 0.07); // eq. 32

    let mut g = c.benchmark_group("rotation");
    for name in ["ZXZ", "xyz"] {
        let seq = EulerSequence::parse(name).unwrap();
        let a = Vector3::new(0.1, -1.4, 0.1);
        let rot = seq.rotation(&a);
        g.bench_function(format!("rotation_and_rate_map_{name}"), |b| {
            b.iter(|| black_box(seq).rotation_and_rate_map(black_box(&a)))
        });
        g.bench_function(format!("angles_{name}"), |b| {
            b.iter(|| black_box(seq).angles(black_box(&rot), black_box(&a)))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("kinematics");
    g.bench_function("ik", |b| b.iter(|| ik(black_box(&m), black_box(&q))));
    g.bench_function("jacobian_inv", |b| {
        b.iter(|| lengths_and_jacobian_inv(black_box(&m), black_box(&q)))
    });
    // One row block of a calibration's Jacobian (hexapod.calibration): 6 x 42 per pose.
    g.bench_function("ik_parameter_jacobian", |b| {
        b.iter(|| ik_parameter_jacobian(black_box(&m), black_box(&q)))
    });
    g.bench_function("pose_full", |b| {
        b.iter(|| Pose::new(black_box(&m), black_box(&q)))
    });
    g.bench_function("jacobian_inv_dot", |b| {
        b.iter(|| {
            let p = Pose::new(black_box(&m), black_box(&q))?;
            let r = Rates::new(&p, black_box(&qd))?;
            Ok::<_, hexa_core::HexaError>(jacobian_inv_dot(&p, &r))
        })
    });
    g.bench_function("strut_accelerations", |b| {
        b.iter(|| {
            strut_accelerations(
                black_box(&m),
                black_box(&q),
                black_box(&qd),
                black_box(&qdd),
            )
        })
    });
    g.finish();

    let mut g = c.benchmark_group("fk");
    for (name, method) in [
        ("newton_table3", FkMethod::Newton),
        ("damped_table3", FkMethod::Damped),
        ("euler_table3", FkMethod::Euler),
    ] {
        // Table III: from eq. 32 to tol 1e-6 (3 iterations), and to 1e-10 (4 iterations).
        for (tag, tol) in [("tol1e-6", 1e-6), ("tol1e-10", 1e-10)] {
            let opts = FkOptions {
                tol,
                method,
                ..FkOptions::default()
            };
            g.bench_function(format!("{name}_{tag}"), |b| {
                b.iter(|| fk(black_box(&m), black_box(&l), black_box(&guess), &opts))
            });
        }
    }
    // One servo cycle from the answer: the guess is the pose 1 ms earlier on a motion at
    // 0.1 m/s and 0.3 rad/s (what a controller's FK starts from every cycle).
    let previous = q - Vector6::new(0.1, -0.05, 0.03, 0.3, -0.1, 0.2) * 1e-3;
    let opts = FkOptions::default();
    g.bench_function("newton_servo_cycle", |b| {
        b.iter(|| fk(black_box(&m), black_box(&l), black_box(&previous), &opts))
    });
    // The Z-up desk machine described in z-x-z, from its home (exactly on that convention's
    // singular set) to a pose 1 cm and 0.05 rad away: only the pose iteration can do this.
    let desk =
        Machine::from_toml_str(include_str!("../crates/hexa-core/machines/desk.toml")).unwrap();
    let mut f = hexa_core::io::machine_file::MachineFile::from_machine(&desk);
    f.orientation = "ZXZ".to_owned();
    let desk = f.to_machine().unwrap();
    let target = desk.home() + Vector6::new(0.01, -0.005, 0.003, 0.05, 0.03, -0.02);
    let l_desk = ik(&desk, &target).unwrap();
    let opts = FkOptions::default();
    g.bench_function("newton_desk_zxz_from_singular_home", |b| {
        b.iter(|| {
            fk(
                black_box(&desk),
                black_box(&l_desk),
                black_box(desk.home()),
                &opts,
            )
        })
    });
    g.finish();

    // The workspace check of one pose (section 4's J1⁻¹ conditioning, the stroke and the
    // joints' limits); `Workspace` holds the home pose the joint angles are measured from.
    let mut g = c.benchmark_group("workspace");
    for j in [JointCode::SS, JointCode::US] {
        let m = Machine::ingersoll(j);
        let ws = Workspace::new(&m).unwrap();
        g.bench_function(format!("report_{}", j.as_str()), |b| {
            b.iter(|| ws.report(black_box(&q)))
        });
    }
    g.finish();
}

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
