//! Training of [`WindLstm`]: weighted MSE (1, 1, 0.3), Adam with gradient-norm clipping,
//! reduce-on-plateau learning rate, early stopping on the validation loss, a checkpoint each
//! epoch with `--resume`, and the loss curve as CSV.
//!
//! A run directory holds `config.json` (written first), `norm.json` (the training split's
//! statistics), `model.bpk` (the best validation epoch), `loss_curve.csv` and `checkpoint/`
//! (the last epoch's model, optimizer and [`RunState`]), and `loss_curve.png` (the paper's
//! Figure 6, drawn by `sim_host::figure` from the same history).

use crate::data::{
    Split, WindowBatch, WindowBatcher, WindowRef, check_disjoint, norm_stats, training_envelope,
};
use crate::model::{WindLstm, WindLstmConfig};
use anyhow::{Context, Result, bail};
use burn::config::Config;
use burn::module::Module;
use burn::optim::grad_clipping::GradientClippingConfig;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::store::ModuleRecord;
use burn::tensor::{Device, Tensor, TensorData};
use estimator_core::{FeatureSet, ModelMeta, NormStats, Target, TrainedFor, TrainingEnvelope};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use sim_host::output::write_atomic;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The compute device: burn's pure-Rust `flex` CPU backend. The one switch for a GPU user
/// (with the matching burn feature in the workspace `Cargo.toml`).
pub fn device() -> Device {
    Device::flex()
}

/// Everything a training run is configured with; saved as `config.json`.
#[derive(Config, Debug)]
pub struct TrainingConfig {
    /// The network.
    pub model: WindLstmConfig,
    /// Epochs at most.
    #[config(default = 40)]
    pub epochs: usize,
    /// Windows per batch.
    #[config(default = 256)]
    pub batch_size: usize,
    /// Initial learning rate.
    #[config(default = 2e-3)]
    pub lr: f64,
    /// Seed of initialisation, shuffling, subsampling and rotations.
    #[config(default = 42)]
    pub seed: u64,
    /// Frames between consecutive training windows.
    #[config(default = 10)]
    pub stride: usize,
    /// Frames between consecutive validation windows.
    #[config(default = 20)]
    pub val_stride: usize,
    /// Training windows drawn per epoch (all when `None`).
    pub windows_per_epoch: Option<usize>,
    /// Rotate each training window by a random angle about the vertical.
    #[config(default = true)]
    pub augment_rotation: bool,
    /// Loss weights of (U_N, U_E, U_D).
    #[config(default = "[1.0, 1.0, 0.3]")]
    pub loss_weights: [f32; 3],
    /// Largest global gradient norm.
    #[config(default = 1.0)]
    pub grad_clip_norm: f32,
    /// Epochs without validation improvement before the learning rate is multiplied by
    /// `plateau_factor`.
    #[config(default = 2)]
    pub plateau_patience: usize,
    /// Learning-rate factor on a plateau.
    #[config(default = 0.5)]
    pub plateau_factor: f64,
    /// Smallest learning rate.
    #[config(default = 1e-5)]
    pub min_lr: f64,
    /// Epochs without validation improvement before training stops.
    #[config(default = 6)]
    pub early_stop_patience: usize,
    /// The hybrid: the network reads the drag inversion too (`model.inputs` = 14) and
    /// predicts the label's residual on the physics features' causal mean over the window's
    /// last `residual_smoothing` frames. `None`: the paper's wind target.
    pub residual_smoothing: Option<usize>,
    /// Wall-clock budget, minutes: no epoch starts after it is spent (the size study trains
    /// every model for the same budget). `None`: no budget.
    pub max_minutes: Option<f64>,
}

