//! The baselines a reconstruction must beat: the swarm's average wind per height bin, spread
//! horizontally and over the window. Built from the estimates it is what the swarm knows without
//! a model; built from the TRUE wind at the vehicles it is what a perfect estimator would give.
//!
//! A third field, [`MeanFit`], is the PINN's mean branch alone fitted to the estimates: not a
//! baseline from the issue, a reference for what the network adds beyond its own start.
//!
//! On the paper's profiling mission the swarm climbs together, so each height bin is seen at
//! one time only: a bin per height is also the profile "per height and time".

use crate::data::{Observation, Scaling};
use crate::model::{MeanBranch, PinnConfig, legendre_values, weighted_least_squares};
use crate::power_law::PowerLawProfile;
use crate::training::observation_weights;
use sim_host::atmosphere::WindNed;
use sim_host::ned::horizontal_speed;

/// The swarm-average wind profile U(z), linear between bin centres, constant beyond the ends.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightProfile {
    /// Bin-centre heights (of bins with data), m, increasing.
    pub heights: Vec<f64>,
    /// Mean wind (U_N, U_E, U_D) per bin, m/s.
    pub winds: Vec<WindNed<f64>>,
}

/// Which wind of an observation a profile averages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileOf {
    /// The observed (estimated) wind.
    Observed,
    /// The true wind at the vehicle.
    Truth,
}

impl HeightProfile {
    /// Averages `obs` in height bins `bin_m` wide starting at `floor_m`; empty bins are left out.
    /// Each bin's centre is the mean height of its samples.
    pub fn new(obs: &[Observation], of: ProfileOf, floor_m: f64, bin_m: f64) -> Self {
        let bin_m = bin_m.max(1e-6);
        let mut sums: Vec<([f64; 3], f64, usize)> = Vec::new();
        for o in obs {
            let k = ((o.height - floor_m) / bin_m).floor().max(0.0) as usize;
            if sums.len() <= k {
                sums.resize(k + 1, ([0.0; 3], 0.0, 0));
            }
            let w = match of {
                ProfileOf::Observed => o.wind,
                ProfileOf::Truth => o.truth,
            }
            .to_array();
            let s = &mut sums[k];
            (0..3).for_each(|c| s.0[c] += w[c]);
            s.1 += o.height;
            s.2 += 1;
        }
        let (mut heights, mut winds) = (Vec::new(), Vec::new());
        for (w, h, n) in sums.into_iter().filter(|s| s.2 > 0) {
            let n = n as f64;
            heights.push(h / n);
            winds.push(WindNed::from_array(w.map(|v| v / n)));
        }
        Self { heights, winds }
    }

    /// The profile's wind at `height`, m/s (zero when the profile is empty).
    pub fn at(&self, height: f64) -> WindNed<f64> {
        let (h, w) = (&self.heights, &self.winds);
        match h.len() {
            0 => WindNed::default(),
            _ if height <= h[0] => w[0],
            n if height >= h[n - 1] => w[n - 1],
            _ => {
                let i = h.partition_point(|&z| z <= height);
                let f = (height - h[i - 1]) / (h[i] - h[i - 1]);
                let (a, b) = (w[i - 1].to_array(), w[i].to_array());
                WindNed::from_array(std::array::from_fn(|c| a[c] + f * (b[c] - a[c])))
            }
        }
    }

    /// Mean horizontal speed of the profile, m/s.
    pub fn mean_speed(&self) -> f64 {
        if self.winds.is_empty() {
            return 0.0;
        }
        self.winds.iter().map(|&w| horizontal_speed(w)).sum::<f64>() / self.winds.len() as f64
    }
}

/// The PINN's mean branch alone, fitted to the estimates by the least squares that training
/// starts from: a reference that says what the network adds beyond its own start (the
/// polynomial or power-law profile through the swarm's estimates; none for an MLP branch).
#[derive(Clone, Debug, PartialEq)]
pub enum MeanFit {
    /// The power law with linear veer (`crate::power_law`).
    PowerLaw(PowerLawProfile),
    /// Legendre coefficients P_0..P_d per component in zeta = standardised height / sqrt 3.
    Legendre {
        /// Coefficients per component (N, E, D).
        coef: [Vec<f64>; 3],
        /// Height scaling (mean, std), m.
        height_scaling: [f64; 2],
    },
}

impl MeanFit {
    /// The fit of `model`'s mean branch through `obs` (weighted as the data misfit is), or None
    /// for an MLP branch, no branch, or too few heights.
    pub fn of(obs: &[Observation], model: &PinnConfig, scaling: &Scaling) -> Option<Self> {
        let weight = observation_weights(obs);
        let wind: Vec<[f64; 3]> = obs.iter().map(|o| o.wind.to_array()).collect();
        let height: Vec<f64> = obs.iter().map(|o| o.height).collect();
        let d = match model.mean? {
            MeanBranch::PowerLaw => {
                return PowerLawProfile::fit(&height, &wind, &weight).map(Self::PowerLaw);
            }
            MeanBranch::Mlp { .. } => return None,
            MeanBranch::Legendre { degree } => degree,
        };
        let height_scaling = [scaling.mean[2], scaling.std[2]];
        let basis: Vec<Vec<f64>> = height
            .iter()
            .map(|h| legendre_values(zeta(*h, height_scaling), d))
            .collect();
        let mut coef: [Vec<f64>; 3] = Default::default();
        for (c, out) in coef.iter_mut().enumerate() {
            let rows = basis
                .iter()
                .zip(&wind)
                .zip(&weight)
                .map(|((p, u), w)| (p.as_slice(), u[c], w[c]));
            *out = weighted_least_squares(rows, d + 1)?;
        }
        Some(Self::Legendre {
            coef,
            height_scaling,
        })
    }

