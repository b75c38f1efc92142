//! Arbitrary frames and yaws (NaN, infinities, extremes) pushed into an estimator: never a
//! panic, the wind is always finite, flags are consistent, a non-finite or out-of-range frame
//! is forgotten after one window and never turned into a wind.
//!
//! The first byte picks the model: [`DEFAULT_MODEL`] the default architecture (about 1.3 M
//! instructions per full-window push), anything else a small 2-layer model (h = 4, L = 6),
//! so that most inputs cost microseconds and the fuzzer explores the window and flag logic
//! instead of waiting on matrix products. The seeds carry both. A default-model input stops
//! after [`DEFAULT_MODEL_FRAMES`] frames (a full window and a few inferences past it): longer
//! ones added no new paths and ran at a few hundred inputs per second, which starved the rest.
#![no_main]

use estimator_core::blob::{encode, encoded_len};
use estimator_core::{
    Arch, Blob, FeatureFrame, FrameRejection, InputEnvelope, LeF32, ModelMeta, N_FEATURES,
    NormStats, Source, Status, WindEstimator,
};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

const A: Arch = Arch::DEFAULT;
const L: usize = A.window as usize;
const S: usize = A.scratch_len();
/// First input byte that selects the default model.
const DEFAULT_MODEL: u8 = 0xd5;
/// Frames a default-model input runs: the window plus eight full-window pushes.
const DEFAULT_MODEL_FRAMES: usize = L + 8;
const SMALL: Arch = Arch {
    hidden: 4,
    window: 6,
    head_hidden: 4,
    ..Arch::DEFAULT
};

/// A fixed model of `arch` with weights of order one (deterministic).
fn make_blob(arch: &Arch) -> Vec<u8> {
    let t: Vec<f32> = (0..arch.param_count())
        .map(|i| ((i * 7919 % 1000) as f32 / 500.0 - 1.0) * 0.4)
        .collect();
    let norm = NormStats::IDENTITY;
    let meta = ModelMeta::paper(arch.window);
    let mut out = vec![0u8; encoded_len(arch, &meta, &norm).unwrap()];
    encode(arch, &meta, &norm, &t, &mut out).unwrap();
    out
}

fn blob_bytes(default: bool) -> &'static [u8] {
    static BYTES: OnceLock<[Vec<u8>; 2]> = OnceLock::new();
    &BYTES.get_or_init(|| [make_blob(&SMALL), make_blob(&A)])[usize::from(default)]
}

fuzz_target!(|input: &[u8]| {
    let Some((&model, data)) = input.split_first() else {
        return;
    };
    let blob = Blob::new_checked(blob_bytes(model == DEFAULT_MODEL)).unwrap();
    let mut est = WindEstimator::<L, S, LeF32<'_>>::new(blob.model(), &Default::default()).unwrap();
    let window = usize::from(blob.arch().window);
    let max_frames = if model == DEFAULT_MODEL {
        DEFAULT_MODEL_FRAMES
    } else {
        usize::MAX
    };
    let (mut since_nan, mut since_out) = (usize::MAX, usize::MAX);
    // Each frame: 11 features, then the yaw.
    for chunk in data.chunks_exact(4 * (N_FEATURES + 1)).take(max_frames) {
        let a: [f32; N_FEATURES + 1] = core::array::from_fn(|i| {
            f32::from_le_bytes(chunk[4 * i..4 * i + 4].try_into().unwrap())
        });
        let frame = FeatureFrame::from_array(core::array::from_fn(|i| a[i]));
        let yaw = a[N_FEATURES];
        let check = InputEnvelope::DEFAULT.check(&frame, yaw);
        since_nan = match check {
            Err(FrameRejection::NotFinite) => 0,
            _ => since_nan.saturating_add(1),
        };
        since_out = match check {
            Err(FrameRejection::OutOfRange { .. }) => 0,
            _ => since_out.saturating_add(1),
        };
        let e = est.push(&frame, yaw);
        assert!(e.wind.n.is_finite() && e.wind.e.is_finite() && e.wind.d.is_finite());
        assert_eq!(e.source == Source::Held, e.status.contains(Status::HELD));
        assert_eq!(
            e.status.contains(Status::INPUT_NOT_FINITE),
            since_nan < window
        );
        assert_eq!(
            e.status.contains(Status::INPUT_OUT_OF_RANGE),
            since_out < window
        );
        // A rejected frame is never a wind; an accepted one always has a finite inversion.
        assert_eq!(check.is_err(), e.source == Source::Held);
        assert_eq!(
            check.is_ok(),
            e.physics.n.is_finite() && e.physics_sigma.n.is_finite()
        );
        if e.source == Source::Network {
            assert!((e.status | Status::LOW_AIRSPEED) == Status::LOW_AIRSPEED);
        }
    }
});
