//! The joint least-squares fit of thrust scale, drag per unit mass and a slowly varying wind,
//! for one motor lag: Levenberg-Marquardt on the acceleration residuals.
//!
//! Per sample, in NED, with `V = v - w(t)` the airspeed:
//! `r = a + s T zb / m - g e_D + c |V| V`, `c = (c_xy, c_xy, c_z)`, zero for the model
//! that flew. `T` is the lagged thrust from the logged command with the start airframe, `m`
//! its mass, so `s` is the thrust the vehicle gave over the thrust that model predicts.
//! Each flight has its own wind (flights on other days share the airframe, not the air):
//! `w(t)` is piecewise linear in time between knots `knot_s` apart, each knot a free 3-vector,
//! consecutive knots tied by a weak prior (differences of [`KNOT_STEP_SIGMA`]) so a knot with
//! no samples near it stays defined, plus a linear shear of the horizontal wind with height.
//! Horizontal and vertical residuals are weighted by their own RMS (two rounds).

use super::samples::Sample;
use nalgebra::{DMatrix, DVector};

/// Prior 1-sigma of the wind change between consecutive knots, m/s: weak (a moderate wind's
/// mean changes far less over 10 s), there only to keep knots without samples defined.
pub const KNOT_STEP_SIGMA: f64 = 3.0;

/// The same for the vertical wind, m/s: tighter, since the mean vertical wind barely changes
/// over minutes, and a free vertical wind per knot trades against the vertical drag of the
/// climbs (chosen on the `identification-tuning` seeds: 3, 0.1 and 0.02 m/s tried).
pub const KNOT_STEP_SIGMA_D: f64 = 0.1;

/// Lags over which the residuals' autocorrelation is summed for the sigma inflation (10 s).
const MAX_CORRELATION_LAG: usize = 100;

/// The airframe constants every flight shares, first in `theta`: `[s, c_xy, c_z]`.
pub const N_SHARED: usize = 3;

/// Each flight's own constants, first in its block: the horizontal wind's linear shear with
/// height `[shear_n, shear_e]`; then three wind components per knot.
pub const N_PER_FLIGHT: usize = 2;

/// Jacobian entries per residual: 3 shared constants, the shear, 2 knots x 3 components.
const ROW: usize = N_SHARED + N_PER_FLIGHT + 6;

/// One flight of the vehicle: its samples, its own wind (knots and shear), its place in
/// `theta`. Flights on other days share the airframe, not the wind.
pub struct Flight<'a> {
    pub samples: &'a [Sample],
    /// The samples used (settled).
    pub used: &'a [usize],
    /// Lagged thrust per sample, N.
    pub thrust: Vec<f64>,
    /// Knot times, s, increasing, spanning every used sample.
    pub knots: &'a [f64],
    /// Height the shear is referred to, m.
    pub h_ref: f64,
    /// Index of the flight's first parameter (`shear_n`) in `theta`.
    pub offset: usize,
}

impl Flight<'_> {
    /// Knot index and the weight of the next knot at time `t`.
    fn knot(&self, t: f64) -> (usize, f64) {
        let k = self.knots;
        let j = k.partition_point(|&x| x <= t).clamp(1, k.len() - 1) - 1;
        let u = ((t - k[j]) / (k[j + 1] - k[j])).clamp(0.0, 1.0);
        (j, u)
    }

    /// Index in `theta` of component `axis` of knot `j`.
    pub fn knot_index(&self, j: usize, axis: usize) -> usize {
        self.offset + N_PER_FLIGHT + 3 * j + axis
    }

    /// Parameters of this flight (shear and knots).
    pub fn n_params(&self) -> usize {
        N_PER_FLIGHT + 3 * self.knots.len()
    }

    /// The fitted wind at sample `i`, NED, m/s.
    pub fn wind(&self, theta: &DVector<f64>, i: usize) -> [f64; 3] {
        let s = &self.samples[i];
        self.wind_between(theta, self.knot(s.t), s.height - self.h_ref)
    }

    /// The wind between knots `j` and `j + 1` at weight `u` of the next, `dh` above `h_ref`.
    fn wind_between(&self, theta: &DVector<f64>, (j, u): (usize, f64), dh: f64) -> [f64; 3] {
        std::array::from_fn(|axis| {
            let shear = if axis < 2 {
                dh * theta[self.offset + axis]
            } else {
                0.0
            };
            (1.0 - u) * theta[self.knot_index(j, axis)]
                + u * theta[self.knot_index(j + 1, axis)]
                + shear
        })
    }
}

