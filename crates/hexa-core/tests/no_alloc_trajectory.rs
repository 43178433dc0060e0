//! Sampling a trajectory allocates nothing, the spline through samples included (its
//! knots are allocated once, when it is built), nor does the feed-forward along it: a
//! counting global allocator, in a file of its own so that no other test allocates
//! meanwhile.

use std::alloc::System;

use hexa_core::feedforward::feedforward;
use hexa_core::simulate::Side;
use hexa_core::trajectory::{tilted_circle, Trajectory, DOUBLE_S_9_1};
use hexa_core::{JointCode, JointModel, Machine, Pose6, Vector6};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn allocations_in(f: impl FnOnce()) -> usize {
    let region = Region::new(GLOBAL);
    f();
    let change = region.change();
    change.allocations + change.reallocations
}

#[test]
fn sampling_trajectories_does_not_allocate() {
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
    let n = allocations_in(|| {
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
    });
    assert_eq!(n, 0, "allocations while sampling");
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}
