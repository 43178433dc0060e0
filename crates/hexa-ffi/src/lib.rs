//! The C ABI of hexa-core: `libhexa_ffi` (a static and a dynamic library) and its header
//! `include/hexa.h`. The user's manual is docs/c-api.md; this crate converts and maps
//! errors, and computes nothing.
//!
//! # The contract of every function
//!
//! - It returns a [`HexaStatus`] (except the `*_free` functions and
//!   [`hexa_last_error_message`]) and never unwinds into the caller: its body runs under
//!   `catch_unwind`, and a panic is [`HEXA_ERR_PANIC`] with the panic's message as the last
//!   error (a library built with `panic = "abort"`, the `rt` profile, aborts instead).
//! - Every array is a pointer and a length (in elements). A null pointer is
//!   [`HEXA_ERR_NULL_POINTER`], a length other than the one documented is
//!   [`HEXA_ERR_LENGTH`]; both are checked, outputs included, before anything is computed.
//!   A non-null pointer must point to that many readable (inputs) or writable (outputs)
//!   `double`s, aligned as C aligns them; inputs and outputs may overlap, since every input
//!   is copied before any output is written.
//! - Outputs are written only on [`HEXA_OK`], unless a function documents otherwise.
//! - On failure the calling thread's last error message is set, in a buffer of the thread's
//!   own (a core error is formatted straight into it, allocating nothing; a NULL pointer or
//!   a wrong length formats its message on the heap first); [`hexa_last_error_message`]
//!   copies it. A successful call leaves it as it was.
//! - A handle (`HexaMachine *`, `HexaController *`) must come from this library's
//!   constructor and not have been freed. A machine is immutable: any number of threads may
//!   use one at once. A controller has state: one thread at a time.

use core::ffi::c_char;
use core::fmt::Display;
use core::panic::AssertUnwindSafe;
use std::cell::RefCell;
use std::ffi::CStr;

use hexa_core::nalgebra::SVector;
use hexa_core::{HexaError, JointModel};

mod control;
mod dynamics;
mod kinematics;
mod machine;
mod sim;

pub use control::*;
pub use dynamics::*;
pub use kinematics::*;
pub use machine::*;
pub use sim::*;

/// What a call returns: [`HEXA_OK`] or one of the `HEXA_ERR_*` codes.
pub type HexaStatus = i32;

/// Success.
pub const HEXA_OK: HexaStatus = 0;
/// An input value is NaN or infinite (the core's `NonFinite`).
pub const HEXA_ERR_NON_FINITE: HexaStatus = 1;
/// A strut length is outside the machine's stroke (`StrutOutOfRange`).
pub const HEXA_ERR_STRUT_OUT_OF_RANGE: HexaStatus = 2;
/// A strut has (near) zero length (`DegenerateStrut`).
pub const HEXA_ERR_DEGENERATE_STRUT: HexaStatus = 3;
/// A matrix to invert is singular, or an angle convention at its singular set (`Singular`).
pub const HEXA_ERR_SINGULAR: HexaStatus = 4;
/// A strut lies along its universal joint's fixed axis (`UJointSingular`).
pub const HEXA_ERR_U_JOINT_SINGULAR: HexaStatus = 5;
/// An iteration stopped at its cap (`NotConverged`; forward kinematics that did not converge).
pub const HEXA_ERR_NOT_CONVERGED: HexaStatus = 6;
/// A result overflowed although every input was finite (`NonFiniteResult`).
pub const HEXA_ERR_NON_FINITE_RESULT: HexaStatus = 7;
/// An argument is out of its range (`InvalidArgument`): a tolerance, a period, an enum value.
pub const HEXA_ERR_INVALID_ARGUMENT: HexaStatus = 8;
/// The machine lacks a table the call needs (`MissingTable`).
pub const HEXA_ERR_MISSING_TABLE: HexaStatus = 9;
/// A computation was asked to stop (`Interrupted`; no call of this ABI is interruptible yet).
pub const HEXA_ERR_INTERRUPTED: HexaStatus = 10;
/// A machine description is invalid (`MachineFile`); the message names the field.
pub const HEXA_ERR_MACHINE_FILE: HexaStatus = 11;
/// A required pointer argument is NULL.
pub const HEXA_ERR_NULL_POINTER: HexaStatus = 100;
/// An array's length is not the one the function takes.
pub const HEXA_ERR_LENGTH: HexaStatus = 101;
/// A string argument is not valid UTF-8.
pub const HEXA_ERR_UTF8: HexaStatus = 102;
/// An output buffer is too small for the text (the message says how many bytes it needs).
pub const HEXA_ERR_BUFFER: HexaStatus = 103;
/// The library panicked (a bug): the message is the panic's.
pub const HEXA_ERR_PANIC: HexaStatus = 104;
/// A kind of core error newer than this header (none in this version).
pub const HEXA_ERR_UNKNOWN: HexaStatus = 199;

