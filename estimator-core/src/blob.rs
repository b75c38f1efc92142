//! The weight blob: postcard header, f32 tensors, CRC32; one checked parse step and an encoder.
//!
//! Layout (all little-endian; `README.md` has the full specification):
//! `postcard(Header) | 0..=3 zero bytes to a 4-byte boundary | param_count f32 | CRC32`,
//! the CRC covering every byte before it.

use crate::arch::Arch;
use crate::crc::crc32;
use crate::error::{BlobError, Field, ValueLocation};
use crate::lstm::BiLstmModel;
pub use crate::meta::{FeatureSet, Label, ModelMeta, Target, TrainingEnvelope};
use crate::norm::NormStats;
pub use crate::trained_for::TrainedFor;
use crate::weights::{LeF32, WeightSlice};

/// First 8 bytes of every blob.
pub const MAGIC: [u8; 8] = *b"WSWINDNN";
/// The format version this core reads and writes (4: the weights in blocks of four rows,
/// column by column, [`crate::TensorSpec::stored_index`]; 3 had the same header with
/// row-major weights; 3 added the airframe and log rate trained for). Older versions are
/// refused with [`BlobError::UnsupportedVersion`]; `sim-host upgrade-blob` converts them.
pub const FORMAT_VERSION: u16 = 4;
/// Upper bound of the encoded header length (fixed-size fields, maximal varints, the
/// longest feature list).
pub const MAX_HEADER_LEN: usize = 768;

/// Blob header, postcard-encoded at the start of the blob.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Header<'a> {
    /// [`MAGIC`].
    pub magic: [u8; 8],
    /// [`FORMAT_VERSION`].
    pub version: u16,
    /// Network shape.
    pub arch: Arch,
    /// Input feature names, comma-separated, in model order ([`FeatureSet::names`]).
    #[serde(borrow)]
    pub features: &'a str,
    /// What the output means.
    pub target: Target,
    /// The label trained against.
    pub label: Label,
    /// Feature and target statistics.
    pub norm: NormStats,
    /// Training range of each feature after normalisation.
    pub envelope: TrainingEnvelope,
    /// The airframe and log rate the model was trained for.
    pub trained_for: TrainedFor,
    /// Number of f32 tensor values; must equal `arch.param_count()`.
    pub param_count: u32,
}

/// The fields every format version starts with.
#[derive(serde::Deserialize)]
struct Prefix {
    #[allow(dead_code)] // Read past, checked above.
    magic: [u8; 8],
    version: u16,
}

/// A validated weight blob borrowed in place (e.g. from `&'static [u8]` in flash).
#[derive(Clone, Copy, Debug)]
pub struct Blob<'a> {
    header: Header<'a>,
    meta: ModelMeta,
    tensors: LeF32<'a>,
    id: u32,
}

/// The identity of a blob's bytes: the CRC-32 of everything before its last four bytes.
///
/// For a valid blob this is the CRC it stores, so two valid blobs with different contents get
/// different identities (the CRC-32 of a whole valid blob is the same constant for every blob,
/// since its body ends in its own CRC: never use that). Used wherever two parties must agree
/// they hold the same weights (the HIL link, study labels, reports).
pub fn identity(bytes: &[u8]) -> u32 {
    crc32(bytes.get(..bytes.len().saturating_sub(4)).unwrap_or(&[]))
}

/// Byte offsets of a blob's parts, derived from the header length and the architecture.
struct Layout {
    tensor_start: usize,
    crc_start: usize,
    total: usize,
}

fn layout(header_len: usize, param_count: usize) -> Layout {
    let tensor_start = header_len.next_multiple_of(4);
    let crc_start = tensor_start + 4 * param_count;
    Layout {
        tensor_start,
        crc_start,
        total: crc_start + 4,
    }
}

