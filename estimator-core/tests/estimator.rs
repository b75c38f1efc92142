//! WindEstimator status transitions: warm-up, a non-finite frame flagged and forgotten after
//! one window, fallback on a non-finite network output, physics-only mode, reset.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

mod common;

use common::{make_blob, norm_stats, random_frames, random_tensors};
use estimator_core::{
    Arch, Blob, EstimatorParams, FeatureFrame, LeF32, Source, Status, WindEstimator,
};

const ARCH: Arch = Arch::DEFAULT;
const L: usize = ARCH.window as usize;
const S: usize = ARCH.scratch_len();
type Est<'a> = WindEstimator<L, S, LeF32<'a>>;

fn frames(n: usize, seed: u64) -> Vec<FeatureFrame> {
    random_frames(n, &norm_stats(), seed)
        .into_iter()
        .map(FeatureFrame::from_array)
        .collect()
}

#[test]
fn warms_up_for_l_minus_1_frames_then_runs_the_network() {
    let bytes = make_blob(&ARCH, &norm_stats(), &random_tensors(&ARCH, 1));
    let blob = Blob::new_checked(&bytes).unwrap();
    let mut est = Est::new(blob.model(), &EstimatorParams::default()).unwrap();
    let fs = frames(L + 5, 2);
    for f in &fs[..L - 1] {
        let e = est.push(f);
        assert_eq!(e.status, Status::WARMING_UP | Status::FALLBACK_USED);
        assert_eq!(e.source, Source::Physics);
        assert!(e.wind.n.is_finite());
    }
    for (i, f) in fs[L - 1..].iter().enumerate() {
        let e = est.push(f);
        assert_eq!(e.status, Status::empty(), "push {}", L + i);
        assert_eq!(e.source, Source::Network);
        // It is the model's answer on the last L frames.
        let mut scratch = vec![0.0; S];
        let window: Vec<[f32; 11]> = fs[i..i + L].iter().map(|f| f.to_array()).collect();
        let want = blob.model().infer(window.iter(), &mut scratch).unwrap();
        assert_eq!(e.wind, want);
    }
    est.reset();
    assert!(est.push(&fs[0]).status.contains(Status::WARMING_UP));
}

#[test]
fn nonfinite_frame_is_flagged_and_forgotten_after_one_window() {
    let bytes = make_blob(&ARCH, &norm_stats(), &random_tensors(&ARCH, 3));
    let blob = Blob::new_checked(&bytes).unwrap();
    let params = EstimatorParams::default();
    let mut est = Est::new(blob.model(), &params).unwrap();
    let fs = frames(3 * L, 4);
    let k = L + 3;
    let mut last_valid = None;
    for (i, f) in fs.iter().enumerate() {
        let mut f = *f;
        if i == k {
            f.pitch = f32::NAN;
        }
        if i == k + 5 {
            f.vd = f32::INFINITY; // a second bad frame restarts the count
        }
        let e = est.push(&f);
        if i == k || i == k + 5 {
            assert_eq!(
                e.status,
                Status::INPUT_NOT_FINITE | Status::FALLBACK_USED | Status::HELD,
                "push {i}"
            );
            assert_eq!(e.source, Source::Held);
            assert_eq!(
                Some(e.wind),
                last_valid,
                "held wind repeats the last valid one"
            );
        } else if i > k && i < k + 5 + L {
            assert_eq!(
                e.status,
                Status::INPUT_NOT_FINITE | Status::FALLBACK_USED,
                "push {i}"
            );
            assert_eq!(e.source, Source::Physics);
        } else if i >= L - 1 {
            assert_eq!(e.status, Status::empty(), "push {i}");
            if i >= k + 5 + L {
                // Bit-identical to an estimator that never saw the bad frames.
                let mut fresh = Est::new(blob.model(), &params).unwrap();
                let mut e2 = None;
                for g in &fs[i + 1 - L..=i] {
                    e2 = Some(fresh.push(g));
                }
                assert_eq!(e2.unwrap().wind, e.wind, "push {i}");
            }
        }
        if e.is_fresh() {
            last_valid = Some(e.wind);
        }
    }
}

#[test]
fn nonfinite_network_output_falls_back_to_physics() {
    // Finite but enormous head weights overflow to infinity.
    let mut t = random_tensors(&ARCH, 5);
    let w2 = ARCH
        .tensors()
        .find(|s| s.kind == estimator_core::TensorKind::HeadWeight2)
        .unwrap();
    let b1 = ARCH
        .tensors()
        .find(|s| s.kind == estimator_core::TensorKind::HeadBias1)
        .unwrap();
    for v in &mut t[b1.offset..b1.offset + b1.len()] {
        *v = 1e30;
    }
    for v in &mut t[w2.offset..w2.offset + w2.len()] {
        *v = 3e38;
    }
    let bytes = make_blob(&ARCH, &norm_stats(), &t);
    let blob = Blob::new_checked(&bytes).unwrap();
    let mut est = Est::new(blob.model(), &EstimatorParams::default()).unwrap();
    let mut physics = estimator_core::DragInversion::new(&Default::default());
    for (i, f) in frames(L + 3, 6).iter().enumerate() {
        let e = est.push(f);
        let p = physics.update(f);
        if i >= L - 1 {
            assert_eq!(e.status, Status::OUTPUT_NOT_FINITE | Status::FALLBACK_USED);
            assert_eq!(e.source, Source::Physics);
            assert_eq!(e.wind, p);
        }
    }
}

#[test]
fn physics_only_mode_flags_only_bad_input() {
    let mut est = WindEstimator::<1, 0, &[f32]>::physics_only(&EstimatorParams::default());
    let fs = frames(5, 7);
    let e = est.push(&fs[0]);
    assert_eq!((e.status, e.source), (Status::empty(), Source::Physics));
    let mut bad = fs[1];
    bad.thrust_cmd = f32::NAN;
    let h = est.push(&bad);
    assert_eq!(h.status, Status::INPUT_NOT_FINITE | Status::HELD);
    assert_eq!(h.wind, e.wind);
    assert_eq!(est.push(&fs[2]).status, Status::empty());
    // Absurd but finite values cannot crash it; a non-finite result is flagged and held.
    let huge = FeatureFrame::from_array([3e38; 11]);
    let e = est.push(&huge);
    assert!(e.wind.n.is_finite());
    if e.source == Source::Held {
        assert!(e.status.contains(Status::OUTPUT_NOT_FINITE | Status::HELD));
    }
}
