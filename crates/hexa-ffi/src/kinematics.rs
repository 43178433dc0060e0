//! Kinematics (the paper's sections 4 and 5): ik, J⁻¹, strut rates, fk.

use hexa_core::kinematics::fk::{fk, FkOptions};
use hexa_core::kinematics::inverse::{ik, lengths_and_jacobian_inv, strut_velocities};
use hexa_core::{HexaError, Matrix6};

use crate::machine::{machine, HexaMachine};
use crate::{guard, read, read_optional, write_optional, Fail, HexaStatus, Out};

/// Strut lengths `l` (6, m) at the pose `q` (6: x, y, z in m, three angles in rad in the
/// machine's convention), eqs. 6–8, checked against the stroke
/// (`HEXA_ERR_STRUT_OUT_OF_RANGE`). Allocates nothing on success.
///
/// # Safety
/// `m` is a live handle; `q` and `l` point to their lengths in doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_ik(
    m: *const HexaMachine,
    q: *const f64,
    q_len: usize,
    l: *mut f64,
    l_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let q = unsafe { read::<6>("q", q, q_len) }?;
        let out = Out::<6>::new("l", l, l_len)?;
        let lengths = ik(m, &q)?;
        // SAFETY: as above.
        unsafe { out.write(&lengths) };
        Ok(())
    })
}

/// The inverse Jacobian J⁻¹ at `q` (36, row-major: `ldot = J⁻¹ qd`, eq. 19), as Python's
/// `Machine.jacobian_inv(q)` (no stroke check). Allocates nothing on success.
///
/// # Safety
/// `m` is a live handle; `q` and `j` point to their lengths in doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_jacobian_inv(
    m: *const HexaMachine,
    q: *const f64,
    q_len: usize,
    j: *mut f64,
    j_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let q = unsafe { read::<6>("q", q, q_len) }?;
        let out = Out::<36>::new("j", j, j_len)?;
        let (_, jinv) = lengths_and_jacobian_inv(m, &q)?;
        // nalgebra stores column-major: its transpose's storage is the row-major order.
        let t: Matrix6 = jinv.transpose();
        let flat = hexa_core::nalgebra::SVector::<f64, 36>::from_column_slice(t.as_slice());
        // SAFETY: as above.
        unsafe { out.write(&flat) };
        Ok(())
    })
}

/// Strut rates `ldot` (6, m/s) at the pose `q` and the pose rates `qd` (6: m/s and the
/// angle rates, rad/s), `ldot = J⁻¹ qd` (Python `Machine.strut_velocities`). Allocates
/// nothing on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_strut_velocities(
    m: *const HexaMachine,
    q: *const f64,
    q_len: usize,
    qd: *const f64,
    qd_len: usize,
    ldot: *mut f64,
    ldot_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let q = unsafe { read::<6>("q", q, q_len) }?;
        // SAFETY: as above.
        let qd = unsafe { read::<6>("qd", qd, qd_len) }?;
        let out = Out::<6>::new("ldot", ldot, ldot_len)?;
        let v = strut_velocities(m, &q, &qd)?;
        // SAFETY: as above.
        unsafe { out.write(&v) };
        Ok(())
    })
}

/// Forward kinematics: the pose `q` (6) whose strut lengths are `l` (6, m), by Newton's
/// method on the platform pose from `guess` (6; NULL with length 0 = the machine's home), as
/// Python's `Machine.fk(l, guess, tol, max_iter)` with its other arguments at their
/// defaults (the stroke checked first, the answer in home's assembly mode).
/// `tolerance` (m, on ‖l(q) − l‖₂) and `max_iterations`: 0 takes the core's default
/// (1e-10 m, 50); a negative or non-finite tolerance is `HEXA_ERR_INVALID_ARGUMENT`.
/// `*iterations` and `*residual` (each may be NULL) get the updates done and the last
/// residual, on `HEXA_OK` and on `HEXA_ERR_NOT_CONVERGED` (the cap reached,
/// or an answer in another assembly mode); `q` is written on `HEXA_OK` only. Allocates
/// nothing on success.
///
/// # Safety
/// `m` is a live handle; the arrays point to their lengths in doubles; `iterations` and
/// `residual` are NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_fk(
    m: *const HexaMachine,
    l: *const f64,
    l_len: usize,
    guess: *const f64,
    guess_len: usize,
    tolerance: f64,
    max_iterations: u32,
    q: *mut f64,
    q_len: usize,
    iterations: *mut u32,
    residual: *mut f64,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let m = unsafe { machine(m) }?;
        // SAFETY: as above.
        let lengths = unsafe { read::<6>("l", l, l_len) }?;
        // SAFETY: as above.
        let guess = unsafe { read_optional::<6>("guess", guess, guess_len) }?;
        let out = Out::<6>::new("q", q, q_len)?;
        let mut opts = FkOptions::default();
        // Only an exact 0 means the default: a negative tolerance (a sign typo) or NaN goes
        // to the core, which refuses it by name.
        if tolerance != 0.0 {
            opts.tol = tolerance;
        }
        if max_iterations != 0 {
            opts.max_iter = usize::try_from(max_iterations).unwrap_or(usize::MAX);
        }
        let r = fk(m, &lengths, guess.as_ref().unwrap_or(m.home()), &opts)?;
        let count = u32::try_from(r.iterations).unwrap_or(u32::MAX);
        // SAFETY: as above.
        unsafe {
            write_optional(iterations, count);
            write_optional(residual, r.residual);
        }
        if !r.converged {
            let core = HexaError::NotConverged {
                what: "forward kinematics",
                iterations: r.iterations,
                residual: r.residual,
            };
            return Err(if r.residual < opts.tol && !r.branch_ok {
                Fail::from(core).with_suffix(
                    " (the lengths are met in another assembly mode than home's: \
                     start from a guess nearer the answer)",
                )
            } else {
                Fail::from(core)
            });
        }
        // SAFETY: as above.
        unsafe { out.write(&r.q) };
        Ok(())
    })
}
