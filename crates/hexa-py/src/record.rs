//! `hexapod.Record`: the named arrays a feed-forward or a simulation returns.

use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A result record: named arrays, read as attributes (`r.voltage`) or as a mapping
/// (`r["voltage"]`, `r.keys()`).
#[pyclass(name = "Record", module = "hexapod", frozen)]
#[derive(Debug)]
pub(crate) struct PyRecord {
    fields: Py<PyDict>,
}

#[pymethods]
impl PyRecord {
    /// A record of the named arrays in `fields` (a dict, copied).
    #[new]
    fn py_new(fields: &Bound<'_, PyDict>) -> PyResult<Self> {
        Ok(Self::new(fields.copy()?))
    }

    /// Pickling: the fields' dict.
    fn __reduce__<'py>(&self, py: Python<'py>) -> (Bound<'py, PyAny>, (Bound<'py, PyDict>,)) {
        (
            py.get_type::<PyRecord>().into_any(),
            (self.fields.bind(py).clone(),),
        )
    }

    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.fields.bind(py).get_item(name)?.ok_or_else(|| {
            pyo3::exceptions::PyAttributeError::new_err(format!("record has no field {name:?}"))
        })
    }

    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.fields
            .bind(py)
            .get_item(name)?
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(name.to_owned()))
    }

    fn __contains__(&self, py: Python<'_>, name: &str) -> PyResult<bool> {
        self.fields.bind(py).contains(name)
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.fields.bind(py).len()
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self
            .fields
            .bind(py)
            .keys()
            .into_any()
            .try_iter()?
            .into_any())
    }

    /// The field names.
    fn keys<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.fields.bind(py).keys().into_any())
    }

    /// The fields as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> Bound<'py, PyDict> {
        self.fields.bind(py).clone()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let keys: Vec<String> = self
            .fields
            .bind(py)
            .keys()
            .iter()
            .map(|k| k.to_string())
            .collect();
        Ok(format!("Record({})", keys.join(", ")))
    }
}

impl PyRecord {
    pub(crate) fn new(fields: Bound<'_, PyDict>) -> Self {
        Self {
            fields: fields.unbind(),
        }
    }
}