/// The joint model of a dynamics call (`hexa_core::JointModel`).
pub type HexaJointModel = i32;
/// Frictionless joints (the paper's sections 7 to 9).
pub const HEXA_JOINTS_FRICTIONLESS: HexaJointModel = 0;
/// Coulomb friction in the spherical joints (section 10; needs the machine's `[friction]`).
pub const HEXA_JOINTS_COULOMB: HexaJointModel = 1;

/// A failure on its way to the caller: the status code and what its message says.
#[derive(Debug)]
pub(crate) struct Fail {
    code: HexaStatus,
    detail: Detail,
}

/// A failure's message before it is written: a core error is kept as the error itself and
/// formatted straight into the thread's message buffer, so that the failures a servo loop
/// can meet with valid arguments (no convergence, a singular pose, a strut out of its
/// stroke) allocate nothing.
#[derive(Debug)]
enum Detail {
    /// A core error, and more said after its message.
    Core(HexaError, &'static str),
    /// A message of this library's own (a NULL pointer, a wrong length, a bad string).
    Text(String),
}

impl Display for Detail {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Detail::Core(e, more) => write!(f, "{e}{more}"),
            Detail::Text(t) => f.write_str(t),
        }
    }
}

impl Fail {
    pub(crate) fn new(code: HexaStatus, message: impl Display) -> Self {
        Fail {
            code,
            detail: Detail::Text(message.to_string()),
        }
    }

    /// The same failure with more said after its message.
    pub(crate) fn with_suffix(self, more: &'static str) -> Self {
        let detail = match self.detail {
            Detail::Core(e, _) => Detail::Core(e, more),
            Detail::Text(mut t) => {
                t.push_str(more);
                Detail::Text(t)
            }
        };
        Fail { detail, ..self }
    }

    pub(crate) fn null(argument: &str) -> Self {
        Fail::new(
            HEXA_ERR_NULL_POINTER,
            format_args!("{argument}: NULL pointer"),
        )
    }

    pub(crate) fn invalid(argument: &str, message: impl Display) -> Self {
        Fail::new(
            HEXA_ERR_INVALID_ARGUMENT,
            format_args!("{argument}: {message}"),
        )
    }
}

/// The status code of a core error: one per kind.
pub(crate) fn code_of(e: &HexaError) -> HexaStatus {
    match e {
        HexaError::NonFinite { .. } => HEXA_ERR_NON_FINITE,
        HexaError::StrutOutOfRange { .. } => HEXA_ERR_STRUT_OUT_OF_RANGE,
        HexaError::DegenerateStrut { .. } => HEXA_ERR_DEGENERATE_STRUT,
        HexaError::Singular { .. } => HEXA_ERR_SINGULAR,
        HexaError::UJointSingular { .. } => HEXA_ERR_U_JOINT_SINGULAR,
        HexaError::NotConverged { .. } => HEXA_ERR_NOT_CONVERGED,
        HexaError::NonFiniteResult { .. } => HEXA_ERR_NON_FINITE_RESULT,
        HexaError::InvalidArgument { .. } => HEXA_ERR_INVALID_ARGUMENT,
        HexaError::MissingTable { .. } => HEXA_ERR_MISSING_TABLE,
        HexaError::Interrupted => HEXA_ERR_INTERRUPTED,
        HexaError::MachineFile { .. } => HEXA_ERR_MACHINE_FILE,
        _ => HEXA_ERR_UNKNOWN,
    }
}

impl From<HexaError> for Fail {
    fn from(e: HexaError) -> Self {
        Fail {
            code: code_of(&e),
            detail: Detail::Core(e, ""),
        }
    }
}

pub(crate) type Res<T = ()> = Result<T, Fail>;

