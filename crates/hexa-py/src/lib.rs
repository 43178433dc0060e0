//! `hexapod._core`: the Python bindings of `hexa-core`. Conversion and error mapping only;
//! every computation is the core's.
//!
//! Layout: [`convert`] (numpy in and out, the single-or-batch calling convention),
//! [`errors`] (exception classes and the one `HexaError → PyErr` mapping),
//! [`machine_file`] (the machine file as a dict), [`machine`] (the `Machine` class:
//! construction and properties) and [`kinematics`] (its kinematics methods and `FkResult`) and [`dynamics`] (its dynamics
//! methods).
//! Further method groups of `Machine` go in their own modules as further `#[pymethods]`
//! blocks (PyO3's `multiple-pymethods` feature).

use pyo3::prelude::*;

#[macro_use]
mod convert;
mod control;
mod drives;
mod dynamics;
mod errors;
mod kinematics;
mod machine;
mod machine_file;
mod record;
mod results;
mod simulate;
mod trajectory;
mod workspace;

/// The native module; import it as `hexapod` (the package re-exports everything here).
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "EXAMPLES",
        pyo3::types::PyTuple::new(m.py(), hexa_core::io::examples::EXAMPLES)?,
    )?;
    m.add_class::<machine::PyMachine>()?;
    m.add_class::<kinematics::PyFkResult>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_class::<record::PyRecord>()?;
    m.add_class::<results::PyInverseDynamicsDetails>()?;
    m.add_class::<results::PyWorkspaceReport>()?;
    m.add_class::<results::PyLimits>()?;
    m.add_class::<results::PySingularityReport>()?;
    m.add_class::<results::PyActuatorModel>()?;
    m.add_class::<results::PyStepLimit>()?;
    m.add_function(wrap_pyfunction!(trajectory::tilted_circle_placement, m)?)?;
    m.add_class::<control::PySensors>()?;
    m.add_class::<control::PyPid>()?;
    m.add_class::<control::PyPidDesign>()?;
    m.add_class::<control::PyComputedTorque>()?;
    m.add_function(wrap_pyfunction!(control::py_design_pid, m)?)?;
    m.add(
        "WORKSPACE_REASONS",
        pyo3::types::PyTuple::new(m.py(), hexa_core::kinematics::workspace::REASONS)?,
    )?;
    errors::register(m)?;
    Ok(())
}
