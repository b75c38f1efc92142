//! The posterior on a regular output grid (recon.nc): the mean at every node, with the gust
//! and the layers summed once per plane of one height and time; the standard deviation exact
//! at every `std_stride`-th node of each plane and at every node near an observation (in the
//! advected frame), bilinear elsewhere: away from the observations it varies on the scale of
//! its distance to them, far coarser than the grid, while near one it has the von Karman
//! cusp (pinn/docs/oi.md measures the interpolation's error).

use rayon::prelude::*;

use super::fit::Posterior;
use crate::scores::near_tracks;

/// A regular grid: nodes in (t, z, y, x) order, x fastest.
#[derive(Clone, Copy, Debug)]
pub struct GridAxes<'a> {
    /// North coordinates, m.
    pub x: &'a [f64],
    /// East coordinates, m.
    pub y: &'a [f64],
    /// Heights, m.
    pub z: &'a [f64],
    /// Times, s.
    pub t: &'a [f64],
}

impl GridAxes<'_> {
    /// Nodes in all.
    pub fn len(&self) -> usize {
        self.x.len() * self.y.len() * self.z.len() * self.t.len()
    }

    /// True without nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn planes(&self) -> Vec<(f64, f64)> {
        self.t
            .iter()
            .flat_map(|&t| self.z.iter().map(move |&z| (z, t)))
            .collect()
    }
}

/// The posterior mean of the full field at every node of `axes`, in node order: equal to
/// [`Posterior::mean`] at the same points, in fewer operations.
pub fn mean_on_grid(post: &Posterior, axes: GridAxes) -> Vec<[f64; 3]> {
    let (obs, alpha) = post.weights();
    let prior = &post.prior;
    // sigma_q * alpha_q per observation: the turbulence sum then needs only the tensor.
    let scaled: Vec<[f64; 3]> = obs
        .iter()
        .zip(alpha.chunks_exact(3))
        .map(|(q, a)| std::array::from_fn(|c| q.sigma[c] * a[c]))
        .collect();
    let planes = axes.planes();
    let per_plane: Vec<Vec<[f64; 3]>> = planes
        .par_iter()
        .map(|&(z, t)| {
            let centre = prior.point([0.0, 0.0, z, t]);
            // Gust and layers do not vary across a plane.
            let mut uniform = post.mean_branch(z);
            for (q, a) in obs.iter().zip(alpha.chunks_exact(3)) {
                let gust = prior.gust(t - q.t);
                let layer = prior.layer(q.height - z, t - q.t);
                for k in 0..2 {
                    uniform[k] += (gust + layer * centre.sigma[k] * q.sigma[k]) * a[k];
                }
            }
            let mut out = Vec::with_capacity(axes.x.len() * axes.y.len());
            for &y in axes.y {
                for &x in axes.x {
                    let p = prior.point([x, y, z, t]);
                    let mut turb = [0.0; 3];
                    for (q, s) in obs.iter().zip(&scaled) {
                        let r = prior.correlation(&p, q);
                        for (c, row) in r.iter().enumerate() {
                            turb[c] += row[0] * s[0] + row[1] * s[1] + row[2] * s[2];
                        }
                    }
                    out.push(std::array::from_fn(|c| uniform[c] + p.sigma[c] * turb[c]));
                }
            }
            out
        })
        .collect();
    per_plane.into_iter().flatten().collect()
}

/// Nodes nearer an observation than this (advected frame) get the exact standard deviation
/// in recon.nc, m: the von Karman cusp is within a few grid spacings of it.
pub const EXACT_WITHIN_M: f64 = 40.0;

/// Indices 0, s, 2s, ... and the last of `n`.
fn coarse(n: usize, s: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(s.max(1)).collect();
    if v.last() != Some(&(n.saturating_sub(1))) && n > 0 {
        v.push(n - 1);
    }
    v
}

