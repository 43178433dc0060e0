//! The sensors a controller reads: encoders on the strut lengths (quantized to counts), strut
//! rates (ideal or by backward difference of the quantized lengths), the motor currents,
//! Gaussian noise per channel from a seeded generator, and a delay in whole samples.

use alloc::format;
#[cfg(not(feature = "std"))]
use num_traits::Float as _;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::control::controller::Measurement;
use crate::error::{HexaError, Result};
use crate::math::types::Vector6;

/// Where the strut rates come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateSensor {
    /// The true strut rates (a tachometer), plus their noise.
    Ideal,
    /// The backward difference of the quantized lengths over one sample period, plus the
    /// rate noise; the first sample reads zero.
    Difference,
}

/// Most samples of sensor delay.
pub const MAX_DELAY: usize = 64;

/// What the sensors are (a constant description; [`SensorReader`] is their state in a run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensors {
    /// Encoder resolution, m per count (0: the exact lengths).
    pub resolution: f64,
    /// Where the rates come from.
    pub rates: RateSensor,
    /// Standard deviation of the noise on each length before quantization, m.
    pub length_noise: f64,
    /// Standard deviation of the noise on each rate, m/s.
    pub rate_noise: f64,
    /// Standard deviation of the noise on each current, A.
    pub current_noise: f64,
    /// Seed of the noise: the same seed gives the same noise, bit for bit.
    pub seed: u64,
    /// Samples between measuring and the controller seeing it (≤ [`MAX_DELAY`]).
    pub delay: usize,
}

impl Sensors {
    /// Exact, noise-free, undelayed sensors with ideal rates.
    pub const IDEAL: Sensors = Sensors {
        resolution: 0.0,
        rates: RateSensor::Ideal,
        length_noise: 0.0,
        rate_noise: 0.0,
        current_noise: 0.0,
        seed: 0,
        delay: 0,
    };

    /// Every field in its range, or the error naming the first that is not.
    pub fn check(&self) -> Result<()> {
        let bad = |argument: &'static str, v: f64| HexaError::InvalidArgument {
            argument,
            message: format!("must be finite and >= 0, got {v}"),
        };
        for (name, v) in [
            ("resolution", self.resolution),
            ("length_noise", self.length_noise),
            ("rate_noise", self.rate_noise),
            ("current_noise", self.current_noise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(name, v));
            }
        }
        check_delay(self.delay)
    }
}

/// A delay of at most [`MAX_DELAY`] samples, or the error naming `delay`.
pub fn check_delay(delay: usize) -> Result<()> {
    if delay > MAX_DELAY {
        return Err(HexaError::InvalidArgument {
            argument: "delay",
            message: format!("at most {MAX_DELAY} samples, got {delay}"),
        });
    }
    Ok(())
}

impl Default for Sensors {
    fn default() -> Self {
        Self::IDEAL
    }
}

/// The sensors during one run: the noise generator, the last quantized lengths and the
/// measurements still in the delay line. Allocates nothing.
#[derive(Debug, Clone)]
pub struct SensorReader {
    sensors: Sensors,
    rng: Xoshiro256PlusPlus,
    last: Option<Vector6>,
    line: [Measurement; MAX_DELAY + 1],
    read: usize,
}

impl SensorReader {
    /// The sensors `s` at the start of a run.
    pub fn new(s: &Sensors) -> Result<Self> {
        s.check()?;
        let zero = Measurement {
            lengths: Vector6::zeros(),
            length_rates: Vector6::zeros(),
            currents: Vector6::zeros(),
        };
        Ok(SensorReader {
            sensors: *s,
            rng: Xoshiro256PlusPlus::seed_from_u64(s.seed),
            last: None,
            line: [zero; MAX_DELAY + 1],
            read: 0,
        })
    }

    fn noise(&mut self, sigma: f64) -> Vector6 {
        if sigma == 0.0 {
            return Vector6::zeros();
        }
        Vector6::from_fn(|_, _| {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            sigma * z
        })
    }

