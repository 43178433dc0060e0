//! The ballscrew and DC-motor drive of each strut (section 9): mechanical dynamics
//! (eqs. 82–85), electrical dynamics (eqs. 94–95) and the motor-rate relation (eq. 96).
//!
//! # Eqs. 83–85 from the screw, the gear and the motor
//!
//! A screw of lead `p` (m per turn) turns `θ_s = 2π l / p` for an extension `l`; a gear of
//! ratio `n` (motor turns per screw turn) makes the motor turn `θ_m = n θ_s`, which is
//! eq. 96, `θ̇_m = (2π n / p) l̇`. With `τ_g` the torque the motor shaft passes into the
//! gear, the motor and the screw obey
//!
//! ```text
//! J_m θ̈_m + b_m θ̇_m = τ_m − τ_g                         (motor shaft)
//! J_s θ̈_s + b_s θ̇_s = n τ_g − F p / (2π)                (screw; an ideal screw turns
//!                                                          the nut force F into F p/2π)
//! ```
//!
//! Eliminating `τ_g` and writing both angles through `l`:
//! `τ_m = (2π/(n p)) (J_s + n² J_m) l̈ + (2π/(n p)) (b_s + n² b_m) l̇ + (p/(2π n)) F`, i.e.
//! eq. 82 `M_a l̈ + V_a l̇ + K_a F = τ_m` with eqs. 83–85. The test
//! `drive_power_balance_rederives_eqs_83_to_85` checks this against the power the motor
//! delivers, `τ_m θ̇_m = d/dt(½ J_m θ̇_m² + ½ J_s θ̇_s²) + b_m θ̇_m² + b_s θ̇_s² + F l̇`,
//! which does not use the formulas above.

use crate::math::types::Vector6;
use crate::model::machine::{Actuator, Machine};
use crate::Result;

/// The drive of one strut reduced to the strut axis (identical for all six struts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// `M_a = 2π/(n p) (J_s + n² J_m)`, kg·m (eq. 83): motor torque per unit strut
    /// acceleration.
    pub m_a: f64,
    /// `V_a = 2π/(n p) (b_s + n² b_m)`, N·m·s/m (eq. 84): motor torque per unit strut speed.
    pub v_a: f64,
    /// `K_a = p/(2π n)`, m (eq. 85): motor torque per unit strut force.
    pub k_a: f64,
    /// `2π n / p`, rad/m (eq. 96): motor angle per unit strut extension.
    pub motor_per_length: f64,
    /// Torque constant `K_t`, N·m/A (eq. 94).
    pub k_t: f64,
    /// Back-emf constant `K_b`, V·s/rad (eq. 95).
    pub k_b: f64,
    /// Armature resistance `R`, Ω.
    pub resistance: f64,
    /// Armature inductance `L`, H.
    pub inductance: f64,
}

impl Drive {
    /// The drive of the machine-file table `a` (eqs. 83–85, 96).
    pub fn new(a: &Actuator) -> Self {
        let two_pi = 2.0 * core::f64::consts::PI;
        let n = a.gear_ratio;
        let p = a.screw_pitch;
        let scale = two_pi / (n * p);
        Drive {
            m_a: scale * (a.screw_inertia + n * n * a.motor_inertia),
            v_a: scale * (a.screw_damping + n * n * a.motor_damping),
            k_a: p / (two_pi * n),
            motor_per_length: two_pi * n / p,
            k_t: a.torque_constant,
            k_b: a.back_emf_constant,
            resistance: a.resistance,
            inductance: a.inductance,
        }
    }

    /// The drive of machine `m`, or [`crate::HexaError::MissingTable`] naming `method`.
    pub fn of(m: &Machine, method: &'static str) -> Result<Self> {
        Ok(Self::new(m.require_actuator(method)?))
    }

    /// Motor torques `τ_m = M_a l̈ + V_a l̇ + K_a F` (eq. 82), N·m, for strut forces `F`.
    #[inline]
    pub fn motor_torque(&self, force: &Vector6, ldot: &Vector6, lddot: &Vector6) -> Vector6 {
        lddot * self.m_a + ldot * self.v_a + force * self.k_a
    }

    /// Motor angular rates `θ̇_m = (2π n / p) l̇` (eq. 96), rad/s.
    #[inline]
    pub fn motor_rate(&self, ldot: &Vector6) -> Vector6 {
        ldot * self.motor_per_length
    }

