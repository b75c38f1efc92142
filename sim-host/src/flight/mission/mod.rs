//! Swarm missions: formations, per-vehicle reference patterns (the paper's profile, descents,
//! repeated up-down profiles, timed waypoints, start delays) and the mission file that
//! combines them.

mod formation;
mod pattern;
mod track;

pub use formation::{Formation, FormationPreset};
pub use pattern::{Hold, Pattern, Profile, UpDown, Waypoint, Waypoints};
pub use track::{Knot, Track, TrackPoint};

use crate::atmosphere::Domain;
use crate::formats::toml_file::{self, TomlFileError};
use crate::validate::{FieldError, ensure, is_non_negative, is_positive, non_empty};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Why a mission or formation cannot be flown.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The file could not be read, or is not valid TOML for this schema.
    #[error(transparent)]
    File(#[from] TomlFileError),
    /// A formation name that is not a preset and not a file.
    #[error("unknown formation `{name}`: expected one of {known}, or a formation .toml file")]
    UnknownPreset {
        /// What was asked for.
        name: String,
        /// The preset names.
        known: String,
    },
    /// A field holds a value the schema does not allow.
    #[error("{file}: {source}")]
    Invalid {
        /// The file or preset.
        file: String,
        /// The field (with indices), its value and what it must be.
        source: FieldError,
    },
    /// A vehicle's reference leaves the atmosphere's domain.
    #[error(
        "uas {uas} ({formation}) would fly outside the wind domain: reference (n, e, h) = \
         ({n}, {e}, {h}) m at t = {t} s; domain north {north:?}, east {east:?}, height {height:?} m"
    )]
    OutsideDomain {
        /// Vehicle index.
        uas: usize,
        /// Formation name.
        formation: String,
        /// Time of the offending knot, s.
        t: f64,
        /// North, m.
        n: f64,
        /// East, m.
        e: f64,
        /// Height, m.
        h: f64,
        /// Domain north bounds, m.
        north: [f64; 2],
        /// Domain east bounds, m.
        east: [f64; 2],
        /// Domain height bounds, m.
        height: [f64; 2],
    },
}

impl MissionError {
    pub(crate) fn invalid(
        source: &str,
        field: &str,
        value: &str,
        expected: impl Into<std::borrow::Cow<'static, str>>,
    ) -> Self {
        Self::in_file(source, FieldError::new(field, value, expected))
    }

    pub(crate) fn in_file(file: &str, source: FieldError) -> Self {
        Self::Invalid {
            file: file.into(),
            source,
        }
    }
}

pub(crate) fn read_text(path: &Path) -> Result<String, MissionError> {
    Ok(toml_file::read_text(path)?)
}

pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: &str,
) -> Result<T, MissionError> {
    Ok(toml_file::parse(path, text)?)
}

/// Per-vehicle overrides in a mission file (`[[vehicles]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleOverride {
    /// The vehicle indices (0-based, formation order) this entry applies to.
    pub uas: Vec<usize>,
    /// Extra start delay for these vehicles, s (added to the staggered delay).
    #[serde(default)]
    pub delay_s: f64,
    /// Their pattern, replacing the mission's default.
    pub pattern: Option<Pattern>,
}

/// A mission: how long it lasts and what each vehicle's reference does.
///
/// Vehicle `i` flies `pattern` (or its `[[vehicles]]` override) shifted later by
/// `i * delay_step_s` plus its own `delay_s`, around its formation slot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    /// Mission length, s; t runs from 0 to this (inclusive) at the log rate. Default 400.
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Vehicle `i` is delayed by `i * delay_step_s`, s. Default 0.
    #[serde(default)]
    pub delay_step_s: f64,
    /// The pattern every vehicle flies unless overridden. Default: the paper's profile.
    #[serde(default)]
    pub pattern: Pattern,
    /// Per-vehicle overrides.
    #[serde(default)]
    pub vehicles: Vec<VehicleOverride>,
}

fn default_duration() -> f64 {
    400.0
}

