//! Robustness of the wind estimate to a mismatched airframe model: the simulator flies a
//! perturbed vehicle, the estimator replays it with the true airframe, the paper's, and the
//! one `sim-host identify` returns from a separate identification flight in the same wind
//! regime. Method and result: `sim-host/docs/robustness.md`.

mod check;
mod fly;
mod sensitivity;
mod table;

pub use check::{CheckRow, check_cell, check_csv, check_markdown};
pub use fly::{FlyError, IDENTIFY_MISSION, fly_one, fly_through, mission};
pub use sensitivity::{
    IdentificationError, Sensitivity, calibration_markdown, sensitivity, sensitivity_markdown,
};
pub use table::{ResultRow, read_csv, summary_markdown, write_csv};

use crate::atmosphere::Regime;
use crate::blob_choice::WeightsBlob;
use crate::dataset::AirframeFactors;
use crate::estimator_setup::estimator_params;
use crate::eval::replay::{ReplayedSample, replay, score};
use crate::flight::config::FlightConfig;
use crate::flight::mission::Mission;
use crate::flight::sensors::NoiseMode;
use crate::formats::flight_log::{FlightLog, FlightLogRow};
use crate::identify::{
    FlightRows, Identification, IdentifyError, IdentifyOptions, identify_flights,
};
use estimator_core::{AirframeParams, EstimatorParams, HostEstimator};

/// A perturbation of the simulated vehicle (the estimator is not told).
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    /// Short name, the table's row label.
    pub name: &'static str,
    /// Drag coefficients, mass, motor lag and thrust scale as factors of the paper's.
    pub drag: f64,
    pub mass: f64,
    pub motor_tau: f64,
    pub thrust: f64,
    /// Heading held from the start, deg, and the rate it turns at, deg/s.
    pub yaw_deg: f64,
    pub yaw_rate_deg_s: f64,
}

/// The table's rows: the paper's vehicle, one constant at a time, then the heading.
pub const CELLS: [Cell; 12] = [
    cell("paper airframe", 1.0, 1.0, 1.0, 1.0),
    cell("drag +30 %", 1.3, 1.0, 1.0, 1.0),
    cell("drag -30 %", 0.7, 1.0, 1.0, 1.0),
    cell("mass +10 %", 1.0, 1.1, 1.0, 1.0),
    cell("mass -10 %", 1.0, 0.9, 1.0, 1.0),
    cell("motor lag x2", 1.0, 1.0, 2.0, 1.0),
    cell("thrust +10 %", 1.0, 1.0, 1.0, 1.1),
    cell("thrust -10 %", 1.0, 1.0, 1.0, 0.9),
    yaw("yaw held 30 deg", 30.0, 0.0),
    yaw("yaw held 90 deg", 90.0, 0.0),
    yaw("yaw held 180 deg", 180.0, 0.0),
    yaw("yaw turning 6 deg/s", 0.0, 6.0),
];

const fn cell(name: &'static str, drag: f64, mass: f64, motor_tau: f64, thrust: f64) -> Cell {
    Cell {
        name,
        drag,
        mass,
        motor_tau,
        thrust,
        yaw_deg: 0.0,
        yaw_rate_deg_s: 0.0,
    }
}

const fn yaw(name: &'static str, yaw_deg: f64, yaw_rate_deg_s: f64) -> Cell {
    Cell {
        yaw_deg,
        yaw_rate_deg_s,
        ..cell(name, 1.0, 1.0, 1.0, 1.0)
    }
}

impl Cell {
    /// The flight configuration of the perturbed vehicle with `noise`.
    pub fn config(&self, noise: NoiseMode) -> FlightConfig {
        let base = FlightConfig {
            controller: crate::flight::control::ControllerParams {
                yaw_deg: self.yaw_deg,
                yaw_rate_deg_s: self.yaw_rate_deg_s,
                ..crate::flight::control::ControllerParams::PAPER
            },
            noise_mode: noise,
            ..FlightConfig::default()
        };
        AirframeFactors {
            drag: self.drag,
            mass: self.mass,
            motor_tau: self.motor_tau,
            thrust: self.thrust,
        }
        .apply(&base)
    }
}

