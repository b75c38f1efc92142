//! Arbitrary frames (NaN, infinities, extremes) pushed into the default estimator: never a
//! panic, a fresh estimate is always finite, flags are consistent, and a non-finite frame is
//! forgotten after one window.
#![no_main]

use estimator_core::blob::{encode, encoded_len};
use estimator_core::{
    Arch, Blob, FeatureFrame, LeF32, N_FEATURES, NormStats, Source, Status, WindEstimator,
};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

const A: Arch = Arch::DEFAULT;
const L: usize = A.window as usize;
const S: usize = A.scratch_len();

fn blob_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        // A fixed model with weights of order one (deterministic).
        let t: Vec<f32> = (0..A.param_count())
            .map(|i| ((i * 7919 % 1000) as f32 / 500.0 - 1.0) * 0.4)
            .collect();
        let norm = NormStats::IDENTITY;
        let mut out = vec![0u8; encoded_len(&A, &norm).unwrap()];
        encode(&A, &norm, &t, &mut out).unwrap();
        out
    })
}

fuzz_target!(|data: &[u8]| {
    let blob = Blob::new_checked(blob_bytes()).unwrap();
    let mut est = WindEstimator::<L, S, LeF32<'_>>::new(blob.model(), &Default::default()).unwrap();
    let mut since_bad = usize::MAX;
    for chunk in data.chunks_exact(4 * N_FEATURES) {
        let a: [f32; N_FEATURES] = core::array::from_fn(|i| {
            f32::from_le_bytes(chunk[4 * i..4 * i + 4].try_into().unwrap())
        });
        let frame = FeatureFrame::from_array(a);
        since_bad = if frame.is_finite() {
            since_bad.saturating_add(1)
        } else {
            0
        };
        let e = est.push(&frame);
        assert!(e.wind.n.is_finite() && e.wind.e.is_finite() && e.wind.d.is_finite());
        assert_eq!(e.source == Source::Held, e.status.contains(Status::HELD));
        assert_eq!(
            e.status.contains(Status::INPUT_NOT_FINITE),
            since_bad < L,
            "{since_bad}"
        );
        if e.source == Source::Network {
            assert!(e.status.is_empty());
        }
    }
});
