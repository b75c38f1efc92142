//! The power-law mean branch: its least-squares fit recovers the paper's mean-wind model from
//! samples with height-correlated turbulence, and a reconstruction with it keeps the mean
//! profile where a cubic in height follows the turbulence of a long vertical wavelength.

use pinn::data::{Observation, Scaling, Window};
use pinn::loss::LossConfig;
use pinn::model::{MeanBranch, PinnConfig};
use pinn::power_law::PowerLawProfile;
use pinn::scores::{GridSpec, grid_points, predict, score};
use pinn::training::{TrainConfig, train};
use sim_host::atmosphere::WindNed;

const TRUTH: PowerLawProfile = PowerLawProfile {
    u_ref: 3.5,
    alpha: 0.22,
    gamma0: 2.0,
    veer_per_km: 0.7,
    u_d: 0.0,
};

/// A turbulence-like departure that is the same in every column at a height (the periodic
/// box's plane mean), of a 350 m vertical wavelength and 0.35 m/s amplitude.
fn plane_turbulence(h: f64) -> [f64; 3] {
    let k = 2.0 * std::f64::consts::PI / 350.0;
    [0.35 * (k * h + 0.3).sin(), 0.35 * (k * h + 1.9).cos(), 0.0]
}

fn window() -> Window {
    Window {
        north: [-100.0, 100.0],
        east: [-100.0, 100.0],
        height: [0.0, 1000.0],
        t: [0.0, 350.0],
    }
}

/// Five columns climbing together from 0 to 1000 m in 340 s, observing mean + departure.
fn climb() -> Vec<Observation> {
    let slots = [
        [0.0, 0.0],
        [-50.0, -50.0],
        [-50.0, 50.0],
        [50.0, -50.0],
        [50.0, 50.0],
    ];
    let mut v = Vec::new();
    for s in slots {
        for i in 0..=680 {
            let t = 0.5 * i as f64;
            let h = 1000.0 * t / 340.0;
            let m = TRUTH.at(h.min(1000.0));
            let d = plane_turbulence(h);
            let w = WindNed::new(m[0] + d[0], m[1] + d[1], m[2] + d[2]);
            v.push(Observation {
                north: s[0],
                east: s[1],
                height: h.min(1000.0),
                t,
                vehicle: 0,
                wind: w,
                sigma: None,
                truth: w,
            });
        }
    }
    v
}

#[test]
fn the_fit_recovers_the_power_law_through_height_correlated_turbulence() {
    let obs = climb();
    let height: Vec<f64> = obs.iter().map(|o| o.height).collect();
    let wind: Vec<[f64; 3]> = obs.iter().map(|o| o.wind.to_array()).collect();
    let weight = vec![[1.0; 3]; obs.len()];
    let fit = PowerLawProfile::fit(&height, &wind, &weight).expect("a fit");
    eprintln!("fitted {fit:?}");
    assert!(
        (fit.u_ref - TRUTH.u_ref).abs() < 0.25,
        "u_ref {}",
        fit.u_ref
    );
    assert!(
        (fit.alpha - TRUTH.alpha).abs() < 0.03,
        "alpha {}",
        fit.alpha
    );
    assert!(
        (fit.gamma0 - TRUTH.gamma0).abs() < 0.08,
        "gamma0 {}",
        fit.gamma0
    );
    assert!(
        (fit.veer_per_km - TRUTH.veer_per_km).abs() < 0.08,
        "veer {}",
        fit.veer_per_km
    );
    // Exact samples give the profile back.
    let exact: Vec<[f64; 3]> = height.iter().map(|h| TRUTH.at(*h)).collect();
    let fit = PowerLawProfile::fit(&height, &exact, &weight).expect("a fit");
    for h in [5.0, 100.0, 500.0, 1000.0] {
        let (a, b) = (fit.at(h), TRUTH.at(h));
        assert!(
            (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6,
            "at {h} m: {a:?} vs {b:?}"
        );
    }
    // Nothing above the reference height: no shear to read.
    let low = vec![5.0; 10];
    assert_eq!(
        PowerLawProfile::fit(&low, &exact[..10], &weight[..10]),
        None
    );
}

/// RMSE against the mean profile over a grid of the window, per component.
fn mean_error(model_cfg: PinnConfig) -> [f64; 3] {
    let s = Scaling::new(window());
    let cfg = TrainConfig::new(model_cfg, LossConfig::new())
        .with_steps(150)
        .with_data_batch(512)
        .with_colloc_batch(512);
    let trained = train(&climb(), &s, &cfg, None, false).unwrap();
    let spec = GridSpec {
        horizontal: 4,
        levels: 20,
        t_step: 50.0,
    };
    let pts = grid_points(&s.window, &spec);
    let truth: Vec<WindNed<f64>> = pts
        .iter()
        .map(|p| WindNed::from_array(TRUTH.at(p[2])))
        .collect();
    score(&predict(&trained.model, &s, &pts), &truth)
        .rmse
        .to_array()
}

#[test]
fn a_power_law_reconstruction_keeps_the_mean_where_a_cubic_follows_the_turbulence() {
    let small = || PinnConfig::new().with_width(16).with_depth(2);
    let power = mean_error(small().with_mean(Some(MeanBranch::PowerLaw)));
    let cubic = mean_error(small().with_mean(Some(MeanBranch::Legendre { degree: 3 })));
    eprintln!("against the mean profile: power law {power:?}, cubic {cubic:?}");
    for c in 0..2 {
        assert!(
            power[c] < 0.7 * cubic[c],
            "component {c}: power law {} vs cubic {} m/s",
            power[c],
            cubic[c]
        );
    }
}
