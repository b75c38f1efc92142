//! `estimates.csv`, the replay output of DESIGN.md: one row per input row,
//! `t,uas,est_n,est_e,est_d,status,phys_n,phys_e,phys_d,sigma_n,sigma_e,sigma_d`.
//!
//! Row j is about sample j ([`crate::eval::align`]): `est` is the estimate for it (m/s, NED;
//! the core's answer after the frame before), `status` that estimate's [`Status`] bits, `phys`
//! the drag-inversion (physics) estimate of frame j and `sigma` the 1-sigma uncertainty of
//! `phys` per component from the linearised inversion (m/s); NaN where not known. The truth
//! and the labels an estimate is scored against are not repeated here: they are in the flight
//! log the replay read ([`crate::eval::replay`] recomputes them), so a file of real-flight
//! estimates has the same shape as a simulated one.

use crate::formats::csv::{CsvError, CsvRow, RowWriter, parse_records, read_text};
use crate::output::AtomicFile;
use estimator_core::{Estimate, Status, WindNed};
use std::path::Path;

/// Column names, in file order.
pub const COLUMNS: [&str; 12] = [
    "t", "uas", "est_n", "est_e", "est_d", "status", "phys_n", "phys_e", "phys_d", "sigma_n",
    "sigma_e", "sigma_d",
];

/// One row: one vehicle's estimate at one sample instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateRow {
    /// Time since mission start, s.
    pub t: f64,
    /// Vehicle index.
    pub uas: u32,
    /// The reported wind (U_N, U_E, U_D), m/s.
    pub est: WindNed<f32>,
    /// Flags qualifying `est`.
    pub status: Status,
    /// The physics (drag-inversion) estimate, m/s; NaN when not known.
    pub phys: WindNed<f32>,
    /// 1-sigma uncertainty of `phys` per component, m/s; NaN when not known.
    pub sigma: WindNed<f32>,
}

impl EstimateRow {
    /// The row for `estimate` of vehicle `uas` at `t`: the one place that maps an
    /// [`Estimate`] to the file.
    pub fn from_estimate(t: f64, uas: u32, estimate: &Estimate) -> Self {
        Self {
            t,
            uas,
            est: estimate.wind,
            status: estimate.status,
            phys: estimate.physics,
            sigma: estimate.physics_sigma,
        }
    }

    fn winds(&self) -> [WindNed<f32>; 3] {
        [self.est, self.phys, self.sigma]
    }
}

/// Streams rows as CSV text into `W`, header first (numbers in shortest round-trip form).
pub type EstimatesWriter<W> = RowWriter<W, EstimateRow>;

impl CsvRow for EstimateRow {
    const COLUMNS: &'static [&'static str] = &COLUMNS;

    fn write_fields(&self, line: &mut String) {
        use std::fmt::Write as _;
        let [est, phys, sigma] = self.winds();
        // Formatting into a String cannot fail.
        let _ = write!(
            line,
            "{},{},{},{},{}",
            self.t, self.uas, est.n, est.e, est.d
        );
        let _ = write!(line, ",{}", self.status.bits());
        for w in [phys, sigma] {
            let _ = write!(line, ",{},{},{}", w.n, w.e, w.d);
        }
    }
}

/// Writes `rows` to `path` atomically (a temporary name, renamed when complete).
pub fn write_file(path: &Path, rows: impl IntoIterator<Item = EstimateRow>) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let io = || format!("cannot write {}", path.display());
    let mut w =
        EstimatesWriter::new(AtomicFile::create(path).with_context(io)?).with_context(io)?;
    for row in rows {
        w.write_row(&row).with_context(io)?;
    }
    w.finish().with_context(io)?.commit().with_context(io)
}

/// A parsed `estimates.csv`: its rows in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Estimates {
    /// Every row, in file order.
    pub rows: Vec<EstimateRow>,
}

impl Estimates {
    /// Reads and checks an estimates file.
    pub fn read(path: &Path) -> Result<Self, CsvError> {
        Self::parse(&read_text(path)?, &path.display().to_string())
    }

