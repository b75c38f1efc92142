//! A few seconds of training on a tiny synthetic split: the validation loss falls, a resumed
//! run continues the same history, and the run exports to a blob the core accepts.

use estimator_core::{Blob, FeatureSet, MAX_INPUTS, N_FEATURES, Target};
use trainer::data::{FlightInfo, Split, VehicleSeries};
use trainer::export::{export, flatten, model_from_blob};
use trainer::model::WindLstmConfig;
use trainer::training::{RunDir, TrainingConfig, device, load_model, train};

/// VehicleSeries whose label at t is a fixed linear function of the features at t - 1, so the
/// window's last frame determines its target.
fn synthetic(name: &str, seed: u64, series: usize, len: usize) -> Split {
    let mut out = Split {
        name: name.into(),
        ..Split::default()
    };
    for s in 0..series {
        let mut features = Vec::with_capacity(len);
        for t in 0..len {
            let f: [f32; MAX_INPUTS] = std::array::from_fn(|k| {
                let z = sim_host::seed::derive(seed + s as u64, (t * N_FEATURES + k) as u64);
                ((z >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
            });
            features.push(f);
        }
        let labels = (0..len)
            .map(|t| {
                let f = features[t.saturating_sub(1)];
                [2.0 * f[0] - f[7], f[1] + 0.5 * f[8], 0.3 * f[2]]
            })
            .collect();
        out.flights.push(FlightInfo {
            file: format!("{name}_{s}.csv").into(),
            seed: seed + s as u64,
            regime: "low".into(),
            left_domain: false,
        });
        out.series.push(VehicleSeries {
            flight: s,
            uas: 0,
            features,
            labels,
        });
    }
    out
}

fn config(epochs: usize) -> TrainingConfig {
    let model = WindLstmConfig::new()
        .with_hidden(8)
        .with_head_hidden(16)
        .with_window(8);
    TrainingConfig::new(model)
        .with_epochs(epochs)
        .with_batch_size(32)
        .with_lr(1e-2)
        .with_stride(1)
        .with_val_stride(4)
        .with_augment_rotation(false)
        .with_plateau_patience(100)
        .with_early_stop_patience(100)
}

#[test]
fn loss_falls_resume_continues_and_export_loads() {
    let train_split = synthetic("train", 1, 4, 120);
    let val_split = synthetic("val", 100, 2, 120);
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let dev = device();

    let first = train(&train_split, &val_split, &run, config(3), false, &dev, true).unwrap();
    let h = &first.state.history;
    assert_eq!(h.len(), 3);
    let resumed = train(&train_split, &val_split, &run, config(8), true, &dev, true).unwrap();
    let h8 = &resumed.state.history;
    assert_eq!(h8.len(), 8);
    assert_eq!(&h8[..3], &h[..]);
    let (v1, v8) = (h8[0].val_loss, h8[7].val_loss);
    assert!(v8 < 0.5 * v1, "validation loss {v1} -> {v8}");
    assert!(resumed.state.best_val <= v8);
    // The loss curve, as CSV and as the paper's Figure 6.
    let csv = std::fs::read_to_string(run.join("loss_curve.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 8);
    let png = std::fs::read(run.join("loss_curve.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // The exported blob holds the best model's tensors.
    let blob_path = dir.path().join("weights.bin");
    let summary = export(&run, &blob_path).unwrap();
    let bytes = std::fs::read(&blob_path).unwrap();
    assert_eq!(bytes.len(), summary.bytes);
    let blob = Blob::new_checked(&bytes).unwrap();
    // Loaded with the default parameters: trained for the paper's vehicle at 10 Hz.
    assert_eq!(blob.meta().trained_for, estimator_core::TrainedFor::PAPER);
    let model_config = config(1).model;
    assert_eq!(*blob.arch(), model_config.arch());
    let best = load_model(&RunDir(run), &model_config, &dev).unwrap();
    let back = model_from_blob(&bytes, &model_config, &dev).unwrap();
    let arch = model_config.arch();
    assert_eq!(
        flatten(&back, &arch).unwrap(),
        flatten(&best, &arch).unwrap()
    );
}

#[test]
fn hybrid_exports_its_features_target_envelope_and_airframe() {
    let mut train_split = synthetic("train", 1, 4, 120);
    let mut val_split = synthetic("val", 100, 2, 120);
    // Splits loaded for another vehicle (`trainer train --config`): the blob records it.
    let mut vehicle = estimator_core::EstimatorParams::DEFAULT;
    vehicle.physics.airframe.cd_xy = 0.095;
    vehicle.physics.airframe.mass = 3.1;
    vehicle.physics.sample_period = 0.05;
    train_split.params = vehicle;
    val_split.params = vehicle;
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("hybrid");
    let mut cfg = config(2).with_residual_smoothing(Some(3));
    cfg.model.inputs = MAX_INPUTS;
    train(&train_split, &val_split, &run, cfg, false, &device(), true).unwrap();
    let blob_path = dir.path().join("hybrid.bin");
    export(&run, &blob_path).unwrap();
    let bytes = std::fs::read(&blob_path).unwrap();
    let blob = Blob::new_checked(&bytes).unwrap();
    assert_eq!(usize::from(blob.arch().inputs), MAX_INPUTS);
    let meta = blob.meta();
    assert_eq!(meta.features, FeatureSet::PaperWithPhysics);
    assert_eq!(meta.target, Target::ResidualOnPhysics { smoothing: 3 });
    assert_eq!(
        meta.trained_for,
        estimator_core::TrainedFor::of(&vehicle.physics)
    );
    // The envelope is the training range (uniform features in [-1, 1], normalised) plus the
    // margin: bounded, and wider than the data.
    for k in 0..MAX_INPUTS {
        let (lo, hi) = (meta.envelope.min[k], meta.envelope.max[k]);
        assert!(
            lo > -10.0 && hi < 10.0 && lo < -1.0 && hi > 1.0,
            "{k}: [{lo}, {hi}]"
        );
    }

    // A paper-target config that takes 14 inputs cannot be declared by a blob of 12.
    let mut bad = config(1);
    bad.model.inputs = 12;
    let err = train(
        &train_split,
        &val_split,
        &dir.path().join("bad"),
        bad,
        false,
        &device(),
        true,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(err.contains("model.inputs = 12"), "{err}");
}

#[test]
fn a_spent_budget_starts_no_epoch() {
    let train_split = synthetic("train", 1, 2, 60);
    let val_split = synthetic("val", 100, 1, 60);
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(5).with_max_minutes(Some(0.0));
    let o = train(
        &train_split,
        &val_split,
        &dir.path().join("r"),
        cfg,
        false,
        &device(),
        true,
    )
    .unwrap();
    assert_eq!(o.state.epochs_done, 0);
}
