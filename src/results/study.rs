//! The reconstruction tables, from `pinn study`'s `summary.csv` (one line per case, field and
//! metric: mean and standard deviation over the case's seeds).

use sim_host::formats::csv::parse_records;

use super::{STUDY_DIR, Table, markdown, ms, ned};

/// One case of the study: a box, a mission and a formation, flown on `seeds` seeds.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Case {
    pub(super) box_kind: String,
    pub(super) mission: String,
    pub(super) vehicles: usize,
    pub(super) formation: String,
    pub(super) seeds: usize,
    /// How long the turbulence takes to repeat in the periodic box, s.
    repeat_period_s: f64,
    /// The paper's Table 1 cell for this swarm size, N / E / D, if it has one.
    paper: Option<[f64; 3]>,
    /// (field, metric, mean N/E/D, std N/E/D), in file order.
    pub(super) scores: Vec<(String, String, [f64; 3], [f64; 3])>,
}

impl Case {
    /// The mean N / E / D of (`field`, `metric`), if the case has it.
    pub(super) fn score(&self, field: &str, metric: &str) -> Option<[f64; 3]> {
        self.scores
            .iter()
            .find(|s| s.0 == field && s.1 == metric)
            .map(|s| s.2)
    }
}

const COLUMNS: [&str; 17] = [
    "box",
    "mission",
    "vehicles",
    "formation",
    "seeds",
    "field",
    "metric",
    "mean_n",
    "std_n",
    "mean_e",
    "std_e",
    "mean_d",
    "std_d",
    "paper_n",
    "paper_e",
    "paper_d",
    "repeat_period_s",
];

/// Reads `text` (the file `file`) into cases, in file order.
pub(super) fn parse(text: &str, file: &str) -> anyhow::Result<Vec<Case>> {
    let mut cases: Vec<Case> = Vec::new();
    parse_records(text, file, &COLUMNS, |r| -> anyhow::Result<()> {
        let vehicles: usize = r.parse(2, "a vehicle count")?;
        let seeds: usize = r.parse(4, "a seed count")?;
        let repeat_period_s = r.finite(16)?;
        let v = |k: usize| r.finite(k);
        let mean = [v(7)?, v(9)?, v(11)?];
        let std = [v(8)?, v(10)?, v(12)?];
        let paper = if (13..16).all(|k| r.text(k).is_empty()) {
            None
        } else {
            Some([v(13)?, v(14)?, v(15)?])
        };
        let key = (r.text(0), r.text(1), vehicles, r.text(3));
        let at = cases.iter().position(|c| {
            (
                c.box_kind.as_str(),
                c.mission.as_str(),
                c.vehicles,
                c.formation.as_str(),
            ) == key
        });
        let case = match at {
            Some(i) => &mut cases[i],
            None => {
                cases.push(Case {
                    box_kind: key.0.to_string(),
                    mission: key.1.to_string(),
                    vehicles,
                    formation: key.3.to_string(),
                    seeds,
                    repeat_period_s,
                    paper,
                    scores: Vec::new(),
                });
                cases.last_mut().expect("just pushed")
            }
        };
        anyhow::ensure!(
            case.seeds == seeds && case.paper == paper && case.repeat_period_s == repeat_period_s,
            "{file}:{}: seeds, repeat_period_s or paper_* differ from the case's first line",
            r.line()
        );
        let (field, metric) = (r.text(5).to_string(), r.text(6).to_string());
        anyhow::ensure!(
            !case.scores.iter().any(|s| s.0 == field && s.1 == metric),
            "{file}:{}: field {field}, metric {metric} appears twice for this case",
            r.line()
        );
        case.scores.push((field, metric, mean, std));
        Ok(())
    })?;
    anyhow::ensure!(!cases.is_empty(), "{file}: no data lines");
    Ok(cases)
}

/// The column title of a field of `summary.csv`.
pub(super) fn field_title(field: &str) -> String {
    match field {
        "pinn" => "PINN".into(),
        "oi" => "optimal interpolation".into(),
        "oi_mean_part" => "OI mean part".into(),
        "profile_of_estimates" => "profile of estimates".into(),
        "profile_of_true_wind" => "profile of true wind".into(),
        "plane_mean_of_truth" => "plane mean of truth (reference)".into(),
        "mean_fit_of_estimates" => "mean-branch fit".into(),
        other => other.replace('_', " "),
    }
}

/// The row title of a metric of `summary.csv`.
pub(super) fn metric_title(metric: &str) -> String {
    match metric {
        "a_at_samples" => "(a) at UAS samples".into(),
        "b_full_truth" => "(b) vs full truth".into(),
        "c_mean_truth" => "(c) vs mean truth".into(),
        "b_near_tracks" => "(b) near the tracks".into(),
        "b_far_tracks" => "(b) far from the tracks".into(),
        "calibration_grid" => "calibration, grid".into(),
        "calibration_near" => "calibration, near".into(),
        "calibration_far" => "calibration, far".into(),
        other => other.replace('_', " "),
    }
}

fn case_title(c: &Case) -> String {
    let b = match c.box_kind.as_str() {
        "paper" => "paper box",
        "wide" => "840 m box",
        other => other,
    };
    format!("{b}, {}, {} UAS ({})", c.mission, c.vehicles, c.formation)
}

/// The fields of all cases, in order of first appearance.
fn fields(cases: &[Case]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in cases.iter().flat_map(|c| &c.scores) {
        if !out.contains(&s.0) {
            out.push(s.0.clone());
        }
    }
    out
}

fn paper_cell(c: &Case) -> String {
    c.paper.map_or("-".into(), ned)
}

