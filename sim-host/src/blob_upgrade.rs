//! Converts a weight blob of an older format to the current one (`sim-host upgrade-blob`):
//! the same weights, bit for bit, in the current layout, with the airframe and log rate it was
//! trained for.
//!
//! Version 2 did not record the vehicle (the caller names it); version 3 did, with the weights
//! row-major; version 4 stores them in blocks of four rows, column by column
//! ([`estimator_core::TensorSpec::stored_index`]). The core refuses older versions
//! (`BlobError::UnsupportedVersion`), so their readers live here, on the host, where the one
//! conversion of a shipped or user blob happens.

use estimator_core::blob::{self, Header, MAGIC, TrainedFor};
use estimator_core::crc::crc32;
use estimator_core::{
    Arch, Blob, FeatureSet, Label, ModelMeta, NormStats, Target, TrainingEnvelope, WeightSlice,
};

/// The version-2 header: version 3's without `trained_for`.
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
    /// Not a format-2 or format-3 blob whose header decodes.
    #[error("not a format-2 or format-3 weight blob: {0}")]
    NotOld(String),
    /// The old blob is damaged (its CRC or length does not check).
    #[error("weight blob damaged: {0}")]
    Damaged(String),
    /// The core refused the converted blob (the old header held a value it refuses).
    #[error("converted blob refused: {0}")]
    Refused(estimator_core::BlobError),
}

/// The header of a v2 blob (recorded as trained for `v2_trained_for`) or a v3 one (its own,
/// with version 4's fields), and where the header ends.
fn old_header(old: &[u8], v2_trained_for: TrainedFor) -> Result<(Header<'_>, usize), UpgradeError> {
    let not_old = |e: postcard::Error| UpgradeError::NotOld(format!("header: {e}"));
    let (magic, version) = postcard::take_from_bytes::<([u8; 8], u16)>(old)
        .map(|(p, _)| p)
        .map_err(not_old)?;
    if magic != MAGIC || !matches!(version, 2 | 3) {
        return Err(UpgradeError::NotOld(format!(
            "magic {magic:?}, version {version}"
        )));
    }
    let (h, rest) = if version == 2 {
        let (h, rest) = postcard::take_from_bytes::<HeaderV2>(old).map_err(not_old)?;
        let h = Header {
            magic: h.magic,
            version: h.version,
            arch: h.arch,
            features: h.features,
            target: h.target,
            label: h.label,
            norm: h.norm,
            envelope: h.envelope,
            trained_for: v2_trained_for,
            param_count: h.param_count,
        };
        (h, rest)
    } else {
        postcard::take_from_bytes::<Header>(old).map_err(not_old)?
    };
    Ok((h, old.len() - rest.len()))
}

