//! `trainer`: train the Bi-LSTM wind estimator, export it to the core's blob, evaluate it
//! through the core.

use anyhow::Result;
use clap::{Parser, Subcommand};
use sim_host::estimator_setup::{AirframeArgs, estimator_params};
use std::path::PathBuf;
use trainer::data::Split;
use trainer::options::TrainOptions;
use trainer::training::{device, train};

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
        #[command(flatten)]
        options: TrainOptions,
        /// Continue the run in --out from its checkpoint.
        #[arg(long)]
        resume: bool,
        /// The vehicle that flew both datasets (`sim-host dataset --config`): the physics
        /// features invert its airframe at its log rate, and the blob records them; default:
        /// the paper's at 10 Hz.
        #[command(flatten)]
        airframe: AirframeArgs,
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
        /// Run the network on every N-th frame only, the drag inversion between
        /// (`EstimatorParams::network_every`).
        #[arg(long, default_value_t = 1)]
        network_every: u16,
        /// The vehicle that flew the datasets; default: the one the blob was trained for.
        #[command(flatten)]
        airframe: AirframeArgs,
    },
}

fn main() -> std::process::ExitCode {
    sim_host::cli_error::exit_code(try_main())
}

fn try_main() -> Result<()> {
    match Cli::parse().command {
        Command::Train {
            data,
            val,
            out,
            options,
            resume,
            airframe,
        } => {
            let params = estimator_params(airframe.load()?.as_ref(), None);
            let train_split = Split::load(&data, true, &params)?;
            let val_split = Split::load(&val, true, &params)?;
            let config = options.config(&train_split);
            if let (true, None, Some(s)) =
                (options.hybrid, options.smoothing, config.residual_smoothing)
            {
                println!(
                    "hybrid: physics moving average of {s} frames (best on the training split)"
                );
            }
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
            network_every,
            airframe,
        } => {
            let val = match val {
                Some(v) => v,
                None => data.parent().map(|p| p.join("val")).ok_or_else(|| {
                    anyhow::anyhow!("give --val: {} has no parent", data.display())
                })?,
            };
            let config = airframe.load()?;
            let r = trainer::report::evaluate_every(
                &weights,
                &data,
                &val,
                &out,
                config.as_ref(),
                network_every,
            )?;
            print!("{}", trainer::report::summary(&r, &data, &val));
        }
    }
    Ok(())
}
