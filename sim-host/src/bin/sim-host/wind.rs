//! `sim-host wind`: draw or read an atmosphere, print its summary, export the truth field.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use sim_host::atmosphere::{
    Atmosphere, IntensityProfile, Regime, TruthExport, WindConfig, spectrum, summarize_levels,
};

/// Heights of the printed summary, m.
const SUMMARY_HEIGHTS: [f64; 4] = [10.0, 100.0, 500.0, 1000.0];

#[derive(clap::Args)]
pub struct WindArgs {
    /// Wind regime to draw the parameters from (low, moderate, high).
    #[arg(long, default_value = "moderate", conflicts_with = "config")]
    regime: Regime,
    /// Seed of the draw and of the turbulence; with --config it replaces the file's turbulence seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Read every parameter from this TOML file instead of drawing them.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write the truth field to this NetCDF file.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Last exported time, s.
    #[arg(long, default_value_t = 400.0)]
    t_end: f64,
    /// Time between exported records, s.
    #[arg(long, default_value_t = 10.0)]
    t_step: f64,
    /// Export every stride-th grid point along x, y and z.
    #[arg(long, default_value_t = 1)]
    stride: usize,
    /// Also write the parameters used as a TOML file (edit it and pass it back with --config).
    #[arg(long)]
    save_config: Option<PathBuf>,
}

pub fn run(args: WindArgs) -> anyhow::Result<()> {
    let mut cfg = match &args.config {
        Some(path) => WindConfig::from_toml_file(path)?,
        None => WindConfig::draw(args.regime, args.seed.unwrap_or(0)),
    };
    if let (Some(seed), Some(_)) = (args.seed, &args.config) {
        cfg.turbulence.seed = seed;
    }
    let export = TruthExport {
        t_end: args.t_end,
        t_step: args.t_step,
        stride: args.stride,
    };
    export.validate()?;

    let started = Instant::now();
    let atmo = Atmosphere::new(&cfg)?;
    let synth_s = started.elapsed().as_secs_f64();
    print_summary(&atmo, synth_s);

    if let Some(path) = &args.save_config {
        std::fs::write(path, cfg.to_toml_string())
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote parameters to {}", path.display());
    }
    if let Some(path) = &args.out {
        let started = Instant::now();
        atmo.write_truth_netcdf(path, &export)?;
        let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        let g = atmo.geometry();
        let s = export.stride;
        println!(
            "wrote {}: {} times (0..{} s every {} s) x {} x {} x {} points, {:.1} MB, in {:.2} s",
            path.display(),
            export.times().len(),
            args.t_end,
            args.t_step,
            g.nz.div_ceil(s),
            g.ny.div_ceil(s),
            g.nx.div_ceil(s),
            bytes as f64 / 1e6,
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn print_summary(atmo: &Atmosphere, synth_s: f64) {
    let cfg = atmo.config();
    let (m, t, g) = (&cfg.mean, &cfg.turbulence, &cfg.grid);
    let origin = match (cfg.regime, cfg.seed) {
        (Some(r), Some(s)) => format!("regime {r}, seed {s}"),
        _ => "parameters from config".to_string(),
    };
    println!("windswarm atmosphere: {origin}");
    println!(
        "  mean wind   U_ref {:.3} m/s at z_ref {} m, shear alpha {:.3}, from {:.1} deg, veer {:.2} deg/100 m",
        m.u_ref, m.z_ref, m.shear_exponent, m.direction_deg, m.veer_deg_per_100m
    );
    let ratio = if m.u_ref > 0.0 {
        m.gust_amplitude / m.u_ref
    } else {
        0.0
    };
    println!(
        "  gust        dU {:.3} m/s ({ratio:.3} U_ref), period {:.1} s",
        m.gust_amplitude, m.gust_period
    );
    let profile = match t.intensity_profile {
        IntensityProfile::MilF8785c => format!(
            "MIL-F-8785C (sigma_w = 0.1 u20 = {:.3} m/s)",
            0.1 * atmo.mean_wind().u20()
        ),
        IntensityProfile::Constant => format!("constant intensity I_u = {}", t.constant_intensity),
    };
    println!(
        "  turbulence  von Karman L = {} m (longitudinal integral scale {:.1} m), {profile} x {:.3}, seed {}",
        t.length_scale,
        t.length_scale * spectrum::LONGITUDINAL_SCALE_RATIO,
        t.intensity_factor,
        t.seed
    );
    let sb = Atmosphere::synthesis_box(cfg);
    println!(
        "  grid        {} x {} x {} over {} x {} x {} m (dx {:.2} m, dz {:.2} m); synthesised on {} levels ({:.0} m) and cropped, in {:.3} s",
        g.nx,
        g.ny,
        g.nz,
        g.length_north,
        g.length_east,
        g.height,
        g.length_north / g.nx as f64,
        cfg.dz(),
        sb.nz,
        sb.lz,
        synth_s
    );
    println!(
        "  height    U_N     U_E     U_D   speed   from |  sigma_u   sigma_v   sigma_w  (measured RMS / target, m/s)"
    );
    for s in summarize_levels(atmo, &SUMMARY_HEIGHTS) {
        let sig = |k: usize| format!("{:.3}/{:.3}", s.sigma_measured[k], s.sigma_target[k]);
        println!(
            "  {:>5} m {:>7.3} {:>7.3} {:>5.2} {:>7.3} {:>6.1} | {} {} {}",
            s.height,
            s.mean.n,
            s.mean.e,
            s.mean.d,
            s.speed,
            s.direction_deg,
            sig(0),
            sig(1),
            sig(2)
        );
    }
}
