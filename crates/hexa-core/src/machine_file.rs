//! The machine file (TOML; SPEC §4): a serde schema, conversion to and from [`Machine`], and
//! validation of every field with an error naming the field's dotted path.

use serde::{Deserialize, Serialize};

use crate::error::{HexaError, Result};
use crate::machine::{Actuator, Friction, JointCode, Machine, StrutPart};
use crate::types::{Matrix3, Vector3, N_STRUTS};

/// The top level of a machine file. Unknown keys are rejected everywhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineFile {
    /// Free-form name.
    pub name: String,
    /// Gravity vector in W, m/s².
    pub gravity: [f64; 3],
    /// Platform geometry and mass properties.
    pub platform: PlatformFile,
    /// Base geometry.
    pub base: BaseFile,
    /// Struts: joints, stroke, parts.
    pub struts: StrutsFile,
    /// Actuator parameters.
    pub actuator: Actuator,
    /// Friction parameters.
    pub friction: Friction,
}

/// `[platform]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformFile {
    /// Six `ᴾa_i`, m, in P.
    pub points: Vec<[f64; 3]>,
    /// kg.
    pub mass: f64,
    /// COM in P, m.
    pub com: [f64; 3],
    /// Inertia about the COM in P, kg·m², row by row.
    pub inertia: [[f64; 3]; 3],
}

/// `[base]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFile {
    /// Six `b_i`, m, in W.
    pub points: Vec<[f64; 3]>,
}

/// Joint codes: one for all struts, or one per strut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum JointsFile {
    /// `joints = "SS"`.
    All(String),
    /// `joints = ["US", "US", "SS", …]`.
    Each(Vec<String>),
}

/// `[struts]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrutsFile {
    /// Joint codes.
    pub joints: JointsFile,
    /// Six U-joint axes (W for `US`, P for `SU`); required when a U joint is used. Rows of
    /// `SS` struts are not used, but kept as given (zeros when hexapod writes them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_axes: Option<Vec<[f64; 3]>>,
    /// Lower stroke limit, m.
    pub length_min: f64,
    /// Upper stroke limit, m.
    pub length_max: f64,
    /// Moving part.
    pub part1: Part1File,
    /// Stationary part.
    pub part2: Part2File,
}

/// `[struts.part1]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part1File {
    /// kg.
    pub mass: f64,
    /// `l1`, m.
    pub com_from_platform_joint: f64,
    /// kg·m².
    pub inertia_axial: f64,
    /// kg·m².
    pub inertia_normal: f64,
}

/// `[struts.part2]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part2File {
    /// kg.
    pub mass: f64,
    /// `l2`, m.
    pub com_from_base_joint: f64,
    /// kg·m².
    pub inertia_axial: f64,
    /// kg·m².
    pub inertia_normal: f64,
}

/// The dotted field that a serde error at `path` is about. A missing key is reported at the
/// key itself (`friction.coefficient`), not at the table that lacks it; an error about the
/// tree as a whole at `<root>`. Shared by the TOML reader and the dict reader of the Python
/// binding, so that both name the same field.
pub fn error_field(path: &str, message: &str) -> String {
    let path = if path == "." { "" } else { path };
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|rest| rest.split('`').next());
    match (path, missing) {
        ("", None) => "<root>".to_owned(),
        ("", Some(key)) => key.to_owned(),
        (p, Some(key)) => format!("{p}.{key}"),
        (p, None) => p.to_owned(),
    }
}

fn field_err(field: impl Into<String>, message: impl Into<String>) -> HexaError {
    HexaError::MachineFile {
        field: field.into(),
        message: message.into(),
    }
}

fn six_points(field: &str, pts: &[[f64; 3]]) -> Result<[Vector3; 6]> {
    if pts.len() != N_STRUTS {
        return Err(field_err(
            field,
            format!("expected 6 points, got {}", pts.len()),
        ));
    }
    Ok(core::array::from_fn(|i| Vector3::from(pts[i])))
}

/// An axis read from a file is normalised unless it is already unit to rounding, so that a
/// machine written and read back is bit-for-bit the same.
fn unit_axis(v: Vector3) -> Vector3 {
    let n = v.norm();
    if (n - 1.0).abs() <= 4.0 * f64::EPSILON {
        v
    } else {
        v / n
    }
}

