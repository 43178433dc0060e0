//! `hexapod.control`: the core's sensors, PID (with its gain design) and computed-torque
//! controllers as Python classes, and a Python controller (any object with `period` and
//! `update`) as a core `Controller`.

use hexa_core::control::computed_torque::ComputedTorque;
use hexa_core::control::controller::{Controller, Measurement};
use hexa_core::control::design::{design_pid, PidDesign};
use hexa_core::control::pid::{Pid, PidFeedForward, PidGains};
use hexa_core::control::sensors::{RateSensor, Sensors};
use hexa_core::motion::trajectory::Sample;
use hexa_core::{HexaError, JointModel, Vector6};
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{joint_model, rows, Rows};
use crate::errors::{invalid_argument, non_finite, IntoPyResult};
use crate::machine::PyMachine;

/// A whole number from 0 to `most` (said in the message), or the error naming `name`.
pub(crate) fn whole(obj: &Bound<'_, PyAny>, name: &str, most: &str) -> PyResult<u64> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(invalid_argument(
            obj.py(),
            name,
            format!("must be an integer, got {obj}"),
        ));
    }
    obj.extract::<u64>().map_err(|_| {
        let got = obj
            .repr()
            .map_or_else(|_| "?".to_owned(), |r| r.to_string());
        invalid_argument(
            obj.py(),
            name,
            format!("must be an integer from 0 to {most}, got {got}"),
        )
    })
}

/// A float for all six, or six numbers.
fn six(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector6> {
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(Vector6::from_element(x));
    }
    match rows::<6>(obj, name) {
        Ok(Rows::One(v)) => Ok(Vector6::from(v)),
        _ => Err(invalid_argument(
            obj.py(),
            name,
            "expected a number or shape (6,)".to_owned(),
        )),
    }
}

fn out6<'py>(py: Python<'py>, v: &Vector6) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// The sensors a controller reads: strut-length encoders of `resolution` m per count (0:
/// exact), strut rates `"ideal"` or by backward `"difference"` of the quantized lengths
/// (the first sample reads 0), Gaussian noise of standard deviations `length_noise` (m,
/// before quantization), `rate_noise` (m/s) and `current_noise` (A) from a generator seeded
/// by `seed` (the same seed gives the same record bit for bit), and a `delay` of whole
/// samples (at most 64) before the controller sees a measurement (the first one is repeated
/// until then).
#[pyclass(name = "Sensors", module = "hexapod.control", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PySensors {
    pub(crate) inner: Sensors,
}

#[pymethods]
impl PySensors {
    #[new]
    #[pyo3(signature = (resolution = 0.0, rates = "ideal", length_noise = 0.0, rate_noise = 0.0, current_noise = 0.0, seed = None, delay = None))]
    #[allow(clippy::too_many_arguments)]
    fn py_new(
        py: Python<'_>,
        resolution: f64,
        rates: &str,
        length_noise: f64,
        rate_noise: f64,
        current_noise: f64,
        seed: Option<&Bound<'_, PyAny>>,
        delay: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let rates = match rates {
            "ideal" => RateSensor::Ideal,
            "difference" => RateSensor::Difference,
            other => {
                return Err(invalid_argument(
                    py,
                    "rates",
                    format!("expected \"ideal\" or \"difference\", got {other:?}"),
                ))
            }
        };
        let seed = seed.map_or(Ok(0), |s| whole(s, "seed", "2**64 - 1"))?;
        let delay = delay.map_or(Ok(0), |d| whole(d, "delay", "64"))?;
        let delay = usize::try_from(delay).unwrap_or(usize::MAX);
        let inner = Sensors {
            resolution,
            rates,
            length_noise,
            rate_noise,
            current_noise,
            seed,
            delay,
        };
        inner.check().py_err(py)?;
        Ok(Self { inner })
    }

    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.resolution
    }
    #[getter]
    fn rates(&self) -> &'static str {
        match self.inner.rates {
            RateSensor::Ideal => "ideal",
            RateSensor::Difference => "difference",
        }
    }
    #[getter]
    fn length_noise(&self) -> f64 {
        self.inner.length_noise
    }
    #[getter]
    fn rate_noise(&self) -> f64 {
        self.inner.rate_noise
    }
    #[getter]
    fn current_noise(&self) -> f64 {
        self.inner.current_noise
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    #[getter]
    fn delay(&self) -> usize {
        self.inner.delay
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Sensors(resolution={}, rates={:?}, length_noise={}, rate_noise={}, \
             current_noise={}, seed={}, delay={})",
            s.resolution,
            self.rates(),
            s.length_noise,
            s.rate_noise,
            s.current_noise,
            s.seed,
            s.delay
        )
    }
}

