//! Fixed-step RK4 simulation of the coupled system (section 9): [`rk4_step`] advances one
//! state by one step, allocation- and panic-free, from a controller's loop; [`simulate`]
//! drives it over a horizon: steps of `dt` on the grid `t_k = k dt`, a step split where it
//! would cross a breakpoint, and a stop, with the time and the state, when the state leaves
//! what the model can describe.
// On the per-call paths (what a servo loop calls every cycle) nothing may panic.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

use crate::drives::coupled::{state_derivative, State};
use crate::dynamics::joints::JointModel;
use crate::error::{check_finite, check_positive, HexaError, Result};
use crate::kinematics::inverse::{angles_of, lengths};
use crate::kinematics::singularity::FORMULATION_MARGIN_MIN;
use crate::math::types::Vector6;
use crate::model::machine::Machine;
use crate::motion::side::Side;
use crate::sim::stability::step_limit;
use alloc::{borrow::ToOwned, format, string::String};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;
/// One classical RK4 step of length `dt` from `(t, x)`, the voltages from `input(t, side)` at
/// the stage times `t`, `t + dt/2` (twice) and `t + dt` (its limit from before). With a
/// voltage held over the step (zero-order hold, as a digital controller applies it) pass
/// `|_, _| Ok(v)`.
///
/// On error `x` is left as it was.
pub fn rk4_step(
    m: &Machine,
    x: &mut State,
    t: f64,
    dt: f64,
    joints: JointModel,
    input: &mut impl FnMut(f64, Side) -> Result<Vector6>,
) -> Result<()> {
    rk4_step_with(x, t, dt, input, &mut |x, v| {
        state_derivative(m, x, v, joints)
    })
}

/// [`rk4_step`] of any state derivative `f(x, v)` (the closed loop's sees the amplifier's
/// limits at every stage).
#[inline]
pub(crate) fn rk4_step_with(
    x: &mut State,
    t: f64,
    dt: f64,
    input: &mut impl FnMut(f64, Side) -> Result<Vector6>,
    f: &mut impl FnMut(&State, &Vector6) -> Result<State>,
) -> Result<()> {
    let half = 0.5 * dt;
    let mut f = |x: &State, v: Vector6| f(x, &v);
    let k1 = f(x, input(t, Side::After)?)?;
    let k2 = f(&(*x + k1 * half), input(t + half, Side::After)?)?;
    let k3 = f(&(*x + k2 * half), input(t + half, Side::After)?)?;
    let k4 = f(&(*x + k3 * dt), input(t + dt, Side::Before)?)?;
    let next = *x + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
    *x = crate::error::check_result("simulation state", next)?;
    Ok(())
}

/// Options of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions<'a> {
    /// Start time, s.
    pub t0: f64,
    /// End time, s (> `t0`); the last step is shortened to end on it.
    pub t_end: f64,
    /// Step, s (> 0).
    pub dt: f64,
    /// Times, sorted or not, at which a step must end (an input's switch times).
    pub breakpoints: &'a [f64],
    /// Record every this many grid steps (≥ 1); the start and the end are always recorded.
    pub record_every: usize,
    /// Frictionless joints, or Coulomb friction in the spherical ones (section 10).
    pub joints: JointModel,
}

impl SimOptions<'_> {
    /// From 0 to `t_end` in steps of `dt`, every step recorded, no breakpoints, frictionless
    /// joints: the rest by struct update, `SimOptions { record_every: 10, ..SimOptions::new(1.0,
    /// 1e-4) }`.
    pub fn new(t_end: f64, dt: f64) -> Self {
        SimOptions {
            t0: 0.0,
            t_end,
            dt,
            breakpoints: &[],
            record_every: 1,
            joints: JointModel::Frictionless,
        }
    }
}

/// How a simulation that stopped early stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct SimStop {
    /// The time of the last good state, s.
    pub t: f64,
    /// The last good state.
    pub state: State,
    /// Why the next step was refused.
    pub error: HexaError,
}

