//! A closed-loop run: the plant (the machine coupled to its drives, with its amplifier)
//! integrated by RK4, sampled by the sensors every controller period (a whole number of
//! steps), the controller's voltages held between samples (ZOH) and optionally delayed by
//! whole samples; the record of the states, the reference, the voltages applied and where
//! the amplifier's limits were hit.

use alloc::{borrow::ToOwned, format, vec::Vec};
use core::ops::ControlFlow;
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

use crate::control::controller::{check_period, Controller, Measurement};
use crate::control::sensors::{check_delay, SensorReader, Sensors, MAX_DELAY};
use crate::drives::actuator::Drive;
use crate::drives::coupled::{coupled, join, State};
use crate::drives::feedforward::feedforward_at;
use crate::dynamics::joints::JointModel;
use crate::error::{check_finite, HexaError, Result};
use crate::kinematics::inverse::rotation_at;
use crate::math::types::{Pose6, Vector6};
use crate::model::machine::Machine;
use crate::motion::side::Side;
use crate::motion::trajectory::Trajectory;
use crate::sim::run::{
    applied_at, check_horizon, check_tables, strut_state, Record, Status, MAX_ROWS, OBSERVE_EVERY,
};
use crate::sim::simulate::{SimOptions, Stepper};

/// The options of [`run_closed_loop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOptions {
    /// End time, s (> 0).
    pub t_end: f64,
    /// The plant's RK4 step, s (> 0); the controller's period is a whole number of them.
    pub dt: f64,
    /// The plant's joints: frictionless, or Coulomb friction in the spherical ones.
    pub joints: JointModel,
    /// The start state; `None`: the reference's start pose and rate with the plant's
    /// feed-forward current there.
    pub x0: Option<State>,
    /// The sensors.
    pub sensors: Sensors,
    /// Samples by which the controller's voltages reach the amplifier late (≤ 64).
    pub delay: usize,
    /// Record every this many samples (≥ 1); the start and the end are always recorded.
    pub record_every: usize,
}

impl LoopOptions {
    /// To `t_end` with steps of `dt`, frictionless, ideal sensors, no delay, every sample
    /// recorded.
    pub fn new(t_end: f64, dt: f64) -> Self {
        LoopOptions {
            t_end,
            dt,
            joints: JointModel::Frictionless,
            x0: None,
            sensors: Sensors::IDEAL,
            delay: 0,
            record_every: 1,
        }
    }
}

/// What a closed-loop run recorded, one row per recorded sample and the end.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopRecord {
    /// Times, states, the voltages applied (after the amplifier, at the row's time) and how
    /// the run ended.
    pub run: Record,
    /// The reference pose at each row.
    pub q_ref: Vec<Pose6>,
    /// The controller's voltages in force from each row (after the output delay; before the
    /// amplifier).
    pub command: Vec<Vector6>,
    /// Per row and strut, which of the amplifier's limits cut the command during the sample
    /// period from the row (`drives::amplifier`'s flags; the end row: 0).
    pub saturated: Vec<[u8; 6]>,
}

impl LoopRecord {
    /// Per row, the position error `‖p − p_ref‖`, m, and the orientation error, the angle of
    /// `R_refᵀ R`, rad (NaN where a pose has no rotation).
    pub fn tracking_errors(&self, m: &Machine) -> (Vec<f64>, Vec<f64>) {
        self.run
            .x
            .iter()
            .zip(&self.q_ref)
            .map(|(x, r)| {
                let q: Pose6 = x.fixed_rows::<6>(0).into_owned();
                let position = (q.fixed_rows::<3>(0) - r.fixed_rows::<3>(0)).norm();
                let angle = match (rotation_at(m, &q), rotation_at(m, r)) {
                    (Ok(a), Ok(b)) => {
                        // atan2 of the sine and cosine: exact to rounding at small angles,
                        // where acos of the trace loses half the digits.
                        let e = b.transpose() * a;
                        let s = 0.5
                            * nalgebra::Vector3::new(
                                e[(2, 1)] - e[(1, 2)],
                                e[(0, 2)] - e[(2, 0)],
                                e[(1, 0)] - e[(0, 1)],
                            )
                            .norm();
                        let c = 0.5 * (e.trace() - 1.0);
                        s.atan2(c)
                    }
                    _ => f64::NAN,
                };
                (position, angle)
            })
            .unzip()
    }
}