/// A PID design from the drive linearized at home (`design_pid`): the gains, the poles it
/// predicts per mode of the reflected inertia, and what it assumed.
#[pyclass(name = "PidDesign", module = "hexapod.control", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyPidDesign {
    inner: PidDesign,
}

#[pymethods]
impl PyPidDesign {
    /// Proportional gain, V/m.
    #[getter]
    fn kp(&self) -> f64 {
        self.inner.kp
    }
    /// Integral gain, V/(m s).
    #[getter]
    fn ki(&self) -> f64 {
        self.inner.ki
    }
    /// Derivative gain, V s/m.
    #[getter]
    fn kd(&self) -> f64 {
        self.inner.kd
    }
    /// The bandwidth asked for, rad/s.
    #[getter]
    fn bandwidth(&self) -> f64 {
        self.inner.bandwidth
    }
    /// The damping asked for.
    #[getter]
    fn damping(&self) -> f64 {
        self.inner.damping
    }
    /// The reflected inertia designed for (the heaviest of the six modes'), kg m.
    #[getter]
    fn inertia(&self) -> f64 {
        self.inner.inertia
    }
    /// The smallest and largest of the six modes' reflected inertias at home, kg m.
    #[getter]
    fn inertia_range(&self) -> (f64, f64) {
        (self.inner.modes[0], self.inner.modes[5])
    }
    /// The six modes' reflected inertias at home, ascending, kg m.
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.modes)
    }
    /// (6, 4) complex: per mode, the closed loop's four poles with these gains, 1/s.
    #[getter]
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<numpy::Complex64>>> {
        let flat: Vec<numpy::Complex64> = self
            .inner
            .poles
            .iter()
            .flatten()
            .map(|c| numpy::Complex64::new(c.re, c.im))
            .collect();
        PyArray1::from_vec(py, flat).reshape([6, 4])
    }
    /// Whether the second pole pair is placed as two real poles (else kd = 0).
    #[getter]
    fn second_pair_real(&self) -> bool {
        self.inner.second_pair_real
    }
    /// What the design assumed, in words.
    #[getter]
    fn assumptions(&self) -> String {
        self.inner.assumptions()
    }

    fn __repr__(&self) -> String {
        format!(
            "PidDesign(kp={}, ki={}, kd={}, bandwidth={}, damping={})",
            self.inner.kp, self.inner.ki, self.inner.kd, self.inner.bandwidth, self.inner.damping
        )
    }
}

/// PID gains that put the closed loop's dominant pole pair at `bandwidth` rad/s with
/// `damping`, from each strut's drive linearized at home with the platform reflected onto
/// it (see `PidDesign.assumptions`). Raises `HexapodError` for a bandwidth the drive cannot
/// reach with a PID.
#[pyfunction]
#[pyo3(name = "design_pid", signature = (model, bandwidth, damping = 0.7))]
pub(crate) fn py_design_pid(
    py: Python<'_>,
    model: &PyMachine,
    bandwidth: f64,
    damping: f64,
) -> PyResult<PyPidDesign> {
    Ok(PyPidDesign {
        inner: design_pid(&model.inner, bandwidth, damping).py_err(py)?,
    })
}

fn feedforward(py: Python<'_>, name: &str, friction: bool) -> PyResult<PidFeedForward> {
    match (name, friction) {
        ("none", false) => Ok(PidFeedForward::None),
        ("drive", false) => Ok(PidFeedForward::Drive),
        ("model", f) => Ok(PidFeedForward::Model(joint_model(f))),
        ("none" | "drive", true) => Err(invalid_argument(
            py,
            "friction",
            "applies to feedforward=\"model\" only".to_owned(),
        )),
        (other, _) => Err(invalid_argument(
            py,
            "feedforward",
            format!("expected \"none\", \"drive\" or \"model\", got {other:?}"),
        )),
    }
}

