//! The synthetic atmosphere (paper Section 2): von Karman turbulence on a periodic grid,
//! a mean wind with shear, veer and a slow gust, and Taylor frozen advection.
//!
//! Build one with [`Atmosphere::new`] from a [`WindConfig`] (drawn from a [`Regime`] and a seed,
//! or read from TOML), then sample it through [`WindField`] or [`Atmosphere::sample_batch`].

mod config;
mod error;
pub mod fft;
mod field;
pub mod grid;
pub mod mean;
mod netcdf;
mod netcdf_read;
pub mod spectrum;
mod summary;
pub mod synth;

pub use config::{
    Advection, DEFAULT_MISSION_START, GridConfig, IntensityProfile, MeanWindConfig, Regime,
    TurbulenceConfig, WindConfig,
};
pub use error::AtmosphereError;
pub use estimator_core::WindNed;
pub use field::{Atmosphere, Domain, SamplePoint};
pub use netcdf::{TruthExport, WindCoordinates, WindFileInfo, WindRecord, write_wind_netcdf};
pub use netcdf_read::{TruthGrid, TruthReadError, read_truth};
pub use summary::{LevelSummary, SUMMARY_HEIGHTS, describe, summarize_levels};

/// A wind field that vehicles fly through.
pub trait WindField: Sync {
    /// Total wind (mean + turbulence) in NED, m/s, at `north`, `east` (m), `height` above
    /// ground (m, positive up) and time `t` (s, 0 at mission start).
    fn wind_at(&self, north: f64, east: f64, height: f64, t: f64) -> WindNed<f64>;

    /// The same, at a vehicle position given in NED (`down` is negative in flight).
    /// Every vehicle-side sample goes through here, converting with [`crate::ned`].
    fn wind_at_ned(&self, pos_ned: &crate::ned::PositionNed, t: f64) -> WindNed<f64> {
        let height = crate::ned::height_of_down(pos_ned.z);
        self.wind_at(pos_ned.x, pos_ned.y, height, t)
    }
}

/// A spatially and temporally constant wind, for tests and calibration flights.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UniformWind(pub WindNed<f64>);

impl WindField for UniformWind {
    fn wind_at(&self, _north: f64, _east: f64, _height: f64, _t: f64) -> WindNed<f64> {
        self.0
    }
}
