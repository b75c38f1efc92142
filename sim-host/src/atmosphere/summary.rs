//! Per-height statistics of an atmosphere, for the `sim-host wind` summary and for checks.

use super::WindNed;
use super::field::Atmosphere;

/// The mean wind and the turbulence statistics at one height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelSummary {
    /// Height above ground, m.
    pub height: f64,
    /// Mean wind at t = 0 (NED), m/s.
    pub mean: WindNed<f64>,
    /// Mean horizontal speed at t = 0, m/s.
    pub speed: f64,
    /// Direction the mean wind blows from, degrees in [0, 360).
    pub direction_deg: f64,
    /// RMS of the turbulence (sigma_N, sigma_E, sigma_D) over the horizontal plane at this
    /// height, m/s: one realisation's estimate of sigma, including the plane's own offset.
    pub sigma_measured: [f64; 3],
    /// The intensity profile's sigma at this height, m/s.
    pub sigma_target: [f64; 3],
}

/// Statistics at each of `heights` (m): the turbulence RMS over the grid's horizontal points,
/// interpolated linearly between levels.
pub fn summarize_levels(atmo: &Atmosphere, heights: &[f64]) -> Vec<LevelSummary> {
    let g = *atmo.geometry();
    heights
        .iter()
        .map(|&h| {
            let mut sum2 = [0.0f64; 3];
            for i in 0..g.nx {
                for j in 0..g.ny {
                    let w = atmo.frozen_turbulence(g.north(i), g.east(j), h).to_array();
                    for k in 0..3 {
                        sum2[k] += w[k] * w[k];
                    }
                }
            }
            let n = (g.nx * g.ny) as f64;
            let mean = atmo.mean_wind().at(h, 0.0);
            LevelSummary {
                height: h,
                mean,
                speed: mean.n.hypot(mean.e),
                direction_deg: (-mean.e).atan2(-mean.n).to_degrees().rem_euclid(360.0),
                sigma_measured: sum2.map(|s| (s / n).sqrt()),
                sigma_target: atmo.target_sigma(h),
            }
        })
        .collect()
}
