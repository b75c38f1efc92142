//! The estimator object a flight controller holds: one `push` per 10 Hz frame, status flags.
//!
//! In the style of PX4's EKF2: a params struct, one update entry, and flags that say why an
//! output is not the primary estimate. The drag inversion runs on every frame (its result and
//! 1-sigma are in every [`Estimate`]); the Bi-LSTM runs once its window is full and every row
//! in it is finite, inside the physical envelope and inside the training envelope; otherwise,
//! or when its output is not finite, the drag inversion answers (`FALLBACK_USED`); when
//! neither can, the last valid wind is held (`HELD`).

use crate::activation::Activation;
use crate::arch::FORMAT_MAX;
use crate::error::{BlobError, EstimatorError, Field, ParamError};
use crate::frame::{FeatureFrame, N_FEATURES, WindNed};
use crate::lstm::BiLstmModel;
use crate::meta::{MAX_INPUTS, Target};
use crate::physics::{DragInversion, FrameRejection, PhysicsParams};
use crate::status::{Estimate, Source, Status};
use crate::trained_for::{AirframeMismatch, DEFAULT_AIRFRAME_TOLERANCE};
use crate::weights::{LeF32, WeightSlice};
use crate::window::{Taint, Window};

/// Parameters of a [`WindEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorParams {
    /// The drag-inversion estimator (airframe, sample period, input noise, envelope).
    pub physics: PhysicsParams,
    /// Gate activations of the network ([`Activation::Fast`] by default).
    pub activation: Activation,
    /// Run the network on every `network_every`-th frame only (1, the default: every frame).
    /// On the frames in between the drag inversion answers, flagged `FALLBACK_USED` with no
    /// other reason flag set, and the estimator does 1/N of the inference work on average.
    /// The first frame on which the network can run (after warm-up, a reset or a window
    /// that was not clean) runs it; the count starts again from there. Must be at least 1.
    pub network_every: u16,
    /// Largest relative difference, per constant, between `physics`' airframe (and sample
    /// period) and the one the blob was trained for before every estimate carries
    /// [`Status::AIRFRAME_MISMATCH`] ([`crate::TrainedFor::mismatch`]; default
    /// [`DEFAULT_AIRFRAME_TOLERANCE`], 5 %).
    pub airframe_tolerance: f32,
}

impl EstimatorParams {
    /// The paper's vehicle at 10 Hz, fast activations.
    pub const DEFAULT: Self = Self::for_physics(PhysicsParams::DEFAULT);

    /// The defaults with these physics parameters (airframe, sample period, noise, envelope).
    pub const fn for_physics(physics: PhysicsParams) -> Self {
        Self {
            physics,
            activation: Activation::Fast,
            network_every: 1,
            airframe_tolerance: DEFAULT_AIRFRAME_TOLERANCE,
        }
    }

    /// Checks the physics parameters ([`PhysicsParams::validate`]), `network_every >= 1` and
    /// a finite, non-negative `airframe_tolerance`.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.network_every == 0 {
            return Err(ParamError::new("network_every", 0.0, ">= 1"));
        }
        let tol = self.airframe_tolerance;
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(ParamError::new(
                "airframe_tolerance",
                f64::from(tol),
                "finite and >= 0",
            ));
        }
        self.physics.validate()
    }
}

impl Default for EstimatorParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Scratch of [`HostEstimator`]: enough for every architecture the blob format accepts.
pub const HOST_SCRATCH: usize = FORMAT_MAX.scratch_len();
/// Window capacity of [`HostEstimator`]: the format's largest window.
pub const HOST_WINDOW: usize = FORMAT_MAX.window as usize;

/// The estimator every host tool uses: capacities cover everything
/// [`crate::Blob::new_checked`] accepts, so binding a valid blob never fails for lack of room.
/// About 280 KB; build it with [`WindEstimator::new`] (or box it).
pub type HostEstimator<'a> = WindEstimator<HOST_WINDOW, HOST_SCRATCH, LeF32<'a>>;

