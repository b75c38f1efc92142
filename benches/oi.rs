//! Optimal-interpolation cost against the number of observations: conditioning (the dense
//! covariance and its Cholesky factor) and the posterior standard deviation of one block of
//! 256 output points from its local neighbourhood. The observations are a swarm-like set of
//! vertical tracks at 1 Hz; what the swarm size and rate change is their number.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use pinn::oi::fit::{Conditioning, MeanBasis, Posterior};
use pinn::oi::prior::{Prior, PriorParams, SigmaProfile};

fn prior() -> Prior {
    Prior::new(
        PriorParams {
            length_scale: 100.0,
            sigma_scale: 1.0,
            vertical_sigma_scale: 1.0,
            layer_fraction: 0.3,
            layer_time_scale: 120.0,
            layer_height_scale: 50.0,
            layer_shape: pinn::oi::LayerShape::Matern32,
            gust_sigma: 0.1,
            gust_time_scale: 60.0,
            noise_scale: 1.0,
            vertical_noise_scale: 1.0,
            vehicle_bias: 0.0,
            vertical_vehicle_bias: 0.0,
        },
        SigmaProfile {
            heights: vec![0.0, 1000.0],
            horizontal: vec![0.5, 0.35],
            vertical: vec![0.3, 0.3],
        },
        [6.0, -4.0],
        None,
    )
}

/// `n` observations: vehicles 50 m apart climbing at 2.5 m/s, one per second each.
fn tracks(n: usize) -> Conditioning {
    let vehicles = n.div_ceil(400).max(1);
    let mut c = Conditioning::default();
    for i in 0..n {
        let (v, t) = (i % vehicles, (i / vehicles) as f64);
        let h = 5.0 + 2.5 * t;
        c.points
            .push([50.0 * (v / 4) as f64, 50.0 * (v % 4) as f64, h, t]);
        c.wind.push([
            4.0 + 0.004 * h + 0.3 * (0.1 * t + v as f64).sin(),
            -3.0,
            0.1 * (0.2 * t).cos(),
        ]);
        c.noise.push([0.05, 0.05, 0.08]);
        c.vehicle.push(v as u32);
    }
    c
}

fn basis() -> MeanBasis {
    MeanBasis {
        degree: 3,
        height: [0.0, 1000.0],
        vertical: pinn::oi::VerticalMean::Constant,
    }
}

fn conditioning(c: &mut Criterion) {
    let mut group = c.benchmark_group("oi_condition");
    group.sample_size(10);
    for n in [250usize, 500, 1000, 2000, 3000] {
        let data = tracks(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &data, |b, data| {
            b.iter(|| black_box(Posterior::new(prior(), basis(), data).expect("SPD").reml))
        });
    }
    group.finish();
}

fn standard_deviation(c: &mut Criterion) {
    let mut group = c.benchmark_group("oi_std_block256");
    group.sample_size(10);
    let post = Posterior::new(prior(), basis(), &tracks(2000)).expect("SPD");
    // One height and time, a 16 x 16 plane: one block.
    let plane: Vec<[f64; 4]> = (0..256)
        .map(|i| {
            [
                -105.0 + 14.0 * (i / 16) as f64,
                -105.0 + 14.0 * (i % 16) as f64,
                500.0,
                200.0,
            ]
        })
        .collect();
    for local in [50usize, 100, 150, 250] {
        group.bench_with_input(BenchmarkId::from_parameter(local), &local, |b, &local| {
            b.iter(|| black_box(post.std(&plane, local)[17][0]))
        });
    }
    group.finish();
}

criterion_group!(benches, conditioning, standard_deviation);
criterion_main!(benches);
