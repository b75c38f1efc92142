//! The dataset's `manifest.json`: what was flown, with which seeds and wind parameters, and
//! where each flight log is, as one typed struct written and read back by serde.

use crate::flight::{FlightPlan, FlightSummary, WindStats};
use crate::output::write_atomic;
use crate::validate::{FieldError, ensure};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The value of [`Manifest::format`].
pub const FORMAT: &str = "windswarm-dataset";
/// The manifest schema version this code writes and reads.
pub const VERSION: u32 = 1;
/// Name of the manifest file in a dataset directory.
pub const MANIFEST: &str = "manifest.json";

/// Why a manifest was not written or read.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not JSON of this schema (the message names the key, line and column).
    #[error("{path}: not a dataset manifest: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// Another format or version.
    #[error("{path}: {source}")]
    Invalid {
        /// The file.
        path: String,
        /// The field, its value and what this reader expects.
        source: FieldError,
    },
}

/// One realization in the manifest.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FlightEntry<P> {
    /// Realization index.
    pub index: usize,
    /// Flight-log file, relative to the manifest.
    pub file: String,
    /// Its seed (wind draw, turbulence and sensor noise all derive from it).
    pub seed: u64,
    /// Its regime.
    pub regime: String,
    /// The drawn wind parameters.
    pub wind_params: P,
    /// The vehicle flown as factors of the plan's airframe, when the dataset randomised it
    /// (`sim-host dataset --randomise-airframe`); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub airframe: Option<crate::dataset::randomise::AirframeFactors>,
    /// Rows, vehicles, wind statistics, tracking errors.
    pub summary: FlightSummary,
}

/// The dataset's `manifest.json`; `P` is the drawn wind parameters' type
/// (`atmosphere::WindConfig` for the synthetic atmosphere).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest<P> {
    /// Always [`FORMAT`].
    pub format: String,
    /// Manifest schema version, [`VERSION`].
    pub version: u32,
    /// Base seed.
    pub seed: u64,
    /// How realization seeds and regimes are assigned.
    pub seed_rule: String,
    /// Regime names in round-robin order.
    pub regimes: Vec<String>,
    /// What every realization flew.
    pub plan: FlightPlan,
    /// Flight-log columns.
    pub columns: Vec<String>,
    /// The realizations.
    pub flights: Vec<FlightEntry<P>>,
    /// Wind statistics over the whole set.
    pub wind: WindStats,
    /// Histogram figure, relative to the manifest.
    pub histogram: String,
}

impl<P: Serialize> Manifest<P> {
    /// Writes the manifest as pretty JSON, atomically.
    pub fn write(&self, path: &Path) -> Result<(), ManifestError> {
        let io = |source| ManifestError::Io {
            path: path.display().to_string(),
            source,
        };
        let json = serde_json::to_vec_pretty(self).map_err(|e| io(std::io::Error::other(e)))?;
        write_atomic(path, &json).map_err(io)
    }
}

impl<P: DeserializeOwned> Manifest<P> {
    /// Reads and checks a manifest file.
    pub fn read(path: &Path) -> Result<Self, ManifestError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ManifestError::Io {
            path: p.clone(),
            source,
        })?;
        Self::parse(&text, &p)
    }

    /// Parses and checks manifest JSON; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Self, ManifestError> {
        let m: Self = serde_json::from_str(text).map_err(|e| ManifestError::Parse {
            path: source.to_string(),
            message: e.to_string(),
        })?;
        let invalid = |e| ManifestError::Invalid {
            path: source.to_string(),
            source: e,
        };
        ensure(m.format == FORMAT, "format", &m.format, FORMAT).map_err(invalid)?;
        ensure(m.version == VERSION, "version", m.version, "version 1").map_err(invalid)?;
        Ok(m)
    }
}

impl<P> Manifest<P> {
    /// The flight-log files, resolved against the manifest's own path.
    pub fn flight_files(&self, manifest_path: &Path) -> Vec<PathBuf> {
        let dir = manifest_path.parent().unwrap_or(Path::new("."));
        self.flights.iter().map(|f| dir.join(&f.file)).collect()
    }
}
