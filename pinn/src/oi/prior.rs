//! The Gaussian prior of the optimal interpolation, as a covariance between two points of
//! space and time: von Karman turbulence frozen in the advected frame (the incompressible
//! isotropic tensor, scaled per component by the swarm's sigma profile), horizontally uniform
//! height-correlated layers (eddies larger than the patch), and a uniform gust in time.
//!
//! The mean branch (a polynomial in height) is not in the covariance: it is estimated by
//! generalised least squares alongside ([`super::fit`]).

use serde::{Deserialize, Serialize};

use super::vonkarman::VonKarmanTable;

/// The prior's free constants, estimated from the observations by restricted maximum
/// likelihood ([`super::hyper`]); none is read from the truth's configuration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PriorParams {
    /// L of the von Karman spectrum, m (longitudinal integral scale 0.747 L).
    pub length_scale: f64,
    /// Multiplies the horizontal sigma profile measured from the residuals.
    pub sigma_scale: f64,
    /// Multiplies the vertical one (the layers take part of the horizontal residuals only,
    /// so one scale for both would misplace the vertical level).
    pub vertical_sigma_scale: f64,
    /// Standard deviation of the horizontally uniform layers, as a fraction of the local
    /// horizontal turbulence sigma; their correlation is [`LayerShape`]'s in height times
    /// exp(-|dt| / T) in time.
    pub layer_fraction: f64,
    /// The layers' correlation in height (the configuration's, not estimated: recorded so a
    /// report says which prior it had). Reports from before it had the exponential.
    #[serde(default = "exponential")]
    pub layer_shape: LayerShape,
    /// H of the layers, m: their correlation length in height.
    pub layer_height_scale: f64,
    /// T of the layers, s: an eddy larger than the patch is advected out of it in time;
    /// held for the mission by default, since a joint climb cannot tell T
    /// ([`super::OiConfig::layer_time_scale_s`]).
    pub layer_time_scale: f64,
    /// Standard deviation of the uniform gust on U_N and U_E, m/s.
    pub gust_sigma: f64,
    /// Time scale of the gust's squared-exponential correlation, s.
    pub gust_time_scale: f64,
    /// Multiplies the 1-sigma of every observation on U_N and U_E (the estimator's own, or
    /// [`super::OiConfig::default_noise`] where it gives none).
    pub noise_scale: f64,
    /// The same on U_D (the estimators' vertical error differs from their horizontal one).
    #[serde(default = "one")]
    pub vertical_noise_scale: f64,
    /// Standard deviation of each vehicle's constant error on U_N and U_E, m/s: the part of
    /// an estimate's error its sensors' biases (tilt, accelerometer) hold for the flight.
    /// Zero unless estimated ([`super::OiConfig::vehicle_bias`]).
    #[serde(default)]
    pub vehicle_bias: f64,
    /// The same on U_D.
    #[serde(default)]
    pub vertical_vehicle_bias: f64,
}

fn one() -> f64 {
    1.0
}

/// What a report or configuration from before [`LayerShape`] had.
pub(crate) fn exponential() -> LayerShape {
    LayerShape::Exponential
}

/// The layers' correlation in height at a separation r = |dz| / H ([`PriorParams::layer_shape`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LayerShape {
    /// exp(-r): a profile of the layers is continuous but rough at every scale.
    Exponential,
    /// (1 + r) exp(-r), the Matern 3/2: a profile once differentiable, as the plane mean of
    /// von Karman turbulence is (its spectrum in height falls as k^-11/3: Matern smoothness
    /// 4/3). On each of the 7 tuning seeds the likelihood preferred it to the exponential
    /// (pinn/docs/oi.md).
    Matern32,
}

impl LayerShape {
    /// The correlation at `r` = |dz| / H >= 0.
    #[inline]
    pub fn correlation(self, r: f64) -> f64 {
        match self {
            Self::Exponential => (-r).exp(),
            Self::Matern32 => (1.0 + r) * (-r).exp(),
        }
    }

    /// The text reports print.
    pub fn label(self) -> &'static str {
        match self {
            Self::Exponential => "exponential",
            Self::Matern32 => "matern32",
        }
    }
}

impl PriorParams {
    /// The noise scales per component (U_N, U_E, U_D).
    pub fn noise_scales(&self) -> [f64; 3] {
        [
            self.noise_scale,
            self.noise_scale,
            self.vertical_noise_scale,
        ]
    }