impl MachineFile {
    /// Parses a TOML document. A syntax error is reported at `<toml>` with toml's message
    /// (line and column); a missing key, an unknown key or a value of the wrong type is
    /// reported at its dotted path, e.g. `platform.mass` or `struts.part1`.
    pub fn from_toml_str(s: &str) -> Result<Self> {
        let de = toml::Deserializer::parse(s)
            .map_err(|e| field_err("<toml>", e.to_string().trim_end().to_owned()))?;
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let message = inner.message();
            let line = inner
                .span()
                .map(|r| {
                    let before = &s.as_bytes()[..r.start.min(s.len())];
                    format!(
                        " (line {})",
                        before.iter().filter(|&&b| b == b'\n').count() + 1
                    )
                })
                .unwrap_or_default();
            field_err(error_field(&path, message), format!("{message}{line}"))
        })
    }

    /// Writes the file as TOML. Floats are written in shortest round-trip form.
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| field_err("<toml>", e.to_string()))
    }

    /// Builds and validates the machine the file describes.
    pub fn to_machine(&self) -> Result<Machine> {
        let platform_points = six_points("platform.points", &self.platform.points)?;
        let base_points = six_points("base.points", &self.base.points)?;
        let joints: [JointCode; N_STRUTS] = match &self.struts.joints {
            JointsFile::All(code) => {
                [JointCode::parse(code).ok_or_else(|| {
                    field_err(
                        "struts.joints",
                        format!("unknown joint code {code:?}, expected \"US\", \"SU\" or \"SS\""),
                    )
                })?; N_STRUTS]
            }
            JointsFile::Each(codes) => {
                if codes.len() != N_STRUTS {
                    return Err(field_err(
                        "struts.joints",
                        format!(
                            "expected one code or a list of 6, got a list of {}",
                            codes.len()
                        ),
                    ));
                }
                let mut out = [JointCode::SS; N_STRUTS];
                for (i, code) in codes.iter().enumerate() {
                    out[i] = JointCode::parse(code).ok_or_else(|| {
                        field_err(
                            format!("struts.joints[{i}]"),
                            format!(
                                "unknown joint code {code:?}, expected \"US\", \"SU\" or \"SS\""
                            ),
                        )
                    })?;
                }
                out
            }
        };
        let any_u = joints.iter().any(|j| j.has_universal());
        let u_axes = match (&self.struts.u_axes, any_u) {
            (None, true) => {
                return Err(field_err(
                    "struts.u_axes",
                    "required: a strut has a universal joint",
                ))
            }
            (None, false) => [Vector3::zeros(); N_STRUTS],
            (Some(axes), _) => {
                let raw = six_points("struts.u_axes", axes)?;
                let mut out = [Vector3::zeros(); N_STRUTS];
                for i in 0..N_STRUTS {
                    if !raw[i].iter().all(|x| x.is_finite()) {
                        return Err(field_err(
                            format!("struts.u_axes[{i}]"),
                            format!("not finite: {:?}", axes[i]),
                        ));
                    }
                    if joints[i].has_universal() {
                        if !(raw[i].norm() > 1e-9) {
                            return Err(field_err(
                                format!("struts.u_axes[{i}]"),
                                format!("cannot be normalised (norm {:e})", raw[i].norm()),
                            ));
                        }
                        out[i] = unit_axis(raw[i]);
                    } else {
                        // Unused by an S-S strut, but kept so that the file round-trips.
                        out[i] = raw[i];
                    }
                }
                out
            }
        };
        let m = Machine {
            name: self.name.clone(),
            gravity: Vector3::from(self.gravity),
            platform_points,
            base_points,
            platform_mass: self.platform.mass,
            platform_com: Vector3::from(self.platform.com),
            platform_inertia: Matrix3::from_fn(|r, c| self.platform.inertia[r][c]),
            joints,
            u_axes,
            length_min: self.struts.length_min,
            length_max: self.struts.length_max,
            part1: StrutPart {
                mass: self.struts.part1.mass,
                com_distance: self.struts.part1.com_from_platform_joint,
                inertia_axial: self.struts.part1.inertia_axial,
                inertia_normal: self.struts.part1.inertia_normal,
            },
            part2: StrutPart {
                mass: self.struts.part2.mass,
                com_distance: self.struts.part2.com_from_base_joint,
                inertia_axial: self.struts.part2.inertia_axial,
                inertia_normal: self.struts.part2.inertia_normal,
            },
            actuator: self.actuator,
            friction: self.friction,
        };
        validate(&m)?;
        Ok(m)
    }

    /// The file describing `m`.
    pub fn from_machine(m: &Machine) -> Self {
        let pts = |p: &[Vector3; 6]| p.iter().map(|v| [v.x, v.y, v.z]).collect::<Vec<_>>();
        let first = m.joints[0];
        let joints = if m.joints.iter().all(|&j| j == first) {
            JointsFile::All(first.as_str().to_owned())
        } else {
            JointsFile::Each(m.joints.iter().map(|j| j.as_str().to_owned()).collect())
        };
        let u_axes = (m.joints.iter().any(|j| j.has_universal())
            || m.u_axes.iter().any(|u| *u != Vector3::zeros()))
        .then(|| pts(&m.u_axes));
        let i = &m.platform_inertia;
        MachineFile {
            name: m.name.clone(),
            gravity: [m.gravity.x, m.gravity.y, m.gravity.z],
            platform: PlatformFile {
                points: pts(&m.platform_points),
                mass: m.platform_mass,
                com: [m.platform_com.x, m.platform_com.y, m.platform_com.z],
                inertia: [
                    [i[(0, 0)], i[(0, 1)], i[(0, 2)]],
                    [i[(1, 0)], i[(1, 1)], i[(1, 2)]],
                    [i[(2, 0)], i[(2, 1)], i[(2, 2)]],
                ],
            },
            base: BaseFile {
                points: pts(&m.base_points),
            },
            struts: StrutsFile {
                joints,
                u_axes,
                length_min: m.length_min,
                length_max: m.length_max,
                part1: Part1File {
                    mass: m.part1.mass,
                    com_from_platform_joint: m.part1.com_distance,
                    inertia_axial: m.part1.inertia_axial,
                    inertia_normal: m.part1.inertia_normal,
                },
                part2: Part2File {
                    mass: m.part2.mass,
                    com_from_base_joint: m.part2.com_distance,
                    inertia_axial: m.part2.inertia_axial,
                    inertia_normal: m.part2.inertia_normal,
                },
            },
            actuator: m.actuator,
            friction: m.friction,
        }
    }
}