/// Most grid steps of one simulation (10⁹: over a day at 10 kHz).
pub const MAX_STEPS: f64 = 1e9;

/// A simulation advanced step by step: the checks of [`simulate`] made once by
/// [`Stepper::new`], then one grid step per [`Stepper::step`]. For a caller that does
/// something between steps (record, look at the state, stop on a signal) without giving up
/// the grid `t_k = t0 + k dt`. Allocates nothing.
#[derive(Debug, Clone)]
pub struct Stepper<'m, 'b> {
    m: &'m Machine,
    opts: SimOptions<'b>,
    steps: usize,
    k: usize,
    t: f64,
    x: State,
}

impl<'m, 'b> Stepper<'m, 'b> {
    /// Checks the options and the start state (see [`simulate`]).
    // The stop carries the state by value: boxing it would allocate, and it is returned once.
    #[allow(clippy::result_large_err)]
    pub fn new(
        m: &'m Machine,
        x0: &State,
        opts: &SimOptions<'b>,
    ) -> core::result::Result<Self, SimStop> {
        let SimOptions { t0, t_end, dt, .. } = *opts;
        let stop = |error: HexaError| SimStop {
            t: t0,
            state: *x0,
            error,
        };
        let bad = |argument: &'static str, message: String| {
            stop(HexaError::InvalidArgument { argument, message })
        };
        check_positive("dt", dt).map_err(stop)?;
        if !(t0.is_finite() && t_end.is_finite() && t_end > t0) {
            return Err(bad(
                "t_end",
                format!("must be finite and after the start {t0}, got {t_end}"),
            ));
        }
        let steps = ((t_end - t0) / dt * (1.0 - 1e-12)).ceil();
        if !(steps <= MAX_STEPS) {
            return Err(bad(
                "dt",
                format!("{steps:e} steps to t_end exceed the limit {MAX_STEPS:e}"),
            ));
        }
        if opts.record_every == 0 {
            return Err(bad(
                "record_every",
                "must be an integer >= 1, got 0".to_owned(),
            ));
        }
        if let Some(b) = opts.breakpoints.iter().find(|b| !b.is_finite()) {
            return Err(bad("breakpoints", format!("not finite: {b}")));
        }
        check_state(m, x0).map_err(stop)?;
        // A step past RK4's stability limit at the start diverges there whatever the input: a
        // bad argument, said before the run rather than as a strut leaving its stroke later.
        // (A state whose linearisation cannot be had is left to the steps to report.)
        if let Ok(limit) = step_limit(m, x0, &Vector6::zeros()) {
            if dt > limit.dt_max {
                let (re, im) = limit.eigenvalue;
                return Err(bad(
                    "dt",
                    format!(
                        "{dt:e} s is past RK4's stability limit at the start state, \
                         {:.4e} s, set by the linearised system's mode of eigenvalue \
                         {re:.4e} {} {:.4e}i 1/s there (usually the drives' current and \
                         strut): at this step it grows whatever the input; take dt below \
                         the limit (a few times below for an accurate current)",
                        limit.dt_max,
                        if im < 0.0 { '-' } else { '+' },
                        im.abs()
                    ),
                ));
            }
        }
        Ok(Stepper {
            m,
            opts: *opts,
            steps: steps as usize,
            k: 0,
            t: t0,
            x: *x0,
        })
    }

    /// Grid steps of the whole run.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Grid steps done.
    pub fn done(&self) -> usize {
        self.k
    }

    /// Whether the run has reached `t_end`.
    pub fn finished(&self) -> bool {
        self.k >= self.steps
    }

    /// The time of the current state, s.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.x
    }

    /// Advances one grid step, to `t0 + (k + 1) dt` (the last one to `t_end`), split at
    /// every breakpoint inside it; returns whether the state reached is one to record
    /// (every `record_every` steps, and the end). A failed step leaves the stepper at the
    /// last good state and returns it in the [`SimStop`]. After the end it does nothing.
    #[allow(clippy::result_large_err)]
    pub fn step(
        &mut self,
        input: &mut impl FnMut(f64, Side) -> Result<Vector6>,
    ) -> core::result::Result<bool, SimStop> {
        let (m, joints) = (self.m, self.opts.joints);
        self.step_with(input, &mut |x, v| state_derivative(m, x, v, joints))
    }

    /// [`Stepper::step`] with the state derivative `f(x, v)`.
    #[allow(clippy::result_large_err)]
    #[inline]
    pub(crate) fn step_with(
        &mut self,
        input: &mut impl FnMut(f64, Side) -> Result<Vector6>,
        f: &mut impl FnMut(&State, &Vector6) -> Result<State>,
    ) -> core::result::Result<bool, SimStop> {
        if self.finished() {
            return Ok(false);
        }
        let SimOptions {
            t0,
            t_end,
            dt,
            breakpoints,
            record_every,
            ..
        } = self.opts;
        let (m, k, steps) = (self.m, self.k, self.steps);
        // Breakpoints closer than this to a grid time are taken as on it: the step then ends
        // exactly on the breakpoint, whose float is what the input compares with.
        let tol = 1e-9 * dt;
        let grid = if k + 1 == steps {
            t_end
        } else {
            t0 + (k + 1) as f64 * dt
        };
        let t = self.t;
        let b = breakpoints
            .iter()
            .copied()
            .find(|&bp| (bp - grid).abs() <= tol && bp > t + tol)
            .unwrap_or(grid);
        // Sub-steps: [t, b] split at every breakpoint strictly inside it (allocation-free:
        // the next breakpoint after the current time, found by a scan).
        while self.t < b {
            let t = self.t;
            let next = breakpoints
                .iter()
                .copied()
                .filter(|&bp| bp > t + tol && bp < b - tol)
                .fold(b, f64::min);
            let before = self.x;
            let stop = |error| SimStop {
                t,
                state: before,
                error,
            };
            rk4_step_with(&mut self.x, t, next - t, input, f).map_err(stop)?;
            if let Err(e) = check_state(m, &self.x) {
                self.x = before;
                return Err(stop(e));
            }
            self.t = next;
        }
        self.k += 1;
        Ok(self.k.is_multiple_of(record_every) || self.k == steps)
    }
}

