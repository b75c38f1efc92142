//! Training windows from flight-log datasets: the paper's L-frame windows of the 11 features
//! with the median-21-filtered true wind at the sample after the window as target, split by
//! realization, normalised with training-split statistics, batched for burn.
//!
//! Every frame also carries the core's own drag inversion of it (`phys_n, phys_e, phys_d`,
//! computed by replaying the log through a physics-only `WindEstimator`, so the values are the
//! ones the firmware computes). The hybrid model reads them as three more features and learns
//! the residual of the label on their causal mean over the window's last `smoothing` frames
//! ([`estimator_core::Target::ResidualOnPhysics`]); the paper's model ignores them.
//!
//! Time alignment, stated once: a window holds frames `t_i .. t_i + L - 1` and its target is the
//! label at `t_i + L` (the paper's equation). The core's network estimate after pushing frame
//! `k` is therefore an estimate for frame `k + 1`; `eval` scores it so.

use crate::augment::{HORIZONTAL_PAIRS, HorizontalRotation, PHYSICS_PAIR, TILT_PAIR};
use burn::Tensor;
use burn::tensor::{Device, TensorData};
use estimator_core::{
    EstimatorParams, HOST_SCRATCH, HOST_WINDOW, MAX_INPUTS, N_FEATURES, N_OUTPUTS, NormStats,
    TrainingEnvelope, WindEstimator,
};
use rayon::prelude::*;
use sim_host::eval::replay::replay;
use sim_host::formats::flight_log::FlightLog;
use sim_host::formats::manifest::Manifest;
use std::path::{Path, PathBuf};

/// One frame's input row, model order: the 11 paper features, then the drag inversion.
pub type Features = [f32; MAX_INPUTS];

/// A physics-only host estimator (no weights): the drag inversion as the core runs it.
type PhysicsEstimator = WindEstimator<HOST_WINDOW, HOST_SCRATCH, &'static [f32]>;

/// Smallest feature or target deviation stored: a (nearly) constant column would otherwise
/// blow its normalised values up (and the core refuses a deviation of zero).
pub const MIN_STD: f32 = 1e-4;

/// A time step more than this fraction away from the log period starts a new segment.
const GAP_TOLERANCE: f64 = 0.1;

/// Why a dataset could not be used.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The manifest is missing or malformed.
    #[error("{path}: {message}")]
    Manifest {
        /// The manifest file.
        path: String,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// A flight log could not be read.
    #[error(transparent)]
    FlightLog(#[from] sim_host::formats::flight_log::FlightLogError),
    /// Two splits share a realization seed.
    #[error(
        "realization seed {seed} is in both {first} and {second}: splits must be separate realizations"
    )]
    SharedSeed {
        /// The seed.
        seed: u64,
        /// One split.
        first: String,
        /// The other.
        second: String,
    },
    /// A split yields no window.
    #[error("{0}: no flight with at least L + 1 = {1} contiguous samples")]
    Empty(String, usize),
}

/// One realization of a dataset, as its manifest records it.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightInfo {
    /// The flight-log file.
    pub file: PathBuf,
    /// Its seed (wind draw, turbulence, sensor noise).
    pub seed: u64,
    /// Its regime name (`low`, `moderate`, `high` for the synthetic atmosphere).
    pub regime: String,
    /// True when a vehicle left the atmosphere's domain during the flight.
    pub left_domain: bool,
}

