//! What an optimal interpolation measured: its scores (the full posterior mean and its mean
//! part), its calibration, the prior it estimated and the turbulence statistics, as the
//! reconstruction report carries them.

use std::time::Instant;

use serde::{Deserialize, Serialize};
use sim_host::atmosphere::WindNed;

use super::hyper::Estimated;
use super::stats::{TurbulenceStats, turbulence_stats};
use super::{Interpolation, OiConfig, VerticalMean};
use crate::data::Observation;
use crate::scores::{Calibration, Metrics, TruthGrid, calibration, metrics};

/// The interpolation's part of a reconstruction report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OiReport {
    /// Scores of the posterior mean (the full field: mean part plus reconstructed turbulence).
    pub metrics: Metrics,
    /// Scores of its mean part (mean branch plus gust): the field score (c) compares.
    pub mean_part: Metrics,
    /// Achieved error over predicted standard deviation, against the full truth.
    pub calibration: Calibration,
    /// The prior estimated from the observations.
    pub estimated: Estimated,
    /// What the swarm measured about the turbulence, beside the truth.
    pub turbulence: TurbulenceStats,
    /// Observations conditioned on.
    pub n_conditioned: usize,
    /// Whether the prior was periodic with the synthetic box (analysis only, never a
    /// campaign's answer).
    pub periodic: bool,
    /// Degree of the mean branch's polynomial as fitted: the configured one, lowered where the
    /// observations span too little height ([`super::fit::HEIGHT_SPAN_PER_DEGREE`]). Reports
    /// from before it was recorded had the cubic.
    #[serde(default = "cubic")]
    pub mean_degree: usize,
    /// U_D's mean branch ([`OiConfig::vertical_mean`]). Reports from before the option had
    /// the polynomial.
    #[serde(default = "fitted")]
    pub vertical_mean: VerticalMean,
    /// Whether the prior had the horizontally uniform gust ([`OiConfig::gust`]).
    #[serde(default)]
    pub gust: bool,
    /// Whether the observation error had a constant part per vehicle
    /// ([`OiConfig::vehicle_bias`]).
    #[serde(default)]
    pub vehicle_bias: bool,
    /// Estimation and conditioning wall time, s.
    pub fit_s: f64,
    /// Prediction and standard deviation on the scoring grid, s.
    pub predict_s: f64,
}

fn cubic() -> usize {
    3
}

fn fitted() -> VerticalMean {
    VerticalMean::Fitted
}

fn winds(v: Vec<[f64; 3]>) -> Vec<WindNed<f64>> {
    v.into_iter().map(WindNed::from_array).collect()
}

/// Scores `oi` on `grid` and at the observations.
pub fn oi_report(
    oi: &Interpolation,
    obs: &[Observation],
    grid: &TruthGrid,
    cfg: &OiConfig,
) -> anyhow::Result<OiReport> {
    let started = Instant::now();
    let post = &oi.posterior;
    let full = metrics(|p| winds(post.mean(p)), obs, grid);
    let mean_part = metrics(|p| winds(post.mean_part(p)), obs, grid);
    let on_grid = winds(post.mean(&grid.points));
    let std = post.std(&grid.points, cfg.local_observations);
    anyhow::ensure!(
        std.iter().flatten().all(|s| s.is_finite()),
        "optimal interpolation: a local covariance was not positive definite"
    );
    let cal = calibration(&on_grid, &std, grid);
    Ok(OiReport {
        metrics: full,
        mean_part,
        calibration: cal,
        estimated: oi.estimated.clone(),
        turbulence: turbulence_stats(oi, grid, 2.0 * cfg.band_m),
        n_conditioned: oi.conditioned.points.len(),
        periodic: cfg.periodic.is_some(),
        mean_degree: oi.posterior.basis.degree,
        vertical_mean: cfg.vertical_mean,
        gust: cfg.gust,
        vehicle_bias: cfg.vehicle_bias,
        fit_s: oi.fit_s,
        predict_s: started.elapsed().as_secs_f64(),
    })
}

/// Prints the interpolation's prior, calibration and turbulence statistics.
pub fn print_oi(r: &OiReport) {
    let p = &r.estimated.params;
    println!(
        "optimal interpolation ({} prior, mean degree {}, U_D mean {}{}): {} observations conditioned, fit {:.1} s, scoring {:.1} s",
        if r.periodic {
            "PERIODIC-box"
        } else {
            "open-domain"
        },
        r.mean_degree,
        r.vertical_mean.label(),
        if r.gust { ", gust" } else { "" },
        r.n_conditioned,
        r.fit_s,
        r.predict_s
    );
    println!(
        "  prior from the observations: L {:.0} +- {:.0} m, sigma scale {:.2} (vertical {:.2}), layers {:.2} ({}, H {:.0} m, T {:.0} s), gust {:.2} m/s, noise scale {:.2} (vertical {:.2}), advection ({:.2}, {:.2}) m/s",
        p.length_scale,
        r.estimated.length_scale_sigma,
        p.sigma_scale,
        p.vertical_sigma_scale,
        p.layer_fraction,
        p.layer_shape.label(),
        p.layer_height_scale,
        p.layer_time_scale,
        p.gust_sigma,
        p.noise_scale,
        p.vertical_noise_scale,
        r.estimated.advection[0],
        r.estimated.advection[1]
    );
    if r.vehicle_bias {
        println!(
            "  constant error per vehicle (1-sigma): {:.3} m/s horizontal, {:.3} m/s vertical",
            p.vehicle_bias, p.vertical_vehicle_bias
        );
    }
    let c = &r.calibration;
    println!(
        "  calibration (achieved RMSE / predicted std, N E D): grid {:.2} {:.2} {:.2}, near tracks {:.2} {:.2} {:.2}, far {:.2} {:.2} {:.2}",
        c.grid[0],
        c.grid[1],
        c.grid[2],
        c.near_tracks[0],
        c.near_tracks[1],
        c.near_tracks[2],
        c.far_tracks[0],
        c.far_tracks[1],
        c.far_tracks[2]
    );
    println!("  turbulence per height band (swarm +- 1-sigma | truth), m/s:");
    println!("    band m       sigma_u              sigma_v              sigma_w");
    for b in &r.turbulence.bands {
        let cell = |k: usize| {
            format!(
                "{:.2}+-{:.2}|{:.2}",
                b.swarm[k], b.swarm_sigma[k], b.truth[k]
            )
        };
        println!(
            "    {:>4.0}-{:<4.0}  {:<20} {:<20} {:<20}",
            b.height[0],
            b.height[1],
            cell(0),
            cell(1),
            cell(2)
        );
    }
}
