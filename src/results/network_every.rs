//! The accuracy cost of `EstimatorParams::network_every`, from `trainer eval --network-every`.

use std::path::Path;

use anyhow::Context;
use sim_host::atmosphere::Regime;

use super::estimation::{self, Rmse};
use super::{ESTIMATOR_REPORTS, Table, markdown, ned};

/// The N of the reports, besides 1 (every frame: the blob's own report).
pub const EVERY: [u16; 4] = [2, 3, 5, 10];

/// Where the report of `network_every = n` for the blob scored in `metrics` (its own
/// report's `metrics.csv`, `weights/reports/<states>/metrics.csv`) lies, relative to the
/// repository root.
pub fn metrics_path(metrics: &str, n: u16) -> String {
    let states = metrics
        .strip_prefix("weights/reports/")
        .and_then(|m| m.strip_suffix("/metrics.csv"))
        .unwrap_or(metrics);
    format!("weights/reports/network-every/{states}-{n}/metrics.csv")
}

/// Every report file the table reads (each blob's N > 1), relative to the repository root.
pub fn inputs() -> Vec<String> {
    ESTIMATOR_REPORTS
        .iter()
        .flat_map(|r| EVERY.map(|n| metrics_path(r.metrics, n)))
        .collect()
}

/// The Bi-LSTM's RMSE per blob and N, beside the blob's every-frame figures (`own`: each
/// blob's own report, in [`ESTIMATOR_REPORTS`] order).
pub(super) fn table(root: &Path, own: &[Rmse]) -> anyhow::Result<Table> {
    let mut rows = Vec::new();
    for (r, every_frame) in ESTIMATOR_REPORTS.iter().zip(own) {
        let mut add = |n: u16, m: &Rmse| {
            let mut row = vec![format!("`{}`", r.blob), n.to_string()];
            row.extend(Regime::ALL.iter().enumerate().map(|(ri, _)| ned(m[ri][0])));
            rows.push(row);
        };
        add(1, every_frame);
        for n in EVERY {
            let file = metrics_path(r.metrics, n);
            let text = std::fs::read_to_string(root.join(&file))
                .with_context(|| format!("cannot read {file}"))?;
            add(n, &estimation::parse(&text, &file)?);
        }
    }
    let mut header = vec!["blob".to_string(), "network every N frames".to_string()];
    header.extend(Regime::ALL.iter().map(|g| g.name().to_string()));
    Ok(Table {
        name: "network-every".into(),
        text: format!(
            "The estimator's answer (the network on every N-th frame, the drag inversion on \
             the frames between: `EstimatorParams::network_every`) scored as the Bi-LSTM: \
             RMSE in m/s (N / E / D) against the labels, per regime, on each blob's reporting \
             set. From `trainer eval --network-every N` in `{}` (N = 1: the blob's own \
             report).\n\n{}",
            "weights/reports/network-every/",
            markdown(&header, &rows)
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_paths_sit_beside_each_blobs_own_report() {
        assert_eq!(
            metrics_path("weights/reports/typical/metrics.csv", 5),
            "weights/reports/network-every/typical-5/metrics.csv"
        );
        assert_eq!(inputs().len(), ESTIMATOR_REPORTS.len() * EVERY.len());
    }
}