/// The current-format blob holding an old blob's model and weights: a v2 blob is recorded as
/// trained for `v2_trained_for`, a v3 blob keeps the vehicle it records. The weights are
/// compared bit for bit after conversion.
pub fn upgrade(old: &[u8], v2_trained_for: TrainedFor) -> Result<Vec<u8>, UpgradeError> {
    let (h, header_end) = old_header(old, v2_trained_for)?;
    let tensor_start = header_end.next_multiple_of(4);
    let n = h.param_count as usize;
    if h.arch.param_count() != n || old.len() != tensor_start + 4 * n + 4 {
        return Err(UpgradeError::Damaged(format!(
            "{} bytes for {} parameters of {:?}",
            old.len(),
            n,
            h.arch
        )));
    }
    let (body, crc) = old.split_at(old.len() - 4);
    let stored = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if crc32(body) != stored {
        return Err(UpgradeError::Damaged(format!(
            "CRC stored {stored:#010x}, computed {:#010x}",
            crc32(body)
        )));
    }
    // Versions 2 and 3 stored every tensor row-major, the encoder's input.
    let tensors: Vec<f32> = body[tensor_start..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let features = FeatureSet::parse(h.features).map_err(UpgradeError::Refused)?;
    let meta = ModelMeta {
        features,
        target: h.target,
        label: h.label,
        envelope: h.envelope,
        trained_for: h.trained_for,
    };
    let len = blob::encoded_len(&h.arch, &meta, &h.norm).map_err(UpgradeError::Refused)?;
    let mut out = vec![0u8; len];
    blob::encode(&h.arch, &meta, &h.norm, &tensors, &mut out).map_err(UpgradeError::Refused)?;
    let checked = Blob::new_checked(&out).map_err(UpgradeError::Refused)?;
    // The weights' bits must not change: back to row-major and compared.
    let stored_values: Vec<f32> = checked.tensors().values().collect();
    let mut back = vec![0.0f32; n];
    h.arch.to_logical(&stored_values, &mut back);
    if back
        .iter()
        .map(|v| v.to_bits())
        .ne(tensors.iter().map(|v| v.to_bits()))
    {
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

    /// A header, the row-major tensors and the CRC, as the format-2 and -3 encoders wrote.
    fn old_blob(header: &[u8], tensors: &[f32]) -> Vec<u8> {
        let mut bytes = header.to_vec();
        while !bytes.len().is_multiple_of(4) {
            bytes.push(0);
        }
        bytes.extend(tensors.iter().flat_map(|v| v.to_le_bytes()));
        let c = crc32(&bytes);
        bytes.extend(c.to_le_bytes());
        bytes
    }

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
        old_blob(postcard::to_slice(&header, &mut buf).unwrap(), tensors)
    }

    fn v3_blob(tensors: &[f32], trained_for: TrainedFor) -> Vec<u8> {
        let arch = Arch::DEFAULT;
        let header = Header {
            magic: MAGIC,
            version: 3,
            arch,
            features: FeatureSet::Paper.names(),
            target: Target::Wind,
            label: Label::paper(arch.window),
            norm: NormStats::IDENTITY,
            envelope: TrainingEnvelope::UNBOUNDED,
            trained_for,
            param_count: arch.param_count() as u32,
        };
        let mut buf = [0u8; 1024];
        old_blob(postcard::to_slice(&header, &mut buf).unwrap(), tensors)
    }

    /// The current blob's weights, row-major.
    fn logical(blob: &Blob) -> Vec<u32> {
        let stored: Vec<f32> = blob.tensors().values().collect();
        let mut back = vec![0.0f32; stored.len()];
        blob.arch().to_logical(&stored, &mut back);
        back.iter().map(|v| v.to_bits()).collect()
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
        let bits: Vec<u32> = tensors.iter().map(|v| v.to_bits()).collect();
        let mut airframe = estimator_core::AirframeParams::PAPER;
        airframe.cd_xy = 0.08;
        let trained_for = TrainedFor {
            airframe,
            sample_period: 0.05,
        };
        let paper = TrainedFor {
            airframe: estimator_core::AirframeParams::PAPER,
            sample_period: 0.1,
        };
        let old = v2_blob(&tensors);
        assert!(Blob::new_checked(&old).is_err());
        let new = upgrade(&old, trained_for).unwrap();
        let blob = Blob::new_checked(&new).unwrap();
        assert_eq!(blob.meta().trained_for, trained_for);
        assert_eq!(logical(&blob), bits);
        // A v3 blob keeps its own vehicle; its weights move to the blocked layout.
        let v3 = v3_blob(&tensors, trained_for);
        assert!(matches!(
            Blob::new_checked(&v3),
            Err(estimator_core::BlobError::UnsupportedVersion { found: 3, .. })
        ));
        let from_v3 = upgrade(&v3, paper).unwrap();
        assert_eq!(from_v3, new);
        let stored: Vec<u32> = blob.tensors().values().map(f32::to_bits).collect();
        assert_ne!(stored, bits, "the layout did not change");
        // A damaged old blob, and a current one, are refused.
        let mut bad = old.clone();
        bad[200] ^= 1;
        assert!(matches!(
            upgrade(&bad, trained_for),
            Err(UpgradeError::Damaged(_))
        ));
        assert!(matches!(
            upgrade(&new, trained_for),
            Err(UpgradeError::NotOld(_))
        ));
    }
}
