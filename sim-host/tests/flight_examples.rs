//! Every example mission, formation and flight configuration in `examples/` is valid and flies.

use sim_host::atmosphere::{UniformWind, WindNed};
use sim_host::flight::config::FlightConfig;
use sim_host::flight::mission::{Formation, FormationPreset, Mission};
use sim_host::flight::swarm::Swarm;
use std::path::{Path, PathBuf};

fn examples(dir: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples")
        .join(dir);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no examples in {}", root.display());
    v
}

fn domain() -> sim_host::atmosphere::Domain {
    sim_host::atmosphere::Domain {
        north: [-105.0, 105.0],
        east: [-105.0, 105.0],
        height: [0.0, 1010.0],
    }
}

#[test]
fn example_missions_fly_on_a_3x3_grid() {
    let grid = Formation::preset(FormationPreset::Grid3x3);
    // The identification flight is for one vehicle: its 80 m legs leave a grid's outer slots
    // outside the paper's box.
    let single = examples("formations")
        .into_iter()
        .find(|p| p.ends_with("single.toml"))
        .map(|p| Formation::resolve(p.to_str().unwrap()).unwrap())
        .unwrap();
    // The calibrated profile gathers cross5's vehicles around a mast: its per-vehicle
    // waypoints are cross5's.
    let cross5 = Formation::preset(FormationPreset::Cross5);
    for path in examples("missions") {
        let f = if path.ends_with("identify.toml") {
            &single
        } else if path.ends_with("calibrated_profile.toml") {
            &cross5
        } else {
            &grid
        };
        let m = Mission::from_toml_file(&path).unwrap();
        let tracks = m
            .tracks(f, Some(&domain()), &path.display().to_string())
            .unwrap();
        let mut swarm = Swarm::new(&FlightConfig::default(), f, tracks, 1).unwrap();
        let wind = UniformWind(WindNed::new(3.0, -2.0, 0.0));
        let mut heights = Vec::new();
        let report = swarm
            .fly(&wind, m.duration_s, Some(&domain()), |rows| {
                heights.push(rows.iter().map(|r| -r.pos[2]).collect::<Vec<_>>());
                Ok(())
            })
            .unwrap();
        assert!(report.domain_exits.is_empty(), "{}", path.display());
        println!("{}: {} samples", path.display(), heights.len());
    }
}

#[test]
fn staggered_mission_spreads_the_swarm_over_height() {
    let f = Formation::preset(FormationPreset::Grid3x3);
    let path = examples("missions")
        .into_iter()
        .find(|p| p.ends_with("staggered.toml"))
        .unwrap();
    let m = Mission::from_toml_file(&path).unwrap();
    let tracks = m.tracks(&f, None, "staggered").unwrap();
    let mut c = 0;
    let h: Vec<f64> = tracks.iter().map(|t| t.at(200.0, &mut c).h).collect();
    let spread =
        h.iter().cloned().fold(f64::MIN, f64::max) - h.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 400.0, "{h:?}");
}

#[test]
fn example_formations_and_configs_load() {
    for path in examples("formations") {
        let f = Formation::resolve(path.to_str().unwrap()).unwrap();
        Mission::paper()
            .tracks(&f, Some(&domain()), "paper")
            .unwrap();
    }
    for path in examples("flight") {
        let c = FlightConfig::from_toml_file(&path).unwrap();
        assert_ne!(
            c,
            FlightConfig::default(),
            "{} changes nothing",
            path.display()
        );
    }
}
