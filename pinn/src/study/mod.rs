//! The swarm-size study (`pinn study`): a deterministic list of independent cases (box x
//! mission x formation size x seed), each flown, estimated and reconstructed into
//! `<out>/<case>/result.json`; a shard runs one slice of the list, completed cases are skipped,
//! and the summary joins any set of case directories.

pub mod case;
pub mod summary;
pub mod turbulence;

use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

use anyhow::Context;
use serde::{Deserialize, Serialize};
use sim_host::atmosphere::{Atmosphere, Regime};
use sim_host::flight::sensors::NoiseMode;
use sim_host::output::write_atomic;

use crate::case_run::CaseRun;
use crate::data::ObservationSource;
use crate::reconstruct::{ReconstructConfig, ReconstructOutput};
use crate::scores::Metrics;
use case::{BoxKind, CaseFlight, MissionKind, preset_of_size, repeat_period_s};
use sim_host::blob_choice::WeightsBlob;
use sim_host::flight::config::FlightConfig;

/// One case of a study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Index in the study's list.
    pub index: usize,
    /// The truth's box.
    pub box_kind: BoxKind,
    /// The mission.
    pub mission: MissionKind,
    /// Vehicles.
    pub vehicles: usize,
    /// Their formation preset.
    pub formation: String,
    /// Seed of the truth and the sensor noise.
    pub seed: u64,
}

impl Case {
    /// The case's directory name, e.g. `paper-profile-cross5-s1`.
    pub fn name(&self) -> String {
        format!(
            "{}-{}-{}-s{}",
            self.box_kind.name(),
            self.mission.name(),
            self.formation,
            self.seed
        )
    }
}

/// Which slice of the list a run takes: cases with `index % count == part - 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based slice number K.
    pub part: usize,
    /// Number of slices N.
    pub count: usize,
}

impl Shard {
    /// The whole list.
    pub const ALL: Self = Self { part: 1, count: 1 };

