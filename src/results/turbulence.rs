//! What the swarm measured about the turbulence against the truth's own statistics, from the
//! `turbulence.csv` that `pinn study` writes beside the interpolation studies' summaries.

use anyhow::Context;
use sim_host::formats::csv::parse_records;
use std::path::Path;

use super::oi::OI_STUDIES;
use super::{Table, markdown, ms, sources};

/// The files the table reads: each interpolation study's `turbulence.csv`, with its label.
pub fn inputs() -> Vec<(&'static str, String)> {
    OI_STUDIES
        .iter()
        .map(|(label, summary)| (*label, summary.replace("summary.csv", "turbulence.csv")))
        .collect()
}

const COLUMNS: [&str; 13] = [
    "box",
    "mission",
    "vehicles",
    "seeds",
    "quantity",
    "band_lo",
    "band_hi",
    "swarm",
    "swarm_sigma",
    "truth",
    "ratio_mean",
    "ratio_std",
    "z_rms",
];

/// One line of the file: a quantity of a band (or the length scale) in a cell.
struct Line {
    case: String,
    quantity: String,
    band: Option<[f64; 2]>,
    /// swarm, its 1-sigma, truth, ratio mean, ratio std, z RMS.
    values: [f64; 6],
}

fn parse(text: &str, file: &str) -> anyhow::Result<Vec<Line>> {
    let mut lines = Vec::new();
    parse_records(text, file, &COLUMNS, |r| -> anyhow::Result<()> {
        let vehicles: usize = r.parse(2, "a vehicle count")?;
        let seeds: usize = r.parse(3, "a seed count")?;
        let band = match (r.text(5), r.text(6)) {
            ("", "") => None,
            _ => Some([r.finite(5)?, r.finite(6)?]),
        };
        let quantity = r.text(4).to_string();
        anyhow::ensure!(
            ["sigma_u", "sigma_v", "sigma_w", "length_scale"].contains(&quantity.as_str()),
            "{file}:{}: quantity {quantity:?}, expected sigma_u, sigma_v, sigma_w or length_scale",
            r.line()
        );
        anyhow::ensure!(
            band.is_some() == (quantity != "length_scale"),
            "{file}:{}: {quantity} {} a band",
            r.line(),
            if band.is_some() { "has" } else { "lacks" }
        );
        let mut values = [0.0; 6];
        for (k, v) in values.iter_mut().enumerate() {
            *v = r.finite(7 + k)?;
        }
        lines.push(Line {
            case: format!(
                "{} box, {}, {vehicles} UAS, {seeds} seeds",
                r.text(0),
                r.text(1)
            ),
            quantity,
            band,
            values,
        });
        Ok(())
    })?;
    anyhow::ensure!(!lines.is_empty(), "{file}: no data lines");
    Ok(lines)
}

/// u / v / w of one value of a band's three lines.
fn uvw(lines: &[&Line], k: usize, f: fn(f64) -> String) -> String {
    ["sigma_u", "sigma_v", "sigma_w"]
        .iter()
        .map(|q| {
            lines
                .iter()
                .find(|l| l.quantity == *q)
                .map_or("-".into(), |l| f(l.values[k]))
        })
        .collect::<Vec<_>>()
        .join(" / ")
}

fn two(x: f64) -> String {
    format!("{x:.2}")
}

