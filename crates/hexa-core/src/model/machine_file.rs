//! The machine file (TOML; every key in docs/machine-file.md): a serde schema, conversion to and from [`Machine`], and
//! validation of every field with an error naming the field's dotted path.

use serde::{Deserialize, Serialize};

use crate::error::{HexaError, Result};
use crate::machine::{
    Actuator, Friction, HomeMode, JointCode, LengthUnit, Limits, Machine, MassProperties, StrutPart,
};
use crate::rotation::EulerSequence;
use crate::types::{Matrix3, Pose6, Vector3, N_STRUTS};

/// The top level of a machine file. Unknown keys are rejected everywhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineFile {
    /// Free-form name.
    pub name: String,
    /// The unit of every length of the file (`"m"`, `"mm"` or `"in"`; metres when absent):
    /// see [`LengthUnit`]. The machine itself is SI.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<LengthUnit>,
    /// The Euler sequence of `q[3..6]`, spelled as scipy's `Rotation.from_euler` spells it
    /// (uppercase intrinsic, lowercase extrinsic); `"ZXZ"` when absent.
    #[serde(
        default = "default_orientation",
        deserialize_with = "orientation_or_default"
    )]
    pub orientation: String,
    /// Gravity vector in W, m/s².
    #[serde(deserialize_with = "exact::array")]
    pub gravity: [f64; 3],
    /// Home pose `q` (m, rad, in the machine's convention); derived when absent.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact::optional_array"
    )]
    pub home: Option<[f64; 6]>,
    /// Platform geometry and mass properties.
    #[serde(deserialize_with = "table::required")]
    pub platform: PlatformFile,
    /// Base geometry.
    #[serde(deserialize_with = "table::required")]
    pub base: BaseFile,
    /// Struts: joints, stroke, parts.
    #[serde(deserialize_with = "table::required")]
    pub struts: StrutsFile,
    /// Actuator parameters (needed by the drive dynamics only).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "table::optional"
    )]
    pub actuator: Option<Actuator>,
    /// Friction parameters (needed by the joint-friction model only).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "table::optional"
    )]
    pub friction: Option<Friction>,
    /// Joint limits of the workspace (optional).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "table::optional"
    )]
    pub limits: Option<Limits>,
}

fn default_orientation() -> String {
    EulerSequence::ZXZ.as_str().to_owned()
}

/// `orientation = null` in a dict means absent, as for every other optional key.
fn orientation_or_default<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> core::result::Result<String, D::Error> {
    Ok(Option::<String>::deserialize(d)?.unwrap_or_else(default_orientation))
}

/// Tables read only as tables (maps): serde alone also builds a struct from a list of its
/// fields in order, so that `limits = [0.5]` would set the spherical cone and
/// `friction = [0.1, 0.02]` the coefficient and the ball radius, silently.
mod table {
    use core::fmt;
    use core::marker::PhantomData;

    use serde::de::value::MapAccessDeserializer;
    use serde::de::{MapAccess, Visitor};
    use serde::{Deserialize, Deserializer};

    struct Table<T>(PhantomData<T>);

    impl<'de, T: Deserialize<'de>> Visitor<'de> for Table<T> {
        type Value = T;

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a table")
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
            T::deserialize(MapAccessDeserializer::new(map))
        }
    }

    pub(super) fn required<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
        d: D,
    ) -> Result<T, D::Error> {
        d.deserialize_map(Table(PhantomData))
    }

    struct OptionalTable<T>(PhantomData<T>);

    impl<'de, T: Deserialize<'de>> Visitor<'de> for OptionalTable<T> {
        type Value = Option<T>;

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a table")
        }

        fn visit_none<E: serde::de::Error>(self) -> Result<Option<T>, E> {
            Ok(None)
        }

        fn visit_unit<E: serde::de::Error>(self) -> Result<Option<T>, E> {
            Ok(None)
        }

        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Option<T>, D::Error> {
            required(d).map(Some)
        }
    }

    /// An optional table; `null` in a dict means absent, as for every other optional key.
    pub(super) fn optional<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        d.deserialize_option(OptionalTable(PhantomData))
    }
}

/// Fixed-length arrays read as lists whose length is checked: the TOML reader would
/// otherwise drop the extra numbers of `gravity = [0, -9.81, 0, 1]` without a word.
mod exact {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer};

    fn fixed<E: Error, const N: usize>(v: Vec<f64>, what: &str) -> Result<[f64; N], E> {
        let n = v.len();
        v.try_into()
            .map_err(|_| E::custom(format!("expected {N} numbers{what}, got {n}")))
    }

    pub(super) fn array<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<[f64; N], D::Error> {
        fixed(Vec::<f64>::deserialize(d)?, "")
    }

    pub(super) fn optional_array<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[f64; N]>, D::Error> {
        Option::<Vec<f64>>::deserialize(d)?
            .map(|v| fixed(v, ""))
            .transpose()
    }

    fn fixed_rows<E: Error>(rows: Vec<Vec<f64>>) -> Result<Vec<[f64; 3]>, E> {
        rows.into_iter()
            .enumerate()
            .map(|(i, r)| fixed(r, &format!(" in row [{i}]")))
            .collect()
    }

    pub(super) fn rows<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 3]>, D::Error> {
        fixed_rows(Vec::<Vec<f64>>::deserialize(d)?)
    }

    pub(super) fn optional_rows<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<Vec<[f64; 3]>>, D::Error> {
        Option::<Vec<Vec<f64>>>::deserialize(d)?
            .map(fixed_rows)
            .transpose()
    }

    pub(super) fn optional_matrix<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<[[f64; 3]; 3]>, D::Error> {
        match Option::<Vec<Vec<f64>>>::deserialize(d)? {
            None => Ok(None),
            Some(rows) => {
                let n = rows.len();
                let rows = fixed_rows(rows)?;
                let m: [[f64; 3]; 3] = rows
                    .try_into()
                    .map_err(|_| D::Error::custom(format!("expected 3 rows, got {n}")))?;
                Ok(Some(m))
            }
        }
    }
}