/// Scratch of [`DefaultEstimator`]: the default architecture with the larger input set (the
/// paper's 11 features plus the 3 physics features), so both the paper's model and the hybrid
/// the project ships (`weights/default.bin`, `weights/typical.bin`) bind.
pub const DEFAULT_SCRATCH: usize = crate::Arch {
    inputs: crate::meta::MAX_INPUTS as u16,
    ..crate::Arch::DEFAULT
}
.scratch_len();

/// An estimator sized for [`crate::Arch::DEFAULT`] with 11 or 14 inputs, weights as an aligned
/// `&[f32]` in flash: what the firmware and the C interface embed.
pub type DefaultEstimator<'a> =
    WindEstimator<{ crate::Arch::DEFAULT.window as usize }, DEFAULT_SCRATCH, &'a [f32]>;

/// Local wind estimator with storage fixed at compile time: a window of up to `L` rows and
/// `S` f32 of inference scratch (`Arch::scratch_len`), weights in `W` (borrowed blob bytes or
/// a copied `&[f32]`).
#[derive(Clone, Debug)]
pub struct WindEstimator<const L: usize, const S: usize, W: WeightSlice> {
    model: Option<BiLstmModel<W>>,
    window: Window<L>,
    scratch: [f32; S],
    physics: DragInversion,
    low_airspeed: f32,
    last: WindNed,
    /// `EstimatorParams::network_every`.
    network_every: u16,
    /// Frames to go before the network may run again (0: on the next clean full window).
    network_due_in: u16,
    /// How the bound model's trained-for airframe differs from `physics`' (None: within
    /// tolerance, or no model).
    mismatch: Option<AirframeMismatch>,
}

const NAN_WIND: WindNed = WindNed::new(f32::NAN, f32::NAN, f32::NAN);
const INF_WIND: WindNed = WindNed::new(f32::INFINITY, f32::INFINITY, f32::INFINITY);

impl<const L: usize, const S: usize, W: WeightSlice> WindEstimator<L, S, W> {
    /// An estimator running `model`, with the physics estimator as fallback. Fails when a
    /// parameter is invalid, or with [`BlobError::CapacityExceeded`] when the model's window
    /// exceeds `L` or its scratch `S`.
    ///
    /// Returns the estimator by value; firmware that wants no stack temporary of this size
    /// puts [`WindEstimator::physics_only`] in a `static` and calls
    /// [`WindEstimator::set_model`] on it.
    pub fn new(model: BiLstmModel<W>, params: &EstimatorParams) -> Result<Self, EstimatorError> {
        let mut est = Self::try_physics_only(params)?;
        est.set_model(model, params)?;
        Ok(est)
    }

    /// An estimator using the drag inversion alone (no network; `FALLBACK_USED` never set).
    /// `const`, so it can initialise a `static`; the parameters are not checked here (invalid
    /// ones give `OUTPUT_NOT_FINITE`, never a panic): use
    /// [`WindEstimator::try_physics_only`] or [`WindEstimator::set_model`], which check.
    pub const fn physics_only(params: &EstimatorParams) -> Self {
        Self {
            model: None,
            window: Window::with_len_clamped(1),
            scratch: [0.0; S],
            physics: DragInversion::new(&params.physics),
            low_airspeed: params.physics.low_airspeed,
            last: WindNed::new(0.0, 0.0, 0.0),
            network_every: params.network_every,
            network_due_in: 0,
            mismatch: None,
        }
    }

