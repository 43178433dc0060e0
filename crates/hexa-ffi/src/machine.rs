//! The machine handle: built from a machine file (TOML or JSON), from arrays, or by name;
//! read back; freed.

use core::ffi::c_char;

use hexa_core::io::machine_file::{
    error_field, BaseFile, JointsFile, MachineFile, Part1File, Part2File, PlatformFile, StrutsFile,
};
use hexa_core::math::rotation::EulerSequence;
use hexa_core::model::machine::{Actuator, Friction};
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

/// A kinematics-only machine (no mass, actuator or friction tables: add them with
/// [`hexa_machine_with_tables`]) from its geometry, as the machine file gives it (docs/machine-file.md), SI:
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

/// Mass properties of a machine (the machine file's `platform.mass|com|inertia`,
/// `[struts.part1]` and `[struts.part2]`, docs/machine-file.md), SI.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct HexaMass {
    /// Platform mass, kg.
    pub platform_mass: f64,
    /// Platform centre of mass in P, m.
    pub platform_com: [f64; 3],
    /// Platform inertia about its centre of mass in P, kg·m², row by row.
    pub platform_inertia: [f64; 9],
    /// Moving part of each strut: mass, kg.
    pub part1_mass: f64,
    /// Its centre of mass along the strut from the platform joint, m (`l1`).
    pub part1_com_from_platform_joint: f64,
    /// Its inertia about the strut axis through its centre of mass, kg·m².
    pub part1_inertia_axial: f64,
    /// Its inertia about an axis normal to the strut through its centre of mass, kg·m².
    pub part1_inertia_normal: f64,
    /// Stationary part of each strut: mass, kg.
    pub part2_mass: f64,
    /// Its centre of mass along the strut from the base joint, m (`l2`).
    pub part2_com_from_base_joint: f64,
    /// As `part1_inertia_axial`, kg·m².
    pub part2_inertia_axial: f64,
    /// As `part1_inertia_normal`, kg·m².
    pub part2_inertia_normal: f64,
}

/// The ballscrew and DC-motor drive of every strut (the machine file's `[actuator]`), SI.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct HexaActuator {
    /// Ballscrew lead, m/rev.
    pub screw_pitch: f64,
    /// Motor turns per screw turn.
    pub gear_ratio: f64,
    /// Screw inertia, kg·m².
    pub screw_inertia: f64,
    /// Motor inertia, kg·m².
    pub motor_inertia: f64,
    /// Screw viscous damping, N·m·s/rad.
    pub screw_damping: f64,
    /// Motor viscous damping, N·m·s/rad.
    pub motor_damping: f64,
    /// Torque constant, N·m/A.
    pub torque_constant: f64,
    /// Back-emf constant, V·s/rad.
    pub back_emf_constant: f64,
    /// Armature resistance, Ω.
    pub resistance: f64,
    /// Armature inductance, H.
    pub inductance: f64,
    /// The amplifier's voltage limit, V; 0 = unlimited (the file's key absent).
    pub voltage_max: f64,
    /// The amplifier's current limit, A; 0 = unlimited (the file's key absent).
    pub current_max: f64,
}

/// Coulomb friction in the spherical joints (the machine file's `[friction]`); the file's
/// defaults of the last three are `HEXA_FRICTION_SLIP_BAND`, `HEXA_FRICTION_TOLERANCE` and
/// `HEXA_FRICTION_MAX_ITERATIONS`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct HexaFriction {
    /// Coulomb coefficient (≥ 0).
    pub coefficient: f64,
    /// Ball radius, m.
    pub ball_radius: f64,
    /// Slip speed below which the torque fades to zero at zero slip, rad/s (> 0).
    pub slip_band: f64,
    /// Relative tolerance of the fixed point on the joint reactions.
    pub tolerance: f64,
    /// Iteration cap of that fixed point (1 to 1000).
    pub max_iterations: u32,
}

