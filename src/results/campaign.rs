//! The campaign question: which swarm size and mission give the optimal interpolation the
//! lowest error near the tracks and in the mean, and what a gust term in the prior recovers,
//! from `pinn study --method oi` summaries on reporting seeds (exact states).

use super::study::{Case, parse};
use super::{Table, markdown, ms, ned, sources};
use anyhow::Context;
use std::path::Path;

/// The studies the table reads: (prior, summary.csv relative to the root).
pub const CAMPAIGN_STUDIES: [(&str, &str); 2] = [
    ("default", "pinn/results/campaign/summary.csv"),
    ("with the gust", "pinn/results/campaign-gust/summary.csv"),
];

fn rms(v: [f64; 3]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / 3.0).sqrt()
}

/// The columns: (title, field, metric).
const COLUMNS: [(&str, &str, &str); 6] = [
    ("(b) near the tracks", "oi", "b_near_tracks"),
    ("(b) far from them", "oi", "b_far_tracks"),
    ("(b) grid", "oi", "b_full_truth"),
    ("(c), mean part", "oi_mean_part", "c_mean_truth"),
    ("calibration, grid", "oi", "calibration_grid"),
    ("calibration, near", "oi", "calibration_near"),
];

/// The case of `cases` with the lowest RMS over components of (`field`, `metric`).
fn lowest<'a>(cases: &[&'a (String, Case)], field: &str, metric: &str) -> Option<(&'a Case, f64)> {
    cases
        .iter()
        .filter_map(|(_, c)| c.score(field, metric).map(|s| (c, rms(s))))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// The table, or a note naming the missing files.
pub(super) fn table(root: &Path) -> anyhow::Result<Table> {
    let mut header = vec!["prior".to_string(), "mission".into(), "UAS".into()];
    header.extend(COLUMNS.iter().map(|c| c.0.to_string()));
    header.push("(b) grid / profile".into());
    let mut cases: Vec<(String, Case)> = Vec::new();
    let mut missing = Vec::new();
    for (label, file) in CAMPAIGN_STUDIES {
        let path = root.join(file);
        if !path.exists() {
            missing.push(file);
            continue;
        }
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {file}"))?;
        cases.extend(
            parse(&text, file)?
                .into_iter()
                .map(|c| (label.to_string(), c)),
        );
    }
    let rows: Vec<Vec<String>> = cases
        .iter()
        .map(|(label, c)| {
            let mut row = vec![label.clone(), c.mission.clone(), c.vehicles.to_string()];
            row.extend(
                COLUMNS
                    .iter()
                    .map(|(_, f, m)| c.score(f, m).map_or("-".into(), ned)),
            );
            row.push(
                match (
                    c.score("oi", "b_full_truth"),
                    c.score("profile_of_true_wind", "b_full_truth"),
                ) {
                    (Some(o), Some(p)) => ned(std::array::from_fn(|k| o[k] / p[k])),
                    _ => "-".into(),
                },
            );
            row
        })
        .collect();
    if rows.is_empty() {
        return Ok(Table {
            name: "campaign".into(),
            text: format!(
                "No campaign study is committed yet ({}).\n",
                missing.join(", ")
            ),
        });
    }
    let default: Vec<&(String, Case)> = cases.iter().filter(|c| c.0 == "default").collect();
    let mut answer = String::new();
    let name = |c: &Case| format!("{} UAS flying `{}`", c.vehicles, c.mission);
    if let Some((c, v)) = lowest(&default, "oi", "b_near_tracks") {
        answer.push_str(&format!(
            "Lowest (b) near the tracks (RMS over N, E, D): {} ({} m/s). ",
            name(c),
            ms(v)
        ));
    }
    if let Some((c, v)) = lowest(&default, "oi", "b_full_truth") {
        answer.push_str(&format!(
            "Lowest (b) over the grid: {} ({} m/s). ",
            name(c),
            ms(v)
        ));
    }
    if let Some((c, v)) = lowest(&default, "oi_mean_part", "c_mean_truth") {
        answer.push_str(&format!(
            "Lowest (c) of the mean part: {} ({} m/s).",
            name(c),
            ms(v)
        ));
    }
    // What the gust recovers: the mean part's (c) on U_N and U_E with it against without, per
    // mission flown both ways.
    let mut gust = Vec::new();
    for (_, g) in cases.iter().filter(|c| c.0 != "default") {
        let same = default
            .iter()
            .find(|(_, d)| d.mission == g.mission && d.vehicles == g.vehicles);
        if let (Some((_, d)), Some(with), Some(without)) = (
            same,
            g.score("oi_mean_part", "c_mean_truth"),
            same.and_then(|(_, d)| d.score("oi_mean_part", "c_mean_truth")),
        ) {
            gust.push(format!(
                "{}: {} / {} with the gust against {} / {} without",
                name(d),
                ms(with[0]),
                ms(with[1]),
                ms(without[0]),
                ms(without[1])
            ));
        }
    }
    if !gust.is_empty() {
        answer.push_str(&format!(
            "\n\nThe gust term ((c) of the mean part, N / E, m/s): {}.",
            gust.join("; ")
        ));
    }
    Ok(Table {
        name: "campaign".into(),
        text: format!(
            "The optimal interpolation by swarm size and mission, paper box, moderate regime, \
             exact states, reporting seeds: RMSE in m/s (N / E / D), mean over seeds; \
             calibration is achieved RMSE over mean predicted standard deviation; the last \
             column is (b) over the grid over the true-wind profile's. From {}.\n\n{}\n{}\n",
            sources(
                CAMPAIGN_STUDIES
                    .iter()
                    .map(|s| s.1)
                    .filter(|f| root.join(f).exists())
            ),
            markdown(&header, &rows),
            answer
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::summary_fixture::{HEAD, line, write};

    fn case(mission: &str, n: usize, near: f64, c: f64) -> String {
        [
            line(mission, n, "oi", "b_near_tracks", near),
            line(mission, n, "oi", "b_full_truth", near + 0.1),
            line(mission, n, "oi_mean_part", "c_mean_truth", c),
            line(mission, n, "profile_of_true_wind", "b_full_truth", 0.4),
        ]
        .concat()
    }

    #[test]
    fn the_answer_names_the_lowest_campaign_and_what_the_gust_recovers() {
        let dir = tempfile::tempdir().unwrap();
        let write = |file: &str, text: String| write(dir.path(), file, &text);
        let t = table(dir.path()).unwrap().text;
        assert!(t.starts_with("No campaign study"), "{t}");
        write(
            CAMPAIGN_STUDIES[0].1,
            [
                HEAD.to_string(),
                case("profile", 5, 0.25, 0.30),
                case("staggered", 9, 0.20, 0.35),
                case("updown", 5, 0.30, 0.22),
            ]
            .concat(),
        );
        write(
            CAMPAIGN_STUDIES[1].1,
            [HEAD.to_string(), case("updown", 5, 0.30, 0.18)].concat(),
        );
        let t = table(dir.path()).unwrap().text;
        assert!(
            t.contains("Lowest (b) near the tracks (RMS over N, E, D): 9 UAS flying `staggered` (0.200 m/s)"),
            "{t}"
        );
        assert!(
            t.contains("Lowest (c) of the mean part: 5 UAS flying `updown` (0.220 m/s)"),
            "{t}"
        );
        assert!(
            t.contains(
                "5 UAS flying `updown`: 0.180 / 0.180 with the gust against 0.220 / 0.220 without"
            ),
            "{t}"
        );
        assert!(
            t.contains("| with the gust | updown | 5 | 0.300 / 0.300 / 0.300 |"),
            "{t}"
        );
        assert!(t.contains("| 0.875 / 0.875 / 0.875 |"), "{t}");
    }
}