    /// `di/dt = (v − R i − K_b θ̇_m) / L` (eq. 95), A/s.
    #[inline]
    pub fn current_rate(&self, current: &Vector6, ldot: &Vector6, voltage: &Vector6) -> Vector6 {
        (voltage - current * self.resistance - self.motor_rate(ldot) * self.k_b) / self.inductance
    }

    /// The voltages that make the currents change at `di/dt` (eq. 95 solved for `v`), V.
    #[inline]
    pub fn voltage(&self, current: &Vector6, current_rate: &Vector6, ldot: &Vector6) -> Vector6 {
        current_rate * self.inductance
            + current * self.resistance
            + self.motor_rate(ldot) * self.k_b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::machine::JointCode;
    use proptest::prelude::*;

    fn actuator(u: &[f64; 10]) -> Actuator {
        Actuator {
            screw_pitch: 0.002 + 0.02 * u[0],
            gear_ratio: 0.5 + 3.0 * u[1],
            screw_inertia: 1e-4 + 1e-3 * u[2],
            motor_inertia: 1e-5 + 1e-3 * u[3],
            screw_damping: 1e-4 + 1e-3 * u[4],
            motor_damping: 1e-5 + 1e-3 * u[5],
            torque_constant: 0.1 + u[6],
            back_emf_constant: 0.1 + u[7],
            resistance: 0.5 + u[8],
            inductance: 1e-3 + 1e-2 * u[9],
            voltage_max: None,
            current_max: None,
        }
    }

    #[test]
    fn default_machine_drive() {
        let d = Drive::of(&Machine::ingersoll(JointCode::SS), "test").unwrap();
        let two_pi = 2.0 * core::f64::consts::PI;
        // The default machine's drive: p = 0.01 m, n = 1, J_s + J_m = 1.5e-3, b_s + b_m = 1.5e-3.
        assert!((d.m_a - two_pi / 0.01 * 1.5e-3).abs() < 1e-15);
        assert!((d.v_a - two_pi / 0.01 * 1.5e-3).abs() < 1e-15);
        assert!((d.k_a - 0.01 / two_pi).abs() < 1e-18);
        assert!((d.motor_per_length * d.k_a - 1.0).abs() < 1e-15);
    }

    proptest! {
        /// Motor power `τ_m θ̇_m` equals the rate of change of the screw's and the motor's
        /// kinetic energy, plus their viscous losses, plus the work done on the nut, `F l̇`.
        #[test]
        fn drive_power_balance_rederives_eqs_83_to_85(
            u in prop::array::uniform10(0.0..1.0f64),
            f in -5e3..5e3f64, ld in -0.5..0.5f64, ldd in -5.0..5.0f64,
        ) {
            let a = actuator(&u);
            let d = Drive::new(&a);
            let one = |x: f64| Vector6::from_element(x);
            let tau = d.motor_torque(&one(f), &one(ld), &one(ldd))[0];
            let two_pi = 2.0 * core::f64::consts::PI;
            let (ws, as_) = (two_pi / a.screw_pitch * ld, two_pi / a.screw_pitch * ldd);
            let (wm, am) = (a.gear_ratio * ws, a.gear_ratio * as_);
            let power_in = tau * wm;
            let power_out = a.motor_inertia * wm * am + a.screw_inertia * ws * as_
                + a.motor_damping * wm * wm + a.screw_damping * ws * ws + f * ld;
            prop_assert!((power_in - power_out).abs() <= 1e-12 * (power_in.abs() + power_out.abs() + 1.0));
        }

        /// Eq. 95 solved for `v` and for `di/dt` are inverses.
        #[test]
        fn voltage_and_current_rate_are_inverse(
            u in prop::array::uniform10(0.0..1.0f64),
            i in prop::array::uniform6(-10.0..10.0f64),
            ld in prop::array::uniform6(-0.5..0.5f64),
            v in prop::array::uniform6(-100.0..100.0f64),
        ) {
            let d = Drive::new(&actuator(&u));
            let (i, ld, v) = (Vector6::from(i), Vector6::from(ld), Vector6::from(v));
            let di = d.current_rate(&i, &ld, &v);
            prop_assert!((d.voltage(&i, &di, &ld) - v).amax() < 1e-10);
        }
    }
}
