//! The per-call functions of the C ABI allocate nothing on success: a counting global
//! allocator around `hexa_ik`, `hexa_jacobian_inv`, `hexa_strut_velocities`, `hexa_fk`,
//! inverse and forward dynamics and their derivatives, the state derivative and its
//! linearisation, `hexa_rk4_step`, `hexa_step_limit` and the controllers' reset and update
//! (each joint model and feed-forward), called through their `extern "C"` entry points with
//! C's pointer-and-length arguments. The machines and controllers are made before counting
//! starts. Failing calls whose error is the core's (a NaN input, forward kinematics that
//! does not converge) allocate nothing either: the message is formatted into the thread's
//! own buffer. A call refused for a NULL pointer formats its message on the heap, and the
//! count around it is not zero, which shows that the counter counts.
//!
//! A program of its own (`harness = false`), as crates/hexa-core/tests/no_alloc.rs and for
//! its reason: on the process's only thread, nothing else allocates during a count.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use std::alloc::System;
use std::ptr;

use hexa_ffi::*;
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn allocations_in(f: impl FnOnce()) -> usize {
    let region = Region::new(GLOBAL);
    f();
    let change = region.change();
    change.allocations + change.reallocations
}

fn ok(status: HexaStatus, what: &str) {
    if status != HEXA_OK {
        let mut buf = [0 as core::ffi::c_char; 512];
        // SAFETY: a buffer of 512 bytes.
        unsafe { hexa_last_error_message(buf.as_mut_ptr(), buf.len()) };
        // SAFETY: NUL-terminated by hexa_last_error_message.
        let msg = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
        panic!("{what}: status {status}: {msg:?}");
    }
}

fn machine(joints: &[u8]) -> *mut HexaMachine {
    let mut m = ptr::null_mut();
    // SAFETY: a NUL-terminated string and a writable handle.
    ok(
        unsafe { hexa_machine_ingersoll(joints.as_ptr().cast(), &mut m) },
        "ingersoll",
    );
    m
}