/// A PID per strut on the strut-length error `e = l_ref − l`: `v = kp e + ki ∫e + kd ė +
/// feed-forward`, gains in V/m, V/(m s), V s/m (a number for all six struts, or six).
/// `feedforward`: `"none"`; `"drive"`, each drive alone along the reference strut motion
/// (`(R/K_t)(M_a l̈ + V_a l̇) + K_b θ̇_m`, no platform); or `"model"`, the full section 9
/// feed-forward voltage of `model`, with the joint friction of section 10 when
/// `friction=True`. The integral holds while the model's amplifier (`voltage_max`,
/// `current_max`) would cut the command the way the error pushes (anti-windup). `model` is
/// the machine the controller believes in; the plant it drives may differ.
#[pyclass(name = "Pid", module = "hexapod.control", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyPid {
    pub(crate) inner: Pid,
    design: Option<PidDesign>,
}

#[pymethods]
impl PyPid {
    #[new]
    #[pyo3(signature = (model, period, kp, ki, kd, feedforward = "none", friction = false))]
    #[allow(clippy::too_many_arguments)]
    fn py_new(
        py: Python<'_>,
        model: &PyMachine,
        period: f64,
        kp: &Bound<'_, PyAny>,
        ki: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        feedforward: &str,
        friction: bool,
    ) -> PyResult<Self> {
        let gains = PidGains {
            kp: six(kp, "kp")?,
            ki: six(ki, "ki")?,
            kd: six(kd, "kd")?,
        };
        let ff = self::feedforward(py, feedforward, friction)?;
        Ok(Self {
            inner: Pid::new(&model.inner, period, gains, ff).py_err(py)?,
            design: None,
        })
    }

    /// A PID whose gains `design_pid(model, bandwidth, damping)` chose (kept as `.design`).
    #[staticmethod]
    #[pyo3(signature = (model, period, bandwidth, damping = 0.7, feedforward = "none", friction = false))]
    fn designed(
        py: Python<'_>,
        model: &PyMachine,
        period: f64,
        bandwidth: f64,
        damping: f64,
        feedforward: &str,
        friction: bool,
    ) -> PyResult<Self> {
        let design = design_pid(&model.inner, bandwidth, damping).py_err(py)?;
        let ff = self::feedforward(py, feedforward, friction)?;
        Ok(Self {
            inner: Pid::new(&model.inner, period, design.gains(), ff).py_err(py)?,
            design: Some(design),
        })
    }

    /// Sample period, s.
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }
    /// (6,) proportional gains, V/m.
    #[getter]
    fn kp<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out6(py, &self.inner.gains().kp)
    }
    /// (6,) integral gains, V/(m s).
    #[getter]
    fn ki<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out6(py, &self.inner.gains().ki)
    }
    /// (6,) derivative gains, V s/m.
    #[getter]
    fn kd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out6(py, &self.inner.gains().kd)
    }
    /// "none", "drive" or "model".
    #[getter]
    fn feedforward(&self) -> &'static str {
        match self.inner.feedforward() {
            PidFeedForward::None => "none",
            PidFeedForward::Drive => "drive",
            PidFeedForward::Model(_) => "model",
        }
    }
    /// Whether the model feed-forward has joint friction.
    #[getter]
    fn friction(&self) -> bool {
        self.inner.feedforward() == PidFeedForward::Model(JointModel::Coulomb)
    }
    /// The design that chose the gains (`Pid.designed`), else None.
    #[getter]
    fn design(&self) -> Option<PyPidDesign> {
        self.design.clone().map(|inner| PyPidDesign { inner })
    }
    /// The controller's model.
    #[getter]
    fn model(&self) -> PyMachine {
        PyMachine {
            inner: self.inner.model().clone(),
        }
    }

    fn __repr__(&self) -> String {
        let g = self.inner.gains();
        format!(
            "Pid(period={}, kp={}, ki={}, kd={}, feedforward={:?}, friction={})",
            self.inner.period(),
            g.kp[0],
            g.ki[0],
            g.kd[0],
            self.feedforward(),
            if self.friction() { "True" } else { "False" }
        )
    }
}

/// Computed torque in task space: the pose by forward kinematics of the measured lengths
/// (warm-started from the last sample), its rates through J, the commanded acceleration
/// `q̈_ref + Kd (q̇_ref − q̇) + Kp (q_ref − q)` with `Kp = bandwidth²`, `Kd = 2 damping
/// bandwidth` per task axis (a number for all six, or six, in the order of q), the strut
/// forces of `model`'s inverse dynamics (with its joint friction when `friction=True`:
/// friction compensation), the drive inverse to motor torques and currents, and the voltage
/// of a deadbeat current loop on the measured currents (docs/control.md).
#[pyclass(name = "ComputedTorque", module = "hexapod.control", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyComputedTorque {
    pub(crate) inner: ComputedTorque,
}

