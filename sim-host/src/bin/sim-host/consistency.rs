//! `sim-host consistency`: whether a replayed wind estimate follows the vehicle's ground
//! velocity or heading (no true wind needed), with its figure.

use anyhow::Context;
use estimator_core::Status;
use sim_host::consistency::{CheckOptions, ConsistencySample, check};
use sim_host::figure::{ScatterPanel, write_scatter_panels};
use sim_host::formats::estimates::Estimates;
use sim_host::formats::flight_log::FlightLog;
use sim_host::output::write_atomic;
use std::collections::HashMap;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ConsistencyArgs {
    /// Flight log (CSV, DESIGN.md schema), simulated or imported.
    #[arg(long)]
    log: PathBuf,
    /// Its estimates, as `sim-host replay` writes them (held and warming-up rows left out).
    #[arg(long)]
    estimates: PathBuf,
    /// Folder for `consistency.json` and `consistency.png`.
    #[arg(long)]
    out_dir: PathBuf,
    /// The vehicle to check in a multi-vehicle log (default: the only one).
    #[arg(long)]
    uas: Option<u32>,
    /// Knot spacing of the drifting wind fitted beside each test, s (default 30).
    #[arg(long)]
    drift_knot_s: Option<f64>,
    /// Block length of the 1-sigma, s: samples within a block taken as correlated (default 60).
    #[arg(long)]
    block_s: Option<f64>,
    /// Smallest |gain| the verdict counts, beside 3 sigma (default 0.05: a drag error of about
    /// 10 %; a correct airframe gives up to about 0.04 in moderate turbulence).
    #[arg(long)]
    gain_floor: Option<f64>,
    /// Smallest heading amplitude the verdict counts, m/s, beside 3 sigma (default 1: the
    /// wind's own variation shows as heading on a turning vehicle, up to about 0.8 m/s).
    #[arg(long)]
    heading_floor: Option<f64>,
}

/// Milliseconds, the key that pairs a log row with its estimate.
fn ms(t: f64) -> i64 {
    (t * 1000.0).round() as i64
}

pub fn run(args: ConsistencyArgs) -> anyhow::Result<()> {
    let log = FlightLog::read(&args.log)?;
    let est = Estimates::read(&args.estimates)?;
    let vehicles = log.vehicles();
    let uas = match (args.uas, vehicles.as_slice()) {
        (Some(u), v) if v.contains(&u) => u,
        (Some(u), v) => anyhow::bail!("{}: no vehicle {u} (it has {v:?})", args.log.display()),
        (None, [u]) => *u,
        (None, v) => anyhow::bail!(
            "{}: {} vehicles {v:?}: name one with --uas",
            args.log.display(),
            v.len()
        ),
    };
    let fresh: HashMap<i64, [f64; 2]> = est
        .rows
        .iter()
        .filter(|r| {
            r.uas == uas
                && !r.status.contains(Status::HELD)
                && !r.status.contains(Status::WARMING_UP)
        })
        .map(|r| {
            let w = r.est.to_array();
            (ms(r.t), [f64::from(w[0]), f64::from(w[1])])
        })
        .collect();
    anyhow::ensure!(
        !fresh.is_empty(),
        "{}: no fresh estimate of vehicle {uas} (is it the replay of {}?)",
        args.estimates.display(),
        args.log.display()
    );
    let samples: Vec<ConsistencySample> = log
        .vehicle(uas)
        .filter_map(|r| {
            Some(ConsistencySample {
                t: r.t,
                velocity: [r.vel[0], r.vel[1]],
                yaw: r.euler.yaw,
                wind: *fresh.get(&ms(r.t))?,
            })
        })
        .collect();
    let d = CheckOptions::default();
    let opts = CheckOptions {
        block_s: args.block_s.unwrap_or(d.block_s),
        drift_knot_s: args.drift_knot_s.unwrap_or(d.drift_knot_s),
        gain_floor: args.gain_floor.unwrap_or(d.gain_floor),
        heading_floor_m_s: args.heading_floor.unwrap_or(d.heading_floor_m_s),
    };
    let c = check(&samples, &opts)
        .with_context(|| format!("{} with {}", args.log.display(), args.estimates.display()))?;
    std::fs::create_dir_all(&args.out_dir)
        .with_context(|| format!("cannot create {}", args.out_dir.display()))?;
    let json = args.out_dir.join("consistency.json");
    let text = serde_json::to_string_pretty(&c)? + "\n";
    write_atomic(&json, text.as_bytes())
        .with_context(|| format!("cannot write {}", json.display()))?;
    let png = args.out_dir.join("consistency.png");
    draw(&png, &samples)?;
    println!(
        "{} samples: gain on the ground velocity {:+.3} +- {:.3} (N {:+.3} / E {:+.3}), yaw span {:.0} deg{} -> {}, {}",
        c.samples,
        c.isotropic_gain.value,
        c.isotropic_gain.sigma,
        c.gain[0][0].value,
        c.gain[1][1].value,
        c.yaw_span_deg,
        match &c.heading_amplitude_m_s {
            Some(a) => format!(
                ", heading amplitude {:.3} / {:.3} m/s",
                a[0].value, a[1].value
            ),
            None => " (too little for the heading fit)".into(),
        },
        json.display(),
        png.display()
    );
    println!("{}", c.verdict());
    Ok(())
}

/// The estimated wind against ground speed, course (where the vehicle moves) and yaw.
fn draw(path: &std::path::Path, s: &[ConsistencySample]) -> anyhow::Result<()> {
    let against = |x: &dyn Fn(&ConsistencySample) -> Option<f64>, k: usize| -> Vec<(f64, f64)> {
        s.iter().filter_map(|p| Some((x(p)?, p.wind[k]))).collect()
    };
    let speed = |p: &ConsistencySample| Some(p.velocity[0].hypot(p.velocity[1]));
    let course = |p: &ConsistencySample| {
        (p.velocity[0].hypot(p.velocity[1]) > 1.0)
            .then(|| p.velocity[1].atan2(p.velocity[0]).to_degrees())
    };
    let yaw = |p: &ConsistencySample| Some(p.yaw.to_degrees());
    let sets: Vec<[Vec<(f64, f64)>; 2]> = [&speed as &dyn Fn(&_) -> _, &course, &yaw]
        .iter()
        .map(|x| [against(*x, 0), against(*x, 1)])
        .collect();
    let panel = |title, x_label, k: usize| ScatterPanel {
        title,
        x_label,
        y_label: "estimated wind [m/s]",
        sets: vec![("wind N", &sets[k][0]), ("wind E", &sets[k][1])],
        diagonal: false,
    };
    let mut panels = vec![panel("against ground speed", "ground speed [m/s]", 0)];
    if !sets[1][0].is_empty() {
        panels.push(panel("against course (moving > 1 m/s)", "course [deg]", 1));
    }
    panels.push(panel("against heading", "yaw [deg]", 2));
    write_scatter_panels(path, &panels)?;
    Ok(())
}
