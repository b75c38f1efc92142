//! What a model means, as its weight blob declares it: input features, target, label and the
//! training envelope. The core refuses a blob whose meaning it cannot reproduce.

use crate::error::{BlobError, Field};
use crate::frame::N_FEATURES;
use crate::trained_for::TrainedFor;

/// Physics features the hybrid model takes after the paper's 11: the drag inversion of the
/// same frame (U_N, U_E, U_D), computed by the core itself ([`crate::DragInversion`] with the
/// estimator's parameters and the logged yaw), so firmware and trainer agree bit for bit.
pub const N_PHYSICS_FEATURES: usize = 3;
/// Widest input row any model takes: the paper's 11 features and the 3 physics features.
pub const MAX_INPUTS: usize = N_FEATURES + N_PHYSICS_FEATURES;

/// Names of the three physics features, in order.
pub const PHYSICS_FEATURE_NAMES: [&str; N_PHYSICS_FEATURES] = ["phys_n", "phys_e", "phys_d"];

/// The input rows a model reads; the blob lists the names, comma-separated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FeatureSet {
    /// The paper's 11 features ([`crate::FeatureFrame::NAMES`]).
    Paper,
    /// The paper's 11, then `phys_n, phys_e, phys_d` (the hybrid of the trainer issue).
    PaperWithPhysics,
}

impl FeatureSet {
    /// The names as the blob lists them.
    pub const fn names(self) -> &'static str {
        match self {
            Self::Paper => "vn,ve,vd,an,ae,ad,thrust_cmd,roll,pitch,dn,de",
            Self::PaperWithPhysics => {
                "vn,ve,vd,an,ae,ad,thrust_cmd,roll,pitch,dn,de,phys_n,phys_e,phys_d"
            }
        }
    }

    /// Input width.
    pub const fn inputs(self) -> usize {
        match self {
            Self::Paper => N_FEATURES,
            Self::PaperWithPhysics => MAX_INPUTS,
        }
    }

    /// The set whose names are `list`, or the index of the first name that matches neither.
    pub fn parse(list: &str) -> Result<Self, BlobError> {
        for set in [Self::Paper, Self::PaperWithPhysics] {
            if list == set.names() {
                return Ok(set);
            }
        }
        // Name the first position where the list leaves the longer known list.
        let known = Self::PaperWithPhysics.names().split(',');
        let index = list
            .split(',')
            .zip(known.chain(core::iter::repeat("")))
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| list.split(',').count());
        Err(BlobError::UnknownFeatures {
            index: index.min(usize::from(u8::MAX)) as u8,
        })
    }
}

/// What the network's output means.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Target {
    /// The wind itself (the paper).
    Wind,
    /// A correction to the causally smoothed physics estimate: the wind is the output plus
    /// the mean of the physics features of the last `smoothing` frames of the window
    /// (needs [`FeatureSet::PaperWithPhysics`]; `1 <= smoothing <= window`).
    ResidualOnPhysics {
        /// Frames in the causal moving average.
        smoothing: u16,
    },
}

/// The label a model was trained against (the trainer issue's definition, stated once).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Label {
    /// Width of the centred median filter of the true wind, samples (the paper: 21).
    pub median_width: u16,
    /// Frames from a window's first frame t_i to its label: the paper's L (label at
    /// t_i + L, the sample after the window), so the estimate after frame k is for k + 1.
    pub target_offset: u16,
}

impl Label {
    /// The paper's label for a window of `window` frames.
    pub const fn paper(window: u16) -> Self {
        Self {
            median_width: 21,
            target_offset: window,
        }
    }

    /// Refuses any label but [`Label::paper`] for `window`.
    pub fn check(&self, window: u16) -> Result<(), BlobError> {
        let want = Self::paper(window);
        let pairs = [
            (
                Field::LabelMedianWidth,
                self.median_width,
                want.median_width,
            ),
            (
                Field::LabelTargetOffset,
                self.target_offset,
                want.target_offset,
            ),
        ];
        for (field, found, expected) in pairs {
            if found != expected {
                return Err(BlobError::LabelMismatch {
                    field,
                    found: u32::from(found),
                    expected: u32::from(expected),
                });
            }
        }
        Ok(())
    }
}

