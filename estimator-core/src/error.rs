//! The small error enums of the core: why a weight blob was refused or inference could not run.

use crate::arch::TensorKind;

/// A header field named in an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Field {
    /// `arch.inputs`.
    Inputs,
    /// `arch.hidden`.
    Hidden,
    /// `arch.layers`.
    Layers,
    /// `arch.window`.
    Window,
    /// `arch.head_hidden`.
    HeadHidden,
    /// `arch.outputs`.
    Outputs,
    /// `param_count`, the declared number of f32 tensor values.
    ParamCount,
    /// The padding between header and tensors (must be zero bytes).
    Padding,
    /// Scratch storage of an estimator or caller (f32 values).
    Scratch,
    /// Weight storage for copied tensors (f32 values).
    WeightStorage,
    /// Output buffer of the encoder (bytes).
    OutputBuffer,
}

impl Field {
    /// The field's name as written in the blob specification.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Inputs => "arch.inputs",
            Self::Hidden => "arch.hidden",
            Self::Layers => "arch.layers",
            Self::Window => "arch.window",
            Self::HeadHidden => "arch.head_hidden",
            Self::Outputs => "arch.outputs",
            Self::ParamCount => "param_count",
            Self::Padding => "padding",
            Self::Scratch => "scratch",
            Self::WeightStorage => "weight storage",
            Self::OutputBuffer => "output buffer",
        }
    }
}

/// Where a non-finite value was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueLocation {
    /// Normalisation statistics: features 0..11 (mean or std), then targets 11..14.
    NormStats {
        /// Feature index, or 11 + target index.
        index: u8,
    },
    /// A tensor value.
    Tensor {
        /// Which tensor.
        kind: TensorKind,
        /// LSTM layer (equal to `layers` for the head).
        layer: u8,
        /// Reverse direction.
        reverse: bool,
        /// Flat index inside the tensor (row-major).
        index: u32,
    },
}

/// Why a weight blob was refused. Nothing downstream of [`crate::Blob::new_checked`] sees
/// unchecked bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BlobError {
    /// Fewer bytes than the header (or the declared architecture) needs.
    Truncated {
        /// Bytes required.
        needed: usize,
        /// Bytes given.
        got: usize,
    },
    /// The first 8 bytes are not [`crate::blob::MAGIC`].
    BadMagic,
    /// The header could not be decoded (postcard error).
    MalformedHeader,
    /// A format version this core does not read.
    UnsupportedVersion {
        /// Version in the blob.
        found: u16,
        /// Version this core reads.
        supported: u16,
    },
    /// A size does not match what the core or the rest of the header requires.
    ShapeMismatch {
        /// Offending field.
        field: Field,
        /// Value found.
        found: u32,
        /// Value expected (the minimum, for sizes that must be non-zero).
        expected: u32,
    },
    /// A size exceeds the format limit or the storage of this build.
    CapacityExceeded {
        /// Offending field.
        field: Field,
        /// Value required.
        value: u32,
        /// Capacity available.
        capacity: u32,
    },
    /// Bytes after the CRC.
    TrailingBytes {
        /// Number of extra bytes.
        extra: usize,
    },
    /// The CRC32 over header and tensors does not match the stored one.
    BadCrc {
        /// CRC stored in the blob.
        stored: u32,
        /// CRC computed over the bytes.
        computed: u32,
    },
    /// A NaN or infinite value.
    NonFinite(ValueLocation),
    /// A normalisation deviation that is zero or negative.
    BadNormalisation {
        /// Feature index, or 11 + target index.
        index: u8,
    },
}

impl core::fmt::Display for BlobError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::Truncated { needed, got } => {
                write!(f, "weight blob truncated: {got} bytes, expected {needed}")
            }
            Self::BadMagic => write!(f, "not a windswarm weight blob (bad magic)"),
            Self::MalformedHeader => write!(f, "weight blob header cannot be decoded"),
            Self::UnsupportedVersion { found, supported } => {
                write!(
                    f,
                    "weight blob format version {found}, this core reads {supported}"
                )
            }
            Self::ShapeMismatch {
                field,
                found,
                expected,
            } => write!(f, "{} is {found}, expected {expected}", field.name()),
            Self::CapacityExceeded {
                field,
                value,
                capacity,
            } => write!(f, "{} needs {value}, capacity is {capacity}", field.name()),
            Self::TrailingBytes { extra } => {
                write!(f, "{extra} unexpected bytes after the weight blob's CRC")
            }
            Self::BadCrc { stored, computed } => write!(
                f,
                "weight blob CRC mismatch: stored {stored:#010x}, computed {computed:#010x}"
            ),
            Self::NonFinite(ValueLocation::NormStats { index }) => {
                write!(f, "normalisation statistic {index} is not finite")
            }
            Self::NonFinite(ValueLocation::Tensor {
                kind,
                layer,
                reverse,
                index,
            }) => write!(
                f,
                "tensor {kind:?} (layer {layer}, reverse {reverse}) value {index} is not finite"
            ),
            Self::BadNormalisation { index } => {
                write!(f, "normalisation deviation {index} is not positive")
            }
        }
    }
}

impl core::error::Error for BlobError {}

/// Why one inference could not run (never a panic).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InferError {
    /// The caller's scratch is shorter than [`crate::Arch::scratch_len`].
    ScratchTooSmall {
        /// f32 values needed.
        needed: usize,
        /// f32 values given.
        got: usize,
    },
    /// The number of frames given differs from the model's window.
    WindowLength {
        /// Frames the model needs.
        expected: usize,
        /// Frames given.
        got: usize,
    },
    /// The weights are shorter than the architecture (a validated model never is).
    WeightsShort,
}

impl core::fmt::Display for InferError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::ScratchTooSmall { needed, got } => {
                write!(f, "scratch holds {got} f32, inference needs {needed}")
            }
            Self::WindowLength { expected, got } => {
                write!(f, "{got} frames given, the model's window is {expected}")
            }
            Self::WeightsShort => write!(f, "weights shorter than the architecture"),
        }
    }
}

impl core::error::Error for InferError {}
