//! The optimal interpolation held against the PINN and the true-wind profile, from the
//! `pinn study --method oi,pinn` summaries on reporting seeds (exact states, typical noise).

use super::study::{field_title, metric_title, parse};
use super::{Table, markdown, ned, sources};
use anyhow::Context;
use std::path::Path;

/// The studies the table reads: (label, summary.csv relative to the root).
pub const OI_STUDIES: [(&str, &str); 4] = [
    ("exact states", "pinn/results/oi-none/summary.csv"),
    ("typical noise", "pinn/results/oi-typical/summary.csv"),
    ("exact states", "pinn/results/oi-wide/summary.csv"),
    ("typical noise", "pinn/results/oi-wide-typical/summary.csv"),
];

const FIELDS: [&str; 4] = ["oi", "oi_mean_part", "pinn", "profile_of_true_wind"];
const METRICS: [&str; 8] = [
    "a_at_samples",
    "b_full_truth",
    "b_near_tracks",
    "b_far_tracks",
    "c_mean_truth",
    "calibration_grid",
    "calibration_near",
    "calibration_far",
];

/// The table, or a note naming the missing files.
pub(super) fn table(root: &Path) -> anyhow::Result<Table> {
    let mut header = vec!["states".to_string(), "case".into(), "score".into()];
    header.extend(FIELDS.iter().map(|f| field_title(f)));
    header.push("OI / profile".into());
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    for (label, file) in OI_STUDIES {
        let path = root.join(file);
        if !path.exists() {
            missing.push(file);
            continue;
        }
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {file}"))?;
        for c in parse(&text, file)? {
            let case = format!("{} box, {} UAS, {} seeds", c.box_kind, c.vehicles, c.seeds);
            for m in METRICS {
                let mut row = vec![label.to_string(), case.clone(), metric_title(m)];
                row.extend(FIELDS.iter().map(|f| c.score(f, m).map_or("-".into(), ned)));
                let ratio = match (c.score("oi", m), c.score("profile_of_true_wind", m)) {
                    (Some(o), Some(p)) if m != "c_mean_truth" => {
                        ned(std::array::from_fn(|k| o[k] / p[k]))
                    }
                    _ => "-".into(),
                };
                row.push(ratio);
                rows.push(row);
            }
        }
    }
    let text = if rows.is_empty() {
        format!(
            "No optimal-interpolation study is committed yet ({}).\n",
            missing.join(", ")
        )
    } else {
        format!(
            "Optimal interpolation (open-domain prior) against the PINN and the true-wind \
             profile, moderate regime, cross5, reporting seeds (the 840 m box: the central 210 m scored): RMSE in m/s (N / E / D), mean \
             over seeds; calibration is achieved RMSE over mean predicted standard deviation. \
             From {}.\n\n{}",
            sources(
                OI_STUDIES
                    .iter()
                    .map(|s| s.1)
                    .filter(|f| root.join(f).exists())
            ),
            markdown(&header, &rows)
        )
    };
    Ok(Table {
        name: "optimal-interpolation".into(),
        text,
    })
}