/// Per-feature range of the training inputs after normalisation; a frame outside it raises
/// [`crate::Status::OUTSIDE_TRAINING_ENVELOPE`] and the drag inversion answers. Entries
/// beyond the model's input width are ignored (but must be finite).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainingEnvelope {
    /// Smallest normalised value seen in training, per feature.
    pub min: [f32; MAX_INPUTS],
    /// Largest normalised value seen in training, per feature.
    pub max: [f32; MAX_INPUTS],
}

impl TrainingEnvelope {
    /// No bound (every finite value is inside); for tests and models without a recorded range.
    pub const UNBOUNDED: Self = Self {
        min: [-f32::MAX; MAX_INPUTS],
        max: [f32::MAX; MAX_INPUTS],
    };

    /// The first feature whose bounds are not finite or whose min exceeds its max.
    pub fn check(&self) -> Result<(), BlobError> {
        let bad = self
            .min
            .iter()
            .zip(&self.max)
            .position(|(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo <= hi));
        match bad {
            Some(index) => Err(BlobError::BadEnvelope { index: index as u8 }),
            None => Ok(()),
        }
    }

    /// True when every one of the first `inputs` normalised values lies inside the range.
    pub fn contains(&self, normalised: &[f32], inputs: usize) -> bool {
        normalised
            .iter()
            .zip(self.min.iter().zip(&self.max))
            .take(inputs)
            .all(|(x, (lo, hi))| *x >= *lo && *x <= *hi)
    }
}

/// Everything a blob says about what its model means.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelMeta {
    /// Input rows.
    pub features: FeatureSet,
    /// Output meaning.
    pub target: Target,
    /// Label trained against.
    pub label: Label,
    /// Training range after normalisation.
    pub envelope: TrainingEnvelope,
    /// The airframe and log rate of the training flights.
    pub trained_for: TrainedFor,
}

impl ModelMeta {
    /// The paper's meaning for `window`: 11 features, wind target, paper label, no envelope,
    /// the paper's airframe at 10 Hz.
    pub const fn paper(window: u16) -> Self {
        Self {
            features: FeatureSet::Paper,
            target: Target::Wind,
            label: Label::paper(window),
            envelope: TrainingEnvelope::UNBOUNDED,
            trained_for: TrainedFor::PAPER,
        }
    }

    /// Checks the label, the envelope, the trained-for airframe and that the target fits the
    /// features and `window`.
    pub fn check(&self, window: u16) -> Result<(), BlobError> {
        self.label.check(window)?;
        self.envelope.check()?;
        self.trained_for.check()?;
        if let Target::ResidualOnPhysics { smoothing } = self.target {
            if self.features != FeatureSet::PaperWithPhysics {
                return Err(BlobError::ShapeMismatch {
                    field: Field::Target,
                    found: N_FEATURES as u32,
                    expected: MAX_INPUTS as u32,
                });
            }
            if smoothing == 0 || smoothing > window {
                return Err(BlobError::ShapeMismatch {
                    field: Field::TargetSmoothing,
                    found: u32::from(smoothing),
                    expected: u32::from(window),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn feature_lists_parse_or_name_the_first_difference() {
        assert_eq!(
            FeatureSet::parse(FeatureSet::Paper.names()),
            Ok(FeatureSet::Paper)
        );
        assert_eq!(
            FeatureSet::parse("vn,ve,vd,an,ae,ad,thrust_cmd,roll,yaw,dn,de"),
            Err(BlobError::UnknownFeatures { index: 8 })
        );
        assert_eq!(
            FeatureSet::parse("vn,ve,vd,an,ae,ad,thrust_cmd,roll,pitch,dn,de,phys_n"),
            Err(BlobError::UnknownFeatures { index: 12 })
        );
        let names = crate::FeatureFrame::NAMES.join(",");
        assert_eq!(names, FeatureSet::Paper.names());
        let hybrid = [names.as_str(), &PHYSICS_FEATURE_NAMES.join(",")].join(",");
        assert_eq!(hybrid, FeatureSet::PaperWithPhysics.names());
    }
}
