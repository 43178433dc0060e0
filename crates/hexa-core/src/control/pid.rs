//! A PID per strut on the strut-length error, with a choice of feed-forward and an
//! integrator that holds while the amplifier saturates (anti-windup).

use crate::control::controller::{
    check_gains, check_inputs, check_period, check_same_struts, Controller, Measurement,
};
use crate::drives::actuator::Drive;
use crate::drives::amplifier::Amplifier;
use crate::drives::feedforward::feedforward_at;
use crate::dynamics::joints::JointModel;
use crate::error::{HexaError, Result};
use crate::kinematics::inverse::{Accels, Pose, Rates};
use crate::math::types::Vector6;
use crate::model::machine::Machine;
use crate::motion::trajectory::Sample;

/// What a [`Pid`] adds to its feedback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PidFeedForward {
    /// Feedback only.
    None,
    /// Each drive alone: `v = (R/K_t)(M_a l̈ + V_a l̇) + K_b θ̇_m` along the reference
    /// strut motion (eqs. 82, 94–96 without the platform).
    Drive,
    /// The exact feed-forward of section 9 (`drives::feedforward`): the platform's inverse
    /// dynamics, the drives and the inductance, with the joint model given (section 10's
    /// friction with [`JointModel::Coulomb`]).
    Model(JointModel),
}

/// The gains of a [`Pid`], per strut: V/m, V/(m·s), V·s/m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gain, V/m.
    pub kp: Vector6,
    /// Integral gain, V/(m·s).
    pub ki: Vector6,
    /// Derivative gain (on the strut-rate error), V·s/m.
    pub kd: Vector6,
}

/// `v = kp e + ki ∫e + kd ė + feed-forward` per strut, with `e = l_ref − l` measured.
#[derive(Debug, Clone)]
pub struct Pid {
    model: Machine,
    drive: Drive,
    amplifier: Amplifier,
    period: f64,
    gains: PidGains,
    feedforward: PidFeedForward,
    integral: Vector6,
}

impl Pid {
    /// A PID of sample period `period` with `gains` and `feedforward`, on the model `model`
    /// (its `[actuator]`, and for [`PidFeedForward::Model`] its mass properties and, with
    /// friction, `[friction]`).
    pub fn new(
        model: &Machine,
        period: f64,
        gains: PidGains,
        feedforward: PidFeedForward,
    ) -> Result<Self> {
        check_period(period)?;
        check_gains("kp", &gains.kp)?;
        check_gains("ki", &gains.ki)?;
        check_gains("kd", &gains.kd)?;
        let a = model.require_actuator("Pid")?;
        if let PidFeedForward::Model(j) = feedforward {
            model.require_mass("Pid")?;
            if j == JointModel::Coulomb {
                model.require_friction("Pid")?;
            }
        }
        Ok(Pid {
            model: model.clone(),
            drive: Drive::new(a),
            amplifier: Amplifier::of(a),
            period,
            gains,
            feedforward,
            integral: Vector6::zeros(),
        })
    }

    /// The gains.
    pub fn gains(&self) -> &PidGains {
        &self.gains
    }

    /// The feed-forward.
    pub fn feedforward(&self) -> PidFeedForward {
        self.feedforward
    }

    /// The model.
    pub fn model(&self) -> &Machine {
        &self.model
    }

    /// The integral of the strut-length errors, m·s.
    pub fn integral(&self) -> &Vector6 {
        &self.integral
    }

    /// Sets the integral (`ki ∫e` is the integral's voltage). [`Controller::reset`] sets it
    /// for a bumpless start.
    pub fn preload(&mut self, integral: &Vector6) {
        self.integral = *integral;
    }

