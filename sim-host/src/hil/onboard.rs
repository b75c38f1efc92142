//! The estimator as the firmware holds it, shared by the in-process route and the stand-in.

use estimator_core::link::{EstimateMsg, FrameMsg};
use estimator_core::{AirframeMismatch, EstimatorParams, HostEstimator};

use crate::blob_choice::WeightsBlob;
use crate::estimator_setup::host_estimator;

/// One vehicle's onboard estimator: the Bi-LSTM with drag-inversion fallback, or the drag
/// inversion alone, with the parameters of [`crate::estimator_setup::estimator_params`] (the
/// flight config's airframe, or the blob's).
pub struct Onboard<'a> {
    estimator: Box<HostEstimator<'a>>,
}

impl<'a> Onboard<'a> {
    /// The estimator for `blob` with `params`, or the drag inversion alone when `None`.
    pub fn new(blob: Option<&'a WeightsBlob>, params: &EstimatorParams) -> anyhow::Result<Self> {
        Ok(Self {
            estimator: host_estimator(blob, params)?,
        })
    }

    /// How the airframe differs from the blob's beyond the tolerance (every estimate then
    /// carries `AIRFRAME_MISMATCH`).
    pub fn airframe_mismatch(&self) -> Option<AirframeMismatch> {
        self.estimator.airframe_mismatch()
    }

    /// One frame in, its estimate out: the single place the replay calls the core.
    pub fn step(&mut self, msg: &FrameMsg) -> EstimateMsg {
        if msg.reset {
            self.estimator.reset();
        }
        let estimate = self.estimator.push(&msg.frame, msg.yaw);
        EstimateMsg::new(msg.seq, &estimate)
    }
}
