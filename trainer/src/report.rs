//! Evaluation of an exported blob THROUGH estimator-core (the code that flies; burn never
//! scores): the Bi-LSTM, the raw drag inversion and the drag inversion through the best
//! causal moving average, per regime and per realization, with the paper's RMSE and relative
//! error, against the labels (median-21 truth) and against the raw truth.
//!
//! Alignment is sim-host's, the one every replay output uses (`sim_host::eval::align`): sample
//! j carries the network's estimate made after frame j - 1 and the drag inversion of frame j.
//! Every estimator is scored on the same samples: those at which the network answered from a
//! full window (not warming up, not held) and frame j could be inverted. Held answers and
//! frames the inversion could not invert are counted apart, never scored as estimates.

use crate::data::{FlightInfo, read_flight_log, read_manifest};
use anyhow::{Context, Result, bail};
use estimator_core::{
    EstimatorParams, HOST_SCRATCH, HOST_WINDOW, Source, Status, WindEstimator, WindNed,
};
use rayon::prelude::*;
use sim_host::blob_choice::WeightsBlob;
use sim_host::estimator_setup::estimator_params;
use sim_host::eval::metrics::{ComponentErrors, ErrorAccumulator};
use sim_host::eval::replay::{ReplayedSample, replay};
use sim_host::flight::config::FlightConfig;
use sim_host::protocol::SeedSets;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Longest causal moving average tried for `physics_smoothed`, samples (4 s).
pub const MAX_SMOOTHER: usize = 40;

/// The host estimator with copied weights: its capacities cover every blob the format
/// accepts (kept on the heap: too big for a worker thread's stack).
type Estimator<'w> = WindEstimator<HOST_WINDOW, HOST_SCRATCH, &'w [f32]>;

/// The estimators of the tables, in table order.
pub const ESTIMATORS: [&str; 3] = ["bilstm", "physics", "physics_smoothed"];

/// One vehicle's aligned series: per scored sample, each estimator's wind and the truth.
#[derive(Clone, Debug, Default)]
pub struct Aligned {
    /// Time of each scored sample since mission start, s.
    pub t: Vec<f64>,
    /// Network estimate (made after the frame before).
    pub bilstm: Vec<WindNed<f64>>,
    /// Raw drag inversion at the sample.
    pub physics: Vec<WindNed<f64>>,
    /// The drag inversion of the `MAX_SMOOTHER` samples up to this one, newest last (for the
    /// causal moving averages; NaN where a frame could not be inverted).
    pub physics_history: Vec<Vec<WindNed<f64>>>,
    /// Label (median-21 truth).
    pub label: Vec<WindNed<f64>>,
    /// Raw truth.
    pub raw: Vec<WindNed<f64>>,
    /// Scored samples the drag inversion answered because the window left the training
    /// envelope (`Status::OUTSIDE_TRAINING_ENVELOPE`).
    pub outside_envelope: usize,
    /// Scored samples the drag inversion answered for another reason.
    pub physics_other: usize,
    /// Samples left out although the network had a full window: its answer was held, or
    /// frame j could not be inverted.
    pub unscored: usize,
}

/// Replays one flight log through the core (touch point with sim-host's replay): a network
/// estimator when `model` is given, and a physics-only estimator.
fn replay_flight(
    log: &sim_host::formats::flight_log::FlightLog,
    model: Option<estimator_core::BiLstmModel<&[f32]>>,
    params: &EstimatorParams,
) -> Result<(Vec<ReplayedSample>, Vec<ReplayedSample>)> {
    let period = f64::from(params.physics.sample_period);
    let physics = replay(log, period, || Box::new(Estimator::physics_only(params)));
    let network = match model {
        Some(m) => {
            Estimator::new(m, params).map_err(|e| anyhow::anyhow!("model does not fit: {e}"))?;
            replay(log, period, || {
                Box::new(
                    Estimator::new(m, params).unwrap_or_else(|_| unreachable!("checked above")),
                )
            })
        }
        None => Vec::new(),
    };
    Ok((network, physics))
}

