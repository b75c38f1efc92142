//! The prior estimated from the observations alone: the advection velocity from a
//! least-squares mean, the sigma profile from the residuals' variance per height band, and
//! the length scale, sigma scale, layer and gust amplitudes and noise scale by restricted
//! maximum likelihood on a thinned subset.

use serde::{Deserialize, Serialize};

use super::OiConfig;
use super::fit::{Conditioning, MeanBasis, Posterior};
use super::prior::{Prior, PriorParams, SigmaProfile};
use crate::model::weighted_least_squares;

/// What the estimation found, with the 1-sigma of the length scale from the likelihood's
/// curvature.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimated {
    /// The constants.
    pub params: PriorParams,
    /// 1-sigma of the length scale, m.
    pub length_scale_sigma: f64,
    /// The sigma profile from the residuals.
    pub sigma: SigmaProfile,
    /// Advection velocity (north, east), m/s.
    pub advection: [f64; 2],
    /// Observations the likelihood was evaluated on.
    pub n_likelihood: usize,
    /// Restricted log likelihood at the estimate.
    pub reml: f64,
}

/// Every `every_s`-th second of the observations: those within half a log period of a
/// multiple of `every_s` (all vehicles of a synchronised log at once).
pub fn thin(data: &Conditioning, every_s: f64) -> Conditioning {
    let mut ts: Vec<f64> = data.points.iter().map(|p| p[3]).collect();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let period = ts
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 1e-9)
        .fold(f64::INFINITY, f64::min);
    let tol = if period.is_finite() {
        0.5 * period
    } else {
        0.5
    };
    let mut out = Conditioning::default();
    for i in 0..data.points.len() {
        let t = data.points[i][3];
        if (t - every_s * (t / every_s).round()).abs() < tol.min(0.5 * every_s) {
            out.points.push(data.points[i]);
            out.wind.push(data.wind[i]);
            out.noise.push(data.noise[i]);
            out.vehicle.push(data.vehicle[i]);
        }
    }
    out
}

/// The mean branch fitted by weighted least squares (each observation at its noise), per
/// component; None with too few distinct heights.
fn least_squares_mean(data: &Conditioning, basis: &MeanBasis) -> Option<Vec<f64>> {
    let rows: Vec<Vec<f64>> = data.points.iter().map(|p| basis.values(p[2])).collect();
    let mut beta = Vec::with_capacity(basis.len());
    for c in (0..3).filter(|&c| basis.count(c) > 0) {
        let m = basis.count(c);
        let it = rows
            .iter()
            .zip(&data.wind)
            .zip(&data.noise)
            .map(|((r, w), s)| (&r[..m], w[c], 1.0 / s[c].max(1e-3).powi(2)));
        beta.extend(weighted_least_squares(it, m)?);
    }
    Some(beta)
}

/// The horizontal mean wind of the least-squares mean, averaged over the observed heights:
/// what carries the frozen turbulence (for the truth's power law it equals the wind at the
/// height where the speed equals its column mean).
fn advection_of(basis: &MeanBasis, beta: &[f64], heights: [f64; 2]) -> [f64; 2] {
    let n = 64;
    let mut s = [0.0; 2];
    for i in 0..n {
        let h = heights[0] + (heights[1] - heights[0]) * (i as f64 + 0.5) / n as f64;
        let w = basis.eval(beta, h);
        s[0] += w[0] / n as f64;
        s[1] += w[1] / n as f64;
    }
    s
}

/// The residuals' standard deviation per height band: horizontal (U_N and U_E pooled) and
/// vertical; bands with fewer than 10 observations join the next. The noise is not taken
/// off: the estimator's own 1-sigma can exceed its error many times over (it is the drag
/// inversion's under the core's input-noise model, also with exact states), so the profile
/// gives the shape and the likelihood splits the level between sigma and noise scales.
pub fn sigma_profile(
    data: &Conditioning,
    basis: &MeanBasis,
    beta: &[f64],
    band_m: f64,
) -> SigmaProfile {
    let floor = data
        .points
        .iter()
        .map(|p| p[2])
        .fold(f64::INFINITY, f64::min);
    let mut bands: Vec<[f64; 5]> = Vec::new(); // sum h, sum excess_h, sum excess_w, n, _
    for (p, w) in data.points.iter().zip(&data.wind) {
        let k = ((p[2] - floor) / band_m).floor().max(0.0) as usize;
        if bands.len() <= k {
            bands.resize(k + 1, [0.0; 5]);
        }
        let m = basis.eval(beta, p[2]);
        let r: [f64; 3] = std::array::from_fn(|c| w[c] - m[c]);
        let b = &mut bands[k];
        b[0] += p[2];
        b[1] += 0.5 * (r[0] * r[0] + r[1] * r[1]);
        b[2] += r[2] * r[2];
        b[3] += 1.0;
    }
    let mut out = SigmaProfile {
        heights: Vec::new(),
        horizontal: Vec::new(),
        vertical: Vec::new(),
    };
    let mut acc = [0.0; 5];
    let n_bands = bands.len();
    for (i, b) in bands.into_iter().enumerate() {
        (0..4).for_each(|k| acc[k] += b[k]);
        if acc[3] >= 10.0 || (i + 1 == n_bands && acc[3] > 0.0) {
            let n = acc[3];
            out.heights.push(acc[0] / n);
            out.horizontal.push((acc[1] / n).max(1e-4).sqrt());
            out.vertical.push((acc[2] / n).max(1e-4).sqrt());
            acc = [0.0; 5];
        }
    }
    out
}

