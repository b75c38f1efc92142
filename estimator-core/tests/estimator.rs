//! WindEstimator status transitions: warm-up, a non-finite frame flagged and forgotten after
//! one window, fallback on a non-finite network output, physics-only mode, reset, the
//! network run on every N-th frame only.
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
        let e = est.push(f, 0.0);
        assert_eq!(e.status, Status::WARMING_UP | Status::FALLBACK_USED);
        assert_eq!(e.source, Source::Physics);
        assert!(e.wind.n.is_finite());
    }
    for (i, f) in fs[L - 1..].iter().enumerate() {
        let e = est.push(f, 0.0);
        assert_eq!(e.status, Status::empty(), "push {}", L + i);
        assert_eq!(e.source, Source::Network);
        // It is the model's answer on the last L frames.
        let mut scratch = vec![0.0; S];
        let want = blob
            .model()
            .infer(fs[i..i + L].iter(), &mut scratch)
            .unwrap();
        assert_eq!(e.wind, want);
    }
    est.reset();
    assert!(est.push(&fs[0], 0.0).status.contains(Status::WARMING_UP));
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
        let e = est.push(&f, 0.0);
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
                    e2 = Some(fresh.push(g, 0.0));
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
        let e = est.push(f, 0.0);
        let p = physics.update(f, 0.0).unwrap().wind;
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
    let e = est.push(&fs[0], 0.0);
    assert_eq!((e.status, e.source), (Status::empty(), Source::Physics));
    let mut bad = fs[1];
    bad.thrust_cmd = f32::NAN;
    let h = est.push(&bad, 0.0);
    assert_eq!(h.status, Status::INPUT_NOT_FINITE | Status::HELD);
    assert_eq!(h.wind, e.wind);
    assert_eq!(est.push(&fs[2], 0.0).status, Status::empty());
    // Absurd but finite values cannot crash it: outside the input envelope, flagged, held.
    let huge = FeatureFrame::from_array([3e38; 11]);
    let e = est.push(&huge, 0.0);
    assert!(e.wind.n.is_finite());
    assert_eq!(e.status, Status::INPUT_OUT_OF_RANGE | Status::HELD);
    assert_eq!(e.source, Source::Held);
}

#[test]
fn outside_training_envelope_falls_back_for_one_window() {
    let mut meta = estimator_core::ModelMeta::paper(ARCH.window);
    meta.envelope.min = [-3.0; estimator_core::MAX_INPUTS];
    meta.envelope.max = [3.0; estimator_core::MAX_INPUTS];
    let bytes = common::make_blob_meta(&ARCH, &meta, &norm_stats(), &random_tensors(&ARCH, 8));
    let blob = Blob::new_checked(&bytes).unwrap();
    let mut est = Est::new(blob.model(), &EstimatorParams::default()).unwrap();
    let fs = frames(3 * L, 9);
    let k = L + 2;
    for (i, f) in fs.iter().enumerate() {
        let mut f = *f;
        if i == k {
            f.de = 1.5 * 5.0; // 5 deviations: physically fine, never seen in training
        }
        let e = est.push(&f, 0.0);
        if i >= k && i < k + L {
            assert_eq!(
                e.status,
                Status::OUTSIDE_TRAINING_ENVELOPE | Status::FALLBACK_USED,
                "push {i}"
            );
            assert_eq!(e.source, Source::Physics);
            assert_eq!(e.wind, e.physics);
        } else if i >= L - 1 {
            assert_eq!(
                (e.status, e.source),
                (Status::empty(), Source::Network),
                "push {i}"
            );
        }
    }
}

#[test]
fn residual_hybrid_model_adds_the_smoothed_physics_estimate() {
    use estimator_core::{FeatureSet, InferError, ModelMeta, Target};
    let arch = Arch { inputs: 14, ..ARCH };
    let meta = ModelMeta {
        features: FeatureSet::PaperWithPhysics,
        target: Target::ResidualOnPhysics { smoothing: 8 },
        ..ModelMeta::paper(arch.window)
    };
    let bytes = common::make_blob_meta(&arch, &meta, &norm_stats(), &random_tensors(&arch, 10));
    let blob = Blob::new_checked(&bytes).unwrap();
    let params = EstimatorParams::default();
    let mut est =
        WindEstimator::<L, { Arch { inputs: 14, ..ARCH }.scratch_len() }, LeF32<'_>>::new(
            blob.model(),
            &params,
        )
        .unwrap();
    let fs = frames(L + 4, 11);
    let yaws: Vec<f32> = (0..fs.len()).map(|i| 0.01 * i as f32).collect();
    // What the core must compute itself: each frame's drag inversion, with the logged yaw,
    // beside the yaw-free features the network sees.
    let mut physics = estimator_core::DragInversion::new(&params.physics);
    let rows: Vec<[f32; 14]> = fs
        .iter()
        .zip(&yaws)
        .map(|(f, y)| {
            let p = physics.update(f, *y).unwrap().wind.to_array();
            let x = f.yaw_free(*y).to_array();
            core::array::from_fn(|i| if i < 11 { x[i] } else { p[i - 11] })
        })
        .collect();
    let mut scratch = vec![0.0; arch.scratch_len()];
    assert_eq!(
        blob.model().infer(fs[..L].iter(), &mut scratch),
        Err(InferError::NeedsPhysicsFeatures)
    );
    for (i, (f, y)) in fs.iter().zip(&yaws).enumerate() {
        let e = est.push(f, *y);
        assert_eq!(e.physics.to_array(), rows[i][11..]);
        if i < L - 1 {
            continue;
        }
        assert_eq!(e.source, Source::Network, "push {i}");
        let window = &rows[i + 1 - L..=i];
        let residual = blob
            .model()
            .infer_rows(window.iter(), &mut scratch)
            .unwrap();
        let mut sum = [0.0f32; 3];
        for r in window.iter().rev().take(8) {
            for c in 0..3 {
                sum[c] += r[11 + c];
            }
        }
        let want = [residual.n, residual.e, residual.d]
            .iter()
            .zip(sum)
            .map(|(r, s)| r + s / 8.0)
            .collect::<Vec<_>>();
        assert_eq!(e.wind.to_array().to_vec(), want, "push {i}");
    }
}