/// Collects one flight's scored samples per vehicle (see the module doc).
fn align(
    network: &[ReplayedSample],
    physics: &[ReplayedSample],
    window: usize,
    period: f64,
) -> Vec<Aligned> {
    let mut out: BTreeMap<u32, Aligned> = BTreeMap::new();
    let has_net = !network.is_empty();
    let mut start = 0;
    while start < physics.len() {
        let uas = physics[start].uas;
        let end = physics[start..]
            .iter()
            .position(|s| s.uas != uas)
            .map_or(physics.len(), |p| start + p);
        let a = out.entry(uas).or_default();
        for j in start + 1..end {
            let now = &physics[j];
            let contiguous = ((now.t - physics[j - 1].t) / period - 1.0).abs() < 0.1;
            if !contiguous || j - start < window {
                continue;
            }
            let inverted = inversion(now);
            let net = has_net.then(|| &network[j]);
            let net_ok = net.is_none_or(ReplayedSample::is_scored);
            if !net_ok || !inverted.to_array().iter().all(|v| v.is_finite()) {
                a.unscored += 1;
                continue;
            }
            if let Some(n) = net {
                match n.estimate.source {
                    Source::Network => {}
                    _ if n
                        .estimate
                        .status
                        .contains(Status::OUTSIDE_TRAINING_ENVELOPE) =>
                    {
                        a.outside_envelope += 1;
                    }
                    _ => a.physics_other += 1,
                }
                a.bilstm.push(wind(n));
            }
            a.t.push(now.t);
            a.physics.push(inverted);
            let lo = (j + 1).saturating_sub(MAX_SMOOTHER).max(start);
            a.physics_history
                .push(physics[lo..=j].iter().map(inversion).collect());
            a.label.push(now.truth_filtered);
            a.raw.push(now.truth);
        }
        start = end;
    }
    out.into_values().collect()
}

/// The drag inversion of the sample's own frame (NaN where it could not be inverted).
fn inversion(s: &ReplayedSample) -> WindNed<f64> {
    WindNed::from_array(s.estimate.physics.to_array().map(f64::from))
}

fn wind(s: &ReplayedSample) -> WindNed<f64> {
    WindNed::from_array(s.estimate.wind.to_array().map(f64::from))
}

/// Widths of the causal moving average of the drag inversion (`physics_smoothed`), samples,
/// per component N, E, D.
pub type SmootherWidths = [usize; 3];