impl<'a> Blob<'a> {
    /// Parses and validates a blob: magic, header, version, shapes and format limits, feature
    /// list, label, envelope, trained-for airframe and target, length, padding, CRC, then finiteness and positive
    /// deviations of every value.
    pub fn new_checked(bytes: &'a [u8]) -> Result<Self, BlobError> {
        let magic = bytes.first_chunk::<8>().ok_or(BlobError::Truncated {
            needed: MAGIC.len(),
            got: bytes.len(),
        })?;
        if *magic != MAGIC {
            return Err(BlobError::BadMagic);
        }
        // The version first: an older header has other fields after it.
        if let Ok((prefix, _)) = postcard::take_from_bytes::<Prefix>(bytes)
            && prefix.version != FORMAT_VERSION
        {
            return Err(BlobError::UnsupportedVersion {
                found: prefix.version,
                supported: FORMAT_VERSION,
            });
        }
        let (header, rest) = match postcard::take_from_bytes::<Header>(bytes) {
            Ok(v) => v,
            Err(postcard::Error::DeserializeUnexpectedEnd) => {
                return Err(BlobError::Truncated {
                    needed: bytes.len() + 1,
                    got: bytes.len(),
                });
            }
            Err(_) => return Err(BlobError::MalformedHeader),
        };
        if header.version != FORMAT_VERSION {
            return Err(BlobError::UnsupportedVersion {
                found: header.version,
                supported: FORMAT_VERSION,
            });
        }
        header.arch.validate()?;
        let features = FeatureSet::parse(header.features)?;
        if usize::from(header.arch.inputs) != features.inputs() {
            return Err(BlobError::ShapeMismatch {
                field: Field::Inputs,
                found: u32::from(header.arch.inputs),
                expected: features.inputs() as u32,
            });
        }
        let meta = ModelMeta {
            features,
            target: header.target,
            label: header.label,
            envelope: header.envelope,
            trained_for: header.trained_for,
        };
        meta.check(header.arch.window)?;
        let params = header.arch.param_count();
        if header.param_count as usize != params {
            return Err(BlobError::ShapeMismatch {
                field: Field::ParamCount,
                found: header.param_count,
                expected: params as u32,
            });
        }
        let lay = layout(bytes.len() - rest.len(), params);
        if bytes.len() < lay.total {
            return Err(BlobError::Truncated {
                needed: lay.total,
                got: bytes.len(),
            });
        }
        if bytes.len() > lay.total {
            return Err(BlobError::TrailingBytes {
                extra: bytes.len() - lay.total,
            });
        }
        let padding = bytes
            .get(bytes.len() - rest.len()..lay.tensor_start)
            .unwrap_or(&[]);
        if let Some(b) = padding.iter().find(|b| **b != 0) {
            return Err(BlobError::ShapeMismatch {
                field: Field::Padding,
                found: u32::from(*b),
                expected: 0,
            });
        }
        let (body, crc) = bytes
            .split_at_checked(lay.crc_start)
            .ok_or(BlobError::Truncated {
                needed: lay.total,
                got: bytes.len(),
            })?;
        let stored = crc
            .first_chunk::<4>()
            .map(|c| u32::from_le_bytes(*c))
            .unwrap_or(0);
        let computed = crc32(body);
        if stored != computed {
            return Err(BlobError::BadCrc { stored, computed });
        }
        check_norm(&header.norm)?;
        let tensors = LeF32::new(body.get(lay.tensor_start..).unwrap_or(&[]));
        check_finite(&header.arch, tensors)?;
        Ok(Self {
            header,
            meta,
            tensors,
            id: stored,
        })
    }

    /// The decoded header.
    pub fn header(&self) -> &Header<'a> {
        &self.header
    }

    /// What the model means (features, target, label, envelope).
    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    /// The blob's identity, the CRC-32 it stores ([`identity`] of its bytes).
    pub fn id(&self) -> u32 {
        self.id
    }

    /// The architecture.
    pub fn arch(&self) -> &Arch {
        &self.header.arch
    }

    /// The tensor section, borrowed.
    pub fn tensors(&self) -> LeF32<'a> {
        self.tensors
    }

    /// A model reading its weights in place from the blob's bytes.
    pub fn model(&self) -> BiLstmModel<LeF32<'a>> {
        BiLstmModel::from_validated(self.header.arch, self.meta, self.header.norm, self.tensors)
    }

    /// A model reading its weights in place as `&[f32]`, when the tensor section is 4-byte
    /// aligned in memory (the format aligns it relative to the blob's start, so a blob placed
    /// at a 4-byte-aligned address qualifies) on a little-endian target;
    /// [`BlobError::Misaligned`] otherwise.
    ///
    /// Same bits as [`Blob::model`], about a third fewer instructions per multiply-add on a
    /// Cortex-M4F (one `vldr` instead of `ldr` + `vmov` per weight).
    pub fn model_aligned(&self) -> Result<BiLstmModel<&'a [f32]>, BlobError> {
        if cfg!(target_endian = "big") {
            return Err(BlobError::Misaligned);
        }
        let values: &'a [f32] =
            bytemuck::try_cast_slice(self.tensors.bytes()).map_err(|_| BlobError::Misaligned)?;
        Ok(BiLstmModel::from_validated(
            self.header.arch,
            self.meta,
            self.header.norm,
            values,
        ))
    }

    /// Copies the tensors into caller storage (at least `param_count` values) and returns a
    /// model reading them from there.
    pub fn copy_into<'s>(
        &self,
        storage: &'s mut [f32],
    ) -> Result<BiLstmModel<&'s [f32]>, BlobError> {
        let n = self.tensors.len();
        let capacity = storage.len();
        let dst = storage.get_mut(..n).ok_or(BlobError::CapacityExceeded {
            field: Field::WeightStorage,
            value: n as u32,
            capacity: capacity as u32,
        })?;
        for (d, v) in dst.iter_mut().zip(self.tensors.values()) {
            *d = v;
        }
        Ok(BiLstmModel::from_validated(
            self.header.arch,
            self.meta,
            self.header.norm,
            &*dst,
        ))
    }
}