#[test]
fn a_skipped_sample_makes_the_network_wait_one_window() {
    let bytes = make_blob(&ARCH, &norm_stats(), &random_tensors(&ARCH, 12));
    let blob = Blob::new_checked(&bytes).unwrap();
    let mut est = Est::new(blob.model(), &EstimatorParams::default()).unwrap();
    let fs = frames(3 * L, 13);
    for (i, f) in fs.iter().enumerate() {
        if i == L + 1 {
            est.skip_sample();
        }
        let e = est.push(f, 0.0);
        if i > L && i < 2 * L {
            assert_eq!(
                e.status,
                Status::INPUT_NOT_FINITE | Status::FALLBACK_USED,
                "push {i}"
            );
        } else if i >= L - 1 {
            assert_eq!(e.source, Source::Network, "push {i}");
        }
    }
}

#[test]
fn the_network_runs_every_nth_frame_with_the_drag_inversion_in_between() {
    let bytes = make_blob(&ARCH, &norm_stats(), &random_tensors(&ARCH, 14));
    let blob = Blob::new_checked(&bytes).unwrap();
    // Refused where it is built: 0 would never run the network.
    let zero = EstimatorParams {
        network_every: 0,
        ..EstimatorParams::default()
    };
    let err = Est::new(blob.model(), &zero).unwrap_err();
    assert!(err.to_string().contains("network_every = 0"), "{err}");
    let every = |n| EstimatorParams {
        network_every: n,
        ..EstimatorParams::default()
    };
    let mut each = Est::new(blob.model(), &every(1)).unwrap();
    let mut third = Est::new(blob.model(), &every(3)).unwrap();
    let fs = frames(3 * L, 15);
    let bad = 2 * L; // a non-finite frame: the network waits one window, then runs at once
    let mut runs = Vec::new();
    for (i, f) in fs.iter().enumerate() {
        let mut f = *f;
        if i == bad {
            f.vn = f32::NAN;
        }
        let (a, b) = (each.push(&f, 0.0), third.push(&f, 0.0));
        // Every frame's drag inversion is the same (NaN on the bad frame); a network answer
        // is the every-frame estimator's, bit for bit.
        let bits = |w: estimator_core::WindNed| w.to_array().map(f32::to_bits);
        assert_eq!(bits(a.physics), bits(b.physics), "push {i}");
        if b.source == Source::Network {
            assert_eq!(a.source, Source::Network, "push {i}");
            assert_eq!(a.wind, b.wind, "push {i}");
            assert_eq!(b.status, Status::empty(), "push {i}");
            runs.push(i);
        } else if a.source == Source::Network {
            // Not due: the drag inversion answers, FALLBACK_USED and no reason flag.
            assert_eq!(b.status, Status::FALLBACK_USED, "push {i}");
            assert_eq!(b.source, Source::Physics, "push {i}");
            assert_eq!(b.wind, b.physics, "push {i}");
        } else {
            assert_eq!(a.status, b.status, "push {i}");
        }
    }
    // From the first full window every third frame, until the bad frame; after it has left
    // the window, at once and then every third frame again.
    let before: Vec<usize> = (L - 1..bad).step_by(3).collect();
    let after: Vec<usize> = (bad + L..3 * L).step_by(3).collect();
    assert_eq!(runs, [before, after].concat());
    // A reset makes the network due on its first full window again.
    third.reset();
    for (i, f) in fs[..L].iter().enumerate() {
        let e = third.push(f, 0.0);
        assert_eq!(e.source == Source::Network, i == L - 1, "push {i}");
    }
}