impl TrainingConfig {
    /// What the blob will declare the model to mean: features, target, label, envelope.
    pub fn meta(&self, envelope: TrainingEnvelope) -> Result<ModelMeta> {
        let window = u16::try_from(self.model.window)?;
        let mut meta = ModelMeta::paper(window);
        meta.features = match self.model.inputs {
            n if n == FeatureSet::Paper.inputs() => FeatureSet::Paper,
            n if n == FeatureSet::PaperWithPhysics.inputs() => FeatureSet::PaperWithPhysics,
            n => bail!(
                "model.inputs = {n}: expected {} (the paper's features) or {} (with the drag inversion)",
                FeatureSet::Paper.inputs(),
                FeatureSet::PaperWithPhysics.inputs()
            ),
        };
        if let Some(s) = self.residual_smoothing {
            meta.target = Target::ResidualOnPhysics {
                smoothing: u16::try_from(s)?,
            };
        }
        meta.envelope = envelope;
        meta.check(window)
            .map_err(|e| anyhow::anyhow!("model meaning: {e}"))?;
        Ok(meta)
    }
}

/// Where a run stands after an epoch; saved in `checkpoint/state.json`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RunState {
    /// Epochs completed.
    pub epochs_done: usize,
    /// Current learning rate.
    pub lr: f64,
    /// Best validation loss so far.
    pub best_val: f64,
    /// Epoch of the best validation loss (1-based).
    pub best_epoch: usize,
    /// Epochs since the best validation loss.
    pub since_best: usize,
    /// Epochs since the last improvement or learning-rate reduction.
    pub since_plateau: usize,
    /// One row per epoch.
    pub history: Vec<EpochRecord>,
}

/// One epoch's losses.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EpochRecord {
    /// Epoch (1-based).
    pub epoch: usize,
    /// Mean weighted MSE over the epoch's training batches (normalised units).
    pub train_loss: f64,
    /// Weighted MSE over the validation windows.
    pub val_loss: f64,
    /// Learning rate used.
    pub lr: f64,
    /// Training windows per second over the epoch.
    pub windows_per_s: f64,
}

/// Files of a run directory.
pub struct RunDir(pub PathBuf);

impl RunDir {
    /// `config.json`.
    pub fn config(&self) -> PathBuf {
        self.0.join("config.json")
    }
    /// `norm.json`.
    pub fn norm(&self) -> PathBuf {
        self.0.join("norm.json")
    }
    /// The best model's record.
    pub fn model(&self) -> PathBuf {
        self.0.join("model.bpk")
    }
    /// `envelope.json`: the training envelope (normalised feature ranges).
    pub fn envelope(&self) -> PathBuf {
        self.0.join("envelope.json")
    }
    /// `trained_for.json`: the airframe and log period the physics features were computed
    /// with (the blob records them).
    pub fn trained_for(&self) -> PathBuf {
        self.0.join("trained_for.json")
    }
    /// `loss_curve.csv`.
    pub fn loss_curve(&self) -> PathBuf {
        self.0.join("loss_curve.csv")
    }
    fn checkpoint(&self, name: &str) -> PathBuf {
        self.0.join("checkpoint").join(name)
    }
}

/// Reads a run's configuration.
pub fn load_config(run: &RunDir) -> Result<TrainingConfig> {
    TrainingConfig::load(run.config())
        .map_err(|e| anyhow::anyhow!("{}: {e}", run.config().display()))
}

