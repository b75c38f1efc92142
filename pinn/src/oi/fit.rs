//! The posterior of the optimal interpolation: the prior of [`super::prior`] plus a mean
//! branch in height with a flat prior (universal kriging), conditioned on the observations by
//! one dense Cholesky factorisation; the posterior mean anywhere, its mean part, and its
//! standard deviation from local neighbourhoods.

use rayon::prelude::*;

use super::VerticalMean;
use super::dense::{Cholesky, NotPositiveDefinite};
use super::prior::{Parts, Prior, PriorPoint};
use crate::data::REFERENCE_INSTRUMENT;
use crate::model::legendre_values;

/// The mean branch: a Legendre polynomial of `degree` in height per horizontal component, over
/// `height`, and for U_D the same, a constant or zero. Coefficients are component-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanBasis {
    /// Polynomial degree (3: the cubic the PINN's default mean branch uses).
    pub degree: usize,
    /// Height range the polynomial's argument spans [-1, 1] over, m.
    pub height: [f64; 2],
    /// U_D's branch.
    pub vertical: VerticalMean,
}

/// Height the observations must span per degree of the mean branch's polynomial, m: a mode
/// of degree d varies over about span / d, and over less than a turbulence length scale
/// (about 100 m in the boundary layer) a polynomial fits eddies, not the mean. A hover at one
/// height gets a constant; the paper's profile (1000 m) the full cubic.
pub const HEIGHT_SPAN_PER_DEGREE: f64 = 100.0;

impl MeanBasis {
    /// The basis of `cfg` over the window `height`, its degree lowered to what the `observed`
    /// heights span ([`HEIGHT_SPAN_PER_DEGREE`]).
    pub fn for_observations(
        cfg: &super::OiConfig,
        height: [f64; 2],
        observed: impl Iterator<Item = f64>,
    ) -> Self {
        let (lo, hi) = observed.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
            (lo.min(h), hi.max(h))
        });
        let span = (hi - lo).max(0.0);
        let supported = (span / HEIGHT_SPAN_PER_DEGREE).floor() as usize;
        Self {
            degree: cfg.degree.min(supported),
            height,
            vertical: cfg.vertical_mean,
        }
    }

    /// Coefficients of component `c` (0 U_N, 1 U_E, 2 U_D). The constant is the first
    /// Legendre polynomial, so a component with `k` coefficients takes the first `k` values.
    pub fn count(&self, c: usize) -> usize {
        match (c, self.vertical) {
            (0 | 1, _) | (_, VerticalMean::Fitted) => self.degree + 1,
            (_, VerticalMean::Constant) => 1,
            (_, VerticalMean::Zero) => 0,
        }
    }

    /// Index of component `c`'s first coefficient.
    pub fn offset(&self, c: usize) -> usize {
        (0..c).map(|k| self.count(k)).sum()
    }

    /// The component and polynomial order of coefficient `k`.
    pub fn coefficient(&self, k: usize) -> (usize, usize) {
        let mut c = 0;
        while c < 2 && k >= self.offset(c + 1) {
            c += 1;
        }
        (c, k - self.offset(c))
    }

    /// Coefficients in all.
    pub fn len(&self) -> usize {
        self.offset(3)
    }

    /// Always false: a basis has at least the horizontal constants.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The polynomial values at `height`.
    pub fn values(&self, height: f64) -> Vec<f64> {
        let [lo, hi] = self.height;
        let zeta = 2.0 * (height - lo) / (hi - lo).max(1e-9) - 1.0;
        legendre_values(zeta, self.degree)
    }

    /// The branch (U_N, U_E, U_D) at `height` with coefficients `beta`.
    pub fn eval(&self, beta: &[f64], height: f64) -> [f64; 3] {
        let v = self.values(height);
        std::array::from_fn(|c| {
            let o = self.offset(c);
            (0..self.count(c)).map(|a| v[a] * beta[o + a]).sum()
        })
    }

    /// Writes the design of the observation at `height` (row `3 j + c` of a column-major
    /// matrix with `rows` rows) into `z`.
    fn fill_design(&self, z: &mut [f64], rows: usize, j: usize, height: f64) {
        let v = self.values(height);
        for c in 0..3 {
            let o = self.offset(c);
            for (a, &val) in v.iter().take(self.count(c)).enumerate() {
                z[(o + a) * rows + 3 * j + c] = val;
            }
        }
    }
}

