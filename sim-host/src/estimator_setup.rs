//! The estimator a host command runs over a log: its parameters built from one airframe, by one
//! function, and its blob bound by one path.
//!
//! The airframe is the flight-config file's when the command was given `--config` (the vehicle
//! that flew, at its log rate), else the one the blob records it was trained for, else the
//! paper's at 10 Hz (the drag inversion alone). When `--config` and the blob disagree beyond
//! the core's tolerance, every estimate carries `AIRFRAME_MISMATCH`.

use std::path::PathBuf;

use estimator_core::{EstimatorParams, HostEstimator, TrainedFor};

use crate::blob_choice::WeightsBlob;
use crate::eval::replay::{ReplayedSample, replay};
use crate::flight::config::{ConfigError, FlightConfig};
use crate::formats::flight_log::FlightLog;

/// The airframe and log period of `config`.
pub fn trained_for(config: &FlightConfig) -> TrainedFor {
    TrainedFor {
        airframe: config.airframe,
        sample_period: (1.0 / config.integration.log_rate_hz) as f32,
    }
}

/// The estimator parameters for a log: `config`'s airframe and log period when given, else the
/// blob's trained-for airframe, else the paper's at 10 Hz. Input noise (for the per-estimate
/// sigma) and the envelope stay the core's defaults: the typical sensor noise, so an
/// exact-state log still shows the conditioning. Every host command builds its estimator's
/// parameters here.
pub fn estimator_params(
    config: Option<&FlightConfig>,
    blob: Option<&WeightsBlob>,
) -> EstimatorParams {
    let vehicle = match (config, blob) {
        (Some(c), _) => trained_for(c),
        (None, Some(b)) => b.blob().meta().trained_for,
        (None, None) => TrainedFor::PAPER,
    };
    EstimatorParams::for_physics(vehicle.physics())
}

/// The host estimator for `blob` with `params`, or the drag inversion alone when `None`. A
/// refusal (a parameter the core does not take) is an error naming the blob, never a silent
/// physics-only run.
pub fn host_estimator<'a>(
    blob: Option<&'a WeightsBlob>,
    params: &EstimatorParams,
) -> anyhow::Result<Box<HostEstimator<'a>>> {
    let mut est = Box::new(
        HostEstimator::try_physics_only(params)
            .map_err(|e| anyhow::anyhow!("estimator parameters: {e}"))?,
    );
    if let Some(w) = blob {
        est.set_model(w.blob().model(), params)
            .map_err(|e| anyhow::anyhow!("{}: cannot run this model: {e}", w.name()))?;
    }
    Ok(est)
}

/// Replays `log` (rows every `period` s) through the estimator of `blob` (the drag inversion
/// alone when `None`) with `params`: what the flight computer would have estimated. The one
/// replay of a whole log that the main job, `pinn` and the study share.
pub fn replay_log(
    log: &FlightLog,
    period: f64,
    blob: Option<&WeightsBlob>,
    params: &EstimatorParams,
) -> anyhow::Result<Vec<ReplayedSample>> {
    let proto = host_estimator(blob, params)?;
    Ok(replay(log, period, || proto.clone()))
}

/// `--config` of the commands that run the estimator over a log.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct AirframeArgs {
    /// Flight configuration of the vehicle that flew (its `[airframe]` and
    /// `[integration] log_rate_hz`, as `sim-host fly --config` or `sim-host identify` take and
    /// write); default: the airframe the blob was trained for (the paper's at 10 Hz for the
    /// shipped blobs and the drag inversion alone).
    #[arg(long = "config")]
    pub config: Option<PathBuf>,
}

impl AirframeArgs {
    /// The flight configuration, if one was named.
    pub fn load(&self) -> Result<Option<FlightConfig>, ConfigError> {
        self.config
            .as_deref()
            .map(FlightConfig::from_toml_file)
            .transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::sensors::NoiseMode;

    #[test]
    fn the_config_wins_then_the_blob_then_the_paper() {
        let shipped = WeightsBlob::shipped(NoiseMode::None);
        let paper = EstimatorParams::DEFAULT;
        assert_eq!(estimator_params(None, None), paper);
        // The shipped blobs were trained for the paper's vehicle at 10 Hz.
        assert_eq!(estimator_params(None, Some(&shipped)), paper);
        let mut config = FlightConfig::default();
        config.airframe.cd_xy = 0.09;
        config.airframe.mass = 3.0;
        config.integration.log_rate_hz = 20.0;
        let p = estimator_params(Some(&config), Some(&shipped));
        assert_eq!(p.physics.airframe, config.airframe);
        assert_eq!(p.physics.sample_period, 0.05);
        assert_eq!(p.physics.noise, paper.physics.noise);
        let est = host_estimator(Some(&shipped), &p).unwrap();
        assert_eq!(est.airframe_mismatch().unwrap().field, "airframe.mass");
        let same = host_estimator(Some(&shipped), &estimator_params(None, Some(&shipped))).unwrap();
        assert_eq!(same.airframe_mismatch(), None);
    }
}
