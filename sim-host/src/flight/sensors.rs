//! Navigation-solution errors added to what the flight log reports: `none` (the paper: exact
//! states) or `typical` (a GNSS-aided MEMS navigation filter at 10 Hz).
//!
//! The noise models what the flight controller's navigation filter *reports*; the vehicle
//! flies on its true state, so the closed loop (and the true wind labels) are the same in both
//! modes and only the estimator's inputs change. `thrust_cmd` is the controller's own command
//! and is logged exactly.

use crate::flight::control::wrap_pi;
use crate::ned::{AccelNed, Euler321, PositionNed, VelocityNed};
use crate::validate::{FieldError, ensure, is_non_negative, is_positive};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// Which errors the flight log's navigation quantities carry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseMode {
    /// Exact states, as in the paper.
    #[default]
    None,
    /// The errors of [`SensorNoiseParams`] (default: [`SensorNoiseParams::TYPICAL`]).
    Typical,
}

impl std::fmt::Display for NoiseMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::None => "none",
            Self::Typical => "typical",
        })
    }
}

impl FromStr for NoiseMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(Self::None),
            "typical" => Ok(Self::Typical),
            other => Err(format!(
                "unknown noise mode `{other}`: expected `none` or `typical`"
            )),
        }
    }
}

/// Error model of one three-axis quantity: a constant bias per flight, a first-order
/// Gauss-Markov error (slowly wandering) and white noise per 10 Hz sample; all 1-sigma.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisErrors {
    /// White noise per logged sample, per axis.
    #[serde(with = "crate::ned::axes")]
    pub white: Vector3<f64>,
    /// Constant bias drawn once per vehicle per flight, per axis.
    #[serde(with = "crate::ned::axes")]
    pub bias: Vector3<f64>,
    /// Stationary standard deviation of the Gauss-Markov error, per axis.
    #[serde(with = "crate::ned::axes")]
    pub markov: Vector3<f64>,
    /// Correlation time of the Gauss-Markov error, s.
    pub markov_tau_s: f64,
}

/// No error on any axis.
const ZERO3: Vector3<f64> = Vector3::new(0.0, 0.0, 0.0);

impl AxisErrors {
    const ZERO: Self = Self {
        white: ZERO3,
        bias: ZERO3,
        markov: ZERO3,
        markov_tau_s: 1.0,
    };
}

/// Navigation errors in the `typical` noise mode; every value can be overridden in a config
/// file's `[noise]` table. Axes are (n, e, d) for position, velocity and acceleration and
/// (roll, pitch, yaw) for attitude.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorNoiseParams {
    /// Position error, m.
    pub position: AxisErrors,
    /// Velocity error, m/s.
    pub velocity: AxisErrors,
    /// Acceleration (dv/dt) error, m/s^2.
    pub acceleration: AxisErrors,
    /// Attitude error, deg.
    pub attitude_deg: AxisErrors,
}

impl SensorNoiseParams {
    /// No errors at all (what `none` mode means).
    pub const EXACT: Self = Self {
        position: AxisErrors::ZERO,
        velocity: AxisErrors::ZERO,
        acceleration: AxisErrors::ZERO,
        attitude_deg: AxisErrors::ZERO,
    };

    /// A GNSS-aided MEMS navigation filter reporting at 10 Hz. Where the values come from:
    /// - position: single-frequency GNSS (u-blox M8/M9 class, 1.5-2.5 m CEP horizontal,
    ///   about twice that vertically) wanders slowly, so most of it is a Gauss-Markov error of
    ///   1 m (horizontal) / 2 m (vertical) with a 100 s correlation time, plus 0.1 m / 0.2 m white;
    /// - velocity: GNSS Doppler velocity, 0.05 m/s horizontal and 0.08 m/s vertical white
    ///   (the receivers' 0.05 m/s speed accuracy), 0.01 / 0.02 m/s residual bias;
    /// - acceleration: 0.05 m/s^2 white per axis at 10 Hz (DESIGN.md; vibration dominates a
    ///   multirotor's MEMS accelerometer, whose own noise density of ~100 ug/sqrt(Hz) is only
    ///   ~0.003 m/s^2 in 10 Hz), 0.02 m/s^2 (horizontal) / 0.03 m/s^2 (vertical) residual bias
    ///   after the filter's bias estimation;
    /// - attitude: gyro-integrated, accelerometer-levelled roll and pitch with 0.2 deg white
    ///   (DESIGN.md) and 0.1 deg residual tilt bias; magnetometer yaw with 0.5 deg white and
    ///   1 deg bias.
    pub const TYPICAL: Self = Self {
        position: AxisErrors {
            white: Vector3::new(0.1, 0.1, 0.2),
            bias: ZERO3,
            markov: Vector3::new(1.0, 1.0, 2.0),
            markov_tau_s: 100.0,
        },
        velocity: AxisErrors {
            white: Vector3::new(0.05, 0.05, 0.08),
            bias: Vector3::new(0.01, 0.01, 0.02),
            markov: ZERO3,
            markov_tau_s: 1.0,
        },
        acceleration: AxisErrors {
            white: Vector3::new(0.05, 0.05, 0.05),
            bias: Vector3::new(0.02, 0.02, 0.03),
            markov: ZERO3,
            markov_tau_s: 1.0,
        },
        attitude_deg: AxisErrors {
            white: Vector3::new(0.2, 0.2, 0.5),
            bias: Vector3::new(0.1, 0.1, 1.0),
            markov: ZERO3,
            markov_tau_s: 1.0,
        },
    };

