//! The Python exception classes and the one place where a [`HexaError`] becomes a `PyErr`.
//!
//! Every exception the package raises for bad input or an impossible computation is a
//! `HexapodError`, which subclasses `ValueError` (as pydantic-core's `ValidationError` does).
//! The numbers that explain an error are set as attributes on the exception instance, so
//! callers can act on them without parsing the message. Errors raised inside a batch call
//! carry the failing row in `row` and say it in the message (`"row 17: …"`); `row` is `None`
//! for single calls.

use hexa_core::HexaError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::{create_exception, intern, PyTypeInfo};

create_exception!(
    hexapod,
    HexapodError,
    PyValueError,
    "Base class of every hexapod error; a ValueError.\n\nAttributes (None where they do not apply): `row` (int): the row of a batch call that failed; `argument` (str): the argument at fault; `index` (int) and `value` (float): the position and value of a non-finite element; `what` (str): the quantity that overflowed (e.g. \"strut length\") when the inputs were finite but a result was not. Row and strut numbers count from 0, as array indices do (the command line counts from 1)."
);
create_exception!(
    hexapod,
    MachineFileError,
    HexapodError,
    "A machine file or dict is invalid.\n\nAttributes: `field` (str): dotted path of the field, e.g. `platform.mass` or `base.points[3]`."
);
create_exception!(
    hexapod,
    StrutOutOfRangeError,
    HexapodError,
    "A strut length lies outside the stroke limits.\n\nAttributes: `strut` (int, 0..5), `length`, `min`, `max` (m)."
);
create_exception!(
    hexapod,
    SingularError,
    HexapodError,
    "A matrix to be solved with is singular or nearly so.\n\nAttributes: `what` (str), `measure` (float), `threshold` (float)."
);
create_exception!(
    hexapod,
    DegenerateStrutError,
    HexapodError,
    "A strut has (near) zero length, so its direction is undefined.\n\nAttributes: `strut` (int, 0..5), `length` (m)."
);
create_exception!(
    hexapod,
    NotConvergedError,
    HexapodError,
    "An iteration stopped at its cap without meeting its tolerance.\n\nRaised by iterations that have no usable partial result; `Machine.fk` instead returns its last iterate with `FkResult.converged` False.\n\nAttributes: `iterations` (int), `residual` (float)."
);
create_exception!(
    hexapod,
    MissingTableError,
    HexapodError,
    "The machine lacks a table that the method needs: a kinematics-only machine file has no mass properties, `[actuator]` or `[friction]` table.\n\nAttributes: `table` (str): what is missing, \"mass properties\", \"[actuator]\" or \"[friction]\"; `method` (str): the method that needs it."
);
create_exception!(
    hexapod,
    UJointSingularError,
    HexapodError,
    "A strut axis has come too close to the fixed axis of its universal joint.\n\nAttributes: `strut` (int, 0..5), `measure` (|n_i . c_i|), `threshold`."
);

create_exception!(
    hexapod,
    MachineWarning,
    pyo3::exceptions::PyUserWarning,
    "A valid machine with a number that is probably not what its file meant (lengths in the wrong unit, gravity in mm/s^2, ...): the message names the field and what was probably meant. `Machine.warnings` lists them."
);

/// Registers the exception classes on the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // Class-level defaults, so that these are None on every instance that does not set them.
    let base = py.get_type::<HexapodError>();
    for name in ["row", "argument", "index", "value", "what"] {
        base.setattr(name, py.None())?;
    }
    m.add("HexapodError", py.get_type::<HexapodError>())?;
    m.add("MachineWarning", py.get_type::<MachineWarning>())?;
    m.add("MachineFileError", py.get_type::<MachineFileError>())?;
    m.add(
        "StrutOutOfRangeError",
        py.get_type::<StrutOutOfRangeError>(),
    )?;
    m.add("SingularError", py.get_type::<SingularError>())?;
    m.add(
        "DegenerateStrutError",
        py.get_type::<DegenerateStrutError>(),
    )?;
    m.add("NotConvergedError", py.get_type::<NotConvergedError>())?;
    m.add("UJointSingularError", py.get_type::<UJointSingularError>())?;
    m.add("MissingTableError", py.get_type::<MissingTableError>())?;
    Ok(())
}

/// An attribute value set on an exception instance.
pub(crate) enum Attr {
    Int(usize),
    Float(f64),
    Str(String),
}

/// Builds an exception of class `T` with `message` and the given attributes (plus `row`).
fn raise<T: PyTypeInfo>(
    py: Python<'_>,
    message: String,
    row: Option<usize>,
    attrs: &[(&str, Attr)],
) -> PyErr {
    let message = match row {
        Some(r) => format!("row {r}: {message}"),
        None => message,
    };
    let err = PyErr::from_type(T::type_object(py), message);
    let value = err.value(py);
    // Setting an attribute on a fresh exception instance cannot fail in practice; if it ever
    // did, the exception with its message is still the right thing to raise.
    if let Some(r) = row {
        let _ = value.setattr(intern!(py, "row"), r);
    }
    for (name, attr) in attrs {
        let _ = match attr {
            Attr::Int(v) => value.setattr(*name, *v),
            Attr::Float(v) => value.setattr(*name, *v),
            Attr::Str(v) => value.setattr(*name, v.as_str()),
        };
    }
    err
}

