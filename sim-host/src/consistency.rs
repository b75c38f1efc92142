//! Whether a wind estimate follows the vehicle: a check that needs no true wind, for real
//! flights.
//!
//! The wind is the same whichever way the vehicle flies; an airframe model that is wrong is
//! not. With the drag per unit mass off by a factor k, the inverted airspeed is off by about
//! sqrt(k) (quadratic drag), so the estimated wind picks up `(1 - sqrt(k))` times the
//! airspeed, which on a flight at several speeds and courses is mostly the ground velocity:
//! drag 30 % above the model gives a gain near -0.14. A model misaligned with the body (a yaw
//! offset, unequal drag along x and y) shows instead as a wind that turns with the heading.
//!
//! [`check`] fits both, by least squares over the horizontal components, each beside a wind
//! that drifts over the flight (linear between knots [`CheckOptions::drift_knot_s`] apart):
//! - `wind_N = drift_N(t) + G_NN v_N + G_NE v_E` (and `wind_E` alike), `G` the **gain on the
//!   ground velocity**; its isotropic part `(G_NN + G_EE) / 2` is the drag scale's signature;
//! - `wind = drift(t) + c_1 cos(yaw) + s_1 sin(yaw)` per component, `sqrt(c_1^2 + s_1^2)` the
//!   **heading amplitude**, when the yaw spans at least [`MIN_YAW_SPAN_DEG`].
//!
//! The 1-sigma of each is the sandwich (cluster-robust) one over blocks of
//! [`CheckOptions::block_s`]: turbulence makes samples seconds apart alike, and a vehicle
//! turning once a minute sees a minute-long gust as a heading effect, so the samples are not
//! counted as independent; only whole blocks are. The real atmosphere moves the vehicle too
//! (a gust pushes it downwind before the controller answers), so a correct airframe gives a
//! gain of a few thousandths to a hundredth, not exactly zero.

use crate::eval::replay::ReplayedSample;
use crate::formats::flight_log::FlightLog;
use serde::Serialize;

/// Least spread (standard deviation) of the ground velocity, per horizontal axis, m/s, below
/// which there is nothing to regress on (a hover).
pub const MIN_VELOCITY_SPREAD_M_S: f64 = 0.5;
/// Least span of the yaw for the heading fit, deg.
pub const MIN_YAW_SPAN_DEG: f64 = 90.0;
/// Fewest blocks ([`CheckOptions::block_s`]) the flight must span: the 1-sigma is estimated
/// from the blocks' spread.
pub const MIN_BLOCKS: usize = 5;

/// One sample of a flight: what the vehicle did and what the estimator said.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConsistencySample {
    /// Time, s.
    pub t: f64,
    /// Ground velocity north and east, m/s.
    pub velocity: [f64; 2],
    /// Yaw (heading of the body x axis), rad.
    pub yaw: f64,
    /// Estimated wind north and east, m/s.
    pub wind: [f64; 2],
}

impl ConsistencySample {
    /// The samples of an in-process replay of `log` ([`crate::eval::replay::replay`], one
    /// per row in the same order): its fresh estimates beside the logged motion.
    pub fn of_replay(log: &FlightLog, replayed: &[ReplayedSample]) -> Vec<Self> {
        log.rows
            .iter()
            .zip(replayed)
            .filter(|(_, s)| s.is_scored())
            .map(|(r, s)| {
                let w = s.estimate.wind.to_array();
                Self {
                    t: r.t,
                    velocity: [r.vel[0], r.vel[1]],
                    yaw: r.euler.yaw,
                    wind: [f64::from(w[0]), f64::from(w[1])],
                }
            })
            .collect()
    }
}

/// A value and its 1-sigma.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Measured {
    /// The value.
    pub value: f64,
    /// Its 1-sigma.
    pub sigma: f64,
}

impl Measured {
    /// True when the value is more than `k` sigma and more than `floor` from zero.
    pub fn is_significant(&self, k: f64, floor: f64) -> bool {
        self.value.abs() > k * self.sigma && self.value.abs() > floor
    }
}

