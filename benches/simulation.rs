//! Real-time timing of the coupled simulation (section 9), and of the trajectory through
//! samples it may follow: `cargo bench -p hexa-core --bench simulation`.

use core::ops::ControlFlow;

use criterion::{criterion_group, criterion_main, Criterion};
use hexa_core::control::Input;
use hexa_core::drives::coupled::{join, state_derivative};
use hexa_core::drives::feedforward::feedforward;
use hexa_core::drives::linearize::linearize;
use hexa_core::motion::circle::{tilted_circle, DOUBLE_S_9_1};
use hexa_core::motion::side::Side;
use hexa_core::motion::trajectory::Trajectory;
use hexa_core::sim::input::{FeedForwardInput, Grid, Hold};
use hexa_core::sim::run::{run, RunOptions};
use hexa_core::sim::simulate::{rk4_step, simulate, SimOptions};
use hexa_core::sim::stability::step_limit;
use hexa_core::{JointCode, JointModel, Machine, Pose6, Vector6};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let traj = tilted_circle(DOUBLE_S_9_1);
    for j in [JointCode::SS, JointCode::US, JointCode::SU] {
        let m = Machine::ingersoll(j);
        let s = traj.sample(1.0, Side::After);
        let ff = feedforward(&m, &traj, 1.0, Side::After, JointModel::Frictionless).unwrap();
        let x = join(&s.q, &s.qd, &ff.current);
        let v = ff.voltage;
        let mut g = c.benchmark_group(format!("simulation_{j:?}"));
        g.bench_function("state_derivative", |b| {
            b.iter(|| {
                state_derivative(
                    black_box(&m),
                    black_box(&x),
                    black_box(&v),
                    JointModel::Frictionless,
                )
            })
        });
        g.bench_function("rk4_step_zoh", |b| {
            b.iter(|| {
                let mut y = *black_box(&x);
                rk4_step(
                    &m,
                    &mut y,
                    1.0,
                    1e-4,
                    JointModel::Frictionless,
                    &mut |_, _| Ok(v),
                )
                .map(|_| y)
            })
        });
        // The exact A and B; the goal is the cost of a forward-difference Jacobian, 25 state
        // derivatives (24 columns and the base point).
        g.bench_function("linearize", |b| {
            b.iter(|| {
                linearize(
                    black_box(&m),
                    black_box(&x),
                    black_box(&v),
                    JointModel::Frictionless,
                )
            })
        });
        // Outside every ball's slip band (else this would time the refusal).
        assert!(linearize(&m, &x, &v, JointModel::Coulomb).is_ok());
        g.bench_function("linearize_friction", |b| {
            b.iter(|| {
                linearize(
                    black_box(&m),
                    black_box(&x),
                    black_box(&v),
                    JointModel::Coulomb,
                )
            })
        });
        // Once per simulate call, before the first step.
        g.bench_function("step_limit", |b| {
            b.iter(|| step_limit(black_box(&m), black_box(&x), black_box(&v)))
        });
        let c = JointModel::Coulomb;
        g.bench_function("state_derivative_friction", |b| {
            b.iter(|| state_derivative(black_box(&m), black_box(&x), black_box(&v), c))
        });
        g.bench_function("rk4_step_zoh_friction", |b| {
            b.iter(|| {
                let mut y = *black_box(&x);
                rk4_step(&m, &mut y, 1.0, 1e-4, c, &mut |_, _| Ok(v)).map(|_| y)
            })
        });
        g.bench_function("feedforward_sample", |b| {
            b.iter(|| {
                feedforward(
                    black_box(&m),
                    black_box(&traj),
                    black_box(1.0),
                    Side::After,
                    JointModel::Frictionless,
                )
            })
        });
        g.sample_size(10);
        // One second at 10 kHz, voltages held (as from a controller) and fed forward.
        let opts = SimOptions {
            breakpoints: traj.switch_times(),
            record_every: 100,
            ..SimOptions::new(1.0, 1e-4)
        };
        g.bench_function("horizon_1s_10kHz_zoh", |b| {
            b.iter(|| {
                let mut n = 0usize;
                simulate(&m, &x, &opts, &mut |_, _| Ok(v), &mut |_, _| n += 1)
                    .map(|_| n)
                    .ok()
            })
        });
        let x0 = {
            let s0 = traj.sample(0.0, Side::After);
            join(
                &s0.q,
                &s0.qd,
                &feedforward(&m, &traj, 0.0, Side::After, JointModel::Frictionless)
                    .unwrap()
                    .current,
            )
        };
        g.bench_function("horizon_1s_10kHz_feedforward", |b| {
            b.iter(|| {
                let mut n = 0usize;
                simulate(
                    &m,
                    &x0,
                    &opts,
                    &mut |t, side| {
                        Ok(feedforward(&m, &traj, t, side, JointModel::Frictionless)?.voltage)
                    },
                    &mut |_, _| n += 1,
                )
                .map(|_| n)
                .ok()
            })
        });
        // The whole runs `Machine.simulate` makes (`sim::run`), side by side: the trajectory's
        // feed-forward as the input, and the same voltages sampled on the grid and held.
        let free = JointModel::Frictionless;
        let held: Vec<Vector6> = (0..10_000)
            .map(|k| {
                feedforward(&m, &traj, k as f64 * 1e-4, Side::After, free)
                    .unwrap()
                    .voltage
            })
            .collect();
        let run_opts = RunOptions {
            t_end: 1.0,
            dt: 1e-4,
            record_every: 100,
            joints: free,
            x0: Some(x0),
            breakpoints: None,
        };
        let go = |input: &mut dyn Input| {
            run(&m, &run_opts, input, &mut |_| ControlFlow::Continue(()))
                .map(|r| r.t.len())
                .ok()
        };
        g.bench_function("run_1s_10kHz_grid", |b| {
            b.iter(|| go(&mut Grid::new(&held, 1e-4, Hold::Zoh).unwrap()))
        });
        g.bench_function("run_1s_10kHz_feedforward", |b| {
            b.iter(|| go(&mut FeedForwardInput::new(&traj, free)))
        });
        g.finish();
    }
}

