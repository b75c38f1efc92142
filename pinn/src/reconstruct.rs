//! One reconstruction end to end: observations from a flight log, training, the field on the
//! truth's grid, and the three labelled scores for the PINN and both baselines.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;
use sim_host::atmosphere::{Atmosphere, Domain, Regime};
use sim_host::output::write_atomic;

use crate::baseline::{HeightProfile, ProfileOf};
use crate::calibration::{MastCalibration, beside_mast_file};
use crate::data::{Observation, ObservationSource, Scaling, Window, read_observations};
use crate::io::{ReconGrid, truth_atmosphere, write_recon_netcdf};
use crate::loss::LossTerms;
use crate::method::Method;
use crate::model::WindPinn;
use crate::oi::grid::{EXACT_WITHIN_M, GridAxes, mean_on_grid, std_on_grid};
use crate::oi::report::{OiReport, oi_report};
use crate::oi::{Interpolation, OiConfig, interpolate};
use crate::scores::{
    Calibration, GridSpec, Metrics, NEAR_TRACKS_M, grid_points, metrics, near_tracks,
    plane_mean_of_truth, predict, profile_at, truth_at,
};
use crate::training::{TrainConfig, train};
use sim_host::atmosphere::WindNed;
use sim_host::blob_choice::WeightsBlob;
use sim_host::flight::config::FlightConfig;

/// What to reconstruct and how: what it reads, how it reconstructs, what it writes.
pub struct ReconstructOptions {
    pub input: ReconstructInput,
    pub config: ReconstructConfig,
    pub output: ReconstructOutput,
}

/// What a reconstruction reads: the flight, where its observations come from, and the truth
/// it is scored against.
#[derive(Clone)]
pub struct ReconstructInput {
    /// Flight log (the mission's frames).
    pub flight_log: PathBuf,
    /// Observation source.
    pub observations: ObservationSource,
    /// Estimator blob for `--observations core` (physics estimator alone without).
    pub weights: Option<WeightsBlob>,
    /// The vehicle that flew (`--config`): its airframe and log rate are the core's for `core`
    /// observations (without it, the blob's trained-for airframe), and a study flies it.
    pub vehicle: Option<FlightConfig>,
    /// Truth file whose configuration rebuilds the atmosphere (else `regime` and `seed`).
    pub truth: Option<PathBuf>,
    /// Regime of the truth when no truth file is given.
    pub regime: Regime,
    /// Seed of the truth when no truth file is given.
    pub seed: u64,
    /// A mast's record (`--mast`) the vehicles hovered beside ([`crate::calibration`]); read
    /// by [`reconstruct`].
    pub mast: Option<PathBuf>,
}

/// How to reconstruct: the methods, their configurations, and the grid the scores use.
#[derive(Clone)]
pub struct ReconstructConfig {
    /// The methods to run; the first is the default, written to the output file.
    pub methods: Vec<Method>,
    /// The optimal interpolation's configuration; a `periodic` given is replaced by the truth
    /// box's own periods.
    pub oi: OiConfig,
    /// Training configuration.
    pub train: TrainConfig,
    /// Held-out grid of metrics (b) and (c).
    pub grid: GridSpec,
}

/// What a reconstruction writes: recon.nc, with its JSON report and loss curve beside it.
#[derive(Clone)]
pub struct ReconstructOutput {
    /// Output NetCDF; the run's JSON and loss curve go beside it.
    pub out: PathBuf,
    /// recon.nc: every n-th node of the truth grid.
    pub stride: usize,
    /// recon.nc: time between records, s.
    pub t_step: f64,
    /// Show a progress bar.
    pub progress: bool,
}

