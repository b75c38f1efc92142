//! The mean wind of the paper (Section 2.3): power-law shear, linear veer and a sinusoidal gust,
//! in NED components, with its time integral for Taylor advection; and a fast height table.

use std::f64::consts::PI;

use super::WindNed;
use super::config::MeanWindConfig;

/// The analytic mean wind. Direction is where the wind blows FROM (meteorological):
/// U_N = -U_eff cos(gamma), U_E = -U_eff sin(gamma), U_D = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanWind {
    u_ref: f64,
    z_ref: f64,
    alpha: f64,
    gamma0: f64,
    /// Veer in rad per m.
    veer: f64,
    gust_amplitude: f64,
    /// 2 pi / T_gust, rad/s.
    gust_omega: f64,
}

impl MeanWind {
    /// The mean wind of a (validated) config.
    pub fn new(cfg: &MeanWindConfig) -> Self {
        Self {
            u_ref: cfg.u_ref,
            z_ref: cfg.z_ref,
            alpha: cfg.shear_exponent,
            gamma0: cfg.direction_deg.to_radians(),
            veer: cfg.veer_deg_per_100m.to_radians() / 100.0,
            gust_amplitude: cfg.gust_amplitude,
            gust_omega: 2.0 * PI / cfg.gust_period,
        }
    }

    /// U(z) = U_ref (max(z, z_ref) / z_ref)^alpha, m/s.
    pub fn speed(&self, height: f64) -> f64 {
        self.u_ref * (height.max(self.z_ref) / self.z_ref).powf(self.alpha)
    }

    /// gamma(z) = gamma_0 + kappa_veer z / 100, rad (direction the wind comes from).
    pub fn direction(&self, height: f64) -> f64 {
        self.gamma0 + self.veer * height
    }

    /// The gust term Delta_U sin(2 pi t / T_gust), m/s.
    pub fn gust(&self, t: f64) -> f64 {
        self.gust_amplitude * (self.gust_omega * t).sin()
    }

    /// Integral of the gust term from 0 to t, m.
    pub fn gust_integral(&self, t: f64) -> f64 {
        self.gust_amplitude * (1.0 - (self.gust_omega * t).cos()) / self.gust_omega
    }

    /// Gust period T_gust, s.
    pub fn gust_period(&self) -> f64 {
        2.0 * PI / self.gust_omega
    }

    /// U_eff(z, t) = U(z) + Delta_U sin(2 pi t / T_gust), m/s.
    pub fn effective_speed(&self, height: f64, t: f64) -> f64 {
        self.speed(height) + self.gust(t)
    }

    /// Mean wind vector (U_N, U_E, 0) at `height` and `t`.
    pub fn at(&self, height: f64, t: f64) -> WindNed<f64> {
        let u = self.effective_speed(height, t);
        let g = self.direction(height);
        WindNed::new(-u * g.cos(), -u * g.sin(), 0.0)
    }

    /// Horizontal distance (north, east) the air at `height` has travelled from time 0 to `t`:
    /// the integral of the mean wind. For a steady wind this is exactly U t (the paper's x - U t).
    pub fn displacement(&self, height: f64, t: f64) -> [f64; 2] {
        let s = self.speed(height) * t + self.gust_integral(t);
        let g = self.direction(height);
        [-s * g.cos(), -s * g.sin()]
    }

    /// The wind speed 20 ft above ground (the MIL profile's u20), without the gust.
    pub fn u20(&self) -> f64 {
        self.speed(super::spectrum::U20_HEIGHT_M)
    }

    fn shape(&self, z: f64) -> [f64; 4] {
        let u = self.speed(z);
        let (s, c) = self.direction(z).sin_cos();
        [-u * c, -u * s, -c, -s]
    }

