//! Parameters of the atmosphere: the grid, the mean wind and the turbulence, drawn from a wind
//! regime and a seed (DESIGN.md's regime table) or read, every one, from a TOML file.

use std::path::Path;
use std::str::FromStr;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::AtmosphereError;
use crate::seed;
use crate::validate::{at_least, finite, non_negative, positive};

/// One of the three wind regimes of the paper, each a box of parameter ranges (DESIGN.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Regime {
    /// U_ref 1.5 - 2.5 m/s at 10 m.
    Low,
    /// U_ref 3.0 - 4.5 m/s at 10 m.
    Moderate,
    /// U_ref 5.5 - 7.0 m/s at 10 m.
    High,
}

impl Regime {
    /// All regimes, in increasing wind speed.
    pub const ALL: [Regime; 3] = [Regime::Low, Regime::Moderate, Regime::High];

    /// The regime's range of the reference speed U_ref at z_ref = 10 m, m/s.
    pub fn u_ref_range(self) -> (f64, f64) {
        match self {
            Regime::Low => (1.5, 2.5),
            Regime::Moderate => (3.0, 4.5),
            Regime::High => (5.5, 7.0),
        }
    }

    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Regime::Low => "low",
            Regime::Moderate => "moderate",
            Regime::High => "high",
        }
    }
}

impl std::fmt::Display for Regime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Regime {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "low" => Ok(Regime::Low),
            "moderate" => Ok(Regime::Moderate),
            "high" => Ok(Regime::High),
            other => Err(format!(
                "unknown wind regime `{other}`: expected low, moderate or high"
            )),
        }
    }
}

/// Ranges shared by every regime (DESIGN.md): shear exponent, veer, gust ratio and period,
/// intensity factor; the direction gamma_0 is uniform over the compass.
const SHEAR_RANGE: (f64, f64) = (0.10, 0.30);
const VEER_RANGE_DEG_PER_100M: (f64, f64) = (0.0, 5.0);
const GUST_RATIO_RANGE: (f64, f64) = (0.0, 0.10);
const GUST_PERIOD_RANGE_S: (f64, f64) = (60.0, 300.0);
const INTENSITY_FACTOR_RANGE: (f64, f64) = (0.75, 1.25);

/// Every parameter of a synthetic atmosphere. Serialises to and from TOML; unknown keys are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindConfig {
    /// The mission start (t = 0) as an ISO 8601 UTC time `YYYY-MM-DDTHH:MM:SSZ`: the epoch of
    /// the files' time coordinate (CF `seconds since ...`). Default [`DEFAULT_MISSION_START`].
    #[serde(default = "default_mission_start")]
    pub mission_start: String,
    /// The regime these parameters were drawn from, if any (informational).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regime: Option<Regime>,
    /// The seed these parameters were drawn with, if any (informational).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The grid the turbulence lives on.
    #[serde(default)]
    pub grid: GridConfig,
    /// The mean wind: power-law shear, veer and a sinusoidal gust.
    #[serde(default)]
    pub mean: MeanWindConfig,
    /// The von Karman turbulence and its intensity profile.
    #[serde(default)]
    pub turbulence: TurbulenceConfig,
}

/// The default mission start: an arbitrary fixed epoch, so a synthetic truth written twice
/// from the same seed is the same bytes.
pub const DEFAULT_MISSION_START: &str = "2026-01-01T00:00:00Z";

fn default_mission_start() -> String {
    DEFAULT_MISSION_START.to_string()
}

impl Default for WindConfig {
    fn default() -> Self {
        Self {
            mission_start: default_mission_start(),
            regime: None,
            seed: None,
            grid: GridConfig::default(),
            mean: MeanWindConfig::default(),
            turbulence: TurbulenceConfig::default(),
        }
    }
}

/// The grid: periodic in north and east, centred on 0; heights from 0 to `height` inclusive.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridConfig {
    /// Points along north (periodic). Default 64.
    pub nx: usize,
    /// Points along east (periodic). Default 64.
    pub ny: usize,
    /// Height levels, from 0 to `height` inclusive. Default 128.
    pub nz: usize,
    /// Extent along north, m (the period). Default 210.
    pub length_north: f64,
    /// Extent along east, m (the period). Default 210.
    pub length_east: f64,
    /// Top of the domain above ground, m. Default 1010.
    pub height: f64,
}

impl Default for GridConfig {
    fn default() -> Self {
        Self {
            nx: 64,
            ny: 64,
            nz: 128,
            length_north: 210.0,
            length_east: 210.0,
            height: 1010.0,
        }
    }
}