    /// The variances of a vehicle's constant error per component (U_N, U_E, U_D), m^2/s^2.
    pub fn bias_variances(&self) -> [f64; 3] {
        let (h, v) = (self.vehicle_bias, self.vertical_vehicle_bias);
        [h * h, h * h, v * v]
    }
}

/// The turbulence's standard deviation against height, horizontal (U_N, U_E) and vertical,
/// linear between band centres and constant beyond the ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SigmaProfile {
    /// Band-centre heights, m, increasing.
    pub heights: Vec<f64>,
    /// Horizontal sigma per band, m/s.
    pub horizontal: Vec<f64>,
    /// Vertical sigma per band, m/s.
    pub vertical: Vec<f64>,
}

impl SigmaProfile {
    /// (sigma_N, sigma_E, sigma_D) at `height`, m/s.
    pub fn at(&self, height: f64) -> [f64; 3] {
        let h = &self.heights;
        let lerp = |v: &[f64]| match h.len() {
            0 => 0.0,
            _ if height <= h[0] => v[0],
            n if height >= h[n - 1] => v[n - 1],
            _ => {
                let i = h.partition_point(|&z| z <= height);
                let f = (height - h[i - 1]) / (h[i] - h[i - 1]);
                v[i - 1] + f * (v[i] - v[i - 1])
            }
        };
        let (sh, sw) = (lerp(&self.horizontal), lerp(&self.vertical));
        [sh, sh, sw]
    }
}

/// A point as the covariance sees it: its position in the advected frame, its time and the
/// prior sigma there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorPoint {
    /// North, east of the point minus the advection displacement at its time, m.
    pub advected: [f64; 2],
    /// Height above ground, m.
    pub height: f64,
    /// Time, s.
    pub t: f64,
    /// Turbulence sigma (N, E, D) at the height, sigma scale applied, m/s.
    pub sigma: [f64; 3],
}

/// Which parts of the covariance a block holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parts {
    /// Turbulence, layers and gust: the prior of the full field.
    All,
    /// The gust alone: the part of the field the mean score (c) counts with the mean branch.
    Gust,
}

/// The prior covariance: constants, sigma profile and the frozen-turbulence advection.
#[derive(Clone, Debug)]
pub struct Prior {
    /// The estimated constants.
    pub params: PriorParams,
    /// The turbulence sigma profile (before `params.sigma_scale`).
    pub sigma: SigmaProfile,
    /// The advection velocity of the frozen turbulence (north, east), m/s.
    pub advection: [f64; 2],
    /// Periods (north, east) of a periodic box, m; None for the open domain, which is what a
    /// campaign has (a periodic prior folds the advected track into the box: see the docs).
    pub period: Option<[f64; 2]>,
    table: &'static VonKarmanTable,
}

/// Image boxes summed on each side in a periodic prior: images beyond 2 periods are below
/// 1e-3 of the variance for L up to the box size.
const IMAGES: i32 = 2;

impl Prior {
    /// A prior from its parts.
    pub fn new(
        params: PriorParams,
        sigma: SigmaProfile,
        advection: [f64; 2],
        period: Option<[f64; 2]>,
    ) -> Self {
        Self {
            params,
            sigma,
            advection,
            period,
            table: VonKarmanTable::get(),
        }
    }

    /// The point (north, east, height, t) as the covariance sees it.
    pub fn point(&self, p: [f64; 4]) -> PriorPoint {
        let s = self.sigma.at(p[2]);
        let pr = &self.params;
        let s = [
            s[0] * pr.sigma_scale,
            s[1] * pr.sigma_scale,
            s[2] * pr.vertical_sigma_scale,
        ];
        PriorPoint {
            advected: [
                p[0] - self.advection[0] * p[3],
                p[1] - self.advection[1] * p[3],
            ],
            height: p[2],
            t: p[3],
            sigma: s,
        }
    }

