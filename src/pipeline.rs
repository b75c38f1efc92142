//! The end-to-end job: atmosphere -> swarm flight -> onboard wind estimates -> PINN
//! reconstruction -> scores, figures and the summary table.
//!
//! Every stage writes its files into one output folder, in the formats of DESIGN.md, so each can
//! be inspected or rerun on its own (`sim-host`, `pinn reconstruct`): `truth.nc`, `flight.csv`,
//! `estimates.csv`, `recon.nc` (+ `recon.json`, `recon.loss.csv`, `recon.loss.png`), the
//! figures, and `metrics.json` last. Every file is written under a temporary name and renamed
//! when complete, so an interrupted run leaves no half-written file under a final name; the
//! temporaries an interrupt leaves behind are removed when the next run starts.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use pinn::case_run::CaseRun;
use pinn::data::ObservationSource;
use pinn::reconstruct::ReconstructOutput;
use pinn::reconstruct::ReconstructReport;
use serde::Serialize;
use sim_host::atmosphere::{Atmosphere, WindConfig, describe};
use sim_host::eval::replay::{ReplayScore, score};
use sim_host::flight::options::FlightOptions;
use sim_host::formats::estimates::{self, EstimateRow};
use sim_host::formats::reference::{
    LocalEstimationReference, ReconstructionReference, paper_local_estimation, paper_reconstruction,
};
use sim_host::output::write_atomic;

use crate::figures;
use crate::reconstruction::PinnStageOptions;
use crate::summary::print_summary;
use sim_host::blob_choice::{WeightsBlob, WeightsChoice};
use sim_host::protocol::SeedSets;

/// What to run. Defaults are the README's main job.
#[derive(Clone, Debug)]
pub struct PipelineConfig {
    /// The flight: wind regime or file, seed, formation, mission, configuration, noise and
    /// truth export (the options every flying command shares).
    pub flight: FlightOptions,
    /// Estimator weights: the shipped blob of the noise mode, a file, or physics alone.
    pub weights: WeightsChoice,
    /// The reconstruction stage's size and physics.
    pub pinn: PinnStageOptions,
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        Self {
            flight: FlightOptions::default(),
            weights: WeightsChoice::default(),
            pinn: PinnStageOptions::default(),
            out_dir: PathBuf::from("out"),
        }
    }
}

/// Wall time of each stage, s.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StageTimes {
    /// Atmosphere synthesis.
    pub atmosphere_s: f64,
    /// truth.nc export.
    pub truth_export_s: f64,
    /// Swarm flight to flight.csv.
    pub flight_s: f64,
    /// Replay through the estimator core to estimates.csv.
    pub estimation_s: f64,
    /// PINN training, scoring and recon.nc.
    pub reconstruction_s: f64,
    /// Figures.
    pub figures_s: f64,
    /// The whole job.
    pub total_s: f64,
}

/// The reconstruction's scores beside the paper's.
#[derive(Debug, Serialize)]
pub struct ReconstructionSummary {
    /// pinn's report: scores (a), (b), (c) of the PINN and both baselines, training facts.
    #[serde(flatten)]
    pub report: ReconstructReport,
    /// The paper's Table 1 cell for this swarm size (moderate wind), if it has one.
    pub paper_table1: Option<ReconstructionReference>,
    /// Which of our scores the paper's cell compares to.
    pub paper_compares_to: &'static str,
}

/// What the job produced; written as `metrics.json`.
#[derive(Debug, Serialize)]
pub struct PipelineReport {
    /// The atmosphere's parameters.
    pub wind: WindConfig,
    /// Where the run's seed stands in `seeds.toml` (a tuning seed's scores are no test result).
    pub seed_standing: Option<String>,
    /// Formation name.
    pub formation: String,
    /// Vehicles flown.
    pub vehicles: usize,
    /// Sensor noise mode.
    pub noise: String,
    /// Which estimator produced the winds.
    pub estimator: String,
    /// The weight blob used, if any: its name (a path as given, or the shipped blob's
    /// repository path) and identity.
    pub weights: Option<String>,
    /// Local estimates scored over every fresh sample of every vehicle (the estimator's answer
    /// and the drag inversion of the same frames, against the raw truth and the labels).
    pub score: ReplayScore,
    /// The paper's Bi-LSTM scores for this regime, against filtered labels (absent for a
    /// wind read from a file, which has no regime).
    pub paper_bilstm: Option<LocalEstimationReference>,
    /// The reconstruction's scores.
    pub reconstruction: ReconstructionSummary,
    /// Wall time per stage.
    pub stages: StageTimes,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
}