/// The result of [`check`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Consistency {
    /// Samples used.
    pub samples: usize,
    /// Standard deviation of the ground velocity north and east, m/s.
    pub velocity_spread_m_s: [f64; 2],
    /// Gain of the estimated wind on the ground velocity, rows wind N, E, columns v N, E.
    pub gain: [[Measured; 2]; 2],
    /// Its isotropic part, `(G_NN + G_EE) / 2`.
    pub isotropic_gain: Measured,
    /// Span of the yaw, deg (the shortest arc holding every sample).
    pub yaw_span_deg: f64,
    /// Amplitude of the estimated wind's first harmonic in yaw, N and E, m/s; `None` when the
    /// yaw spans less than [`MIN_YAW_SPAN_DEG`].
    pub heading_amplitude_m_s: Option<[Measured; 2]>,
    /// The isotropic gain is beyond 3 sigma and [`CheckOptions::gain_floor`].
    pub follows_velocity: bool,
    /// A heading amplitude is beyond 3 sigma and [`CheckOptions::heading_floor_m_s`].
    pub turns_with_heading: bool,
}

impl Consistency {
    /// Neither dependence found.
    pub fn is_consistent(&self) -> bool {
        !self.follows_velocity && !self.turns_with_heading
    }

    /// The verdict in words.
    pub fn verdict(&self) -> String {
        let mut found = Vec::new();
        if self.follows_velocity {
            found.push(format!(
                "the wind follows the ground velocity (gain {:+.3} +- {:.3}: the airframe is off; were it the drag per unit mass alone, by about {:+.0} %)",
                self.isotropic_gain.value,
                self.isotropic_gain.sigma,
                drag_error_percent(self.isotropic_gain.value)
            ));
        }
        if let Some(a) = &self.heading_amplitude_m_s
            && self.turns_with_heading
        {
            found.push(format!(
                "the wind turns with the heading ({:.3} / {:.3} m/s N / E: the model is misaligned with the body)",
                a[0].value, a[1].value
            ));
        }
        match (found.is_empty(), &self.heading_amplitude_m_s) {
            (true, Some(_)) => {
                "consistent: the wind follows neither the ground velocity nor the heading".into()
            }
            (true, None) => format!(
                "consistent: the wind does not follow the ground velocity (the heading not tested: the yaw spans {:.0} deg, at least {MIN_YAW_SPAN_DEG} needed)",
                self.yaw_span_deg
            ),
            (false, _) => found.join("; "),
        }
    }
}

/// The drag error (the vehicle's drag over the model's, minus one, %) that an isotropic gain
/// `g` implies under quadratic drag: `g = 1 - sqrt(k)`.
pub fn drag_error_percent(g: f64) -> f64 {
    ((1.0 - g).powi(2) - 1.0) * 100.0
}

/// Why the check could not be made.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum ConsistencyError {
    /// The flight is too short for the 1-sigma.
    #[error(
        "the estimates span {span_s:.0} s, at least {needed_s:.0} s needed ({MIN_BLOCKS} blocks of the 1-sigma's block length)"
    )]
    TooShort {
        /// Time from the first to the last sample with a finite estimate, s.
        span_s: f64,
        /// What is needed, s.
        needed_s: f64,
    },
    /// The ground velocity hardly varies (a hover): nothing to hold the wind against.
    #[error(
        "the ground velocity varies by {:.2} / {:.2} m/s (standard deviation, N / E), at least {MIN_VELOCITY_SPREAD_M_S} needed on each: a hover has nothing to hold the wind against; fly legs at several speeds and courses (examples/missions/identify.toml)",
        spread[0], spread[1]
    )]
    NoMotion {
        /// Standard deviation of the ground velocity N and E, m/s.
        spread: [f64; 2],
    },
}

/// How [`check`] runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckOptions {
    /// Block length of the 1-sigma, s: samples within a block are taken as correlated,
    /// blocks as independent. Default 60: several of the turbulence's integral times (about
    /// 15 s at 100 m and 7 m/s) and one turn of a vehicle yawing at 6 deg/s.
    pub block_s: f64,
    /// The wind may drift over the flight: fitted with each test, linear between knots this
    /// far apart, s. Default 30: a leg of the identification pattern out and back takes
    /// 20-40 s, so a drift slower than that is told from a dependence on the motion.
    pub drift_knot_s: f64,
    /// Smallest |isotropic gain| the verdict counts, beside 3 sigma. Default 0.05 (a drag
    /// error of about 10 %): the atmosphere moves the vehicle too, and a correct airframe gave
    /// up to 0.037 on the tuning seeds' check flights (sim-host/docs/robustness.md).
    pub gain_floor: f64,
    /// Smallest heading amplitude the verdict counts, m/s, beside 3 sigma. Default 1.0: a
    /// vehicle turning once a minute sees the wind's minute-scale variation as heading, up to
    /// 0.8 m/s with a correct airframe on the tuning seeds; a lost yaw gives several m/s.
    pub heading_floor_m_s: f64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            block_s: 60.0,
            drift_knot_s: 30.0,
            gain_floor: 0.05,
            heading_floor_m_s: 1.0,
        }
    }
}