/// What a reconstruction measured; written as `<out>.json`.
#[derive(Debug, Serialize)]
pub struct ReconstructReport {
    /// Observation source.
    pub observations: String,
    /// The estimator blob behind `core` observations (none: the drag inversion alone, or
    /// `truth` observations): its name and identity ([`WeightsBlob::label`]).
    pub weights: Option<String>,
    /// The method whose field the output file holds (`oi` or `pinn`).
    pub default: String,
    /// Observations trained on.
    pub n_observations: usize,
    /// Which truth the scores use.
    pub truth: String,
    /// The coordinate scaling of the run.
    pub scaling: Scaling,
    /// Training configuration (JSON).
    pub config: serde_json::Value,
    /// PINN training wall time, s (0 when the PINN did not run).
    pub train_s: f64,
    /// Whole-run wall time, s.
    pub wall_s: f64,
    /// Loss terms at the PINN's last step.
    pub final_loss: LossTerms,
    /// PINN scores (absent when the PINN did not run). Written in the shape every method's
    /// block has ([`method_block`]): its `calibration` is null, the PINN gives no uncertainty.
    #[serde(serialize_with = "pinn_block")]
    pub pinn: Option<Metrics>,
    /// The optimal interpolation: scores, calibration, estimated prior and turbulence
    /// statistics (absent when it did not run); its scores at the block's top
    /// ([`method_block`]), beside `c_mean_part` and the rest of [`OiReport`].
    #[serde(serialize_with = "oi_block")]
    pub oi: Option<OiReport>,
    /// Baseline 1: the swarm's average estimate per height, spread horizontally.
    pub profile_of_estimates: Metrics,
    /// Baseline 2: the same profile from the true wind at the vehicles.
    pub profile_of_true_wind: Metrics,
    /// Reference: the truth's own plane mean per height and time (no swarm has it).
    pub plane_mean_of_truth: Metrics,
    /// Reference: the PINN's mean branch alone, fitted to the estimates by least squares
    /// (`baseline::MeanFit`): what the network adds beyond its start. Absent for an MLP
    /// branch, and in reports from before this field.
    #[serde(default)]
    pub mean_fit_of_estimates: Option<Metrics>,
    /// The mast the vehicles hovered beside (absent without one): its rows the interpolation
    /// conditioned on as reference observations, and each vehicle's comparison with it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mast: Option<MastCalibration>,
}

/// Every method's block in a report, in one shape: the scores `a_at_samples`,
/// `b_full_truth`, `b_near_tracks`, `b_far_tracks`, `c_mean_truth` and `calibration` (null for
/// a method without an uncertainty); `c_mean_part` (the interpolation's mean branch and gust
/// against the mean truth, what its (c) compares) and the method's own facts beside them.
pub fn method_block(
    scores: &Metrics,
    calibration: Option<&Calibration>,
    c_mean_part: Option<&crate::scores::Scores>,
) -> serde_json::Map<String, serde_json::Value> {
    let mut block = match serde_json::to_value(scores) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => serde_json::Map::new(),
    };
    block.insert(
        "c_mean_part".into(),
        serde_json::to_value(c_mean_part).unwrap_or_default(),
    );
    block.insert(
        "calibration".into(),
        serde_json::to_value(calibration).unwrap_or_default(),
    );
    block
}

fn pinn_block<S: serde::Serializer>(pinn: &Option<Metrics>, s: S) -> Result<S::Ok, S::Error> {
    match pinn {
        Some(m) => method_block(m, None, None).serialize(s),
        None => s.serialize_none(),
    }
}

fn oi_block<S: serde::Serializer>(oi: &Option<OiReport>, s: S) -> Result<S::Ok, S::Error> {
    let Some(r) = oi else {
        return s.serialize_none();
    };
    let mut block = method_block(
        &r.metrics,
        Some(&r.calibration),
        Some(&r.mean_part.c_mean_truth),
    );
    if let Ok(serde_json::Value::Object(rest)) = serde_json::to_value(r) {
        for (k, v) in rest {
            if k != "metrics" && k != "calibration" {
                block.insert(k, v);
            }
        }
    }
    block.serialize(s)
}

/// A finished reconstruction: its report, the trained network and the interpolation, and what
/// they were scored with, for callers that sample or draw the field further (the study, the
/// end-to-end pipeline).
pub struct Reconstruction {
    /// The scores and run facts (also written as `<out>.json`).
    pub report: ReconstructReport,
    /// The method [`Reconstruction::field`] evaluates.
    pub default: Method,
    /// The trained network, in inference mode (when the PINN ran).
    pub model: Option<WindPinn>,
    /// The optimal interpolation (when it ran).
    pub oi: Option<Interpolation>,
    /// The coordinate scaling it was trained with (its window is the scored area).
    pub scaling: Scaling,
    /// Loss terms per step.
    pub history: Vec<LossTerms>,
    /// Baseline 1's profile (the swarm's estimates).
    pub profile_of_estimates: HeightProfile,
    /// Baseline 2's profile (the true wind at the vehicles).
    pub profile_of_true_wind: HeightProfile,
}

