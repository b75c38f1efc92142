//! Weight blob: round trip, and every refusal reachable from a corrupted blob.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;

use common::{make_blob, make_blob_meta, norm_stats, random_tensors};
use estimator_core::arch::FORMAT_MAX;
use estimator_core::blob::{FORMAT_VERSION, MAGIC, encode, encoded_len};
use estimator_core::crc::crc32;
use estimator_core::{
    Arch, Blob, BlobError, EstimatorError, EstimatorParams, FeatureSet, Field, HostEstimator,
    Label, LeF32, ModelMeta, NormStats, Target, TensorKind, TrainedFor, TrainingEnvelope,
    ValueLocation, WeightSlice, WindEstimator,
};

fn default_blob() -> (Vec<f32>, Vec<u8>) {
    let arch = Arch::DEFAULT;
    let t = random_tensors(&arch, 42);
    let b = make_blob(&arch, &norm_stats(), &t);
    (t, b)
}

/// Rewrites the trailing CRC so that a deliberate edit reaches the checks behind it.
fn fix_crc(bytes: &mut [u8]) {
    let n = bytes.len() - 4;
    let c = crc32(&bytes[..n]);
    bytes[n..].copy_from_slice(&c.to_le_bytes());
}

fn header_len(bytes: &[u8]) -> usize {
    let (_, rest) = postcard::take_from_bytes::<estimator_core::Header>(bytes).unwrap();
    bytes.len() - rest.len()
}

/// A blob for `arch` with tensors whose count matches, written by hand around the encoder's
/// own size checks (for architectures the encoder refuses).
fn raw_blob(arch: Arch, param_count: u32) -> Vec<u8> {
    raw_blob_with(
        arch,
        param_count,
        FeatureSet::Paper.names(),
        Label::paper(arch.window),
    )
}

fn raw_blob_with(arch: Arch, param_count: u32, features: &str, label: Label) -> Vec<u8> {
    raw_blob_trained_for(arch, param_count, features, label, TrainedFor::PAPER)
}

fn raw_blob_trained_for(
    arch: Arch,
    param_count: u32,
    features: &str,
    label: Label,
    trained_for: TrainedFor,
) -> Vec<u8> {
    let header = estimator_core::Header {
        magic: MAGIC,
        version: FORMAT_VERSION,
        arch,
        features,
        target: Target::Wind,
        label,
        norm: NormStats::IDENTITY,
        envelope: TrainingEnvelope::UNBOUNDED,
        trained_for,
        param_count,
    };
    let mut buf = [0u8; 1024];
    let mut bytes = postcard::to_slice(&header, &mut buf).unwrap().to_vec();
    while bytes.len() % 4 != 0 {
        bytes.push(0);
    }
    bytes.extend(std::iter::repeat_n(0u8, 4 * param_count as usize + 4));
    fix_crc(&mut bytes);
    bytes
}

#[test]
fn round_trip_keeps_header_and_every_value() {
    let (t, bytes) = default_blob();
    let blob = Blob::new_checked(&bytes).unwrap();
    assert_eq!(blob.header().magic, MAGIC);
    assert_eq!(blob.header().version, FORMAT_VERSION);
    assert_eq!(*blob.arch(), Arch::DEFAULT);
    assert_eq!(blob.header().norm, norm_stats());
    assert_eq!(
        blob.header().features,
        estimator_core::FeatureFrame::NAMES.join(",")
    );
    assert_eq!(*blob.meta(), ModelMeta::paper(Arch::DEFAULT.window));
    // Stored in blocks of four rows, column by column; back to row-major, every value.
    let stored: Vec<f32> = blob.tensors().values().collect();
    assert_ne!(stored, t);
    let mut back = vec![0.0f32; t.len()];
    Arch::DEFAULT.to_logical(&stored, &mut back);
    assert_eq!(back, t);
    // Tensors start 4-byte aligned within the blob.
    assert_eq!((bytes.len() - 4 - 4 * t.len()) % 4, 0);
    assert_eq!(&bytes[..8], b"WSWINDNN");
    // Encoding is deterministic.
    assert_eq!(make_blob(&Arch::DEFAULT, &norm_stats(), &t), bytes);
    // The borrowed view works at any alignment of the blob.
    let mut shifted = vec![0u8; 3];
    shifted.extend_from_slice(&bytes);
    let b2 = Blob::new_checked(&shifted[3..]).unwrap();
    let v: Vec<f32> = b2.tensors().values().collect();
    assert_eq!(v, stored);
    let _ = LeF32::new(&shifted);
    // The aligned view needs a 4-byte-aligned blob: a shifted copy is refused by name.
    let mut buf = vec![0u8; bytes.len() + 8];
    let start = (4 - buf.as_ptr() as usize % 4) % 4 + 1;
    buf[start..start + bytes.len()].copy_from_slice(&bytes);
    let misplaced = Blob::new_checked(&buf[start..start + bytes.len()]).unwrap();
    assert_eq!(
        misplaced.model_aligned().unwrap_err(),
        BlobError::Misaligned
    );
    let start = (4 - buf.as_ptr() as usize % 4) % 4;
    buf[start..start + bytes.len()].copy_from_slice(&bytes);
    let placed = Blob::new_checked(&buf[start..start + bytes.len()]).unwrap();
    assert!(placed.model_aligned().is_ok());
}

