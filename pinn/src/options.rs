//! The reconstruction's command-line options, laid over the library's configurations: each is
//! an `Option` (or an off switch), and one left out keeps the default documented on
//! [`PinnConfig`], [`LossConfig`] or [`TrainConfig`], so every default lives in one place.
//! `pinn reconstruct` and `pinn study` flatten [`TrainOptions`]; the main job's `--pinn-*`
//! options convert into it. The optimal interpolation's prior flags are [`OiArgs`], flattened
//! by both command lines.

use crate::loss::LossConfig;
use crate::model::{Activation, MeanBranch, PinnConfig};
use crate::oi::{LayerShape, OiConfig, VehicleBias, VerticalMean};
use crate::training::TrainConfig;

/// Network, loss and training options (unset: the configuration's default).
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct TrainOptions {
    /// Adam steps (default: `TrainConfig::steps`).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Hidden width (default: `PinnConfig::width`).
    #[arg(long)]
    pub width: Option<usize>,
    /// Hidden layers (default: `PinnConfig::depth`).
    #[arg(long)]
    pub depth: Option<usize>,
    /// Hidden activation: tanh or silu (default: `PinnConfig::activation`).
    #[arg(long, value_parser = parse_activation)]
    pub activation: Option<Activation>,
    /// Fourier modes in z (default: `PinnConfig::z_modes`).
    #[arg(long)]
    pub z_modes: Option<usize>,
    /// Fourier modes in t (default: `PinnConfig::t_modes`).
    #[arg(long)]
    pub t_modes: Option<usize>,
    /// Drop time from the inputs (a steady 3-D field).
    #[arg(long)]
    pub steady: bool,
    /// Weight of the divergence penalty (default: `LossConfig::lambda_div`).
    #[arg(long)]
    pub lambda_div: Option<f64>,
    /// Weight of the near-ground dU_D/dz penalty (default: `LossConfig::lambda_smooth`).
    #[arg(long)]
    pub lambda_smooth: Option<f64>,
    /// Weight of the Taylor frozen-advection residual, 0 for off (default:
    /// `LossConfig::lambda_taylor`).
    #[arg(long)]
    pub lambda_taylor: Option<f64>,
    /// Taylor residual: advect the turbulence everywhere with the profile wind at this height,
    /// m; 0 for each height's own (default: `TrainConfig::taylor_advection_height_m`).
    #[arg(long)]
    pub taylor_advection_height: Option<f64>,
    /// The height-only mean branch M(z) of U = M(z) + u': `legendre:D` (a polynomial of
    /// degree D in height), `mlp:W` or `mlp:WxD` (an MLP of z, width W, D hidden layers, 2 when
    /// left out), `power-law` (the paper's mean-wind model, the truth's own family,
    /// pinn/docs/defaults.md), or `none` (one network; needs --lambda-turbulence 0) (default:
    /// `PinnConfig::mean`, legendre:3).
    #[arg(long, value_parser = parse_mean_branch)]
    pub mean_branch: Option<MeanBranchArg>,
    /// Weight of the turbulent part's mean square, the prior that returns the field to M(z)
    /// away from the tracks; 0 for off, needs a mean branch (default:
    /// `LossConfig::lambda_turbulence`).
    #[arg(long)]
    pub lambda_turbulence: Option<f64>,
    /// Iterations of an L-BFGS finish after Adam, 0 for none (default:
    /// `TrainConfig::lbfgs_iters`).
    #[arg(long)]
    pub lbfgs_iters: Option<usize>,
    /// Observations and collocation points per step (default: `TrainConfig::data_batch`).
    #[arg(long)]
    pub batch: Option<usize>,
    /// Initial learning rate (default: `TrainConfig::lr`).
    #[arg(long)]
    pub lr: Option<f64>,
    /// Seed of weights, batches and collocation points (default: `TrainConfig::seed`).
    #[arg(long)]
    pub train_seed: Option<u64>,
}

