//! The amplifier between a controller's voltage command and a drive's armature: a voltage
//! limit and a current limit, the optional `[actuator]` keys `voltage_max` and `current_max`.
//!
//! # The model
//!
//! With `e = K_b θ̇_m` the back-emf (eqs. 95–96) and `R` the armature resistance, the
//! command `v` is first limited to `[e − R i_max, e + R i_max]` and then clamped to
//! `±v_max`. The first limit is a current limiter with the armature's own time constant:
//! with `v ≤ e + R i_max`, eq. 95 gives `L di/dt ≤ R (i_max − i)`, so a current below
//! `i_max` approaches it no faster than `L/R` and never passes it, and a current above it
//! decays back to it; it adds no faster mode to the coupled system (RK4's step limit is
//! unchanged). The voltage clamp acts last because the supply cannot give more whatever the
//! limiter asks. Both are continuous in the state, so RK4 meets no jump.

use crate::drives::actuator::Drive;
use crate::math::types::Vector6;
use crate::model::machine::Actuator;

/// Flag of a strut whose command the voltage limit cut.
pub const VOLTAGE_LIMIT: u8 = 1;
/// Flag of a strut whose command the current limit cut.
pub const CURRENT_LIMIT: u8 = 2;

/// The two limits of the amplifier (infinite when absent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Amplifier {
    /// `v_max`, V.
    pub voltage_max: f64,
    /// `i_max`, A.
    pub current_max: f64,
}

impl Amplifier {
    /// The amplifier of the `[actuator]` table `a`.
    pub fn of(a: &Actuator) -> Self {
        Amplifier {
            voltage_max: a.voltage_max.unwrap_or(f64::INFINITY),
            current_max: a.current_max.unwrap_or(f64::INFINITY),
        }
    }

    /// Whether it passes every command unchanged.
    #[inline]
    pub fn is_ideal(&self) -> bool {
        self.voltage_max == f64::INFINITY && self.current_max == f64::INFINITY
    }

    /// The voltages applied for the command `v` at strut rates `ldot`, and per strut which
    /// limits cut it ([`VOLTAGE_LIMIT`], [`CURRENT_LIMIT`]). (The current limiter needs only
    /// the back-emf: see the module doc.)
    #[inline]
    pub fn apply(&self, d: &Drive, v: &Vector6, ldot: &Vector6) -> (Vector6, [u8; 6]) {
        let mut out = *v;
        let mut flags = [0u8; 6];
        let emf = d.motor_rate(ldot) * d.k_b;
        let band = d.resistance * self.current_max;
        // Slices: nalgebra's own iterators cost several times more per entry.
        let struts = out.as_mut_slice().iter_mut().zip(flags.iter_mut());
        for ((out, flags), &emf) in struts.zip(emf.as_slice()) {
            let (lo, hi) = (emf - band, emf + band);
            if *out > hi {
                *out = hi;
                *flags |= CURRENT_LIMIT;
            } else if *out < lo {
                *out = lo;
                *flags |= CURRENT_LIMIT;
            }
            if *out > self.voltage_max {
                *out = self.voltage_max;
                *flags |= VOLTAGE_LIMIT;
            } else if *out < -self.voltage_max {
                *out = -self.voltage_max;
                *flags |= VOLTAGE_LIMIT;
            }
        }
        (out, flags)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::machine::{JointCode, Machine};
    use proptest::prelude::*;

    fn drive() -> Drive {
        Drive::of(&Machine::ingersoll(JointCode::SS), "test").unwrap()
    }

    #[test]
    fn an_ideal_amplifier_passes_the_command() {
        let a = Amplifier::of(Machine::ingersoll(JointCode::SS).actuator().unwrap());
        assert!(a.is_ideal());
        let v = Vector6::new(1e6, -1e6, 0.0, 3.0, -2.0, 1.0);
        assert_eq!(
            a.apply(&drive(), &v, &Vector6::from_element(0.3)),
            (v, [0; 6])
        );
    }

    proptest! {
        /// The applied voltage never passes `±v_max`; with it, eq. 95 never drives a current
        /// at the limit further out, and a command inside both limits passes unchanged.
        #[test]
        fn limits_hold_for_every_command(
            v in prop::array::uniform6(-500.0..500.0f64),
            ld in prop::array::uniform6(-0.5..0.5f64),
            i in prop::array::uniform6(-12.0..12.0f64),
            vmax in 5.0..100.0f64, imax in 1.0..10.0f64,
        ) {
            let d = drive();
            let amp = Amplifier { voltage_max: vmax, current_max: imax };
            let (v, ld, i) = (Vector6::from(v), Vector6::from(ld), Vector6::from(i));
            let (out, flags) = amp.apply(&d, &v, &ld);
            let di = d.current_rate(&i, &ld, &out);
            for k in 0..6 {
                prop_assert!(out[k].abs() <= vmax);
                // Where the voltage limit did not act, the current limiter did its job:
                // L di/dt ≤ R (i_max − i) and ≥ −R (i_max + i).
                if flags[k] & VOLTAGE_LIMIT == 0 {
                    let r = d.resistance / d.inductance;
                    // (di/dt reaches 1e5 A/s here: rounding is far below the 1e-6 allowed.)
                    prop_assert!(di[k] <= r * (imax - i[k]) + 1e-6);
                    prop_assert!(di[k] >= -r * (imax + i[k]) - 1e-6);
                }
                if flags[k] == 0 {
                    prop_assert_eq!(out[k], v[k]);
                }
            }
        }
    }
}
