//! Airframe identification from a flight log: the constants the drag inversion needs (thrust
//! scale, drag per unit mass horizontally and vertically, the motor lag if the log resolves
//! it), estimated jointly with a slowly varying wind, so it works in wind.
//!
//! Only ratios to the mass are identifiable from accelerations: the thrust per unit mass
//! `s T / m` and the drag per unit mass `c = rho C_d / (2 m)`. With the start airframe's mass
//! `m` (and its `k_T`, motor limits and, for a ULog, its `max_thrust_n`) the written
//! `[airframe]` has the *effective* mass `m / s`, for which the logged command gives the
//! thrust the vehicle flew with, and `C_d = 2 c (m / s) / rho`: the drag inversion with it
//! inverts the identified model exactly. `[identification]` keeps the constants themselves
//! with their 1-sigma. Method, limits and how to fly for it: `sim-host/docs/identify.md`.

mod fit;
mod samples;

use crate::flight::config::FlightConfig;
use crate::formats::flight_log::FlightLogRow;
use estimator_core::AirframeParams;
use fit::{Fit, Flight, N_PER_FLIGHT, N_SHARED, Problem};
use nalgebra::DVector;
use samples::{SETTLE_SAMPLES, Sample};
use serde::{Deserialize, Serialize};

/// Motor lags the search tries, s.
const TAU_GRID: [f64; 12] = [
    0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.15, 0.18, 0.22, 0.27, 0.33, 0.40,
];

/// Ground speed above which a sample counts as moving, m/s.
const MOVING_SPEED: f64 = 2.0;
/// Vertical speed above which a sample counts as climbing or descending, m/s.
const CLIMBING_SPEED: f64 = 1.0;
/// Least fraction of moving samples, and of climbing ones.
const MIN_MOVING_FRACTION: f64 = 0.1;
const MIN_CLIMBING_FRACTION: f64 = 0.05;
/// Least number of 45 deg heading sectors the moving samples cover.
const MIN_HEADING_SECTORS: usize = 3;
/// Least samples (30 s at 10 Hz).
const MIN_SAMPLES: usize = 300;
/// Largest relative 1-sigma of an identified constant.
const MAX_RELATIVE_SIGMA: f64 = 0.2;
/// Length of the blocks the jackknife leaves out, s (chosen on the `identification-tuning`
/// seeds: 20, 30, 40 and 60 s tried; sim-host/docs/identify.md).
const JACKKNIFE_BLOCK_S: f64 = 20.0;
/// Fewest blocks for a jackknife; a shorter log keeps the normal equations' sigmas alone.
const MIN_JACKKNIFE_BLOCKS: usize = 8;

/// How to identify.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// Wind knot spacing, s (the wind is linear between knots).
    pub knot_s: f64,
    /// Log sample period, s.
    pub period: f64,
    /// 1-sigma of the vertical accelerometer's bias left after the navigation filter, m/s^2:
    /// constant over a flight, it passes for a thrust-scale error of `b / g` that no fit over
    /// the flight can tell apart, so the thrust scale's 1-sigma carries it. Default: the
    /// typical noise's residual bias (`SensorNoiseParams::TYPICAL`), 0.03 m/s^2.
    pub accel_bias_sigma: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            knot_s: 20.0,
            period: 0.1,
            accel_bias_sigma: crate::flight::sensors::SensorNoiseParams::TYPICAL
                .acceleration
                .bias
                .z,
        }
    }
}

/// Why a log could not be identified.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// The log lacks the motion the constants are identified from.
    #[error(
        "{source_name}: no excitation: {what}; fly the identification flight (examples/missions/identify.toml, sim-host/docs/identify.md)"
    )]
    NoExcitation {
        /// The log.
        source_name: String,
        /// What is missing, with the measured figure.
        what: String,
    },
    /// A constant came out with too large an uncertainty, or the fit failed.
    #[error("{source_name}: {what}")]
    Unresolved {
        /// The log.
        source_name: String,
        /// Which constant, its value and 1-sigma.
        what: String,
    },
}

