//! What the PINN learns from and where its physics is enforced: observations along the tracks,
//! collocation points over the domain and time window, and the one coordinate scaling every
//! network input goes through.

use std::collections::BTreeMap;
use std::path::Path;
use std::str::FromStr;

use anyhow::Context;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use sim_host::atmosphere::{Domain, WindNed};
use sim_host::blob_choice::WeightsBlob;
use sim_host::estimator_setup::{estimator_params, replay_log};
use sim_host::eval::replay::ReplayedSample;
use sim_host::flight::config::FlightConfig;
use sim_host::formats::flight_log::FlightLog;
use sim_host::ned::height_of_down;

/// The `vehicle` of an outside reference's observations (a mast's sonic anemometer,
/// [`crate::calibration`]): no constant error of its own, and its noise is its own stated
/// 1-sigma, not scaled with the estimator's.
pub const REFERENCE_INSTRUMENT: u32 = u32::MAX;

/// One wind observation: a place, a time and the wind (NED, m/s) seen there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// North, m.
    pub north: f64,
    /// East, m.
    pub east: f64,
    /// Height above ground, m (positive up).
    pub height: f64,
    /// Time since mission start, s.
    pub t: f64,
    /// The vehicle that observed it (the log's `uas`): its errors share a constant part
    /// (sensor biases), which the interpolation can model ([`crate::oi::OiConfig::vehicle_bias`]).
    pub vehicle: u32,
    /// Observed wind (U_N, U_E, U_D), m/s; U_D positive down.
    pub wind: WindNed<f64>,
    /// Per-component 1-sigma of the observation, m/s, where the source gives one.
    pub sigma: Option<WindNed<f64>>,
    /// The true wind at the same place and time (from the flight log), for metric (a) and the
    /// true-wind baseline.
    pub truth: WindNed<f64>,
}

/// Where the observed winds come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObservationSource {
    /// The true wind logged along the tracks: separates reconstruction from estimation error.
    Truth,
    /// The estimator core replayed over the log's frames (the physics estimator without weights).
    Core,
    /// Analysis only: the core's estimates less the constant error all vehicles share (the
    /// mean over vehicles of each vehicle's mean error against the logged true wind). No
    /// comparison inside the swarm can tell that part from the wind; this measures what it
    /// costs (pinn/docs/oi.md).
    CoreLessCommonBias,
    /// Analysis only: the core's estimates less each vehicle's own constant error (its mean
    /// error against the logged true wind), as if every vehicle were calibrated against a
    /// reference.
    CoreLessVehicleBias,
}

impl ObservationSource {
    /// Every name `--observations` takes, as [`FromStr`] reads them.
    pub const NAMES: [&'static str; 4] = [
        "core",
        "truth",
        "core-less-common-bias",
        "core-less-vehicle-bias",
    ];

    /// Whether the estimator core runs (every source but the logged wind).
    pub fn runs_core(self) -> bool {
        self != Self::Truth
    }
}

impl FromStr for ObservationSource {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "truth" => Ok(Self::Truth),
            "core" => Ok(Self::Core),
            "core-less-common-bias" => Ok(Self::CoreLessCommonBias),
            "core-less-vehicle-bias" => Ok(Self::CoreLessVehicleBias),
            other => Err(format!(
                "--observations: unknown source {other:?}, expected one of {}",
                Self::NAMES.join(", ")
            )),
        }
    }
}

impl std::fmt::Display for ObservationSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Truth => "truth",
            Self::Core => "core",
            Self::CoreLessCommonBias => "core-less-common-bias",
            Self::CoreLessVehicleBias => "core-less-vehicle-bias",
        })
    }
}

/// Reads the observations of a flight log (the one touch point with the log and the core).
/// `weights` is an estimator blob for `Core`; without one the physics estimator runs alone.
/// `config` is the vehicle that flew (its airframe and log rate; else the blob's).
pub fn read_observations(
    log_path: &Path,
    source: ObservationSource,
    weights: Option<&WeightsBlob>,
    config: Option<&FlightConfig>,
) -> anyhow::Result<Vec<Observation>> {
    let log = FlightLog::read(log_path)?;
    let period = log_period(&log)
        .with_context(|| format!("{}: fewer than two rows per vehicle", log_path.display()))?;
    Ok(estimate_log(&log, period, source, weights, config)?.1)
}