/// Reads `dir/manifest.json` through sim-host's typed manifest.
pub fn read_manifest(dir: &Path) -> Result<Vec<FlightInfo>, DataError> {
    let path = dir.join(sim_host::dataset::MANIFEST);
    // The wind parameters are not needed here, so any realization source's manifest reads.
    let manifest = Manifest::<serde_json::Value>::read(&path).map_err(|e| DataError::Manifest {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(manifest
        .flights
        .iter()
        .map(|f| FlightInfo {
            file: dir.join(&f.file),
            seed: f.seed,
            regime: f.regime.clone(),
            left_domain: !f.summary.report.domain_exits.is_empty(),
        })
        .collect())
}

/// Reads one flight log (touch point with sim-host's flight-log reader).
pub fn read_flight_log(path: &Path) -> Result<FlightLog, DataError> {
    Ok(FlightLog::read(path)?)
}

/// One vehicle's contiguous run of samples: features and labels, sample by sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VehicleSeries {
    /// Index of the flight in its split.
    pub flight: usize,
    /// Vehicle index.
    pub uas: u32,
    /// Features of each sample.
    pub features: Vec<Features>,
    /// The paper's label of each sample: true wind after the centred 21-sample median.
    pub labels: Vec<[f32; N_OUTPUTS]>,
}

/// The contiguous series of every vehicle of one log, cut at time gaps and at frames the
/// drag inversion rejects (the core's window would not answer across them either). `params`
/// are the core's for the vehicle that flew
/// ([`sim_host::estimator_setup::estimator_params`]), at its log period.
pub fn series_of(log: &FlightLog, flight: usize, params: &EstimatorParams) -> Vec<VehicleSeries> {
    // The physics features exactly as the core computes them in flight, reset at gaps.
    let period = f64::from(params.physics.sample_period);
    let replayed = replay(log, period, || {
        Box::new(PhysicsEstimator::physics_only(params))
    });
    let mut out = Vec::new();
    let mut current = VehicleSeries::default();
    let mut t_prev = f64::NAN;
    // `replay` visits the rows in this order: each vehicle's rows in time order.
    let rows = log.vehicles().into_iter().flat_map(|uas| log.vehicle(uas));
    for (row, sample) in rows.zip(&replayed) {
        let new_vehicle = current.uas != row.uas || current.features.is_empty();
        let gap = t_prev.is_finite() && ((row.t - t_prev) / period - 1.0).abs() > GAP_TOLERANCE;
        let phys = sample.estimate.physics.to_array();
        let rejected = !phys.iter().all(|v| v.is_finite());
        if (new_vehicle || gap || rejected) && !current.features.is_empty() {
            out.push(std::mem::take(&mut current));
        }
        t_prev = row.t;
        if rejected {
            continue;
        }
        if current.features.is_empty() {
            current.flight = flight;
            current.uas = row.uas;
        }
        // The network sees the yaw-free tilt, exactly as the core computes it in flight.
        let paper = row.features().yaw_free(row.euler.yaw as f32).to_array();
        let mut features = [0.0f32; MAX_INPUTS];
        features[..N_FEATURES].copy_from_slice(&paper);
        features[N_FEATURES..].copy_from_slice(&phys);
        current.features.push(features);
        current
            .labels
            .push(sample.truth_filtered.to_array().map(|v| v as f32));
    }
    if !current.features.is_empty() {
        out.push(current);
    }
    out
}

/// The realizations of one split and their series.
#[derive(Clone, Debug, Default)]
pub struct Split {
    /// Name for messages (the directory).
    pub name: String,
    /// Realizations used.
    pub flights: Vec<FlightInfo>,
    /// Realizations left out because a vehicle left the domain.
    pub excluded: Vec<FlightInfo>,
    /// Every vehicle's contiguous series.
    pub series: Vec<VehicleSeries>,
    /// The core's parameters the physics features were computed with (the vehicle that
    /// flew); `trainer train` records their airframe for the blob.
    pub params: EstimatorParams,
}

impl Split {
    /// Loads the dataset in `dir`; with `exclude_left_domain`, realizations whose vehicles left
    /// the domain are set aside (counted in [`Split::excluded`]). `params`: the core's for the
    /// vehicle that flew the dataset.
    pub fn load(
        dir: &Path,
        exclude_left_domain: bool,
        params: &EstimatorParams,
    ) -> Result<Self, DataError> {
        let all = read_manifest(dir)?;
        let (excluded, flights): (Vec<_>, Vec<_>) = all
            .into_iter()
            .partition(|f| exclude_left_domain && f.left_domain);
        // Each log becomes its series at once: the parsed rows of every flight together
        // would need several times the memory of the features.
        let per_flight: Vec<Vec<VehicleSeries>> = flights
            .par_iter()
            .enumerate()
            .map(|(i, f)| Ok(series_of(&read_flight_log(&f.file)?, i, params)))
            .collect::<Result<_, DataError>>()?;
        let series = per_flight.into_iter().flatten().collect();
        Ok(Self {
            name: dir.display().to_string(),
            flights,
            excluded,
            series,
            params: *params,
        })
    }

    /// Window starts with stride `stride` over every series, each with a following label.
    pub fn windows(&self, window: usize, stride: usize) -> Vec<WindowRef> {
        let stride = stride.max(1);
        let mut out = Vec::new();
        for (s, series) in self.series.iter().enumerate() {
            let n = series.features.len();
            if n <= window {
                continue;
            }
            out.extend((0..n - window).step_by(stride).map(|start| WindowRef {
                series: s as u32,
                start: start as u32,
            }));
        }
        out
    }
}

/// Refuses splits that share a realization seed: the split is by realization, never by window.
pub fn check_disjoint(splits: &[&Split]) -> Result<(), DataError> {
    for (i, a) in splits.iter().enumerate() {
        for b in &splits[i + 1..] {
            let seeds = a.flights.iter().chain(&a.excluded).map(|f| f.seed);
            for seed in seeds {
                let in_b = b.flights.iter().chain(&b.excluded).any(|f| f.seed == seed);
                if in_b {
                    return Err(DataError::SharedSeed {
                        seed,
                        first: a.name.clone(),
                        second: b.name.clone(),
                    });
                }
            }
        }
    }
    Ok(())
}

/// One window: a series and the index of its first frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WindowRef {
    /// Index into [`Split::series`].
    pub series: u32,
    /// First frame; the target is the label at `start + L`.
    pub start: u32,
}

