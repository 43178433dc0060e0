//! The machine file as a Python dict: the same tree as the TOML file (docs/machine-file.md).
//!
//! `dict → Machine` walks the Python tree into a `serde_json::Value` (numpy arrays and
//! scalars via `.tolist()`), deserializes it into [`MachineFile`] through
//! `serde_path_to_error`, so that a type error names the dotted path of the field
//! (`struts.part1.mass`), and validates it with the core. Non-finite floats are caught during
//! the walk (JSON has no NaN), with the same message the core gives for a TOML file.
//! `Machine → dict` serializes [`MachineFile`] and walks the value back into Python objects.

use hexa_core::io::machine_file::MachineFile;
use hexa_core::model::machine::LengthUnit;
use hexa_core::Machine;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

use crate::errors::{machine_file_error, IntoPyResult};

/// Deepest nesting accepted in a machine dict (the schema needs 4); guards against
/// self-referencing lists.
const MAX_DEPTH: usize = 16;

/// The pseudo-field of errors about the tree as a whole.
const ROOT: &str = "<root>";

fn field_name(path: &str) -> &str {
    if path.is_empty() {
        ROOT
    } else {
        path
    }
}

fn py_to_value(obj: &Bound<'_, PyAny>, path: &mut String, depth: usize) -> PyResult<Value> {
    let py = obj.py();
    if depth > MAX_DEPTH {
        return Err(machine_file_error(
            py,
            field_name(path),
            "nested too deeply",
        ));
    }
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::Number(i.into()));
        }
        // Beyond i64: as a float, which for |i| > 1.8e308 does not exist.
        let f: f64 = obj.extract().map_err(|_| {
            machine_file_error(py, field_name(path), "integer too large for a float")
        })?;
        return finite_number(py, f, path);
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return finite_number(py, f.value(), path);
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = Map::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.cast::<PyString>() else {
                return Err(machine_file_error(
                    py,
                    field_name(path),
                    &format!("keys must be strings, got {}", k.repr()?),
                ));
            };
            let key = key.to_str()?.to_owned();
            let len = path.len();
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(&key);
            let value = py_to_value(&v, path, depth + 1)?;
            path.truncate(len);
            map.insert(key, value);
        }
        return Ok(Value::Object(map));
    }
    let items: Option<Vec<Bound<'_, PyAny>>> = if let Ok(l) = obj.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else {
        None
    };
    if let Some(items) = items {
        let mut out = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let len = path.len();
            path.push_str(&format!("[{i}]"));
            out.push(py_to_value(item, path, depth + 1)?);
            path.truncate(len);
        }
        return Ok(Value::Array(out));
    }
    // numpy arrays and numpy scalars (and anything else array-like with the same method).
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        return py_to_value(&plain, path, depth + 1);
    }
    Err(machine_file_error(
        py,
        field_name(path),
        &format!(
            "unsupported value of type {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ),
    ))
}

fn finite_number(py: Python<'_>, f: f64, path: &str) -> PyResult<Value> {
    match Number::from_f64(f) {
        Some(n) => Ok(Value::Number(n)),
        None => Err(machine_file_error(
            py,
            field_name(path),
            &format!("not finite: {f}"),
        )),
    }
}

/// A `MachineFileError` at `field` unless `obj` is a dict ("expected {what}, got {type}").
fn expect_dict(obj: &Bound<'_, PyAny>, field: &str, what: &str) -> PyResult<()> {
    if obj.is_instance_of::<PyDict>() {
        return Ok(());
    }
    let got = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    Err(machine_file_error(
        obj.py(),
        field,
        &format!("expected {what}, got {got}"),
    ))
}

/// Builds and validates a machine from a schema dict.
pub(crate) fn machine_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Machine> {
    let py = obj.py();
    expect_dict(obj, ROOT, "a dict")?;
    let mut path = String::new();
    let value = py_to_value(obj, &mut path, 0)?;
    let file: MachineFile = serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let mut message = e.into_inner().to_string();
        if message.starts_with("data did not match any variant of untagged enum JointsFile") {
            message =
                "expected a joint code (\"US\", \"SU\" or \"SS\") or a list of six".to_owned();
        }
        machine_file_error(
            py,
            &hexa_core::io::machine_file::error_field(&path, &message),
            &message,
        )
    })?;
    file.to_machine().py_err(py)
}

fn value_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64().filter(|_| !n.is_f64()) {
                i.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let out = PyList::empty(py);
            for item in items {
                out.append(value_to_py(py, item)?)?;
            }
            out.into_any()
        }
        Value::Object(map) => {
            let out = PyDict::new(py);
            for (k, item) in map {
                out.set_item(k, value_to_py(py, item)?)?;
            }
            out.into_any()
        }
    })
}

/// The schema dict of `m` (plain Python floats, strings and lists), its lengths in `units`.
pub(crate) fn machine_to_py<'py>(
    py: Python<'py>,
    m: &Machine,
    units: Option<LengthUnit>,
) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(MachineFile::from_machine_in(m, units))
        .map_err(|e| machine_file_error(py, ROOT, &format!("cannot be serialized: {e}")))?;
    value_to_py(py, &value)
}

/// One table of the schema dict of `m`, by its JSON pointer (`"/struts/part1"`), in SI
/// units whatever the file's `units` (the properties of `Machine` are SI).
pub(crate) fn machine_table_to_py<'py>(
    py: Python<'py>,
    m: &Machine,
    pointer: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(MachineFile::from_machine_si(m))
        .map_err(|e| machine_file_error(py, ROOT, &format!("cannot be serialized: {e}")))?;
    match value.pointer(pointer) {
        Some(v) => value_to_py(py, v),
        None => Err(machine_file_error(py, pointer, "no such table")),
    }
}

/// The table `name` of the machine file (`"friction"`, `"actuator"`, `"limits"`) from the
/// dict `given`, its keys over those of `m`'s own table (SI, as the properties of `Machine`
/// are): a partial dict changes only its keys. A type error or an unknown key names the
/// dotted field (`friction.coefficient`).
pub(crate) fn table_from_py<T: serde::de::DeserializeOwned>(
    m: &Machine,
    name: &str,
    given: &Bound<'_, PyAny>,
) -> PyResult<T> {
    let py = given.py();
    expect_dict(given, name, &format!("a dict of the [{name}] table's keys"))?;
    let mut path = name.to_owned();
    let Value::Object(new) = py_to_value(given, &mut path, 1)? else {
        return Err(machine_file_error(py, name, "expected a dict"));
    };
    let current = serde_json::to_value(MachineFile::from_machine_si(m))
        .map_err(|e| machine_file_error(py, ROOT, &format!("cannot be serialized: {e}")))?;
    let mut table = match current.get(name) {
        Some(Value::Object(t)) => t.clone(),
        _ => Map::new(),
    };
    table.extend(new);
    serde_path_to_error::deserialize(Value::Object(table)).map_err(|e| {
        let path = e.path().to_string();
        let message = e.into_inner().to_string();
        let inner = hexa_core::io::machine_file::error_field(&path, &message);
        let field = if inner == ROOT {
            name.to_owned()
        } else {
            format!("{name}.{inner}")
        };
        machine_file_error(py, &field, &message)
    })
}
