//! The vehicle and log rate a model was trained for, as its blob records them, and how far an
//! estimator's airframe may stray from them before its estimates are flagged.
//!
//! A network learns the drag and thrust of the airframe its training flights flew; run with
//! another vehicle's constants it is answering for the wrong vehicle. The estimator compares
//! its own [`PhysicsParams`] with the blob's [`TrainedFor`] once, when the model is bound, and
//! sets [`crate::Status::AIRFRAME_MISMATCH`] on every estimate while they differ.

use crate::airframe::AirframeParams;
use crate::error::BlobError;
use crate::physics::PhysicsParams;

/// Relative difference per constant beyond which the airframes differ (5 %: above the 1-sigma
/// of an identified drag or thrust constant, below the spread of real vehicles).
pub const DEFAULT_AIRFRAME_TOLERANCE: f32 = 0.05;

/// What a blob's model was trained for: the airframe the drag inversion inverted and the
/// simulator flew, and the time between logged frames.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainedFor {
    /// The vehicle of the training flights.
    pub airframe: AirframeParams,
    /// Time between training frames, s (0.1 at the paper's 10 Hz).
    pub sample_period: f32,
}

/// The first constant in which an estimator's airframe differs from its blob's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirframeMismatch {
    /// The constant, as [`PhysicsParams`] names it (e.g. `airframe.cd_xy`, `sample_period`).
    pub field: &'static str,
    /// Its value in the blob.
    pub trained: f64,
    /// Its value in the estimator's parameters.
    pub used: f64,
}

impl TrainedFor {
    /// The paper's vehicle at 10 Hz.
    pub const PAPER: Self = Self {
        airframe: AirframeParams::PAPER,
        sample_period: 0.1,
    };

    /// The airframe and sample period of `physics`.
    pub const fn of(physics: &PhysicsParams) -> Self {
        Self {
            airframe: physics.airframe,
            sample_period: physics.sample_period,
        }
    }

    /// The physics parameters for this airframe and period (the rest the core's defaults).
    pub const fn physics(&self) -> PhysicsParams {
        PhysicsParams {
            airframe: self.airframe,
            sample_period: self.sample_period,
            ..PhysicsParams::DEFAULT
        }
    }

    /// Refuses constants the drag inversion could not use ([`PhysicsParams::validate`]).
    pub fn check(&self) -> Result<(), BlobError> {
        self.physics()
            .validate()
            .map_err(|e| BlobError::BadTrainedFor { field: e.field })
    }

    /// The first constant the drag inversion reads whose relative difference between this
    /// record and `physics` exceeds `tolerance` (`|used - trained| > tolerance * max(|used|,
    /// |trained|)`), in the order mass, k_thrust, motor_tau, omega_min, omega_max,
    /// air_density, cd_xy, cd_z, gravity, sample_period. Inertia, arm length, spin and the
    /// moment ratio are recorded but not compared: the inversion does not read them.
    pub fn mismatch(&self, physics: &PhysicsParams, tolerance: f32) -> Option<AirframeMismatch> {
        let (t, u) = (&self.airframe, &physics.airframe);
        let pairs = [
            ("airframe.mass", t.mass, u.mass),
            ("airframe.k_thrust", t.k_thrust, u.k_thrust),
            ("airframe.motor_tau", t.motor_tau, u.motor_tau),
            ("airframe.omega_min", t.omega_min, u.omega_min),
            ("airframe.omega_max", t.omega_max, u.omega_max),
            ("airframe.air_density", t.air_density, u.air_density),
            ("airframe.cd_xy", t.cd_xy, u.cd_xy),
            ("airframe.cd_z", t.cd_z, u.cd_z),
            ("airframe.gravity", t.gravity, u.gravity),
            (
                "sample_period",
                f64::from(self.sample_period),
                f64::from(physics.sample_period),
            ),
        ];
        let tolerance = f64::from(tolerance);
        pairs
            .into_iter()
            .find(|(_, trained, used)| {
                let scale = libm::fmax(libm::fabs(*trained), libm::fabs(*used));
                // Within only when ordered and not above: a NaN on either side is a mismatch.
                let within = matches!(
                    libm::fabs(used - trained).partial_cmp(&(tolerance * scale)),
                    Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
                );
                !within
            })
            .map(|(field, trained, used)| AirframeMismatch {
                field,
                trained,
                used,
            })
    }
}

impl Default for TrainedFor {
    fn default() -> Self {
        Self::PAPER
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mismatch_names_the_first_constant_beyond_the_tolerance() {
        let paper = PhysicsParams::DEFAULT;
        let t = TrainedFor::PAPER;
        assert_eq!(t.mismatch(&paper, DEFAULT_AIRFRAME_TOLERANCE), None);
        let mut p = paper;
        p.airframe.cd_xy *= 1.04;
        assert_eq!(t.mismatch(&p, DEFAULT_AIRFRAME_TOLERANCE), None);
        p.airframe.cd_xy = 0.072 * 1.3;
        let m = t.mismatch(&p, DEFAULT_AIRFRAME_TOLERANCE).unwrap();
        assert_eq!(m.field, "airframe.cd_xy");
        assert_eq!((m.trained, m.used), (0.072, 0.072 * 1.3));
        p.airframe.mass = 2.59 * 0.9;
        assert_eq!(
            t.mismatch(&p, DEFAULT_AIRFRAME_TOLERANCE).unwrap().field,
            "airframe.mass"
        );
        let mut rate = paper;
        rate.sample_period = 0.02;
        assert_eq!(
            t.mismatch(&rate, DEFAULT_AIRFRAME_TOLERANCE).unwrap().field,
            "sample_period"
        );
        let mut nan = paper;
        nan.airframe.cd_z = f64::NAN;
        assert!(t.mismatch(&nan, 1.0).is_some());
        // Not read by the inversion: not compared.
        let mut inertia = paper;
        inertia.airframe.inertia = [1.0; 3];
        assert_eq!(t.mismatch(&inertia, 0.0), None);
    }

    #[test]
    fn check_names_the_invalid_constant() {
        let mut t = TrainedFor::PAPER;
        assert_eq!(t.check(), Ok(()));
        t.airframe.cd_z = -1.0;
        assert_eq!(
            t.check(),
            Err(BlobError::BadTrainedFor {
                field: "airframe.cd_z"
            })
        );
    }
}