/// The table, or a note naming the missing files.
pub(super) fn table(root: &Path) -> anyhow::Result<Table> {
    let header: Vec<String> = [
        "states",
        "case",
        "band",
        "swarm (u / v / w)",
        "its 1-sigma",
        "truth",
        "swarm / truth, mean over seeds",
        "its std over seeds",
        "RMS of (swarm - truth) / 1-sigma",
    ]
    .map(String::from)
    .to_vec();
    let mut rows = Vec::new();
    let (mut found, mut missing) = (Vec::new(), Vec::new());
    for (label, file) in inputs() {
        let path = root.join(&file);
        if !path.exists() {
            missing.push(file);
            continue;
        }
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {file}"))?;
        let lines = parse(&text, &file)?;
        found.push(file);
        let mut cases: Vec<&str> = Vec::new();
        for l in &lines {
            if !cases.contains(&l.case.as_str()) {
                cases.push(&l.case);
            }
        }
        for case in cases {
            let of_case: Vec<&Line> = lines.iter().filter(|l| l.case == case).collect();
            let mut bands: Vec<[f64; 2]> = Vec::new();
            for b in of_case.iter().filter_map(|l| l.band) {
                if !bands.contains(&b) {
                    bands.push(b);
                }
            }
            for b in bands {
                let band: Vec<&Line> = of_case
                    .iter()
                    .copied()
                    .filter(|l| l.band == Some(b))
                    .collect();
                rows.push(vec![
                    label.to_string(),
                    case.to_string(),
                    format!("{:.0}-{:.0} m", b[0], b[1]),
                    uvw(&band, 0, ms),
                    uvw(&band, 1, ms),
                    uvw(&band, 2, ms),
                    uvw(&band, 3, two),
                    uvw(&band, 4, two),
                    uvw(&band, 5, two),
                ]);
            }
            if let Some(l) = of_case.iter().find(|l| l.quantity == "length_scale") {
                let v = l.values;
                rows.push(vec![
                    label.to_string(),
                    case.to_string(),
                    "L, m".into(),
                    format!("{:.0}", v[0]),
                    format!("{:.0}", v[1]),
                    format!("{:.0}", v[2]),
                    two(v[3]),
                    two(v[4]),
                    two(v[5]),
                ]);
            }
        }
    }
    let text = if rows.is_empty() {
        format!(
            "No turbulence statistics are committed yet ({}).\n",
            missing.join(", ")
        )
    } else {
        format!(
            "What the swarm measured about the turbulence against the truth's own statistics, \
             moderate regime, cross5, reporting seeds: per height band the standard deviations \
             along the mean wind (u), across it (v) and vertically (w) of the estimates about \
             the interpolation's mean part, less their noise, in m/s, with the swarm's 1-sigma, \
             beside the truth's about its mean over the scored grid and the same window; the \
             length scale L estimated by the interpolation beside the one the truth was \
             synthesised with. Swarm over truth and the standard deviation of that ratio are \
             over seeds; the last column is about 1 where the 1-sigma says how far the swarm \
             is from the truth. From {}.\n\n{}",
            sources(&found),
            markdown(&header, &rows)
        )
    };
    Ok(Table {
        name: "turbulence-statistics".into(),
        text,
    })
}

#[cfg(test)]
mod tests {
    use super::super::summary_fixture::write;
    use super::*;

    const HEAD: &str = "box,mission,vehicles,formation,regime,observations,seeds,quantity,band_lo,band_hi,swarm,swarm_sigma,truth,ratio_mean,ratio_std,z_rms\n";

    #[test]
    fn bands_and_length_scale_become_rows() {
        let dir = tempfile::tempdir().unwrap();
        let file = &inputs()[0].1;
        let mut text = HEAD.to_string();
        for (q, s) in [("sigma_u", 0.7), ("sigma_v", 0.3), ("sigma_w", 0.25)] {
            text.push_str(&format!(
                "paper,profile,5,cross5,moderate,core,5,{q},0,200,{s},0.1,0.35,1.4,0.45,2.2\n"
            ));
        }
        text.push_str(
            "paper,profile,5,cross5,moderate,core,5,length_scale,,,100.4,7.2,100,1.004,0.1,1.3\n",
        );
        write(dir.path(), file, &text);
        let t = table(dir.path()).unwrap();
        assert!(
            t.text.contains(
                "| exact states | paper box, profile, 5 UAS, 5 seeds | 0-200 m | 0.700 / 0.300 / 0.250 | 0.100 / 0.100 / 0.100 | 0.350 / 0.350 / 0.350 | 1.40 / 1.40 / 1.40 | 0.45 / 0.45 / 0.45 | 2.20 / 2.20 / 2.20 |"
            ),
            "{}",
            t.text
        );
        assert!(
            t.text
                .contains("| L, m | 100 | 7 | 100 | 1.00 | 0.10 | 1.30 |"),
            "{}",
            t.text
        );
    }

    #[test]
    fn a_length_scale_with_a_band_is_refused_by_line() {
        let text = format!(
            "{HEAD}paper,profile,5,cross5,moderate,core,5,length_scale,0,200,1,1,1,1,0,0\n"
        );
        let e = parse(&text, "t.csv").err().unwrap().to_string();
        assert!(
            e.contains("t.csv:2") && e.contains("length_scale has a band"),
            "{e}"
        );
    }
}
