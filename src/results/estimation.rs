//! The local-estimation tables, from `trainer eval`'s `metrics.csv`.

use sim_host::atmosphere::Regime;
use sim_host::formats::csv::parse_records;
use sim_host::formats::reference::paper_local_estimation;

use super::{EstimatorReport, Table, markdown, ned, sources};

/// The estimators a table shows, as `metrics.csv` names them, and their column titles.
const ESTIMATORS: [(&str, &str); 3] = [
    ("bilstm", "Bi-LSTM (the blob)"),
    ("physics", "drag inversion"),
    ("physics_smoothed", "smoothed drag inversion"),
];

const COMPONENTS: [&str; 3] = ["N", "E", "D"];

/// RMSE against the labels, `[regime][estimator][component]` in the orders above.
pub(super) type Rmse = [[[f64; 3]; 3]; 3];

/// Reads `text` (the file `file`): every regime, estimator and component once.
pub(super) fn parse(text: &str, file: &str) -> anyhow::Result<Rmse> {
    let mut rmse = [[[f64::NAN; 3]; 3]; 3];
    parse_records(
        text,
        file,
        &["regime", "estimator", "component", "rmse"],
        |r| -> anyhow::Result<()> {
            let regime: Regime = r.parse(0, "low, moderate or high")?;
            let ri = Regime::ALL.iter().position(|&x| x == regime).unwrap_or(0);
            let Some(ei) = ESTIMATORS.iter().position(|(n, _)| *n == r.text(1)) else {
                return Ok(()); // other estimators are not tabled
            };
            let ci = COMPONENTS
                .iter()
                .position(|c| *c == r.text(2))
                .ok_or_else(|| r.bad(2, "N, E or D"))?;
            let x: f64 = r.finite(3)?;
            anyhow::ensure!(
                rmse[ri][ei][ci].is_nan(),
                "{file}:{}: {} {} {} appears twice",
                r.line(),
                r.text(0),
                r.text(1),
                r.text(2)
            );
            rmse[ri][ei][ci] = x;
            Ok(())
        },
    )?;
    for (ri, regime) in Regime::ALL.iter().enumerate() {
        for (ei, (estimator, _)) in ESTIMATORS.iter().enumerate() {
            for (ci, c) in COMPONENTS.iter().enumerate() {
                anyhow::ensure!(
                    !rmse[ri][ei][ci].is_nan(),
                    "{file}: no row for regime {regime}, estimator {estimator}, component {c}"
                );
            }
        }
    }
    Ok(rmse)
}

fn paper(regime: Regime) -> String {
    let p = paper_local_estimation(regime).rmse;
    ned([p.n, p.e, p.d])
}

/// Each shipped blob's Bi-LSTM beside the paper's, by regime.
pub(super) fn headline(reports: &[(EstimatorReport, Rmse)]) -> Table {
    let mut header = vec!["regime".to_string()];
    header.extend(
        reports
            .iter()
            .map(|(r, _)| format!("`{}`, {}", file_name(r.blob), r.states)),
    );
    header.push("paper Bi-LSTM (exact states)".into());
    let rows: Vec<Vec<String>> = Regime::ALL
        .iter()
        .enumerate()
        .map(|(ri, &regime)| {
            let mut row = vec![regime.name().to_string()];
            row.extend(reports.iter().map(|(_, m)| ned(m[ri][0])));
            row.push(paper(regime));
            row
        })
        .collect();
    Table {
        name: "local-estimation".into(),
        text: format!(
            "Local wind estimation: RMSE in m/s (N / E / D) against the labels (the centred \
             21-sample median of the true wind), scored through the estimator core. From {}.\n\n{}",
            sources(reports.iter().map(|(r, _)| r.metrics)),
            markdown(&header, &rows)
        ),
    }
}

/// One blob's estimators, by regime, beside the paper's Bi-LSTM.
pub(super) fn per_blob(report: &EstimatorReport, rmse: &Rmse) -> Table {
    let mut header = vec!["regime".to_string()];
    header.extend(ESTIMATORS.iter().map(|(_, title)| title.to_string()));
    header.push("paper Bi-LSTM (exact states)".into());
    let rows: Vec<Vec<String>> = Regime::ALL
        .iter()
        .enumerate()
        .map(|(ri, &regime)| {
            let mut row = vec![regime.name().to_string()];
            row.extend(rmse[ri].iter().map(|&v| ned(v)));
            row.push(paper(regime));
            row
        })
        .collect();
    Table {
        name: report.table.into(),
        text: format!(
            "`{}` on {}: RMSE in m/s (N / E / D) against the labels. From `{}`.\n\n{}",
            report.blob,
            report.states,
            report.metrics,
            markdown(&header, &rows)
        ),
    }
}

fn file_name(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}