    /// The fitted wind at `height`, m/s.
    pub fn at(&self, height: f64) -> WindNed<f64> {
        match self {
            Self::PowerLaw(p) => WindNed::from_array(p.at(height)),
            Self::Legendre {
                coef,
                height_scaling,
            } => {
                let p = legendre_values(zeta(height, *height_scaling), coef[0].len() - 1);
                WindNed::from_array(
                    coef.each_ref()
                        .map(|a| a.iter().zip(&p).map(|(a, p)| a * p).sum()),
                )
            }
        }
    }
}

/// zeta in [-1, 1] of a height over a uniform domain (the polynomial branch's variable).
fn zeta(height: f64, [mean, std]: [f64; 2]) -> f64 {
    (height - mean) / std / 3f64.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(height: f64, wind: [f64; 3], truth: [f64; 3]) -> Observation {
        Observation {
            north: 0.0,
            east: 0.0,
            height,
            t: height / 2.5,
            vehicle: 0,
            wind: WindNed::from_array(wind),
            sigma: None,
            truth: WindNed::from_array(truth),
        }
    }

    #[test]
    fn profile_recovers_a_linear_shear_and_averages_noise_out() {
        // Two vehicles per height with opposite errors +-0.3 around U_N = 2 + 0.01 z.
        let mut v = Vec::new();
        for i in 0..1000 {
            let z = i as f64;
            let t = [2.0 + 0.01 * z, -1.0, 0.0];
            v.push(obs(z, [t[0] + 0.3, t[1], 0.1], t));
            v.push(obs(z, [t[0] - 0.3, t[1], -0.1], t));
        }
        let p = HeightProfile::new(&v, ProfileOf::Observed, 0.0, 20.0);
        assert_eq!(p.heights.len(), 50);
        for z in [15.0, 333.0, 700.0, 960.0] {
            let w = p.at(z);
            assert!((w.n - (2.0 + 0.01 * z)).abs() < 1e-9, "z {z}: {w:?}");
            assert!((w.e + 1.0).abs() < 1e-12 && w.d.abs() < 1e-12);
        }
        // Constant beyond the ends.
        assert_eq!(p.at(-10.0), p.at(p.heights[0]));
        assert_eq!(p.at(5000.0), p.winds[49]);
        let t = HeightProfile::new(&v, ProfileOf::Truth, 0.0, 20.0);
        for (a, b) in t.winds.iter().zip(&p.winds) {
            let (x, y) = (a.to_array(), b.to_array());
            assert!((0..3).all(|c| (x[c] - y[c]).abs() < 1e-9), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn the_mean_fit_is_the_branch_of_the_config_through_the_estimates() {
        let window = crate::data::Window {
            north: [-100.0, 100.0],
            east: [-100.0, 100.0],
            height: [0.0, 1000.0],
            t: [0.0, 400.0],
        };
        let scaling = Scaling::new(window);
        let cubic = |z: f64| [1.0 + 2e-3 * z - 3e-9 * z * z * z, -2.0 + 1e-6 * z * z, 0.05];
        let v: Vec<_> = (0..200)
            .map(|i| {
                let z = 5.0 * i as f64;
                obs(z, cubic(z), [0.0; 3])
            })
            .collect();
        let legendre = |degree| PinnConfig::new().with_mean(Some(MeanBranch::Legendre { degree }));
        let cfg = legendre(3);
        let fit = MeanFit::of(&v, &cfg, &scaling).expect("a cubic fit");
        for z in [0.0, 123.0, 640.0, 995.0] {
            let (a, b) = (fit.at(z).to_array(), cubic(z));
            assert!(
                (0..3).all(|c| (a[c] - b[c]).abs() < 1e-9),
                "{z}: {a:?} vs {b:?}"
            );
        }
        // A quadratic cannot hold the cubic term.
        let quad = MeanFit::of(&v, &legendre(2), &scaling).unwrap();
        assert!((quad.at(995.0).n - cubic(995.0)[0]).abs() > 1e-3);
        // The MLP branch has no fit; the power-law branch fits its own family.
        assert_eq!(
            MeanFit::of(
                &v,
                &cfg.clone()
                    .with_mean(Some(MeanBranch::Mlp { width: 8, depth: 2 })),
                &scaling
            ),
            None
        );
        let law = PowerLawProfile {
            u_ref: 3.0,
            alpha: 0.2,
            gamma0: 0.5,
            veer_per_km: 0.4,
            u_d: 0.0,
        };
        let v: Vec<_> = (0..200)
            .map(|i| obs(5.0 * i as f64, law.at(5.0 * i as f64), [0.0; 3]))
            .collect();
        let fit = MeanFit::of(&v, &cfg.with_mean(Some(MeanBranch::PowerLaw)), &scaling).unwrap();
        assert!(matches!(fit, MeanFit::PowerLaw(_)));
        assert!((fit.at(700.0).e - law.at(700.0)[1]).abs() < 1e-6);
    }

    #[test]
    fn truth_profile_differs_from_a_biased_estimate() {
        let v: Vec<_> = (0..100)
            .map(|i| obs(i as f64 * 10.0, [1.5, 0.0, 0.0], [1.0, 0.0, 0.0]))
            .collect();
        let est = HeightProfile::new(&v, ProfileOf::Observed, 0.0, 50.0);
        let tru = HeightProfile::new(&v, ProfileOf::Truth, 0.0, 50.0);
        assert!((est.at(300.0).n - 1.5).abs() < 1e-12);
        assert!((tru.at(300.0).n - 1.0).abs() < 1e-12);
        assert!((tru.mean_speed() - 1.0).abs() < 1e-12);
    }
}