/// The airframe whose drag inversion inverts `config`'s vehicle exactly: its mass and drag
/// coefficients divided by the thrust scale (the logged command times the scale is the
/// thrust; only ratios to the mass enter the acceleration balance).
pub fn true_estimator_airframe(config: &FlightConfig) -> AirframeParams {
    let (a, s) = (config.airframe, config.thrust_scale);
    AirframeParams {
        mass: a.mass / s,
        cd_xy: a.cd_xy / s,
        cd_z: a.cd_z / s,
        ..a
    }
}

/// Which airframe the estimator is given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// The vehicle that flew ([`true_estimator_airframe`]).
    True,
    /// The paper's.
    Paper,
    /// What `identify` returned from the identification flight.
    Identified,
}

impl Model {
    pub const ALL: [Self; 3] = [Self::True, Self::Paper, Self::Identified];

    /// The airframe the estimator is given for the vehicle `config` flies.
    pub fn airframe(self, config: &FlightConfig, identified: &Identification) -> AirframeParams {
        match self {
            Self::True => true_estimator_airframe(config),
            Self::Paper => AirframeParams::PAPER,
            Self::Identified => identified.airframe,
        }
    }

    /// The estimator's parameters with [`Model::airframe`] at the study's 10 Hz.
    pub fn params(self, config: &FlightConfig, identified: &Identification) -> EstimatorParams {
        estimator_params(
            Some(&FlightConfig {
                airframe: self.airframe(config, identified),
                ..FlightConfig::default()
            }),
            None,
        )
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::True => "true",
            Self::Paper => "paper",
            Self::Identified => "identified",
        }
    }
}

/// Width of the causal moving average of "physics smoothed", samples (2 s: a fixed choice,
/// the labels' median width, not tuned here).
pub const SMOOTHING_SAMPLES: usize = 21;

/// Why a study cell failed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Fly(#[from] FlyError),
    #[error(transparent)]
    Identify(#[from] IdentifyError),
    #[error("weights: {0}")]
    Weights(String),
    /// The self-consistency check refused a check flight.
    #[error("{0}")]
    Check(String),
}

/// Stream label of the identification flight's seed: a wind and noise realisation apart from
/// the evaluated flight's.
const IDENTIFICATION_FLIGHT: u64 = 0x1d;

/// The identification flights of `cell` for `seed` (moderate wind, typical noise; `flights`
/// of them, each its own wind and noise draw) and what `identify` makes of them together,
/// starting from the paper's airframe. The first flight is the same whatever `flights`.
pub fn identify_cell(cell: &Cell, seed: u64, flights: usize) -> Result<Identification, StudyError> {
    let logs: Vec<Vec<FlightLogRow>> = (0..flights.max(1))
        .map(|k| identification_flight(cell, seed, k))
        .collect::<Result<_, _>>()?;
    let names: Vec<String> = (1..=logs.len())
        .map(|k| match logs.len() {
            1 => "identification flight".to_string(),
            _ => format!("identification flight {k}"),
        })
        .collect();
    let rows: Vec<FlightRows> = logs
        .iter()
        .zip(&names)
        .map(|(rows, name)| FlightRows { rows, name })
        .collect();
    Ok(identify_flights(
        &rows,
        &FlightConfig::default(),
        &IdentifyOptions::default(),
    )?)
}

/// Identification flight `k` of `cell` for `seed`: flight 0 on the stream
/// `IDENTIFICATION_FLIGHT` (0x1d), each further one on a stream of its own.
pub fn identification_flight(
    cell: &Cell,
    seed: u64,
    k: usize,
) -> Result<Vec<FlightLogRow>, StudyError> {
    let stream = match k {
        0 => IDENTIFICATION_FLIGHT,
        k => crate::seed::derive(IDENTIFICATION_FLIGHT, k as u64),
    };
    fly_identification_pattern(cell, seed, stream)
}

