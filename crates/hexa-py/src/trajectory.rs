//! `hexapod.Trajectory`: the core's trajectories (circle, line, dwell, the spline through
//! samples, chains) with their exact `q, q̇, q̈, q⃛`, sampled from numpy.

use hexa_core::motion::side::Side;
use hexa_core::motion::trajectory::{Profile, Trajectory};
use hexa_core::{Vector3, Vector6};
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{one_row, rows, Rows};
use crate::errors::{invalid_argument, IntoPyResult};

/// A trajectory of the platform: q(t) with its exact rates, accelerations and jerks.
/// Build one with `hexapod.trajectory.circle`, `line`, `dwell`, `tilted_circle`,
/// `from_samples` or `from_csv`; chain them with `a.then(b)`. Times in s; poses in the angle convention of the machine they are
/// used with.
#[pyclass(name = "Trajectory", module = "hexapod", frozen)]
#[derive(Debug)]
pub(crate) struct PyTrajectory {
    pub(crate) inner: Trajectory,
    /// How it was built, for pickling: its constructor calls and `then`s in postfix order
    /// (`a.then(b.then(c))` is `a b c then then`), replayed by `Trajectory._rebuild` with
    /// the same nesting, so that the sums of switch times round the same and the trajectory
    /// comes back bit for bit.
    recipe: Vec<Op>,
}

/// One operation of a recipe.
#[derive(Debug)]
enum Op {
    /// A constructor call: its name and its arguments as checked, e.g.
    /// `("dwell", [q0, …, q5], duration)`, replayed by calling that constructor again.
    Call(Py<PyTuple>),
    /// The two trajectories built last, chained.
    Then,
}

impl Op {
    fn copy(&self, py: Python<'_>) -> Self {
        match self {
            Op::Call(call) => Op::Call(call.clone_ref(py)),
            Op::Then => Op::Then,
        }
    }
}

impl PyTrajectory {
    /// The trajectory a constructor built, with `call` (its name and arguments) as its
    /// recipe.
    fn made<'py>(
        py: Python<'py>,
        built: hexa_core::Result<Trajectory>,
        call: Bound<'py, PyTuple>,
    ) -> PyResult<Self> {
        let inner = built.py_err(py)?;
        Ok(Self {
            inner,
            recipe: vec![Op::Call(call.unbind())],
        })
    }
}

/// The profile of `speed`, `accel` and, for the jerk-limited double-S, `jerk`.
pub(crate) fn profile(speed: f64, accel: f64, jerk: Option<f64>) -> Profile {
    match jerk {
        None => Profile::Trapezoid { speed, accel },
        Some(jerk) => Profile::DoubleS { speed, accel, jerk },
    }
}

pub(crate) fn side(py: Python<'_>, side: &str) -> PyResult<Side> {
    match side {
        "after" => Ok(Side::After),
        "before" => Ok(Side::Before),
        other => Err(invalid_argument(
            py,
            "side",
            format!("expected \"after\" or \"before\", got {other:?}"),
        )),
    }
}

/// Times from a float or a 1-D array: `(times, was_scalar)`.
pub(crate) fn times(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, bool)> {
    let py = obj.py();
    if let Ok(t) = obj.extract::<f64>() {
        return Ok((vec![t], true));
    }
    // A copy when needed: strided and non-float64 inputs (a CSV column slice) are fine.
    let np = py.import("numpy")?;
    let arr = np
        .getattr("ascontiguousarray")?
        .call1((obj, np.getattr("float64")?));
    let arr = arr.map_err(|e| {
        invalid_argument(
            py,
            name,
            format!(
                "expected a float or an array of shape (N,): {}",
                e.value(py)
            ),
        )
    })?;
    let arr = arr.cast::<PyArray1<f64>>().map_err(|_| {
        invalid_argument(
            py,
            name,
            "expected a float or an array of shape (N,)".to_owned(),
        )
    })?;
    let v = arr.to_vec()?;
    if let Some((k, bad)) = v.iter().enumerate().find(|(_, t)| !t.is_finite()) {
        return Err(crate::errors::non_finite(py, name, None, k, *bad));
    }
    Ok((v, false))
}

/// `(N, 6)` from `N` rows, or `(6,)` for a single one.
pub(crate) fn stack<'py>(
    py: Python<'py>,
    rows: &[Vector6],
    single: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if single {
        return Ok(PyArray1::from_slice(py, rows[0].as_slice()).into_any());
    }
    let flat: Vec<f64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([rows.len(), 6])?
        .into_any())
}