/// Runs one reconstruction over the whole truth domain.
pub fn reconstruct(o: &ReconstructOptions) -> anyhow::Result<ReconstructReport> {
    let started = Instant::now();
    let obs = read_observations(
        &o.input.flight_log,
        o.input.observations,
        o.input.weights.as_ref(),
        o.input.vehicle.as_ref(),
    )?;
    let mast = match &o.input.mast {
        Some(path) => Some(beside_mast_file(&obs, path)?),
        None => None,
    };
    let atmo = truth_atmosphere(o.input.truth.as_deref(), o.input.regime, o.input.seed)?;
    let truth = truth_label(o);
    let r = reconstruct_on(
        o,
        &obs,
        mast.as_ref(),
        &atmo,
        atmo.domain(),
        &truth,
        started,
    )?;
    Ok(r.report)
}

/// Which truth `o` scores against, as the report says it.
pub fn truth_label(o: &ReconstructOptions) -> String {
    match &o.input.truth {
        Some(p) => format!("atmosphere rebuilt from {} (in memory, exact)", p.display()),
        None => format!(
            "atmosphere drawn from regime {} seed {} (in memory, exact)",
            o.input.regime, o.input.seed
        ),
    }
}

/// Reconstructs from `obs` (the interpolation also conditioned on `mast`'s reference
/// observations) over `area` (the truth's domain, or a part of it such as the
/// central 210 m of a wider box), scored against `atmo` there (described by `truth` in the
/// report), and writes `o.output.out` with its JSON and loss curve. Of `o.input`, only the
/// flight log's name (for messages) and the observation source are read. `started` is when the
/// caller's run began (the report's wall time).
pub fn reconstruct_on(
    o: &ReconstructOptions,
    obs: &[Observation],
    mast: Option<&MastCalibration>,
    atmo: &Atmosphere,
    area: &Domain,
    truth: &str,
    started: Instant,
) -> anyhow::Result<Reconstruction> {
    anyhow::ensure!(
        !obs.is_empty(),
        "{}: no usable observations",
        o.input.flight_log.display()
    );
    let t0 = obs.iter().map(|p| p.t).fold(f64::INFINITY, f64::min);
    let t1 = obs.iter().map(|p| p.t).fold(f64::NEG_INFINITY, f64::max);
    let window = Window::new(area, [t0, t1]);
    let scaling = Scaling::new(window);

    anyhow::ensure!(
        !o.config.methods.is_empty(),
        "no reconstruction method given (expected oi and/or pinn)"
    );
    let stem = o.output.out.with_extension("");
    let floor = window.height[0];
    let bin = o.config.train.profile_bin_m;
    let p_est = HeightProfile::new(obs, ProfileOf::Observed, floor, bin);
    let p_true = HeightProfile::new(obs, ProfileOf::Truth, floor, bin);
    let mut grid = truth_at(atmo, &grid_points(&window, &o.config.grid));

    // A periodic prior is periodic with the truth's own box (analysis only).
    let g = &atmo.config().grid;
    let oi_cfg = OiConfig {
        periodic: o
            .config
            .oi
            .periodic
            .map(|_| [g.length_north, g.length_east]),
        ..o.config.oi.clone()
    };
    let interp = match o.config.methods.contains(&Method::Oi) {
        true => {
            let with_mast;
            let conditioned = match mast {
                Some(c) => {
                    with_mast = [obs, &c.observations].concat();
                    &with_mast[..]
                }
                None => obs,
            };
            Some(interpolate(conditioned, &window, &oi_cfg)?)
        }
        false => None,
    };
    // Near and far from the tracks in the frame the turbulence moves with: the
    // interpolation's advection, or the same estimate from the observations alone.
    let advection = match &interp {
        Some(i) => i.estimated.advection,
        None => {
            crate::oi::hyper::advection_estimate(obs, &window, &o.config.oi).unwrap_or([0.0, 0.0])
        }
    };
    let tracks: Vec<[f64; 4]> = crate::oi::hyper::thin(
        &crate::oi::conditioning(obs, o.config.oi.default_noise),
        o.config.oi.every_s,
    )
    .points;
    grid.near = near_tracks(&grid.points, &tracks, advection, NEAR_TRACKS_M);

    let (mut trained, mut train_s) = (None, 0.0);
    if o.config.methods.contains(&Method::Pinn) {
        let loss_csv = PathBuf::from(format!("{}.loss.csv", stem.display()));
        let t_train = Instant::now();
        trained = Some(train(
            obs,
            &scaling,
            &o.config.train,
            Some(&loss_csv),
            o.output.progress,
        )?);
        train_s = t_train.elapsed().as_secs_f64();
    }
    let pinn = trained
        .as_ref()
        .map(|t| metrics(|p| predict(&t.model, &scaling, p), obs, &grid));
    let oi = interp
        .as_ref()
        .map(|i| oi_report(i, obs, &grid, &oi_cfg))
        .transpose()?;
    let profile_of_estimates = metrics(|p| profile_at(&p_est, p), obs, &grid);
    let profile_of_true_wind = metrics(|p| profile_at(&p_true, p), obs, &grid);
    let mean_fit = trained
        .as_ref()
        .and_then(|t| t.mean_fit.as_ref())
        .map(|fit| {
            let at = |pts: &[[f64; 4]]| pts.iter().map(|p| fit.at(p[2])).collect::<Vec<_>>();
            metrics(at, obs, &grid)
        });
    let plane_mean = metrics(
        |p| plane_mean_of_truth(atmo, &window, &o.config.grid, p),
        obs,
        &grid,
    );

    let default = o.config.methods[0];
    let rg = ReconGrid::of_truth(atmo, area, o.output.stride, o.output.t_step, t1);
    let points = rg.points();
    let (winds, std, note) = match (default, &trained, &interp) {
        (Method::Pinn, Some(t), _) => (
            predict(&t.model, &scaling, &points),
            None,
            format!(
                "PINN trained on {} observations ({}) from {}",
                obs.len(),
                o.input.observations,
                o.input.flight_log.display()
            ),
        ),
        (Method::Oi, _, Some(i)) => (
            {
                let axes = GridAxes {
                    x: &rg.x,
                    y: &rg.y,
                    z: &rg.z,
                    t: &rg.t,
                };
                mean_on_grid(&i.posterior, axes)
                    .into_iter()
                    .map(WindNed::from_array)
                    .collect()
            },
            Some(std_on_grid(
                &i.posterior,
                GridAxes {
                    x: &rg.x,
                    y: &rg.y,
                    z: &rg.z,
                    t: &rg.t,
                },
                oi_cfg.grid_local_observations,
                oi_cfg.grid_std_stride,
                EXACT_WITHIN_M,
            )),
            format!(
                "optimal interpolation ({} prior) of {} of {} observations ({}) from {}; \
                 standard errors: the posterior standard deviation (exact near the observations and on every {}-th node, bilinear between)",
                if oi_cfg.periodic.is_some() {
                    "PERIODIC-box"
                } else {
                    "open-domain"
                },
                i.conditioned.points.len(),
                obs.len(),
                o.input.observations,
                o.input.flight_log.display(),
                oi_cfg.grid_std_stride
            ),
        ),
        _ => anyhow::bail!("the default method {default} did not run"),
    };
    write_recon_netcdf(&o.output.out, atmo, &rg, &winds, std.as_deref(), &note)?;

    let last = trained
        .as_ref()
        .and_then(|t| t.history.last().copied())
        .unwrap_or(LossTerms::default());
    let report = ReconstructReport {
        observations: o.input.observations.to_string(),
        weights: match o.input.observations.runs_core() {
            true => o.input.weights.as_ref().map(WeightsBlob::label),
            false => None,
        },
        default: default.to_string(),
        n_observations: obs.len(),
        truth: truth.to_string(),
        scaling,
        config: serde_json::from_str(&o.config.train.to_string()).unwrap_or_default(),
        train_s,
        wall_s: started.elapsed().as_secs_f64(),
        final_loss: last,
        pinn,
        oi,
        profile_of_estimates,
        profile_of_true_wind,
        plane_mean_of_truth: plane_mean,
        mean_fit_of_estimates: mean_fit,
        mast: mast.cloned(),
    };
    let json_path = PathBuf::from(format!("{}.json", stem.display()));
    // Under `reconstruction`, as in the main job's metrics.json: one path to a score in both.
    let json = serde_json::to_string_pretty(&serde_json::json!({ "reconstruction": &report }))?;
    write_atomic(&json_path, json.as_bytes())
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    let (model, history) = match trained {
        Some(t) => (Some(t.model), t.history),
        None => (None, Vec::new()),
    };
    Ok(Reconstruction {
        report,
        default,
        model,
        oi: interp,
        scaling,
        history,
        profile_of_estimates: p_est,
        profile_of_true_wind: p_true,
    })
}

