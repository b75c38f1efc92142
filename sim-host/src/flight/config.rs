//! Everything a flight needs besides the wind and the mission: airframe, controller gains,
//! integration step and sensor noise, with the paper's values as defaults and partial
//! overrides from a TOML file.

use crate::flight::control::ControllerParams;
use crate::flight::sensors::{NoiseMode, SensorNoiseParams};
use crate::flight::vehicle::{VehicleError, WindSampling};
use crate::formats::toml_file::{self, TomlFileError};
use crate::validate::{FieldError, ensure, is_positive};
use estimator_core::AirframeParams;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Fixed-step integration and logging rates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegrationParams {
    /// RK4 step, s; the controller runs once per step (zero-order hold). Default 0.002.
    /// 1 / step_s must be a whole number of steps per second.
    pub step_s: f64,
    /// Log rows per second. Default 10 (the paper's feature rate); must divide 1 / step_s.
    pub log_rate_hz: f64,
    /// Where in the step the wind is sampled. Default once per step.
    pub wind_sampling: WindSampling,
}

impl IntegrationParams {
    /// 2 ms RK4, 10 Hz log, wind once per step.
    pub const DEFAULT: Self = Self {
        step_s: 0.002,
        log_rate_hz: 10.0,
        wind_sampling: WindSampling::PerStep,
    };

    /// (steps per second, steps per log row), checked to be whole numbers.
    pub fn rates(&self) -> Result<(u32, u32), ConfigError> {
        let sps = 1.0 / self.step_s;
        ensure(
            is_positive(self.step_s) && sps <= 1e7 && (sps - sps.round()).abs() < 1e-6,
            "integration.step_s",
            self.step_s,
            "a step > 0 s with a whole number of steps per second",
        )?;
        let sps = sps.round();
        let per_log = sps / self.log_rate_hz;
        ensure(
            is_positive(self.log_rate_hz)
                && per_log >= 1.0
                && (per_log - per_log.round()).abs() < 1e-6,
            "integration.log_rate_hz",
            self.log_rate_hz,
            "a rate that divides the steps per second",
        )?;
        Ok((sps as u32, per_log.round() as u32))
    }
}

impl Default for IntegrationParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why a flight configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read, or is not valid TOML for this schema.
    #[error(transparent)]
    File(#[from] TomlFileError),
    /// A controller, integration or noise parameter is out of range (the field path names
    /// the table: `controller.kp_v`, `integration.step_s`, `noise.velocity.white[2]`).
    #[error("flight parameter {0}")]
    Invalid(#[from] FieldError),
    /// The airframe is not flyable.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
}

/// The configuration of a flight. `Default` is the paper's vehicle and controller, 2 ms RK4,
/// 10 Hz logging and exact states.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightConfig {
    /// Airframe constants (`[airframe]`).
    pub airframe: AirframeParams,
    /// Controller gains (`[controller]`).
    pub controller: ControllerParams,
    /// Step and rates (`[integration]`).
    pub integration: IntegrationParams,
    /// Noise mode (`noise_mode = "none" | "typical"`).
    pub noise_mode: NoiseMode,
    /// Noise values used in `typical` mode (`[noise]`).
    pub noise: SensorNoiseParams,
    /// The simulated rotors' thrust over the `k_T w^2` the controller allocates with
    /// (`thrust_scale = 1.1`; default 1): a vehicle whose thrust model is off, as a real one's
    /// is. The logged `thrust_cmd` is the controller's, so the drag inversion sees it only
    /// through the dynamics. A simulator setting: the estimator never reads it.
    pub thrust_scale: f64,
}

impl Default for FlightConfig {
    fn default() -> Self {
        Self {
            airframe: AirframeParams::default(),
            controller: ControllerParams::default(),
            integration: IntegrationParams::default(),
            noise_mode: NoiseMode::default(),
            noise: SensorNoiseParams::default(),
            thrust_scale: 1.0,
        }
    }
}