/// Every per-call function on machine `m`, `rounds` times; the sum of what they computed.
fn per_call(m: *const HexaMachine, controllers: &[*mut HexaController]) -> f64 {
    let mut sum = 0.0;
    let mut home = [0.0; 6];
    // SAFETY: every call below passes arrays of the lengths passed, live handles.
    unsafe {
        ok(hexa_machine_home(m, home.as_mut_ptr(), 6), "home");
        let mut q = home;
        for (k, d) in [0.02, -0.01, 0.03, 0.05, -0.04, 0.03].iter().enumerate() {
            q[k] += d;
        }
        let qd = [0.1, -0.05, 0.08, 0.05, -0.02, 0.1];
        let qdd = [0.2; 6];
        let mut l = [0.0; 6];
        let mut j = [0.0; 36];
        let mut ldot = [0.0; 6];
        ok(hexa_ik(m, q.as_ptr(), 6, l.as_mut_ptr(), 6), "ik");
        ok(
            hexa_jacobian_inv(m, q.as_ptr(), 6, j.as_mut_ptr(), 36),
            "jacobian_inv",
        );
        ok(
            hexa_strut_velocities(m, q.as_ptr(), 6, qd.as_ptr(), 6, ldot.as_mut_ptr(), 6),
            "strut_velocities",
        );
        let mut back = [0.0; 6];
        let (mut iterations, mut residual) = (0u32, 0.0);
        ok(
            hexa_fk(
                m,
                l.as_ptr(),
                6,
                ptr::null(),
                0,
                0.0,
                0,
                back.as_mut_ptr(),
                6,
                &mut iterations,
                &mut residual,
            ),
            "fk",
        );
        for joints in [HEXA_JOINTS_FRICTIONLESS, HEXA_JOINTS_COULOMB] {
            let mut f = [0.0; 6];
            let mut a = [0.0; 6];
            ok(
                hexa_inverse_dynamics(
                    m,
                    q.as_ptr(),
                    6,
                    qd.as_ptr(),
                    6,
                    qdd.as_ptr(),
                    6,
                    joints,
                    f.as_mut_ptr(),
                    6,
                ),
                "inverse_dynamics",
            );
            ok(
                hexa_forward_dynamics(
                    m,
                    q.as_ptr(),
                    6,
                    qd.as_ptr(),
                    6,
                    f.as_ptr(),
                    6,
                    joints,
                    a.as_mut_ptr(),
                    6,
                ),
                "forward_dynamics",
            );
            let mut x = [0.0; 18];
            ok(hexa_rest_state(m, x.as_mut_ptr(), 18), "rest_state");
            let v = [3.0; 6];
            let mut xdot = [0.0; 18];
            ok(
                hexa_state_derivative(
                    m,
                    x.as_ptr(),
                    18,
                    v.as_ptr(),
                    6,
                    joints,
                    xdot.as_mut_ptr(),
                    18,
                ),
                "state_derivative",
            );
            let mut y = x;
            ok(
                hexa_rk4_step(
                    m,
                    y.as_ptr(),
                    18,
                    v.as_ptr(),
                    6,
                    1e-3,
                    joints,
                    y.as_mut_ptr(),
                    18,
                ),
                "rk4_step",
            );
            sum += f.iter().chain(&a).chain(&xdot).chain(&y).sum::<f64>();
        }
        let mut x = [0.0; 18];
        ok(hexa_rest_state(m, x.as_mut_ptr(), 18), "rest_state");
        let (mut dt, mut re, mut im) = (0.0, 0.0, 0.0);
        ok(
            hexa_step_limit(m, x.as_ptr(), 18, ptr::null(), 0, &mut dt, &mut re, &mut im),
            "step_limit",
        );
        // The exact derivatives, frictionless and, at a moving state, with friction.
        let (mut d1, mut d2, mut d3) = ([0.0; 36], [0.0; 36], [0.0; 36]);
        ok(
            hexa_inverse_dynamics_derivatives(
                m,
                q.as_ptr(),
                6,
                qd.as_ptr(),
                6,
                qdd.as_ptr(),
                6,
                d1.as_mut_ptr(),
                36,
                d2.as_mut_ptr(),
                36,
                d3.as_mut_ptr(),
                36,
            ),
            "inverse_dynamics_derivatives",
        );
        let force = [-900.0, -850.0, -950.0, -800.0, -870.0, -910.0];
        ok(
            hexa_forward_dynamics_derivatives(
                m,
                q.as_ptr(),
                6,
                qd.as_ptr(),
                6,
                force.as_ptr(),
                6,
                d1.as_mut_ptr(),
                36,
                d2.as_mut_ptr(),
                36,
                d3.as_mut_ptr(),
                36,
            ),
            "forward_dynamics_derivatives",
        );
        sum += d1.iter().chain(&d2).chain(&d3).sum::<f64>();
        let mut moving = [2.0; 18];
        moving[..6].copy_from_slice(&q);
        moving[6..12].copy_from_slice(&qd);
        for joints in [HEXA_JOINTS_FRICTIONLESS, HEXA_JOINTS_COULOMB] {
            let (mut a, mut b) = ([0.0; 324], [0.0; 108]);
            ok(
                hexa_linearize(
                    m,
                    moving.as_ptr(),
                    18,
                    [3.0; 6].as_ptr(),
                    6,
                    joints,
                    a.as_mut_ptr(),
                    324,
                    b.as_mut_ptr(),
                    108,
                ),
                "linearize",
            );
            sum += a.iter().chain(&b).sum::<f64>();
        }
        let mut reference = [0.0; 24];
        reference[..6].copy_from_slice(&q);
        reference[6..12].copy_from_slice(&qd);
        let mut meas = [0.0; 18];
        meas[..6].copy_from_slice(&l);
        meas[6..12].copy_from_slice(&ldot);
        meas[12..].copy_from_slice(&[1.0; 6]);
        for &c in controllers {
            let mut v = [0.0; 6];
            ok(
                hexa_controller_reset(c, 0.0, reference.as_ptr(), 24, meas.as_ptr(), 18),
                "reset",
            );
            for k in 0..3 {
                ok(
                    hexa_controller_update(
                        c,
                        k as f64 * 1e-3,
                        reference.as_ptr(),
                        24,
                        meas.as_ptr(),
                        18,
                        v.as_mut_ptr(),
                        6,
                    ),
                    "update",
                );
                sum += v.iter().sum::<f64>();
            }
        }
        sum + l.iter().chain(&j).chain(&ldot).chain(&back).sum::<f64>() + dt + re + im
    }
}

