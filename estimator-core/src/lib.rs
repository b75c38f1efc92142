//! The local wind estimator that flies: a `#![no_std]`, allocation-free core shared by
//! flight-controller firmware and every host tool of windswarm.
//!
//! It defines, once for the whole workspace, the paper's 11-feature frame ([`FeatureFrame`]),
//! the NED wind vector ([`WindNed`]) and the airframe constants ([`AirframeParams`]); it holds
//! the weight blob format ([`Blob`]), Bi-LSTM inference with burn 0.22 semantics
//! ([`BiLstmModel`]), the drag-inversion estimator ([`DragInversion`]) and the estimator object
//! a flight controller links ([`WindEstimator`]).
//!
//! ```
//! use estimator_core::{Arch, Blob, EstimatorParams, FeatureFrame, HostEstimator, ModelMeta, NormStats};
//! # let arch = Arch::DEFAULT;
//! # let meta = ModelMeta::paper(arch.window);
//! # let tensors = vec![0.01f32; arch.param_count()];
//! # let mut bytes = vec![0u8; estimator_core::blob::encoded_len(&arch, &meta, &NormStats::IDENTITY).unwrap()];
//! # estimator_core::blob::encode(&arch, &meta, &NormStats::IDENTITY, &tensors, &mut bytes).unwrap();
//! let blob = Blob::new_checked(&bytes)?; // e.g. a `&'static [u8]` in flash
//! // Host capacities cover every blob the format accepts (firmware sizes its own).
//! let mut est = Box::new(HostEstimator::new(blob.model(), &EstimatorParams::default())?);
//! let yaw = 0.0; // logged yaw, rad: placed in the drag inversion, never seen by the network
//! let estimate = est.push(&FeatureFrame::default(), yaw);
//! assert!(estimate.status.contains(estimator_core::Status::WARMING_UP));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![no_std]
// Cargo.toml denies unwrap, expect, panic and unchecked indexing; unit tests may use them.
#![cfg_attr(
    test,
    allow(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

#[cfg(test)]
extern crate std;

pub mod activation;
pub mod airframe;
pub mod arch;
pub mod blob;
mod cell;
pub mod crc;
pub mod error;
pub mod estimator;
pub mod frame;
pub mod link;
pub mod lstm;
pub mod meta;
pub mod norm;
pub mod physics;
pub mod status;
pub mod trained_for;
pub mod weights;
pub mod window;

pub use activation::Activation;
pub use airframe::AirframeParams;
pub use arch::{Arch, TensorKind, TensorSpec};
pub use blob::{Blob, Header};
pub use error::{BlobError, EstimatorError, Field, InferError, ParamError, ValueLocation};
pub use estimator::{
    DEFAULT_SCRATCH, DefaultEstimator, EstimatorParams, HOST_SCRATCH, HOST_WINDOW, HostEstimator,
    WindEstimator,
};
pub use frame::{FeatureFrame, N_FEATURES, WindNed};
pub use lstm::BiLstmModel;
pub use meta::{
    FeatureSet, Label, MAX_INPUTS, ModelMeta, N_PHYSICS_FEATURES, Target, TrainingEnvelope,
};
pub use norm::{MIN_FEATURE_STD, N_OUTPUTS, NormStats, floor_std};
pub use physics::{
    DragInversion, FrameRejection, InputEnvelope, InputNoise, PhysicsEstimate, PhysicsParams,
};
pub use status::{Estimate, Source, Status};
pub use trained_for::{AirframeMismatch, DEFAULT_AIRFRAME_TOLERANCE, TrainedFor};
pub use weights::{LeF32, WeightSlice};
pub use window::Window;