    /// Parses estimates CSV text; columns by name in any order, extra columns ignored. Winds
    /// may be NaN (unknown); time must be finite.
    pub fn parse(text: &str, source: &str) -> Result<Self, CsvError> {
        let mut rows = Vec::new();
        parse_records(text, source, &COLUMNS, |r| {
            let wind = |k: usize| -> Result<WindNed<f32>, CsvError> {
                let c = |j| r.parse::<f32>(k + j, "a number (NaN when unknown)");
                Ok(WindNed::new(c(0)?, c(1)?, c(2)?))
            };
            let status: u16 = r.parse(5, "status bits (integer 0-511)")?;
            let status = Status::from_bits_truncate(status);
            if status.bits().to_string() != r.text(5) {
                return Err(r.bad(5, "defined status bits"));
            }
            rows.push(EstimateRow {
                t: r.finite(0)?,
                uas: r.parse(1, "a vehicle index (integer >= 0)")?,
                est: wind(2)?,
                status,
                phys: wind(6)?,
                sigma: wind(9)?,
            });
            Ok(())
        })?;
        Ok(Self { rows })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use estimator_core::Source;

    const UNKNOWN: WindNed<f32> = WindNed::new(f32::NAN, f32::NAN, f32::NAN);

    fn rows() -> Vec<EstimateRow> {
        let physics = Estimate {
            wind: WindNed::new(1.5, -0.1, 1e-7),
            status: Status::empty(),
            source: Source::Physics,
            physics: WindNed::new(1.5, -0.1, 1e-7),
            physics_sigma: WindNed::new(0.25, 0.5, 0.125),
        };
        let held = Estimate {
            wind: WindNed::new(2.0 / 3.0, 0.0, -0.25),
            status: Status::HELD,
            source: Source::Held,
            physics: UNKNOWN,
            physics_sigma: WindNed::new(f32::INFINITY, f32::INFINITY, f32::INFINITY),
        };
        vec![
            EstimateRow::from_estimate(0.0, 0, &physics),
            EstimateRow::from_estimate(0.1, 1, &held),
        ]
    }

    fn write(rows: &[EstimateRow]) -> String {
        let mut w = EstimatesWriter::new(Vec::new()).unwrap();
        rows.iter().for_each(|r| w.write_row(r).unwrap());
        String::from_utf8(w.finish().unwrap()).unwrap()
    }

    /// NaN != NaN, so compare the written text, which is exact.
    #[test]
    fn round_trip_is_exact() {
        let text = write(&rows());
        assert!(text.starts_with(&(COLUMNS.join(",") + "\n")));
        let back = Estimates::parse(&text, "mem").unwrap();
        assert_eq!(back.rows.len(), 2);
        assert_eq!(back.rows[0].est, rows()[0].est);
        assert_eq!(
            back.rows[0].phys,
            rows()[0].est,
            "physics source fills phys"
        );
        assert_eq!(back.rows[0].sigma, rows()[0].sigma);
        assert!(back.rows[1].phys.n.is_nan() && back.rows[1].sigma.d.is_infinite());
        assert_eq!(back.rows[1].status, Status::HELD);
        assert_eq!(write(&back.rows), text);
    }

    #[test]
    fn reads_reordered_columns_and_names_bad_fields() {
        let text = write(&rows());
        let mut lines = text
            .lines()
            .map(|l| l.split(',').rev().collect::<Vec<_>>().join(","));
        let reversed = format!("{}\n{}\n", lines.next().unwrap(), lines.next().unwrap());
        assert_eq!(Estimates::parse(&reversed, "r").unwrap().rows.len(), 1);
        let e = Estimates::parse(&text.replace(",sigma_e", ",s_e"), "e.csv").unwrap_err();
        assert!(e.to_string().contains("`sigma_e`"), "{e}");
        let bad = text.replacen("1.5", "fast", 1);
        let e = Estimates::parse(&bad, "e.csv").unwrap_err().to_string();
        assert!(e.contains("e.csv:2: column `est_n` = `fast`"), "{e}");
        let e = Estimates::parse(&text.replacen(",16,", ",1000,", 1), "e.csv").unwrap_err();
        assert!(e.to_string().contains("column `status`"), "{e}");
    }
}