/// The `[identification]` table: the constants with their 1-sigma and how they were found.
/// Each sigma is the larger of a block jackknife (the fit repeated with each 20 s of a flight
/// left out, `jackknife_blocks` of them) and the weighted normal equations' with their
/// variance inflated by `1 + 2 sum rho_k` over the residuals' autocorrelation up to 10 s
/// (turbulence is not white noise); the thrust scale's adds the accelerometer bias's
/// `accel_bias_sigma / g` (over the square root of the flights) in quadrature.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentificationRecord {
    /// The log identified (several joined by ` + `).
    pub log: String,
    /// Flights the fit used: each with its own wind, all with the one airframe.
    #[serde(default = "one_flight")]
    pub flights: usize,
    /// Samples the fit used, over all flights.
    pub samples: usize,
    /// The start airframe's mass the ratios refer to, kg.
    pub start_mass: f64,
    /// Thrust over what the start airframe predicts from the logged command.
    pub thrust_scale: f64,
    pub thrust_scale_sigma: f64,
    /// `rho C_d,xy / (2 m)`, 1/m.
    pub drag_xy_per_mass: f64,
    pub drag_xy_per_mass_sigma: f64,
    /// `rho C_d,z / (2 m)`, 1/m.
    pub drag_z_per_mass: f64,
    pub drag_z_per_mass_sigma: f64,
    /// Whether the log resolved the motor lag; if not, `motor_tau` is the start airframe's.
    pub motor_tau_resolved: bool,
    /// Motor lag, s, and its 1-sigma (NaN when not resolved).
    pub motor_tau: f64,
    pub motor_tau_sigma: f64,
    /// Residual RMS of the acceleration balance per axis (N, E, D), m/s^2.
    pub residual_rms: [f64; 3],
    /// The variance inflation the normal equations' sigmas carry for the residuals'
    /// correlation in time.
    pub variance_inflation: f64,
    /// Blocks the jackknife left out in turn (0: the log was too short for one, or the
    /// record predates it, and the sigmas are the normal equations').
    #[serde(default)]
    pub jackknife_blocks: usize,
    /// The vertical accelerometer bias 1-sigma the thrust scale's 1-sigma carries, m/s^2.
    #[serde(default)]
    pub accel_bias_sigma: f64,
    /// Wind knot spacing, s.
    pub wind_knot_s: f64,
    /// Mean of the fitted wind over the used samples of every flight (N, E, D), m/s.
    pub mean_wind: [f64; 3],
}

/// A record written before several flights could be identified together came from one.
fn one_flight() -> usize {
    1
}

/// One flight log of the vehicle: its rows (time order; gaps split segments) and the name
/// errors and the record give it.
#[derive(Clone, Copy, Debug)]
pub struct FlightRows<'a> {
    pub rows: &'a [FlightLogRow],
    pub name: &'a str,
}

/// What `identify` returns: the airframe for the drag inversion and the record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Identification {
    /// The start airframe with mass, `cd_xy`, `cd_z` (and `motor_tau` if resolved) identified.
    pub airframe: AirframeParams,
    /// The constants, their 1-sigma, the residuals.
    pub identification: IdentificationRecord,
}

impl Identification {
    /// The flight-config TOML `--config` loads (`[airframe]`, `[identification]`).
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).expect("an identification serialises to TOML");
        format!(
            "# Written by `sim-host identify` from {}: the [airframe] for the drag inversion (mass is\n# the effective mass, start mass / thrust_scale); [identification] keeps the constants.\n{body}",
            self.identification.log
        )
    }
}

/// Identifies the airframe of one vehicle's `rows` (time order; gaps split segments),
/// starting from `start`'s airframe. `source_name` names the log in errors.
pub fn identify(
    rows: &[FlightLogRow],
    start: &FlightConfig,
    opts: &IdentifyOptions,
    source_name: &str,
) -> Result<Identification, IdentifyError> {
    identify_flights(
        &[FlightRows {
            rows,
            name: source_name,
        }],
        start,
        opts,
    )
}