/// The mean wind of the paper: U(z) = U_ref (max(z, z_ref) / z_ref)^alpha, direction
/// gamma(z) = gamma_0 + kappa z / 100, plus Delta_U sin(2 pi t / T_gust) on the speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeanWindConfig {
    /// U_ref, mean speed at `z_ref`, m/s. Default 3.75 (the middle of the moderate regime).
    pub u_ref: f64,
    /// z_ref, reference height of the power law, m. Default 10.
    pub z_ref: f64,
    /// alpha, power-law shear exponent (>= 0). Default 0.2.
    pub shear_exponent: f64,
    /// gamma_0, direction the wind blows FROM at the surface, degrees (meteorological). Default 270.
    pub direction_deg: f64,
    /// kappa_veer, change of direction with height, degrees per 100 m. Default 2.5.
    pub veer_deg_per_100m: f64,
    /// Delta_U, amplitude of the sinusoidal gust on the mean speed, m/s. Default 0.1875.
    pub gust_amplitude: f64,
    /// T_gust, period of the gust, s. Default 180.
    pub gust_period: f64,
}

impl Default for MeanWindConfig {
    fn default() -> Self {
        Self {
            u_ref: 3.75,
            z_ref: 10.0,
            shear_exponent: 0.2,
            direction_deg: 270.0,
            veer_deg_per_100m: 2.5,
            gust_amplitude: 0.05 * 3.75,
            gust_period: 180.0,
        }
    }
}

/// How the turbulence intensity varies with height.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum IntensityProfile {
    /// MIL-F-8785C low altitude: sigma_w = 0.1 u20, sigma_u / sigma_w = sigma_v / sigma_w =
    /// 1 / (0.177 + 0.000823 h)^0.4 with h in feet, held constant above 1000 ft.
    #[serde(rename = "mil-f-8785c")]
    MilF8785c,
    /// The same sigma = I_u U(z) for all three components.
    #[serde(rename = "constant")]
    Constant,
}

/// How the frozen turbulence is carried by the mean wind (Taylor's hypothesis).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Advection {
    /// The whole box moves with one velocity, the mean wind at `advection_height`: a rigid
    /// shift, so the field stays solenoidal (the default; see ATMOSPHERE.md).
    Uniform,
    /// Each height moves with its own mean wind: sheared by the shear and veer of the mean
    /// wind, so the divergence grows with time.
    Local,
}

impl Advection {
    /// Lower-case name, as in the config.
    pub fn name(self) -> &'static str {
        match self {
            Advection::Uniform => "uniform",
            Advection::Local => "local",
        }
    }

    /// How the turbulence moves, in words (for file metadata).
    pub fn describe(self) -> &'static str {
        match self {
            Advection::Uniform => {
                "as a whole with the mean wind at the advection height (Taylor, solenoidal)"
            }
            Advection::Local => "with the local mean wind at each height (Taylor, sheared)",
        }
    }
}

/// Isotropic von Karman turbulence, normalised to unit standard deviation per component and
/// then scaled per height by the intensity profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TurbulenceConfig {
    /// Seed of the random Fourier amplitudes. Default 0.
    pub seed: u64,
    /// L, the length scale of the von Karman energy spectrum, m (longitudinal integral scale
    /// 0.747 L). Default 100.
    pub length_scale: f64,
    /// Intensity profile. Default MIL-F-8785C.
    pub intensity_profile: IntensityProfile,
    /// Multiplies the sigma profile (the paper varies intensity across realisations). Default 1.
    pub intensity_factor: f64,
    /// I_u of the constant-intensity profile (sigma = I_u U(z)). Default 0.1.
    pub constant_intensity: f64,
    /// Extra height added above the domain for synthesis, in units of `length_scale`, then
    /// cropped: the periodic FFT box would otherwise correlate the top with the bottom.
    /// 0 synthesises on the domain itself (periodic in height). Default 4.
    pub vertical_padding: f64,
    /// How the turbulence is advected. Default uniform.
    pub advection: Advection,
    /// Height whose mean wind carries the whole box in uniform advection, m. Default 400:
    /// where the default profile's speed equals its mean over the 0-1010 m column.
    pub advection_height: f64,
}

impl Default for TurbulenceConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            length_scale: 100.0,
            intensity_profile: IntensityProfile::MilF8785c,
            intensity_factor: 1.0,
            constant_intensity: 0.1,
            vertical_padding: 4.0,
            advection: Advection::Uniform,
            advection_height: 400.0,
        }
    }
}

/// Largest synthesis box accepted, in grid points (about 1.5 GiB of working memory).
const MAX_SYNTHESIS_POINTS: usize = 1 << 25;

use crate::seed::uniform;

impl WindConfig {
    /// Draws the parameters of `regime` uniformly from DESIGN.md's table, with the default grid
    /// and length scale. The turbulence seed is derived from `seed` too.
    pub fn draw(regime: Regime, seed: u64) -> Self {
        let mut rng =
            Xoshiro256PlusPlus::seed_from_u64(seed::derive(seed, seed::stream::WIND_PARAMS));
        let u_ref = uniform(&mut rng, regime.u_ref_range());
        let shear_exponent = uniform(&mut rng, SHEAR_RANGE);
        let veer_deg_per_100m = uniform(&mut rng, VEER_RANGE_DEG_PER_100M);
        let gust_ratio = uniform(&mut rng, GUST_RATIO_RANGE);
        let gust_period = uniform(&mut rng, GUST_PERIOD_RANGE_S);
        let intensity_factor = uniform(&mut rng, INTENSITY_FACTOR_RANGE);
        let direction_deg = uniform(&mut rng, (0.0, 360.0));
        Self {
            mission_start: default_mission_start(),
            regime: Some(regime),
            seed: Some(seed),
            grid: GridConfig::default(),
            mean: MeanWindConfig {
                u_ref,
                z_ref: 10.0,
                shear_exponent,
                direction_deg,
                veer_deg_per_100m,
                gust_amplitude: gust_ratio * u_ref,
                gust_period,
            },
            turbulence: TurbulenceConfig {
                seed: seed::derive(seed, seed::stream::TURBULENCE),
                intensity_factor,
                ..TurbulenceConfig::default()
            },
        }
    }

