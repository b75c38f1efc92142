//! Calibration against a mast: the swarm hovers beside an outside reference (a mast's sonic
//! anemometer), and the mast's record over that time enters the interpolation as observations
//! with no constant error of their own, so the vehicles' constant errors are measured against
//! it instead of against each other only.
//!
//! The interpolation separates the vehicles' constant errors from each other but not the part
//! they share, which is indistinguishable from the wind (pinn/docs/oi.md); a reference outside
//! the swarm is what tells it. The comparison is made where the vehicles flew within
//! `radius_m` of the mast and `height_tol_m` of its height.

use std::path::Path;

use anyhow::bail;
use serde::{Deserialize, Serialize};
use sim_host::atmosphere::WindNed;
use sim_host::formats::mast::MastRecord;

use crate::data::{Observation, REFERENCE_INSTRUMENT};

/// Which estimates count as beside the mast, and the mast's own error. Defaults are
/// documented per field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationParams {
    /// Horizontal distance from the mast, m. Default 25 (the calibration mission's corners
    /// hover 8-15 m from it).
    pub radius_m: f64,
    /// Height difference from the mast's instrument, m. Default 5.
    pub height_tol_m: f64,
    /// Estimates a vehicle needs beside the mast. Default 200 (20 s at 10 Hz).
    pub min_samples: usize,
    /// Length of the blocks whose means give the mean difference's 1-sigma, s. Default 10
    /// (the difference is correlated over seconds).
    pub block_s: f64,
    /// The mast's 1-sigma as an observation, m/s. Default 0.05 (a sonic anemometer's noise
    /// and its flow distortion).
    pub mast_sigma: f64,
}

impl Default for CalibrationParams {
    fn default() -> Self {
        Self {
            radius_m: 25.0,
            height_tol_m: 5.0,
            min_samples: 200,
            block_s: 10.0,
            mast_sigma: 0.05,
        }
    }
}

/// One vehicle beside the mast.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleCalibration {
    /// The vehicle (the log's `uas`).
    pub uas: u32,
    /// Estimates compared with the mast.
    pub samples: usize,
    /// First and last time compared, s.
    pub window_s: [f64; 2],
    /// Estimate minus mast, mean over those samples, N / E / D, m/s: the vehicle's constant
    /// error plus the turbulence between the two (the interpolation, which models that
    /// turbulence, makes the estimate it uses).
    pub mean_difference: [f64; 3],
    /// Its 1-sigma from the scatter of `block_s` block means, m/s (null with one block).
    pub mean_difference_sigma: [Option<f64>; 3],
}

/// What a mast gives the reconstruction.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MastCalibration {
    /// The mast's record while the vehicles were beside it, as observations of
    /// [`REFERENCE_INSTRUMENT`] (the interpolation conditions on them; nothing scores them).
    #[serde(skip)]
    pub observations: Vec<Observation>,
    /// The number of those observations (10 Hz rows; the interpolation thins them as its own).
    pub mast_rows: usize,
    /// Each vehicle's comparison.
    pub vehicles: Vec<VehicleCalibration>,
}

