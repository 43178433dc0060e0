//! What a controller is: a sampled law from what the sensors measure (and the reference) to
//! the six motor voltages, run by the simulator (`sim::closed_loop`) or by a real machine's
//! servo loop (through the C ABI) with the same code.

use crate::error::{check_finite, HexaError, Result};
use crate::math::types::Vector6;
use crate::model::machine::Machine;
use crate::motion::trajectory::Sample;
use alloc::format;

/// One sample of the sensors: what a controller sees of the machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Strut lengths, m (quantized to encoder counts, with noise).
    pub lengths: Vector6,
    /// Strut rates, m/s (ideal, or the backward difference of the quantized lengths).
    pub length_rates: Vector6,
    /// Motor currents, A.
    pub currents: Vector6,
}

/// A sampled controller: called every [`Controller::period`] with the reference at that
/// time and the latest measurement; its voltages are held until the next sample (ZOH).
/// `reset` and `update` allocate nothing and do not panic.
pub trait Controller {
    /// Sample period, s.
    fn period(&self) -> f64;

    /// What the controller needs of the plant it drives (the same struts as its model's),
    /// checked before a run.
    fn check_plant(&self, _plant: &Machine) -> Result<()> {
        Ok(())
    }

    /// Starts the controller at time `t` from the first measurement (clears integrators,
    /// warm starts, past commands).
    fn reset(&mut self, t: f64, reference: &Sample, meas: &Measurement) -> Result<()>;

    /// The voltages `v` of the sample at time `t`.
    fn update(
        &mut self,
        t: f64,
        reference: &Sample,
        meas: &Measurement,
        v: &mut Vector6,
    ) -> Result<()>;
}

/// The error of a controller whose model has other struts (joint types) than the plant's.
pub fn check_same_struts(model: &Machine, plant: &Machine) -> Result<()> {
    if model.joints() != plant.joints() {
        return Err(HexaError::InvalidArgument {
            argument: "controller",
            message: format!(
                "its model's struts {:?} are not the plant's {:?}: a controller's model must \
                 have the plant's joint types, strut by strut",
                model.joints(),
                plant.joints()
            ),
        });
    }
    Ok(())
}

/// Every number of the reference sample and the measurement is finite; names the first
/// that is not (`measurement.lengths[2]`, …). Checked before a controller changes its state,
/// so that a bad sample is an error of that sample alone, not of every one after it.
pub fn check_inputs(reference: &Sample, meas: &Measurement) -> Result<()> {
    check_finite("reference.q", &reference.q)?;
    check_finite("reference.qd", &reference.qd)?;
    check_finite("reference.qdd", &reference.qdd)?;
    check_finite("reference.qddd", &reference.qddd)?;
    check_finite("measurement.lengths", &meas.lengths)?;
    check_finite("measurement.length_rates", &meas.length_rates)?;
    check_finite("measurement.currents", &meas.currents)
}

/// `period` > 0 and finite.
pub fn check_period(period: f64) -> Result<()> {
    crate::error::check_positive("period", period)
}

/// Gains finite and ≥ 0, per strut or task axis.
pub fn check_gains(argument: &'static str, g: &Vector6) -> Result<()> {
    if let Some((k, x)) = g
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && **x >= 0.0))
    {
        return Err(HexaError::InvalidArgument {
            argument,
            message: format!("must be finite and >= 0, got [{k}] = {x}"),
        });
    }
    Ok(())
}
