//! `sim-host fly`: one swarm mission through a synthetic atmosphere into a flight-log CSV.

use anyhow::Context;
use sim_host::atmosphere::Atmosphere;
use sim_host::flight::fly_to_csv;
use sim_host::flight::options::FlightOptions;
use sim_host::formats::mast::{MastParams, sample_mast};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct FlyArgs {
    #[command(flatten)]
    flight: FlightOptions,
    /// Flight-log CSV to write.
    #[arg(long)]
    out: PathBuf,
    /// Also write the truth wind field over the mission to this NetCDF file.
    #[arg(long)]
    truth_out: Option<PathBuf>,
    /// Also record a mast's sonic anemometer over the mission into this `mast.csv` (10 Hz,
    /// white noise 0.03 m/s), for `pinn reconstruct --mast`.
    #[arg(long, requires = "mast")]
    mast_out: Option<PathBuf>,
    /// Where that mast's instrument is: north, east, height, m (the calibration mission's:
    /// 0,-5,10).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "mast_out"
    )]
    mast: Option<Vec<f64>>,
}

pub fn run(args: FlyArgs) -> anyhow::Result<()> {
    let plan = args.flight.plan.plan()?;
    let seed = args.flight.seed();
    let wind = args.flight.wind()?;
    let export = args.flight.truth_export(plan.mission.duration_s);
    if args.truth_out.is_some() {
        export.validate()?;
    }
    ensure_parent(&args.out)?;
    let started = Instant::now();
    let atmo = Atmosphere::new(&wind)?;
    let synth_s = started.elapsed().as_secs_f64();
    let mast = match &args.mast {
        Some(at) => {
            let d = atmo.domain();
            anyhow::ensure!(
                at.len() == 3
                    && at.iter().all(|x| x.is_finite())
                    && d.contains(at[0], at[1], at[2]),
                "--mast {}: expected north,east,height (m) inside the wind domain (north {:?}, east {:?}, height {:?})",
                at.iter().map(f64::to_string).collect::<Vec<_>>().join(","),
                d.north,
                d.east,
                d.height
            );
            Some(MastParams::at([at[0], at[1]], at[2]))
        }
        None => None,
    };
    let started = Instant::now();
    let summary = fly_to_csv(&plan, &atmo, Some(atmo.domain()), seed, &args.out, false)?;
    let fly_s = started.elapsed().as_secs_f64();
    let vehicle_s = summary.vehicles as f64 * plan.mission.duration_s;
    println!(
        "flew {} x {} s ({}, {}, noise {}) through the {} atmosphere (seed {}): {} rows to {} in {fly_s:.2} s ({:.0}x real time per vehicle; synthesis {synth_s:.2} s)",
        summary.vehicles,
        plan.mission.duration_s,
        plan.formation.name,
        plan.mission_source,
        plan.config.noise_mode,
        wind.regime
            .map_or("configured".to_string(), |r| r.to_string()),
        seed,
        summary.rows,
        args.out.display(),
        vehicle_s / fly_s,
    );
    let w = &summary.wind;
    for line in w.lines() {
        println!("  {line}");
    }
    println!(
        "  tracking: max horizontal error {:.2} m, max height error {:.2} m, lowest height {:.4} m",
        summary.max_horizontal_error_m, summary.max_height_error_m, summary.min_height_m
    );
    let limited = summary
        .report
        .lateral_limited_fraction
        .iter()
        .fold(0.0f64, |a, &b| a.max(b));
    if limited > 0.0 {
        println!(
            "  lateral acceleration limit active up to {:.1} % of the time (worst vehicle)",
            100.0 * limited
        );
    }
    for w in summary.warnings() {
        println!("  {w}");
    }
    if let (Some(path), Some(p)) = (&args.mast_out, &mast) {
        ensure_parent(path)?;
        sample_mast(&atmo, p, plan.mission.duration_s, seed).write(path)?;
        let [n, e] = p.north_east;
        println!(
            "wrote a mast at ({n}, {e}) m, {} m high, to {}",
            p.height,
            path.display()
        );
    }
    if let Some(path) = &args.truth_out {
        ensure_parent(path)?;
        atmo.write_truth_netcdf(path, &export)?;
        println!(
            "wrote the truth field to {} (every {} s, stride {})",
            path.display(),
            export.t_step,
            export.stride
        );
    }
    Ok(())
}

/// Creates the parent directory of an output file.
pub fn ensure_parent(path: &Path) -> anyhow::Result<()> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))
        }
        _ => Ok(()),
    }
}