/// Compares every vehicle's estimates with `mast` where it flew beside it, and takes the
/// mast's record over that time as reference observations; `source` names the mast's file
/// in errors. Every vehicle must have been beside the mast.
pub fn beside_mast(
    obs: &[Observation],
    mast: &MastRecord,
    p: &CalibrationParams,
    source: &str,
) -> anyhow::Result<MastCalibration> {
    let Some(first) = mast.rows.first() else {
        bail!("{source}: the mast record has no rows");
    };
    let period = match mast.rows.get(1) {
        Some(second) => second.t - first.t,
        None => 0.1,
    };
    let height = first.height();
    let mut diffs: std::collections::BTreeMap<u32, Vec<(f64, [f64; 3])>> = Default::default();
    for o in obs.iter().filter(|o| o.vehicle != REFERENCE_INSTRUMENT) {
        let entry = diffs.entry(o.vehicle).or_default();
        let Some(m) = mast.at(o.t, 0.5 * period) else {
            continue;
        };
        let near = (o.north - m.pos.x).hypot(o.east - m.pos.y) <= p.radius_m
            && (o.height - m.height()).abs() <= p.height_tol_m;
        if near {
            let (w, r) = (o.wind.to_array(), m.wind.to_array());
            entry.push((o.t, std::array::from_fn(|k| w[k] - r[k])));
        }
    }
    let short: Vec<String> = diffs
        .iter()
        .filter(|(_, d)| d.len() < p.min_samples)
        .map(|(uas, d)| format!("uas {uas} has {}", d.len()))
        .collect();
    if !short.is_empty() {
        bail!(
            "{source}: {} estimates within {} m horizontally and {} m vertically of the mast (its \
             instrument at {height:.1} m) while it recorded; calibration needs {} per vehicle: fly \
             the calibration hover beside it (examples/missions/calibrated_profile.toml) or leave \
             out the mast",
            short.join(", "),
            p.radius_m,
            p.height_tol_m,
            p.min_samples
        );
    }
    let vehicles: Vec<VehicleCalibration> = diffs
        .into_iter()
        .map(|(uas, d)| vehicle_comparison(uas, &d, p.block_s))
        .collect();
    let from = vehicles
        .iter()
        .map(|v| v.window_s[0])
        .fold(f64::INFINITY, f64::min);
    let to = vehicles
        .iter()
        .map(|v| v.window_s[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let sigma = WindNed::new(p.mast_sigma, p.mast_sigma, p.mast_sigma);
    let observations: Vec<Observation> = mast
        .rows
        .iter()
        .filter(|r| r.t >= from && r.t <= to)
        .map(|r| Observation {
            north: r.pos.x,
            east: r.pos.y,
            height: r.height(),
            t: r.t,
            vehicle: REFERENCE_INSTRUMENT,
            wind: r.wind,
            sigma: Some(sigma),
            truth: r.wind,
        })
        .collect();
    Ok(MastCalibration {
        mast_rows: observations.len(),
        observations,
        vehicles,
    })
}

/// [`beside_mast`] with the mast record read from `path` and the default parameters.
pub fn beside_mast_file(obs: &[Observation], path: &Path) -> anyhow::Result<MastCalibration> {
    let mast = MastRecord::read(path)?;
    let label = path.display().to_string();
    beside_mast(obs, &mast, &CalibrationParams::default(), &label)
}

/// The mean of `d` (time, difference) and its 1-sigma from `block_s` block means.
fn vehicle_comparison(uas: u32, d: &[(f64, [f64; 3])], block_s: f64) -> VehicleCalibration {
    let n = d.len() as f64;
    let mean: [f64; 3] = std::array::from_fn(|k| d.iter().map(|x| x.1[k]).sum::<f64>() / n);
    let t0 = d.first().map_or(0.0, |x| x.0);
    let mut blocks: std::collections::BTreeMap<i64, ([f64; 3], usize)> = Default::default();
    for (t, v) in d {
        let b = blocks
            .entry(((t - t0) / block_s).floor() as i64)
            .or_insert(([0.0; 3], 0));
        for (sum, x) in b.0.iter_mut().zip(v) {
            *sum += x;
        }
        b.1 += 1;
    }
    let means: Vec<[f64; 3]> = blocks
        .values()
        .map(|(s, c)| s.map(|x| x / *c as f64))
        .collect();
    let m = means.len() as f64;
    let mean_difference_sigma = std::array::from_fn(|k| {
        (means.len() > 1).then(|| {
            let mu = means.iter().map(|b| b[k]).sum::<f64>() / m;
            let var = means.iter().map(|b| (b[k] - mu).powi(2)).sum::<f64>() / (m - 1.0);
            (var / m).sqrt()
        })
    });
    VehicleCalibration {
        uas,
        samples: d.len(),
        window_s: [t0, d.last().map_or(0.0, |x| x.0)],
        mean_difference: mean,
        mean_difference_sigma,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_host::formats::mast::MastRow;
    use sim_host::ned::PositionNed;

    fn wind_at(t: f64) -> WindNed<f64> {
        WindNed::new(
            3.0 + (0.3 * t).sin(),
            -1.0 + 0.2 * (0.7 * t).cos(),
            0.1 * t.sin(),
        )
    }

    fn mast() -> MastRecord {
        let rows = (0..1000)
            .map(|i| {
                let t = 0.1 * i as f64;
                MastRow {
                    t,
                    pos: PositionNed::new(0.0, -5.0, -10.0),
                    wind: wind_at(t),
                }
            })
            .collect();
        MastRecord { rows }
    }

    /// Vehicle 0 hovers 8 m from the mast for 40 s, then climbs away; vehicle 1 hovers 15 m
    /// away throughout. Their estimates are the wind plus a constant and an alternating wiggle.
    fn observations(bias: [[f64; 3]; 2]) -> Vec<Observation> {
        let mut obs = Vec::new();
        for i in 0..1000 {
            let t = 0.1 * i as f64;
            for v in 0..2u32 {
                let (east, height) = match v {
                    0 if t < 40.0 => (3.0, 10.0),
                    0 => (3.0, 10.0 + 3.0 * (t - 40.0)),
                    _ => (10.0, 11.0),
                };
                let truth = wind_at(t);
                let wiggle = if i % 2 == 0 { 0.05 } else { -0.05 };
                let b = bias[v as usize];
                obs.push(Observation {
                    north: 0.0,
                    east,
                    height,
                    t,
                    vehicle: v,
                    wind: WindNed::new(truth.n + b[0] + wiggle, truth.e + b[1], truth.d + b[2]),
                    sigma: None,
                    truth,
                });
            }
        }
        obs
    }

    #[test]
    fn each_vehicle_is_compared_beside_the_mast_and_the_mast_becomes_a_reference() {
        let bias = [[0.3, -0.2, 0.05], [-0.1, 0.15, 0.0]];
        let obs = observations(bias);
        let cal = beside_mast(&obs, &mast(), &CalibrationParams::default(), "m.csv").unwrap();
        assert_eq!(cal.vehicles.len(), 2);
        for (c, b) in cal.vehicles.iter().zip(bias) {
            for (m, b) in c.mean_difference.iter().zip(b) {
                assert!((m - b).abs() < 1e-3, "{c:?}");
            }
            assert!(c.mean_difference_sigma[0].unwrap() < 0.01, "{c:?}");
        }
        // Vehicle 0 only while it hovered beside the mast (to 41.6 s, 5 m up).
        let v0 = &cal.vehicles[0];
        assert!(v0.window_s[1] < 42.0 && v0.samples > 400, "{v0:?}");
        assert_eq!(cal.vehicles[1].samples, 1000);
        // The mast's rows over the whole comparison (vehicle 1 stayed), unbiased.
        assert_eq!(cal.mast_rows, 1000);
        for o in &cal.observations {
            assert_eq!(o.vehicle, REFERENCE_INSTRUMENT);
            assert!((o.wind.n - wind_at(o.t).n).abs() < 1e-12);
            assert_eq!(o.sigma.unwrap().n, 0.05);
        }
    }

    #[test]
    fn a_vehicle_that_never_came_near_is_named() {
        let mut obs = observations([[0.0; 3]; 2]);
        for o in obs.iter_mut().filter(|o| o.vehicle == 1) {
            o.east = 60.0;
        }
        let e = beside_mast(&obs, &mast(), &CalibrationParams::default(), "m.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.csv: uas 1 has 0 estimates within 25 m"),
            "{e}"
        );
        assert!(!e.contains("uas 0"), "{e}");
    }
}