    /// The reference strut lengths, rates and feed-forward voltage at `s`.
    fn reference(&self, s: &Sample) -> Result<(Vector6, Vector6, Vector6)> {
        let m = &self.model;
        let d = &self.drive;
        match self.feedforward {
            PidFeedForward::None => {
                let pose = Pose::new(m, &s.q)?;
                let rates = Rates::new(&pose, &s.qd)?;
                Ok((pose.l, rates.ldot, Vector6::zeros()))
            }
            PidFeedForward::Drive => {
                let pose = Pose::new(m, &s.q)?;
                let rates = Rates::new(&pose, &s.qd)?;
                let acc = Accels::new(&pose, &rates, &s.qdd)?;
                // Eq. 82 without the platform's force, eq. 95 at a steady current.
                let z = Vector6::zeros();
                let torque = d.motor_torque(&z, &rates.ldot, &acc.lddot);
                Ok((
                    pose.l,
                    rates.ldot,
                    d.voltage(&(torque / d.k_t), &z, &rates.ldot),
                ))
            }
            PidFeedForward::Model(j) => {
                let ff = feedforward_at(m, s, j)?;
                Ok((ff.l, ff.ldot, ff.voltage))
            }
        }
    }
}

impl Controller for Pid {
    fn period(&self) -> f64 {
        self.period
    }

    fn check_plant(&self, plant: &Machine) -> Result<()> {
        check_same_struts(&self.model, plant)
    }

    /// A bumpless start: the integral is preloaded so that, at zero error, the first
    /// voltage is the one that holds the measured currents at the measured rates (eq. 95 at
    /// a steady current), less the feed-forward; zero on a strut without integral gain.
    fn reset(&mut self, _t: f64, reference: &Sample, meas: &Measurement) -> Result<()> {
        check_inputs(reference, meas)?;
        let (_, _, ff) = self.reference(reference)?;
        let z = Vector6::zeros();
        let hold = self.drive.voltage(&meas.currents, &z, &meas.length_rates);
        let ki = self.gains.ki;
        self.integral = ki.zip_zip_map(
            &hold,
            &ff,
            |ki, hold, ff| {
                if ki > 0.0 {
                    (hold - ff) / ki
                } else {
                    0.0
                }
            },
        );
        crate::error::check_result("PID integral at the start", self.integral).map(drop)
    }

