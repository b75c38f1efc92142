//! The turbulence the swarm measured, over a study's seeds: per cell and height band the
//! swarm's sigma_u, sigma_v, sigma_w beside the truth's, their ratio, and how far apart they
//! are in the swarm's own 1-sigma; the length scale L beside the one the truth was synthesised
//! with. Written as `turbulence.csv` beside the summary.

use std::fmt::Write as _;
use std::str::FromStr;

use serde::Serialize;
use sim_host::atmosphere::Regime;

use super::CaseResult;
use super::summary::{StudyCell, cell_key};

/// One quantity over a cell's seeds: the swarm's value and its 1-sigma, the truth's, and how
/// they compare.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Compared {
    /// The swarm's value, mean over seeds.
    pub swarm: f64,
    /// The swarm's own 1-sigma, mean over seeds.
    pub swarm_sigma: f64,
    /// The truth's value, mean over seeds.
    pub truth: f64,
    /// Swarm over truth: mean over seeds.
    pub ratio_mean: f64,
    /// Swarm over truth: sample standard deviation over seeds (0 for one seed).
    pub ratio_std: f64,
    /// RMS over seeds of (swarm - truth) / the swarm's 1-sigma: about 1 when the 1-sigma
    /// says how far the swarm's value is from the truth.
    pub z_rms: f64,
}

impl Compared {
    /// From (swarm, its 1-sigma, truth) per seed.
    fn of(v: &[(f64, f64, f64)]) -> Self {
        let n = v.len().max(1) as f64;
        let mean = |f: &dyn Fn(&(f64, f64, f64)) -> f64| v.iter().map(f).sum::<f64>() / n;
        let ratio_mean = mean(&|x| x.0 / x.2);
        let ratio_std = if v.len() < 2 {
            0.0
        } else {
            (v.iter()
                .map(|x| (x.0 / x.2 - ratio_mean).powi(2))
                .sum::<f64>()
                / (n - 1.0))
                .sqrt()
        };
        Self {
            swarm: mean(&|x| x.0),
            swarm_sigma: mean(&|x| x.1),
            truth: mean(&|x| x.2),
            ratio_mean,
            ratio_std,
            z_rms: mean(&|x| ((x.0 - x.2) / x.1.max(1e-12)).powi(2)).sqrt(),
        }
    }
}

/// One height band of a cell: sigma_u, sigma_v, sigma_w.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BandRow {
    /// Lower and upper height, m.
    pub height: [f64; 2],
    /// (sigma_u, sigma_v, sigma_w), m/s.
    pub sigma: [Compared; 3],
}

/// One cell of the study (box, mission, swarm size) over its seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TurbulenceRow {
    /// The cell.
    #[serde(flatten)]
    pub cell: StudyCell,
    /// The bands every seed has.
    pub bands: Vec<BandRow>,
    /// The length scale L, m: the swarm's estimate against the truth's synthesis L.
    pub length_scale: Compared,
}

/// Groups sorted results (as `summary::collect` returns them) into one row per cell whose
/// every seed ran the interpolation; the others have no turbulence statistics.
pub fn summarize(results: &[CaseResult]) -> anyhow::Result<Vec<TurbulenceRow>> {
    let mut rows = Vec::new();
    for group in results.chunk_by(|a, b| cell_key(a) == cell_key(b)) {
        let Some(first) = group.first() else { continue };
        let Some(stats) = group
            .iter()
            .map(|r| r.oi.as_ref().map(|o| &o.turbulence))
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let regime = Regime::from_str(&first.regime)
            .map_err(|e| anyhow::anyhow!("case {}: regime: {e}", first.case.name()))?;
        let mut bands = Vec::new();
        for band in &stats[0].bands {
            let per_seed: Option<Vec<_>> = stats
                .iter()
                .map(|s| s.bands.iter().find(|b| b.height == band.height))
                .collect();
            let Some(per_seed) = per_seed else { continue };
            bands.push(BandRow {
                height: band.height,
                sigma: std::array::from_fn(|c| {
                    let v: Vec<_> = per_seed
                        .iter()
                        .map(|b| (b.swarm[c], b.swarm_sigma[c], b.truth[c]))
                        .collect();
                    Compared::of(&v)
                }),
            });
        }
        let l: Vec<_> = group
            .iter()
            .zip(&stats)
            .map(|(r, s)| {
                let truth = r.case.box_kind.wind(regime, r.case.seed);
                (
                    s.length_scale,
                    s.length_scale_sigma,
                    truth.turbulence.length_scale,
                )
            })
            .collect();
        rows.push(TurbulenceRow {
            cell: StudyCell::of(first, group),
            bands,
            length_scale: Compared::of(&l),
        });
    }
    Ok(rows)
}

/// The header of `turbulence.csv`.
pub const CSV_HEADER: &str = "box,mission,vehicles,formation,regime,observations,seeds,\
     quantity,band_lo,band_hi,swarm,swarm_sigma,truth,ratio_mean,ratio_std,z_rms";

/// The rows as CSV: one line per cell, band and component (`sigma_u`, `sigma_v`, `sigma_w`),
/// then the cell's `length_scale` (no band).
pub fn csv(rows: &[TurbulenceRow]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for r in rows {
        let cell = r.cell.csv();
        let mut line = |quantity: &str, band: String, c: &Compared| {
            let _ = writeln!(
                s,
                "{cell},{quantity},{band},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                c.swarm, c.swarm_sigma, c.truth, c.ratio_mean, c.ratio_std, c.z_rms
            );
        };
        for b in &r.bands {
            for (name, c) in ["sigma_u", "sigma_v", "sigma_w"].iter().zip(&b.sigma) {
                line(name, format!("{},{}", b.height[0], b.height[1]), c);
            }
        }
        line("length_scale", ",".into(), &r.length_scale);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compared_is_means_ratio_spread_and_z() {
        // Seed 1: the swarm 20 % high, 1 sigma off; seed 2: 20 % low, 3 sigma off.
        let c = Compared::of(&[(1.2, 0.2, 1.0), (0.8, 0.2 / 3.0, 1.0)]);
        assert!((c.swarm - 1.0).abs() < 1e-12);
        assert!((c.truth - 1.0).abs() < 1e-12);
        assert!((c.swarm_sigma - (0.2 + 0.2 / 3.0) / 2.0).abs() < 1e-12);
        assert!((c.ratio_mean - 1.0).abs() < 1e-12);
        assert!((c.ratio_std - (0.08f64).sqrt()).abs() < 1e-12);
        assert!((c.z_rms - 5f64.sqrt()).abs() < 1e-9);
        assert_eq!(Compared::of(&[(2.0, 1.0, 1.0)]).ratio_std, 0.0);
    }
}