/// The network's target for the window whose label is sample `end` of `series`: the label
/// itself, or with `residual = Some(s)` its residual on the causal mean of the physics
/// features of the window's last `s` frames (`end - s .. end - 1`), as the core adds it back.
pub fn target_at(series: &VehicleSeries, end: usize, residual: Option<usize>) -> [f32; N_OUTPUTS] {
    let label = series.labels[end];
    let Some(s) = residual else {
        return label;
    };
    // Summed in f32, newest first, as the core sums the window's rows.
    let mut sum = [0.0f32; N_OUTPUTS];
    for row in series.features[end - s..end].iter().rev() {
        for (k, v) in sum.iter_mut().enumerate() {
            *v += row[N_FEATURES + k];
        }
    }
    let n = s as f32;
    std::array::from_fn(|k| label[k] - sum[k] / n)
}

/// The causal moving-average width (1..=`max` frames) of the physics features whose mean
/// over the last frames before a label has the least squared error against it on `split`
/// (the residual model's smoothing: it then starts from the best smoothed physics).
pub fn best_residual_smoothing(split: &Split, max: usize) -> usize {
    let max = max.max(1);
    let mut best = (f64::INFINITY, 1);
    for s in 1..=max {
        let mut sse = 0.0;
        for series in &split.series {
            for end in max..series.labels.len() {
                let r = target_at(series, end, Some(s));
                sse += r.iter().map(|v| f64::from(*v).powi(2)).sum::<f64>();
            }
        }
        if sse < best.0 {
            best = (sse, s);
        }
    }
    best.1
}