// Literals, which cbindgen can write into the header; the assertion keeps them the core's.
/// The machine file's default `friction.slip_band`, rad/s.
pub const HEXA_FRICTION_SLIP_BAND: f64 = 1e-3;
/// The machine file's default `friction.tolerance`.
pub const HEXA_FRICTION_TOLERANCE: f64 = 1e-10;
/// The machine file's default `friction.max_iterations`.
pub const HEXA_FRICTION_MAX_ITERATIONS: u32 = 50;
const _: () = assert!(
    HEXA_FRICTION_SLIP_BAND == Friction::SLIP_BAND
        && HEXA_FRICTION_TOLERANCE == Friction::TOLERANCE
        && HEXA_FRICTION_MAX_ITERATIONS == Friction::MAX_ITERATIONS
);

/// A new machine: `m` (from [`hexa_machine_from_arrays_ex`], say) with the tables that are
/// not NULL replacing its own: `mass` (needed by the dynamics), `actuator` (the drives, the
/// simulator, the controllers) and `friction` (the joint-friction model). `m` itself is
/// unchanged. Every check of a machine file applies, the error naming the field the value
/// has there (`platform.mass: must be > 0, got -1`, `actuator.resistance`, ...).
///
/// # Safety
/// `m` is a live handle; each table is NULL or valid for reads and aligned; `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn hexa_machine_with_tables(
    m: *const HexaMachine,
    mass: *const HexaMass,
    actuator: *const HexaActuator,
    friction: *const HexaFriction,
    out: *mut *mut HexaMachine,
) -> HexaStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let m = unsafe { machine(m) }?;
        check_out(out)?;
        let mut file = MachineFile::from_machine_si(m);
        // SAFETY: NULL or readable, by the caller's contract.
        if let Some(t) = unsafe { mass.as_ref() } {
            let i = &t.platform_inertia;
            file.platform.mass = Some(t.platform_mass);
            file.platform.com = Some(t.platform_com);
            file.platform.inertia =
                Some([[i[0], i[1], i[2]], [i[3], i[4], i[5]], [i[6], i[7], i[8]]]);
            file.struts.part1 = Some(Part1File {
                mass: t.part1_mass,
                com_from_platform_joint: t.part1_com_from_platform_joint,
                inertia_axial: t.part1_inertia_axial,
                inertia_normal: t.part1_inertia_normal,
            });
            file.struts.part2 = Some(Part2File {
                mass: t.part2_mass,
                com_from_base_joint: t.part2_com_from_base_joint,
                inertia_axial: t.part2_inertia_axial,
                inertia_normal: t.part2_inertia_normal,
            });
        }
        // SAFETY: as above.
        if let Some(a) = unsafe { actuator.as_ref() } {
            let limit = |x: f64| (x != 0.0).then_some(x);
            file.actuator = Some(Actuator {
                screw_pitch: a.screw_pitch,
                gear_ratio: a.gear_ratio,
                screw_inertia: a.screw_inertia,
                motor_inertia: a.motor_inertia,
                screw_damping: a.screw_damping,
                motor_damping: a.motor_damping,
                torque_constant: a.torque_constant,
                back_emf_constant: a.back_emf_constant,
                resistance: a.resistance,
                inductance: a.inductance,
                voltage_max: limit(a.voltage_max),
                current_max: limit(a.current_max),
            });
        }
        // SAFETY: as above.
        if let Some(f) = unsafe { friction.as_ref() } {
            file.friction = Some(Friction {
                coefficient: f.coefficient,
                ball_radius: f.ball_radius,
                slip_band: f.slip_band,
                tolerance: f.tolerance,
                max_iterations: f.max_iterations,
            });
        }
        // The file is SI whatever `m`'s unit (which the new machine keeps).
        let made = file.to_machine_si()?;
        // SAFETY: `out` checked non-null above.
        unsafe { give(out, made) };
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
