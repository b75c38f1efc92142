//! Atmosphere benchmarks: turbulence synthesis of the default field (padded and periodic) and
//! sampling throughput (random points and swarm-like trajectories). Single-threaded.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sim_host::atmosphere::synth::TurbulenceSynth;
use sim_host::atmosphere::{Atmosphere, Regime, SamplePoint, WindConfig, WindNed};

fn synthesis(c: &mut Criterion) {
    let mut group = c.benchmark_group("synthesis");
    group.sample_size(20);
    for (name, padding) in [("default_padded", 4.0), ("periodic_unpadded", 0.0)] {
        let mut cfg = WindConfig::draw(Regime::Moderate, 7);
        cfg.turbulence.vertical_padding = padding;
        let dims = Atmosphere::synthesis_box(&cfg);
        let mut plan = TurbulenceSynth::new(dims);
        let label = format!("{name}_{}x{}x{}", dims.nx, dims.ny, dims.nz);
        group.bench_function(format!("fft_only/{label}"), |b| {
            b.iter(|| {
                let f = plan.synthesize(black_box(11), cfg.turbulence.length_scale);
                black_box(f.components[2][17]);
            })
        });
        group.bench_function(format!("atmosphere/{label}"), |b| {
            b.iter(|| black_box(Atmosphere::with_plan(black_box(&cfg), &mut plan).expect("valid")))
        });
    }
    group.finish();
}

/// xorshift for benchmark inputs only.
fn next(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

fn sampling(c: &mut Criterion) {
    let atmo = Atmosphere::new(&WindConfig::draw(Regime::Moderate, 7)).expect("valid");
    let n = 1 << 20;
    let mut s = 0x1234_5678_9abc_def1u64;
    let random: Vec<SamplePoint> = (0..n)
        .map(|_| SamplePoint {
            north: 210.0 * next(&mut s) - 105.0,
            east: 210.0 * next(&mut s) - 105.0,
            height: 1010.0 * next(&mut s),
            t: 400.0 * next(&mut s),
        })
        .collect();
    // 16 vehicles climbing at 2.94 m/s, sampled every 2 ms: what the flight simulator asks.
    let swarm: Vec<SamplePoint> = (0..n)
        .map(|i| {
            let (k, v) = (i / 16, i % 16);
            let t = k as f64 * 0.002;
            SamplePoint {
                north: -75.0 + 50.0 * (v / 4) as f64,
                east: -75.0 + 50.0 * (v % 4) as f64,
                height: (t * 2.94).min(1000.0),
                t,
            }
        })
        .collect();
    let mut out = vec![WindNed::default(); n];
    let mut group = c.benchmark_group("sampling");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(20);
    group.bench_function("random_points", |b| {
        b.iter(|| atmo.sample_batch(black_box(&random), &mut out))
    });
    group.bench_function("swarm_trajectories", |b| {
        b.iter(|| atmo.sample_batch(black_box(&swarm), &mut out))
    });
    group.finish();
}

criterion_group!(benches, synthesis, sampling);
criterion_main!(benches);