    /// What the sensors report at this sample of period `period` s, of the true lengths,
    /// rates and currents: the measurement of `delay` samples ago (the first one until
    /// there is one that old).
    pub fn read(
        &mut self,
        lengths: &Vector6,
        rates: &Vector6,
        currents: &Vector6,
        period: f64,
    ) -> Measurement {
        let s = self.sensors;
        // Drawn in a fixed order (lengths, rates, currents), each only when it has noise.
        let mut l = lengths + self.noise(s.length_noise);
        if s.resolution > 0.0 {
            l = l.map(|x| (x / s.resolution).round() * s.resolution);
        }
        let rate = match s.rates {
            RateSensor::Ideal => *rates,
            RateSensor::Difference => match self.last {
                Some(prev) => (l - prev) / period,
                None => Vector6::zeros(),
            },
        } + self.noise(s.rate_noise);
        self.last = Some(l);
        let i = currents + self.noise(s.current_noise);
        let now = Measurement {
            lengths: l,
            length_rates: rate,
            currents: i,
        };
        // `new` checked delay ≤ MAX_DELAY, so n ≤ line.len() and every slot below exists.
        let n = s.delay + 1;
        let k = self.read;
        if k == 0 {
            self.line.iter_mut().take(n).for_each(|slot| *slot = now);
        } else if let Some(slot) = self.line.get_mut(k % n) {
            *slot = now;
        }
        self.read += 1;
        // The slot written `delay` samples ago is the next one to be overwritten.
        self.line.get((k + 1) % n).copied().unwrap_or(now)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reads(s: &Sensors, n: usize) -> Vec<Measurement> {
        let mut r = SensorReader::new(s).unwrap();
        (0..n)
            .map(|k| {
                let x = k as f64 * 1e-4;
                let l = Vector6::from_element(1.0 + x);
                r.read(
                    &l,
                    &Vector6::from_element(0.1),
                    &Vector6::from_element(2.0),
                    1e-3,
                )
            })
            .collect()
    }

    #[test]
    fn encoder_counts_and_backward_difference() {
        let s = Sensors {
            resolution: 1e-6,
            rates: RateSensor::Difference,
            ..Sensors::IDEAL
        };
        let m = reads(&s, 4);
        for (k, r) in m.iter().enumerate() {
            let counts = r.lengths[0] / 1e-6;
            assert!((counts - counts.round()).abs() < 1e-6, "{counts}");
            assert!((r.lengths[0] - (1.0 + k as f64 * 1e-4)).abs() <= 0.5e-6);
        }
        assert_eq!(m[0].length_rates, Vector6::zeros());
        // 1e-4 m per 1e-3 s, to a count per period.
        assert!((m[2].length_rates[3] - 0.1).abs() <= 1e-6 / 1e-3 + 1e-12);
        assert_eq!(m[1].currents, Vector6::from_element(2.0));
    }

    #[test]
    fn delay_repeats_the_first_then_lags() {
        let s = Sensors {
            delay: 2,
            ..Sensors::IDEAL
        };
        let m = reads(&s, 6);
        let l = |k: usize| 1.0 + k as f64 * 1e-4;
        assert_eq!(m[0].lengths[0], l(0));
        assert_eq!(m[1].lengths[0], l(0));
        assert_eq!(m[2].lengths[0], l(0));
        assert_eq!(m[3].lengths[0], l(1));
        assert_eq!(m[5].lengths[0], l(3));
    }

    #[test]
    fn seeds_repeat_and_differ() {
        let s = Sensors {
            length_noise: 1e-6,
            rate_noise: 1e-3,
            current_noise: 1e-2,
            seed: 7,
            ..Sensors::IDEAL
        };
        let (a, b) = (reads(&s, 50), reads(&s, 50));
        assert_eq!(a, b);
        let c = reads(&Sensors { seed: 8, ..s }, 50);
        assert_ne!(a[10].lengths, c[10].lengths);
        // The noise has about the standard deviation asked for.
        let d: Vec<f64> = a.iter().map(|r| r.currents[2] - 2.0).collect();
        let sd = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        assert!((0.5e-2..2e-2).contains(&sd), "{sd}");
    }

    #[test]
    fn bad_sensors_are_named() {
        for (s, name) in [
            (
                Sensors {
                    resolution: -1.0,
                    ..Sensors::IDEAL
                },
                "resolution",
            ),
            (
                Sensors {
                    rate_noise: f64::NAN,
                    ..Sensors::IDEAL
                },
                "rate_noise",
            ),
            (
                Sensors {
                    delay: MAX_DELAY + 1,
                    ..Sensors::IDEAL
                },
                "delay",
            ),
        ] {
            let e = SensorReader::new(&s).unwrap_err();
            assert!(matches!(e, HexaError::InvalidArgument { argument, .. } if argument == name));
        }
    }
}
