//! Sampling the wind once per 2 ms step (held over the RK4 stages) against sampling it at
//! every stage, and both against a 0.5 ms reference, through the real atmosphere.
//!
//! Run with `--nocapture` to see the differences quoted in `sim-host/FLIGHT.md`.

use sim_host::atmosphere::{Atmosphere, Regime, WindConfig};
use sim_host::flight::config::FlightConfig;
use sim_host::flight::mission::{Formation, Mission};
use sim_host::flight::swarm::Swarm;
use sim_host::flight::vehicle::WindSampling;
use sim_host::formats::flight_log::FlightLogRow;

fn fly(atmo: &Atmosphere, sampling: WindSampling, step_s: f64) -> Vec<FlightLogRow> {
    let mut config = FlightConfig::default();
    config.integration.wind_sampling = sampling;
    config.integration.step_s = step_s;
    let f = Formation {
        name: "one".into(),
        slots: vec![[30.0, -40.0]],
    };
    let tracks = Mission::paper()
        .tracks(&f, Some(atmo.domain()), "test")
        .unwrap();
    let mut swarm = Swarm::new(&config, &f, tracks, 0).unwrap();
    let mut rows = Vec::new();
    swarm
        .fly(atmo, 400.0, Some(atmo.domain()), |r| {
            rows.extend_from_slice(r);
            Ok(())
        })
        .unwrap();
    rows
}

/// Largest differences in position (m), velocity (m/s), acceleration (m/s^2) and attitude (rad).
fn diff(a: &[FlightLogRow], b: &[FlightLogRow]) -> [f64; 4] {
    let mut d = [0.0f64; 4];
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.t, y.t);
        for i in 0..3 {
            d[0] = d[0].max((x.pos[i] - y.pos[i]).abs());
            d[1] = d[1].max((x.vel[i] - y.vel[i]).abs());
            d[2] = d[2].max((x.acc[i] - y.acc[i]).abs());
            let (xe, ye) = (x.euler.to_vector(), y.euler.to_vector());
            d[3] = d[3].max((xe[i] - ye[i]).abs());
        }
    }
    d
}

fn sci(d: &[f64; 4]) -> String {
    d.iter()
        .map(|x| format!("{x:.2e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[test]
fn per_step_wind_matches_per_stage_wind_far_below_the_signal() {
    let atmo = Atmosphere::new(&WindConfig::draw(Regime::High, 11)).unwrap();
    let step = fly(&atmo, WindSampling::PerStep, 0.002);
    let stage = fly(&atmo, WindSampling::PerStage, 0.002);
    let fine = fly(&atmo, WindSampling::PerStage, 0.0005);
    let d_mode = diff(&step, &stage);
    let d_step = diff(&step, &fine);
    let d_stage = diff(&stage, &fine);
    // The size of what the estimator must see: the acceleration the wind causes.
    let acc_rms = (step
        .iter()
        .map(|r| r.acc[0] * r.acc[0] + r.acc[1] * r.acc[1])
        .sum::<f64>()
        / step.len() as f64)
        .sqrt();
    println!(
        "max |per-step - per-stage| (pos m, vel m/s, acc m/s^2, att rad): {}",
        sci(&d_mode)
    );
    println!("max |per-step 2 ms - per-stage 0.5 ms|: {}", sci(&d_step));
    println!("max |per-stage 2 ms - per-stage 0.5 ms|: {}", sci(&d_stage));
    println!("horizontal acceleration RMS over the flight: {acc_rms:.3} m/s^2");
    // Holding the wind over the step costs no more than the 2 ms step itself does ...
    for k in 1..4 {
        assert!(
            d_mode[k] <= 1.5 * d_stage[k],
            "component {k}: {d_mode:?} vs {d_stage:?}"
        );
    }
    // ... and both are far below the wind's own signature in the features.
    assert!(d_mode[0] < 1e-2 && d_mode[1] < 2e-3, "{d_mode:?}");
    assert!(
        d_step[2] < 0.05 * acc_rms,
        "{d_step:?} vs acceleration RMS {acc_rms}"
    );
}