fn controllers(m: *const HexaMachine) -> Vec<*mut HexaController> {
    let mut out = Vec::new();
    // SAFETY: live handles, writable outputs, arrays of the lengths passed.
    unsafe {
        for (ff, joints) in [
            (HEXA_FEEDFORWARD_NONE, HEXA_JOINTS_FRICTIONLESS),
            (HEXA_FEEDFORWARD_DRIVE, HEXA_JOINTS_FRICTIONLESS),
            (HEXA_FEEDFORWARD_MODEL, HEXA_JOINTS_FRICTIONLESS),
            (HEXA_FEEDFORWARD_MODEL, HEXA_JOINTS_COULOMB),
        ] {
            let mut c = ptr::null_mut();
            ok(
                hexa_pid_designed(m, 1e-3, 60.0, 0.7, ff, joints, &mut c),
                "pid",
            );
            out.push(c);
        }
        for joints in [HEXA_JOINTS_FRICTIONLESS, HEXA_JOINTS_COULOMB] {
            let mut c = ptr::null_mut();
            let w = [30.0];
            ok(
                hexa_computed_torque_new(m, 1e-3, w.as_ptr(), 1, ptr::null(), 0, joints, &mut c),
                "computed torque",
            );
            out.push(c);
        }
    }
    out
}

fn main() {
    let mut failed = false;
    for joints in [&b"SS\0"[..], b"US\0", b"SU\0"] {
        let m = machine(joints);
        let cs = controllers(m);
        // Warm up anything lazily initialised (none is known, but the count must be of the calls).
        std::hint::black_box(per_call(m, &cs));
        let n = allocations_in(|| {
            std::hint::black_box(per_call(m, &cs));
        });
        let name = std::str::from_utf8(&joints[..2]).unwrap();
        println!("{name}: {n} allocations in the per-call functions");
        failed |= n != 0;
        // A core error (what a servo loop can meet with valid arguments) is formatted into
        // the thread's own buffer: no allocation either.
        let nan = [f64::NAN; 6];
        let mut l = [0.0; 6];
        let e = allocations_in(|| {
            // SAFETY: arrays of six.
            let s = unsafe { hexa_ik(m, nan.as_ptr(), 6, l.as_mut_ptr(), 6) };
            assert_eq!(s, HEXA_ERR_NON_FINITE);
            let unreachable = [4.2, 4.2, 2.5, 2.5, 4.2, 4.2];
            let mut q = [0.0; 6];
            // SAFETY: arrays of six; NULL guess with length 0 is the documented default.
            let s = unsafe {
                hexa_fk(
                    m,
                    unreachable.as_ptr(),
                    6,
                    ptr::null(),
                    0,
                    0.0,
                    50,
                    q.as_mut_ptr(),
                    6,
                    ptr::null_mut(),
                    ptr::null_mut(),
                )
            };
            assert!(s == HEXA_ERR_NOT_CONVERGED || s == HEXA_ERR_SINGULAR, "{s}");
        });
        println!("{name}: {e} allocations in failing calls with core errors");
        failed |= e != 0;
        // The counter counts: a call refused for a NULL pointer formats its own message.
        let refused = allocations_in(|| {
            // SAFETY: NULL is the case under test; `l` has six.
            let s = unsafe { hexa_ik(m, ptr::null(), 6, l.as_mut_ptr(), 6) };
            assert_eq!(s, HEXA_ERR_NULL_POINTER);
        });
        println!("{name}: {refused} allocations in a call refused for a NULL pointer");
        failed |= refused == 0;
        for c in cs {
            // SAFETY: a live handle, freed once.
            unsafe { hexa_controller_free(c) };
        }
        // SAFETY: a live handle, freed once.
        unsafe { hexa_machine_free(m) };
    }
    if failed {
        eprintln!(
            "no_alloc: FAILED (a per-call function or a core error allocated, or the counter does not count)"
        );
        std::process::exit(1);
    }
    println!("no_alloc: ok");
}
