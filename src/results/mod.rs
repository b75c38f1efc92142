//! `windswarm results`: the result tables of the READMEs, generated from the committed result
//! files.
//!
//! [`generate`] reads the files named in [`ESTIMATOR_REPORTS`], [`network_every::inputs`] and
//! [`STUDY_DIR`] and returns one markdown table per [`Table`]; [`write`](fn@write) puts each into
//! `docs/results/<name>.md` and into every README (and [`DOCS`]) block `<!-- results:<name> -->` ...
//! `<!-- /results -->`; [`check`] compares both with what [`generate`] gives and lists every
//! difference. A number that changes is committed with the change that changed it: CI runs the
//! check.

mod blocks;
mod campaign;
mod estimation;
pub mod network_every;
mod oi;
mod pinn_weight;
mod study;
mod turbulence;

use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::Context;

/// One shipped blob's evaluation report (as `trainer eval` writes it).
#[derive(Clone, Copy, Debug)]
pub struct EstimatorReport {
    /// The blob that was scored, relative to the repository root.
    pub blob: &'static str,
    /// The sensor noise it was scored on, as the tables print it.
    pub states: &'static str,
    /// Stem of its table in `docs/results/`.
    pub table: &'static str,
    /// Its `metrics.csv` (`regime,estimator,component,rmse,rel_err`, against the labels).
    pub metrics: &'static str,
}

/// The estimator reports the tables are made from, relative to the repository root.
pub const ESTIMATOR_REPORTS: [EstimatorReport; 2] = [
    EstimatorReport {
        blob: "weights/default.bin",
        states: "exact states",
        table: "estimation-exact",
        metrics: "weights/reports/exact/metrics.csv",
    },
    EstimatorReport {
        blob: "weights/typical.bin",
        states: "typical noise",
        table: "estimation-typical",
        metrics: "weights/reports/typical/metrics.csv",
    },
];

/// The PINN study the reconstruction tables are made from (`pinn study --out`), relative to
/// the repository root; its `summary.csv` is read. Absent, those tables say so.
pub const STUDY_DIR: &str = "pinn/results/report";

/// Where the tables are written, relative to the repository root.
pub const RESULTS_DIR: &str = "docs/results";

/// The READMEs whose `<!-- results:NAME -->` blocks are kept equal to the tables.
pub const READMES: [&str; 5] = [
    "README.md",
    "estimator-core/README.md",
    "pinn/README.md",
    "trainer/README.md",
    "weights/README.md",
];

/// Reference documents with such blocks too (longer than a README may be).
pub const DOCS: [&str; 1] = ["pinn/docs/defaults.md"];

/// Every file whose blocks are kept: the READMEs, then [`DOCS`].
fn documents() -> impl Iterator<Item = &'static str> {
    READMES.into_iter().chain(DOCS)
}

/// One generated table: `docs/results/<name>.md` holds `text`.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// File stem, and the NAME of README blocks showing it.
    pub name: String,
    /// The markdown, ending in a newline.
    pub text: String,
}

/// Every table, in a fixed order, from the result files under `root`.
pub fn generate(root: &Path) -> anyhow::Result<Vec<Table>> {
    let mut reports = Vec::with_capacity(ESTIMATOR_REPORTS.len());
    for r in ESTIMATOR_REPORTS {
        let path = root.join(r.metrics);
        let text =
            std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", r.metrics))?;
        reports.push((r, estimation::parse(&text, r.metrics)?));
    }
    let mut tables = vec![estimation::headline(&reports)];
    tables.extend(reports.iter().map(|(r, m)| estimation::per_blob(r, m)));
    let own: Vec<_> = reports.iter().map(|(_, m)| *m).collect();
    tables.push(network_every::table(root, &own)?);
    tables.push(oi::table(root)?);
    tables.push(turbulence::table(root)?);
    tables.push(campaign::table(root)?);
    tables.push(pinn_weight::table(root)?);
    let summary = format!("{STUDY_DIR}/summary.csv");
    let path = root.join(&summary);
    if path.exists() {
        let text =
            std::fs::read_to_string(&path).with_context(|| format!("cannot read {summary}"))?;
        let rows = study::parse(&text, &summary)?;
        tables.push(study::headline(&rows, &summary));
        tables.push(study::full(&rows, &summary));
    } else {
        tables.extend(study::missing(&summary));
    }
    Ok(tables)
}

/// The files [`generate`] and [`check`] read under `root` (those that exist), relative to it.
pub fn inputs(root: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = ESTIMATOR_REPORTS
        .iter()
        .map(|r| PathBuf::from(r.metrics))
        .chain(network_every::inputs().into_iter().map(PathBuf::from))
        .chain([PathBuf::from(STUDY_DIR).join("summary.csv")])
        .chain(oi::OI_STUDIES.iter().map(|s| PathBuf::from(s.1)))
        .chain(turbulence::inputs().into_iter().map(|s| PathBuf::from(s.1)))
        .chain(
            campaign::CAMPAIGN_STUDIES
                .iter()
                .map(|s| PathBuf::from(s.1)),
        )
        .chain(
            pinn_weight::PINN_WEIGHT_STUDIES
                .iter()
                .map(|s| PathBuf::from(s.2)),
        )
        .chain(documents().map(PathBuf::from))
        .collect();
    if let Ok(dir) = std::fs::read_dir(root.join(RESULTS_DIR)) {
        files.extend(
            dir.flatten()
                .map(|e| Path::new(RESULTS_DIR).join(e.file_name())),
        );
    }
    files.retain(|f| root.join(f).is_file());
    files.sort();
    files
}