/// Bytes a stored message keeps (longer ones are cut at a character boundary; no message of
/// this library comes near it).
const MESSAGE_CAPACITY: usize = 1024;

/// A thread's last error message, in a buffer of its own: storing one never allocates.
struct Message {
    bytes: [u8; MESSAGE_CAPACITY],
    len: usize,
}

impl Message {
    fn as_str(&self) -> &str {
        // Only whole characters are ever written (see `write_str`).
        self.bytes
            .get(..self.len)
            .and_then(|b| core::str::from_utf8(b).ok())
            .unwrap_or("")
    }
}

impl core::fmt::Write for Message {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let mut n = s.len().min(MESSAGE_CAPACITY - self.len);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        if let (Some(to), Some(from)) = (
            self.bytes.get_mut(self.len..self.len + n),
            s.as_bytes().get(..n),
        ) {
            to.copy_from_slice(from);
            self.len += n;
        }
        Ok(())
    }
}

thread_local! {
    /// The message of the calling thread's last failed call; empty when none has failed.
    static LAST_ERROR: RefCell<Message> = const {
        RefCell::new(Message { bytes: [0; MESSAGE_CAPACITY], len: 0 })
    };
}

fn set_last_error(message: &dyn Display) {
    // Neither can fail in practice (no call re-enters; a thread being torn down calls
    // nothing of ours), and neither may panic if it did: the message is then lost.
    let _ = LAST_ERROR.try_with(|e| {
        if let Ok(mut e) = e.try_borrow_mut() {
            e.len = 0;
            let _ = core::fmt::Write::write_fmt(&mut *e, format_args!("{message}"));
        }
    });
}

/// The text of a panic's payload (`panic!` gives a `&str` or a `String`).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let what = if let Some(s) = payload.downcast_ref::<&str>() {
        s
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.as_str()
    } else {
        "(a payload that is not a string)"
    };
    format!("internal error (a panic in libhexa_ffi; please report it): {what}")
}

/// Runs a function's body: its status, its failure's message stored, a panic caught.
pub(crate) fn guard(body: impl FnOnce() -> Res) -> HexaStatus {
    match std::panic::catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => HEXA_OK,
        Ok(Err(fail)) => {
            set_last_error(&fail.detail);
            fail.code
        }
        Err(payload) => {
            set_last_error(&panic_message(payload.as_ref()));
            HEXA_ERR_PANIC
        }
    }
}

/// Copies `N` doubles from the caller's array `p` of `len` elements.
///
/// # Safety
/// `p` is NULL or points to `len` readable, aligned doubles.
pub(crate) unsafe fn read<const N: usize>(
    argument: &str,
    p: *const f64,
    len: usize,
) -> Res<SVector<f64, N>> {
    if p.is_null() {
        return Err(Fail::null(argument));
    }
    check_len(argument, len, N)?;
    // SAFETY: `p` is non-null and, by the caller's contract, points to `len` (== N)
    // readable, aligned doubles; the slice lives only for the copy.
    let s = unsafe { core::slice::from_raw_parts(p, N) };
    Ok(SVector::<f64, N>::from_iterator(s.iter().copied()))
}

/// [`read`] of an optional array: NULL with length 0 is `None`.
///
/// # Safety
/// As [`read`].
pub(crate) unsafe fn read_optional<const N: usize>(
    argument: &str,
    p: *const f64,
    len: usize,
) -> Res<Option<SVector<f64, N>>> {
    if p.is_null() && len == 0 {
        return Ok(None);
    }
    // SAFETY: the caller's contract, passed on.
    unsafe { read::<N>(argument, p, len) }.map(Some)
}

/// Six numbers given as one for all six (length 1) or six (length 6), as the Python API
/// takes gains.
///
/// # Safety
/// As [`read`].
pub(crate) unsafe fn read_one_or_six(
    argument: &str,
    p: *const f64,
    len: usize,
) -> Res<SVector<f64, 6>> {
    if p.is_null() {
        return Err(Fail::null(argument));
    }
    if len == 1 {
        // SAFETY: `p` is non-null and points to one readable, aligned double.
        let x = unsafe { p.read() };
        return Ok(SVector::<f64, 6>::from_element(x));
    }
    if len != 6 {
        return Err(Fail::new(
            HEXA_ERR_LENGTH,
            format_args!("{argument}_len: expected 1 (the same for all six) or 6, got {len}"),
        ));
    }
    // SAFETY: the caller's contract, passed on.
    unsafe { read::<6>(argument, p, len) }
}