/// What the interpolation conditions on: points (north, east, height, t), the observed wind
/// (U_N, U_E, U_D) there and each component's noise standard deviation, m/s.
#[derive(Clone, Debug, Default)]
pub struct Conditioning {
    /// Points.
    pub points: Vec<[f64; 4]>,
    /// Observed wind.
    pub wind: Vec<[f64; 3]>,
    /// Noise 1-sigma (the estimator's own, before the prior's noise scale).
    pub noise: Vec<[f64; 3]>,
    /// The vehicle of each observation: with [`PriorParams::bias_variances`] nonzero, the
    /// errors of one vehicle's observations share a constant part.
    ///
    /// [`PriorParams::bias_variances`]: super::prior::PriorParams::bias_variances
    pub vehicle: Vec<u32>,
}

/// The prior conditioned on observations.
pub struct Posterior {
    /// The prior.
    pub prior: Prior,
    /// The mean branch.
    pub basis: MeanBasis,
    obs: Vec<PriorPoint>,
    heights: Vec<f64>,
    noise_var: Vec<f64>,
    vehicle: Vec<u32>,
    /// K^-1 (y - H beta), 3 per observation.
    alpha: Vec<f64>,
    /// Mean-branch coefficients, component-major.
    pub beta: Vec<f64>,
    /// Their covariance (H^T K^-1 H)^-1, column-major.
    beta_cov: Vec<f64>,
    /// The restricted log likelihood of the observations under the prior.
    pub reml: f64,
}

/// Fills the 3n x 3n column-major covariance of `pts` (prior plus the observation error: the
/// diagonal noise, and each vehicle's constant bias shared by its observations, `vehicle[i]`
/// observation `i`'s).
pub fn covariance(
    prior: &Prior,
    pts: &[PriorPoint],
    noise_var: &[f64],
    vehicle: &[u32],
    parallel: bool,
) -> Vec<f64> {
    let n = 3 * pts.len();
    let bias = prior.params.bias_variances();
    let biased = bias.iter().any(|b| *b > 0.0);
    let mut k = vec![0.0; n * n];
    let fill = |(col_obs, cols): (usize, &mut [f64])| {
        let q = &pts[col_obs];
        for (row_obs, p) in pts.iter().enumerate() {
            let b = prior.block(p, q, Parts::All);
            let same = biased
                && vehicle[row_obs] == vehicle[col_obs]
                && vehicle[row_obs] != REFERENCE_INSTRUMENT;
            for (jb, col) in cols.chunks_exact_mut(n).enumerate() {
                for (ia, row) in b.iter().enumerate() {
                    col[3 * row_obs + ia] = row[jb];
                }
                if same {
                    col[3 * row_obs + jb] += bias[jb];
                }
            }
        }
        for jb in 0..3 {
            cols[jb * n + 3 * col_obs + jb] += noise_var[3 * col_obs + jb];
        }
    };
    if parallel {
        k.par_chunks_mut(3 * n).enumerate().for_each(fill);
    } else {
        k.chunks_mut(3 * n).enumerate().for_each(fill);
    }
    k
}

