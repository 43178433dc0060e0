//! The machine handle: built from a machine file (TOML or JSON), from arrays, or by name;
//! read back; freed.

use core::ffi::c_char;

use hexa_core::io::machine_file::{
    error_field, BaseFile, JointsFile, MachineFile, PlatformFile, StrutsFile,
};
use hexa_core::math::rotation::EulerSequence;
use hexa_core::{HexaError, JointCode, Machine};

use crate::{
    c_str, copy_text, guard, read, read_optional, write_scalar, Fail, HexaStatus, Out, Res,
    HEXA_ERR_UTF8,
};

/// An immutable machine (opaque): geometry, joints, the angle convention of the poses, the
/// home pose and, optionally, the mass, actuator and friction tables.
#[derive(Debug)]
pub struct HexaMachine {
    pub(crate) inner: Machine,
}

/// The machine behind a handle.
///
/// # Safety
/// `m` is NULL or a live handle of this library.
pub(crate) unsafe fn machine<'a>(m: *const HexaMachine) -> Res<&'a Machine> {
    if m.is_null() {
        return Err(Fail::null("m"));
    }
    // SAFETY: non-null and, by the caller's contract, a live handle from Box::into_raw that
    // nobody mutates (machines are immutable).
    Ok(unsafe { &(*m).inner })
}

/// Hands a new machine to the caller through `out`.
///
/// # Safety
/// `out` is non-null and writable (checked by the caller of this function).
unsafe fn give(out: *mut *mut HexaMachine, m: Machine) {
    let handle = Box::into_raw(Box::new(HexaMachine { inner: m }));
    // SAFETY: the caller checked `out` non-null; the caller's contract makes it writable.
    unsafe { out.write(handle) };
}

fn check_out(out: *mut *mut HexaMachine) -> Res {
    if out.is_null() {
        Err(Fail::null("out"))
    } else {
        Ok(())
    }
}

/// A JSON machine file, read as the Python binding reads a dict: through the same schema,
/// the error naming the dotted field.
fn from_json(text: &str) -> Res<Machine> {
    let mut de = serde_json::Deserializer::from_str(text);
    let file: MachineFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let message = e.into_inner().to_string();
        HexaError::MachineFile {
            field: error_field(&path, &message),
            message,
        }
    })?;
    de.end().map_err(|e| HexaError::MachineFile {
        field: "<json>".to_owned(),
        message: e.to_string(),
    })?;
    Ok(file.to_machine()?)
}

/// Reads a machine file from `text` (`len` bytes, UTF-8, no NUL needed): JSON when its
/// first non-whitespace character is `{`, TOML otherwise (every key: docs/machine-file.md).
/// On success `*out` is the new machine, to be freed with `hexa_machine_free`.
/// Errors: `HEXA_ERR_UTF8`, `HEXA_ERR_MACHINE_FILE` (the message starts with the dotted
/// field, e.g. `platform.mass: must be > 0, got -1`).
///
/// # Safety
/// `text` points to `len` readable bytes; `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_from_str(
    text: *const c_char,
    len: usize,
    out: *mut *mut HexaMachine,
) -> HexaStatus {
    guard(|| {
        if text.is_null() {
            return Err(Fail::null("text"));
        }
        check_out(out)?;
        // SAFETY: non-null, and by the caller's contract `len` readable bytes.
        let bytes = unsafe { core::slice::from_raw_parts(text.cast::<u8>(), len) };
        let s = core::str::from_utf8(bytes)
            .map_err(|e| Fail::new(HEXA_ERR_UTF8, format_args!("text: not valid UTF-8 ({e})")))?;
        let m = if s.trim_start().starts_with('{') {
            from_json(s)?
        } else {
            Machine::from_toml_str(s)?
        };
        // SAFETY: `out` checked non-null above.
        unsafe { give(out, m) };
        Ok(())
    })
}

/// Six rows of three from 18 doubles.
fn rows(v: &hexa_core::nalgebra::SVector<f64, 18>) -> Vec<[f64; 3]> {
    v.as_slice()
        .chunks_exact(3)
        .map(|r| <[f64; 3]>::try_from(r).unwrap_or_default())
        .collect()
}

