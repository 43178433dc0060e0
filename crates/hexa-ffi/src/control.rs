//! The controllers of `hexa_core::control` behind one opaque handle: a PID per strut (its
//! gains given or designed) and computed torque, each a sampled law (`Controller`).

use hexa_core::control::computed_torque::ComputedTorque;
use hexa_core::control::controller::{Controller, Measurement};
use hexa_core::control::design::design_pid;
use hexa_core::control::pid::{Pid, PidFeedForward, PidGains};
use hexa_core::motion::trajectory::Sample;
use hexa_core::nalgebra::SVector;
use hexa_core::{JointModel, Vector6};

use crate::machine::{machine, HexaMachine};
use crate::{
    guard, joint_model, read, read_one_or_six, write_scalar, Fail, HexaJointModel, HexaStatus, Out,
    Res,
};

/// What a PID adds to its feedback (`hexa_core::control::pid::PidFeedForward`).
pub type HexaFeedForward = i32;
/// Feedback only.
pub const HEXA_FEEDFORWARD_NONE: HexaFeedForward = 0;
/// Each drive alone along the reference strut motion (no platform).
pub const HEXA_FEEDFORWARD_DRIVE: HexaFeedForward = 1;
/// The section 9 feed-forward voltage of the model (with the joints given).
pub const HEXA_FEEDFORWARD_MODEL: HexaFeedForward = 2;

/// A controller (opaque): its model (a copy of the machine it was made from), gains and
/// state. One thread at a time.
#[derive(Debug)]
pub struct HexaController {
    law: Law,
}

#[derive(Debug)]
enum Law {
    Pid(Pid),
    ComputedTorque(ComputedTorque),
}

impl Law {
    fn controller(&mut self) -> &mut dyn Controller {
        match self {
            Law::Pid(p) => p,
            Law::ComputedTorque(c) => c,
        }
    }

    fn period(&self) -> f64 {
        match self {
            Law::Pid(p) => p.period(),
            Law::ComputedTorque(c) => c.period(),
        }
    }
}

/// The feed-forward and joint model as Python's `Pid(feedforward=..., friction=...)` takes
/// them: friction with the model feed-forward only.
fn feedforward(ff: HexaFeedForward, joints: HexaJointModel) -> Res<PidFeedForward> {
    let j = joint_model(joints)?;
    match (ff, j) {
        (HEXA_FEEDFORWARD_NONE, JointModel::Frictionless) => Ok(PidFeedForward::None),
        (HEXA_FEEDFORWARD_DRIVE, JointModel::Frictionless) => Ok(PidFeedForward::Drive),
        (HEXA_FEEDFORWARD_MODEL, j) => Ok(PidFeedForward::Model(j)),
        (HEXA_FEEDFORWARD_NONE | HEXA_FEEDFORWARD_DRIVE, _) => Err(Fail::invalid(
            "joints",
            "HEXA_JOINTS_COULOMB applies to HEXA_FEEDFORWARD_MODEL only",
        )),
        (other, _) => Err(Fail::invalid(
            "feedforward",
            format_args!(
                "expected HEXA_FEEDFORWARD_NONE (0), HEXA_FEEDFORWARD_DRIVE (1) or \
                 HEXA_FEEDFORWARD_MODEL (2), got {other}"
            ),
        )),
    }
}

/// Hands a new controller to the caller through `out`.
///
/// # Safety
/// `out` is non-null and writable.
unsafe fn give(out: *mut *mut HexaController, law: Law) {
    let handle = Box::into_raw(Box::new(HexaController { law }));
    // SAFETY: the caller checked `out` non-null; the caller's contract makes it writable.
    unsafe { out.write(handle) };
}

fn check_out(out: *mut *mut HexaController) -> Res {
    if out.is_null() {
        Err(Fail::null("out"))
    } else {
        Ok(())
    }
}

