//! The estimator object a flight controller holds: one `push` per 10 Hz frame, status flags.
//!
//! In the style of PX4's EKF2: a params struct, one update entry, and flags that say why an
//! output is not the primary estimate. The Bi-LSTM runs on every push once its window is full
//! and clean; otherwise, or when its output is not finite, the drag-inversion estimator
//! answers (`FALLBACK_USED`); when neither can, the last valid wind is held (`HELD`).

use crate::activation::Activation;
use crate::error::{BlobError, Field};
use crate::frame::{FeatureFrame, WindNed};
use crate::lstm::BiLstmModel;
use crate::physics::{DragInversion, PhysicsParams};
use crate::status::{Estimate, Source, Status};
use crate::weights::WeightSlice;
use crate::window::Window;

/// Parameters of a [`WindEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorParams {
    /// The drag-inversion estimator (airframe and sample period; the paper's by default).
    pub physics: PhysicsParams,
    /// Gate activations of the network ([`Activation::Fast`] by default).
    pub activation: Activation,
}

impl EstimatorParams {
    /// The paper's vehicle at 10 Hz, fast activations.
    pub const DEFAULT: Self = Self {
        physics: PhysicsParams::DEFAULT,
        activation: Activation::Fast,
    };
}

impl Default for EstimatorParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Local wind estimator with storage fixed at compile time: a window of up to `L` frames and
/// `S` f32 of inference scratch (`Arch::scratch_len`), weights in `W` (borrowed blob bytes or
/// a copied `&[f32]`).
#[derive(Clone, Debug)]
pub struct WindEstimator<const L: usize, const S: usize, W: WeightSlice> {
    model: Option<BiLstmModel<W>>,
    window: Window<L>,
    scratch: [f32; S],
    physics: DragInversion,
    last: WindNed,
}

impl<const L: usize, const S: usize, W: WeightSlice> WindEstimator<L, S, W> {
    /// An estimator running `model`, with the physics estimator as fallback. Fails with
    /// [`BlobError::CapacityExceeded`] when the model's window exceeds `L` or its scratch `S`.
    ///
    /// Returns the estimator by value; firmware that wants no stack temporary of this size
    /// puts [`WindEstimator::physics_only`] in a `static` and calls
    /// [`WindEstimator::set_model`] on it.
    pub fn new(model: BiLstmModel<W>, params: &EstimatorParams) -> Result<Self, BlobError> {
        let mut est = Self::physics_only(params);
        est.set_model(model, params)?;
        Ok(est)
    }

    /// An estimator using the drag inversion alone (no network; `FALLBACK_USED` never set).
    /// `const`, so it can initialise a `static`.
    pub const fn physics_only(params: &EstimatorParams) -> Self {
        Self {
            model: None,
            window: Window::with_len_clamped(1),
            scratch: [0.0; S],
            physics: DragInversion::new(&params.physics),
            last: WindNed::new(0.0, 0.0, 0.0),
        }
    }

    /// Installs `model` in place (and `params`), emptying the window and the motor state.
    /// On [`BlobError::CapacityExceeded`] the estimator is left unchanged.
    pub fn set_model(
        &mut self,
        model: BiLstmModel<W>,
        params: &EstimatorParams,
    ) -> Result<(), BlobError> {
        let arch = model.arch();
        let scratch = arch.scratch_len();
        if scratch > S {
            return Err(BlobError::CapacityExceeded {
                field: Field::Scratch,
                value: scratch as u32,
                capacity: S as u32,
            });
        }
        if !self.window.set_len(arch.window as usize) {
            return Err(BlobError::CapacityExceeded {
                field: Field::Window,
                value: u32::from(arch.window),
                capacity: L as u32,
            });
        }
        self.model = Some(model.with_activation(params.activation));
        self.physics = DragInversion::new(&params.physics);
        self.last = WindNed::new(0.0, 0.0, 0.0);
        Ok(())
    }

    /// The network, if any.
    pub fn model(&self) -> Option<&BiLstmModel<W>> {
        self.model.as_ref()
    }

    /// The frame window.
    pub fn window(&self) -> &Window<L> {
        &self.window
    }

    /// The drag-inversion estimator.
    pub fn physics(&self) -> &DragInversion {
        &self.physics
    }

    /// Empties the window and forgets the motor state and the held wind.
    pub fn reset(&mut self) {
        self.window.clear();
        self.physics.reset();
        self.last = WindNed::default();
    }

    /// Takes one frame (10 Hz) and returns the wind estimate for it.
    pub fn push(&mut self, frame: &FeatureFrame) -> Estimate {
        let physics = self.physics.update(frame);
        let mut status = Status::empty();
        if let Some(model) = &self.model {
            self.window.push(frame);
            if !self.window.is_full() {
                status |= Status::WARMING_UP;
            }
            if !self.window.is_clean() {
                status |= Status::INPUT_NOT_FINITE;
            }
            if status.is_empty() {
                match model.infer(self.window.iter(), &mut self.scratch) {
                    Ok(wind) if is_finite(&wind) => {
                        return self.emit(wind, status, Source::Network);
                    }
                    _ => status |= Status::OUTPUT_NOT_FINITE,
                }
            }
            status |= Status::FALLBACK_USED;
        } else if !frame.is_finite() {
            status |= Status::INPUT_NOT_FINITE;
        }
        if is_finite(&physics) {
            return self.emit(physics, status, Source::Physics);
        }
        if frame.is_finite() {
            status |= Status::OUTPUT_NOT_FINITE;
        }
        Estimate {
            wind: self.last,
            status: status | Status::HELD,
            source: Source::Held,
        }
    }

    fn emit(&mut self, wind: WindNed, status: Status, source: Source) -> Estimate {
        self.last = wind;
        Estimate {
            wind,
            status,
            source,
        }
    }
}

fn is_finite(w: &WindNed) -> bool {
    w.n.is_finite() && w.e.is_finite() && w.d.is_finite()
}
