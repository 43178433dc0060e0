//! The typed results of `Machine`'s methods that returned dicts: `InverseDynamicsDetails`,
//! `WorkspaceReport`, `Limits`, `SingularityReport`, `ActuatorModel`, `StepLimit`.
//!
//! Each is a frozen class of Python values (numpy arrays, floats, bools, …) made once by the
//! method that returns it, read as attributes named as the dict's keys were. The dict's
//! interface (`r["key"]`, `"key" in r`, `r.keys()`, iteration) is kept for one release and
//! raises a `DeprecationWarning` naming the attribute: a key the dict had only sometimes
//! (friction's, the `[limits]` keys that are set) is an attribute that is None where the
//! key was absent, and the mapping interface still treats it as absent there. Pickled by
//! `__reduce__` (the constructor's arguments); `==` compares every attribute, arrays
//! element-wise with NaN equal to NaN (NaN marks "no such joint" in a workspace report).

use std::ffi::CString;

use pyo3::exceptions::{PyDeprecationWarning, PyKeyError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{IntoPyDict, PyDict, PyFloat, PyString, PyTuple};
use pyo3::BoundObject;

static NP_ARRAY_EQUAL: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// One attribute of a result: its name and its value, `None` where the dict had no key.
pub(crate) type Entry<'py> = (&'static str, Option<Bound<'py, PyAny>>);

/// A `DeprecationWarning` at the caller's line: `what` (e.g. `WorkspaceReport["reason"]`)
/// is deprecated, and `instead` says what to write.
fn deprecated(py: Python<'_>, what: &str, instead: &str) -> PyResult<()> {
    let text = format!(
        "{what} is deprecated and goes in the next release (the result is no longer a dict): \
         {instead}"
    );
    let text = CString::new(text).unwrap_or_default();
    PyErr::warn(py, &py.get_type::<PyDeprecationWarning>(), &text, 1)
}

/// What to write instead of the dict's `key`.
fn instead(entries: &[Entry<'_>], key: Option<&str>) -> String {
    match key {
        Some(k) if entries.iter().any(|(e, _)| *e == k) => {
            format!("use the attribute .{k} (None where the dict had no such key)")
        }
        _ => "read its attributes".to_owned(),
    }
}

/// `r[key]`: the attribute, with a warning; `KeyError` where the dict had no such key.
pub(crate) fn get_item<'py>(
    py: Python<'py>,
    class: &str,
    entries: Vec<Entry<'py>>,
    key: &str,
) -> PyResult<Bound<'py, PyAny>> {
    deprecated(
        py,
        &format!("{class}[{key:?}]"),
        &instead(&entries, Some(key)),
    )?;
    entries
        .into_iter()
        .find_map(|(k, v)| if k == key { v } else { None })
        .ok_or_else(|| PyKeyError::new_err(key.to_owned()))
}

/// `key in r`: whether the dict had the key, with a warning.
pub(crate) fn contains(
    py: Python<'_>,
    class: &str,
    entries: Vec<Entry<'_>>,
    key: &Bound<'_, PyAny>,
) -> PyResult<bool> {
    let key = key.cast::<PyString>().ok().map(|s| s.to_string());
    let what = format!(
        "`{} in {class}`",
        key.as_deref()
            .map_or("key".to_owned(), |k| format!("{k:?}"))
    );
    deprecated(py, &what, &instead(&entries, key.as_deref()))?;
    Ok(key.is_some_and(|k| entries.iter().any(|(e, v)| *e == k && v.is_some())))
}

/// The keys the dict had, as the dict's own `keys()` view (set operations and `==` with a
/// set work as they did), with a warning; `what` names the call for it.
pub(crate) fn keys<'py>(
    py: Python<'py>,
    entries: Vec<Entry<'py>>,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    deprecated(py, what, "read its attributes")?;
    let d = PyDict::new(py);
    for (k, v) in &entries {
        if v.is_some() {
            d.set_item(k, py.None())?;
        }
    }
    d.call_method0("keys")
}