impl Posterior {
    /// Conditions `prior` with mean branch `basis` on `data`.
    pub fn new(
        prior: Prior,
        basis: MeanBasis,
        data: &Conditioning,
    ) -> Result<Self, NotPositiveDefinite> {
        let obs: Vec<PriorPoint> = data.points.iter().map(|&p| prior.point(p)).collect();
        let heights: Vec<f64> = data.points.iter().map(|p| p[2]).collect();
        let nu = prior.params.noise_scales();
        // A reference instrument's 1-sigma is its own; the scales are the estimator's.
        let noise_var: Vec<f64> = data
            .noise
            .iter()
            .zip(&data.vehicle)
            .flat_map(|(s, &v)| {
                let scale = |c: usize| {
                    if v == REFERENCE_INSTRUMENT {
                        1.0
                    } else {
                        nu[c]
                    }
                };
                std::array::from_fn::<f64, 3, _>(|c| (scale(c) * s[c]).powi(2))
            })
            .collect();
        assert_eq!(
            data.vehicle.len(),
            obs.len(),
            "one vehicle per conditioned observation"
        );
        let n = 3 * obs.len();
        let k = covariance(&prior, &obs, &noise_var, &data.vehicle, true);
        let chol = Cholesky::new(&k, n)?;
        drop(k);
        let np = basis.len();
        // Z = L^-1 H, b = L^-1 y.
        let mut z = vec![0.0; n * np];
        for (j, &h) in heights.iter().enumerate() {
            basis.fill_design(&mut z, n, j, h);
        }
        chol.solve_lower(&mut z);
        let mut b: Vec<f64> = data.wind.iter().flatten().copied().collect();
        chol.solve_lower(&mut b);
        // G = Z^T Z, beta = G^-1 Z^T b.
        let col = |k: usize| &z[k * n..(k + 1) * n];
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let mut g = vec![0.0; np * np];
        for i in 0..np {
            for j in 0..=i {
                let v = dot(col(i), col(j));
                g[j * np + i] = v;
                g[i * np + j] = v;
            }
        }
        let gchol = Cholesky::new(&g, np)?;
        let mut beta: Vec<f64> = (0..np).map(|i| dot(col(i), &b)).collect();
        gchol.solve(&mut beta);
        let mut beta_cov = vec![0.0; np * np];
        for i in 0..np {
            beta_cov[i * np + i] = 1.0;
        }
        gchol.solve(&mut beta_cov);
        let mut r = b;
        for (k, &bk) in beta.iter().enumerate() {
            for (ri, zi) in r.iter_mut().zip(col(k)) {
                *ri -= bk * zi;
            }
        }
        let quad = dot(&r, &r);
        let reml = -0.5
            * (quad
                + chol.log_det()
                + gchol.log_det()
                + (n - np) as f64 * (2.0 * std::f64::consts::PI).ln());
        let mut alpha = r;
        chol.solve_upper(&mut alpha);
        Ok(Self {
            prior,
            basis,
            obs,
            heights,
            noise_var,
            vehicle: data.vehicle.clone(),
            alpha,
            beta,
            beta_cov,
            reml,
        })
    }

    /// The conditioned observations as the prior sees them, and K^-1 (y - H beta) (3 each).
    pub(crate) fn weights(&self) -> (&[PriorPoint], &[f64]) {
        (&self.obs, &self.alpha)
    }

    /// The noise variances (U_N, U_E, U_D) of conditioned observation `i`, m^2/s^2: the
    /// observation's 1-sigma times the prior's noise scales, squared.
    pub fn noise_variance(&self, i: usize) -> [f64; 3] {
        std::array::from_fn(|c| self.noise_var[3 * i + c])
    }

    /// Observations conditioned on.
    pub fn len(&self) -> usize {
        self.obs.len()
    }

    /// True when conditioned on nothing.
    pub fn is_empty(&self) -> bool {
        self.obs.is_empty()
    }

    /// The mean branch at `height` (U_N, U_E, U_D).
    pub fn mean_branch(&self, height: f64) -> [f64; 3] {
        self.basis.eval(&self.beta, height)
    }

    /// The posterior mean at `p` of the prior `parts` plus the mean branch.
    fn mean_with(&self, p: [f64; 4], parts: Parts) -> [f64; 3] {
        let pp = self.prior.point(p);
        let mut out = self.mean_branch(p[2]);
        for (q, a) in self.obs.iter().zip(self.alpha.chunks_exact(3)) {
            let b = self.prior.block(&pp, q, parts);
            for (c, row) in b.iter().enumerate() {
                out[c] += row[0] * a[0] + row[1] * a[1] + row[2] * a[2];
            }
        }
        out
    }

