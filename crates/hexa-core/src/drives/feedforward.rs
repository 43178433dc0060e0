//! Feed-forward: the exact inverse of the coupled model along a trajectory (section 9), and
//! the five joint-force components of the section 9.1 study (Fig. 8).
//!
//! At each time: the rigid-body actuator forces `F` (eq. 72), the motor torques
//! `τ_m = K_a F + M_a l̈ + V_a l̇` (eqs. 82, 86), the currents `i = τ_m / K_t` (eq. 94), their
//! rates `di/dt = τ̇_m / K_t` and the voltages `v = L di/dt + R i + K_b θ̇_m` (eq. 95).
//!
//! `τ̇_m` is the derivative of `τ_m(q, q̇, q̈)` along the motion, which involves the jerk.
//! It is taken along the cubic `q(t + h) ≈ q + q̇ h + q̈ h²/2 + q⃛ h³/6` (with its own first
//! and second derivatives), whose derivative at `h = 0` is exactly the one along the
//! trajectory, by the fourth-order central difference with `h = FD_STEP`. Its error, measured
//! against the same stencil at `h/2` and at `2h` (Richardson), is below 1e-10 relative to
//! `|τ̇_m|` on the section 9.1 circle (test `current_rate_error_is_below_1e_9`).
//!
//! At a switch time of a trapezoidal profile `q̈` jumps, so `i` jumps and the exact voltage
//! contains a Dirac impulse `L Δi` per strut; [`dirac_impulse`] gives its size.

use crate::drives::actuator::Drive;
use crate::dynamics::friction::newton_euler_friction_at;
use crate::dynamics::joints::JointModel;
use crate::dynamics::rigid::forces_at;
use crate::dynamics::{inverse_dynamics, joint_space_dynamics};
use crate::error::Result;
use crate::kinematics::inverse::{Accels, Pose, Rates};
use crate::math::types::Vector6;
use crate::model::machine::Machine;
use crate::motion::side::Side;
use crate::motion::trajectory::{Sample, Trajectory};

/// The time step, s, of the difference that gives `τ̇_m` (see the module doc).
pub const FD_STEP: f64 = 2e-3;

/// The feed-forward at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeedForward {
    /// Strut lengths `l`, m.
    pub l: Vector6,
    /// `l̇`, m/s.
    pub ldot: Vector6,
    /// `l̈`, m/s².
    pub lddot: Vector6,
    /// Rigid-body actuator forces `F` (eq. 72), N.
    pub force: Vector6,
    /// Motor torques `τ_m` (eq. 86), N·m.
    pub motor_torque: Vector6,
    /// Motor currents `i = τ_m / K_t`, A.
    pub current: Vector6,
    /// `di/dt`, A/s.
    pub current_rate: Vector6,
    /// Motor voltages (eq. 95), V.
    pub voltage: Vector6,
}

/// `(τ_m, l, l̇, l̈, F)` at one state of the motion: the strut forces of inverse dynamics
/// (eq. 72, with the joint friction of section 10 for [`JointModel::Coulomb`]) through the
/// drive inverse (eq. 82). Also computed torque's law (`control::computed_torque`).
pub(crate) fn torque(
    m: &Machine,
    d: &Drive,
    joints: JointModel,
    q: &Vector6,
    qd: &Vector6,
    qdd: &Vector6,
) -> Result<[Vector6; 5]> {
    let pose = Pose::new(m, q)?;
    let rates = Rates::new(&pose, qd)?;
    let acc = Accels::new(&pose, &rates, qdd)?;
    let mp = m.require_mass("feedforward")?;
    let f = match joints {
        JointModel::Frictionless => forces_at(m, mp, &pose, &rates, &acc)?,
        JointModel::Coulomb => {
            let fr = m.require_friction("feedforward")?;
            newton_euler_friction_at(m, mp, fr, &pose, &rates, &acc)?.f
        }
    };
    Ok([
        d.motor_torque(&f, &rates.ldot, &acc.lddot),
        pose.l,
        rates.ldot,
        acc.lddot,
        f,
    ])
}

/// `τ_m` along the cubic through `s` at `t + h`.
fn torque_along(m: &Machine, d: &Drive, j: JointModel, s: &Sample, h: f64) -> Result<Vector6> {
    let q = s.q + s.qd * h + s.qdd * (h * h / 2.0) + s.qddd * (h * h * h / 6.0);
    let qd = s.qd + s.qdd * h + s.qddd * (h * h / 2.0);
    let qdd = s.qdd + s.qddd * h;
    Ok(torque(m, d, j, &q, &qd, &qdd)?[0])
}

/// `τ̇_m` by the fourth-order central difference of step `h` along the cubic.
pub(crate) fn torque_rate(
    m: &Machine,
    d: &Drive,
    j: JointModel,
    s: &Sample,
    h: f64,
) -> Result<Vector6> {
    let (p2, p1) = (
        torque_along(m, d, j, s, 2.0 * h)?,
        torque_along(m, d, j, s, h)?,
    );
    let (m1, m2) = (
        torque_along(m, d, j, s, -h)?,
        torque_along(m, d, j, s, -2.0 * h)?,
    );
    Ok((m2 - p2 + (p1 - m1) * 8.0) / (12.0 * h))
}

