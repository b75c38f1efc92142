//! Golden vectors shared by the host and the Cortex-M4F firmware: a fixed default-architecture
//! blob (with a training envelope), a fixed frame stream of 11 features and a yaw per frame
//! (with a NaN, an infinity, absurd values, a frame outside the training envelope and a
//! still-air hover in it), and the host's per-frame output bits.

use super::{Rng, make_blob_meta, norm_stats, random_frames, random_tensors};
use estimator_core::{
    Activation, AirframeParams, Arch, Blob, EstimatorParams, FeatureFrame, LeF32, MAX_INPUTS,
    ModelMeta, N_FEATURES, Source, WindEstimator,
};

/// Values per golden frame: the 11 features, then the yaw.
pub const FRAME_VALUES: usize = N_FEATURES + 1;
use std::path::{Path, PathBuf};

pub const BLOB_FILE: &str = "golden_default.bin";
pub const FRAMES_FILE: &str = "golden_frames.bin";
pub const EXPECTED_FILE: &str = "golden_expected.txt";
pub const N_FRAMES: usize = 170;

pub fn data_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// Training envelope of the golden model: +-4 deviations on every feature.
pub fn meta() -> ModelMeta {
    let mut meta = ModelMeta::paper(Arch::DEFAULT.window);
    meta.envelope.min = [-4.0; MAX_INPUTS];
    meta.envelope.max = [4.0; MAX_INPUTS];
    meta
}

pub fn blob_bytes() -> Vec<u8> {
    make_blob_meta(
        &Arch::DEFAULT,
        &meta(),
        &norm_stats(),
        &random_tensors(&Arch::DEFAULT, 2024),
    )
}

pub fn frames() -> Vec<[f32; FRAME_VALUES]> {
    let f = random_frames(N_FRAMES, &norm_stats(), 2025);
    let mut yaw = Rng(2026);
    let mut f: Vec<[f32; FRAME_VALUES]> = f
        .iter()
        .map(|x| core::array::from_fn(|i| x.get(i).copied().unwrap_or_else(|| 3.0 * yaw.sym())))
        .collect();
    f[50][8] = f32::NAN;
    f[95][5] = f32::INFINITY;
    f[60] = [3e38; FRAME_VALUES]; // outside the physical envelope while the window is tainted
    f[120][9] = norm_stats().feature_mean[9] + 6.0 * norm_stats().feature_std[9]; // 9 m: outside training
    f[140] = [1e30; FRAME_VALUES];
    // Still-air hover: zero airspeed, LOW_AIRSPEED.
    let p = AirframeParams::PAPER;
    for row in &mut f[160..163] {
        *row = [0.0; FRAME_VALUES];
        row[6] = (p.mass * p.gravity) as f32;
    }
    f
}

pub fn frames_bytes() -> Vec<u8> {
    frames()
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

/// One output line: activation tag, frame, status bits, source code, then the bits of the
/// wind, the physics estimate and its sigma (n, e, d each).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Line {
    pub act: char,
    pub frame: usize,
    pub status: u16,
    pub source: u8,
    pub wind: [u32; 9],
}

impl Line {
    /// Parses the firmware's `G <act> <frame> <status> <source> <9 x f32 hex>` line.
    pub fn parse(s: &str) -> Option<Self> {
        let mut it = s.split_whitespace();
        if it.next()? != "G" {
            return None;
        }
        let act = it.next()?.chars().next()?;
        let frame = it.next()?.parse().ok()?;
        let status = u16::from_str_radix(it.next()?, 16).ok()?;
        let source = it.next()?.parse().ok()?;
        let mut wind = [0u32; 9];
        for w in &mut wind {
            *w = u32::from_str_radix(it.next()?, 16).ok()?;
        }
        if it.next().is_some() {
            return None;
        }
        Some(Self {
            act,
            frame,
            status,
            source,
            wind,
        })
    }

    pub fn format(&self) -> String {
        let mut s = format!(
            "G {} {} {:02x} {}",
            self.act, self.frame, self.status, self.source
        );
        for w in self.wind {
            s += &format!(" {w:08x}");
        }
        s
    }
}

