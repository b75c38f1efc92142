//! Flight simulator speed: vehicle-seconds simulated per wall-clock second per core.
//!
//! Target (issue 4): >= 5000x real time per core, i.e. one 400 s paper flight at the default
//! 2 ms step in under 0.08 s. `cargo bench --bench flight`; criterion reports the time of one
//! 400 s single-vehicle flight (divide 400 s by it for the real-time factor).

use criterion::{Criterion, criterion_group, criterion_main};
use sim_host::atmosphere::{UniformWind, WindNed};
use sim_host::flight_config::FlightConfig;
use sim_host::mission::{Formation, FormationPreset, Mission};
use sim_host::swarm::Swarm;
use sim_host::vehicle::WindSampling;
use std::hint::black_box;

fn fly(config: &FlightConfig, formation: &Formation, wind: &UniformWind) -> usize {
    let tracks = Mission::paper().tracks(formation, None, "bench").unwrap();
    let mut swarm = Swarm::new(config, formation, tracks, 7).unwrap();
    let mut rows = 0;
    swarm
        .fly(wind, 400.0, None, |r| {
            rows += black_box(r).len();
            Ok(())
        })
        .unwrap();
    rows
}

fn bench_flight(c: &mut Criterion) {
    let one = Formation {
        name: "one".into(),
        slots: vec![[0.0, 0.0]],
    };
    let grid = Formation::preset(FormationPreset::Grid3x3);
    let wind = UniformWind(WindNed::new(4.0, -2.0, 0.1));
    let mut g = c.benchmark_group("flight_400s");
    g.sample_size(20);
    let config = FlightConfig::default();
    g.bench_function("1_vehicle_uniform_wind", |b| {
        b.iter(|| fly(&config, &one, &wind))
    });
    g.bench_function("9_vehicles_uniform_wind", |b| {
        b.iter(|| fly(&config, &grid, &wind))
    });
    let mut stage = FlightConfig::default();
    stage.integration.wind_sampling = WindSampling::PerStage;
    g.bench_function("1_vehicle_uniform_wind_per_stage", |b| {
        b.iter(|| fly(&stage, &one, &wind))
    });
    g.finish();
}

criterion_group!(benches, bench_flight);
criterion_main!(benches);
