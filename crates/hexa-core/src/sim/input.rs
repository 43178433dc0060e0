//! The voltage inputs of a simulation that are not controllers: a voltage grid held or
//! interpolated ([`Grid`]) and a trajectory's exact feed-forward ([`FeedForwardInput`]).
//! Both implement `control::Input`, the seam every input plugs into (a closure through
//! `control::FnInput`, a controller of the `control` layer directly).

use crate::control::Input;
use crate::drives::coupled::{join, State};
use crate::drives::feedforward::feedforward_at;
use crate::dynamics::joints::JointModel;
use crate::error::{HexaError, Result};
use crate::math::types::Vector6;
use crate::model::machine::Machine;
use crate::motion::side::Side;
use crate::motion::trajectory::{Sample, Trajectory};
use alloc::{borrow::ToOwned, format, vec::Vec};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// How a [`Grid`] turns its rows into a voltage between grid times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// Row k over `[t_k, t_k+1)`, as a digital controller applies it (zero-order hold).
    Zoh,
    /// Linear between the rows at `t_k` and `t_k+1`.
    Linear,
}

impl Hold {
    /// `"zoh"` or `"linear"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "zoh" => Some(Hold::Zoh),
            "linear" => Some(Hold::Linear),
            _ => None,
        }
    }

    /// The name [`Hold::parse`] reads.
    pub fn as_str(self) -> &'static str {
        match self {
            Hold::Zoh => "zoh",
            Hold::Linear => "linear",
        }
    }
}

/// Voltages on the grid `t_k = k dt`: one row per step with [`Hold::Zoh`], one per grid time
/// (a row more) with [`Hold::Linear`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<'a> {
    rows: &'a [Vector6],
    dt: f64,
    hold: Hold,
}

impl<'a> Grid<'a> {
    /// The grid of `rows`, `dt` s apart. Errors: no rows, a non-finite one
    /// ([`HexaError::NonFinite`], `index` counting row by row: `6 k + j`).
    pub fn new(rows: &'a [Vector6], dt: f64, hold: Hold) -> Result<Self> {
        if rows.is_empty() {
            return Err(HexaError::InvalidArgument {
                argument: "voltage",
                message: "has no rows".to_owned(),
            });
        }
        for (k, r) in rows.iter().enumerate() {
            if let Some(j) = r.iter().position(|x| !x.is_finite()) {
                return Err(HexaError::NonFinite {
                    argument: "voltage",
                    index: 6 * k + j,
                    value: r[j],
                });
            }
        }
        Ok(Grid { rows, dt, hold })
    }

    /// The rows a run over `[0, t_end]` with steps of `dt` needs: `K = t_end / dt` (a whole
    /// number, to 1e-9) with [`Hold::Zoh`], `K + 1` with [`Hold::Linear`].
    pub fn rows_needed(t_end: f64, dt: f64, hold: Hold) -> Result<usize> {
        let ratio = t_end / dt;
        let k = ratio.round();
        if !((ratio - k).abs() <= 1e-9 * ratio.max(1.0) && k >= 1.0) {
            return Err(HexaError::InvalidArgument {
                argument: "t_end",
                message: format!(
                    "with an array of voltages, t_end must be a whole number of steps dt, \
                     got t_end / dt = {ratio}"
                ),
            });
        }
        Ok(k as usize + usize::from(hold == Hold::Linear))
    }

    /// The error of a grid of the wrong shape, `got` (e.g. `"(6,)"` or `"(10, 6)"`), for a
    /// run that needs `needed` rows.
    pub fn shape_error(needed: usize, hold: Hold, got: &str) -> HexaError {
        HexaError::InvalidArgument {
            argument: "voltage",
            message: format!(
                "with hold={:?} expected shape ({needed}, 6) (one row per grid time), got {got}",
                hold.as_str()
            ),
        }
    }
}