/// What the fit works on.
pub struct Problem<'a> {
    pub flights: &'a [Flight<'a>],
    pub mass: f64,
    pub gravity: f64,
}

/// A converged fit.
#[derive(Clone, Debug)]
pub struct Fit {
    /// `[s, c_xy, c_z]`, then per flight `[shear_n, shear_e, w_0n, w_0e, w_0d, w_1n, ...]`.
    pub theta: DVector<f64>,
    /// Weighted sum of squared residuals (with the weights the fit used).
    pub cost: f64,
    /// Covariance of `theta` from the weighted normal equations.
    pub covariance: DMatrix<f64>,
    /// Residual RMS per axis, m/s^2.
    pub rms: [f64; 3],
    /// The per-axis residual 1-sigma the weights were (horizontal, vertical), m/s^2.
    pub sigma: [f64; 2],
    /// Variance inflation for the residuals' correlation in time (1 when white).
    pub inflation: f64,
}

impl Problem<'_> {
    pub fn n_params(&self) -> usize {
        N_SHARED + self.flights.iter().map(Flight::n_params).sum::<usize>()
    }

    /// Residual of sample `i` of flight `f` and its Jacobian entries `(column, d r / d theta)`
    /// per axis.
    fn residual(
        &self,
        theta: &DVector<f64>,
        f: &Flight,
        i: usize,
        jac: &mut [[(usize, f64); ROW]; 3],
    ) -> [f64; 3] {
        let s = &f.samples[i];
        let (j, u) = f.knot(s.t);
        let dh = s.height - f.h_ref;
        let w = f.wind_between(theta, (j, u), dh);
        let v: [f64; 3] = std::array::from_fn(|k| s.vel[k] - w[k]);
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-6);
        let c = [theta[1], theta[1], theta[2]];
        let thrust_per_mass = f.thrust[i] / self.mass;
        let mut r = [0.0; 3];
        for a in 0..3 {
            let gravity = if a == 2 { self.gravity } else { 0.0 };
            r[a] = s.acc[a] + theta[0] * thrust_per_mass * s.zb[a] - gravity + c[a] * speed * v[a];
            let row = &mut jac[a];
            row[0] = (0, thrust_per_mass * s.zb[a]);
            row[1] = (1, if a < 2 { speed * v[a] } else { 0.0 });
            row[2] = (2, if a == 2 { speed * v[a] } else { 0.0 });
            for b in 0..3 {
                // d r_a / d V_b = c_a (|V| delta_ab + V_a V_b / |V|); dV / dw = -1.
                let delta = if a == b { speed } else { 0.0 };
                let d = -c[a] * (delta + v[a] * v[b] / speed);
                if b < 2 {
                    row[N_SHARED + b] = (f.offset + b, dh * d);
                }
                let k = N_SHARED + N_PER_FLIGHT;
                row[k + b] = (f.knot_index(j, b), (1.0 - u) * d);
                row[k + 3 + b] = (f.knot_index(j + 1, b), u * d);
            }
        }
        r
    }

    /// Normal equations `H = J^T W J` (with the knot prior), gradient `J^T W r` and cost.
    fn normal(&self, theta: &DVector<f64>, weight: [f64; 2]) -> (DMatrix<f64>, DVector<f64>, f64) {
        let p = self.n_params();
        let mut h = DMatrix::<f64>::zeros(p, p);
        let mut g = DVector::<f64>::zeros(p);
        let mut cost = 0.0;
        let mut jac = [[(0usize, 0.0f64); ROW]; 3];
        for f in self.flights {
            for &i in f.used {
                let r = self.residual(theta, f, i, &mut jac);
                for a in 0..3 {
                    let wa = weight[usize::from(a == 2)];
                    cost += wa * r[a] * r[a];
                    for &(ci, vi) in &jac[a] {
                        g[ci] += wa * vi * r[a];
                        for &(cj, vj) in &jac[a] {
                            h[(ci, cj)] += wa * vi * vj;
                        }
                    }
                }
            }
            for k in 0..f.knots.len() - 1 {
                for a in 0..3 {
                    let step = if a == 2 {
                        KNOT_STEP_SIGMA_D
                    } else {
                        KNOT_STEP_SIGMA
                    };
                    let prior = 1.0 / (step * step);
                    let (x, y) = (f.knot_index(k, a), f.knot_index(k + 1, a));
                    let d = theta[y] - theta[x];
                    cost += prior * d * d;
                    g[x] -= prior * d;
                    g[y] += prior * d;
                    h[(x, x)] += prior;
                    h[(y, y)] += prior;
                    h[(x, y)] -= prior;
                    h[(y, x)] -= prior;
                }
            }
        }
        (h, g, cost)
    }

    /// Levenberg-Marquardt from `theta` with fixed weights `1 / sigma^2`; the parameters and
    /// their cost.
    fn solve(&self, mut theta: DVector<f64>, weight: [f64; 2]) -> Option<(DVector<f64>, f64)> {
        let mut lambda = 1e-3;
        let (mut h, mut g, mut cost) = self.normal(&theta, weight);
        for _ in 0..100 {
            let mut damped = h.clone();
            for k in 0..damped.nrows() {
                damped[(k, k)] *= 1.0 + lambda;
            }
            let step = damped.cholesky()?.solve(&(-&g));
            let trial = &theta + &step;
            let (h2, g2, c2) = self.normal(&trial, weight);
            if c2.is_finite() && c2 <= cost {
                let converged = (cost - c2) <= 1e-10 * cost;
                (theta, h, g, cost) = (trial, h2, g2, c2);
                lambda = (lambda / 3.0).max(1e-9);
                if converged {
                    break;
                }
            } else {
                lambda *= 4.0;
                if lambda > 1e8 {
                    break;
                }
            }
        }
        Some((theta, cost))
    }

    /// Residual RMS per axis and the variance inflation of correlated residuals at `theta`:
    /// `1 + 2 sum_k rho_k` over lags up to [`MAX_CORRELATION_LAG`] (stopping at the first
    /// negative `rho_k`), the mean over the axes; `rho_k` within contiguous samples of one
    /// flight only.
    fn residual_stats(&self, theta: &DVector<f64>) -> ([f64; 3], f64) {
        let mut jac = [[(0usize, 0.0f64); ROW]; 3];
        let rs: Vec<Vec<(usize, [f64; 3])>> = self
            .flights
            .iter()
            .map(|f| {
                f.used
                    .iter()
                    .map(|&i| (i, self.residual(theta, f, i, &mut jac)))
                    .collect()
            })
            .collect();
        let n = rs.iter().map(Vec::len).sum::<usize>().max(1) as f64;
        let rms = std::array::from_fn(|a| {
            (rs.iter().flatten().map(|(_, r)| r[a] * r[a]).sum::<f64>() / n).sqrt()
        });
        let longest = rs.iter().map(Vec::len).max().unwrap_or(0);
        let mut inflation = 0.0;
        for (a, rms_a) in rms.iter().enumerate() {
            let den = rms_a * rms_a * n;
            let mut sum = 0.0;
            for lag in 1..=MAX_CORRELATION_LAG.min(longest.saturating_sub(1)) {
                let num: f64 = self
                    .flights
                    .iter()
                    .zip(&rs)
                    .map(|(f, r)| {
                        r.iter()
                            .zip(r.get(lag..).unwrap_or(&[]))
                            .filter(|(x, y)| y.0 == x.0 + lag && f.samples[y.0].since_start >= lag)
                            .map(|(x, y)| x.1[a] * y.1[a])
                            .sum::<f64>()
                    })
                    .sum();
                let rho = if den > 0.0 { num / den } else { 0.0 };
                if rho < 0.0 {
                    break;
                }
                sum += rho;
            }
            inflation += (1.0 + 2.0 * sum) / 3.0;
        }
        (rms, inflation)
    }

    /// The fit from `theta`: `weights` given (horizontal, vertical residual sigma) or, if
    /// `None`, estimated from the residuals in two rounds.
    pub fn fit(&self, theta: DVector<f64>, sigma: Option<[f64; 2]>) -> Option<Fit> {
        let to_weight = |s: [f64; 2]| s.map(|x| 1.0 / (x * x));
        let (mut theta, mut sigma_used) = (theta, sigma.unwrap_or([1.0, 1.0]));
        let rounds = if sigma.is_some() { 1 } else { 3 };
        let mut cost = f64::NAN;
        for round in 0..rounds {
            (theta, cost) = self.solve(theta, to_weight(sigma_used))?;
            if sigma.is_none() && round + 1 < rounds {
                let (rms, _) = self.residual_stats(&theta);
                sigma_used = [rms[0].hypot(rms[1]) / 2f64.sqrt(), rms[2]].map(|x| x.max(1e-6));
            }
        }
        let (h, _, _) = self.normal(&theta, to_weight(sigma_used));
        let covariance = h.try_inverse()?;
        let (rms, inflation) = self.residual_stats(&theta);
        Some(Fit {
            theta,
            cost,
            covariance,
            rms,
            sigma: sigma_used,
            inflation,
        })
    }
}
