//! The training loop: seeded Adam with an exponential learning-rate decay over fresh data and
//! collocation batches each step, an optional L-BFGS finish on one fixed larger batch, a
//! progress bar and a loss-curve CSV.
//!
//! The loss-curve PNG comes from sim-host's figure module once it is merged (one call on the
//! CSV written here).

use sim_host::figure::{Curve, LineChart, write_line_chart};
use std::io::Write;
use std::path::Path;

use anyhow::Context;
use burn::config::Config;
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, LBFGSConfig, LineSearchFn};
use burn::tensor::{Device, Tensor, TensorData};
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sim_host::output::AtomicFile;

use crate::baseline::{HeightProfile, MeanFit, ProfileOf};
use crate::data::{CollocationSampler, Observation, Scaling, unit};
use crate::loss::{Batch, LossConfig, LossTerms, loss};
use crate::model::{MeanBranch, PinnConfig, WindPinn, input_tensor};

/// Everything a training run is made of; saved with the run.
#[derive(Config, Debug)]
pub struct TrainConfig {
    /// The network.
    pub model: PinnConfig,
    /// The loss.
    pub loss: LossConfig,
    /// Adam steps.
    #[config(default = 1500)]
    pub steps: usize,
    /// Learning rate at the first step.
    #[config(default = 3e-3)]
    pub lr: f64,
    /// Learning rate at the last step (exponential decay in between).
    #[config(default = 1e-4)]
    pub lr_end: f64,
    /// Observations per step (all of them when fewer).
    #[config(default = 2048)]
    pub data_batch: usize,
    /// Collocation points per step.
    #[config(default = 2048)]
    pub colloc_batch: usize,
    /// Height bin of the mean profile that advects the turbulence in the Taylor residual, m.
    #[config(default = 20.0)]
    pub profile_bin_m: f64,
    /// Height whose profile wind advects the turbulence everywhere in the Taylor residual, m
    /// (frozen turbulence carried by one convective velocity); 0: each height's own profile
    /// wind (the default).
    #[config(default = 0.0)]
    pub taylor_advection_height_m: f64,
    /// Iterations of an L-BFGS finish (strong-Wolfe line search) after Adam, on one fixed
    /// batch of `LBFGS_BATCH_FACTOR` x the Adam batches (0: none).
    #[config(default = 0)]
    pub lbfgs_iters: usize,
    /// Seed of the weights, the batches and the collocation points.
    #[config(default = 1)]
    pub seed: u64,
}

/// The L-BFGS finish trains on one batch this many times the Adam batches: its objective must
/// stay fixed across its line searches, so the batch is drawn once and made larger instead.
pub const LBFGS_BATCH_FACTOR: usize = 4;

/// The backend switch: the pure-Rust CPU `flex` device (a GPU build changes this one line).
pub fn device() -> Device {
    Device::flex()
}

/// A trained network and its loss history.
pub struct Trained {
    /// The network, in inference mode.
    pub model: WindPinn,
    /// Loss terms per step.
    pub history: Vec<LossTerms>,
    /// The mean branch alone at its least-squares fit through the observations (None for an
    /// MLP branch, no branch, or too few heights).
    pub mean_fit: Option<MeanFit>,
}

