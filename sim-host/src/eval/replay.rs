//! Replay of a flight log through the estimator core, one frame at a time, exactly as the
//! firmware runs it: what is measured here is what flies.

use estimator_core::{Estimate, FeatureFrame, Source, Status, WeightSlice, WindEstimator};
use serde::Serialize;

use crate::atmosphere::WindNed;
use crate::eval::align::estimate_for_sample;
use crate::eval::labels::{LABEL_MEDIAN_WIDTH, centred_median};
use crate::eval::metrics::{ComponentErrors, ErrorAccumulator};
use crate::formats::flight_log::{FlightLog, FlightLogRow};
use crate::ned::PositionNed;

/// Anything that turns one frame at a time into a wind estimate.
pub trait FrameEstimator {
    /// One 10 Hz frame and the logged yaw (rad) in, one estimate out.
    fn push(&mut self, frame: &FeatureFrame, yaw: f32) -> Estimate;
    /// Forgets all history (used at a gap in the log).
    fn reset(&mut self);
}

impl<const L: usize, const S: usize, W: WeightSlice> FrameEstimator for WindEstimator<L, S, W> {
    fn push(&mut self, frame: &FeatureFrame, yaw: f32) -> Estimate {
        WindEstimator::push(self, frame, yaw)
    }
    fn reset(&mut self) {
        WindEstimator::reset(self);
    }
}

/// A boxed estimator (the host estimator is about 280 KB: boxed, not on the stack).
impl<E: FrameEstimator + ?Sized> FrameEstimator for Box<E> {
    fn push(&mut self, frame: &FeatureFrame, yaw: f32) -> Estimate {
        (**self).push(frame, yaw)
    }
    fn reset(&mut self) {
        (**self).reset();
    }
}

/// One replayed sample j: the estimate for it beside the truth it is scored against, aligned
/// by [`crate::eval::align`] (the estimate made after frame j - 1, the drag inversion of
/// frame j).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayedSample {
    /// Time since mission start, s.
    pub t: f64,
    /// Vehicle index.
    pub uas: u32,
    /// Position (n, e, d), m.
    pub pos: PositionNed,
    /// The estimate for this sample ([`crate::eval::align::estimate_for_sample`]).
    pub estimate: Estimate,
    /// True wind at the vehicle.
    pub truth: WindNed<f64>,
    /// True wind after the paper's centred 21-sample median filter (the training label).
    pub truth_filtered: WindNed<f64>,
}

impl ReplayedSample {
    /// True when the estimate is a fresh output of the estimator (not held, not warming up).
    pub fn is_scored(&self) -> bool {
        !self.estimate.status.contains(Status::HELD)
            && !self.estimate.status.contains(Status::WARMING_UP)
    }
}

/// A time step more than this fraction away from the nominal period counts as a gap.
const GAP_TOLERANCE: f64 = 0.1;

/// True when the step from `t_prev` to `t` is not one `sample_period` (+-10 %): a gap, at
/// which every replay route resets the estimator, as firmware would on lost data.
pub fn is_gap(t_prev: f64, t: f64, sample_period: f64) -> bool {
    ((t - t_prev) / sample_period - 1.0).abs() > GAP_TOLERANCE
}