/// Where `i` falls between the coarse nodes: (lower slot, weight of the upper).
fn bracket(nodes: &[usize], i: usize) -> (usize, f64) {
    let k = nodes.partition_point(|&c| c <= i).saturating_sub(1);
    if k + 1 >= nodes.len() {
        return (nodes.len() - 1, 0.0);
    }
    let (a, b) = (nodes[k], nodes[k + 1]);
    (k, (i - a) as f64 / (b - a) as f64)
}

/// The posterior standard deviation at every node of `axes`, in node order: exact (as
/// [`Posterior::std`] with `local` observations) on every `std_stride`-th node of x and y
/// (and the last) and at every node within `exact_within` m of an observation in the
/// advected frame, bilinear between the others.
pub fn std_on_grid(
    post: &Posterior,
    axes: GridAxes,
    local: usize,
    std_stride: usize,
    exact_within: f64,
) -> Vec<[f64; 3]> {
    let (cx, cy) = (
        coarse(axes.x.len(), std_stride),
        coarse(axes.y.len(), std_stride),
    );
    let planes = axes.planes();
    let coarse_points: Vec<[f64; 4]> = planes
        .iter()
        .flat_map(|&(z, t)| {
            let (cx, cy) = (&cx, &cy);
            cy.iter()
                .flat_map(move |&j| cx.iter().map(move |&i| [axes.x[i], axes.y[j], z, t]))
        })
        .collect();
    let at_coarse = post.std(&coarse_points, local);
    let per_plane = cx.len() * cy.len();
    let xb: Vec<(usize, f64)> = (0..axes.x.len()).map(|i| bracket(&cx, i)).collect();
    let yb: Vec<(usize, f64)> = (0..axes.y.len()).map(|j| bracket(&cy, j)).collect();
    let mut out = Vec::with_capacity(axes.len());
    for plane in at_coarse.chunks_exact(per_plane) {
        let node = |i: usize, j: usize| plane[j * cx.len() + i];
        for &(j, wy) in &yb {
            let j1 = (j + 1).min(cy.len() - 1);
            for &(i, wx) in &xb {
                let i1 = (i + 1).min(cx.len() - 1);
                let (a, b, c, d) = (node(i, j), node(i1, j), node(i, j1), node(i1, j1));
                out.push(std::array::from_fn(|k| {
                    (1.0 - wy) * ((1.0 - wx) * a[k] + wx * b[k])
                        + wy * ((1.0 - wx) * c[k] + wx * d[k])
                }));
            }
        }
    }
    let nodes: Vec<[f64; 4]> = axes
        .t
        .iter()
        .flat_map(|&t| {
            axes.z.iter().flat_map(move |&z| {
                axes.y
                    .iter()
                    .flat_map(move |&y| axes.x.iter().map(move |&x| [x, y, z, t]))
            })
        })
        .collect();
    // The observations at their advected positions (time 0 of the advected frame).
    let (obs, _) = post.weights();
    let tracks: Vec<[f64; 4]> = obs
        .iter()
        .map(|q| [q.advected[0], q.advected[1], q.height, 0.0])
        .collect();
    let near = near_tracks(&nodes, &tracks, post.prior.advection, exact_within);
    let idx: Vec<usize> = (0..nodes.len()).filter(|&i| near[i]).collect();
    let pts: Vec<[f64; 4]> = idx.iter().map(|&i| nodes[i]).collect();
    for (i, s) in idx.into_iter().zip(post.std(&pts, local)) {
        out[i] = s;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::fit::{Conditioning, MeanBasis};
    use super::super::prior::{Prior, PriorParams, SigmaProfile};
    use super::*;

    fn posterior() -> Posterior {
        let prior = Prior::new(
            PriorParams {
                length_scale: 80.0,
                sigma_scale: 1.0,
                vertical_sigma_scale: 1.0,
                layer_fraction: 0.3,
                layer_time_scale: 120.0,
                layer_height_scale: 50.0,
                layer_shape: crate::oi::prior::LayerShape::Exponential,
                gust_sigma: 0.2,
                gust_time_scale: 60.0,
                noise_scale: 1.0,
                vertical_noise_scale: 1.0,
                vehicle_bias: 0.1,
                vertical_vehicle_bias: 0.05,
            },
            SigmaProfile {
                heights: vec![0.0, 200.0],
                horizontal: vec![0.6, 0.4],
                vertical: vec![0.3, 0.25],
            },
            [3.0, 1.0],
            None,
        );
        let mut c = Conditioning::default();
        for i in 0..80 {
            let t = i as f64;
            let h = 5.0 + 2.0 * t;
            c.points.push([30.0 * (t / 9.0).sin(), -10.0, h, t]);
            c.wind.push([
                2.0 + 0.01 * h + 0.4 * (t / 7.0).sin(),
                -1.0,
                0.1 * (t / 5.0).cos(),
            ]);
            c.noise.push([0.05, 0.05, 0.08]);
            c.vehicle.push(i % 2);
        }
        let basis = MeanBasis {
            degree: 3,
            height: [0.0, 200.0],
            vertical: crate::oi::VerticalMean::Fitted,
        };
        Posterior::new(prior, basis, &c).unwrap()
    }

    #[test]
    fn the_grid_mean_equals_the_pointwise_mean_and_the_std_is_exact_on_its_nodes() {
        let post = posterior();
        let x: Vec<f64> = (0..9).map(|i| -30.0 + 6.5 * i as f64).collect();
        let y: Vec<f64> = (0..5).map(|i| -20.0 + 6.5 * i as f64).collect();
        let (z, t) = (vec![20.0, 90.0], vec![10.0, 40.0]);
        let axes = GridAxes {
            x: &x,
            y: &y,
            z: &z,
            t: &t,
        };
        let mut points = Vec::new();
        for &tt in &t {
            for &zz in &z {
                for &yy in &y {
                    for &xx in &x {
                        points.push([xx, yy, zz, tt]);
                    }
                }
            }
        }
        let (fast, slow) = (mean_on_grid(&post, axes), post.mean(&points));
        for (a, b) in fast.iter().zip(&slow) {
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() < 1e-10, "{a:?} vs {b:?}");
            }
        }
        let exact = post.std(&points, usize::MAX);
        let stride1 = std_on_grid(&post, axes, usize::MAX, 1, 0.0);
        let coarse = std_on_grid(&post, axes, usize::MAX, 4, 0.0);
        let refined = std_on_grid(&post, axes, usize::MAX, 4, EXACT_WITHIN_M);
        let (obs, _) = post.weights();
        let tracks: Vec<[f64; 4]> = obs
            .iter()
            .map(|q| [q.advected[0], q.advected[1], q.height, 0.0])
            .collect();
        let near = near_tracks(&points, &tracks, post.prior.advection, EXACT_WITHIN_M);
        assert!(near.iter().any(|&b| b) && !near.iter().all(|&b| b));
        let mut worst: f64 = 0.0;
        for (k, e) in exact.iter().enumerate() {
            let (i, j) = (k % x.len(), (k / x.len()) % y.len());
            let (s, c, r) = (stride1[k], coarse[k], refined[k]);
            for m in 0..3 {
                assert!((s[m] - e[m]).abs() < 1e-12);
                // Nodes 0, 4, 8 of x and 0, 4 of y are computed; the rest interpolated.
                if i % 4 == 0 && j % 4 == 0 || near[k] {
                    assert!((r[m] - e[m]).abs() < 1e-12, "node {k}: {r:?} vs {e:?}");
                } else {
                    assert_eq!(r[m], c[m]);
                    worst = worst.max((r[m] - e[m]).abs() / e[m]);
                }
            }
        }
        assert!(worst < 0.05, "bilinear away from the tracks: {worst}");
    }
}