impl Input for Grid<'_> {
    fn voltage(&mut self, _m: &Machine, t: f64, side: Side) -> Result<Vector6> {
        let rows = self.rows;
        let x = t / self.dt;
        let last = rows.len() - 1;
        Ok(match self.hold {
            Hold::Linear => {
                let k = (x.floor().max(0.0) as usize).min(last.saturating_sub(1));
                let f = (x - k as f64).clamp(0.0, 1.0);
                rows[k] * (1.0 - f) + rows[(k + 1).min(last)] * f
            }
            Hold::Zoh => {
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
                rows[(k.max(0.0) as usize).min(last)]
            }
        })
    }

    fn prepare(&mut self, _m: &Machine, t_end: f64, dt: f64) -> Result<()> {
        let needed = Grid::rows_needed(t_end, dt, self.hold)?;
        if self.rows.len() != needed {
            return Err(Grid::shape_error(
                needed,
                self.hold,
                &format!("({}, 6)", self.rows.len()),
            ));
        }
        if dt != self.dt {
            return Err(HexaError::InvalidArgument {
                argument: "dt",
                message: format!("{dt} is not the voltage grid's step {}", self.dt),
            });
        }
        Ok(())
    }
}

/// A trajectory's exact feed-forward voltage (`drives::feedforward`) by a joint model: the
/// input that makes the simulated machine follow the trajectory to the integration error
/// (with the same joint model as the run).
///
/// Its breakpoints are the trajectory's switch times and its end; a run it starts begins at
/// the trajectory's start with its feed-forward current. The voltage is a function of the
/// trajectory's sample alone, so a stage whose sample equals the last one's to the bit takes
/// its voltage: the two mid-step stages share one, and a step's last stage and the next
/// step's first share one wherever the two sides of the time agree (everywhere but at a
/// switch time or a sampled motion's knot). Two feed-forwards a step, not four.
#[derive(Debug, Clone)]
pub struct FeedForwardInput<'a> {
    traj: &'a Trajectory,
    joints: JointModel,
    breakpoints: Vec<f64>,
    /// The last two evaluations: the machine's address, the time, the sample there and its
    /// voltage.
    cache: [Option<(usize, f64, Sample, Vector6)>; 2],
    next: usize,
}

impl<'a> FeedForwardInput<'a> {
    /// The feed-forward of `traj` with `joints`.
    pub fn new(traj: &'a Trajectory, joints: JointModel) -> Self {
        let mut breakpoints = traj.switch_times().to_vec();
        breakpoints.push(traj.duration());
        FeedForwardInput {
            traj,
            joints,
            breakpoints,
            cache: [None, None],
            next: 0,
        }
    }
}

/// Whether two samples are the same to the bit (`-0.0` and `0.0` differ: a sign of zero can
/// reach an `atan2`).
fn same_bits(a: &Sample, b: &Sample) -> bool {
    let parts = |s: &Sample| [s.q, s.qd, s.qdd, s.qddd];
    parts(a).iter().zip(parts(b).iter()).all(|(x, y)| {
        x.iter()
            .zip(y.iter())
            .all(|(u, v)| u.to_bits() == v.to_bits())
    })
}

impl Input for FeedForwardInput<'_> {
    fn voltage(&mut self, m: &Machine, t: f64, side: Side) -> Result<Vector6> {
        let s = self.traj.sample(t, side);
        let at = core::ptr::from_ref(m) as usize;
        if let Some((.., v)) = self
            .cache
            .iter()
            .flatten()
            .find(|(mc, tc, sc, _)| *mc == at && *tc == t && same_bits(sc, &s))
        {
            return Ok(*v);
        }
        let v = feedforward_at(m, &s, self.joints)?.voltage;
        self.cache[self.next] = Some((at, t, s, v));
        self.next = 1 - self.next;
        Ok(v)
    }

    fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }

    fn start(&mut self, m: &Machine) -> Result<Option<State>> {
        let s = self.traj.sample(0.0, Side::After);
        let i = feedforward_at(m, &s, self.joints)?.current;
        Ok(Some(join(&s.q, &s.qd, &i)))
    }

    fn prepare(&mut self, m: &Machine, _t_end: f64, _dt: f64) -> Result<()> {
        // A new run: nothing of an earlier one's (whose machine may be gone) is reused.
        self.cache = [None, None];
        if self.joints == JointModel::Coulomb {
            m.require_friction("simulate")?;
        }
        Ok(())
    }
}