/// The observations of `log` (rows `period` s apart) from `source`, with the replayed samples
/// they came from (none for the true wind): the one branch between the truth and the core.
pub fn estimate_log(
    log: &FlightLog,
    period: f64,
    source: ObservationSource,
    weights: Option<&WeightsBlob>,
    config: Option<&FlightConfig>,
) -> anyhow::Result<(Vec<ReplayedSample>, Vec<Observation>)> {
    match source {
        ObservationSource::Truth => Ok((Vec::new(), observations_of_truth(log))),
        core => {
            let params = estimator_params(config, weights);
            let samples = replay_log(log, period, weights, &params)?;
            let mut observations = observations_of(&samples);
            match core {
                ObservationSource::CoreLessCommonBias => remove_bias(&mut observations, true),
                ObservationSource::CoreLessVehicleBias => remove_bias(&mut observations, false),
                _ => {}
            }
            Ok((samples, observations))
        }
    }
}

/// Each vehicle's mean error against the logged true wind, per component, by vehicle.
pub fn vehicle_mean_errors(obs: &[Observation]) -> BTreeMap<u32, [f64; 3]> {
    let mut sums: BTreeMap<u32, ([f64; 3], usize)> = BTreeMap::new();
    for o in obs {
        let (w, t) = (o.wind.to_array(), o.truth.to_array());
        let e = sums.entry(o.vehicle).or_insert(([0.0; 3], 0));
        for k in 0..3 {
            e.0[k] += w[k] - t[k];
        }
        e.1 += 1;
    }
    sums.into_iter()
        .map(|(v, (s, n))| (v, s.map(|x| x / n as f64)))
        .collect()
}

/// Takes off the observations either the swarm's common constant error (`common_only`: the
/// mean over vehicles of [`vehicle_mean_errors`]) or each vehicle's own (analysis only: it
/// reads the truth).
fn remove_bias(obs: &mut [Observation], common_only: bool) {
    let means = vehicle_mean_errors(obs);
    let mut common = [0.0; 3];
    for m in means.values() {
        for k in 0..3 {
            common[k] += m[k] / means.len() as f64;
        }
    }
    for o in obs {
        let b = if common_only {
            common
        } else {
            means[&o.vehicle]
        };
        let w = o.wind.to_array();
        o.wind = WindNed::from_array(std::array::from_fn(|k| w[k] - b[k]));
    }
}

/// The true wind logged along the tracks, every row an observation with no sigma of its own.
pub fn observations_of_truth(log: &FlightLog) -> Vec<Observation> {
    log.rows
        .iter()
        .map(|r| Observation {
            north: r.pos.x,
            east: r.pos.y,
            height: height_of_down(r.pos.z),
            t: r.t,
            vehicle: r.uas,
            wind: r.wind,
            sigma: None,
            truth: r.wind,
        })
        .collect()
}

/// The observations of replayed estimates: every fresh estimate (not warming up, not held),
/// each placed at its sample ([`sim_host::eval::align`]) and carrying the one noise model of
/// every core observation (see `observation_sigma`). Samples without a finite sigma (a
/// frame the inversion could not invert) are left out.
pub fn observations_of(samples: &[ReplayedSample]) -> Vec<Observation> {
    samples
        .iter()
        .filter(|s| s.is_scored())
        .filter_map(|s| {
            Some(Observation {
                north: s.pos.x,
                east: s.pos.y,
                height: height_of_down(s.pos.z),
                t: s.t,
                vehicle: s.uas,
                wind: WindNed::from_array(s.estimate.wind.to_array().map(f64::from)),
                sigma: Some(observation_sigma(&s.estimate)?),
                truth: s.truth,
            })
        })
        .collect()
}

/// The noise model of a core observation, the same whichever estimator answered: the drag
/// inversion's 1-sigma at the sample (its linearised response to the core's input-noise
/// model). The network reads the same frames and corrects that inversion, so the sigma ranks
/// its samples the same way (large at low airspeed); one unit, m/s, for every weight.
fn observation_sigma(e: &estimator_core::Estimate) -> Option<WindNed<f64>> {
    let sigma = e.physics_sigma.to_array().map(f64::from);
    sigma
        .iter()
        .all(|s| s.is_finite() && *s > 0.0)
        .then_some(WindNed::from_array(sigma))
}