#[test]
fn flipped_tensor_byte_is_bad_crc() {
    let (_, mut bytes) = default_blob();
    let i = bytes.len() / 2;
    bytes[i] ^= 0x10;
    assert!(matches!(
        Blob::new_checked(&bytes),
        Err(BlobError::BadCrc { .. })
    ));
    // Flipping the CRC itself too.
    let (_, mut bytes) = default_blob();
    let n = bytes.len();
    bytes[n - 1] ^= 1;
    assert!(matches!(
        Blob::new_checked(&bytes),
        Err(BlobError::BadCrc { .. })
    ));
}

#[test]
fn wrong_magic_is_bad_magic() {
    let (_, mut bytes) = default_blob();
    bytes[0] = b'X';
    assert_eq!(Blob::new_checked(&bytes).unwrap_err(), BlobError::BadMagic);
    assert_eq!(
        Blob::new_checked(b"PK\x03\x04 not a blob").unwrap_err(),
        BlobError::BadMagic
    );
}

#[test]
fn undecodable_header_is_malformed_header() {
    // Right magic, then a version varint longer than a u16 allows.
    let mut bytes = MAGIC.to_vec();
    bytes.extend_from_slice(&[0xff, 0xff, 0xff, 0xff, 0x0f]);
    bytes.extend_from_slice(&[0u8; 200]);
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::MalformedHeader
    );
}

#[test]
fn wrong_version_is_unsupported_version() {
    let (_, mut bytes) = default_blob();
    // Version is the varint right after the magic: 3 fits one byte. A v1 blob is refused.
    assert_eq!(bytes[8], FORMAT_VERSION as u8);
    bytes[8] = 1;
    fix_crc(&mut bytes);
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::UnsupportedVersion {
            found: 1,
            supported: FORMAT_VERSION
        }
    );
}

/// The version-2 header: the v3 one without `trained_for`.
#[derive(serde::Serialize)]
struct HeaderV2<'a> {
    magic: [u8; 8],
    version: u16,
    arch: Arch,
    features: &'a str,
    target: Target,
    label: Label,
    norm: NormStats,
    envelope: TrainingEnvelope,
    param_count: u32,
}

#[test]
fn a_v2_blob_is_refused_with_its_version_and_how_to_convert_it() {
    let arch = Arch::DEFAULT;
    let header = HeaderV2 {
        magic: MAGIC,
        version: 2,
        arch,
        features: FeatureSet::Paper.names(),
        target: Target::Wind,
        label: Label::paper(arch.window),
        norm: NormStats::IDENTITY,
        envelope: TrainingEnvelope::UNBOUNDED,
        param_count: arch.param_count() as u32,
    };
    let mut buf = [0u8; 1024];
    let mut bytes = postcard::to_slice(&header, &mut buf).unwrap().to_vec();
    while bytes.len() % 4 != 0 {
        bytes.push(0);
    }
    bytes.extend(std::iter::repeat_n(0u8, 4 * arch.param_count() + 4));
    fix_crc(&mut bytes);
    let e = Blob::new_checked(&bytes).unwrap_err();
    assert_eq!(
        e,
        BlobError::UnsupportedVersion {
            found: 2,
            supported: 4
        }
    );
    assert!(e.to_string().contains("sim-host upgrade-blob"), "{e}");
}