pub(crate) fn check_len(argument: &str, len: usize, expected: usize) -> Res {
    if len == expected {
        Ok(())
    } else {
        Err(Fail::new(
            HEXA_ERR_LENGTH,
            format_args!("{argument}_len: expected {expected}, got {len}"),
        ))
    }
}

/// An output array of `N` doubles, checked before anything is computed.
#[derive(Debug)]
pub(crate) struct Out<const N: usize>(*mut f64);

impl<const N: usize> Out<N> {
    /// Checks the caller's output array `p` of `len` elements.
    pub(crate) fn new(argument: &str, p: *mut f64, len: usize) -> Res<Self> {
        if p.is_null() {
            return Err(Fail::null(argument));
        }
        check_len(argument, len, N)?;
        Ok(Out(p))
    }

    /// Writes `v`.
    ///
    /// # Safety
    /// The pointer given to [`Out::new`] points to `N` writable, aligned doubles.
    pub(crate) unsafe fn write(self, v: &SVector<f64, N>) {
        for (k, &x) in v.iter().enumerate() {
            // SAFETY: `k < N` and the pointer, non-null, points to N writable doubles.
            unsafe { self.0.add(k).write(x) };
        }
    }

    /// Writes the `R × C` matrix `m` row by row (C's order, as numpy's), `R C = N`.
    ///
    /// # Safety
    /// As [`Out::write`].
    pub(crate) unsafe fn write_rows<const R: usize, const C: usize>(
        self,
        m: &hexa_core::nalgebra::SMatrix<f64, R, C>,
    ) {
        const { assert!(R * C == N, "an output's length is its matrix's") };
        // nalgebra stores columns: the transpose's storage is the rows.
        for (k, &x) in m.transpose().iter().enumerate() {
            // SAFETY: `k < R C = N` and the pointer, non-null, points to N writable doubles.
            unsafe { self.0.add(k).write(x) };
        }
    }
}

/// Writes `x` to an output the caller may pass as NULL (not wanted).
///
/// # Safety
/// `p` is NULL or points to a writable, aligned `T`.
pub(crate) unsafe fn write_optional<T>(p: *mut T, x: T) {
    if !p.is_null() {
        // SAFETY: non-null, and by the caller's contract writable and aligned.
        unsafe { p.write(x) };
    }
}

/// Writes `x` to a required scalar output (checked non-null by the caller).
///
/// # Safety
/// `p` is NULL or points to a writable, aligned `T`.
pub(crate) unsafe fn write_scalar<T>(argument: &str, p: *mut T, x: T) -> Res {
    if p.is_null() {
        return Err(Fail::null(argument));
    }
    // SAFETY: non-null, and by the caller's contract writable and aligned.
    unsafe { p.write(x) };
    Ok(())
}

/// A NUL-terminated string argument; NULL gives `None`.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string that lives for `'a`.
pub(crate) unsafe fn c_str<'a>(argument: &str, p: *const c_char) -> Res<Option<&'a str>> {
    if p.is_null() {
        return Ok(None);
    }
    // SAFETY: non-null and, by the caller's contract, NUL-terminated and alive for 'a.
    let s = unsafe { CStr::from_ptr(p) };
    s.to_str().map(Some).map_err(|e| {
        Fail::new(
            HEXA_ERR_UTF8,
            format_args!("{argument}: not valid UTF-8 ({e})"),
        )
    })
}

/// The joint model given as [`HexaJointModel`].
pub(crate) fn joint_model(joints: HexaJointModel) -> Res<JointModel> {
    match joints {
        HEXA_JOINTS_FRICTIONLESS => Ok(JointModel::Frictionless),
        HEXA_JOINTS_COULOMB => Ok(JointModel::Coulomb),
        other => Err(Fail::invalid(
            "joints",
            format_args!(
                "expected HEXA_JOINTS_FRICTIONLESS (0) or HEXA_JOINTS_COULOMB (1), got {other}"
            ),
        )),
    }
}

