//! What the swarm measured about the turbulence: per height band the along-wind, cross-wind
//! and vertical standard deviations (sigma_u, sigma_v, sigma_w) of the estimates about the
//! interpolation's mean part, less their noise, with 1-sigma; beside the truth's own over the
//! same window; and the length scale L with its 1-sigma.

use serde::{Deserialize, Serialize};

use super::Interpolation;
use crate::scores::TruthGrid;

/// One height band.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Lower and upper height, m.
    pub height: [f64; 2],
    /// Observations in the band.
    pub samples: usize,
    /// (sigma_u, sigma_v, sigma_w) from the swarm, m/s.
    pub swarm: [f64; 3],
    /// Their 1-sigma, m/s (sampling error of a variance over the band's independent samples:
    /// the advected track length over twice the integral scale 0.747 L).
    pub swarm_sigma: [f64; 3],
    /// The truth's own over the scoring grid in the band and window, m/s.
    pub truth: [f64; 3],
}

/// The turbulence statistics of one reconstruction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TurbulenceStats {
    /// Height bands.
    pub bands: Vec<Band>,
    /// L estimated from the swarm, m.
    pub length_scale: f64,
    /// Its 1-sigma, m.
    pub length_scale_sigma: f64,
}

/// Rotates (N, E, D) into (along, cross, vertical) for a mean wind (N, E).
fn rotate(v: [f64; 3], mean: [f64; 3]) -> [f64; 3] {
    let s = mean[0].hypot(mean[1]).max(1e-9);
    let (cn, ce) = (mean[0] / s, mean[1] / s);
    [v[0] * cn + v[1] * ce, -v[0] * ce + v[1] * cn, v[2]]
}

/// Per `band_m` band: the swarm's turbulence statistics beside the truth's on `grid`.
pub fn turbulence_stats(oi: &Interpolation, grid: &TruthGrid, band_m: f64) -> TurbulenceStats {
    let post = &oi.posterior;
    let data = &oi.conditioned;
    let mean_part = post.mean_part(&data.points);
    let l = post.prior.params.length_scale;
    let adv = post.prior.advection;
    let step = adv[0].hypot(adv[1]).max(1.0) * oi.every_s;
    let top = grid.points.iter().map(|p| p[2]).fold(0.0, f64::max);
    let n_bands = ((top / band_m).ceil() as usize).max(1);
    let mut bands = Vec::new();
    for k in 0..n_bands {
        let (lo, hi) = (k as f64 * band_m, (k + 1) as f64 * band_m);
        let inside = |h: f64| h >= lo && h < hi;
        let (mut s2, mut n) = ([0.0; 3], 0usize);
        for (i, ((p, w), m)) in data
            .points
            .iter()
            .zip(&data.wind)
            .zip(&mean_part)
            .enumerate()
        {
            if !inside(p[2]) {
                continue;
            }
            let r = rotate(std::array::from_fn(|c| w[c] - m[c]), *m);
            // The horizontal noise is taken as isotropic: its mean variance on u and v.
            let nv = post.noise_variance(i);
            let (nh, nw) = (0.5 * (nv[0] + nv[1]), nv[2]);
            for c in 0..3 {
                s2[c] += r[c] * r[c] - if c < 2 { nh } else { nw };
            }
            n += 1;
        }
        let (mut t2, mut nt) = ([0.0; 3], 0usize);
        for ((p, f), m) in grid.points.iter().zip(&grid.full).zip(&grid.mean) {
            if !inside(p[2]) {
                continue;
            }
            let (f, m) = (f.to_array(), m.to_array());
            let r = rotate(std::array::from_fn(|c| f[c] - m[c]), m);
            for c in 0..3 {
                t2[c] += r[c] * r[c];
            }
            nt += 1;
        }
        if n < 10 || nt == 0 {
            continue;
        }
        let swarm = s2.map(|v| (v / n as f64).max(0.0).sqrt());
        let n_eff = (n as f64 * step / (2.0 * 0.747 * l)).max(1.0);
        bands.push(Band {
            height: [lo, hi],
            samples: n,
            swarm,
            swarm_sigma: swarm.map(|s| s / (2.0 * n_eff).sqrt()),
            truth: t2.map(|v| (v / nt as f64).sqrt()),
        });
    }
    TurbulenceStats {
        bands,
        length_scale: l,
        length_scale_sigma: oi.estimated.length_scale_sigma,
    }
}