/// The estimator chosen for the run, checked before anything is flown.
struct Estimator {
    blob: Option<WeightsBlob>,
}

impl Estimator {
    fn load(choice: &WeightsChoice, flight: &FlightOptions) -> anyhow::Result<Self> {
        let noise = flight.plan.plan()?.config.noise_mode;
        Ok(Self {
            blob: choice.resolve(noise)?,
        })
    }

    /// What answers, in words.
    fn describe(&self) -> String {
        match &self.blob {
            None => "drag inversion (physics, no network)".into(),
            Some(w) => {
                let arch = w.blob().header().arch;
                format!(
                    "Bi-LSTM {} (h = {}, {} layers) with drag-inversion fallback",
                    w.label(),
                    arch.hidden,
                    arch.layers
                )
            }
        }
    }
}

/// Removes the temporaries (`*.partial`) an interrupted run left in `dir`.
fn remove_partials(dir: &Path) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let p = entry?.path();
        if p.extension().is_some_and(|e| e == "partial") {
            std::fs::remove_file(&p)
                .with_context(|| format!("cannot remove stale {}", p.display()))?;
        }
    }
    Ok(())
}

/// Prints a stage's closing line with its wall time; returns the time.
fn stage_done(started: Instant, what: &str) -> f64 {
    let s = started.elapsed().as_secs_f64();
    println!("[{s:>6.1} s] {what}");
    s
}