/// A `HexapodError` about a non-finite element of an argument given at the Python
/// boundary: `argument`, `index` (within its row), `value` and, in a batch, `row` are set
/// on the instance, as for the core's own check.
pub(crate) fn non_finite(
    py: Python<'_>,
    argument: &str,
    row: Option<usize>,
    index: usize,
    value: f64,
) -> PyErr {
    let at = match row {
        Some(r) => format!("[{r}][{index}]"),
        None => format!("[{index}]"),
    };
    non_finite_said(
        py,
        argument,
        row,
        index,
        value,
        format!("{argument}: {at} is not finite ({value})"),
    )
}

/// [`non_finite`] with its own message.
pub(crate) fn non_finite_said(
    py: Python<'_>,
    argument: &str,
    row: Option<usize>,
    index: usize,
    value: f64,
    message: String,
) -> PyErr {
    let err = raise::<HexapodError>(
        py,
        message,
        None,
        &[
            ("argument", Attr::Str(argument.to_owned())),
            ("index", Attr::Int(index)),
            ("value", Attr::Float(value)),
        ],
    );
    if let Some(r) = row {
        let _ = err.value(py).setattr(intern!(py, "row"), r);
    }
    err
}

/// A `HexapodError` about an argument given at the Python boundary (wrong shape, wrong type,
/// out-of-range option); `argument` is set on the instance.
pub(crate) fn invalid_argument(py: Python<'_>, argument: &str, message: String) -> PyErr {
    raise::<HexapodError>(
        py,
        format!("{argument}: {message}"),
        None,
        &[("argument", Attr::Str(argument.to_owned()))],
    )
}

/// A `MachineFileError` naming `field`.
pub(crate) fn machine_file_error(py: Python<'_>, field: &str, message: &str) -> PyErr {
    raise::<MachineFileError>(
        py,
        format!("{field}: {message}"),
        None,
        &[("field", Attr::Str(field.to_owned()))],
    )
}

/// The one mapping from core errors to Python exceptions. `row` is the failing row of a
/// batch call (`None` for a single call).
pub(crate) fn to_pyerr(py: Python<'_>, err: HexaError, row: Option<usize>) -> PyErr {
    let message = err.to_string();
    match err {
        HexaError::NonFinite {
            argument,
            index,
            value,
        } => raise::<HexapodError>(
            py,
            message,
            row,
            &[
                ("argument", Attr::Str(argument.to_owned())),
                ("index", Attr::Int(index)),
                ("value", Attr::Float(value)),
            ],
        ),
        HexaError::StrutOutOfRange {
            strut,
            length,
            min,
            max,
        } => raise::<StrutOutOfRangeError>(
            py,
            message,
            row,
            &[
                ("strut", Attr::Int(strut)),
                ("length", Attr::Float(length)),
                ("min", Attr::Float(min)),
                ("max", Attr::Float(max)),
            ],
        ),
        HexaError::DegenerateStrut {
            strut,
            length,
            threshold,
        } => raise::<DegenerateStrutError>(
            py,
            message,
            row,
            &[
                ("strut", Attr::Int(strut)),
                ("length", Attr::Float(length)),
                ("threshold", Attr::Float(threshold)),
            ],
        ),
        HexaError::Singular {
            what,
            measure,
            threshold,
        } => raise::<SingularError>(
            py,
            message,
            row,
            &[
                ("what", Attr::Str(what.to_owned())),
                ("measure", Attr::Float(measure)),
                ("threshold", Attr::Float(threshold)),
            ],
        ),
        HexaError::UJointSingular {
            strut,
            measure,
            threshold,
        } => raise::<UJointSingularError>(
            py,
            message,
            row,
            &[
                ("strut", Attr::Int(strut)),
                ("measure", Attr::Float(measure)),
                ("threshold", Attr::Float(threshold)),
            ],
        ),
        HexaError::NotConverged {
            iterations,
            residual,
            ..
        } => raise::<NotConvergedError>(
            py,
            message,
            row,
            &[
                ("iterations", Attr::Int(iterations)),
                ("residual", Attr::Float(residual)),
            ],
        ),
        HexaError::InvalidArgument { argument, .. } => raise::<HexapodError>(
            py,
            message,
            row,
            &[("argument", Attr::Str(argument.to_owned()))],
        ),
        HexaError::NonFiniteResult { what } => {
            raise::<HexapodError>(py, message, row, &[("what", Attr::Str(what.to_owned()))])
        }
        // The machine lacks the table, whatever row a batch was at.
        HexaError::MissingTable { table, method } => raise::<MissingTableError>(
            py,
            message,
            None,
            &[
                ("table", Attr::Str(table.to_owned())),
                ("method", Attr::Str(method.to_owned())),
            ],
        ),
        HexaError::MachineFile { field, .. } => {
            raise::<MachineFileError>(py, message, row, &[("field", Attr::Str(field))])
        }
        // `HexaError` is non-exhaustive: a variant added to the core later still maps onto
        // the base class with its message until it gets a class of its own.
        _ => raise::<HexapodError>(py, message, row, &[]),
    }
}

/// `Result<T, HexaError>` → `PyResult<T>` for single calls.
pub(crate) trait IntoPyResult<T> {
    /// Maps the error with [`to_pyerr`], `row = None`.
    fn py_err(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for hexa_core::Result<T> {
    #[inline]
    fn py_err(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_pyerr(py, e, None))
    }
}