fn check_norm(norm: &NormStats) -> Result<(), BlobError> {
    let Some(i) = norm.first_invalid() else {
        return Ok(());
    };
    let n = crate::meta::MAX_INPUTS;
    let (m, s) = if i < n {
        (norm.feature_mean.get(i), norm.feature_std.get(i))
    } else {
        (norm.target_mean.get(i - n), norm.target_std.get(i - n))
    };
    let finite = m.is_some_and(|v| v.is_finite()) && s.is_some_and(|v| v.is_finite());
    let index = i as u8;
    Err(if finite {
        BlobError::BadNormalisation { index }
    } else {
        BlobError::NonFinite(ValueLocation::NormStats { index })
    })
}

fn check_finite(arch: &Arch, tensors: LeF32<'_>) -> Result<(), BlobError> {
    let Some(i) = tensors.values().position(|v| !v.is_finite()) else {
        return Ok(());
    };
    let (spec, within) = arch.locate(i).ok_or(BlobError::ShapeMismatch {
        field: Field::ParamCount,
        found: i as u32,
        expected: arch.param_count() as u32,
    })?;
    // Named by its row-major index, as the encoder was given it.
    let (row, col) = spec.element_at(within).unwrap_or((0, within));
    Err(BlobError::NonFinite(ValueLocation::Tensor {
        kind: spec.kind,
        layer: spec.layer,
        reverse: spec.reverse,
        index: (row * spec.cols + col) as u32,
    }))
}

/// Bytes [`encode`] writes for `arch`, `meta` and `norm`.
pub fn encoded_len(arch: &Arch, meta: &ModelMeta, norm: &NormStats) -> Result<usize, BlobError> {
    arch.validate()?;
    let mut buf = [0u8; MAX_HEADER_LEN];
    let header = make_header(arch, meta, norm);
    let used = postcard::to_slice(&header, &mut buf)
        .map_err(|_| BlobError::MalformedHeader)?
        .len();
    Ok(layout(used, arch.param_count()).total)
}

fn make_header(arch: &Arch, meta: &ModelMeta, norm: &NormStats) -> Header<'static> {
    Header {
        magic: MAGIC,
        version: FORMAT_VERSION,
        arch: *arch,
        features: meta.features.names(),
        target: meta.target,
        label: meta.label,
        norm: *norm,
        envelope: meta.envelope,
        trained_for: meta.trained_for,
        param_count: arch.param_count() as u32,
    }
}

/// Writes a blob for `arch`, `meta`, `norm` and the flat `tensors` (in [`Arch::tensors`]
/// order, each tensor row-major) into `out`, returning the bytes written; the weights go to
/// the stored layout ([`Arch::to_stored`]). Checks shapes and sizes, not values: run
/// [`Blob::new_checked`] on the result before shipping it.
pub fn encode(
    arch: &Arch,
    meta: &ModelMeta,
    norm: &NormStats,
    tensors: &[f32],
    out: &mut [u8],
) -> Result<usize, BlobError> {
    let total = encoded_len(arch, meta, norm)?;
    if tensors.len() != arch.param_count() {
        return Err(BlobError::ShapeMismatch {
            field: Field::ParamCount,
            found: tensors.len() as u32,
            expected: arch.param_count() as u32,
        });
    }
    let capacity = out.len();
    let out = out.get_mut(..total).ok_or(BlobError::CapacityExceeded {
        field: Field::OutputBuffer,
        value: total as u32,
        capacity: capacity as u32,
    })?;
    out.fill(0);
    let header_len = postcard::to_slice(&make_header(arch, meta, norm), out)
        .map_err(|_| BlobError::MalformedHeader)?
        .len();
    let lay = layout(header_len, tensors.len());
    let (body, crc) = out.split_at_mut(lay.crc_start.min(total));
    let dst = body.get_mut(lay.tensor_start..).unwrap_or(&mut []);
    let (values, _) = dst.as_chunks_mut::<4>();
    for t in arch.tensors() {
        for (i, v) in tensors.iter().enumerate().skip(t.offset).take(t.len()) {
            if let Some(d) = values.get_mut(t.offset + t.stored_of(i - t.offset)) {
                *d = v.to_le_bytes();
            }
        }
    }
    let c = crc32(body).to_le_bytes();
    for (d, s) in crc.iter_mut().zip(c) {
        *d = s;
    }
    Ok(total)
}
