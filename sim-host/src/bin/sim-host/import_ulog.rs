//! `sim-host import-ulog`: a PX4 ULog into the flight-log CSV, resampled to 10 Hz.

use sim_host::formats::flight_log::FlightLogWriter;
use sim_host::output::AtomicFile;
use sim_host::px4::{ImportAirframe, import_ulog};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ImportUlogArgs {
    /// PX4 ULog file (.ulg).
    #[arg(long)]
    ulog: PathBuf,
    /// Output flight log (CSV, DESIGN.md schema).
    #[arg(long)]
    out: PathBuf,
    /// Airframe TOML with `max_thrust_n` (collective thrust at a normalised setpoint of 1, N);
    /// default: the paper's vehicle, 63.36 N.
    #[arg(long)]
    airframe: Option<PathBuf>,
    /// Vehicle index written in the `uas` column.
    #[arg(long, default_value_t = 0)]
    uas: u32,
}

pub fn run(args: ImportUlogArgs) -> anyhow::Result<()> {
    let airframe = match &args.airframe {
        Some(p) => ImportAirframe::from_toml_file(p)?,
        None => ImportAirframe::paper(),
    };
    let rows = import_ulog(&args.ulog, &airframe, args.uas)?;
    let io = |e: std::io::Error| anyhow::anyhow!("cannot write {}: {e}", args.out.display());
    let mut w = FlightLogWriter::new(AtomicFile::create(&args.out).map_err(io)?).map_err(io)?;
    w.write_rows(&rows).map_err(io)?;
    w.finish().map_err(io)?.commit().map_err(io)?;
    println!(
        "imported {} samples at 10 Hz ({:.1} s) from {} -> {} (thrust: setpoint x {} N; roll/pitch yaw-free, yaw as logged)",
        rows.len(),
        rows.last().map_or(0.0, |r| r.t),
        args.ulog.display(),
        args.out.display(),
        airframe.max_thrust_n
    );
    eprintln!("note: a real flight has no true wind: wind_n, wind_e, wind_d are written as 0");
    eprintln!(
        "note: a real flight's states are noisy: replay it with --noise typical (weights/typical.bin) or name --weights"
    );
    Ok(())
}