    /// Checks every standard deviation is finite and >= 0 and every correlation time > 0;
    /// the field path is the config file's (`noise.velocity.white[2]`).
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, q) in self.groups() {
            for (kind, v) in [("white", q.white), ("bias", q.bias), ("markov", q.markov)] {
                for (i, &x) in v.iter().enumerate() {
                    let field = format!("noise.{name}.{kind}[{i}]");
                    ensure(is_non_negative(x), &field, x, "a standard deviation >= 0")?;
                }
            }
            let tau = q.markov_tau_s;
            let field = format!("noise.{name}.markov_tau_s");
            ensure(is_positive(tau), &field, tau, "a time > 0 s")?;
        }
        Ok(())
    }

    fn groups(&self) -> [(&'static str, &AxisErrors); 4] {
        [
            ("position", &self.position),
            ("velocity", &self.velocity),
            ("acceleration", &self.acceleration),
            ("attitude_deg", &self.attitude_deg),
        ]
    }
}

impl Default for SensorNoiseParams {
    fn default() -> Self {
        Self::TYPICAL
    }
}

/// The error added to one logged sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavError {
    /// Position error (n, e, d), m.
    pub pos: PositionNed,
    /// Velocity error, m/s.
    pub vel: VelocityNed,
    /// Acceleration error, m/s^2.
    pub acc: AccelNed,
    /// Attitude error per angle, rad.
    pub euler: Euler321,
}

impl NavError {
    /// Applies the attitude error, wrapping yaw to (-pi, pi].
    pub fn add_euler(&self, euler: Euler321) -> Euler321 {
        Euler321::new(
            euler.roll + self.euler.roll,
            euler.pitch + self.euler.pitch,
            wrap_pi(euler.yaw + self.euler.yaw),
        )
    }
}

/// One vehicle's stream of navigation errors, sampled once per log row.
///
/// Its random numbers come only from its own seed, in a fixed order, so the errors do not
/// depend on other vehicles or on threads.
#[derive(Clone, Debug)]
pub struct NavErrorSource {
    params: SensorNoiseParams,
    rng: Xoshiro256PlusPlus,
    bias: [Vector3<f64>; 4],
    markov: [Vector3<f64>; 4],
    markov_decay: [f64; 4],
}

impl NavErrorSource {
    /// A stream for one vehicle, logging every `interval_s` seconds.
    pub fn new(params: SensorNoiseParams, seed: u64, interval_s: f64) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let groups = params.groups();
        // Draw order is fixed (all biases, then all Gauss-Markov initial values) so a stream
        // depends only on its seed.
        let bias = groups.map(|(_, q)| q.bias.map(|s| s * normal(&mut rng)));
        // Start each Gauss-Markov error in its stationary distribution.
        let markov = groups.map(|(_, q)| q.markov.map(|s| s * normal(&mut rng)));
        let markov_decay = groups.map(|(_, q)| (-interval_s / q.markov_tau_s).exp());
        Self {
            params,
            rng,
            bias,
            markov,
            markov_decay,
        }
    }

    /// The error of the next logged sample.
    pub fn sample(&mut self) -> NavError {
        let groups = self.params.groups();
        let mut out = [ZERO3; 4];
        for (g, (_, q)) in groups.iter().enumerate() {
            let a = self.markov_decay[g];
            let drive = (1.0 - a * a).sqrt();
            let (markov, bias) = (&mut self.markov[g], &self.bias[g]);
            for (i, o) in out[g].iter_mut().enumerate() {
                markov[i] = a * markov[i] + q.markov[i] * drive * normal(&mut self.rng);
                *o = bias[i] + markov[i] + q.white[i] * normal(&mut self.rng);
            }
        }
        NavError {
            pos: out[0],
            vel: out[1],
            acc: out[2],
            euler: Euler321::from_vector(out[3].map(f64::to_radians)),
        }
    }
}

fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    StandardNormal.sample(rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_params_give_zero_error() {
        let mut s = NavErrorSource::new(SensorNoiseParams::EXACT, 3, 0.1);
        for _ in 0..10 {
            assert_eq!(s.sample(), NavError::default());
        }
    }

    #[test]
    fn typical_white_noise_has_stated_size() {
        let mut p = SensorNoiseParams::TYPICAL;
        p.acceleration.bias = ZERO3;
        let mut s = NavErrorSource::new(p, 11, 0.1);
        let n = 20_000;
        let mut sum2 = ZERO3;
        for _ in 0..n {
            let e = s.sample();
            for (acc2, a) in sum2.iter_mut().zip(e.acc.iter()) {
                *acc2 += a * a;
            }
        }
        for (i, s2) in sum2.iter().enumerate() {
            let rms = (s2 / n as f64).sqrt();
            assert!(
                (rms - p.acceleration.white[i]).abs() < 0.03 * p.acceleration.white[i],
                "axis {i}: {rms}"
            );
        }
    }

    #[test]
    fn same_seed_same_stream_other_seed_differs() {
        let p = SensorNoiseParams::TYPICAL;
        let a: Vec<_> = (0..5)
            .scan(NavErrorSource::new(p, 1, 0.1), |s, _| Some(s.sample()))
            .collect();
        let b: Vec<_> = (0..5)
            .scan(NavErrorSource::new(p, 1, 0.1), |s, _| Some(s.sample()))
            .collect();
        let c: Vec<_> = (0..5)
            .scan(NavErrorSource::new(p, 2, 0.1), |s, _| Some(s.sample()))
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn bad_values_are_named() {
        let mut p = SensorNoiseParams::TYPICAL;
        p.velocity.white[2] = -1.0;
        let msg = p.validate().unwrap_err().to_string();
        assert!(msg.contains("velocity.white[2]"), "{msg}");
    }
}
