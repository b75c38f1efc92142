//! The study's summary: every case's result.json under one or more directories (shards)
//! joined, grouped by box, mission and swarm size, as mean +- std over seeds per component,
//! beside the paper's Table 1; printed, and written as summary.csv and summary.json.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use serde::Serialize;
use sim_host::formats::reference::paper_reconstruction;
use sim_host::output::write_atomic;

use super::CaseResult;
use super::case::{BoxKind, MissionKind};
use crate::scores::{Calibration, Metrics, Scores};

/// Reads every `<dir>/<case>/result.json` of `dirs`; a case found twice (the same case name in
/// two shard directories) is an error unless both measured the same (timings aside).
pub fn collect(dirs: &[&Path]) -> anyhow::Result<Vec<CaseResult>> {
    let mut out: Vec<CaseResult> = Vec::new();
    for dir in dirs {
        let entries =
            std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
        let mut paths: Vec<_> = entries
            .filter_map(|e| e.ok())
            .map(|e| e.path().join("result.json"))
            .filter(|p| p.is_file())
            .collect();
        paths.sort();
        for p in paths {
            let text = std::fs::read_to_string(&p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            let r: CaseResult = serde_json::from_str(&text).with_context(|| {
                format!(
                    "{}: not a study result.json (expected pinn study's schema)",
                    p.display()
                )
            })?;
            match out.iter().find(|o| o.case.name() == r.case.name()) {
                Some(o) if o.same_measurement(&r) => {}
                Some(_) => anyhow::bail!(
                    "{}: case {} is also in another directory with different results",
                    p.display(),
                    r.case.name()
                ),
                None => out.push(r),
            }
        }
    }
    out.sort_by_key(|r| (cell_key(r), r.case.seed));
    Ok(out)
}

/// What groups results into one cell: box, mission, swarm size, regime and observations.
pub(super) fn cell_key(r: &CaseResult) -> (u8, u8, usize, String, String) {
    (
        r.case.box_kind as u8,
        r.case.mission as u8,
        r.case.vehicles,
        r.regime.clone(),
        observations_label(r),
    )
}

/// What a case's reconstruction conditioned on: its observation source, `+mast` where a mast
/// was conditioned on too (a calibrated mission flown with `--ignore-mast` has none).
fn observations_label(r: &CaseResult) -> String {
    match r.mast {
        Some(_) => format!("{}+mast", r.observations),
        None => r.observations.clone(),
    }
}

/// Mean and sample standard deviation over seeds of N, E, D and the RMS over components.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Means (N, E, D, RMS over components), m/s.
    pub mean: [f64; 4],
    /// Standard deviations (n - 1; 0 for one seed), m/s.
    pub std: [f64; 4],
}

impl Spread {
    fn of(v: &[[f64; 4]]) -> Self {
        let n = v.len().max(1) as f64;
        let mean: [f64; 4] = std::array::from_fn(|c| v.iter().map(|x| x[c]).sum::<f64>() / n);
        let std = std::array::from_fn(|c| {
            if v.len() < 2 {
                return 0.0;
            }
            (v.iter().map(|x| (x[c] - mean[c]).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        });
        Self { mean, std }
    }
}

/// Which cell of the study a row is: a box, mission and swarm size over its seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyCell {
    /// Truth box.
    pub box_kind: BoxKind,
    /// Mission.
    pub mission: MissionKind,
    /// Vehicles.
    pub vehicles: usize,
    /// Formation preset.
    pub formation: String,
    /// Regime.
    pub regime: String,
    /// Observation source (`+mast` where a mast was conditioned on too).
    pub observations: String,
    /// The seeds averaged.
    pub seeds: Vec<u64>,
}

impl StudyCell {
    /// The cell of `group`, results of one cell (as [`collect`] sorts them), `first` its first.
    pub(super) fn of(first: &CaseResult, group: &[CaseResult]) -> Self {
        Self {
            box_kind: first.case.box_kind,
            mission: first.case.mission,
            vehicles: first.case.vehicles,
            formation: first.case.formation.clone(),
            regime: first.regime.clone(),
            observations: observations_label(first),
            seeds: group.iter().map(|r| r.case.seed).collect(),
        }
    }

    /// The CSV columns `box,mission,vehicles,formation,regime,observations,seeds` (the count).
    pub(super) fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{}",
            self.box_kind.name(),
            self.mission.name(),
            self.vehicles,
            self.formation,
            self.regime,
            self.observations,
            self.seeds.len()
        )
    }
}

