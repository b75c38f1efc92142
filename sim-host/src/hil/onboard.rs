//! The estimator as the firmware holds it, shared by the in-process route and the stand-in.

use estimator_core::link::{EstimateMsg, FrameMsg};
use estimator_core::{Blob, EstimatorParams, HostEstimator};

/// One vehicle's onboard estimator: the Bi-LSTM with drag-inversion fallback, or the drag
/// inversion alone, with the paper's airframe at 10 Hz (a replayed log carries no airframe).
pub struct Onboard<'a> {
    estimator: Box<HostEstimator<'a>>,
}

impl<'a> Onboard<'a> {
    /// The estimator for `blob` (e.g. [`crate::blob_choice::WeightsBlob::bytes`]), or the drag inversion
    /// alone when `None`.
    pub fn new(blob: Option<&'a [u8]>) -> anyhow::Result<Self> {
        let params = EstimatorParams::DEFAULT;
        let mut estimator = Box::new(HostEstimator::physics_only(&params));
        if let Some(bytes) = blob {
            let blob = Blob::new_checked(bytes).map_err(|e| anyhow::anyhow!("weights: {e}"))?;
            estimator
                .set_model(blob.model(), &params)
                .map_err(|e| anyhow::anyhow!("weights do not fit the host estimator: {e}"))?;
        }
        Ok(Self { estimator })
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
