//! One case from flight to reconstruction, the path `windswarm run` and `pinn study` share: the
//! swarm flown through the atmosphere into `flight.csv`, the log replayed through the
//! estimator as the flight computer would have run it, the estimates reconstructed and scored
//! against the truth over the scored area, and Figures 11-13.
//!
//! Each stage is its own call (as a simulation pipeline's `step`), so a caller can report or
//! add to one before the next: the main job writes `estimates.csv` after [`CaseRun::estimate`].

use std::path::{Path, PathBuf};
use std::time::Instant;

use sim_host::atmosphere::{Atmosphere, Domain};
use sim_host::blob_choice::WeightsBlob;
use sim_host::eval::replay::ReplayedSample;
use sim_host::flight::{FlightPlan, FlightSummary, fly_to_csv};
use sim_host::formats::flight_log::FlightLog;
use sim_host::formats::mast::{MastParams, sample_mast};

use crate::calibration::{MastCalibration, beside_mast_file};
use crate::data::{Observation, ObservationSource, estimate_log};
use crate::figures::{FigureCuts, write_figures};
use crate::reconstruct::{
    ReconstructConfig, ReconstructInput, ReconstructOptions, ReconstructOutput, Reconstruction,
    reconstruct_on,
};

/// The flight log's file name in a case's folder (recon.nc names it so, relative, so the same
/// case gives the same bytes wherever its folder is).
pub const FLIGHT_LOG: &str = "flight.csv";

/// One case: the truth, where the swarm flies and is scored, what it flies, and where its
/// observations come from.
pub struct CaseRun<'a> {
    /// The truth atmosphere.
    pub atmo: &'a Atmosphere,
    /// The part of the domain the mission must stay in and the scores cover.
    pub area: Domain,
    /// The flight: formation, mission and vehicle (its airframe and log rate are the
    /// estimator's).
    pub plan: &'a FlightPlan,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// The case's folder: `flight.csv`, `recon.nc` (+ its JSON and loss curve), the figures.
    pub dir: &'a Path,
    /// Where the observations come from.
    pub observations: ObservationSource,
    /// The estimator's blob for `core` observations (the drag inversion alone without).
    pub weights: Option<&'a WeightsBlob>,
    /// A mast beside which the vehicles calibrate: its record of the truth is written to
    /// `mast.csv` with the flight, and the interpolation conditions on it where the vehicles
    /// flew beside it ([`crate::calibration`]).
    pub mast: Option<MastParams>,
}

/// The mast record's file name in a case's folder.
pub const MAST_RECORD: &str = "mast.csv";

/// What the estimator made of the log.
pub struct Estimates {
    /// Every replayed sample (empty for `truth` observations).
    pub samples: Vec<ReplayedSample>,
    /// The observations the reconstruction reads.
    pub observations: Vec<Observation>,
    /// Wall time of the replay, s.
    pub seconds: f64,
    /// The mast's reference observations and each vehicle's comparison with it.
    pub calibration: Option<MastCalibration>,
}

impl CaseRun<'_> {
    /// The flight log's path.
    pub fn flight_log(&self) -> PathBuf {
        self.dir.join(FLIGHT_LOG)
    }

    /// Flies the plan into `flight.csv` (and the mast's record into `mast.csv`); the mission
    /// is checked against the scored area, the flight against the whole domain.
    pub fn fly(&self) -> anyhow::Result<FlightSummary> {
        let p = self.plan;
        p.mission
            .tracks(&p.formation, Some(&self.area), &p.mission_source)?;
        if let Some(m) = &self.mast {
            sample_mast(self.atmo, m, p.mission.duration_s, self.seed)
                .write(&self.dir.join(MAST_RECORD))?;
        }
        Ok(fly_to_csv(
            p,
            self.atmo,
            Some(self.atmo.domain()),
            self.seed,
            &self.flight_log(),
            false,
        )?)
    }

    /// Replays `flight.csv` through the estimator with the plan's airframe at its log rate (or
    /// reads the logged true wind for `truth` observations).
    pub fn estimate(&self) -> anyhow::Result<Estimates> {
        let started = Instant::now();
        let log = FlightLog::read(&self.flight_log())?;
        let config = &self.plan.config;
        let period = 1.0 / config.integration.log_rate_hz;
        let (samples, observations) =
            estimate_log(&log, period, self.observations, self.weights, Some(config))?;
        let calibration = match self.mast {
            Some(_) => Some(beside_mast_file(
                &observations,
                &self.dir.join(MAST_RECORD),
            )?),
            None => None,
        };
        Ok(Estimates {
            samples,
            observations,
            seconds: started.elapsed().as_secs_f64(),
            calibration,
        })
    }

    /// Reconstructs from `estimates` with `config` into `output` (recon.nc and its JSON),
    /// scored against the atmosphere over the area; `truth` says in the report what the truth
    /// is, `started` is when the caller's run began.
    pub fn reconstruct(
        &self,
        estimates: &Estimates,
        config: &ReconstructConfig,
        output: ReconstructOutput,
        truth: &str,
        started: Instant,
    ) -> anyhow::Result<Reconstruction> {
        let c = self.atmo.config();
        let o = ReconstructOptions {
            // Read for the labels only: the observations and the atmosphere are passed in.
            input: ReconstructInput {
                flight_log: PathBuf::from(FLIGHT_LOG),
                observations: self.observations,
                weights: self.weights.cloned(),
                vehicle: Some(self.plan.config),
                truth: None,
                regime: c.regime.unwrap_or(sim_host::atmosphere::Regime::Moderate),
                seed: c.turbulence.seed,
                mast: None,
            },
            config: config.clone(),
            output,
        };
        reconstruct_on(
            &o,
            &estimates.observations,
            estimates.calibration.as_ref(),
            self.atmo,
            &self.area,
            truth,
            started,
        )
    }

    /// Draws Figures 11-13 of `recon` into the case's folder (cut at 700 m or the top of the
    /// observations); returns the file names.
    pub fn figures(
        &self,
        recon: &Reconstruction,
        estimates: &Estimates,
    ) -> anyhow::Result<Vec<String>> {
        let top = estimates
            .observations
            .iter()
            .map(|o| o.height)
            .reduce(f64::max);
        let cuts = FigureCuts::paper(&recon.scaling.window, top);
        write_figures(self.dir, self.atmo, recon, cuts)
    }
}
