//! A whole simulation run, as `hexapod.Machine.simulate` makes it: the checks of its
//! arguments, the start state (given, the input's own, or home at rest), the steps, and the
//! record of the states with the voltage applied at each.

use alloc::{borrow::ToOwned, format, string::String, vec, vec::Vec};
use core::cell::Cell;
use core::ops::ControlFlow;
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

use crate::control::Input;
use crate::drives::actuator::Drive;
use crate::drives::amplifier::Amplifier;
use crate::drives::coupled::{coupled, join, State};
use crate::dynamics::{inverse_dynamics, JointModel};
use crate::error::{check_finite, check_positive, HexaError, Result};
use crate::kinematics::inverse::lengths;
use crate::kinematics::inverse::{Pose, Rates};
use crate::math::types::Vector6;
use crate::model::machine::Machine;
use crate::motion::side::Side;
use crate::sim::simulate::{SimOptions, Stepper, MAX_STEPS};

/// Most rows one record may hold (10⁸, 14 GB of states).
pub const MAX_ROWS: usize = 100_000_000;

/// Grid steps between the observer's calls (rounded to a multiple of `record_every`).
pub const OBSERVE_EVERY: usize = 10_000;

/// The options of [`run`]: the horizon `[0, t_end]` in steps of `dt`, what is recorded, the
/// joint model, the start state and the breakpoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions<'a> {
    /// End time, s (> 0); the last step is shortened to end on it.
    pub t_end: f64,
    /// Step, s (> 0).
    pub dt: f64,
    /// Record every this many grid steps (≥ 1); the start and the end are always recorded.
    pub record_every: usize,
    /// Frictionless joints, or Coulomb friction in the spherical ones (section 10).
    pub joints: JointModel,
    /// The start state `(q, q̇, i)`; `None`: the input's own ([`Input::start`]), else home
    /// at rest ([`at_rest`]).
    pub x0: Option<State>,
    /// Times at which a step must end; `None`: the input's ([`Input::breakpoints`]).
    pub breakpoints: Option<&'a [f64]>,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// It reached `t_end`.
    Finished,
    /// The state left what the model describes (non-finite, a strut beyond its stroke, a
    /// singular pose, the angle convention's singular set, a friction fixed point that
    /// failed) at `t`, the record's last time.
    Stopped {
        /// The time of the last good state, s.
        t: f64,
        /// Why the next step failed.
        error: HexaError,
    },
    /// The observer or the input asked it to stop ([`HexaError::Interrupted`]).
    Interrupted,
}

/// What a run recorded: the times, the states and the voltage applied at each (the first
/// stage's input of the step that starts there; at the end, the last stage's, from before),
/// and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Times, s.
    pub t: Vec<f64>,
    /// States `(q, q̇, i)`.
    pub x: Vec<State>,
    /// Voltages, V (NaN where none was applied: a row whose time the input interrupted
    /// before it was asked).
    pub voltage: Vec<Vector6>,
    /// How the run ended.
    pub status: Status,
}

impl Record {
    /// The strut lengths of every row, m (NaN for a pose that has none).
    pub fn lengths(&self, m: &Machine) -> Vec<Vector6> {
        self.x
            .iter()
            .map(|x| {
                lengths(m, &x.fixed_rows::<6>(0).into_owned())
                    .unwrap_or_else(|_| Vector6::from_element(f64::NAN))
            })
            .collect()
    }

    /// `"ok"`, `"stopped"` or `"interrupted"`.
    pub fn status_name(&self) -> &'static str {
        match self.status {
            Status::Finished => "ok",
            Status::Stopped { .. } => "stopped",
            Status::Interrupted => "interrupted",
        }
    }

    /// What stopped or interrupted the run, in words; `None` when it finished.
    pub fn message(&self) -> Option<String> {
        match &self.status {
            Status::Finished => None,
            Status::Stopped { t, error } => Some(format!("stopped at t = {t}: {error}")),
            Status::Interrupted => Some(format!(
                "interrupted at t = {}: the record ends at the last step done",
                self.t.last().copied().unwrap_or(0.0)
            )),
        }
    }
}

/// Home at rest with the motor currents that hold it there (frictionless inverse dynamics,
/// `i = K_a F / K_t`, eqs. 82, 94).
pub fn at_rest(m: &Machine) -> Result<State> {
    let d = Drive::of(m, "simulate")?;
    let q = *m.home();
    let z = Vector6::zeros();
    let f = inverse_dynamics(m, &q, &z, &z, JointModel::Frictionless)?;
    Ok(join(&q, &z, &(f * (d.k_a / d.k_t))))
}