/// The paper's Table 1 cell for 5 UAS, moderate (N, E, D, overall), m/s; it does not say which
/// of (a), (b), (c) it is: (c) is the comparable one (a smooth field against the smooth truth).
pub const PAPER_5UAS: [f64; 4] = [0.114, 0.092, 0.064, 0.118];

impl Reconstruction {
    /// The default method's wind at `points`.
    pub fn field(&self, points: &[[f64; 4]]) -> Vec<WindNed<f64>> {
        match (self.default, &self.model, &self.oi) {
            (Method::Pinn, Some(m), _) => predict(m, &self.scaling, points),
            (_, _, Some(i)) => i
                .posterior
                .mean(points)
                .into_iter()
                .map(WindNed::from_array)
                .collect(),
            (_, Some(m), None) => predict(m, &self.scaling, points),
            (_, None, None) => vec![WindNed::default(); points.len()],
        }
    }

    /// The default method's label in figures.
    pub fn label(&self) -> &'static str {
        match self.default {
            Method::Pinn => "PINN",
            Method::Oi => "optimal interpolation",
        }
    }
}

impl ReconstructReport {
    /// The scored fields with their printed labels, in print order (the mean-branch fit where
    /// the report has one).
    pub fn fields(&self) -> Vec<(&'static str, &Metrics)> {
        let mut f = Vec::new();
        if let Some(oi) = &self.oi {
            f.push(("optimal interpolation", &oi.metrics));
            f.push(("OI mean part", &oi.mean_part));
        }
        if let Some(p) = &self.pinn {
            f.push(("PINN", p));
        }
        f.extend([
            ("profile of estimates", &self.profile_of_estimates),
            ("profile of true wind", &self.profile_of_true_wind),
            ("plane mean of truth", &self.plane_mean_of_truth),
        ]);
        if let Some(m) = &self.mean_fit_of_estimates {
            f.push(("mean-branch fit", m));
        }
        f
    }
}