/// [`hexa_machine_from_arrays_ex`] without U-joint axes (so `"SS"` joints only), with
/// gravity `(0, 0, -9.81)` (Z up) and the derived home.
///
/// # Safety
/// As [`hexa_machine_from_arrays_ex`].
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_from_arrays(
    base: *const f64,
    base_len: usize,
    platform: *const f64,
    platform_len: usize,
    length_min: f64,
    length_max: f64,
    joints: *const c_char,
    orientation: *const c_char,
    out: *mut *mut HexaMachine,
) -> HexaStatus {
    // SAFETY: the caller's contract, passed on.
    unsafe {
        hexa_machine_from_arrays_ex(
            base,
            base_len,
            platform,
            platform_len,
            length_min,
            length_max,
            joints,
            orientation,
            core::ptr::null(),
            0,
            core::ptr::null(),
            0,
            core::ptr::null(),
            0,
            out,
        )
    }
}

/// A kinematics-only machine (no mass, actuator or friction tables) from its geometry, as
/// the machine file gives it (docs/machine-file.md), SI:
/// `base` the six base joints b_i in W, `platform` the six platform joints a_i in P (18
/// each: x, y, z of joint 1, then joint 2, ...), the stroke `[length_min, length_max]` (m),
/// `joints` `"SS"`, `"US"` or `"SU"` (NUL-terminated; NULL = `"SS"`), `orientation` the Euler
/// sequence of the pose angles spelled as scipy spells it (`"ZXZ"`, `"xyz"`, ...;
/// NULL = `"ZXZ"`, the paper's), `u_axes` the six U-joint axes (18; in W for `"US"`, in P for
/// `"SU"`; NULL with length 0 when the joints are `"SS"`), `gravity` (3, m/s² in W; NULL
/// with length 0 = `(0, 0, -9.81)`), `home` (6; NULL with length 0 = derived: the platform
/// against gravity at mid-stroke). Every check of a machine file applies; an error names
/// the field it would have in the file (`base.points`, `struts.u_axes`, ...).
///
/// # Safety
/// Each array pointer is NULL or points to its length in doubles; the strings are NULL or
/// NUL-terminated; `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_from_arrays_ex(
    base: *const f64,
    base_len: usize,
    platform: *const f64,
    platform_len: usize,
    length_min: f64,
    length_max: f64,
    joints: *const c_char,
    orientation: *const c_char,
    u_axes: *const f64,
    u_axes_len: usize,
    gravity: *const f64,
    gravity_len: usize,
    home: *const f64,
    home_len: usize,
    out: *mut *mut HexaMachine,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract (this function's # Safety).
        let base = unsafe { read::<18>("base", base, base_len) }?;
        // SAFETY: as above.
        let platform = unsafe { read::<18>("platform", platform, platform_len) }?;
        // SAFETY: as above.
        let u_axes = unsafe { read_optional::<18>("u_axes", u_axes, u_axes_len) }?;
        // SAFETY: as above.
        let gravity = unsafe { read_optional::<3>("gravity", gravity, gravity_len) }?;
        // SAFETY: as above.
        let home = unsafe { read_optional::<6>("home", home, home_len) }?;
        // SAFETY: as above.
        let joints = unsafe { c_str("joints", joints) }?.unwrap_or("SS");
        // SAFETY: as above.
        let orientation =
            unsafe { c_str("orientation", orientation) }?.unwrap_or(EulerSequence::ZXZ.as_str());
        check_out(out)?;
        let g = gravity.map_or([0.0, 0.0, -9.81], |g| [g.x, g.y, g.z]);
        let file = MachineFile {
            name: "arrays".to_owned(),
            units: None,
            orientation: orientation.to_owned(),
            gravity: g,
            home: home.map(|h| h.into()),
            platform: PlatformFile {
                points: rows(&platform),
                mass: None,
                com: None,
                inertia: None,
            },
            base: BaseFile {
                points: rows(&base),
            },
            struts: StrutsFile {
                joints: JointsFile::All(joints.to_owned()),
                u_axes: u_axes.map(|u| rows(&u)),
                length_min,
                length_max,
                part1: None,
                part2: None,
            },
            actuator: None,
            friction: None,
            limits: None,
        };
        let m = file.to_machine()?;
        // SAFETY: `out` checked non-null above.
        unsafe { give(out, m) };
        Ok(())
    })
}

