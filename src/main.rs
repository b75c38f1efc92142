//! `windswarm`: the end-to-end pipeline on built-in defaults.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use sim_host::blob_choice::WeightsChoice;
use sim_host::flight::options::FlightOptions;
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

// Parsed once at start-up: the size of the `run` variant costs nothing, and boxing it would
// reshape that variant's fields for no gain.
#[allow(clippy::large_enum_variant)]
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
    /// Write the result tables (docs/results/*.md and the README blocks showing them) from
    /// the committed result files (weights/reports/, pinn/results/).
    Results {
        /// Write nothing: regenerate in memory, compare with docs/results/ and the README
        /// blocks, and fail naming each file and table that differs.
        #[arg(long)]
        check: bool,
        /// The repository root.
        #[arg(long, default_value = ".")]
        root: PathBuf,
    },
}

fn main() -> std::process::ExitCode {
    sim_host::cli_error::exit_code(try_main())
}

fn try_main() -> anyhow::Result<()> {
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
        Command::Results { check, root } => results(check, &root),
    }
}

fn results(check: bool, root: &std::path::Path) -> anyhow::Result<()> {
    if !check {
        for f in windswarm::results::write(root)? {
            println!("wrote {}", f.display());
        }
        return Ok(());
    }
    let differences = windswarm::results::check(root)?;
    if differences.is_empty() {
        println!("result tables are current");
        return Ok(());
    }
    for d in &differences {
        eprintln!("{d}");
    }
    anyhow::bail!(
        "{} result table(s) differ from the committed result files: run `windswarm results` and commit",
        differences.len()
    )
}
