//! The local wind estimator that flies: a `#![no_std]`, allocation-free core shared by
//! flight-controller firmware and every host tool of windswarm.
//!
//! It defines, once for the whole workspace, the paper's 11-feature frame ([`FeatureFrame`]),
//! the NED wind vector ([`WindNed`]) and the airframe constants ([`AirframeParams`]).
#![no_std]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod airframe;
pub mod frame;

pub use airframe::AirframeParams;
pub use frame::{FeatureFrame, N_FEATURES, WindNed};