    /// [`WindEstimator::physics_only`] with the parameters validated.
    pub fn try_physics_only(params: &EstimatorParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self::physics_only(params))
    }

    /// Installs `model` in place (and `params`), emptying the window and the motor state.
    /// On error the estimator is left unchanged.
    pub fn set_model(
        &mut self,
        model: BiLstmModel<W>,
        params: &EstimatorParams,
    ) -> Result<(), EstimatorError> {
        params.validate()?;
        let arch = model.arch();
        let scratch = arch.scratch_len();
        if scratch > S {
            return Err(BlobError::CapacityExceeded {
                field: Field::Scratch,
                value: scratch as u32,
                capacity: S as u32,
            }
            .into());
        }
        if !self.window.set_window_len(arch.window as usize) {
            return Err(BlobError::CapacityExceeded {
                field: Field::Window,
                value: u32::from(arch.window),
                capacity: L as u32,
            }
            .into());
        }
        self.mismatch = model
            .meta()
            .trained_for
            .mismatch(&params.physics, params.airframe_tolerance);
        self.model = Some(model.with_activation(params.activation));
        self.physics = DragInversion::new(&params.physics);
        self.low_airspeed = params.physics.low_airspeed;
        self.last = WindNed::new(0.0, 0.0, 0.0);
        self.network_every = params.network_every;
        self.network_due_in = 0;
        Ok(())
    }

    /// The network, if any.
    pub fn model(&self) -> Option<&BiLstmModel<W>> {
        self.model.as_ref()
    }

    /// The first constant in which this estimator's airframe or sample period differs from
    /// the one its network was trained for beyond `airframe_tolerance` (every estimate then
    /// carries [`Status::AIRFRAME_MISMATCH`]); `None` when within it or without a network.
    pub fn airframe_mismatch(&self) -> Option<AirframeMismatch> {
        self.mismatch
    }

    /// The input-row window.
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
        self.network_due_in = 0;
    }

    /// Records a missed frame (a gap of one sample in the log): the motor lag integrates over
    /// the longer interval, and the window takes a placeholder row that counts as not finite,
    /// so the network, whose window must be contiguous in time, waits one window.
    pub fn skip_sample(&mut self) {
        self.physics.skip_sample();
        if self.model.is_some() {
            self.window
                .push(&[f32::NAN; MAX_INPUTS], &[Taint::NotFinite]);
        }
    }

    /// Takes one frame (10 Hz; `roll`, `pitch` are 3-2-1 Euler angles) and the logged yaw
    /// (rad): the drag inversion uses all three to place the body axis, the network sees the
    /// yaw-free tilt ([`FeatureFrame::yaw_free`]) and returns the wind estimate, which is for
    /// the time of the next frame (the paper's label at t_i + L).
    pub fn push(&mut self, frame: &FeatureFrame, yaw: f32) -> Estimate {
        let inverted = self.physics.update(frame, yaw);
        let mut status = Status::empty();
        let (physics, physics_sigma) = match &inverted {
            Ok(p) => {
                if p.airspeed < self.low_airspeed {
                    status |= Status::LOW_AIRSPEED;
                }
                (p.wind, p.sigma)
            }
            Err(FrameRejection::NotFinite) => {
                status |= Status::INPUT_NOT_FINITE;
                (NAN_WIND, INF_WIND)
            }
            Err(FrameRejection::OutOfRange { .. }) => {
                status |= Status::INPUT_OUT_OF_RANGE;
                (NAN_WIND, INF_WIND)
            }
        };
        let rejection = inverted.err();
        if self.mismatch.is_some() {
            status |= Status::AIRFRAME_MISMATCH;
        }
        if let Some(model) = &self.model {
            // The network was trained at yaw 0: it sees the yaw-free tilt.
            let row = input_row(&frame.yaw_free(yaw), &physics);
            let taint = match rejection {
                Some(FrameRejection::NotFinite) => Some(Taint::NotFinite),
                Some(FrameRejection::OutOfRange { .. }) => Some(Taint::OutOfRange),
                None if !in_training_envelope(model, &row) => Some(Taint::OutsideTraining),
                None => None,
            };
            self.window.push(&row, taint.as_slice());
            let blocking = [
                (Taint::NotFinite, Status::INPUT_NOT_FINITE),
                (Taint::OutOfRange, Status::INPUT_OUT_OF_RANGE),
                (Taint::OutsideTraining, Status::OUTSIDE_TRAINING_ENVELOPE),
            ];
            let mut blocked = !self.window.is_full();
            if blocked {
                status |= Status::WARMING_UP;
            }
            for (taint, flag) in blocking {
                if !self.window.is_clean(taint) {
                    status |= flag;
                    blocked = true;
                }
            }
            // Decimation: between the network's frames the drag inversion answers
            // (FALLBACK_USED and no reason flag). The count runs on every frame, so the network
            // runs at most once per `network_every` frames, and on the first clean frame
            // that is due.
            let due = self.network_due_in == 0;
            self.network_due_in = self.network_due_in.saturating_sub(1);
            if !blocked && due {
                // An unchecked 0 (`physics_only`) counts as 1.
                self.network_due_in = self.network_every.saturating_sub(1);
                match network_wind(model, &self.window, &mut self.scratch) {
                    Some(wind) if is_finite(&wind) => {
                        return self.emit(wind, status, Source::Network, physics, physics_sigma);
                    }
                    _ => status |= Status::OUTPUT_NOT_FINITE,
                }
            }
            status |= Status::FALLBACK_USED;
        }
        if is_finite(&physics) {
            return self.emit(physics, status, Source::Physics, physics, physics_sigma);
        }
        if rejection.is_none() {
            // Accepted but not finite: only reachable with unchecked invalid parameters.
            status |= Status::OUTPUT_NOT_FINITE;
        }
        Estimate {
            wind: self.last,
            status: status | Status::HELD,
            source: Source::Held,
            physics,
            physics_sigma,
        }
    }

    fn emit(
        &mut self,
        wind: WindNed,
        status: Status,
        source: Source,
        physics: WindNed,
        physics_sigma: WindNed,
    ) -> Estimate {
        self.last = wind;
        Estimate {
            wind,
            status,
            source,
            physics,
            physics_sigma,
        }
    }
}