/// `Class(name=value, …)`, leaving out the attributes that are None where the dict had no
/// key (the constructor's default).
pub(crate) fn repr(class: &str, entries: Vec<Entry<'_>>) -> PyResult<String> {
    let mut parts = Vec::with_capacity(entries.len());
    for (k, v) in entries {
        if let Some(v) = v {
            parts.push(format!("{k}={}", v.repr()?));
        }
    }
    Ok(format!("{class}({})", parts.join(", ")))
}

/// Whether two attribute values are equal: arrays by `numpy.array_equal(equal_nan=True)`,
/// floats with NaN equal to NaN, anything else by `==`.
fn same(py: Python<'_>, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<bool> {
    let is_array = |x: &Bound<'_, PyAny>| x.is_instance_of::<numpy::PyUntypedArray>();
    if is_array(a) || is_array(b) {
        let array_equal = NP_ARRAY_EQUAL.import(py, "numpy", "array_equal")?;
        let kwargs = [("equal_nan", true)].into_py_dict(py)?;
        return array_equal.call((a, b), Some(&kwargs))?.is_truthy();
    }
    if let (Ok(x), Ok(y)) = (a.cast::<PyFloat>(), b.cast::<PyFloat>()) {
        let (x, y) = (x.value(), y.value());
        return Ok(x == y || (x.is_nan() && y.is_nan()));
    }
    a.eq(b)
}