/// The identification pattern flown by `cell`'s vehicle in moderate wind with typical noise,
/// its wind and noise drawn from `seed` on the stream `stream`.
fn fly_identification_pattern(
    cell: &Cell,
    seed: u64,
    stream: u64,
) -> Result<Vec<FlightLogRow>, StudyError> {
    let mission =
        mission(IDENTIFY_MISSION, "examples/missions/identify.toml").map_err(FlyError::from)?;
    Ok(fly_one(
        &cell.config(NoiseMode::Typical),
        &mission,
        Regime::Moderate,
        crate::seed::derive(seed, stream),
    )?)
}

/// The drag inversion alone replayed over `log` at the study's 10 Hz.
fn physics_replay(log: &FlightLog, params: &EstimatorParams) -> Vec<ReplayedSample> {
    replay(log, 0.1, || Box::new(HostEstimator::physics_only(params)))
}

/// RMSE (N, E, D) against the labels of the estimates `wind` picks from the scored samples.
fn rmse(samples: &[ReplayedSample], wind: impl Fn(usize) -> Option<[f64; 3]>) -> [f64; 3] {
    let mut acc = [0.0; 3];
    let mut n = 0usize;
    for (i, s) in samples.iter().enumerate() {
        let Some(w) = wind(i).filter(|w| w.iter().all(|x| x.is_finite())) else {
            continue;
        };
        if !s.is_scored() {
            continue;
        }
        let label = s.truth_filtered.to_array();
        for k in 0..3 {
            acc[k] += (w[k] - label[k]).powi(2);
        }
        n += 1;
    }
    acc.map(|x| (x / n.max(1) as f64).sqrt())
}

/// Every result of one cell and seed: the evaluated flight (the paper's profile, moderate
/// wind) with exact states (physics, `default.bin`) and typical noise (physics, physics
/// smoothed, `typical.bin`), each estimator with each [`Model`].
pub fn run_cell(
    cell: &Cell,
    seed: u64,
    identified: &Identification,
    extra: Option<&WeightsBlob>,
) -> Result<Vec<ResultRow>, StudyError> {
    let mut out = Vec::new();
    for noise in [NoiseMode::None, NoiseMode::Typical] {
        let config = cell.config(noise);
        let log = FlightLog {
            rows: fly_one(&config, &Mission::paper(), Regime::Moderate, seed)?,
        };
        let blob = WeightsBlob::shipped(noise);
        for model in Model::ALL {
            let params = model.params(&config, identified);
            let physics = physics_replay(&log, &params);
            let p = |i: usize| Some(physics[i].estimate.physics.to_array().map(f64::from));
            let mut row = |estimator: &str, rmse: [f64; 3]| {
                out.push(ResultRow {
                    seed,
                    cell: cell.name.into(),
                    noise: noise.to_string(),
                    estimator: estimator.into(),
                    model: model.name().into(),
                    rmse,
                });
            };
            row("physics", rmse(&physics, p));
            if noise == NoiseMode::Typical {
                let smoothed = smooth(&physics);
                row("physics smoothed", rmse(&physics, |i| smoothed[i]));
            }
            let extra = extra.filter(|_| noise == NoiseMode::None);
            for b in std::iter::once(&blob).chain(extra) {
                let (name, rmse) = network_rmse(&log, b, &params)?;
                row(&name, rmse);
            }
        }
    }
    Ok(out)
}