/// Identifies one airframe from several flights of the vehicle, each with its own wind: the
/// turbulence of independent flights averages out of the constants (sim-host/docs/identify.md).
pub fn identify_flights(
    flights: &[FlightRows],
    start: &FlightConfig,
    opts: &IdentifyOptions,
) -> Result<Identification, IdentifyError> {
    let source_name = flights
        .iter()
        .map(|f| f.name)
        .collect::<Vec<_>>()
        .join(" + ");
    let a0 = start.airframe;
    let unresolved = |what: String| IdentifyError::Unresolved {
        source_name: source_name.clone(),
        what,
    };
    if flights.is_empty() {
        return Err(unresolved("no flight log given".into()));
    }
    let all: Vec<Vec<Sample>> = flights
        .iter()
        .map(|f| samples::samples(f.rows, opts.period))
        .collect();
    let used: Vec<Vec<usize>> = all
        .iter()
        .map(|a| {
            (0..a.len())
                .filter(|&i| a[i].since_start >= SETTLE_SAMPLES)
                .collect()
        })
        .collect();
    for (f, u) in flights.iter().zip(&used) {
        if u.is_empty() {
            return Err(IdentifyError::NoExcitation {
                source_name: f.name.to_string(),
                what: format!(
                    "no usable samples (10 Hz, {SETTLE_SAMPLES} left out after each gap)"
                ),
            });
        }
    }
    let pooled: Vec<&Sample> = all
        .iter()
        .zip(&used)
        .flat_map(|(a, u)| u.iter().map(|&i| &a[i]))
        .collect();
    check_excitation(&pooled, &source_name)?;
    let knots: Vec<Vec<f64>> = all
        .iter()
        .zip(&used)
        .map(|(a, u)| knots(a, u, opts.knot_s))
        .collect();
    // Each flight's reference height for its shear and the index of its block in theta.
    let mut layout: Vec<(f64, usize)> = Vec::with_capacity(flights.len());
    let mut n_params = N_SHARED;
    for k in 0..flights.len() {
        let h_ref = used[k].iter().map(|&i| all[k][i].height).sum::<f64>() / used[k].len() as f64;
        layout.push((h_ref, n_params));
        n_params += N_PER_FLIGHT + 3 * knots[k].len();
    }
    let flights_at = |tau: f64| -> Vec<Flight> {
        (0..flights.len())
            .map(|k| Flight {
                samples: &all[k],
                used: &used[k],
                thrust: samples::lagged_thrust(&all[k], &a0, tau, opts.period),
                knots: &knots[k],
                h_ref: layout[k].0,
                offset: layout[k].1,
            })
            .collect()
    };
    let fit_at = |flights: &[Flight], theta: DVector<f64>, sigma: Option<[f64; 2]>| {
        let problem = Problem {
            flights,
            mass: a0.mass,
            gravity: a0.gravity,
        };
        problem.fit(theta, sigma)
    };
    let failed =
        || unresolved("the least-squares fit did not converge (singular normal equations)".into());
    let start_flights = flights_at(a0.motor_tau);
    let theta0 = initial_theta(&start_flights, &a0, n_params);
    let first = fit_at(&start_flights, theta0, None).ok_or_else(failed)?;
    let inflation = first.inflation;
    // The lag: the cost on a grid with the first fit's weights, a parabola through the
    // lowest three; resolved when the minimum is inside the grid and the 1-sigma (cost up by
    // the inflation factor) is under half the lag.
    let costs: Vec<f64> = TAU_GRID
        .iter()
        .map(|&tau| {
            fit_at(&flights_at(tau), first.theta.clone(), Some(first.sigma))
                .map_or(f64::INFINITY, |f| f.cost)
        })
        .collect();
    let lag = resolve_lag(&costs, inflation);
    let final_flights = flights_at(lag.map_or(a0.motor_tau, |(tau, _)| tau));
    let fit = fit_at(&final_flights, first.theta.clone(), None).ok_or_else(failed)?;
    let normal_sigma: [f64; 3] =
        std::array::from_fn(|k| (fit.covariance[(k, k)] * inflation).sqrt());
    let jackknife = jackknife(&fit, &final_flights, fit_at);
    let mut sigma = match jackknife {
        Some((jk, _)) => std::array::from_fn(|k| jk[k].max(normal_sigma[k])),
        None => normal_sigma,
    };
    let bias = opts.accel_bias_sigma / a0.gravity / (flights.len() as f64).sqrt();
    sigma[0] = sigma[0].hypot(bias);
    let uncertainty = Uncertainty {
        sigma,
        inflation,
        jackknife_blocks: jackknife.map_or(0, |(_, b)| b),
    };
    record(
        &fit,
        &final_flights,
        &a0,
        lag,
        &uncertainty,
        opts,
        &source_name,
    )
    .map_err(unresolved)
}

