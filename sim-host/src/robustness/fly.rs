//! One vehicle flown in process through a drawn atmosphere: the flights the robustness study
//! and the identification tests are made of.

use crate::atmosphere::{Atmosphere, Regime, WindConfig};
use crate::flight::config::FlightConfig;
use crate::flight::mission::{Formation, Mission};
use crate::flight::plan::RunError;
use crate::flight::swarm::Swarm;
use crate::formats::flight_log::FlightLogRow;
use std::path::Path;

/// The identification flight shipped as `examples/missions/identify.toml`.
pub const IDENTIFY_MISSION: &str = include_str!("../../../examples/missions/identify.toml");

/// Why a study flight failed.
#[derive(Debug, thiserror::Error)]
pub enum FlyError {
    /// The atmosphere could not be drawn.
    #[error(transparent)]
    Atmosphere(#[from] crate::atmosphere::AtmosphereError),
    /// The mission or the flight failed.
    #[error(transparent)]
    Run(#[from] RunError),
}

/// The mission in `text` (`source` names it in errors).
pub fn mission(text: &str, source: &str) -> Result<Mission, RunError> {
    let m: Mission = crate::formats::toml_file::parse(Path::new(source), text)
        .map_err(crate::flight::mission::MissionError::from)?;
    m.validate(source)?;
    Ok(m)
}

/// One vehicle at the domain centre flies `mission` with `config` through the atmosphere of
/// `regime` drawn from `seed` (sensor noise seeded from it too); the logged rows.
pub fn fly_one(
    config: &FlightConfig,
    mission: &Mission,
    regime: Regime,
    seed: u64,
) -> Result<Vec<FlightLogRow>, FlyError> {
    fly_through(config, mission, &WindConfig::draw(regime, seed), seed)
}

/// The same through the atmosphere `wind` describes (sensor noise seeded from `seed`).
pub fn fly_through(
    config: &FlightConfig,
    mission: &Mission,
    wind: &WindConfig,
    seed: u64,
) -> Result<Vec<FlightLogRow>, FlyError> {
    let atmo = Atmosphere::new(wind)?;
    let formation = Formation {
        name: "single".into(),
        slots: vec![[0.0, 0.0]],
    };
    let tracks = mission
        .tracks(&formation, Some(atmo.domain()), "mission")
        .map_err(RunError::from)?;
    let mut swarm = Swarm::new(config, &formation, tracks, seed).map_err(RunError::from)?;
    let mut rows = Vec::new();
    swarm
        .fly(&atmo, mission.duration_s, Some(atmo.domain()), |r| {
            rows.extend_from_slice(r);
            Ok(())
        })
        .map_err(RunError::from)?;
    Ok(rows)
}
