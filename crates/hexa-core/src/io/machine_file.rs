//! The machine file (TOML; every key in docs/machine-file.md): a serde schema, conversion to and from [`Machine`], and
//! validation of every field with an error naming the field's dotted path.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::kinematics::assembly::finish;
use crate::math::rotation::EulerSequence;
use crate::math::types::{Matrix3, Pose6, Vector3, N_STRUTS};
use crate::model::machine::{
    Actuator, Friction, HomeMode, JointCode, LengthUnit, Limits, Machine, MassProperties,
    StrutLanes, StrutPart,
};
use crate::model::rules::field_err;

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

    /// The machine of a file whose lengths are already in metres, as
    /// [`MachineFile::from_machine_si`] writes them, whatever its `units` (which the machine
    /// keeps as its file unit): the way to edit a machine's tables without converting twice.
    pub fn to_machine_si(&self) -> Result<Machine> {
        self.build()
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
            lanes: StrutLanes::new(&platform_points, &base_points),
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

/// A payload fixed to the platform, as `hexapod.Machine.replace(payload=...)` reads it: its
/// mass, kg, its centre of mass in P, m, and its inertia about that centre in P, kg·m²
/// (`com` and `inertia` default to zero: a point mass at P's origin). SI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadFile {
    /// kg (≥ 0).
    pub mass: f64,
    /// m, in P.
    #[serde(default)]
    pub com: [f64; 3],
    /// kg·m², about the payload's centre of mass, in P.
    #[serde(default)]
    pub inertia: [[f64; 3]; 3],
}

impl PayloadFile {
    /// `m` carrying this payload ([`Machine::with_payload`]).
    pub fn apply(&self, m: &Machine) -> Result<Machine> {
        let inertia = Matrix3::from_fn(|r, c| self.inertia[r][c]);
        m.with_payload(self.mass, &Vector3::from(self.com), &inertia)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::HexaError;
    use crate::model::machine::*;
    use crate::model::rules::*;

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
            let l = crate::kinematics::inverse::ik(&m, &q).unwrap();
            let r = crate::kinematics::fk::fk(&m, &l, m.home(), &Default::default()).unwrap();
            assert!(r.converged && r.branch_ok, "{what}: {r:?}");
            assert!((r.q - q).amax() < 1e-9, "{what}: {}", r.q - q);
            let z = crate::math::types::Vector6::zeros();
            let force =
                crate::dynamics::inverse_dynamics(&m, &q, &z, &z, crate::JointModel::Frictionless)
                    .unwrap();
            let back = crate::dynamics::forward_dynamics(
                &m,
                &q,
                &z,
                &force,
                crate::JointModel::Frictionless,
            )
            .unwrap();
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
            MachineFile::from_toml_str(crate::io::examples::example_file("desk").unwrap()).unwrap();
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
        assert!(crate::kinematics::inverse::ik(&m, &home).is_ok());
        let z = crate::math::types::Vector6::zeros();
        let err =
            crate::dynamics::inverse_dynamics(&m, &home, &z, &z, crate::JointModel::Frictionless)
                .unwrap_err();
        assert_eq!(
            err,
            HexaError::MissingTable {
                table: crate::model::machine::MASS_TABLES,
                method: "inverse_dynamics"
            }
        );
        assert!(
            err.to_string()
                .contains("inverse_dynamics needs the machine's mass properties"),
            "{err}"
        );
        assert!(matches!(
            crate::dynamics::forward_dynamics(&m, &home, &z, &z, crate::JointModel::Frictionless),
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
        for s in crate::math::rotation::ALL_SEQUENCES {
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
        assert!(m.home_given() && *m.home() == crate::model::machine::INGERSOLL_HOME);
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
