//! `windswarm`: the end-to-end pipeline on built-in defaults.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use sim_host::flight::options::FlightOptions;
use sim_host::weights::WeightsChoice;
use windswarm::pipeline::{PipelineConfig, run};
use windswarm::reconstruction::PinnStageOptions;

#[derive(Parser)]
#[command(
    name = "windswarm",
    version,
    about = "Swarm wind-field pipeline: atmosphere, flights, onboard estimates, PINN reconstruction, scores"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Draw an atmosphere, fly a swarm through it, estimate the wind onboard, reconstruct the
    /// field, score both stages, draw the figures.
    Run {
        #[command(flatten)]
        flight: FlightOptions,
        /// Estimator weight blob (as `trainer export` writes), or `physics` for the drag
        /// inversion alone; default: weights/default.bin (--noise none) or
        /// weights/typical.bin (--noise typical) of this workspace.
        #[arg(long)]
        weights: Option<WeightsChoice>,
        #[command(flatten)]
        pinn: PinnStageOptions,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out_dir: PathBuf,
    },
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Run {
            flight,
            weights,
            pinn,
            out_dir,
        } => {
            let cfg = PipelineConfig {
                flight,
                weights: weights.unwrap_or_default(),
                pinn,
                out_dir,
            };
            run(&cfg).map(|_| ())
        }
    }
}