/// `a == b` for two results of one class.
pub(crate) fn equal(py: Python<'_>, a: Vec<Entry<'_>>, b: Vec<Entry<'_>>) -> PyResult<bool> {
    for ((_, x), (_, y)) in a.iter().zip(b.iter()) {
        let ok = match (x, y) {
            (None, None) => true,
            (Some(x), Some(y)) => same(py, x, y)?,
            _ => false,
        };
        if !ok {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The constructor's arguments, in order: every attribute, None where absent.
pub(crate) fn args<'py>(
    py: Python<'py>,
    entries: Vec<Entry<'py>>,
) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(
        py,
        entries
            .into_iter()
            .map(|(_, v)| v.unwrap_or_else(|| py.None().into_bound(py))),
    )
}

/// A frozen result class. The attributes of the first block were always keys of the dict
/// (their value may still be None, e.g. `WorkspaceReport.reason` inside the workspace);
/// those of `optional` were keys only sometimes, and are None where they were not.
macro_rules! result_class {
    (
        $(#[doc = $doc:literal])*
        $rust:ident as $name:literal {
            $( $(#[doc = $fdoc:literal])* $field:ident, )*
        }
        optional {
            $( $(#[doc = $odoc:literal])* $opt:ident, )*
        }
    ) => {
        $(#[doc = $doc])*
        #[pyclass(name = $name, module = "hexapod", frozen, mapping)]
        #[derive(Debug)]
        #[allow(non_snake_case)]
        pub(crate) struct $rust {
            $( $(#[doc = $fdoc])* #[pyo3(get)] pub(crate) $field: Py<PyAny>, )*
            $( $(#[doc = $odoc])* #[pyo3(get)] pub(crate) $opt: Option<Py<PyAny>>, )*
        }

        impl $rust {
            fn entries<'py>(&self, py: Python<'py>) -> Vec<$crate::results::Entry<'py>> {
                vec![
                    $( (stringify!($field), Some(self.$field.bind(py).clone())), )*
                    $( (stringify!($opt), self.$opt.as_ref().map(|v| v.bind(py).clone())), )*
                ]
            }
        }

        #[pymethods]
        impl $rust {
            /// A result of these attributes, for pickling (`Machine`'s methods make them).
            #[new]
            #[pyo3(signature = ($($field,)* $($opt = None,)*))]
            #[allow(non_snake_case)]
            fn py_new($($field: Py<PyAny>,)* $($opt: Option<Py<PyAny>>,)*) -> Self {
                Self { $($field,)* $($opt,)* }
            }

            #[classattr]
            const __hash__: Option<Py<PyAny>> = None;

            fn __reduce__<'py>(
                &self,
                py: Python<'py>,
            ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
                Ok((
                    py.get_type::<$rust>().into_any(),
                    $crate::results::args(py, self.entries(py))?,
                ))
            }

            fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
                $crate::results::repr($name, self.entries(py))
            }

            fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
                match other.cast::<$rust>() {
                    Ok(o) => {
                        let eq =
                            $crate::results::equal(py, self.entries(py), o.get().entries(py))?;
                        Ok(pyo3::types::PyBool::new(py, eq).to_owned().into_any().unbind())
                    }
                    Err(_) => Ok(py.NotImplemented()),
                }
            }

            /// Deprecated: `r["key"]` is `r.key` (a `DeprecationWarning`; `KeyError` where
            /// the dict had no such key).
            fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
                $crate::results::get_item(py, $name, self.entries(py), key)
            }

            /// Deprecated: `"key" in r` is whether the dict had the key.
            fn __contains__(&self, py: Python<'_>, key: &Bound<'_, PyAny>) -> PyResult<bool> {
                $crate::results::contains(py, $name, self.entries(py), key)
            }

            /// Deprecated: the keys the dict had.
            fn keys<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                $crate::results::keys(py, self.entries(py), concat!($name, ".keys()"))
            }

            /// Deprecated: iterates over the keys the dict had.
            fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                let what = concat!("iter(", $name, ")");
                let keys = $crate::results::keys(py, self.entries(py), what)?;
                Ok(keys.try_iter()?.into_any())
            }
        }
    };
}

result_class! {
    /// Inverse dynamics with its intermediate quantities at one state
    /// (`Machine.inverse_dynamics_details`): arrays in W, N, N·m, rad/s, rad/s², m/s². The
    /// friction attributes are None unless it was called with `friction=True`.
    PyInverseDynamicsDetails as "InverseDynamicsDetails" {
        /// Actuator forces F (6,), N (eq. 72).
        F,
        /// Generalized forces tau = J⁻ᵀ F (6,) (eqs. 73–75).
        tau,
        /// F_i^n (6, 3), the normal force of the platform on strut i, N (eq. 61).
        f_normal,
        /// f_i^a (6,), the axial force of the platform on strut i, N (eq. 68).
        f_axial,
        /// U-joint moments m_i c_i on strut i (6, 3), N·m (eqs. 54, 60; zero for S–S).
        u_moment,
        /// F_i^n + F_i^a (6, 3), the platform's force on strut i at a_i, N.
        reaction_platform,
        /// The base's force on strut i at b_i (6, 3), N (eq. 111).
        reaction_base,
        /// Strut angular velocities (6, 3), rad/s (eqs. 37–50).
        strut_omega,
        /// Strut angular accelerations (6, 3), rad/s² (eqs. 37–50).
        strut_alpha,
        /// Acceleration of each strut's part 1 (6, 3), m/s² (eq. 51).
        part1_acceleration,
        /// Acceleration of each strut's part 2 (6, 3), m/s² (eq. 52).
        part2_acceleration,
        /// The U joints' normal c_i (6, 3) (zero for S–S).
        u_normal,
    }
    optional {
        /// Friction torque (6, 3), N·m, on strut i at its platform joint (zero at a U joint).
        friction_platform,
        /// Friction torque (6, 3), N·m, on strut i at its base joint (zero at a U joint).
        friction_base,
        /// Angular velocity (6, 3) of strut i relative to the platform, ω_i − ω, rad/s.
        slip_platform,
        /// Angular velocity (6, 3) of strut i relative to the base, ω_i, rad/s.
        slip_base,
        /// n_i · (τ_ai + τ_bi) (6,) of an S–S strut, N·m: the axial friction moment the
        /// no-spin assumption leaves to whatever stops the strut spinning (zero with a U
        /// joint, which carries it).
        axial_residual,
        /// Σ τ · ω_r over the twelve joints, W (float, ≤ 0).
        friction_power,
        /// T_f (6,), the friction part of tau (eq. 108).
        T_f,
        /// The fixed point's iteration count (int).
        iterations,
        /// The fixed point's last relative change of the reactions (float).
        reaction_change,
    }
}

result_class! {
    /// The workspace check of one pose (`Machine.workspace_report`). Margins are negative
    /// beyond their limit and infinite where the machine sets none; joint angles are
    /// measured from home, where every joint is at the centre of its range.
    PyWorkspaceReport as "WorkspaceReport" {
        /// Whether the pose is inside every limit (bool).
        in_workspace,
        /// None inside, else the first limit broken: "stroke", "spherical_cone", "u_joint",
        /// "conditioning" or "formulation".
        reason,
        /// The 0-based index of the strut that breaks it, or None (always None for
        /// "conditioning" and "formulation").
        strut,
        /// Strut lengths (6,), m.
        lengths,
        /// Smallest distance of a strut length to the stroke's ends, m.
        stroke_margin,
        /// Angle of each spherical joint from home (6, 2), rad: (base, platform); NaN at a U
        /// joint.
        cone_angles,
        /// `limits.spherical_cone` minus the largest cone angle, rad.
        cone_margin,
        /// The two angles of each U joint from home (6, 2), rad: (turn about u_i, tilt); NaN
        /// for S–S struts.
        u_angles,
        /// Smallest distance of a U-joint angle to its range's ends, rad.
        u_margin,
        /// 2-norm condition number of J1⁻¹.
        cond_j1inv,
        /// log10(cond_j1inv_max / cond_j1inv): decades of conditioning left.
        cond_margin,
        /// |det T| − 1e-6: the distance from the angle convention's singular set.
        formulation_margin,
    }
    optional {}
}

result_class! {
    /// The machine's `[limits]` table (`Machine.limits`): each attribute None where the
    /// table does not set it. Joint angles are measured from home.
    PyLimits as "Limits" {}
    optional {
        /// Largest angle, rad, of a strut from its spherical joint's axis (float).
        spherical_cone,
        /// [[lo, hi], [lo, hi]], rad: the base U joints' turn about u_i and tilt.
        u_base,
        /// [[lo, hi], [lo, hi]], rad: the same for the platform U joints.
        u_platform,
        /// Largest condition number of J1⁻¹ inside the workspace (float).
        cond_j1inv_max,
    }
}

result_class! {
    /// How far a pose is from the two kinds of singularity (`Machine.singularity`, section
    /// 4.2): floats and bools for one pose, arrays of shape (N,) for a batch.
    PySingularityReport as "SingularityReport" {
        /// det J1⁻¹, m³.
        det_j1inv,
        /// 2-norm condition number of J1⁻¹, inf when singular.
        cond_j1inv,
        /// |det T|, the distance from the angle convention's singular set: |sin a2| for
        /// proper Euler sequences such as z-x-z, |cos a2| for Tait–Bryan ones such as x-y-z.
        formulation_margin,
        /// det J⁻¹ = det J1⁻¹ · det T.
        det_jinv,
        /// cond_j1inv > 1e8.
        near_configuration_singularity,
        /// formulation_margin < 1e-6.
        near_formulation_singularity,
    }
    optional {}
}

result_class! {
    /// The drive of every strut reduced to the strut axis (`Machine.actuator_model`, eqs.
    /// 83–85, 94–96), floats; eq. 82 reads M_a l̈ + V_a l̇ + K_a F = τ_m. The names are the
    /// paper's symbols.
    PyActuatorModel as "ActuatorModel" {
        /// M_a, kg·m (eq. 83).
        M_a,
        /// V_a, N·m·s/m (eq. 84).
        V_a,
        /// K_a, m (eq. 85).
        K_a,
        /// 2πn/p, motor radians per metre of strut (eq. 96).
        motor_per_length,
        /// The motor's torque constant K_t, N·m/A.
        K_t,
        /// The motor's back-EMF constant K_b, V·s/rad.
        K_b,
        /// The motor's resistance R, Ω.
        R,
        /// The motor's inductance L, H.
        L,
    }
    optional {}
}

result_class! {
    /// The longest RK4 step from a state (`Machine.step_limit`) and the mode that sets it.
    PyStepLimit as "StepLimit" {
        /// The longest stable step, s (inf if no mode limits it).
        dt_max,
        /// The eigenvalue of the mode that sets it (complex, 1/s).
        eigenvalue,
    }
    optional {}
}

/// A Python value for a result's attribute.
pub(crate) fn value<'py, T>(py: Python<'py>, v: T) -> PyResult<Py<PyAny>>
where
    T: IntoPyObject<'py>,
{
    let v = v.into_pyobject(py).map_err(Into::<PyErr>::into)?;
    Ok(v.into_bound().into_any().unbind())
}