    /// d/dz of [`Self::shape`], one-sided from above when `from_above`, else from below
    /// (the power law has a kink at z_ref).
    fn shape_slope(&self, z: f64, from_above: bool) -> [f64; 4] {
        let u = self.speed(z);
        let du = if z > self.z_ref || (z == self.z_ref && from_above) {
            self.alpha * u / z
        } else {
            0.0
        };
        let (s, c) = self.direction(z).sin_cos();
        let k = self.veer;
        [-du * c + u * k * s, -du * s - u * k * c, k * s, -k * c]
    }
}

/// Node spacing of [`MeanTable`] is at most this, m.
const TABLE_MAX_STEP: f64 = 1.0;

/// Nodes per gust period of the gust table (Hermite error on sin and cos: (2 pi / N)^4 / 384 < 4e-12).
const GUST_NODES: usize = 1024;

/// The mean wind tabulated over height with cubic Hermite segments, so sampling needs no
/// transcendental function per point.
///
/// Each segment interpolates four height profiles, A_N = -U cos(gamma), A_E = -U sin(gamma),
/// C = -cos(gamma), S = -sin(gamma), so that U_N = A_N + g(t) C and the advection displacement is
/// A_N t + G(t) C (g the gust, G its integral). z_ref is a node, so the power law's kink falls on a
/// segment boundary. Error bound (h <= 1 m): h^4 / 384 max |f''''|, below 2e-6 m/s for every regime
/// of DESIGN.md; outside [0, top] the analytic formulas are used.
#[derive(Clone, Debug)]
pub struct MeanTable {
    step: f64,
    inv_step: f64,
    top: f64,
    /// Per segment, per profile, cubic coefficients in s = (z - z_j) / step: c0 + s(c1 + s(c2 + s c3)).
    segments: Vec<[[f64; 4]; 4]>,
    /// 1 / T_gust, 1/s.
    inv_period: f64,
    /// Delta_U and Delta_U T_gust / (2 pi): the gust is amp * sin(phase), its integral int_amp (1 - cos(phase)).
    gust_amp: f64,
    gust_int_amp: f64,
    /// Per node j of one period: [sin, cos] at phase 2 pi j / N.
    gust_nodes: Vec<[f64; 2]>,
}

impl MeanTable {
    /// Tabulates `mean` from 0 to `top` metres.
    pub fn new(mean: &MeanWind, top: f64) -> Self {
        // Make z_ref a node: an integer number of steps up to it.
        let per_ref = (mean.z_ref / TABLE_MAX_STEP).ceil().max(1.0);
        let step = mean.z_ref / per_ref;
        let n = (top / step).ceil().max(1.0) as usize;
        let segments = (0..n)
            .map(|j| {
                let (z0, z1) = (j as f64 * step, (j + 1) as f64 * step);
                let (y0, y1) = (mean.shape(z0), mean.shape(z1));
                let (d0, d1) = (mean.shape_slope(z0, true), mean.shape_slope(z1, false));
                std::array::from_fn(|p| {
                    let (m0, m1) = (d0[p] * step, d1[p] * step);
                    let c2 = 3.0 * (y1[p] - y0[p]) - 2.0 * m0 - m1;
                    let c3 = 2.0 * (y0[p] - y1[p]) + m0 + m1;
                    [y0[p], m0, c2, c3]
                })
            })
            .collect();
        let gust_nodes = (0..=GUST_NODES)
            .map(|j| {
                let (s, c) = (2.0 * PI * j as f64 / GUST_NODES as f64).sin_cos();
                [s, c]
            })
            .collect();
        Self {
            step,
            inv_step: 1.0 / step,
            top: n as f64 * step,
            segments,
            inv_period: 1.0 / mean.gust_period(),
            gust_amp: mean.gust_amplitude,
            gust_int_amp: mean.gust_amplitude / mean.gust_omega,
            gust_nodes,
        }
    }