/// A PID per strut on the strut-length error `e = l_ref − l` (Python
/// `hexapod.control.Pid(model, period, kp, ki, kd, feedforward, friction)`): `v = kp e +
/// ki ∫e + kd ė + feed-forward`, the gains in V/m, V/(m s), V s/m, each one number for all
/// six struts (length 1) or six; `period` the sample period (s); `feedforward` one of
/// `HEXA_FEEDFORWARD_*`, `joints` `HEXA_JOINTS_COULOMB` with `HEXA_FEEDFORWARD_MODEL` only.
/// The integral holds while the model's amplifier would cut the command (anti-windup).
/// Needs the model's `[actuator]` (and mass properties for the model feed-forward).
///
/// # Safety
/// `model` is a live handle; the arrays point to their lengths in doubles; `out` writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_pid_new(
    model: *const HexaMachine,
    period: f64,
    kp: *const f64,
    kp_len: usize,
    ki: *const f64,
    ki_len: usize,
    kd: *const f64,
    kd_len: usize,
    feedforward: HexaFeedForward,
    joints: HexaJointModel,
    out: *mut *mut HexaController,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(model) }?;
        // SAFETY: as above.
        let kp = unsafe { read_one_or_six("kp", kp, kp_len) }?;
        // SAFETY: as above.
        let ki = unsafe { read_one_or_six("ki", ki, ki_len) }?;
        // SAFETY: as above.
        let kd = unsafe { read_one_or_six("kd", kd, kd_len) }?;
        check_out(out)?;
        let ff = self::feedforward(feedforward, joints)?;
        let pid = Pid::new(m, period, PidGains { kp, ki, kd }, ff)?;
        // SAFETY: `out` checked non-null above.
        unsafe { give(out, Law::Pid(pid)) };
        Ok(())
    })
}

/// The PID gains `hexa_core::control::design::design_pid` chooses for `model` (its drive
/// linearized at home) for the closed-loop `bandwidth` (rad/s) and `damping` (Python
/// `hexapod.control.design_pid(model, bandwidth, damping)`; 0.7 is Python's default
/// damping): `*kp`, `*ki`, `*kd`, the same for every strut.
///
/// # Safety
/// `model` is a live handle; `kp`, `ki`, `kd` are writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_design_pid(
    model: *const HexaMachine,
    bandwidth: f64,
    damping: f64,
    kp: *mut f64,
    ki: *mut f64,
    kd: *mut f64,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(model) }?;
        if kp.is_null() || ki.is_null() || kd.is_null() {
            let name = if kp.is_null() {
                "kp"
            } else if ki.is_null() {
                "ki"
            } else {
                "kd"
            };
            return Err(Fail::null(name));
        }
        let d = design_pid(m, bandwidth, damping)?;
        // SAFETY: as above.
        unsafe {
            write_scalar("kp", kp, d.kp)?;
            write_scalar("ki", ki, d.ki)?;
            write_scalar("kd", kd, d.kd)?;
        }
        Ok(())
    })
}

/// A PID whose gains [`hexa_design_pid`] chose (Python `Pid.designed(model, period,
/// bandwidth, damping, feedforward, friction)`); the other arguments as [`hexa_pid_new`].
///
/// # Safety
/// `model` is a live handle; `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_pid_designed(
    model: *const HexaMachine,
    period: f64,
    bandwidth: f64,
    damping: f64,
    feedforward: HexaFeedForward,
    joints: HexaJointModel,
    out: *mut *mut HexaController,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { machine(model) }?;
        check_out(out)?;
        let ff = self::feedforward(feedforward, joints)?;
        let design = design_pid(m, bandwidth, damping)?;
        let pid = Pid::new(m, period, design.gains(), ff)?;
        // SAFETY: `out` checked non-null above.
        unsafe { give(out, Law::Pid(pid)) };
        Ok(())
    })
}

/// Computed torque in task space (Python `hexapod.control.ComputedTorque(model, period,
/// bandwidth, damping, friction)`): the pose by forward kinematics of the measured lengths,
/// the commanded acceleration `qdd_ref + Kd (qd_ref − qd) + Kp (q_ref − q)` with `Kp = ω²`,
/// `Kd = 2 ζ ω` per task axis, `bandwidth` ω (rad/s) and `damping` ζ each one number for
/// all six axes (length 1) or six (`damping` NULL with length 0 = 1, Python's default), the
/// model's inverse dynamics (with joint friction for `HEXA_JOINTS_COULOMB`: friction
/// compensation), the drives, and a deadbeat current loop. Needs mass properties and
/// `[actuator]`.
///
/// # Safety
/// `model` is a live handle; the arrays point to their lengths in doubles; `out` writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_computed_torque_new(
    model: *const HexaMachine,
    period: f64,
    bandwidth: *const f64,
    bandwidth_len: usize,
    damping: *const f64,
    damping_len: usize,
    joints: HexaJointModel,
    out: *mut *mut HexaController,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(model) }?;
        // SAFETY: as above.
        let w = unsafe { read_one_or_six("bandwidth", bandwidth, bandwidth_len) }?;
        let z = if damping.is_null() && damping_len == 0 {
            Vector6::from_element(1.0)
        } else {
            // SAFETY: as above.
            unsafe { read_one_or_six("damping", damping, damping_len) }?
        };
        check_out(out)?;
        let ct = ComputedTorque::new(m, period, &w, &z, joint_model(joints)?)?;
        // SAFETY: `out` checked non-null above.
        unsafe { give(out, Law::ComputedTorque(ct)) };
        Ok(())
    })
}