/// Writes every table to `docs/results/` and into every README block that names it, each file
/// under a temporary name renamed into place; returns the files written, relative to `root`.
pub fn write(root: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let tables = generate(root)?;
    let dir = root.join(RESULTS_DIR);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {RESULTS_DIR}"))?;
    let mut written = Vec::new();
    for t in &tables {
        let rel = Path::new(RESULTS_DIR).join(format!("{}.md", t.name));
        sim_host::output::write_atomic(&root.join(&rel), t.text.as_bytes())
            .with_context(|| format!("cannot write {}", rel.display()))?;
        written.push(rel);
    }
    for readme in documents() {
        let path = root.join(readme);
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let new = blocks::fill(&text, readme, &tables)?;
        if new != text {
            sim_host::output::write_atomic(&path, new.as_bytes())
                .with_context(|| format!("cannot write {readme}"))?;
            written.push(PathBuf::from(readme));
        }
    }
    Ok(written)
}

/// A place where the committed text is not what [`generate`] gives.
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    /// The file, relative to the repository root.
    pub file: PathBuf,
    /// The table's name.
    pub table: String,
    /// What differs.
    pub detail: String,
}

impl fmt::Display for Difference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: table `{}`: {}",
            self.file.display(),
            self.table,
            self.detail
        )
    }
}

/// Regenerates every table in memory and compares it with `docs/results/` and with every
/// README block; returns the differences (none: the committed tables are current).
pub fn check(root: &Path) -> anyhow::Result<Vec<Difference>> {
    let tables = generate(root)?;
    let mut out = Vec::new();
    for t in &tables {
        let rel = Path::new(RESULTS_DIR).join(format!("{}.md", t.name));
        match std::fs::read_to_string(root.join(&rel)) {
            Ok(found) => {
                if let Some(detail) = first_difference(&t.text, &found) {
                    out.push(Difference {
                        file: rel,
                        table: t.name.clone(),
                        detail,
                    });
                }
            }
            Err(_) => out.push(Difference {
                file: rel,
                table: t.name.clone(),
                detail: "missing: run `windswarm results`".into(),
            }),
        }
    }
    if let Ok(dir) = std::fs::read_dir(root.join(RESULTS_DIR)) {
        for entry in dir.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let stem = name.strip_suffix(".md").unwrap_or(&name);
            if !tables.iter().any(|t| t.name == stem) {
                out.push(Difference {
                    file: Path::new(RESULTS_DIR).join(&name),
                    table: stem.to_string(),
                    detail: "not a table `windswarm results` makes: remove it".into(),
                });
            }
        }
    }
    for readme in documents() {
        let Ok(text) = std::fs::read_to_string(root.join(readme)) else {
            continue;
        };
        out.extend(blocks::compare(&text, readme, &tables));
    }
    Ok(out)
}

/// The first line where `found` differs from `expected`, said as both lines.
fn first_difference(expected: &str, found: &str) -> Option<String> {
    if expected == found {
        return None;
    }
    let (mut e, mut f) = (expected.lines(), found.lines());
    let mut line = 1;
    loop {
        match (e.next(), f.next()) {
            (Some(a), Some(b)) if a == b => line += 1,
            (None, None) => return Some("differs in line endings".into()),
            (a, b) => {
                return Some(format!(
                    "line {line} of the table is `{}`, the result files give `{}`",
                    b.unwrap_or("(end)"),
                    a.unwrap_or("(end)")
                ));
            }
        }
    }
}

/// A markdown table: a header row, the separator, then the rows.
fn markdown(header: &[String], rows: &[Vec<String>]) -> String {
    let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
    let mut s = line(header);
    s.push_str(&format!("|{}\n", "---|".repeat(header.len())));
    for r in rows {
        s.push_str(&line(r));
    }
    s
}

/// Metres per second to 3 decimals.
fn ms(x: f64) -> String {
    format!("{x:.3}")
}

/// The files a table was made from, as its caption names them: `a` and `b`.
fn sources<S: AsRef<str>>(files: impl IntoIterator<Item = S>) -> String {
    files
        .into_iter()
        .map(|f| format!("`{}`", f.as_ref()))
        .collect::<Vec<_>>()
        .join(" and ")
}

/// N / E / D to 3 decimals.
fn ned(v: [f64; 3]) -> String {
    format!("{} / {} / {}", ms(v[0]), ms(v[1]), ms(v[2]))
}

/// Summary files for the tables' unit tests.
#[cfg(test)]
mod summary_fixture {
    use std::path::Path;

    /// The header of `pinn study`'s `summary.csv`.
    pub(super) const HEAD: &str = "box,mission,vehicles,formation,regime,observations,seeds,repeat_period_s,field,metric,mean_n,std_n,mean_e,std_e,mean_d,std_d,mean_rms,std_rms,paper_n,paper_e,paper_d,paper_overall\n";

    /// One line of a paper-box, moderate, 5-seed case of `vehicles` UAS flying `mission`: every
    /// component's mean `v`.
    pub(super) fn line(
        mission: &str,
        vehicles: usize,
        field: &str,
        metric: &str,
        v: f64,
    ) -> String {
        format!(
            "paper,{mission},{vehicles},f{vehicles},moderate,core,5,26.0,{field},{metric},{v},0.01,{v},0.01,{v},0.01,{v},0.01,,,,\n"
        )
    }

    /// Writes `text` to `file` under `root`, making its folders.
    pub(super) fn write(root: &Path, file: &str, text: &str) {
        let p = root.join(file);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
}
