//! The field rules of a machine's tables: each value finite, positive where it must be, the
//! points spanning a plane, the inertia a rigid body's; and the warnings about values that
//! are valid but probably in the wrong unit. Nothing here needs kinematics: the checks that
//! do (home within the stroke, the architecture, home's assembly mode) are
//! `kinematics::assembly`'s.

use crate::error::{HexaError, Result};
use crate::math::types::{Matrix3, Vector3, N_STRUTS};
use crate::model::machine::{Friction, JointCode, LengthUnit, Machine, MassProperties, StrutPart};
use alloc::{borrow::ToOwned, format, string::String, vec::Vec};

pub(crate) fn field_err(field: impl Into<String>, message: impl Into<String>) -> HexaError {
    HexaError::MachineFile {
        field: field.into(),
        message: message.into(),
    }
}

/// Cap of the 3×3 symmetric eigenvalue iterations of the checks (they converge in a few
/// dozen sweeps; the cap only bounds a pathological input).
pub const EIGEN_ITERATIONS: usize = 300;

/// Smallest spread, m, of the attachment points of one body: six points within this of
/// one point or of one line leave the platform free to turn.
pub const MIN_POINT_SEPARATION: f64 = 1e-6;

/// The field rules of `m`, each table on its own (what needs kinematics is checked by
/// `kinematics::assembly`, after these).
pub(crate) fn check_fields(m: &Machine) -> Result<()> {
    finite3("gravity", &m.gravity)?;
    check_points("platform.points", &m.platform_points)?;
    check_points("base.points", &m.base_points)?;
    for (k, u) in m.u_axes.iter().enumerate() {
        finite3(&format!("struts.u_axes[{k}]"), u)?;
        if m.joints[k].has_universal() && (u.norm() - 1.0).abs() > 1e-9 {
            return Err(field_err(
                format!("struts.u_axes[{k}]"),
                format!("must be a unit vector (norm {})", u.norm()),
            ));
        }
    }
    positive("struts.length_min", m.length_min)?;
    finite("struts.length_max", m.length_max)?;
    if !(m.length_min < m.length_max) {
        return Err(field_err(
            "struts.length_max",
            format!(
                "must exceed struts.length_min ({} >= {})",
                m.length_min, m.length_max
            ),
        ));
    }
    if m.home_given {
        check_home(m)?;
    }
    if let Some(mp) = &m.mass {
        check_mass(mp)?;
    }
    if let Some(a) = &m.actuator {
        positive("actuator.screw_pitch", a.screw_pitch)?;
        positive("actuator.gear_ratio", a.gear_ratio)?;
        non_negative("actuator.screw_inertia", a.screw_inertia)?;
        non_negative("actuator.motor_inertia", a.motor_inertia)?;
        non_negative("actuator.screw_damping", a.screw_damping)?;
        non_negative("actuator.motor_damping", a.motor_damping)?;
        positive("actuator.torque_constant", a.torque_constant)?;
        non_negative("actuator.back_emf_constant", a.back_emf_constant)?;
        positive("actuator.resistance", a.resistance)?;
        positive("actuator.inductance", a.inductance)?;
        if let Some(v) = a.voltage_max {
            positive("actuator.voltage_max", v)?;
        }
        if let Some(i) = a.current_max {
            positive("actuator.current_max", i)?;
        }
    }
    if let Some(lim) = &m.limits {
        if let Some(c) = lim.spherical_cone {
            positive("limits.spherical_cone", c)?;
            if !(c <= core::f64::consts::PI) {
                return Err(field_err(
                    "limits.spherical_cone",
                    format!("must be at most pi, got {c}"),
                ));
            }
        }
        for (key, range) in [
            ("limits.u_base", lim.u_base),
            ("limits.u_platform", lim.u_platform),
        ] {
            for (k, [lo, hi]) in range.into_iter().flatten().enumerate() {
                let field = format!("{key}[{k}]");
                finite(&field, lo)?;
                finite(&field, hi)?;
                if !(lo < 0.0
                    && 0.0 < hi
                    && lo >= -core::f64::consts::PI
                    && hi <= core::f64::consts::PI)
                {
                    return Err(field_err(
                        field,
                        format!(
                            "must be [lo, hi] with -pi <= lo < 0 < hi <= pi (angles from home, \
                             which is inside the range), got [{lo}, {hi}]"
                        ),
                    ));
                }
            }
        }
        // A range no joint has is a mistake in the file (the wrong key, or the wrong
        // joint codes), not a harmless extra.
        for (key, given, code, end) in [
            ("limits.u_base", lim.u_base.is_some(), JointCode::US, "base"),
            (
                "limits.u_platform",
                lim.u_platform.is_some(),
                JointCode::SU,
                "platform",
            ),
        ] {
            if given && !m.joints.contains(&code) {
                return Err(field_err(
                    key,
                    format!(
                        "no strut has a U joint at the {end} (no \"{}\" in struts.joints); \
                         remove the key or change the joint codes",
                        code.as_str()
                    ),
                ));
            }
        }
        if let Some(c) = lim.cond_j1inv_max {
            finite("limits.cond_j1inv_max", c)?;
            if !(c > 1.0) {
                return Err(field_err(
                    "limits.cond_j1inv_max",
                    format!("must exceed 1, got {c}"),
                ));
            }
        }
    }
    if let Some(f) = &m.friction {
        non_negative("friction.coefficient", f.coefficient)?;
        positive("friction.ball_radius", f.ball_radius)?;
        positive("friction.slip_band", f.slip_band)?;
        positive("friction.tolerance", f.tolerance)?;
        if !(f.tolerance < 1.0) {
            return Err(field_err(
                "friction.tolerance",
                format!("must be < 1, got {}", f.tolerance),
            ));
        }
        if !(1..=Friction::MAX_ITERATIONS_LIMIT).contains(&f.max_iterations) {
            return Err(field_err(
                "friction.max_iterations",
                format!(
                    "must be 1 to {}, got {}",
                    Friction::MAX_ITERATIONS_LIMIT,
                    f.max_iterations
                ),
            ));
        }
    }
    Ok(())
}