/// The vehicle of the golden stream's third pass (tag `A`): every constant the drag inversion
/// reads differs from the paper's (so the blob, trained for the paper's, is flagged
/// `AIRFRAME_MISMATCH`), and the network runs on every second frame. The firmware
/// (`firmware/src/main.rs`) and the C program (`capi/c/golden.c`) build the same one; the
/// golden comparison checks that they do.
pub fn other_airframe() -> EstimatorParams {
    let mut p = EstimatorParams::DEFAULT;
    let a = &mut p.physics.airframe;
    a.mass = 3.2;
    a.k_thrust = 1.3e-5;
    a.motor_tau = 0.06;
    a.omega_max = 1100.0;
    a.air_density = 1.15;
    a.cd_xy = 0.09;
    a.cd_z = 0.13;
    p.network_every = 2;
    p
}

/// The host core's output on the committed golden files: both activations with the paper's
/// airframe (`F`, `L`), then the fast activations with [`other_airframe`] (`A`).
pub fn host_lines() -> Vec<Line> {
    let bytes = std::fs::read(data_path(BLOB_FILE)).expect("golden blob");
    let raw = std::fs::read(data_path(FRAMES_FILE)).expect("golden frames");
    let blob = Blob::new_checked(&bytes).expect("golden blob parses");
    const L: usize = Arch::DEFAULT.window as usize;
    const S: usize = Arch::DEFAULT.scratch_len();
    let mut out = Vec::new();
    let paper = |activation| EstimatorParams {
        activation,
        ..EstimatorParams::default()
    };
    let passes = [
        ('F', paper(Activation::Fast)),
        ('L', paper(Activation::Libm)),
        ('A', other_airframe()),
    ];
    for (tag, params) in passes {
        let mut est = WindEstimator::<L, S, LeF32<'_>>::new(blob.model(), &params).unwrap();
        for (k, chunk) in raw.chunks_exact(4 * FRAME_VALUES).enumerate() {
            let a: [f32; FRAME_VALUES] = core::array::from_fn(|i| {
                f32::from_le_bytes(chunk[4 * i..4 * i + 4].try_into().unwrap())
            });
            let features: [f32; N_FEATURES] = core::array::from_fn(|i| a[i]);
            let e = est.push(&FeatureFrame::from_array(features), a[N_FEATURES]);
            let source = match e.source {
                Source::Network => 0,
                Source::Physics => 1,
                Source::Held => 2,
            };
            out.push(Line {
                act: tag,
                frame: k,
                status: e.status.bits(),
                source,
                wind: core::array::from_fn(|i| {
                    [e.wind, e.physics, e.physics_sigma][i / 3].to_array()[i % 3].to_bits()
                }),
            });
        }
    }
    out
}