/// The default machine, the paper's Ingersoll hexapod with its representative mass,
/// actuator and friction tables (Python `Machine.ingersoll(joints)`): `joints` `"SS"`,
/// `"US"` or `"SU"` (NULL = `"SS"`).
///
/// # Safety
/// `joints` is NULL or NUL-terminated; `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_ingersoll(
    joints: *const c_char,
    out: *mut *mut HexaMachine,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let code = unsafe { c_str("joints", joints) }?.unwrap_or("SS");
        check_out(out)?;
        let j = JointCode::parse(code).ok_or_else(|| {
            Fail::invalid(
                "joints",
                format_args!("expected \"SS\", \"US\" or \"SU\", got {code:?}"),
            )
        })?;
        // SAFETY: `out` checked non-null above.
        unsafe { give(out, Machine::ingersoll(j)) };
        Ok(())
    })
}

/// An example machine that ships with hexapod, by name (Python `Machine.example(name)`):
/// `"ingersoll"` or `"desk"`.
///
/// # Safety
/// `name` is NUL-terminated; `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_example(
    name: *const c_char,
    out: *mut *mut HexaMachine,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let name = unsafe { c_str("name", name) }?.ok_or_else(|| Fail::null("name"))?;
        check_out(out)?;
        let m = hexa_core::io::examples::example(name)?;
        // SAFETY: `out` checked non-null above.
        unsafe { give(out, m) };
        Ok(())
    })
}

/// Frees a machine; NULL is a no-op. Controllers made from it keep their own copy.
///
/// # Safety
/// `m` is NULL or a live handle of this library, not used again.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_free(m: *mut HexaMachine) {
    if !m.is_null() {
        // SAFETY: a live handle from Box::into_raw, given back once.
        drop(unsafe { Box::from_raw(m) });
    }
}

/// The home pose q (6: m, rad, in the machine's convention).
///
/// # Safety
/// `m` is a live handle; `q` points to `q_len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_home(
    m: *const HexaMachine,
    q: *mut f64,
    q_len: usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { machine(m) }?;
        let out = Out::<6>::new("q", q, q_len)?;
        // SAFETY: checked by Out::new, writable by the caller's contract.
        unsafe { out.write(m.home()) };
        Ok(())
    })
}

/// The stroke limits `[length_min, length_max]` of every strut, m.
///
/// # Safety
/// `m` is a live handle; `length_min` and `length_max` are writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_stroke(
    m: *const HexaMachine,
    length_min: *mut f64,
    length_max: *mut f64,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { machine(m) }?;
        if length_max.is_null() {
            return Err(Fail::null("length_max"));
        }
        let (lo, hi) = m.stroke();
        // SAFETY: the caller's contract.
        unsafe { write_scalar("length_min", length_min, lo) }?;
        // SAFETY: checked non-null; writable by the caller's contract.
        unsafe { length_max.write(hi) };
        Ok(())
    })
}

/// The machine's name, NUL-terminated into `buf` (`len` bytes); `*needed` (when not NULL)
/// gets its length without the NUL, also when `buf` is too small (`HEXA_ERR_BUFFER`; `buf`
/// NULL with `len` 0 asks for the length alone, and gets that code too).
///
/// # Safety
/// `m` is a live handle; `buf` points to `len` writable bytes; `needed` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_name(
    m: *const HexaMachine,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { machine(m) }?;
        // SAFETY: the caller's contract.
        unsafe { copy_text(m.name(), buf, len, needed) }
    })
}

/// The machine file of `m` (TOML, as Python's `Machine.to_toml_str()`), NUL-terminated
/// into `buf`; `*needed` as for [`hexa_machine_name`]: call it with `buf` NULL and `len` 0
/// to learn the size (`HEXA_ERR_BUFFER`), then with a buffer of `*needed + 1` bytes.
///
/// # Safety
/// As [`hexa_machine_name`].
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_to_toml(
    m: *const HexaMachine,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { machine(m) }?;
        let text = m.to_toml_string()?;
        // SAFETY: the caller's contract.
        unsafe { copy_text(&text, buf, len, needed) }
    })
}
