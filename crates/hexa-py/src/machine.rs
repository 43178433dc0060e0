//! `hexapod.Machine`: construction (factory, TOML file, dict), read-only properties and
//! equality. The per-pose methods are in [`crate::kinematics`] and [`crate::dynamics`], in
//! further `#[pymethods]` blocks of the same class.

use std::path::PathBuf;

use hexa_core::io::machine_file::PayloadFile;
use hexa_core::{JointCode, Machine};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{matrix3_out, points_out, vector3_out};
use crate::errors::{invalid_argument, machine_file_error, IntoPyResult};
use crate::machine_file::{machine_from_py, machine_table_to_py, machine_to_py, table_from_py};

/// A table of the machine's schema dict, or None when the machine has none.
fn optional_table<'py>(
    py: Python<'py>,
    m: &Machine,
    pointer: &str,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    let present = match pointer {
        "/actuator" => m.actuator().is_some(),
        "/friction" => m.friction().is_some(),
        _ => m.mass_properties().is_some(),
    };
    present
        .then(|| machine_table_to_py(py, m, pointer))
        .transpose()
}

/// A Stewart-platform machine: geometry, joint types, angle convention, home pose and,
/// optionally, mass properties, actuator and friction parameters. Immutable; build one with
/// `Machine.ingersoll()`, `Machine.from_toml(path)` or `Machine.from_dict(d)`. All
/// quantities are SI (m, kg, kg·m², s); the world frame W is the machine file's (the
/// Ingersoll machine's has Y up), the platform frame P sits at the tool point p_o.
#[pyclass(name = "Machine", module = "hexapod", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PyMachine {
    pub(crate) inner: Machine,
}

fn joint_code(py: Python<'_>, joints: &str) -> PyResult<JointCode> {
    JointCode::parse(joints).ok_or_else(|| {
        invalid_argument(
            py,
            "joints",
            format!("expected \"SS\", \"US\" or \"SU\", got {joints:?}"),
        )
    })
}