/// Reads a run's normalisation statistics.
pub fn load_norm(run: &RunDir) -> Result<NormStats> {
    let text = std::fs::read_to_string(run.norm())
        .with_context(|| format!("reading {}", run.norm().display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", run.norm().display()))
}

/// Reads the airframe and log period a run trained for (runs from before the file existed
/// all trained on datasets of the paper's airframe at 10 Hz).
pub fn load_trained_for(run: &RunDir) -> Result<TrainedFor> {
    let path = run.trained_for();
    if !path.exists() {
        return Ok(TrainedFor::PAPER);
    }
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// Reads a run's training envelope (runs from before the envelope existed: unbounded).
pub fn load_envelope(run: &RunDir) -> Result<TrainingEnvelope> {
    let path = run.envelope();
    if !path.exists() {
        return Ok(TrainingEnvelope::UNBOUNDED);
    }
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let e: EnvelopeFile =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    Ok(TrainingEnvelope {
        min: e.min,
        max: e.max,
    })
}

/// `envelope.json` (the core's envelope type has no serde: it is a no_std blob field).
#[derive(Serialize, Deserialize)]
struct EnvelopeFile {
    min: [f32; estimator_core::MAX_INPUTS],
    max: [f32; estimator_core::MAX_INPUTS],
}

/// Reads a run's best model.
pub fn load_model(run: &RunDir, config: &WindLstmConfig, device: &Device) -> Result<WindLstm> {
    let record = ModuleRecord::load(run.model())
        .map_err(|e| anyhow::anyhow!("{}: {e}", run.model().display()))?;
    config
        .init(device)
        .try_load_record(record)
        .map_err(|e| anyhow::anyhow!("{}: {e}", run.model().display()))
}

/// A seeded SplitMix64 stream for shuffling, subsampling and rotation angles.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        sim_host::seed::derive(self.0, 0)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Weighted MSE `mean(w_k (p_k - y_k)^2)` over batch and components.
pub fn weighted_mse(pred: Tensor<2>, target: Tensor<2>, weights: &[f32; 3]) -> Tensor<1> {
    let w = Tensor::<2>::from_data(TensorData::new(weights.to_vec(), [1, 3]), &pred.device());
    let d = pred - target;
    (d.clone() * d * w).mean()
}

/// What [`train`] returns.
pub struct TrainOutcome {
    /// The state after the last epoch.
    pub state: RunState,
    /// Training realizations used, and those excluded because a vehicle left the domain.
    pub train_flights: (usize, usize),
    /// Training and validation windows.
    pub windows: (usize, usize),
}

/// Trains on `train`, validating on `val`, into `out`. With `resume`, continues the run in
/// `out` from its checkpoint (its saved configuration wins over `config`, except `epochs`
/// and `max_minutes`).
pub fn train(
    train: &Split,
    val: &Split,
    out: &Path,
    mut config: TrainingConfig,
    resume: bool,
    device: &Device,
    quiet: bool,
) -> Result<TrainOutcome> {
    check_disjoint(&[train, val])?;
    let device = &device.clone().autodiff();
    let run = RunDir(out.to_path_buf());
    std::fs::create_dir_all(out.join("checkpoint"))
        .with_context(|| format!("creating {}", out.display()))?;
    let window = config.model.window;
    let (model, mut optim, mut state, norm) = if resume {
        let (epochs, budget) = (config.epochs, config.max_minutes);
        config = load_config(&run)?;
        config.epochs = epochs;
        config.max_minutes = budget;
        let norm = load_norm(&run)?;
        let (model, optim, state) = resume_from(&run, &config, device)?;
        (model, optim, state, norm)
    } else {
        // Refuse a meaning the blob cannot carry before any work.
        config.meta(TrainingEnvelope::UNBOUNDED)?;
        write_atomic(&run.config(), config.to_string().as_bytes())
            .with_context(|| format!("writing {}", run.config().display()))?;
        let mut norm = norm_stats(train, config.augment_rotation, config.residual_smoothing);
        // Slots the model does not read keep the identity statistics.
        for k in config.model.inputs..estimator_core::MAX_INPUTS {
            norm.feature_mean[k] = 0.0;
            norm.feature_std[k] = 1.0;
        }
        let json = serde_json::to_vec_pretty(&norm)?;
        write_atomic(&run.norm(), &json)
            .with_context(|| format!("writing {}", run.norm().display()))?;
        let env = training_envelope(train, &norm, config.model.inputs, config.augment_rotation);
        let json = serde_json::to_vec_pretty(&EnvelopeFile {
            min: env.min,
            max: env.max,
        })?;
        write_atomic(&run.envelope(), &json)
            .with_context(|| format!("writing {}", run.envelope().display()))?;
        if train.params.physics != val.params.physics {
            bail!(
                "{} and {} were loaded for different vehicles: give both the same --config",
                train.name,
                val.name
            );
        }
        let json = serde_json::to_vec_pretty(&TrainedFor::of(&train.params.physics))?;
        write_atomic(&run.trained_for(), &json)
            .with_context(|| format!("writing {}", run.trained_for().display()))?;
        device.seed(config.seed);
        let model = config.model.init(device);
        let state = RunState {
            lr: config.lr,
            best_val: f64::INFINITY,
            ..RunState::default()
        };
        (model, adam(&config), state, norm)
    };
    let mut model = model;
    let train_windows = train.windows(window, config.stride);
    let val_windows = val.windows(window, config.val_stride);
    if train_windows.is_empty() {
        bail!(crate::data::DataError::Empty(
            train.name.clone(),
            window + 1
        ));
    }
    if val_windows.is_empty() {
        bail!(crate::data::DataError::Empty(val.name.clone(), window + 1));
    }
    let batcher = WindowBatcher {
        split: train,
        norm,
        window,
        inputs: config.model.inputs,
        residual: config.residual_smoothing,
    };
    let val_batcher = WindowBatcher {
        split: val,
        norm,
        window,
        inputs: config.model.inputs,
        residual: config.residual_smoothing,
    };
    let inner = device.clone().inner();
    let val_batches: Vec<WindowBatch> = val_windows
        .chunks(config.batch_size)
        .map(|c| val_batcher.batch(c, None, &inner))
        .collect();

    let budget_start = Instant::now();
    let within_budget = || {
        config
            .max_minutes
            .is_none_or(|m| budget_start.elapsed().as_secs_f64() < 60.0 * m)
    };
    while state.epochs_done < config.epochs
        && state.since_best < config.early_stop_patience
        && within_budget()
    {
        let epoch = state.epochs_done + 1;
        let mut rng = Rng(sim_host::seed::derive(config.seed, 1000 + epoch as u64));
        let mut order = train_windows.clone();
        shuffle(&mut order, &mut rng);
        if let Some(n) = config.windows_per_epoch {
            order.truncate(n);
        }
        let bar = progress(order.len(), epoch, config.epochs, quiet)?;
        let started = Instant::now();
        let (mut sum, mut batches) = (0.0, 0usize);
        for chunk in order.chunks(config.batch_size) {
            let angles: Option<Vec<f64>> = config.augment_rotation.then(|| {
                chunk
                    .iter()
                    .map(|_| std::f64::consts::TAU * rng.unit())
                    .collect()
            });
            let batch = batcher.batch(chunk, angles.as_deref(), device);
            let loss = weighted_mse(
                model.forward(&batch.steps),
                batch.targets,
                &config.loss_weights,
            );
            let value = f64::from(loss.clone().into_scalar::<f32>());
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            model = optim.step(state.lr, model, grads);
            sum += value;
            batches += 1;
            bar.inc(chunk.len() as u64);
            bar.set_message(format!("train {:.4}", sum / batches as f64));
        }
        let windows_per_s = order.len() as f64 / started.elapsed().as_secs_f64();
        let val_loss = validate(&model, &val_batches, &config.loss_weights);
        let train_loss = sum / batches.max(1) as f64;
        let line = format!(
            "train {train_loss:.4} val {val_loss:.4} lr {:.1e} ({windows_per_s:.0} windows/s)",
            state.lr
        );
        if bar.is_hidden() && !quiet {
            // Not a terminal (a log file): one line per epoch instead of the bar.
            eprintln!("epoch {epoch}/{}: {line}", config.epochs);
        }
        bar.finish_with_message(line);
        state.history.push(EpochRecord {
            epoch,
            train_loss,
            val_loss,
            lr: state.lr,
            windows_per_s,
        });
        state.epochs_done = epoch;
        if val_loss < state.best_val {
            state.best_val = val_loss;
            state.best_epoch = epoch;
            state.since_best = 0;
            state.since_plateau = 0;
            save_record(model.clone(), &run.model())?;
        } else {
            state.since_best += 1;
            state.since_plateau += 1;
            if state.since_plateau >= config.plateau_patience {
                state.lr = (state.lr * config.plateau_factor).max(config.min_lr);
                state.since_plateau = 0;
            }
        }
        save_checkpoint(&run, &model, &optim, &state)?;
        write_loss_curve(&run.loss_curve(), &state.history)?;
    }
    Ok(TrainOutcome {
        state,
        train_flights: (train.flights.len(), train.excluded.len()),
        windows: (train_windows.len(), val_windows.len()),
    })
}

fn adam(config: &TrainingConfig) -> ModuleOptimizer {
    AdamConfig::new()
        .with_grad_clipping(Some(GradientClippingConfig::Norm(config.grad_clip_norm)))
        .init()
}

fn resume_from(
    run: &RunDir,
    config: &TrainingConfig,
    device: &Device,
) -> Result<(WindLstm, ModuleOptimizer, RunState)> {
    let path = run.checkpoint("state.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("--resume: no checkpoint state {}", path.display()))?;
    let state: RunState =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let model_path = run.checkpoint("model.bpk");
    let record = ModuleRecord::load(&model_path)
        .map_err(|e| anyhow::anyhow!("{}: {e}", model_path.display()))?;
    let model = config
        .model
        .init(device)
        .try_load_record(record)
        .map_err(|e| anyhow::anyhow!("{}: {e}", model_path.display()))?;
    let optim_path = run.checkpoint("optim.bpk");
    let optim = adam(config)
        .load(&optim_path)
        .map_err(|e| anyhow::anyhow!("{}: {e}", optim_path.display()))?;
    Ok((model, optim, state))
}

fn save_record(model: WindLstm, path: &Path) -> Result<()> {
    model
        .into_record()
        .save(path)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}

fn save_checkpoint(
    run: &RunDir,
    model: &WindLstm,
    optim: &ModuleOptimizer,
    state: &RunState,
) -> Result<()> {
    save_record(model.clone(), &run.checkpoint("model.bpk"))?;
    let optim_path = run.checkpoint("optim.bpk");
    optim
        .save(&optim_path)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", optim_path.display()))?;
    // The state is written last: a checkpoint is complete when its state names its epoch.
    let path = run.checkpoint("state.json");
    write_atomic(&path, &serde_json::to_vec_pretty(state)?)
        .with_context(|| format!("writing {}", path.display()))
}

/// Mean weighted MSE of `model` (in evaluation mode) over `batches`, weighted by batch size.
pub fn validate(model: &WindLstm, batches: &[WindowBatch], weights: &[f32; 3]) -> f64 {
    let model = model.valid();
    let (mut sum, mut n) = (0.0, 0usize);
    for b in batches {
        let rows = b.targets.dims()[0];
        let loss = weighted_mse(model.forward(&b.steps), b.targets.clone(), weights);
        sum += f64::from(loss.into_scalar::<f32>()) * rows as f64;
        n += rows;
    }
    sum / n.max(1) as f64
}

fn shuffle(v: &mut [WindowRef], rng: &mut Rng) {
    for i in (1..v.len()).rev() {
        v.swap(i, rng.below(i + 1));
    }
}

fn progress(len: usize, epoch: usize, epochs: usize, quiet: bool) -> Result<ProgressBar> {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "epoch {epoch}/{epochs} {{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {{msg}}"
        ))?
        .progress_chars("=> "),
    );
    Ok(bar)
}

/// Writes `loss_curve.csv` and, beside it, `loss_curve.png` (train and validation loss per
/// epoch, log scale).
fn write_loss_curve(path: &Path, history: &[EpochRecord]) -> Result<()> {
    let train: Vec<(f64, f64)> = history
        .iter()
        .map(|r| (r.epoch as f64, r.train_loss))
        .collect();
    let val: Vec<(f64, f64)> = history
        .iter()
        .map(|r| (r.epoch as f64, r.val_loss))
        .collect();
    if !history.is_empty() {
        sim_host::figure::write_line_chart(
            &path.with_extension("png"),
            &sim_host::figure::LineChart {
                title: "Bi-LSTM training: weighted MSE (normalised units)",
                x_label: "epoch",
                y_label: "loss",
                log_y: true,
                series: vec![
                    sim_host::figure::Curve {
                        name: "train",
                        points: &train,
                    },
                    sim_host::figure::Curve {
                        name: "validation",
                        points: &val,
                    },
                ],
            },
        )?;
    }
    let mut s = String::from("epoch,train_loss,val_loss,lr,windows_per_s\n");
    for r in history {
        s.push_str(&format!(
            "{},{},{},{},{:.1}\n",
            r.epoch, r.train_loss, r.val_loss, r.lr, r.windows_per_s
        ));
    }
    write_atomic(path, s.as_bytes()).with_context(|| format!("writing {}", path.display()))
}