/// (c) of every case, means over seeds, beside the paper's Table 1.
pub(super) fn headline(cases: &[Case], file: &str) -> Table {
    let fields = fields(cases);
    let mut header = vec!["case".to_string(), "seeds".into(), "repeats after".into()];
    header.extend(fields.iter().map(|f| field_title(f)));
    header.push("paper Table 1".into());
    let rows: Vec<Vec<String>> = cases
        .iter()
        .map(|c| {
            let mut row = vec![
                case_title(c),
                c.seeds.to_string(),
                format!("{:.0} s", c.repeat_period_s),
            ];
            row.extend(fields.iter().map(|f| {
                c.scores
                    .iter()
                    .find(|s| &s.0 == f && s.1 == "c_mean_truth")
                    .map_or("-".into(), |s| ned(s.2))
            }));
            row.push(paper_cell(c));
            row
        })
        .collect();
    Table {
        name: "reconstruction".into(),
        text: format!(
            "Reconstruction, moderate regime: RMSE in m/s (N / E / D) of (c), against the mean \
             (turbulence-free) truth, mean over seeds; the box is periodic, and its turbulence \
             repeats after the time shown. From `{file}`; (a), (b) and the spread \
             over seeds are in `docs/results/reconstruction-study.md`.\n\n{}",
            markdown(&header, &rows)
        ),
    }
}

/// Every case, metric and field, mean ± standard deviation over seeds, the paper beside (c).
pub(super) fn full(cases: &[Case], file: &str) -> Table {
    let fields = fields(cases);
    let mut header = vec!["case".to_string(), "seeds".into(), "score".into()];
    header.extend(fields.iter().map(|f| field_title(f)));
    header.push("paper Table 1".into());
    let mut rows = Vec::new();
    for c in cases {
        let mut metrics: Vec<&str> = Vec::new();
        for s in &c.scores {
            if !metrics.contains(&s.1.as_str()) {
                metrics.push(&s.1);
            }
        }
        for m in metrics {
            let mut row = vec![case_title(c), c.seeds.to_string(), metric_title(m)];
            row.extend(fields.iter().map(|f| {
                c.scores
                    .iter()
                    .find(|s| &s.0 == f && s.1 == m)
                    .map_or("-".into(), |s| {
                        let pm = |k: usize| format!("{} ± {}", ms(s.2[k]), ms(s.3[k]));
                        format!("{} / {} / {}", pm(0), pm(1), pm(2))
                    })
            }));
            row.push(if m == "c_mean_truth" {
                paper_cell(c)
            } else {
                String::new()
            });
            rows.push(row);
        }
    }
    Table {
        name: "reconstruction-study".into(),
        text: format!(
            "Reconstruction study, moderate regime: RMSE in m/s (N / E / D), mean ± standard \
             deviation over seeds. (a) at the UAS samples, (b) against the full truth, (c) \
             against the mean (turbulence-free) truth; the paper's Table 1 does not say which \
             it reports and is shown beside (c). From `{file}`.\n\n{}",
            markdown(&header, &rows)
        ),
    }
}

/// The reconstruction tables' stand-ins while the study is not in the tree.
pub(super) fn missing(file: &str) -> Vec<Table> {
    let note = format!(
        "No reconstruction study on reporting seeds is committed yet: `{file}` is not in the \
         tree. Run the study with `pinn study ... --out {STUDY_DIR}` on the reporting seeds and \
         then `windswarm results`.\n"
    );
    ["reconstruction", "reconstruction-study"]
        .into_iter()
        .map(|name| Table {
            name: name.into(),
            text: note.clone(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const SUMMARY: &str = "\
box,mission,vehicles,formation,regime,observations,seeds,repeat_period_s,field,metric,mean_n,std_n,mean_e,std_e,mean_d,std_d,mean_rms,std_rms,paper_n,paper_e,paper_d,paper_overall
paper,profile,5,cross5,moderate,core,3,26.0,pinn,c_mean_truth,0.2034,0.01,0.2345,0.02,0.0231,0.003,0.1,0.1,0.114,0.092,0.064,0.118
paper,profile,5,cross5,moderate,core,3,26.0,pinn,b_full_truth,0.3,0.01,0.3,0.02,0.3,0.003,0.3,0.1,0.114,0.092,0.064,0.118
paper,profile,16,grid4x4,moderate,core,3,26.0,profile_of_true_wind,c_mean_truth,0.29,0.01,0.31,0.02,0.09,0.003,0.2,0.1,,,,
";

    #[test]
    fn tables_hold_the_summary_numbers() {
        let cases = parse(SUMMARY, "s.csv").unwrap();
        assert_eq!(cases.len(), 2);
        let h = headline(&cases, "s.csv").text;
        assert!(h.contains("| paper box, profile, 5 UAS (cross5) | 3 | 26 s | 0.203 / 0.234 / 0.023 | - | 0.114 / 0.092 / 0.064 |"), "{h}");
        assert!(
            h.contains("16 UAS (grid4x4) | 3 | 26 s | - | 0.290 / 0.310 / 0.090 | - |"),
            "{h}"
        );
        let f = full(&cases, "s.csv").text;
        assert!(
            f.contains(
                "(b) vs full truth | 0.300 ± 0.010 / 0.300 ± 0.020 / 0.300 ± 0.003 | - |  |"
            ),
            "{f}"
        );
    }

    #[test]
    fn a_bad_field_names_file_line_and_column() {
        let bad = SUMMARY.replace("0.2345", "x");
        let e = parse(&bad, "s.csv").unwrap_err().to_string();
        assert!(e.contains("s.csv:2") && e.contains("mean_e"), "{e}");
    }
}
