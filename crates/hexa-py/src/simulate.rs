//! The drives and the coupled system (section 9) as methods of `hexapod.Machine`.

use hexa_core::actuator::Drive;
use hexa_core::simulate::{state_derivative, State};
use hexa_core::Vector6;
use numpy::prelude::*;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{rows, Rows};
use crate::errors::{invalid_argument, to_pyerr};
use crate::machine::PyMachine;

#[pymethods]
impl PyMachine {
    /// The drive of every strut reduced to the strut axis (eqs. 83–85, 94–96), as a dict:
    /// `M_a` (kg·m, eq. 83), `V_a` (N·m·s/m, eq. 84), `K_a` (m, eq. 85), `motor_per_length`
    /// (2πn/p, rad/m, eq. 96), `K_t` (N·m/A), `K_b` (V·s/rad), `R` (Ω), `L` (H). Eq. 82 reads
    /// `M_a l̈ + V_a l̇ + K_a F = τ_m`. Raises `MissingTableError` without an `[actuator]`.
    fn actuator_model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = Drive::of(&self.inner, "actuator_model").map_err(|e| to_pyerr(py, e, None))?;
        let out = PyDict::new(py);
        out.set_item("M_a", d.m_a)?;
        out.set_item("V_a", d.v_a)?;
        out.set_item("K_a", d.k_a)?;
        out.set_item("motor_per_length", d.motor_per_length)?;
        out.set_item("K_t", d.k_t)?;
        out.set_item("K_b", d.k_b)?;
        out.set_item("R", d.resistance)?;
        out.set_item("L", d.inductance)?;
        Ok(out)
    }

    /// The state derivative ẋ = f(x, v) of the platform coupled to its drives (eqs. 90,
    /// 94–96): x = (q, q̇, i), shape (18,): the pose (m, rad, the machine's angle convention),
    /// its rates, the six motor currents (A); v the six motor voltages (V), shape (6,).
    /// Returns (q̇, q̈, di/dt), shape (18,). A batch x (N, 18) with v (N, 6) gives (N, 18),
    /// computed with the GIL released.
    ///
    /// q̈ solves eq. 90 in its symmetric positive-definite form
    /// (M + (M_a/K_a) J⁻ᵀJ⁻¹) q̈ = J⁻ᵀ(τ_m/K_a − (M_a/K_a)(dJ⁻¹/dt) q̇ − (V_a/K_a) l̇) − h
    /// with τ_m = K_t i, by Cholesky; L di/dt = v − R i − K_b θ̇_m (eq. 95). Needs mass
    /// properties and `[actuator]` (`MissingTableError`); raises `SingularError` on the
    /// angle convention's singular set or at a configuration singularity.
    fn state_derivative<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        match (rows::<18>(x, "x")?, rows::<6>(v, "v")?) {
            (Rows::One(x), Rows::One(v)) => {
                let xd = state_derivative(m, &State::from(x), &Vector6::from(v))
                    .map_err(|e| to_pyerr(py, e, None))?;
                Ok(PyArray1::from_slice(py, xd.as_slice()).into_any())
            }
            (Rows::Many(x), Rows::Many(v)) if x.len() == v.len() => {
                let n = x.len();
                let out = py
                    .detach(|| {
                        let mut out = Vec::with_capacity(18 * n);
                        for k in 0..n {
                            let xd = state_derivative(m, &State::from(x[k]), &Vector6::from(v[k]))
                                .map_err(|e| (k, e))?;
                            out.extend_from_slice(xd.as_slice());
                        }
                        Ok(out)
                    })
                    .map_err(|(k, e)| to_pyerr(py, e, Some(k)))?;
                Ok(PyArray1::from_vec(py, out).reshape([n, 18])?.into_any())
            }
            (x, v) => {
                let shape = |n: Option<usize>, w: usize| match n {
                    None => format!("({w},)"),
                    Some(n) => format!("({n}, {w})"),
                };
                Err(invalid_argument(
                    py,
                    "v",
                    format!(
                        "shape {} does not match x of shape {}",
                        shape(v.batch_len(), 6),
                        shape(x.batch_len(), 18)
                    ),
                ))
            }
        }
    }
}
