//! The posterior of the optimal interpolation: the prior of [`super::prior`] plus a mean
//! branch in height with a flat prior (universal kriging), conditioned on the observations by
//! one dense Cholesky factorisation; the posterior mean anywhere, its mean part, and its
//! standard deviation from local neighbourhoods.

use rayon::prelude::*;

use super::dense::{Cholesky, NotPositiveDefinite};
use super::prior::{Parts, Prior, PriorPoint};
use crate::data::REFERENCE_INSTRUMENT;
use crate::model::legendre_values;

/// The mean branch: a Legendre polynomial of `degree` in height per horizontal component, over
/// `height`, and for U_D either the same or zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanBasis {
    /// Polynomial degree (3: the cubic the PINN's default mean branch uses).
    pub degree: usize,
    /// Height range the polynomial's argument spans [-1, 1] over, m.
    pub height: [f64; 2],
    /// Whether U_D has the polynomial too; false: its mean is zero, as continuity asks of a
    /// mean that varies with height only above flat ground (dw/dz = 0 with w = 0 there).
    pub vertical: bool,
}

impl MeanBasis {
    /// Components with a polynomial: 3, or 2 (U_N, U_E) when U_D's mean is zero.
    pub fn components(&self) -> usize {
        if self.vertical { 3 } else { 2 }
    }

    /// Coefficients per component.
    pub fn per_component(&self) -> usize {
        self.degree + 1
    }

    /// Coefficients in all.
    pub fn len(&self) -> usize {
        self.components() * self.per_component()
    }

    /// Always false: a basis has at least the constant.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The polynomial values at `height`.
    pub fn values(&self, height: f64) -> Vec<f64> {
        let [lo, hi] = self.height;
        let zeta = 2.0 * (height - lo) / (hi - lo).max(1e-9) - 1.0;
        legendre_values(zeta, self.degree)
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

/// The design row block of one observation: 3 rows (components) by `basis.len()` columns.
fn design(basis: &MeanBasis, height: f64) -> Vec<f64> {
    basis.values(height)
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
        let m = basis.per_component();
        // Z = L^-1 H, b = L^-1 y.
        let mut z = vec![0.0; n * np];
        for (j, &h) in heights.iter().enumerate() {
            let v = design(&basis, h);
            for c in 0..basis.components() {
                for (a, &val) in v.iter().enumerate() {
                    z[(c * m + a) * n + 3 * j + c] = val;
                }
            }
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
        let v = self.basis.values(height);
        let m = self.basis.per_component();
        std::array::from_fn(|c| match c < self.basis.components() {
            true => v
                .iter()
                .enumerate()
                .map(|(a, x)| x * self.beta[c * m + a])
                .sum(),
            false => 0.0,
        })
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
        let mc = self.basis.per_component();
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
            let hv = self.basis.values(self.heights[jj]);
            for c in 0..self.basis.components() {
                for (a, &h) in hv.iter().enumerate() {
                    z[(c * mc + a) * n + 3 * j + c] = h;
                }
            }
        }
        chol.solve_lower(&mut z);
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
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
                            let own_h = if k / mc == c { hp[k % mc] } else { 0.0 };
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
            vertical: true,
        }
    }

    #[test]
    fn local_std_equals_the_exact_one_with_every_observation_and_widens_with_fewer() {
        let data = track(60);
        // With U_D's mean branch and with it zero (no coefficients for U_D).
        for vertical in [true, false] {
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
                    assert!((a[c] - e).abs() < 1e-6 * e, "{vertical}: {a:?} vs {e:?}");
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
            vertical: false,
            ..basis()
        };
        let post = Posterior::new(prior(), bas, &data).unwrap();
        assert_eq!(post.beta.len(), 2 * bas.per_component());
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

    /// Universal-kriging variance with every observation, written out independently as the
    /// kriging system [[K, H], [H^T, 0]] [lambda; mu] = [k_p; h_p] solved by LU:
    /// var = k_pp - k_p^T lambda - h_p^T mu.
    fn exact_var(post: &Posterior, data: &Conditioning, pts: &[[f64; 4]]) -> Vec<[f64; 3]> {
        use faer::linalg::solvers::Solve;
        let pr = &post.prior;
        let obs: Vec<PriorPoint> = data.points.iter().map(|&p| pr.point(p)).collect();
        let n = 3 * obs.len();
        let bas = post.basis;
        let (np, m) = (bas.len(), bas.per_component());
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
                if c >= bas.components() {
                    continue;
                }
                for (k, v) in bas.values(data.points[i][2]).iter().enumerate() {
                    a[(3 * i + c, n + c * m + k)] = *v;
                    a[(n + c * m + k, 3 * i + c)] = *v;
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
                    if c < bas.components() {
                        for (k, v) in bas.values(p[2]).iter().enumerate() {
                            rhs[(n + c * m + k, 0)] = *v;
                        }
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