/// A given home pose must be finite, its angles near their principal range (its strut
/// lengths are checked against the stroke by `kinematics::assembly`).
fn check_home(m: &Machine) -> Result<()> {
    for (k, &v) in m.home.iter().enumerate() {
        finite(&format!("home[{k}]"), v)?;
        let limit = crate::math::rotation::MAX_REFERENCE_ANGLE;
        if k >= 3 && !(v.abs() <= limit) {
            return Err(field_err(
                format!("home[{k}]"),
                format!("angle {v} rad is beyond ±{limit:e} rad: give it near its principal range"),
            ));
        }
    }
    Ok(())
}

fn check_mass(mp: &MassProperties) -> Result<()> {
    positive("platform.mass", mp.platform_mass)?;
    finite3("platform.com", &mp.platform_com)?;
    let i = &mp.platform_inertia;
    for r in 0..3 {
        for c in 0..3 {
            finite(&format!("platform.inertia[{r}][{c}]"), i[(r, c)])?;
        }
    }
    check_inertia("platform.inertia", i, true)?;
    check_part("struts.part1", &mp.part1, "com_from_platform_joint")?;
    check_part("struts.part2", &mp.part2, "com_from_base_joint")
}

/// A rigid body's inertia `i` (finite): symmetric, positive definite (`definite`; else
/// semi-definite, as a point mass's zero inertia is), its principal moments obeying the
/// triangle inequality `I1 + I2 >= I3`. `field` is named in the error.
pub(crate) fn check_inertia(field: &str, i: &Matrix3, definite: bool) -> Result<()> {
    let asym = (i - i.transpose()).abs().max();
    if asym > 1e-12 * i.abs().max() {
        return Err(field_err(
            field,
            format!("must be symmetric (largest asymmetry {asym:e})"),
        ));
    }
    // nalgebra's plain `symmetric_eigenvalues` iterates without a cap.
    let eig = nalgebra::SymmetricEigen::try_new(*i, f64::EPSILON, EIGEN_ITERATIONS)
        .ok_or_else(|| {
            field_err(
                field,
                format!("its eigenvalues did not converge in {EIGEN_ITERATIONS} iterations"),
            )
        })?
        .eigenvalues;
    let (lo, hi) = (eig.min(), eig.max());
    if definite && !(lo > 0.0) {
        return Err(field_err(
            field,
            format!("must be positive definite (smallest eigenvalue {lo:e})"),
        ));
    }
    if !definite && !(lo >= -1e-12 * hi.abs()) {
        return Err(field_err(
            field,
            format!("must be positive semi-definite (smallest eigenvalue {lo:e})"),
        ));
    }
    // A rigid body's principal moments obey the triangle inequality I1 + I2 >= I3.
    if eig.sum() < 2.0 * hi * (1.0 - 1e-12) {
        return Err(field_err(
            field,
            format!(
                "principal moments {:?} violate the triangle inequality of a rigid body",
                eig.as_slice()
            ),
        ));
    }
    Ok(())
}

