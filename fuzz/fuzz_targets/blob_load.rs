//! Any bytes: the checked parse never panics, and whatever it accepts runs without panicking.
//! Each input is tried as given and with its trailing CRC recomputed, so that mutations reach
//! the checks behind the CRC (header, shapes, finiteness) and the inference.
#![no_main]

use estimator_core::crc::crc32;
use estimator_core::{Blob, FeatureFrame, LeF32, N_FEATURES, WindEstimator};
use libfuzzer_sys::fuzz_target;

const L: usize = 64;
const S: usize = 16_384;

fuzz_target!(|data: &[u8]| {
    check(data);
    if data.len() >= 4 {
        let mut fixed = data.to_vec();
        let n = fixed.len() - 4;
        let c = crc32(&fixed[..n]).to_le_bytes();
        fixed[n..].copy_from_slice(&c);
        check(&fixed);
    }
});

fn check(data: &[u8]) {
    let Ok(blob) = Blob::new_checked(data) else {
        return;
    };
    // Accepted: the model runs on a window, borrowed and aligned views agree bit for bit.
    let arch = *blob.arch();
    let frames = vec![[0.5f32; N_FEATURES]; arch.window as usize];
    let mut scratch = vec![0.0f32; arch.scratch_len()];
    let a = blob.model().forward_normalised(frames.iter(), &mut scratch);
    if let Some(m) = blob.model_aligned() {
        let b = m.forward_normalised(frames.iter(), &mut scratch);
        assert_eq!(
            a.map(|y| y.map(f32::to_bits)),
            b.map(|y| y.map(f32::to_bits))
        );
    }
    let est = WindEstimator::<L, S, LeF32<'_>>::new(blob.model(), &Default::default());
    if let Ok(mut est) = est {
        for i in 0..arch.window as usize + 2 {
            est.push(&FeatureFrame::from_array([i as f32; N_FEATURES]));
        }
    }
}
