//! Per-height statistics of an atmosphere, for the `sim-host wind` summary and for checks.

use super::config::IntensityProfile;
use super::field::Atmosphere;
use super::{WindNed, spectrum};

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

/// Heights of the printed summary, m.
pub const SUMMARY_HEIGHTS: [f64; 4] = [10.0, 100.0, 500.0, 1000.0];

/// A human-readable summary: the parameters, then the mean wind and sigma (measured / target)
/// at [`SUMMARY_HEIGHTS`]. `synth_s` is the synthesis time to report, if measured.
pub fn describe(atmo: &Atmosphere, synth_s: Option<f64>) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    // Writing to a String cannot fail.
    macro_rules! line { ($($a:tt)*) => { let _ = writeln!(out, $($a)*); } }
    let cfg = atmo.config();
    let (m, t, g) = (&cfg.mean, &cfg.turbulence, &cfg.grid);
    let origin = match (cfg.regime, cfg.seed) {
        (Some(r), Some(s)) => format!("regime {r}, seed {s}"),
        _ => "parameters from config".to_string(),
    };
    line!("windswarm atmosphere: {origin}");
    line!(
        "  mean wind   U_ref {:.3} m/s at z_ref {} m, shear alpha {:.3}, from {:.1} deg, veer {:.2} deg/100 m",
        m.u_ref,
        m.z_ref,
        m.shear_exponent,
        m.direction_deg,
        m.veer_deg_per_100m
    );
    let ratio = if m.u_ref > 0.0 {
        m.gust_amplitude / m.u_ref
    } else {
        0.0
    };
    line!(
        "  gust        dU {:.3} m/s ({ratio:.3} U_ref), period {:.1} s",
        m.gust_amplitude,
        m.gust_period
    );
    let profile = match t.intensity_profile {
        IntensityProfile::MilF8785c => format!(
            "MIL-F-8785C (sigma_w = 0.1 u20 = {:.3} m/s)",
            0.1 * atmo.mean_wind().u20()
        ),
        IntensityProfile::Constant => format!("constant intensity I_u = {}", t.constant_intensity),
    };
    line!(
        "  turbulence  von Karman L = {} m (longitudinal integral scale {:.1} m), {profile} x {:.3}, seed {}",
        t.length_scale,
        t.length_scale * spectrum::LONGITUDINAL_SCALE_RATIO,
        t.intensity_factor,
        t.seed
    );
    let sb = Atmosphere::synthesis_box(cfg);
    line!(
        "  grid        {} x {} x {} over {} x {} x {} m (dx {:.2} m, dz {:.2} m); synthesised on {} levels ({:.0} m) and cropped{}",
        g.nx,
        g.ny,
        g.nz,
        g.length_north,
        g.length_east,
        g.height,
        g.length_north / g.nx as f64,
        cfg.dz(),
        sb.nz,
        sb.lz,
        synth_s.map_or(String::new(), |s| format!(", in {s:.3} s"))
    );
    line!(
        "  height    U_N     U_E     U_D   speed   from |  sigma_u   sigma_v   sigma_w  (measured RMS / target, m/s)"
    );
    for s in summarize_levels(atmo, &SUMMARY_HEIGHTS) {
        let sig = |k: usize| format!("{:.3}/{:.3}", s.sigma_measured[k], s.sigma_target[k]);
        line!(
            "  {:>5} m {:>7.3} {:>7.3} {:>5.2} {:>7.3} {:>6.1} | {} {} {}",
            s.height,
            s.mean.n,
            s.mean.e,
            s.mean.d,
            s.speed,
            s.direction_deg,
            sig(0),
            sig(1),
            sig(2)
        );
    }
    out
}
