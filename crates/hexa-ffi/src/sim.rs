//! The coupled system of section 9 (platform, ballscrews, DC motors): the state derivative,
//! one RK4 step, RK4's step limit, and the state at rest.

use hexa_core::drives::coupled::state_derivative;
use hexa_core::drives::linearize::linearize;
use hexa_core::sim::run::at_rest;
use hexa_core::sim::simulate::rk4_step;
use hexa_core::sim::stability::step_limit;
use hexa_core::Vector6;

use crate::machine::{machine, HexaMachine};
use crate::{
    guard, joint_model, read, read_optional, write_optional, write_scalar, HexaJointModel,
    HexaStatus, Out,
};

/// The derivative `xdot` (18) of the state `x` (18: q, qd, and the six motor currents in A)
/// under the motor voltages `v` (6, V), with `joints` as for `hexa_inverse_dynamics`
/// (Python `Machine.state_derivative(x, v, friction)`). Needs mass properties and
/// `[actuator]`. Allocates nothing on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_state_derivative(
    m: *const HexaMachine,
    x: *const f64,
    x_len: usize,
    v: *const f64,
    v_len: usize,
    joints: HexaJointModel,
    xdot: *mut f64,
    xdot_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let x = unsafe { read::<18>("x", x, x_len) }?;
        // SAFETY: as above.
        let v = unsafe { read::<6>("v", v, v_len) }?;
        let out = Out::<18>::new("xdot", xdot, xdot_len)?;
        let d = state_derivative(m, &x, &v, joint_model(joints)?)?;
        // SAFETY: as above.
        unsafe { out.write(&d) };
        Ok(())
    })
}

/// The coupled system linearised at the state `x` (18) under the voltages `v` (6, V):
/// `a = ∂ẋ/∂x` (324, 18 × 18) and `b = ∂ẋ/∂v` (108, 18 × 6), both row-major (`a[18 i + j]`
/// and `b[6 i + j]` are row `i`, column `j`), with `joints` as for `hexa_inverse_dynamics`
/// (Python `Machine.linearize(x, v, friction)`; docs/derivatives.md). Exact to rounding
/// frictionless; with friction, to the fixed point's tolerance (1e-14 of the largest
/// derivative, or its rounding floor below 1e-12). At an amplifier limit the side the
/// amplifier took is linearised (that strut's column of `b` is zero). With
/// `HEXA_JOINTS_COULOMB`, a ball slipping inside the friction table's slip band (at rest, for
/// one) is `HEXA_ERR_INVALID_ARGUMENT` naming the strut: the torque there is the band's
/// regularisation, not the joint's. Needs mass properties and `[actuator]` (and `[friction]`
/// with `HEXA_JOINTS_COULOMB`). Allocates nothing on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn hexa_linearize(
    m: *const HexaMachine,
    x: *const f64,
    x_len: usize,
    v: *const f64,
    v_len: usize,
    joints: HexaJointModel,
    a: *mut f64,
    a_len: usize,
    b: *mut f64,
    b_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let x = unsafe { read::<18>("x", x, x_len) }?;
        // SAFETY: as above.
        let v = unsafe { read::<6>("v", v, v_len) }?;
        let out_a = Out::<324>::new("a", a, a_len)?;
        let out_b = Out::<108>::new("b", b, b_len)?;
        let lin = linearize(m, &x, &v, joint_model(joints)?)?;
        // SAFETY: as above.
        unsafe {
            out_a.write_rows(&lin.a);
            out_b.write_rows(&lin.b);
        }
        Ok(())
    })
}

/// One classical RK4 step of length `dt` (s) of the coupled system from the state `x` (18)
/// under the voltages `v` (6, V) held over the step, into `x_next` (18; may be `x` itself),
/// with `joints` as for `hexa_inverse_dynamics`: `hexa_core::sim::simulate::rk4_step`, the
/// step Python's `Machine.simulate` takes. `dt` must not exceed `hexa_step_limit`'s for the
/// result to be stable (not checked here: a servo loop checks it once). Allocates nothing
/// on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_rk4_step(
    m: *const HexaMachine,
    x: *const f64,
    x_len: usize,
    v: *const f64,
    v_len: usize,
    dt: f64,
    joints: HexaJointModel,
    x_next: *mut f64,
    x_next_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let mut state = unsafe { read::<18>("x", x, x_len) }?;
        // SAFETY: as above.
        let v: Vector6 = unsafe { read::<6>("v", v, v_len) }?;
        let out = Out::<18>::new("x_next", x_next, x_next_len)?;
        // The core's rk4_step takes any dt (simulate checks it); a servo loop's is checked
        // here with the core's own message for it.
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(crate::Fail::invalid(
                "dt",
                format_args!("must be a positive finite number, got {dt}"),
            ));
        }
        rk4_step(m, &mut state, 0.0, dt, joint_model(joints)?, &mut |_, _| {
            Ok(v)
        })?;
        // SAFETY: as above.
        unsafe { out.write(&state) };
        Ok(())
    })
}

/// The longest stable RK4 step at the state `x` (18) under the voltages `v` (6; NULL with
/// length 0 = zero volts, as Python's `Machine.step_limit(x0)`): `*dt_max` (s; infinite
/// when no mode limits it) and the eigenvalue of the mode that sets it,
/// `*eigenvalue_re + i *eigenvalue_im` (1/s; each may be NULL). Needs mass properties and
/// `[actuator]`. Allocates nothing on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles; `dt_max` is
/// writable and the eigenvalue outputs NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_step_limit(
    m: *const HexaMachine,
    x: *const f64,
    x_len: usize,
    v: *const f64,
    v_len: usize,
    dt_max: *mut f64,
    eigenvalue_re: *mut f64,
    eigenvalue_im: *mut f64,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let x = unsafe { read::<18>("x", x, x_len) }?;
        // SAFETY: as above.
        let v = unsafe { read_optional::<6>("v", v, v_len) }?.unwrap_or_else(Vector6::zeros);
        if dt_max.is_null() {
            return Err(crate::Fail::null("dt_max"));
        }
        let limit = step_limit(m, &x, &v)?;
        // SAFETY: as above.
        unsafe {
            write_scalar("dt_max", dt_max, limit.dt_max)?;
            write_optional(eigenvalue_re, limit.eigenvalue.0);
            write_optional(eigenvalue_im, limit.eigenvalue.1);
        }
        Ok(())
    })
}

/// The state `x` (18) of the machine at rest at home, with the motor currents that hold it
/// there (Python's default start of `Machine.step_limit`). Needs mass properties and
/// `[actuator]`.
///
/// # Safety
/// `m` is a live handle; `x` points to `x_len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_rest_state(
    m: *const HexaMachine,
    x: *mut f64,
    x_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        let out = Out::<18>::new("x", x, x_len)?;
        let state = at_rest(m)?;
        // SAFETY: as above.
        unsafe { out.write(&state) };
        Ok(())
    })
}
