//! A rotated flight gives the rotated estimate: the core's drag inversion on rotated features
//! (tilt rotated, roll/pitch recomputed at yaw 0) returns the rotated wind; the batcher
//! rotates features and target together.

use estimator_core::{
    DragInversion, FeatureFrame, MAX_INPUTS, N_FEATURES, NormStats, PhysicsParams,
};
use trainer::augment::HorizontalRotation;
use trainer::data::{Split, VehicleSeries, WindowBatcher, WindowRef, target_at};
use trainer::training::device;

fn frames(n: usize) -> Vec<[f32; N_FEATURES]> {
    (0..n)
        .map(|t| {
            let s = t as f32 * 0.1;
            [
                1.5 * (0.3 * s).sin(),
                -0.8 + 0.4 * (0.2 * s).cos(),
                0.2 * (0.5 * s).sin(),
                0.3 * (0.7 * s).cos(),
                -0.2 * (0.4 * s).sin(),
                0.1 * (0.9 * s).cos(),
                24.0 + 1.5 * (0.6 * s).sin(),
                0.08 * (0.35 * s).sin() + 0.03,
                -0.06 + 0.05 * (0.25 * s).cos(),
                0.4 * (0.1 * s).sin(),
                -0.3 * (0.15 * s).cos(),
            ]
        })
        .collect()
}

#[test]
fn rotated_flight_gives_rotated_physics_estimate() {
    let f = frames(200);
    let params = PhysicsParams::default();
    let mut base = DragInversion::new(&params);
    let reference: Vec<[f32; 3]> = f
        .iter()
        .map(|x| {
            base.update(&FeatureFrame::from_array(*x), 0.0)
                .unwrap()
                .wind
                .to_array()
        })
        .collect();
    for psi in [0.3, 1.0, 2.5, -2.0] {
        let r = HorizontalRotation::new(psi);
        let mut est = DragInversion::new(&params);
        let mut worst = 0.0f32;
        for (x, w) in f.iter().zip(&reference) {
            let got = est
                .update(&FeatureFrame::from_array(r.features(x)), 0.0)
                .unwrap()
                .wind
                .to_array();
            let want = r.wind(w);
            for k in 0..3 {
                worst = worst.max((got[k] - want[k]).abs());
            }
        }
        // f32 features, f32 physics: a few mm/s.
        assert!(worst < 5e-3, "psi {psi}: worst {worst} m/s");
    }
}

/// The frames as input rows, with a made-up physics wind in the three physics slots.
fn rows(f: &[[f32; N_FEATURES]]) -> Vec<[f32; MAX_INPUTS]> {
    f.iter()
        .enumerate()
        .map(|(t, x)| {
            let mut r = [0.0f32; MAX_INPUTS];
            r[..N_FEATURES].copy_from_slice(x);
            r[N_FEATURES..].copy_from_slice(&[-2.5 + 0.02 * t as f32, 0.8, 0.1]);
            r
        })
        .collect()
}

fn one_series_split(features: Vec<[f32; MAX_INPUTS]>, labels: Vec<[f32; 3]>) -> Split {
    Split {
        series: vec![VehicleSeries {
            flight: 0,
            uas: 0,
            features,
            labels,
        }],
        ..Split::default()
    }
}

#[test]
fn batcher_rotates_features_and_target_together() {
    let f = frames(60);
    let labels: Vec<[f32; 3]> = (0..60)
        .map(|t| [-3.0 + 0.01 * t as f32, 1.0, 0.2])
        .collect();
    let split = one_series_split(rows(&f), labels.clone());
    let batcher = WindowBatcher {
        split: &split,
        norm: NormStats::IDENTITY,
        window: 10,
        inputs: N_FEATURES,
        residual: None,
    };
    let w = [WindowRef {
        series: 0,
        start: 5,
    }];
    let psi = 0.7;
    let b = batcher.batch(&w, Some(&[psi]), &device());
    let r = HorizontalRotation::new(psi);
    let step3 = b.steps[3].clone().into_data().try_to_vec::<f32>().unwrap();
    assert_eq!(
        step3,
        r.features(&f[8]).to_vec(),
        "the paper model reads 11"
    );
    let y = b.targets.into_data().try_to_vec::<f32>().unwrap();
    assert_eq!(
        y,
        r.wind(&labels[15]).to_vec(),
        "target: the label after the window"
    );
}

#[test]
fn hybrid_batcher_rotates_physics_and_residual_target() {
    let f = frames(60);
    let labels: Vec<[f32; 3]> = (0..60)
        .map(|t| [-3.0 + 0.01 * t as f32, 1.0, 0.2])
        .collect();
    let x = rows(&f);
    let split = one_series_split(x.clone(), labels.clone());
    let batcher = WindowBatcher {
        split: &split,
        norm: NormStats::IDENTITY,
        window: 10,
        inputs: MAX_INPUTS,
        residual: Some(4),
    };
    let w = [WindowRef {
        series: 0,
        start: 5,
    }];
    let psi = -1.2;
    let b = batcher.batch(&w, Some(&[psi]), &device());
    let r = HorizontalRotation::new(psi);
    let step3 = b.steps[3].clone().into_data().try_to_vec::<f32>().unwrap();
    assert_eq!(step3, r.row(&x[8]).to_vec(), "14 inputs, physics rotated");
    assert_eq!(
        &step3[N_FEATURES..],
        &r.wind(&[x[8][11], x[8][12], x[8][13]])
    );
    // Residual: the label at 15 minus the mean of the physics of frames 11..=14.
    let mean: [f32; 3] =
        std::array::from_fn(|k| (11..15).map(|t| x[t][N_FEATURES + k]).sum::<f32>() / 4.0);
    let want = r.wind(&std::array::from_fn(|k| labels[15][k] - mean[k]));
    let y = b.targets.into_data().try_to_vec::<f32>().unwrap();
    for k in 0..3 {
        assert!((y[k] - want[k]).abs() < 1e-5, "{y:?} vs {want:?}");
    }
    // The trainer's own target for this window is the unrotated residual, and the batcher's
    // target is exactly that rotated.
    let unrotated = target_at(&split.series[0], 15, Some(4));
    let rotated = r.wind(&unrotated);
    for k in 0..3 {
        let want = labels[15][k] - mean[k];
        assert!((unrotated[k] - want).abs() < 1e-5, "{unrotated:?}");
        assert!((y[k] - rotated[k]).abs() < 1e-6, "{y:?} vs {rotated:?}");
    }
}
