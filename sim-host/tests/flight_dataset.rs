//! Dataset generation: files, manifest, histogram, and identical bytes with 1 and 2 threads.

use serde::{Deserialize, Serialize};
use sim_host::atmosphere::{Domain, WindField, WindNed};
use sim_host::dataset::{
    DatasetSpec, HISTOGRAM, MANIFEST, Manifest, Realization, RealizationSource, generate,
};
use sim_host::flight::FlightPlan;
use sim_host::flight::mission::{Formation, FormationPreset, Mission};
use sim_host::flight::sensors::NoiseMode;
use sim_host::formats::flight_log::FlightLog;
use std::fmt;
use std::path::Path;

#[derive(Clone, Copy)]
struct Strength(f64);

impl fmt::Display for Strength {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "x{}", self.0)
    }
}

/// A seeded, sheared and rippled test wind standing in for the atmosphere.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Ripples {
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

struct Source;

impl RealizationSource for Source {
    type Regime = Strength;
    type Field = Ripples;
    type Params = Ripples;

    fn realize(
        &self,
        regime: Strength,
        seed: u64,
    ) -> Result<Realization<Ripples, Ripples>, String> {
        let u = |k: u64| (sim_host::seed::derive(seed, k) >> 11) as f64 / (1u64 << 53) as f64;
        let field = Ripples {
            speed: regime.0 * (1.0 + u(1)),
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

fn spec(dir: &Path) -> DatasetSpec<Strength> {
    let mut plan = FlightPlan::paper(Formation::preset(FormationPreset::Cross5));
    plan.mission = Mission {
        duration_s: 30.0,
        ..Mission::paper()
    };
    plan.config.noise_mode = NoiseMode::Typical;
    DatasetSpec {
        regimes: vec![Strength(2.0), Strength(5.0)],
        realizations: 5,
        seed: 1000,
        plan,
        randomise: None,
        out_dir: dir.to_path_buf(),
    }
}

fn run_with_threads(threads: usize, dir: &Path) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| generate(spec(dir), &Source, &|| ()))
        .unwrap();
}

#[test]
fn same_bytes_with_one_and_two_threads() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    run_with_threads(1, a.path());
    run_with_threads(2, b.path());
    let mut names: Vec<_> = std::fs::read_dir(a.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names.len(), 5 + 2, "{names:?}");
    for name in names {
        let x = std::fs::read(a.path().join(&name)).unwrap();
        let y = std::fs::read(b.path().join(&name)).unwrap();
        assert!(x == y, "{name:?} differs between 1 and 2 threads");
    }
}

#[test]
fn manifest_lists_flights_with_seeds_regimes_and_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let m = generate(spec(dir.path()), &Source, &|| ()).unwrap();
    assert_eq!(m.flights.len(), 5);
    assert!(dir.path().join(HISTOGRAM).is_file());
    let path = dir.path().join(MANIFEST);
    let read = Manifest::<Ripples>::read(&path).unwrap();
    // The typed manifest reads back to the same document, exact to the bit.
    assert_eq!(
        serde_json::to_string(&read).unwrap(),
        serde_json::to_string(&m).unwrap()
    );
    let files = read.flight_files(&path);
    for (i, (f, path)) in m.flights.iter().zip(&files).enumerate() {
        assert_eq!(f.seed, 1000 + i as u64);
        assert_eq!(f.regime, if i % 2 == 0 { "x2" } else { "x5" });
        let log = FlightLog::read(path).unwrap();
        assert_eq!(log.rows.len(), 5 * 301);
        assert_eq!(f.summary.rows, log.rows.len());
        assert_eq!(log.vehicles(), vec![0, 1, 2, 3, 4]);
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(MANIFEST)).unwrap()).unwrap();
    assert_eq!(
        json["flights"][3]["wind_params"]["speed"],
        m.flights[3].wind_params.speed
    );
    assert_eq!(json["plan"]["formation"]["name"], "cross5");
    assert_eq!(json["plan"]["config"]["noise_mode"], "typical");
    let text = std::fs::read_to_string(&path).unwrap();
    let other = text.replacen("\"version\": 1", "\"version\": 2", 1);
    let e = Manifest::<Ripples>::parse(&other, "m.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.json: `version` = 2: expected version 1"),
        "{e}"
    );
    let e = Manifest::<Ripples>::parse("{}", "m.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.json: not a dataset manifest") && e.contains("format"),
        "{e}"
    );
    // No temporary files remain.
    assert!(std::fs::read_dir(dir.path()).unwrap().all(|e| {
        !e.unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".partial")
    }));
}

#[test]
fn a_flight_outside_the_domain_fails_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = spec(dir.path());
    s.plan.formation = Formation {
        name: "far".into(),
        slots: vec![[0.0, 120.0]],
    };
    let e = generate(s, &Source, &|| ()).unwrap_err().to_string();
    assert!(e.contains("outside the wind domain"), "{e}");
    assert!(!dir.path().join(MANIFEST).exists());
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
}

/// `--randomise-airframe`: each realization's vehicle is drawn from its seed, recorded in the
/// manifest, and flown (the logs differ from the plan's vehicle's; the wind draw does not).
#[test]
fn a_randomised_dataset_records_and_flies_each_realizations_vehicle() {
    use sim_host::dataset::AirframeRanges;
    let (plain, rand) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let a = generate(spec(plain.path()), &Source, &|| ()).unwrap();
    let ranges = AirframeRanges::ROBUSTNESS;
    let b = generate(
        DatasetSpec {
            randomise: Some(ranges),
            ..spec(rand.path())
        },
        &Source,
        &|| (),
    )
    .unwrap();
    let read = Manifest::<Ripples>::read(&rand.path().join(MANIFEST)).unwrap();
    for ((fa, fb), fr) in a.flights.iter().zip(&b.flights).zip(&read.flights) {
        assert!(fa.airframe.is_none());
        assert_eq!(fb.airframe, Some(ranges.draw(fb.seed)));
        assert_eq!(fr.airframe, fb.airframe);
        let la = FlightLog::read(&plain.path().join(&fa.file)).unwrap();
        let lb = FlightLog::read(&rand.path().join(&fb.file)).unwrap();
        let moved = la
            .rows
            .iter()
            .zip(&lb.rows)
            .any(|(x, y)| x.thrust_cmd != y.thrust_cmd);
        assert!(
            moved,
            "{}: the randomised vehicle flew as the plan's",
            fb.file
        );
        assert_eq!(
            serde_json::to_string(&fa.wind_params).unwrap(),
            serde_json::to_string(&fb.wind_params).unwrap(),
            "the wind is the seed's either way"
        );
    }
}
