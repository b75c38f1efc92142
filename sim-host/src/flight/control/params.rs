//! Gains and limits of the cascaded controller, defaulting to the paper's (Section 4).

use crate::validate::{FieldError, each, ensure, is_positive, non_negative};
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The cascaded controller's gains. [`ControllerParams::PAPER`] (also `Default`) is the paper's
/// Section 4 exactly; every field can be overridden from a config file's `[controller]` table.
///
/// With these gains the closed loop is stable but the horizontal loop is barely damped
/// (a 5 m step overshoots by about 58 %; see `sim-host/FLIGHT.md`). They are kept as printed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerParams {
    /// Horizontal proportional gains (K_p,x, K_p,y), 1/s^2. Paper: (1.3, 1.3).
    #[serde(with = "crate::ned::axes")]
    pub kp_xy: Vector2<f64>,
    /// Horizontal integral gains (K_i,x, K_i,y), 1/s^3. Paper: (0.15, 0.08).
    #[serde(with = "crate::ned::axes")]
    pub ki_xy: Vector2<f64>,
    /// Horizontal derivative (velocity) gains (K_d,x, K_d,y), 1/s. Paper: (1.4, 1.4).
    #[serde(with = "crate::ned::axes")]
    pub kd_xy: Vector2<f64>,
    /// Lateral acceleration limit as a fraction of g tan(tilt). Paper: 0.95.
    pub lateral_accel_g_fraction: f64,
    /// Tilt angle in the lateral acceleration limit, deg. Paper: 35.
    pub lateral_tilt_deg: f64,
    /// Horizontal back-calculation anti-windup gain K_i,back,xy. Paper: 0.5.
    pub ki_back_xy: f64,
    /// Height error to climb-rate gain k_v, 1/s. Paper: 1.1.
    pub k_v: f64,
    /// Climb/descent rate limit V_z,max, m/s. Paper: 4.
    pub vz_max: f64,
    /// Vertical velocity gain K_pv, 1/s. Paper: 5.0.
    pub kp_v: f64,
    /// Vertical velocity damping K_dv, 1/s. Paper: 0.20.
    pub kd_v: f64,
    /// Gain K_iv on the integral of the height error, 1/s^3. Paper: 0.04.
    pub ki_v: f64,
    /// Vertical acceleration limit a_z,max, m/s^2. Paper: 5.
    pub az_max: f64,
    /// Vertical back-calculation anti-windup gain K_i,back,z. Paper: 0.3.
    pub ki_back_z: f64,
    /// Attitude proportional gains K_p,att (roll, pitch, yaw), N m / rad. Paper: (1.3, 1.3, 1.2).
    #[serde(with = "crate::ned::axes")]
    pub kp_att: Vector3<f64>,
    /// Attitude rate damping K_d,att (roll, pitch, yaw), N m s / rad. Paper: (0.9, 0.9, 0.7).
    #[serde(with = "crate::ned::axes")]
    pub kd_att: Vector3<f64>,
    /// Body torque limits tau_max, N m. Paper: (4, 4, 3).
    #[serde(with = "crate::ned::axes")]
    pub torque_max: Vector3<f64>,
    /// Floor of the tilt compensation: T_cmd = m (g + a_z) / max(this, cos phi cos theta). Paper: 0.2.
    pub min_tilt_cos: f64,
    /// Heading the vehicle holds at t = 0, deg (the paper flies yaw 0). Default 0.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Rate the held heading turns at, deg/s (default 0: held).
    #[serde(default)]
    pub yaw_rate_deg_s: f64,
}

impl ControllerParams {
    /// The paper's gains, as printed in Section 4.
    pub const PAPER: Self = Self {
        kp_xy: Vector2::new(1.3, 1.3),
        ki_xy: Vector2::new(0.15, 0.08),
        kd_xy: Vector2::new(1.4, 1.4),
        lateral_accel_g_fraction: 0.95,
        lateral_tilt_deg: 35.0,
        ki_back_xy: 0.5,
        k_v: 1.1,
        vz_max: 4.0,
        kp_v: 5.0,
        kd_v: 0.20,
        ki_v: 0.04,
        az_max: 5.0,
        ki_back_z: 0.3,
        kp_att: Vector3::new(1.3, 1.3, 1.2),
        kd_att: Vector3::new(0.9, 0.9, 0.7),
        torque_max: Vector3::new(4.0, 4.0, 3.0),
        yaw_deg: 0.0,
        yaw_rate_deg_s: 0.0,
        min_tilt_cos: 0.2,
    };

    /// Checks every gain is finite and non-negative and every limit positive; the field path
    /// is the config file's (`controller.kp_att[2]`).
    pub fn validate(&self) -> Result<(), FieldError> {
        let arrays: [(&str, &[f64]); 6] = [
            ("kp_xy", self.kp_xy.as_slice()),
            ("ki_xy", self.ki_xy.as_slice()),
            ("kd_xy", self.kd_xy.as_slice()),
            ("kp_att", self.kp_att.as_slice()),
            ("kd_att", self.kd_att.as_slice()),
            ("torque_max", self.torque_max.as_slice()),
        ];
        let scalars = [
            ("lateral_accel_g_fraction", self.lateral_accel_g_fraction),
            ("ki_back_xy", self.ki_back_xy),
            ("k_v", self.k_v),
            ("kp_v", self.kp_v),
            ("kd_v", self.kd_v),
            ("ki_v", self.ki_v),
            ("ki_back_z", self.ki_back_z),
        ];
        let checks = || -> Result<(), FieldError> {
            for (name, values) in arrays {
                each(name, values, non_negative)?;
            }
            for (name, value) in scalars {
                non_negative(name, value)?;
            }
            for (name, value) in [
                ("yaw_deg", self.yaw_deg),
                ("yaw_rate_deg_s", self.yaw_rate_deg_s),
            ] {
                ensure(value.is_finite(), name, value, "a finite angle")?;
            }
            for (name, value) in [("vz_max", self.vz_max), ("az_max", self.az_max)] {
                ensure(is_positive(value), name, value, "a finite limit > 0")?;
            }
            let m = self.min_tilt_cos;
            ensure(m > 0.0 && m <= 1.0, "min_tilt_cos", m, "a value in (0, 1]")?;
            let tilt = self.lateral_tilt_deg;
            ensure(
                tilt > 0.0 && tilt < 90.0,
                "lateral_tilt_deg",
                tilt,
                "an angle in (0, 90) deg",
            )
        };
        checks().map_err(|e| e.within("controller"))
    }
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self::PAPER
    }
}