    /// The 3 x 3 covariance of the wind (U_N, U_E, U_D) at `p` with the wind at `q`.
    #[inline]
    pub fn block(&self, p: &PriorPoint, q: &PriorPoint, parts: Parts) -> [[f64; 3]; 3] {
        let mut c = [[0.0; 3]; 3];
        let gust = self.gust(p.t - q.t);
        if parts == Parts::Gust {
            c[0][0] = gust;
            c[1][1] = gust;
            return c;
        }
        let r = self.correlation(p, q);
        let layer = self.layer(q.height - p.height, p.t - q.t);
        for (i, row) in c.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = p.sigma[i] * q.sigma[j] * r[i][j];
            }
        }
        for (k, row) in c.iter_mut().enumerate().take(2) {
            row[k] += layer * p.sigma[k] * q.sigma[k] + gust;
        }
        c
    }

    /// The uniform gust's covariance (U_N with U_N, U_E with U_E) at a time lag `dt`.
    #[inline]
    pub fn gust(&self, dt: f64) -> f64 {
        let pr = &self.params;
        pr.gust_sigma
            * pr.gust_sigma
            * (-0.5 * dt * dt / (pr.gust_time_scale * pr.gust_time_scale)).exp()
    }

    /// The layers' covariance (before the two points' sigmas) at a height difference `dz`
    /// and a time lag `dt`.
    #[inline]
    pub fn layer(&self, dz: f64, dt: f64) -> f64 {
        let pr = &self.params;
        pr.layer_fraction
            * pr.layer_fraction
            * pr.layer_shape.correlation(dz.abs() / pr.layer_height_scale)
            * (-dt.abs() / pr.layer_time_scale).exp()
    }

    /// The turbulence's correlation tensor between `p` and `q` (before their sigmas), in the
    /// advected frame, summed over the images of a periodic prior.
    #[inline]
    pub fn correlation(&self, p: &PriorPoint, q: &PriorPoint) -> [[f64; 3]; 3] {
        let dn = p.advected[0] - q.advected[0];
        let de = p.advected[1] - q.advected[1];
        // NED displacement: down is minus height.
        let dd = q.height - p.height;
        let mut r = [[0.0; 3]; 3];
        match self.period {
            None => self.add_tensor(&mut r, [dn, de, dd]),
            Some([pn, pe]) => {
                let (dn, de) = (dn - pn * (dn / pn).round(), de - pe * (de / pe).round());
                for i in -IMAGES..=IMAGES {
                    for j in -IMAGES..=IMAGES {
                        self.add_tensor(&mut r, [dn + i as f64 * pn, de + j as f64 * pe, dd]);
                    }
                }
            }
        }
        r
    }

    /// Adds the isotropic correlation tensor R_ij(r) = (f - g) r_i r_j / r^2 + g delta_ij.
    #[inline]
    fn add_tensor(&self, r: &mut [[f64; 3]; 3], d: [f64; 3]) {
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let dist = r2.sqrt();
        let (f, g) = self.table.at(dist / self.params.length_scale);
        if f == 0.0 && g == 0.0 {
            return;
        }
        let fg = if r2 > 0.0 { (f - g) / r2 } else { 0.0 };
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] += fg * d[i] * d[j];
            }
            r[i][i] += g;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prior(period: Option<[f64; 2]>) -> Prior {
        Prior::new(
            PriorParams {
                length_scale: 100.0,
                sigma_scale: 1.0,
                vertical_sigma_scale: 1.0,
                layer_fraction: 0.0,
                layer_time_scale: 120.0,
                layer_height_scale: 50.0,
                layer_shape: LayerShape::Exponential,
                gust_sigma: 0.0,
                gust_time_scale: 60.0,
                noise_scale: 1.0,
                vertical_noise_scale: 1.0,
                vehicle_bias: 0.0,
                vertical_vehicle_bias: 0.0,
            },
            SigmaProfile {
                heights: vec![0.0, 1000.0],
                horizontal: vec![1.0, 1.0],
                vertical: vec![1.0, 1.0],
            },
            [2.0, 0.0],
            period,
        )
    }

    #[test]
    fn the_block_is_longitudinal_along_the_separation_and_transverse_across() {
        let pr = prior(None);
        let t = VonKarmanTable::get();
        let p = pr.point([0.0, 0.0, 500.0, 0.0]);
        let q = pr.point([50.0, 0.0, 500.0, 0.0]);
        let c = pr.block(&p, &q, Parts::All);
        let (f, g) = t.at(0.5);
        assert!((c[0][0] - f).abs() < 1e-12 && (c[1][1] - g).abs() < 1e-12);
        assert!((c[2][2] - g).abs() < 1e-12 && c[0][1].abs() < 1e-12);
        // Frozen advection: the same air 25 s later, 50 m further north, is the same air.
        let later = pr.point([50.0, 0.0, 500.0, 25.0]);
        let same = pr.block(&p, &later, Parts::All);
        assert!((same[0][0] - 1.0).abs() < 1e-12, "{same:?}");
    }

    #[test]
    fn the_periodic_prior_repeats_with_the_box() {
        let pr = prior(Some([210.0, 210.0]));
        let p = pr.point([0.0, 0.0, 500.0, 0.0]);
        let q = pr.point([30.0, 10.0, 480.0, 0.0]);
        let q2 = pr.point([30.0 + 210.0, 10.0 - 420.0, 480.0, 0.0]);
        let (a, b) = (pr.block(&p, &q, Parts::All), pr.block(&p, &q2, Parts::All));
        for i in 0..3 {
            for j in 0..3 {
                assert!((a[i][j] - b[i][j]).abs() < 1e-12);
            }
        }
        let open = prior(None).block(&p, &q2, Parts::All);
        assert!(open[0][0] < 0.1 * a[0][0], "{open:?} {a:?}");
    }

    /// The layers' covariance by shape: the exponential's falls linearly from zero lag (a
    /// rough profile), the Matern 3/2's flat (a differentiable one), both e^-1 or 2 e^-1 at
    /// one height scale and uniform across a plane.
    #[test]
    fn the_layers_covariance_follows_its_shape_in_height() {
        let with = |shape| {
            let mut pr = prior(None);
            pr.params.layer_fraction = 0.5;
            pr.params.layer_shape = shape;
            pr
        };
        let (e, m) = (with(LayerShape::Exponential), with(LayerShape::Matern32));
        let var = 0.25;
        assert!((e.layer(0.0, 0.0) - var).abs() < 1e-15);
        assert!((m.layer(0.0, 0.0) - var).abs() < 1e-15);
        assert!((e.layer(50.0, 0.0) - var * (-1.0f64).exp()).abs() < 1e-12);
        assert!((m.layer(-50.0, 0.0) - 2.0 * var * (-1.0f64).exp()).abs() < 1e-12);
        // The slope at zero lag, per metre of height, by a one-sided difference over 0.01 m.
        let slope = |pr: &Prior| (pr.layer(0.01, 0.0) - pr.layer(0.0, 0.0)) / 0.01;
        assert!((slope(&e) + var / 50.0).abs() < 1e-6, "{}", slope(&e));
        assert!(slope(&m).abs() < 1e-6, "{}", slope(&m));
        // Uniform across a plane: two points 80 m apart at one height share the layers.
        let p = m.point([0.0, 0.0, 500.0, 0.0]);
        let (q, q_far) = (
            m.point([0.0, 0.0, 530.0, 0.0]),
            m.point([80.0, 0.0, 530.0, 0.0]),
        );
        let (near, far) = (m.block(&p, &q, Parts::All), m.block(&p, &q_far, Parts::All));
        let turbulence = |x: &Prior, a, b| x.correlation(a, b)[0][0];
        let layer_part = |c: [[f64; 3]; 3], a, b| c[0][0] - turbulence(&m, a, b);
        assert!((layer_part(near, &p, &q) - m.layer(30.0, 0.0)).abs() < 1e-12);
        assert!((layer_part(far, &p, &q_far) - m.layer(30.0, 0.0)).abs() < 1e-12);
    }

    /// Reports from before the shape was recorded had the exponential; the names read back.
    #[test]
    fn the_layer_shape_reads_its_name_and_defaults_to_the_exponential_of_older_reports() {
        let mut v = serde_json::to_value(prior(None).params).unwrap();
        assert_eq!(v["layer_shape"], "exponential");
        v["layer_shape"] = "matern32".into();
        let p: PriorParams = serde_json::from_value(v.clone()).unwrap();
        assert_eq!(p.layer_shape, LayerShape::Matern32);
        v.as_object_mut().unwrap().remove("layer_shape");
        let old: PriorParams = serde_json::from_value(v.clone()).unwrap();
        assert_eq!(old.layer_shape, LayerShape::Exponential);
        v["layer_shape"] = "gaussian".into();
        assert!(serde_json::from_value::<PriorParams>(v).is_err());
    }
}
