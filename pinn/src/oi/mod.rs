//! Bayesian optimal interpolation of the wind field: the posterior mean and standard
//! deviation of a Gaussian prior (mean branch, von Karman turbulence frozen in the advected
//! frame, layers, gust) given the swarm's estimates, every prior constant estimated from those
//! estimates. The reference the PINN is held against (pinn/docs/oi.md).

pub mod dense;
pub mod fit;
pub mod grid;
pub mod hyper;
pub mod prior;
pub mod report;
pub mod stats;
pub mod vonkarman;

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::data::{Observation, Window};
use fit::{Conditioning, MeanBasis, Posterior};
use hyper::Estimated;
pub use prior::LayerShape;
use prior::Prior;

/// How the interpolation runs. Defaults are documented per field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OiConfig {
    /// Degree of the mean branch's Legendre polynomial in height, at most: lowered to what the
    /// observed heights span ([`fit::HEIGHT_SPAN_PER_DEGREE`]). Default 3 (the cubic of the
    /// PINN's default mean branch).
    pub degree: usize,
    /// U_D's mean branch (`--oi-vertical-mean`): the polynomial, a constant or zero. Default
    /// the constant: the prior is then divergence-free, mean included, and on the tuning
    /// seeds it lowered the mean part's (c) on U_D from 0.051 to 0.031 m/s with every other
    /// score within 0.003 (pinn/docs/oi.md).
    pub vertical_mean: VerticalMean,
    /// Observations conditioned on: one every `every_s` s of each vehicle's estimates. Default
    /// 1 s: a 10 Hz estimate is strongly correlated with its neighbours.
    pub every_s: f64,
    /// The likelihood of the prior constants is evaluated on one observation every
    /// `likelihood_every_s` s (longer where that exceeds [`hyper::LIKELIHOOD_MAX`]).
    /// Default 4.
    pub likelihood_every_s: f64,
    /// Coordinate-ascent sweeps over the constants. Default 2.
    pub likelihood_sweeps: usize,
    /// Height bands of the sigma profile and the turbulence statistics, m. Default 100.
    pub band_m: f64,
    /// Whether the prior has the horizontally uniform gust (estimated; off: zero). Default
    /// off: a swarm climbing together sees each height at one time, so the gust is
    /// confounded with the profile's structure in height and, applied to the whole column,
    /// spoils the field away from the tracks (pinn/docs/oi.md).
    pub gust: bool,
    /// Whether the prior has the horizontally uniform layers (eddies larger than the patch),
    /// with their height and time scales estimated. Default on: on the tuning seeds they
    /// lowered (b) away from the tracks by 8 % against none (pinn/docs/oi.md).
    pub layers: bool,
    /// Time scale T of the layers' correlation, s, or None to estimate it with the other
    /// constants. Default 1e6 (held for the mission): on a joint climb each height is seen at
    /// one time, so the likelihood cannot tell T (it chose 80-1000 s on the tuning seeds),
    /// and holding the layers lowered (b) on the 210 m box by 5-6 % without changing the
    /// 840 m box's (pinn/docs/oi.md).
    pub layer_time_scale_s: Option<f64>,
    /// The layers' correlation in height (`--oi-layer-shape`). Default the Matern 3/2: on
    /// each of the 7 tuning seeds the likelihood preferred it to the exponential, and it
    /// lowered (b) over the grid by 2-3 %, at a cost of up to 11 % on the mean part's (c)
    /// (pinn/docs/oi.md).
    #[serde(default = "prior::exponential")]
    pub layer_shape: LayerShape,
    /// Time scale of the gust's correlation, s. Default 60 (the truth's gust periods are
    /// 60-300 s; a sinusoid's correlation over a sixth of a period stays above 0.5).
    pub gust_time_scale_s: f64,
    /// Observations each block of output points takes its standard deviation from. Default 250.
    pub local_observations: usize,
    /// recon.nc's standard deviation: exact on every `grid_std_stride`-th node of each plane
    /// and near the observations, bilinear between ([`grid`]). Default 4.
    pub grid_std_stride: usize,
    /// ... from this many local observations per plane. Default 100 (the scoring grid's
    /// calibration uses `local_observations`).
    pub grid_local_observations: usize,
    /// At most this many observations are conditioned on: beyond it `every_s` is multiplied
    /// by the smallest whole factor that brings them under (dense conditioning costs the cube
    /// of their number). Default 2500 (5 UAS at 1 Hz for 400 s: 2000).
    pub max_observations: usize,
    /// Noise 1-sigma of observations that carry none (`--observations truth`), m/s. Default 0.02.
    pub default_noise: f64,
    /// Periods (north, east) of a periodic prior, m: the synthetic box's, for analysis only;
    /// None (default) for the open domain a campaign has.
    pub periodic: Option<[f64; 2]>,
    /// Whether each vehicle's observations share a constant error (horizontal and vertical
    /// 1-sigma estimated with the other constants): its sensors' biases (tilt,
    /// accelerometer), which a noisy vehicle's estimates carry for the whole flight. Default
    /// on: on the tuning seeds it lowered (a) with typical noise by 14 % and left exact
    /// states within 0.6 % (pinn/docs/oi.md).
    #[serde(default)]
    pub vehicle_bias: bool,
}

impl Default for OiConfig {
    fn default() -> Self {
        Self {
            degree: 3,
            vertical_mean: VerticalMean::Constant,
            every_s: 1.0,
            likelihood_every_s: 4.0,
            likelihood_sweeps: 2,
            band_m: 100.0,
            gust: false,
            layers: true,
            layer_time_scale_s: Some(1e6),
            layer_shape: LayerShape::Matern32,
            gust_time_scale_s: 60.0,
            local_observations: 250,
            max_observations: 2500,
            grid_std_stride: 4,
            grid_local_observations: 100,
            default_noise: 0.02,
            periodic: None,
            vehicle_bias: true,
        }
    }
}

