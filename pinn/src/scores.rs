//! The three labelled scores of a reconstruction (DESIGN.md): (a) at the UAS sample points
//! against the true wind there, (b) against the full truth on a held-out grid over the domain and
//! time window, (c) against the mean (turbulence-free) truth on that grid; for the PINN and both
//! height-profile baselines alike.

use serde::{Deserialize, Serialize};
use sim_host::atmosphere::{Atmosphere, SamplePoint, WindNed};
use sim_host::eval::metrics::ErrorAccumulator;

use crate::baseline::HeightProfile;
use crate::data::{Observation, Scaling, Window};
use crate::model::{WindPinn, input_tensor};
use crate::training::device;

/// RMSE per component and RMS over components, m/s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    /// RMSE of U_N, U_E, U_D.
    #[serde(with = "sim_host::ned::ned_array")]
    pub rmse: WindNed<f64>,
    /// sqrt((RMSE_N^2 + RMSE_E^2 + RMSE_D^2) / 3).
    pub rms_over_components: f64,
    /// Points scored.
    pub samples: usize,
}

/// Scores of `pred` against `reference`.
pub fn score(pred: &[WindNed<f64>], reference: &[WindNed<f64>]) -> Scores {
    let mut acc = ErrorAccumulator::default();
    pred.iter()
        .zip(reference)
        .for_each(|(p, r)| acc.add(*p, *r));
    let e = acc.finish();
    Scores {
        rmse: e.rmse,
        rms_over_components: (e.rmse.to_array().iter().map(|v| v * v).sum::<f64>() / 3.0).sqrt(),
        samples: e.samples,
    }
}

/// The three scores of one reconstruction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// (a) at the UAS sample points, against the true wind there.
    pub a_at_samples: Scores,
    /// (b) on the held-out grid, against the full truth (mean + turbulence).
    pub b_full_truth: Scores,
    /// (b) at the grid points near the tracks ([`NEAR_TRACKS_M`] of an observation in the
    /// advected frame); absent in reports from before it.
    #[serde(default)]
    pub b_near_tracks: Option<Scores>,
    /// (b) at the other grid points.
    #[serde(default)]
    pub b_far_tracks: Option<Scores>,
    /// (c) on the held-out grid, against the mean (turbulence-free) truth.
    pub c_mean_truth: Scores,
}

/// A grid point within this distance of an observation, in the frame advected with the
/// frozen turbulence, is near the tracks, m.
pub const NEAR_TRACKS_M: f64 = 30.0;

/// Achieved RMSE over predicted standard deviation (root of the mean predicted variance), per
/// component: 1 for a posterior that knows its error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Over the whole grid (N, E, D).
    pub grid: [f64; 3],
    /// Near the tracks.
    pub near_tracks: [f64; 3],
    /// Far from them.
    pub far_tracks: [f64; 3],
    /// The predicted standard deviation over the grid (N, E, D), m/s.
    pub predicted_grid: [f64; 3],
}

/// The calibration of a prediction `pred` with standard deviation `std` against the full
/// truth on `grid`.
pub fn calibration(pred: &[WindNed<f64>], std: &[[f64; 3]], grid: &TruthGrid) -> Calibration {
    let ratio = |keep: &dyn Fn(usize) -> bool| {
        let (mut e2, mut s2, mut n) = ([0.0; 3], [0.0; 3], 0.0);
        for i in (0..pred.len()).filter(|&i| keep(i)) {
            let (p, t) = (pred[i].to_array(), grid.full[i].to_array());
            for c in 0..3 {
                e2[c] += (p[c] - t[c]).powi(2);
                s2[c] += std[i][c].powi(2);
            }
            n += 1.0;
        }
        let r: [f64; 3] = std::array::from_fn(|c| (e2[c] / s2[c].max(1e-300)).sqrt());
        (r, s2.map(|v| (v / f64::max(n, 1.0)).sqrt()))
    };
    let near = |i: usize| grid.near.get(i).copied().unwrap_or(false);
    let (g, predicted_grid) = ratio(&|_| true);
    Calibration {
        grid: g,
        near_tracks: ratio(&near).0,
        far_tracks: ratio(&|i| !near(i)).0,
        predicted_grid,
    }
}

