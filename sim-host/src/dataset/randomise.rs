//! Domain randomisation of the airframe: each realization of a dataset flies a vehicle whose
//! drag, mass, motor lag and thrust scale are drawn as factors of the plan's, so that a network
//! trained on it meets the vehicles the robustness study perturbs (`sim-host robustness`).

use crate::flight::config::FlightConfig;
use crate::seed;
use crate::seed::uniform;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// A vehicle as factors of a configuration's airframe: drag coefficients (both axes), mass,
/// motor time constant, and the thrust scale (the thrust a normalised command gives).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AirframeFactors {
    pub drag: f64,
    pub mass: f64,
    pub motor_tau: f64,
    pub thrust: f64,
}

impl AirframeFactors {
    /// The configuration's own vehicle.
    pub const ONE: Self = Self {
        drag: 1.0,
        mass: 1.0,
        motor_tau: 1.0,
        thrust: 1.0,
    };

    /// `config` flying this vehicle (the estimator's airframe is not touched: that is what the
    /// estimator is then not told).
    pub fn apply(&self, config: &FlightConfig) -> FlightConfig {
        let mut c = *config;
        c.airframe.cd_xy *= self.drag;
        c.airframe.cd_z *= self.drag;
        c.airframe.mass *= self.mass;
        c.airframe.motor_tau *= self.motor_tau;
        c.thrust_scale *= self.thrust;
        c
    }
}

/// Where the factors are drawn from, each uniform on its `(low, high)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirframeRanges {
    pub drag: (f64, f64),
    pub mass: (f64, f64),
    pub motor_tau: (f64, f64),
    pub thrust: (f64, f64),
}

impl AirframeRanges {
    /// The robustness study's ranges: drag +-30 %, mass +-10 %, motor lag x1 to x2, thrust
    /// scale +-10 %.
    pub const ROBUSTNESS: Self = Self {
        drag: (0.7, 1.3),
        mass: (0.9, 1.1),
        motor_tau: (1.0, 2.0),
        thrust: (0.9, 1.1),
    };

    /// The vehicle of the realization with `seed` (its own stream: the wind and noise draws
    /// are those of the same seed without randomisation).
    pub fn draw(&self, realization_seed: u64) -> AirframeFactors {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed::derive(
            realization_seed,
            seed::stream::AIRFRAME,
        ));
        AirframeFactors {
            drag: uniform(&mut rng, self.drag),
            mass: uniform(&mut rng, self.mass),
            motor_tau: uniform(&mut rng, self.motor_tau),
            thrust: uniform(&mut rng, self.thrust),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_seeded_within_their_ranges_and_applied_to_the_flown_vehicle() {
        let r = AirframeRanges::ROBUSTNESS;
        let a = r.draw(1000);
        assert_eq!(a, r.draw(1000));
        assert_ne!(a, r.draw(1001));
        let draws: Vec<AirframeFactors> = (0..200).map(|s| r.draw(s)).collect();
        type Field = fn(&AirframeFactors) -> f64;
        let fields: [(Field, (f64, f64)); 4] = [
            (|d| d.drag, r.drag),
            (|d| d.mass, r.mass),
            (|d| d.motor_tau, r.motor_tau),
            (|d| d.thrust, r.thrust),
        ];
        for (f, (lo, hi)) in fields {
            let v: Vec<f64> = draws.iter().map(f).collect();
            assert!(v.iter().all(|x| (lo..hi).contains(x)), "{lo}..{hi}");
            // Spread over the range, not stuck at one end.
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            assert!((mean - 0.5 * (lo + hi)).abs() < 0.1 * (hi - lo), "{mean}");
        }
        let base = FlightConfig::default();
        let c = a.apply(&base);
        assert!((c.airframe.cd_xy / base.airframe.cd_xy - a.drag).abs() < 1e-12);
        assert!((c.airframe.cd_z / base.airframe.cd_z - a.drag).abs() < 1e-12);
        assert!((c.airframe.mass / base.airframe.mass - a.mass).abs() < 1e-12);
        assert!((c.thrust_scale / base.thrust_scale - a.thrust).abs() < 1e-12);
        assert!((c.airframe.motor_tau / base.airframe.motor_tau - a.motor_tau).abs() < 1e-12);
        assert_eq!(AirframeFactors::ONE.apply(&base).airframe, base.airframe);
    }
}
