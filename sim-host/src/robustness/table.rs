//! The robustness study's result files: one CSV row per seed, cell, noise, estimator and
//! model, and the markdown tables made from them (means over seeds).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write;

/// One replay's score.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResultRow {
    pub seed: u64,
    pub cell: String,
    /// `none` (exact states) or `typical`.
    pub noise: String,
    pub estimator: String,
    /// `true`, `paper` or `identified`.
    pub model: String,
    /// RMSE against the labels (N, E, D), m/s.
    pub rmse: [f64; 3],
}

impl ResultRow {
    /// The horizontal RMSE, sqrt((N^2 + E^2) / 2) (`horizontal`), or the vertical one, m/s.
    pub fn error(&self, horizontal: bool) -> f64 {
        match horizontal {
            true => ((self.rmse[0].powi(2) + self.rmse[1].powi(2)) / 2.0).sqrt(),
            false => self.rmse[2],
        }
    }
}

const HEADER: &str = "seed,cell,noise,estimator,model,rmse_n,rmse_e,rmse_d";

/// The rows as CSV (header first).
pub fn write_csv(rows: &[ResultRow]) -> String {
    let mut s = format!("{HEADER}\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.6},{:.6},{:.6}",
            r.seed, r.cell, r.noise, r.estimator, r.model, r.rmse[0], r.rmse[1], r.rmse[2]
        );
    }
    s
}

/// Reads what [`write_csv`] wrote; `source` names the file in errors.
pub fn read_csv(text: &str, source: &str) -> Result<Vec<ResultRow>, String> {
    let mut lines = text.lines();
    if lines.next() != Some(HEADER) {
        return Err(format!("{source}: expected the header `{HEADER}`"));
    }
    lines
        .enumerate()
        .map(|(i, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let bad = || {
                format!(
                    "{source} line {}: expected 8 fields as in `{HEADER}`, got `{line}`",
                    i + 2
                )
            };
            if f.len() != 8 {
                return Err(bad());
            }
            let num = |k: usize| f[k].parse::<f64>().map_err(|_| bad());
            Ok(ResultRow {
                seed: f[0].parse().map_err(|_| bad())?,
                cell: f[1].into(),
                noise: f[2].into(),
                estimator: f[3].into(),
                model: f[4].into(),
                rmse: [num(5)?, num(6)?, num(7)?],
            })
        })
        .collect()
}

/// The columns, in order: (noise, estimator).
const COLUMNS: [(&str, &str); 5] = [
    ("none", "physics"),
    ("none", "default.bin"),
    ("typical", "physics"),
    ("typical", "physics smoothed"),
    ("typical", "typical.bin"),
];

/// [`COLUMNS`], then any other network the rows score (`sim-host robustness --extra-weights`),
/// after the shipped one of its noise mode.
fn columns(rows: &[ResultRow]) -> Vec<(&str, &str)> {
    let mut cols: Vec<(&str, &str)> = COLUMNS.to_vec();
    for r in rows {
        let key = (r.noise.as_str(), r.estimator.as_str());
        if !cols.contains(&key) {
            let after = cols
                .iter()
                .rposition(|(n, _)| *n == key.0)
                .map_or(cols.len(), |i| i + 1);
            cols.insert(after, key);
        }
    }
    cols
}

/// Mean over seeds of the horizontal (`horizontal`) or vertical RMSE, by (cell, noise,
/// estimator, model).
fn means(rows: &[ResultRow], horizontal: bool) -> BTreeMap<(String, String, String, String), f64> {
    let mut sums: BTreeMap<_, (f64, usize)> = BTreeMap::new();
    for r in rows {
        let v = r.error(horizontal);
        let e = sums
            .entry((
                r.cell.clone(),
                r.noise.clone(),
                r.estimator.clone(),
                r.model.clone(),
            ))
            .or_insert((0.0, 0));
        e.0 += v;
        e.1 += 1;
    }
    sums.into_iter()
        .map(|(k, (s, n))| (k, s / n as f64))
        .collect()
}

/// The two tables (horizontal, vertical): per cell, per estimator `true / paper /
/// identified`, and the largest identified-over-true ratio of the row. `cells` gives the
/// row order.
pub fn summary_markdown(rows: &[ResultRow], cells: &[&str]) -> String {
    let seeds: std::collections::BTreeSet<u64> = rows.iter().map(|r| r.seed).collect();
    let mut s = String::new();
    for (horizontal, what) in [
        (true, "horizontal, sqrt((N^2 + E^2) / 2)"),
        (false, "vertical (D)"),
    ] {
        let m = means(rows, horizontal);
        let _ = writeln!(
            s,
            "RMSE in m/s against the labels, {what}, mean over {} seeds; each cell `true / paper / identified` airframe.\n",
            seeds.len()
        );
        let mut head = "| vehicle flown |".to_string();
        let mut rule = "|---|".to_string();
        for (noise, est) in columns(rows) {
            let states = if noise == "none" {
                "exact"
            } else {
                "typical noise"
            };
            let _ = write!(head, " {est}, {states} |");
            rule.push_str("---|");
        }
        let _ = writeln!(s, "{head} worst identified / true |\n{rule}---|");
        for cell in cells {
            let mut line = format!("| {cell} |");
            let mut worst = f64::NAN;
            for (noise, est) in columns(rows) {
                let get = |model: &str| {
                    m.get(&(
                        cell.to_string(),
                        noise.to_string(),
                        est.to_string(),
                        model.to_string(),
                    ))
                    .copied()
                    .unwrap_or(f64::NAN)
                };
                let (t, p, i) = (get("true"), get("paper"), get("identified"));
                worst = worst.max(i / t);
                let _ = write!(line, " {t:.3} / {p:.3} / {i:.3} |");
            }
            let _ = writeln!(s, "{line} {worst:.3} |");
        }
        s.push('\n');
    }
    s
}
