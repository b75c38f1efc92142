//! Experiment: identifying one airframe from several identification flights, each its own
//! wind and noise draw, against each flight alone.
//!
//! Flies the identification pattern `flights` times as `sim-host robustness
//! --identification-flights N` does (cell 0: the paper's airframe, typical noise, moderate
//! wind; flight k drawn from the stream `robustness` gives it) and prints per seed each
//! flight's identification error alone and the joint one:
//! `seed,flights,which,drag_xy_err_pct,drag_z_err_pct,thrust_scale_err_pct`.
//!
//! `cargo run --release -p sim-host --example identify_flights -- FIRST_SEED N FLIGHTS`

use sim_host::flight::config::FlightConfig;
use sim_host::identify::{FlightRows, IdentifyOptions, drag_per_mass, identify_flights};
use sim_host::robustness::{CELLS, identification_flight};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, first, n, flights] = args.as_slice() else {
        return Err("usage: identify_flights FIRST_SEED N FLIGHTS".into());
    };
    let (first, n, flights): (u64, u64, usize) = (first.parse()?, n.parse()?, flights.parse()?);
    let cell = &CELLS[0];
    let start = FlightConfig::default();
    let opts = IdentifyOptions::default();
    let [true_xy, true_z] = drag_per_mass(&start.airframe);
    for seed in first..first + n {
        let logs = (0..flights)
            .map(|k| identification_flight(cell, seed, k))
            .collect::<Result<Vec<_>, _>>()?;
        let rows: Vec<FlightRows> = logs
            .iter()
            .map(|rows| FlightRows {
                rows,
                name: "flight",
            })
            .collect();
        let mut cases: Vec<(String, Vec<FlightRows>)> = (0..flights)
            .map(|k| (format!("flight {k}"), vec![rows[k]]))
            .collect();
        cases.push(("joint".into(), rows.clone()));
        for (which, set) in cases {
            let r = identify_flights(&set, &start, &opts)?.identification;
            println!(
                "{seed},{flights},{which},{:.3},{:.3},{:.3}",
                100.0 * (r.drag_xy_per_mass / true_xy - 1.0),
                100.0 * (r.drag_z_per_mass / true_z - 1.0),
                100.0 * (r.thrust_scale - 1.0),
            );
        }
    }
    Ok(())
}