/// One cell of the study: a box, mission and swarm size over its seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SummaryRow {
    /// The cell.
    #[serde(flatten)]
    pub cell: StudyCell,
    /// Mean repeat period of the box (length over advection speed), s.
    pub repeat_period_s: f64,
    /// Paper Table 1 (N, E, D, overall), m/s, where it has this size; compares to (c).
    pub paper: Option<[f64; 4]>,
    /// (field, metric, spread): fields `oi`, `oi_mean_part`, `pinn`, `profile_of_estimates`,
    /// `profile_of_true_wind`, `plane_mean_of_truth`, `mean_fit_of_estimates`; metrics
    /// `a_at_samples`, `b_full_truth`, `b_near_tracks`, `b_far_tracks`, `c_mean_truth` and the
    /// interpolation's `calibration_grid`, `calibration_near`, `calibration_far` (achieved over
    /// predicted; the fourth value their mean); each where every seed has it.
    pub scores: Vec<(String, String, Spread)>,
}

/// The fields and metrics of a result, in print order; the references where the result
/// has them.
fn fields(r: &CaseResult) -> Vec<(&'static str, &Metrics, Option<&Calibration>)> {
    let mut f = Vec::new();
    if let Some(oi) = &r.oi {
        f.push(("oi", &oi.metrics, Some(&oi.calibration)));
        f.push(("oi_mean_part", &oi.mean_part, None));
    }
    if let Some(p) = &r.pinn {
        f.push(("pinn", p, None));
    }
    f.push(("profile_of_estimates", &r.profile_of_estimates, None));
    f.push(("profile_of_true_wind", &r.profile_of_true_wind, None));
    if let Some(m) = &r.plane_mean_of_truth {
        f.push(("plane_mean_of_truth", m, None));
    }
    if let Some(m) = &r.mean_fit_of_estimates {
        f.push(("mean_fit_of_estimates", m, None));
    }
    f
}

/// One score of a field (N, E, D, RMS over components; for a calibration, the ratios and
/// their mean), where the result has it.
type ScoreOf = fn(&Metrics, Option<&Calibration>) -> Option<[f64; 4]>;

fn four(s: &Scores) -> [f64; 4] {
    [s.rmse.n, s.rmse.e, s.rmse.d, s.rms_over_components]
}

fn ratios(r: [f64; 3]) -> [f64; 4] {
    [r[0], r[1], r[2], (r[0] + r[1] + r[2]) / 3.0]
}

const METRICS: [(&str, ScoreOf); 8] = [
    ("a_at_samples", |m, _| Some(four(&m.a_at_samples))),
    ("b_full_truth", |m, _| Some(four(&m.b_full_truth))),
    ("b_near_tracks", |m, _| m.b_near_tracks.as_ref().map(four)),
    ("b_far_tracks", |m, _| m.b_far_tracks.as_ref().map(four)),
    ("c_mean_truth", |m, _| Some(four(&m.c_mean_truth))),
    ("calibration_grid", |_, c| c.map(|c| ratios(c.grid))),
    ("calibration_near", |_, c| c.map(|c| ratios(c.near_tracks))),
    ("calibration_far", |_, c| c.map(|c| ratios(c.far_tracks))),
];

/// Groups sorted results (as [`collect`] returns them) into summary rows.
pub fn summarize(results: &[CaseResult]) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for group in results.chunk_by(|a, b| cell_key(a) == cell_key(b)) {
        let Some(first) = group.first() else { continue };
        let n = group.len() as f64;
        let mut scores = Vec::new();
        // A field's metric enters a cell only when every seed has it.
        for (field, _, _) in fields(first) {
            for (metric, get) in METRICS {
                let s: Option<Vec<[f64; 4]>> = group
                    .iter()
                    .map(|r| {
                        fields(r)
                            .into_iter()
                            .find(|f| f.0 == field)
                            .and_then(|f| get(f.1, f.2))
                    })
                    .collect();
                if let Some(s) = s {
                    scores.push((field.to_string(), metric.to_string(), Spread::of(&s)));
                }
            }
        }
        rows.push(SummaryRow {
            cell: StudyCell::of(first, group),
            repeat_period_s: group.iter().map(|r| r.repeat_period_s).sum::<f64>() / n,
            paper: paper_reconstruction(first.case.vehicles)
                .filter(|_| first.regime == "moderate")
                .map(|p| [p.rmse.n, p.rmse.e, p.rmse.d, p.rmse_overall]),
            scores,
        });
    }
    rows
}