impl FlightConfig {
    /// The defaults with the keys of `path` overriding them: a file need only name what it
    /// changes (e.g. `[controller] kp_att = [2.6, 2.6, 1.2]`). Unknown keys are errors; an
    /// `[identification]` table (what `sim-host identify` writes) is checked and set aside.
    pub fn from_toml_file(path: &Path) -> Result<Self, ConfigError> {
        let text = toml_file::read_text(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// As [`FlightConfig::from_toml_file`], from text; `source` names it in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self, ConfigError> {
        let parse = |message: String| ConfigError::from(TomlFileError::parse(source, message));
        let mut user: toml::Table = toml::from_str(text).map_err(|e| parse(e.to_string()))?;
        // The record `sim-host identify` writes beside its `[airframe]`: read by
        // `sim_host::identify`, not by the flight.
        if let Some(record) = user.remove("identification") {
            crate::identify::IdentificationRecord::deserialize(record)
                .map_err(|e| parse(format!("[identification]: {e}")))?;
        }
        let mut merged =
            toml::Table::try_from(Self::default()).map_err(|e| parse(e.to_string()))?;
        merge(&mut merged, user, "").map_err(parse)?;
        let config: Self = toml::Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| parse(e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every part.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::flight::vehicle::VehicleModel::new(self.airframe)?
            .with_thrust_scale(self.thrust_scale)?;
        self.controller.validate()?;
        self.integration.rates()?;
        self.noise.validate()?;
        Ok(())
    }
}

/// Overwrites `base` with `user`, table by table; a key `base` lacks is an error naming it.
fn merge(base: &mut toml::Table, user: toml::Table, prefix: &str) -> Result<(), String> {
    for (key, value) in user {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match (base.get_mut(&key), value) {
            (None, _) => {
                let known: Vec<&str> = base.keys().map(String::as_str).collect();
                return Err(format!(
                    "unknown key `{path}` (known here: {})",
                    known.join(", ")
                ));
            }
            (Some(toml::Value::Table(b)), toml::Value::Table(u)) => merge(b, u, &path)?,
            (Some(slot), value) => *slot = value,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_paper() {
        let c = FlightConfig::from_toml_str("", "t").unwrap();
        assert_eq!(c, FlightConfig::default());
        assert_eq!(c.airframe, AirframeParams::PAPER);
        assert_eq!(c.controller, ControllerParams::PAPER);
    }

    #[test]
    fn partial_override() {
        let c = FlightConfig::from_toml_str(
            "noise_mode = \"typical\"\n[controller]\nkp_att = [2.6, 2.6, 1.2]\n[noise.velocity]\nwhite = [0.1, 0.1, 0.1]\n",
            "t",
        )
        .unwrap();
        assert_eq!(c.controller.kp_att, nalgebra::Vector3::new(2.6, 2.6, 1.2));
        assert_eq!(c.controller.kd_att, ControllerParams::PAPER.kd_att);
        assert_eq!(c.noise.velocity.white, nalgebra::Vector3::repeat(0.1));
        assert_eq!(c.noise_mode, NoiseMode::Typical);
    }

    #[test]
    fn errors_name_the_key() {
        let e = FlightConfig::from_toml_str("[controller]\nkp_xyz = 1.0\n", "cfg.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cfg.toml") && e.contains("controller.kp_xyz"),
            "{e}"
        );
        let e = FlightConfig::from_toml_str("[controller]\nkp_v = \"fast\"\n", "cfg.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("kp_v") || e.contains("invalid type"), "{e}");
        let e = FlightConfig::from_toml_str("[controller]\nkp_v = -1.0\n", "cfg.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("kp_v"), "{e}");
        let e = FlightConfig::from_toml_str("[integration]\nstep_s = 0.003\n", "cfg.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("step_s"), "{e}");
        let e = FlightConfig::from_toml_str("[airframe]\nmass = 0.0\n", "cfg.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mass"), "{e}");
    }

    /// Every table reports through the one `FieldError`, with the path a user writes.
    #[test]
    fn parameter_errors_give_the_full_field_path() {
        let cases = [
            (
                "[controller]\nkp_v = -1.0\n",
                "`controller.kp_v` = -1: expected a finite number >= 0",
            ),
            (
                "[controller]\nkd_att = [0.9, inf, 0.7]\n",
                "`controller.kd_att[1]` = inf",
            ),
            (
                "[noise.velocity]\nwhite = [0.1, 0.1, -1]\n",
                "`noise.velocity.white[2]` = -1: expected a standard deviation >= 0",
            ),
            (
                "[airframe]\ninertia = [0.078, 0.0, 0.14]\n",
                "`airframe.inertia[1]` = 0: expected a finite number > 0",
            ),
            (
                "[integration]\nlog_rate_hz = 7.0\n",
                "`integration.log_rate_hz` = 7: expected a rate that divides",
            ),
        ];
        for (text, needle) in cases {
            let e = FlightConfig::from_toml_str(text, "cfg.toml").unwrap_err();
            assert!(
                matches!(e, ConfigError::Invalid(_) | ConfigError::Vehicle(_)),
                "{e:?}"
            );
            assert!(e.to_string().contains(needle), "{needle}: {e}");
        }
    }
}
