//! Export round trip: burn model -> blob -> `Blob::new_checked` -> the core's forward pass,
//! within 1e-5 of burn's (and of burn's own `BiLstm`) on random windows, for the default
//! model and the paper's h = 256; blob -> burn model gives the same tensors back; a blob of
//! another architecture is refused by name.

use burn::tensor::{Tensor, TensorData};
use estimator_core::{Arch, Blob, ModelMeta, N_FEATURES, NormStats};
use trainer::export::{encode_blob, flatten, model_from_blob};
use trainer::model::WindLstmConfig;
use trainer::reference::BurnWindLstm;
use trainer::training::device;

/// Deterministic pseudo-random values in [-1, 1).
fn noise(seed: u64, n: usize) -> Vec<f32> {
    (0..n as u64)
        .map(|i| {
            let z = sim_host::seed::derive(seed, i);
            ((z >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        })
        .collect()
}

fn norm() -> NormStats {
    let mut n = NormStats::IDENTITY;
    for k in 0..N_FEATURES {
        n.feature_mean[k] = 0.1 * k as f32 - 0.3;
        n.feature_std[k] = 0.5 + 0.2 * k as f32;
    }
    n.feature_mean[6] = 25.0;
    n.target_mean = [-3.0, 1.5, 0.1];
    n.target_std = [4.0, 3.0, 0.4];
    n
}

/// Worst |burn - core| and |hand - burn BiLstm| over `windows` random windows.
fn agreement(arch: Arch, windows: usize, seed: u64) -> (f32, f32) {
    let dev = device();
    dev.seed(seed);
    let config = WindLstmConfig::from_arch(&arch);
    let model = config.init(&dev);
    let norm = norm();
    let bytes = encode_blob(
        &arch,
        &ModelMeta::paper(arch.window),
        &norm,
        &flatten(&model, &arch).unwrap(),
    )
    .unwrap();
    let blob = Blob::new_checked(&bytes).unwrap();
    let core = blob.model();
    let mut scratch = vec![0.0f32; arch.scratch_len()];
    let l = arch.window as usize;

    // Raw frames around the statistics, normalised as the core does.
    let raw = noise(seed + 1, windows * l * N_FEATURES);
    let frames: Vec<[f32; N_FEATURES]> = raw
        .chunks(N_FEATURES)
        .map(|c| std::array::from_fn(|k| norm.feature_mean[k] + 2.0 * norm.feature_std[k] * c[k]))
        .collect();
    let mut normalised = vec![0.0f32; frames.len() * N_FEATURES];
    for (f, out) in frames.iter().zip(normalised.chunks_mut(N_FEATURES)) {
        norm.normalise_into(f, out);
    }
    let x = Tensor::<3>::from_data(TensorData::new(normalised, [windows, l, N_FEATURES]), &dev);
    let hand = model
        .forward_window(x.clone())
        .into_data()
        .try_to_vec::<f32>()
        .unwrap();
    let burn_ref = BurnWindLstm::from_model(&model, &dev)
        .forward(x)
        .into_data()
        .try_to_vec::<f32>()
        .unwrap();
    let (mut worst_core, mut worst_ref) = (0.0f32, 0.0f32);
    for w in 0..windows {
        let y = core
            .forward_normalised(frames[w * l..(w + 1) * l].iter(), &mut scratch)
            .unwrap();
        for k in 0..3 {
            worst_core = worst_core.max((y[k] - hand[3 * w + k]).abs());
            worst_ref = worst_ref.max((burn_ref[3 * w + k] - hand[3 * w + k]).abs());
        }
    }
    (worst_core, worst_ref)
}

#[test]
fn default_model_agrees_with_the_core_and_burn_bilstm() {
    let (core, reference) = agreement(Arch::DEFAULT, 16, 7);
    eprintln!("h = 16: |burn - core| <= {core:e}, |hand - burn BiLstm| <= {reference:e}");
    assert!(core < 1e-5, "burn vs core: {core}");
    assert!(reference < 1e-5, "hand LSTM vs burn BiLstm: {reference}");
}

#[test]
fn paper_model_h256_agrees_with_the_core() {
    let (core, reference) = agreement(Arch::PAPER, 3, 11);
    eprintln!("h = 256: |burn - core| <= {core:e}, |hand - burn BiLstm| <= {reference:e}");
    assert!(core < 1e-5, "burn vs core: {core}");
    assert!(reference < 1e-5, "hand LSTM vs burn BiLstm: {reference}");
}

#[test]
fn blob_round_trips_and_another_arch_is_refused_by_name() {
    let dev = device();
    dev.seed(3);
    let arch = Arch {
        hidden: 5,
        layers: 3,
        head_hidden: 7,
        window: 12,
        ..Arch::DEFAULT
    };
    let config = WindLstmConfig::from_arch(&arch);
    assert_eq!(config.arch(), arch);
    let model = config.init(&dev);
    let flat = flatten(&model, &arch).unwrap();
    let bytes = encode_blob(&arch, &ModelMeta::paper(arch.window), &norm(), &flat).unwrap();
    let back = model_from_blob(&bytes, &config, &dev).unwrap();
    assert_eq!(flatten(&back, &arch).unwrap(), flat);

    let other = WindLstmConfig::from_arch(&Arch { hidden: 6, ..arch });
    let err = model_from_blob(&bytes, &other, &dev)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("hidden = 5") && err.contains("hidden = 6"),
        "{err}"
    );
    let other = WindLstmConfig::from_arch(&Arch { layers: 2, ..arch });
    let err = model_from_blob(&bytes, &other, &dev)
        .unwrap_err()
        .to_string();
    assert!(err.contains("layers = 3"), "{err}");
}
