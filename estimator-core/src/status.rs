//! Why an estimate is (or is not) trustworthy: EKF2-style status flags and the estimate record.

use crate::frame::WindNed;

/// Bit set of reasons qualifying an [`Estimate`] (a small `bitflags`-like newtype).
///
/// An empty set means the wind came from the configured primary estimator on a clean,
/// full window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Status(u16);

impl Status {
    /// Fewer frames than the model's window have been pushed since start or reset.
    pub const WARMING_UP: Self = Self(1 << 0);
    /// The current window holds a frame with a NaN or infinite feature (it leaves the window
    /// after `window` further pushes); the network is not run on it.
    pub const INPUT_NOT_FINITE: Self = Self(1 << 1);
    /// The network (or the physics estimator) produced a NaN or infinite wind; it was discarded.
    pub const OUTPUT_NOT_FINITE: Self = Self(1 << 2);
    /// A network is configured, but this wind comes from the physics (drag-inversion) estimator.
    /// With no other flag but `LOW_AIRSPEED`, the network was not due on this frame
    /// ([`crate::EstimatorParams::network_every`] > 1); otherwise the other flags say why.
    pub const FALLBACK_USED: Self = Self(1 << 3);
    /// Nothing could be computed this step: the wind repeats the last valid estimate
    /// (zero before the first one).
    pub const HELD: Self = Self(1 << 4);
    /// The drag inversion's airspeed this frame is below
    /// [`crate::PhysicsParams::low_airspeed`]: `physics` is ill-conditioned (see
    /// `physics_sigma`), and so is `wind` when it came from the physics estimator.
    pub const LOW_AIRSPEED: Self = Self(1 << 5);
    /// A frame in the window (or the current one) is finite but outside the physical input
    /// envelope ([`crate::InputEnvelope`]); such a frame is never turned into a wind.
    pub const INPUT_OUT_OF_RANGE: Self = Self(1 << 6);
    /// A frame in the window lies outside the model's training envelope (the blob's
    /// per-feature range after normalisation); the network is not trusted there and the
    /// drag inversion answers.
    pub const OUTSIDE_TRAINING_ENVELOPE: Self = Self(1 << 7);
    /// The estimator's airframe or sample period differs from the one the network was trained
    /// for (the blob's [`crate::TrainedFor`]) by more than
    /// [`crate::EstimatorParams::airframe_tolerance`]: the network answers for another vehicle.
    /// Set on every estimate of such an estimator while a network is bound; does not stop the
    /// network ([`crate::WindEstimator::airframe_mismatch`] names the constant).
    pub const AIRFRAME_MISMATCH: Self = Self(1 << 8);

    /// All defined flags.
    pub const ALL: Self = Self(0x1ff);

    /// No flag set.
    pub const fn empty() -> Self {
        Self(0)
    }

    /// The raw bits, stable across versions: bit 0 `WARMING_UP`, 1 `INPUT_NOT_FINITE`,
    /// 2 `OUTPUT_NOT_FINITE`, 3 `FALLBACK_USED`, 4 `HELD`, 5 `LOW_AIRSPEED`,
    /// 6 `INPUT_OUT_OF_RANGE`, 7 `OUTSIDE_TRAINING_ENVELOPE`, 8 `AIRFRAME_MISMATCH`.
    pub const fn bits(self) -> u16 {
        self.0
    }

    /// Builds from raw bits, dropping undefined ones.
    pub const fn from_bits_truncate(bits: u16) -> Self {
        Self(bits & Self::ALL.0)
    }

    /// True when every flag of `other` is set in `self`.
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// True when no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Sets the flags of `other`.
    pub fn insert(&mut self, other: Self) {
        self.0 |= other.0;
    }
}

impl core::ops::BitOr for Status {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl core::ops::BitOrAssign for Status {
    fn bitor_assign(&mut self, rhs: Self) {
        self.0 |= rhs.0;
    }
}

/// Which estimator produced an [`Estimate`]'s wind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// The Bi-LSTM on the current window.
    Network,
    /// The drag-inversion (physics) estimator on the current frame.
    Physics,
    /// Neither: the last valid wind repeated (see [`Status::HELD`]).
    Held,
}

/// One output of [`crate::WindEstimator::push`]: the estimate after frame k is for the time
/// of frame k + 1 (the paper's label at t_i + L; see [`crate::blob::Label`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Estimated wind (U_N, U_E, U_D), m/s, NED (U_D positive down). Never NaN.
    pub wind: WindNed,
    /// Flags qualifying `wind`.
    pub status: Status,
    /// Which estimator produced `wind`.
    pub source: Source,
    /// The drag inversion of this frame, whatever the source, m/s. NaN when the frame could
    /// not be inverted (not finite or outside the input envelope).
    pub physics: WindNed,
    /// 1-sigma of `physics` per component from the linearised inversion, m/s (infinite
    /// when `physics` is NaN).
    pub physics_sigma: WindNed,
}

impl Estimate {
    /// True when `wind` was computed this step (not held over).
    pub fn is_fresh(&self) -> bool {
        self.source != Source::Held
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_combine_and_test() {
        let mut s = Status::empty();
        assert!(s.is_empty());
        s.insert(Status::WARMING_UP);
        s |= Status::FALLBACK_USED;
        assert!(s.contains(Status::WARMING_UP | Status::FALLBACK_USED));
        assert!(!s.contains(Status::HELD));
        assert_eq!(s.bits(), 0b1001);
        assert_eq!(Status::from_bits_truncate(0xffff), Status::ALL);
        assert_eq!(Status::AIRFRAME_MISMATCH.bits(), 0x100);
        assert_eq!(Status::OUTSIDE_TRAINING_ENVELOPE.bits(), 0x80);
        assert_eq!(
            Status::LOW_AIRSPEED.bits() | Status::INPUT_OUT_OF_RANGE.bits(),
            0x60
        );
    }
}