    /// Whether this shard runs case `index`.
    pub fn takes(&self, index: usize) -> bool {
        index % self.count == self.part - 1
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard: {s:?}, expected K/N with 1 <= K <= N (e.g. 2/8)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (part, count) = (
            k.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if part == 0 || part > count {
            return Err(bad());
        }
        Ok(Self { part, count })
    }
}

/// What a study covers.
#[derive(Clone, Debug)]
pub struct StudySpec {
    /// Swarm sizes (each maps to its formation preset).
    pub formations: Vec<usize>,
    /// Number of seeds per cell.
    pub seeds: usize,
    /// The first seed; seed index `i` is seed `first_seed + i`.
    pub first_seed: u64,
    /// Truth boxes.
    pub boxes: Vec<BoxKind>,
    /// Missions.
    pub missions: Vec<MissionKind>,
}

impl StudySpec {
    /// The cases, in a fixed order: box, mission, formation size, seed (seed fastest).
    pub fn cases(&self) -> Result<Vec<Case>, String> {
        let mut out = Vec::new();
        for &box_kind in &self.boxes {
            for &mission in &self.missions {
                for &n in &self.formations {
                    let preset = preset_of_size(n)?;
                    for i in 0..self.seeds {
                        out.push(Case {
                            index: out.len(),
                            box_kind,
                            mission,
                            vehicles: n,
                            formation: preset.name().to_string(),
                            seed: self.first_seed + i as u64,
                        });
                    }
                }
            }
        }
        Ok(out)
    }
}

/// How every case is run.
pub struct RunSpec {
    /// The truth regime.
    pub regime: Regime,
    /// Sensor noise on the vehicles' logged states.
    pub noise: NoiseMode,
    /// Where every case's observations come from, and the estimator behind `core` ones.
    pub observations: ObservationSource,
    pub weights: Option<WeightsBlob>,
    /// The vehicle every case flies and the estimator inverts (`--config`; the paper's
    /// without).
    pub vehicle: Option<FlightConfig>,
    /// How every case is reconstructed.
    pub reconstruct: ReconstructConfig,
    /// recon.nc's density and the progress bar; each case writes its own `recon.nc`.
    pub output: ReconstructOutput,
    /// Overrides the truth grid's points (nx = ny, nz): a coarse truth for quick checks.
    pub coarse_grid: Option<(usize, usize)>,
    /// Overrides the mission length, s: a short mission for quick checks.
    pub duration_s: Option<f64>,
    /// Also draw the figures (11-13) into each case's directory.
    pub figures: bool,
    /// Fly the calibrated mission's hover but give the reconstruction no mast (its control).
    pub ignore_mast: bool,
}

/// What one case measured: `<case>/result.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// The case.
    pub case: Case,
    /// Regime of the truth.
    pub regime: String,
    /// Observation source.
    pub observations: String,
    /// Sensor noise on the logged states (results from before this field: none).
    #[serde(default)]
    pub noise: NoiseMode,
    /// The estimator behind `core` observations: a blob's file name and CRC, or `physics`
    /// (empty in results from before this field).
    #[serde(default)]
    pub estimator: String,
    /// Observations trained on.
    pub n_observations: usize,
    /// Box length over the advection speed, s (how often the eddies come round again).
    pub repeat_period_s: f64,
    /// Which truth the scores use.
    pub truth: String,
    /// Truth synthesis + flight wall time, s.
    pub flight_s: f64,
    /// Training wall time, s.
    pub train_s: f64,
    /// Whole case wall time, s.
    pub wall_s: f64,
    /// PINN scores (absent when the PINN did not run).
    pub pinn: Option<Metrics>,
    /// The optimal interpolation's scores, calibration, prior and turbulence statistics
    /// (absent when it did not run, and in results from before it).
    #[serde(default)]
    pub oi: Option<crate::oi::report::OiReport>,
    /// Baseline 1: the swarm's average estimate per height.
    pub profile_of_estimates: Metrics,
    /// Baseline 2: the same profile from the true wind at the vehicles.
    pub profile_of_true_wind: Metrics,
    /// Reference: the truth's own plane mean per height and time (absent in results from
    /// before this field).
    #[serde(default)]
    pub plane_mean_of_truth: Option<Metrics>,
    /// Reference: the PINN's mean branch alone fitted to the estimates (absent for an MLP
    /// branch and in results from before this field).
    #[serde(default)]
    pub mean_fit_of_estimates: Option<Metrics>,
    /// The mast the vehicles hovered beside, as the interpolation used it (absent without
    /// one, and in results from before this field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mast: Option<crate::calibration::MastCalibration>,
}

impl CaseResult {
    /// Whether this result was measured with `spec`'s settings (the ones a case name does not
    /// carry) and its `estimator` ([`estimator_label`]), so a rerun may keep it.
    pub fn matches(&self, spec: &RunSpec, estimator: &str) -> bool {
        let has = |m: &crate::method::Method| match m {
            crate::method::Method::Oi => self.oi.as_ref().is_some_and(|o| {
                o.periodic == spec.reconstruct.oi.periodic.is_some()
                    && o.vertical_mean == spec.reconstruct.oi.vertical_mean
                    && o.estimated.params.layer_shape == spec.reconstruct.oi.layer_shape
                    && o.vehicle_bias == spec.reconstruct.oi.vehicle_bias
            }),
            crate::method::Method::Pinn => self.pinn.is_some(),
        };
        spec.reconstruct.methods.iter().all(has)
            && self.regime == spec.regime.to_string()
            && self.noise == spec.noise
            && self.observations == spec.observations.to_string()
            && self.estimator == estimator
            && self.mast.is_some() == (self.case.mission.mast().is_some() && !spec.ignore_mast)
    }

    /// Whether two results measured the same thing with the same outcome (wall times aside).
    pub fn same_measurement(&self, other: &Self) -> bool {
        let timeless = |r: &Self| {
            let mut t = Self {
                flight_s: 0.0,
                train_s: 0.0,
                wall_s: 0.0,
                ..r.clone()
            };
            if let Some(oi) = &mut t.oi {
                oi.fit_s = 0.0;
                oi.predict_s = 0.0;
            }
            t
        };
        timeless(self) == timeless(other)
    }
}