#[test]
fn trained_for_round_trips_and_an_unusable_one_is_refused() {
    let arch = Arch::DEFAULT;
    let mut meta = ModelMeta::paper(arch.window);
    meta.trained_for.airframe.cd_xy = 0.09;
    meta.trained_for.airframe.mass = 3.2;
    meta.trained_for.sample_period = 0.05;
    let bytes = make_blob_meta(&arch, &meta, &norm_stats(), &random_tensors(&arch, 5));
    let blob = Blob::new_checked(&bytes).unwrap();
    assert_eq!(blob.meta().trained_for, meta.trained_for);
    assert_eq!(blob.header().trained_for, meta.trained_for);
    let mut bad = TrainedFor::PAPER;
    bad.airframe.cd_z = 0.0;
    let bytes = raw_blob_trained_for(
        arch,
        arch.param_count() as u32,
        FeatureSet::Paper.names(),
        Label::paper(arch.window),
        bad,
    );
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::BadTrainedFor {
            field: "airframe.cd_z"
        }
    );
    bad = TrainedFor::PAPER;
    bad.sample_period = f32::NAN;
    let bytes = raw_blob_trained_for(
        arch,
        arch.param_count() as u32,
        FeatureSet::Paper.names(),
        Label::paper(arch.window),
        bad,
    );
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::BadTrainedFor {
            field: "sample_period"
        }
    );
}

#[test]
fn too_large_hidden_is_capacity_exceeded() {
    // Beyond the format limit: refused at parse.
    let mut arch = Arch::DEFAULT;
    arch.hidden = 2000;
    let bytes = raw_blob(arch, 0);
    assert!(matches!(
        Blob::new_checked(&bytes),
        Err(BlobError::CapacityExceeded {
            field: Field::Hidden,
            value: 2000,
            capacity: 256
        })
    ));
    // A window the host cannot hold is refused at parse, naming the limit and the value
    // (format v1 accepted 256 and the pipeline fell back to physics without a word).
    let arch = Arch {
        window: 65,
        ..Arch::DEFAULT
    };
    let bytes = raw_blob(arch, 0);
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::CapacityExceeded {
            field: Field::Window,
            value: 65,
            capacity: 64
        }
    );
    // Within the format but beyond a build's storage: refused when binding.
    let arch = Arch {
        hidden: 24,
        ..Arch::DEFAULT
    };
    let bytes = make_blob(&arch, &norm_stats(), &random_tensors(&arch, 1));
    let blob = Blob::new_checked(&bytes).unwrap();
    const L: usize = Arch::DEFAULT.window as usize;
    const S: usize = Arch::DEFAULT.scratch_len();
    let err = WindEstimator::<L, S, LeF32<'_>>::new(blob.model(), &Default::default()).unwrap_err();
    assert!(
        matches!(
            err,
            EstimatorError::Blob(BlobError::CapacityExceeded {
                field: Field::Scratch,
                ..
            })
        ),
        "{err:?}"
    );
    let long = Arch {
        window: 41,
        ..Arch::DEFAULT
    };
    let bytes = make_blob(&long, &norm_stats(), &random_tensors(&long, 1));
    let blob = Blob::new_checked(&bytes).unwrap();
    let err =
        WindEstimator::<L, 4096, LeF32<'_>>::new(blob.model(), &Default::default()).unwrap_err();
    assert!(
        matches!(
            err,
            EstimatorError::Blob(BlobError::CapacityExceeded {
                field: Field::Window,
                ..
            })
        ),
        "{err:?}"
    );
    // Copy storage too small.
    let mut small = vec![0.0f32; 10];
    assert!(matches!(
        blob.copy_into(&mut small),
        Err(BlobError::CapacityExceeded {
            field: Field::WeightStorage,
            ..
        })
    ));
}