/// `n` samples at 1 kHz of a slow motion about the default machine's home.
fn samples(n: usize) -> (Vec<f64>, Vec<Pose6>) {
    let home = *Machine::ingersoll(JointCode::SS).home();
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let q = t
        .iter()
        .map(|&x| {
            let w = Vector6::new(0.02, 0.01, 0.015, 0.03, 0.02, 0.05);
            home + w * (1.0 - (2.0 * x).cos())
        })
        .collect();
    (t, q)
}

fn sampled(c: &mut Criterion) {
    let mut g = c.benchmark_group("from_samples");
    for n in [1000, 100_000] {
        let (t, q) = samples(n);
        g.bench_function(format!("build_{n}"), |b| {
            b.iter(|| Trajectory::from_samples(black_box(&t), black_box(&q)))
        });
    }
    let (t, q) = samples(1000);
    let traj = Trajectory::from_samples(&t, &q).unwrap();
    // A time between knots, off the grid.
    g.bench_function("sample_1000", |b| {
        b.iter(|| traj.sample(black_box(0.4567), Side::After))
    });
    let m = Machine::ingersoll(JointCode::SS);
    g.bench_function("feedforward_sample_1000", |b| {
        b.iter(|| {
            feedforward(
                black_box(&m),
                black_box(&traj),
                black_box(0.4567),
                Side::After,
                JointModel::Frictionless,
            )
        })
    });
    let circle = tilted_circle(DOUBLE_S_9_1);
    g.bench_function("sample_circle_for_scale", |b| {
        b.iter(|| circle.sample(black_box(1.0), Side::After))
    });
    g.finish();
}

criterion_group!(simulation, benches, sampled);
criterion_main!(simulation);