/// Frees a controller; NULL is a no-op.
///
/// # Safety
/// `c` is NULL or a live handle of this library, not used again.
#[no_mangle]
pub unsafe extern "C" fn hexa_controller_free(c: *mut HexaController) {
    if !c.is_null() {
        // SAFETY: a live handle from Box::into_raw, given back once.
        drop(unsafe { Box::from_raw(c) });
    }
}

/// The controller behind a handle, for this call only.
///
/// # Safety
/// `c` is NULL or a live handle that no other thread uses during the call.
unsafe fn controller<'a>(c: *mut HexaController) -> Res<&'a mut HexaController> {
    if c.is_null() {
        return Err(Fail::null("c"));
    }
    // SAFETY: non-null, a live handle from Box::into_raw, used by one thread at a time (the
    // caller's contract), so this is the only reference for the call.
    Ok(unsafe { &mut *c })
}

/// The controller's sample period, s.
///
/// # Safety
/// `c` is a live handle; `period` is writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_controller_period(
    c: *const HexaController,
    period: *mut f64,
) -> HexaStatus {
    guard(|| {
        if c.is_null() {
            return Err(Fail::null("c"));
        }
        // SAFETY: non-null and a live handle (the caller's contract), only read here.
        let p = unsafe { &*c }.law.period();
        // SAFETY: the caller's contract.
        unsafe { write_scalar("period", period, p) }
    })
}

/// The reference sample (24: q, qd, qdd, qddd of the reference trajectory at t) and the
/// measurement (18: strut lengths in m, strut rates in m/s, motor currents in A).
///
/// # Safety
/// The arrays point to their lengths in doubles.
unsafe fn sample_and_measurement(
    reference: *const f64,
    reference_len: usize,
    measurement: *const f64,
    measurement_len: usize,
) -> Res<(Sample, Measurement)> {
    // SAFETY: the caller's contract.
    let r: SVector<f64, 24> = unsafe { read("reference", reference, reference_len) }?;
    // SAFETY: the caller's contract.
    let s: SVector<f64, 18> = unsafe { read("measurement", measurement, measurement_len) }?;
    let sample = Sample {
        q: r.fixed_rows::<6>(0).into_owned(),
        qd: r.fixed_rows::<6>(6).into_owned(),
        qdd: r.fixed_rows::<6>(12).into_owned(),
        qddd: r.fixed_rows::<6>(18).into_owned(),
    };
    let meas = Measurement {
        lengths: s.fixed_rows::<6>(0).into_owned(),
        length_rates: s.fixed_rows::<6>(6).into_owned(),
        currents: s.fixed_rows::<6>(12).into_owned(),
    };
    Ok((sample, meas))
}

/// Starts the controller at time `t` (s) from the first measurement (`Controller::reset`:
/// clears integrators and warm starts; a PID preloads its integral for a bumpless start).
/// `reference` (24) is q, qd, qdd, qddd of the reference at `t`; `measurement` (18) the
/// strut lengths (m), strut rates (m/s) and motor currents (A). Allocates nothing.
///
/// # Safety
/// `c` is a live handle used by this thread only; the arrays point to their lengths.
#[no_mangle]
pub unsafe extern "C" fn hexa_controller_reset(
    c: *mut HexaController,
    t: f64,
    reference: *const f64,
    reference_len: usize,
    measurement: *const f64,
    measurement_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let c = unsafe { controller(c) }?;
        // SAFETY: as above.
        let (s, meas) = unsafe {
            sample_and_measurement(reference, reference_len, measurement, measurement_len)
        }?;
        Ok(c.law.controller().reset(t, &s, &meas)?)
    })
}

/// The six motor voltages `v` (6, V) of the sample at time `t` (`Controller::update`), the
/// arguments as [`hexa_controller_reset`]; hold them until the next sample, one period
/// later. Allocates nothing on success.
///
/// # Safety
/// `c` is a live handle used by this thread only; the arrays point to their lengths.
#[no_mangle]
pub unsafe extern "C" fn hexa_controller_update(
    c: *mut HexaController,
    t: f64,
    reference: *const f64,
    reference_len: usize,
    measurement: *const f64,
    measurement_len: usize,
    v: *mut f64,
    v_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let c = unsafe { controller(c) }?;
        // SAFETY: as above.
        let (s, meas) = unsafe {
            sample_and_measurement(reference, reference_len, measurement, measurement_len)
        }?;
        let out = Out::<6>::new("v", v, v_len)?;
        let mut volts = Vector6::zeros();
        c.law.controller().update(t, &s, &meas, &mut volts)?;
        // SAFETY: as above.
        unsafe { out.write(&volts) };
        Ok(())
    })
}