/// The log interval: the smallest positive step between a vehicle's consecutive rows.
fn log_period(log: &FlightLog) -> Option<f64> {
    let uas = *log.vehicles().first()?;
    let t: Vec<f64> = log.vehicle(uas).map(|r| r.t).collect();
    t.windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .reduce(f64::min)
}

/// The space-time box the reconstruction covers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// North extent, m.
    pub north: [f64; 2],
    /// East extent, m.
    pub east: [f64; 2],
    /// Height extent above ground, m.
    pub height: [f64; 2],
    /// Time extent, s.
    pub t: [f64; 2],
}

impl Window {
    /// The atmosphere's domain over the time window `t`.
    pub fn new(domain: &Domain, t: [f64; 2]) -> Self {
        Self {
            north: domain.north,
            east: domain.east,
            height: domain.height,
            t,
        }
    }
}

/// Number of network input columns: the four scaled coordinates and the two unit coordinates
/// the Fourier features are built on.
pub const INPUT_COLUMNS: usize = 6;

/// The coordinate scaling, in one place: x, y, z standardised over the domain (the mean and
/// standard deviation of a uniform distribution over it), t to [-1, 1]; the Fourier features
/// use z / Z and t / T measured from the window's start. Saved with the run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// The reconstruction window.
    pub window: Window,
    /// Mean of north, east, height over the domain, m.
    pub mean: [f64; 3],
    /// Standard deviation of north, east, height over the domain, m.
    pub std: [f64; 3],
}

impl Scaling {
    /// The scaling of `window`.
    pub fn new(window: Window) -> Self {
        let ext = [window.north, window.east, window.height];
        Self {
            window,
            mean: ext.map(|[lo, hi]| 0.5 * (lo + hi)),
            std: ext.map(|[lo, hi]| ((hi - lo) / 12f64.sqrt()).max(1e-9)),
        }
    }

    /// Vertical extent Z, m.
    pub fn z_extent(&self) -> f64 {
        (self.window.height[1] - self.window.height[0]).max(1e-9)
    }

    /// Time extent T, s.
    pub fn t_extent(&self) -> f64 {
        (self.window.t[1] - self.window.t[0]).max(1e-9)
    }

    /// The network input row of a point: [x_s, y_s, z_s, t_s, z / Z, t / T].
    pub fn input(&self, north: f64, east: f64, height: f64, t: f64) -> [f32; INPUT_COLUMNS] {
        let uz = (height - self.window.height[0]) / self.z_extent();
        let ut = (t - self.window.t[0]) / self.t_extent();
        [
            ((north - self.mean[0]) / self.std[0]) as f32,
            ((east - self.mean[1]) / self.std[1]) as f32,
            ((height - self.mean[2]) / self.std[2]) as f32,
            (2.0 * ut - 1.0) as f32,
            uz as f32,
            ut as f32,
        ]
    }

    /// d(input row) / d(north, east, height, t): the constant tangent each physical
    /// coordinate starts the forward-mode derivative with (per m, per s).
    pub fn input_tangents(&self) -> [[f32; INPUT_COLUMNS]; 4] {
        let mut d = [[0f32; INPUT_COLUMNS]; 4];
        d[0][0] = (1.0 / self.std[0]) as f32;
        d[1][1] = (1.0 / self.std[1]) as f32;
        d[2][2] = (1.0 / self.std[2]) as f32;
        d[2][4] = (1.0 / self.z_extent()) as f32;
        d[3][3] = (2.0 / self.t_extent()) as f32;
        d[3][5] = (1.0 / self.t_extent()) as f32;
        d
    }
}

/// Draws collocation points uniformly over the window, from a seeded stream.
pub struct CollocationSampler {
    rng: Xoshiro256PlusPlus,
    window: Window,
}

impl CollocationSampler {
    /// A sampler over `window`; same seed, same points.
    pub fn new(window: Window, seed: u64) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            window,
        }
    }

    /// `n` points (north, east, height, t).
    pub fn draw(&mut self, n: usize) -> Vec<[f64; 4]> {
        let w = self.window;
        let mut u = |[lo, hi]: [f64; 2]| lo + (hi - lo) * unit(&mut self.rng);
        (0..n)
            .map(|_| [u(w.north), u(w.east), u(w.height), u(w.t)])
            .collect()
    }
}

