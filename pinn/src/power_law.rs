//! The paper's mean-wind model as a mean branch M(z): a power law in speed with a linear veer
//! in direction (Section 2.3), its forward with tangents for the network, and the weighted
//! nonlinear least-squares fit through the observations that training starts from.
//!
//! M_N = -U(z) cos gamma(z), M_E = -U(z) sin gamma(z), M_D = w, with U(z) = u_ref
//! (max(z, Z_REF) / Z_REF)^alpha and gamma(z) = gamma_0 + veer z / 1000 m (gamma is where the
//! wind blows FROM, DESIGN.md). Five numbers average the turbulence of a whole column out of
//! the profile, where a cubic in height keeps what bends within it (pinn/docs/defaults.md, "Power-law
//! mean profile"). It is the synthetic truth's own family: a real boundary layer above the
//! surface layer (a low-level jet, an inversion) need not follow it.

use burn::tensor::Tensor;

use crate::model::weighted_least_squares;

/// Reference height of the power law, m: the speed is held constant below it, as the paper's
/// regimes define U_ref at 10 m (DESIGN.md).
pub const Z_REF_M: f64 = 10.0;

/// Veer is carried per this height, so its parameter is of order one for Adam, m.
const VEER_PER_M: f64 = 1000.0;

/// The five parameters, in the order of the branch's parameter tensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLawProfile {
    /// Speed at and below Z_REF_M, m/s.
    pub u_ref: f64,
    /// Shear exponent.
    pub alpha: f64,
    /// Direction the wind comes from at the ground, rad.
    pub gamma0: f64,
    /// Veer, rad per 1000 m of height.
    pub veer_per_km: f64,
    /// The steady vertical wind U_D (positive down), m/s.
    pub u_d: f64,
}

impl PowerLawProfile {
    /// The parameters as the branch's tensor values.
    pub fn to_array(self) -> [f32; 5] {
        [
            self.u_ref,
            self.alpha,
            self.gamma0,
            self.veer_per_km,
            self.u_d,
        ]
        .map(|v| v as f32)
    }

    /// (U_N, U_E, U_D) at `height`, m/s.
    pub fn at(&self, height: f64) -> [f64; 3] {
        let [n, e, _] = self.with_gradient(height)[0];
        [n, e, self.u_d]
    }

    /// The horizontal wind at `height` (index 0, with U_D) and its derivatives by u_ref,
    /// alpha, gamma0 and veer (indices 1..=4; U_D left 0).
    fn with_gradient(&self, height: f64) -> [[f64; 3]; 5] {
        let ln_s = (height.max(Z_REF_M) / Z_REF_M).ln();
        let grow = (self.alpha * ln_s).exp();
        let speed = self.u_ref * grow;
        let (s, c) = (self.gamma0 + self.veer_per_km * height / VEER_PER_M).sin_cos();
        let dz = height / VEER_PER_M;
        [
            [-speed * c, -speed * s, self.u_d],
            [-grow * c, -grow * s, 0.0],
            [-speed * ln_s * c, -speed * ln_s * s, 0.0],
            [speed * s, -speed * c, 0.0],
            [speed * s * dz, -speed * c * dz, 0.0],
        ]
    }