/// The feed-forward of the motion sample `s` (see the module doc). Needs mass properties
/// and `[actuator]`, and `[friction]` with [`JointModel::Coulomb`], which puts the joint
/// friction into `F` (section 10).
pub fn feedforward_at(m: &Machine, s: &Sample, joints: JointModel) -> Result<FeedForward> {
    let d = Drive::of(m, "feedforward")?;
    m.require_mass("feedforward")?;
    let [tau, l, ldot, lddot, force] = torque(m, &d, joints, &s.q, &s.qd, &s.qdd)?;
    let current = tau / d.k_t;
    let current_rate = torque_rate(m, &d, joints, s, FD_STEP)? / d.k_t;
    let voltage = d.voltage(&current, &current_rate, &ldot);
    crate::error::check_result("feed-forward voltage", voltage)?;
    Ok(FeedForward {
        l,
        ldot,
        lddot,
        force,
        motor_torque: tau,
        current,
        current_rate,
        voltage,
    })
}

/// The feed-forward of `traj` at `t`, its limit from `side` at a switch time.
pub fn feedforward(
    m: &Machine,
    traj: &Trajectory,
    t: f64,
    side: Side,
    joints: JointModel,
) -> Result<FeedForward> {
    feedforward_at(m, &traj.sample(t, side), joints)
}

/// The joint-force components of Fig. 8 at one motion sample, N along the struts:
/// `[rigid inertial Jᵀ M J l̈, actuator inertial (M_a/K_a) l̈, Coriolis and centrifugal
/// Jᵀ N − Jᵀ M J (dJ⁻¹/dt) q̇, actuator damping (V_a/K_a) l̇, gravity Jᵀ G, joint friction
/// Jᵀ T_f]` (eqs. 79–81, 86–89, 107); the last is zero for frictionless joints. Their sum
/// is `τ_m / K_a`.
pub fn force_components(m: &Machine, s: &Sample, joints: JointModel) -> Result<[Vector6; 6]> {
    let d = Drive::of(m, "feedforward")?;
    let friction = match joints {
        JointModel::Frictionless => Vector6::zeros(),
        JointModel::Coulomb => {
            inverse_dynamics(m, &s.q, &s.qd, &s.qdd, JointModel::Coulomb)?
                - inverse_dynamics(m, &s.q, &s.qd, &s.qdd, JointModel::Frictionless)?
        }
    };
    let js = joint_space_dynamics(m, &s.q, &s.qd)?;
    let pose = Pose::new(m, &s.q)?;
    let rates = Rates::new(&pose, &s.qd)?;
    let lddot = Accels::new(&pose, &rates, &s.qdd)?.lddot;
    Ok([
        js.mj * lddot,
        lddot * (d.m_a / d.k_a),
        js.nj,
        rates.ldot * (d.v_a / d.k_a),
        js.gj,
        friction,
    ])
}