impl Default for Mission {
    fn default() -> Self {
        Self::paper()
    }
}

impl Mission {
    /// The paper's mission: every vehicle on the profiling trajectory for 400 s.
    pub fn paper() -> Self {
        Self {
            duration_s: default_duration(),
            delay_step_s: 0.0,
            pattern: Pattern::default(),
            vehicles: Vec::new(),
        }
    }

    /// Reads and checks a mission file (schema in `sim-host/FLIGHT.md`, examples in
    /// `examples/missions/`).
    pub fn from_toml_file(path: &Path) -> Result<Self, MissionError> {
        let text = read_text(path)?;
        let mission: Self = parse_toml(path, &text)?;
        mission.validate(&path.display().to_string())?;
        Ok(mission)
    }

    /// Checks durations, delays and every pattern; `source` names the file in errors.
    pub fn validate(&self, source: &str) -> Result<(), MissionError> {
        let file = |e| MissionError::in_file(source, e);
        let (d, step) = (self.duration_s, self.delay_step_s);
        ensure(is_positive(d), "duration_s", d, "a duration > 0 s").map_err(file)?;
        ensure(
            is_non_negative(step),
            "delay_step_s",
            step,
            "a delay >= 0 s",
        )
        .map_err(file)?;
        self.pattern.track(source, "pattern")?;
        for (k, o) in self.vehicles.iter().enumerate() {
            let f = format!("vehicles[{k}].uas");
            non_empty(&f, &o.uas, "at least one vehicle index").map_err(file)?;
            let f = format!("vehicles[{k}].delay_s");
            ensure(is_non_negative(o.delay_s), &f, o.delay_s, "a delay >= 0 s").map_err(file)?;
            if let Some(p) = &o.pattern {
                p.track(source, &format!("vehicles[{k}].pattern"))?;
            }
        }
        Ok(())
    }

    /// The reference track of every vehicle of `formation`, checked against `bounds` when
    /// given. Errors name `source` (the mission file) for per-vehicle entries that do not
    /// match the formation.
    pub fn tracks(
        &self,
        formation: &Formation,
        bounds: Option<&Domain>,
        source: &str,
    ) -> Result<Vec<Track>, MissionError> {
        self.validate(source)?;
        let count = formation.len();
        let mut delay: Vec<f64> = (0..count).map(|i| i as f64 * self.delay_step_s).collect();
        let mut pattern: Vec<(&Pattern, String)> = vec![(&self.pattern, "pattern".into()); count];
        for (k, o) in self.vehicles.iter().enumerate() {
            for (j, &uas) in o.uas.iter().enumerate() {
                if uas >= count {
                    let field = format!("vehicles[{k}].uas[{j}]");
                    let expected = format!(
                        "a vehicle index below {count} (formation `{}` has {count} vehicles)",
                        formation.name
                    );
                    return Err(MissionError::invalid(
                        source,
                        &field,
                        &uas.to_string(),
                        expected,
                    ));
                }
                delay[uas] += o.delay_s;
                if let Some(p) = &o.pattern {
                    pattern[uas] = (p, format!("vehicles[{k}].pattern"));
                }
            }
        }
        let mut tracks = Vec::with_capacity(count);
        for uas in 0..count {
            let (p, field) = &pattern[uas];
            let track = p.track(source, field)?.delayed(delay[uas]);
            if let Some(b) = bounds {
                let [n0, e0] = formation.slots[uas];
                for k in track.knots() {
                    let (n, e) = (n0 + k.dn, e0 + k.de);
                    if !b.contains(n, e, k.h) {
                        return Err(MissionError::OutsideDomain {
                            uas,
                            formation: formation.name.clone(),
                            t: k.t,
                            n,
                            e,
                            h: k.h,
                            north: b.north,
                            east: b.east,
                            height: b.height,
                        });
                    }
                }
            }
            tracks.push(track);
        }
        Ok(tracks)
    }
}

#[cfg(test)]
mod tests;