/// A uniform draw in [0, 1) from the top 53 bits (fixed algorithm: same seed, same bytes
/// across rand versions).
pub fn unit(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window() -> Window {
        Window {
            north: [-105.0, 105.0],
            east: [-105.0, 105.0],
            height: [0.0, 1000.0],
            t: [0.0, 400.0],
        }
    }

    /// Two vehicles whose errors are +0.3 and -0.1 m/s on U_N plus an alternating +-0.05.
    fn biased_observations() -> Vec<Observation> {
        (0..40)
            .map(|i| {
                let truth = WindNed::new(2.0 + 0.01 * i as f64, -1.0, 0.2);
                let vehicle = (i % 2) as u32;
                let bias = if vehicle == 0 { 0.3 } else { -0.1 };
                let wiggle = if (i / 2) % 2 == 0 { 0.05 } else { -0.05 };
                Observation {
                    north: 0.0,
                    east: 0.0,
                    height: i as f64,
                    t: i as f64,
                    vehicle,
                    wind: WindNed::new(truth.n + bias + wiggle, truth.e, truth.d),
                    sigma: None,
                    truth,
                }
            })
            .collect()
    }

    #[test]
    fn the_analysis_sources_take_off_the_common_or_each_vehicles_constant_error() {
        let obs = biased_observations();
        let means = vehicle_mean_errors(&obs);
        assert!((means[&0][0] - 0.3).abs() < 1e-12 && (means[&1][0] + 0.1).abs() < 1e-12);

        let mut common = obs.clone();
        remove_bias(&mut common, true);
        let after = vehicle_mean_errors(&common);
        // The shared +0.1 is gone; the vehicles still differ by 0.4.
        assert!((after[&0][0] - 0.2).abs() < 1e-12, "{after:?}");
        assert!((after[&1][0] + 0.2).abs() < 1e-12, "{after:?}");

        let mut each = obs.clone();
        remove_bias(&mut each, false);
        for m in vehicle_mean_errors(&each).values() {
            assert!(m.iter().all(|e| e.abs() < 1e-12), "{m:?}");
        }
        // What is not constant stays: the +-0.05.
        assert!((each[0].wind.n - each[0].truth.n - 0.05).abs() < 1e-12);

        for name in ObservationSource::NAMES {
            let s: ObservationSource = name.parse().unwrap();
            assert_eq!(s.to_string(), name);
            assert_eq!(s.runs_core(), name != "truth");
        }
        let e = "core-less".parse::<ObservationSource>().unwrap_err();
        assert!(e.contains("core-less-vehicle-bias"), "{e}");
    }

    #[test]
    fn scaling_maps_the_window_to_standard_ranges() {
        let s = Scaling::new(window());
        let lo = s.input(-105.0, -105.0, 0.0, 0.0);
        let hi = s.input(105.0, 105.0, 1000.0, 400.0);
        // Uniform over [lo, hi] standardised: the edges sit at -+sqrt(3).
        for k in 0..3 {
            assert!((lo[k] + 3f32.sqrt()).abs() < 1e-5, "{lo:?}");
            assert!((hi[k] - 3f32.sqrt()).abs() < 1e-5, "{hi:?}");
        }
        assert_eq!((lo[3], hi[3]), (-1.0, 1.0));
        assert_eq!((lo[4], lo[5], hi[4], hi[5]), (0.0, 0.0, 1.0, 1.0));
    }

    #[test]
    fn input_tangents_match_finite_differences() {
        let s = Scaling::new(window());
        let d = s.input_tangents();
        let p = [10.0, -20.0, 300.0, 50.0];
        for (k, dk) in d.iter().enumerate() {
            let mut q = p;
            q[k] += 1.0;
            let a = s.input(p[0], p[1], p[2], p[3]);
            let b = s.input(q[0], q[1], q[2], q[3]);
            for c in 0..INPUT_COLUMNS {
                assert!(
                    (b[c] - a[c] - dk[c]).abs() < 1e-5,
                    "coordinate {k} column {c}"
                );
            }
        }
    }

    #[test]
    fn collocation_is_seeded_and_inside_the_window() {
        let a = CollocationSampler::new(window(), 3).draw(100);
        let b = CollocationSampler::new(window(), 3).draw(100);
        let c = CollocationSampler::new(window(), 4).draw(100);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let w = window();
        for p in &a {
            for (v, [lo, hi]) in p.iter().zip([w.north, w.east, w.height, w.t]) {
                assert!((lo..=hi).contains(v));
            }
        }
    }
}
