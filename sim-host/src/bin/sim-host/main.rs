//! `sim-host`: atmosphere, flights and datasets from the command line.

use clap::{Parser, Subcommand};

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
enum Command {}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {}
}