/// Which of `points` lie within `radius` m of one of `tracks` (north, east, height, t) in the
/// frame advected with `advection` (north, east, m/s).
pub fn near_tracks(
    points: &[[f64; 4]],
    tracks: &[[f64; 4]],
    advection: [f64; 2],
    radius: f64,
) -> Vec<bool> {
    let adv = |p: &[f64; 4]| [p[0] - advection[0] * p[3], p[1] - advection[1] * p[3], p[2]];
    let mut t: Vec<[f64; 3]> = tracks.iter().map(adv).collect();
    t.sort_by(|a, b| a[2].total_cmp(&b[2]));
    points
        .iter()
        .map(|p| {
            let q = adv(p);
            let lo = t.partition_point(|s| s[2] < q[2] - radius);
            t[lo..]
                .iter()
                .take_while(|s| s[2] <= q[2] + radius)
                .any(|s| {
                    (s[0] - q[0]).powi(2) + (s[1] - q[1]).powi(2) + (s[2] - q[2]).powi(2)
                        <= radius * radius
                })
        })
        .collect()
}

/// The held-out grid and the truth on it.
pub struct TruthGrid {
    /// Points (north, east, height, t).
    pub points: Vec<[f64; 4]>,
    /// Full truth at the points, m/s.
    pub full: Vec<WindNed<f64>>,
    /// Mean (turbulence-free) truth at the points, m/s.
    pub mean: Vec<WindNed<f64>>,
    /// Whether each point is near the tracks ([`near_tracks`]); empty: not known.
    pub near: Vec<bool>,
}

/// How the held-out grid is laid out.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GridSpec {
    /// Points per horizontal axis (cell centres, so no point sits on a track's slot by design).
    pub horizontal: usize,
    /// Heights, evenly spaced strictly inside the domain.
    pub levels: usize,
    /// Time between records, s.
    pub t_step: f64,
}

impl Default for GridSpec {
    fn default() -> Self {
        Self {
            horizontal: 8,
            levels: 25,
            t_step: 20.0,
        }
    }
}

/// The grid points of `spec` over `w`.
pub fn grid_points(w: &Window, spec: &GridSpec) -> Vec<[f64; 4]> {
    let (xs, ys, zs) = (
        centres(w.north, spec.horizontal),
        centres(w.east, spec.horizontal),
        centres(w.height, spec.levels),
    );
    let nt = ((w.t[1] - w.t[0]) / spec.t_step).floor() as usize;
    let mut out = Vec::with_capacity(xs.len() * ys.len() * zs.len() * (nt + 1));
    for k in 0..=nt {
        let t = w.t[0] + k as f64 * spec.t_step;
        for &z in &zs {
            for &x in &xs {
                for &y in &ys {
                    out.push([x, y, z, t]);
                }
            }
        }
    }
    out
}

/// Centres of `n` equal cells over `[lo, hi]`.
fn centres([lo, hi]: [f64; 2], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64)
        .collect()
}

/// The truth's own plane mean at each point's height and time: the full wind averaged over
/// the grid's `horizontal` x `horizontal` cell centres of the window. A reference no swarm
/// has: on (b) the best a horizontally uniform field can do at each height and time; its (c)
/// is the rms of the turbulence's plane mean, which uniform advection through a periodic box
/// never changes, so no mission in that box can tell it from the mean wind (a vertically
/// smoother field can still score lower on (c)).
pub fn plane_mean_of_truth(
    atmo: &Atmosphere,
    w: &Window,
    spec: &GridSpec,
    points: &[[f64; 4]],
) -> Vec<WindNed<f64>> {
    let (xs, ys) = (
        centres(w.north, spec.horizontal),
        centres(w.east, spec.horizontal),
    );
    let mut plane = vec![WindNed::new(0.0, 0.0, 0.0); xs.len() * ys.len()];
    let mut last: Option<([f64; 2], WindNed<f64>)> = None;
    points
        .iter()
        .map(|p| {
            // Grid points come in blocks of one height and time: sample each plane once.
            if let Some((zt, m)) = last
                && zt == [p[2], p[3]]
            {
                return m;
            }
            let sp: Vec<SamplePoint> = xs
                .iter()
                .flat_map(|&north| {
                    ys.iter().map(move |&east| SamplePoint {
                        north,
                        east,
                        height: p[2],
                        t: p[3],
                    })
                })
                .collect();
            atmo.sample_batch(&sp, &mut plane);
            let n = plane.len().max(1) as f64;
            let m = WindNed::from_array(std::array::from_fn(|c| {
                plane.iter().map(|v| v.to_array()[c]).sum::<f64>() / n
            }));
            last = Some(([p[2], p[3]], m));
            m
        })
        .collect()
}

