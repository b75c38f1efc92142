//! The pipeline's reconstruction options (`--method`, `--oi-*`, `--pinn-*`), laid over pinn's
//! configurations as `pinn reconstruct` lays its own.
//!
//! Every option left out keeps pinn's `TrainConfig` default, declared once there (1500 Adam
//! steps); README, "The main job", gives the measured time of the default run.

use pinn::options::{OiArgs, TrainOptions};
use pinn::reconstruct::ReconstructConfig;
use pinn::scores::GridSpec;
use pinn::training::TrainConfig;

/// Methods, size and physics of the reconstruction stage.
#[derive(Clone, Debug, clap::Args)]
pub struct PinnStageOptions {
    /// Reconstruction methods, comma-separated (oi, pinn); the first is written to recon.nc
    /// and drawn. Default: oi (which measures best on the reporting seeds, pinn/README.md),
    /// with the PINN scored beside it.
    #[arg(long = "method", value_delimiter = ',', default_value = "oi,pinn")]
    pub methods: Vec<pinn::method::Method>,
    /// The optimal interpolation's prior (`--oi-*`, as `pinn reconstruct` takes them).
    #[command(flatten)]
    pub oi: OiArgs,
    /// PINN: Adam steps (default: pinn's).
    #[arg(long = "pinn-steps")]
    pub steps: Option<usize>,
    /// PINN: hidden width (default: pinn's).
    #[arg(long = "pinn-width")]
    pub width: Option<usize>,
    /// PINN: hidden layers (default: pinn's).
    #[arg(long = "pinn-depth")]
    pub depth: Option<usize>,
    /// PINN: Fourier modes in z (default: pinn's).
    #[arg(long = "pinn-z-modes")]
    pub z_modes: Option<usize>,
    /// PINN: Fourier modes in t (default: pinn's).
    #[arg(long = "pinn-t-modes")]
    pub t_modes: Option<usize>,
    /// PINN: drop time from the inputs (a steady 3-D field).
    #[arg(long = "pinn-steady")]
    pub steady: bool,
    /// PINN: weight of the divergence penalty (default: pinn's).
    #[arg(long = "pinn-lambda-div")]
    pub lambda_div: Option<f64>,
    /// PINN: weight of the near-ground dU_D/dz penalty (default: pinn's).
    #[arg(long = "pinn-lambda-smooth")]
    pub lambda_smooth: Option<f64>,
    /// PINN: weight of the Taylor frozen-advection residual, 0 for off (default: pinn's).
    #[arg(long = "pinn-lambda-taylor")]
    pub lambda_taylor: Option<f64>,
    /// PINN: the height-only mean branch M(z) of U = M(z) + u', as `pinn reconstruct
    /// --mean-branch` takes it: legendre:D, `mlp:W[xD]`, power-law or none (default: pinn's).
    #[arg(long = "pinn-mean-branch", value_parser = pinn::options::parse_mean_branch)]
    pub mean_branch: Option<pinn::options::MeanBranchArg>,
    /// PINN: weight of the turbulent part's mean square, 0 for off (default: pinn's).
    #[arg(long = "pinn-lambda-turbulence")]
    pub lambda_turbulence: Option<f64>,
    /// PINN: iterations of an L-BFGS finish after Adam, 0 for none (default: pinn's).
    #[arg(long = "pinn-lbfgs-iters")]
    pub lbfgs_iters: Option<usize>,
    /// PINN: observations and collocation points per step (default: pinn's).
    #[arg(long = "pinn-batch")]
    pub batch: Option<usize>,
    /// PINN: initial learning rate (default: pinn's).
    #[arg(long = "pinn-lr")]
    pub lr: Option<f64>,
    /// PINN: seed of weights, batches and collocation points (default: pinn's).
    #[arg(long = "pinn-seed")]
    pub seed: Option<u64>,
    /// No progress bar during training.
    #[arg(long)]
    pub quiet: bool,
}

impl Default for PinnStageOptions {
    fn default() -> Self {
        #[derive(clap::Parser)]
        struct Defaults {
            #[command(flatten)]
            pinn: PinnStageOptions,
        }
        // No option is required, so parsing no arguments cannot fail.
        <Defaults as clap::Parser>::parse_from(["defaults"]).pinn
    }
}

impl PinnStageOptions {
    /// The training configuration: pinn's defaults with the options given (through
    /// `pinn reconstruct`'s own options, so the two commands lay options over defaults alike).
    pub fn train_config(&self) -> TrainConfig {
        let options = TrainOptions {
            steps: self.steps,
            width: self.width,
            depth: self.depth,
            activation: None,
            z_modes: self.z_modes,
            t_modes: self.t_modes,
            steady: self.steady,
            lambda_div: self.lambda_div,
            lambda_smooth: self.lambda_smooth,
            lambda_taylor: self.lambda_taylor,
            taylor_advection_height: None,
            mean_branch: self.mean_branch,
            lambda_turbulence: self.lambda_turbulence,
            lbfgs_iters: self.lbfgs_iters,
            batch: self.batch,
            lr: self.lr,
            train_seed: self.seed,
        };
        options.config()
    }

    /// How to reconstruct: the methods, the prior (as `pinn reconstruct` builds it from the
    /// same flags), the training, the scoring grid.
    pub fn config(&self) -> ReconstructConfig {
        ReconstructConfig {
            methods: self.methods.clone(),
            oi: self.oi.config(),
            train: self.train_config(),
            grid: GridSpec::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use pinn::oi::OiConfig;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        pinn: PinnStageOptions,
    }

    /// Every prior flag of `windswarm run` reaches the configuration (`--oi-gust` once did not).
    #[test]
    fn the_prior_flags_reach_the_configuration() {
        let a = Cli::parse_from([
            "run",
            "--oi-gust",
            "--oi-periodic",
            "--oi-vertical-mean",
            "zero",
            "--oi-layer-time-scale",
            "90",
            "--oi-layer-shape",
            "exponential",
        ]);
        let c = a.pinn.config();
        assert!(c.oi.gust && c.oi.periodic.is_some());
        assert_eq!(c.oi.vertical_mean, pinn::oi::VerticalMean::Zero);
        assert_eq!(c.oi.layer_time_scale_s, Some(90.0));
        assert_eq!(c.oi.layer_shape, pinn::oi::LayerShape::Exponential);
        let d = Cli::parse_from(["run"]).pinn.config();
        assert_eq!(d.oi, OiConfig::default());
        assert_eq!(
            d.methods,
            vec![pinn::method::Method::Oi, pinn::method::Method::Pinn]
        );
        // The mean branch as `pinn reconstruct --mean-branch` spells it; pinn's default without.
        let m = |args: &[&str]| Cli::parse_from(args).pinn.train_config().model.mean;
        assert_eq!(
            m(&["run", "--pinn-mean-branch", "power-law"]),
            Some(pinn::model::MeanBranch::PowerLaw)
        );
        assert_eq!(m(&["run", "--pinn-mean-branch", "none"]), None);
        assert_eq!(m(&["run"]), pinn::model::PinnConfig::new().mean);
        assert!(Cli::try_parse_from(["run", "--pinn-mean-branch", "legendre:0"]).is_err());
    }
}
