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
    /// `label.median_width`, the label's centred median filter width (samples).
    LabelMedianWidth,
    /// `label.target_offset`, frames from a window's first frame to its label.
    LabelTargetOffset,
    /// `target`, what the network's output means.
    Target,
    /// `target.smoothing`, the causal moving average of the physics estimate (samples).
    TargetSmoothing,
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
            Self::LabelMedianWidth => "label.median_width",
            Self::LabelTargetOffset => "label.target_offset",
            Self::Target => "target",
            Self::TargetSmoothing => "target.smoothing",
        }
    }
}

/// Where a non-finite value was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueLocation {
    /// Normalisation statistics: features 0..14 (mean or std), then targets 14..17.
    NormStats {
        /// Feature index, or 14 + target index.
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
    /// The blob's bytes are not 4-byte aligned in memory (or the target is big-endian), so
    /// [`crate::Blob::model_aligned`] cannot view them as `&[f32]`; use
    /// [`crate::Blob::model`] or place the blob at an aligned address.
    Misaligned,
    /// The blob's feature list is neither of the models this core runs
    /// ([`crate::FeatureSet`]): the first differing name is at `index`.
    UnknownFeatures {
        /// Index (in the comma-separated list) of the first name that differs.
        index: u8,
    },
    /// The label definition differs from the one this core's estimates are scored against.
    LabelMismatch {
        /// Offending field.
        field: Field,
        /// Value found.
        found: u32,
        /// Value expected.
        expected: u32,
    },
    /// A constant of the airframe the model was trained for ([`crate::TrainedFor`]) is one the
    /// drag inversion could not use (not finite, or not positive where it must be).
    BadTrainedFor {
        /// The constant, e.g. `airframe.cd_xy` or `sample_period`.
        field: &'static str,
    },
    /// A training-envelope bound is not finite, or a minimum exceeds its maximum.
    BadEnvelope {
        /// Feature index.
        index: u8,
    },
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
        /// Feature index, or 14 + target index.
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
            Self::Misaligned => write!(
                f,
                "weight blob is not 4-byte aligned in memory: use Blob::model() or align it"
            ),
            Self::UnknownFeatures { index } => write!(
                f,
                "weight blob feature list differs at name {index} from the features this \
                 core computes ({} or {})",
                crate::FeatureSet::Paper.names(),
                crate::FeatureSet::PaperWithPhysics.names()
            ),
            Self::LabelMismatch {
                field,
                found,
                expected,
            } => write!(
                f,
                "weight blob {} is {found}, this core's label needs {expected}",
                field.name()
            ),
            Self::BadTrainedFor { field } => write!(
                f,
                "weight blob trained_for.{field} is not a value the drag inversion can use"
            ),
            Self::BadEnvelope { index } => write!(
                f,
                "training envelope of feature {index} is not finite or has min > max"
            ),
            Self::MalformedHeader => write!(f, "weight blob header cannot be decoded"),
            Self::UnsupportedVersion {
                found: 2,
                supported,
            } => write!(
                f,
                "weight blob format version 2, this core reads {supported}: a v2 blob does not \
                 record the airframe it was trained for; convert it with `sim-host upgrade-blob \
                 --blob OLD --out NEW [--config flight.toml]` (the weights are kept bit for bit)"
            ),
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
    /// An input row has fewer values than the model's inputs.
    RowTooShort {
        /// Values the model reads per row.
        needed: usize,
        /// Values given.
        got: usize,
    },
    /// The weights are shorter than the architecture (a validated model never is).
    WeightsShort,
    /// The model takes the physics features too ([`crate::FeatureSet::PaperWithPhysics`]):
    /// use [`crate::BiLstmModel::infer_rows`] or the estimator, which computes them.
    NeedsPhysicsFeatures,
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
            Self::RowTooShort { needed, got } => {
                write!(f, "input row of {got} values, the model reads {needed}")
            }
            Self::WeightsShort => write!(f, "weights shorter than the architecture"),
            Self::NeedsPhysicsFeatures => write!(
                f,
                "the model also takes the physics features: use infer_rows or WindEstimator"
            ),
        }
    }
}

impl core::error::Error for InferError {}

/// A parameter refused where it is built: `field = value: expected ...`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// Field path, e.g. `airframe.omega_max`.
    pub field: &'static str,
    /// The value found.
    pub value: f64,
    /// What was expected, e.g. `finite and > 0`.
    pub expected: &'static str,
}

impl ParamError {
    /// A refusal of `field = value`.
    pub const fn new(field: &'static str, value: f64, expected: &'static str) -> Self {
        Self {
            field,
            value,
            expected,
        }
    }
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "estimator parameter {} = {}: expected {}",
            self.field, self.value, self.expected
        )
    }
}

impl core::error::Error for ParamError {}

/// Why an estimator could not be built: the model does not fit, or a parameter is invalid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatorError {
    /// The model (its window, scratch or input width) does not fit this estimator's storage.
    Blob(BlobError),
    /// A physics parameter is invalid.
    Param(ParamError),
}

impl From<BlobError> for EstimatorError {
    fn from(e: BlobError) -> Self {
        Self::Blob(e)
    }
}

impl From<ParamError> for EstimatorError {
    fn from(e: ParamError) -> Self {
        Self::Param(e)
    }
}

impl core::fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Blob(e) => e.fmt(f),
            Self::Param(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for EstimatorError {}
