//! The rigid body coupled to its six drives (section 9, Fig. 7), a third-order system, and
//! its fixed-step RK4 simulation.
//!
//! # The state derivative
//!
//! The state is `x = (q, q̇, i)`, 18 numbers (pose in the machine's angle convention, its
//! rates, the six motor currents); the input is the six motor voltages `v`. Eq. 90 in
//! Cartesian space, `K_a Jᵀ (M q̈ + h) + M_a (J⁻¹ q̈ + (dJ⁻¹/dt) q̇) + V_a l̇ = τ_m`, with
//! `h = N + G`, `τ_m = K_t i` (eq. 94), multiplied by `J⁻ᵀ / K_a` becomes symmetric positive
//! definite:
//!
//! ```text
//! (M + (M_a/K_a) J⁻ᵀ J⁻¹) q̈ = J⁻ᵀ (τ_m/K_a − (M_a/K_a) (dJ⁻¹/dt) q̇ − (V_a/K_a) l̇) − h
//! ```
//!
//! solved by Cholesky; never a general LU, and no `J = (J⁻¹)⁻¹`. The currents follow eq. 95,
//! `L di/dt = v − R i − K_b θ̇_m` with `θ̇_m = (2π n/p) l̇` (eq. 96). Tests check the result
//! against eq. 86 (joint space) and eq. 90 as printed.
//!
//! # Integration
//!
//! [`rk4_step`] advances one state by one step, allocation- and panic-free, from a
//! controller's loop. [`simulate`] drives it over a horizon: steps of `dt` on the grid
//! `t_k = k dt`, a step split where it would cross a breakpoint, and a stop, with the time
//! and the state, when the state leaves what the model can describe.

use crate::actuator::Drive;
use crate::dynamics::{factor_mass, mass_matrix_at, newton_euler_at};
use crate::error::{check_finite, check_result, HexaError, Result};
use crate::friction::{accelerations_with_friction, FrictionSolution, JointModel};
use crate::kinematics::{angles_of, Accels, Pose, Rates};
use crate::machine::Machine;
use crate::singularity::FORMULATION_MARGIN_MIN;
use crate::stability::step_limit;
use crate::types::{Matrix6, Vector6};
use nalgebra::SVector;

/// The simulation state `x = (q, q̇, i)`: m and rad, m/s and rad/s, A.
pub type State = SVector<f64, 18>;

/// `q`, `q̇` and `i` of a state.
#[inline]
pub fn split(x: &State) -> (Vector6, Vector6, Vector6) {
    (
        x.fixed_rows::<6>(0).into_owned(),
        x.fixed_rows::<6>(6).into_owned(),
        x.fixed_rows::<6>(12).into_owned(),
    )
}

/// The state of `q`, `q̇` and `i`.
#[inline]
pub fn join(q: &Vector6, qd: &Vector6, i: &Vector6) -> State {
    let mut x = State::zeros();
    x.fixed_rows_mut::<6>(0).copy_from(q);
    x.fixed_rows_mut::<6>(6).copy_from(qd);
    x.fixed_rows_mut::<6>(12).copy_from(i);
    x
}

/// Everything [`state_derivative`] computes at one state, for the tests and for callers
/// that want more than `ẋ`.
#[derive(Debug, Clone, PartialEq)]
pub struct CoupledState {
    /// `ẋ = (q̇, q̈, di/dt)`.
    pub xdot: State,
    /// Strut rates `l̇ = J⁻¹ q̇`, m/s.
    pub ldot: Vector6,
    /// Strut accelerations `l̈ = J⁻¹ q̈ + (dJ⁻¹/dt) q̇`, m/s².
    pub lddot: Vector6,
    /// Motor torques `τ_m = K_t i`, N·m.
    pub motor_torque: Vector6,
    /// Strut forces `F = (τ_m − M_a l̈ − V_a l̇) / K_a` the drives exert (eq. 82), N.
    pub force: Vector6,
    /// The joint friction, with [`JointModel::Coulomb`].
    pub friction: Option<FrictionSolution>,
}

