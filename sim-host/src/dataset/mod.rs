//! Training and test datasets (paper Section 5.2): many wind realizations across regimes, each
//! flown by the same swarm, one flight log per realization, a manifest of the drawn wind
//! parameters and seeds, and the histogram of U_N, U_E, U_D over the set (paper Figure 4).
//!
//! Realization `r` of a set seeded `seed` uses seed `seed + r` and regime `regimes[r % n]`,
//! so it is exactly the flight `sim-host fly --seed <seed + r> --regime <regime>` gives.
//! Realizations run in parallel (rayon); each depends only on its own seed, so the files are
//! the same bytes whatever the thread count.

mod histogram;
pub mod randomise;

pub use histogram::write_wind_histogram;
pub use randomise::{AirframeFactors, AirframeRanges};

use crate::atmosphere::Domain;
use crate::atmosphere::{Atmosphere, Regime, WindConfig, WindField, WindNed};
use crate::flight::{FlightPlan, RunError, WindStats, fly_to_csv};
use crate::formats::flight_log::COLUMNS;
use crate::formats::manifest::{FORMAT, ManifestError, VERSION};
pub use crate::formats::manifest::{FlightEntry, MANIFEST, Manifest};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Display;
use std::path::PathBuf;

/// The wind of one realization and what to record about it.
pub struct Realization<F, P> {
    /// The field the swarm flies through.
    pub field: F,
    /// The drawn parameters, recorded in the manifest.
    pub params: P,
    /// The field's domain, if it has one.
    pub bounds: Option<Domain>,
}

/// Makes the wind field of a realization from its regime and seed.
pub trait RealizationSource: Sync {
    /// The wind regime type (e.g. low / moderate / high).
    type Regime: Copy + Send + Sync + Display;
    /// The wind field.
    type Field: WindField;
    /// The drawn parameters, as they go into the manifest.
    type Params: Serialize + Send;
    /// Draws and builds the realization; the error message says what failed.
    fn realize(
        &self,
        regime: Self::Regime,
        seed: u64,
    ) -> Result<Realization<Self::Field, Self::Params>, String>;
}

/// The synthetic atmosphere: each realization draws its [`WindConfig`] from the regime and
/// seed ([`WindConfig::draw`]) and synthesises it; the drawn configuration goes into the manifest.
pub struct AtmosphereSource;

impl RealizationSource for AtmosphereSource {
    type Regime = Regime;
    type Field = Atmosphere;
    type Params = WindConfig;

    fn realize(
        &self,
        regime: Regime,
        seed: u64,
    ) -> Result<Realization<Atmosphere, WindConfig>, String> {
        let params = WindConfig::draw(regime, seed);
        let field = Atmosphere::new(&params).map_err(|e| e.to_string())?;
        let bounds = Some(*field.domain());
        Ok(Realization {
            field,
            params,
            bounds,
        })
    }
}

/// Why a dataset was not written.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// The request itself is unusable.
    #[error("{0}")]
    Spec(String),
    /// A file or directory could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Building a realization's wind failed.
    #[error("realization {index} (seed {seed}, regime {regime}): {message}")]
    Realization {
        /// Realization index.
        index: usize,
        /// Its seed.
        seed: u64,
        /// Its regime.
        regime: String,
        /// What failed.
        message: String,
    },
    /// Flying a realization failed.
    #[error("realization {index} (seed {seed}): {source}")]
    Flight {
        /// Realization index.
        index: usize,
        /// Its seed.
        seed: u64,
        /// The flight error.
        source: Box<RunError>,
    },
    /// The manifest could not be written.
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    /// The histogram could not be drawn.
    #[error("drawing {path}: {message}")]
    Figure {
        /// The figure file.
        path: String,
        /// What failed.
        message: String,
    },
}

/// What to generate.
pub struct DatasetSpec<R> {
    /// Regimes, used round-robin over realizations.
    pub regimes: Vec<R>,
    /// Number of realizations (the paper: 75).
    pub realizations: usize,
    /// Base seed; realization r uses `seed + r`.
    pub seed: u64,
    /// What every realization flies.
    pub plan: FlightPlan,
    /// Each realization's vehicle drawn from these ranges (domain randomisation), or the
    /// plan's for all.
    pub randomise: Option<AirframeRanges>,
    /// Output directory (created if missing).
    pub out_dir: PathBuf,
}

/// Name of the histogram figure in the output directory.
pub const HISTOGRAM: &str = "wind_histogram.png";