/// Fits the gain on the ground velocity and the heading amplitude, each beside a drifting
/// wind; samples with a non-finite value are left out.
pub fn check(
    samples: &[ConsistencySample],
    opts: &CheckOptions,
) -> Result<Consistency, ConsistencyError> {
    let s: Vec<&ConsistencySample> = samples
        .iter()
        .filter(|s| {
            s.velocity.iter().chain(&s.wind).all(|x| x.is_finite())
                && s.yaw.is_finite()
                && s.t.is_finite()
        })
        .collect();
    // The motion first: a short hover is refused for what it lacks most.
    let spread = [0, 1].map(|k| std_dev(s.iter().map(|x| x.velocity[k])));
    if s.len() >= 2 && spread.iter().any(|&x| x < MIN_VELOCITY_SPREAD_M_S) {
        return Err(ConsistencyError::NoMotion { spread });
    }
    let drift = Drift::new(&s, opts.drift_knot_s);
    let span_s = drift.span_s();
    let block_s = opts.block_s.max(1.0);
    let needed_s = MIN_BLOCKS as f64 * block_s;
    if span_s < needed_s {
        return Err(ConsistencyError::TooShort { span_s, needed_s });
    }
    let fit = |tested: &dyn Fn(&ConsistencySample) -> [f64; 2], k: usize| {
        least_squares(&s, &drift, tested, &|x| x.wind[k], block_s)
    };
    let velocity = |x: &ConsistencySample| x.velocity;
    let gain = [fit(&velocity, 0), fit(&velocity, 1)];
    let isotropic_gain = Measured {
        value: 0.5 * (gain[0][0].value + gain[1][1].value),
        sigma: 0.5 * gain[0][0].sigma.hypot(gain[1][1].sigma),
    };
    let yaw_span_deg = circular_span(s.iter().map(|x| x.yaw)).to_degrees();
    let harmonic = |x: &ConsistencySample| [x.yaw.cos(), x.yaw.sin()];
    let heading_amplitude_m_s = (yaw_span_deg >= MIN_YAW_SPAN_DEG).then(|| {
        [0, 1].map(|k| {
            let [c, s] = fit(&harmonic, k);
            let a = c.value.hypot(s.value);
            // The amplitude's 1-sigma from the two coefficients' (the direction of the
            // harmonic weighs them); at a zero amplitude the larger one's.
            let sigma = match a > 0.0 {
                true => ((c.value * c.sigma).powi(2) + (s.value * s.sigma).powi(2)).sqrt() / a,
                false => c.sigma.max(s.sigma),
            };
            Measured { value: a, sigma }
        })
    });
    Ok(Consistency {
        samples: s.len(),
        velocity_spread_m_s: spread,
        gain,
        follows_velocity: isotropic_gain.is_significant(3.0, opts.gain_floor),
        isotropic_gain,
        yaw_span_deg,
        turns_with_heading: heading_amplitude_m_s.is_some_and(|a| {
            a.iter()
                .any(|m| m.is_significant(3.0, opts.heading_floor_m_s))
        }),
        heading_amplitude_m_s,
    })
}

/// The drifting wind's basis: hat functions on knots `spacing` apart from the first sample
/// (they sum to one, so they hold the constant too).
struct Drift {
    t0: f64,
    t1: f64,
    spacing: f64,
    knots: usize,
}