/// The Dirac impulse `L Δi` of the exact voltage at time `t` (V·s per strut): `L` times the
/// jump of the feed-forward current across `t`. Zero where `q̈` is continuous.
pub fn dirac_impulse(
    m: &Machine,
    traj: &Trajectory,
    t: f64,
    joints: JointModel,
) -> Result<Vector6> {
    let before = feedforward(m, traj, t, Side::Before, joints)?.current;
    let after = feedforward(m, traj, t, Side::After, joints)?.current;
    Ok((after - before) * Drive::of(m, "feedforward")?.inductance)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::machine::JointCode;
    use crate::motion::circle::{tilted_circle, DOUBLE_S_9_1, TRAPEZOID_9_1};

    #[test]
    fn components_sum_to_the_motor_torque_over_k_a() {
        for j in [JointCode::SS, JointCode::US, JointCode::SU] {
            let m = Machine::ingersoll(j);
            let d = Drive::of(&m, "t").unwrap();
            let tr = tilted_circle(TRAPEZOID_9_1);
            for k in 0..50 {
                let s = tr.sample(tr.duration() * k as f64 / 50.0, Side::After);
                let sum: Vector6 = force_components(&m, &s, JointModel::Frictionless)
                    .unwrap()
                    .iter()
                    .sum();
                let ff = feedforward_at(&m, &s, JointModel::Frictionless).unwrap();
                let target = ff.motor_torque / d.k_a;
                assert!(
                    (sum - target).amax() < 1e-12 * target.amax(),
                    "{j:?} {sum} {target}"
                );
            }
        }
    }

    #[test]
    fn current_rate_error_is_below_1e_9() {
        let m = Machine::ingersoll(JointCode::SS);
        let d = Drive::of(&m, "t").unwrap();
        let tr = tilted_circle(DOUBLE_S_9_1);
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let t = tr.duration() * (k as f64 + 0.5) / 200.0;
            let s = tr.sample(t, Side::After);
            let (a, b) = (
                torque_rate(&m, &d, JointModel::Frictionless, &s, FD_STEP).unwrap(),
                torque_rate(&m, &d, JointModel::Frictionless, &s, FD_STEP / 2.0).unwrap(),
            );
            let c = torque_rate(&m, &d, JointModel::Frictionless, &s, FD_STEP * 2.0).unwrap();
            // Richardson: the h-stencil's error is about (a − b)·16/15; rounding shows in a − c.
            let scale = a.amax().max(1e-3);
            worst = worst
                .max((a - b).amax() * 16.0 / 15.0 / scale)
                .max((c - a).amax() / 16.0 / scale);
        }
        assert!(worst < 1e-9, "relative error of di/dt: {worst:e}");
    }

    #[test]
    fn current_rate_is_the_derivative_of_the_current_along_the_trajectory() {
        let m = Machine::ingersoll(JointCode::SU);
        let tr = tilted_circle(DOUBLE_S_9_1);
        let h = 1e-4;
        for t in [0.03, 0.1, 0.22, 3.0, 7.5] {
            let ff = feedforward(&m, &tr, t, Side::After, JointModel::Frictionless).unwrap();
            let ip = feedforward(&m, &tr, t + h, Side::After, JointModel::Frictionless)
                .unwrap()
                .current;
            let im = feedforward(&m, &tr, t - h, Side::After, JointModel::Frictionless)
                .unwrap()
                .current;
            let fd = (ip - im) / (2.0 * h);
            assert!(
                (fd - ff.current_rate).amax() < 1e-5 * (1.0 + ff.current_rate.amax()),
                "t {t}: {fd} {}",
                ff.current_rate
            );
        }
    }

    /// The impulse is `L (i_after − i_before)` with its sign, strut by strut: against the
    /// one-sided limits of the current (sampled on each side of the switch) and against the
    /// current just before and just after it (no `Side` involved), on the three joint codes,
    /// with friction too.
    #[test]
    fn the_dirac_impulse_is_l_times_the_jump_of_the_current_with_its_sign() {
        let tr = tilted_circle(TRAPEZOID_9_1);
        let current = |m: &Machine, t: f64, side: Side, j: JointModel| {
            feedforward(m, &tr, t, side, j).unwrap().current
        };
        for code in [JointCode::SS, JointCode::US, JointCode::SU] {
            let m = Machine::ingersoll(code);
            let l = Drive::of(&m, "t").unwrap().inductance;
            for joints in [JointModel::Frictionless, JointModel::Coulomb] {
                let mut signs = (0, 0);
                for &t in tr.switch_times() {
                    let dirac = dirac_impulse(&m, &tr, t, joints).unwrap();
                    let (before, after) = (
                        current(&m, t, Side::Before, joints),
                        current(&m, t, Side::After, joints),
                    );
                    let jump = (after - before) * l;
                    assert!(
                        (dirac - jump).amax() <= 1e-12 * jump.amax(),
                        "{code:?} {t}: {dirac} {jump}"
                    );
                    // 1e-7 s either side the current has moved by |di/dt| 1e-7 s at most,
                    // some 1e-5 of the jump here.
                    let h = 1e-7;
                    let approach = (current(&m, t + h, Side::After, joints)
                        - current(&m, t - h, Side::After, joints))
                        * l;
                    assert!(
                        (dirac - approach).amax() <= 1e-3 * dirac.amax(),
                        "{code:?} {joints:?} {t}: {dirac} {approach}"
                    );
                    for k in 0..6 {
                        if dirac[k].abs() > 0.1 * dirac.amax() {
                            if dirac[k] > 0.0 {
                                signs.0 += 1;
                            } else {
                                signs.1 += 1;
                            }
                        }
                    }
                }
                // Both signs occur: a test of the size alone would pass a flipped sign.
                assert!(signs.0 > 0 && signs.1 > 0, "{code:?}: {signs:?}");
            }
        }
    }

    #[test]
    fn the_trapezoid_has_dirac_voltages_at_its_switches_and_the_double_s_none() {
        let m = Machine::ingersoll(JointCode::SS);
        let tr = tilted_circle(TRAPEZOID_9_1);
        for &t in tr.switch_times() {
            let dirac = dirac_impulse(&m, &tr, t, JointModel::Frictionless).unwrap();
            assert!(dirac.amax() > 1e-3 && dirac.amax() < 0.05, "{t}: {dirac}");
        }
        let smooth = tilted_circle(DOUBLE_S_9_1);
        for &t in smooth.switch_times() {
            assert!(
                dirac_impulse(&m, &smooth, t, JointModel::Frictionless)
                    .unwrap()
                    .amax()
                    < 1e-12
            );
        }
    }
}