/// What produced a study's `core` observations: the blob's name and identity
/// ([`sim_host::blob_choice::WeightsBlob::label`], what the HIL link reports for a loaded blob),
/// `physics` for the drag inversion alone, or `truth` for the logged wind.
pub fn estimator_label(spec: &RunSpec) -> anyhow::Result<String> {
    if spec.observations == ObservationSource::Truth {
        return Ok("truth".into());
    }
    let Some(w) = &spec.weights else {
        return Ok("physics".into());
    };
    Ok(w.label())
}

/// The result file of a case under `dir`.
pub fn result_path(dir: &Path, case: &Case) -> PathBuf {
    dir.join(case.name()).join("result.json")
}

/// Runs one case into `dir/<case>/`: truth, flight, observations, reconstruction, result.
pub fn run_case(dir: &Path, case: &Case, spec: &RunSpec) -> anyhow::Result<CaseResult> {
    let started = Instant::now();
    let case_dir = dir.join(case.name());
    std::fs::create_dir_all(&case_dir)
        .with_context(|| format!("cannot create {}", case_dir.display()))?;
    let mut wind = case.box_kind.wind(spec.regime, case.seed);
    if let Some((nxy, nz)) = spec.coarse_grid {
        wind.grid.nx = nxy;
        wind.grid.ny = nxy;
        wind.grid.nz = nz;
    }
    let atmo = Atmosphere::new(&wind)?;
    let flight = CaseFlight {
        preset: preset_of_size(case.vehicles).map_err(anyhow::Error::msg)?,
        mission: case.mission,
        noise: spec.noise,
        seed: case.seed,
        duration_s: spec.duration_s,
        config: spec.vehicle,
    };
    let plan = flight.plan();
    let run = CaseRun {
        atmo: &atmo,
        area: case.box_kind.scored_area(&atmo),
        plan: &plan,
        seed: case.seed,
        dir: &case_dir,
        observations: spec.observations,
        weights: spec.weights.as_ref(),
        mast: case.mission.mast().filter(|_| !spec.ignore_mast),
    };
    let summary = run.fly()?;
    for w in summary.warnings() {
        eprintln!("  {w}");
    }
    let flight_s = started.elapsed().as_secs_f64();
    let estimates = run.estimate()?;
    let output = ReconstructOutput {
        out: case_dir.join("recon.nc"),
        ..spec.output.clone()
    };
    let truth = format!(
        "atmosphere drawn from regime {} seed {} (in memory, exact)",
        spec.regime, case.seed
    );
    let r = run.reconstruct(&estimates, &spec.reconstruct, output, &truth, started)?;
    if spec.figures {
        run.figures(&r, &estimates)?;
    }
    let area = run.area;
    let t_end = r.scaling.window.t[1];
    let result = CaseResult {
        case: case.clone(),
        regime: spec.regime.to_string(),
        observations: spec.observations.to_string(),
        noise: spec.noise,
        estimator: estimator_label(spec)?,
        n_observations: r.report.n_observations,
        repeat_period_s: repeat_period_s(&atmo, t_end),
        truth: format!(
            "regime {} seed {} on the {} box ({} m, {} x {} x {} points), in memory, exact; \
             scored over north {:?} east {:?} m",
            spec.regime,
            case.seed,
            case.box_kind.name(),
            wind.grid.length_north,
            wind.grid.nx,
            wind.grid.ny,
            wind.grid.nz,
            area.north,
            area.east
        ),
        flight_s,
        train_s: r.report.train_s,
        wall_s: started.elapsed().as_secs_f64(),
        pinn: r.report.pinn,
        oi: r.report.oi.clone(),
        profile_of_estimates: r.report.profile_of_estimates,
        profile_of_true_wind: r.report.profile_of_true_wind,
        plane_mean_of_truth: Some(r.report.plane_mean_of_truth),
        mean_fit_of_estimates: r.report.mean_fit_of_estimates,
        mast: r.report.mast.clone(),
    };
    let path = result_path(dir, case);
    let json = serde_json::to_string_pretty(&result)?;
    write_atomic(&path, json.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(result)
}

/// Runs the shard's cases of `cases` into `dir`, skipping those whose result.json exists and
/// was measured with the same settings (a result with other settings is an error, never
/// silently kept or overwritten); returns (ran, skipped).
pub fn run_study(
    dir: &Path,
    cases: &[Case],
    shard: Shard,
    spec: &RunSpec,
) -> anyhow::Result<(usize, usize)> {
    let (mut ran, mut skipped) = (0, 0);
    // The blob is read once per run, not once per case looked at.
    let estimator = estimator_label(spec)?;
    let mine: Vec<&Case> = cases.iter().filter(|c| shard.takes(c.index)).collect();
    for (k, c) in mine.iter().enumerate() {
        let path = result_path(dir, c);
        if path.exists() {
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            let done: CaseResult = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a case result", path.display()))?;
            anyhow::ensure!(
                done.matches(spec, &estimator),
                "{}: measured with other settings (regime {}, noise {}, observations {}, \
                 estimator {}) than this run ({}, {}, {}, {}); use another --out",
                path.display(),
                done.regime,
                done.noise,
                done.observations,
                done.estimator,
                spec.regime,
                spec.noise,
                spec.observations,
                estimator
            );
            skipped += 1;
            eprintln!(
                "[{}/{}] {}: done before, skipped",
                k + 1,
                mine.len(),
                c.name()
            );
            continue;
        }
        eprintln!("[{}/{}] {}", k + 1, mine.len(), c.name());
        let r = run_case(dir, c, spec).with_context(|| format!("case {}", c.name()))?;
        let c = |m: &Metrics| {
            let s = m.c_mean_truth.rmse;
            format!("{:.3} / {:.3} / {:.3}", s.n, s.e, s.d)
        };
        let b = |m: &Metrics| {
            let s = m.b_full_truth.rmse;
            format!("{:.3} / {:.3} / {:.3}", s.n, s.e, s.d)
        };
        eprintln!(
            "  {:.0} s; (c) OI mean part {}, PINN {}, true-wind profile {}; (b) OI {}, true-wind profile {} m/s",
            r.wall_s,
            r.oi.as_ref().map_or("-".into(), |o| c(&o.mean_part)),
            r.pinn.as_ref().map_or("-".into(), c),
            c(&r.profile_of_true_wind),
            r.oi.as_ref().map_or("-".into(), |o| b(&o.metrics)),
            b(&r.profile_of_true_wind),
        );
        ran += 1;
    }
    Ok((ran, skipped))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> StudySpec {
        StudySpec {
            formations: vec![4, 5, 6, 7, 9, 12],
            seeds: 5,
            first_seed: 1,
            boxes: vec![BoxKind::Paper, BoxKind::Wide],
            missions: vec![MissionKind::Profile, MissionKind::Updown],
        }
    }

    #[test]
    fn cases_are_the_cross_product_in_a_fixed_order() {
        let c = spec().cases().unwrap();
        assert_eq!(c.len(), 6 * 5 * 2 * 2);
        assert!(c.iter().enumerate().all(|(i, c)| c.index == i));
        assert_eq!(c[0].name(), "paper-profile-square4-s1");
        assert_eq!(c[6].name(), "paper-profile-cross5-s2");
        assert_eq!(c[119].name(), "wide-updown-grid3x4-s5");
        let names: std::collections::HashSet<_> = c.iter().map(Case::name).collect();
        assert_eq!(names.len(), c.len(), "case names are unique");
        assert_eq!(c, spec().cases().unwrap());
    }

    #[test]
    fn shards_partition_the_cases() {
        let c = spec().cases().unwrap();
        for n in [1, 2, 3, 7, 120, 200] {
            let mut seen = vec![0usize; c.len()];
            for k in 1..=n {
                let s: Shard = format!("{k}/{n}").parse().unwrap();
                c.iter()
                    .filter(|c| s.takes(c.index))
                    .for_each(|c| seen[c.index] += 1);
            }
            assert!(seen.iter().all(|&v| v == 1), "N = {n}: {seen:?}");
        }
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("--shard") && e.contains(bad), "{e}");
        }
    }
}