/// Copies `text` NUL-terminated into the caller's buffer `buf` of `len` bytes when it fits
/// (`needed`, when not NULL, gets its length without the NUL either way); otherwise
/// [`HEXA_ERR_BUFFER`] (`buf` NULL with `len` 0: a query of the length).
///
/// # Safety
/// `buf` is NULL or points to `len` writable bytes; `needed` is NULL or writable.
pub(crate) unsafe fn copy_text(
    text: &str,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> Res {
    // SAFETY: the caller's contract on `needed`.
    unsafe { write_optional(needed, text.len()) };
    if buf.is_null() && len != 0 {
        return Err(Fail::null("buf"));
    }
    if len <= text.len() {
        return Err(Fail::new(
            HEXA_ERR_BUFFER,
            format_args!(
                "buf: the text needs {} bytes with its NUL, the buffer has {len}",
                text.len() + 1
            ),
        ));
    }
    // SAFETY: `buf` is non-null with `len` > text.len() writable bytes: the text and its
    // NUL fit, and the text (a Rust string) does not overlap the caller's buffer.
    unsafe {
        core::ptr::copy_nonoverlapping(text.as_ptr(), buf.cast::<u8>(), text.len());
        buf.add(text.len()).write(0);
    }
    Ok(())
}

/// Copies the calling thread's last error message into `buf` (`len` bytes), NUL-terminated
/// and truncated to fit (at a UTF-8 character boundary); returns the message's full length
/// in bytes without the NUL, 0 when no call of this thread has failed. `buf` may be NULL
/// (or `len` 0) to ask for the length alone. A successful call does not clear the message.
///
/// # Safety
/// `buf` is NULL or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn hexa_last_error_message(buf: *mut c_char, len: usize) -> usize {
    LAST_ERROR
        .try_with(|e| {
            let Ok(e) = e.try_borrow() else { return 0 };
            let e = e.as_str();
            if !buf.is_null() && len > 0 {
                let mut n = e.len().min(len - 1);
                while !e.is_char_boundary(n) {
                    n -= 1;
                }
                // SAFETY: `buf` is non-null with `len` > n writable bytes, and the message
                // is this library's own buffer, not the caller's.
                unsafe {
                    core::ptr::copy_nonoverlapping(e.as_ptr(), buf.cast::<u8>(), n);
                    buf.add(n).write(0);
                }
            }
            e.len()
        })
        .unwrap_or(0)
}

/// Test builds only (cargo feature `test-panic`): panics inside the guard, so that a test
/// sees [`HEXA_ERR_PANIC`] and the message `"injected by hexa_test_panic"`.
#[cfg(feature = "test-panic")]
#[no_mangle]
#[allow(clippy::panic)]
pub extern "C" fn hexa_test_panic() -> HexaStatus {
    guard(|| panic!("injected by hexa_test_panic"))
}

/// Test builds only (cargo feature `test-panic`): the core's `Interrupted`, which no call of
/// this ABI can otherwise return, so that a test sees its code.
#[cfg(feature = "test-panic")]
#[no_mangle]
pub extern "C" fn hexa_test_interrupted() -> HexaStatus {
    guard(|| Err(HexaError::Interrupted.into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kind of core error has its own code, and none is a code of this crate's own.
    #[test]
    fn each_core_error_kind_has_its_own_code() {
        let errors = [
            HexaError::NonFinite {
                argument: "q",
                index: 0,
                value: f64::NAN,
            },
            HexaError::StrutOutOfRange {
                strut: 0,
                length: 1.0,
                min: 2.0,
                max: 3.0,
            },
            HexaError::DegenerateStrut {
                strut: 0,
                length: 0.0,
                threshold: 1e-9,
            },
            HexaError::Singular {
                what: "x",
                measure: 0.0,
                threshold: 1.0,
            },
            HexaError::UJointSingular {
                strut: 0,
                measure: 0.0,
                threshold: 1.0,
            },
            HexaError::NotConverged {
                what: "x",
                iterations: 1,
                residual: 1.0,
            },
            HexaError::NonFiniteResult { what: "x" },
            HexaError::InvalidArgument {
                argument: "x",
                message: String::new(),
            },
            HexaError::MissingTable {
                table: "x",
                method: "y",
            },
            HexaError::Interrupted,
            HexaError::MachineFile {
                field: "x".into(),
                message: String::new(),
            },
        ];
        let codes: Vec<HexaStatus> = errors.iter().map(code_of).collect();
        assert_eq!(codes, (1..=11).collect::<Vec<_>>());
    }
}
