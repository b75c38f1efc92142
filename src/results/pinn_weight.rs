//! Whether the PINN honours its observations when its turbulence prior is weighted as the
//! noise and covariance imply: the PINN at the default weight and at 0.01 (1500 and 6000 Adam
//! steps) beside the optimal interpolation and the true-wind profile, on reporting seeds.

use super::study::{metric_title, parse};
use super::{Table, markdown, ned};
use anyhow::Context;
use std::path::Path;

/// The rows: (label, field of `summary.csv`, the file relative to the root).
pub const PINN_WEIGHT_STUDIES: [(&str, &str, &str); 5] = [
    (
        "PINN, prior weight 10 (default), 1500 steps",
        "pinn",
        "pinn/results/oi-none/summary.csv",
    ),
    (
        "PINN, prior weight 0.01, 1500 steps",
        "pinn",
        "pinn/results/pinn-prior-weight/report-lambda0.01/summary.csv",
    ),
    (
        "PINN, prior weight 0.01, 6000 steps",
        "pinn",
        "pinn/results/pinn-prior-weight/report-lambda0.01-steps6000/summary.csv",
    ),
    (
        "optimal interpolation",
        "oi",
        "pinn/results/oi-none/summary.csv",
    ),
    (
        "profile of true wind",
        "profile_of_true_wind",
        "pinn/results/oi-none/summary.csv",
    ),
];

const METRICS: [&str; 5] = [
    "a_at_samples",
    "b_near_tracks",
    "b_far_tracks",
    "b_full_truth",
    "c_mean_truth",
];

/// The table, or a note naming the missing files.
pub(super) fn table(root: &Path) -> anyhow::Result<Table> {
    let mut header = vec!["reconstruction".to_string()];
    header.extend(METRICS.iter().map(|m| metric_title(m)));
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    for (label, field, file) in PINN_WEIGHT_STUDIES {
        let path = root.join(file);
        if !path.exists() {
            missing.push(file);
            continue;
        }
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {file}"))?;
        let cases = parse(&text, file)?;
        let [case] = cases.as_slice() else {
            anyhow::bail!(
                "{file}: {} cases, expected one (5 UAS, paper box)",
                cases.len()
            );
        };
        let mut row = vec![label.to_string()];
        row.extend(
            METRICS
                .iter()
                .map(|m| case.score(field, m).map_or("-".into(), ned)),
        );
        rows.push(row);
    }
    let text = if missing.is_empty() {
        format!(
            "The PINN with its turbulence prior at the default weight and at 0.01, against the \
             optimal interpolation and the true-wind profile: paper box, cross5, moderate regime, exact \
             states, reporting seeds 21000-21004; RMSE in m/s (N / E / D), mean over seeds. \
             From {}.\n\n{}",
            PINN_WEIGHT_STUDIES
                .iter()
                .map(|s| s.2)
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .map(|f| format!("`{f}`"))
                .collect::<Vec<_>>()
                .join(", "),
            markdown(&header, &rows)
        )
    } else {
        format!(
            "The PINN prior-weight study is not committed ({}).\n",
            missing.join(", ")
        )
    };
    Ok(Table {
        name: "pinn-prior-weight".into(),
        text,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::summary_fixture::{HEAD, line, write};

    /// One case's summary where every score of each field is its value.
    fn summary(fields: &[(&str, f64)]) -> String {
        let mut s = HEAD.to_string();
        for (field, v) in fields {
            for m in METRICS {
                s.push_str(&line("profile", 5, field, m, *v));
            }
        }
        s
    }

    #[test]
    fn each_row_reads_its_own_field_of_its_own_file() {
        let dir = tempfile::tempdir().unwrap();
        let write = |file: &str, text: String| write(dir.path(), file, &text);
        let t = table(dir.path()).unwrap().text;
        assert!(t.contains("not committed"), "{t}");
        write(
            PINN_WEIGHT_STUDIES[0].2,
            summary(&[("pinn", 0.3), ("oi", 0.1), ("profile_of_true_wind", 0.2)]),
        );
        write(PINN_WEIGHT_STUDIES[1].2, summary(&[("pinn", 0.25)]));
        write(PINN_WEIGHT_STUDIES[2].2, summary(&[("pinn", 0.15)]));
        let t = table(dir.path()).unwrap().text;
        let row = |label: &str, v: &str| {
            format!("| {label} |{}", format!(" {v} / {v} / {v} |").repeat(5))
        };
        for (label, v) in [
            (PINN_WEIGHT_STUDIES[0].0, "0.300"),
            (PINN_WEIGHT_STUDIES[1].0, "0.250"),
            (PINN_WEIGHT_STUDIES[2].0, "0.150"),
            ("optimal interpolation", "0.100"),
            ("profile of true wind", "0.200"),
        ] {
            assert!(t.contains(&row(label, v)), "{label}: {t}");
        }
    }
}