    /// The gust term and its time integral, (Delta_U sin(w t), Delta_U (1 - cos(w t)) / w), from a
    /// periodic Hermite table: no transcendental function per call.
    #[inline]
    pub fn gust_terms(&self, t: f64) -> (f64, f64) {
        let cycles = t * self.inv_period;
        let frac = cycles - super::grid::floor_i64(cycles) as f64;
        let u = frac * GUST_NODES as f64;
        let j = super::grid::cell_index(u, GUST_NODES - 1);
        let s = u - j as f64;
        let (a, b) = (self.gust_nodes[j], self.gust_nodes[j + 1]);
        // d/dphase sin = cos, d/dphase cos = -sin; Hermite in s with step h = 2 pi / N.
        let h = 2.0 * PI / GUST_NODES as f64;
        let hermite = |y0: f64, y1: f64, d0: f64, d1: f64| {
            let (m0, m1) = (d0 * h, d1 * h);
            let c2 = 3.0 * (y1 - y0) - 2.0 * m0 - m1;
            let c3 = 2.0 * (y0 - y1) + m0 + m1;
            y0 + s * (m0 + s * (c2 + s * c3))
        };
        let sin = hermite(a[0], b[0], a[1], b[1]);
        let cos = hermite(a[1], b[1], -a[0], -b[0]);
        (self.gust_amp * sin, self.gust_int_amp * (1.0 - cos))
    }

    /// The four profiles [A_N, A_E, C, S] at `height`, or `None` outside the table.
    #[inline]
    pub fn profiles(&self, height: f64) -> Option<[f64; 4]> {
        if !(height >= 0.0 && height <= self.top) {
            return None;
        }
        let u = height * self.inv_step;
        let j = super::grid::cell_index(u, self.segments.len() - 1);
        let s = u - j as f64;
        let seg = &self.segments[j];
        Some(std::array::from_fn(|p| {
            let c = seg[p];
            c[0] + s * (c[1] + s * (c[2] + s * c[3]))
        }))
    }

    /// Node spacing, m.
    pub fn step(&self) -> f64 {
        self.step
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> MeanWindConfig {
        MeanWindConfig {
            u_ref: 7.0,
            z_ref: 10.0,
            shear_exponent: 0.3,
            direction_deg: 230.0,
            veer_deg_per_100m: 5.0,
            gust_amplitude: 0.7,
            gust_period: 60.0,
        }
    }

    #[test]
    fn table_matches_formulas() {
        let m = MeanWind::new(&cfg());
        let table = MeanTable::new(&m, 1010.0);
        let mut worst: f64 = 0.0;
        for i in 0..=101_000 {
            let z = i as f64 * 0.01;
            let p = table.profiles(z).expect("inside table");
            let exact = m.shape(z);
            for k in 0..4 {
                worst = worst.max((p[k] - exact[k]).abs());
            }
        }
        assert!(worst < 2e-6, "worst table error {worst}");
        assert!(table.profiles(-0.1).is_none());
        assert!(table.profiles(1e4).is_none());
        let mut worst_gust: f64 = 0.0;
        for i in 0..200_000 {
            let t = i as f64 * 0.0123 - 5.0;
            let (g, gi) = table.gust_terms(t);
            worst_gust = worst_gust
                .max((g - m.gust(t)).abs())
                .max((gi - m.gust_integral(t)).abs());
        }
        assert!(worst_gust < 1e-9, "worst gust table error {worst_gust}");
    }

    #[test]
    fn displacement_is_integral_of_wind() {
        let m = MeanWind::new(&cfg());
        let (z, t, dt) = (300.0, 137.0, 1e-3);
        let n = (t / dt) as usize;
        let (mut dn, mut de) = (0.0, 0.0);
        for i in 0..n {
            let w = m.at(z, (i as f64 + 0.5) * dt);
            dn += w.n * dt;
            de += w.e * dt;
        }
        let d = m.displacement(z, t);
        assert!(
            (d[0] - dn).abs() < 1e-6 && (d[1] - de).abs() < 1e-6,
            "{d:?} vs {dn} {de}"
        );
    }
}