/// Prints the three labelled scores of every field.
pub fn print_report(r: &ReconstructReport) {
    println!(
        "reconstruction from {} observations ({}); truth: {}",
        r.n_observations, r.observations, r.truth
    );
    println!(
        "training {:.1} s, whole run {:.1} s; final loss total {:.4} data {:.4} div {:.4} smooth {:.4} taylor {:.4} turbulence {:.4}",
        r.train_s,
        r.wall_s,
        r.final_loss.total,
        r.final_loss.data,
        r.final_loss.div,
        r.final_loss.smooth,
        r.final_loss.taylor,
        r.final_loss.turbulence
    );
    if let Some(m) = &r.mast {
        println!(
            "mast: {} rows conditioned on as an unbiased reference (the interpolation); estimate minus mast beside it, N / E / D m/s:",
            m.mast_rows
        );
        for v in &m.vehicles {
            let [n, e, d] = v.mean_difference;
            println!(
                "  uas {}: {n:+.3} {e:+.3} {d:+.3} over {} samples, {:.1}-{:.1} s",
                v.uas, v.samples, v.window_s[0], v.window_s[1]
            );
        }
    }
    println!("RMSE m/s                          N       E       D     RMS(comp)");
    for (name, m) in r.fields() {
        let mut rows = vec![
            ("(a) at samples", &m.a_at_samples),
            ("(b) full truth", &m.b_full_truth),
        ];
        if let (Some(near), Some(far)) = (&m.b_near_tracks, &m.b_far_tracks) {
            rows.push(("(b) near tracks", near));
            rows.push(("(b) far", far));
        }
        rows.push(("(c) mean truth", &m.c_mean_truth));
        for (label, s) in rows {
            println!(
                "  {name:<21} {label:<15} {:>7.3} {:>7.3} {:>7.3}  {:>7.3}",
                s.rmse.n, s.rmse.e, s.rmse.d, s.rms_over_components
            );
        }
    }
    if let Some(oi) = &r.oi {
        crate::oi::report::print_oi(oi);
    }
    let p = PAPER_5UAS;
    println!(
        "  paper Table 1, 5 UAS (compare to (c))   {:>7.3} {:>7.3} {:>7.3}  {:>7.3} (overall)",
        p[0], p[1], p[2], p[3]
    );
}