/// The 1-sigmas of `[s, c_xy, c_z]` and what they were made of.
struct Uncertainty {
    sigma: [f64; 3],
    inflation: f64,
    jackknife_blocks: usize,
}

/// Block-jackknife 1-sigma of the shared constants `[s, c_xy, c_z]` and the number of blocks:
/// the final fit repeated (with its weights, from its parameters) with each block of about
/// [`JACKKNIFE_BLOCK_S`] of one flight left out. The turbulence the knots do not follow is
/// correlated over seconds to minutes, which the normal equations' inflation (summed over
/// 10 s) undercounts; a block this long carries it. None under [`MIN_JACKKNIFE_BLOCKS`]
/// blocks or when a refit fails.
fn jackknife<'a>(
    fit: &Fit,
    flights: &[Flight<'a>],
    fit_at: impl Fn(&[Flight], DVector<f64>, Option<[f64; 2]>) -> Option<Fit>,
) -> Option<([f64; 3], usize)> {
    // Each used sample's block, per flight: the flight's span cut into equal blocks.
    let block_of: Vec<Vec<usize>> = flights
        .iter()
        .map(|f| {
            let t = |k: usize| f.samples[f.used[k]].t;
            let (t0, t1) = (t(0), t(f.used.len() - 1));
            let n = ((t1 - t0) / JACKKNIFE_BLOCK_S).round().max(1.0);
            let len = ((t1 - t0) / n).max(f64::MIN_POSITIVE);
            f.used
                .iter()
                .map(|&i| (((f.samples[i].t - t0) / len) as usize).min(n as usize - 1))
                .collect()
        })
        .collect();
    let blocks: Vec<(usize, usize)> = block_of
        .iter()
        .enumerate()
        .flat_map(|(k, b)| (0..b.iter().max().map_or(0, |m| m + 1)).map(move |j| (k, j)))
        .collect();
    if blocks.len() < MIN_JACKKNIFE_BLOCKS {
        return None;
    }
    let mut estimates: Vec<[f64; 3]> = Vec::with_capacity(blocks.len());
    for &(left_flight, left_block) in &blocks {
        let kept: Vec<Vec<usize>> = flights
            .iter()
            .zip(&block_of)
            .enumerate()
            .map(|(k, (f, b))| {
                f.used
                    .iter()
                    .zip(b)
                    .filter(|&(_, &j)| k != left_flight || j != left_block)
                    .map(|(&i, _)| i)
                    .collect()
            })
            .collect();
        let without: Vec<Flight> = flights
            .iter()
            .zip(&kept)
            .map(|(f, used)| Flight {
                used,
                thrust: f.thrust.clone(),
                ..*f
            })
            .collect();
        let refit = fit_at(&without, fit.theta.clone(), Some(fit.sigma))?;
        estimates.push(std::array::from_fn(|k| refit.theta[k]));
    }
    let n = estimates.len() as f64;
    let sigma = std::array::from_fn(|k| {
        let mean = estimates.iter().map(|e| e[k]).sum::<f64>() / n;
        let ss: f64 = estimates.iter().map(|e| (e[k] - mean).powi(2)).sum();
        ((n - 1.0) / n * ss).sqrt()
    });
    Some((sigma, blocks.len()))
}

/// Drag per unit mass `rho C_d / (2 m)` of airframe `a`, horizontal and vertical, 1/m: the
/// constants the fit identifies.
pub fn drag_per_mass(a: &AirframeParams) -> [f64; 2] {
    [a.cd_xy, a.cd_z].map(|cd| 0.5 * a.air_density * cd / a.mass)
}

