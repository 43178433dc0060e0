//! Layer 6, control in the loop: what sets the drives' voltages while the machine is
//! simulated. Two seams: an open-loop [`Input`], asked for the six motor voltages at every
//! RK4 stage (voltage grids and a trajectory's feed-forward in `sim::input`, any closure as
//! [`FnInput`]); and a sampled [`controller::Controller`], which reads the
//! [`sensors`] every period and whose voltages are held between samples (`sim::closed_loop`
//! runs it): a [`pid::Pid`] per strut (gains from [`design::design_pid`]) and
//! [`computed_torque::ComputedTorque`] in task space.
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

pub mod computed_torque;
pub mod controller;
pub mod design;
pub mod pid;
pub mod sensors;

use crate::drives::coupled::State;
use crate::error::Result;
use crate::math::types::Vector6;
use crate::model::machine::Machine;
use crate::motion::side::Side;

/// A voltage input of a simulation.
pub trait Input {
    /// The six motor voltages, V, at time `t`, its limit from `side` where the input jumps.
    /// Called at every RK4 stage time in increasing order of steps (within a step: `t`,
    /// `t + dt/2` twice, `t + dt` from before), and after the run once more at the time of any
    /// recorded row no stage saw (the start of a run that stops there).
    /// [`crate::HexaError::Interrupted`] ends the run after its last whole step, keeping its record;
    /// any other error stops it.
    fn voltage(&mut self, m: &Machine, t: f64, side: Side) -> Result<Vector6>;

    /// The times at which the input jumps or loses smoothness: a step ends on each.
    fn breakpoints(&self) -> &[f64] {
        &[]
    }

    /// The state a run starts from when it is given none; `None`: home at rest
    /// (`sim::run::at_rest`).
    fn start(&mut self, _m: &Machine) -> Result<Option<State>> {
        Ok(None)
    }

    /// Checks, before the run, what the input needs of the machine and of the horizon
    /// `[0, t_end]` on the grid of `dt`.
    fn prepare(&mut self, _m: &Machine, _t_end: f64, _dt: f64) -> Result<()> {
        Ok(())
    }
}

/// Any closure `v(t, side)` as an [`Input`].
#[derive(Debug, Clone, Copy)]
pub struct FnInput<F>(pub F);

impl<F: FnMut(f64, Side) -> Result<Vector6>> Input for FnInput<F> {
    fn voltage(&mut self, _m: &Machine, t: f64, side: Side) -> Result<Vector6> {
        (self.0)(t, side)
    }
}
