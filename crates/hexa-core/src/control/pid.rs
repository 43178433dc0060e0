//! A PID per strut on the strut-length error, with a choice of feed-forward and an
//! integrator that holds while the amplifier saturates (anti-windup).

use crate::control::controller::{
    check_gains, check_period, check_same_struts, Controller, Measurement,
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

    /// Sets the integral (a bumpless start from a known holding voltage: `ki ∫e = v`). A
    /// run's [`Controller::reset`] clears it.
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
                let torque = acc.lddot * d.m_a + rates.ldot * d.v_a;
                let v = torque * (d.resistance / d.k_t) + d.motor_rate(&rates.ldot) * d.k_b;
                Ok((pose.l, rates.ldot, v))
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

    fn reset(&mut self, _t: f64, _reference: &Sample, _meas: &Measurement) -> Result<()> {
        self.integral = Vector6::zeros();
        Ok(())
    }

    fn update(
        &mut self,
        _t: f64,
        reference: &Sample,
        meas: &Measurement,
        v: &mut Vector6,
    ) -> Result<()> {
        let (l, ldot, ff) = self.reference(reference)?;
        let g = &self.gains;
        let e = l - meas.lengths;
        let ed = ldot - meas.length_rates;
        let tried = self.integral + e * self.period;
        let without = g.kp.component_mul(&e) + g.kd.component_mul(&ed) + ff;
        let u = without + g.ki.component_mul(&tried);
        // Anti-windup: where the model's amplifier would cut the command and the error
        // pushes further into the limit, the integral holds.
        let (_, cut) = self.amplifier.apply(&self.drive, &u, &meas.length_rates);
        for k in 0..6 {
            if cut[k] == 0 || e[k] * u[k] <= 0.0 {
                self.integral[k] = tried[k];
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
