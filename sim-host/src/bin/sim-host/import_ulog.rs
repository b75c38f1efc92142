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
    let import = import_ulog(&args.ulog, &airframe, args.uas)?;
    let (rows, sum) = (&import.rows, &import.summary);
    let io = |e: std::io::Error| anyhow::anyhow!("cannot write {}: {e}", args.out.display());
    let mut w = FlightLogWriter::new(AtomicFile::create(&args.out).map_err(io)?).map_err(io)?;
    w.write_rows(rows).map_err(io)?;
    w.finish().map_err(io)?.commit().map_err(io)?;
    println!(
        "imported {} airborne samples at 10 Hz of {} ({:.1} s span) from {} -> {} (thrust: {} x {} N; roll/pitch yaw-free, yaw as logged)",
        rows.len(),
        sum.instants,
        rows.last().map_or(0.0, |r| r.t),
        args.ulog.display(),
        args.out.display(),
        sum.thrust_source.field(),
        airframe.max_thrust_n
    );
    eprintln!(
        "note: left out {} on the ground or disarmed (by {}), {} with invalid velocity, {} in dropouts",
        sum.on_ground, sum.airborne_source, sum.invalid_velocity, sum.dropouts
    );
    if sum.accel_source != sim_host::px4::AccelSource::Logged {
        eprintln!("note: accelerations: {}", sum.accel_source.describe());
    }
    if sum.without_reference > 0 {
        eprintln!(
            "note: {} samples have no position setpoint (manual or stabilised flight): their reference is the logged position, a position error of 0; replay with --weights physics, the drag inversion does not use it",
            sum.without_reference
        );
    }
    if sum.truncated {
        eprintln!("note: the log ends inside a message (cut off); read up to it");
    }
    eprintln!("note: a real flight has no true wind: wind_n, wind_e, wind_d are written as 0");
    eprintln!(
        "note: a real flight's states are noisy: replay it with --noise typical (weights/typical.bin) or name --weights"
    );
    Ok(())
}
