//! `hexapod.Machine.simulate`: the arguments converted to the core's run
//! (`hexa_core::sim::run`), its record converted back, its errors mapped.

use core::ops::ControlFlow;

use hexa_core::control::FnInput;
use hexa_core::drives::coupled::{split, State};
use hexa_core::motion::side::Side;
use hexa_core::sim::input::{FeedForwardInput, Grid, Hold};
use hexa_core::sim::run::{at_rest, check_horizon, check_tables, check_times, run, RunOptions};
use hexa_core::{HexaError, Vector6};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use hexa_core::control::sensors::Sensors;
use hexa_core::sim::closed_loop::{run_closed_loop, LoopOptions, LoopRecord};
use numpy::prelude::*;

use crate::control::{whole, PyComputedTorque, PyController, PyPid, PySensors};
use crate::convert::{joint_model, rows, Rows};
use crate::errors::{invalid_argument, non_finite, non_finite_said, to_pyerr, IntoPyResult};
use crate::machine::PyMachine;
use crate::record::PyRecord;

/// The default start of `step_limit`: home at rest.
pub(crate) fn rest(m: &hexa_core::Machine) -> hexa_core::Result<State> {
    at_rest(m)
}

/// The rows of a voltage grid: shape (K, 6), every value finite.
fn grid_rows(
    py: Python<'_>,
    voltage: &Bound<'_, PyAny>,
    needed: usize,
    hold: Hold,
) -> PyResult<Vec<Vector6>> {
    match rows::<6>(voltage, "voltage")? {
        Rows::Many(v) if v.len() == needed => {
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
            Err(to_pyerr(py, Grid::shape_error(needed, hold, &got), None))
        }
    }
}