fn bad(argument: &'static str, message: String) -> HexaError {
    HexaError::InvalidArgument { argument, message }
}

/// What a run of `m` needs of its tables: mass properties, `[actuator]`, and `[friction]`
/// for Coulomb joints in the run (`joints`) or in its feed-forward input (`input_joints`).
pub fn check_tables(
    m: &Machine,
    joints: JointModel,
    input_joints: Option<JointModel>,
) -> Result<()> {
    Drive::of(m, "simulate")?;
    m.require_mass("simulate")?;
    if joints == JointModel::Coulomb || input_joints == Some(JointModel::Coulomb) {
        m.require_friction("simulate")?;
    }
    Ok(())
}

/// `dt` and `t_end` positive and finite.
pub fn check_times(t_end: f64, dt: f64) -> Result<()> {
    check_positive("dt", dt)?;
    check_positive("t_end", t_end)
}

/// The number of grid steps of a run to `t_end` with steps of `dt`, or the error that names
/// the bad one (before any computation).
pub fn check_horizon(t_end: f64, dt: f64, record_every: usize) -> Result<usize> {
    check_times(t_end, dt)?;
    if record_every == 0 {
        return Err(bad(
            "record_every",
            "must be an integer >= 1, got 0".to_owned(),
        ));
    }
    let ratio = t_end / dt;
    if !(ratio <= MAX_STEPS) {
        return Err(bad(
            "dt",
            format!("t_end / dt = {ratio:e} steps exceed the limit {MAX_STEPS:e}"),
        ));
    }
    let steps = (ratio * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    if steps / record_every + 2 > MAX_ROWS {
        return Err(bad(
            "record_every",
            format!(
                "{} recorded rows exceed the limit {MAX_ROWS:e}: record less often",
                steps / record_every + 2
            ),
        ));
    }
    Ok(steps)
}

/// What the voltage applied at each recorded row is: the input seen at the row's time from
/// after (the first stage of the step that starts there).
struct Voltages {
    volts: Vec<Vector6>,
    pending: Option<(usize, f64)>,
    last_before: Vector6,
    last_after: (f64, Vector6),
}

impl Voltages {
    /// Takes the input `v` seen at `(t, side)`; returns the row it gave its voltage to.
    fn seen(&mut self, t: f64, side: Side, v: Vector6) -> Option<usize> {
        match side {
            Side::After => {
                self.last_after = (t, v);
                if let Some((k, tk)) = self.pending {
                    if tk == t {
                        self.volts[k] = v;
                        self.pending = None;
                        return Some(k);
                    }
                }
            }
            Side::Before => self.last_before = v,
        }
        None
    }

    fn row(&mut self, t: f64) {
        self.volts.push(Vector6::from_element(f64::NAN));
        self.pending = Some((self.volts.len() - 1, t));
    }
}

/// The voltage at the start of a run that stops there, or NaN where the input interrupts
/// (Ctrl-C in a callable): the record is kept either way.
fn asked(v: Result<Vector6>) -> Result<Vector6> {
    match v {
        Err(HexaError::Interrupted) => Ok(Vector6::from_element(f64::NAN)),
        v => v,
    }
}

/// The voltage the amplifier applies for the input `v` at the state `x` (`v` itself where
/// the strut rates cannot be had: the state the model could not step from).
pub(crate) fn applied_at(m: &Machine, x: &State, v: &Vector6) -> Vector6 {
    let Some(a) = m.actuator() else { return *v };
    let amp = Amplifier::of(a);
    if amp.is_ideal() {
        return *v;
    }
    match strut_state(m, x) {
        Ok((_, ldot, _)) => amp.apply(&Drive::new(a), v, &ldot).0,
        Err(_) => *v,
    }
}

/// The strut lengths, strut rates and motor currents of the state `x`.
pub(crate) fn strut_state(m: &Machine, x: &State) -> Result<(Vector6, Vector6, Vector6)> {
    let (q, qd, i) = crate::drives::coupled::split(x);
    let pose = Pose::new(m, &q)?;
    let rates = Rates::new(&pose, &qd)?;
    Ok((pose.l, rates.ldot, i))
}

/// Whether a step's error is the caller's (a bad argument, a bad voltage, a missing table),
/// raised, rather than the state's, which ends the record.
fn refused(e: &HexaError) -> bool {
    matches!(
        e,
        HexaError::InvalidArgument { .. }
            | HexaError::NonFinite { argument: "v", .. }
            | HexaError::MissingTable { .. }
    )
}

/// Simulates `m` coupled to its drives from the start state over `[0, t_end]` with RK4 steps
/// of `dt` (see [`crate::sim::simulate::simulate`]), driven by `input`, and records it.
///
/// `observe(fraction done)` is called every [`OBSERVE_EVERY`] grid steps or so and at the
/// end; `ControlFlow::Break` interrupts the run there (Ctrl-C, a progress bar's cancel).
///
/// Errors, before the first step: a missing table, bad `dt`, `t_end` or `record_every`, a
/// step count past [`MAX_STEPS`] or a record past [`MAX_ROWS`], what the input refuses
/// ([`Input::prepare`]), a non-finite `x0`, a `dt` past RK4's stability limit at the start;
/// during the run, an error of the input other than [`HexaError::Interrupted`] (a bad
/// argument, a non-finite voltage). A state that leaves the model is not an error: the
/// record ends there with [`Status::Stopped`].
pub fn run(
    m: &Machine,
    opts: &RunOptions<'_>,
    input: &mut dyn Input,
    observe: &mut dyn FnMut(f64) -> ControlFlow<()>,
) -> Result<Record> {
    check_tables(m, opts.joints, None)?;
    let steps = check_horizon(opts.t_end, opts.dt, opts.record_every)?;
    input.prepare(m, opts.t_end, opts.dt)?;
    let x0 = match opts.x0 {
        Some(x) => {
            check_finite("x0", &x)?;
            x
        }
        None => match input.start(m)? {
            Some(x) => x,
            None => at_rest(m)?,
        },
    };
    let breakpoints: Vec<f64> = match opts.breakpoints {
        Some(b) => b.to_vec(),
        None => input.breakpoints().to_vec(),
    };
    let sim = SimOptions {
        t0: 0.0,
        t_end: opts.t_end,
        dt: opts.dt,
        breakpoints: &breakpoints,
        record_every: opts.record_every,
        joints: opts.joints,
    };
    let mut stepper = match Stepper::new(m, &x0, &sim) {
        Ok(s) => s,
        Err(stop) if refused(&stop.error) => return Err(stop.error),
        // A start state the model cannot describe (beyond the stroke, singular) is a run
        // that stops at once: its record is the start, with the voltage there.
        Err(stop) => {
            let voltage = vec![asked(input.voltage(m, 0.0, Side::After))?];
            return Ok(Record {
                t: vec![0.0],
                x: vec![x0],
                voltage,
                status: Status::Stopped {
                    t: 0.0,
                    error: stop.error,
                },
            });
        }
    };
    debug_assert_eq!(stepper.steps(), steps);
    // Grown as rows come, from at most 2¹⁶ reserved: a long run that stops early (or a
    // `record_every` just under the row limit) does not hold gigabytes it never fills.
    let rows = (steps / opts.record_every + 2).min(1 << 16);
    let mut t = Vec::with_capacity(rows);
    let mut x = Vec::with_capacity(rows);
    let mut seen = Voltages {
        volts: Vec::with_capacity(rows),
        pending: None,
        last_before: Vector6::from_element(f64::NAN),
        last_after: (f64::NAN, Vector6::zeros()),
    };
    t.push(0.0);
    x.push(x0);
    seen.row(0.0);
    let every = opts.record_every * (OBSERVE_EVERY / opts.record_every).max(1);
    // Whether the input itself interrupted (it is then not asked again).
    let mut by_input = false;
    let mut status = Status::Finished;
    // What the amplifier applied (`drives::amplifier`) at the stage that follows a row's
    // input: the row and its voltage. Without limits, the input itself.
    let row_stage: Cell<Option<usize>> = Cell::new(None);
    let applied: Cell<Option<(usize, Vector6)>> = Cell::new(None);
    let joints = opts.joints;
    while !stepper.finished() {
        let step = stepper.step_with(
            &mut |tt, side| {
                let v = input.voltage(m, tt, side)?;
                if let Some(k) = seen.seen(tt, side, v) {
                    row_stage.set(Some(k));
                }
                Ok(v)
            },
            &mut |x, v| {
                let c = coupled(m, x, v, joints, "simulate")?;
                if let Some(k) = row_stage.take() {
                    applied.set(Some((k, c.voltage)));
                }
                Ok(c.xdot)
            },
        );
        if let Some((k, v)) = applied.take() {
            seen.volts[k] = v;
        }
        match step {
            Ok(true) => {
                t.push(stepper.t());
                x.push(*stepper.state());
                seen.row(stepper.t());
            }
            Ok(false) => {}
            Err(stop) => {
                match stop.error {
                    HexaError::Interrupted => {
                        by_input = true;
                        status = Status::Interrupted;
                    }
                    error if refused(&error) => return Err(error),
                    error => {
                        if t.last() != Some(&stop.t) {
                            t.push(stop.t);
                            x.push(stop.state);
                            seen.row(stop.t);
                        }
                        // The failed step's first input is the one applied at the last good
                        // state.
                        if seen.last_after.0 == stop.t {
                            let v = applied_at(m, &stop.state, &seen.last_after.1);
                            if let Some(last) = seen.volts.last_mut() {
                                *last = v;
                            }
                        }
                        status = Status::Stopped { t: stop.t, error };
                    }
                }
                break;
            }
        }
        let done = stepper.done();
        if done % every == 0 || stepper.finished() {
            let fraction = (done as f64 / steps as f64).min(1.0);
            if observe(fraction).is_break() {
                status = Status::Interrupted;
                break;
            }
        }
    }
    // The last row's voltage, of a run that did not stop: the input from before its time, as
    // the amplifier applies it at the last state.
    if !matches!(status, Status::Stopped { .. }) {
        let before = match x.last() {
            Some(last) => applied_at(m, last, &seen.last_before),
            None => seen.last_before,
        };
        if let Some(v) = seen.volts.last_mut() {
            if v.iter().any(|e| e.is_nan()) {
                *v = before;
            }
        }
    }
    let mut voltage = seen.volts;
    // A row still without its voltage (none was seen at its time) is evaluated, unless the
    // input interrupted the run: it is then not asked again.
    if !by_input {
        for (k, v) in voltage.iter_mut().enumerate() {
            if v.iter().any(|e| e.is_nan()) {
                match input.voltage(m, t[k], Side::After) {
                    Ok(u) => *v = u,
                    Err(HexaError::Interrupted) => {
                        status = Status::Interrupted;
                        break;
                    }
                    Err(e) => return Err(e),
                }
            }
        }
    }
    Ok(Record {
        t,
        x,
        voltage,
        status,
    })
}

#[cfg(test)]
mod tests {
    //! The runs of tests/test_sim_parity.py, made here in Rust: both compare a digest of every
    //! bit of the record (times, states, voltages, status) with tests/data/simulations.toml,
    //! so that Python and Rust get the same numbers bit for bit.
    use super::*;
    use crate::control::FnInput;
    use crate::io::examples::example;
    use crate::motion::circle::{tilted_circle, TRAPEZOID_9_1};
    use crate::sim::input::{FeedForwardInput, Grid, Hold};
    use crate::JointCode;

    const GOLDEN: &str = include_str!("../../../../tests/data/simulations.toml");

    /// FNV-1a over the little-endian bytes of every number, then the status name.
    fn digest(r: &Record) -> String {
        let mut h: u64 = 0xcbf29ce484222325;
        let mut eat = |bytes: &[u8]| {
            for b in bytes {
                h ^= u64::from(*b);
                h = h.wrapping_mul(0x100000001b3);
            }
        };
        for k in 0..r.t.len() {
            eat(&r.t[k].to_le_bytes());
            for v in r.x[k].iter().chain(r.voltage[k].iter()) {
                eat(&v.to_le_bytes());
            }
        }
        eat(r.status_name().as_bytes());
        format!("{h:016x}")
    }

    fn golden(case: &str, key: &str) -> String {
        let table: toml::Table = toml::from_str(GOLDEN).unwrap();
        table[case][key].as_str().unwrap().to_owned()
    }

    /// The grid of the parity cases: `v[k][j] = (j + 1) / 2 + k / 100` V.
    fn rows(n: usize) -> Vec<Vector6> {
        (0..n)
            .map(|k| Vector6::from_fn(|j, _| (j + 1) as f64 * 0.5 + k as f64 * 0.01))
            .collect()
    }

    fn opts(t_end: f64, dt: f64, record_every: usize, joints: JointModel) -> RunOptions<'static> {
        RunOptions {
            t_end,
            dt,
            record_every,
            joints,
            x0: None,
            breakpoints: None,
        }
    }

    /// A run with an observer that never interrupts.
    fn attempt(m: &Machine, o: &RunOptions<'_>, input: &mut dyn Input) -> Result<Record> {
        run(m, o, input, &mut |_| ControlFlow::Continue(()))
    }

    fn go(m: &Machine, o: &RunOptions<'_>, input: &mut dyn Input) -> Record {
        attempt(m, o, input).unwrap()
    }

    /// A run of the parity grid of `n` rows at `dt` = 1e-4 s, held.
    fn on_grid(m: &Machine, o: &RunOptions<'_>, n: usize) -> Result<Record> {
        let v = rows(n);
        attempt(m, o, &mut Grid::new(&v, 1e-4, Hold::Zoh).unwrap())
    }

    #[test]
    fn the_parity_runs_match_their_digests() {
        let free = JointModel::Frictionless;
        let ss = Machine::ingersoll(JointCode::SS);
        let mut out = Vec::new();
        for (name, hold, n) in [
            ("grid_zoh", Hold::Zoh, 200),
            ("grid_linear", Hold::Linear, 201),
        ] {
            let v = rows(n);
            let r = go(
                &ss,
                &opts(0.02, 1e-4, 1, free),
                &mut Grid::new(&v, 1e-4, hold).unwrap(),
            );
            out.push((name, r));
        }
        let circle = tilted_circle(TRAPEZOID_9_1);
        let r = go(
            &ss,
            &opts(0.05, 2e-4, 5, free),
            &mut FeedForwardInput::new(&circle, free),
        );
        out.push(("trajectory", r));
        let us = Machine::ingersoll(JointCode::US);
        let c = JointModel::Coulomb;
        let r = go(
            &us,
            &opts(0.01, 1e-4, 3, c),
            &mut FeedForwardInput::new(&circle, c),
        );
        out.push(("trajectory_friction", r));
        let desk = example("desk").unwrap();
        let mut wave = FnInput(|t: f64, _| Ok(Vector6::from_element(2.0 * t)));
        let r = go(&desk, &opts(0.01, 1e-4, 7, free), &mut wave);
        out.push(("callable_desk", r));
        // A run that leaves the stroke, one a callable interrupts, one past 10⁴ steps.
        let down = vec![Vector6::from_element(-2000.0); 2000];
        let r = go(
            &ss,
            &opts(0.2, 1e-4, 20, free),
            &mut Grid::new(&down, 1e-4, Hold::Zoh).unwrap(),
        );
        out.push(("stopped", r));
        let mut until = FnInput(|t: f64, _| {
            if t >= 0.005 {
                Err(HexaError::Interrupted)
            } else {
                Ok(Vector6::from_element(2.0 * t))
            }
        });
        out.push((
            "interrupted",
            go(&ss, &opts(0.01, 1e-4, 1, free), &mut until),
        ));
        let rest = at_rest(&ss).unwrap().fixed_rows::<6>(12).into_owned()
            * ss.actuator().unwrap().resistance;
        let held = vec![rest; 12_000];
        let r = go(
            &ss,
            &opts(1.2, 1e-4, 1000, free),
            &mut Grid::new(&held, 1e-4, Hold::Zoh).unwrap(),
        );
        out.push(("long_at_rest", r));
        for (name, r) in &out {
            assert!(r.t.len() > 2, "{name}: {:?}", r.status);
            println!(
                "[{name}]\ndigest = \"{}\"  # {} rows\nstatus = \"{}\"",
                digest(r),
                r.t.len(),
                r.status_name()
            );
        }
        for (name, r) in &out {
            assert_eq!(digest(r), golden(name, "digest"), "{name}");
            assert_eq!(r.status_name(), golden(name, "status"), "{name}");
        }
    }

    #[test]
    fn the_feedforward_cache_changes_no_bit() {
        // The cached feed-forward against every stage evaluated afresh: along the circle
        // (switch times) and along a sampled motion (knots, where the two sides of a time
        // agree only to rounding).
        let m = Machine::ingersoll(JointCode::SS);
        let circle = tilted_circle(TRAPEZOID_9_1);
        let home = *m.home();
        let times = [0.0, 0.05, 0.1, 0.15];
        let q: Vec<_> = times
            .iter()
            .map(|&t| home + Vector6::new(0.02 * t, 0.0, 0.01 * t * t, 0.0, 0.0, 0.1 * t))
            .collect();
        let sampled = crate::motion::trajectory::Trajectory::from_samples(&times, &q).unwrap();
        let free = JointModel::Frictionless;
        for (traj, t_end, dt) in [(&circle, 1.2, 1e-3), (&sampled, 0.15, 1e-3)] {
            let o = opts(t_end, dt, 1, free);
            let cached = go(&m, &o, &mut FeedForwardInput::new(traj, free));
            let mut fresh = FeedForwardInput::new(traj, free);
            let bps = fresh.breakpoints().to_vec();
            let mut plain = FnInput(|t: f64, side| {
                Ok(crate::drives::feedforward::feedforward(&m, traj, t, side, free)?.voltage)
            });
            let o2 = RunOptions {
                breakpoints: Some(&bps),
                x0: fresh.start(&m).unwrap(),
                ..o
            };
            let uncached = go(&m, &o2, &mut plain);
            assert_eq!(cached.status, Status::Finished);
            let bits = |r: &Record| -> Vec<u64> {
                let states = r.x.iter().flat_map(|x| x.iter());
                let volts = r.voltage.iter().flat_map(|v| v.iter());
                states.chain(volts).map(|e| e.to_bits()).collect()
            };
            assert_eq!(bits(&cached), bits(&uncached));
        }
    }

    #[test]
    fn an_interrupt_keeps_the_record_and_the_observer_sees_the_fractions() {
        let m = Machine::ingersoll(JointCode::SS);
        let v = rows(30_000);
        let mut seen = Vec::new();
        let o = opts(3.0, 1e-4, 1000, JointModel::Frictionless);
        let r = run(
            &m,
            &o,
            &mut Grid::new(&v, 1e-4, Hold::Zoh).unwrap(),
            &mut |f| {
                seen.push(f);
                if seen.len() == 2 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
        .unwrap();
        assert_eq!(seen, [1.0 / 3.0, 2.0 / 3.0]);
        assert_eq!(r.status, Status::Interrupted);
        assert_eq!(r.t.len(), 21);
        assert!((r.t[20] - 2.0).abs() < 1e-12);
        assert!(r.voltage.iter().all(|v| v.iter().all(|x| x.is_finite())));
        assert!(r.message().unwrap().starts_with("interrupted at t = 2"));
    }

    #[test]
    fn a_start_beyond_the_stroke_is_a_run_that_stops_at_once() {
        let m = Machine::ingersoll(JointCode::SS);
        let mut x0 = at_rest(&m).unwrap();
        x0[1] = 3.0; // platform 2.7 m above home: every strut past its stroke
        let v = rows(10);
        let o = RunOptions {
            x0: Some(x0),
            ..opts(0.001, 1e-4, 1, JointModel::Frictionless)
        };
        let r = on_grid(&m, &o, v.len()).unwrap();
        assert_eq!((r.t.as_slice(), r.x.as_slice()), (&[0.0][..], &[x0][..]));
        assert_eq!(r.voltage, [v[0]]);
        assert!(matches!(
            r.status,
            Status::Stopped {
                t: 0.0,
                error: HexaError::StrutOutOfRange { .. }
            }
        ));
    }

    #[test]
    fn bad_arguments_name_themselves_before_the_first_step() {
        let m = Machine::ingersoll(JointCode::SS);
        let v = rows(10);
        let free = JointModel::Frictionless;
        let cases: [(RunOptions<'_>, &str); 5] = [
            (opts(0.001, 0.0, 1, free), "dt"),
            (opts(f64::NAN, 1e-4, 1, free), "t_end"),
            (opts(0.001, 1e-4, 0, free), "record_every"),
            (opts(1e9, 1e-4, 1, free), "dt"),
            (opts(0.00105, 1e-4, 1, free), "t_end"),
        ];
        for (o, argument) in cases {
            let e = on_grid(&m, &o, v.len()).unwrap_err();
            assert!(
                matches!(e, HexaError::InvalidArgument { argument: a, .. } if a == argument),
                "{e}"
            );
        }
        // The grid's rows against the horizon.
        let e = on_grid(&m, &opts(0.002, 1e-4, 1, free), v.len()).unwrap_err();
        assert!(e.to_string().contains("expected shape (20, 6)"), "{e}");
        let mut f = crate::io::machine_file::MachineFile::from_machine(&m);
        f.actuator = None;
        let bare = f.to_machine().unwrap();
        let e = on_grid(&bare, &opts(0.001, 1e-4, 1, free), v.len()).unwrap_err();
        assert!(
            matches!(
                e,
                HexaError::MissingTable {
                    method: "simulate",
                    ..
                }
            ),
            "{e}"
        );
    }
}
