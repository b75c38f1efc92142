//! `mast.csv`: a fixed instrument's wind record (a mast's sonic anemometer), the outside
//! reference a swarm calibrates each vehicle's constant error against, `t,n,e,d,wind_n,wind_e,
//! wind_d` (s; NED position and wind, m and m/s, as the flight log's). A real mast's record is
//! converted to this once; [`sample_mast`] writes a simulated one from the truth.

use crate::atmosphere::{Atmosphere, SamplePoint, WindNed};
use crate::formats::csv::{CsvError, CsvRow, RowWriter, parse_records, read_text};
use crate::ned::{PositionNed, down_of_height, height_of_down};
use crate::output::AtomicFile;
use crate::seed;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;

/// Column names, in file order.
pub const COLUMNS: [&str; 7] = ["t", "n", "e", "d", "wind_n", "wind_e", "wind_d"];

/// The random stream of a simulated sonic's noise ([`seed::derive`]).
const SONIC_NOISE_STREAM: u64 = 4;

/// One sample of the instrument.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MastRow {
    /// Time since mission start, s (the flight log's clock).
    pub t: f64,
    /// Where the instrument is, NED m (d = -height).
    pub pos: PositionNed,
    /// The wind it measured, NED m/s.
    pub wind: WindNed<f64>,
}

impl MastRow {
    /// Height above ground, m.
    pub fn height(&self) -> f64 {
        height_of_down(self.pos.z)
    }
}

impl CsvRow for MastRow {
    const COLUMNS: &'static [&'static str] = &COLUMNS;

    fn write_fields(&self, line: &mut String) {
        use std::fmt::Write as _;
        let (p, w) = (self.pos, self.wind);
        // Formatting into a String cannot fail.
        let _ = write!(
            line,
            "{},{},{},{},{},{},{}",
            self.t, p.x, p.y, p.z, w.n, w.e, w.d
        );
    }
}

/// A parsed `mast.csv`: its rows in strictly increasing time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MastRecord {
    /// Every row, in time order.
    pub rows: Vec<MastRow>,
}

impl MastRecord {
    /// Reads and checks a mast record.
    pub fn read(path: &Path) -> Result<Self, CsvError> {
        Self::parse(&read_text(path)?, &path.display().to_string())
    }

    /// Parses mast CSV text: columns by name in any order, extra columns ignored; every field
    /// finite and times strictly increasing (one instrument; a second is a second file).
    pub fn parse(text: &str, source: &str) -> Result<Self, CsvError> {
        let mut rows: Vec<MastRow> = Vec::new();
        parse_records(text, source, &COLUMNS, |r| {
            let f = |k| r.finite(k);
            let t = f(0)?;
            if rows.last().is_some_and(|p| t <= p.t) {
                return Err(r.bad(
                    0,
                    "a time after the previous row's (one instrument per file)",
                ));
            }
            rows.push(MastRow {
                t,
                pos: PositionNed::new(f(1)?, f(2)?, f(3)?),
                wind: WindNed::new(f(4)?, f(5)?, f(6)?),
            });
            Ok(())
        })?;
        Ok(Self { rows })
    }

    /// The row at `t` within `tol` s (the nearest), if any.
    pub fn at(&self, t: f64, tol: f64) -> Option<&MastRow> {
        let i = self.rows.partition_point(|r| r.t < t);
        [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|j| self.rows.get(j))
            .filter(|r| (r.t - t).abs() <= tol)
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
    }

    /// Writes the record to `path` atomically (a temporary name, renamed when complete).
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        use anyhow::Context as _;
        let io = || format!("cannot write {}", path.display());
        let mut w = RowWriter::new(AtomicFile::create(path).with_context(io)?).with_context(io)?;
        w.write_rows(&self.rows).with_context(io)?;
        w.finish().with_context(io)?.commit().with_context(io)
    }
}

/// Where a simulated mast stands and what its sonic adds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MastParams {
    /// North and east of the instrument, m (the domain's frame).
    pub north_east: [f64; 2],
    /// Its height above ground, m.
    pub height: f64,
    /// Samples per second. Default 10 (the flight log's rate).
    pub rate_hz: f64,
    /// White noise 1-sigma per component, m/s. Default 0.03 (a sonic anemometer's).
    pub noise_sigma: f64,
}

impl MastParams {
    /// A mast at `north_east` and `height` with the defaults above.
    pub fn at(north_east: [f64; 2], height: f64) -> Self {
        Self {
            north_east,
            height,
            rate_hz: 10.0,
            noise_sigma: 0.03,
        }
    }
}

/// The record a mast at `p` would have made of `atmo` from 0 to `duration_s`, its noise drawn
/// from `seed` (the same seed gives the same bytes).
pub fn sample_mast(atmo: &Atmosphere, p: &MastParams, duration_s: f64, seed: u64) -> MastRecord {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed::derive(seed, SONIC_NOISE_STREAM));
    let n = (duration_s * p.rate_hz).round().max(0.0) as usize;
    let [north, east] = p.north_east;
    let rows = (0..=n)
        .map(|i| {
            let t = i as f64 / p.rate_hz;
            let w = atmo.sample(SamplePoint {
                north,
                east,
                height: p.height,
                t,
            });
            let mut noise = || {
                p.noise_sigma
                    * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng)
            };
            MastRow {
                t,
                pos: PositionNed::new(north, east, down_of_height(p.height)),
                wind: WindNed::new(w.n + noise(), w.e + noise(), w.d + noise()),
            }
        })
        .collect();
    MastRecord { rows }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text() -> String {
        let rows = [0.0, 0.1, 0.2].map(|t| MastRow {
            t,
            pos: PositionNed::new(0.0, -5.0, -10.0),
            wind: WindNed::new(2.0 + t, -1.0, 0.25),
        });
        let mut w = RowWriter::new(Vec::new()).unwrap();
        w.write_rows(&rows).unwrap();
        String::from_utf8(w.finish().unwrap()).unwrap()
    }

    #[test]
    fn round_trips_and_finds_rows_by_time() {
        let m = MastRecord::parse(&text(), "m").unwrap();
        assert_eq!(m.rows.len(), 3);
        assert_eq!(m.rows[1].wind.n, 2.1);
        assert_eq!(m.rows[0].height(), 10.0);
        assert_eq!(m.at(0.12, 0.05).map(|r| r.t), Some(0.1));
        assert_eq!(m.at(0.5, 0.05), None);
        assert_eq!(m.at(-0.04, 0.05).map(|r| r.t), Some(0.0));
    }

    #[test]
    fn names_the_bad_field() {
        let e = MastRecord::parse(&text().replacen("2.1", "calm", 1), "mast.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mast.csv:3: column `wind_n` = `calm`"), "{e}");
        let e = MastRecord::parse(&text().replace(",wind_d", ",w_d"), "mast.csv").unwrap_err();
        assert!(e.to_string().contains("`wind_d`"), "{e}");
        let back = text().replacen("0.2,", "0.05,", 1);
        let e = MastRecord::parse(&back, "mast.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("column `t`") && e.contains("after the previous"),
            "{e}"
        );
    }
}