/// The truth at `points`: full and mean wind (the one touch point with the truth field; the
/// in-memory atmosphere is exact, a truth-file reader replaces it at merge).
pub fn truth_at(atmo: &Atmosphere, points: &[[f64; 4]]) -> TruthGrid {
    let sp: Vec<SamplePoint> = points
        .iter()
        .map(|p| SamplePoint {
            north: p[0],
            east: p[1],
            height: p[2],
            t: p[3],
        })
        .collect();
    let mut full = vec![WindNed::new(0.0, 0.0, 0.0); sp.len()];
    atmo.sample_batch(&sp, &mut full);
    let mean = points
        .iter()
        .map(|p| atmo.mean_wind().at(p[2], p[3]))
        .collect();
    TruthGrid {
        points: points.to_vec(),
        full,
        mean,
        near: Vec::new(),
    }
}

/// The network's wind at `points`, in chunks.
pub fn predict(model: &WindPinn, scaling: &Scaling, points: &[[f64; 4]]) -> Vec<WindNed<f64>> {
    let dev = device();
    let mut out = Vec::with_capacity(points.len());
    for chunk in points.chunks(8192) {
        let y = model.forward(input_tensor(scaling, chunk, &dev));
        let v: Vec<f32> = y.into_data().try_into_vec::<f32>().unwrap_or_default();
        out.extend(
            v.chunks_exact(3)
                .map(|c| WindNed::new(c[0] as f64, c[1] as f64, c[2] as f64)),
        );
    }
    out
}

/// A profile's wind at `points`.
pub fn profile_at(p: &HeightProfile, points: &[[f64; 4]]) -> Vec<WindNed<f64>> {
    points.iter().map(|q| p.at(q[2])).collect()
}

/// The three scores of a field given as a function of a batch of points.
pub fn metrics(
    field: impl Fn(&[[f64; 4]]) -> Vec<WindNed<f64>>,
    obs: &[Observation],
    grid: &TruthGrid,
) -> Metrics {
    let at_obs: Vec<[f64; 4]> = obs
        .iter()
        .map(|o| [o.north, o.east, o.height, o.t])
        .collect();
    let truth_obs: Vec<WindNed<f64>> = obs.iter().map(|o| o.truth).collect();
    let on_grid = field(&grid.points);
    let part = |near: bool| {
        let keep: Vec<usize> = (0..on_grid.len())
            .filter(|&i| grid.near.get(i) == Some(&near))
            .collect();
        (!grid.near.is_empty()).then(|| {
            let p: Vec<_> = keep.iter().map(|&i| on_grid[i]).collect();
            let t: Vec<_> = keep.iter().map(|&i| grid.full[i]).collect();
            score(&p, &t)
        })
    };
    Metrics {
        a_at_samples: score(&field(&at_obs), &truth_obs),
        b_full_truth: score(&on_grid, &grid.full),
        b_near_tracks: part(true),
        b_far_tracks: part(false),
        c_mean_truth: score(&on_grid, &grid.mean),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_are_per_component_and_rms_over_components() {
        let w = WindNed::new;
        let s = score(
            &[w(1.0, 2.0, 3.0), w(1.0, 2.0, 3.0)],
            &[w(0.0, 2.0, 1.0), w(2.0, 2.0, 5.0)],
        );
        assert_eq!(s.rmse, WindNed::new(1.0, 0.0, 2.0));
        assert!((s.rms_over_components - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.samples, 2);
    }

    #[test]
    fn grid_is_cell_centred_inside_the_window() {
        let w = Window {
            north: [-100.0, 100.0],
            east: [-100.0, 100.0],
            height: [0.0, 1000.0],
            t: [0.0, 400.0],
        };
        let spec = GridSpec::default();
        let g = grid_points(&w, &spec);
        assert_eq!(g.len(), 8 * 8 * 25 * 21);
        assert_eq!(g[0], [-87.5, -87.5, 20.0, 0.0]);
        assert!(
            g.iter()
                .all(|p| p[2] > 0.0 && p[2] < 1000.0 && p[3] <= 400.0)
        );
    }
}