/// `[platform]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformFile {
    /// Six `ᴾa_i`, m, in P.
    #[serde(deserialize_with = "exact::rows")]
    pub points: Vec<[f64; 3]>,
    /// kg (a mass property: all of them or none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// COM in P, m.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact::optional_array"
    )]
    pub com: Option<[f64; 3]>,
    /// Inertia about the COM in P, kg·m², row by row.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact::optional_matrix"
    )]
    pub inertia: Option<[[f64; 3]; 3]>,
}

/// `[base]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFile {
    /// Six `b_i`, m, in W.
    #[serde(deserialize_with = "exact::rows")]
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
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact::optional_rows"
    )]
    pub u_axes: Option<Vec<[f64; 3]>>,
    /// Lower stroke limit, m.
    pub length_min: f64,
    /// Upper stroke limit, m.
    pub length_max: f64,
    /// Moving part (a mass property: all of them or none).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "table::optional"
    )]
    pub part1: Option<Part1File>,
    /// Stationary part.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "table::optional"
    )]
    pub part2: Option<Part2File>,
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

    /// The same file with `f` applied to every length (every key whose SI unit is the metre,
    /// and the screw lead): the one list of the file's lengths, used both ways by `units`.
    fn map_lengths(&self, f: impl Fn(f64) -> f64) -> MachineFile {
        let mut out = self.clone();
        let rows = |v: &mut Vec<[f64; 3]>| v.iter_mut().flatten().for_each(|x| *x = f(*x));
        rows(&mut out.platform.points);
        rows(&mut out.base.points);
        if let Some(h) = out.home.as_mut() {
            h[..3].iter_mut().for_each(|x| *x = f(*x));
        }
        if let Some(c) = out.platform.com.as_mut() {
            c.iter_mut().for_each(|x| *x = f(*x));
        }
        out.struts.length_min = f(out.struts.length_min);
        out.struts.length_max = f(out.struts.length_max);
        if let Some(p) = out.struts.part1.as_mut() {
            p.com_from_platform_joint = f(p.com_from_platform_joint);
        }
        if let Some(p) = out.struts.part2.as_mut() {
            p.com_from_base_joint = f(p.com_from_base_joint);
        }
        if let Some(a) = out.actuator.as_mut() {
            a.screw_pitch = f(a.screw_pitch);
        }
        if let Some(fr) = out.friction.as_mut() {
            fr.ball_radius = f(fr.ball_radius);
        }
        out
    }

    /// Builds and validates the machine the file describes (its lengths converted from the
    /// file's `units` to metres).
    pub fn to_machine(&self) -> Result<Machine> {
        match self.units {
            Some(u) if u != LengthUnit::Metre => self.map_lengths(|x| u.to_si(x)).build(),
            _ => self.build(),
        }
    }

    /// [`MachineFile::to_machine`] of a file whose lengths are already in metres.
    fn build(&self) -> Result<Machine> {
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
        let orientation = EulerSequence::parse(&self.orientation).ok_or_else(|| {
            field_err(
                "orientation",
                format!(
                    "unknown Euler sequence {:?}: expected three of the letters X, Y, Z, all \
                     uppercase (intrinsic, rotating axes, e.g. \"ZXZ\") or all lowercase \
                     (extrinsic, fixed axes, e.g. \"xyz\"), with no letter twice in a row",
                    self.orientation
                ),
            )
        })?;
        let mass = self.mass_properties()?;
        let m = Machine {
            name: self.name.clone(),
            orientation,
            gravity: Vector3::from(self.gravity),
            home: self.home.map(Pose6::from).unwrap_or_else(Pose6::zeros),
            home_given: self.home.is_some(),
            platform_points,
            base_points,
            joints,
            u_axes,
            length_min: self.struts.length_min,
            length_max: self.struts.length_max,
            mass,
            actuator: self.actuator,
            friction: self.friction,
            limits: self.limits,
            units: self.units,
            home_mode: HomeMode::default(),
        };
        finish(m)
    }

    /// The mass properties: all five entries or none of them.
    fn mass_properties(&self) -> Result<Option<MassProperties>> {
        let (p, s) = (&self.platform, &self.struts);
        let present = [
            ("platform.mass", p.mass.is_some()),
            ("platform.com", p.com.is_some()),
            ("platform.inertia", p.inertia.is_some()),
            ("struts.part1", s.part1.is_some()),
            ("struts.part2", s.part2.is_some()),
        ];
        match (p.mass, p.com, p.inertia, &s.part1, &s.part2) {
            (Some(mass), Some(com), Some(inertia), Some(p1), Some(p2)) => {
                Ok(Some(MassProperties {
                    platform_mass: mass,
                    platform_com: Vector3::from(com),
                    platform_inertia: Matrix3::from_fn(|r, c| inertia[r][c]),
                    part1: StrutPart {
                        mass: p1.mass,
                        com_distance: p1.com_from_platform_joint,
                        inertia_axial: p1.inertia_axial,
                        inertia_normal: p1.inertia_normal,
                    },
                    part2: StrutPart {
                        mass: p2.mass,
                        com_distance: p2.com_from_base_joint,
                        inertia_axial: p2.inertia_axial,
                        inertia_normal: p2.inertia_normal,
                    },
                }))
            }
            (None, None, None, None, None) => Ok(None),
            _ => {
                let (missing, _) = present
                    .iter()
                    .find(|(_, here)| !here)
                    .copied()
                    .unwrap_or_default();
                let given: Vec<&str> = present
                    .iter()
                    .filter(|(_, h)| *h)
                    .map(|(n, _)| *n)
                    .collect();
                Err(field_err(
                    missing,
                    format!(
                        "missing: the mass properties platform.mass, platform.com, \
                         platform.inertia, [struts.part1] and [struts.part2] are given all \
                         together (for dynamics) or not at all (kinematics only); this file \
                         gives {}",
                        given.join(", ")
                    ),
                ))
            }
        }
    }

    /// The file describing `m`, its lengths in `m`'s file unit.
    pub fn from_machine(m: &Machine) -> Self {
        Self::from_machine_in(m, m.units)
    }

    /// The file describing `m` with its lengths in `units` (`None`: metres, and no `units`
    /// key).
    pub fn from_machine_in(m: &Machine, units: Option<LengthUnit>) -> Self {
        let mut si = Self::from_machine_si(m);
        si.units = units;
        match units {
            Some(u) if u != LengthUnit::Metre => si.map_lengths(|y| u.from_si(y)),
            _ => si,
        }
    }

    /// The file describing `m` with every length in metres, whatever `m`'s file unit (its
    /// `units` is still `m`'s): the tables as the SI machine holds them.
    pub fn from_machine_si(m: &Machine) -> Self {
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
        let mp = m.mass.as_ref();
        let inertia = |i: &Matrix3| {
            [
                [i[(0, 0)], i[(0, 1)], i[(0, 2)]],
                [i[(1, 0)], i[(1, 1)], i[(1, 2)]],
                [i[(2, 0)], i[(2, 1)], i[(2, 2)]],
            ]
        };
        MachineFile {
            name: m.name.clone(),
            units: m.units,
            orientation: m.orientation.as_str().to_owned(),
            gravity: [m.gravity.x, m.gravity.y, m.gravity.z],
            home: m.home_given.then(|| {
                let h = &m.home;
                [h[0], h[1], h[2], h[3], h[4], h[5]]
            }),
            platform: PlatformFile {
                points: pts(&m.platform_points),
                mass: mp.map(|p| p.platform_mass),
                com: mp.map(|p| {
                    let c = &p.platform_com;
                    [c.x, c.y, c.z]
                }),
                inertia: mp.map(|p| inertia(&p.platform_inertia)),
            },
            base: BaseFile {
                points: pts(&m.base_points),
            },
            struts: StrutsFile {
                joints,
                u_axes,
                length_min: m.length_min,
                length_max: m.length_max,
                part1: mp.map(|p| Part1File {
                    mass: p.part1.mass,
                    com_from_platform_joint: p.part1.com_distance,
                    inertia_axial: p.part1.inertia_axial,
                    inertia_normal: p.part1.inertia_normal,
                }),
                part2: mp.map(|p| Part2File {
                    mass: p.part2.mass,
                    com_from_base_joint: p.part2.com_distance,
                    inertia_axial: p.part2.inertia_axial,
                    inertia_normal: p.part2.inertia_normal,
                }),
            },
            actuator: m.actuator,
            friction: m.friction,
            limits: m.limits,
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

/// Cap of the 3×3 symmetric eigenvalue iterations of the checks (they converge in a few
/// dozen sweeps; the cap only bounds a pathological input).
pub const EIGEN_ITERATIONS: usize = 300;

/// Smallest spread, m, of the attachment points of one body: six points within this of
/// one point or of one line leave the platform free to turn.
pub const MIN_POINT_SEPARATION: f64 = 1e-6;

/// Validates `m` and completes it: the derived home (when the file gives none), the checks
/// of what is derived from the fields (home, its strut lengths and the conditioning of
/// `J1⁻¹` there must be finite: a stroke of 1e20 m loads otherwise, with home 5e19 m away
/// and J1⁻¹ singular in double precision), the architecture, and home's assembly mode.
pub(crate) fn finish(mut m: Machine) -> Result<Machine> {
    validate(&m)?;
    if !m.home_given {
        m.home = m.derived_home();
    }
    check_derived(&m)?;
    check_duplicate_struts(&m)?;
    check_architecture(&m)?;
    check_home_regular(&m)?;
    m.home_mode = home_mode(&m)?;
    Ok(m)
}

/// The field a derived quantity is charged to: `home` when the file gives it, otherwise the
/// stroke, whose mid-point places the derived home.
fn derived_field(m: &Machine) -> &'static str {
    if m.home_given {
        "home"
    } else {
        "struts.length_max"
    }
}

/// Home's assembly mode (forward kinematics' `AssemblyMode`), for [`Machine`]'s
/// constructors: the base joints' best-fit plane
/// (the normal is the eigenvector of their scatter's smallest eigenvalue), turned to face
/// the platform at home, and the sign of `det J1⁻¹` there.
pub(crate) fn home_mode(m: &Machine) -> Result<HomeMode> {
    let mean = |p: &[Vector3; 6]| p.iter().sum::<Vector3>() / 6.0;
    let base_centroid = mean(&m.base_points);
    let platform_centroid = mean(&m.platform_points);
    let scatter = m
        .base_points
        .iter()
        .map(|b| (b - base_centroid) * (b - base_centroid).transpose())
        .sum::<Matrix3>();
    let eig = nalgebra::SymmetricEigen::try_new(scatter, f64::EPSILON, EIGEN_ITERATIONS)
        .ok_or_else(|| {
            field_err(
                "base.points",
                format!("the plane of the base joints did not converge in {EIGEN_ITERATIONS} iterations"),
            )
        })?;
    let k = eig.eigenvalues.imin();
    let mut normal: Vector3 = eig.eigenvectors.column(k).into_owned();
    let x = Vector3::new(m.home[0], m.home[1], m.home[2]);
    let rot = m
        .orientation
        .rotation(&Vector3::new(m.home[3], m.home[4], m.home[5]));
    let offset = (x + rot * platform_centroid - base_centroid).dot(&normal);
    let size = m
        .base_points
        .iter()
        .map(|b| (b - base_centroid).norm())
        .fold(m.length_max, f64::max);
    if offset.abs() <= 1e-9 * size {
        normal = Vector3::zeros();
    } else if offset < 0.0 {
        normal = -normal;
    }
    let (_, j1inv) = crate::kinematics::lengths_and_j1inv_at(m, &x, &rot)?;
    Ok(HomeMode {
        base_normal: normal,
        base_centroid,
        platform_centroid,
        det_sign: crate::linalg::sign(crate::linalg::determinant6(&j1inv)),
    })
}

/// How the checks of what is derived name it: the field charged, the stroke, and home as
/// given or derived, for the messages.
struct Derived {
    field: &'static str,
    stroke: String,
    what: &'static str,
    given: &'static str,
    home: String,
}

impl Derived {
    fn of(m: &Machine) -> Self {
        let (what, given) = if m.home_given {
            ("home", "")
        } else {
            (
                "the home derived from it",
                " (mean strut length at mid-stroke)",
            )
        };
        Derived {
            field: derived_field(m),
            stroke: format!(
                "the stroke [{}, {}] m",
                num(m.length_min),
                num(m.length_max)
            ),
            what,
            given,
            home: show(&m.home),
        }
    }

    fn err(&self, problem: &str) -> HexaError {
        let Derived {
            stroke,
            what,
            given,
            home,
            ..
        } = self;
        field_err(
            self.field,
            format!(
                "{problem} at {what} {home}{given} with {stroke}: are the lengths in metres? \
                 (see the key `units`)"
            ),
        )
    }
}

/// Home and its strut lengths must be finite.
fn check_derived(m: &Machine) -> Result<()> {
    let d = Derived::of(m);
    if let Some(k) = m.home.iter().position(|x| !x.is_finite()) {
        return Err(d.err(&format!("not finite ([{k}] = {})", m.home[k])));
    }
    let l = crate::kinematics::Pose::new(m, &m.home)
        .map(|p| p.l)
        .map_err(|e| d.err(&e.to_string()))?;
    if let Some(k) = l.iter().position(|x| !x.is_finite()) {
        return Err(d.err(&format!("strut {k}'s length is not finite ({})", l[k])));
    }
    Ok(())
}

/// `J1⁻¹` must be regular at home, where forward kinematics starts (after the architecture
/// check, which says why when it is singular everywhere).
fn check_home_regular(m: &Machine) -> Result<()> {
    let d = Derived::of(m);
    let j1inv = crate::kinematics::Pose::new(m, &m.home)
        .map(|p| p.j1inv)
        .map_err(|e| d.err(&e.to_string()))?;
    let sv = crate::linalg::singular_values6(&j1inv, "singular values of J1^-1")
        .map_err(|e| d.err(&e.to_string()))?;
    let (lo, hi) = (sv.min(), sv.max());
    if !(lo > 0.0 && hi.is_finite() && (hi / lo).is_finite()) {
        return Err(d.err(&format!(
            "J1^-1 is singular (cond(J1^-1) = {:e}), so no pose can be held there and forward \
             kinematics, which starts from home, cannot start,",
            hi / lo
        )));
    }
    Ok(())
}

/// `x` for a message: plainly, or in exponent form when it is very large or very small.
fn num(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn show(q: &Pose6) -> String {
    format!(
        "[{:.6e}, {:.6e}, {:.6e}, {:.6}, {:.6}, {:.6}]",
        q[0], q[1], q[2], q[3], q[4], q[5]
    )
}

/// Two struts joining the same base point to the same platform point are one strut twice:
/// `J1⁻¹` has two equal rows at every pose. Said in those words, before the architecture
/// check would say only "singular".
fn check_duplicate_struts(m: &Machine) -> Result<()> {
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

/// Below this ratio of the smallest to the largest singular value of `J1⁻¹` at every trial
/// pose, a design is refused as architecturally singular.
pub const ARCHITECTURE_RCOND_MIN: f64 = 1e-10;

/// Refuses an architecturally singular design: one whose `J1⁻¹` is singular at every pose
/// (for example base and platform hexagons that are similar and aligned), which no
/// controller could move or hold. `J1⁻¹` is tried at home and at six poses about it (turned
/// by 0.1 to 0.3 rad about all three axes at once, moved by a tenth of the base's size),
/// and at the same
/// seven with the platform a base's size above the base's centre; a design that is singular
/// only on a set of poses (every other one) is regular at nearly all of them.
fn check_architecture(m: &Machine) -> Result<()> {
    let centre = m.base_points.iter().sum::<Vector3>() / N_STRUTS as f64;
    let size = m
        .base_points
        .iter()
        .map(|b| (b - centre).norm())
        .fold(0.0, f64::max);
    // About home, and about a pose a base's size above the base's centre (so that a home
    // made absurd by an extreme stroke cannot hide a regular design).
    let up = if m.gravity.norm() > 0.0 {
        -m.gravity.normalize()
    } else {
        Vector3::z()
    };
    let above = centre + up * size.max(MIN_POINT_SEPARATION);
    let mut best: f64 = 0.0;
    for k in 0..14 {
        let mut q = m.home;
        if k >= 7 {
            q.fixed_rows_mut::<3>(0).copy_from(&above);
        }
        let k = k % 7;
        if k > 0 {
            // Turns about all three axes at once (a design can be singular under every turn
            // about one axis and regular under a turn about two).
            const TURNS: [[f64; 3]; 6] = [
                [0.3, 0.2, -0.25],
                [-0.2, 0.3, 0.15],
                [0.25, -0.3, 0.2],
                [-0.3, -0.15, -0.3],
                [0.15, 0.25, 0.3],
                [-0.25, -0.2, 0.1],
            ];
            for axis in 0..3 {
                q[3 + axis] += TURNS[k - 1][axis];
                q[axis] += 0.1 * size * TURNS[k - 1][(axis + 1) % 3];
            }
        }
        let Ok(pose) = crate::kinematics::Pose::new(m, &q) else {
            continue; // a zero-length strut at this trial pose: try the next
        };
        let Ok(sv) = crate::linalg::singular_values6(&pose.j1inv, "singular values of J1^-1")
        else {
            continue;
        };
        let rcond = sv.min() / sv.max();
        if rcond.is_finite() {
            best = best.max(rcond);
        }
        if best >= ARCHITECTURE_RCOND_MIN {
            return Ok(());
        }
    }
    Err(field_err(
        "platform.points",
        format!(
            "architecturally singular design: J1^-1 is singular at every pose tried (at best \
             1/cond = {best:e} < {ARCHITECTURE_RCOND_MIN:e}), so no pose can be held or \
             controlled; e.g. base and platform hexagons similar and aligned (check \
             platform.points against base.points)"
        ),
    ))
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

/// Validates every field of `m` (see [`Machine::validate`]).
pub(crate) fn validate(m: &Machine) -> Result<()> {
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

/// A given home pose must be finite and reachable: every strut within the stroke.
fn check_home(m: &Machine) -> Result<()> {
    for (k, &v) in m.home.iter().enumerate() {
        finite(&format!("home[{k}]"), v)?;
        let limit = crate::rotation::MAX_REFERENCE_ANGLE;
        if k >= 3 && !(v.abs() <= limit) {
            return Err(field_err(
                format!("home[{k}]"),
                format!("angle {v} rad is beyond ±{limit:e} rad: give it near its principal range"),
            ));
        }
    }
    let l = crate::kinematics::lengths(m, &m.home).map_err(|e| field_err("home", e.to_string()))?;
    m.check_stroke(&l)
        .map_err(|e| field_err("home", format!("not reachable: {e}")))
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
    let asym = (i - i.transpose()).abs().max();
    if asym > 1e-12 * i.abs().max() {
        return Err(field_err(
            "platform.inertia",
            format!("must be symmetric (largest asymmetry {asym:e})"),
        ));
    }
    // nalgebra's plain `symmetric_eigenvalues` iterates without a cap.
    let eig = nalgebra::SymmetricEigen::try_new(*i, f64::EPSILON, EIGEN_ITERATIONS)
        .ok_or_else(|| {
            field_err(
                "platform.inertia",
                format!("its eigenvalues did not converge in {EIGEN_ITERATIONS} iterations"),
            )
        })?
        .eigenvalues;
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
    check_part("struts.part1", &mp.part1, "com_from_platform_joint")?;
    check_part("struts.part2", &mp.part2, "com_from_base_joint")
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

    /// `text` without its `[name]` table (up to the next table).
    fn without_table(text: &str, name: &str) -> String {
        let head = format!("[{name}]\n");
        let start = text.find(&head).unwrap();
        let end = text[start + head.len()..]
            .find("\n[")
            .map_or(text.len(), |k| start + head.len() + k + 1);
        format!("{}{}", &text[..start], &text[end..])
    }

    #[test]
    fn tables_are_tables_not_lists_of_their_fields() {
        // serde alone reads `friction = [0.1, 0.025]` as coefficient and ball radius.
        let good = ingersoll_toml(JointCode::SS);
        let cases = [
            ("friction", "friction = [0.1, 0.025]"),
            ("limits", "limits = [0.5]"),
            ("limits", "limits = []"),
            ("actuator", "actuator = [0.01, 1.0]"),
        ];
        for (field, line) in cases {
            let body = if field == "limits" {
                good.clone()
            } else {
                without_table(&good, field)
            };
            let text = body.replacen("[platform]", &format!("{line}\n\n[platform]"), 1);
            expect_field(&text, field);
            let message = Machine::from_toml_str(&text).unwrap_err().to_string();
            assert!(message.contains("expected a table"), "{message}");
        }
        let part = without_table(&good, "struts.part1").replace(
            "length_max = 4.2\n",
            "length_max = 4.2\npart1 = [15.0, 0.8, 0.01, 1.5]\n",
        );
        expect_field(&part, "struts.part1");
        let platform = without_table(&good, "platform").replacen(
            "home = [",
            "platform = [[[0.2, 0.0, 0.0]], 300.0]\nhome = [",
            1,
        );
        expect_field(&platform, "platform");
        // A table written inline is still a table.
        let inline = without_table(&good, "friction").replacen(
            "[platform]",
            "friction = { coefficient = 0.1, ball_radius = 0.025 }\n\n[platform]",
            1,
        );
        let m = Machine::from_toml_str(&inline).unwrap();
        assert_eq!(m.friction().unwrap().coefficient, 0.1);
    }

    #[test]
    fn u_joint_ranges_need_u_joints_at_that_end() {
        let range = "[[-0.4, 0.4], [-0.3, 0.3]]";
        for (j, key, ok) in [
            (JointCode::SS, "u_base", false),
            (JointCode::SS, "u_platform", false),
            (JointCode::US, "u_base", true),
            (JointCode::US, "u_platform", false),
            (JointCode::SU, "u_platform", true),
            (JointCode::SU, "u_base", false),
        ] {
            let text = format!("{}\n[limits]\n{key} = {range}\n", ingersoll_toml(j));
            if ok {
                let m = Machine::from_toml_str(&text).unwrap();
                assert!(m.limits().is_some());
            } else {
                expect_field(&text, &format!("limits.{key}"));
            }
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
        // All six platform joints in one point.
        let mut f = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        f.platform.points = vec![[0.225, 0.0, -0.228]; 6];
        assert!(
            matches!(f.to_machine(), Err(HexaError::MachineFile { field, message })
                if field == "platform.points[1]" && message.contains("all six points coincide")),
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
        f.platform.inertia = Some([[20.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 10.0]]);
        assert!(
            matches!(f.to_machine(), Err(HexaError::MachineFile { field, .. }) if field == "platform.inertia")
        );
        f.platform.inertia = Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 10.0]]);
        assert!(f.to_machine().is_err(), "triangle inequality");
    }

    #[test]
    fn architecturally_singular_designs_are_refused() {
        // Similar, aligned hexagons, each platform point joined to its image on the base:
        // J1⁻¹ is singular at every pose (rank 3). The same points with the struts crossing
        // over (platform point i + 1 to base point i, as real hexapods do) are regular.
        let mut f = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        f.gravity = [0.0, 0.0, -9.81];
        f.home = None;
        let base: Vec<[f64; 3]> = (0..6)
            .map(|i| {
                let a =
                    (i as f64) * core::f64::consts::FRAC_PI_3 + if i % 2 == 0 { 0.2 } else { -0.2 };
                [2.0 * a.cos(), 2.0 * a.sin(), 0.0]
            })
            .collect();
        let platform: Vec<[f64; 3]> = base.iter().map(|b| [0.3 * b[0], 0.3 * b[1], 0.0]).collect();
        f.base.points = base;
        f.platform.points = platform.clone();
        f.struts.length_min = 1.0;
        f.struts.length_max = 3.0;
        let err = f.to_machine().unwrap_err();
        assert!(
            matches!(&err, HexaError::MachineFile { field, message }
                if field == "platform.points" && message.contains("architecturally singular")),
            "{err}"
        );
        f.platform.points = (0..6).map(|i| platform[(i + 1) % 6]).collect();
        let ok = f.to_machine();
        assert!(ok.is_ok(), "{:?}", ok.err());
    }

    /// The Ingersoll file with the pairs of points `pairs` of `side` ("base" or "platform")
    /// merged into their mid-points.
    fn merged(f: &MachineFile, side: &str, pairs: [(usize, usize); 3]) -> MachineFile {
        let mut f = f.clone();
        let pts = if side == "base" {
            &mut f.base.points
        } else {
            &mut f.platform.points
        };
        for (i, j) in pairs {
            let mid: [f64; 3] = core::array::from_fn(|k| 0.5 * (pts[i][k] + pts[j][k]));
            (pts[i], pts[j]) = (mid, mid);
        }
        f
    }

    #[test]
    fn coincident_joints_6_3_3_6_and_3_3_designs_load_and_work() {
        // Issue 14, item 13: two struts on one joint were refused ("coincides with").
        let base = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        let neighbours = [(0, 1), (2, 3), (4, 5)];
        let crossed = [(1, 2), (3, 4), (5, 0)];
        let designs = [
            (
                "6-3: platform joints in pairs",
                merged(&base, "platform", crossed),
            ),
            (
                "3-6: base joints in pairs",
                merged(&base, "base", neighbours),
            ),
            (
                "3-3: both, each base joint to two platform joints",
                merged(&merged(&base, "base", neighbours), "platform", crossed),
            ),
        ];
        for (what, f) in designs {
            let m = f.to_machine().unwrap_or_else(|e| panic!("{what}: {e}"));
            let q = Pose6::new(0.05, 0.32, -0.04, 0.03, -1.5, -0.02);
            let l = crate::kinematics::ik(&m, &q).unwrap();
            let r = crate::fk::fk(&m, &l, m.home(), &Default::default()).unwrap();
            assert!(r.converged && r.branch_ok, "{what}: {r:?}");
            assert!((r.q - q).amax() < 1e-9, "{what}: {}", r.q - q);
            let z = crate::types::Vector6::zeros();
            let force = crate::dynamics::inverse_dynamics(&m, &q, &z, &z).unwrap();
            let back = crate::dynamics::forward_dynamics(&m, &q, &z, &force).unwrap();
            assert!(back.amax() < 1e-9, "{what}: FD(ID) = {back}");
        }
    }

    #[test]
    fn one_strut_twice_is_refused_with_the_reason() {
        // A "3-3" whose pairs coincide at both ends of the same two struts.
        let base = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        let pairs = [(0, 1), (2, 3), (4, 5)];
        let f = merged(&merged(&base, "base", pairs), "platform", pairs);
        match f.to_machine() {
            Err(HexaError::MachineFile { field, message }) => {
                assert_eq!(field, "platform.points[1]");
                assert!(
                    message.contains("struts 0 and 1 join the same base point"),
                    "{message}"
                );
                assert!(message.contains("one strut twice"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_stroke_too_large_for_double_precision_is_refused_at_the_stroke() {
        // Issue 14, items 1 and 2: length_max = 8.98846567431158e+307 gave home
        // [nan, nan, inf, 0, 0, 0]; 1e20 loaded with home Z = 5e19 m and cond(J1^-1) = inf.
        let mut f = kinematics_only();
        f.home = None;
        for length_max in [8.98846567431158e307, 1e308, f64::MAX, 1e20] {
            f.struts.length_max = length_max;
            match f.to_machine() {
                Err(HexaError::MachineFile { field, message }) => {
                    assert_eq!(field, "struts.length_max", "{length_max}: {message}");
                    assert!(message.contains("units"), "{length_max}: {message}");
                }
                Ok(m) => panic!("{length_max}: loaded with home {}", m.home()),
                Err(e) => panic!("{length_max}: {e}"),
            }
        }
        // Both limits huge: their mid-point is finite, the home there is not.
        f.struts.length_min = f64::MAX / 1.5;
        f.struts.length_max = f64::MAX;
        assert!(matches!(f.to_machine(),
            Err(HexaError::MachineFile { field, message })
                if field == "struts.length_max" && message.contains("units")));
    }

    #[test]
    fn a_file_in_mm_or_inches_is_the_same_machine_and_is_written_back_as_given() {
        let m = Machine::ingersoll(JointCode::US);
        let si = MachineFile::from_machine(&m);
        for (unit, scale) in [
            (LengthUnit::Millimetre, 1000.0),
            (LengthUnit::Inch, 1.0 / 0.0254),
        ] {
            let mut f = si.map_lengths(|y| y * scale);
            f.units = Some(unit);
            let text = f.to_toml_string().unwrap();
            assert!(
                text.contains(&format!("units = \"{}\"", unit.as_str())),
                "{text}"
            );
            // Scaled here by a multiplication, the file may hold 1014.9999999999999 for
            // 1015; the machine writes the shortest number that reads back the same.
            let back = Machine::from_toml_str(&text).unwrap();
            let text = back.to_toml_string().unwrap();
            assert_eq!(back.units(), Some(unit));
            // SI inside, to rounding of the conversion.
            let (lo, hi) = back.stroke();
            assert!(
                (lo - 2.5).abs() < 1e-15 && (hi - 4.2).abs() < 1e-15,
                "{lo} {hi}"
            );
            for i in 0..6 {
                assert!((back.base_points()[i] - m.base_points()[i]).amax() < 1e-15);
            }
            assert!((back.home() - m.home()).amax() < 1e-15);
            let a = back.actuator().unwrap().screw_pitch;
            assert!((a - 0.01).abs() < 1e-17, "{a}");
            assert!((back.friction().unwrap().ball_radius - 0.025).abs() < 1e-17);
            // Everything that is not a length is as given.
            assert_eq!(back.gravity(), m.gravity());
            assert_eq!(
                back.mass_properties().unwrap().platform_inertia,
                m.mass_properties().unwrap().platform_inertia
            );
            // Written back in the file's unit, value for value, and stable.
            let again = back.to_toml_string().unwrap();
            assert_eq!(again, text);
            assert_eq!(Machine::from_toml_str(&again).unwrap(), back);
        }
        // The mm file's numbers read as given: 600 mm is 0.6 m.
        let mut f = kinematics_only();
        f.units = Some(LengthUnit::Millimetre);
        f.struts.length_min = 2500.0;
        f.struts.length_max = 4200.0;
        f.base.points = f
            .base
            .points
            .iter()
            .map(|p| p.map(|x| x * 1000.0))
            .collect();
        f.platform.points = f
            .platform
            .points
            .iter()
            .map(|p| p.map(|x| x * 1000.0))
            .collect();
        f.home = Some([0.0, 300.0, 0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0]);
        let m = f.to_machine().unwrap();
        assert_eq!(m.stroke(), (2.5, 4.2));
        assert_eq!(m.home()[1], 0.3);
        assert!(m.to_toml_string().unwrap().contains("length_max = 4200.0"));
        // Every unit's conversion reads back what it wrote, for numbers of a drawing.
        for unit in [LengthUnit::Millimetre, LengthUnit::Inch] {
            for k in 0..20_000 {
                let x = (k as f64 - 10_000.0) * 0.137;
                let x = (x * 1000.0).round() / 1000.0;
                assert_eq!(unit.from_si(unit.to_si(x)), x, "{unit:?} {x}");
            }
        }
        let bad = ingersoll_toml(JointCode::SS).replacen("name = ", "units = \"cm\"\nname = ", 1);
        expect_field(&bad, "units");
    }

    #[test]
    fn lengths_in_the_wrong_unit_are_warned_about_with_the_unit_meant() {
        // Issue 14, item 3: a file in mm validated "ok" ("stroke 600 to 900 m").
        let m = Machine::ingersoll(JointCode::SS);
        assert!(warnings(&m).is_empty());
        let si = MachineFile::from_machine(&m);
        let mut f = si.map_lengths(|y| y * 1000.0);
        f.units = None; // written in mm, read as m
        let w = warnings(&f.to_machine().unwrap());
        assert_eq!(w.len(), 2, "{w:?}"); // the size, the screw lead
        assert_eq!(w[0].field, "struts.length_max");
        assert!(
            w[0].message.contains("the longest strut is 4200 m"),
            "{}",
            w[0]
        );
        assert!(
            w[0].message
                .contains("in mm (units = \"mm\") that is 4.2 m"),
            "{}",
            w[0]
        );
        assert_eq!(w[1].field, "actuator.screw_pitch");
        assert!(
            w[1].message.contains("in mm it would be 0.01 m"),
            "{}",
            w[1]
        );
        // A ball radius in mm on a machine in m.
        let mut g = si.clone();
        g.friction.as_mut().unwrap().ball_radius = 15.0;
        let w = warnings(&g.to_machine().unwrap());
        assert!(
            w.len() == 1 && w[0].field == "friction.ball_radius",
            "{w:?}"
        );
        assert!(
            w[0].message.contains("in mm the radius would be 0.015 m"),
            "{}",
            w[0]
        );
        // Given the unit, nothing to say.
        f.units = Some(LengthUnit::Millimetre);
        assert!(warnings(&f.to_machine().unwrap()).is_empty());
        // Metres declared as mm: the desk machine, 0.3 m across, becomes 0.3 mm.
        let mut f =
            MachineFile::from_toml_str(crate::model::examples::example_file("desk").unwrap())
                .unwrap();
        f.units = Some(LengthUnit::Millimetre);
        let w = warnings(&f.to_machine().unwrap());
        assert!(
            w.len() == 1 && w[0].message.contains("a machine smaller than"),
            "{w:?}"
        );
        assert!(w[0].message.contains("remove the key"), "{}", w[0]);
        // Gravity in mm/s^2.
        let mut f = si.clone();
        f.gravity = [0.0, -9810.0, 0.0];
        let w = warnings(&f.to_machine().unwrap());
        assert!(w.len() == 1 && w[0].field == "gravity", "{w:?}");
        assert!(w[0].message.contains("1000 g"), "{}", w[0]);
    }

    /// The kinematics-only description: no mass properties, `[actuator]` or `[friction]`.
    fn kinematics_only() -> MachineFile {
        let mut f = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        (f.platform.mass, f.platform.com, f.platform.inertia) = (None, None, None);
        (f.struts.part1, f.struts.part2) = (None, None);
        (f.actuator, f.friction) = (None, None);
        f
    }

    #[test]
    fn a_kinematics_only_machine_loads_and_its_dynamics_say_what_is_missing() {
        let text = kinematics_only().to_toml_string().unwrap();
        for table in [
            "[actuator]",
            "[friction]",
            "[struts.part1]",
            "[struts.part2]",
            "mass =",
            "inertia =",
        ] {
            assert!(!text.contains(table), "{table} written:\n{text}");
        }
        let m = Machine::from_toml_str(&text).unwrap();
        assert_eq!(m.to_toml_string().unwrap(), text);
        assert!(m.mass_properties().is_none() && m.actuator().is_none() && m.friction().is_none());
        let home = *m.home();
        assert!(crate::kinematics::ik(&m, &home).is_ok());
        let z = crate::types::Vector6::zeros();
        let err = crate::dynamics::inverse_dynamics(&m, &home, &z, &z).unwrap_err();
        assert_eq!(
            err,
            HexaError::MissingTable {
                table: crate::machine::MASS_TABLES,
                method: "inverse_dynamics"
            }
        );
        assert!(
            err.to_string()
                .contains("inverse_dynamics needs the machine's mass properties"),
            "{err}"
        );
        assert!(matches!(
            crate::dynamics::forward_dynamics(&m, &home, &z, &z),
            Err(HexaError::MissingTable {
                method: "forward_dynamics",
                ..
            })
        ));
        assert!(matches!(
            crate::dynamics::mass_matrix(&m, &home),
            Err(HexaError::MissingTable {
                method: "mass_matrix",
                ..
            })
        ));
        assert!(matches!(
            m.require_actuator("state_derivative"),
            Err(HexaError::MissingTable {
                table: "[actuator]",
                method: "state_derivative"
            })
        ));
    }

    #[test]
    fn mass_properties_come_all_together_or_not_at_all() {
        let full = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
        type Drop = fn(&mut MachineFile);
        let cases: [(&str, Drop); 5] = [
            ("platform.mass", |f| f.platform.mass = None),
            ("platform.com", |f| f.platform.com = None),
            ("platform.inertia", |f| f.platform.inertia = None),
            ("struts.part1", |f| f.struts.part1 = None),
            ("struts.part2", |f| f.struts.part2 = None),
        ];
        for (field, drop) in cases {
            let mut f = full.clone();
            drop(&mut f);
            match f.to_machine() {
                Err(HexaError::MachineFile {
                    field: got,
                    message,
                }) => {
                    assert_eq!(got, field, "{message}");
                    assert!(message.contains("all"), "{message}");
                }
                other => panic!("{field}: {other:?}"),
            }
        }
        // And the reverse: only the platform mass of a kinematics-only file.
        let mut f = kinematics_only();
        f.platform.mass = Some(3.0);
        assert!(
            matches!(f.to_machine(), Err(HexaError::MachineFile { field, .. }) if field == "platform.com")
        );
    }

    #[test]
    fn orientation_is_read_written_and_checked() {
        let good = ingersoll_toml(JointCode::SS);
        assert!(good.contains("orientation = \"ZXZ\""), "{good}");
        let absent = good
            .lines()
            .filter(|l| !l.starts_with("orientation"))
            .collect::<Vec<_>>()
            .join("\n");
        assert_eq!(
            Machine::from_toml_str(&absent).unwrap().orientation(),
            EulerSequence::ZXZ
        );
        for s in crate::rotation::ALL_SEQUENCES {
            let mut f = MachineFile::from_machine(&Machine::ingersoll(JointCode::SS));
            f.orientation = s.to_owned();
            f.home = None;
            let m = f.to_machine().unwrap();
            assert_eq!(m.orientation().as_str(), s);
            let back = Machine::from_toml_str(&m.to_toml_string().unwrap()).unwrap();
            assert_eq!(back, m);
        }
        for bad in ["zxZ", "ZZX", "ZX", "abc", ""] {
            expect_field(
                &good.replace("orientation = \"ZXZ\"", &format!("orientation = {bad:?}")),
                "orientation",
            );
        }
    }

    #[test]
    fn home_is_kept_when_given_and_derived_otherwise() {
        let good = ingersoll_toml(JointCode::SS);
        let m = Machine::from_toml_str(&good).unwrap();
        assert!(m.home_given() && *m.home() == crate::machine::INGERSOLL_HOME);
        let mut f = MachineFile::from_machine(&m);
        f.home = None;
        let derived = f.to_machine().unwrap();
        assert!(!derived.home_given());
        assert_eq!(*derived.home(), derived.derived_home());
        assert!(!derived.to_toml_string().unwrap().contains("home"));
        assert_eq!(
            Machine::from_toml_str(&derived.to_toml_string().unwrap()).unwrap(),
            derived
        );
        f.home = Some([0.0, 0.3, 0.0, 0.0, f64::NAN, 0.0]);
        assert!(
            matches!(f.to_machine(), Err(HexaError::MachineFile { field, .. }) if field == "home[4]")
        );
        f.home = Some([0.0, 5.0, 0.0, 0.0, -1.5, 0.0]);
        match f.to_machine() {
            Err(HexaError::MachineFile { field, message }) => {
                assert_eq!(field, "home");
                assert!(message.contains("stroke"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        expect_field(&good.replace("home = [", "home = [1.0, "), "home");
        // Extra numbers are refused, not dropped.
        expect_field(&good.replace("gravity = [", "gravity = [1.0, "), "gravity");
        expect_field(&good.replace("com = [", "com = [1.0, "), "platform.com");
        expect_field(
            &good.replace(
                "points = [[0.225, 0.0, -0.228]",
                "points = [[0.225, 0.0, -0.228, 1.0]",
            ),
            "platform.points",
        );
    }
}
