//! Computed torque in task space: the pose from the measured lengths by forward kinematics
//! (warm-started from the last sample), its rates through `J`, the commanded acceleration
//! `q̈_ref + Kd (q̇_ref − q̇) + Kp (q_ref − q)`, the strut forces of inverse dynamics
//! (optionally with the joint friction of section 10: friction compensation), the drive
//! inverse to motor torques and currents (eqs. 82, 94), and the voltages of a current loop
//! on the measured currents.
//!
//! # The current loop
//!
//! Over one period `T` with the voltage held, eq. 95 with the back-emf `e = K_b θ̇_m` taken
//! constant gives `i(t + T) = a i + (1 − a)(v − e)/R`, `a = exp(−R T / L)`. The loop asks
//! for the current command extrapolated one period ahead, `i* = 2 i_c(t) − i_c(t − T)`, and
//! applies the voltage that reaches it in one period from the measured current,
//! `v = e + R (i* − a i) / (1 − a)`: a deadbeat proportional loop of gain `R a / (1 − a)`
//! (≈ `L/T` for `T ≪ L/R`) with the resistive and back-emf feed-forward.

use crate::control::controller::{
    check_gains, check_inputs, check_period, check_same_struts, Controller, Measurement,
};
use crate::drives::actuator::Drive;
use crate::drives::feedforward::torque;
use crate::dynamics::joints::JointModel;
use crate::error::{check_positive, HexaError, Result};
use crate::kinematics::fk::{fk, FkOptions};
use crate::kinematics::inverse::Pose;
use crate::math::linalg::Factored6;
use crate::math::types::{Pose6, Vector6};
use crate::model::machine::Machine;
use crate::motion::trajectory::Sample;
#[cfg(not(feature = "std"))]
use num_traits::Float as _;

/// Computed torque (see the module doc).
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    model: Machine,
    drive: Drive,
    period: f64,
    kp: Vector6,
    kd: Vector6,
    joints: JointModel,
    fk: FkOptions,
    q: Pose6,
    current_before: Option<Vector6>,
    decay: f64,
}

impl ComputedTorque {
    /// Computed torque of sample period `period` on the model `model` (mass properties,
    /// `[actuator]`, and `[friction]` for [`JointModel::Coulomb`]), with the error dynamics
    /// `ë + 2ζω ė + ω² e = 0` per task axis: `bandwidth` ω (rad/s, > 0) and `damping` ζ
    /// (> 0), in the order of `q`.
    pub fn new(
        model: &Machine,
        period: f64,
        bandwidth: &Vector6,
        damping: &Vector6,
        joints: JointModel,
    ) -> Result<Self> {
        check_period(period)?;
        for (&b, &d) in bandwidth.iter().zip(damping.iter()) {
            check_positive("bandwidth", b)?;
            check_positive("damping", d)?;
        }
        let kp = bandwidth.component_mul(bandwidth);
        let kd = (bandwidth.component_mul(damping)) * 2.0;
        Self::with_gains(model, period, &kp, &kd, joints)
    }

    /// Computed torque with the gains `Kp` (1/s²) and `Kd` (1/s) given per task axis.
    pub fn with_gains(
        model: &Machine,
        period: f64,
        kp: &Vector6,
        kd: &Vector6,
        joints: JointModel,
    ) -> Result<Self> {
        check_period(period)?;
        check_gains("kp", kp)?;
        check_gains("kd", kd)?;
        let drive = Drive::of(model, "ComputedTorque")?;
        model.require_mass("ComputedTorque")?;
        if joints == JointModel::Coulomb {
            model.require_friction("ComputedTorque")?;
        }
        Ok(ComputedTorque {
            model: model.clone(),
            drive,
            period,
            kp: *kp,
            kd: *kd,
            joints,
            fk: FkOptions {
                tol: 1e-11,
                max_iter: 20,
                check_stroke: false,
                ..FkOptions::default()
            },
            q: *model.home(),
            current_before: None,
            decay: (-drive.resistance * period / drive.inductance).exp(),
        })
    }

    /// `Kp`, 1/s², per task axis.
    pub fn kp(&self) -> &Vector6 {
        &self.kp
    }

    /// `Kd`, 1/s, per task axis.
    pub fn kd(&self) -> &Vector6 {
        &self.kd
    }

    /// The joint model of its inverse dynamics.
    pub fn joints(&self) -> JointModel {
        self.joints
    }

    /// The model.
    pub fn model(&self) -> &Machine {
        &self.model
    }

    /// The pose of the last sample (forward kinematics of its lengths).
    pub fn pose(&self) -> &Pose6 {
        &self.q
    }

    /// The pose of the measured lengths, from the last sample's.
    fn locate(&mut self, lengths: &Vector6) -> Result<Pose6> {
        let r = fk(&self.model, lengths, &self.q, &self.fk)?;
        if !r.converged {
            return Err(HexaError::NotConverged {
                what: "computed torque's forward kinematics of the measured lengths",
                iterations: r.iterations,
                residual: r.residual,
            });
        }
        self.q = r.q;
        Ok(r.q)
    }
}

impl Controller for ComputedTorque {
    fn period(&self) -> f64 {
        self.period
    }

    fn check_plant(&self, plant: &Machine) -> Result<()> {
        check_same_struts(&self.model, plant)
    }

    fn reset(&mut self, _t: f64, reference: &Sample, meas: &Measurement) -> Result<()> {
        check_inputs(reference, meas)?;
        // The first forward kinematics starts from the reference's pose, the best guess there
        // is before a sample has been located.
        self.q = reference.q;
        self.current_before = None;
        self.locate(&meas.lengths).map(drop)
    }

    fn update(
        &mut self,
        _t: f64,
        reference: &Sample,
        meas: &Measurement,
        v: &mut Vector6,
    ) -> Result<()> {
        check_inputs(reference, meas)?;
        let q = self.locate(&meas.lengths)?;
        let pose = Pose::new(&self.model, &q)?;
        let jinv = Factored6::new(
            pose.jacobian_inv(),
            "inverse Jacobian J^-1 (computed torque)",
        )?;
        let qd = jinv.solve(&meas.length_rates);
        let qdd = reference.qdd
            + self.kd.component_mul(&(reference.qd - qd))
            + self.kp.component_mul(&(reference.q - q));
        let d = &self.drive;
        let [tau, ..] = torque(&self.model, d, self.joints, &q, &qd, &qdd)?;
        let current = tau / d.k_t;
        let ahead = current * 2.0 - self.current_before.unwrap_or(current);
        self.current_before = Some(current);
        let a = self.decay;
        let out = d.motor_rate(&meas.length_rates) * d.k_b
            + (ahead - meas.currents * a) * (d.resistance / (1.0 - a));
        *v = crate::error::check_result("computed-torque voltage", out)?;
        Ok(())
    }
}