    /// The weighted least-squares profile through observations at `height` (m) of `wind`
    /// (m/s) with per-component `weight`: Levenberg-Marquardt from a start read off the data
    /// (speed and shear from a straight line in log-log, direction from the mean wind, no
    /// veer). None without enough heights above Z_REF_M or with no weight.
    pub fn fit(height: &[f64], wind: &[[f64; 3]], weight: &[[f64; 3]]) -> Option<Self> {
        let rows = || height.iter().zip(wind).zip(weight);
        let w_d: f64 = weight.iter().map(|w| w[2]).sum();
        let u_d = if w_d > 0.0 {
            rows().map(|((_, u), w)| u[2] * w[2]).sum::<f64>() / w_d
        } else {
            0.0
        };
        // Start: ln |U_h| = ln u_ref + alpha ln s over the heights above the kink.
        let loglog: Vec<([f64; 2], f64, f64)> = rows()
            .filter_map(|((&h, u), w)| {
                let speed = u[0].hypot(u[1]);
                (h > Z_REF_M && speed > 0.1)
                    .then(|| ([1.0, (h / Z_REF_M).ln()], speed.ln(), 0.5 * (w[0] + w[1])))
            })
            .collect();
        let line = weighted_least_squares(loglog.iter().map(|(p, y, w)| (&p[..], *y, *w)), 2)?;
        let (mut sn, mut se) = (0.0, 0.0);
        for ((_, u), w) in rows() {
            sn += u[0] * w[0];
            se += u[1] * w[1];
        }
        let mut p = Self {
            u_ref: line[0].exp(),
            alpha: line[1].clamp(0.0, 1.0),
            gamma0: (-se).atan2(-sn),
            veer_per_km: 0.0,
            u_d,
        };
        let cost = |p: &Self| -> f64 {
            rows()
                .map(|((&h, u), w)| {
                    let m = p.with_gradient(h)[0];
                    w[0] * (m[0] - u[0]).powi(2) + w[1] * (m[1] - u[1]).powi(2)
                })
                .sum()
        };
        let mut current = cost(&p);
        let mut damping = 1e-3;
        for _ in 0..200 {
            // Gauss-Newton rows (J, -r, w) for N and E, plus the damping rows.
            let mut lin: Vec<([f64; 4], f64, f64)> = Vec::with_capacity(2 * height.len() + 4);
            let mut diag = [0.0; 4];
            for ((&h, u), w) in rows() {
                let g = p.with_gradient(h);
                for c in 0..2 {
                    let j = [g[1][c], g[2][c], g[3][c], g[4][c]];
                    for (d, jk) in diag.iter_mut().zip(j) {
                        *d += w[c] * jk * jk;
                    }
                    lin.push((j, u[c] - g[0][c], w[c]));
                }
            }
            for (k, d) in diag.iter().enumerate() {
                let mut e = [0.0; 4];
                e[k] = 1.0;
                lin.push((e, 0.0, damping * d.max(1e-12)));
            }
            let step = weighted_least_squares(lin.iter().map(|(j, y, w)| (&j[..], *y, *w)), 4)?;
            let trial = Self {
                u_ref: p.u_ref + step[0],
                alpha: p.alpha + step[1],
                gamma0: p.gamma0 + step[2],
                veer_per_km: p.veer_per_km + step[3],
                u_d,
            };
            let next = cost(&trial);
            if next.is_finite() && next < current {
                let gain = (current - next) / current.max(1e-300);
                p = trial;
                current = next;
                damping = (damping / 3.0).max(1e-12);
                if gain < 1e-12 {
                    break;
                }
            } else {
                damping *= 4.0;
                if damping > 1e12 {
                    break;
                }
            }
        }
        Some(p)
    }
}

/// The branch's output in the network's output units ((M - wind_mean) / wind_scale) and its
/// tangents, [1 + K, N, 3], from the 5 parameters `p` and the standardised height z_s with
/// its tangents [1 + K, N, 1]; `height` is the height scaling (mean, std), m.
pub fn power_law_jet(
    p: Tensor<1>,
    z_s: Tensor<3>,
    height: [f32; 2],
    wind_mean: Tensor<2>,
    wind_scale: Tensor<2>,
) -> Tensor<3> {
    let [k1, n, _] = z_s.dims();
    let param = |i: usize| p.clone().narrow(0, i, 1).reshape([1, 1, 1]);
    let (u_ref, alpha, gamma0, veer, u_d) = (param(0), param(1), param(2), param(3), param(4));
    let h = z_s.clone().narrow(0, 0, 1) * height[1] + height[0];
    let clamped = h.clone().clamp_min(Z_REF_M as f32);
    let speed = u_ref * (alpha.clone() * (clamped.clone() / Z_REF_M as f32).log()).exp();
    let gamma = gamma0 + veer.clone() * h.clone() / VEER_PER_M as f32;
    let (s, c) = (gamma.clone().sin(), gamma.cos());
    let m_d = u_d * h.ones_like();
    let value = Tensor::cat(
        vec![
            speed.clone().neg() * c.clone(),
            speed.clone().neg() * s.clone(),
            m_d,
        ],
        2,
    );
    let mean = wind_mean.reshape([1, 1, 3]);
    let scale = wind_scale.reshape([1, 1, 3]);
    let value = (value - mean) / scale.clone();
    if k1 == 1 {
        return value;
    }
    // dU/dz = alpha U / z above the kink, 0 below; dgamma/dz = veer / 1000 m.
    let above = h.clone().greater_elem(Z_REF_M as f32).float();
    let d_speed = alpha * speed.clone() / clamped * above;
    let d_gamma = veer / VEER_PER_M as f32;
    let dn = d_speed.clone().neg() * c.clone() + speed.clone() * s.clone() * d_gamma.clone();
    let de = d_speed.neg() * s - speed * c * d_gamma;
    let dm_dz = Tensor::cat(vec![dn, de, h.zeros_like()], 2) / scale;
    let dz = z_s.narrow(0, 1, k1 - 1) * height[1];
    let tangents = dm_dz.repeat_dim(0, k1 - 1) * dz.repeat_dim(2, 3);
    debug_assert_eq!(tangents.dims(), [k1 - 1, n, 3]);
    Tensor::cat(vec![value, tangents], 0)
}
