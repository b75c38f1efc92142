//! Golden vectors shared by the host and the Cortex-M4F firmware: a fixed default-architecture
//! blob, a fixed frame stream (with a NaN, an infinity and absurd values in it), and the host's
//! per-frame output bits.

use super::{make_blob, norm_stats, random_frames, random_tensors};
use estimator_core::{
    Activation, Arch, Blob, EstimatorParams, FeatureFrame, LeF32, N_FEATURES, Source, WindEstimator,
};
use std::path::PathBuf;

pub const BLOB_FILE: &str = "golden_default.bin";
pub const FRAMES_FILE: &str = "golden_frames.bin";
pub const EXPECTED_FILE: &str = "golden_expected.txt";
pub const N_FRAMES: usize = 170;

pub fn data_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

pub fn blob_bytes() -> Vec<u8> {
    make_blob(
        &Arch::DEFAULT,
        &norm_stats(),
        &random_tensors(&Arch::DEFAULT, 2024),
    )
}

pub fn frames() -> Vec<[f32; N_FEATURES]> {
    let mut f = random_frames(N_FRAMES, &norm_stats(), 2025);
    f[50][8] = f32::NAN;
    f[95][5] = f32::INFINITY;
    f[60] = [3e38; N_FEATURES]; // physics overflows while the window is tainted
    f[140] = [1e30; N_FEATURES];
    f
}

pub fn frames_bytes() -> Vec<u8> {
    frames()
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

/// One output line: activation tag, frame, status bits, source code, wind bits (n, e, d).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Line {
    pub act: char,
    pub frame: usize,
    pub status: u8,
    pub source: u8,
    pub wind: [u32; 3],
}

impl Line {
    /// Parses the firmware's `G <act> <frame> <status> <source> <n> <e> <d>` line.
    pub fn parse(s: &str) -> Option<Self> {
        let mut it = s.split_whitespace();
        if it.next()? != "G" {
            return None;
        }
        let act = it.next()?.chars().next()?;
        let frame = it.next()?.parse().ok()?;
        let status = u8::from_str_radix(it.next()?, 16).ok()?;
        let source = it.next()?.parse().ok()?;
        let mut wind = [0u32; 3];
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
        format!(
            "G {} {} {:02x} {} {:08x} {:08x} {:08x}",
            self.act,
            self.frame,
            self.status,
            self.source,
            self.wind[0],
            self.wind[1],
            self.wind[2]
        )
    }
}

/// The host core's output on the committed golden files, both activations.
pub fn host_lines() -> Vec<Line> {
    let bytes = std::fs::read(data_path(BLOB_FILE)).expect("golden blob");
    let raw = std::fs::read(data_path(FRAMES_FILE)).expect("golden frames");
    let blob = Blob::new_checked(&bytes).expect("golden blob parses");
    const L: usize = Arch::DEFAULT.window as usize;
    const S: usize = Arch::DEFAULT.scratch_len();
    let mut out = Vec::new();
    for (tag, act) in [('F', Activation::Fast), ('L', Activation::Libm)] {
        let params = EstimatorParams {
            activation: act,
            ..EstimatorParams::default()
        };
        let mut est = WindEstimator::<L, S, LeF32<'_>>::new(blob.model(), &params).unwrap();
        for (k, chunk) in raw.chunks_exact(4 * N_FEATURES).enumerate() {
            let a: [f32; N_FEATURES] = core::array::from_fn(|i| {
                f32::from_le_bytes(chunk[4 * i..4 * i + 4].try_into().unwrap())
            });
            let e = est.push(&FeatureFrame::from_array(a));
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
                wind: e.wind.to_array().map(f32::to_bits),
            });
        }
    }
    out
}