/// `v(t)` of a Python callable, one row (6,), every value finite.
fn call_voltage(py: Python<'_>, f: &Bound<'_, PyAny>, t: f64) -> PyResult<Vector6> {
    let v = f.call1((t,))?;
    match rows::<6>(&v, "voltage") {
        Ok(Rows::One(x)) => match x.iter().position(|e| !e.is_finite()) {
            None => Ok(Vector6::from(x)),
            Some(j) => Err(non_finite_said(
                py,
                "voltage",
                None,
                j,
                x[j],
                format!(
                    "voltage: v(t) returned a non-finite value at t = {t}: [{j}] is {}",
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
            let inner = inner.replace("expected shape (6,) or (N, 6)", "expected shape (6,)");
            Err(invalid_argument(
                py,
                "voltage",
                format!("v(t) at t = {t}: {inner}"),
            ))
        }
    }
}

#[pymethods]
impl PyMachine {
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
    /// the one applied at each recorded time (at the end, its limit from before; cut by the
    /// amplifier when `[actuator]` has `voltage_max` or `current_max`) — recorded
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
    ///
    /// **Closed loop.** With `controller` (a `hexapod.control.Pid` or `ComputedTorque`, or
    /// any object with `period` and `update(t, lengths, length_rates, currents)` → (6,)
    /// voltages) instead of `voltage`, this machine is the plant: every `controller.period`
    /// (a whole number of steps) the `sensors` (default ideal) read it, the controller is
    /// updated once with the `reference` (a Trajectory at least `t_end` long) at that time,
    /// and its voltages, `delay` samples late, are held until the next sample and cut by the
    /// amplifier (`[actuator]`'s `voltage_max`, `current_max`). `x0` defaults to the
    /// reference's start with the plant's feed-forward current. Rows are per sample
    /// (`record_every` counts samples) and the end, and add `q_ref`, `position_error` (m),
    /// `orientation_error` (rad), `command` (the controller's voltages in force) and
    /// `saturated` ((N, 6) uint8: 1 the voltage limit, 2 the current limit, 3 both, during
    /// the sample period from the row); `voltage` is the applied one. An exception in a
    /// Python controller stops the run and is raised with the record up to the last good
    /// sample as its attribute `record`; a Rust controller's failure (forward kinematics
    /// not converging) ends the record with status "stopped".
    #[pyo3(signature = (t_end, dt, voltage = None, x0 = None, hold = "zoh", breakpoints = None, record_every = 1, friction = false, feedforward_friction = None, progress = None, *, controller = None, reference = None, sensors = None, delay = None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        dt: f64,
        voltage: Option<&Bound<'py, PyAny>>,
        x0: Option<&Bound<'py, PyAny>>,
        hold: &str,
        breakpoints: Option<&Bound<'py, PyAny>>,
        record_every: i64,
        friction: bool,
        feedforward_friction: Option<bool>,
        progress: Option<&Bound<'py, PyAny>>,
        controller: Option<&Bound<'py, PyAny>>,
        reference: Option<&Bound<'py, PyAny>>,
        sensors: Option<&Bound<'py, PyAny>>,
        delay: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyRecord> {
        let m = &self.inner;
        let voltage = match (voltage, controller) {
            (Some(_), Some(_)) => {
                return Err(invalid_argument(
                    py,
                    "controller",
                    "give a voltage input or a controller, not both".to_owned(),
                ))
            }
            (None, Some(c)) => {
                if hold != "zoh" || breakpoints.is_some() || feedforward_friction.is_some() {
                    let name = if hold != "zoh" {
                        "hold"
                    } else if breakpoints.is_some() {
                        "breakpoints"
                    } else {
                        "feedforward_friction"
                    };
                    return Err(invalid_argument(
                        py,
                        name,
                        "applies to open-loop voltage inputs only, not with a controller"
                            .to_owned(),
                    ));
                }
                let args = LoopArgs {
                    t_end,
                    dt,
                    x0,
                    record_every,
                    friction,
                    progress,
                    reference,
                    sensors,
                    delay,
                };
                return closed_loop(py, m, c, &args);
            }
            (Some(v), None) => v,
            (None, None) => {
                return Err(invalid_argument(
                    py,
                    "voltage",
                    "give a voltage input (a Trajectory, an array or a callable) or a \
                     controller"
                        .to_owned(),
                ))
            }
        };
        let delayed = match delay {
            Some(d) => whole(d, "delay", "64")? != 0,
            None => false,
        };
        if reference.is_some() || sensors.is_some() || delayed {
            let name = if reference.is_some() {
                "reference"
            } else if sensors.is_some() {
                "sensors"
            } else {
                "delay"
            };
            return Err(invalid_argument(
                py,
                name,
                "applies with a controller only".to_owned(),
            ));
        }
        // Said in this order: the tables the run needs, the times, the counts, then the
        // arguments' shapes (the core checks them all again, for its Rust callers).
        let joints = joint_model(friction);
        let ff_joints = joint_model(feedforward_friction.unwrap_or(friction));
        check_tables(m, joints, Some(ff_joints)).py_err(py)?;
        check_times(t_end, dt).py_err(py)?;
        let record_every = usize::try_from(record_every).map_err(|_| {
            invalid_argument(
                py,
                "record_every",
                format!("must be an integer >= 1, got {record_every}"),
            )
        })?;
        check_horizon(t_end, dt, record_every).py_err(py)?;
        let hold = Hold::parse(hold).ok_or_else(|| {
            invalid_argument(
                py,
                "hold",
                format!("expected \"zoh\" or \"linear\", got {hold:?}"),
            )
        })?;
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
        if (traj.is_some() || callable) && hold == Hold::Linear {
            return Err(invalid_argument(
                py,
                "hold",
                "applies to arrays of voltages only, not to a trajectory or a callable".to_owned(),
            ));
        }
        let x0 = start_state(py, x0)?;
        let bps: Option<Vec<f64>> = match breakpoints {
            Some(b) => Some(crate::trajectory::times(b, "breakpoints")?.0),
            None => None,
        };
        let opts = RunOptions {
            t_end,
            dt,
            record_every,
            joints,
            x0,
            breakpoints: bps.as_deref(),
        };
        // Ctrl-C, or a KeyboardInterrupt (or any exception) from the callable or `progress`:
        // the run ends after the last whole step, and a KeyboardInterrupt carries the record.
        let mut raised: Option<PyErr> = None;
        let outcome = if let Some(tr) = &traj {
            let mut input = FeedForwardInput::new(tr, ff_joints);
            detached(py, progress, &mut raised, |obs| {
                run(m, &opts, &mut input, obs)
            })
        } else if callable {
            let mut input = FnInput(|t: f64, _: Side| {
                call_voltage(py, voltage, t).map_err(|e| {
                    let interrupt = e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py);
                    raised.get_or_insert(e);
                    if interrupt {
                        HexaError::Interrupted
                    } else {
                        HexaError::InvalidArgument {
                            argument: "voltage",
                            message: "the callable failed".to_owned(),
                        }
                    }
                })
            });
            let mut observed: Option<PyErr> = None;
            let out = run(m, &opts, &mut input, &mut |f| {
                observe(py, progress, f, &mut observed)
            });
            if let Some(e) = observed {
                raised.get_or_insert(e);
            }
            out
        } else {
            let needed = Grid::rows_needed(t_end, dt, hold).py_err(py)?;
            let rows = grid_rows(py, voltage, needed, hold)?;
            let mut input = Grid::new(&rows, dt, hold).py_err(py)?;
            detached(py, progress, &mut raised, |obs| {
                run(m, &opts, &mut input, obs)
            })
        };
        let interrupted = match raised {
            Some(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => Some(e),
            Some(e) => return Err(e),
            None => None,
        };
        let rec = outcome.py_err(py)?;
        let lengths = rec.lengths(m);
        let parts: Vec<(Vector6, Vector6, Vector6)> = rec.x.iter().map(split).collect();
        let col =
            |f: &dyn Fn(&(Vector6, Vector6, Vector6)) -> Vector6| -> PyResult<Bound<'py, PyAny>> {
                let v: Vec<Vector6> = parts.iter().map(f).collect();
                crate::trajectory::stack(py, &v, false)
            };
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_slice(py, &rec.t))?;
        d.set_item("q", col(&|r| r.0)?)?;
        d.set_item("qd", col(&|r| r.1)?)?;
        d.set_item("current", col(&|r| r.2)?)?;
        d.set_item(
            "voltage",
            crate::trajectory::stack(py, &rec.voltage, false)?,
        )?;
        d.set_item("l", crate::trajectory::stack(py, &lengths, false)?)?;
        d.set_item("status", rec.status_name())?;
        d.set_item("message", rec.message())?;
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

/// `x0`: (18,), every value finite.
fn start_state(py: Python<'_>, x0: Option<&Bound<'_, PyAny>>) -> PyResult<Option<State>> {
    Ok(match x0 {
        None => None,
        Some(x) => match rows::<18>(x, "x0")? {
            Rows::One(x) => {
                if let Some(k) = x.iter().position(|v| !v.is_finite()) {
                    return Err(non_finite(py, "x0", None, k, x[k]));
                }
                Some(State::from(x))
            }
            Rows::Many(_) => {
                return Err(invalid_argument(
                    py,
                    "x0",
                    "expected shape (18,)".to_owned(),
                ))
            }
        },
    })
}

/// The closed-loop arguments of `simulate`.
struct LoopArgs<'a, 'py> {
    t_end: f64,
    dt: f64,
    x0: Option<&'a Bound<'py, PyAny>>,
    record_every: i64,
    friction: bool,
    progress: Option<&'a Bound<'py, PyAny>>,
    reference: Option<&'a Bound<'py, PyAny>>,
    sensors: Option<&'a Bound<'py, PyAny>>,
    delay: Option<&'a Bound<'py, PyAny>>,
}

/// `simulate` with a controller: the arguments converted to `sim::closed_loop`'s, its
/// record back.
fn closed_loop<'py>(
    py: Python<'py>,
    m: &hexa_core::Machine,
    controller: &Bound<'py, PyAny>,
    a: &LoopArgs<'_, 'py>,
) -> PyResult<PyRecord> {
    let joints = joint_model(a.friction);
    check_tables(m, joints, None).py_err(py)?;
    check_times(a.t_end, a.dt).py_err(py)?;
    let record_every = usize::try_from(a.record_every).map_err(|_| {
        invalid_argument(
            py,
            "record_every",
            format!("must be an integer >= 1, got {}", a.record_every),
        )
    })?;
    // The rows are counted in samples: the core checks them with the period.
    check_horizon(a.t_end, a.dt, 1).py_err(py)?;
    if record_every == 0 {
        return Err(invalid_argument(
            py,
            "record_every",
            "must be an integer >= 1, got 0".to_owned(),
        ));
    }
    let reference = match a.reference {
        Some(r) => match r.cast::<crate::trajectory::PyTrajectory>() {
            Ok(t) => t.get().inner.clone(),
            Err(_) => {
                return Err(invalid_argument(
                    py,
                    "reference",
                    format!(
                        "expected a hexapod Trajectory, got {}",
                        r.get_type().name()?
                    ),
                ))
            }
        },
        None => {
            return Err(invalid_argument(
                py,
                "reference",
                "a controller needs a reference Trajectory".to_owned(),
            ))
        }
    };
    let sensors = match a.sensors {
        None => Sensors::IDEAL,
        Some(s) => match s.cast::<PySensors>() {
            Ok(s) => s.get().inner,
            Err(_) => {
                return Err(invalid_argument(
                    py,
                    "sensors",
                    format!(
                        "expected a hexapod.control.Sensors, got {}",
                        s.get_type().name()?
                    ),
                ))
            }
        },
    };
    let delay = match a.delay {
        Some(d) => usize::try_from(whole(d, "delay", "64")?).unwrap_or(usize::MAX),
        None => 0,
    };
    let opts = LoopOptions {
        t_end: a.t_end,
        dt: a.dt,
        joints,
        x0: start_state(py, a.x0)?,
        sensors,
        delay,
        record_every,
    };
    let mut raised: Option<PyErr> = None;
    let outcome = if let Ok(c) = controller.cast::<PyPid>() {
        let mut c = c.get().inner.clone();
        detached(py, a.progress, &mut raised, |obs| {
            run_closed_loop(m, &opts, &reference, &mut c, obs)
        })
    } else if let Ok(c) = controller.cast::<PyComputedTorque>() {
        let mut c = c.get().inner.clone();
        detached(py, a.progress, &mut raised, |obs| {
            run_closed_loop(m, &opts, &reference, &mut c, obs)
        })
    } else {
        let period = match controller
            .getattr("period")
            .and_then(|p| p.extract::<f64>())
        {
            Ok(p) => p,
            Err(_) => {
                return Err(invalid_argument(
                    py,
                    "controller",
                    "expected a hexapod.control controller or an object with a `period` \
                     (s, a number) and update(t, lengths, length_rates, currents)"
                        .to_owned(),
                ))
            }
        };
        if !controller.hasattr("update")? {
            return Err(invalid_argument(
                py,
                "controller",
                "has no update(t, lengths, length_rates, currents) method".to_owned(),
            ));
        }
        let mut observed: Option<PyErr> = None;
        let out = {
            let mut c = PyController {
                obj: controller.clone(),
                period,
                raised: &mut raised,
            };
            run_closed_loop(m, &opts, &reference, &mut c, &mut |f| {
                observe(py, a.progress, f, &mut observed)
            })
        };
        if let Some(e) = observed {
            raised.get_or_insert(e);
        }
        out
    };
    let rec = outcome.py_err(py)?;
    let record = loop_record(py, m, &rec)?;
    match raised {
        None => Ok(record),
        Some(e) => {
            e.value(py).setattr("record", Py::new(py, record)?)?;
            Err(e)
        }
    }
}

/// The record of a closed-loop run as a `Record`.
fn loop_record(py: Python<'_>, m: &hexa_core::Machine, rec: &LoopRecord) -> PyResult<PyRecord> {
    let run = &rec.run;
    let lengths = run.lengths(m);
    let (position, orientation) = rec.tracking_errors(m);
    let parts: Vec<(Vector6, Vector6, Vector6)> = run.x.iter().map(split).collect();
    let col = |f: &dyn Fn(&(Vector6, Vector6, Vector6)) -> Vector6| {
        let v: Vec<Vector6> = parts.iter().map(f).collect();
        crate::trajectory::stack(py, &v, false)
    };
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_slice(py, &run.t))?;
    d.set_item("q", col(&|r| r.0)?)?;
    d.set_item("qd", col(&|r| r.1)?)?;
    d.set_item("current", col(&|r| r.2)?)?;
    d.set_item("l", crate::trajectory::stack(py, &lengths, false)?)?;
    d.set_item("q_ref", crate::trajectory::stack(py, &rec.q_ref, false)?)?;
    d.set_item("position_error", PyArray1::from_vec(py, position))?;
    d.set_item("orientation_error", PyArray1::from_vec(py, orientation))?;
    d.set_item(
        "voltage",
        crate::trajectory::stack(py, &run.voltage, false)?,
    )?;
    d.set_item(
        "command",
        crate::trajectory::stack(py, &rec.command, false)?,
    )?;
    let flags: Vec<u8> = rec.saturated.iter().flatten().copied().collect();
    d.set_item(
        "saturated",
        PyArray1::from_vec(py, flags).reshape([rec.saturated.len(), 6])?,
    )?;
    d.set_item("status", run.status_name())?;
    d.set_item("message", run.message())?;
    Ok(PyRecord::new(d))
}

/// Whether the run goes on after `fraction` of it: not after Ctrl-C or an exception of
/// `progress` (kept in `raised`).
fn observe(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    fraction: f64,
    raised: &mut Option<PyErr>,
) -> ControlFlow<()> {
    let result = py
        .check_signals()
        .and_then(|()| progress.map_or(Ok(()), |p| p.call1((fraction,)).map(drop)));
    match result {
        Ok(()) => ControlFlow::Continue(()),
        Err(e) => {
            raised.get_or_insert(e);
            ControlFlow::Break(())
        }
    }
}

/// A run (`sim::run::run` of a Rust input, `run_closed_loop` of a Rust controller) with the
/// GIL released, taken back only to observe: `go` gets the observer to pass to the run.
fn detached<R: Send>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    raised: &mut Option<PyErr>,
    go: impl FnOnce(&mut dyn FnMut(f64) -> ControlFlow<()>) -> R + Send,
) -> R {
    let progress = progress.map(|p| p.clone().unbind());
    let mut observed: Option<PyErr> = None;
    let out = py.detach(|| {
        go(&mut |f| {
            Python::attach(|py| {
                let p = progress.as_ref().map(|p| p.bind(py));
                observe(py, p, f, &mut observed)
            })
        })
    });
    if let Some(e) = observed {
        raised.get_or_insert(e);
    }
    out
}