/// Z-score statistics over every sample of the training split (features, the physics slots
/// included) and every target (the label, or its residual with `residual`). With
/// `rotation_symmetric` (training with rotation augmentation), each horizontal pair (and the
/// tilt pair pitch/roll, the physics wind's N/E and the target's N/E) gets mean 0 and one
/// common deviation `sqrt((E[x^2] + E[y^2]) / 2)`: the statistics of the rotated data
/// averaged over all angles.
pub fn norm_stats(split: &Split, rotation_symmetric: bool, residual: Option<usize>) -> NormStats {
    let mut fs = Moments::<MAX_INPUTS>::default();
    let mut ts = Moments::<N_OUTPUTS>::default();
    let first = residual.unwrap_or(0);
    for s in &split.series {
        s.features.iter().for_each(|f| fs.add(f));
        for end in first..s.labels.len() {
            ts.add(&target_at(s, end, residual));
        }
    }
    let (mut fm, mut fsd) = fs.mean_std();
    let (mut tm, mut tsd) = ts.mean_std();
    if rotation_symmetric {
        for (a, b) in HORIZONTAL_PAIRS
            .into_iter()
            .chain([TILT_PAIR, PHYSICS_PAIR])
        {
            fs.symmetrise(a, b, &mut fm, &mut fsd);
        }
        ts.symmetrise(0, 1, &mut tm, &mut tsd);
    }
    NormStats {
        feature_mean: fm,
        feature_std: fsd.map(|s| s.max(MIN_STD)),
        target_mean: tm,
        target_std: tsd.map(|s| s.max(MIN_STD)),
    }
}

/// Half-width added on each side of the training range, as a fraction of its width: test
/// flights stray a little beyond the training flights without leaving what was learned.
pub const ENVELOPE_MARGIN: f32 = 0.25;

/// The training envelope of the first `inputs` features after normalisation with `norm`
/// (the blob's [`TrainingEnvelope`]), widened by [`ENVELOPE_MARGIN`]. With rotation
/// augmentation a horizontal pair was seen at every angle: both get `[-r, r]` with `r` the
/// largest normalised radius of the pair (the tilt pair likewise); features beyond `inputs`
/// stay unbounded.
pub fn training_envelope(
    split: &Split,
    norm: &NormStats,
    inputs: usize,
    rotation_symmetric: bool,
) -> TrainingEnvelope {
    let mut env = TrainingEnvelope::UNBOUNDED;
    let (mut lo, mut hi) = ([f32::INFINITY; MAX_INPUTS], [f32::NEG_INFINITY; MAX_INPUTS]);
    let pairs: Vec<(usize, usize)> = HORIZONTAL_PAIRS
        .into_iter()
        .chain([TILT_PAIR, PHYSICS_PAIR])
        .filter(|(a, b)| *a < inputs && *b < inputs)
        .collect();
    let mut radius = vec![0.0f32; pairs.len()];
    let mut z = [0.0f32; MAX_INPUTS];
    for s in &split.series {
        for f in &s.features {
            norm.normalise_into(f, &mut z);
            for k in 0..inputs {
                lo[k] = lo[k].min(z[k]);
                hi[k] = hi[k].max(z[k]);
            }
            for (r, (a, b)) in radius.iter_mut().zip(&pairs) {
                *r = r.max(z[*a].hypot(z[*b]));
            }
        }
    }
    if rotation_symmetric {
        for (r, (a, b)) in radius.iter().zip(&pairs) {
            for k in [*a, *b] {
                lo[k] = -r;
                hi[k] = *r;
            }
        }
    }
    for k in 0..inputs {
        if lo[k].is_finite() && hi[k].is_finite() {
            let margin = ENVELOPE_MARGIN * (hi[k] - lo[k]).max(MIN_STD);
            env.min[k] = lo[k] - margin;
            env.max[k] = hi[k] + margin;
        }
    }
    env
}

#[derive(Clone, Copy)]
struct Moments<const N: usize> {
    n: f64,
    sum: [f64; N],
    sum2: [f64; N],
}