/// Trains a network on `obs` over `scaling`'s window. With `loss_csv`, writes the loss curve
/// there; `progress` shows a bar on stderr.
pub fn train(
    obs: &[Observation],
    scaling: &Scaling,
    cfg: &TrainConfig,
    loss_csv: Option<&Path>,
    progress: bool,
) -> anyhow::Result<Trained> {
    anyhow::ensure!(!obs.is_empty(), "no observations to train on");
    anyhow::ensure!(
        cfg.loss.lambda_turbulence == 0.0 || cfg.model.has_mean_branch(),
        "lambda_turbulence {} needs the model's mean branch (`--mean-branch` other than none): \
         without one the prior would pull the whole field to zero",
        cfg.loss.lambda_turbulence
    );
    if let Some(b) = cfg.model.mean {
        b.check()
            .map_err(|e| anyhow::anyhow!("mean branch {b:?}: {e}"))?;
    }
    let device = device().autodiff();
    device.seed(cfg.seed);
    let (mean, scale) = output_scaling(obs);
    let mut model = cfg.model.init(mean, scale, &device);
    // The mean branch alone at its least-squares fit: the power law's start, and the
    // report's reference for what training adds.
    let mean_fit = MeanFit::of(obs, &cfg.model, scaling);
    if cfg.model.mean == Some(MeanBranch::PowerLaw) {
        let fit = match &mean_fit {
            Some(MeanFit::PowerLaw(p)) => Some(p),
            _ => None,
        };
        model = model.start_mean_at_power_law([scaling.mean[2], scaling.std[2]], fit);
    } else if cfg.model.legendre_degree() > 0 {
        let z: Vec<f32> = obs
            .iter()
            .map(|o| scaling.input(o.north, o.east, o.height, o.t)[2])
            .collect();
        let wind: Vec<[f64; 3]> = obs.iter().map(|o| o.wind.to_array()).collect();
        model = model.start_mean_at_profile(&z, &wind, &observation_weights(obs));
    }
    let mut optim = AdamConfig::new().init();
    let tangents = scaling.input_tangents();
    let profile = HeightProfile::new(
        obs,
        ProfileOf::Observed,
        scaling.window.height[0],
        cfg.profile_bin_m,
    );
    let mut batches = BatchSource {
        obs,
        scaling,
        cfg,
        profile,
        rng: Xoshiro256PlusPlus::seed_from_u64(cfg.seed ^ 0x5eed_da7a),
        colloc: CollocationSampler::new(scaling.window, cfg.seed ^ 0x00c0_110c),
        device: device.clone(),
    };

    let bar = if progress {
        ProgressBar::new(cfg.steps as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps, {elapsed} ({eta} left) {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut history = Vec::with_capacity(cfg.steps);
    let decay = (cfg.lr_end / cfg.lr).ln() / (cfg.steps.max(2) - 1) as f64;
    for step in 0..cfg.steps {
        let lr = cfg.lr * (decay * step as f64).exp();
        let batch = batches.draw(cfg.data_batch, cfg.colloc_batch);
        let (total, terms) = loss(&model, &batch, &tangents, &cfg.loss);
        let grads = GradientsParams::from_grads(total.backward(), &model);
        model = optim.step(lr, model, grads);
        if step % 10 == 0 {
            bar.set_message(format!(
                "loss {:.4} (data {:.4}, div {:.4}, smooth {:.4}, taylor {:.4}, turbulence {:.4})",
                terms.total, terms.data, terms.div, terms.smooth, terms.taylor, terms.turbulence
            ));
        }
        bar.inc(1);
        history.push(terms);
    }
    if cfg.lbfgs_iters > 0 {
        let f = LBFGS_BATCH_FACTOR;
        let batch = batches.draw(cfg.data_batch * f, cfg.colloc_batch * f);
        let mut lbfgs = LBFGSConfig::new()
            .with_max_iter(cfg.lbfgs_iters)
            .with_line_search_fn(LineSearchFn::StrongWolfe)
            .init();
        bar.set_message("L-BFGS finish");
        let (finished, _) = lbfgs.step(1.0, model, |m: WindPinn| {
            let (total, terms) = loss(&m, &batch, &tangents, &cfg.loss);
            history.push(terms);
            (
                terms.total,
                GradientsParams::from_grads(total.backward(), &m),
            )
        });
        model = finished;
    }
    bar.finish();
    if let Some(path) = loss_csv {
        write_loss_csv(path, cfg, &history)?;
    }
    Ok(Trained {
        model: model.valid(),
        history,
        mean_fit,
    })
}

/// U = mean + scale * net: the observations' mean and standard deviation per component.
fn output_scaling(obs: &[Observation]) -> ([f64; 3], [f64; 3]) {
    let n = obs.len() as f64;
    let mean: [f64; 3] =
        std::array::from_fn(|c| obs.iter().map(|o| o.wind.to_array()[c]).sum::<f64>() / n);
    let scale = std::array::from_fn(|c| {
        let var = obs
            .iter()
            .map(|o| (o.wind.to_array()[c] - mean[c]).powi(2))
            .sum::<f64>()
            / n;
        var.sqrt().max(0.1)
    });
    (mean, scale)
}

/// Where the training batches come from: the observations, the collocation sampler and the
/// seeded draws between them.
struct BatchSource<'a> {
    obs: &'a [Observation],
    scaling: &'a Scaling,
    cfg: &'a TrainConfig,
    /// The mean profile that advects the turbulence in the Taylor residual.
    profile: HeightProfile,
    rng: Xoshiro256PlusPlus,
    colloc: CollocationSampler,
    device: Device,
}

impl BatchSource<'_> {
    /// The next batch: `n_data` observations (all of them when fewer) and `n_colloc`
    /// collocation points.
    fn draw(&mut self, n_data: usize, n_colloc: usize) -> Batch {
        let (obs, cfg, device) = (self.obs, self.cfg, &self.device);
        let rng = &mut self.rng;
        let picked: Vec<&Observation> = if obs.len() <= n_data {
            obs.iter().collect()
        } else {
            (0..n_data)
                .map(|_| &obs[((unit(rng) * obs.len() as f64) as usize).min(obs.len() - 1)])
                .collect()
        };
        let pts: Vec<[f64; 4]> = picked
            .iter()
            .map(|o| [o.north, o.east, o.height, o.t])
            .collect();
        let y: Vec<f32> = picked
            .iter()
            .flat_map(|o| o.wind.to_array().map(|v| v as f32))
            .collect();
        let w = sigma_weights(&picked);
        let n = picked.len();
        let cp = self.colloc.draw(n_colloc);
        let low: Vec<f32> = cp
            .iter()
            .map(|p| f32::from(u8::from(p[2] < cfg.loss.smooth_below_m)))
            .collect();
        let low_fraction = low.iter().map(|&v| v as f64).sum::<f64>() / cp.len().max(1) as f64;
        let um: Vec<f32> = cp
            .iter()
            .flat_map(|p| {
                let h = cfg.taylor_advection_height_m;
                let w = self.profile.at(if h > 0.0 { h } else { p[2] });
                [w.n as f32, w.e as f32]
            })
            .collect();
        let m = cp.len();
        Batch {
            data_x: input_tensor(self.scaling, &pts, device),
            data_y: Tensor::from_data(TensorData::new(y, [n, 3]), device),
            data_w: Tensor::from_data(TensorData::new(w, [n, 3]), device),
            colloc_x: input_tensor(self.scaling, &cp, device),
            colloc_low: Tensor::from_data(TensorData::new(low, [m, 1]), device),
            low_fraction,
            colloc_mean: Tensor::from_data(TensorData::new(um, [m, 2]), device),
            mean_speed: self.profile.mean_speed(),
        }
    }
}

/// The data misfit's per-component weights of every observation (`sigma_weights` over
/// all of them), for the least-squares fits of the mean branch.
pub fn observation_weights(obs: &[Observation]) -> Vec<[f64; 3]> {
    sigma_weights(&obs.iter().collect::<Vec<_>>())
        .chunks_exact(3)
        .map(|w| [w[0], w[1], w[2]].map(f64::from))
        .collect()
}

/// 1/sigma^2 per component, normalised to mean 1 over the batch; ones where no sigma exists.
fn sigma_weights(picked: &[&Observation]) -> Vec<f32> {
    let raw: Vec<[f64; 3]> = picked
        .iter()
        .map(|o| match o.sigma {
            Some(s) => s.to_array().map(|v| 1.0 / (v * v).max(1e-6)),
            None => [1.0; 3],
        })
        .collect();
    let n = raw.len().max(1) as f64;
    let mean: [f64; 3] = std::array::from_fn(|c| raw.iter().map(|w| w[c]).sum::<f64>() / n);
    raw.iter()
        .flat_map(|w| std::array::from_fn::<f32, 3, _>(|c| (w[c] / mean[c]) as f32))
        .collect()
}

fn write_loss_csv(path: &Path, cfg: &TrainConfig, history: &[LossTerms]) -> anyhow::Result<()> {
    let io = || format!("cannot write {}", path.display());
    let mut f = AtomicFile::create(path).with_context(io)?;
    // One row per Adam step, then one per L-BFGS function evaluation (no learning rate).
    writeln!(f, "step,phase,lr,total,data,div,smooth,taylor,turbulence").with_context(io)?;
    let decay = (cfg.lr_end / cfg.lr).ln() / (cfg.steps.max(2) - 1) as f64;
    for (i, t) in history.iter().enumerate() {
        let (phase, lr) = if i < cfg.steps {
            ("adam", format!("{:.6e}", cfg.lr * (decay * i as f64).exp()))
        } else {
            ("lbfgs", String::new())
        };
        writeln!(
            f,
            "{i},{phase},{lr},{},{},{},{},{},{}",
            t.total, t.data, t.div, t.smooth, t.taylor, t.turbulence
        )
        .with_context(io)?;
    }
    f.commit().with_context(io)?;
    // Beside it, the curve as a figure (log scale): total and each term.
    let curve = |term: fn(&LossTerms) -> f64| -> Vec<(f64, f64)> {
        history
            .iter()
            .enumerate()
            .map(|(i, t)| (i as f64, term(t)))
            .filter(|(_, v)| *v > 0.0)
            .collect()
    };
    let terms = [
        ("total", curve(|t| t.total)),
        ("data", curve(|t| t.data)),
        ("divergence", curve(|t| t.div)),
        ("smoothness", curve(|t| t.smooth)),
        ("Taylor", curve(|t| t.taylor)),
        ("turbulence", curve(|t| t.turbulence)),
    ];
    let series = terms
        .iter()
        .filter(|(_, p)| !p.is_empty())
        .map(|(name, points)| Curve { name, points })
        .collect();
    write_line_chart(
        &path.with_extension("png"),
        &LineChart {
            title: "PINN training loss",
            x_label: "Adam step, then L-BFGS evaluation",
            y_label: "loss term",
            log_y: true,
            series,
        },
    )?;
    Ok(())
}