/// The controller's period as a whole number of steps of `dt`, or the error naming it.
pub fn period_steps(period: f64, dt: f64) -> Result<usize> {
    check_period(period)?;
    let ratio = period / dt;
    let n = ratio.round();
    if !(n >= 1.0 && (ratio - n).abs() <= 1e-9 * n) {
        return Err(HexaError::InvalidArgument {
            argument: "period",
            message: format!(
                "the controller's period {period} s is not a whole number of steps of dt = \
                 {dt} s (it is {ratio} steps)"
            ),
        });
    }
    Ok(n as usize)
}

/// What a closed-loop run of `plant` needs of its arguments, checked before any step: the
/// period's steps.
fn check_arguments(
    plant: &Machine,
    opts: &LoopOptions,
    reference: &Trajectory,
    controller: &dyn Controller,
) -> Result<usize> {
    check_tables(plant, opts.joints, None)?;
    let steps = check_horizon(opts.t_end, opts.dt, 1)?;
    let n = period_steps(controller.period(), opts.dt)?;
    if opts.record_every == 0 {
        return Err(HexaError::InvalidArgument {
            argument: "record_every",
            message: "must be an integer >= 1, got 0".to_owned(),
        });
    }
    // Rows: one per recorded sample and the end.
    let rows = steps.div_ceil(n.saturating_mul(opts.record_every)) + 1;
    if rows > MAX_ROWS {
        return Err(HexaError::InvalidArgument {
            argument: "record_every",
            message: format!(
                "{rows} recorded rows exceed the limit {MAX_ROWS:e}: record less often"
            ),
        });
    }
    if !(reference.duration() >= opts.t_end * (1.0 - 1e-12)) {
        return Err(HexaError::InvalidArgument {
            argument: "reference",
            message: format!(
                "lasts {} s, shorter than t_end = {} s",
                reference.duration(),
                opts.t_end
            ),
        });
    }
    controller.check_plant(plant)?;
    opts.sensors.check()?;
    check_delay(opts.delay)?;
    Ok(n)
}