/// The motor lag and its 1-sigma from the grid costs, if resolved.
fn resolve_lag(costs: &[f64], inflation: f64) -> Option<(f64, f64)> {
    let k = (0..costs.len()).min_by(|&i, &j| costs[i].total_cmp(&costs[j]))?;
    if k == 0 || k + 1 == costs.len() {
        return None;
    }
    let (x, y) = (
        [TAU_GRID[k - 1], TAU_GRID[k], TAU_GRID[k + 1]],
        [costs[k - 1], costs[k], costs[k + 1]],
    );
    // Parabola y = c2 (x - x*)^2 + y*, through three unequally spaced points.
    let d1 = (y[1] - y[0]) / (x[1] - x[0]);
    let d2 = (y[2] - y[1]) / (x[2] - x[1]);
    let c2 = (d2 - d1) / (x[2] - x[0]);
    // Not a minimum (or NaN): unresolved.
    if c2.is_nan() || c2 <= 0.0 {
        return None;
    }
    let tau = 0.5 * (x[0] + x[1]) - d1 / (2.0 * c2);
    let sigma = (inflation / c2).sqrt();
    (tau > 0.0 && sigma < 0.5 * tau).then_some((tau, sigma))
}

/// Knots every `knot_s` from the first used sample to past the last.
fn knots(all: &[Sample], used: &[usize], knot_s: f64) -> Vec<f64> {
    let (t0, t1) = (all[used[0]].t, all[*used.last().unwrap()].t);
    let n = ((t1 - t0) / knot_s).ceil().max(1.0) as usize;
    (0..=n).map(|k| t0 + k as f64 * knot_s).collect()
}

/// Start values: the start airframe's constants, no shear, each knot's wind the mean drag
/// inversion of the start airframe over the samples nearest it (0 where none).
fn initial_theta(flights: &[Flight], a0: &AirframeParams, n_params: usize) -> DVector<f64> {
    let c = drag_per_mass(a0);
    let mut theta = DVector::zeros(n_params);
    theta[0] = 1.0;
    theta[1] = c[0];
    theta[2] = c[1];
    for f in flights {
        let knots = f.knots;
        let step = knots.get(1).map_or(1.0, |k1| k1 - knots[0]);
        let mut sum = vec![[0.0; 3]; knots.len()];
        let mut n = vec![0usize; knots.len()];
        for &i in f.used {
            let s = &f.samples[i];
            let force: [f64; 3] = std::array::from_fn(|k| {
                s.acc[k] + f.thrust[i] / a0.mass * s.zb[k] - if k == 2 { a0.gravity } else { 0.0 }
            });
            let q = [force[0] / c[0], force[1] / c[0], force[2] / c[1]];
            let speed = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt().sqrt();
            if speed > 0.0 {
                let j = (((s.t - knots[0]) / step).round() as usize).min(knots.len() - 1);
                for k in 0..3 {
                    sum[j][k] += s.vel[k] + q[k] / speed;
                }
                n[j] += 1;
            }
        }
        for j in 0..knots.len() {
            for k in 0..3 {
                theta[f.knot_index(j, k)] = if n[j] > 0 {
                    sum[j][k] / n[j] as f64
                } else {
                    0.0
                };
            }
        }
    }
    theta
}