impl TrainOptions {
    /// The training configuration: the defaults with every option given laid over them.
    pub fn config(&self) -> TrainConfig {
        let mut model = PinnConfig::new();
        if let Some(a) = self.activation {
            model = model.with_activation(a);
        }
        if self.steady {
            model = model.with_use_time(false);
        }
        if let Some(v) = self.width {
            model = model.with_width(v);
        }
        if let Some(v) = self.depth {
            model = model.with_depth(v);
        }
        if let Some(v) = self.z_modes {
            model = model.with_z_modes(v);
        }
        if let Some(v) = self.t_modes {
            model = model.with_t_modes(v);
        }
        if let Some(MeanBranchArg(b)) = self.mean_branch {
            model = model.with_mean(b);
        }
        let mut loss = LossConfig::new();
        for (v, f) in [
            (
                self.lambda_div,
                LossConfig::with_lambda_div as fn(LossConfig, f64) -> LossConfig,
            ),
            (self.lambda_smooth, LossConfig::with_lambda_smooth),
            (self.lambda_taylor, LossConfig::with_lambda_taylor),
            (self.lambda_turbulence, LossConfig::with_lambda_turbulence),
        ] {
            if let Some(v) = v {
                loss = f(loss, v);
            }
        }
        let mut train = TrainConfig::new(model, loss);
        if let Some(v) = self.steps {
            train = train.with_steps(v);
        }
        if let Some(v) = self.batch {
            train = train.with_data_batch(v).with_colloc_batch(v);
        }
        if let Some(v) = self.lr {
            train = train.with_lr(v);
        }
        if let Some(v) = self.train_seed {
            train = train.with_seed(v);
        }
        if let Some(v) = self.lbfgs_iters {
            train = train.with_lbfgs_iters(v);
        }
        if let Some(v) = self.taylor_advection_height {
            train = train.with_taylor_advection_height_m(v);
        }
        train
    }
}

/// `--mean-branch`'s value: a branch or none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeanBranchArg(pub Option<MeanBranch>);

/// `--mean-branch`'s values ([`MeanBranch::parse`]).
pub fn parse_mean_branch(s: &str) -> Result<MeanBranchArg, String> {
    MeanBranch::parse(s).map(MeanBranchArg)
}

/// The optimal interpolation's prior flags, the same in `pinn` and `windswarm run` (unset:
/// [`OiConfig`]'s default).
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct OiArgs {
    /// Optimal interpolation: a prior periodic with the synthetic box (analysis only: it
    /// folds the advected track into the box, which no campaign can do; labelled in every
    /// output).
    #[arg(long = "oi-periodic", alias = "periodic")]
    pub periodic: bool,
    /// Optimal interpolation: U_D's mean branch, `fitted` (the same polynomial as U_N and U_E),
    /// `constant` (divergence-free; the default) or `zero` (continuity over flat ground).
    #[arg(long = "oi-vertical-mean")]
    pub vertical_mean: Option<VerticalMean>,
    /// Optimal interpolation: add the horizontally uniform gust in time to the prior (off by
    /// default: a joint climb cannot tell it from height structure; staggered and updown
    /// missions see each height at several times).
    #[arg(long = "oi-gust")]
    pub gust: bool,
    /// Optimal interpolation: the layers' time scale, seconds or `estimate` (by the
    /// likelihood, with the other constants; identifiable only where a height is seen at
    /// several times). Default: held for the mission (OiConfig::layer_time_scale_s).
    #[arg(long = "oi-layer-time-scale", value_parser = parse_layer_time_scale)]
    pub layer_time_scale: Option<LayerTimeScaleArg>,
    /// Optimal interpolation: the layers' correlation in height, `matern32` ((1 + r) e^-r;
    /// the default) or `exponential` (e^-r; the default before).
    #[arg(long = "oi-layer-shape")]
    pub layer_shape: Option<LayerShape>,
    /// Optimal interpolation: a constant error per vehicle (its sensors' biases), `estimate`
    /// (its 1-sigma with the other constants; the default) or `none`.
    #[arg(long = "oi-vehicle-bias")]
    pub vehicle_bias: Option<VehicleBias>,
}

impl OiArgs {
    /// The prior's configuration. A periodic prior's periods are the truth box's, filled in
    /// where the truth is known (`reconstruct_on`).
    pub fn config(&self) -> OiConfig {
        let d = OiConfig::default();
        OiConfig {
            periodic: self.periodic.then_some([0.0, 0.0]),
            vertical_mean: self.vertical_mean.unwrap_or(d.vertical_mean),
            layer_shape: self.layer_shape.unwrap_or(d.layer_shape),
            gust: self.gust || d.gust,
            vehicle_bias: self
                .vehicle_bias
                .map_or(d.vehicle_bias, VehicleBias::estimated),
            layer_time_scale_s: self
                .layer_time_scale
                .map_or(d.layer_time_scale_s, |LayerTimeScaleArg(t)| t),
            ..d
        }
    }
}