#[test]
fn wrong_shapes_are_shape_mismatch() {
    let mut arch = Arch::DEFAULT;
    arch.inputs = 12;
    let bytes = raw_blob_with(arch, 0, FeatureSet::Paper.names(), Label::paper(40));
    assert!(matches!(
        Blob::new_checked(&bytes),
        Err(BlobError::ShapeMismatch {
            field: Field::Inputs,
            found: 12,
            expected: 11
        })
    ));
    let bytes = raw_blob(Arch::DEFAULT, Arch::DEFAULT.param_count() as u32 - 1);
    assert!(matches!(
        Blob::new_checked(&bytes),
        Err(BlobError::ShapeMismatch {
            field: Field::ParamCount,
            ..
        })
    ));
    // Non-zero padding.
    let (_, mut bytes) = default_blob();
    let h = header_len(&bytes);
    assert_ne!(h % 4, 0, "the default header is followed by padding");
    {
        bytes[h] = 7;
        fix_crc(&mut bytes);
        assert!(matches!(
            Blob::new_checked(&bytes),
            Err(BlobError::ShapeMismatch {
                field: Field::Padding,
                found: 7,
                ..
            })
        ));
    }
    // The encoder refuses a wrong number of tensor values and a short buffer.
    let t = random_tensors(&Arch::DEFAULT, 3);
    let meta = ModelMeta::paper(40);
    let mut out = vec![0u8; encoded_len(&Arch::DEFAULT, &meta, &norm_stats()).unwrap()];
    assert!(matches!(
        encode(&Arch::DEFAULT, &meta, &norm_stats(), &t[1..], &mut out),
        Err(BlobError::ShapeMismatch {
            field: Field::ParamCount,
            ..
        })
    ));
    let n = out.len();
    assert!(matches!(
        encode(&Arch::DEFAULT, &meta, &norm_stats(), &t, &mut out[..n - 1]),
        Err(BlobError::CapacityExceeded {
            field: Field::OutputBuffer,
            ..
        })
    ));
}

#[test]
fn nan_tensor_is_non_finite_and_located() {
    let arch = Arch::DEFAULT;
    let mut t = random_tensors(&arch, 5);
    let spec = arch
        .tensors()
        .find(|s| s.kind == TensorKind::HiddenWeight && s.layer == 1)
        .unwrap();
    t[spec.offset + 17] = f32::NAN;
    let bytes = make_blob(&arch, &norm_stats(), &t);
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::NonFinite(ValueLocation::Tensor {
            kind: TensorKind::HiddenWeight,
            layer: 1,
            reverse: false,
            index: 17
        })
    );
    let mut t = random_tensors(&arch, 5);
    *t.last_mut().unwrap() = f32::INFINITY;
    let bytes = make_blob(&arch, &norm_stats(), &t);
    assert!(matches!(
        Blob::new_checked(&bytes),
        Err(BlobError::NonFinite(ValueLocation::Tensor {
            kind: TensorKind::HeadBias2,
            index: 2,
            ..
        }))
    ));
    let mut norm = norm_stats();
    norm.feature_std[4] = f32::NAN;
    let bytes = make_blob(&arch, &norm, &random_tensors(&arch, 5));
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::NonFinite(ValueLocation::NormStats { index: 4 })
    );
    let mut norm = norm_stats();
    norm.target_std[1] = 0.0;
    let bytes = make_blob(&arch, &norm, &random_tensors(&arch, 5));
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::BadNormalisation { index: 15 }
    );
}