/// Maximises `f` over `lo..=hi` on a log (or, with `lo` = 0, linear) grid of `n` points, then
/// by golden section between the best point's neighbours.
fn maximise(f: &mut impl FnMut(f64) -> f64, lo: f64, hi: f64, n: usize, refine: usize) -> f64 {
    let log = lo > 0.0;
    let to = |u: f64| if log { u.exp() } else { u };
    let (a, b) = if log { (lo.ln(), hi.ln()) } else { (lo, hi) };
    let grid: Vec<f64> = (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect();
    let vals: Vec<f64> = grid.iter().map(|&u| f(to(u))).collect();
    let best = (0..n)
        .max_by(|&i, &j| vals[i].total_cmp(&vals[j]))
        .unwrap_or(0);
    let (mut l, mut r) = (grid[best.saturating_sub(1)], grid[(best + 1).min(n - 1)]);
    let phi = 0.618_033_988_75;
    let (mut x1, mut x2) = (r - phi * (r - l), l + phi * (r - l));
    let (mut f1, mut f2) = (f(to(x1)), f(to(x2)));
    for _ in 0..refine {
        if f1 > f2 {
            r = x2;
            x2 = x1;
            f2 = f1;
            x1 = r - phi * (r - l);
            f1 = f(to(x1));
        } else {
            l = x1;
            x1 = x2;
            f1 = f2;
            x2 = l + phi * (r - l);
            f2 = f(to(x2));
        }
    }
    let cands = [(vals[best], grid[best]), (f1, x1), (f2, x2)];
    let top = cands
        .iter()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|c| c.1)
        .unwrap_or(grid[best]);
    to(top)
}

/// The advection velocity alone (cheap: the least-squares mean), for scoring near and far
/// from the tracks when the interpolation does not run.
pub fn advection_estimate(
    obs: &[crate::data::Observation],
    window: &crate::data::Window,
    cfg: &OiConfig,
) -> Option<[f64; 2]> {
    let data = thin(&super::conditioning(obs, cfg.default_noise), cfg.every_s);
    let basis = MeanBasis::for_observations(cfg, window.height, data.points.iter().map(|p| p[2]));
    let beta = least_squares_mean(&data, &basis)?;
    let hs = data.points.iter().map(|p| p[2]);
    let heights = [
        hs.clone().fold(f64::INFINITY, f64::min),
        hs.fold(f64::NEG_INFINITY, f64::max),
    ];
    Some(advection_of(&basis, &beta, heights))
}

/// Noise scales the likelihood's coordinate ascent starts from (the best end is kept).
pub const NOISE_STARTS: [f64; 2] = [1.0, 0.1];

/// Observations the likelihood is evaluated on at most (5 UAS at one per 4 s: 500).
pub const LIKELIHOOD_MAX: usize = 600;