/// The causal moving average of component `k` over the last `width` entries of `history`
/// (newest last), over the entries that are finite (NaN where none is).
fn component_average(history: &[WindNed<f64>], width: usize, k: usize) -> f64 {
    let (sum, n) = history[history.len().saturating_sub(width)..]
        .iter()
        .map(|w| w.to_array()[k])
        .filter(|v| v.is_finite())
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// The causal moving average of `history` (newest last), component k over its `widths[k]`
/// newest entries.
pub fn moving_average(history: &[WindNed<f64>], widths: SmootherWidths) -> WindNed<f64> {
    WindNed::from_array(std::array::from_fn(|k| {
        component_average(history, widths[k], k)
    }))
}

/// Per component, the causal moving-average width (1..=[`MAX_SMOOTHER`] samples) of the drag
/// inversion with the least squared error against the labels of `vehicles`.
pub fn best_smoother(vehicles: &[Aligned]) -> SmootherWidths {
    std::array::from_fn(|k| {
        let mut best = (f64::INFINITY, 1);
        for width in 1..=MAX_SMOOTHER {
            let mut sse = 0.0;
            for v in vehicles {
                for (h, y) in v.physics_history.iter().zip(&v.label) {
                    sse += (component_average(h, width, k) - y.to_array()[k]).powi(2);
                }
            }
            if sse < best.0 {
                best = (sse, width);
            }
        }
        best.1
    })
}

/// One flight's aligned vehicles.
struct FlightResult {
    info: FlightInfo,
    vehicles: Vec<Aligned>,
}

fn run_split(
    flights: &[FlightInfo],
    model: Option<estimator_core::BiLstmModel<&[f32]>>,
    window: usize,
    params: &EstimatorParams,
) -> Result<Vec<FlightResult>> {
    let period = f64::from(params.physics.sample_period);
    flights
        .par_iter()
        .map(|info| {
            let log = read_flight_log(&info.file)?;
            let (net, phys) = replay_flight(&log, model, params)?;
            Ok(FlightResult {
                info: info.clone(),
                vehicles: align(&net, &phys, window, period),
            })
        })
        .collect()
}

/// Errors of the three estimators for one group of samples, against labels and raw truth.
#[derive(Default, Clone)]
struct Scores {
    labels: [ErrorAccumulator; 3],
    raw: [ErrorAccumulator; 3],
}

impl Scores {
    fn add(&mut self, v: &Aligned, smoother: SmootherWidths) {
        for i in 0..v.label.len() {
            let est = [
                v.bilstm[i],
                v.physics[i],
                moving_average(&v.physics_history[i], smoother),
            ];
            for (e, &w) in est.iter().enumerate() {
                self.labels[e].add(w, v.label[i]);
                self.raw[e].add(w, v.raw[i]);
            }
        }
    }
}

/// What [`evaluate`] found.
pub struct EvalReport {
    /// Widths of the chosen causal moving average per component N, E, D, samples.
    pub smoother: SmootherWidths,
    /// Per regime (test flights whose vehicles stayed in the domain): estimator -> errors
    /// against the labels.
    pub by_regime: BTreeMap<String, [ComponentErrors; 3]>,
    /// The same against the raw truth.
    pub by_regime_raw: BTreeMap<String, [ComponentErrors; 3]>,
    /// Test flights reported apart because a vehicle left the domain.
    pub left_domain: usize,
    /// Scored samples the drag inversion answered because the window left the training
    /// envelope.
    pub outside_envelope: usize,
    /// Scored samples the drag inversion answered for another reason.
    pub physics_other: usize,
    /// Samples with a full window left out: a held answer, or a frame not invertible.
    pub unscored: usize,
    /// Scored samples.
    pub samples: usize,
    /// The blob scored: its name as given and its identity.
    pub weights: String,
    /// Where the test seeds stand in `seeds.toml`.
    pub test_seeds: String,
    /// Where the validation seeds stand.
    pub val_seeds: String,
    /// The network ran on every `network_every`-th frame (1: every frame).
    pub network_every: u16,
}

/// `trainer eval`: scores the blob at `weights` on the dataset `data` through the core, the
/// smoother chosen on `val`, and writes `metrics.csv`, `metrics_raw.csv`,
/// `metrics_per_realization.csv`, `summary.txt` and the figures ([`crate::figures`]) into
/// `out`. `config` is the vehicle that flew the datasets (its airframe and log rate; else
/// the one the blob was trained for).
pub fn evaluate(
    weights: &Path,
    data: &Path,
    val: &Path,
    out: &Path,
    config: Option<&FlightConfig>,
) -> Result<EvalReport> {
    evaluate_every(weights, data, val, out, config, 1)
}

/// [`evaluate`] with the network run on every `network_every`-th frame only
/// (`EstimatorParams::network_every`; the frames between get the drag inversion, scored as
/// the `bilstm` estimator's answer, as it flies). 1 is [`evaluate`].
pub fn evaluate_every(
    weights: &Path,
    data: &Path,
    val: &Path,
    out: &Path,
    config: Option<&FlightConfig>,
    network_every: u16,
) -> Result<EvalReport> {
    if network_every == 0 {
        bail!("network_every = 0: expected >= 1");
    }
    let weights = WeightsBlob::read(weights)?;
    let params = EstimatorParams {
        network_every,
        ..estimator_params(config, Some(&weights))
    };
    let blob = weights.blob();
    let arch = *blob.arch();
    let mut storage = vec![0.0f32; arch.param_count()];
    let model = blob
        .copy_into(&mut storage)
        .map_err(|e| anyhow::anyhow!("{}: {e}", weights.name()))?;
    let window = usize::from(arch.window);

    let val_flights: Vec<FlightInfo> = read_manifest(val)?
        .into_iter()
        .filter(|f| !f.left_domain)
        .collect();
    let val_results = run_split(&val_flights, None, window, &params)?;
    let val_vehicles: Vec<Aligned> = val_results.into_iter().flat_map(|f| f.vehicles).collect();
    let smoother = best_smoother(&val_vehicles);

    let test = read_manifest(data)?;
    if let Some(f) = test
        .iter()
        .find(|t| val_flights.iter().any(|v| v.seed == t.seed))
    {
        bail!(
            "realization seed {} is in both {} and {}: the smoother must be chosen on other realizations than the test",
            f.seed,
            val.display(),
            data.display()
        );
    }
    let results = run_split(&test, Some(model), window, &params)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;

    let mut regimes: BTreeMap<String, Scores> = BTreeMap::new();
    let mut per_flight =
        String::from("realization,seed,regime,left_domain,estimator,component,rmse,rel_err\n");
    let (mut outside_envelope, mut physics_other, mut unscored, mut samples) = (0, 0, 0, 0);
    for r in &results {
        let mut s = Scores::default();
        for v in &r.vehicles {
            s.add(v, smoother);
        }
        let name = r
            .info
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned());
        for (e, est) in ESTIMATORS.iter().enumerate() {
            let c = s.labels[e].finish();
            let (rmse, rel) = (c.rmse.to_array(), c.relative_error_pct.to_array());
            for (k, comp) in ["N", "E", "D"].iter().enumerate() {
                writeln!(
                    per_flight,
                    "{},{},{},{},{est},{comp},{},{}",
                    name.as_deref().unwrap_or("?"),
                    r.info.seed,
                    r.info.regime,
                    r.info.left_domain,
                    rmse[k],
                    rel[k]
                )?;
            }
        }
        if r.info.left_domain {
            continue;
        }
        let entry = regimes.entry(r.info.regime.clone()).or_default();
        for v in &r.vehicles {
            entry.add(v, smoother);
            outside_envelope += v.outside_envelope;
            physics_other += v.physics_other;
            unscored += v.unscored;
            samples += v.label.len();
        }
    }
    let finish = |a: &[ErrorAccumulator; 3]| -> [ComponentErrors; 3] {
        std::array::from_fn(|e| a[e].finish())
    };
    let by_regime: BTreeMap<_, _> = regimes
        .iter()
        .map(|(k, s)| (k.clone(), finish(&s.labels)))
        .collect();
    let by_regime_raw: BTreeMap<_, _> = regimes
        .iter()
        .map(|(k, s)| (k.clone(), finish(&s.raw)))
        .collect();
    write_table(&out.join("metrics.csv"), &by_regime)?;
    write_table(&out.join("metrics_raw.csv"), &by_regime_raw)?;
    let path = out.join("metrics_per_realization.csv");
    sim_host::output::write_atomic(&path, per_flight.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let report = EvalReport {
        smoother,
        by_regime,
        by_regime_raw,
        left_domain: results.iter().filter(|r| r.info.left_domain).count(),
        outside_envelope,
        physics_other,
        unscored,
        samples,
        weights: weights.label(),
        test_seeds: seed_standing(&test),
        val_seeds: seed_standing(&val_flights),
        network_every,
    };
    let shown: Vec<(&str, &[Aligned])> = results
        .iter()
        .filter(|r| !r.info.left_domain)
        .map(|r| (r.info.regime.as_str(), r.vehicles.as_slice()))
        .collect();
    crate::figures::write_eval_figures(out, &shown, smoother)?;
    let path = out.join("summary.txt");
    sim_host::output::write_atomic(&path, summary(&report, data, val).as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(report)
}

/// `metrics.csv`: `regime,estimator,component,rmse,rel_err`, regimes in the paper's order.
fn write_table(path: &Path, table: &BTreeMap<String, [ComponentErrors; 3]>) -> Result<()> {
    let mut s = String::from("regime,estimator,component,rmse,rel_err\n");
    for (regime, errs) in ordered(table) {
        for (e, est) in ESTIMATORS.iter().enumerate() {
            let (rmse, rel) = (
                errs[e].rmse.to_array(),
                errs[e].relative_error_pct.to_array(),
            );
            for (k, comp) in ["N", "E", "D"].iter().enumerate() {
                writeln!(s, "{regime},{est},{comp},{},{}", rmse[k], rel[k])?;
            }
        }
    }
    sim_host::output::write_atomic(path, s.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

fn ordered(
    table: &BTreeMap<String, [ComponentErrors; 3]>,
) -> Vec<(&String, &[ComponentErrors; 3])> {
    let rank = |r: &str| match r {
        "low" => 0,
        "moderate" => 1,
        "high" => 2,
        _ => 3,
    };
    let mut v: Vec<_> = table.iter().collect();
    v.sort_by_key(|(k, _)| (rank(k), (*k).clone()));
    v
}

/// Where the seeds of `flights` stand in `seeds.toml`, with their range.
fn seed_standing(flights: &[FlightInfo]) -> String {
    let seeds: Vec<u64> = flights.iter().map(|f| f.seed).collect();
    let (lo, hi) = (seeds.iter().min(), seeds.iter().max());
    let range = match (lo, hi) {
        (Some(lo), Some(hi)) => format!("{} realizations, seeds {lo}-{hi}", seeds.len()),
        _ => "no realizations".into(),
    };
    format!("{range}: {}", SeedSets::shipped().describe(&seeds))
}

/// The printed table: RMSE (m/s) and relative error (%) per component per regime. Paths are
/// printed as given.
pub fn summary(report: &EvalReport, data: &Path, val: &Path) -> String {
    let mut s = String::new();
    let [n, e, d] = report.smoother;
    let _ = writeln!(s, "weights {}", report.weights);
    if report.network_every > 1 {
        let _ = writeln!(
            s,
            "network_every = {}: the network on one frame in that many, the drag inversion between",
            report.network_every
        );
    }
    let _ = writeln!(s, "test {}: {}", data.display(), report.test_seeds);
    let _ = writeln!(s, "validation {}: {}", val.display(), report.val_seeds);
    let _ = writeln!(
        s,
        "physics_smoothed = causal moving average of {n} / {e} / {d} samples (N / E / D), each chosen on the validation set"
    );
    let _ = writeln!(
        s,
        "{} scored samples ({} drag inversion outside the training envelope, {} drag inversion otherwise); {} not scored (held, or the frame not invertible); {} test realizations with vehicles off the domain reported only per realization",
        report.samples,
        report.outside_envelope,
        report.physics_other,
        report.unscored,
        report.left_domain
    );
    for (title, table) in [
        ("labels (median-21 truth)", &report.by_regime),
        ("raw truth", &report.by_regime_raw),
    ] {
        let _ = writeln!(
            s,
            "against the {title}: RMSE N/E/D m/s | rel. error N/E/D %"
        );
        for (regime, errs) in ordered(table) {
            for (e, est) in ESTIMATORS.iter().enumerate() {
                let c = &errs[e];
                let _ = writeln!(
                    s,
                    "  {regime:9} {est:17} {:.3} {:.3} {:.3} | {:.1} {:.1} {:.1}",
                    c.rmse.n,
                    c.rmse.e,
                    c.rmse.d,
                    c.relative_error_pct.n,
                    c.relative_error_pct.e,
                    c.relative_error_pct.d
                );
            }
        }
    }
    s
}