impl<const N: usize> Default for Moments<N> {
    fn default() -> Self {
        Self {
            n: 0.0,
            sum: [0.0; N],
            sum2: [0.0; N],
        }
    }
}

impl<const N: usize> Moments<N> {
    fn add(&mut self, x: &[f32; N]) {
        self.n += 1.0;
        for ((s, s2), &v) in self.sum.iter_mut().zip(&mut self.sum2).zip(x) {
            let v = f64::from(v);
            *s += v;
            *s2 += v * v;
        }
    }

    fn mean_std(&self) -> ([f32; N], [f32; N]) {
        let n = self.n.max(1.0);
        let mean: [f64; N] = std::array::from_fn(|k| self.sum[k] / n);
        let std = std::array::from_fn(|k| (self.sum2[k] / n - mean[k] * mean[k]).max(0.0).sqrt());
        (mean.map(|m| m as f32), std.map(|s: f64| s as f32))
    }

    fn symmetrise(&self, a: usize, b: usize, mean: &mut [f32; N], std: &mut [f32; N]) {
        let n = self.n.max(1.0);
        let s = ((self.sum2[a] + self.sum2[b]) / (2.0 * n)).sqrt() as f32;
        mean[a] = 0.0;
        mean[b] = 0.0;
        std[a] = s;
        std[b] = s;
    }
}

/// A batch for the model: the window as one `[B, inputs]` tensor per time step (oldest first)
/// and the normalised targets `[B, 3]`.
#[derive(Clone, Debug)]
pub struct WindowBatch {
    /// `L` tensors `[B, inputs]` of normalised features.
    pub steps: Vec<Tensor<2>>,
    /// Normalised targets, `[B, 3]`.
    pub targets: Tensor<2>,
}

/// Builds batches from a split: gathers windows, rotates them (augmentation), normalises
/// them exactly as the core does (`(x - mean) / std` in f32).
pub struct WindowBatcher<'a> {
    /// The split the windows index.
    pub split: &'a Split,
    /// The statistics.
    pub norm: NormStats,
    /// Window length L.
    pub window: usize,
    /// Features the model reads (the first `inputs` of each row: 11 or 14).
    pub inputs: usize,
    /// The residual model's smoothing ([`target_at`]); `None` for the wind itself.
    pub residual: Option<usize>,
}

impl WindowBatcher<'_> {
    /// The batch of `windows`, each rotated by its angle in `angles` (none: no rotation).
    pub fn batch(
        &self,
        windows: &[WindowRef],
        angles: Option<&[f64]>,
        device: &Device,
    ) -> WindowBatch {
        let b = windows.len();
        let width = self.inputs;
        let mut steps = vec![Vec::with_capacity(b * width); self.window];
        let mut targets = Vec::with_capacity(b * N_OUTPUTS);
        let mut normalised = [0.0f32; MAX_INPUTS];
        for (i, w) in windows.iter().enumerate() {
            let s = &self.split.series[w.series as usize];
            let start = w.start as usize;
            let rot = angles.map(|a| HorizontalRotation::new(a[i]));
            for (t, step) in steps.iter_mut().enumerate() {
                let f = &s.features[start + t];
                let f = rot.map_or(*f, |r| r.row(f));
                self.norm.normalise_into(&f, &mut normalised);
                step.extend_from_slice(&normalised[..width]);
            }
            let y = target_at(s, start + self.window, self.residual);
            let y = rot.map_or(y, |r| r.wind(&y));
            let stats = self.norm.target_mean.iter().zip(&self.norm.target_std);
            targets.extend(y.iter().zip(stats).map(|(v, (m, s))| (v - m) / s));
        }
        WindowBatch {
            steps: steps
                .into_iter()
                .map(|v| Tensor::from_data(TensorData::new(v, [b, width]), device))
                .collect(),
            targets: Tensor::from_data(TensorData::new(targets, [b, N_OUTPUTS]), device),
        }
    }
}