/// Runs the whole job, printing one line per stage, and returns the report (also in
/// `metrics.json`).
pub fn run(cfg: &PipelineConfig) -> anyhow::Result<PipelineReport> {
    let job = Instant::now();
    // Check the blob before anything is written or flown.
    let estimator = Estimator::load(&cfg.weights, &cfg.flight)?;
    std::fs::create_dir_all(&cfg.out_dir)
        .with_context(|| format!("cannot create output folder {}", cfg.out_dir.display()))?;
    remove_partials(&cfg.out_dir)?;
    let path = |name: &str| cfg.out_dir.join(name);
    let options = &cfg.flight;
    let plan = options.plan.plan()?;
    let seed = options.seed();
    let mut stages = StageTimes::default();

    // 1. Atmosphere and its truth file.
    let started = Instant::now();
    let wind = options.wind()?;
    let atmo = Atmosphere::new(&wind)?;
    print!("{}", describe(&atmo, Some(started.elapsed().as_secs_f64())));
    stages.atmosphere_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let truth = path("truth.nc");
    let export = options.truth_export(plan.mission.duration_s);
    atmo.write_truth_netcdf(&truth, &export)?;
    stages.truth_export_s = stage_done(
        started,
        &format!(
            "truth: wrote {} (every {} s, stride {})",
            truth.display(),
            export.t_step,
            export.stride
        ),
    );

    // 2-5: the case, flown, estimated, reconstructed and drawn by the runner `pinn study`
    // uses, over the whole domain.
    let run = CaseRun {
        atmo: &atmo,
        area: *atmo.domain(),
        plan: &plan,
        seed,
        dir: &cfg.out_dir,
        observations: ObservationSource::Core,
        weights: estimator.blob.as_ref(),
        mast: None,
    };

    // 2. Flight.
    let started = Instant::now();
    let summary = run.fly()?;
    stages.flight_s = stage_done(
        started,
        &format!(
            "flight: {} x {} ({}, noise {}) for {} s: {} rows to {}; max horizontal tracking error {:.2} m",
            summary.vehicles,
            plan.formation.name,
            plan.mission_source,
            plan.config.noise_mode,
            plan.mission.duration_s,
            summary.rows,
            run.flight_log().display(),
            summary.max_horizontal_error_m
        ),
    );
    for w in summary.warnings() {
        println!("{w}");
    }

    // 3. Onboard estimation, replayed from the log file as firmware would see it, with the
    // airframe that flew at the rate it was logged.
    let started = Instant::now();
    let est = run.estimate()?;
    let estimator_name = estimator.describe();
    let estimates = path("estimates.csv");
    estimates::write_file(
        &estimates,
        est.samples
            .iter()
            .map(|s| EstimateRow::from_estimate(s.t, s.uas, &s.estimate)),
    )?;
    let score = score(&est.samples, |_| true);
    stages.estimation_s = stage_done(
        started,
        &format!(
            "estimation: {estimator_name}: {} samples to {}",
            est.samples.len(),
            estimates.display()
        ),
    );

    // 4. Reconstruction on the truth's grid.
    let started = Instant::now();
    let recon_nc = path("recon.nc");
    let output = ReconstructOutput {
        out: recon_nc.clone(),
        stride: export.stride,
        t_step: export.t_step,
        progress: !cfg.pinn.quiet,
    };
    let truth = "the flight's atmosphere (in memory, exact)";
    let recon = run.reconstruct(&est, &cfg.pinn.config(), output, truth, started)?;
    stages.reconstruction_s = stage_done(
        started,
        &format!(
            "reconstruction: {} on {} observations (PINN {} steps, {:.1} s training; OI {}): {} holds the {}",
            cfg.pinn
                .methods
                .iter()
                .map(|m| m.to_string())
                .collect::<Vec<_>>()
                .join(" and "),
            recon.report.n_observations,
            recon.history.len(),
            recon.report.train_s,
            recon
                .report
                .oi
                .as_ref()
                .map_or("not run".into(), |o| format!("{:.1} s fit", o.fit_s)),
            recon_nc.display(),
            recon.label()
        ),
    );

    // 5. Figures: the runner's Figures 11-13, then one vehicle's estimates.
    let started = Instant::now();
    let network = estimator.blob.is_some();
    let mut figure_files = run.figures(&recon, &est)?;
    figure_files.extend(figures::estimate_series(
        &cfg.out_dir,
        &est.samples,
        network,
    )?);
    stages.figures_s = stage_done(
        started,
        &format!(
            "figures: {} PNGs in {}",
            figure_files.len() + 1,
            cfg.out_dir.display()
        ),
    );

    let mut files: Vec<String> = [
        "truth.nc",
        "flight.csv",
        "estimates.csv",
        "recon.nc",
        "recon.json",
        "recon.loss.csv",
        "recon.loss.png",
    ]
    .map(String::from)
    .to_vec();
    files.extend(figure_files);
    files.push("metrics.json".into());
    stages.total_s = job.elapsed().as_secs_f64();
    let seed_standing = wind
        .seed
        .map(|s| SeedSets::shipped().standing(s).to_string());
    let report = PipelineReport {
        wind,
        seed_standing,
        formation: plan.formation.name.clone(),
        vehicles: summary.vehicles,
        noise: plan.config.noise_mode.to_string(),
        estimator: estimator_name,
        weights: estimator.blob.as_ref().map(WeightsBlob::label),
        score,
        paper_bilstm: wind_regime_reference(&atmo),
        reconstruction: ReconstructionSummary {
            report: recon.report,
            paper_table1: paper_reconstruction(summary.vehicles),
            paper_compares_to: "c_mean_truth",
        },
        stages,
        files,
    };
    let json = serde_json::to_string_pretty(&report)?;
    write_atomic(&path("metrics.json"), json.as_bytes()).context("cannot write metrics.json")?;
    print_summary(&report);
    println!("wrote {}", path("metrics.json").display());
    Ok(report)
}

/// The paper's local-estimation reference for the atmosphere's regime (none for a wind file).
fn wind_regime_reference(atmo: &Atmosphere) -> Option<LocalEstimationReference> {
    atmo.config().regime.map(paper_local_estimation)
}
