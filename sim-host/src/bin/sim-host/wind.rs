//! `sim-host wind`: draw or read an atmosphere, print its summary, export the truth field.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use sim_host::atmosphere::{Atmosphere, Regime, TruthExport, WindConfig, describe};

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
    print!("{}", describe(&atmo, Some(synth_s)));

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