/// Refuses a log without the motion the constants need, naming what is missing.
fn check_excitation(used: &[&Sample], source_name: &str) -> Result<(), IdentifyError> {
    let none = |what: String| IdentifyError::NoExcitation {
        source_name: source_name.to_string(),
        what,
    };
    if used.len() < MIN_SAMPLES {
        return Err(none(format!(
            "{} usable samples (10 Hz, {SETTLE_SAMPLES} left out after each gap), at least {MIN_SAMPLES} needed",
            used.len()
        )));
    }
    let n = used.len() as f64;
    let moving: Vec<&&Sample> = used
        .iter()
        .filter(|s| s.ground_speed() > MOVING_SPEED)
        .collect();
    let fraction = moving.len() as f64 / n;
    if fraction < MIN_MOVING_FRACTION {
        return Err(none(format!(
            "the horizontal ground speed exceeds {MOVING_SPEED} m/s in {:.1} % of the samples, at least {:.0} % needed (a hover cannot separate drag from wind)",
            100.0 * fraction,
            100.0 * MIN_MOVING_FRACTION
        )));
    }
    let mut sectors = [false; 8];
    for s in &moving {
        let heading = s.vel[1].atan2(s.vel[0]).rem_euclid(std::f64::consts::TAU);
        sectors[((heading / std::f64::consts::FRAC_PI_4) as usize).min(7)] = true;
    }
    let covered = sectors.iter().filter(|&&x| x).count();
    if covered < MIN_HEADING_SECTORS {
        return Err(none(format!(
            "the moving samples cover {covered} of 8 heading sectors (45 deg), at least {MIN_HEADING_SECTORS} needed"
        )));
    }
    let climbing = used
        .iter()
        .filter(|s| s.vel[2].abs() > CLIMBING_SPEED)
        .count() as f64
        / n;
    if climbing < MIN_CLIMBING_FRACTION {
        return Err(none(format!(
            "the vertical speed exceeds {CLIMBING_SPEED} m/s in {:.1} % of the samples, at least {:.0} % needed (vertical drag needs climbs and descents)",
            100.0 * climbing,
            100.0 * MIN_CLIMBING_FRACTION
        )));
    }
    Ok(())
}

/// The identification from the final fit, or what is unresolved.
#[allow(clippy::too_many_arguments)]
fn record(
    fit: &Fit,
    flights: &[Flight],
    a0: &AirframeParams,
    lag: Option<(f64, f64)>,
    uncertainty: &Uncertainty,
    opts: &IdentifyOptions,
    source_name: &str,
) -> Result<Identification, String> {
    let value = |k: usize| fit.theta[k];
    let sigma = |k: usize| uncertainty.sigma[k];
    for (k, name) in [
        (0, "thrust_scale"),
        (1, "drag_xy_per_mass"),
        (2, "drag_z_per_mass"),
    ] {
        if !(value(k) > 0.0 && sigma(k) <= MAX_RELATIVE_SIGMA * value(k)) {
            return Err(format!(
                "{name} = {:.4} +- {:.4} (1-sigma) is not resolved (over {:.0} % or not positive): the log lacks the motion it is identified from; fly examples/missions/identify.toml",
                value(k),
                sigma(k),
                100.0 * MAX_RELATIVE_SIGMA
            ));
        }
    }
    let mass = a0.mass / value(0);
    let samples: usize = flights.iter().map(|f| f.used.len()).sum();
    let mut mean_wind = [0.0; 3];
    for f in flights {
        for &i in f.used {
            let w = f.wind(&fit.theta, i);
            for (m, wk) in mean_wind.iter_mut().zip(w) {
                *m += wk / samples as f64;
            }
        }
    }
    let airframe = AirframeParams {
        mass,
        cd_xy: 2.0 * value(1) * mass / a0.air_density,
        cd_z: 2.0 * value(2) * mass / a0.air_density,
        motor_tau: lag.map_or(a0.motor_tau, |(tau, _)| tau),
        ..*a0
    };
    Ok(Identification {
        airframe,
        identification: IdentificationRecord {
            log: source_name.to_string(),
            flights: flights.len(),
            samples,
            start_mass: a0.mass,
            thrust_scale: value(0),
            thrust_scale_sigma: sigma(0),
            drag_xy_per_mass: value(1),
            drag_xy_per_mass_sigma: sigma(1),
            drag_z_per_mass: value(2),
            drag_z_per_mass_sigma: sigma(2),
            motor_tau_resolved: lag.is_some(),
            motor_tau: airframe.motor_tau,
            motor_tau_sigma: lag.map_or(f64::NAN, |(_, s)| s),
            residual_rms: fit.rms,
            variance_inflation: uncertainty.inflation,
            jackknife_blocks: uncertainty.jackknife_blocks,
            accel_bias_sigma: opts.accel_bias_sigma,
            wind_knot_s: opts.knot_s,
            mean_wind,
        },
    })
}