/// The section 9.1 circle's placement (`hexa_core::motion::circle::TiltedCircle`): on
/// `machine` with `radius` (m, default the paper's 0.40), or the paper's on the Ingersoll
/// machine without one. A dict of
/// `center`, `radius`, `e1`, `e2`, `orientation` (tuples of floats) and the section 9.1
/// profile's `speed`, `accel` and `jerk`.
#[pyfunction]
#[pyo3(signature = (machine = None, radius = None))]
pub(crate) fn tilted_circle_placement<'py>(
    py: Python<'py>,
    machine: Option<PyRef<'py, crate::machine::PyMachine>>,
    radius: Option<f64>,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    use hexa_core::motion::circle::{TiltedCircle, DOUBLE_S_9_1, RADIUS_9_1};
    let radius = radius.unwrap_or(RADIUS_9_1);
    let c = match &machine {
        Some(m) => TiltedCircle::on(&m.inner, radius),
        None => TiltedCircle {
            radius,
            ..TiltedCircle::paper()
        },
    };
    let t3 = |v: Vector3| (v.x, v.y, v.z);
    let d = pyo3::types::PyDict::new(py);
    d.set_item("center", t3(c.center))?;
    d.set_item("radius", c.radius)?;
    d.set_item("e1", t3(c.e1))?;
    d.set_item("e2", t3(c.e2))?;
    d.set_item("orientation", t3(c.orientation))?;
    if let Profile::DoubleS { speed, accel, jerk } = DOUBLE_S_9_1 {
        d.set_item("speed", speed)?;
        d.set_item("accel", accel)?;
        d.set_item("jerk", jerk)?;
    }
    Ok(d)
}

#[pymethods]
impl PyTrajectory {
    /// One full turn of the circle c + r (cos(s/r) e1 + sin(s/r) e2) from rest at c + r e1,
    /// at fixed orientation (three angles). `speed` (m/s) and `accel` (m/s²) limit the path
    /// motion; without `jerk` the profile is trapezoidal (the acceleration jumps at its
    /// switch times), with `jerk` (m/s³) it is the jerk-limited double-S.
    #[staticmethod]
    #[pyo3(signature = (center, radius, e1, e2, orientation, speed, accel, jerk = None))]
    fn circle(
        py: Python<'_>,
        center: &Bound<'_, PyAny>,
        radius: f64,
        e1: &Bound<'_, PyAny>,
        e2: &Bound<'_, PyAny>,
        orientation: &Bound<'_, PyAny>,
        speed: f64,
        accel: f64,
        jerk: Option<f64>,
    ) -> PyResult<Self> {
        let (c, u, w, o) = (
            one_row::<3>(center, "center", "")?,
            one_row::<3>(e1, "e1", "")?,
            one_row::<3>(e2, "e2", "")?,
            one_row::<3>(orientation, "orientation", "")?,
        );
        let built = Trajectory::circle(
            Vector3::from(c),
            radius,
            Vector3::from(u),
            Vector3::from(w),
            Vector3::from(o),
            profile(speed, accel, jerk),
        );
        Self::made(
            py,
            built,
            ("circle", c, radius, u, w, o, speed, accel, jerk).into_pyobject(py)?,
        )
    }

    /// A straight line from pose `q_start` to `q_end`: the position along the segment, the
    /// angles interpolated linearly, timed over the distance (m; for a pure rotation, over
    /// the angle distance in rad) by the profile of `speed`, `accel` and optional `jerk`.
    /// When the line also moves, the limits are the position's: the angle rates follow in
    /// proportion and are not limited.
    #[staticmethod]
    #[pyo3(signature = (q_start, q_end, speed, accel, jerk = None))]
    fn line(
        py: Python<'_>,
        q_start: &Bound<'_, PyAny>,
        q_end: &Bound<'_, PyAny>,
        speed: f64,
        accel: f64,
        jerk: Option<f64>,
    ) -> PyResult<Self> {
        let (a, b) = (
            one_row::<6>(q_start, "q_start", "")?,
            one_row::<6>(q_end, "q_end", "")?,
        );
        let built = Trajectory::line(
            Vector6::from(a),
            Vector6::from(b),
            profile(speed, accel, jerk),
        );
        Self::made(
            py,
            built,
            ("line", a, b, speed, accel, jerk).into_pyobject(py)?,
        )
    }

    /// Rest at pose `q` for `duration` s.
    #[staticmethod]
    fn dwell(py: Python<'_>, q: &Bound<'_, PyAny>, duration: f64) -> PyResult<Self> {
        let q = one_row::<6>(q, "q", "")?;
        let built = Trajectory::dwell(Vector6::from(q), duration);
        Self::made(py, built, ("dwell", q, duration).into_pyobject(py)?)
    }

    /// The quintic spline through the poses `q` (N, 6) at the times `t` (N,), s: per
    /// coordinate, through every sample, starting and ending at rest with zero acceleration
    /// (q̇ = q̈ = 0 at t[0] and t[N-1]), C⁴ inside (no switch times). The trajectory's time
    /// 0 is t[0]. `t` finite and strictly increasing, N ≥ 2; the angles are splined as
    /// given (unwrap them first).
    #[staticmethod]
    fn from_samples(py: Python<'_>, t: &Bound<'_, PyAny>, q: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (times, scalar) = times(t, "t")?;
        if scalar {
            return Err(invalid_argument(
                py,
                "t",
                "expected an array of shape (N,), got a single number".to_owned(),
            ));
        }
        let poses = match rows::<6>(q, "q")? {
            Rows::Many(v) => v,
            Rows::One(_) => {
                return Err(invalid_argument(
                    py,
                    "q",
                    "expected shape (N, 6), one pose per time, got a single pose (6,)".to_owned(),
                ))
            }
        };
        let q6: Vec<Vector6> = poses.iter().map(|r| Vector6::from(*r)).collect();
        let built = Trajectory::from_samples(&times, &q6);
        // The recipe keeps read-only copies: the caller's arrays may change afterwards.
        let t_copy = PyArray1::from_vec(py, times);
        let q_copy: Bound<'_, PyArray2<f64>> =
            PyArray1::from_vec(py, poses.iter().flat_map(|r| r.iter().copied()).collect())
                .reshape([poses.len(), 6])?;
        for a in [t_copy.as_any(), q_copy.as_any()] {
            a.call_method1("setflags", (false,))?;
        }
        Self::made(
            py,
            built,
            ("from_samples", t_copy, q_copy).into_pyobject(py)?,
        )
    }