#[test]
fn push_places_the_body_axis_with_the_logged_yaw() {
    // Nose down 3 deg at yaw 0 means a wind from the north; flown at yaw 90 deg (nose east)
    // the same attitude means a wind from the east.
    let mut f = FeatureFrame {
        pitch: -0.05,
        ..FeatureFrame::default()
    };
    f.thrust_cmd = (2.59 * 9.81 / 0.05f64.cos()) as f32;
    let mut est = WindEstimator::<1, 0, &[f32]>::physics_only(&EstimatorParams::default());
    let north = est.push(&f, 0.0).physics;
    est.reset();
    let east = est.push(&f, std::f32::consts::FRAC_PI_2).physics;
    assert!(north.n < -3.0 && north.e.abs() < 1e-3, "{north:?}");
    assert!(east.e < -3.0 && east.n.abs() < 1e-3, "{east:?}");
}

#[test]
fn the_shipped_blobs_bind_in_the_firmware_sized_estimator() {
    use estimator_core::DefaultEstimator;
    // The 14-input hybrids the project ships need more scratch than the 11-input default
    // architecture; the estimator the firmware and the C interface embed must take them.
    for name in ["default.bin", "typical.bin"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../weights")
            .join(name);
        let bytes = std::fs::read(&path).unwrap();
        let mut buf = vec![0u8; bytes.len() + 4];
        let start = (4 - buf.as_ptr() as usize % 4) % 4;
        buf[start..start + bytes.len()].copy_from_slice(&bytes);
        let blob = Blob::new_checked(&buf[start..start + bytes.len()]).unwrap();
        assert_eq!(blob.arch().inputs, 14, "{name}");
        let model = blob.model_aligned().unwrap();
        let est = DefaultEstimator::new(model, &EstimatorParams::default());
        assert!(est.is_ok(), "{name}: {:?}", est.err());
    }
}

#[test]
fn an_airframe_beyond_the_tolerance_of_the_blobs_is_flagged_on_every_estimate() {
    use estimator_core::{ModelMeta, TrainedFor};
    let mut meta = ModelMeta::paper(ARCH.window);
    meta.trained_for.airframe.cd_xy = 0.09;
    let bytes = common::make_blob_meta(&ARCH, &meta, &norm_stats(), &random_tensors(&ARCH, 21));
    let blob = Blob::new_checked(&bytes).unwrap();
    let with = |cd_xy, tolerance| {
        let mut p = EstimatorParams::default();
        p.physics.airframe.cd_xy = cd_xy;
        p.airframe_tolerance = tolerance;
        p
    };
    // The blob's own airframe, and one within 5 %: not flagged.
    let same = with(0.09, 0.05);
    let near = with(0.09 * 1.04, 0.05);
    // The paper's 0.072 is 20 % below the blob's 0.09.
    let far = with(0.072, 0.05);
    let loose = with(0.072, 0.25);
    let mut ests: Vec<Est<'_>> = [same, near, far, loose]
        .iter()
        .map(|p| Est::new(blob.model(), p).unwrap())
        .collect();
    assert_eq!(ests[0].airframe_mismatch(), None);
    assert_eq!(ests[1].airframe_mismatch(), None);
    let m = ests[2].airframe_mismatch().unwrap();
    assert_eq!(m.field, "airframe.cd_xy");
    assert_eq!((m.trained, m.used), (0.09, 0.072));
    assert_eq!(ests[3].airframe_mismatch(), None);
    let mut network_answers = 0;
    for (i, f) in frames(L + 10, 22).iter().enumerate() {
        let e: Vec<_> = ests.iter_mut().map(|est| est.push(f, 0.3)).collect();
        for (k, flagged) in [false, false, true, false].into_iter().enumerate() {
            assert_eq!(
                e[k].status.contains(Status::AIRFRAME_MISMATCH),
                flagged,
                "estimator {k}, push {i}"
            );
        }
        // The flag does not stop the network: the mismatched estimator answers as the
        // loose one does, with the flag on top.
        assert_eq!(e[2].source, e[3].source, "push {i}");
        assert_eq!(e[2].wind, e[3].wind, "push {i}");
        assert_eq!(e[2].status, e[3].status | Status::AIRFRAME_MISMATCH);
        network_answers += usize::from(e[2].source == Source::Network);
    }
    assert_eq!(network_answers, 11);
    // Without a network nothing is compared.
    let physics = Est::try_physics_only(&far).unwrap();
    assert_eq!(physics.airframe_mismatch(), None);
    // A blob trained for the paper's vehicle at 10 Hz, replayed at 50 Hz: the rate differs.
    let paper = make_blob(&ARCH, &norm_stats(), &random_tensors(&ARCH, 23));
    let blob = Blob::new_checked(&paper).unwrap();
    assert_eq!(blob.meta().trained_for, TrainedFor::PAPER);
    let mut fast = EstimatorParams::default();
    fast.physics.sample_period = 0.02;
    let mut est = Est::new(blob.model(), &fast).unwrap();
    assert_eq!(est.airframe_mismatch().unwrap().field, "sample_period");
    assert!(
        est.push(&frames(1, 24)[0], 0.0)
            .status
            .contains(Status::AIRFRAME_MISMATCH)
    );
    // A tolerance that is not a number is refused where it is built.
    let err = Est::new(blob.model(), &with(0.072, f32::NAN)).unwrap_err();
    assert!(err.to_string().contains("airframe_tolerance"), "{err}");
}