/// Runs `controller` on `plant` along `reference` over `[0, t_end]` (see the module doc).
///
/// Every period: the sensors read the state, the controller is updated once (reset at the
/// first sample) with the reference at that time, and its voltages, `delay` samples late
/// (until then the voltages that hold the start state's currents at its strut rates), are
/// held over the period's RK4 steps; the amplifier cuts them at every stage. A row's
/// voltage is the one applied at its state; a row where the controller failed has NaN
/// voltages and command.
///
/// Errors, before the first step: a missing table, bad `t_end`, `dt`, `record_every`,
/// `delay` or sensors, a period that is not a whole number of steps, a reference shorter than
/// `t_end`, a controller whose model has other struts than the plant's, a non-finite `x0`.
/// A state that leaves the model, and an error of the controller, end the record there with
/// [`Status::Stopped`] ([`HexaError::Interrupted`]: [`Status::Interrupted`]); so does
/// `observe`'s break (called every [`OBSERVE_EVERY`] steps or so, and at the end).
pub fn run_closed_loop(
    plant: &Machine,
    opts: &LoopOptions,
    reference: &Trajectory,
    controller: &mut dyn Controller,
    observe: &mut dyn FnMut(f64) -> ControlFlow<()>,
) -> Result<LoopRecord> {
    let n = check_arguments(plant, opts, reference, controller)?;
    let period = controller.period();
    let mut sensors = SensorReader::new(&opts.sensors)?;
    let drive = Drive::of(plant, "simulate")?;
    let joints = opts.joints;
    let x0 = match opts.x0 {
        Some(x) => {
            check_finite("x0", &x)?;
            x
        }
        None => {
            let s = reference.sample(0.0, Side::After);
            let i = feedforward_at(plant, &s, joints)?.current;
            join(&s.q, &s.qd, &i)
        }
    };
    let sim = SimOptions {
        record_every: 1,
        joints,
        ..SimOptions::new(opts.t_end, opts.dt)
    };
    let mut rec = LoopRecord {
        run: Record {
            t: Vec::new(),
            x: Vec::new(),
            voltage: Vec::new(),
            status: Status::Finished,
        },
        q_ref: Vec::new(),
        command: Vec::new(),
        saturated: Vec::new(),
    };
    // A row: its time, state, reference, applied voltage and command; its flags come after.
    let push = |rec: &mut LoopRecord, t: f64, x: &State, side: Side, v: Vector6, cmd| {
        rec.run.t.push(t);
        rec.run.x.push(*x);
        rec.run.voltage.push(v);
        rec.q_ref.push(reference.sample(t, side).q);
        rec.command.push(cmd);
        rec.saturated.push([0u8; 6]);
        rec.run.t.len() - 1
    };
    let nan = Vector6::from_element(f64::NAN);
    let mut stepper = match Stepper::new(plant, &x0, &sim) {
        Ok(s) => s,
        Err(stop) => match stop.error {
            e @ (HexaError::InvalidArgument { .. } | HexaError::MissingTable { .. }) => {
                return Err(e)
            }
            error => {
                push(&mut rec, 0.0, &x0, Side::After, nan, nan);
                rec.run.status = Status::Stopped { t: 0.0, error };
                return Ok(rec);
            }
        },
    };
    let steps = stepper.steps();
    let rows = (steps / n.saturating_mul(opts.record_every) + 2).min(1 << 16);
    rec.run.t.reserve(rows);
    rec.run.x.reserve(rows);
    rec.run.voltage.reserve(rows);
    rec.q_ref.reserve(rows);
    rec.command.reserve(rows);
    rec.saturated.reserve(rows);
    // The output delay line, filled with the voltages that hold the start currents at the
    // start's strut rates (eq. 95 at a steady current).
    let hold = match strut_state(plant, &x0) {
        Ok((_, ldot, i)) => drive.voltage(&i, &Vector6::zeros(), &ldot),
        Err(_) => nan,
    };
    let mut line = [hold; MAX_DELAY + 1];
    let lag = opts.delay + 1;
    let mut sample = 0usize;
    let every = OBSERVE_EVERY.max(n);
    let mut status = Status::Finished;
    'run: while !stepper.finished() {
        let t = stepper.t();
        let x = *stepper.state();
        let s = reference.sample(t, Side::After);
        let meas: Result<Measurement> =
            strut_state(plant, &x).map(|(l, ld, i)| sensors.read(&l, &ld, &i, period));
        let mut command = Vector6::zeros();
        let updated = meas.and_then(|meas| {
            if sample == 0 {
                controller.reset(t, &s, &meas)?;
            }
            controller.update(t, &s, &meas, &mut command)?;
            check_finite("controller voltage", &command)
        });
        if let Err(e) = updated {
            push(&mut rec, t, &x, Side::After, nan, nan);
            status = match e {
                HexaError::Interrupted => Status::Interrupted,
                error => Status::Stopped { t, error },
            };
            break;
        }
        line[sample % lag] = command;
        let held = line[(sample + 1) % lag];
        let row = sample
            .is_multiple_of(opts.record_every)
            .then(|| push(&mut rec, t, &x, Side::After, nan, held));
        let mut first = None;
        let mut flags = [0u8; 6];
        let mut ended = None;
        for _ in 0..n {
            if stepper.finished() {
                break;
            }
            let step = stepper.step_with(&mut |_, _| Ok(held), &mut |x, v| {
                let c = coupled(plant, x, v, joints, "simulate")?;
                first.get_or_insert(c.voltage);
                for (f, l) in flags.iter_mut().zip(c.limited) {
                    *f |= l;
                }
                Ok(c.xdot)
            });
            if let Err(fail) = step {
                if let e @ (HexaError::InvalidArgument { .. } | HexaError::MissingTable { .. }) =
                    fail.error
                {
                    return Err(e);
                }
                ended = Some(Status::Stopped {
                    t: fail.t,
                    error: fail.error,
                });
                break;
            }
            let done = stepper.done();
            if (done % every == 0 || stepper.finished())
                && observe(done as f64 / steps as f64).is_break()
            {
                ended = Some(Status::Interrupted);
                break;
            }
        }
        // The row's voltage is the first stage's (at the row's state), its flags the period's.
        if let Some(k) = row {
            rec.run.voltage[k] = first.unwrap_or_else(|| applied_at(plant, &x, &held));
            rec.saturated[k] = flags;
        }
        sample += 1;
        // The last state reached, where the run ends (at t_end, or at the last good state of
        // a step that failed, or where it was interrupted), is a row of its own.
        if ended.is_some() || stepper.finished() {
            let (t, x) = (stepper.t(), *stepper.state());
            if rec.run.t.last() != Some(&t) {
                push(
                    &mut rec,
                    t,
                    &x,
                    Side::Before,
                    applied_at(plant, &x, &held),
                    held,
                );
            }
        }
        if let Some(e) = ended {
            status = e;
            break 'run;
        }
    }
    rec.run.status = status;
    Ok(rec)
}

#[cfg(test)]
mod tests;