    /// The posterior mean of the full field at `points`.
    pub fn mean(&self, points: &[[f64; 4]]) -> Vec<[f64; 3]> {
        points
            .par_iter()
            .map(|&p| self.mean_with(p, Parts::All))
            .collect()
    }

    /// The posterior mean of the mean part (mean branch plus gust) at `points`: what score (c)
    /// compares with the turbulence-free truth.
    pub fn mean_part(&self, points: &[[f64; 4]]) -> Vec<[f64; 3]> {
        points
            .par_iter()
            .map(|&p| self.mean_with(p, Parts::Gust))
            .collect()
    }

    /// The posterior standard deviation of the full field at `points`, m/s, each from the
    /// `local` observations of largest prior covariance with its block of points (consecutive
    /// points of one height and time share one). Conditioning on a subset can only widen the
    /// posterior, so this is an upper bound on the exact one, equal to it when `local` covers
    /// every observation.
    pub fn std(&self, points: &[[f64; 4]], local: usize) -> Vec<[f64; 3]> {
        let mut blocks: Vec<(usize, usize)> = Vec::new();
        let mut start = 0;
        for i in 1..=points.len() {
            let cut = i == points.len()
                || points[i][2] != points[start][2]
                || points[i][3] != points[start][3]
                || i - start >= 512;
            if cut {
                blocks.push((start, i));
                start = i;
            }
        }
        let parts: Vec<Vec<[f64; 3]>> = blocks
            .par_iter()
            .map(|&(a, b)| self.std_block(&points[a..b], local))
            .collect();
        parts.into_iter().flatten().collect()
    }

