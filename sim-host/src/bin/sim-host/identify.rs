//! `sim-host identify`: the airframe constants the drag inversion needs, from a flight log
//! (CSV or PX4 ULog), or from several flights of the vehicle together, into a flight-config
//! TOML that `--config` loads.

use sim_host::flight::config::FlightConfig;
use sim_host::formats::flight_log::FlightLog;
use sim_host::formats::flight_log::FlightLogRow;
use sim_host::identify::{FlightRows, IdentifyOptions, identify_flights};
use sim_host::output::write_atomic;
use sim_host::px4::{ImportAirframe, import_ulog};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct IdentifyArgs {
    /// Flight log (CSV, DESIGN.md schema), e.g. from `sim-host fly` or `import-ulog`. Repeat
    /// it (and --ulog) to identify one airframe from several flights, each with its own wind.
    #[arg(long, required_unless_present = "ulog")]
    log: Vec<PathBuf>,
    /// PX4 ULog (.ulg), imported as `import-ulog` does (airborne samples only); repeatable.
    #[arg(long)]
    ulog: Vec<PathBuf>,
    /// The flight-config TOML to write (`[airframe]`, `[identification]`).
    #[arg(long)]
    out: PathBuf,
    /// Start airframe (a flight-config TOML; its mass is what the ratios refer to, and for a
    /// ULog 4 k_T omega_max^2 scales the normalised thrust). Default: the paper's.
    #[arg(long)]
    airframe: Option<PathBuf>,
    /// The vehicle to identify in a multi-vehicle log (default: the only one), in every --log.
    #[arg(long)]
    uas: Option<u32>,
    /// Wind knot spacing, s: the wind is fitted linear between knots this far apart.
    #[arg(long, default_value_t = 20.0)]
    knot_s: f64,
    /// 1-sigma of the vertical accelerometer's bias left after the navigation filter, m/s^2:
    /// it passes for a thrust-scale error, so the thrust scale's 1-sigma carries it (default:
    /// the simulator's typical noise; 0 for a log with exact states).
    #[arg(long, default_value_t = IdentifyOptions::default().accel_bias_sigma)]
    accel_bias_sigma: f64,
}

pub fn run(args: IdentifyArgs) -> anyhow::Result<()> {
    let start = match &args.airframe {
        Some(p) => FlightConfig::from_toml_file(p)?,
        None => FlightConfig::default(),
    };
    anyhow::ensure!(
        args.knot_s.is_finite() && args.knot_s >= 1.0,
        "--knot-s {}: expected a spacing of at least 1 s",
        args.knot_s
    );
    anyhow::ensure!(
        args.accel_bias_sigma.is_finite() && args.accel_bias_sigma >= 0.0,
        "--accel-bias-sigma {}: expected a 1-sigma of at least 0 m/s^2",
        args.accel_bias_sigma
    );
    let mut logs: Vec<(Vec<FlightLogRow>, String)> = Vec::new();
    for p in &args.log {
        let log = FlightLog::read(p)?;
        let vehicles: Vec<u32> = log.vehicles();
        let uas = match (args.uas, vehicles.as_slice()) {
            (Some(u), v) if v.contains(&u) => u,
            (Some(u), v) => anyhow::bail!("{}: no vehicle {u} (it has {v:?})", p.display()),
            (None, [u]) => *u,
            (None, v) => anyhow::bail!(
                "{}: {} vehicles {v:?}: name one with --uas",
                p.display(),
                v.len()
            ),
        };
        logs.push((log.vehicle(uas).copied().collect(), p.display().to_string()));
    }
    let air = ImportAirframe::of(&start.airframe);
    for p in &args.ulog {
        logs.push((import_ulog(p, &air, 0)?.rows, p.display().to_string()));
    }
    let flights: Vec<FlightRows> = logs
        .iter()
        .map(|(rows, name)| FlightRows { rows, name })
        .collect();
    let opts = IdentifyOptions {
        knot_s: args.knot_s,
        period: 1.0 / start.integration.log_rate_hz,
        accel_bias_sigma: args.accel_bias_sigma,
    };
    let id = identify_flights(&flights, &start, &opts)?;
    write_atomic(&args.out, id.to_toml().as_bytes())
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", args.out.display()))?;
    let r = &id.identification;
    println!(
        "identified {} ({} flight{}, {} samples) -> {}: thrust scale {:.4} +- {:.4}, drag/mass xy {:.5} +- {:.5} 1/m, z {:.5} +- {:.5} 1/m, motor lag {} ; residual RMS {:.3} / {:.3} / {:.3} m/s^2",
        r.log,
        r.flights,
        if r.flights == 1 { "" } else { "s" },
        r.samples,
        args.out.display(),
        r.thrust_scale,
        r.thrust_scale_sigma,
        r.drag_xy_per_mass,
        r.drag_xy_per_mass_sigma,
        r.drag_z_per_mass,
        r.drag_z_per_mass_sigma,
        if r.motor_tau_resolved {
            format!("{:.3} +- {:.3} s", r.motor_tau, r.motor_tau_sigma)
        } else {
            format!("not resolved (kept {:.3} s)", r.motor_tau)
        },
        r.residual_rms[0],
        r.residual_rms[1],
        r.residual_rms[2],
    );
    Ok(())
}
