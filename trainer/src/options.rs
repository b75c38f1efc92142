//! `trainer train`'s options, laid over the library's configurations: each is an `Option` (or
//! a switch), and one left out keeps the default documented on [`WindLstmConfig`] (from
//! `Arch::DEFAULT`) or [`TrainingConfig`], so every default lives in one place.

use estimator_core::FeatureSet;

use crate::data::{Split, best_residual_smoothing};
use crate::model::WindLstmConfig;
use crate::training::TrainingConfig;

/// Network and training options (unset: the configuration's default).
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct TrainOptions {
    /// Hidden size h of each LSTM direction (default: `Arch::DEFAULT.hidden`).
    #[arg(long)]
    pub hidden: Option<usize>,
    /// Stacked bidirectional layers (default: `Arch::DEFAULT.layers`).
    #[arg(long)]
    pub layers: Option<usize>,
    /// Width of the head's hidden layer (default: `Arch::DEFAULT.head_hidden`).
    #[arg(long)]
    pub head: Option<usize>,
    /// Epochs at most; early stopping may end sooner (default: `TrainingConfig::epochs`).
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Windows per batch (default: `TrainingConfig::batch_size`).
    #[arg(long)]
    pub batch: Option<usize>,
    /// Initial learning rate (default: `TrainingConfig::lr`).
    #[arg(long)]
    pub lr: Option<f64>,
    /// Frames between training windows (default: `TrainingConfig::stride`).
    #[arg(long)]
    pub stride: Option<usize>,
    /// Training windows per epoch (a fresh random subset each epoch); all if omitted.
    #[arg(long)]
    pub windows_per_epoch: Option<usize>,
    /// Turn off the rotation augmentation.
    #[arg(long)]
    pub no_rotation: bool,
    /// Seed of initialisation, shuffling and augmentation (default: `TrainingConfig::seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The hybrid: the network also reads the core's drag inversion (14 features) and learns
    /// the correction to its causal moving average.
    #[arg(long)]
    pub hybrid: bool,
    /// The hybrid's moving-average width, frames (default: the width whose average is
    /// closest to the labels on the training split, up to the window).
    #[arg(long, requires = "hybrid")]
    pub smoothing: Option<usize>,
    /// Wall-clock budget in minutes: no epoch starts once it is spent (on --resume, the
    /// budget counts from the resume).
    #[arg(long)]
    pub max_minutes: Option<f64>,
}

impl TrainOptions {
    /// The training configuration: the defaults with every option given laid over them. For
    /// the hybrid without `smoothing`, the width is chosen on `train` (never on validation).
    pub fn config(&self, train: &Split) -> TrainingConfig {
        let inputs = if self.hybrid {
            FeatureSet::PaperWithPhysics
        } else {
            FeatureSet::Paper
        };
        let mut model = WindLstmConfig::new().with_inputs(inputs.inputs());
        if let Some(v) = self.hidden {
            model = model.with_hidden(v);
        }
        if let Some(v) = self.layers {
            model = model.with_layers(v);
        }
        if let Some(v) = self.head {
            model = model.with_head_hidden(v);
        }
        let residual = match (self.hybrid, self.smoothing) {
            (false, _) => None,
            (true, Some(s)) => Some(s),
            (true, None) => Some(best_residual_smoothing(train, model.window)),
        };
        let mut config = TrainingConfig::new(model)
            .with_windows_per_epoch(self.windows_per_epoch)
            .with_residual_smoothing(residual)
            .with_max_minutes(self.max_minutes);
        if self.no_rotation {
            config = config.with_augment_rotation(false);
        }
        if let Some(v) = self.epochs {
            config = config.with_epochs(v);
        }
        if let Some(v) = self.batch {
            config = config.with_batch_size(v);
        }
        if let Some(v) = self.lr {
            config = config.with_lr(v);
        }
        if let Some(v) = self.stride {
            config = config.with_stride(v);
        }
        if let Some(v) = self.seed {
            config = config.with_seed(v);
        }
        config
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_option_gives_the_configurations_defaults_and_each_one_lands() {
        let split = Split::default();
        let none = TrainOptions::default().config(&split);
        let want = TrainingConfig::new(WindLstmConfig::new());
        assert_eq!(none.to_string(), want.to_string());
        let some = TrainOptions {
            hidden: Some(8),
            epochs: Some(3),
            no_rotation: true,
            hybrid: true,
            smoothing: Some(4),
            ..TrainOptions::default()
        }
        .config(&split);
        assert_eq!((some.model.hidden, some.model.inputs), (8, 14));
        assert_eq!((some.epochs, some.augment_rotation), (3, false));
        assert_eq!(some.residual_smoothing, Some(4));
    }
}
