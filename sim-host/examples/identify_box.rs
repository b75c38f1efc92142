//! Experiment: does the identification's drag error depend on the periodic box, and does a
//! longer flight lower it where the turbulence does not repeat?
//!
//! Flies the identification pattern as `sim-host robustness` does (cell 0: the paper's
//! airframe, typical noise, moderate wind drawn from `derive(seed, 0x1d)`) in the paper's
//! 210 m box or in the 840 m box (256 x 256 points, the reconstruction study's `wide`), and
//! prints `seed,box,minutes,drag_xy_err_pct,thrust_scale_err_pct`.
//!
//! `cargo run --release -p sim-host --example identify_box -- FIRST_SEED N paper|wide [MISSION.toml]`

use sim_host::atmosphere::{Regime, WindConfig};
use sim_host::flight::config::FlightConfig;
use sim_host::flight::sensors::NoiseMode;
use sim_host::identify::{IdentifyOptions, identify};
use sim_host::robustness::{CELLS, IDENTIFY_MISSION, fly_through, identification_error, mission};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: identify_box FIRST_SEED N paper|wide [MISSION.toml]";
    let [_, first, n, kind, rest @ ..] = args.as_slice() else {
        return Err(usage.into());
    };
    let (first, n): (u64, u64) = (first.parse()?, n.parse()?);
    let wide = match kind.as_str() {
        "paper" => false,
        "wide" => true,
        other => return Err(format!("box `{other}`: expected paper or wide").into()),
    };
    let (text, source) = match rest.first() {
        Some(path) => (std::fs::read_to_string(path)?, path.clone()),
        None => (IDENTIFY_MISSION.to_string(), "identify.toml".to_string()),
    };
    let flight = mission(&text, &source)?;
    let cell = &CELLS[0];
    for seed in first..first + n {
        let stream = sim_host::seed::derive(seed, 0x1d);
        let mut wind = WindConfig::draw(Regime::Moderate, stream);
        if wide {
            wind.grid.nx = 256;
            wind.grid.ny = 256;
            wind.grid.length_north = 840.0;
            wind.grid.length_east = 840.0;
        }
        let rows = fly_through(&cell.config(NoiseMode::Typical), &flight, &wind, stream)?;
        let minutes = rows.last().map_or(0.0, |r| r.t / 60.0);
        let id = identify(
            &rows,
            &FlightConfig::default(),
            &IdentifyOptions::default(),
            &source,
        )?;
        let e = identification_error(seed, cell, &id);
        println!(
            "{seed},{kind},{minutes:.1},{:.3},{:.3}",
            e.drag_xy_pct, e.thrust_scale_pct
        );
    }
    Ok(())
}
