//! The per-call paths allocate nothing: a counting global allocator around
//! `state_derivative`, `rk4_step`, `stability::step_limit`, `simulate`, inverse and forward
//! dynamics and forward kinematics (the machine itself is built, with its name string, before counting starts).

use std::alloc::System;

use hexa_core::dynamics::{forward_dynamics, inverse_dynamics};
use hexa_core::fk::{fk, FkOptions};
use hexa_core::friction;
use hexa_core::kinematics::ik;
use hexa_core::simulate::{join, rk4_step, simulate, state_derivative, SimOptions};
use hexa_core::{JointCode, JointModel, Machine, Vector6};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Allocations (and reallocations) made while `f` runs. This file holds a single test, so
/// no other test thread allocates meanwhile.
fn allocations_in(f: impl FnOnce()) -> usize {
    let region = Region::new(GLOBAL);
    f();
    let change = region.change();
    change.allocations + change.reallocations
}

#[test]
fn per_call_paths_do_not_allocate() {
    let m = Machine::ingersoll(JointCode::SU);
    let q = *m.home() + Vector6::new(0.02, -0.01, 0.03, 0.05, -0.04, 0.03);
    let qd = Vector6::new(0.1, -0.05, 0.08, 0.05, -0.02, 0.1);
    let x = join(&q, &qd, &Vector6::from_element(2.0));
    let v = Vector6::from_element(3.0);
    let opts = SimOptions {
        t0: 0.0,
        t_end: 0.05,
        dt: 1e-3,
        breakpoints: &[0.0125, 0.03],
        record_every: 5,
        joints: JointModel::Frictionless,
    };
    let l = ik(&m, &q).unwrap();
    // Warm up anything lazily initialised (none is known, but the count must be of the calls).
    let _ = state_derivative(&m, &x, &v, JointModel::Frictionless);
    let n = allocations_in(|| {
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
        let limit = hexa_core::stability::step_limit(&m, &x, &v).unwrap();
        assert!(limit.dt_max > opts.dt);
        let mut sum = 0.0;
        simulate(&m, &x, &opts, &mut |t, _| Ok(v * (1.0 + t)), &mut |t, s| {
            sum += t + s[0]
        })
        .unwrap();
        let f = inverse_dynamics(&m, &q, &qd, &Vector6::zeros()).unwrap();
        let a = forward_dynamics(&m, &q, &qd, &f).unwrap();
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
        let d = friction::inverse_dynamics_details(&m, &q, &qd, &Vector6::zeros()).unwrap();
        let a = friction::forward_dynamics(&m, &q, &qd, &d.f).unwrap();
        std::hint::black_box((xd, y, sum, a, d));
    });
    assert_eq!(n, 0, "allocations on the per-call paths");
    // The counter itself works.
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}