/// Replays every vehicle of `log` through a fresh estimator from `new_estimator`, in time order.
/// The log is the paper's 10 Hz schema; at a gap (a step other than `sample_period` +-10 %) the
/// estimator is reset, as firmware would on lost data.
pub fn replay<E: FrameEstimator>(
    log: &FlightLog,
    sample_period: f64,
    mut new_estimator: impl FnMut() -> E,
) -> Vec<ReplayedSample> {
    let mut out = Vec::with_capacity(log.rows.len());
    for uas in log.vehicles() {
        let rows: Vec<&FlightLogRow> = log.vehicle(uas).collect();
        let filtered: [Vec<f64>; 3] = std::array::from_fn(|k| {
            let v: Vec<f64> = rows.iter().map(|r| r.wind.to_array()[k]).collect();
            centred_median(&v, LABEL_MEDIAN_WIDTH)
        });
        let mut est = new_estimator();
        let mut before: Option<Estimate> = None;
        let mut t_prev = f64::NAN;
        for (i, row) in rows.iter().enumerate() {
            if t_prev.is_finite() && is_gap(t_prev, row.t, sample_period) {
                est.reset();
                before = None;
            }
            t_prev = row.t;
            let now = est.push(&row.features(), row.euler.yaw as f32);
            out.push(ReplayedSample {
                t: row.t,
                uas,
                pos: row.pos,
                estimate: estimate_for_sample(before.as_ref(), &now),
                truth: row.wind,
                truth_filtered: WindNed::new(filtered[0][i], filtered[1][i], filtered[2][i]),
            });
            before = Some(now);
        }
    }
    out
}

/// Scores of a replay, against the raw and the filtered truth, over the scored samples.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ReplayScore {
    /// Against the instantaneous true wind.
    pub vs_raw_truth: ComponentErrors,
    /// Against the 21-sample median-filtered truth (the paper's labels).
    pub vs_filtered_truth: ComponentErrors,
    /// The drag inversion of the same samples (`Estimate::physics`, whatever answered), against
    /// the instantaneous true wind: what the physics estimator alone would have scored.
    pub physics_vs_raw_truth: ComponentErrors,
    /// The drag inversion of the same samples against the filtered truth (labels).
    pub physics_vs_filtered_truth: ComponentErrors,
    /// Scored samples whose wind came from the network.
    pub from_network: usize,
    /// Scored samples the drag inversion answered because the window left the model's
    /// training envelope ([`Status::OUTSIDE_TRAINING_ENVELOPE`]).
    pub outside_envelope: usize,
    /// Scored samples the drag inversion answered for any other reason (no network
    /// configured, a non-finite input or output, an input out of range).
    pub from_physics_other: usize,
    /// Samples on which nothing could be computed ([`Status::HELD`]: the last wind repeated):
    /// reported here, never scored as estimates.
    pub held: usize,
    /// Samples before a full window since the start or a gap ([`Status::WARMING_UP`]): not
    /// scored.
    pub warming_up: usize,
}

/// Scores `samples` (those for which `keep` is true).
pub fn score(samples: &[ReplayedSample], keep: impl Fn(&ReplayedSample) -> bool) -> ReplayScore {
    let (mut raw, mut filtered) = (ErrorAccumulator::default(), ErrorAccumulator::default());
    let (mut phys_raw, mut phys_filtered) =
        (ErrorAccumulator::default(), ErrorAccumulator::default());
    let mut s = ReplayScore::default();
    for r in samples.iter().filter(|r| keep(r)) {
        let status = r.estimate.status;
        if status.contains(Status::HELD) || r.estimate.source == Source::Held {
            s.held += 1;
            continue;
        }
        if status.contains(Status::WARMING_UP) {
            s.warming_up += 1;
            continue;
        }
        let e = WindNed::from_array(r.estimate.wind.to_array().map(f64::from));
        raw.add(e, r.truth);
        filtered.add(e, r.truth_filtered);
        // A frame the inversion could not invert is NaN, which the accumulator skips.
        let p = WindNed::from_array(r.estimate.physics.to_array().map(f64::from));
        phys_raw.add(p, r.truth);
        phys_filtered.add(p, r.truth_filtered);
        match r.estimate.source {
            Source::Network => s.from_network += 1,
            _ if status.contains(Status::OUTSIDE_TRAINING_ENVELOPE) => s.outside_envelope += 1,
            _ => s.from_physics_other += 1,
        }
    }
    s.vs_raw_truth = raw.finish();
    s.vs_filtered_truth = filtered.finish();
    s.physics_vs_raw_truth = phys_raw.finish();
    s.physics_vs_filtered_truth = phys_filtered.finish();
    s
}