    fn update(
        &mut self,
        _t: f64,
        reference: &Sample,
        meas: &Measurement,
        v: &mut Vector6,
    ) -> Result<()> {
        check_inputs(reference, meas)?;
        let (l, ldot, ff) = self.reference(reference)?;
        let g = &self.gains;
        let e = l - meas.lengths;
        let ed = ldot - meas.length_rates;
        let tried = self.integral + e * self.period;
        let without = g.kp.component_mul(&e) + g.kd.component_mul(&ed) + ff;
        let u = without + g.ki.component_mul(&tried);
        // Anti-windup: where the model's amplifier would cut the command and the error
        // pushes further past the limit (the side it was cut on: above the band or the
        // voltage limit, or below it; the current limiter's band is centred on the
        // back-emf, not on zero), the integral holds.
        let (applied, cut) = self.amplifier.apply(&self.drive, &u, &meas.length_rates);
        // Slices: nalgebra's own iterators cost several times more per entry.
        let commands = u.as_slice().iter().zip(applied.as_slice()).zip(&cut);
        let integrals = self.integral.as_mut_slice().iter_mut();
        let integrals = integrals.zip(tried.as_slice()).zip(e.as_slice());
        for (((integral, &tried), &e), ((&u, &applied), &cut)) in integrals.zip(commands) {
            if cut == 0 || e * (u - applied) <= 0.0 {
                *integral = tried;
            }
        }
        let out = without + g.ki.component_mul(&self.integral);
        *v = crate::error::check_result("PID voltage", out).map_err(|_| {
            HexaError::NonFiniteResult {
                what: "PID voltage (a measurement or the reference is not finite)",
            }
        })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::machine::{Actuator, JointCode};

    fn limited() -> Machine {
        let m = Machine::ingersoll(JointCode::SS);
        let a = Actuator {
            voltage_max: Some(100.0),
            current_max: Some(10.0),
            ..*m.actuator().unwrap()
        };
        m.with_actuator(a).unwrap()
    }

    fn at(m: &Machine, dl: f64, ldot: f64) -> (Sample, Measurement) {
        let s = Sample {
            q: *m.home(),
            qd: Vector6::zeros(),
            qdd: Vector6::zeros(),
            qddd: Vector6::zeros(),
        };
        let l = crate::kinematics::inverse::ik(m, &s.q).unwrap();
        let meas = Measurement {
            lengths: l - Vector6::from_element(dl),
            length_rates: Vector6::from_element(ldot),
            currents: Vector6::zeros(),
        };
        (s, meas)
    }

    fn pid(m: &Machine) -> Pid {
        let gains = PidGains {
            kp: Vector6::from_element(1e3),
            ki: Vector6::from_element(1e4),
            kd: Vector6::zeros(),
        };
        Pid::new(m, 1e-3, gains, PidFeedForward::None).unwrap()
    }

    #[test]
    fn the_integral_holds_only_while_the_error_pushes_past_the_limit() {
        let m = limited();
        let mut c = pid(&m);
        let mut v = Vector6::zeros();
        // Moving at 0.1 m/s the back-emf is 31.4 V: the current limiter's band is
        // [21.4, 41.4] V. A positive error of 1 mm asks for ~1 V + the integral: cut from
        // below, where a positive error pulls the command back into the band, so the
        // integral must grow.
        let (s, meas) = at(&m, 1e-3, 0.1);
        c.preload(&Vector6::zeros());
        c.update(0.0, &s, &meas, &mut v).unwrap();
        assert!(
            c.integral()[0] > 0.0,
            "a positive error under the band integrates"
        );
        // A negative error there pushes further below: the integral holds.
        let (s, meas) = at(&m, -1e-3, 0.1);
        let before = *c.integral();
        c.update(0.0, &s, &meas, &mut v).unwrap();
        assert_eq!(*c.integral(), before);
        // Past the voltage limit at rest (band [−10, 10] V, command 1e3·0.2 = 200 V): a
        // positive error holds, a negative one integrates.
        let (s, meas) = at(&m, 0.2, 0.0);
        c.update(0.0, &s, &meas, &mut v).unwrap();
        assert_eq!(*c.integral(), before);
    }

    #[test]
    fn a_non_finite_sample_is_its_own_error_and_leaves_the_state_alone() {
        let m = Machine::ingersoll(JointCode::SS);
        let mut c = pid(&m);
        let (s, meas) = at(&m, 1e-3, 0.0);
        c.reset(0.0, &s, &meas).unwrap();
        let mut v = Vector6::zeros();
        c.update(0.0, &s, &meas, &mut v).unwrap();
        let (integral, good) = (*c.integral(), v);
        let mut bad = meas;
        bad.lengths[2] = f64::NAN;
        assert!(matches!(
            c.update(1e-3, &s, &bad, &mut v),
            Err(HexaError::NonFinite {
                argument: "measurement.lengths",
                index: 2,
                ..
            })
        ));
        assert_eq!(
            *c.integral(),
            integral,
            "the bad sample left the integral alone"
        );
        assert_eq!(v, good, "and the output too");
        let mut far = s;
        far.qdd[0] = f64::INFINITY;
        assert!(matches!(
            c.update(1e-3, &far, &meas, &mut v),
            Err(HexaError::NonFinite {
                argument: "reference.qdd",
                index: 0,
                ..
            })
        ));
        // The next good sample carries on.
        c.update(1e-3, &s, &meas, &mut v).unwrap();
        assert!(v.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn the_start_is_bumpless() {
        let m = Machine::ingersoll(JointCode::SS);
        let mut c = pid(&m);
        let (s, mut meas) = at(&m, 0.0, 0.05);
        meas.currents = Vector6::from_element(2.5);
        c.reset(0.0, &s, &meas).unwrap();
        let mut v = Vector6::zeros();
        c.update(0.0, &s, &meas, &mut v).unwrap();
        let d = Drive::of(&m, "t").unwrap();
        let hold = d.voltage(&meas.currents, &Vector6::zeros(), &meas.length_rates);
        // At zero error the first voltage is the holding one (plus one period of the rate
        // error's integral, zero here: no motion error).
        assert!((v - hold).amax() < 1e-9, "{v} {hold}");
    }
}