/// Two struts joining the same base point to the same platform point are one strut twice:
/// `J1⁻¹` has two equal rows at every pose. Said in those words, before the architecture
/// check would say only "singular".
#[cfg_attr(not(feature = "std"), allow(dead_code))] // called by `assembly::finish` only
pub(crate) fn check_duplicate_struts(m: &Machine) -> Result<()> {
    let same = |a: &Vector3, b: &Vector3| (a - b).norm() < MIN_POINT_SEPARATION;
    for i in 0..N_STRUTS {
        for j in 0..i {
            if same(&m.base_points[i], &m.base_points[j])
                && same(&m.platform_points[i], &m.platform_points[j])
            {
                return Err(field_err(
                    format!("platform.points[{i}]"),
                    format!(
                        "struts {j} and {i} join the same base point (base.points[{j}] = \
                         base.points[{i}]) to the same platform point (platform.points[{j}] = \
                         platform.points[{i}]): one strut twice, so J1^-1 is singular at every \
                         pose; a 3-3 design pairs each base point with two different platform \
                         points"
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn finite(field: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(field_err(field, format!("not finite: {v}")))
    }
}

fn positive(field: &str, v: f64) -> Result<()> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(field_err(field, format!("must be > 0, got {v}")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(field_err(field, format!("must be >= 0, got {v}")))
    }
}

fn finite3(field: &str, v: &Vector3) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(field_err(
            field,
            format!("not finite: [{}, {}, {}]", v.x, v.y, v.z),
        ))
    }
}

/// Finite points that span a plane. Points may coincide — two struts on one joint, as in
/// 6-3, 3-6 and 3-3 designs — as long as the architecture check finds the design regular.
fn check_points(field: &str, pts: &[Vector3; 6]) -> Result<()> {
    for (i, p) in pts.iter().enumerate() {
        finite3(&format!("{field}[{i}]"), p)?;
    }
    let p0 = pts[0];
    let (far, reach) = pts
        .iter()
        .enumerate()
        .map(|(k, p)| (k, (p - p0).norm()))
        .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
    if reach < MIN_POINT_SEPARATION {
        return Err(field_err(
            format!("{field}[1]"),
            format!(
                "all six points coincide with {field}[0] (within {reach:e} m): a body needs \
                 at least three joints not on one line"
            ),
        ));
    }
    // Attachment points on one line leave the platform free to turn about it.
    let axis = (pts[far] - p0) / reach;
    let spread = pts
        .iter()
        .map(|p| (p - p0).cross(&axis).norm())
        .fold(0.0, f64::max);
    if spread < MIN_POINT_SEPARATION {
        return Err(field_err(field, "all six points are collinear"));
    }
    Ok(())
}

fn check_part(prefix: &str, p: &StrutPart, distance_key: &str) -> Result<()> {
    non_negative(&format!("{prefix}.mass"), p.mass)?;
    non_negative(&format!("{prefix}.{distance_key}"), p.com_distance)?;
    non_negative(&format!("{prefix}.inertia_axial"), p.inertia_axial)?;
    non_negative(&format!("{prefix}.inertia_normal"), p.inertia_normal)
}

/// `x` for a message: plainly, or in exponent form when it is very large or very small.
pub(crate) fn num(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A number of a valid machine that is probably not what its file meant: a machine the size
/// of a building or of a grain of sand (lengths in the wrong unit), gravity in mm/s², a
/// screw lead or a ball radius in mm written as metres. Said, not refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning {
    /// Dotted path of the field, as [`HexaError::MachineFile`] names it.
    pub field: String,
    /// What looks wrong, and what was probably meant.
    pub message: String,
}

impl core::fmt::Display for Warning {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

/// Above this size, m, a machine is probably written in mm (or inches) read as metres.
pub const SIZE_MAX: f64 = 50.0;

/// Below this size, m, a machine is probably written in metres read as mm (or inches).
pub const SIZE_MIN: f64 = 1e-3;

/// The [`Warning`]s of `m`: its size (the largest of the base's and the platform's extent and
/// the longest stroke) beyond [`SIZE_MIN`] .. [`SIZE_MAX`], gravity beyond 100 m/s², a screw
/// lead beyond 0.1 m per turn, a ball radius beyond a quarter of the machine's size.
pub fn warnings(m: &Machine) -> Vec<Warning> {
    let mut out = Vec::new();
    let extent = |p: &[Vector3; 6]| {
        let mut d: f64 = 0.0;
        for i in 0..N_STRUTS {
            for j in 0..i {
                d = d.max((p[i] - p[j]).norm());
            }
        }
        d
    };
    let sizes = [
        ("base.points", extent(&m.base_points)),
        ("platform.points", extent(&m.platform_points)),
        ("struts.length_max", m.length_max),
    ];
    let (field, size) = sizes
        .iter()
        .copied()
        .fold(("", 0.0), |a, b| if b.1 > a.1 { b } else { a });
    let unit = m.units.unwrap_or(LengthUnit::Metre);
    // The value as the file gives it, when the file is not in metres.
    let given = |x: f64| {
        if unit == LengthUnit::Metre {
            String::new()
        } else {
            format!(" ({} {} in the file)", num(unit.from_si(x)), unit.as_str())
        }
    };
    let plausible = |x: f64| (0.01..=SIZE_MAX).contains(&x);
    // What the largest length measures, in words.
    let what = match field {
        "base.points" => "the base is",
        "platform.points" => "the platform is",
        _ => "the longest strut is",
    };
    if size > SIZE_MAX {
        let mut hints = Vec::new();
        for (u, name, to_m) in [("mm", "mm", 1e-3), ("in", "inches", 0.0254)] {
            let s = unit.from_si(size) * to_m;
            if u != unit.as_str() && plausible(s) {
                hints.push(format!("in {name} (units = \"{u}\") that is {} m", num(s)));
            }
        }
        let hint = if hints.is_empty() {
            "check the file's lengths and its `units`".to_owned()
        } else {
            format!("if the file's lengths are {}", hints.join("; if "))
        };
        out.push(Warning {
            field: field.to_owned(),
            message: format!(
                "{what} {} m{}, a machine larger than {SIZE_MAX} m: {hint}",
                num(size),
                given(size)
            ),
        });
    }
    if size < SIZE_MIN {
        let hint = if unit == LengthUnit::Metre {
            "check the file's lengths".to_owned()
        } else {
            format!(
                "the file says units = \"{}\": if its lengths are in metres, remove the key",
                unit.as_str()
            )
        };
        out.push(Warning {
            field: field.to_owned(),
            message: format!(
                "{what} {} m{}, a machine smaller than {SIZE_MIN} m: {hint}",
                num(size),
                given(size)
            ),
        });
    }
    let g = m.gravity.norm();
    if g > 100.0 {
        out.push(Warning {
            field: "gravity".to_owned(),
            message: format!(
                "|gravity| = {} m/s^2 is {:.0} g: gravity is in m/s^2 whatever `units` says \
                 (9.81 on Earth)",
                num(g),
                g / 9.81
            ),
        });
    }
    if let Some(a) = &m.actuator {
        if a.screw_pitch > 0.1 {
            out.push(Warning {
                field: "actuator.screw_pitch".to_owned(),
                message: format!(
                    "a lead of {} m per turn{} is longer than any ballscrew's: in mm it \
                     would be {} m",
                    num(a.screw_pitch),
                    given(a.screw_pitch),
                    num(unit.from_si(a.screw_pitch) * 1e-3)
                ),
            });
        }
    }
    if let Some(f) = &m.friction {
        if f.ball_radius > 0.25 * size {
            out.push(Warning {
                field: "friction.ball_radius".to_owned(),
                message: format!(
                    "balls of {} m radius{} on a machine {} m across: in mm the radius \
                     would be {} m",
                    num(f.ball_radius),
                    given(f.ball_radius),
                    num(size),
                    num(unit.from_si(f.ball_radius) * 1e-3)
                ),
            });
        }
    }
    out
}