#[pymethods]
impl PyMachine {
    /// The default machine (its file: `docs/machine-file.md`, "A complete file"): the Ingersoll Octahedral Hexapod geometry of the
    /// paper's Tables I and II, with representative mass, actuator and friction parameters
    /// that are *not* in the paper.
    ///
    /// `joints` is the joint pair of all six struts, base end first: `"SS"` (default, the
    /// Ingersoll machine), `"US"` (universal joints at the base, axes the horizontal tangents
    /// of the base circle, in W) or `"SU"` (universal joints at the platform, axes the
    /// tangents of the platform circle, in P).
    #[staticmethod]
    #[pyo3(signature = (joints = "SS"))]
    fn ingersoll(py: Python<'_>, joints: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Machine::ingersoll(joint_code(py, joints)?),
        })
    }

    /// An example machine that ships with the package, by name: `"ingersoll"` (the paper's,
    /// as `Machine.ingersoll()`) or `"desk"` (a desk-size Z-up 6-6 hexapod in roll-pitch-yaw,
    /// with every table); `hexapod.EXAMPLES` lists them and `Machine.example_toml(name)`
    /// gives the file itself, a starting point for one's own.
    #[staticmethod]
    fn example(py: Python<'_>, name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: hexa_core::io::examples::example(name).py_err(py)?,
        })
    }

    /// The machine file (TOML, with its comments) of the example machine `name`; for
    /// `"ingersoll"`, which is built in, its `to_toml_str()`.
    #[staticmethod]
    fn example_toml(py: Python<'_>, name: &str) -> PyResult<String> {
        hexa_core::io::examples::example_toml(name).py_err(py)
    }

    /// Reads and validates a machine file (TOML; every key in `docs/machine-file.md`).
    ///
    /// Raises `MachineFileError` (with `field`, the dotted path of the bad field) for an
    /// invalid file, `OSError` when the file cannot be read. A valid machine whose numbers
    /// look like another unit's (see `Machine.warnings`) is loaded with a `MachineWarning`.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let bytes = std::fs::read(&path).map_err(|e| os_error(&e, &path))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            machine_file_error(py, "<toml>", &format!("the file is not valid UTF-8 ({e})"))
        })?;
        Self::from_toml_str(py, &text)
    }

    /// Reads and validates a machine from TOML text (every key in `docs/machine-file.md`).
    #[staticmethod]
    fn from_toml_str(py: Python<'_>, s: &str) -> PyResult<Self> {
        warned(py, Machine::from_toml_str(s).py_err(py)?)
    }

    /// Builds and validates a machine from a dict with the tree of the TOML file (`docs/machine-file.md`).
    /// numpy arrays and scalars are accepted wherever the schema has numbers or lists.
    ///
    /// Raises `MachineFileError` naming the dotted path of the bad field (`platform.mass`,
    /// `base.points[3]`, `struts.u_axes`, …): wrong types, unknown or missing keys, and every
    /// physical check of the core (positive masses, positive-definite inertia, distinct
    /// attachment points, unit U-joint axes, `length_min < length_max`, …).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        warned(d.py(), machine_from_py(d)?)
    }

    /// What looks wrong about this valid machine, one `"field: message"` each: a size beyond
    /// 1 mm .. 50 m (lengths in mm or inches read as metres, or the reverse: set the file's
    /// `units`), gravity beyond 100 m/s² (it is m/s² whatever `units` says), a screw lead
    /// beyond 0.1 m per turn, balls wider than a quarter of the machine. Loading a machine
    /// with any of them gives a `MachineWarning` for each; empty for a plausible machine.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        hexa_core::model::rules::warnings(&self.inner)
            .iter()
            .map(|w| w.to_string())
            .collect()
    }

    /// The unit of the machine file's lengths (its `units` key: "m", "mm" or "in"), or None
    /// when the file gives none (metres). The machine itself, and every method, is SI; the
    /// unit only says how `to_toml` and `to_dict` write the lengths.
    #[getter]
    fn units(&self) -> Option<&'static str> {
        self.inner.units().map(|u| u.as_str())
    }

    /// Writes the machine file (TOML) to `path`. `Machine.from_toml(path)` reads back a machine
    /// equal to this one, bit for bit.
    fn to_toml(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let text = self.to_toml_str(py)?;
        std::fs::write(&path, text).map_err(|e| os_error(&e, &path))?;
        Ok(())
    }

    /// The machine file as TOML text.
    fn to_toml_str(&self, py: Python<'_>) -> PyResult<String> {
        self.inner.to_toml_string().py_err(py)
    }

    /// The machine as a dict with the tree of the TOML schema: plain floats, strings, lists.
    /// `Machine.from_dict(m.to_dict()) == m` exactly. Its lengths are in the machine file's
    /// `units`, or in `units` ("m", "mm" or "in") when given: `to_dict(units="m")` is the
    /// SI tree to edit with SI numbers (without a `units` key).
    #[pyo3(signature = (units = None))]
    fn to_dict<'py>(&self, py: Python<'py>, units: Option<&str>) -> PyResult<Bound<'py, PyDict>> {
        let units = match units {
            None => self.inner.units(),
            Some("m") => None,
            Some(u) => Some(
                hexa_core::model::machine::LengthUnit::parse(u).ok_or_else(|| {
                    invalid_argument(
                        py,
                        "units",
                        format!("expected \"m\", \"mm\" or \"in\", got {u:?}"),
                    )
                })?,
            ),
        };
        Ok(machine_to_py(py, &self.inner, units)?.cast_into::<PyDict>()?)
    }

    /// A copy of this machine with tables replaced, validated once: `friction`, `actuator`
    /// and `limits` are dicts of their machine-file table's keys (docs/machine-file.md), in SI
    /// units whatever the file's `units` (as `Machine.friction` and the other properties are),
    /// laid over the current table, so that `m.replace(friction={"coefficient": 0.2})`
    /// changes μ alone; `payload` adds a body to the platform: `{"mass": kg, "com": [x, y,
    /// z] m in P, "inertia": 3×3 kg·m² about its centre, in P}` (`com` and `inertia` default
    /// to zero). The geometry is untouched, so nothing derived from it is computed again: a
    /// cheap edit for studies that vary one table. Raises `MachineFileError` naming the field
    /// (`friction.coefficient`, `payload.mass`); gives a `MachineWarning` as loading does.
    #[pyo3(signature = (*, friction = None, actuator = None, limits = None, payload = None))]
    fn replace(
        &self,
        py: Python<'_>,
        friction: Option<&Bound<'_, PyAny>>,
        actuator: Option<&Bound<'_, PyAny>>,
        limits: Option<&Bound<'_, PyAny>>,
        payload: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyMachine> {
        // Each table's keys laid over the current one, then the core's edit, which checks it.
        fn edit<T: serde::de::DeserializeOwned>(
            m: Machine,
            name: &str,
            given: Option<&Bound<'_, PyAny>>,
            with: impl Fn(&Machine, T) -> hexa_core::Result<Machine>,
        ) -> PyResult<Machine> {
            match given {
                None => Ok(m),
                Some(d) => with(&m, table_from_py(&m, name, d)?).py_err(d.py()),
            }
        }
        let m = edit(
            self.inner.clone(),
            "friction",
            friction,
            Machine::with_friction,
        )?;
        let m = edit(m, "actuator", actuator, Machine::with_actuator)?;
        let m = edit(m, "limits", limits, Machine::with_limits)?;
        if payload.is_some() {
            m.require_mass("replace").py_err(py)?;
        }
        let m = edit(m, "payload", payload, |m, p: PayloadFile| p.apply(m))?;
        warned(py, m)
    }

    /// The machine's name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// Joint code of each strut, base end first (`"US"`, `"SU"` or `"SS"`), struts 1..6.
    #[getter]
    fn joints(&self) -> Vec<&'static str> {
        self.inner.joints().iter().map(|j| j.as_str()).collect()
    }

    /// Gravity vector in W, m/s², shape (3,) (default `(0, -9.81, 0)`).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector3_out(py, self.inner.gravity()).into_any()
    }

    /// Platform attachment points ᴾa_i in P, m, shape (6, 3), one row per strut (Table I).
    #[getter]
    fn platform_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        points_out(py, self.inner.platform_points()).into_any()
    }

    /// Base attachment points b_i in W, m, shape (6, 3), one row per strut (Table II).
    #[getter]
    fn base_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        points_out(py, self.inner.base_points()).into_any()
    }

    /// U-joint fixed axes, unit, shape (6, 3): in W for `US` struts, in P for `SU` struts,
    /// zero rows for `SS` struts.
    #[getter]
    fn u_axes<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        points_out(py, self.inner.u_axes()).into_any()
    }

    /// Stroke limits `(length_min, length_max)` of every strut, m.
    #[getter]
    fn stroke(&self) -> (f64, f64) {
        self.inner.stroke()
    }

    /// The Euler-angle convention of q[3:6], spelled as scipy's `Rotation.from_euler` spells
    /// it: uppercase intrinsic (rotating axes), lowercase extrinsic (fixed axes). "ZXZ" (the
    /// paper's z-x-z) unless the machine file says otherwise; "xyz" is roll, pitch, yaw about
    /// the fixed X, Y, Z axes.
    #[getter]
    fn orientation(&self) -> &'static str {
        self.inner.orientation().as_str()
    }

    /// The home pose q, shape (6,) (m, rad, in the machine's convention): the machine file's
    /// `home`, or, without one, the derived home: platform z axis against gravity, centred on
    /// the base along that axis, at the height where the mean strut length is mid-stroke
    /// (below the base when the base lies above the world origin, above it otherwise).
    /// `fk` starts from it when given no guess. Ingersoll: (0, 0.3, 0, 0, -pi/2, 0).
    #[getter]
    fn home<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        numpy::PyArray1::from_slice(py, self.inner.home().as_slice()).into_any()
    }

    /// Whether the machine has mass properties (platform mass, com, inertia and both strut
    /// parts), which every dynamics method needs.
    #[getter]
    fn has_mass_properties(&self) -> bool {
        self.inner.mass_properties().is_some()
    }

    /// Platform mass m_p, kg; None for a machine without mass properties.
    #[getter]
    fn platform_mass(&self) -> Option<f64> {
        self.inner.mass_properties().map(|p| p.platform_mass)
    }

    /// Platform centre of mass ᴾr̄ in P, m, shape (3,); None without mass properties.
    #[getter]
    fn platform_com<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.inner
            .mass_properties()
            .map(|p| vector3_out(py, &p.platform_com).into_any())
    }

    /// Platform inertia about its centre of mass, in P, kg·m², shape (3, 3); None without
    /// mass properties.
    #[getter]
    fn platform_inertia<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.inner
            .mass_properties()
            .map(|p| matrix3_out(py, &p.platform_inertia).into_any())
    }

    /// Strut part 1 (moving: nut, output shaft, inner tube) as a dict with the keys of the
    /// machine file's `[struts.part1]`: `mass` (kg), `com_from_platform_joint` (l1, m),
    /// `inertia_axial`, `inertia_normal` (kg·m², about its centre of mass); None without
    /// mass properties.
    #[getter]
    fn part1<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        optional_table(py, &self.inner, "/struts/part1")
    }

    /// Strut part 2 (stationary: motor, outer tube, screw) as a dict with the keys of the
    /// machine file's `[struts.part2]`: `mass` (kg), `com_from_base_joint` (l2, m),
    /// `inertia_axial`, `inertia_normal` (kg·m², about its centre of mass); None without
    /// mass properties.
    #[getter]
    fn part2<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        optional_table(py, &self.inner, "/struts/part2")
    }

    /// Actuator parameters (eqs. 82–85, 94–96) as a dict with the keys of the machine file's
    /// `[actuator]` (SI units: m/rev, kg·m², N·m·s/rad, N·m/A, V·s/rad, Ω, H); None when the
    /// machine has no `[actuator]` table.
    #[getter]
    fn actuator<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        optional_table(py, &self.inner, "/actuator")
    }

    /// Spherical-joint friction (section 10) as a dict: `coefficient` (μ), `ball_radius`
    /// (m), `slip_band` (rad/s), `tolerance` (of the fixed point, relative to the largest
    /// reaction) and `max_iterations`; None when the machine has no `[friction]` table.
    #[getter]
    fn friction<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        optional_table(py, &self.inner, "/friction")
    }

    fn __repr__(&self) -> String {
        let joints = self.inner.joints();
        let joints = if joints.iter().all(|&j| j == joints[0]) {
            format!("{:?}", joints[0].as_str())
        } else {
            let codes: Vec<String> = joints.iter().map(|j| format!("{:?}", j.as_str())).collect();
            format!("[{}]", codes.join(", "))
        };
        let (lo, hi) = self.inner.stroke();
        let mass = match self.inner.mass_properties() {
            Some(p) => p.platform_mass.to_string(),
            None => "None".to_owned(),
        };
        format!(
            "Machine(name={:?}, orientation={:?}, joints={joints}, stroke=({lo}, {hi}), platform_mass={mass})",
            self.inner.name(),
            self.inner.orientation().as_str(),
        )
    }

    /// Pickle support: a machine is rebuilt from its TOML text.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyMachine>().getattr("from_toml_str")?;
        let text = self.to_toml_str(py)?;
        PyTuple::new(py, [ctor, PyTuple::new(py, [text])?.into_any()])
    }
}

/// `m`, after a `MachineWarning` for each of its [`hexa_core::model::rules::warnings`].
fn warned(py: Python<'_>, m: Machine) -> PyResult<PyMachine> {
    let category = py.get_type::<crate::errors::MachineWarning>();
    for w in hexa_core::model::rules::warnings(&m) {
        let text = std::ffi::CString::new(w.to_string()).unwrap_or_default();
        PyErr::warn(py, &category, &text, 2)?;
    }
    Ok(PyMachine { inner: m })
}

/// An `OSError` naming the file, as Python's own `open` raises it: `OSError(errno,
/// strerror, filename)` becomes `FileNotFoundError`, `PermissionError`, … by its errno.
fn os_error(e: &std::io::Error, path: &std::path::Path) -> PyErr {
    let message = e.to_string();
    let strerror = message
        .split(" (os error")
        .next()
        .unwrap_or(&message)
        .to_owned();
    match e.raw_os_error() {
        Some(code) => {
            pyo3::exceptions::PyOSError::new_err((code, strerror, path.display().to_string()))
        }
        None => pyo3::exceptions::PyOSError::new_err(format!("{}: {message}", path.display())),
    }
}
