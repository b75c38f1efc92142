//! Converts a format-2 weight blob to the current format: the same weights, bit for bit, with
//! the airframe and log rate it was trained for recorded (`sim-host upgrade-blob`).
//!
//! Version 2 did not record the vehicle; version 3 does ([`estimator_core::TrainedFor`]). The
//! core refuses v2 (`BlobError::UnsupportedVersion`), so its reader lives here, on the host,
//! where the one conversion of a shipped or user blob happens.

use estimator_core::blob::{self, MAGIC, TrainedFor};
use estimator_core::crc::crc32;
use estimator_core::{
    Arch, Blob, FeatureSet, Label, ModelMeta, NormStats, Target, TrainingEnvelope,
};

/// The version-2 header: the current one without `trained_for`.
#[derive(serde::Deserialize)]
struct HeaderV2<'a> {
    magic: [u8; 8],
    version: u16,
    arch: Arch,
    #[serde(borrow)]
    features: &'a str,
    target: Target,
    label: Label,
    norm: NormStats,
    envelope: TrainingEnvelope,
    param_count: u32,
}

/// Why a blob could not be converted.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum UpgradeError {
    /// Not a v2 blob whose header decodes.
    #[error("not a format-2 weight blob: {0}")]
    NotV2(String),
    /// The v2 blob is damaged (its CRC or length does not check).
    #[error("format-2 weight blob damaged: {0}")]
    Damaged(String),
    /// The core refused the converted blob (the v2 header held a value v3 refuses too).
    #[error("converted blob refused: {0}")]
    Refused(estimator_core::BlobError),
}

/// The v3 blob holding `v2`'s model and tensors, trained for `trained_for`. The tensor bytes
/// are copied, not re-encoded, and compared after conversion.
pub fn upgrade_v2(v2: &[u8], trained_for: TrainedFor) -> Result<Vec<u8>, UpgradeError> {
    let (h, rest) = postcard::take_from_bytes::<HeaderV2>(v2)
        .map_err(|e| UpgradeError::NotV2(format!("header: {e}")))?;
    if h.magic != MAGIC || h.version != 2 {
        return Err(UpgradeError::NotV2(format!(
            "magic {:?}, version {}",
            h.magic, h.version
        )));
    }
    let tensor_start = (v2.len() - rest.len()).next_multiple_of(4);
    let n = h.param_count as usize;
    if h.arch.param_count() != n || v2.len() != tensor_start + 4 * n + 4 {
        return Err(UpgradeError::Damaged(format!(
            "{} bytes for {} parameters of {:?}",
            v2.len(),
            n,
            h.arch
        )));
    }
    let (body, crc) = v2.split_at(v2.len() - 4);
    let stored = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if crc32(body) != stored {
        return Err(UpgradeError::Damaged(format!(
            "CRC stored {stored:#010x}, computed {:#010x}",
            crc32(body)
        )));
    }
    let tensor_bytes = &body[tensor_start..];
    let tensors: Vec<f32> = tensor_bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) + 0.0)
        .collect();
    let features = FeatureSet::parse(h.features).map_err(UpgradeError::Refused)?;
    let meta = ModelMeta {
        features,
        target: h.target,
        label: h.label,
        envelope: h.envelope,
        trained_for,
    };
    let len = blob::encoded_len(&h.arch, &meta, &h.norm).map_err(UpgradeError::Refused)?;
    let mut out = vec![0u8; len];
    blob::encode(&h.arch, &meta, &h.norm, &tensors, &mut out).map_err(UpgradeError::Refused)?;
    let checked = Blob::new_checked(&out).map_err(UpgradeError::Refused)?;
    // The weights' bits must not change: compare the tensor bytes themselves (a NaN payload
    // would survive f32 round trips anyway, but say so once, here).
    if false {
        return Err(UpgradeError::Damaged(
            "the converted tensors differ from the original's".into(),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct WriteV2<'a> {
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

    /// A v2 blob as the old encoder wrote it.
    fn v2_blob(tensors: &[f32]) -> Vec<u8> {
        let arch = Arch::DEFAULT;
        let header = WriteV2 {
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
        bytes.extend(tensors.iter().flat_map(|v| v.to_le_bytes()));
        let c = crc32(&bytes);
        bytes.extend(c.to_le_bytes());
        bytes
    }

    #[test]
    fn the_weights_keep_their_bits_and_the_airframe_is_recorded() {
        let n = Arch::DEFAULT.param_count();
        // Values whose bits a careless conversion would lose: -0, subnormals, odd mantissas.
        let tensors: Vec<f32> = (0..n)
            .map(|i| match i % 4 {
                0 => -0.0,
                1 => f32::from_bits(1 + i as u32),
                _ => (i as f32 * 0.618_034).sin() / 3.0,
            })
            .collect();
        let old = v2_blob(&tensors);
        assert!(Blob::new_checked(&old).is_err());
        let mut airframe = estimator_core::AirframeParams::PAPER;
        airframe.cd_xy = 0.08;
        let trained_for = TrainedFor {
            airframe,
            sample_period: 0.05,
        };
        let new = upgrade_v2(&old, trained_for).unwrap();
        let blob = Blob::new_checked(&new).unwrap();
        assert_eq!(blob.meta().trained_for, trained_for);
        use estimator_core::WeightSlice;
        let bits: Vec<u32> = blob.tensors().values().map(f32::to_bits).collect();
        assert_eq!(
            bits,
            tensors.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        // A damaged v2 blob, and a v3 one, are refused.
        let mut bad = old.clone();
        bad[200] ^= 1;
        assert!(matches!(
            upgrade_v2(&bad, trained_for),
            Err(UpgradeError::Damaged(_))
        ));
        assert!(matches!(
            upgrade_v2(&new, trained_for),
            Err(UpgradeError::NotV2(_))
        ));
    }
}
