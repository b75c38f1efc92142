//! One swarm flight, end to end: a plan (configuration, formation, mission) flown through a
//! wind field into a flight-log CSV, with a summary of the wind the swarm met.

use crate::atmosphere::Domain;
use crate::atmosphere::WindField;
use crate::flight::config::FlightConfig;
use crate::flight::mission::{Formation, Mission, MissionError};
use crate::flight::swarm::{FlightError, FlightReport, Swarm};
use crate::formats::flight_log::{FlightLogRow, FlightLogWriter};
use crate::ned::{height_of_down, wind_of, wind_vector};
use crate::output::AtomicFile;
use estimator_core::WindNed;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Why a flight produced no log.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The mission or formation is invalid for this domain.
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// The flight itself failed.
    #[error(transparent)]
    Flight(#[from] FlightError),
    /// The output file could not be written.
    #[error("writing {path}: {source}")]
    Output {
        /// The output file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// What to fly: configuration, formation and mission.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FlightPlan {
    /// Airframe, gains, step, noise.
    pub config: FlightConfig,
    /// Where the vehicles are.
    pub formation: Formation,
    /// What their references do.
    pub mission: Mission,
    /// Where the mission came from (a file name or "paper profile"), for error messages.
    pub mission_source: String,
}

impl FlightPlan {
    /// The paper's flight for `formation`: default configuration and profiling mission.
    pub fn paper(formation: Formation) -> Self {
        Self {
            config: FlightConfig::default(),
            formation,
            mission: Mission::paper(),
            mission_source: "paper profile".into(),
        }
    }
}

/// Summary statistics of the true wind at the logged samples, (U_N, U_E, U_D) in m/s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindStats {
    /// Mean per component.
    pub mean: WindNed<f64>,
    /// Standard deviation per component.
    pub std: WindNed<f64>,
    /// Minimum per component.
    pub min: WindNed<f64>,
    /// Maximum per component.
    pub max: WindNed<f64>,
}

impl WindStats {
    /// One line per component: `U_N: mean ... std ... min ... max ... m/s`.
    pub fn lines(&self) -> Vec<String> {
        let [mean, std, min, max] = [self.mean, self.std, self.min, self.max].map(|w| w.to_array());
        ["U_N", "U_E", "U_D"]
            .iter()
            .enumerate()
            .map(|(k, name)| {
                format!(
                    "{name}: mean {:7.3} std {:6.3} min {:7.3} max {:7.3} m/s",
                    mean[k], std[k], min[k], max[k]
                )
            })
            .collect()
    }
}

/// What a finished flight reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FlightSummary {
    /// Rows written.
    pub rows: usize,
    /// Vehicles flown.
    pub vehicles: usize,
    /// The true wind the swarm met.
    pub wind: WindStats,
    /// Largest horizontal distance from the reference over the flight (as logged), m.
    pub max_horizontal_error_m: f64,
    /// Largest height distance from the reference over the flight (as logged), m.
    pub max_height_error_m: f64,
    /// Domain exits and lateral-limit statistics.
    pub report: FlightReport,
    /// Lowest height of any vehicle over the flight (as logged), m.
    pub min_height_m: f64,
    /// Every logged wind sample, when asked for (for the dataset histogram).
    #[serde(skip)]
    pub wind_samples: Vec<WindNed<f32>>,
}

impl FlightSummary {
    /// What a user must know about the flight, one line each, worded the same by every command.
    pub fn warnings(&self) -> Vec<String> {
        self.report
            .domain_exits
            .iter()
            .map(|x| {
                format!(
                    "warning: uas {} was blown off station out of the wind domain at t = {} s, \
                     (n, e, h) = ({:.1}, {:.1}, {:.1}) m",
                    x.uas, x.t, x.n, x.e, x.h
                )
            })
            .collect()
    }
}

#[derive(Default)]
struct Accumulator {
    n: usize,
    sum: Vector3<f64>,
    sum2: Vector3<f64>,
    min: Vector3<f64>,
    max: Vector3<f64>,
    err_xy: f64,
    err_h: f64,
    min_h: f64,
    keep: bool,
    samples: Vec<WindNed<f32>>,
}

impl Accumulator {
    fn add(&mut self, r: &FlightLogRow) {
        let w = wind_vector(r.wind);
        if self.n == 0 {
            self.min = w;
            self.max = w;
            self.min_h = f64::MAX;
        }
        self.min_h = self.min_h.min(height_of_down(r.pos.z));
        self.n += 1;
        self.sum += w;
        self.sum2 += w.component_mul(&w);
        self.min = self.min.zip_map(&w, f64::min);
        self.max = self.max.zip_map(&w, f64::max);
        let err = r.pos - r.pos_ref;
        self.err_xy = self.err_xy.max((err.x * err.x + err.y * err.y).sqrt());
        self.err_h = self.err_h.max(err.z.abs());
        if self.keep {
            self.samples
                .push(WindNed::from_array(r.wind.to_array().map(|x| x as f32)));
        }
    }

    fn stats(&self) -> WindStats {
        let n = self.n.max(1) as f64;
        let mean = self.sum / n;
        let variance = self.sum2 / n - mean.component_mul(&mean);
        WindStats {
            mean: wind_of(mean),
            std: wind_of(variance.map(|v| v.max(0.0).sqrt())),
            min: wind_of(self.min),
            max: wind_of(self.max),
        }
    }
}

/// Flies `plan` through `wind` and writes the log to `out` (atomically: nothing appears
/// unless the whole flight succeeded). `bounds` is the wind field's domain, checked for the
/// mission before the flight and for every vehicle at every log instant. `seed` seeds the
/// sensor noise. With `keep_wind_samples`, the summary holds every logged wind sample.
pub fn fly_to_csv<W: WindField + ?Sized>(
    plan: &FlightPlan,
    wind: &W,
    bounds: Option<&Domain>,
    seed: u64,
    out: &Path,
    keep_wind_samples: bool,
) -> Result<FlightSummary, RunError> {
    let tracks = plan
        .mission
        .tracks(&plan.formation, bounds, &plan.mission_source)?;
    let mut swarm = Swarm::new(&plan.config, &plan.formation, tracks, seed)?;
    let io = |source| RunError::Output {
        path: out.display().to_string(),
        source,
    };
    let file = AtomicFile::create(out).map_err(io)?;
    let mut writer = FlightLogWriter::new(file).map_err(io)?;
    let mut acc = Accumulator {
        keep: keep_wind_samples,
        ..Accumulator::default()
    };
    let report = swarm
        .fly(wind, plan.mission.duration_s, bounds, |rows| {
            rows.iter().for_each(|r| acc.add(r));
            writer.write_rows(rows)
        })
        .map_err(|e| match e {
            FlightError::Sink(source) => io(source),
            e => e.into(),
        })?;
    writer.finish().map_err(io)?.commit().map_err(io)?;
    Ok(FlightSummary {
        rows: acc.n,
        vehicles: plan.formation.len(),
        wind: acc.stats(),
        max_horizontal_error_m: acc.err_xy,
        max_height_error_m: acc.err_h,
        min_height_m: acc.min_h,
        report,
        wind_samples: acc.samples,
    })
}