#[pymethods]
impl PyComputedTorque {
    #[new]
    #[pyo3(signature = (model, period, bandwidth, damping = None, friction = false))]
    fn py_new(
        py: Python<'_>,
        model: &PyMachine,
        period: f64,
        bandwidth: &Bound<'_, PyAny>,
        damping: Option<&Bound<'_, PyAny>>,
        friction: bool,
    ) -> PyResult<Self> {
        let w = six(bandwidth, "bandwidth")?;
        let z = match damping {
            None => Vector6::from_element(1.0),
            Some(d) => six(d, "damping")?,
        };
        Ok(Self {
            inner: ComputedTorque::new(&model.inner, period, &w, &z, joint_model(friction))
                .py_err(py)?,
        })
    }

    /// Sample period, s.
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }
    /// (6,) Kp, 1/s², per task axis.
    #[getter]
    fn kp<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out6(py, self.inner.kp())
    }
    /// (6,) Kd, 1/s, per task axis.
    #[getter]
    fn kd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out6(py, self.inner.kd())
    }
    /// Whether its inverse dynamics has joint friction (friction compensation).
    #[getter]
    fn friction(&self) -> bool {
        self.inner.joints() == JointModel::Coulomb
    }
    /// The controller's model.
    #[getter]
    fn model(&self) -> PyMachine {
        PyMachine {
            inner: self.inner.model().clone(),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "ComputedTorque(period={}, kp={}, kd={}, friction={})",
            self.inner.period(),
            self.inner.kp()[0],
            self.inner.kd()[0],
            if self.friction() { "True" } else { "False" }
        )
    }
}

/// A controller written in Python: `obj.update(t, lengths, length_rates, currents)` →
/// (6,) voltages, called once per `period`. Its exception is kept in `raised` (and the run
/// stops there).
pub(crate) struct PyController<'a, 'py> {
    pub(crate) obj: Bound<'py, PyAny>,
    pub(crate) period: f64,
    pub(crate) raised: &'a mut Option<PyErr>,
}

impl PyController<'_, '_> {
    fn fail(&mut self, e: PyErr) -> HexaError {
        let py = self.obj.py();
        let interrupt = e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py);
        self.raised.get_or_insert(e);
        if interrupt {
            HexaError::Interrupted
        } else {
            HexaError::InvalidArgument {
                argument: "controller",
                message: "its update or reset raised".to_owned(),
            }
        }
    }

    fn call(&self, t: f64, meas: &Measurement) -> PyResult<Vector6> {
        let py = self.obj.py();
        let v = self.obj.call_method1(
            "update",
            (
                t,
                out6(py, &meas.lengths),
                out6(py, &meas.length_rates),
                out6(py, &meas.currents),
            ),
        )?;
        let shape = || -> String {
            v.getattr("shape")
                .and_then(|s| s.str().map(|s| s.to_string()))
                .unwrap_or_else(|_| v.get_type().name().map_or("?".into(), |n| n.to_string()))
        };
        match rows::<6>(&v, "controller") {
            Ok(Rows::One(x)) => match x.iter().position(|e| !e.is_finite()) {
                None => Ok(Vector6::from(x)),
                Some(j) => Err(non_finite(py, "controller", None, j, x[j])),
            },
            _ => Err(invalid_argument(
                py,
                "controller",
                format!(
                    "update(t, lengths, length_rates, currents) returned {} at t = {t}; \
                     expected six voltages, shape (6,)",
                    shape()
                ),
            )),
        }
    }
}

impl Controller for PyController<'_, '_> {
    fn period(&self) -> f64 {
        self.period
    }

    /// Calls the object's `reset()` when it has one (a controller that keeps state between
    /// runs, as `control.Lqr`'s estimate), once before the first update.
    fn reset(
        &mut self,
        _t: f64,
        _reference: &Sample,
        _meas: &Measurement,
    ) -> hexa_core::Result<()> {
        match self.obj.hasattr("reset") {
            Ok(false) => Ok(()),
            Ok(true) => match self.obj.call_method0("reset") {
                Ok(_) => Ok(()),
                Err(e) => Err(self.fail(e)),
            },
            Err(e) => Err(self.fail(e)),
        }
    }

    fn update(
        &mut self,
        t: f64,
        _reference: &Sample,
        meas: &Measurement,
        v: &mut Vector6,
    ) -> hexa_core::Result<()> {
        match self.call(t, meas) {
            Ok(x) => {
                *v = x;
                Ok(())
            }
            Err(e) => Err(self.fail(e)),
        }
    }
}