    fn std_block(&self, points: &[[f64; 4]], local: usize) -> Vec<[f64; 3]> {
        let centre = {
            let n = points.len() as f64;
            let s = points.iter().fold([0.0; 4], |mut s, p| {
                (0..4).for_each(|k| s[k] += p[k] / n);
                s
            });
            self.prior.point(s)
        };
        // The observations that matter most to the block: largest prior covariance with its
        // centre (trace of the 3 x 3 block).
        let mut rank: Vec<(f64, usize)> = self
            .obs
            .iter()
            .enumerate()
            .map(|(j, q)| {
                let b = self.prior.block(&centre, q, Parts::All);
                (b[0][0] + b[1][1] + b[2][2], j)
            })
            .collect();
        let m = local.min(rank.len()).max(1).min(rank.len());
        if m < rank.len() {
            rank.select_nth_unstable_by(m - 1, |a, b| b.0.total_cmp(&a.0));
        }
        let mut idx: Vec<usize> = rank[..m].iter().map(|r| r.1).collect();
        idx.sort_unstable();
        let pts: Vec<PriorPoint> = idx.iter().map(|&j| self.obs[j]).collect();
        let nv: Vec<f64> = idx
            .iter()
            .flat_map(|&j| self.noise_var[3 * j..3 * j + 3].to_vec())
            .collect();
        let vehicle: Vec<u32> = idx.iter().map(|&j| self.vehicle[j]).collect();
        let n = 3 * pts.len();
        let k = covariance(&self.prior, &pts, &nv, &vehicle, false);
        let Ok(chol) = Cholesky::new_sequential(&k, n) else {
            return vec![[f64::NAN; 3]; points.len()];
        };
        let np = self.basis.len();
        // Every point's 3 columns k_p at once (n x 3P, column-major): the two triangular
        // solves then run as matrix solves.
        let cols = 3 * points.len();
        let mut v = vec![0.0; n * cols];
        for (i, &p) in points.iter().enumerate() {
            let pp = self.prior.point(p);
            for (j, q) in pts.iter().enumerate() {
                let b = self.prior.block(q, &pp, Parts::All);
                for c in 0..3 {
                    let col = &mut v[(3 * i + c) * n..(3 * i + c + 1) * n];
                    for a in 0..3 {
                        col[3 * j + a] = b[a][c];
                    }
                }
            }
        }
        chol.solve_lower(&mut v);
        // Z = L^-1 H_loc (n x np): the mean branch's share R = h_p - H_loc^T K^-1 k_p is then
        // h_p - Z^T (L^-1 k_p), with no second solve per point.
        let mut z = vec![0.0; n * np];
        for (j, &jj) in idx.iter().enumerate() {
            self.basis.fill_design(&mut z, n, j, self.heights[jj]);
        }
        chol.solve_lower(&mut z);
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let coefficients: Vec<(usize, usize)> =
            (0..np).map(|k| self.basis.coefficient(k)).collect();
        points
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let pp = self.prior.point(p);
                let own = self.prior.block(&pp, &pp, Parts::All);
                let hp = self.basis.values(p[2]);
                std::array::from_fn(|c| {
                    let vc = &v[(3 * i + c) * n..(3 * i + c + 1) * n];
                    let reduced = own[c][c] - dot(vc, vc);
                    let r: Vec<f64> = (0..np)
                        .map(|k| {
                            let (kc, ka) = coefficients[k];
                            let own_h = if kc == c { hp[ka] } else { 0.0 };
                            own_h - dot(&z[k * n..(k + 1) * n], vc)
                        })
                        .collect();
                    let mut extra = 0.0;
                    for ra in 0..np {
                        for rb in 0..np {
                            extra += r[ra] * self.beta_cov[rb * np + ra] * r[rb];
                        }
                    }
                    (reduced + extra).max(0.0).sqrt()
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::prior::{PriorParams, SigmaProfile};
    use super::*;

    fn prior() -> Prior {
        Prior::new(
            PriorParams {
                length_scale: 80.0,
                sigma_scale: 1.0,
                vertical_sigma_scale: 1.0,
                layer_fraction: 0.3,
                layer_time_scale: 120.0,
                layer_height_scale: 50.0,
                layer_shape: crate::oi::prior::LayerShape::Exponential,
                gust_sigma: 0.1,
                gust_time_scale: 60.0,
                noise_scale: 1.0,
                vertical_noise_scale: 1.0,
                vehicle_bias: 0.0,
                vertical_vehicle_bias: 0.0,
            },
            SigmaProfile {
                heights: vec![0.0, 1000.0],
                horizontal: vec![0.6, 0.4],
                vertical: vec![0.3, 0.3],
            },
            [3.0, 1.0],
            None,
        )
    }

    fn track(n: usize) -> Conditioning {
        let mut c = Conditioning::default();
        for i in 0..n {
            let t = i as f64;
            c.points
                .push([20.0 * (t / 7.0).sin(), 0.0, 5.0 + 2.5 * t, t]);
            let h = 5.0 + 2.5 * t;
            c.wind.push([
                1.0 + 0.002 * h + 0.3 * (t / 9.0).sin(),
                -0.5,
                0.05 * (t / 5.0).cos(),
            ]);
            c.noise.push([0.05, 0.05, 0.08]);
            c.vehicle.push(0);
        }
        c
    }

    fn basis() -> MeanBasis {
        MeanBasis {
            degree: 3,
            height: [0.0, 1000.0],
            vertical: VerticalMean::Fitted,
        }
    }

    #[test]
    fn local_std_equals_the_exact_one_with_every_observation_and_widens_with_fewer() {
        let data = track(60);
        // With U_D's polynomial, its constant and with it zero (no coefficients for U_D).
        for vertical in [
            VerticalMean::Fitted,
            VerticalMean::Constant,
            VerticalMean::Zero,
        ] {
            let bas = MeanBasis {
                vertical,
                ..basis()
            };
            let post = Posterior::new(prior(), bas, &data).unwrap();
            let pts = [[10.0, 5.0, 60.0, 20.0], [-40.0, 30.0, 60.0, 20.0]];
            let all = post.std(&pts, usize::MAX);
            // The exact posterior variance, by brute force on the joint prior (dense).
            let exact = exact_var(&post, &data, &pts);
            for (a, e) in all.iter().zip(&exact) {
                for c in 0..3 {
                    let e = e[c].sqrt();
                    assert!((a[c] - e).abs() < 1e-6 * e, "{vertical:?}: {a:?} vs {e:?}");
                }
            }
            let few = post.std(&pts, 10);
            for (f, a) in few.iter().zip(&all) {
                for c in 0..3 {
                    assert!(f[c] >= a[c] - 1e-9, "{f:?} < {a:?}");
                }
            }
        }
    }

    #[test]
    fn a_zero_vertical_mean_has_no_vertical_coefficients_and_answers_zero() {
        let data = track(40);
        let bas = MeanBasis {
            vertical: VerticalMean::Zero,
            ..basis()
        };
        let post = Posterior::new(prior(), bas, &data).unwrap();
        assert_eq!(post.beta.len(), 2 * (bas.degree + 1));
        for h in [0.0, 250.0, 900.0] {
            assert_eq!(post.mean_branch(h)[2], 0.0);
        }
        // The field still honours precise observations of U_D: the turbulence carries them.
        let mut precise = data.clone();
        precise.noise.iter_mut().for_each(|s| *s = [1e-3; 3]);
        let post = Posterior::new(prior(), bas, &precise).unwrap();
        for (m, w) in post.mean(&precise.points).iter().zip(&precise.wind) {
            assert!((m[2] - w[2]).abs() < 5e-3, "{m:?} vs {w:?}");
        }
    }

    #[test]
    fn the_mean_branch_degree_follows_the_height_the_observations_span() {
        let cfg = crate::oi::OiConfig::default();
        let degree = |lo: f64, hi: f64| {
            let hs = (0..50).map(|i| lo + (hi - lo) * i as f64 / 49.0);
            MeanBasis::for_observations(&cfg, [0.0, 1010.0], hs).degree
        };
        // A hover at 10 m: one constant, which cannot swing between heights it never saw.
        assert_eq!(degree(9.6, 10.4), 0);
        assert_eq!(degree(10.0, 260.0), 2);
        assert_eq!(degree(5.0, 1003.0), cfg.degree);
        let hover = MeanBasis::for_observations(&cfg, [0.0, 1010.0], [10.0, 10.2].into_iter());
        assert_eq!(hover.len(), 3);
        assert_eq!(hover.height, [0.0, 1010.0]);
    }

    #[test]
    fn a_constant_vertical_mean_is_one_coefficient_the_same_at_every_height() {
        let data = track(40);
        let bas = MeanBasis {
            vertical: VerticalMean::Constant,
            ..basis()
        };
        assert_eq!(bas.len(), 2 * (bas.degree + 1) + 1);
        assert_eq!(bas.coefficient(bas.len() - 1), (2, 0));
        assert_eq!(bas.coefficient(bas.degree + 1), (1, 0));
        let post = Posterior::new(prior(), bas, &data).unwrap();
        let w = post.mean_branch(0.0)[2];
        assert!(w != 0.0);
        for h in [250.0, 900.0] {
            assert_eq!(post.mean_branch(h)[2], w);
        }
        // The horizontal branches are the full polynomial still.
        let fitted = Posterior::new(prior(), basis(), &data).unwrap();
        assert_eq!(post.beta.len() + bas.degree, fitted.beta.len());
    }

    #[test]
    fn with_one_vertical_constant_the_posterior_mean_is_divergence_free() {
        // Equal sigmas in every component and height: each column of the isotropic tensor is
        // then divergence-free, the layers and gust are horizontally uniform, and a mean
        // varying with height only keeps continuity when dU_D/dz = 0.
        let mut pr = prior();
        pr.sigma = SigmaProfile {
            heights: vec![0.0, 1000.0],
            horizontal: vec![0.5, 0.5],
            vertical: vec![0.5, 0.5],
        };
        let mut data = track(40);
        for (p, w) in data.points.iter().zip(&mut data.wind) {
            w[2] += 0.002 * p[2];
        }
        let pts = [
            [5.0, 2.0, 60.0, 20.0],
            [-10.0, 8.0, 40.0, 15.0],
            [0.0, -3.0, 80.0, 30.0],
        ];
        // (|divergence|, sum of its terms' magnitudes) per point, NED: dU_D/dd = -dU_D/dz.
        let divergence = |vertical| {
            let bas = MeanBasis {
                vertical,
                ..basis()
            };
            let post = Posterior::new(pr.clone(), bas, &data).unwrap();
            let step = 0.25;
            pts.map(|p| {
                let d = |axis: usize| {
                    let (mut a, mut b) = (p, p);
                    a[axis] += step;
                    b[axis] -= step;
                    let m = post.mean(&[a, b]);
                    (m[0][axis] - m[1][axis]) / (2.0 * step)
                };
                let terms = [d(0), d(1), -d(2)];
                (
                    terms.iter().sum::<f64>().abs(),
                    terms.iter().map(|t| t.abs()).sum::<f64>(),
                )
            })
        };
        let constant = divergence(VerticalMean::Constant);
        let fitted = divergence(VerticalMean::Fitted);
        for ((dc, sc), (df, _)) in constant.iter().zip(&fitted) {
            assert!(*dc < 0.02 * sc, "constant: divergence {dc} of terms {sc}");
            assert!(*df > 10.0 * dc, "fitted: divergence {df} against {dc}");
        }
    }

    /// Universal-kriging variance with every observation, written out independently as the
    /// kriging system [[K, H], [H^T, 0]] [lambda; mu] = [k_p; h_p] solved by LU:
    /// var = k_pp - k_p^T lambda - h_p^T mu.
    fn exact_var(post: &Posterior, data: &Conditioning, pts: &[[f64; 4]]) -> Vec<[f64; 3]> {
        use faer::linalg::solvers::Solve;
        let pr = &post.prior;
        let obs: Vec<PriorPoint> = data.points.iter().map(|&p| pr.point(p)).collect();
        let n = 3 * obs.len();
        let bas = post.basis;
        let np = bas.len();
        let size = n + np;
        let mut a = faer::Mat::<f64>::zeros(size, size);
        for (i, p) in obs.iter().enumerate() {
            for (j, q) in obs.iter().enumerate() {
                let blk = pr.block(p, q, Parts::All);
                for (ia, row) in blk.iter().enumerate() {
                    for (jb, v) in row.iter().enumerate() {
                        a[(3 * i + ia, 3 * j + jb)] = *v;
                    }
                }
            }
            for c in 0..3 {
                a[(3 * i + c, 3 * i + c)] += data.noise[i][c].powi(2);
                let o = n + bas.offset(c);
                let v = bas.values(data.points[i][2]);
                for (k, v) in v.iter().take(bas.count(c)).enumerate() {
                    a[(3 * i + c, o + k)] = *v;
                    a[(o + k, 3 * i + c)] = *v;
                }
            }
        }
        let lu = a.partial_piv_lu();
        pts.iter()
            .map(|&p| {
                let pp = pr.point(p);
                std::array::from_fn(|c| {
                    let mut rhs = faer::Mat::<f64>::zeros(size, 1);
                    for (j, q) in obs.iter().enumerate() {
                        let blk = pr.block(q, &pp, Parts::All);
                        for ia in 0..3 {
                            rhs[(3 * j + ia, 0)] = blk[ia][c];
                        }
                    }
                    let o = n + bas.offset(c);
                    for (k, v) in bas.values(p[2]).iter().take(bas.count(c)).enumerate() {
                        rhs[(o + k, 0)] = *v;
                    }
                    let sol = lu.solve(&rhs);
                    let own = pr.block(&pp, &pp, Parts::All)[c][c];
                    own - (0..size).map(|r| rhs[(r, 0)] * sol[(r, 0)]).sum::<f64>()
                })
            })
            .collect()
    }

    #[test]
    fn the_posterior_mean_reproduces_precise_observations() {
        let mut data = track(40);
        data.noise.iter_mut().for_each(|s| *s = [1e-3; 3]);
        let post = Posterior::new(prior(), basis(), &data).unwrap();
        let at = post.mean(&data.points);
        for (m, w) in at.iter().zip(&data.wind) {
            for c in 0..3 {
                assert!((m[c] - w[c]).abs() < 5e-3, "{m:?} vs {w:?}");
            }
        }
    }
}
