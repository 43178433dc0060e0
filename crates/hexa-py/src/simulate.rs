//! The drives and the coupled system (section 9) as methods of `hexapod.Machine`.

use hexa_core::actuator::Drive;
use hexa_core::simulate::{state_derivative, State};
use hexa_core::JointModel;
use hexa_core::Vector6;
use numpy::prelude::*;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{rows, Rows};
use crate::errors::{invalid_argument, non_finite, to_pyerr};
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
    ///
    /// friction=True adds Coulomb friction in the spherical joints (section 10): T_f joins h
    /// on the right, q̈ and the joint reactions found together by a fixed point (needs
    /// `[friction]`; `NotConvergedError` if it fails).
    #[pyo3(signature = (x, v, friction = false))]
    fn state_derivative<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.inner;
        let joints = joint_model(friction);
        match (rows::<18>(x, "x")?, rows::<6>(v, "v")?) {
            (Rows::One(x), Rows::One(v)) => {
                let xd = state_derivative(m, &State::from(x), &Vector6::from(v), joints)
                    .map_err(|e| to_pyerr(py, e, None))?;
                Ok(PyArray1::from_slice(py, xd.as_slice()).into_any())
            }
            (Rows::Many(x), Rows::Many(v)) if x.len() == v.len() => {
                let n = x.len();
                let out = py
                    .detach(|| {
                        let mut out = Vec::with_capacity(18 * n);
                        for k in 0..n {
                            let xd = state_derivative(
                                m,
                                &State::from(x[k]),
                                &Vector6::from(v[k]),
                                joints,
                            )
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

/// One time of `Machine.feedforward`: the motion, its feed-forward, the Fig. 8 components.
type FfRow = (
    hexa_core::trajectory::Sample,
    hexa_core::feedforward::FeedForward,
    [Vector6; 6],
);

pub(crate) fn joint_model(friction: bool) -> JointModel {
    if friction {
        JointModel::Coulomb
    } else {
        JointModel::Frictionless
    }
}

/// The voltage input of `Machine.simulate`.
enum Voltage<'a> {
    /// A trajectory's feed-forward, by the given joint model.
    Trajectory(&'a hexa_core::trajectory::Trajectory, JointModel),
    /// Rows on the grid `t_k = k dt`, held over each step (`linear == false`) or
    /// interpolated between grid points.
    Grid {
        rows: Vec<Vector6>,
        dt: f64,
        linear: bool,
    },
}

impl Voltage<'_> {
    fn at(
        &self,
        m: &hexa_core::Machine,
        t: f64,
        side: hexa_core::simulate::Side,
    ) -> hexa_core::Result<Vector6> {
        use hexa_core::simulate::Side;
        match self {
            Voltage::Trajectory(tr, joints) => {
                Ok(hexa_core::feedforward::feedforward(m, tr, t, side, *joints)?.voltage)
            }
            Voltage::Grid { rows, dt, linear } => {
                let x = t / dt;
                let last = rows.len() - 1;
                if *linear {
                    let k = (x.floor().max(0.0) as usize).min(last.saturating_sub(1));
                    let f = (x - k as f64).clamp(0.0, 1.0);
                    Ok(rows[k] * (1.0 - f) + rows[(k + 1).min(last)] * f)
                } else {
                    // Row k over [t_k, t_k+1): its end seen from before still belongs to it.
                    let r = x.round();
                    let k = if (x - r).abs() < 1e-9 {
                        match side {
                            Side::After => r,
                            Side::Before => r - 1.0,
                        }
                    } else {
                        x.floor()
                    };
                    Ok(rows[(k.max(0.0) as usize).min(last)])
                }
            }
        }
    }
}

/// What `Machine.simulate` records: the states at the recorded times and the voltage
/// applied at each, which is the first stage's input of the step that starts there (for the
/// last row, the last stage's, from before).
struct Recorder {
    ts: Vec<f64>,
    xs: Vec<hexa_core::simulate::State>,
    volts: Vec<Vector6>,
    /// The recorded row still waiting for its voltage.
    pending: Option<usize>,
    /// Whether the next record repeats the last row (the start of a later chunk).
    skip_next: bool,
    last_before: Vector6,
    last_after: (f64, Vector6),
}

impl Recorder {
    fn new() -> Self {
        Recorder {
            ts: Vec::new(),
            xs: Vec::new(),
            volts: Vec::new(),
            pending: None,
            skip_next: false,
            last_before: Vector6::from_element(f64::NAN),
            last_after: (f64::NAN, Vector6::zeros()),
        }
    }

    fn input(&mut self, t: f64, side: hexa_core::simulate::Side, v: Vector6) {
        if side == hexa_core::simulate::Side::After {
            self.last_after = (t, v);
            if let Some(i) = self.pending {
                if self.ts[i] == t {
                    self.volts[i] = v;
                    self.pending = None;
                }
            }
        } else {
            self.last_before = v;
        }
    }

    fn record(&mut self, t: f64, x: &hexa_core::simulate::State) {
        if std::mem::take(&mut self.skip_next) {
            self.pending = self.ts.len().checked_sub(1);
            return;
        }
        self.ts.push(t);
        self.xs.push(*x);
        self.volts.push(Vector6::from_element(f64::NAN));
        self.pending = Some(self.ts.len() - 1);
    }

    /// One call of the core's `simulate`, recording through `self`.
    #[allow(clippy::result_large_err)]
    fn run(
        &mut self,
        m: &hexa_core::Machine,
        x: &hexa_core::simulate::State,
        opts: &hexa_core::simulate::SimOptions<'_>,
        input: &mut dyn FnMut(f64, hexa_core::simulate::Side) -> hexa_core::Result<Vector6>,
    ) -> Result<(), hexa_core::simulate::SimStop> {
        let me = std::cell::RefCell::new(self);
        hexa_core::simulate::simulate(
            m,
            x,
            opts,
            &mut |t, side| {
                let v = input(t, side)?;
                me.borrow_mut().input(t, side, v);
                Ok(v)
            },
            &mut |t, x| me.borrow_mut().record(t, x),
        )
    }
}

fn at_rest(m: &hexa_core::Machine) -> hexa_core::Result<hexa_core::simulate::State> {
    let d = Drive::of(m, "simulate")?;
    let q = *m.home();
    let f = hexa_core::dynamics::inverse_dynamics(m, &q, &Vector6::zeros(), &Vector6::zeros())?;
    Ok(hexa_core::simulate::join(
        &q,
        &Vector6::zeros(),
        &(f * (d.k_a / d.k_t)),
    ))
}

fn grid_rows(
    py: Python<'_>,
    voltage: &Bound<'_, PyAny>,
    expected: usize,
    hold: &str,
) -> PyResult<Vec<Vector6>> {
    match rows::<6>(voltage, "voltage")? {
        Rows::Many(v) if v.len() == expected => {
            for (k, r) in v.iter().enumerate() {
                if let Some(j) = r.iter().position(|x| !x.is_finite()) {
                    return Err(non_finite(py, "voltage", Some(k), j, r[j]));
                }
            }
            Ok(v.into_iter().map(Vector6::from).collect())
        }
        other => {
            let got = match other.batch_len() {
                None => "(6,)".to_owned(),
                Some(n) => format!("({n}, 6)"),
            };
            Err(invalid_argument(
                py,
                "voltage",
                format!("with hold={hold:?} expected shape ({expected}, 6) (one row per grid time), got {got}"),
            ))
        }
    }
}

#[pymethods]
impl PyMachine {
    /// The feed-forward along trajectory `traj` at times `t` (a float or (N,)): the exact
    /// inverse of the coupled model (eqs. 72, 82–96). A record with `t` and arrays (N, 6)
    /// (or (6,) for a float t): `q, qd, qdd, l, ldot, lddot, force` (rigid-body actuator
    /// forces F, N), `motor_torque` (τ_m, N·m), `current` (A), `current_rate` (A/s, from
    /// τ̇_m, a fourth-order difference along the motion's cubic, error < 1e-9 relative),
    /// `voltage` (V), and `components`: a dict of the five joint-force components of Fig. 8
    /// in N — `rigid_inertial` (JᵀMJ l̈), `actuator_inertial` ((M_a/K_a) l̈),
    /// `coriolis_centrifugal` (JᵀN − JᵀMJ (dJ⁻¹/dt) q̇), `actuator_damping` ((V_a/K_a) l̇),
    /// `gravity` (JᵀG) — which sum to τ_m/K_a. At a switch time `side` ("after" or "before")
    /// picks the limit; where q̈ jumps (a trapezoidal profile) the current jumps and the
    /// exact voltage holds a Dirac impulse L Δi that no array can show.
    ///
    /// The stroke is not checked (the feed-forward of a motion the struts cannot make is
    /// still its inverse model): `m.in_workspace(r.q)` or `m.ik(r.q)` checks it, and
    /// `trajectory.largest_circle_radius(m)` says what circle fits.
    ///
    /// friction=True puts Coulomb friction in the spherical joints into F (section 10;
    /// needs `[friction]`), and `components` gains `friction`, the force change it causes
    /// (F with friction − F without), so that the six still sum to τ_m/K_a.
    #[pyo3(signature = (traj, t, side = "after", friction = false))]
    fn feedforward<'py>(
        &self,
        py: Python<'py>,
        traj: &crate::trajectory::PyTrajectory,
        t: &Bound<'py, PyAny>,
        side: &str,
        friction: bool,
    ) -> PyResult<PyRecord> {
        let joints = joint_model(friction);
        use hexa_core::feedforward::{feedforward_at, force_components};
        let s = crate::trajectory::side(py, side)?;
        let (ts, single) = crate::trajectory::times(t, "t")?;
        let m = &self.inner;
        let tr = &traj.inner;
        let out = py
            .detach(|| {
                let mut out = Vec::with_capacity(ts.len());
                for (k, &t) in ts.iter().enumerate() {
                    let sample = tr.sample(t, s);
                    let ff = feedforward_at(m, &sample, joints).map_err(|e| (k, e))?;
                    let comps = force_components(m, &sample, joints).map_err(|e| (k, e))?;
                    out.push((sample, ff, comps));
                }
                Ok(out)
            })
            .map_err(|(k, e)| to_pyerr(py, e, if single { None } else { Some(k) }))?;
        let col = |f: &dyn Fn(&FfRow) -> Vector6| {
            let v: Vec<Vector6> = out.iter().map(f).collect();
            crate::trajectory::stack(py, &v, single)
        };
        let d = PyDict::new(py);
        if single {
            d.set_item("t", ts[0])?;
        } else {
            d.set_item("t", PyArray1::from_slice(py, &ts))?;
        }
        d.set_item("q", col(&|r| r.0.q)?)?;
        d.set_item("qd", col(&|r| r.0.qd)?)?;
        d.set_item("qdd", col(&|r| r.0.qdd)?)?;
        d.set_item("l", col(&|r| r.1.l)?)?;
        d.set_item("ldot", col(&|r| r.1.ldot)?)?;
        d.set_item("lddot", col(&|r| r.1.lddot)?)?;
        d.set_item("force", col(&|r| r.1.force)?)?;
        d.set_item("motor_torque", col(&|r| r.1.motor_torque)?)?;
        d.set_item("current", col(&|r| r.1.current)?)?;
        d.set_item("current_rate", col(&|r| r.1.current_rate)?)?;
        d.set_item("voltage", col(&|r| r.1.voltage)?)?;
        let comps = PyDict::new(py);
        for (k, name) in [
            "rigid_inertial",
            "actuator_inertial",
            "coriolis_centrifugal",
            "actuator_damping",
            "gravity",
            "friction",
        ]
        .iter()
        .take(if friction { 6 } else { 5 })
        .enumerate()
        {
            comps.set_item(name, col(&|r| r.2[k])?)?;
        }
        d.set_item("components", comps)?;
        Ok(PyRecord::new(d))
    }

    /// The longest RK4 step `simulate` can take from state `x0` (18,), default home at rest
    /// with the current that holds it: the frictionless coupled system linearised at x0, its
    /// eigenvalues, and the smallest step at which a mode leaves RK4's region of absolute
    /// stability (an undamped mode at |λ dt| = 2√2; the platform's zero modes and modes
    /// that grow of themselves are passed over). Returns a dict: `dt_max` (s; inf if no
    /// mode limits it) and `eigenvalue` (complex, 1/s), the mode that sets it — on most
    /// machines the drives' own current–strut pair, not the electrical pole −R/L alone. `simulate` refuses a
    /// `dt` past it; for an accurate current take a few times less. Needs mass properties
    /// and `[actuator]`.
    #[pyo3(signature = (x0 = None))]
    fn step_limit<'py>(
        &self,
        py: Python<'py>,
        x0: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.inner;
        let x: State = match x0 {
            None => at_rest(m).map_err(|e| to_pyerr(py, e, None))?,
            Some(x) => {
                let x = crate::convert::one_row::<18>(x, "x0", "step_limit takes one state")?;
                if let Some(k) = x.iter().position(|v| !v.is_finite()) {
                    return Err(non_finite(py, "x0", None, k, x[k]));
                }
                State::from(x)
            }
        };
        let limit = py
            .detach(|| hexa_core::stability::step_limit(m, &x, &Vector6::zeros()))
            .map_err(|e| to_pyerr(py, e, None))?;
        let d = PyDict::new(py);
        d.set_item("dt_max", limit.dt_max)?;
        let (re, im) = limit.eigenvalue;
        d.set_item(
            "eigenvalue",
            pyo3::types::PyComplex::from_doubles(py, re, im),
        )?;
        Ok(d)
    }

    /// Simulates the platform coupled to its drives (eqs. 90, 94–96) from `x0` over
    /// `[0, t_end]` with classical RK4 steps of `dt` s, driven by motor voltages.
    ///
    /// `voltage` is one of:
    /// - a `Trajectory`: its exact feed-forward voltage (`feedforward`) is evaluated in Rust
    ///   at every RK4 stage time, with the GIL released; `x0` defaults to the trajectory's
    ///   start state with its feed-forward current and `breakpoints` to its switch times and
    ///   its end (where the jerk or the acceleration jumps);
    /// - an array of voltages on the grid t_k = k dt (t_end a whole number K of steps):
    ///   K rows with `hold="zoh"` (row k applied over step k, as a digital controller does)
    ///   or K + 1 rows with `hold="linear"` (interpolated at the stage times); GIL released;
    /// - a callable `v(t)` → (6,), called at the stage times in increasing order of steps
    ///   (within a step: t, t + dt/2 twice, t + dt).
    /// `hold` applies to arrays only. `x0` (18,) = (q, q̇, i) defaults, but for a
    /// trajectory, to `home` at rest with the current that holds it. A step that would
    /// cross a breakpoint is split so that a step ends on it (a breakpoint within 1e-9 dt of
    /// a grid time moves that step's end onto it); the input is then seen from before it at
    /// the end of the step and from after it at the start of the next.
    ///
    /// Returns a record with `t` (N,), `q, qd, current, voltage, l` (N, 6) — `voltage` is
    /// the one applied at each recorded time (at the end, its limit from before) — recorded
    /// at the start, every `record_every` steps and at the end, and `status` ("ok" or
    /// "stopped") with `message`: a run whose state leaves the model (non-finite, a strut
    /// beyond its stroke, a singular pose or the angle convention's singular set) stops
    /// there, its record ending with the last good state. Bad arguments (non-positive or
    /// non-finite `dt`/`t_end`, a `dt` past RK4's stability limit at the start state
    /// (`step_limit(x0)`), where the drives' fastest mode grows whatever the input, wrong
    /// shapes, non-finite voltages or `x0`, more than 1e8 recorded rows, a callable
    /// returning the wrong shape) raise `HexapodError` naming
    /// them; an exception raised by the callable propagates as it is. Ctrl-C interrupts a
    /// long run between chunks of about 10⁴ steps: the `KeyboardInterrupt` raised carries,
    /// as its attribute `record`, the record up to the last step done, with `status`
    /// "interrupted" (also when the callable or `progress` raises `KeyboardInterrupt`).
    ///
    /// friction=True simulates Coulomb friction in the spherical joints (section 10; needs
    /// `[friction]`); a friction fixed point that fails stops the run like a singular pose.
    /// `feedforward_friction` is the joint model of a trajectory's feed-forward voltage
    /// (default: the same as `friction`, which tracks the trajectory to the integration
    /// error; False with friction=True shows the tracking error uncompensated friction
    /// causes in open loop).
    ///
    /// `progress`, a callable, is called with the fraction of the run done (0 to 1) between
    /// chunks of about 10⁴ steps, for a progress bar; an exception it raises stops the run.
    #[pyo3(signature = (t_end, dt, voltage, x0 = None, hold = "zoh", breakpoints = None, record_every = 1, friction = false, feedforward_friction = None, progress = None))]
    #[allow(clippy::result_large_err)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        dt: f64,
        voltage: &Bound<'py, PyAny>,
        x0: Option<&Bound<'py, PyAny>>,
        hold: &str,
        breakpoints: Option<&Bound<'py, PyAny>>,
        record_every: i64,
        friction: bool,
        feedforward_friction: Option<bool>,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyRecord> {
        use hexa_core::simulate::{Side, SimOptions, State, MAX_STEPS};
        let m = &self.inner;
        let err = |e| to_pyerr(py, e, None);
        // What the run needs, before anything else.
        Drive::of(m, "simulate").map_err(err)?;
        m.require_mass("simulate").map_err(err)?;
        let joints = joint_model(friction);
        let ff_joints = joint_model(feedforward_friction.unwrap_or(friction));
        for j in [joints, ff_joints] {
            if j == JointModel::Coulomb {
                m.require_friction("simulate").map_err(err)?;
            }
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(invalid_argument(
                py,
                "dt",
                format!("must be a positive finite number, got {dt}"),
            ));
        }
        if !(t_end > 0.0 && t_end.is_finite()) {
            return Err(invalid_argument(
                py,
                "t_end",
                format!("must be a positive finite number, got {t_end}"),
            ));
        }
        let record_every: usize = usize::try_from(record_every)
            .ok()
            .filter(|&r| r >= 1)
            .ok_or_else(|| {
                invalid_argument(
                    py,
                    "record_every",
                    format!("must be an integer >= 1, got {record_every}"),
                )
            })?;
        let ratio = t_end / dt;
        if !(ratio <= MAX_STEPS) {
            return Err(invalid_argument(
                py,
                "dt",
                format!("t_end / dt = {ratio:e} steps exceed the limit {MAX_STEPS:e}"),
            ));
        }
        let steps = (ratio * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        const MAX_ROWS: usize = 100_000_000;
        if steps / record_every + 2 > MAX_ROWS {
            return Err(invalid_argument(
                py,
                "record_every",
                format!(
                    "{} recorded rows exceed the limit {MAX_ROWS:e}: record less often",
                    steps / record_every + 2
                ),
            ));
        }
        let linear = match hold {
            "zoh" => false,
            "linear" => true,
            other => {
                return Err(invalid_argument(
                    py,
                    "hold",
                    format!("expected \"zoh\" or \"linear\", got {other:?}"),
                ))
            }
        };
        let traj = voltage
            .cast::<crate::trajectory::PyTrajectory>()
            .ok()
            .map(|t| t.get().inner.clone());
        let callable = traj.is_none() && voltage.is_callable();
        if traj.is_none() && feedforward_friction.is_some() {
            return Err(invalid_argument(
                py,
                "feedforward_friction",
                "applies to a trajectory's feed-forward only, not to arrays or callables"
                    .to_owned(),
            ));
        }
        if (traj.is_some() || callable) && linear {
            return Err(invalid_argument(
                py,
                "hold",
                "applies to arrays of voltages only, not to a trajectory or a callable".to_owned(),
            ));
        }
        let source = match &traj {
            Some(tr) => Some(Voltage::Trajectory(tr, ff_joints)),
            None if callable => None,
            None => {
                let k = ratio.round();
                if !((ratio - k).abs() <= 1e-9 * ratio.max(1.0) && k >= 1.0) {
                    return Err(invalid_argument(
                        py,
                        "t_end",
                        format!(
                            "with an array of voltages, t_end must be a whole number of steps dt, \
                             got t_end / dt = {ratio}"
                        ),
                    ));
                }
                let expected = k as usize + usize::from(linear);
                Some(Voltage::Grid {
                    rows: grid_rows(py, voltage, expected, hold)?,
                    dt,
                    linear,
                })
            }
        };
        let x0: State = match x0 {
            Some(x) => match rows::<18>(x, "x0")? {
                Rows::One(x) => {
                    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
                        return Err(non_finite(py, "x0", None, k, x[k]));
                    }
                    State::from(x)
                }
                Rows::Many(_) => {
                    return Err(invalid_argument(
                        py,
                        "x0",
                        "expected shape (18,)".to_owned(),
                    ))
                }
            },
            None => match &traj {
                Some(tr) => {
                    let s = tr.sample(0.0, Side::After);
                    let i = hexa_core::feedforward::feedforward(m, tr, 0.0, Side::After, ff_joints)
                        .map_err(err)?
                        .current;
                    hexa_core::simulate::join(&s.q, &s.qd, &i)
                }
                None => at_rest(m).map_err(err)?,
            },
        };
        let bps: Vec<f64> = match breakpoints {
            Some(b) => crate::trajectory::times(b, "breakpoints")?.0,
            None => traj
                .as_ref()
                .map(|t| {
                    let mut v = t.switch_times().to_vec();
                    v.push(t.duration());
                    v
                })
                .unwrap_or_default(),
        };

        // The run, in chunks of about 10⁴ steps, so that Ctrl-C is seen between them.
        let chunk = record_every * (10_000 / record_every).max(1);
        let mut rec = Recorder::new();
        let mut py_error: Option<PyErr> = None;
        let mut stop: Option<hexa_core::simulate::SimStop> = None;
        // Ctrl-C (or a KeyboardInterrupt from the callable or the progress callable): the
        // run ends after the last whole step, and the exception carries what was recorded.
        let mut interrupted: Option<PyErr> = None;
        let is_interrupt =
            |e: &PyErr| e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py);
        let mut x = x0;
        let mut k0 = 0usize;
        // Each chunk starts where the last one ended, on the same float (a breakpoint may
        // have moved that end off the grid by an ulp).
        let mut c0 = 0.0f64;
        while k0 < steps && stop.is_none() && interrupted.is_none() {
            let k1 = (k0 + chunk).min(steps);
            let c1 = if k1 == steps { t_end } else { k1 as f64 * dt };
            let opts = SimOptions {
                t0: c0,
                t_end: c1,
                dt,
                breakpoints: &bps,
                record_every,
                joints,
            };
            // The start of a later chunk was recorded as the end of the one before.
            rec.skip_next = k0 > 0;
            let result = match &source {
                Some(src) => py.detach(|| rec.run(m, &x, &opts, &mut |t, side| src.at(m, t, side))),
                None => rec.run(m, &x, &opts, &mut |t, _| {
                    let out = voltage
                        .call1((t,))
                        .and_then(|v| match rows::<6>(&v, "voltage") {
                            Ok(Rows::One(x)) => match x.iter().position(|e| !e.is_finite()) {
                                None => Ok(Vector6::from(x)),
                                Some(j) => Err(crate::errors::non_finite_said(
                                    py,
                                    "voltage",
                                    None,
                                    j,
                                    x[j],
                                    format!(
                                        "voltage: v(t) returned a non-finite value at t = {t}: \
                                         [{j}] is {}",
                                        x[j]
                                    ),
                                )),
                            },
                            Ok(Rows::Many(r)) => Err(invalid_argument(
                                py,
                                "voltage",
                                format!(
                                    "v(t) returned shape ({}, 6) at t = {t}; expected shape (6,)",
                                    r.len()
                                ),
                            )),
                            Err(e) => {
                                let inner = e.value(py).to_string();
                                let inner = inner.strip_prefix("voltage: ").unwrap_or(&inner);
                                // v(t) returns one row: a batch is not an option here.
                                let inner = inner.replace(
                                    "expected shape (6,) or (N, 6)",
                                    "expected shape (6,)",
                                );
                                Err(invalid_argument(
                                    py,
                                    "voltage",
                                    format!("v(t) at t = {t}: {inner}"),
                                ))
                            }
                        });
                    out.map_err(|e| {
                        py_error.get_or_insert(e);
                        hexa_core::HexaError::InvalidArgument {
                            argument: "voltage",
                            message: "the callable failed".to_owned(),
                        }
                    })
                }),
            };
            if let Some(e) = py_error.take() {
                if !is_interrupt(&e) {
                    return Err(e);
                }
                interrupted = Some(e);
                break;
            }
            match result {
                Ok(()) => {
                    x = *rec.xs.last().unwrap_or(&x);
                    c0 = *rec.ts.last().unwrap_or(&c1);
                    k0 = k1;
                }
                Err(s) => stop = Some(s),
            }
            if let Err(e) = py.check_signals() {
                if !is_interrupt(&e) {
                    return Err(e);
                }
                interrupted = Some(e);
                break;
            }
            if let Some(p) = progress {
                if let Err(e) = p.call1(((k0 as f64 / steps as f64).min(1.0),)) {
                    if !is_interrupt(&e) {
                        return Err(e);
                    }
                    interrupted = Some(e);
                    break;
                }
            }
        }
        let Recorder {
            mut ts,
            mut xs,
            mut volts,
            last_before,
            last_after,
            ..
        } = rec;
        // The last row's voltage: the input from before its time.
        if stop.is_none() {
            if let Some(v) = volts.last_mut() {
                if v.iter().any(|x| x.is_nan()) {
                    *v = last_before;
                }
            }
        }
        let (status, message) = match stop {
            None if interrupted.is_some() => (
                "interrupted",
                Some(format!(
                    "interrupted at t = {}: the record ends at the last step done",
                    ts.last().copied().unwrap_or(0.0)
                )),
            ),
            None => ("ok", None),
            Some(stop) => {
                match stop.error {
                    hexa_core::HexaError::InvalidArgument { .. }
                    | hexa_core::HexaError::NonFinite { argument: "v", .. }
                    | hexa_core::HexaError::MissingTable { .. } => return Err(err(stop.error)),
                    _ => {}
                }
                if ts.last() != Some(&stop.t) {
                    ts.push(stop.t);
                    xs.push(stop.state);
                    volts.push(Vector6::from_element(f64::NAN));
                }
                // The failed step's first input is the one applied at the last good state.
                if let Some(v) = volts.last_mut() {
                    if last_after.0 == stop.t {
                        *v = last_after.1;
                    }
                }
                (
                    "stopped",
                    Some(format!("stopped at t = {}: {}", stop.t, stop.error)),
                )
            }
        };
        // Any row still without its voltage (none is known) is evaluated rather than left
        // NaN; a callable is then called once more at that time.
        for (k, v) in volts.iter_mut().enumerate() {
            // An interrupted callable is not called again: its last row keeps NaN.
            if v.iter().any(|x| x.is_nan()) && !(source.is_none() && interrupted.is_some()) {
                *v = match &source {
                    Some(src) => src.at(m, ts[k], Side::After).map_err(err)?,
                    None => match rows::<6>(&voltage.call1((ts[k],))?, "voltage")? {
                        Rows::One(v) => Vector6::from(v),
                        Rows::Many(_) => Vector6::from_element(f64::NAN),
                    },
                };
            }
        }
        let split: Vec<(Vector6, Vector6, Vector6)> =
            xs.iter().map(hexa_core::simulate::split).collect();
        let lengths: Vec<Vector6> = split
            .iter()
            .map(|(q, _, _)| {
                hexa_core::kinematics::lengths(m, q)
                    .unwrap_or_else(|_| Vector6::from_element(f64::NAN))
            })
            .collect();
        let col =
            |f: &dyn Fn(&(Vector6, Vector6, Vector6)) -> Vector6| -> PyResult<Bound<'py, PyAny>> {
                let v: Vec<Vector6> = split.iter().map(f).collect();
                crate::trajectory::stack(py, &v, false)
            };
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, ts))?;
        d.set_item("q", col(&|r| r.0)?)?;
        d.set_item("qd", col(&|r| r.1)?)?;
        d.set_item("current", col(&|r| r.2)?)?;
        d.set_item("voltage", crate::trajectory::stack(py, &volts, false)?)?;
        d.set_item("l", crate::trajectory::stack(py, &lengths, false)?)?;
        d.set_item("status", status)?;
        d.set_item("message", message)?;
        let record = PyRecord::new(d);
        match interrupted {
            None => Ok(record),
            Some(e) => {
                e.value(py).setattr("record", Py::new(py, record)?)?;
                Err(e)
            }
        }
    }
}