/// Flies every realization (in parallel), writes the logs, the histogram and, last, the
/// manifest. `progress` is called once per finished realization.
pub fn generate<S: RealizationSource>(
    spec: DatasetSpec<S::Regime>,
    source: &S,
    progress: &(dyn Fn() + Sync),
) -> Result<Manifest<S::Params>, DatasetError> {
    if spec.regimes.is_empty() {
        return Err(DatasetError::Spec("no wind regimes given".into()));
    }
    if spec.realizations == 0 {
        return Err(DatasetError::Spec(
            "--realizations must be at least 1".into(),
        ));
    }
    let dir = &spec.out_dir;
    std::fs::create_dir_all(dir).map_err(|source| DatasetError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let digits = spec.realizations.saturating_sub(1).to_string().len().max(3);
    let plan = &spec.plan;

    let flights: Vec<FlightEntry<S::Params>> = (0..spec.realizations)
        .into_par_iter()
        .map(|index| {
            let seed = spec.seed.wrapping_add(index as u64);
            let regime = spec.regimes[index % spec.regimes.len()];
            let r = source
                .realize(regime, seed)
                .map_err(|message| DatasetError::Realization {
                    index,
                    seed,
                    regime: regime.to_string(),
                    message,
                })?;
            let file = format!("flight_{index:0digits$}.csv");
            let airframe = spec.randomise.map(|r| r.draw(seed));
            let flown = airframe.map(|a| FlightPlan {
                config: a.apply(&plan.config),
                ..plan.clone()
            });
            let summary = fly_to_csv(
                flown.as_ref().unwrap_or(plan),
                &r.field,
                r.bounds.as_ref(),
                seed,
                &dir.join(&file),
                true,
            )
            .map_err(|e| DatasetError::Flight {
                index,
                seed,
                source: Box::new(e),
            })?;
            progress();
            Ok(FlightEntry {
                index,
                file,
                seed,
                regime: regime.to_string(),
                wind_params: r.params,
                airframe,
                summary,
            })
        })
        .collect::<Result<_, DatasetError>>()?;

    let mut samples =
        Vec::with_capacity(flights.iter().map(|f| f.summary.wind_samples.len()).sum());
    for f in &flights {
        samples.extend_from_slice(&f.summary.wind_samples);
    }
    let histogram = dir.join(HISTOGRAM);
    let title = format!(
        "Wind at the UAS over {} realizations ({} samples)",
        flights.len(),
        samples.len()
    );
    write_wind_histogram(&histogram, &samples, &title).map_err(|message| DatasetError::Figure {
        path: histogram.display().to_string(),
        message,
    })?;

    let manifest = Manifest {
        format: FORMAT.into(),
        version: VERSION,
        seed: spec.seed,
        seed_rule: "realization r: seed + r, regime regimes[r % len(regimes)]".into(),
        regimes: spec.regimes.iter().map(ToString::to_string).collect(),
        plan: spec.plan.clone(),
        columns: COLUMNS.map(String::from).to_vec(),
        wind: overall(&flights),
        flights,
        histogram: HISTOGRAM.into(),
    };
    manifest.write(&dir.join(MANIFEST))?;
    Ok(manifest)
}

/// Wind statistics over all flights, combining their means and variances.
fn overall<P>(flights: &[FlightEntry<P>]) -> WindStats {
    let n: f64 = flights.iter().map(|f| f.summary.rows as f64).sum();
    let (mut mean, mut std) = ([0.0; 3], [0.0; 3]);
    let (mut min, mut max) = ([f64::MAX; 3], [f64::MIN; 3]);
    for i in 0..3 {
        let c = |w: WindNed<f64>| w.to_array()[i];
        let m = flights
            .iter()
            .map(|f| f.summary.rows as f64 * c(f.summary.wind.mean))
            .sum::<f64>()
            / n;
        let second = flights
            .iter()
            .map(|f| {
                let w = &f.summary.wind;
                f.summary.rows as f64 * (c(w.std).powi(2) + c(w.mean).powi(2))
            })
            .sum::<f64>()
            / n;
        mean[i] = m;
        std[i] = (second - m * m).max(0.0).sqrt();
        for f in flights {
            min[i] = min[i].min(c(f.summary.wind.min));
            max[i] = max[i].max(c(f.summary.wind.max));
        }
    }
    WindStats {
        mean: WindNed::from_array(mean),
        std: WindNed::from_array(std),
        min: WindNed::from_array(min),
        max: WindNed::from_array(max),
    }
}
