//! Dynamics (the paper's sections 7, 8 and 10): inverse and forward dynamics, frictionless
//! or with Coulomb friction in the spherical joints, and their exact derivatives.

use hexa_core::dynamics::{
    forward_dynamics, forward_dynamics_derivatives, inverse_dynamics, inverse_dynamics_derivatives,
};

use hexa_core::{Machine, Matrix6, Vector6};

use crate::machine::{machine, HexaMachine};
use crate::{guard, joint_model, read, HexaJointModel, HexaStatus, Out};

/// Inverse dynamics (Newton–Euler, eq. 72): the actuator forces `f` (6, N, positive pushing
/// the platform away from the base) that give the pose accelerations `qdd` at the pose `q`
/// and rates `qd` (each 6), with `joints` `HEXA_JOINTS_FRICTIONLESS` or
/// `HEXA_JOINTS_COULOMB` (Python `Machine.inverse_dynamics(q, qd, qdd, friction)`). Needs
/// the machine's mass properties (and `[friction]` with friction). Allocates nothing on
/// success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_inverse_dynamics(
    m: *const HexaMachine,
    q: *const f64,
    q_len: usize,
    qd: *const f64,
    qd_len: usize,
    qdd: *const f64,
    qdd_len: usize,
    joints: HexaJointModel,
    f: *mut f64,
    f_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let q = unsafe { read::<6>("q", q, q_len) }?;
        // SAFETY: as above.
        let qd = unsafe { read::<6>("qd", qd, qd_len) }?;
        // SAFETY: as above.
        let qdd = unsafe { read::<6>("qdd", qdd, qdd_len) }?;
        let out = Out::<6>::new("f", f, f_len)?;
        let force = inverse_dynamics(m, &q, &qd, &qdd, joint_model(joints)?)?;
        // SAFETY: as above.
        unsafe { out.write(&force) };
        Ok(())
    })
}

/// Forward dynamics (eq. 77): the pose accelerations `qdd` (6) under the actuator forces
/// `f` (6, N) at the pose `q` and rates `qd`, with `joints` as for
/// [`hexa_inverse_dynamics`] (Python `Machine.forward_dynamics(q, qd, F, friction)`).
/// Allocates nothing on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_forward_dynamics(
    m: *const HexaMachine,
    q: *const f64,
    q_len: usize,
    qd: *const f64,
    qd_len: usize,
    f: *const f64,
    f_len: usize,
    joints: HexaJointModel,
    qdd: *mut f64,
    qdd_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let q = unsafe { read::<6>("q", q, q_len) }?;
        // SAFETY: as above.
        let qd = unsafe { read::<6>("qd", qd, qd_len) }?;
        // SAFETY: as above.
        let force = unsafe { read::<6>("f", f, f_len) }?;
        let out = Out::<6>::new("qdd", qdd, qdd_len)?;
        let a = forward_dynamics(m, &q, &qd, &force, joint_model(joints)?)?;
        // SAFETY: as above.
        unsafe { out.write(&a) };
        Ok(())
    })
}

/// The exact derivatives of frictionless inverse dynamics at `(q, qd, qdd)` (each 6):
/// `d_q = ∂F/∂q`, `d_qd = ∂F/∂q̇`, `d_qdd = ∂F/∂q̈` (each 36, row-major: entry `6 i + j` is
/// `∂F_i/∂x_j`), exact to rounding (dual numbers through a closed form of the model; Python
/// `Machine.inverse_dynamics_derivatives(q, qd, qdd)`, docs/derivatives.md). Needs mass
/// properties; `HEXA_ERR_SINGULAR` where `J1⁻ᵀ` is singular (a configuration singularity);
/// defined on the angle convention's singular set, as `F` is. Allocates nothing on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn hexa_inverse_dynamics_derivatives(
    m: *const HexaMachine,
    q: *const f64,
    q_len: usize,
    qd: *const f64,
    qd_len: usize,
    qdd: *const f64,
    qdd_len: usize,
    d_q: *mut f64,
    d_q_len: usize,
    d_qd: *mut f64,
    d_qd_len: usize,
    d_qdd: *mut f64,
    d_qdd_len: usize,
) -> HexaStatus {
    // SAFETY: the caller's contract (this function's # Safety).
    unsafe {
        derivatives(
            m,
            [("q", q, q_len), ("qd", qd, qd_len), ("qdd", qdd, qdd_len)],
            [
                ("d_q", d_q, d_q_len),
                ("d_qd", d_qd, d_qd_len),
                ("d_qdd", d_qdd, d_qdd_len),
            ],
            |m, [q, qd, qdd]| {
                let d = inverse_dynamics_derivatives(m, &q, &qd, &qdd)?;
                Ok([d.d_q, d.d_qd, d.d_qdd])
            },
        )
    }
}

/// The exact derivatives of frictionless forward dynamics at `(q, qd, f)` (each 6):
/// `d_q = ∂q̈/∂q`, `d_qd = ∂q̈/∂q̇`, `d_f = ∂q̈/∂F = M⁻¹ J⁻ᵀ` (each 36, row-major), as
/// [`hexa_inverse_dynamics_derivatives`] (Python `Machine.forward_dynamics_derivatives`).
/// Allocates nothing on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn hexa_forward_dynamics_derivatives(
    m: *const HexaMachine,
    q: *const f64,
    q_len: usize,
    qd: *const f64,
    qd_len: usize,
    f: *const f64,
    f_len: usize,
    d_q: *mut f64,
    d_q_len: usize,
    d_qd: *mut f64,
    d_qd_len: usize,
    d_f: *mut f64,
    d_f_len: usize,
) -> HexaStatus {
    // SAFETY: the caller's contract (this function's # Safety).
    unsafe {
        derivatives(
            m,
            [("q", q, q_len), ("qd", qd, qd_len), ("f", f, f_len)],
            [
                ("d_q", d_q, d_q_len),
                ("d_qd", d_qd, d_qd_len),
                ("d_f", d_f, d_f_len),
            ],
            |m, [q, qd, force]| {
                let d = forward_dynamics_derivatives(m, &q, &qd, &force)?;
                Ok([d.d_q, d.d_qd, d.d_f])
            },
        )
    }
}

/// One derivatives call: three inputs of 6 doubles and three 6 × 6 outputs (row-major), all
/// checked before `f` computes.
///
/// # Safety
/// `m` is a live handle; each pointer points to its length in doubles.
unsafe fn derivatives(
    m: *const HexaMachine,
    inputs: [(&str, *const f64, usize); 3],
    outputs: [(&str, *mut f64, usize); 3],
    f: impl FnOnce(&Machine, [Vector6; 3]) -> hexa_core::Result<[Matrix6; 3]>,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        let [a, b, c] = inputs;
        // SAFETY: as above.
        let x = unsafe {
            [
                read::<6>(a.0, a.1, a.2)?,
                read(b.0, b.1, b.2)?,
                read(c.0, c.1, c.2)?,
            ]
        };
        let [a, b, c] = outputs;
        let out = [
            Out::<36>::new(a.0, a.1, a.2)?,
            Out::new(b.0, b.1, b.2)?,
            Out::new(c.0, c.1, c.2)?,
        ];
        let d = f(m, x)?;
        for (o, d) in out.into_iter().zip(&d) {
            // SAFETY: as above.
            unsafe { o.write_rows(d) };
        }
        Ok(())
    })
}
