//! `sim-host upgrade-blob`: a format-2 or format-3 weight blob to the current format, the
//! weights kept bit for bit, the airframe and log rate it was trained for recorded.

use anyhow::Context;
use sim_host::blob_upgrade::upgrade;
use sim_host::estimator_setup::{AirframeArgs, trained_for};
use sim_host::flight::config::FlightConfig;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct UpgradeBlobArgs {
    /// The format-2 or format-3 blob.
    #[arg(long)]
    blob: PathBuf,
    /// Where to write the converted blob (may be the same path).
    #[arg(long)]
    out: PathBuf,
    /// For a format-2 blob, the flight configuration the model was trained on (its
    /// `[airframe]` and log rate); default: the paper's airframe at 10 Hz, what every dataset
    /// before format 3 flew. A format-3 blob keeps the vehicle it records.
    #[command(flatten)]
    airframe: AirframeArgs,
}

pub fn run(args: UpgradeBlobArgs) -> anyhow::Result<()> {
    let old =
        std::fs::read(&args.blob).with_context(|| format!("reading {}", args.blob.display()))?;
    let config = args.airframe.load()?.unwrap_or_else(FlightConfig::default);
    let new =
        upgrade(&old, trained_for(&config)).with_context(|| args.blob.display().to_string())?;
    sim_host::output::write_atomic(&args.out, &new)
        .with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!(
        "{} (blob {:08x}) -> {} (blob {:08x}), the same {} weights",
        args.blob.display(),
        estimator_core::blob::identity(&old),
        args.out.display(),
        estimator_core::blob::identity(&new),
        estimator_core::Blob::new_checked(&new)?
            .arch()
            .param_count()
    );
    Ok(())
}