#[test]
fn truncated_and_extended_blobs_are_refused() {
    let (_, bytes) = default_blob();
    for cut in [0, 3, 8, 12, 40, bytes.len() / 2, bytes.len() - 1] {
        let err = Blob::new_checked(&bytes[..cut]).unwrap_err();
        assert!(
            matches!(err, BlobError::Truncated { .. }),
            "cut {cut}: {err:?}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(
        Blob::new_checked(&longer).unwrap_err(),
        BlobError::TrailingBytes { extra: 1 }
    );
}

#[test]
fn errors_say_what_was_expected() {
    let e = BlobError::CapacityExceeded {
        field: Field::Hidden,
        value: 2000,
        capacity: 1024,
    };
    assert_eq!(e.to_string(), "arch.hidden needs 2000, capacity is 1024");
    let e = BlobError::UnsupportedVersion {
        found: 2,
        supported: 1,
    };
    assert!(e.to_string().contains("version 2"));
}

#[test]
fn every_architecture_the_format_accepts_runs_on_the_host() {
    // The largest blob the format accepts binds to the host estimator: no silent fallback.
    let arch = Arch {
        inputs: 11,
        ..FORMAT_MAX
    };
    let bytes = make_blob(&arch, &norm_stats(), &vec![0.0; arch.param_count()]);
    let blob = Blob::new_checked(&bytes).unwrap();
    let est = HostEstimator::new(blob.model(), &EstimatorParams::default());
    assert!(est.is_ok(), "{:?}", est.err());
    let hybrid = ModelMeta {
        features: FeatureSet::PaperWithPhysics,
        target: Target::ResidualOnPhysics { smoothing: 64 },
        ..ModelMeta::paper(64)
    };
    let bytes = make_blob_meta(
        &FORMAT_MAX,
        &hybrid,
        &norm_stats(),
        &vec![0.0; FORMAT_MAX.param_count()],
    );
    let blob = Blob::new_checked(&bytes).unwrap();
    assert!(HostEstimator::new(blob.model(), &EstimatorParams::default()).is_ok());
    assert!(Blob::new_checked(&bytes).is_ok());
    let _ = Box::new(blob);
}

#[test]
fn another_feature_list_label_or_target_is_refused_by_name() {
    let arch = Arch::DEFAULT;
    let n = arch.param_count() as u32;
    // A model trained with yaw instead of pitch.
    let bytes = raw_blob_with(
        arch,
        n,
        "vn,ve,vd,an,ae,ad,thrust_cmd,roll,yaw,dn,de",
        Label::paper(40),
    );
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::UnknownFeatures { index: 8 }
    );
    // The hybrid's 14 names with an 11-input architecture.
    let bytes = raw_blob_with(
        arch,
        n,
        FeatureSet::PaperWithPhysics.names(),
        Label::paper(40),
    );
    assert!(matches!(
        Blob::new_checked(&bytes),
        Err(BlobError::ShapeMismatch {
            field: Field::Inputs,
            found: 11,
            expected: 14
        })
    ));
    // Another median width, and a label at the window's last frame instead of after it.
    let label = Label {
        median_width: 11,
        ..Label::paper(40)
    };
    let bytes = raw_blob_with(arch, n, FeatureSet::Paper.names(), label);
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::LabelMismatch {
            field: Field::LabelMedianWidth,
            found: 11,
            expected: 21
        }
    );
    let label = Label {
        target_offset: 39,
        ..Label::paper(40)
    };
    let bytes = raw_blob_with(arch, n, FeatureSet::Paper.names(), label);
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::LabelMismatch {
            field: Field::LabelTargetOffset,
            found: 39,
            expected: 40
        }
    );
    // A residual target needs the physics features.
    let meta = ModelMeta {
        target: Target::ResidualOnPhysics { smoothing: 8 },
        ..ModelMeta::paper(40)
    };
    let t = random_tensors(&arch, 1);
    let bytes = make_blob_meta(&arch, &meta, &norm_stats(), &t);
    assert!(matches!(
        Blob::new_checked(&bytes),
        Err(BlobError::ShapeMismatch {
            field: Field::Target,
            ..
        })
    ));
    // A training envelope with min > max.
    let mut meta = ModelMeta::paper(40);
    meta.envelope.min[3] = 2.0;
    meta.envelope.max[3] = 1.0;
    let bytes = make_blob_meta(&arch, &meta, &norm_stats(), &t);
    assert_eq!(
        Blob::new_checked(&bytes).unwrap_err(),
        BlobError::BadEnvelope { index: 3 }
    );
    assert!(
        BlobError::UnknownFeatures { index: 8 }
            .to_string()
            .contains("thrust_cmd,roll,pitch")
    );
}

/// Two valid blobs of the same length with different weights have different identities, and
/// the identity is the CRC the blob stores (the CRC of a whole valid blob is one constant).
#[test]
fn different_blobs_have_different_identities() {
    let arch = Arch::DEFAULT;
    let a = make_blob(&arch, &norm_stats(), &random_tensors(&arch, 42));
    let b = make_blob(&arch, &norm_stats(), &random_tensors(&arch, 43));
    assert_eq!(a.len(), b.len());
    let (ia, ib) = (
        estimator_core::blob::identity(&a),
        estimator_core::blob::identity(&b),
    );
    assert_ne!(ia, ib);
    assert_eq!(Blob::new_checked(&a).unwrap().id(), ia);
    assert_eq!(Blob::new_checked(&b).unwrap().id(), ib);
    // The trap the identity avoids: the whole file's CRC is the same for both.
    assert_eq!(crc32(&a), crc32(&b));
}
