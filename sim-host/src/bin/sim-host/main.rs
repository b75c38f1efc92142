//! `sim-host`: atmosphere, flights and datasets from the command line.

use clap::{Parser, Subcommand};

mod consistency;
mod dataset;
mod fly;
mod identify;
mod import_ulog;
mod replay;
mod robustness;
mod upgrade_blob;
mod wind;

#[derive(Parser)]
#[command(
    name = "sim-host",
    version,
    about = "windswarm simulator: atmosphere, swarm flights, datasets"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Synthesise an atmosphere, print its summary and optionally export the truth field (NetCDF).
    Wind(wind::WindArgs),
    /// Fly a swarm mission through a synthetic atmosphere and write its flight log (CSV).
    Fly(fly::FlyArgs),
    /// Fly many realizations across wind regimes in parallel: flight logs, manifest, wind histogram.
    Dataset(dataset::DatasetArgs),
    /// Replay a flight log through the estimator core (in process, pipe, UDP or serial) into estimates.csv.
    Replay(replay::ReplayArgs),
    /// Convert a PX4 ULog into the flight-log CSV (10 Hz, yaw-free attitude, logged yaw kept).
    ImportUlog(import_ulog::ImportUlogArgs),
    /// Identify the airframe constants of the drag inversion from a flight log into a flight-config TOML.
    Identify(identify::IdentifyArgs),
    /// Whether a replayed wind estimate follows the vehicle's ground velocity or heading (a check without a true wind).
    Consistency(consistency::ConsistencyArgs),
    /// The mismatched-airframe study: perturbed vehicles replayed with the true, the paper's and the identified airframe.
    Robustness(robustness::RobustnessArgs),
    /// Convert a format-2 weight blob to the current format (weights bit for bit, the airframe it was trained for recorded).
    UpgradeBlob(upgrade_blob::UpgradeBlobArgs),
}

fn main() -> std::process::ExitCode {
    sim_host::cli_error::exit_code(try_main())
}

fn try_main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Wind(args) => wind::run(args),
        Command::Fly(args) => fly::run(args),
        Command::Dataset(args) => dataset::run(args),
        Command::Replay(args) => replay::run(args),
        Command::ImportUlog(args) => import_ulog::run(args),
        Command::Identify(args) => identify::run(args),
        Command::Consistency(args) => consistency::run(args),
        Command::Robustness(args) => robustness::run(args),
        Command::UpgradeBlob(args) => upgrade_blob::run(args),
    }
}