/// Integrates from `x0` at `opts.t0` to `opts.t_end` with [`rk4_step`], calling
/// `record(t, &x)` at the start, every `record_every` grid steps and at the end.
///
/// After every step the state is checked: finite, every strut within the stroke, and the
/// pose off the angle convention's singular set (`|det T| ≥ 1e-6`). The first failure, or
/// any error of the step itself, stops the run with a [`SimStop`] carrying the last good
/// state and its time (recorded or not, by `record_every`). Bad options stop it before the
/// first step with [`HexaError::InvalidArgument`]: among them a `dt` past RK4's stability
/// limit at `x0` ([`crate::sim::stability::step_limit`]). Allocates nothing. The same run,
/// one step at a time: [`Stepper`].
#[allow(clippy::result_large_err)]
pub fn simulate(
    m: &Machine,
    x0: &State,
    opts: &SimOptions<'_>,
    input: &mut impl FnMut(f64, Side) -> Result<Vector6>,
    record: &mut impl FnMut(f64, &State),
) -> core::result::Result<(), SimStop> {
    let mut stepper = Stepper::new(m, x0, opts)?;
    record(opts.t0, x0);
    while !stepper.finished() {
        if stepper.step(input)? {
            record(stepper.t(), stepper.state());
        }
    }
    Ok(())
}

/// The checks [`simulate`] makes of every state.
fn check_state(m: &Machine, x: &State) -> Result<()> {
    check_finite("x", x)?;
    let q = x.fixed_rows::<6>(0).into_owned();
    m.check_stroke(&lengths(m, &q)?)?;
    let margin = m.orientation().formulation_margin(&angles_of(&q));
    if !(margin >= FORMULATION_MARGIN_MIN) {
        return Err(HexaError::Singular {
            what: "Euler-rate map T (the angle convention's singular set)",
            measure: margin,
            threshold: FORMULATION_MARGIN_MIN,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests;
