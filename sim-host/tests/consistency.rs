//! `sim-host consistency` on simulated identification flights: a vehicle with 30 % more drag
//! than the paper's, replayed with its own airframe, gives a wind that follows neither its
//! ground velocity nor its heading; replayed with the paper's, the wind follows the ground
//! velocity with the gain the drag error implies, and the verdict says so.

use estimator_core::HostEstimator;
use sim_host::atmosphere::Regime;
use sim_host::consistency::{CheckOptions, ConsistencySample, check, drag_error_percent};
use sim_host::estimator_setup::estimator_params;
use sim_host::eval::replay::replay;
use sim_host::flight::config::FlightConfig;
use sim_host::flight::control::ControllerParams;
use sim_host::formats::flight_log::{FlightLog, FlightLogWriter};
use sim_host::robustness::{IDENTIFY_MISSION, fly_one, mission, true_estimator_airframe};
use std::process::Command;

/// A seed of the `identification-tuning` set (seeds.toml): this test is development.
const SEED: u64 = 30020;

fn samples(log: &FlightLog, config: &FlightConfig) -> Vec<ConsistencySample> {
    let params = estimator_params(Some(config), None);
    let out = replay(log, 0.1, || Box::new(HostEstimator::physics_only(&params)));
    ConsistencySample::of_replay(log, &out)
}

#[test]
fn a_wrong_drag_makes_the_wind_follow_the_ground_velocity() {
    let m = mission(IDENTIFY_MISSION, "identify.toml").unwrap();
    let mut vehicle = FlightConfig::default();
    vehicle.airframe.cd_xy *= 1.3;
    let rows = fly_one(&vehicle, &m, Regime::Moderate, SEED).unwrap();
    let log = FlightLog { rows };
    let own = FlightConfig {
        airframe: true_estimator_airframe(&vehicle),
        ..FlightConfig::default()
    };
    let right = check(&samples(&log, &own), &CheckOptions::default()).unwrap();
    let wrong = check(
        &samples(&log, &FlightConfig::default()),
        &CheckOptions::default(),
    )
    .unwrap();
    assert!(right.verdict().starts_with("consistent"), "{right:?}");
    assert!(right.isotropic_gain.value.abs() < 0.03, "{right:?}");
    // 1 - sqrt(1.3) = -0.14 under quadratic drag.
    let g = wrong.isotropic_gain.value;
    assert!((-0.2..-0.08).contains(&g), "{wrong:?}");
    assert!(wrong.verdict().contains("follows the ground velocity"));
    assert!((15.0..50.0).contains(&drag_error_percent(g)), "{g}");

    // The command on the files a user has: the log and the replay of it.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("flight.csv");
    let mut w = FlightLogWriter::new(std::fs::File::create(&csv).unwrap()).unwrap();
    w.write_rows(&log.rows).unwrap();
    w.finish().unwrap();
    let est = dir.path().join("est.csv");
    let sim_host = env!("CARGO_BIN_EXE_sim-host");
    let o = Command::new(sim_host)
        .args(["replay", "--weights", "physics", "--log"])
        .arg(&csv)
        .arg("--out")
        .arg(&est)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out_dir = dir.path().join("check");
    let o = Command::new(sim_host)
        .args(["consistency", "--log"])
        .arg(&csv)
        .arg("--estimates")
        .arg(&est)
        .arg("--out-dir")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("follows the ground velocity"), "{text}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("consistency.json")).unwrap()).unwrap();
    let from_cli = json["isotropic_gain"]["value"].as_f64().unwrap();
    assert!((from_cli - g).abs() < 0.01, "{from_cli} vs {g}");
    let png = std::fs::read(out_dir.join("consistency.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

/// A vehicle turning at 6 deg/s through the same flight: replayed with its logged yaw the
/// wind does not turn with the heading; replayed as if the yaw were 0 throughout (a log whose
/// yaw is lost, or a model that ignores it), it does, and the verdict says so.
#[test]
fn a_lost_heading_makes_the_wind_turn_with_it() {
    let m = mission(IDENTIFY_MISSION, "identify.toml").unwrap();
    let vehicle = FlightConfig {
        controller: ControllerParams {
            yaw_rate_deg_s: 6.0,
            ..ControllerParams::PAPER
        },
        ..FlightConfig::default()
    };
    let rows = fly_one(&vehicle, &m, Regime::Moderate, SEED + 1).unwrap();
    let log = FlightLog { rows };
    let right = check(&samples(&log, &vehicle), &CheckOptions::default()).unwrap();
    assert!(right.yaw_span_deg > 350.0, "{right:?}");
    let a = right.heading_amplitude_m_s.unwrap();
    assert!(a.iter().all(|m| !m.is_significant(3.0, 0.03)), "{right:?}");
    assert!(
        right.verdict().starts_with("consistent"),
        "{}",
        right.verdict()
    );

    let mut lost = log.clone();
    for r in &mut lost.rows {
        r.euler.yaw = 0.0;
    }
    let with_true_yaw: Vec<ConsistencySample> = samples(&lost, &vehicle)
        .into_iter()
        .zip(&log.rows)
        .map(|(s, r)| ConsistencySample {
            yaw: r.euler.yaw,
            ..s
        })
        .collect();
    let wrong = check(&with_true_yaw, &CheckOptions::default()).unwrap();
    let a = wrong.heading_amplitude_m_s.unwrap();
    assert!(a.iter().any(|m| m.is_significant(3.0, 0.1)), "{wrong:?}");
    assert!(wrong.verdict().contains("turns with the heading"));
}