/// Estimates the prior from `data` (the observations at the interpolation's rate).
pub fn estimate(data: &Conditioning, basis: &MeanBasis, cfg: &OiConfig) -> Option<Estimated> {
    let beta = least_squares_mean(data, basis)?;
    let hs = data.points.iter().map(|p| p[2]);
    let heights = [
        hs.clone().fold(f64::INFINITY, f64::min),
        hs.fold(f64::NEG_INFINITY, f64::max),
    ];
    let advection = advection_of(basis, &beta, heights);
    let sigma = sigma_profile(data, basis, &beta, cfg.band_m);
    // At most LIKELIHOOD_MAX observations: each of the ~90 evaluations factors their
    // covariance, so a larger swarm is thinned further in time.
    // Steps are whole multiples of the data's own interval, so each keeps one time in k.
    let mut ts: Vec<f64> = data.points.iter().map(|p| p[3]).collect();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let interval = ts
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 1e-9)
        .fold(f64::INFINITY, f64::min);
    let interval = if interval.is_finite() { interval } else { 1.0 };
    let mut k = (cfg.likelihood_every_s / interval).round().max(1.0);
    let mut sub = thin(data, k * interval);
    while sub.points.len() > LIKELIHOOD_MAX {
        k += 1.0;
        sub = thin(data, k * interval);
    }
    let start = PriorParams {
        length_scale: 50.0,
        sigma_scale: 1.0,
        vertical_sigma_scale: 1.0,
        layer_fraction: if cfg.layers { 0.3 } else { 0.0 },
        layer_time_scale: cfg.layer_time_scale_s.unwrap_or(120.0),
        layer_height_scale: 50.0,
        layer_shape: cfg.layer_shape,
        gust_sigma: if cfg.gust { 0.1 } else { 0.0 },
        gust_time_scale: cfg.gust_time_scale_s,
        noise_scale: 1.0,
        vertical_noise_scale: 1.0,
        vehicle_bias: if cfg.vehicle_bias { 0.1 } else { 0.0 },
        vertical_vehicle_bias: if cfg.vehicle_bias { 0.1 } else { 0.0 },
    };
    let period = cfg.periodic;
    let reml = |p: PriorParams| -> f64 {
        let prior = Prior::new(p, sigma.clone(), advection, period);
        Posterior::new(prior, *basis, &sub)
            .map(|post| post.reml)
            .unwrap_or(f64::NEG_INFINITY)
    };
    // Coordinate ascent finds a local maximum that depends on where it starts: started at
    // a noise level above the estimates' error, L and sigma settle on a smoothed field and
    // the noise stays large (on the tuning seeds 20-45 log-likelihood units below the start
    // from a tenth of it). So it starts from each noise scale in NOISE_STARTS and keeps the best.
    // The constants in the order the ascent takes them, each with its range (0 at the low
    // end: a linear grid).
    type Setter = fn(&mut PriorParams, f64);
    let mut constants: Vec<(Setter, f64, f64)> = vec![
        (|p, v| p.length_scale = v, 15.0, 600.0),
        (|p, v| p.sigma_scale = v, 0.3, 3.0),
        (|p, v| p.vertical_sigma_scale = v, 0.3, 3.0),
        (|p, v| p.noise_scale = v, 0.02, 5.0),
        (|p, v| p.vertical_noise_scale = v, 0.02, 5.0),
    ];
    if cfg.layers {
        constants.push((|p, v| p.layer_fraction = v, 0.0, 1.5));
        constants.push((|p, v| p.layer_height_scale = v, 5.0, 500.0));
        if cfg.layer_time_scale_s.is_none() {
            constants.push((|p, v| p.layer_time_scale = v, 10.0, 1000.0));
        }
    }
    if cfg.gust {
        constants.push((|p, v| p.gust_sigma = v, 0.0, 1.0));
    }
    if cfg.vehicle_bias {
        constants.push((|p, v| p.vehicle_bias = v, 0.0, 1.0));
        constants.push((|p, v| p.vertical_vehicle_bias = v, 0.0, 1.0));
    }
    let ascend = |mut params: PriorParams| -> PriorParams {
        for sweep in 0..cfg.likelihood_sweeps {
            let (n, refine) = if sweep == 0 { (7, 5) } else { (5, 4) };
            for &(set, lo, hi) in &constants {
                let base = params;
                let best = maximise(
                    &mut |v| {
                        let mut p = base;
                        set(&mut p, v);
                        reml(p)
                    },
                    lo,
                    hi,
                    n,
                    refine,
                );
                set(&mut params, best);
            }
        }
        params
    };
    let params = NOISE_STARTS
        .iter()
        .map(|&s| {
            ascend(PriorParams {
                noise_scale: s,
                vertical_noise_scale: s,
                ..start
            })
        })
        .map(|p| (reml(p), p))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(start, |(_, p)| p);
    // 1-sigma of L from the curvature of the likelihood in log L.
    let best = reml(params);
    let h: f64 = 0.1;
    let up = reml(PriorParams {
        length_scale: params.length_scale * h.exp(),
        ..params
    });
    let down = reml(PriorParams {
        length_scale: params.length_scale * (-h).exp(),
        ..params
    });
    let curv = (up - 2.0 * best + down) / (h * h);
    let length_scale_sigma = if curv < 0.0 {
        params.length_scale / (-curv).sqrt()
    } else {
        f64::NAN
    };
    Some(Estimated {
        params,
        length_scale_sigma,
        sigma,
        advection,
        n_likelihood: sub.points.len(),
        reml: best,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::REFERENCE_INSTRUMENT;

    #[test]
    fn maximise_finds_the_peak_of_a_smooth_function_on_a_log_range() {
        let mut calls = 0;
        let x = maximise(
            &mut |v: f64| {
                calls += 1;
                -(v.ln() - 80f64.ln()).powi(2)
            },
            15.0,
            600.0,
            7,
            8,
        );
        assert!((x / 80.0 - 1.0).abs() < 0.03, "{x}");
        assert_eq!(calls, 7 + 2 + 8);
        let y = maximise(&mut |v: f64| -(v - 0.4).powi(2), 0.0, 1.5, 7, 8);
        assert!((y - 0.4).abs() < 0.02, "{y}");
    }

    #[test]
    fn a_uniform_gust_in_the_data_is_found_when_the_prior_has_one() {
        // Three vehicles 2 km apart (turbulence-free between them), each at its own height,
        // all seeing one gust in time of 0.6 m/s amplitude on U_N, and a little noise.
        let mut d = Conditioning::default();
        let mut state = 1u64;
        let mut noise = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.1
        };
        for k in 0..300 {
            let t = 4.0 + k as f64;
            for v in 0..3 {
                let h = 100.0 + 400.0 * v as f64;
                d.points.push([2000.0 * v as f64, 0.0, h, t]);
                let gust = 0.6 * (std::f64::consts::TAU * t / 200.0).sin();
                d.wind.push([3.0 + gust + noise(), -1.0 + noise(), noise()]);
                d.noise.push([0.05; 3]);
                d.vehicle.push(v as u32);
            }
        }
        let basis = MeanBasis {
            degree: 1,
            height: [0.0, 1000.0],
            vertical: crate::oi::VerticalMean::Fitted,
        };
        let cfg = |gust| OiConfig {
            gust,
            layers: false,
            likelihood_sweeps: 1,
            ..OiConfig::default()
        };
        let with = estimate(&d, &basis, &cfg(true)).unwrap().params.gust_sigma;
        let without = estimate(&d, &basis, &cfg(false)).unwrap().params.gust_sigma;
        assert!(with > 0.2, "{with}");
        assert_eq!(without, 0.0);
    }

    #[test]
    fn thinning_keeps_whole_seconds_of_a_10_hz_log() {
        let mut d = Conditioning::default();
        for k in 0..100 {
            for v in 0..3 {
                d.points.push([v as f64, 0.0, 10.0, 4.0 + 0.1 * k as f64]);
                d.wind.push([0.0; 3]);
                d.noise.push([0.1; 3]);
                d.vehicle.push(v as u32);
            }
        }
        let s = thin(&d, 1.0);
        assert_eq!(s.points.len(), 3 * 10);
        assert!(s.points.iter().all(|p| (p[3] - p[3].round()).abs() < 1e-6));
    }

    /// The prior the draws below come from: L 100 m, sigma 0.5 / 0.4 m/s, no layers.
    fn draw_prior(mean: [f64; 3]) -> Prior {
        let truth = PriorParams {
            length_scale: 100.0,
            sigma_scale: 1.0,
            vertical_sigma_scale: 1.0,
            layer_fraction: 0.0,
            layer_time_scale: 120.0,
            layer_height_scale: 50.0,
            layer_shape: crate::oi::LayerShape::Exponential,
            gust_sigma: 0.0,
            gust_time_scale: 60.0,
            noise_scale: 1.0,
            vertical_noise_scale: 1.0,
            vehicle_bias: 0.0,
            vertical_vehicle_bias: 0.0,
        };
        let sigma = SigmaProfile {
            heights: vec![0.0, 1000.0],
            horizontal: vec![0.5, 0.5],
            vertical: vec![0.4, 0.4],
        };
        Prior::new(truth, sigma, [mean[0], mean[1]], None)
    }

    /// Five vehicles' slots (north, east), 40 m apart, m.
    const SLOTS: [(f64, f64); 5] = [
        (0.0, 0.0),
        (40.0, 0.0),
        (-40.0, 0.0),
        (0.0, 40.0),
        (0.0, -40.0),
    ];

    /// Five vehicles 40 m apart climbing together through a draw of `prior`'s field (one
    /// observation each per 4 s), each observation stated at `stated` m/s: the observed wind
    /// (the field plus white noise of `noise` m/s plus vehicle `v`'s constant `bias[v]`) and
    /// the field itself at each point.
    fn climb_through_draw(
        prior: &Prior,
        mean: [f64; 3],
        noise: f64,
        bias: &[[f64; 3]; 5],
        stated: f64,
    ) -> (Conditioning, Vec<[f64; 3]>) {
        let mut d = Conditioning::default();
        for k in 0..75 {
            let t = 4.0 * k as f64;
            for (v, (n, e)) in SLOTS.into_iter().enumerate() {
                d.points.push([n, e, 20.0 + 2.94 * t, t]);
                d.noise.push([stated; 3]);
                d.vehicle.push(v as u32);
            }
        }
        let field = draw_at(prior, mean, &d.points, &d.vehicle);
        let mut normal = standard_normal(11);
        d.wind = field
            .iter()
            .zip(&d.vehicle)
            .map(|(f, &v)| std::array::from_fn(|c| f[c] + bias[v as usize][c] + noise * normal()))
            .collect();
        (d, field)
    }

    /// Standard normal draws from a fixed stream `seed`.
    fn standard_normal(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            let mut uniform = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (a, b) = (uniform(), uniform());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        }
    }

    /// A draw of `prior`'s field (about `mean`) at `points`.
    fn draw_at(
        prior: &Prior,
        mean: [f64; 3],
        points: &[[f64; 4]],
        vehicle: &[u32],
    ) -> Vec<[f64; 3]> {
        let pts: Vec<_> = points.iter().map(|&p| prior.point(p)).collect();
        let n = 3 * pts.len();
        let k = super::super::fit::covariance(prior, &pts, &vec![1e-8; n], vehicle, false);
        let chol = super::super::dense::Cholesky::new(&k, n).unwrap();
        let mut normal = standard_normal(7);
        let z: Vec<f64> = (0..n).map(|_| normal()).collect();
        let x = chol.lower_times(&z);
        (0..pts.len())
            .map(|i| std::array::from_fn(|c| mean[c] + x[3 * i + c]))
            .collect()
    }

    fn linear_basis() -> MeanBasis {
        MeanBasis {
            degree: 1,
            height: [0.0, 1000.0],
            vertical: crate::oi::VerticalMean::Fitted,
        }
    }

    #[test]
    fn the_noise_level_is_found_when_the_stated_one_is_ten_times_too_large() {
        // The core's drag-inversion sigma against its network's error: 0.05 m/s noise, each
        // observation stated at 0.5 m/s. From the stated level alone the ascent stops on a
        // smoothed field with the noise left large.
        let (mean, true_noise, stated) = ([3.0, -1.0, 0.0], 0.05, 0.5);
        let prior = draw_prior(mean);
        let (d, _) = climb_through_draw(&prior, mean, true_noise, &[[0.0; 3]; 5], stated);
        let cfg = OiConfig {
            layers: false,
            ..OiConfig::default()
        };
        let e = estimate(&d, &linear_basis(), &cfg).unwrap();
        let level = e.params.noise_scales().map(|s| s * stated);
        assert!(
            level.iter().all(|l| *l < 2.0 * true_noise),
            "noise level {level:?}, true {true_noise}"
        );
        let l = e.params.length_scale;
        assert!((60.0..160.0).contains(&l), "L {l}");
    }

    #[test]
    fn a_constant_error_per_vehicle_is_estimated_and_kept_out_of_the_field() {
        // Sensor biases: each vehicle's estimates off by its own constant (0.25 m/s RMS
        // horizontally), on top of 0.05 m/s white noise.
        let mean = [3.0, -1.0, 0.0];
        let bias = [
            [0.30, -0.20, 0.10],
            [-0.25, 0.30, -0.05],
            [0.10, 0.25, 0.00],
            [-0.30, -0.25, 0.05],
            [0.20, 0.10, -0.10],
        ];
        let prior = draw_prior(mean);
        let (d, field) = climb_through_draw(&prior, mean, 0.05, &bias, 0.05);
        let rmse = |vehicle_bias: bool| {
            let cfg = OiConfig {
                layers: false,
                vehicle_bias,
                ..OiConfig::default()
            };
            let e = estimate(&d, &linear_basis(), &cfg).unwrap();
            let prior = Prior::new(e.params, e.sigma.clone(), e.advection, None);
            let post = Posterior::new(prior, linear_basis(), &d).unwrap();
            let m = post.mean(&d.points);
            let se: f64 = m
                .iter()
                .zip(&field)
                .map(|(a, b)| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2))
                .sum();
            (e.params, (se / (2 * m.len()) as f64).sqrt())
        };
        let (with, with_err) = rmse(true);
        let (without, without_err) = rmse(false);
        assert!(
            (0.12..0.5).contains(&with.vehicle_bias),
            "horizontal bias 1-sigma {}",
            with.vehicle_bias
        );
        assert_eq!(without.vehicle_bias, 0.0);
        assert!(
            with_err < 0.7 * without_err,
            "field error at the samples {with_err} with the bias modelled, {without_err} without"
        );
    }

    #[test]
    fn a_mast_beside_the_hover_tells_the_swarms_shared_error_from_the_wind() {
        // All five vehicles off by the same +0.3 / -0.2 m/s (plus their own constants): no
        // comparison inside the swarm tells it from the wind. They hover for 60 s at 10 m
        // within 12 m of a mast, then climb; the mast (REFERENCE_INSTRUMENT) is unbiased.
        let mean = [3.0, -1.0, 0.0];
        let shared = [0.3, -0.2, 0.0];
        let own = [
            [0.1, -0.05, 0.0],
            [-0.1, 0.1, 0.0],
            [0.05, 0.05, 0.0],
            [-0.05, -0.1, 0.0],
            [0.0, 0.0, 0.0],
        ];
        let prior = draw_prior(mean);
        let mut d = Conditioning::default();
        for k in 0..90 {
            let t = 4.0 * k as f64;
            for (v, (n, e)) in SLOTS.into_iter().enumerate() {
                let p = match t < 60.0 {
                    true => [0.25 * n, 0.25 * e, 10.0, t],
                    false => [n, e, 10.0 + 2.94 * (t - 60.0), t],
                };
                d.points.push(p);
                d.noise.push([0.05; 3]);
                d.vehicle.push(v as u32);
            }
            if t < 60.0 {
                d.points.push([0.0, -5.0, 10.0, t]);
                d.noise.push([0.02; 3]);
                d.vehicle.push(REFERENCE_INSTRUMENT);
            }
        }
        let field = draw_at(&prior, mean, &d.points, &d.vehicle);
        let mut normal = standard_normal(13);
        d.wind = field
            .iter()
            .zip(&d.vehicle)
            .map(|(f, &v)| match v == REFERENCE_INSTRUMENT {
                true => std::array::from_fn(|c| f[c] + 0.02 * normal()),
                false => {
                    std::array::from_fn(|c| f[c] + shared[c] + own[v as usize][c] + 0.05 * normal())
                }
            })
            .collect();
        let vehicles: Vec<usize> = (0..d.points.len())
            .filter(|&i| d.vehicle[i] != REFERENCE_INSTRUMENT)
            .collect();
        let keep = |d: &Conditioning, with_mast: bool| {
            let idx: Vec<usize> = (0..d.points.len())
                .filter(|&i| with_mast || d.vehicle[i] != REFERENCE_INSTRUMENT)
                .collect();
            Conditioning {
                points: idx.iter().map(|&i| d.points[i]).collect(),
                wind: idx.iter().map(|&i| d.wind[i]).collect(),
                noise: idx.iter().map(|&i| d.noise[i]).collect(),
                vehicle: idx.iter().map(|&i| d.vehicle[i]).collect(),
            }
        };
        let rmse = |with_mast: bool| {
            let data = keep(&d, with_mast);
            let cfg = OiConfig {
                layers: false,
                ..OiConfig::default()
            };
            let e = estimate(&data, &linear_basis(), &cfg).unwrap();
            let prior = Prior::new(e.params, e.sigma.clone(), e.advection, None);
            let post = Posterior::new(prior, linear_basis(), &data).unwrap();
            let pts: Vec<[f64; 4]> = vehicles.iter().map(|&i| d.points[i]).collect();
            let m = post.mean(&pts);
            let se: f64 = m
                .iter()
                .zip(vehicles.iter().map(|&i| field[i]))
                .map(|(a, b)| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2))
                .sum();
            (se / (2 * m.len()) as f64).sqrt()
        };
        let (with, without) = (rmse(true), rmse(false));
        assert!(
            without > 0.2,
            "without the mast the shared error stays: {without}"
        );
        assert!(
            with < 0.5 * without,
            "field error {with} with the mast, {without} without"
        );
    }
}