impl Machine {
    /// Reads and validates a machine from TOML text.
    pub fn from_toml_str(s: &str) -> Result<Self> {
        MachineFile::from_toml_str(s)?.to_machine()
    }

    /// Writes the machine as TOML text; reading it back gives an identical machine.
    pub fn to_toml_string(&self) -> Result<String> {
        MachineFile::from_machine(self).to_toml_string()
    }
}

/// Smallest distance, m, between two attachment points on the same body.
pub const MIN_POINT_SEPARATION: f64 = 1e-6;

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

fn check_points(field: &str, pts: &[Vector3; 6]) -> Result<()> {
    for (i, p) in pts.iter().enumerate() {
        finite3(&format!("{field}[{i}]"), p)?;
    }
    for i in 0..N_STRUTS {
        for j in 0..i {
            let d = (pts[i] - pts[j]).norm();
            if d < MIN_POINT_SEPARATION {
                return Err(field_err(
                    format!("{field}[{i}]"),
                    format!("coincides with {field}[{j}] (distance {d:e} m)"),
                ));
            }
        }
    }
    // Six collinear attachment points leave the platform free to turn about their line.
    let (p0, p1) = (pts[0], pts[1]);
    let axis = (p1 - p0).normalize();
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

/// Validates every field of `m` (see [`Machine::validate`]).
pub(crate) fn validate(m: &Machine) -> Result<()> {
    finite3("gravity", &m.gravity)?;
    check_points("platform.points", &m.platform_points)?;
    check_points("base.points", &m.base_points)?;
    positive("platform.mass", m.platform_mass)?;
    finite3("platform.com", &m.platform_com)?;
    let i = &m.platform_inertia;
    for r in 0..3 {
        for c in 0..3 {
            finite(&format!("platform.inertia[{r}][{c}]"), i[(r, c)])?;
        }
    }
    let asym = (i - i.transpose()).abs().max();
    if asym > 1e-12 * i.abs().max() {
        return Err(field_err(
            "platform.inertia",
            format!("must be symmetric (largest asymmetry {asym:e})"),
        ));
    }
    let eig = i.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !(lo > 0.0) {
        return Err(field_err(
            "platform.inertia",
            format!("must be positive definite (smallest eigenvalue {lo:e})"),
        ));
    }
    // A rigid body's principal moments obey the triangle inequality I1 + I2 >= I3.
    if eig.sum() < 2.0 * hi * (1.0 - 1e-12) {
        return Err(field_err(
            "platform.inertia",
            format!(
                "principal moments {:?} violate the triangle inequality of a rigid body",
                eig.as_slice()
            ),
        ));
    }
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
    check_part("struts.part1", &m.part1, "com_from_platform_joint")?;
    check_part("struts.part2", &m.part2, "com_from_base_joint")?;
    let a = &m.actuator;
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
    non_negative("friction.coefficient", m.friction.coefficient)?;
    positive("friction.ball_radius", m.friction.ball_radius)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ingersoll_toml(j: JointCode) -> String {
        Machine::ingersoll(j).to_toml_string().unwrap()
    }

    #[test]
    fn round_trip_is_exact_for_every_joint_code() {
        for j in [JointCode::SS, JointCode::US, JointCode::SU] {
            let m = Machine::ingersoll(j);
            let text = m.to_toml_string().unwrap();
            let back = Machine::from_toml_str(&text).unwrap();
            assert_eq!(m, back, "{text}");
            assert_eq!(text, back.to_toml_string().unwrap());
        }
    }

    #[test]
    fn u_axes_of_ss_struts_are_kept() {
        let mut f = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        f.struts.u_axes = Some(vec![[0.0, 0.0, 2.0]; 6]);
        let text = f.to_toml_string().unwrap();
        let m = Machine::from_toml_str(&text).unwrap();
        assert_eq!(m.to_toml_string().unwrap(), text);
    }

    #[test]
    fn mixed_joint_list_round_trips() {
        let mut f = MachineFile::from_machine(&Machine::ingersoll(JointCode::US));
        f.struts.joints = JointsFile::Each(
            ["US", "SS", "SU", "SS", "US", "SU"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
        );
        let m = f.to_machine().unwrap();
        assert_eq!(m.joints()[2], JointCode::SU);
        assert_eq!(
            Machine::from_toml_str(&m.to_toml_string().unwrap()).unwrap(),
            m
        );
    }

    fn expect_field(text: &str, field: &str) {
        match Machine::from_toml_str(text) {
            Err(HexaError::MachineFile { field: f, message }) => {
                assert!(f == field, "expected field {field}, got {f}: {message}")
            }
            other => panic!("expected a MachineFile error for {field}, got {other:?}"),
        }
    }

    #[test]
    fn bad_fields_are_named() {
        let good = ingersoll_toml(JointCode::SS);
        expect_field(
            &good.replace("mass = 300.0", "mass = -300.0"),
            "platform.mass",
        );
        expect_field(
            &good.replace("joints = \"SS\"", "joints = \"XS\""),
            "struts.joints",
        );
        expect_field(
            &good.replace("length_min = 2.5", "length_min = 5.0"),
            "struts.length_max",
        );
        expect_field(
            &good.replace("[friction]", "[friction]\nbogus = 1"),
            "friction.bogus",
        );
        expect_field(
            &good.replace("mass = 300.0", "mass = \"heavy\""),
            "platform.mass",
        );
        expect_field(
            &good.replace("coefficient = 0.1\n", ""),
            "friction.coefficient",
        );
        expect_field(
            &good.replace("com_from_base_joint = 0.7", "com_from_base_joint = -0.7"),
            "struts.part2.com_from_base_joint",
        );
        expect_field(
            &good.replace("resistance = 1.0", "resistance = nan"),
            "actuator.resistance",
        );
        expect_field(
            &good.replace("[0.1125, 0.1949, -0.228]", "[0.225, 0.0, -0.228]"),
            "platform.points[1]",
        );
        expect_field(
            &good.replace("inertia_normal = 5.0", "inertia_normal = -5.0"),
            "struts.part2.inertia_normal",
        );
        let us = ingersoll_toml(JointCode::US);
        let missing_axes = us
            .lines()
            .filter(|l| !l.starts_with("u_axes"))
            .collect::<Vec<_>>()
            .join("\n");
        expect_field(&missing_axes, "struts.u_axes");
    }

    #[test]
    fn non_positive_definite_inertia_is_rejected() {
        let mut f = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        f.platform.inertia = [[20.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 10.0]];
        assert!(
            matches!(f.to_machine(), Err(HexaError::MachineFile { field, .. }) if field == "platform.inertia")
        );
        f.platform.inertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 10.0]];
        assert!(f.to_machine().is_err(), "triangle inequality");
    }
}
