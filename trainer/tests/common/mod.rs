//! Tiny datasets for the trainer's tests: sim-host's dataset generator over a seeded analytic
//! wind (no turbulence synthesis), a 30 s mission, five vehicles.

#![allow(dead_code)]

use serde::Serialize;
use sim_host::atmosphere::{Domain, WindField, WindNed};
use sim_host::dataset::{DatasetSpec, Realization, RealizationSource, generate};
use sim_host::flight::FlightPlan;
use sim_host::flight::mission::{Formation, FormationPreset, Mission};
use std::fmt;
use std::path::Path;

/// The three regime names the evaluation tables use.
#[derive(Clone, Copy)]
pub enum Regime {
    Low,
    Moderate,
    High,
}

impl fmt::Display for Regime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Regime::Low => "low",
            Regime::Moderate => "moderate",
            Regime::High => "high",
        })
    }
}

/// A sheared, rippled wind with a seeded speed, direction and phase.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Ripples {
    speed: f64,
    direction: f64,
    phase: f64,
}

impl WindField for Ripples {
    fn wind_at(&self, north: f64, east: f64, height: f64, t: f64) -> WindNed<f64> {
        let u = self.speed * (height.max(1.0) / 10.0).powf(0.2);
        let ripple = (0.1 * north + 0.07 * east + 0.3 * t + self.phase).sin();
        WindNed::new(
            u * self.direction.cos() + ripple,
            u * self.direction.sin(),
            0.3 * ripple,
        )
    }
}

pub struct Source;

impl RealizationSource for Source {
    type Regime = Regime;
    type Field = Ripples;
    type Params = Ripples;

    fn realize(&self, regime: Regime, seed: u64) -> Result<Realization<Ripples, Ripples>, String> {
        let u = |k: u64| (sim_host::seed::derive(seed, k) >> 11) as f64 / (1u64 << 53) as f64;
        let base = match regime {
            Regime::Low => 1.0,
            Regime::Moderate => 3.0,
            Regime::High => 6.0,
        };
        let field = Ripples {
            speed: base * (1.0 + u(1)),
            direction: std::f64::consts::TAU * u(2),
            phase: std::f64::consts::TAU * u(3),
        };
        let bounds = Domain {
            north: [-105.0, 105.0],
            east: [-105.0, 105.0],
            height: [-5.0, 1010.0],
        };
        Ok(Realization {
            field,
            params: field,
            bounds: Some(bounds),
        })
    }
}

/// Writes a dataset of `realizations` 30 s flights seeded `seed` into `dir`.
pub fn tiny_dataset(dir: &Path, seed: u64, realizations: usize) {
    let mut plan = FlightPlan::paper(Formation::preset(FormationPreset::Cross5));
    plan.mission = Mission {
        duration_s: 30.0,
        ..Mission::paper()
    };
    let spec = DatasetSpec {
        regimes: vec![Regime::Low, Regime::Moderate, Regime::High],
        realizations,
        seed,
        plan,
        randomise: None,
        out_dir: dir.to_path_buf(),
    };
    generate(spec, &Source, &|| {}).expect("tiny dataset");
}