/// The state derivative `ẋ = f(x, v)` of the coupled system (see the module doc).
///
/// Errors: the machine lacks mass properties or `[actuator]`
/// ([`HexaError::MissingTable`]); non-finite `x` or `v`; the kinematic errors of
/// [`Pose::new`]; [`HexaError::Singular`] when the coupled mass matrix is not numerically
/// positive definite (on the angle convention's singular set, or at a configuration
/// singularity).
///
/// With [`JointModel::Coulomb`] the spherical joints have friction (section 10): `T_f` joins
/// `h` on the right, found by the fixed point of [`crate::friction`]; the machine then needs
/// `[friction]`, and a fixed point that does not converge is [`HexaError::NotConverged`].
pub fn state_derivative(m: &Machine, x: &State, v: &Vector6, joints: JointModel) -> Result<State> {
    Ok(coupled(m, x, v, joints, "state_derivative")?.xdot)
}

/// [`state_derivative`] with the strut motion and forces it passes through.
pub fn coupled(
    m: &Machine,
    x: &State,
    v: &Vector6,
    joints: JointModel,
    method: &'static str,
) -> Result<CoupledState> {
    let mp = m.require_mass(method)?;
    let friction = match joints {
        JointModel::Frictionless => None,
        JointModel::Coulomb => Some(m.require_friction(method)?),
    };
    let drive = Drive::of(m, method)?;
    check_finite("x", x)?;
    check_finite("v", v)?;
    let (q, qd, i) = split(x);
    let pose = Pose::new(m, &q)?;
    let rates = Rates::new(&pose, &qd)?;
    // (dJ⁻¹/dt) q̇: the strut accelerations at q̈ = 0 (eq. 23); the same state gives h.
    let at_rest = Accels::new(&pose, &rates, &Vector6::zeros())?;
    let c = at_rest.lddot;
    let jinv = pose.jacobian_inv();
    let ldot = rates.ldot;
    let ratio = drive.m_a / drive.k_a;
    let mass = mass_matrix_at(m, mp, &pose)? + jinv.tr_mul(jinv) * ratio;
    let h = newton_euler_at(m, mp, &pose, &rates, &at_rest)?.tau;
    let tau_m = i * drive.k_t;
    let rhs = jinv.tr_mul(&((tau_m - c * drive.m_a - ldot * drive.v_a) / drive.k_a)) - h;
    let chol = factor_mass(
        &pose,
        "coupled mass matrix M + (M_a/K_a) J^-T J^-1 (eq. 90)",
        &symmetrized(&mass),
    )?;
    let (qdd, friction) = match friction {
        None => (check_result("accelerations qdd", chol.solve(&rhs))?, None),
        Some(fr) => {
            let (qdd, sol) = accelerations_with_friction(m, mp, fr, &pose, &rates, &chol, &rhs)?;
            (qdd, Some(sol))
        }
    };
    let lddot = jinv * qdd + c;
    let di = drive.current_rate(&i, &ldot, v);
    let xdot = join(&qd, &qdd, &di);
    let xdot = crate::error::check_result("state derivative", xdot)?;
    Ok(CoupledState {
        xdot,
        ldot,
        lddot,
        motor_torque: tau_m,
        force: (tau_m - lddot * drive.m_a - ldot * drive.v_a) / drive.k_a,
        friction,
    })
}

/// `(A + Aᵀ)/2`: `J⁻ᵀJ⁻¹` is symmetric only to rounding as computed.
#[inline]
fn symmetrized(a: &Matrix6) -> Matrix6 {
    (a + a.transpose()) * 0.5
}

/// Which side of a time an input is evaluated on: the limit from after it or from before it.
/// A step that starts on a breakpoint takes the input's limit from after; a step that ends
/// on one, from before, so that an input that jumps there is integrated as the piecewise
/// smooth function it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The limit from after `t` (right limit), also used at every interior stage.
    After,
    /// The limit from before `t` (left limit).
    Before,
}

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
    let half = 0.5 * dt;
    let f = |x: &State, v: Vector6| state_derivative(m, x, &v, joints);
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