/// U_D's mean branch ([`OiConfig::vertical_mean`]). A mean that varies with height only is
/// horizontally uniform, so continuity asks dU_D/dz = 0 of it: a polynomial U_D is the one
/// part of the prior that is not divergence-free.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum VerticalMean {
    /// The same polynomial in height as U_N and U_E.
    Fitted,
    /// One constant for the column: divergence-free, and free to measure a mean vertical
    /// wind over a real site (a slope, subsidence).
    Constant,
    /// Zero: continuity over flat ground (w = 0 there).
    Zero,
}

impl VerticalMean {
    /// The text reports print.
    pub fn label(self) -> &'static str {
        match self {
            Self::Fitted => "fitted",
            Self::Constant => "constant",
            Self::Zero => "zero",
        }
    }
}

/// Reads the name, or the bool of reports from before the constant existed (true: fitted).
impl<'de> Deserialize<'de> for VerticalMean {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Stored {
            Old(bool),
            Name(String),
        }
        match Stored::deserialize(d)? {
            Stored::Old(true) => Ok(Self::Fitted),
            Stored::Old(false) => Ok(Self::Zero),
            Stored::Name(n) => <Self as clap::ValueEnum>::from_str(&n, false).map_err(|_| {
                serde::de::Error::custom(format!(
                    "vertical_mean `{n}`: expected fitted, constant or zero"
                ))
            }),
        }
    }
}

/// The observation error's constant part per vehicle, as the command line names it
/// ([`OiConfig::vehicle_bias`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum VehicleBias {
    /// Estimated with the other constants.
    Estimate,
    /// None: every observation's error independent.
    None,
}

impl VehicleBias {
    /// Whether the prior has the per-vehicle constant error.
    pub fn estimated(self) -> bool {
        self == Self::Estimate
    }
}

/// A finished interpolation.
pub struct Interpolation {
    /// The conditioned posterior.
    pub posterior: Posterior,
    /// The estimated prior.
    pub estimated: Estimated,
    /// The observations it was conditioned on.
    pub conditioned: Conditioning,
    /// Seconds between the conditioned observations of one vehicle.
    pub every_s: f64,
    /// Observations each block's standard deviation is taken from ([`OiConfig`]).
    pub local_observations: usize,
    /// Wall time of estimation and conditioning, s.
    pub fit_s: f64,
}

/// The observations as the interpolation reads them.
pub fn conditioning(obs: &[Observation], default_noise: f64) -> Conditioning {
    Conditioning {
        points: obs
            .iter()
            .map(|o| [o.north, o.east, o.height, o.t])
            .collect(),
        wind: obs.iter().map(|o| o.wind.to_array()).collect(),
        noise: obs
            .iter()
            .map(|o| o.sigma.map_or([default_noise; 3], |s| s.to_array()))
            .collect(),
        vehicle: obs.iter().map(|o| o.vehicle).collect(),
    }
}

/// Estimates the prior from `obs` and conditions it on them, over `window`.
pub fn interpolate(
    obs: &[Observation],
    window: &Window,
    cfg: &OiConfig,
) -> anyhow::Result<Interpolation> {
    let started = Instant::now();
    let all = conditioning(obs, cfg.default_noise);
    let mut every_s = cfg.every_s;
    let mut data = hyper::thin(&all, every_s);
    if data.points.len() > cfg.max_observations.max(1) {
        every_s *= data.points.len().div_ceil(cfg.max_observations.max(1)) as f64;
        data = hyper::thin(&all, every_s);
    }
    let basis = MeanBasis::for_observations(cfg, window.height, data.points.iter().map(|p| p[2]));
    anyhow::ensure!(
        data.points.len() > basis.degree,
        "optimal interpolation: {} observations at one per {} s, fewer than the mean branch's {} coefficients per component",
        data.points.len(),
        every_s,
        basis.degree + 1
    );
    let estimated = hyper::estimate(&data, &basis, cfg).ok_or_else(|| {
        anyhow::anyhow!(
            "optimal interpolation: the mean branch cannot be fitted (fewer than {} distinct heights)",
            basis.degree + 1
        )
    })?;
    let prior = Prior::new(
        estimated.params,
        estimated.sigma.clone(),
        estimated.advection,
        cfg.periodic,
    );
    let posterior = Posterior::new(prior, basis, &data)
        .map_err(|e| anyhow::anyhow!("optimal interpolation: {e}"))?;
    Ok(Interpolation {
        posterior,
        estimated,
        conditioned: data,
        every_s,
        local_observations: cfg.local_observations,
        fit_s: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::VerticalMean;

    #[test]
    fn the_vertical_mean_reads_its_name_and_the_bool_of_older_reports() {
        let read = |s: &str| serde_json::from_str::<VerticalMean>(s);
        assert_eq!(read("true").unwrap(), VerticalMean::Fitted);
        assert_eq!(read("false").unwrap(), VerticalMean::Zero);
        assert_eq!(read("\"constant\"").unwrap(), VerticalMean::Constant);
        let e = read("\"cubic\"").unwrap_err().to_string();
        assert!(
            e.contains("cubic") && e.contains("fitted, constant or zero"),
            "{e}"
        );
        let back = serde_json::to_string(&VerticalMean::Constant).unwrap();
        assert_eq!(read(&back).unwrap(), VerticalMean::Constant);
    }
}
