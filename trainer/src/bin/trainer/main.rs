//! `trainer`: train the Bi-LSTM wind estimator, export it to the core's blob, evaluate it
//! through the core.

use anyhow::Result;
use clap::{Parser, Subcommand};
use estimator_core::FeatureSet;
use std::path::PathBuf;
use trainer::data::{Split, best_residual_smoothing};
use trainer::model::WindLstmConfig;
use trainer::training::{TrainingConfig, device, train};

#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Train on a dataset, validating on another (separate realizations).
    Train {
        /// Training dataset directory (with manifest.json).
        #[arg(long)]
        data: PathBuf,
        /// Validation dataset directory.
        #[arg(long)]
        val: PathBuf,
        /// Run directory (config, statistics, model, checkpoint, loss curve).
        #[arg(long)]
        out: PathBuf,
        /// Hidden size h of each LSTM direction.
        #[arg(long, default_value_t = 16)]
        hidden: usize,
        /// Stacked bidirectional layers.
        #[arg(long, default_value_t = 2)]
        layers: usize,
        /// Width of the head's hidden layer.
        #[arg(long, default_value_t = 32)]
        head: usize,
        /// Epochs at most (early stopping may end sooner).
        #[arg(long, default_value_t = 40)]
        epochs: usize,
        /// Windows per batch.
        #[arg(long, default_value_t = 256)]
        batch: usize,
        /// Initial learning rate.
        #[arg(long, default_value_t = 2e-3)]
        lr: f64,
        /// Frames between training windows.
        #[arg(long, default_value_t = 10)]
        stride: usize,
        /// Training windows per epoch (a fresh random subset each epoch); all if omitted.
        #[arg(long)]
        windows_per_epoch: Option<usize>,
        /// Turn off the rotation augmentation.
        #[arg(long)]
        no_rotation: bool,
        /// Seed of initialisation, shuffling and augmentation.
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// Continue the run in --out from its checkpoint.
        #[arg(long)]
        resume: bool,
        /// The hybrid: the network also reads the core's drag inversion (14 features) and
        /// learns the correction to its causal moving average.
        #[arg(long)]
        hybrid: bool,
        /// The hybrid's moving-average width, frames (default: the width whose average is
        /// closest to the labels on the training split, up to the window).
        #[arg(long, requires = "hybrid")]
        smoothing: Option<usize>,
        /// Wall-clock budget in minutes: no epoch starts once it is spent (on --resume, the
        /// budget counts from the resume).
        #[arg(long)]
        max_minutes: Option<f64>,
    },
    /// Write a run's best model as the core's weight blob.
    Export {
        /// Run directory.
        run: PathBuf,
        /// Blob file to write.
        out: PathBuf,
    },
    /// Score a blob through estimator-core on a test dataset.
    Eval {
        /// Weight blob.
        #[arg(long)]
        weights: PathBuf,
        /// Test dataset directory.
        #[arg(long)]
        data: PathBuf,
        /// Validation dataset, on which the physics smoother is chosen (default: `val` beside
        /// the test dataset).
        #[arg(long)]
        val: Option<PathBuf>,
        /// Report directory.
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Train {
            data,
            val,
            out,
            hidden,
            layers,
            head,
            epochs,
            batch,
            lr,
            stride,
            windows_per_epoch,
            no_rotation,
            seed,
            resume,
            hybrid,
            smoothing,
            max_minutes,
        } => {
            let inputs = if hybrid {
                FeatureSet::PaperWithPhysics
            } else {
                FeatureSet::Paper
            };
            let model = WindLstmConfig::new()
                .with_hidden(hidden)
                .with_layers(layers)
                .with_head_hidden(head)
                .with_inputs(inputs.inputs());
            let train_split = Split::load(&data, true)?;
            let val_split = Split::load(&val, true)?;
            let residual = match (hybrid, smoothing) {
                (false, _) => None,
                (true, Some(s)) => Some(s),
                (true, None) => {
                    let s = best_residual_smoothing(&train_split, model.window);
                    println!(
                        "hybrid: physics moving average of {s} frames (best on the training split)"
                    );
                    Some(s)
                }
            };
            let config = TrainingConfig::new(model)
                .with_epochs(epochs)
                .with_batch_size(batch)
                .with_lr(lr)
                .with_stride(stride)
                .with_windows_per_epoch(windows_per_epoch)
                .with_augment_rotation(!no_rotation)
                .with_seed(seed)
                .with_residual_smoothing(residual)
                .with_max_minutes(max_minutes);
            let o = train(
                &train_split,
                &val_split,
                &out,
                config,
                resume,
                &device(),
                false,
            )?;
            println!(
                "trained on {} realizations ({} excluded: vehicles left the domain), {} / {} train / val windows; best val loss {:.5} at epoch {} of {}",
                o.train_flights.0,
                o.train_flights.1,
                o.windows.0,
                o.windows.1,
                o.state.best_val,
                o.state.best_epoch,
                o.state.epochs_done
            );
        }
        Command::Export { run, out } => {
            let s = trainer::export::export(&run, &out)?;
            println!("wrote {} ({} bytes, {:?})", out.display(), s.bytes, s.arch);
        }
        Command::Eval {
            weights,
            data,
            val,
            out,
        } => {
            let val = match val {
                Some(v) => v,
                None => data.parent().map(|p| p.join("val")).ok_or_else(|| {
                    anyhow::anyhow!("give --val: {} has no parent", data.display())
                })?,
            };
            let r = trainer::report::evaluate(&weights, &data, &val, &out)?;
            print!("{}", trainer::report::summary(&r, &data, &val));
        }
    }
    Ok(())
}