/// The table as text: per cell, the paper's row, then every field and metric as mean +- std.
pub fn table(rows: &[SummaryRow]) -> String {
    let mut s = String::new();
    let pm = |sp: &Spread, c: usize| format!("{:.3}+-{:.3}", sp.mean[c], sp.std[c]);
    for r in rows {
        let c = &r.cell;
        let _ = writeln!(
            s,
            "{} box (repeat period {:.0} s), {} mission, {} UAS ({}), {}, observations {}, seeds {:?}",
            c.box_kind.name(),
            r.repeat_period_s,
            c.mission.name(),
            c.vehicles,
            c.formation,
            c.regime,
            c.observations,
            c.seeds
        );
        let _ = writeln!(
            s,
            "  RMSE m/s                                   N             E             D         RMS(comp)"
        );
        if let Some(p) = r.paper {
            let _ = writeln!(
                s,
                "  paper Table 1 (compare to (c))       {:>13.3} {:>13.3} {:>13.3} {:>13.3} (overall)",
                p[0], p[1], p[2], p[3]
            );
        }
        for (field, metric, sp) in &r.scores {
            let _ = writeln!(
                s,
                "  {:<21} {:<14} {:>13} {:>13} {:>13} {:>13}",
                field,
                metric,
                pm(sp, 0),
                pm(sp, 1),
                pm(sp, 2),
                pm(sp, 3)
            );
        }
    }
    s
}

/// The rows as CSV: one line per cell, field and metric.
pub fn csv(rows: &[SummaryRow]) -> String {
    let mut s = String::from(
        "box,mission,vehicles,formation,regime,observations,seeds,repeat_period_s,field,metric,\
         mean_n,std_n,mean_e,std_e,mean_d,std_d,mean_rms,std_rms,paper_n,paper_e,paper_d,paper_overall\n",
    );
    for r in rows {
        let paper = r.paper.map_or(",,,".to_string(), |p| {
            format!("{},{},{},{}", p[0], p[1], p[2], p[3])
        });
        let cell = r.cell.csv();
        for (field, metric, sp) in &r.scores {
            let _ = writeln!(
                s,
                "{cell},{:.3},{field},{metric},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{paper}",
                r.repeat_period_s,
                sp.mean[0],
                sp.std[0],
                sp.mean[1],
                sp.std[1],
                sp.mean[2],
                sp.std[2],
                sp.mean[3],
                sp.std[3],
            );
        }
    }
    s
}

/// Joins `dirs`, writes `out/summary.csv` and `out/summary.json` (and `out/turbulence.csv`
/// where a cell ran the interpolation), and returns the table.
pub fn write_summary(dirs: &[&Path], out: &Path) -> anyhow::Result<String> {
    let results = collect(dirs)?;
    anyhow::ensure!(
        !results.is_empty(),
        "no <case>/result.json under {}",
        dirs.iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let rows = summarize(&results);
    let turbulence = super::turbulence::summarize(&results)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut files = vec![
        ("summary.csv", csv(&rows).into_bytes()),
        ("summary.json", serde_json::to_vec_pretty(&rows)?),
    ];
    if !turbulence.is_empty() {
        files.push((
            "turbulence.csv",
            super::turbulence::csv(&turbulence).into_bytes(),
        ));
    }
    for (name, bytes) in files {
        let p = out.join(name);
        write_atomic(&p, &bytes).with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok(table(&rows))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_host::atmosphere::WindNed;

    #[test]
    fn spread_is_mean_and_sample_std() {
        let s = |v: f64| Scores {
            rmse: WindNed::new(v, 2.0 * v, 0.0),
            rms_over_components: v,
            samples: 1,
        };
        let sp = Spread::of(&[four(&s(1.0)), four(&s(3.0))]);
        assert_eq!(sp.mean, [2.0, 4.0, 0.0, 2.0]);
        assert!((sp.std[0] - 2f64.sqrt()).abs() < 1e-12);
        assert!((sp.std[1] - 2.0 * 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(Spread::of(&[four(&s(1.0))]).std, [0.0; 4]);
    }
}