/// `--oi-layer-time-scale`'s value: seconds, or None to estimate it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerTimeScaleArg(pub Option<f64>);

/// `--oi-layer-time-scale`'s values: `estimate` or a positive number of seconds.
pub fn parse_layer_time_scale(s: &str) -> Result<LayerTimeScaleArg, String> {
    if s == "estimate" {
        return Ok(LayerTimeScaleArg(None));
    }
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(LayerTimeScaleArg(Some(t))),
        _ => Err(format!(
            "{s:?} is not a time scale: expected `estimate` or a positive number of seconds"
        )),
    }
}

/// `--activation`'s values.
fn parse_activation(s: &str) -> Result<Activation, String> {
    match s {
        "tanh" => Ok(Activation::Tanh),
        "silu" | "swish" => Ok(Activation::Silu),
        other => Err(format!("unknown {other:?}, expected tanh or silu")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_option_gives_the_configurations_defaults_and_each_one_lands() {
        let none = TrainOptions::default().config();
        let want = TrainConfig::new(PinnConfig::new(), LossConfig::new());
        assert_eq!(none.to_string(), want.to_string());
        let some = TrainOptions {
            steps: Some(7),
            width: Some(8),
            lambda_turbulence: Some(0.5),
            batch: Some(64),
            activation: Some(parse_activation("silu").unwrap()),
            steady: true,
            ..TrainOptions::default()
        }
        .config();
        assert_eq!((some.steps, some.model.width), (7, 8));
        assert_eq!((some.data_batch, some.colloc_batch), (64, 64));
        assert_eq!(some.loss.lambda_turbulence, 0.5);
        assert_eq!(some.model.activation, Activation::Silu);
        assert!(!some.model.use_time);
        assert!(parse_activation("relu").unwrap_err().contains("relu"));
    }

    #[test]
    fn mean_branches_parse_from_their_names_and_bad_ones_are_named() {
        for b in [
            None,
            Some(MeanBranch::PowerLaw),
            Some(MeanBranch::Legendre { degree: 5 }),
            Some(MeanBranch::Mlp {
                width: 32,
                depth: 2,
            }),
            Some(MeanBranch::Mlp { width: 8, depth: 0 }),
        ] {
            assert_eq!(parse_mean_branch(&MeanBranch::name(b)).unwrap().0, b);
        }
        assert_eq!(
            parse_mean_branch("mlp:16").unwrap().0,
            Some(MeanBranch::Mlp {
                width: 16,
                depth: 2
            })
        );
        for bad in [
            "legendre:0",
            "mlp:0",
            "legendre",
            "cubic",
            "mlp:ax2",
            "power-law:3",
        ] {
            let e = parse_mean_branch(bad).unwrap_err();
            assert!(e.contains("--mean-branch") && e.contains(bad), "{e}");
        }
        let set = TrainOptions {
            mean_branch: Some(parse_mean_branch("power-law").unwrap()),
            ..TrainOptions::default()
        };
        assert_eq!(set.config().model.mean, Some(MeanBranch::PowerLaw));
        assert_eq!(
            TrainOptions::default().config().model.mean,
            Some(MeanBranch::Legendre { degree: 3 })
        );
    }

    #[test]
    fn the_layer_time_scale_parses_seconds_or_estimate_and_refuses_the_rest() {
        assert_eq!(
            parse_layer_time_scale("estimate"),
            Ok(LayerTimeScaleArg(None))
        );
        assert_eq!(
            parse_layer_time_scale("90"),
            Ok(LayerTimeScaleArg(Some(90.0)))
        );
        for bad in ["0", "-5", "inf", "NaN", "soon"] {
            let e = parse_layer_time_scale(bad).unwrap_err();
            assert!(e.contains(bad) && e.contains("estimate"), "{e}");
        }
        let held = OiArgs::default().config();
        assert_eq!(held, OiConfig::default());
        let est = OiArgs {
            layer_time_scale: Some(LayerTimeScaleArg(None)),
            ..OiArgs::default()
        };
        assert_eq!(est.config().layer_time_scale_s, None);
    }
}