    /// Parses a TOML document; every key is optional (documented defaults), unknown keys are refused.
    pub fn from_toml_str(text: &str) -> Result<Self, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    /// Reads, parses and validates a TOML config file.
    pub fn from_toml_file(path: &Path) -> Result<Self, AtmosphereError> {
        let text = std::fs::read_to_string(path).map_err(|source| AtmosphereError::ConfigRead {
            path: path.to_path_buf(),
            source,
        })?;
        let cfg = Self::from_toml_str(&text).map_err(|message| AtmosphereError::ConfigParse {
            path: path.to_path_buf(),
            message,
        })?;
        cfg.validate().map_err(|e| AtmosphereError::ConfigInvalid {
            path: path.to_path_buf(),
            source: Box::new(e),
        })?;
        Ok(cfg)
    }

    /// The config as a TOML document that [`WindConfig::from_toml_str`] reads back unchanged.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise wind config: {e}\n"))
    }

    /// Checks every parameter; the error names the first bad field and its value.
    pub fn validate(&self) -> Result<(), AtmosphereError> {
        let g = &self.grid;
        at_least("grid.nx", g.nx, 4, "at least 4 points")?;
        at_least("grid.ny", g.ny, 4, "at least 4 points")?;
        at_least("grid.nz", g.nz, 2, "at least 2 levels")?;
        positive("grid.length_north", g.length_north)?;
        positive("grid.length_east", g.length_east)?;
        positive("grid.height", g.height)?;

        let m = &self.mean;
        non_negative("mean.u_ref", m.u_ref)?;
        positive("mean.z_ref", m.z_ref)?;
        non_negative("mean.shear_exponent", m.shear_exponent)?;
        finite("mean.direction_deg", m.direction_deg)?;
        finite("mean.veer_deg_per_100m", m.veer_deg_per_100m)?;
        non_negative("mean.gust_amplitude", m.gust_amplitude)?;
        positive("mean.gust_period", m.gust_period)?;

        let t = &self.turbulence;
        positive("turbulence.length_scale", t.length_scale)?;
        non_negative("turbulence.intensity_factor", t.intensity_factor)?;
        non_negative("turbulence.constant_intensity", t.constant_intensity)?;
        non_negative("turbulence.vertical_padding", t.vertical_padding)?;
        non_negative("turbulence.advection_height", t.advection_height)?;
        if super::netcdf::udunits_epoch(&self.mission_start).is_none() {
            return Err(AtmosphereError::invalid(
                "mission_start",
                format!("{:?}", self.mission_start),
                "an ISO 8601 UTC time YYYY-MM-DDTHH:MM:SSZ",
            ));
        }

        let points =
            g.nx.saturating_mul(g.ny)
                .saturating_mul(self.synthesis_levels());
        if points > MAX_SYNTHESIS_POINTS {
            return Err(AtmosphereError::invalid(
                "grid",
                format!(
                    "{} x {} x {} synthesis points",
                    g.nx,
                    g.ny,
                    self.synthesis_levels()
                ),
                "at most 2^25 synthesis points (nx * ny * padded nz)",
            ));
        }
        Ok(())
    }

    /// Vertical grid spacing, m.
    pub fn dz(&self) -> f64 {
        self.grid.height / (self.grid.nz - 1) as f64
    }

    /// Number of levels of the periodic synthesis box: `nz` plus the padding, rounded up to an
    /// even size whose prime factors are 2, 3 and 5 (fast for the FFT).
    pub fn synthesis_levels(&self) -> usize {
        let nz = self.grid.nz.max(2);
        let pad_m = self.turbulence.vertical_padding * self.turbulence.length_scale;
        let dz = self.grid.height / (nz - 1) as f64;
        let pad = if pad_m.is_finite() && dz.is_finite() && dz > 0.0 {
            (pad_m / dz).ceil().clamp(0.0, 1.0e7) as usize
        } else {
            0
        };
        if pad == 0 {
            return nz;
        }
        let mut n = nz + pad;
        while !(n.is_multiple_of(2) && is_5_smooth(n)) {
            n += 1;
        }
        n
    }
}

fn is_5_smooth(mut n: usize) -> bool {
    for p in [2, 3, 5] {
        while n.is_multiple_of(p) {
            n /= p;
        }
    }
    n == 1
}