/// Integrates from `x0` at `opts.t0` to `opts.t_end` with [`rk4_step`], calling
/// `record(t, &x)` at the start, every `record_every` grid steps and at the end.
///
/// After every step the state is checked: finite, every strut within the stroke, and the
/// pose off the angle convention's singular set (`|det T| ≥ 1e-6`). The first failure, or
/// any error of the step itself, stops the run with a [`SimStop`] carrying the last good
/// state and its time (recorded or not, by `record_every`). Bad options stop it before the
/// first step with [`HexaError::InvalidArgument`]: among them a `dt` past RK4's stability
/// limit at `x0` ([`crate::stability::step_limit`]). Allocates nothing.
// The stop carries the state by value: boxing it would allocate, and it is returned once.
#[allow(clippy::result_large_err)]
pub fn simulate(
    m: &Machine,
    x0: &State,
    opts: &SimOptions<'_>,
    input: &mut impl FnMut(f64, Side) -> Result<Vector6>,
    record: &mut impl FnMut(f64, &State),
) -> core::result::Result<(), SimStop> {
    let stop = |t: f64, state: &State, error: HexaError| SimStop {
        t,
        state: *state,
        error,
    };
    let bad =
        |argument: &'static str, message: String| HexaError::InvalidArgument { argument, message };
    let SimOptions { t0, t_end, dt, .. } = *opts;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(stop(
            t0,
            x0,
            bad("dt", format!("must be a positive finite number, got {dt}")),
        ));
    }
    if !(t0.is_finite() && t_end.is_finite() && t_end > t0) {
        return Err(stop(
            t0,
            x0,
            bad(
                "t_end",
                format!("must be finite and after the start {t0}, got {t_end}"),
            ),
        ));
    }
    let steps = ((t_end - t0) / dt * (1.0 - 1e-12)).ceil();
    if !(steps <= MAX_STEPS) {
        return Err(stop(
            t0,
            x0,
            bad(
                "dt",
                format!("{steps:e} steps to t_end exceed the limit {MAX_STEPS:e}"),
            ),
        ));
    }
    if opts.record_every == 0 {
        return Err(stop(
            t0,
            x0,
            bad("record_every", "must be at least 1".to_owned()),
        ));
    }
    if let Some(b) = opts.breakpoints.iter().find(|b| !b.is_finite()) {
        return Err(stop(t0, x0, bad("breakpoints", format!("not finite: {b}"))));
    }
    check_state(m, x0).map_err(|e| stop(t0, x0, e))?;
    // A step past RK4's stability limit at the start diverges there whatever the input: a
    // bad argument, said before the run rather than as a strut leaving its stroke later.
    // (A state whose linearisation cannot be had is left to the steps to report.)
    if let Ok(limit) = step_limit(m, x0, &Vector6::zeros()) {
        if dt > limit.dt_max {
            let (re, im) = limit.eigenvalue;
            return Err(stop(
                t0,
                x0,
                bad(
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
                ),
            ));
        }
    }
    let steps = steps as usize;
    let mut x = *x0;
    record(t0, &x);
    // Breakpoints closer than this to a grid time are taken as on it: the step then ends
    // exactly on the breakpoint, whose float is what the input compares with.
    let tol = 1e-9 * dt;
    let mut t = t0;
    for k in 0..steps {
        let grid = if k + 1 == steps {
            t_end
        } else {
            t0 + (k + 1) as f64 * dt
        };
        let b = opts
            .breakpoints
            .iter()
            .copied()
            .find(|&bp| (bp - grid).abs() <= tol && bp > t + tol)
            .unwrap_or(grid);
        // Sub-steps: [t, b] split at every breakpoint strictly inside it (allocation-free:
        // the next breakpoint after the current time, found by a scan).
        while t < b {
            let next = opts
                .breakpoints
                .iter()
                .copied()
                .filter(|&bp| bp > t + tol && bp < b - tol)
                .fold(b, f64::min);
            let before = x;
            rk4_step(m, &mut x, t, next - t, opts.joints, input)
                .map_err(|e| stop(t, &before, e))?;
            check_state(m, &x).map_err(|e| stop(t, &before, e))?;
            t = next;
        }
        if (k + 1) % opts.record_every == 0 || k + 1 == steps {
            record(b, &x);
        }
    }
    Ok(())
}

/// The checks [`simulate`] makes of every state.
fn check_state(m: &Machine, x: &State) -> Result<()> {
    check_finite("x", x)?;
    let q = x.fixed_rows::<6>(0).into_owned();
    m.check_stroke(&crate::kinematics::lengths(m, &q)?)?;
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
