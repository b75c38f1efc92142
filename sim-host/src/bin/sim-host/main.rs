//! `sim-host`: atmosphere, flights and datasets from the command line.

use clap::{Parser, Subcommand};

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
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Wind(args) => wind::run(args),
    }
}