/// The committed fuzz seeds (`fuzz/corpus/`): small blobs of every shape the format takes
/// (1-3 layers, the hybrid with a residual target, a training envelope); golden frame
/// streams (11 features and the yaw per frame) behind push_frames' model byte (0: its small
/// model; the fuzzer finds the default model's byte itself, and a seed with it made runs
/// about 10 times slower); capi_entry programs (init with a small blob, pushes,
/// skip, reset, release); and link_decode streams (frames and a small blob's chunks as the
/// host sends them, and every answer the firmware gives).
pub fn fuzz_seeds() -> Vec<(PathBuf, Vec<u8>)> {
    use estimator_core::{FeatureSet, Target};
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus");
    let small = |hidden, layers, window, head_hidden, inputs| Arch {
        inputs,
        hidden,
        layers,
        window,
        head_hidden,
        outputs: 3,
    };
    let hybrid = ModelMeta {
        features: FeatureSet::PaperWithPhysics,
        target: Target::ResidualOnPhysics { smoothing: 2 },
        ..ModelMeta::paper(4)
    };
    let blobs = [
        (small(1, 1, 1, 1, 11), ModelMeta::paper(1)),
        (small(2, 2, 3, 2, 11), ModelMeta::paper(3)),
        (small(3, 1, 4, 2, 14), hybrid),
        (small(2, 3, 2, 1, 11), {
            let mut m = ModelMeta::paper(2);
            m.envelope.min = [-2.0; MAX_INPUTS];
            m.envelope.max = [2.0; MAX_INPUTS];
            m
        }),
    ];
    let mut out: Vec<(PathBuf, Vec<u8>)> = blobs
        .iter()
        .enumerate()
        .map(|(i, (arch, meta))| {
            let bytes = make_blob_meta(arch, meta, &norm_stats(), &random_tensors(arch, i as u64));
            (dir.join(format!("blob_load/small_{i}.bin")), bytes)
        })
        .collect();
    let frames = frames();
    let bytes = |range: std::ops::Range<usize>| -> Vec<u8> {
        frames[range]
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect()
    };
    let tagged = |tag: u8, range| [vec![tag], bytes(range)].concat();
    out.push((
        dir.join("push_frames/small_first_45_frames.bin"),
        tagged(0, 0..45),
    ));
    out.push((
        dir.join("push_frames/small_frames_30_to_90_with_nan.bin"),
        tagged(0, 30..90),
    ));
    out.push((
        dir.join("push_frames/small_frames_110_to_170_out_of_range_and_hover.bin"),
        tagged(0, 110..170),
    ));
    // capi_entry: op 0 init (u16 length, flags, blob), op 2 push (12 f32), 5 skip, 6 reset,
    // 7 release.
    for (i, range) in [(1usize, 30..60), (2, 110..140)] {
        let blob = &out[i].1;
        let mut p = vec![0u8];
        p.extend_from_slice(&(blob.len() as u16).to_le_bytes());
        p.push(0);
        p.extend_from_slice(blob);
        for k in range {
            p.push(2);
            p.extend(frames[k].iter().flat_map(|v| v.to_le_bytes()));
        }
        p.extend_from_slice(&[5, 6, 7]);
        out.push((dir.join(format!("capi_entry/small_{i}_program.bin")), p));
    }
    out.extend(link_seeds(&dir, &frames, &out[1].1.clone()));
    out
}

/// link_decode seeds: framed streams from `estimator_core::link::encode`.
fn link_seeds(dir: &Path, frames: &[[f32; FRAME_VALUES]], blob: &[u8]) -> Vec<(PathBuf, Vec<u8>)> {
    use estimator_core::link::{
        self, BlobRefusal, EstimateMsg, FrameMsg, FromDevice, MAX_FRAME, ToDevice,
    };
    // A macro, not a generic fn: a `serde::Serialize` bound would need serde in every crate
    // that includes this file (the C interface's tests too).
    macro_rules! stream {
        ($msgs:expr) => {{
            let mut wire = [0u8; MAX_FRAME];
            $msgs
                .iter()
                .flat_map(|m| {
                    let n = link::encode(m, &mut wire).unwrap();
                    wire[..n].to_vec()
                })
                .collect::<Vec<u8>>()
        }};
    }
    let to_device: Vec<ToDevice<'_>> = (0..5u32)
        .map(|k| {
            let f = frames[k as usize];
            ToDevice::Frame(FrameMsg {
                seq: k,
                reset: k == 0,
                yaw: f[11],
                frame: FeatureFrame::from_array(std::array::from_fn(|i| f[i])),
            })
        })
        .collect();
    let chunks: Vec<ToDevice<'_>> = link::blob_chunks(blob).map(ToDevice::Blob).collect();
    let estimate = |seq| EstimateMsg {
        seq,
        status: 1,
        source: 1,
        ..Default::default()
    };
    let answers = [
        FromDevice::BlobChunkTaken { received: 48 },
        FromDevice::BlobLoaded {
            len: blob.len() as u32,
            id: estimator_core::blob::identity(blob),
        },
        FromDevice::BlobRefused(BlobRefusal::OutOfOrder {
            expected: 48,
            got: 96,
        }),
        FromDevice::Estimate(estimate(0)),
        FromDevice::Estimate(estimate(1)),
    ];
    vec![
        (dir.join("link_decode/frames.bin"), stream!(to_device)),
        (dir.join("link_decode/blob_chunks.bin"), stream!(chunks)),
        (dir.join("link_decode/answers.bin"), stream!(answers)),
    ]
}