/// The network of `blob` replayed over `log` with `params`: its file name and RMSE against the
/// labels.
fn network_rmse(
    log: &FlightLog,
    blob: &WeightsBlob,
    params: &EstimatorParams,
) -> Result<(String, [f64; 3]), StudyError> {
    let mut net = Box::new(HostEstimator::physics_only(params));
    net.set_model(blob.blob().model(), params)
        .map_err(|e| StudyError::Weights(e.to_string()))?;
    let mut fresh = Some(net);
    let network = replay(log, 0.1, || {
        fresh
            .take()
            .unwrap_or_else(|| unreachable!("one vehicle, one estimator"))
    });
    let name = blob.name().rsplit('/').next().unwrap_or("network");
    Ok((
        name.to_string(),
        score(&network, |_| true).vs_filtered_truth.rmse.to_array(),
    ))
}

/// Causal moving average of the drag inversion over the last [`SMOOTHING_SAMPLES`] finite
/// values (restarting at a reset: the study's flights have none).
fn smooth(samples: &[ReplayedSample]) -> Vec<Option<[f64; 3]>> {
    let values: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| s.estimate.physics.to_array().map(f64::from))
        .collect();
    (0..values.len())
        .map(|i| {
            let window = &values[i.saturating_sub(SMOOTHING_SAMPLES - 1)..=i];
            let finite: Vec<&[f64; 3]> = window
                .iter()
                .filter(|w| w.iter().all(|x| x.is_finite()))
                .collect();
            (!finite.is_empty()).then(|| {
                std::array::from_fn(|k| {
                    finite.iter().map(|w| w[k]).sum::<f64>() / finite.len() as f64
                })
            })
        })
        .collect()
}

/// Header of [`identification_row`].
pub const IDENTIFICATION_HEADER: &str = "seed,cell,thrust_scale,thrust_scale_true,drag_xy_per_mass,drag_xy_per_mass_true,drag_z_per_mass,drag_z_per_mass_true,motor_tau,motor_tau_true,motor_tau_resolved,thrust_scale_sigma,drag_xy_per_mass_sigma,drag_z_per_mass_sigma";

/// The constants `identify` should return for `cell`: thrust scale `s m_paper / m`, drag per
/// unit mass `rho C_d / (2 m)` horizontally and vertically, the motor lag.
fn true_constants(cell: &Cell) -> [f64; 4] {
    let c = cell.config(NoiseMode::Typical);
    let a = c.airframe;
    let [xy, z] = crate::identify::drag_per_mass(&a);
    [
        c.thrust_scale * AirframeParams::PAPER.mass / a.mass,
        xy,
        z,
        a.motor_tau,
    ]
}

/// What `identify` returned for `cell` beside the truth it should return (`true_constants`).
pub fn identification_row(seed: u64, cell: &Cell, id: &Identification) -> String {
    let [s, xy, z, tau] = true_constants(cell);
    let r = &id.identification;
    format!(
        "{seed},{},{:.6},{s:.6},{:.6},{xy:.6},{:.6},{z:.6},{:.4},{tau:.4},{},{:.6},{:.6},{:.6}",
        cell.name,
        r.thrust_scale,
        r.drag_xy_per_mass,
        r.drag_z_per_mass,
        r.motor_tau,
        r.motor_tau_resolved,
        r.thrust_scale_sigma,
        r.drag_xy_per_mass_sigma,
        r.drag_z_per_mass_sigma
    )
}

/// The errors of `id` that the sensitivity fit reads ([`sensitivity`]), per cent of the truth.
pub fn identification_error(seed: u64, cell: &Cell, id: &Identification) -> IdentificationError {
    let [s, xy, z, _] = true_constants(cell);
    let r = &id.identification;
    IdentificationError {
        seed,
        cell: cell.name.into(),
        drag_xy_pct: 100.0 * (r.drag_xy_per_mass / xy - 1.0),
        thrust_scale_pct: 100.0 * (r.thrust_scale / s - 1.0),
        drag_z_pct: 100.0 * (r.drag_z_per_mass / z - 1.0),
        sigma_pct: [
            r.thrust_scale_sigma / s,
            r.drag_xy_per_mass_sigma / xy,
            r.drag_z_per_mass_sigma / z,
        ]
        .map(|x| 100.0 * x),
    }
}
