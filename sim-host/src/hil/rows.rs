//! From flight-log rows to the frames sent, and from the estimates back to `estimates.csv`.

use crate::eval::align::estimate_for_sample;
use crate::eval::replay::is_gap;
use crate::formats::estimates::{self, EstimateRow};
use crate::formats::flight_log::FlightLog;
use estimator_core::Estimate;
use estimator_core::link::{EstimateMsg, FrameMsg};
use std::path::Path;

/// The frames of a log in the order they are sent, and where each answer goes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplayFrames {
    /// One vehicle after another, each in time order; `seq` is the index here.
    pub frames: Vec<FrameMsg>,
    /// For each frame, its row in the log (the output row it fills).
    pub row_of: Vec<usize>,
    /// `(t, uas)` of every log row, in file order.
    pub keys: Vec<(f64, u32)>,
}

/// The frames of `log`: one onboard estimator per vehicle, so each vehicle's rows are sent
/// together, the first with `reset` (a fresh estimator), as is every row after a gap.
pub fn frames_of_log(log: &FlightLog, sample_period: f64) -> ReplayFrames {
    let mut out = ReplayFrames {
        keys: log.rows.iter().map(|r| (r.t, r.uas)).collect(),
        ..Default::default()
    };
    for uas in log.vehicles() {
        let mut t_prev = f64::NAN;
        for (i, row) in log.rows.iter().enumerate().filter(|(_, r)| r.uas == uas) {
            let first = !t_prev.is_finite();
            let gap = first || is_gap(t_prev, row.t, sample_period);
            t_prev = row.t;
            out.frames.push(FrameMsg {
                seq: out.frames.len() as u32,
                reset: gap,
                yaw: row.euler.yaw as f32,
                frame: row.features(),
            });
            out.row_of.push(i);
        }
    }
    out
}

/// Writes `estimates.csv` (the [`crate::formats::estimates`] schema) atomically: row `i` of
/// the log gets the estimate for its sample, aligned as every replay output is
/// ([`crate::eval::align`]: the answer to the vehicle's frame before, the drag inversion of
/// its own frame).
pub fn write_estimates(
    path: &Path,
    frames: &ReplayFrames,
    estimates: &[EstimateMsg],
) -> anyhow::Result<()> {
    anyhow::ensure!(
        estimates.len() == frames.frames.len(),
        "{} estimates for {} frames",
        estimates.len(),
        frames.frames.len()
    );
    let mut by_row: Vec<Option<Estimate>> = vec![None; frames.keys.len()];
    let mut before: Option<Estimate> = None;
    for ((msg, frame), &row) in estimates.iter().zip(&frames.frames).zip(&frames.row_of) {
        // Frames go one vehicle after another; each vehicle's first frame and every frame
        // after a gap carry `reset`, so `before` never crosses vehicles or gaps.
        if frame.reset {
            before = None;
        }
        let now = msg.estimate();
        by_row[row] = Some(estimate_for_sample(before.as_ref(), &now));
        before = Some(now);
    }
    let rows = frames
        .keys
        .iter()
        .zip(by_row)
        .map(|(&(t, uas), e)| {
            e.map(|e| EstimateRow::from_estimate(t, uas, &e))
                .ok_or_else(|| anyhow::anyhow!("no estimate for log row t = {t}, uas {uas}"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    estimates::write_file(path, rows)
}