/// The row the window stores: the 11 features, then this frame's drag inversion (read only
/// by a model that takes the physics features).
fn input_row(frame: &FeatureFrame, physics: &WindNed) -> [f32; MAX_INPUTS] {
    let mut row = [0.0; MAX_INPUTS];
    let features = frame.to_array();
    let phys = physics.to_array();
    let values = features.iter().chain(phys.iter());
    for (r, v) in row.iter_mut().zip(values) {
        *r = *v;
    }
    row
}

/// True when the row, normalised, lies inside the model's training envelope.
fn in_training_envelope<W: WeightSlice>(model: &BiLstmModel<W>, row: &[f32; MAX_INPUTS]) -> bool {
    let mut normalised = [0.0; MAX_INPUTS];
    model.norm().normalise_into(row, &mut normalised);
    model
        .meta()
        .envelope
        .contains(&normalised, usize::from(model.arch().inputs))
}

/// The network's wind on a full clean window: its output, plus the causal mean of the
/// physics features of the last `smoothing` rows for a residual model.
fn network_wind<const L: usize, W: WeightSlice>(
    model: &BiLstmModel<W>,
    window: &Window<L>,
    scratch: &mut [f32],
) -> Option<WindNed> {
    let out = model.infer_rows(window.iter(), scratch).ok()?;
    let Target::ResidualOnPhysics { smoothing } = model.meta().target else {
        return Some(out);
    };
    let mut sum = [0.0f32; 3];
    for row in window.iter().rev().take(usize::from(smoothing)) {
        let phys = row.get(N_FEATURES..).unwrap_or(&[]);
        for (s, p) in sum.iter_mut().zip(phys) {
            *s += *p;
        }
    }
    let n = f32::from(smoothing);
    Some(WindNed::new(
        out.n + sum[0] / n,
        out.e + sum[1] / n,
        out.d + sum[2] / n,
    ))
}

fn is_finite(w: &WindNed) -> bool {
    w.n.is_finite() && w.e.is_finite() && w.d.is_finite()
}