    /// This trajectory followed by `other`, which must start where this one ends (to 1e-9).
    fn then(&self, py: Python<'_>, other: &PyTrajectory) -> PyResult<Self> {
        self.inner
            .clone()
            .then(&other.inner)
            .map(|inner| Self {
                inner,
                recipe: self
                    .recipe
                    .iter()
                    .chain(&other.recipe)
                    .map(|op| op.copy(py))
                    .chain([Op::Then])
                    .collect(),
            })
            .py_err(py)
    }

    /// Pickling: the constructor calls, replayed by `Trajectory._rebuild`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let steps = self
            .recipe
            .iter()
            .map(|op| match op {
                Op::Call(call) => Ok(call.bind(py).clone()),
                Op::Then => ("then",).into_pyobject(py),
            })
            .collect::<PyResult<Vec<_>>>()?;
        let ctor = py.get_type::<PyTrajectory>().getattr("_rebuild")?;
        let args = PyTuple::new(py, [pyo3::types::PyList::new(py, steps)?])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    /// The trajectory of a pickled recipe: constructor calls and `("then",)` in postfix
    /// order, replayed on a stack.
    #[staticmethod]
    fn _rebuild<'py>(py: Python<'py>, steps: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Self>> {
        let bad = |message: &str| invalid_argument(py, "steps", message.to_owned());
        let mut stack: Vec<Bound<'py, Self>> = Vec::new();
        for step in steps.try_iter()? {
            let step = step?;
            let Ok(step) = step.cast::<PyTuple>() else {
                return Err(bad("each step must be a tuple"));
            };
            let kind: String = match step.get_item(0).and_then(|k| k.extract()) {
                Ok(kind) => kind,
                Err(_) => return Err(bad("each step must start with its name")),
            };
            let arity = match kind.as_str() {
                "then" => 1,
                "circle" => 9,
                "line" => 6,
                "dwell" => 3,
                "from_samples" => 3,
                other => return Err(bad(&format!("unknown step {other:?}"))),
            };
            if step.len() != arity {
                return Err(bad(&format!(
                    "a {kind:?} step has {arity} items, got {}",
                    step.len()
                )));
            }
            if kind == "then" {
                let (Some(b), Some(a)) = (stack.pop(), stack.pop()) else {
                    return Err(bad("\"then\" needs two trajectories before it"));
                };
                stack.push(Bound::new(py, a.get().then(py, b.get())?)?);
            } else {
                // The constructor again, on the arguments it checked the first time.
                let made = py
                    .get_type::<Self>()
                    .getattr(kind.as_str())?
                    .call1(step.get_slice(1, arity))?;
                stack.push(made.cast_into::<Self>()?);
            }
        }
        match (stack.pop(), stack.is_empty()) {
            (Some(t), true) => Ok(t),
            (None, _) => Err(bad("an empty recipe")),
            (Some(_), false) => Err(bad("trajectories left unchained")),
        }
    }

    /// Duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The times strictly inside the trajectory where its acceleration or jerk jumps, s,
    /// ascending: simulate with them as breakpoints.
    #[getter]
    fn switch_times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.switch_times())
    }

    /// `(q, qd, qdd, qddd)` at `t`: each (6,) for a float t, (N, 6) for t of shape (N,).
    /// Outside [0, duration] the trajectory rests at its ends. At a switch time `side`
    /// ("after", default, or "before") picks the limit.
    #[pyo3(signature = (t, side = "after"))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        side: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let s = self::side(py, side)?;
        let (ts, single) = times(t, "t")?;
        let samples: Vec<_> = ts.iter().map(|&t| self.inner.sample(t, s)).collect();
        let q: Vec<Vector6> = samples.iter().map(|s| s.q).collect();
        let qd: Vec<Vector6> = samples.iter().map(|s| s.qd).collect();
        let qdd: Vec<Vector6> = samples.iter().map(|s| s.qdd).collect();
        let qddd: Vec<Vector6> = samples.iter().map(|s| s.qddd).collect();
        PyTuple::new(
            py,
            [
                stack(py, &q, single)?,
                stack(py, &qd, single)?,
                stack(py, &qdd, single)?,
                stack(py, &qddd, single)?,
            ],
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory(duration={}, switch_times={:?})",
            self.inner.duration(),
            self.inner.switch_times()
        )
    }
}