impl Drift {
    fn new(s: &[&ConsistencySample], spacing: f64) -> Self {
        let t0 = s.iter().map(|x| x.t).fold(f64::INFINITY, f64::min);
        let t1 = s.iter().map(|x| x.t).fold(f64::NEG_INFINITY, f64::max);
        let spacing = spacing.max(1.0);
        Self {
            t0,
            t1,
            spacing,
            knots: ((t1 - t0) / spacing).ceil() as usize + 1,
        }
    }

    /// Time from the first to the last sample, s (0 without samples).
    fn span_s(&self) -> f64 {
        (self.t1 - self.t0).max(0.0)
    }

    /// The two basis functions that are non-zero at `t`: (index, weight) each.
    fn at(&self, t: f64) -> [(usize, f64); 2] {
        let u = ((t - self.t0) / self.spacing).max(0.0);
        let j = (u.floor() as usize).min(self.knots.saturating_sub(2));
        let w = (u - j as f64).clamp(0.0, 1.0);
        [(j, 1.0 - w), ((j + 1).min(self.knots - 1), w)]
    }
}

fn std_dev(x: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = x.clone().count() as f64;
    let mean = x.clone().sum::<f64>() / n;
    (x.map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// The shortest arc of the circle holding every angle, rad.
fn circular_span(angles: impl Iterator<Item = f64>) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut a: Vec<f64> = angles.map(|x| x.rem_euclid(tau)).collect();
    a.sort_by(f64::total_cmp);
    let largest_gap = a
        .windows(2)
        .map(|w| w[1] - w[0])
        .chain(a.first().zip(a.last()).map(|(f, l)| f + tau - l))
        .fold(0.0, f64::max);
    tau - largest_gap
}

/// Ordinary least squares of `y` on the drift basis and the two `tested` regressors; the
/// tested coefficients, each with its sandwich 1-sigma over blocks of `block_s` seconds
/// (each sample's influence on the coefficient times its residual, summed per block, the
/// block sums taken as independent).
fn least_squares(
    s: &[&ConsistencySample],
    drift: &Drift,
    tested: &dyn Fn(&ConsistencySample) -> [f64; 2],
    y: &dyn Fn(&ConsistencySample) -> f64,
    block_s: f64,
) -> [Measured; 2] {
    use nalgebra::{DMatrix, DVector};
    let p = drift.knots + 2;
    let row = |x: &ConsistencySample| {
        let mut r = DVector::zeros(p);
        for (j, w) in drift.at(x.t) {
            r[j] += w;
        }
        let [a, b] = tested(x);
        r[p - 2] = a;
        r[p - 1] = b;
        r
    };
    let mut xtx = DMatrix::zeros(p, p);
    let mut xty = DVector::zeros(p);
    for x in s {
        let r = row(x);
        xtx.ger(1.0, &r, &r, 1.0);
        xty.axpy(y(x), &r, 1.0);
    }
    // A knot interval without samples (a long gap) has a zero row: a tiny ridge keeps the
    // system solvable without moving the tested coefficients.
    for j in 0..drift.knots {
        xtx[(j, j)] += 1e-9;
    }
    let Some(inverse) = xtx.try_inverse() else {
        return [Measured {
            value: f64::NAN,
            sigma: f64::NAN,
        }; 2];
    };
    let beta = &inverse * xty;
    // The tested rows of the inverse: sample t moves the coefficients by them times x_t e_t.
    let influence = inverse.rows(p - 2, 2).into_owned();
    let t0 = s.first().map_or(0.0, |x| x.t);
    let mut blocks: std::collections::BTreeMap<i64, [f64; 2]> = Default::default();
    for x in s {
        let r = row(x);
        let e = y(x) - r.dot(&beta);
        let g = &influence * r * e;
        let b = blocks
            .entry(((x.t - t0) / block_s).floor() as i64)
            .or_default();
        b[0] += g[0];
        b[1] += g[1];
    }
    let n = blocks.len() as f64;
    let correction = n / (n - 1.0).max(1.0);
    std::array::from_fn(|k| Measured {
        value: beta[p - 2 + k],
        sigma: (correction * blocks.values().map(|b| b[k] * b[k]).sum::<f64>()).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Legs at several courses and speeds with the yaw turning, a wind `wind(v, yaw)` and a
    /// deterministic noise.
    fn flight(wind: impl Fn([f64; 2], f64) -> [f64; 2]) -> Vec<ConsistencySample> {
        (0..6000)
            .map(|i| {
                let t = i as f64 * 0.1;
                let course = (i / 200) as f64 * 0.9;
                let speed = 2.0 + (i / 300 % 4) as f64 * 2.0;
                let v = [speed * course.cos(), speed * course.sin()];
                let yaw = course + 0.3;
                // Uniform in +-0.1 m/s, uncorrelated from sample to sample.
                let bits = (i as u64)
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407)
                    >> 40;
                let noise = 0.2 * (bits as f64 / (1u64 << 24) as f64 - 0.5);
                let w = wind(v, yaw);
                ConsistencySample {
                    t,
                    velocity: v,
                    yaw,
                    wind: [w[0] + noise, w[1] - noise],
                }
            })
            .collect()
    }

    #[test]
    fn a_steady_wind_is_consistent() {
        let c = check(&flight(|_, _| [3.0, -1.0]), &CheckOptions::default()).unwrap();
        assert!(c.isotropic_gain.value.abs() < 0.01, "{c:?}");
        assert!(c.is_consistent());
        let a = c.heading_amplitude_m_s.unwrap();
        assert!(a.iter().all(|m| m.value < 0.02), "{a:?}");
        assert!(c.verdict().starts_with("consistent"), "{}", c.verdict());
    }

    /// A wind that takes up a sixth of the ground velocity (the signature of a drag about
    /// 45 % above the model's) is found with its gain and named.
    #[test]
    fn a_wind_that_follows_the_ground_velocity_is_found() {
        let c = check(
            &flight(|v, _| [3.0 - v[0] / 6.0, -1.0 - v[1] / 6.0]),
            &CheckOptions::default(),
        )
        .unwrap();
        assert!((c.isotropic_gain.value + 1.0 / 6.0).abs() < 0.01, "{c:?}");
        assert!((c.gain[0][1].value).abs() < 0.01, "{c:?}");
        assert!(c.verdict().contains("follows the ground velocity"));
        assert!((drag_error_percent(c.isotropic_gain.value) - 36.1).abs() < 2.0);
    }

    #[test]
    fn a_wind_that_turns_with_the_heading_is_found() {
        let c = check(
            &flight(|_, yaw| [3.0 + 1.5 * yaw.cos(), -1.0]),
            &CheckOptions::default(),
        )
        .unwrap();
        let a = c.heading_amplitude_m_s.unwrap();
        assert!(
            (a[0].value - 1.5).abs() < 0.03 && a[1].value < 0.05,
            "{a:?}"
        );
        assert!(c.verdict().contains("turns with the heading"));
    }

    #[test]
    fn a_hover_and_a_short_log_are_refused_with_what_to_fly() {
        let hover: Vec<_> = flight(|_, _| [1.0, 1.0])
            .into_iter()
            .map(|s| ConsistencySample {
                velocity: [0.1 * s.t.sin(), 0.0],
                ..s
            })
            .collect();
        let e = check(&hover, &CheckOptions::default()).unwrap_err();
        assert!(matches!(e, ConsistencyError::NoMotion { .. }), "{e}");
        assert!(e.to_string().contains("identify.toml"));
        let e = check(&flight(|_, _| [0.0, 0.0])[..2000], &CheckOptions::default()).unwrap_err();
        let ConsistencyError::TooShort { span_s, needed_s } = e else {
            panic!("{e}");
        };
        assert!((span_s - 199.9).abs() < 1e-9 && needed_s == 300.0, "{e}");
    }

    /// Neighbouring samples that repeat one another carry no new information: the sigma
    /// grows with the correlation instead of shrinking with the count.
    #[test]
    fn correlated_residuals_widen_the_sigma() {
        let white = check(&flight(|_, _| [0.0, 0.0]), &CheckOptions::default()).unwrap();
        let slow = flight(|_, _| [0.0, 0.0])
            .into_iter()
            .map(|s| ConsistencySample {
                wind: [0.1 * (s.t * 0.3).sin(), 0.1 * (s.t * 0.25).cos()],
                ..s
            })
            .collect::<Vec<_>>();
        let slow = check(&slow, &CheckOptions::default()).unwrap();
        assert!(
            slow.isotropic_gain.sigma > 3.0 * white.isotropic_gain.sigma,
            "{slow:?} vs {white:?}"
        );
    }
}
